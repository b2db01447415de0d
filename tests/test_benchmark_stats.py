"""The statistics of ``benchmark-optimizers`` and ``agclab compare`` without a simulation
(issue 19, items 5 and 7): :mod:`agclab.tuning.benchmark` (``slug``, ``holm``,
``curve_grid``, ``percentiles``, the budget and folder checks, ``analyse``) and
:mod:`agclab.tuning.compare` (``mann_whitney_min_p``, ``too_few_runs``, the Vargha-Delaney
magnitudes, :class:`Comparison`, ``compare_values``, ``compare_dirs``).

Written for the mutation target ``benchmark`` (tools/mutation.py), whose other tests run a
whole benchmark per mutant; every test here is kernel-free: the studies are built from
``RunResult`` records by hand, ``run_study`` and ``load_study`` are replaced by stand-ins.

Expectations are independent of the code under test: SciPy's ``friedmanchisquare``,
``kruskal``, ``mannwhitneyu`` and ``rankdata`` called here, Holm's step-down written out
below, A12 counted pair by pair, numpy's percentiles, and messages and formulas from the
docstrings.  Tolerances: the p-values, statistics and Holm products are the same SciPy calls
and the same multiplications on the same doubles, so they are compared exactly; A12 is
``1 - U/(m n)`` in agclab and the pair count over ``m n`` here, two roundings apart (2 ulp).
"""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import stats

from agclab.tuning import TuningError
from agclab.tuning.base import StopReason
from agclab.tuning.benchmark import (BENCHMARK_FORMAT, analyse, benchmark_optimizers, curve_grid, holm,
                                     percentiles, slug)
from agclab.tuning.compare import (MIN_RUNS, Comparison, compare_dirs, compare_values, mann_whitney_min_p,
                                   too_few_runs)
from agclab.tuning.optimizer import settings_for
from agclab.tuning.result import RunResult
from agclab.tuning.study import StudyError, StudyResult

EPS2 = 2 * np.finfo(float).eps


def holm_step_down(ps):
    """Holm (1979): the k-th smallest p (k = 0..m-1) gets (m - k) p_(k), raised to the
    largest such product before it, capped at 1; in the input order."""
    m = len(ps)
    out = [0.0] * m
    running = 0.0
    for k, i in enumerate(sorted(range(m), key=lambda i: ps[i])):
        running = max(running, (m - k) * ps[i])
        out[i] = min(1.0, running)
    return out


def a12_by_pairs(a, b):
    less = sum(1 for x in a for y in b if x < y)
    ties = sum(1 for x in a for y in b if x == y)
    return (less + 0.5 * ties) / (len(a) * len(b))


# ------------------------------------------------------------------ benchmark.py helpers
def test_slug_replaces_each_run_of_other_characters_by_one_dash():
    """Mutants: the character class, the ``+`` (one dash per character) and the strip."""
    assert slug("nevergrad:NGOpt") == "nevergrad-NGOpt"
    assert slug("pymoo:NSGA2") == "pymoo-NSGA2"
    assert slug("a :/ b") == "a-b"
    assert slug(":fam:x.y_z-1:") == "fam-x.y_z-1"
    assert slug("de") == "de"


def test_holm_keeps_the_input_order_and_caps_at_one():
    """The order of the output is the input's (a mutant that returns the sorted values
    fails), 1 is the cap, one p-value is left unadjusted."""
    ps = [0.04, 0.001, 0.3, 0.02]
    assert list(holm(ps)) == holm_step_down(ps) == [0.08, 0.004, 0.3, 0.06]   # 4x, 3x, 2x, 1x sorted
    assert list(holm([0.7, 0.2])) == [0.7, 0.4]
    assert list(holm([0.3])) == [0.3]
    e = holm([])
    assert e.size == 0 and e.dtype == float


def test_curve_grid_is_rounded_evenly_spaced_evaluation_counts():
    """1 + (E - 1) i / (n - 1), rounded (half to even, as numpy), duplicates dropped; at
    least the two ends.  300 and 200 points: no value falls on a half (199 is prime), so
    Python's round of the closed form is the expectation."""
    g = curve_grid(300)
    assert g.dtype == np.int64 and len(g) == 200
    assert list(g) == [round(1 + 299 * i / 199) for i in range(200)]
    assert list(curve_grid(50)) == list(range(1, 51))           # fewer counts than points
    assert list(curve_grid(10, points=1)) == [1, 10]             # at least both ends
    assert list(curve_grid(10, points=3)) == [1, 6, 10]          # 5.5 rounds to 6
    assert list(curve_grid(1)) == [1]
    assert len(curve_grid(10_000)) == 200                        # CURVE_POINTS


def test_percentiles_of_finite_columns_are_numpys_and_reach_the_largest_value():
    """All-finite columns are numpy's linear percentiles, to the bit (the same call); the
    100th percentile is the largest finite value, not 'unstable' (a ``>=`` in place of
    ``>`` marks it so); an interpolation onto the largest finite value below an unstable run
    is that value; an all-unstable column is unstable everywhere."""
    M = np.array([[3.0, 1.0, np.inf], [1.0, 2.0, np.inf], [2.0, np.inf, np.inf], [5.0, 4.0, np.inf]])
    q0, q30, q50, q100 = percentiles(M, (0, 30, 50, 100))
    col = M[:, 0]
    assert [q0[0], q30[0], q50[0], q100[0]] == [float(np.percentile(col, q)) for q in (0, 30, 50, 100)]
    assert q100[0] == 5.0
    # column 1 sorted: 1, 2, 4, inf; Q0 = 1, Q50 = 3, Q30 = 1 + 0.9 (2 - 1) = 1.9; Q100 unstable
    assert q0[1] == 1.0 and q50[1] == 3.0 and q30[1] == pytest.approx(1.9, abs=EPS2)
    assert math.isinf(q100[1])
    assert all(math.isinf(q[2]) for q in (q0, q30, q50, q100))
    # 1, 2, inf: Q50 falls exactly on 2, the largest finite value
    (m,) = percentiles(np.array([[1.0], [2.0], [np.inf]]), (50,))
    assert m[0] == 2.0


