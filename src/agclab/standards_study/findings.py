"""Findings of the standards study, written from its measured numbers.

Each finding is ``{"id", "claim", "criterion", "holds", "verdict", "text", "numbers",
"figure"}``: the claim, the criterion it was checked by, whether it holds (``True`` /
``False``; ``None`` when the criterion could not be checked, with ``verdict`` saying why:
``"too few runs"`` or ``"undecided"``), a paragraph with the numbers, the numbers, and the
id of the report figure that shows it.

The claims, per AGC cycle T_s:

* ``survives_itae_tuned_ts<T>``: the ITAE ranking survives on the regulation hour, the
  gains as the paper tunes them.  The ITAE ranking orders the configurations by their
  best run's ITAE on the step (lower first); the CPS1 ranking by the worst area's CPS1 of
  that same best run on the hour at T_s (higher first; a diverged loop ranks last, tied
  with the other diverged ones).  Criterion: Kendall's tau-b between the two (positive
  when they agree) at least :data:`TAU_SURVIVES` and its one-sided p-value (alternative:
  positive association) below alpha; undecided with fewer than :data:`MIN_SCORED`
  configurations with a score.
* ``survives_cps1_tuned_ts<T>``: the same with each configuration's CPS1-tuned best.
* ``same_best_ts<T>``: the configuration best by ITAE is also best by CPS1 (ITAE-tuned
  gains; ties at the top count).
* ``sampling_stable_ts<T>``: no configuration's ITAE-tuned best diverges at T_s.
* ``cps1_gain_<key>_ts<T>``: tuning for CPS1 raises the worst area's CPS1 of
  configuration ``key`` over its ITAE-tuned gains.  Criterion: the two-sided Mann-Whitney
  U test of the runs' CPS1 (the CPS1-tuned runs' against the ITAE-tuned runs', a diverged
  run ranked last), Holm-corrected over every such test of the study, significant at
  alpha with the CPS1-tuned runs ahead (A12 > 0.5); "too few runs" below
  :data:`agclab.tuning.compare.MIN_RUNS` runs or when the exact test cannot reach alpha.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from agclab.standards_study.configs import CONFIGS, ts_key

__all__ = ["analyse", "kendall", "TAU_SURVIVES", "MIN_SCORED", "VERDICT_TEXT"]

#: Kendall's tau-b at or above which a ranking "survives" (with a significant p).
TAU_SURVIVES = 0.5
#: Fewest configurations with a score for a ranking claim to be checked.
MIN_SCORED = 3

VERDICT_TEXT = {True: "holds", False: "does not hold"}


def _g(v, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return f"{v:.{digits}g}"


def kendall(a: list[float], b: list[float]) -> dict[str, Any]:
    """Kendall's tau-b of two scores (higher better in both; ``-inf`` ranks last, tied) and
    its one-sided p-value for a positive association (scipy's, exact without ties)."""
    from scipy.stats import kendalltau

    def ranks(v):
        x = np.asarray(v, dtype=float)
        lo = np.min(x[np.isfinite(x)]) if np.isfinite(x).any() else 0.0
        return np.where(np.isfinite(x), x, lo - 1.0)

    ra, rb = ranks(a), ranks(b)
    if np.all(ra == ra[0]) or np.all(rb == rb[0]):
        return {"tau": None, "p_value": None}
    r = kendalltau(ra, rb, alternative="greater")
    return {"tau": _num(r.statistic), "p_value": _num(r.pvalue)}


def _pct(v) -> str:
    return "none (diverged)" if v is None else f"{v:.6g} %"


def _num(v) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def _order(values: Mapping[str, float], higher_better: bool) -> list[str]:
    keys = [c.key for c in CONFIGS]
    sign = -1.0 if higher_better else 1.0
    return sorted(keys, key=lambda k: (not math.isfinite(values[k]), sign * values[k] if math.isfinite(values[k])
                                       else 0.0, keys.index(k)))


def _rankings(R: Mapping[str, Any]) -> dict[str, Any]:
    """The ITAE ranking and the CPS1 rankings at each T_s, with Kendall's tau-b."""
    itae = {k: (d["best"]["objective"] if d["best"]["objective"] is not None else math.inf)
            for k, d in R["itae_tuning"].items()}
    out: dict[str, Any] = {"itae_order": _order(itae, higher_better=False),
                           "itae": {k: _num(v) for k, v in itae.items()}}
    keys = [c.key for c in CONFIGS]
    for tk, per in R["scores"].items():
        d: dict[str, Any] = {}
        for tuned in ("itae_tuned", "cps1_tuned"):
            c1 = {k: (per[k][tuned]["best"]["cps1_min"] if per[k][tuned]["best"]["cps1_min"] is not None
                      else -math.inf) for k in keys}
            tau = kendall([-itae[k] for k in keys], [c1[k] for k in keys])
            d[tuned] = {"order": _order(c1, higher_better=True), "cps1": {k: _num(v) for k, v in c1.items()},
                        "scored": sum(1 for v in c1.values() if math.isfinite(v)), **tau}
        out[tk] = d
    return out


def _comparisons(R: Mapping[str, Any], alpha: float) -> dict[str, dict[str, Any]]:
    """The Mann-Whitney U tests of the CPS1-tuned runs' CPS1 against the ITAE-tuned runs'."""
    from agclab.tuning.benchmark import holm
    from agclab.tuning.compare import compare_values, mann_whitney_min_p, too_few_runs

    tests, ids = [], []
    for tk, per in R["scores"].items():
        for c in CONFIGS:
            def neg(tuned):  # lower is better for compare_values; a diverged run ranks last
                return [math.inf if r["cps1_min"] is None else -r["cps1_min"] for r in per[c.key][tuned]["runs"]]

            a, b = neg("cps1_tuned"), neg("itae_tuned")
            t = compare_values(a, b, alpha=alpha, objective="-cps1", label_a="CPS1-tuned", label_b="ITAE-tuned")
            note = too_few_runs([len(a), len(b)], alpha, mann_whitney_min_p(len(a), len(b)))
            tests.append((tk, c.key, t, note))
            ids.append(f"{c.key}_{tk}")
    padj = holm([t[2].p_value for t in tests]) if tests else []
    out: dict[str, dict[str, Any]] = {}
    for (tk, key, t, note), pa in zip(tests, padj):
        sig = bool(pa < alpha) and note is None

        def med(v):
            x = np.asarray(v, dtype=float)
            return _num(-np.median(x)) if np.isfinite(np.median(x)) else None

        out.setdefault(tk, {})[key] = {
            "test": "mann-whitney-u two-sided on the runs' worst-area CPS1", "n_a": len(t.a), "n_b": len(t.b),
            "median_cps1_tuned": med(t.a), "median_itae_tuned": med(t.b), "u": float(t.u),
            "p_value": float(t.p_value), "p_holm": float(pa), "a12": float(t.a12), "alpha": float(alpha),
            "significant": sig, "better": (("cps1_tuned" if t.a12 > 0.5 else "itae_tuned") if sig else None),
            "note": note}
    return out


def _ranking_finding(R, rk, tk: str, ts: float, tuned: str, alpha: float) -> dict:
    d = rk[tk][tuned]
    what = "as the paper tunes them (ITAE on the step)" if tuned == "itae_tuned" else "tuned for CPS1 at that T_s"
    claim = (f"The ITAE ranking of the eight configurations survives CPS1 on the regulation hour at T_s = {ts:g} s, "
             f"gains {what}.")
    crit = (f"Kendall's tau-b between the ITAE ranking (best run on the step) and the worst-area CPS1 ranking "
            f">= {TAU_SURVIVES:g} with one-sided p < alpha = {alpha:g}; checked only with >= {MIN_SCORED} "
            f"configurations scored (a diverged loop ranks last)")
    names = R["configurations"]
    order_i = ", ".join(names[k]["label"] for k in rk["itae_order"])
    order_c = ", ".join(names[k]["label"] + ("" if d["cps1"][k] is not None else " (diverged)") for k in d["order"])
    text = f"ITAE ranking (best first): {order_i}. CPS1 ranking at T_s = {ts:g} s: {order_c}. "
    if d["scored"] < MIN_SCORED or d["tau"] is None:
        holds, verdict = None, "undecided"
        text += (f"Only {d['scored']} of {len(CONFIGS)} configurations are scored (the rest diverged), or the "
                 "scores are all tied: the criterion cannot be checked.")
    else:
        holds = bool(d["tau"] >= TAU_SURVIVES and d["p_value"] < alpha)
        verdict = VERDICT_TEXT[holds]
        text += (f"Kendall's tau-b = {d['tau']:.3f}, one-sided p = {_g(d['p_value'], 3)} "
                 f"({d['scored']} of {len(CONFIGS)} scored): the ranking "
                 f"{'survives' if holds else 'does not survive'} by the stated criterion.")
    return {"id": f"survives_{tuned}_{tk}", "claim": claim, "criterion": crit, "holds": holds, "verdict": verdict,
            "text": text, "numbers": {"tau": d["tau"], "p_value": d["p_value"], "scored": d["scored"],
                                      "itae_order": rk["itae_order"], "cps1_order": d["order"]},
            "figure": f"cf_minute_{tk}"}


def _same_best(R, rk, tk: str, ts: float) -> dict:
    d = rk[tk]["itae_tuned"]
    top_i = rk["itae_order"][0]
    names = R["configurations"]
    c1 = d["cps1"]
    best_c = max((v for v in c1.values() if v is not None), default=None)
    if best_c is None:
        holds, verdict = None, "undecided"
        text = f"Every configuration's ITAE-tuned best diverges at T_s = {ts:g} s: no CPS1 to compare."
    else:
        holds = c1[top_i] is not None and c1[top_i] == best_c
        verdict = VERDICT_TEXT[holds]
        top_c = [k for k, v in c1.items() if v == best_c]
        text = (f"Best by ITAE: {names[top_i]['label']} (ITAE {_g(rk['itae'][top_i])}), whose CPS1 at T_s = {ts:g} s "
                f"is {_pct(c1[top_i])}; best by CPS1: {', '.join(names[k]['label'] for k in top_c)} ({_pct(best_c)}).")
    return {"id": f"same_best_{tk}", "claim": f"The configuration best by ITAE is also best by CPS1 at T_s = {ts:g} s "
                                              "(ITAE-tuned gains).",
            "criterion": "the ITAE ranking's first has the highest worst-area CPS1 (ties count)",
            "holds": holds, "verdict": verdict, "text": text,
            "numbers": {"itae_best": top_i, "cps1_of_itae_best": c1[top_i], "cps1_best": best_c},
            "figure": f"cf_minute_{tk}"}


def _sampling(R, tk: str, ts: float) -> dict:
    per = R["scores"][tk]
    names = R["configurations"]
    div = [k for k in per if per[k]["itae_tuned"]["best"]["diverged"]]
    unstable = [k for k in per if not per[k]["itae_tuned"]["best"]["diverged"]
                and not per[k]["itae_tuned"]["best"]["stable"]]
    # stable means the loop's verdict (agclab.verdict), not "did not blow up within the hour"
    holds = not div and not unstable
    text = (f"At T_s = {ts:g} s, {len(div)} of {len(per)} ITAE-tuned bests diverge"
            + (f" ({', '.join(names[k]['label'] for k in div)}): they get no score and rank last" if div else "")
            + ". ")
    if unstable:
        text += ("Not diverged but not stable by the loop's verdict (free response after the hour): "
                 + ", ".join(f"{names[k]['label']} ({per[k]['itae_tuned']['best']['verdict']})" for k in unstable)
                 + "; they are scored (the verdict is in the scores table) but do not count as stable.")
    runs_div = sum(1 for k in per for r in per[k]["itae_tuned"]["runs"] if r["diverged"])
    n_runs = sum(len(per[k]["itae_tuned"]["runs"]) for k in per)
    text += f" Over every run's best: {runs_div} of {n_runs} diverge."
    return {"id": f"sampling_stable_{tk}",
            "claim": f"The ITAE-tuned gains (continuous AGC) stay stable with the AGC sampled every {ts:g} s.",
            "criterion": "every configuration's ITAE-tuned best is stable by the loop's verdict (agclab.verdict: "
                         "the free response after the regulation run) and none diverges during it, at that T_s",
            "holds": holds, "verdict": VERDICT_TEXT[holds], "text": text,
            "numbers": {"diverged": div, "not_stable": unstable, "runs_diverged": runs_div, "runs": n_runs},
            "figure": f"cf_minute_{tk}"}


def _gain(R, comps, tk: str, ts: float, key: str) -> dict:
    c = comps[tk][key]
    per = R["scores"][tk][key]
    label = R["configurations"][key]["label"]
    bi, bc = per["itae_tuned"]["best"]["cps1_min"], per["cps1_tuned"]["best"]["cps1_min"]
    text = (f"{label} at T_s = {ts:g} s: worst-area CPS1 of the best run {_pct(bc)} CPS1-tuned against "
            f"{_pct(bi)} ITAE-tuned; medians over the runs {_pct(c['median_cps1_tuned'])} against "
            f"{_pct(c['median_itae_tuned'])}. Mann-Whitney U = {c['u']:g}, p = {_g(c['p_value'], 3)}, "
            f"Holm-corrected {_g(c['p_holm'], 3)}, A12 = {c['a12']:.2f}. ")
    all_div = all(r["cps1_min"] is None for t in ("itae_tuned", "cps1_tuned") for r in per[t]["runs"])
    if all_div:
        text += "Every run's best of both tunings diverges. "
    if c["note"]:
        holds, verdict = None, "too few runs"
        text += f"No test decides: {c['note']}."
    else:
        holds = c["better"] == "cps1_tuned"
        verdict = VERDICT_TEXT[holds]
        text += ("CPS1-tuned runs score significantly higher." if holds else
                 "ITAE-tuned runs score significantly higher." if c["better"] == "itae_tuned" else
                 f"No significant difference at alpha = {c['alpha']:g} after Holm's correction.")
    ho_c = per["cps1_tuned"]["best"]["held_out"]["cps1_min"]
    ho_i = per["itae_tuned"]["best"]["held_out"]["cps1_min"]
    text += f" On the held-out hour (never tuned on) the bests score {_pct(ho_c)} CPS1-tuned and {_pct(ho_i)} ITAE-tuned."
    return {"id": f"cps1_gain_{key}_{tk}",
            "claim": f"Tuning {label} for CPS1 raises its worst-area CPS1 over the ITAE-tuned gains at T_s = {ts:g} s.",
            "criterion": ("two-sided Mann-Whitney U of the runs' CPS1, Holm-corrected over all such tests, "
                          "significant with the CPS1-tuned runs ahead; needs >= 5 runs a side"),
            "holds": holds, "verdict": verdict, "text": text,
            "numbers": {"best_cps1_tuned": bc, "best_itae_tuned": bi, "p_holm": c["p_holm"], "a12": c["a12"],
                        "held_out_cps1_tuned": ho_c, "held_out_itae_tuned": ho_i, "note": c["note"]},
            "figure": f"cf_minute_{tk}"}


def analyse(R: Mapping[str, Any]) -> dict[str, Any]:
    """``{"rankings", "comparisons", "findings"}`` of a results document."""
    alpha = R["settings"]["alpha"]
    rk = _rankings(R)
    comps = _comparisons(R, alpha)
    fs = []
    for ts in R["settings"]["agc_periods_s"]:
        tk = ts_key(ts)
        fs.append(_ranking_finding(R, rk, tk, ts, "itae_tuned", alpha))
        fs.append(_ranking_finding(R, rk, tk, ts, "cps1_tuned", alpha))
        fs.append(_same_best(R, rk, tk, ts))
        fs.append(_sampling(R, tk, ts))
        for c in CONFIGS:
            fs.append(_gain(R, comps, tk, ts, c.key))
    return {"rankings": rk, "comparisons": comps, "findings": fs}
