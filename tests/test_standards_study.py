"""``agclab standards-study`` (issue 20, item 5), run as a user runs it.

One ``agclab standards-study --quick --horizon 600 --agc-periods 4`` (2 runs x NP 8 x 4
generations per tuning, 8 configurations, ITAE on the 50 s step, then CPS1 on a 600 s
regulation run sampled every 4 s: 600 s keeps one complete ten-minute period for CPS2 and the
suite short) runs in a subprocess once for the module; the tests then check what it wrote
against what it claims:

* the findings: each verdict recomputed here from the numbers in ``results.json`` by the
  stated criterion (Kendall's tau-b with SciPy from the listed ITAE and CPS1 values; the
  rank tests "too few runs" with 2 runs a side; "stable under sampling" from the listed
  diverged flags);
* the scores: a diverged loop has no number; the worst area's CPS1 is ``(2 - mean CF) x 100``
  of the per-minute CF series it lists (1e-9 relative: the same doubles, summed in another
  order); the CPS1-tuned best's score is the tuner's own value (``-objective``) to 1e-12
  relative (the same strided record, scored by the same function);
* the report: every figure, table (the claims table one row per finding, with its verdict),
  report.md and report.html;
* bad input: exit status 2 and one line on stderr (a T_s that is not a multiple of dt, a
  horizon under 120 s, an unfinished study without --resume).

On a warm kernel cache the module takes about a minute (the PID + IPFC and FPID + IPFC
structures, continuous and sampled, compile in about two minutes when cold).
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import kendalltau

from agclab.cli import main
from agclab.standards_study.configs import CONFIGS
from agclab.standards_study.findings import MIN_SCORED, TAU_SURVIVES
from agclab.standards_study.report import TABLE_IDS, figure_ids

ARGS = ["--quick", "--horizon", "600", "--agc-periods", "4", "--workers", "1", "--no-progress", "--no-svg"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("standards") / "study"
    p = subprocess.run([sys.executable, "-m", "agclab", "standards-study", *ARGS, "--out", str(out)],
                       capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, p.stderr
    return out, p, json.loads((out / "results.json").read_text())


def test_command_writes_the_report(study):
    out, p, R = study
    assert p.stdout.startswith("agclab standards-study: quick study in ")
    assert "report: " in p.stdout and p.stderr == ""
    for f in ("report.html", "report.md", "results.json"):
        assert (out / f).stat().st_size > 0
    for fid in figure_ids([4.0]):
        assert (out / "figures" / f"{fid}.png").stat().st_size > 0, fid
    for tid in TABLE_IDS:
        assert (out / "tables" / f"{tid}.csv").exists(), tid
    # every tuning has its resumable study folder
    for c in CONFIGS:
        assert (out / "runs" / f"itae-{c.key}" / "runs.jsonl").exists()
        assert (out / "runs" / f"cps1-ts4-{c.key}" / "runs.jsonl").exists()
    rows = list(csv.reader((out / "tables" / "claims.csv").read_text().splitlines()))
    assert len(rows) - 1 == len(R["findings"])
    assert [r[1] for r in rows[1:]] == [f["verdict"] for f in R["findings"]]
    md = (out / "report.md").read_text()
    assert "12-month window" in md  # the report says what an hour's CPS1 means
    assert R["settings"]["agc_periods_s"] == [4.0] and R["settings"]["horizon_s"] == 600.0


def _scores(R, tuned):
    per = R["scores"]["ts4"]
    return {c.key: per[c.key][tuned]["best"] for c in CONFIGS}


def test_scores_are_numbers_only_for_loops_that_did_not_diverge(study):
    _, _, R = study
    for tuned in ("itae_tuned", "cps1_tuned"):
        for key, b in _scores(R, tuned).items():
            if b["diverged"]:
                assert b["cps1_min"] is None and b["areas"] == {} and "series" not in b
                assert b["verdict"] == "diverged" and b["stable"] is False
            else:
                cps = [a["cps1"] for a in b["areas"].values()]
                assert b["cps1_min"] == min(cps)
                s = b["series"]
                assert s["area"] == b["worst_area"]
                # CPS1 = (2 - mean(CF_minute / eps1^2)) x 100 over the 10 clock minutes
                assert len(s["cf_minute"]) == 10
                assert math.isclose((2.0 - np.mean(s["cf_minute"])) * 100.0, b["cps1_min"], rel_tol=1e-9)
                assert len(s["ace_10min_mw"]) == 1 and b["cps2_min"] is not None
            runs = R["scores"]["ts4"][key][tuned]["runs"]
            assert len(runs) == 2 and all((r["cps1_min"] is None) == r["diverged"] for r in runs)


def test_cps1_tuned_scores_are_the_tuners_values(study):
    """Every run's best, scored by the study, has the CPS1 its tuner computed (runs.jsonl's
    objective is -CPS1); a run whose best diverged has neither."""
    _, _, R = study
    scored = 0
    for c in CONFIGS:
        tun = R["cps1_tuning"]["ts4"][c.key]
        runs = {r["run"]: r for r in R["scores"]["ts4"][c.key]["cps1_tuned"]["runs"]}
        for r in tun["runs"]:
            s = runs[r["run"]]
            if s["diverged"]:
                assert r["tuner_value"] is None or not math.isfinite(r["tuner_value"])
            else:
                assert math.isclose(s["cps1_min"], -r["tuner_value"], rel_tol=1e-12)
                scored += 1
    assert scored >= 1  # I + IPFC and PI + IPFC hold a 4 s AGC at small gains: some run is scored
    for c in CONFIGS:  # the CPS1-tuned best: the run with the highest score that did not diverge
        runs = R["scores"]["ts4"][c.key]["cps1_tuned"]["runs"]
        best = R["scores"]["ts4"][c.key]["cps1_tuned"]["best"]
        ok = [r for r in runs if r["cps1_min"] is not None]
        if ok:
            top = max(ok, key=lambda r: r["cps1_min"])
            assert best["run"] == top["run"] and best["cps1_min"] == top["cps1_min"]
            assert R["cps1_tuning"]["ts4"][c.key]["best"]["run"] == top["run"]


def _tau(R, tuned):
    itae = {k: (d["best"]["objective"] if d["best"]["objective"] is not None else math.inf)
            for k, d in R["itae_tuning"].items()}
    b = _scores(R, tuned)
    keys = [c.key for c in CONFIGS]
    x = np.array([-itae[k] for k in keys])
    y = np.array([b[k]["cps1_min"] if b[k]["cps1_min"] is not None else -math.inf for k in keys])
    scored = int(np.isfinite(y).sum())
    x = np.where(np.isfinite(x), x, np.min(x[np.isfinite(x)]) - 1 if np.isfinite(x).any() else 0)
    y = np.where(np.isfinite(y), y, np.min(y[np.isfinite(y)]) - 1 if np.isfinite(y).any() else 0)
    if np.all(y == y[0]) or np.all(x == x[0]):
        return None, None, scored
    r = kendalltau(x, y, alternative="greater")
    return float(r.statistic), float(r.pvalue), scored


def test_ranking_claims_follow_their_criterion(study):
    _, _, R = study
    F = {f["id"]: f for f in R["findings"]}
    for tuned in ("itae_tuned", "cps1_tuned"):
        f = F[f"survives_{tuned}_ts4"]
        tau, p, scored = _tau(R, tuned)
        assert f["numbers"]["scored"] == scored
        if scored < MIN_SCORED or tau is None:
            assert f["holds"] is None and f["verdict"] == "undecided"
        else:
            assert math.isclose(f["numbers"]["tau"], tau, rel_tol=1e-12)
            assert f["holds"] is (tau >= TAU_SURVIVES and p < R["settings"]["alpha"])
            assert f["verdict"] == ("holds" if f["holds"] else "does not hold")
            assert f"{tau:.3f}" in f["text"]


def test_stability_and_gain_claims(study):
    _, _, R = study
    F = {f["id"]: f for f in R["findings"]}
    div = [k for k, b in _scores(R, "itae_tuned").items() if b["diverged"]]
    unstable = [k for k, b in _scores(R, "itae_tuned").items() if not b["diverged"] and not b["stable"]]
    f = F["sampling_stable_ts4"]
    # stable = the loop's verdict: a best that did not diverge but oscillates does not count
    assert f["holds"] is (not div and not unstable)
    assert f["numbers"]["diverged"] == div and f["numbers"]["not_stable"] == unstable
    for c in CONFIGS:  # 2 runs a side: no rank test decides, and the report says so
        g = F[f"cps1_gain_{c.key}_ts4"]
        assert g["holds"] is None and g["verdict"] == "too few runs"
        assert "too few runs (n = 2)" in g["text"]
    top = R["rankings"]["itae_order"][0]
    s = F["same_best_ts4"]
    c1 = {k: b["cps1_min"] for k, b in _scores(R, "itae_tuned").items()}
    best = max((v for v in c1.values() if v is not None), default=None)
    assert s["holds"] is (None if best is None else c1[top] == best)


def _run(capsys, *argv):
    code = main(["standards-study", *argv])
    err = capsys.readouterr().err
    return code, err


@pytest.mark.parametrize("argv, needle", [
    (["--agc-periods", "0.013"], "--agc-periods/--dt: agc_period 0.013 s is not a whole multiple"),
    (["--agc-periods", "0"], "--agc-periods: 0; need positive AGC cycles"),
    (["--agc-periods", "2,x"], "--agc-periods: '2,x'"),
    (["--agc-periods", "2,2"], "names a cycle twice"),
    (["--horizon", "100"], "--horizon 100 s is too short for CPS1"),
    (["--epsilon10", "-1"], "--epsilon10: -1"),
    (["--runs", "0"], "--runs: 0; need an integer >= 1"),
])
def test_bad_options_exit_2_with_one_line(capsys, tmp_path, argv, needle):
    code, err = _run(capsys, "--quick", "--out", str(tmp_path / "o"), *argv)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("agclab standards-study: error: ") and needle in err, err
    assert not (tmp_path / "o").exists()  # refused before anything is written


def test_unfinished_study_needs_resume(capsys, tmp_path):
    out = tmp_path / "o"
    (out / "runs" / "itae-i").mkdir(parents=True)
    (out / "runs" / "itae-i" / "runs.jsonl").write_text("")
    code, err = _run(capsys, "--quick", "--horizon", "600", "--out", str(out))
    assert code == 2 and "pass --resume to continue it" in err and err.count("\n") == 1