# ------------------------------------------------------------------ benchmark_optimizers' checks
def _settings(label, E=100, pop=10):
    return settings_for(label, pop_size=pop, max_evaluations=E)


class _Problem:
    """Stands in for a TuningProblem: benchmark_optimizers uses only ``describe()`` before
    the (replaced) studies."""

    def __init__(self, desc=None):
        self.desc = desc or {"system": "toy", "objective": "itae"}

    def describe(self):
        return dict(self.desc)


def test_the_optimisers_are_checked_before_anything_runs(tmp_path):
    """None, duplicates (each named once, sorted), unequal budgets (each listed) and an
    alpha outside (0, 1) are refused with these messages (a mutant of the separators, the
    sort or the bounds fails); nothing is written."""
    p = _Problem()
    with pytest.raises(TuningError) as e:
        benchmark_optimizers(p, [], out=tmp_path / "a")
    assert str(e.value) == "optimizers: need at least one optimiser to benchmark"
    dup = [_settings(l) for l in ("pso", "de", "pso", "de", "cma")]
    with pytest.raises(TuningError) as e:
        benchmark_optimizers(p, dup, out=tmp_path / "a")
    assert str(e.value) == "optimizers: de, pso named twice; each optimiser once"
    with pytest.raises(TuningError) as e:
        benchmark_optimizers(p, [_settings("de", 100), _settings("pso", 120, pop=12), _settings("cma", 100)],
                             out=tmp_path / "a")
    assert str(e.value) == ("optimizers: the budgets differ (de 100, pso 120, cma 100); a fair benchmark "
                            "gives every optimiser the same evaluations")
    for alpha in (0.0, 1.0, -0.1, 1.5):
        with pytest.raises(TuningError) as e:
            benchmark_optimizers(p, [_settings("de")], out=tmp_path / "a", alpha=alpha)
        assert str(e.value) == f"alpha: {alpha!r}; need a number in (0, 1)"
    assert not (tmp_path / "a").exists()


def _run(label, objective, seed, improvements, E=100, wall=1.0, stop=StopReason.EVALUATIONS):
    f_end = improvements[-1][1] if improvements else math.inf
    return RunResult(optimizer=label, names=("Ki",), x=(0.5,), objective=objective, evaluations=E,
                     generations=9, stop_reason=stop, history_best=(f_end,) * 10,
                     history_median=(f_end,) * 10, history_evaluations=tuple(range(10, E + 1, 10)),
                     settings=None, lower=(0.0,), upper=(1.0,), seed=seed, wall_s=wall, version="t",
                     improvements=tuple(improvements))


