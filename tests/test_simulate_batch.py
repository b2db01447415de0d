"""The batched kernel's bookkeeping: thresholds, lane packing, threads, padding.

What is compared: ``simulate_population`` with and without per-candidate thresholds, with
one and two threads, on permuted populations, on population sizes that leave padding
lanes in the last block (which then runs only its occupied 8-lane sub-blocks), and with
the single-objective kernels of the tuning path (``only=True``).  The kernel advances blocks of candidates in lockstep and packs
the running ones into the fewest blocks whenever some stop (a DE trial above its parent's
objective, or a diverged loop), so a candidate may change lane and block mid-run.  Lanes
never interact, so every number must be *bit-identical* to the unthresholded run: the
tolerance is zero, and a candidate stopped early must report a value above its threshold
and no greater than its full-horizon objective (objectives only grow with time).
"""

from __future__ import annotations

import numpy as np
import pytest

import agclab as ag
from agclab.simulate import Status


@pytest.fixture(scope="module")
def fpid():
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.FPID, facts=True)
    rng = np.random.default_rng(11)
    X = rng.uniform(cs.layout.lower, cs.layout.upper, (150, cs.layout.size))
    load = ag.paper_load(ag.LoadKind.STEP)
    return cs, X, load, ag.simulate_population(cs, X, load, threads=1)


def test_thresholds_keep_complete_candidates_exact(fpid):
    cs, X, load, ref = fpid
    rng = np.random.default_rng(0)
    thr = ref.objectives[:, 0] * rng.choice([0.3, 0.9, 1.5], X.shape[0])
    res = ag.simulate_population(cs, X, load, thresholds=thr, threads=1)
    assert set(np.unique(res.status)) <= {Status.OK, Status.DIVERGED, Status.PRUNED}
    ok = res.status == Status.OK
    pr = res.status == Status.PRUNED
    assert ok.any() and pr.any()
    assert np.array_equal(res.objectives[ok], ref.objectives[ok])
    assert np.all(res.objectives[pr, 0] > thr[pr])
    assert np.all(res.objectives[pr, 0] <= ref.objectives[pr, 0])
    # a candidate is never stopped below its threshold, nor a stable one flagged diverged
    assert np.all(ref.objectives[ok, 0] <= thr[ok])
    assert np.array_equal(res.status == Status.DIVERGED, ref.status == Status.DIVERGED)


def test_permutation_threads_and_padding_do_not_change_numbers(fpid):
    cs, X, load, ref = fpid
    perm = np.random.default_rng(1).permutation(X.shape[0])
    two = ag.simulate_population(cs, X[perm], load, threads=2)
    assert np.array_equal(two.objectives, ref.objectives[perm])
    assert np.array_equal(two.status, ref.status[perm])
    for n in (1, 7, 17, 33):  # padding lanes in the last block
        part = ag.simulate_population(cs, X[:n], load, threads=1)
        assert np.array_equal(part.objectives, ref.objectives[:n])


def test_all_stopped_early_returns_every_candidate(fpid):
    cs, X, load, ref = fpid
    res = ag.simulate_population(cs, X, load, thresholds=0.0, threads=1)
    fin = np.isfinite(ref.objectives[:, 0])
    assert fin.any() and not fin.all()      # the draw holds stable and diverging loops
    assert np.all(res.status[fin] == Status.PRUNED)
    # a loop that diverges late may be stopped first: either outcome, never "complete"
    assert np.all(np.isin(res.status[~fin], [Status.PRUNED, Status.DIVERGED]))
    dv = res.status == Status.DIVERGED
    assert np.all(np.isinf(res.objectives[dv])) and np.all(np.isfinite(res.objectives[~dv]))


@pytest.mark.parametrize("objective", list(ag.Objective))
def test_single_objective_kernel_is_bit_identical(fpid, objective):
    """``only=True`` integrates one objective: the same number to the bit, others NaN."""
    cs, X, load, ref = fpid
    n = 21  # one full block and one with 5 lanes (a single sub-block)
    thr = ref.objectives[:n, objective.index] * np.where(np.arange(n) % 3 == 0, 0.5, 2.0)
    full = ag.simulate_population(cs, X[:n], load, thresholds=thr, objective=objective, threads=1)
    one = ag.simulate_population(cs, X[:n], load, thresholds=thr, objective=objective,
                                 only=True, threads=2)
    assert np.array_equal(one.status, full.status)
    k = objective.index
    assert np.array_equal(one.objectives[:, k], full.objectives[:, k])
    others = np.delete(one.objectives, k, axis=1)
    assert np.all(np.isnan(others))
