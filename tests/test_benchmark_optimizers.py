"""``agclab benchmark-optimizers`` (issue 11, item 4): the report files, and statistics
that agree with SciPy on the runs that are in the folder.

The statistics are recomputed here from runs/<optimiser>/runs.jsonl independently of
agclab's statistics code (issue 19, item 7): SciPy's friedmanchisquare, kruskal and
mannwhitneyu called here (not through ``agclab.tuning.compare.compare_values``), Vargha and
Delaney's A12 counted pair by pair, and Holm's step-down written out below (not
``agclab.tuning.benchmark.holm``).  Tolerances: the p-values and Holm's products are the
same SciPy calls and the same one multiplication and maximum per p on the same doubles, so
they must be equal exactly; A12 is computed by agclab as ``1 - U/(m n)`` and here as the
pair count over ``m n``, two roundings apart, so to 2 ulp (4.4e-16 absolute on a value in
[0, 1]).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

pytest.importorskip("nevergrad")
pytest.importorskip("pymoo")
pytest.importorskip("cma")

from agclab.cli import main  # noqa: E402
from agclab import I
from agclab.tuning.benchmark import slug  # noqa: E402
from agclab.tuning.benchmark_report import FIGURE_IDS, TABLE_IDS  # noqa: E402
from agclab.tuning.study import read_runs  # noqa: E402

OPTIMIZERS = ["de", "pso", "nevergrad:TwoPointsDE", "pymoo:GA", "cma"]
BASE = ["benchmark-optimizers", "--study", "seed-paper", "--controller", "i", "--ipfc",
        "--optimizers", ",".join(OPTIMIZERS), "--runs", "3", "--max-evaluations", "300", "--pop", "20",
        "--horizon", "5", "--workers", "1", "--no-svg"]


def holm_step_down(ps):
    """Holm (1979), written out: sort the m p-values ascending; the k-th smallest (k = 0..m-1)
    gets (m - k) p_(k), raised to the largest such product before it (step-down: a hypothesis
    is rejected only if every smaller one is), capped at 1; returned in the input order."""
    m = len(ps)
    order = sorted(range(m), key=lambda i: ps[i])
    out = [0.0] * m
    running = 0.0
    for k, i in enumerate(order):
        running = max(running, (m - k) * ps[i])
        out[i] = min(1.0, running)
    return out


def test_holm_step_down_by_hand():
    """The helper on a worked example: sorted 0.005, 0.01, 0.03, 0.04 -> 4 x 0.005 = 0.02,
    3 x 0.01 = 0.03, 2 x 0.03 = 0.06, max(1 x 0.04, 0.06) = 0.06."""
    assert holm_step_down([0.01, 0.04, 0.03, 0.005]) == [0.03, 0.06, 0.06, 0.02]
    assert holm_step_down([0.5, 0.9]) == [1.0, 1.0]


def test_agclabs_holm_is_the_step_down():
    """agclab's holm (what the report calls) against the written-out rule on p-values where
    step-down, Bonferroni and no correction differ (the report's own p-values cannot tell
    them apart: with 3 runs per optimiser the smallest two-sided exact p is 2/C(6, 3) = 0.1,
    so 10 pairs make every adjusted p 1).  Same products and maxima on the same doubles:
    equal exactly."""
    from agclab.tuning.benchmark import holm

    rng = np.random.default_rng(19)
    for m in (1, 2, 5, 10, 23):
        for _ in range(20):
            ps = list(rng.uniform(0.0, 0.2, m) ** 2)
            ps[rng.integers(m)] = ps[0]                 # a tie
            assert list(holm(ps)) == holm_step_down(ps), ps
    assert holm([]).size == 0


def a12_by_pairs(a, b):
    """P(a run of A ends below a run of B) + half the ties: the pair count over m n (unstable
    runs, inf, tie with each other and rank last: inf == inf and inf < x is False)."""
    less = sum(1 for x in a for y in b if x < y)
    ties = sum(1 for x in a for y in b if x == y)
    return (less + 0.5 * ties) / (len(a) * len(b))


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    rc = main(BASE + ["--out", str(out)])
    assert rc == 0
    return out


def test_report_files(bench):
    for f in ("report.html", "report.md", "results.json", "benchmark.json"):
        assert (bench / f).is_file(), f
    for t in TABLE_IDS:
        assert (bench / "tables" / f"{t}.csv").is_file(), t
    for f in FIGURE_IDS:
        assert (bench / "figures" / f"{f}.png").is_file(), f
    html = (bench / "report.html").read_text()
    assert "data:image/png;base64," in html and "Friedman" in html and "Holm" in html
    md = (bench / "report.md").read_text()
    for lab in OPTIMIZERS:
        assert lab in md


def test_same_budget_seeds_and_statistics_as_scipy(bench):
    R = json.loads((bench / "results.json").read_text())
    assert [o["label"] for o in R["optimizers"]] == OPTIMIZERS and R["budget"] == 300
    seeds = None
    samples = []
    for o in R["optimizers"]:
        recs = read_runs(bench / "runs" / slug(o["label"]) / "runs.jsonl")
        assert sorted(recs) == [0, 1, 2]
        s = [recs[k]["seed"] for k in sorted(recs)]
        seeds = seeds or s
        assert s == seeds  # run k has the same seed for every optimiser
        assert all(recs[k]["evaluations"] == 300 for k in recs)
        v = np.array([np.inf if recs[k]["objective"] is None else recs[k]["objective"] for k in sorted(recs)])
        samples.append(v)
        assert o["summary"]["median"] == float(np.median(v))
        assert o["summary"]["q25"] == float(np.percentile(v, 25)) and o["summary"]["q75"] == float(np.percentile(v, 75))
        # best so far after the whole budget is each run's final objective
        assert o["curve"]["median"][-1] == float(np.median(v)) and R["curve_evaluations"][-1] == 300
        assert o["wall_s"]["median"] == float(np.median([recs[k]["wall_s"] for k in sorted(recs)]))
    fr = stats.friedmanchisquare(*samples)
    assert R["friedman"]["statistic"] == float(fr.statistic) and R["friedman"]["p_value"] == float(fr.pvalue)
    assert R["kruskal"]["p_value"] == float(stats.kruskal(*samples).pvalue)
    pairs = [(i, j) for i in range(len(samples)) for j in range(i + 1, len(samples))]
    big = np.nextafter(np.finfo(float).max, 0)      # unstable runs rank last and tie together
    ranked = [np.where(np.isfinite(v), v, big) for v in samples]
    ps = []
    for i, j in pairs:
        a, b = ranked[i], ranked[j]
        ps.append(1.0 if np.all(a == a[0]) and np.all(b == a[0])    # all equal: no evidence
                  else float(stats.mannwhitneyu(a, b, alternative="two-sided").pvalue))
    adj = holm_step_down(ps)
    assert len(R["pairwise"]) == len(pairs) == 10
    assert min(ps) >= 0.1 and adj == [1.0] * 10      # 3 runs: see test_agclabs_holm_is_the_step_down
    for p, pv, ph, (i, j) in zip(R["pairwise"], ps, adj, pairs, strict=True):
        assert (p["a"], p["b"]) == (OPTIMIZERS[i], OPTIMIZERS[j])
        assert p["p_value"] == pv and p["p_holm"] == ph, (p, pv, ph)
        assert abs(p["a12"] - a12_by_pairs(samples[i], samples[j])) <= 2 * np.finfo(float).eps, p
    csv = (bench / "tables" / "summary.csv").read_text().splitlines()
    assert csv[0].startswith("optimiser,runs,stable runs,best,median,Q25,Q75,IQR")
    assert len(csv) == 1 + len(OPTIMIZERS)


def test_resume_and_folder_guards(bench, capsys):
    before = json.loads((bench / "results.json").read_text())
    rc, out, err = run(capsys, *BASE, "--out", str(bench), "--resume")
    assert rc == 0, err
    after = json.loads((bench / "results.json").read_text())
    assert [o["runs"] for o in after["optimizers"]] == [o["runs"] for o in before["optimizers"]]
    assert all(v == 3 for v in after["run_info"]["resumed_runs"].values())
    rc, _, err = run(capsys, *BASE, "--out", str(bench))
    assert rc == 2 and "--resume" in err and err.count("\n") == 1
    argv = list(BASE)
    argv[argv.index("--max-evaluations") + 1] = "200"
    rc, _, err = run(capsys, *argv, "--out", str(bench), "--resume")
    assert rc == 2 and "budget" in err
    rc, _, err = run(capsys, *BASE[:7], "de,nevergrad:Nope", "--out", str(bench / "x"))
    assert rc == 2 and "valid names" in err


def test_dask_gives_the_same_runs(tmp_path):
    pytest.importorskip("distributed")
    from agclab import load_builtin
    from agclab.tuning import build_problem, settings_for
    from agclab.tuning.benchmark import benchmark_optimizers

    problem = build_problem(load_builtin("seed-paper"), I, facts=True, horizon=5.0)
    specs = [settings_for(l, pop_size=10, max_evaluations=60) for l in ("de", "cma")]
    a = benchmark_optimizers(problem, specs, runs=2, out=tmp_path / "a", workers=1)
    b = benchmark_optimizers(problem, specs, runs=2, out=tmp_path / "b", dask="local")
    strip = lambda R: [[{k: v for k, v in r.items() if k != "wall_s"} for r in o["runs"]] for o in R["optimizers"]]
    assert strip(a) == strip(b)