def _study(label, objectives, indices=None, E=100, walls=None, stops=None, seeds=None):
    indices = tuple(range(len(objectives))) if indices is None else tuple(indices)
    runs = []
    for j, (k, f) in enumerate(zip(indices, objectives)):
        imp = [] if not math.isfinite(f) else [(1, f + 10.0), (E // 2, f + 1.0), (E, f)]
        runs.append(_run(label, f, (seeds or indices)[j] + 100, imp, E=E,
                         wall=(walls[j] if walls else 1.0 + j),
                         stop=(stops[j] if stops else StopReason.EVALUATIONS)))
    return StudyResult(problem={}, optimizer=label, settings=_settings(label, E), seed=0, indices=indices,
                       runs=tuple(runs), full_params=tuple({"Ki": 0.5, "Kp": float(k)} for k in indices))


def test_benchmark_optimizers_runs_one_study_per_optimiser_with_the_same_seed_and_guards_its_folder(
        tmp_path, monkeypatch):
    """run_study (replaced) is called once per optimiser in order, into runs/<slug>, with the
    benchmark's seed, run count, resume flag, workers, Dask and lockstep and that
    optimiser's reporter; benchmark.json records format, problem, budget, seed, runs and
    the optimisers; a second call into the folder is refused without --resume, and one that
    differs in the budget or the seed names what differs."""
    import agclab.tuning.benchmark as bm

    calls = []

    def fake_run_study(problem, *, settings, runs, seed, out, resume, workers, dask, lockstep, reporter):
        calls.append(dict(label=settings.label, runs=runs, seed=seed, out=out, resume=resume, workers=workers,
                          dask=dask, lockstep=lockstep, reporter=reporter))
        vals = {"de": [3.0, 1.0, 2.0], "pymoo:GA": [6.0, 5.0, 4.0]}[settings.label]
        return _study(settings.label, vals)

    monkeypatch.setattr(bm, "run_study", fake_run_study)
    opts = [_settings("de"), _settings("pymoo:GA")]
    out = tmp_path / "b"
    R = benchmark_optimizers(_Problem(), opts, runs=3, seed=7, out=out, workers=2, dask=None, lockstep=3,
                             reporter=lambda label: f"rep-{label}", alpha=0.1, command="agclab x")
    assert [c["label"] for c in calls] == ["de", "pymoo:GA"]
    assert [c["out"] for c in calls] == [out / "runs" / "de", out / "runs" / "pymoo-GA"]
    assert all(c["runs"] == 3 and c["seed"] == 7 and c["resume"] is False and c["workers"] == 2
               and c["dask"] is None and c["lockstep"] == 3 for c in calls)
    assert [c["reporter"] for c in calls] == ["rep-de", "rep-pymoo:GA"]
    head = json.loads((out / "benchmark.json").read_text())
    assert head["format"] == BENCHMARK_FORMAT == "agclab-benchmark-optimizers/1"
    assert (head["problem"], head["budget"], head["seed"], head["runs"]) == (_Problem().describe(), 100, 7, 3)
    assert [o["label"] for o in head["optimizers"]] == ["de", "pymoo:GA"]
    assert head["optimizers"][0]["settings"] == opts[0].to_dict()
    from agclab.tuning.base import agclab_version

    assert head["version"] == agclab_version() == R["version"]
    assert R["seed"] == 7 and R["problem"] == _Problem().describe() and R["alpha"] == 0.1
    info = R["run_info"]
    assert (info["workers"], info["dask"], info["lockstep"], info["command"]) == (2, None, 3, "agclab x")
    assert set(info["study_wall_s"]) == {"de", "pymoo:GA"} and info["wall_s"] >= 0.0
    assert info["resumed_runs"] == {"de": 0, "pymoo:GA": 0}
    assert info["environment"]["numpy"] == np.__version__
    # the same benchmark again: refused without resume, run with it
    with pytest.raises(StudyError) as e:
        benchmark_optimizers(_Problem(), opts, runs=3, seed=7, out=out)
    assert str(e.value) == (f"{out}: already holds a benchmark; pass --resume to continue it or choose "
                            "another --out folder")
    calls.clear()
    benchmark_optimizers(_Problem(), opts, runs=3, seed=7, out=out, resume=True)
    assert [c["resume"] for c in calls] == [True, True] and calls[0]["reporter"] is None
    assert calls[0]["lockstep"] == 1 and calls[0]["workers"] is None     # the defaults
    # another budget and seed, or another problem: refused, naming each difference
    other = [_settings("de", 120, pop=12), _settings("pymoo:GA", 120, pop=12)]
    with pytest.raises(StudyError) as e:
        benchmark_optimizers(_Problem(), other, runs=3, seed=8, out=out, resume=True)
    assert str(e.value) == (f"{out}: the folder holds a different benchmark (differs in budget, seed); use "
                            "another --out folder, or the same options to resume")
    with pytest.raises(StudyError) as e:
        benchmark_optimizers(_Problem({"system": "other"}), opts, runs=3, seed=7, out=out, resume=True)
    assert "(differs in problem);" in str(e.value)
    # a different run count is not a different benchmark (resume adds runs)
    benchmark_optimizers(_Problem(), opts, runs=5, seed=7, out=out, resume=True)


# ------------------------------------------------------------------ analyse
def test_analyse_statistics_agree_with_scipy_and_the_definitions():
    """Three optimisers, six runs each (run 6 of the first is not in the others and is left
    out), one unstable run: every statistic recomputed here from the samples."""
    a = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.5]                  # index 6 only here
    b = [11.0, 12.0, 13.0, 14.0, np.inf, np.inf]
    c = [21.0, 12.0, 23.0, 24.0, 25.0, 26.0]
    sa = _study("de", a, walls=[1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0],
                stops=[StopReason.EVALUATIONS] * 5 + [StopReason.TARGET, StopReason.TARGET])
    sb = _study("pso", b)
    sc = _study("cma", c)
    R = analyse([sa, sb, sc], budget=100, alpha=0.05)
    assert R["format"] == BENCHMARK_FORMAT and R["budget"] == 100 and R["runs"] == 6 and R["alpha"] == 0.05
    assert R["curve_evaluations"] == [int(e) for e in curve_grid(100)]
    samples = [np.array(a[:6]), np.array(b), np.array(c)]
    oa, ob, oc = R["optimizers"]
    assert [o["label"] for o in R["optimizers"]] == ["de", "pso", "cma"]
    assert oa["settings"] == _settings("de").to_dict()
    # the summary: numpy's percentiles; an unstable run makes mean, std, worst and Q75 null
    assert oa["summary"] == {"n": 6, "n_finite": 6, "best": 1.0, "mean": 3.5, "median": 3.5,
                             "std": float(np.std(a[:6], ddof=1)), "worst": 6.0,
                             "q25": float(np.percentile(a[:6], 25)), "q75": float(np.percentile(a[:6], 75)),
                             "iqr": float(np.percentile(a[:6], 75) - np.percentile(a[:6], 25))}
    assert ob["summary"]["n_finite"] == 4 and ob["summary"]["worst"] is None and ob["summary"]["median"] == 13.5
    # sorted 11, 12, 13, 14, inf, inf: Q25 at position 1.25 is 12.25, Q75 at 3.75 interpolates towards inf
    assert ob["summary"]["q25"] == 12.25 and ob["summary"]["q75"] is None and ob["summary"]["iqr"] is None
    sc_ = oc["summary"]            # 12, 21, 23, 24, 25, 26: Q25 at 1.25 = 21.5, Q75 at 3.75 = 24.75
    assert (sc_["q25"], sc_["q75"], sc_["iqr"]) == (21.5, 24.75, 3.25)
    # wall times, evaluations, stop reasons, runs
    assert oa["wall_s"] == {"median": 6.0, "mean": 63.0 / 6, "min": 1.0, "max": 32.0, "total": 63.0}
    assert oa["evaluations"] == {"min": 100, "max": 100, "mean": 100.0}
    assert oa["stop_reasons"] == {"evaluations": 5, "target": 1}
    assert [r["run"] for r in oa["runs"]] == list(range(6))
    assert oa["runs"][2] == {"run": 2, "seed": 102, "objective": 3.0, "evaluations": 100, "wall_s": 4.0,
                             "stop_reason": "evaluations", "params": {"Ki": 0.5, "Kp": 2.0}}
    assert ob["runs"][5]["objective"] is None
    # the curves: best so far per run is f + 10 up to e = 49, f + 1 up to 99, f at 100
    grid = curve_grid(100)
    C = np.array([[f + 10.0 if e < 50 else f + 1.0 if e < 100 else f for e in grid] for f in a[:6]])
    assert oa["curve"]["median"] == list(np.median(C, axis=0))
    assert oa["curve"]["min"] == list(C.min(axis=0)) and oa["curve"]["max"] == list(C.max(axis=0))
    assert oa["curve"]["q25"] == list(np.percentile(C, 25, axis=0))
    assert oa["curve"]["q75"] == list(np.percentile(C, 75, axis=0))
    assert ob["curve"]["max"] == [None] * len(grid)                   # run 5 of pso never finite
    # Friedman and Kruskal-Wallis: SciPy on the samples with inf as the largest value
    big = np.nextafter(np.finfo(float).max, 0)
    ranked = [np.where(np.isfinite(v), v, big) for v in samples]
    fr = stats.friedmanchisquare(*ranked)
    ranks = stats.rankdata(np.stack(ranked, axis=1), axis=1)
    assert R["friedman"] == {"test": "friedman", "k": 3, "n_blocks": 6,
                             "mean_ranks": {"de": 1.0, "pso": float(ranks[:, 1].mean()),
                                            "cma": float(ranks[:, 2].mean())},
                             "statistic": float(fr.statistic), "p_value": float(fr.pvalue), "df": 2,
                             "significant": bool(fr.pvalue < 0.05), "note": None}
    # pso ties cma in run 1 (12 = 12): ranks 2.5 and 2.5; pso is last in run 5 (inf)
    assert list(ranks[1]) == [1.0, 2.5, 2.5] and list(ranks[5]) == [1.0, 3.0, 2.0]
    kw = stats.kruskal(*ranked)
    assert R["kruskal"] == {"test": "kruskal-wallis", "k": 3, "statistic": float(kw.statistic),
                            "p_value": float(kw.pvalue), "df": 2, "significant": bool(kw.pvalue < 0.05),
                            "note": None}
    # pairwise: Mann-Whitney, Holm over the three pairs, A12 by counting pairs
    pairs = [(0, 1), (0, 2), (1, 2)]
    labels = ["de", "pso", "cma"]
    ps = [float(stats.mannwhitneyu(ranked[i], ranked[j], alternative="two-sided").pvalue) for i, j in pairs]
    us = [float(stats.mannwhitneyu(ranked[i], ranked[j], alternative="two-sided").statistic) for i, j in pairs]
    adj = holm_step_down(ps)
    assert len(R["pairwise"]) == 3
    for p, (i, j), pv, u, ph in zip(R["pairwise"], pairs, ps, us, adj, strict=True):
        assert (p["a"], p["b"]) == (labels[i], labels[j])
        assert p["p_value"] == pv and p["u"] == u and p["p_holm"] == ph
        a12 = a12_by_pairs(samples[i], samples[j])
        assert abs(p["a12"] - a12) <= EPS2
        assert p["significant"] == (ph < 0.05) and p["note"] is None
        assert p["better"] == ((labels[i] if a12 > 0.5 else labels[j]) if ph < 0.05 else None)
        assert p["median_a"] == float(np.median(samples[i]))
        assert p["median_b"] == (float(np.median(samples[j])))
    assert R["pairwise"][0]["significant"] and R["pairwise"][0]["better"] == "de"     # complete separation
    assert R["pairwise"][0]["magnitude"] == "large"
    # the ranking: by median (de 3.5, pso 13.5, cma 23.5)
    assert R["ranking"] == ["de", "pso", "cma"]


def test_analyse_ranks_ties_in_median_by_mean_rank_then_label():
    """Equal medians: the lower mean rank first; equal both: the label's order."""
    R = analyse([_study("pso", [1.0, 5.0, 9.0]), _study("de", [2.0, 5.0, 8.0]), _study("cma", [3.0, 5.0, 7.0])],
                budget=100)
    # per run the ranks are (1, 2, 3), (2, 2, 2), (3, 2, 1): mean ranks all 2 -> by label
    assert R["friedman"]["mean_ranks"] == {"pso": 2.0, "de": 2.0, "cma": 2.0}
    assert R["ranking"] == ["cma", "de", "pso"]
    R = analyse([_study("pso", [1.0, 5.0, 10.0]), _study("de", [2.0, 5.0, 3.0])], budget=100)
    # medians 5 and 3 -> de first
    assert R["ranking"] == ["de", "pso"]
    R = analyse([_study("pso", [4.0, 5.0, 6.0]),
                 _study("de", [1.0, 5.0, 9.0])], budget=100)
    # equal medians 5; mean ranks: pso (2, 1.5, 1) -> 1.5, de (1, 1.5, 2) -> 1.5 -> label
    assert R["ranking"] == ["de", "pso"]
    R = analyse([_study("de", [4.0, 5.0, 9.0]), _study("pso", [1.0, 5.0, 6.0]), _study("cma", [2.0, 5.0, 7.0])],
                budget=100)
    # medians all 5; mean ranks de (3, 2, 3) 8/3, pso (1, 2, 1) 4/3, cma (2, 2, 2) 2
    assert R["ranking"] == ["pso", "cma", "de"]


def test_analyse_with_too_few_runs_or_optimisers_says_so():
    """Three runs: Friedman and Kruskal-Wallis carry the too-few-runs note and are never
    significant; two optimisers: no Friedman test, its note; identical samples: statistic
    0 and p 1 without calling SciPy (which has no answer for them); no common run index or
    no study: refused."""
    R = analyse([_study("de", [1.0, 2.0, 3.0]), _study("pso", [4.0, 5.0, 6.0]), _study("cma", [7.0, 8.0, 9.0])],
                budget=100)
    note = "too few runs (n = 3) for this test"
    assert R["friedman"]["note"] == note and R["friedman"]["significant"] is False
    assert R["friedman"]["p_value"] == float(stats.friedmanchisquare([1, 2, 3], [4, 5, 6], [7, 8, 9]).pvalue)
    assert R["kruskal"]["note"] == note and R["kruskal"]["significant"] is False
    assert R["kruskal"]["p_value"] < 0.05                                  # small, but n = 3
    assert all(p["note"] == note and not p["significant"] and p["better"] is None for p in R["pairwise"])
    two = analyse([_study("de", [1.0, 2.0, 3.0, 4.0, 5.0]), _study("pso", [6.0, 7.0, 8.0, 9.0, 10.0])],
                  budget=100)
    assert two["friedman"] == {"test": "friedman", "k": 2, "n_blocks": 5, "mean_ranks": {"de": 1.0, "pso": 2.0},
                               "statistic": None, "p_value": None, "df": 1, "significant": None,
                               "note": "the Friedman test needs at least 3 optimisers and 2 runs"}
    assert two["kruskal"]["significant"] is True and two["kruskal"]["note"] is None
    assert two["pairwise"][0]["significant"] and two["pairwise"][0]["better"] == "de"
    assert two["pairwise"][0]["p_holm"] == two["pairwise"][0]["p_value"] == 2 / math.comb(10, 5)
    one_run = analyse([_study(l, [float(i)]) for i, l in enumerate(("de", "pso", "cma"))], budget=100)
    assert one_run["friedman"]["statistic"] is None and one_run["friedman"]["df"] == 2
    same = analyse([_study(l, [1.0, 2.0, 3.0, 4.0, 5.0]) for l in ("de", "pso", "cma")], budget=100)
    assert (same["friedman"]["statistic"], same["friedman"]["p_value"]) == (0.0, 1.0)
    assert same["kruskal"]["statistic"] == float(stats.kruskal([1, 2, 3, 4, 5], [1, 2, 3, 4, 5],
                                                               [1, 2, 3, 4, 5]).statistic) == 0.0
    flat = analyse([_study(l, [2.0] * 5) for l in ("de", "pso", "cma")], budget=100)
    assert (flat["friedman"]["statistic"], flat["friedman"]["p_value"]) == (0.0, 1.0)
    assert (flat["kruskal"]["statistic"], flat["kruskal"]["p_value"]) == (0.0, 1.0)
    assert not flat["friedman"]["significant"] and not flat["kruskal"]["significant"]
    with pytest.raises(StudyError) as e:
        analyse([_study("de", [1.0], indices=[0]), _study("pso", [1.0], indices=[1])], budget=100)
    assert str(e.value) == "benchmark: the optimisers have no run index in common"
    with pytest.raises(TuningError) as e:
        analyse([], budget=100)
    assert str(e.value) == "analyse: no studies"


def test_analyse_picks_the_common_runs_by_index_not_position():
    """Study B holds runs 2, 3, 5 and A runs 0..5: the samples are A's runs 2, 3, 5."""
    sa = _study("de", [9.0, 9.0, 1.0, 2.0, 9.0, 3.0])
    sb = _study("pso", [4.0, 5.0, 6.0], indices=[2, 3, 5])
    R = analyse([sa, sb], budget=100)
    assert R["runs"] == 3
    assert [r["objective"] for r in R["optimizers"][0]["runs"]] == [1.0, 2.0, 3.0]
    assert [r["run"] for r in R["optimizers"][1]["runs"]] == [2, 3, 5]
    assert R["optimizers"][1]["runs"][0]["params"] == {"Ki": 0.5, "Kp": 2.0}


# ------------------------------------------------------------------ compare.py
def test_mann_whitney_min_p_and_too_few_runs():
    """2 / C(m + n, m), capped at 1; the note at fewer than MIN_RUNS = 5 runs in the smaller
    group, or when that p is not below alpha (equal to alpha cannot be significant)."""
    assert MIN_RUNS == 5
    assert mann_whitney_min_p(3, 3) == 2 / 20 and mann_whitney_min_p(2, 5) == 2 / 21
    assert mann_whitney_min_p(1, 1) == 1.0 and mann_whitney_min_p(1, 0) == 1.0
    assert too_few_runs([4, 9], 0.05) == "too few runs (n = 4) for this test"
    assert too_few_runs([9, 4], 0.05, 1e-9) == "too few runs (n = 4) for this test"
    assert too_few_runs([], 0.05) == "too few runs (n = 0) for this test"
    assert too_few_runs([5, 6], 0.05) is None and too_few_runs([5], 0.05, 0.049) is None
    p = mann_whitney_min_p(5, 5)
    assert too_few_runs([5, 5], p, p) == (f"too few runs (n = 5) for this test: its smallest possible p is "
                                          f"{p:.3g}, not below alpha = {p:g}")


def _cmp(a12=0.5, p=0.01, n=(5, 5), alpha=0.05):
    return Comparison(a=(1.0,) * n[0], b=(2.0,) * n[1], u=0.0, p_value=p, a12=a12, rank_biserial=2 * a12 - 1,
                      alpha=alpha)


def test_magnitude_thresholds_of_vargha_and_delaney():
    """|A - 0.5| below 0.06 negligible, below 0.14 small, below 0.21 medium, else large; on
    both sides of 0.5.  0.44 and 0.64 are exactly 0.06 and 0.14 from 0.5 in doubles (0.5 -
    0.44 == 0.06, 0.64 - 0.5 == 0.14), so they are on the upper class; 0.21 is no double's
    distance from 0.5."""
    cases = {0.5: "negligible", 0.5401: "negligible", 0.46: "negligible", 0.44: "small", 0.6: "small",
             0.37: "small", 0.64: "medium", 0.36: "medium", 0.7: "medium", 0.3: "medium", 0.72: "large",
             0.28: "large", 1.0: "large", 0.0: "large"}
    assert 0.5 - 0.44 == 0.06 and 0.64 - 0.5 == 0.14
    for a12, mag in cases.items():
        assert _cmp(a12).magnitude == mag, a12


def test_comparison_significance_needs_p_below_alpha_and_enough_runs():
    assert _cmp(0.9, p=0.0499).significant and _cmp(0.9, p=0.0499).better == "a"
    assert _cmp(0.1, p=0.0499).better == "b"
    assert not _cmp(0.9, p=0.05).significant and _cmp(0.9, p=0.05).better is None
    assert not _cmp(0.9, p=1e-9, n=(4, 9)).significant                 # too few runs
    assert not _cmp(0.9, p=0.0001, alpha=0.001).significant             # 2/252 cannot reach 0.001
    assert _cmp(0.9, p=0.0001, n=(8, 8), alpha=0.001).significant


def test_comparison_verdicts_and_dict():
    """The three sentences, and the dict's fields, written out."""
    c = Comparison(a=(1.0, 2.0, 3.0, 4.0, 5.0), b=(6.0, 7.0, 8.0, 9.0, math.inf), u=0.0, p_value=2 / 252,
                   a12=1.0, rank_biserial=1.0, alpha=0.05, objective="itae", warnings=("w",),
                   label_a="A (de)", label_b="B (pso)", info=("i",))
    head = ("Mann-Whitney U = 0, p = 0.00794 (two-sided, n = 5 and 5); P(A < B) = 1.000, rank-biserial "
            "r = +1.000 (large).")
    assert c.verdict() == head + " A (de) ends lower (better) at alpha = 0.05."
    d = c.to_dict()
    assert d == {"objective": "itae",
                 "a": {"label": "A (de)", "objectives": [1.0, 2.0, 3.0, 4.0, 5.0],
                       "summary": {"n": 5, "n_finite": 5, "best": 1.0, "mean": 3.0, "median": 3.0,
                                   "std": float(np.std([1, 2, 3, 4, 5], ddof=1)), "worst": 5.0}},
                 "b": {"label": "B (pso)", "objectives": [6.0, 7.0, 8.0, 9.0, None],
                       "summary": {"n": 5, "n_finite": 4, "best": 6.0, "mean": None, "median": 8.0, "std": None,
                                   "worst": None}},
                 "test": "mann-whitney-u two-sided", "u": 0.0, "p_value": 2 / 252, "a12": 1.0,
                 "rank_biserial": 1.0, "magnitude": "large", "alpha": 0.05, "significant": True, "better": "a",
                 "note": None, "warnings": ["w"], "info": ["i"]}
    json.dumps(d, allow_nan=False)
    r = Comparison(a=c.b, b=c.a, u=25.0, p_value=2 / 252, a12=0.0, rank_biserial=-1.0, label_a="A (de)",
                   label_b="B (pso)")
    assert r.verdict().endswith(" B (pso) ends lower (better) at alpha = 0.05.")
    assert "r = -1.000 (large)" in r.verdict()
    n = Comparison(a=c.a, b=c.b, u=10.5, p_value=0.6, a12=0.58, rank_biserial=0.16, alpha=0.1)
    assert n.verdict() == ("Mann-Whitney U = 10.5, p = 0.6 (two-sided, n = 5 and 5); P(A < B) = 0.580, "
                           "rank-biserial r = +0.160 (small). No significant difference at alpha = 0.1.")
    assert n.to_dict()["better"] is None and n.to_dict()["objective"] is None and n.to_dict()["alpha"] == 0.1


def test_compare_values_against_scipy_with_unstable_runs_and_constant_samples():
    """Unstable runs (inf) rank last and tie with each other: U and p are SciPy's on the
    samples with inf replaced by one huge number; the samples are kept as given (inf); A12
    = 1 - U/(m n) agrees with the pair count.  Two constant samples at different values are
    SciPy's case (U = 0), not 'no evidence'; only all values equal gives U = m n / 2, p = 1."""
    a = [1.0, np.inf, 3.0, np.inf, 0.5]
    b = [np.inf, 2.0, 2.5, 0.7, np.inf, 4.0]
    big = np.nextafter(np.finfo(float).max, 0)
    ref = stats.mannwhitneyu(np.where(np.isfinite(a), a, big), np.where(np.isfinite(b), b, big),
                             alternative="two-sided")
    c = compare_values(a, b, alpha=0.2, objective="itae", warnings=["w"], label_a="x", label_b="y", info=["i"])
    assert c.u == float(ref.statistic) and c.p_value == float(ref.pvalue)
    assert abs(c.a12 - a12_by_pairs(a, b)) <= EPS2 and c.rank_biserial == 2 * c.a12 - 1
    assert c.a == tuple(a) and c.b == tuple(b)
    assert (c.alpha, c.objective, c.warnings, c.label_a, c.label_b, c.info) == (0.2, "itae", ("w",), "x", "y",
                                                                                ("i",))
    sep = compare_values([1.0] * 5, [2.0] * 5)
    ref = stats.mannwhitneyu([1.0] * 5, [2.0] * 5, alternative="two-sided")
    assert sep.u == 0.0 == float(ref.statistic) and sep.p_value == float(ref.pvalue) and sep.a12 == 1.0
    eq = compare_values([np.inf, np.inf], [np.inf, np.inf, np.inf])
    assert (eq.u, eq.p_value, eq.a12, eq.rank_biserial) == (3.0, 1.0, 0.5, 0.0)
    for x, y in (([], [1.0]), ([1.0], [])):
        with pytest.raises(StudyError) as e:
            compare_values(x, y)
        assert str(e.value) == "compare: both studies need at least one finished run"


def _fake_study(objectives, optimizer="de", n_objectives=1, **problem):
    base = {"objective": "itae", "horizon": 30.0, "dt": 0.01, "load_sha256": "L", "controllers": ["i"],
            "devices": [], "plant_sha256": "P", "system": "seed-paper", "system_sha256": "S"}
    base.update(problem)
    base = {k: v for k, v in base.items() if v is not None}
    return SimpleNamespace(settings=SimpleNamespace(n_objectives=n_objectives), problem=base,
                           optimizer=optimizer, objectives=np.array(objectives, dtype=float))


def _compare(monkeypatch, A, B, **kw):
    import agclab.tuning.compare as cm

    import agclab.tuning.records as rec
    from agclab.tuning.identity import IDENTITY_FORMAT

    monkeypatch.setattr(cm, "load_study", lambda d: {"a": A, "b": B}[str(d)])
    # both folders of today's identity format (their plants compared by hash; the
    # cross-format case is tests/test_study_identity.py's)
    monkeypatch.setattr(rec, "read_header", lambda path: {"format": IDENTITY_FORMAT})
    return compare_dirs("a", "b", **kw)


def test_compare_dirs_states_what_differs(monkeypatch):
    """compare_dirs with load_study replaced: the warnings (objective, horizon, step, load,
    plant) and the info lines (controllers, devices, optimisers, a plant that cannot be
    compared), the labels and the objective, each message written out."""
    A = _fake_study([1.0, 2.0, 3.0, 4.0, 5.0], "de", controllers=["i", "pi"])
    B = _fake_study([6.0, 7.0, 8.0, 9.0, 10.0], "pso", controllers=["pi", "i"])
    c = _compare(monkeypatch, A, B, alpha=0.01)
    assert c.warnings == () and c.info == ("the optimisers differ: de vs pso",)
    assert c.objective == "itae" and c.alpha == 0.01 and c.label_a == "A (de, i+pi)" and c.label_b == "B (pso, pi+i)"
    assert c.a == (1.0, 2.0, 3.0, 4.0, 5.0) and c.better == "a"
    B = _fake_study([6.0] * 5, "de", objective="ise", horizon=60.0, dt=0.005, load_sha256="M", plant_sha256="Q",
                    system="two-area", controllers=["pid"], devices=["ipfc"])
    c = _compare(monkeypatch, A, B)
    assert c.warnings == ("the studies differ in objective: 'itae' vs 'ise'",
                          "the studies differ in horizon: 30.0 vs 60.0",
                          "the studies differ in dt: 0.01 vs 0.005",
                          "the studies differ in load: 'L' vs 'M'",
                          "the studies differ in system (the plant: areas, units, lines, storage or sources): "
                          "'seed-paper' (P) vs 'two-area' (Q)")
    assert c.info == ("the controllers differ: i+pi vs pid (what this comparison compares)",
                      "the FACTS devices in the loop differ: none vs ipfc (what this comparison compares)")
    assert c.objective is None and c.label_b == "B (de, pid)"
    # devices compared in order; no controllers is "none"
    A = _fake_study([1.0], devices=["tcsc", "ipfc"], controllers=[])
    B = _fake_study([2.0], devices=["ipfc", "tcsc"], controllers=["i"])
    c = _compare(monkeypatch, A, B)
    assert c.info == ("the controllers differ: none vs i (what this comparison compares)",
                      "the FACTS devices in the loop differ: tcsc, ipfc vs ipfc, tcsc (what this comparison "
                      "compares)")
    assert c.label_a == "A (de, )"


def test_compare_dirs_without_plant_hashes_falls_back_to_the_system_hash(monkeypatch):
    """A folder without plant_sha256 (on either side): the systems' hashes are compared when
    the loops (controllers, devices) are the same; otherwise the plant cannot be told
    apart from the loop, and info says so."""
    A = _fake_study([1.0], plant_sha256=None, system_sha256="S1")
    B = _fake_study([2.0], system_sha256="S2")
    assert _compare(monkeypatch, A, B).warnings == ("the studies differ in system: 'S1' vs 'S2'",)
    assert _compare(monkeypatch, B, A).warnings == ("the studies differ in system: 'S2' vs 'S1'",)
    assert _compare(monkeypatch, A, _fake_study([2.0], system_sha256="S1")).warnings == ()
    B = _fake_study([2.0], system_sha256="S2", devices=["ipfc"])
    c = _compare(monkeypatch, A, B)
    assert c.warnings == ()
    assert c.info[0] == ("the plants could not be compared (a study folder from before agclab recorded "
                         "plant_sha256); compare system names: 'seed-paper' vs 'seed-paper'")
    B = _fake_study([2.0], system_sha256="S2", controllers=["pi"])
    assert _compare(monkeypatch, A, B).info[0].startswith("the plants could not be compared")
    # both plant hashes present and equal: the systems' hashes are not looked at
    assert _compare(monkeypatch, _fake_study([1.0], system_sha256="S1"),
                    _fake_study([2.0], system_sha256="S2")).warnings == ()


def test_compare_dirs_refuses_a_multi_objective_study(monkeypatch):
    for A, B, who in ((_fake_study([1.0], n_objectives=2), _fake_study([1.0]), "a"),
                      (_fake_study([1.0]), _fake_study([1.0], n_objectives=3), "b")):
        with pytest.raises(StudyError) as e:
            _compare(monkeypatch, A, B)
        assert str(e.value) == (f"{who}: a multi-objective study (its result is the front in pareto.json); "
                                "compare takes two single-objective studies")


def test_the_environment_record_names_python_the_platform_and_each_librarys_version(monkeypatch):
    """results.json's environment: Python's and the platform's strings, agclab's version,
    and for each of numpy, scipy, numba, nevergrad, pymoo and cma the imported module's
    ``__version__``, else the installed distribution's version, else nothing."""
    import platform
    import sys
    import types
    from importlib.metadata import PackageNotFoundError, version

    from agclab.tuning.base import agclab_version
    from agclab.tuning.benchmark import _environment

    def installed(name):
        try:
            return version(name)
        except PackageNotFoundError:
            return None

    monkeypatch.setitem(sys.modules, "numba", types.SimpleNamespace(__version__="9.9.9"))   # imported: its own
    monkeypatch.setitem(sys.modules, "scipy", types.SimpleNamespace())                       # no __version__
    monkeypatch.delitem(sys.modules, "cma", raising=False)                                   # not imported
    env = _environment()
    want = {"python": platform.python_version(), "platform": platform.platform(), "agclab": agclab_version(),
            "numpy": np.__version__, "numba": "9.9.9"}
    for mod in ("scipy", "nevergrad", "pymoo", "cma"):
        if installed(mod) is not None:
            want[mod] = installed(mod)
    assert env == want
    assert list(env)[:3] == ["python", "platform", "agclab"]
    import importlib.metadata

    def missing(name):
        raise PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "version", missing)
    monkeypatch.delitem(sys.modules, "pymoo", raising=False)
    env = _environment()
    assert "pymoo" not in env and "cma" not in env and "scipy" not in env and env["numba"] == "9.9.9"


