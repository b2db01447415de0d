"""Build the report of a study: figures, tables (CSV), report.md, report.html, results.json."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agclab.report import Document, FigureRef, Link, Table
from agclab.reproduce.study import CONFIGS, LOAD_KEYS, MAIN_KEYS, OBJECTIVE_KEYS
from agclab.studies.kit import StudyData
from agclab.studies.report import (  # noqa: F401 - SPEC_FILE, spec_text: names of this module too
    SPEC_FILE,
    budget_text,
    de_text,
    findings_section,
    placer,
    spec_text,
    wall_text,
    write_study_report,
)

__all__ = ["build_report", "FIGURE_IDS", "TABLE_IDS"]

SIGNALS = ("df1", "df2", "df3", "ace1", "ace2", "ace3", "P12", "P23", "P13")
PAPER_SIGNALS = ("df1", "df2", "df3", "ace1", "ace2", "ace3")

#: Figures every report has (the paper's figure numbers in the names).
FIGURE_IDS = (
    "fig05_df1", "fig06_df2", "fig07_df3", "fig08_ace1", "fig09_ace2", "fig10_ace3",
    "fig11_convergence", "fig11b_runs",
    "fig12_settling_time", "fig13_undershoot", "fig14_overshoot",
    "fig15_random_loads", "fig16_random_df",
    "fig17_case1_df", "fig18_case1_tie", "fig19_case1_ace",
    "fig20_case2_df", "fig21_case2_tie", "fig22_case2_ace",
    "fig23_case3_df", "fig24_case3_tie", "fig25_case3_ace",
    "figA_objectives_df1", "figB_paper_gains_df1", "figC_no_control",
)
#: Tables every report has.
TABLE_IDS = (
    "claims", "table16_itae", "run_statistics", "comparisons",
    "table06_fpid_gains", "table07_ipfc_with_fpid", "table08_i_gains", "table09_ipfc_with_i",
    "table10_pi_gains", "table11_ipfc_with_pi", "pid_gains",
    "table12_de_fpid_ipfc", "table13_de_i_ipfc", "table14_de_pi_ipfc", "table15_pso_pid_ipfc",
    "table01_itae", "table02_iae", "table03_itse", "table04_ise", "objective_cross",
    "paper_gains", "random_settling", "random_itae", "no_control_itae", "settings",
)

_PAPER_TR = {"de-fpid": "table12_de_fpid_ipfc", "de-i": "table13_de_i_ipfc", "de-pi": "table14_de_pi_ipfc",
             "pso-pid": "table15_pso_pid_ipfc"}
_PAPER_OBJ = {"itae": "table1_itae_de_fpid_ipfc", "iae": "table2_iae_de_fpid_ipfc",
              "itse": "table3_itse_de_fpid_ipfc", "ise": "table4_ise_de_fpid_ipfc"}
_T16 = {"de-fpid": "DE + FPID + IPFC", "de-pi": "DE + PI + IPFC", "de-i": "DE + I + IPFC",
        "pso-pid": "PSO + PID + IPFC"}
_T16_LOADS = {"random": "Random load change in all areas", "case1": "Case 1", "case2": "Case 2", "case3": "Case 3"}
_PAPER_SETTLE = {"random": "all_areas_fig16", "case1": "case1_fig17_19", "case2": "case2_fig20_22",
                 "case3": "case3_fig23_25"}


def _color(key: str) -> str:
    from agclab.plotting import color_for

    return color_for(key)


# --------------------------------------------------------------------------- tables


def _time_response_table(tid: str, title: str, rec: dict | None, paper: dict | None) -> Table:
    cols = ["signal", "settling time (s)", "settling time (s) (paper)", "undershoot", "undershoot (paper)",
            "overshoot", "overshoot (paper)"]
    rows = []
    m = (rec or {}).get("metrics") or {}
    for s in SIGNALS:
        a = m.get(s) or {}
        pv = (paper or {}).get(s)
        rows.append([s, a.get("settling_time"), pv[0] if pv else None, a.get("undershoot"),
                     pv[1] if pv else None, a.get("overshoot"), pv[2] if pv else None])
    unit = "df in Hz, ACE and tie flows in pu; settling band 2 % of max|y|"
    note = unit if (rec or {}).get("stable", False) else "unstable: no metrics. " + unit
    if paper and paper.get("note"):
        note += f". Paper: {paper['note']}"
    return Table(tid, title, cols, rows, note)


def _gains_table(tid: str, title: str, params: dict, paper: dict, names: list[str]) -> Table:
    rows = [[n, params.get(n), paper.get(n)] for n in names]
    return Table(tid, title, ["parameter", "agclab", "value (paper)"], rows)


def _paper_gain_names(rep, controller) -> dict:
    from agclab.reproduce.study import _paper_params

    c, i = _paper_params(rep, controller)
    return {**c, **i}


# --------------------------------------------------------------------------- figures


def _figures(data: StudyData, root: Path, formats) -> dict[str, FigureRef]:
    from agclab import plotting as pl

    R = data.results
    cf = R["configurations"]
    tr = data.traces
    figs = pl.FigureSet(root, formats)  # saved together at the end, on two cores
    add = figs.add
    present = [k for k in MAIN_KEYS if k in tr]

    # Figures 5-10: step responses of the four tuned controllers
    sig_fig = [("fig05_df1", "df1"), ("fig06_df2", "df2"), ("fig07_df3", "df3"), ("fig08_ace1", "ace1"),
               ("fig09_ace2", "ace2"), ("fig10_ace3", "ace3")]
    t = next(iter(tr.values())).t
    for fid, s in sig_fig:
        curves = [{"y": tr[k][s][:, 0], "label": cf[k]["label"], "color": _color(k)} for k in present]
        fig = pl.overlay_plot(t, curves, ylabel=pl.signal_label(s),
                              title=f"{pl.signal_label(s).split(' (')[0]} after the step load 0.1/0.01/0.2 pu")
        n = int(fid[3:5])
        add(fid, f"Figure {n}: {pl.signal_label(s)} of the tuned controllers",
            "Best run of each configuration; inset: first 10 s. Paper: its Figure " + str(n) + ".", fig)

    # Figure 11: convergence
    series = []
    for k in list(MAIN_KEYS) + ["de-pid"]:
        cv = cf[k]["convergence"]
        series.append({"label": cf[k]["label"], "color": _color(k), "generations": cv["generations"],
                       "median": [np.nan if v is None else v for v in cv["median"]],
                       "lo": [np.nan if v is None else v for v in cv["min"]],
                       "hi": [np.nan if v is None else v for v in cv["max"]],
                       "q25": [np.nan if v is None else v for v in cv["q25"]],
                       "q75": [np.nan if v is None else v for v in cv["q75"]]})
    add("fig11_convergence", "Figure 11: convergence (best-so-far ITAE against generation)",
        f"Median over {R['settings']['runs']} runs, light band min-max, dark band interquartile range.",
        pl.convergence_plot(series))
    samples = [{"label": cf[k]["label"].replace(" + IPFC", ""), "color": _color(k),
                "values": [np.inf if r["objective"] is None else r["objective"] for r in cf[k]["runs"]]}
               for k in list(MAIN_KEYS) + ["de-pid"]]
    add("fig11b_runs", "Final ITAE of every run", "One point per independent run (unstable runs left out).",
        pl.runs_boxplot(samples))

    # Figures 12-14: metrics bars
    rep = R["paper_reported"]["time_response"]
    for fid, mname, j, ylabel in (("fig12_settling_time", "settling_time", 0, "settling time (s)"),
                                  ("fig13_undershoot", "undershoot", 1, "undershoot (Hz for Δf, pu otherwise)"),
                                  ("fig14_overshoot", "overshoot", 2, "overshoot (Hz for Δf, pu otherwise)")):
        bars = []
        for k in MAIN_KEYS:
            m = (cf[k].get("step") or {}).get("metrics") or {}
            vals = [(m.get(s) or {}).get(mname) for s in SIGNALS]
            ptab = rep[_PAPER_TR[k]]
            paper = [ptab[s][j] if s in ptab else None for s in SIGNALS]
            bars.append({"label": cf[k]["label"], "color": _color(k),
                         "values": [np.nan if v is None else v for v in vals], "paper": paper})
        n = int(fid[3:5])
        add(fid, f"Figure {n}: {mname.replace('_', ' ')} per signal and controller",
            "Bars: agclab; black ticks: the paper's Tables 12-15 (df and ACE only).",
            pl.metric_bars(SIGNALS, bars, ylabel=ylabel))

    # Figures 15-25: random loads with the DE-tuned FPID + IPFC
    ld = R["loads"]
    if "random:de-fpid" in tr:
        tt = tr["random:de-fpid"].t
        scen = [{"label": ld[k]["label"], "load": tr[f"{k}:de-fpid"].load_signal()} for k in LOAD_KEYS]
        add("fig15_random_loads", "Figure 15: the random load patterns", "Levels held 5 s, drawn uniformly "
            "(spec section 7); seeded.", pl.load_patterns_plot(tt, scen))
        rps = R["paper_reported"]["random_load_settling_times_s"]
        todo = [("fig16_random_df", "random", ("df1", "df2", "df3"), 16)]
        n = 17
        for case in ("case1", "case2", "case3"):
            for grp, sigs in (("df", ("df1", "df2", "df3")), ("tie", ("P12", "P23", "P13")),
                              ("ace", ("ace1", "ace2", "ace3"))):
                todo.append((f"fig{n}_{case}_{grp}", case, sigs, n))
                n += 1
        for fid, case, sigs, num in todo:
            trl = tr[f"{case}:de-fpid"]
            m = ld[case]["controllers"]["de-fpid"].get("metrics") or {}
            settle = {s: (m.get(s) or {}).get("settling_time") for s in sigs}
            L = trl.load_signal()
            varying = {f"ΔPL{i + 1}": L[:, i] for i in range(L.shape[1]) if np.ptp(L[:, i]) > 0}
            fig = pl.scenario_plot(trl.t, {s: trl[s][:, 0] for s in sigs}, color=_color("de-fpid"),
                                   label="DE + FPID + IPFC", settling=settle,
                                   paper_settling=rps[_PAPER_SETTLE[case]], title=ld[case]["label"],
                                   load=varying if case != "random" else None)
            add(fid, f"Figure {num}: {', '.join(pl.signal_label(s).split(' (')[0] for s in sigs)} under "
                f"{ld[case]['name']}", "Vertical lines: measured settling times (2 % band).", fig)

    # extra: objectives, paper gains, no control
    curves = [{"y": tr[OBJECTIVE_KEYS[o]]["df1"][:, 0], "label": f"FPID + IPFC tuned by {o.upper()}",
               "color": pl.OBJECTIVE_COLORS[o]} for o in OBJECTIVE_KEYS if OBJECTIVE_KEYS[o] in tr]
    if curves:
        add("figA_objectives_df1", "Δf1 of FPID + IPFC tuned under each objective",
            "The paper's Tables 1-4 compare these four tunings.",
            pl.overlay_plot(t, curves, ylabel=pl.signal_label("df1")))
    pg = R["paper_gains"]
    curves = []
    if "de-fpid" in tr:
        curves.append({"y": tr["de-fpid"]["df1"][:, 0], "label": "agclab DE + FPID + IPFC", "color": _color("de-fpid")})
    skipped = []
    for ctrl, key in (("fpid", "de-fpid"), ("pi", "de-pi"), ("i", "de-i")):
        for facts in (True, False):
            rec = pg[ctrl]["with_ipfc" if facts else "without_ipfc"]
            name = f"paper's {ctrl.upper()} gains{' + IPFC' if facts else ', no IPFC'}"
            if rec["stable"]:
                curves.append({"y": tr[f"paper-{ctrl}{'' if facts else '-noipfc'}"]["df1"][:, 0], "label": name,
                               "color": _color(key), "ls": "--" if facts else ":"})
            else:
                skipped.append(name)
    add("figB_paper_gains_df1", "Δf1 with the paper's published gains on agclab's model",
        "Dashed: the paper's gains with their IPFC sets; dotted: without IPFC. " +
        (f"Not drawn (diverge): {', '.join(skipped)}." if skipped else ""),
        pl.overlay_plot(t, curves, ylabel=pl.signal_label("df1"), inset=False))
    add("figC_no_control", "The loop without secondary control (no IPFC)",
        "Δf settles at -(ΣPL)/(Σβ) = -0.2431 Hz and ACE_i at -PL_i (spec section 1).",
        pl.response_plot(tr["none"], labels=["no control"], colors=[_color("none")]))
    import matplotlib.pyplot as _  # noqa: F401  (figures were built without pyplot; nothing to close)
    return figs.save()


# --------------------------------------------------------------------------- document


def _document(doc: Document, R: dict, S: dict, figs: dict[str, FigureRef]) -> None:
    cf = R["configurations"]
    rep = R["paper_reported"]
    t16 = rep["table16_itae"]
    doc.p(f"Study `{R['study']}`, mode **{R['mode']}**: {budget_text(S)}, study seed {S['seed']}, "
          f"agclab {R['agclab_version']}, structures `{S['structures']}`. " + wall_text(R["run_info"])
          + " The paper's printed values are shown beside agclab's "
          "(columns marked (paper)); they come from a model its text does not fully specify (spec section 8), "
          "so they are qualitative targets, never fitted.")

    fig = placer(doc, figs)
    def row(f):
        fid = f.get("figure")
        return [Link(figs[fid].title.split(":")[0] if figs[fid].title else fid, fid) if fid in figs else None]

    findings_section(doc, R["findings"], row=row, columns=["on agclab's model", "the figure that decides it"],
                     in_table=lambda f: not f["claim"].startswith("(not in the paper)"),
                     title=lambda held, shown: f"The paper's claims on agclab's model: {held} of {len(shown)} hold",
                     note="Each verdict is computed from this study's numbers (findings.py); the paragraphs "
                          "below give the numbers.")

    # --- Table 16 and statistics
    doc.h(1, "Tuned controllers: ITAE, statistics over runs, DE against PSO")
    rows = []
    for k in list(MAIN_KEYS) + ["de-pid"]:
        rows.append([cf[k]["label"], cf[k]["best"]["objective"], t16.get(_T16.get(k, ""), None),
                     "best of the runs, step load"])
    for lk in ("case2", "case1", "random", "case3"):
        r = R["loads"][lk]["controllers"].get("de-fpid") or {}
        rows.append([f"DE + FPID + IPFC, {R['loads'][lk]['name']}", (r.get("objectives") or {}).get("itae"),
                     t16[_T16_LOADS[lk]], R["loads"][lk]["label"]])
    rows.append(["Without controller", (R["no_control"].get("objectives") or {}).get("itae"),
                 t16["Without controller"], "no secondary control, no IPFC; ITAE = int t sum|ACE_i| dt "
                 "(see 'Without secondary control')"])
    doc.table(Table("table16_itae", "Table 16: ITAE of every controller and case", ["configuration", "ITAE",
                    "ITAE (paper)", "note"], rows))
    rows = []
    for c in CONFIGS:
        s = cf[c.key]["summary"]
        rows.append([cf[c.key]["label"], c.objective.upper(), s["n"], s["n_finite"], s["best"], s["median"],
                     s["mean"], s["std"], s["worst"], cf[c.key]["evaluations"]])
    doc.table(Table("run_statistics", "Statistics of the final objective over the independent runs",
                    ["configuration", "objective", "runs", "stable runs", "best", "median", "mean", "std", "worst",
                     "evaluations (summed over runs)"], rows,
                    "std: sample standard deviation; mean/std are empty when a run is unstable (objective inf); "
                    "evaluations: the objective evaluations of all the configuration's runs together."))
    rows = []
    for name, c in R["comparisons"].items():
        rows.append([name, c["a"]["label"], c["b"]["label"], c["a"]["summary"]["median"],
                     c["b"]["summary"]["median"], c["u"], c["p_value"], c["a12"], c["magnitude"],
                     {"a": "A", "b": "B", None: "neither"}[c["better"]]])
    doc.table(Table("comparisons", "Rank tests (Mann-Whitney U, two-sided) on the final ITAE of the runs",
                    ["comparison", "A", "B", "median A", "median B", "U", "p", "P(A < B)", "effect", "better"],
                    rows, "de_vs_pso_pid compares the optimisers on the same structure and budget, which the "
                          "paper does not; P(A < B) is Vargha-Delaney's A."))
    fig("fig11_convergence")
    fig("fig11b_runs")

    # --- gains
    doc.h(1, "Tuned gains (the paper's Tables 6-11)")
    for ctrl, key, (tg, ti), (ng, ni) in (("fpid", "de-fpid", ("table06_fpid_gains", "table07_ipfc_with_fpid"), (6, 7)),
                                          ("i", "de-i", ("table08_i_gains", "table09_ipfc_with_i"), (8, 9)),
                                          ("pi", "de-pi", ("table10_pi_gains", "table11_ipfc_with_pi"), (10, 11))):
        paper = _paper_gain_names(rep, ctrl)
        params = cf[key]["best"]["params"]
        names = list(cf[key]["names"])
        cn = [n for n in names if n.startswith("area")]
        ipn = [n for n in names if n.startswith("ipfc")]
        doc.table(_gains_table(tg, f"Table {ng}: {cf[key]['label']} controller gains", params, paper, cn))
        doc.table(_gains_table(ti, f"Table {ni}: IPFC parameters with {ctrl.upper()} (T in s, ka, kb)", params,
                               paper, ipn))
    rows = []
    for n in cf["pso-pid"]["names"]:
        rows.append([n, cf["pso-pid"]["best"]["params"].get(n), cf["de-pid"]["best"]["params"].get(n)])
    doc.table(Table("pid_gains", "PID + IPFC gains tuned by PSO and by DE (the paper prints none)",
                    ["parameter", "PSO", "DE"], rows))

    # --- step responses
    doc.h(1, "Step responses (the paper's Figures 5-10)")
    doc.p("Step load of 0.1, 0.01 and 0.2 pu in areas 1, 2 and 3 at t = 0 (the paper's Table 5), 50 s, "
          f"RK4 with dt = {S['dt_s']} s.")
    for fid in FIGURE_IDS[:6]:
        fig(fid)

    # --- metrics
    doc.h(1, "Time-response metrics (the paper's Tables 12-15, Figures 12-14)")
    for k, num in (("de-fpid", 12), ("de-i", 13), ("de-pi", 14), ("pso-pid", 15)):
        doc.table(_time_response_table(_PAPER_TR[k], f"Table {num}: {cf[k]['label']}", cf[k].get("step"),
                                       rep["time_response"][_PAPER_TR[k]]))
    for fid in ("fig12_settling_time", "fig13_undershoot", "fig14_overshoot"):
        fig(fid)

    # --- objectives
    doc.h(1, "Objective functions (the paper's Tables 1-4)")
    for o, num in (("itae", 1), ("iae", 2), ("itse", 3), ("ise", 4)):
        k = OBJECTIVE_KEYS[o]
        doc.table(_time_response_table(f"table0{num}_{o}", f"Table {num}: FPID + IPFC tuned by DE under {o.upper()}",
                                       cf[k].get("step"), rep["time_response"][_PAPER_OBJ[o]]))
    rows = []
    from agclab.reproduce.findings import _mean_settling

    for o, k in OBJECTIVE_KEYS.items():
        ob = (cf[k].get("step") or {}).get("objectives") or {}
        rows.append([f"tuned by {o.upper()}", ob.get("itae"), ob.get("iae"), ob.get("itse"), ob.get("ise"),
                     _mean_settling(cf[k].get("step"))])
    doc.table(Table("objective_cross", "Each tuned FPID + IPFC evaluated under every objective",
                    ["tuning", "ITAE", "IAE", "ITSE", "ISE", "mean settling time df/ACE (s)"], rows))
    fig("figA_objectives_df1")

    # --- paper gains
    doc.h(1, "The paper's published gains on agclab's model")
    rows = []
    names16 = {"fpid": "DE + FPID + IPFC", "i": "DE + I + IPFC", "pi": "DE + PI + IPFC"}
    for ctrl in ("fpid", "i", "pi"):
        e = R["paper_gains"][ctrl]
        for facts in (True, False):
            r = e["with_ipfc" if facts else "without_ipfc"]
            ob = r.get("objectives") or {}
            eig = r.get("eigen") or {}
            rows.append([f"{ctrl.upper()} (Table {e['tables'][0]})", "Table " + str(e["tables"][1]) if facts else "none",
                         r["stable"], eig.get("stable"), eig.get("spectral_abscissa"),
                         ob.get("itae") if r["stable"] else None, ob.get("iae") if r["stable"] else None,
                         r.get("diverged_at_s"), t16[names16[ctrl]] if facts else None])
    doc.table(Table("paper_gains", "The paper's gains simulated on agclab's model (step load)",
                    ["gains", "IPFC", "stable (simulated 50 s)", "stable (eigenvalues)", "max Re(λ) (1/s)", "ITAE",
                     "IAE", "diverged at (s)", "ITAE (paper)"], rows,
                    "Eigenvalues only for the linear loops (I, PI); the FPID is nonlinear."))
    fig("figB_paper_gains_df1")

    # --- random loads
    doc.h(1, "Random loads (the paper's Figures 15-25, Table 16 cases)")
    doc.p("The DE-tuned FPID + IPFC (best run) under the random pattern in all areas and cases 1-3 (spec section 7).")
    fig("fig15_random_loads")
    fig("fig16_random_df")
    rps = rep["random_load_settling_times_s"]
    rows = []
    for lk in LOAD_KEYS:
        m = (R["loads"][lk]["controllers"].get("de-fpid") or {}).get("metrics") or {}
        for s in SIGNALS:
            pv = rps[_PAPER_SETTLE[lk]].get(s)
            rows.append([R["loads"][lk]["name"], s, (m.get(s) or {}).get("settling_time"), pv])
    doc.table(Table("random_settling", "Settling times under random loads, DE + FPID + IPFC",
                    ["scenario", "signal", "settling time (s)", "settling time (s) (paper)"], rows))
    rows = []
    for k in MAIN_KEYS:
        row = [cf[k]["label"]]
        for lk in LOAD_KEYS:
            r = R["loads"][lk]["controllers"].get(k) or {}
            row.append((r.get("objectives") or {}).get("itae") if r.get("stable") else None)
        rows.append(row)
    rows.append(["DE + FPID + IPFC (paper)"] + [t16[_T16_LOADS[lk]] for lk in LOAD_KEYS])
    doc.table(Table("random_itae", "ITAE of the four tuned controllers under every random scenario",
                    ["controller"] + [R["loads"][lk]["name"] for lk in LOAD_KEYS], rows,
                    "The paper evaluates only the FPID under these loads (last row)."))
    for case in ("case1", "case2", "case3"):
        for fid in [f for f in FIGURE_IDS if f"_{case}_" in f]:
            fig(fid)

    # --- no control
    doc.h(1, "Without secondary control")
    nc = R["no_control"]
    rows = [[v["definition"], v["value"]] for v in nc["itae_definitions"].values()]
    rows.append(["the paper's 'Without controller' (Table 16)", t16["Without controller"]])
    doc.table(Table("no_control_itae", "ITAE of the uncontrolled loop under several definitions",
                    ["definition", "value"], rows, "agclab's ITAE is the first row; the paper's value matches "
                                                   "none of these (spec section 8)."))
    fig("figC_no_control")

    # --- settings
    doc.h(1, "Settings and reproducibility")
    rows = [["runs per configuration", S["runs"]], ["population NP (DE and PSO)", S["pop_size"]],
            ["generations", S["generations"]], ["DE", de_text(S)],
            ["PSO", f"{S['pso']['variant']}, w {S['pso']['w_start']} -> {S['pso']['w_end']}, c1 = {S['pso']['c1']}, "
                    f"c2 = {S['pso']['c2']}"],
            ["study seed", S["seed"]], ["random-load seed", S["load_seed"]], ["horizon (s)", S["horizon_s"]],
            ["step dt (s)", S["dt_s"]], ["structures", S["structures"]], ["settling band", S["settling_band"]],
            ["wall time (s)", R["run_info"]["wall_s"]], ["agclab", R["agclab_version"]],
            ["environment", ", ".join(f"{k} {v}" for k, v in R["environment"].items())]]
    for k, v in R["run_info"]["stage_wall_s"].get("tuning", {}).items():
        rows.append([f"tuning wall time {k} (s)", v])
    doc.table(Table("settings", "Settings of this study", ["setting", "value"], rows))
    doc.p("Everything machine-readable is in `results.json` (schema: agclab's docs/report.md) and `tables/*.csv`; "
          "each configuration's runs are in `runs/<configuration>/runs.jsonl` (resumable with `--resume`).")
    doc.code(R["run_info"]["command"])


def build_report(data: StudyData, out: str | Path | None = None) -> dict:
    """Write figures, tables, report.md, report.html and results.json into ``out``; returns results."""
    return write_study_report(data, out, _figures, _document,
                              title="agclab reproduce: Feleke et al. (2023), DE-based FPID + IPFC for three-area "
                                    "AGC")


