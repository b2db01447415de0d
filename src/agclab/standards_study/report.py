"""The report of the standards study: figures, tables (CSV), report.md, report.html and
results.json (written by :func:`agclab.studies.report.write_study_report`, as the other
studies' reports)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from agclab.report import Document, FigureRef, Link, Table
from agclab.studies.report import (findings_section, opening, tuning_text,
                                   write_study_report)
from agclab.standards_study.configs import CONFIGS, ts_key

__all__ = ["build_report", "figure_ids", "TABLE_IDS", "COLORS"]

#: One colour per controller (tab10); with IPFC the same colour, dashed.
COLORS = {"i": "#1f77b4", "pi": "#ff7f0e", "pid": "#2ca02c", "fpid": "#d62728"}
#: Tables every report has.
TABLE_IDS = ("claims", "rankings", "scores", "tuning", "best_params", "settings")


def figure_ids(agc_periods) -> tuple[str, ...]:
    """The figures of a report over ``agc_periods`` (s)."""
    return tuple(f"{f}_{ts_key(ts)}" for ts in agc_periods for f in ("cf_minute", "baal", "l10"))


def _style(key: str) -> dict:
    c = next(c for c in CONFIGS if c.key == key)
    return {"color": COLORS[c.controller], "ls": "--" if c.ipfc else "-", "marker": "s" if c.ipfc else "o"}


def _figures(data, root: Path, formats) -> dict[str, FigureRef]:
    from agclab import plotting as pl

    R = data.results
    S = R["settings"]
    names = R["configurations"]
    figs = pl.FigureSet(root, formats)  # saved together at the end, on two cores
    add = figs.add

    for ts in S["agc_periods_s"]:
        tk = ts_key(ts)
        per = R["scores"][tk]
        panels, missing = [], {}
        for tuned, what in (("itae_tuned", "ITAE-tuned on the step (the paper's gains)"),
                            ("cps1_tuned", "CPS1-tuned on the hour")):
            curves = []
            for c in CONFIGS:
                b = per[c.key][tuned]["best"]
                if b.get("series"):
                    st = _style(c.key)
                    curves.append({"y": b["series"]["cf_minute"], "label": f"{c.label} ({b['series']['area']})",
                                   "color": st["color"], "ls": st["ls"]})
                else:
                    missing.setdefault(tuned, []).append(c.label)
            panels.append({"title": what, "curves": curves})
        miss = "; ".join(f"{'ITAE' if k == 'itae_tuned' else 'CPS1'}-tuned: {', '.join(v)}" for k, v in missing.items())
        add(f"cf_minute_{tk}", f"Per-minute compliance factor at T_s = {ts:g} s",
            "CF_minute / ε1² of each configuration's best, in its worst area (named in the legend), per clock "
            f"minute of the regulation run (ε1 = {S['epsilon1_hz']:g} Hz). CPS1 = (2 - mean) x 100 %: the "
            "dotted line (1) is the mean at which CPS1 is 100 %; above 0 the area's ACE aggravates the frequency "
            "error. Dashed: with IPFC." + (f" Not drawn (diverged): {miss}." if miss else ""),
            pl.minute_series_plot(panels, ylabel="CF_minute / ε1²", hline=1.0,
                                  title=f"Per-minute CF, T_s = {ts:g} s"))

        # ACE vs BAAL: the ITAE ranking's first, ITAE-tuned and CPS1-tuned, and the CPS1 ranking's first
        rk = R["rankings"]
        shown = []
        top_i = rk["itae_order"][0]
        top_c = rk[tk]["cps1_tuned"]["order"][0]
        for key, tuned in ((top_i, "itae_tuned"), (top_i, "cps1_tuned"), (top_c, "cps1_tuned")):
            if (key, tuned) not in shown:
                shown.append((key, tuned))
        bpanels, skipped = [], []
        for key, tuned in shown:
            b = per[key][tuned]["best"]
            lab = f"{names[key]['label']}, {'ITAE' if tuned == 'itae_tuned' else 'CPS1'}-tuned"
            if not b.get("series"):
                skipped.append(lab)
                continue
            s = b["series"]
            bpanels.append({"title": f"{lab} ({s['area']}, BAAL: {'compliant' if b['baal_compliant'] else 'not compliant'})",
                            "color": _style(key)["color"], "ace": s["ace_minute_mw"], "low": s["baal_low_mw"],
                            "high": s["baal_high_mw"]})
        add(f"baal_{tk}", f"Clock-minute ACE against BAAL at T_s = {ts:g} s",
            "Clock-minute average ACE (MW) of the worst area against BAAL_low (dashed, exists while frequency is "
            "low) and BAAL_high (dash-dot, while it is high), BAL-001-2 Attachment 2; a minute beyond counts, more "
            "than 30 in a row is a violation. Panels: the best configuration by ITAE, ITAE-tuned and CPS1-tuned, "
            "and the best by CPS1 after CPS1 tuning; the y axis is linear within the ACE's range, logarithmic beyond."
            + (f" Not drawn (diverged): {', '.join(skipped)}." if skipped else ""),
            pl.baal_plot(bpanels, title=f"ACE vs BAAL, T_s = {ts:g} s"))

        groups, l10 = [], None
        for c in CONFIGS:
            for tuned in ("itae_tuned", "cps1_tuned"):
                b = per[c.key][tuned]["best"]
                if b.get("series") and b["series"]["ace_10min_mw"]:
                    l10 = b["series"]["l10_mw"]
                    groups.append({"label": f"{c.label}, {'ITAE' if tuned == 'itae_tuned' else 'CPS1'}",
                                   "color": COLORS[c.controller],
                                   "marker": {("itae_tuned", False): "o", ("itae_tuned", True): "s",
                                              ("cps1_tuned", False): "x", ("cps1_tuned", True): "+"}[(tuned, c.ipfc)],
                                   "values": [abs(v) for v in b["series"]["ace_10min_mw"]]})
        cap = ("|clock-ten-minute average ACE| (MW) of the worst area of each best (o / s: ITAE-tuned without / with IPFC, "
               "x / +: CPS1-tuned) "
               f"against L10 (CPS2's limit, BAL-001-1 R2) with ε10 = {S['epsilon10_hz']:g} Hz"
               + (" (assumed: agclab has no NERC ε10 built in; --epsilon10 sets it)" if S["epsilon10_assumed"] else "")
               + "; CPS2 is the share of periods within it.")
        if l10 is None:
            cap += " No period to draw: the horizon has no complete ten minutes, or every loop diverged."
            l10 = max(S["l10_mw"].values())
        add(f"l10_{tk}", f"10-minute average ACE against L10 at T_s = {ts:g} s", cap,
            pl.l10_plot(groups, l10=l10, title=f"|10-minute ACE| vs L10, T_s = {ts:g} s"))
    return figs.save()


def _document(doc: Document, R: dict, S: dict, figs: dict[str, FigureRef]) -> None:
    info = R["run_info"]
    names = R["configurations"]
    opening(doc, R, "On the seed plant (three reheat-thermal areas, Feleke et al. 2023), I, PI, PID "
          f"and FPID, each without and with the IPFC, were tuned for ITAE on the paper's step "
          f"({S['step_horizon_s']:g} s, continuous AGC) by {tuning_text(S)}. "
          "Each run's best was then simulated on a "
          f"seeded regulation disturbance ({S['regulation']}, load seed {S['load_seed']}, {S['horizon_s']:g} s) "
          f"with the AGC sampled every T_s = {', '.join(f'{v:g}' for v in S['agc_periods_s'])} s and scored by "
          "NERC BAL-001: CPS1 (the worst area decides), CPS2 against L10, BAAL. Then each configuration was tuned "
          "for CPS1 on that run at each T_s (the same DE budget) and scored the same way.")
    doc.p(f"**What the scores mean.** CPS1 is defined on a rolling 12-month window and CPS2 on a calendar month; "
          f"a {S['horizon_s']:g} s run gives the same formulas over {int(S['horizon_s'] // 60)} clock minutes, i.e. "
          "the score the area would have if the whole window behaved like this run (docs/standards.md, "
          "docs/sampled-agc.md). One seeded disturbance decides it, so a ranking by CPS1 is a ranking on that "
          f"hour; every best is also scored on a second, held-out run (load seed {S['held_out_load_seed']}), which "
          "no tuning saw. The CPS1-tuned gains are scored in-sample (on the run they were tuned on). "
          f"ε1 = {S['epsilon1_hz']:g} Hz ({S['interconnection']}); ε10 = {S['epsilon10_hz']:g} Hz"
          + (" is an assumed value (the worked example of docs/standards.md), not a NERC-published one" if
             S["epsilon10_assumed"] else "") + ".")

    findings_section(doc, R["findings"], columns=["verdict", "criterion", "figure"], verdict=lambda f: f["verdict"],
                     row=lambda f: [f["criterion"], Link(f["figure"], f["figure"]) if f.get("figure") in figs else None],
                     title=lambda held, shown: (f"The claims: {held} of {len(shown)} hold, "
                                                f"{sum(1 for f in shown if f['holds'] is None)} could not be checked"),
                     note="'too few runs': the rank test needs at least 5 runs a side; 'undecided': too few "
                          "configurations have a score (a diverged loop has none). The paragraphs below give the "
                          "numbers.")

    doc.h(1, "Rankings")
    rk = R["rankings"]
    rows = []
    for ts in S["agc_periods_s"]:
        tk = ts_key(ts)
        for tuned, what in (("itae_tuned", "ITAE-tuned"), ("cps1_tuned", "CPS1-tuned")):
            d = rk[tk][tuned]
            rows.append([f"{ts:g}", what, " > ".join(names[k]["label"] for k in rk["itae_order"]),
                         " > ".join(names[k]["label"] + ("" if d["cps1"][k] is not None else " (diverged)")
                                    for k in d["order"]), d["scored"], d["tau"], d["p_value"]])
    doc.table(Table("rankings", "The ITAE ranking against the CPS1 rankings",
                    ["T_s (s)", "gains", "ITAE ranking (step)", "CPS1 ranking (regulation run)", "scored",
                     "Kendall tau-b", "p (one-sided)"], rows,
                    "Kendall's tau-b of the two orders (1: the same, -1: reversed; a diverged loop ranks last, tied "
                    "with the other diverged ones); p: one-sided for a positive association."))

    doc.h(1, "Scores")
    rows = []
    for ts in S["agc_periods_s"]:
        tk = ts_key(ts)
        for c in CONFIGS:
            for tuned, what in (("itae_tuned", "ITAE"), ("cps1_tuned", "CPS1")):
                b = R["scores"][tk][c.key][tuned]["best"]
                a = b.get("areas") or {}
                rows.append([f"{ts:g}", c.label, what, b["run"], "diverged" if b["diverged"] else b["verdict"],
                             b["cps1_min"], b["worst_area"],
                             *[(a.get(n) or {}).get("cps1") for n in ("area1", "area2", "area3")],
                             b["cps2_min"], b["baal_compliant"],
                             max(((a.get(n) or {}).get("baal_longest_minutes") or 0) for n in a) if a else None,
                             b["held_out"]["cps1_min"]])
    doc.table(Table("scores", "NERC scores of each configuration's best on the regulation run",
                    ["T_s (s)", "configuration", "tuned for", "run", "loop verdict", "CPS1 worst area (%)",
                     "worst area", "CPS1 area1 (%)", "CPS1 area2 (%)", "CPS1 area3 (%)", "CPS2 worst (%)",
                     "BAAL compliant", "longest run beyond BAAL (min)", "CPS1 held-out run (%)"], rows,
                    "Best: the ITAE-tuned configuration's lowest-ITAE run, the CPS1-tuned one's highest-CPS1 run. "
                    "Verdict: agclab.verdict's (a sampled loop's from its free response after the run: 'settled' is "
                    "stable; 'diverged': no score). CPS2 empty: no complete ten-minute period."))
    for ts in S["agc_periods_s"]:
        tk = ts_key(ts)
        for fid in (f"cf_minute_{tk}", f"baal_{tk}", f"l10_{tk}"):
            if fid in figs:
                doc.figure(figs[fid])

    doc.h(1, "The tunings")
    rows = []
    for c in CONFIGS:
        d = R["itae_tuning"][c.key]
        s = d["summary"]
        rows.append([c.label, "ITAE, step, continuous", len(d["names"]), s["n"], s["n_finite"], s["best"],
                     s["median"], s["worst"], d["evaluations"], d["wall_s"]])
    for ts in S["agc_periods_s"]:
        tk = ts_key(ts)
        for c in CONFIGS:
            d = R["cps1_tuning"][tk][c.key]
            s = d["summary"]
            neg = lambda v: None if v is None else -v  # noqa: E731
            rows.append([c.label, f"CPS1 (%), regulation, T_s = {ts:g} s", len(d["names"]), s["n"], s["n_finite"],
                         neg(s["best"]), neg(s["median"]), neg(s["worst"]), d["evaluations"], d["wall_s"]])
    doc.table(Table("tuning", "The tunings: final objective of the runs",
                    ["configuration", "objective", "parameters", "runs", "stable runs", "best", "median", "worst",
                     "evaluations", "tuning time (s)"], rows,
                    "ITAE lower is better; CPS1 (%) higher is better (tuned as -CPS1). A run whose best is not "
                    "stable by the loop's verdict counts as no result."))
    rows = []
    for c in CONFIGS:
        for phase, d in [("ITAE", R["itae_tuning"][c.key])] + [
                (f"CPS1, T_s = {ts:g} s", R["cps1_tuning"][ts_key(ts)][c.key]) for ts in S["agc_periods_s"]]:
            rows.append([c.label, phase, ", ".join(f"{n} = {d['best']['params'][n]:.4g}" for n in d["names"])])
    doc.table(Table("best_params", "The best run's tuned parameters", ["configuration", "tuning", "parameters"], rows,
                    "Untuned gains are 0 (I: KP = KD = 0; PI: KD = 0); without IPFC its ka = kb = 0."))

    doc.h(1, "Settings and reproducibility")
    rows = [["runs / NP / generations", f"{S['runs']} / {S['pop_size']} / {S['generations']}"],
            ["DE", f"{S['de']['strategy']}, F = {S['de']['F']}, CR = {S['de']['CR']}"],
            ["study seed", S["seed"]], ["step dt (s)", S["dt_s"]], ["ITAE", S["itae_definition"]],
            ["regulation run", f"{S['regulation']}, {S['horizon_s']:g} s, load seed {S['load_seed']} "
                               f"(held out: {S['held_out_load_seed']})"],
            ["AGC cycles T_s (s)", ", ".join(f"{v:g}" for v in S["agc_periods_s"])],
            ["record", S["record"]], ["CPS1", S["cps1_definition"]],
            ["ε1, ε10 (Hz)", f"{S['epsilon1_hz']:g}, {S['epsilon10_hz']:g}"],
            ["B_s (MW/0.1 Hz)", S["b_s_mw_per_01hz"]], ["structures", S["structures"]],
            ["alpha", S["alpha"]], ["wall time (s)", info["wall_s"]],
            ["environment", ", ".join(f"{k} {v}" for k, v in R["environment"].items())]]
    doc.table(Table("settings", "Settings of this study", ["setting", "value"], rows))
    doc.p("Everything machine-readable is in `results.json` (docs/standards-study.md) and `tables/*.csv`; each "
          "tuning's runs are in `runs/<tuning>/runs.jsonl` (resumable with `--resume`).")
    doc.code(info["command"])


def build_report(data, out: str | Path | None = None) -> dict[str, Any]:
    """Write figures, tables, report.md, report.html and results.json into ``out``
    (default the study's ``--out``); returns the results document."""
    return write_study_report(data, out, _figures, _document,
                              title="agclab standards-study: does the ITAE ranking survive NERC's scores under "
                                    "a sampled AGC?")