def test_compare_dirs_edge_cases_of_the_loop_and_the_labels(monkeypatch):
    """Settings without ``n_objectives`` (an older or a user's family) are single-objective;
    the same devices on both sides are the same loop (no info line; a missing plant hash
    then falls back to the system hash); a side without controllers or devices is "none"
    in the info and empty in its label, several are joined by "+" and ", "."""
    A = _fake_study([1.0], plant_sha256=None, system_sha256="S1", devices=["ipfc"])
    B = _fake_study([2.0], system_sha256="S2", devices=["ipfc"])
    A.settings = SimpleNamespace()
    c = _compare(monkeypatch, A, B)
    assert c.warnings == ("the studies differ in system: 'S1' vs 'S2'",) and c.info == ()
    assert c.alpha == 0.05                                    # the default
    A = _fake_study([1.0], controllers=["pid"], devices=["ipfc", "tcsc"])
    B = _fake_study([2.0], controllers=None, devices=None)
    c = _compare(monkeypatch, A, B)
    assert c.info == ("the controllers differ: pid vs none (what this comparison compares)",
                      "the FACTS devices in the loop differ: ipfc, tcsc vs none (what this comparison compares)")
    assert (c.label_a, c.label_b) == ("A (de, pid)", "B (de, )")
    c = _compare(monkeypatch, B, _fake_study([2.0], controllers=["i", "pi"]))
    assert c.info[0] == "the controllers differ: none vs i+pi (what this comparison compares)"
    assert (c.label_a, c.label_b) == ("A (de, )", "B (de, i+pi)")


