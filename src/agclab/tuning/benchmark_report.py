"""The report of an optimiser benchmark: report.html, report.md, results.json, CSV tables.

Written in the style of ``agclab reproduce`` (:mod:`agclab.report`): one
:class:`~agclab.report.Document` rendered to Markdown and to a self-contained HTML page,
every table also as ``tables/<id>.csv`` (raw values, full precision), every figure as
``figures/<id>.png`` and ``.svg``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from agclab.report import Document, FigureRef, Table
from agclab.report.bundle import write_bundle

__all__ = ["write_report", "FIGURE_IDS", "TABLE_IDS"]

FIGURE_IDS = ("convergence", "final_objectives", "wall_time")
TABLE_IDS = ("summary", "tests", "pairwise", "runs", "curves", "bounds", "settings")

#: One colour per optimiser, in the order given (matplotlib's tab10).
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf")


def _inf(v):
    return np.inf if v is None else v


def _curve_limits(R: dict) -> tuple[float, float] | None:
    """y limits of the convergence plot: from the lowest Q25 to the highest median after
    the first 2 % of the budget (with a margin on the log scale)."""
    ev = np.asarray(R["curve_evaluations"], dtype=float)
    late = ev >= 0.02 * R["budget"]
    lo, hi = np.inf, 0.0
    for o in R["optimizers"]:
        q25 = np.array([_inf(v) for v in o["curve"]["q25"]], dtype=float)
        med = np.array([_inf(v) for v in o["curve"]["median"]], dtype=float)
        if np.isfinite(q25).any():
            lo = min(lo, float(np.nanmin(np.where(np.isfinite(q25), q25, np.nan))))
        m = med[late]
        if np.isfinite(m).any():
            hi = max(hi, float(np.nanmax(np.where(np.isfinite(m), m, np.nan))))
        q75 = np.array([_inf(v) for v in o["curve"]["q75"]], dtype=float)[late]
        if np.isfinite(q75).any():
            hi = max(hi, float(np.nanmax(np.where(np.isfinite(q75), q75, np.nan))))
    if not (np.isfinite(lo) and hi > 0 and lo > 0 and hi >= lo):
        return None
    return lo / 1.15, hi * 1.15


def _figures(R: dict, root: Path, formats: Sequence[str]) -> dict[str, FigureRef]:
    from agclab import plotting as pl

    obj = R["problem"].get("objective", "objective").upper()
    figs = pl.FigureSet(root, formats)  # saved together at the end, on two cores
    ev = R["curve_evaluations"]
    series, samples, walls = [], [], []
    for i, o in enumerate(R["optimizers"]):
        col = PALETTE[i % len(PALETTE)]
        c = o["curve"]
        series.append({"label": o["label"], "color": col, "generations": ev,
                       "median": [_inf(v) for v in c["median"]], "lo": None, "hi": None,
                       "q25": [_inf(v) for v in c["q25"]], "q75": [_inf(v) for v in c["q75"]]})
        samples.append({"label": o["label"], "color": col,
                        "values": [_inf(r["objective"]) for r in o["runs"]]})
        walls.append({"label": o["label"], "color": col, "values": [r["wall_s"] for r in o["runs"]]})

    add = figs.add
    n = R["runs"]
    conv = pl.convergence_plot(series, ylabel=f"best {obj} so far", xlabel="evaluations",
                               title=f"Best-so-far {obj}: median and IQR over {n} runs, "
                                     f"{R['budget']:,} evaluations each")
    lim = _curve_limits(R)
    if lim is not None:  # the first candidates' values would stretch the axis over decades
        conv.axes[0].set_ylim(*lim)
    add("convergence", f"Best {obj} so far against evaluations",
        f"Median over {n} runs (line) and interquartile range (band) of the best value found within "
        "the first e evaluations, exact at every evaluation; a curve starts where more than half of "
        "its runs have found a stable candidate; the axis starts after the first 2 % of the budget's "
        "values.",
        conv)
    add("final_objectives", f"Final {obj} of every run",
        "Box: quartiles and median; points: the runs (unstable runs left out).",
        pl.runs_boxplot(samples, ylabel=f"final {obj} of each run",
                        title=f"Final {obj} of the {n} runs of each optimiser"))
    add("wall_time", "Wall time per run",
        "Each run's wall time (s), simulator included; with lockstep groups (--lockstep > 1) a run's "
        "time is its group's.",
        pl.runs_boxplot(walls, ylabel="wall time per run (s)", log=False, title="Wall time per run"))
    return figs.save()


def _test_verdict(t: dict, differ: str) -> str:
    """``the optimisers differ`` / ``no significant difference``, or the test's note when the
    run count is too small for it (then nothing is called significant)."""
    if t.get("note"):
        return f"no conclusion: {t['note']}"
    return differ if t["significant"] else "no significant difference"


def bounds_table(P: dict) -> Table:
    """The tuned parameters' bounds and the fixed ones' values of a problem description."""
    from agclab.tuning.bounds import tuning_record

    rec = tuning_record(P)
    rows = [[n, lo, hi, ""] for n, (lo, hi) in rec["bounds"].items()]
    rows += [[n, "", "", v] for n, v in rec["fixed"].items()]
    req = "; ".join(P.get("requested") or ()) or "none (the default bounds)"
    return Table("bounds", "Tuned parameters' bounds and fixed parameters' values",
                 ["parameter", "lower", "upper", "fixed at"], rows, f"Requested: {req}.")


def _document(R: dict, figs: dict[str, FigureRef]) -> Document:
    P = R["problem"]
    obj = P.get("objective", "objective").upper()
    ctrl = "+".join(c.upper() for c in P.get("controllers", []))
    dev = f" + {', '.join(d.upper() for d in P['devices'])}" if P.get("devices") else ""
    doc = Document(f"agclab benchmark-optimizers: {P.get('system', 'system')}, {ctrl}{dev}, {obj}")
    info = R.get("run_info", {})
    labels = [o["label"] for o in R["optimizers"]]
    doc.p(f"{len(labels)} optimisers ({', '.join(f'`{l}`' for l in labels)}) tuned the same problem "
          f"({len(P.get('names', []))} parameters, {obj} over {P.get('horizon', 0):g} s with dt = "
          f"{P.get('dt', 0):g} s, load `{P.get('load', '')}`) with the same budget of "
          f"**{R['budget']:,} evaluations** per run and the same run seeds (study seed {R.get('seed', 0)}), "
          f"{R['runs']} independent runs each. Wall time {info.get('wall_s', 0):.0f} s "
          f"(agclab {R.get('version', '')}).")
    fr = R["friedman"]
    kw = R["kruskal"]
    best = R["ranking"][0]
    verdict = [f"Lowest median: **{best}**; order by median: {' < '.join(R['ranking'])}."]
    if fr.get("p_value") is not None:
        verdict.append(f"Friedman test over all {fr['k']} optimisers: chi2 = {fr['statistic']:.4g}, "
                       f"df = {fr['df']}, p = {fr['p_value']:.3g} "
                       f"({_test_verdict(fr, 'the optimisers differ')} at "
                       f"alpha = {R['alpha']:g}); Kruskal-Wallis (independent samples): H = "
                       f"{kw['statistic']:.4g}, p = {kw['p_value']:.3g}"
                       f"{' (' + kw['note'] + ')' if kw.get('note') else ''}.")
    sig = [p for p in R["pairwise"] if p["significant"]]
    if sig:
        def beats(p):
            w, l_ = (p["a"], p["b"]) if p["better"] == p["a"] else (p["b"], p["a"])
            pw = p["a12"] if p["better"] == p["a"] else 1.0 - p["a12"]
            return f"{w} beats {l_} (P({w} < {l_}) = {pw:.2f}, {p['magnitude']})"

        verdict.append("Pairwise differences significant after Holm's correction: "
                       + "; ".join(beats(p) for p in sig) + ".")
    elif any(p.get("note") for p in R["pairwise"]):
        verdict.append(f"No pairwise difference can be called significant: "
                       f"{next(p['note'] for p in R['pairwise'] if p.get('note'))}.")
    else:
        verdict.append("No pairwise difference is significant after Holm's correction.")
    doc.h(1, "Result")
    doc.p(" ".join(verdict))

    rows = []
    for o in R["optimizers"]:
        s = o["summary"]
        rows.append([o["label"], s["n"], s["n_finite"], s["best"], s["median"], s["q25"], s["q75"], s["iqr"],
                     s["mean"], s["std"], s["worst"], fr["mean_ranks"].get(o["label"]), o["wall_s"]["median"],
                     o["wall_s"]["total"], o["evaluations"]["min"], o["evaluations"]["max"]])
    doc.table(Table("summary", f"Final {obj} over the runs, by optimiser",
                    ["optimiser", "runs", "stable runs", "best", "median", "Q25", "Q75", "IQR", "mean", "std",
                     "worst", "mean rank", "median wall per run (s)", "total wall (s)", "min evaluations",
                     "max evaluations"], rows,
                    "IQR = Q75 - Q25 (linear interpolation); std: sample standard deviation; mean and std are "
                    "empty when a run is unstable (inf), which ranks last. Mean rank: Friedman ranks within "
                    "each run index (1 = best)."))
    doc.figure(figs["convergence"])
    doc.figure(figs["final_objectives"])

    doc.h(1, "Statistical tests")
    rows = []
    for t in (fr, kw):
        rows.append([{"friedman": "Friedman (blocks: run index / seed)",
                      "kruskal-wallis": "Kruskal-Wallis (independent samples)"}[t["test"]],
                     t.get("statistic"), t.get("df"), t.get("p_value"), t.get("note") or "",
                     t.get("significant")])
    doc.table(Table("tests", "Do the optimisers differ? (all optimisers at once)",
                    ["test", "statistic", "df", "p", "note", "significant"], rows,
                    f"alpha = {R['alpha']:g}. Friedman ranks the optimisers within each run index; the shared seed "
                    "does not couple the runs of different optimisers, so the independent-samples "
                    "Kruskal-Wallis test is shown beside it."))
    rows = []
    for p in R["pairwise"]:
        rows.append([p["a"], p["b"], p["median_a"], p["median_b"], p["u"], p["p_value"], p["p_holm"],
                     p.get("note") or "", p["a12"], p["magnitude"], p["better"] or "neither"])
    doc.table(Table("pairwise", "Pairwise two-sided Mann-Whitney U tests with Holm's correction",
                    ["A", "B", "median A", "median B", "U", "p", "p (Holm)", "note", "A12 = P(A < B)", "effect",
                     "better"],
                    rows, f"Holm's step-down correction over all {len(rows)} pairs; 'better' where the corrected p is "
                          f"below alpha = {R['alpha']:g}. A12: Vargha-Delaney's probability that a run of A ends "
                          "lower than one of B (0.5: no difference; magnitude on |A12 - 0.5|: < 0.06 negligible, "
                          "< 0.14 small, < 0.21 medium, else large)."))

    doc.h(1, "Runs and wall time")
    doc.figure(figs["wall_time"])
    rows = []
    for o in R["optimizers"]:
        for r in o["runs"]:
            rows.append([o["label"], r["run"], r["seed"], r["objective"], r["evaluations"], r["wall_s"],
                         r["stop_reason"]])
    doc.table(Table("runs", "Every run", ["optimiser", "run", "seed", "objective", "evaluations", "wall time (s)",
                                          "stop reason"], rows,
                    "Run k has the same seed for every optimiser. Each run's best parameters are in results.json "
                    "and in runs/<optimiser>/runs.jsonl."))
    ev = R["curve_evaluations"]
    cols = ["evaluations"]
    for o in R["optimizers"]:
        cols += [f"{o['label']} median", f"{o['label']} Q25", f"{o['label']} Q75"]
    rows = []
    for t, e in enumerate(ev):
        row: list[Any] = [e]
        for o in R["optimizers"]:
            c = o["curve"]
            row += [c["median"][t], c["q25"][t], c["q75"][t]]
        rows.append(row)
    doc.table(Table("curves", f"Best {obj} so far against evaluations (median, Q25, Q75 over runs)", cols, rows,
                    "Empty: more than the quantile's share of runs has no stable candidate yet."))

    doc.h(1, "Settings and reproducibility")
    doc.table(bounds_table(P))
    rows = [[o["label"], json.dumps(o["settings"], sort_keys=True)] for o in R["optimizers"]]
    doc.table(Table("settings", "Optimiser settings (as recorded in study.json and runs.jsonl)",
                    ["optimiser", "settings"], rows))
    env = info.get("environment", {})
    doc.p("Environment: " + ", ".join(f"{k} {v}" for k, v in env.items()) + ". Each optimiser's runs are in "
          "`runs/<optimiser>/runs.jsonl` (resumable with `--resume`); everything machine-readable is in "
          "`results.json` and `tables/*.csv`.")
    if info.get("command"):
        doc.code(info["command"])
    return doc


def write_report(R: dict, out: str | Path, formats: Sequence[str] = ("png", "svg")) -> dict:
    """Write figures, tables, report.md, report.html and results.json into ``out``; returns ``R``
    with a ``report`` entry listing the files."""
    from agclab._io import make_out_dir

    root = make_out_dir(out)
    formats = tuple(formats)
    if "png" not in formats:
        formats = ("png",) + formats
    with np.errstate(over="ignore"):  # log axes over the first candidates' huge values
        figs = _figures(R, root, formats)
    return write_bundle(_document(R, figs), root, R, formats)
