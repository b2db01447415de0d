"""The report of the catalogue comparison: figures, tables (CSV), report.md, report.html,
results.json (in the style of ``agclab reproduce``, :mod:`agclab.report`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agclab.catalogue.study import CONFIGS, CONTROLLER_KEYS, STORAGE_KEYS
from agclab.report import Document, FigureRef, Link, Table
from agclab.studies.report import (findings_section, placer, opening, tuning_text,
                                   write_study_report)

__all__ = ["build_report", "FIGURE_IDS", "TABLE_IDS", "COLORS"]

#: One colour per configuration (matplotlib's tab10; FPID in the reproduce report's red).
COLORS = {"pid": "#2ca02c", "fpid": "#d62728", "fopid": "#1f77b4", "tid": "#ff7f0e", "fpid-rfb": "#9467bd",
          "fpid-res": "#8c564b", "fpid-rfb-res": "#17becf"}

#: Figures every report has.
FIGURE_IDS = ("runs_controllers", "runs_storage", "convergence_controllers", "convergence_storage",
              "df1_controllers", "df1_storage") + tuple(f"response_{c.key}" for c in CONFIGS)
#: Tables every report has.
TABLE_IDS = ("claims", "statistics", "rank_tests", "responses", "storage", "best_params", "runs", "settings")


_LINK_TEXT = {"runs_controllers": "box plot of the runs: PID, FPID, FOPID, TID",
              "runs_storage": "box plot of the runs: with and without RFB"}


def _inf(v):
    return np.inf if v is None else v


def _figures(data, root: Path, formats) -> dict[str, FigureRef]:
    from agclab import plotting as pl

    R = data.results
    cf = R["configurations"]
    tr = data.traces
    n = R["settings"]["runs"]
    figs = pl.FigureSet(root, formats)  # saved together at the end, on two cores
    add = figs.add

    def short(k):
        from agclab.catalogue.study import CONFIG_BY_KEY

        return CONFIG_BY_KEY[k].short

    def box(keys):
        return [{"label": short(k), "color": COLORS[k], "values": [_inf(r["objective"]) for r in cf[k]["runs"]]}
                for k in keys]

    left_out = lambda keys: sum(cf[k]["summary"]["n"] - cf[k]["summary"]["n_finite"] for k in keys)  # noqa: E731
    for fid, keys, what in (("runs_controllers", CONTROLLER_KEYS, "PID, FPID, FOPID and TID with IPFC, step load"),
                            ("runs_storage", STORAGE_KEYS, "FPID + IPFC with and without RFB, step load and "
                                                           "wind and solar")):
        lo = left_out(keys)
        add(fid, f"Final ITAE of every run: {what}",
            f"One point per independent run ({n} per configuration), box: quartiles, line: median; log scale."
            + (f" {lo} runs without a stable candidate are left out." if lo else ""),
            pl.runs_boxplot(box(keys), title=f"Final ITAE of the {n} runs: {what}"))

    def series(keys):
        out = []
        for k in keys:
            cv = cf[k]["convergence"]
            out.append({"label": cf[k]["label"], "color": COLORS[k], "generations": cv["generations"],
                        **{q: [np.nan if v is None else v for v in cv[src]]
                           for q, src in (("median", "median"), ("lo", "min"), ("hi", "max"), ("q25", "q25"),
                                          ("q75", "q75"))}})
        return out

    for fid, keys, what in (("convergence_controllers", CONTROLLER_KEYS, "the four controllers"),
                            ("convergence_storage", STORAGE_KEYS, "with and without RFB")):
        add(fid, f"Convergence: best-so-far ITAE against generation, {what}",
            f"Median over {n} runs, light band min-max, dark band interquartile range.",
            pl.convergence_plot(series(keys)))

    t = next(iter(tr.values())).t if tr else None
    for fid, keys, what in (("df1_controllers", CONTROLLER_KEYS, "the four controllers, step load"),
                            ("df1_storage", STORAGE_KEYS, "with and without RFB, step load and wind and solar")):
        curves = [{"y": tr[k]["df1"][:, 0], "label": cf[k]["label"], "color": COLORS[k],
                   "ls": "--" if k.endswith("-res") else "-"} for k in keys if k in tr]
        missing = [cf[k]["label"] for k in keys if k not in tr]
        fig = (pl.overlay_plot(t, curves, ylabel=pl.signal_label("df1"), title=f"Δf1 of the best runs: {what}")
               if curves else pl.runs_boxplot([], title="no stable best run"))
        add(fid, f"Δf1 of each configuration's best run: {what}",
            "Dashed: under wind and solar (with the step). Lower panel: zoom on t >= 10 s."
            + (f" Not drawn (no stable run): {', '.join(missing)}." if missing else ""), fig)

    for c in CONFIGS:
        fid = f"response_{c.key}"
        if c.key not in tr:
            add(fid, f"{cf[c.key]['label']}: no stable best run", "Every run of this configuration diverged.",
                pl.runs_boxplot([], title="no stable best run"))
            continue
        groups = ["df", "tie", "u"] + (["storage"] if c.storage else []) + (["sources"] if c.sources else [])
        what = ", ".join(["Δf", "tie-line flows", "AGC signals u"] + (["storage power"] if c.storage else [])
                         + (["renewable power"] if c.sources else []))
        add(fid, f"Response of the best {cf[c.key]['label']}",
            f"{what} of the best run (ITAE {cf[c.key]['best']['objective']:.4g}), "
            f"{'step load' if c.scenario.value == 'step' else 'wind and solar on top of the step load'}; line "
            "style: area or line.",
            pl.response_plot(tr[c.key], labels=[""], colors=[COLORS[c.key]], groups=groups,
                             title=cf[c.key]["label"]))
    return figs.save()


def _document(doc: Document, R: dict, S: dict, figs: dict[str, FigureRef]) -> None:
    cf = R["configurations"]
    info = R["run_info"]
    opening(doc, R, f"Every configuration was tuned by {tuning_text(S)}, objective ITAE = "
                    f"{S['objective_definition']} over {S['horizon_s']:g} s (RK4, dt = {S['dt_s']:g} s).")
    doc.p("Every statement below is computed from this study's numbers (agclab/catalogue/findings.py); a claim "
          f"'A beats B' holds when the Mann-Whitney U test of the runs' final ITAE, Holm-corrected over all "
          f"{len(R['comparisons'])} rank tests, is significant at alpha = {S['alpha']:g} and A's runs tend to end "
          "lower.")

    fig = placer(doc, figs)
    def row(f):
        fid = f.get("figure")
        c = R["comparisons"][f["id"]]
        return [c["median_a"], c["median_b"], c["p_holm"], c.get("note") or "", c["a12"],
                Link(_LINK_TEXT.get(fid, fid), fid) if fid in figs else None]

    findings_section(doc, R["findings"], row=row, overview=R["overview"],
                     columns=["verdict", "median A", "median B", "p (Holm)", "note", "P(A < B)",
                              "the figure that decides it"],
                     title=lambda held, shown: f"The claims on agclab's seed plant: {held} of {len(shown)} hold",
                     note="A is the configuration the claim names first, B the second; medians of the final ITAE "
                          "over the runs; P(A < B): Vargha-Delaney's A12. The paragraphs below give the numbers.")

    doc.h(1, "The tuned configurations")
    rows = []
    for c in CONFIGS:
        s = cf[c.key]["summary"]
        rows.append([cf[c.key]["label"], c.scenario.label, len(cf[c.key]["names"]), s["n"], s["n_finite"], s["best"],
                     s["median"], s["q25"], s["q75"], s["iqr"], s["worst"], s["mean"], s["std"],
                     cf[c.key]["evaluations"], info["stage_wall_s"]["tuning"].get(c.key)])
    doc.table(Table("statistics", "Final ITAE over the independent runs",
                    ["configuration", "scenario", "parameters", "runs", "stable runs", "best", "median", "Q25",
                     "Q75", "IQR", "worst", "mean", "std", "evaluations", "tuning wall time (s)"], rows,
                    "IQR = Q75 - Q25 (linear interpolation); std: sample standard deviation; mean and std are empty "
                    "when a run found no stable candidate (ITAE inf, ranked last). The ITAE under wind and solar "
                    "includes the fluctuations, so compare it only with the other wind and solar configuration."))
    fig("runs_controllers")
    fig("runs_storage")
    rows = []
    for cid, c in R["comparisons"].items():
        rows.append([cid, c["a"], c["b"], c["median_a"], c["median_b"], c["u"], c["p_value"], c["p_holm"],
                     c.get("note") or "", c["a12"], c["magnitude"], {"a": "A", "b": "B", None: "neither"}[c["better"]]])
    doc.table(Table("rank_tests", "Rank tests: two-sided Mann-Whitney U on the final ITAE of the runs",
                    ["test", "A", "B", "median A", "median B", "U", "p", "p (Holm)", "note", "P(A < B)",
                     "effect", "better"], rows,
                    f"Holm's step-down correction over the {len(rows)} tests; 'better' where the corrected p is below "
                    f"alpha = {S['alpha']:g}. P(A < B): Vargha-Delaney's A12, the probability that a run of A ends "
                    "lower than a run of B (magnitude on |A12 - 0.5|: < 0.06 negligible, < 0.14 small, < 0.21 "
                    "medium, else large)."))
    fig("convergence_controllers")
    fig("convergence_storage")

    doc.h(1, "Responses of the best runs")
    doc.p("Each configuration's best run simulated again over the horizon: the paper's step load "
          f"({', '.join(f'{v:g}' for v in S['step_load_pu'])} pu in areas 1-3 at t = 0) and, for the wind and "
          f"solar configurations, {S['scenarios']['res']}.")
    rows = []
    for c in CONFIGS:
        r = cf[c.key].get("response") or {}
        ob = r.get("objectives") or {}
        pk = r.get("peaks") or {}
        m = r.get("metrics") or {}
        st = [(m.get(s) or {}).get("settling_time") for s in ("df1", "df2", "df3")]
        st = [v for v in st if v is not None]
        rows.append([cf[c.key]["label"], r.get("stable", False), ob.get("itae"), ob.get("iae"), ob.get("ise"),
                     pk.get("abs_df_hz"), pk.get("abs_tie_pu"), pk.get("abs_u_pu"),
                     max(st) if len(st) == 3 else None, r.get("final_abs_df_max")])
    doc.table(Table("responses", "The best run of each configuration",
                    ["configuration", "stable", "ITAE", "IAE", "ISE", "max |Δf| (Hz)", "max |ΔP tie| (pu)",
                     "max |u| (pu)", "settling time Δf1-3 (s)", "max |Δf| last 5 s (Hz)"], rows,
                    "Settling time: the latest of Δf1-3 into the band of 2 % of max|y| (spec section 6)."))
    rows = []
    for c in CONFIGS:
        r = cf[c.key].get("response") or {}
        for name, v in (r.get("storage") or {}).items():
            rows.append([cf[c.key]["label"], name, cf[c.key]["best"]["params"].get(f"{name}.K"),
                         cf[c.key]["best"]["params"].get(f"{name}.T"), v["peak_abs_p_pu"], v["pmax_pu"],
                         v["at_limit_s"], v["energy_pu_s"]])
    if not rows:
        rows.append(["(no stable configuration with storage)", None, None, None, None, None, None, None])
    doc.table(Table("storage", "The RFBs of the best runs",
                    ["configuration", "device", "K (pu/Hz)", "T (s)", "max |P| (pu)", "limit (pu)",
                     "time at the limit (s)", "net energy (pu s)"], rows,
                    "P > 0: the device delivers power to its area (discharges). Net energy: integral of P over the "
                    "horizon."))
    fig("df1_controllers")
    fig("df1_storage")
    for c in CONFIGS:
        fig(f"response_{c.key}")

    doc.h(1, "Tuned parameters")
    rows = []
    for c in CONFIGS:
        x = cf[c.key]
        for n, lo, hi in zip(x["names"], x["bounds"]["lower"], x["bounds"]["upper"]):
            v = x["best"]["params"].get(n)
            on = v is not None and (abs(v - lo) <= 0.01 * (hi - lo) or abs(v - hi) <= 0.01 * (hi - lo))
            rows.append([x["label"], n, v, lo, hi, on])
    on = sum(1 for r in rows if r[-1])
    doc.table(Table("best_params", "The best run's parameters of every configuration",
                    ["configuration", "parameter", "value", "lower bound", "upper bound", "within 1 % of a bound"],
                    rows, f"{on} of {len(rows)} tuned parameters sit within 1 % of a bound. FOPID's lam and mu, TID's "
                          "n: fractional orders; ipfc*.T in s; rfb*.K in pu/Hz, rfb*.T in s."))

    doc.h(1, "Every run")
    rows = []
    for c in CONFIGS:
        for r in cf[c.key]["runs"]:
            rows.append([cf[c.key]["label"], r["run"], r["seed"], r["objective"], r["evaluations"], r["generations"],
                         r["wall_s"]])
    doc.table(Table("runs", "The final ITAE of every run", ["configuration", "run", "seed", "ITAE", "evaluations",
                                                             "generations", "wall time (s)"], rows,
                    "Empty ITAE: the run found no stable candidate. Each run's best parameters are in "
                    "runs/<configuration>/runs.jsonl."))

    doc.h(1, "Settings and reproducibility")
    rows = [["runs per configuration", S["runs"]], ["population NP", S["pop_size"]],
            ["generations", S["generations"]],
            ["DE", f"{S['de']['strategy']}, F = {S['de']['F']}, CR = {S['de']['CR']}"],
            ["objective", f"ITAE = {S['objective_definition']}"], ["study seed", S["seed"]],
            ["horizon (s)", S["horizon_s"]], ["step dt (s)", S["dt_s"]], ["alpha (after Holm)", S["alpha"]],
            ["step scenario", S["scenarios"]["step"]], ["wind and solar scenario", S["scenarios"]["res"]],
            ["settling band", S["settling_band"]], ["wall time (s)", info["wall_s"]],
            ["workers", info.get("workers") if info.get("dask") is None else f"dask {info['dask']}"],
            ["agclab", R["agclab_version"]],
            ["environment", ", ".join(f"{k} {v}" for k, v in R["environment"].items())]]
    for c in CONFIGS:
        x = cf[c.key]
        rows.append([f"{x['label']}: plant", f"built-in study {x['study']}; storage "
                     f"{', '.join(x['storage']) or 'none'}; sources {', '.join(x['sources']) or 'none'}; "
                     f"{x['n_states']} states; {len(x['names'])} tuned parameters; configuration seed {x['seed']}"])
    doc.table(Table("settings", "Settings of this study", ["setting", "value"], rows))
    doc.p("Everything machine-readable is in `results.json` (schema: docs/catalogue-study.md) and `tables/*.csv`; "
          "each configuration's runs are in `runs/<configuration>/runs.jsonl` (resumable with `--resume`).")
    doc.code(info["command"])


def build_report(data, out: str | Path | None = None) -> dict:
    """Write figures, tables, report.md, report.html and results.json into ``out``
    (default the study's ``--out``); returns the results document."""
    return write_study_report(data, out, _figures_quiet, _document,
                              title="agclab catalogue-study: PID, FPID, FOPID, TID and RFB with IPFC on the "
                                    "seed plant")


def _figures_quiet(data, root: Path, formats) -> dict:
    with np.errstate(over="ignore"):  # log axes over huge first-generation values
        return _figures(data, root, formats)