def test_slug_strips_dashes_only():
    assert slug(":XNES:") == "XNES" and slug("x:X") == "x-X"


def test_benchmark_defaults_problem_dask_and_the_run_info(tmp_path, monkeypatch):
    """Without runs, seed and command: 30 runs of seed 0 and an empty command; the problem
    and the Dask address reach run_study as given; the wall times are each study's and
    the whole call's (between 0 and the call's duration); the folder's format is checked
    like the rest of its header; finished_at is an ISO-8601 UTC time."""
    import re
    import time as _time

    import agclab.tuning.benchmark as bm

    problem = _Problem()
    seen = []

    def fake_run_study(p, *, settings, runs, seed, out, resume, workers, dask, lockstep, reporter):
        seen.append((p, runs, seed, dask))
        return _study(settings.label, [1.0, 2.0, 3.0])

    monkeypatch.setattr(bm, "run_study", fake_run_study)
    t0 = _time.perf_counter()
    R = benchmark_optimizers(problem, [_settings("de"), _settings("pso")], out=tmp_path / "b", dask="tcp://x:1")
    took = _time.perf_counter() - t0
    assert seen == [(problem, 30, 0, "tcp://x:1")] * 2
    info = R["run_info"]
    assert info["command"] == "" and info["dask"] == "tcp://x:1"
    assert 0.0 <= info["wall_s"] <= took
    assert all(isinstance(v, float) and 0.0 <= v <= info["wall_s"] for v in info["study_wall_s"].values())
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", info["finished_at"])
    head_p = tmp_path / "b" / "benchmark.json"
    head = json.loads(head_p.read_text())
    head["format"] = "agclab-benchmark-optimizers/0"
    head_p.write_text(json.dumps(head))
    with pytest.raises(StudyError) as e:
        benchmark_optimizers(problem, [_settings("de"), _settings("pso")], out=tmp_path / "b", resume=True)
    assert "(differs in format);" in str(e.value)


