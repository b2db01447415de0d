"""Findings written from the measured numbers of a study (never canned verdicts).

Each finding is ``{"id", "claim", "holds", "text", "numbers"}``: the paper's claim, whether
it holds on agclab's model (``true``/``false``, or ``null`` when the study could not
decide, e.g. every run unstable), a paragraph with the numbers, and the numbers
themselves.  Where spec section 8 knows why a value does not reproduce, the text says so.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from agclab.studies.findings import g

__all__ = ["findings"]


def _best(res, key):
    return res["configurations"][key]["best"]["objective"]


def _median(res, key):
    return res["configurations"][key]["summary"]["median"]


def _lt(a, b) -> bool | None:
    if a is None and b is None:
        return None
    if a is None:
        return False
    if b is None:
        return True
    return a < b


def _ranking(res) -> dict:
    t16 = res["paper_reported"]["table16_itae"]
    keys = [("de-fpid", "DE + FPID + IPFC"), ("de-pi", "DE + PI + IPFC"), ("de-i", "DE + I + IPFC")]
    b = {k: _best(res, k) for k, _ in keys}
    m = {k: _median(res, k) for k, _ in keys}
    holds_best = _lt(b["de-fpid"], b["de-pi"]) and _lt(b["de-pi"], b["de-i"])
    holds_med = _lt(m["de-fpid"], m["de-pi"]) and _lt(m["de-pi"], m["de-i"])
    c1 = res["comparisons"]["fpid_vs_pi"]
    c2 = res["comparisons"]["pi_vs_i"]
    order = sorted(keys, key=lambda kv: math.inf if b[kv[0]] is None else b[kv[0]])
    parts = [f"{lab} {g(b[k])} (paper {g(t16[lab])})" for k, lab in keys]
    text = (f"Best ITAE of {res['settings']['runs']} runs: " + "; ".join(parts) + ". "
            f"agclab's order of the best runs: {' < '.join(lab for _, lab in order)}. ")
    if holds_best:
        text += "The paper's ranking FPID < PI < I holds"
        if b["de-fpid"] and b["de-pi"]:
            text += (f": FPID is {b['de-pi'] / b['de-fpid']:.2g} times lower than PI "
                     f"(paper {t16['DE + PI + IPFC'] / t16['DE + FPID + IPFC']:.2g} times), "
                     f"PI {b['de-i'] / b['de-pi']:.3g} times lower than I "
                     f"(paper {t16['DE + I + IPFC'] / t16['DE + PI + IPFC']:.3g})")
        text += ". "
    else:
        text += "The paper's ranking FPID < PI < I does not hold on the best runs. "
    text += (f"Over all runs (medians {g(m['de-fpid'])}, {g(m['de-pi'])}, {g(m['de-i'])}) the ranking "
             f"{'holds' if holds_med else 'does not hold'}; rank tests: FPID vs PI p = {g(c1['p_value'], 3)}, "
             f"P(FPID run < PI run) = {c1['a12']:.2f}; PI vs I p = {g(c2['p_value'], 3)}, "
             f"P(PI run < I run) = {c2['a12']:.2f}.")
    return {"id": "ranking", "claim": "With IPFC, DE-tuned FPID beats PI, which beats I (ITAE, Table 16).",
            "holds": holds_best, "text": text,
            "numbers": {"best": b, "median": m, "paper": {k: t16[lab] for k, lab in keys},
                        "p_fpid_vs_pi": c1["p_value"], "p_pi_vs_i": c2["p_value"]}}


def _de_vs_pso(res) -> dict:
    t16 = res["paper_reported"]["table16_itae"]
    c = res["comparisons"]["de_vs_pso_pid"]
    bp = _best(res, "pso-pid")
    bd = _best(res, "de-pid")
    bpi = _best(res, "de-pi")
    bi = _best(res, "de-i")
    paper_holds = _lt(bi, bp) and _lt(bpi, bp)
    text = (f"The paper compares PSO only on a different structure (PID, ITAE {t16['PSO + PID + IPFC']}) and finds "
            f"it worse than DE + I ({t16['DE + I + IPFC']}) and DE + PI ({t16['DE + PI + IPFC']}). On agclab's "
            f"model PSO + PID reaches {g(bp)}, against DE + I {g(bi)} and DE + PI {g(bpi)}: the paper's "
            f"ordering {'holds' if paper_holds else 'does not hold'}")
    if not paper_holds and bp is not None and bpi is not None and bp < bpi:
        if bd is not None and bd < bpi:
            text += (f"; DE's own PID + IPFC ({g(bd)}) also beats DE + PI, so it is the derivative term, "
                     "not the optimiser, that puts the PSO-tuned PID ahead of the DE-tuned PI")
        else:
            text += f"; DE's own PID + IPFC reaches {g(bd)}"
    text += (f". On the same structure (PID + IPFC, same budget, {c['a']['summary']['n']} runs each) DE's best is "
             f"{g(bd)} and PSO's {g(bp)}; medians {g(c['a']['summary']['median'])} (DE) and "
             f"{g(c['b']['summary']['median'])} (PSO). Mann-Whitney U two-sided p = {g(c['p_value'], 3)}, "
             f"P(DE run < PSO run) = {c['a12']:.2f} ({c['magnitude']} effect): ")
    if c.get("note"):
        text += f"undecided, {c['note']}."
    elif c["better"] == "a":
        text += "DE is significantly better."
    elif c["better"] == "b":
        text += "PSO is significantly better."
    else:
        text += f"no significant difference at alpha = {c['alpha']}."
    holds = None if c["better"] is None else c["better"] == "a"
    return {"id": "de_vs_pso", "claim": "DE tunes better than PSO (Table 16: PSO + PID is the worst tuned controller).",
            "holds": holds, "text": text,
            "numbers": {"pso_pid_best": bp, "de_pid_best": bd, "de_pi_best": bpi, "de_i_best": bi,
                        "p_value": c["p_value"], "a12": c["a12"], "paper_ordering_holds": paper_holds}}


_SIG = ("df1", "df2", "df3", "ace1", "ace2", "ace3")


def _mean_settling(rec) -> float | None:
    if not rec or not rec.get("metrics"):
        return None
    v = [rec["metrics"][s]["settling_time"] for s in _SIG if rec["metrics"].get(s)]
    v = [x for x in v if x is not None]
    return sum(v) / len(v) if v else None


def _peak_df(rec) -> float | None:
    if not rec or not rec.get("metrics"):
        return None
    v = []
    for s in ("df1", "df2", "df3"):
        m = rec["metrics"].get(s)
        if m and m["undershoot"] is not None:
            v.append(max(abs(m["undershoot"]), abs(m["overshoot"])))
    return max(v) if v else None


def _objectives(res) -> dict:
    from agclab.reproduce.configs import OBJECTIVE_KEYS

    rep = res["paper_reported"]["time_response"]
    ptab = {"itae": "table1_itae_de_fpid_ipfc", "iae": "table2_iae_de_fpid_ipfc",
            "itse": "table3_itse_de_fpid_ipfc", "ise": "table4_ise_de_fpid_ipfc"}
    ts, pk, itae_of = {}, {}, {}
    paper_ts = {}
    for obj, key in OBJECTIVE_KEYS.items():
        step = res["configurations"][key].get("step")
        ts[obj] = _mean_settling(step)
        pk[obj] = _peak_df(step)
        itae_of[obj] = (step or {}).get("objectives", {}) and step["objectives"].get("itae")
        pt = rep[ptab[obj]]
        paper_ts[obj] = sum(pt[s][0] for s in _SIG) / len(_SIG)
    finite = {k: v for k, v in ts.items() if v is not None}
    best_obj = min(finite, key=finite.get) if finite else None
    holds = None if best_obj is None else best_obj == "itae"
    text = ("Mean settling time of df1-3 and ACE1-3 (2 % band) of FPID + IPFC tuned under each objective: "
            + "; ".join(f"{k.upper()} {g(ts[k], 3)} s (paper {paper_ts[k]:.3g} s)" for k in ts) + ". "
            + "Largest |df|: " + "; ".join(f"{k.upper()} {g(pk[k], 3)} Hz" for k in pk) + ". "
            + "ITAE of each tuned controller: " + "; ".join(f"{k.upper()}-tuned {g(itae_of[k])}" for k in itae_of)
            + ". ")
    if holds:
        text += "As in the paper, the ITAE-tuned controller settles fastest."
    elif holds is False:
        text += (f"Unlike the paper, the {best_obj.upper()}-tuned controller settles fastest on average "
                 f"({g(ts[best_obj], 3)} s against {g(ts['itae'], 3)} s for ITAE).")
    else:
        text += "No tuned FPID was stable; the comparison is undecided."
    return {"id": "objectives", "claim": "ITAE gives a better time response than IAE, ITSE and ISE (Tables 1-4).",
            "holds": holds, "text": text,
            "numbers": {"mean_settling_s": ts, "paper_mean_settling_s": paper_ts, "peak_abs_df_hz": pk,
                        "itae_of_tuned": itae_of}}


def _random_loads(res) -> dict:
    t16 = res["paper_reported"]["table16_itae"]
    rs = res["paper_reported"]["random_load_settling_times_s"]
    ld = res["loads"]
    itae = {k: ((ld[k]["controllers"].get("de-fpid") or {}).get("objectives") or {}).get("itae") for k in ld}
    paper = {"random": t16["Random load change in all areas"], "case1": t16["Case 1"], "case2": t16["Case 2"],
             "case3": t16["Case 3"]}
    stable = {k: bool((ld[k]["controllers"].get("de-fpid") or {}).get("stable")) for k in ld}
    paper_order = sorted(paper, key=paper.get)
    ok = all(v is not None for v in itae.values())
    our_order = sorted(itae, key=lambda k: math.inf if itae[k] is None else itae[k])
    holds_order = ok and our_order == paper_order
    pmap = {"random": "all_areas_fig16", "case1": "case1_fig17_19", "case2": "case2_fig20_22", "case3": "case3_fig23_25"}
    sett = {}
    for k in ld:
        m = (ld[k]["controllers"].get("de-fpid") or {}).get("metrics") or {}
        sett[k] = {s: (m.get(s) or {}).get("settling_time") for s in ("df1", "df2", "df3")}
    last_change = max(ld["random"]["times"]) if ld else None
    text = ("FPID + IPFC under the random patterns (levels held 5 s, seed "
            f"{res['settings']['load_seed']}): " + "; ".join(
                f"{ld[k]['name']}: {'stable' if stable[k] else 'unstable'}, ITAE {g(itae[k])} (paper {paper[k]}), "
                f"df settling {', '.join(g(sett[k][s], 3) for s in ('df1', 'df2', 'df3'))} s (paper "
                f"{', '.join(g(rs[pmap[k]].get(s), 3) for s in ('df1', 'df2', 'df3'))} s)" for k in ld) + ". ")
    text += (f"The paper's ordering of the scenarios by ITAE ({' < '.join(paper_order)}) "
             f"{'holds' if holds_order else 'does not hold'} (agclab: {' < '.join(our_order)}). ")
    text += (f"The loads change until t = {last_change:g} s, so the lsiminfo settling time measures the last "
             "level change rather than a recovery; the paper's settling times, also near the end of the horizon, "
             "carry the same caveat.")
    holds = all(stable.values()) and holds_order
    return {"id": "random_loads", "claim": "FPID + IPFC stays stable and settles under random loads, with "
            "ITAE case 2 < case 1 < random < case 3 (Table 16, Figures 15-25).",
            "holds": holds, "text": text,
            "numbers": {"itae": itae, "paper_itae": paper, "stable": stable, "df_settling_s": sett}}


def _paper_gains(res) -> dict:
    t16 = res["paper_reported"]["table16_itae"]
    pg = res["paper_gains"]
    name = {"fpid": "DE + FPID + IPFC", "i": "DE + I + IPFC", "pi": "DE + PI + IPFC"}
    parts = []
    nums = {}
    for k in ("fpid", "i", "pi"):
        w = pg[k]["with_ipfc"]
        wo = pg[k]["without_ipfc"]
        iw = (w.get("objectives") or {}).get("itae") if w["stable"] else None
        nums[k] = {"with_ipfc_stable": w["stable"], "with_ipfc_itae": iw, "without_ipfc_stable": wo["stable"],
                   "paper_itae": t16[name[k]]}
        s = f"{k.upper()} (Tables {pg[k]['tables'][0]}-{pg[k]['tables'][1]}): with its IPFC "
        s += (f"stable, ITAE {g(iw)} against the paper's {t16[name[k]]}" if w["stable"]
              else "unstable (diverges)")
        eig = w.get("eigen")
        if eig:
            s += f" (eigenvalues: {'stable' if eig['stable'] else 'unstable'}, max Re {g(eig['spectral_abscissa'], 3)})"
        s += f"; without IPFC {'stable' if wo['stable'] else 'unstable'}"
        eig = wo.get("eigen")
        if eig:
            s += f" (max Re {g(eig['spectral_abscissa'], 3)})"
        parts.append(s)
    fp = nums["fpid"]
    same_order = (fp["with_ipfc_itae"] is not None
                  and 0.1 <= fp["with_ipfc_itae"] / fp["paper_itae"] <= 10.0)
    text = "The paper's published gains on agclab's model: " + "; ".join(parts) + ". "
    text += ("The FPID set gives an ITAE of the same order as the paper's, not the same value: the paper's block "
             "diagrams are not fully specified in its text (spec section 8)." if same_order else
             "The FPID set does not give an ITAE of the paper's order on this model.")
    rescued = [k.upper() for k in ("i", "pi") if not nums[k]["without_ipfc_stable"] and nums[k]["with_ipfc_stable"]]
    not_rescued = [k.upper() for k in ("i", "pi") if not nums[k]["with_ipfc_stable"]]
    if rescued:
        text += f" The IPFC sets rescue the {' and '.join(rescued)} gains, which are unstable without them."
    if not_rescued:
        text += (f" The {' and '.join(not_rescued)} gains stay unstable even with their IPFC sets, so the paper's "
                 "Tables 8-11 describe a different plant or loop than spec sections 1-4.")
    return {"id": "paper_gains", "claim": "The paper's published gains (Tables 6-11) give the responses it reports.",
            "holds": bool(same_order and not not_rescued), "text": text, "numbers": nums}


def _no_control(res) -> dict:
    t16 = res["paper_reported"]["table16_itae"]["Without controller"]
    nc = res["no_control"]
    defs = nc.get("itae_definitions", {})
    closest = min(defs, key=lambda k: abs(defs[k]["value"] - t16)) if defs else None
    itae = (nc.get("objectives") or {}).get("itae")
    m = nc.get("metrics") or {}
    dff = m.get("df1", {}).get("undershoot")
    text = (f"Without secondary control (and without IPFC) agclab's ITAE (int t * sum|ACE| dt over 50 s) is "
            f"{g(itae)}, against the paper's {t16}. ")
    if closest:
        text += (f"Of the definitions tried, the closest to the paper's value is {defs[closest]['definition']} = "
                 f"{g(defs[closest]['value'])}; none matches (spec section 8), so the table shows agclab's own "
                 "definition.")
    if dff is not None:
        text += f" The lowest df1 is {g(dff, 3)} Hz (steady state -0.2431 Hz per spec section 1)."
    return {"id": "no_control", "claim": "Without a controller the ITAE is 187.5810 (Table 16).",
            "holds": bool(itae is not None and abs(itae - t16) / t16 < 0.05), "text": text,
            "numbers": {"itae": itae, "paper": t16, "closest_definition": closest,
                        "definitions": {k: v["value"] for k, v in defs.items()}}}


def _magnitude(res) -> dict:
    t16 = res["paper_reported"]["table16_itae"]
    b = _best(res, "de-fpid")
    ratio = None if b is None else b / t16["DE + FPID + IPFC"]
    text = (f"agclab's best DE + FPID + IPFC reaches ITAE {g(b)}, {g(ratio, 3)} times the paper's "
            f"{t16['DE + FPID + IPFC']} with a budget of {res['settings']['runs']} runs x NP "
            f"{res['settings']['pop_size']} x {res['settings']['generations']} generations. ")
    text += ("The paper's tables were computed on a model its text does not fully specify (spec section 8), so the "
             "absolute values are qualitative targets, shown beside agclab's, never fitted.")
    # the paper's value comes from a model it does not fully specify: the claim tested is
    # the order of magnitude (within a factor of 2), not the digits
    return {"id": "fpid_itae_value",
            "claim": "DE + FPID + IPFC reaches an ITAE of the order of the paper's 0.2545 "
                     "(Table 16; within a factor of 2).",
            "holds": None if ratio is None else bool(0.5 <= ratio <= 2.0), "text": text,
            "numbers": {"agclab": b, "paper": t16["DE + FPID + IPFC"], "ratio": ratio}}


def _at_bounds(res) -> dict:
    """Not in the paper: how many tuned parameters of the best runs sit on a bound."""
    from agclab.reproduce.configs import MAIN_KEYS

    nums, parts = {}, []
    for k in MAIN_KEYS:
        c = res["configurations"][k]
        lo, hi = c["bounds"]["lower"], c["bounds"]["upper"]
        on = [n for n, a, b in zip(c["names"], lo, hi)
              if abs(c["best"]["params"][n] - a) <= 0.01 * (b - a) or abs(c["best"]["params"][n] - b) <= 0.01 * (b - a)]
        nums[k] = {"on_bound": on, "n": len(c["names"])}
        parts.append(f"{c['label']} {len(on)} of {len(c['names'])}" + (f" ({', '.join(on)})" if on else ""))
    total = sum(len(v["on_bound"]) for v in nums.values())
    text = ("Tuned parameters of the best runs within 1 % of a bound (gains in [0, 2], T_IPFC in [0.02, 2] s): "
            + "; ".join(parts) + ". ")
    text += ("Many optima sit on the bounds, so the paper's [0, 2] box, not the plant, limits them; wider bounds "
             "could lower the objectives (not tested here) (the paper's own tables also print several 1.9999 values)."
             if total else "No optimum sits on a bound: the box [0, 2] does not limit the tuning.")
    return {"id": "at_bounds", "claim": "(not in the paper) The tuned gains are interior optima of the box [0, 2].",
            "holds": total == 0, "text": text, "numbers": nums}


#: The one figure of the report that decides each claim (``figure`` of a finding).
FIGURES = {
    "ranking": "fig11b_runs",             # the final ITAE of every run, FPID against PI against I
    "de_vs_pso": "fig11b_runs",           # DE + PID against PSO + PID, run by run
    "objectives": "figA_objectives_df1",  # df1 of the FPID tuned under each objective
    "random_loads": "fig16_random_df",    # df of the FPID under the random loads
    "paper_gains": "figB_paper_gains_df1",  # the paper's gains simulated on agclab's model
    "no_control": "figC_no_control",      # the loop without secondary control
    "fpid_itae_value": "fig11_convergence",  # the ITAE the DE reaches, generation by generation
    "at_bounds": None,                    # a table of gains (Tables 6-11), no figure
}


def findings(res: Mapping[str, Any]) -> list[dict]:
    """The findings of a study from its ``results.json`` document (without ``findings``).

    Each is ``{"id", "claim", "holds", "text", "numbers", "figure"}``; ``figure`` is the id of
    the report figure that decides it (:data:`FIGURES`), or None.
    """
    out = []
    for f in (_ranking, _de_vs_pso, _objectives, _random_loads, _paper_gains, _no_control, _magnitude, _at_bounds):
        try:
            out.append(f(res))
        except (KeyError, TypeError, ZeroDivisionError, ValueError) as exc:  # pragma: no cover - defensive
            out.append({"id": f.__name__.lstrip("_"), "claim": "", "holds": None,
                        "text": f"could not be evaluated ({type(exc).__name__}: {exc})", "numbers": {}})
        out[-1]["figure"] = FIGURES.get(out[-1]["id"])
    return out
