"""Findings of the catalogue comparison, written from its measured numbers.

Each finding is ``{"id", "claim", "holds", "text", "numbers", "figure"}`` as in
:mod:`agclab.reproduce.findings`: the claim, whether it holds (``true``/``false``, or
``null`` when the study cannot decide: no stable run on either side), a paragraph with the
numbers, the numbers, and the id of the report figure that decides it.  A claim "A beats
B" holds when the two-sided Mann-Whitney U test of the final ITAE of A's runs against B's,
Holm-corrected over every rank test of the study, is significant at ``alpha`` and A's
runs tend to end lower (A12 > 0.5); otherwise the text says that A does not beat B, and
why (B significantly better, or no significant difference).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from agclab.studies.findings import g

__all__ = ["findings", "overview", "CLAIMS", "FIGURES", "verdict_of", "late_drop"]

#: The claim of each rank test (:data:`agclab.catalogue.study.COMPARISONS`).
CLAIMS = {
    "fopid_vs_fpid": "FOPID + IPFC tunes to a lower ITAE than FPID + IPFC on the seed plant (step load).",
    "tid_vs_fpid": "TID + IPFC tunes to a lower ITAE than FPID + IPFC on the seed plant (step load).",
    "fopid_vs_pid": "FOPID + IPFC tunes to a lower ITAE than PID + IPFC (step load).",
    "tid_vs_pid": "TID + IPFC tunes to a lower ITAE than PID + IPFC (step load).",
    "fpid_vs_pid": "FPID + IPFC tunes to a lower ITAE than PID + IPFC (step load).",
    "rfb_step": "An RFB in each area lowers the tuned FPID + IPFC's ITAE under the step load.",
    "rfb_res": "An RFB in each area lowers the tuned FPID + IPFC's ITAE under wind and solar fluctuations.",
}

#: The figure that decides each claim: the box plots of the runs it tests.
FIGURES = {k: ("runs_storage" if k.startswith("rfb") else "runs_controllers") for k in CLAIMS}

def verdict_of(c: Mapping[str, Any]) -> bool | None:
    """Whether a comparison's claim (A ends lower than B) holds; None when neither side
    has a stable run, or when the runs are too few for the test (its ``note``)."""
    if c["median_a"] is None and c["median_b"] is None:
        return None
    if c.get("note"):  # too few runs for the test: no claim rests on it
        return None
    return c["better"] == "a"


def _stats(cf: Mapping[str, Any]) -> str:
    s = cf["summary"]
    txt = (f"best {g(s['best'])}, median {g(s['median'])}, IQR {g(s['iqr'], 3)}, worst {g(s['worst'])}")
    if s["n_finite"] < s["n"]:
        txt += f", {s['n'] - s['n_finite']} of {s['n']} runs without a stable candidate"
    return txt


def late_drop(cf: Mapping[str, Any], share: float = 0.2) -> tuple[float | None, int]:
    """How much the median best-so-far fell over the last ``share`` of the generations:
    ``(1 - median[G] / median[G - k], k)``; None without a stable median at both ends."""
    med = cf["convergence"]["median"]
    G = len(med) - 1
    k = max(1, int(round(share * G)))
    if G < 1 or med[G] is None or med[G - k] is None or med[G - k] <= 0:
        return None, k
    return 1.0 - med[G] / med[G - k], k


def _peak(cf) -> float | None:
    return ((cf.get("response") or {}).get("peaks") or {}).get("abs_df_hz")


def _rank_finding(res: Mapping[str, Any], cid: str) -> dict:
    c = res["comparisons"][cid]
    cf = res["configurations"]
    A, B = cf[c["a_key"]], cf[c["b_key"]]
    la, lb = A["label"], B["label"]
    holds = verdict_of(c)
    n = res["settings"]["runs"]
    text = (f"Final ITAE over {n} runs each: {la} {_stats(A)}; {lb} {_stats(B)}. "
            f"Mann-Whitney U = {c['u']:g}, two-sided p = {g(c['p_value'], 3)}, Holm-corrected p = "
            f"{g(c['p_holm'], 3)} ({len(res['comparisons'])} tests); P({la} run < {lb} run) = {c['a12']:.2f} "
            f"({c['magnitude']} effect). ")
    if c.get("note"):
        text += f"Undecided: {c['note']}."
    elif holds is None:
        text += "No run of either configuration found a stable candidate: undecided."
    elif holds:
        text += f"{la} beats {lb} (significant at alpha = {c['alpha']:g} after Holm's correction)."
    elif c["better"] == "b":
        text += (f"{la} does not beat {lb}: {lb} is significantly better (at alpha = {c['alpha']:g} after Holm's "
                 "correction).")
    else:
        text += (f"{la} does not beat {lb}: no significant difference at alpha = {c['alpha']:g} after Holm's "
                 "correction.")
    ba, bb = A["summary"]["best"], B["summary"]["best"]
    if ba is not None and bb is not None:
        text += f" The best runs: {g(ba)} against {g(bb)} ({'lower' if ba < bb else 'not lower'})."
    nums: dict[str, Any] = {"a": c["a_key"], "b": c["b_key"], "median_a": c["median_a"], "median_b": c["median_b"],
                            "best_a": ba, "best_b": bb, "p_value": c["p_value"], "p_holm": c["p_holm"],
                            "a12": c["a12"], "better": c["better"]}
    da, k = late_drop(A)
    db, _ = late_drop(B)
    nums.update({"late_drop_a": da, "late_drop_b": db})
    if da is not None and db is not None:
        text += (f" Over the last {k} generations the median best-so-far fell by {100 * da:.2g} % for "
                 f"{la} and {100 * db:.2g} % for {lb}.")
    if (c["a_key"], c["b_key"]) == ("fopid", "pid"):
        chk = (res.get("checks") or {}).get("pid_as_fopid") or {}
        nums["pid_as_fopid_itae"] = chk.get("itae")
        if chk.get("itae") is not None:
            text += (f" FOPID with lam = mu = 1 is this PID (the same filtered derivative): the PID's best gains "
                     f"as a FOPID give ITAE {g(chk['itae'])} (the PID's own {g(chk['pid_itae'])}), so the FOPID's "
                     "bounds hold a candidate as good as the PID's best")
            if holds is False and ba is not None and chk["itae"] < ba:
                text += (f", lower than every FOPID run ended ({len(A['names'])} parameters against "
                         f"{len(B['names'])}): the DE does not find the FOPID's optimum on this budget, which is a "
                         "limit of the tuning, not of the controller")
            text += "."
    if cid.startswith("rfb"):
        pa, pb = _peak(A), _peak(B)
        nums.update({"peak_abs_df_a_hz": pa, "peak_abs_df_b_hz": pb})
        if pa is not None and pb is not None:
            text += (f" Largest |Δf| of the best responses: {g(pa, 3)} Hz with RFB against {g(pb, 3)} Hz "
                     f"without ({'smaller' if pa < pb else 'not smaller'} with RFB).")
        sto = (A.get("response") or {}).get("storage") or {}
        if sto:
            at = {k: v["at_limit_s"] for k, v in sto.items()}
            pk = max(v["peak_abs_p_pu"] for v in sto.values())
            lim = [v["pmax_pu"] for v in sto.values() if v["pmax_pu"]]
            text += f" The RFBs' largest power is {g(pk, 3)} pu"
            if lim:
                busy = {k: v for k, v in at.items() if v > 0}
                text += (f" (limit {g(max(lim), 3)} pu; " + (
                    "at the limit for " + ", ".join(f"{k} {v:.2f} s" for k, v in busy.items())
                    if busy else "never at the limit") + ")")
            text += "."
            nums["storage_at_limit_s"] = at
    return {"id": cid, "claim": CLAIMS[cid], "holds": holds, "text": text, "numbers": nums,
            "figure": FIGURES[cid]}


def findings(res: Mapping[str, Any]) -> list[dict]:
    """The findings of a study from its ``results.json`` document (one per rank test)."""
    from agclab.catalogue.configs import COMPARISONS

    out = []
    for c in COMPARISONS:
        try:
            out.append(_rank_finding(res, c.id))
        except (KeyError, TypeError, ZeroDivisionError, ValueError) as exc:  # pragma: no cover - defensive
            out.append({"id": c.id, "claim": CLAIMS[c.id], "holds": None,
                        "text": f"could not be evaluated ({type(exc).__name__}: {exc})", "numbers": {},
                        "figure": FIGURES[c.id]})
    return out


def _order(res, keys) -> list[str]:
    cf = res["configurations"]
    return sorted(keys, key=lambda k: (math.inf if cf[k]["summary"]["median"] is None else cf[k]["summary"]["median"],
                                       k))


def overview(res: Mapping[str, Any]) -> list[str]:
    """The report's opening sentences (each from the numbers)."""
    from agclab.catalogue.configs import CONTROLLER_KEYS

    cf = res["configurations"]
    f = {x["id"]: x for x in res["findings"]}
    order = _order(res, CONTROLLER_KEYS)
    s = []
    s.append("By median final ITAE over the runs, the controllers with IPFC under the step load rank "
             + " < ".join(f"{cf[k]['label'].split(' +')[0]} ({g(cf[k]['summary']['median'])})" for k in order)
             + "; by the best run "
             + " < ".join(f"{cf[k]['label'].split(' +')[0]} ({g(cf[k]['summary']['best'])})"
                          for k in sorted(CONTROLLER_KEYS, key=lambda k: (math.inf if cf[k]['summary']['best'] is None
                                                                          else cf[k]['summary']['best'], k)))
             + ".")
    fo = f["fopid_vs_fpid"]
    nf = fo["numbers"]
    nums = (f"medians {g(nf['median_a'])} and {g(nf['median_b'])}, Holm-corrected p = {g(nf['p_holm'], 3)}, "
            f"P(FOPID run < FPID run) = {nf['a12']:.2f}")
    if fo["holds"] is True:
        s.append(f"FOPID beats FPID on this plant ({nums}).")
    elif fo["holds"] is False:
        why = "FPID is significantly better" if nf["better"] == "b" else "the difference is not significant"
        s.append(f"FOPID does not beat FPID on this plant: {why} ({nums}).")
    elif res["comparisons"]["fopid_vs_fpid"].get("note"):
        s.append(f"Whether FOPID beats FPID is undecided: {res['comparisons']['fopid_vs_fpid']['note']} ({nums}).")
    else:
        s.append("Whether FOPID beats FPID is undecided: neither found a stable candidate.")
    for cid, where in (("rfb_step", "under the step load"), ("rfb_res", "under wind and solar")):
        x = f[cid]
        nb = x["numbers"]
        verb = ("may or may not lower" if x["holds"] is None else "lowers" if x["holds"] else "does not lower")
        s.append(f"An RFB per area {verb} the tuned FPID + IPFC's ITAE "
                 f"{where} (medians {g(nb['median_a'])} with and {g(nb['median_b'])} without, "
                 f"Holm-corrected p = {g(nb['p_holm'], 3)}).")
    held = sum(1 for x in res["findings"] if x["holds"] is True)
    s.append(f"{held} of {len(res['findings'])} claims hold.")
    return s