def test_analyse_at_two_runs_alpha_on_the_boundary_and_the_better_second():
    """Friedman runs from 2 runs (k = 3); a p-value equal to alpha is not significant
    (alpha is passed to each pairwise test too: at alpha = 0.001 five runs cannot decide,
    and the pair's note says so); when the second of a pair is better it is named."""
    R = analyse([_study(l, v) for l, v in (("de", [1.0, 2.0]), ("pso", [3.0, 5.0]), ("cma", [4.0, 6.0]))],
                budget=100)
    fr = stats.friedmanchisquare([1.0, 2.0], [3.0, 5.0], [4.0, 6.0])
    assert R["friedman"]["statistic"] == float(fr.statistic) and R["friedman"]["p_value"] == float(fr.pvalue)
    five = [("pso", [11.0, 12.0, 13.0, 14.0, 15.0]), ("de", [1.0, 2.0, 3.0, 4.0, 5.0]),
            ("cma", [21.0, 22.0, 23.0, 24.0, 25.0])]
    R = analyse([_study(l, v) for l, v in five], budget=100)
    p01 = R["pairwise"][0]
    assert (p01["a"], p01["b"], p01["significant"], p01["better"]) == ("pso", "de", True, "de")
    fp, kp, ph = R["friedman"]["p_value"], R["kruskal"]["p_value"], p01["p_holm"]
    for alpha, key in ((fp, "friedman"), (kp, "kruskal")):
        assert analyse([_study(l, v) for l, v in five], budget=100, alpha=alpha)[key]["significant"] is False
    assert analyse([_study(l, v) for l, v in five], budget=100, alpha=ph)["pairwise"][0]["significant"] is False
    strict = analyse([_study(l, v) for l, v in five], budget=100, alpha=0.001)
    assert strict["pairwise"][0]["note"] == (f"too few runs (n = 5) for this test: its smallest possible p is "
                                             f"{2 / 252:.3g}, not below alpha = 0.001")


def test_holm_caps_a_product_above_one_and_compare_values_default_labels():
    assert list(holm([0.6, 0.9])) == [1.0, 1.0]          # 2 x 0.6 = 1.2, capped
    c = compare_values([1.0, 2.0], [3.0, 4.0])
    assert (c.label_a, c.label_b, c.alpha, c.objective, c.warnings, c.info) == ("A", "B", 0.05, None, (), ())
