"""TuningProblem on the seed-paper system: layout, subsets, bounds, robust plants and
the early-termination contract against the simulator."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from agclab import FPID, I, LoadKind, Objective, PI, PID, load_builtin, paper_load
from agclab.compiled import compile_system
from agclab.errors import AgclabError, ParameterError
from agclab.kernel import get_kernels
from agclab.simulate import simulate_population
from agclab.tuning.problem import Aggregate, TuningProblem, build_problem

H = 10.0  # short horizon keeps these tests fast


@pytest.fixture(scope="module")
def system():
    return load_builtin("seed-paper")


@pytest.fixture(scope="module")
def fpid(system):
    return build_problem(system, FPID, facts=True, horizon=H)


def _pop(p, n, seed=0):
    rng = np.random.default_rng(seed)
    return p.lower + rng.random((n, p.dimension)) * (p.upper - p.lower)


def test_layout_and_sizes(system):
    sizes = {I: 12, PI: 15, PID: 18, FPID: 21}
    for kind, d in sizes.items():
        p = build_problem(system, kind, facts=True, horizon=H)
        assert p.dimension == d
        assert p.names[-9:] == ("ipfc1.T", "ipfc1.ka", "ipfc1.kb", "ipfc2.T", "ipfc2.ka",
                                "ipfc2.kb", "ipfc3.T", "ipfc3.ka", "ipfc3.kb")
    p = build_problem(system, FPID, facts=True, horizon=H)
    assert p.names[:4] == ("area1.K1", "area1.K2", "area1.K3", "area1.K4")
    assert np.all(p.lower[:12] == 0) and np.all(p.upper == 2)
    assert np.all(p.lower[12::3] == 0.02)
    assert build_problem(system, I, facts=False, horizon=H).dimension == 3


def test_values_match_the_simulator(system, fpid):
    X = _pop(fpid, 20, seed=4)   # 3 of these 20 diverge within H (5.5 % of the box do)
    res = simulate_population(fpid.compiled, X, fpid.load, horizon=H)
    assert res.stable.any() and not res.stable.all()     # both branches of the +inf rule
    ref = np.where(res.stable, res.objective(Objective.ITAE), np.inf)
    assert np.array_equal(fpid(X), ref)
    iae = TuningProblem(fpid.compiled, fpid.load, objective=Objective.IAE, horizon=H)
    assert np.array_equal(iae(X), np.where(res.stable, res.objective(Objective.IAE), np.inf))


def test_subset_bounds_and_fixed(system):
    cs = compile_system(system, controller=FPID, facts=True)
    p = TuningProblem(cs, paper_load(LoadKind.STEP), horizon=H,
                      tune=["ipfc1.T", "area1.K1", "area2.K3"],
                      bounds={"area1.K1": (0.5, 1.5)}, fixed={"area3.K4": 0.7})
    assert p.names == ("area1.K1", "area2.K3", "ipfc1.T")  # decision-vector order
    assert p.lower.tolist() == [0.5, 0.0, 0.02] and p.upper.tolist() == [1.5, 2.0, 2.0]
    F = p.full([[1.0, 1.1, 0.3]])
    assert F.shape == (1, 21)
    full = p.full_params([1.0, 1.1, 0.3])
    assert list(full) == list(cs.layout.names)
    assert full["area1.K1"] == 1.0 and full["area2.K3"] == 1.1 and full["ipfc1.T"] == 0.3
    assert full["area3.K4"] == 0.7 and full["area2.K1"] == cs.layout.default[4]
    assert p.params([1.0, 1.1, 0.3]) == {"area1.K1": 1.0, "area2.K3": 1.1, "ipfc1.T": 0.3}
    # a population of another width is refused naming the tuned variables (the layout's own
    # check names only the width); one vector is a population of one
    with pytest.raises(ParameterError) as e:
        p.full([[1.0, 1.1]])
    assert str(e.value) == "population must have shape (P, 3) (area1.K1, area2.K3, ipfc1.T), got (1, 2)"
    with pytest.raises(ParameterError) as e:
        cs.layout.population(np.zeros((2, 3, 1)))
    assert str(e.value) == "population must have shape (P, 21), got (2, 3, 1)"
    assert np.array_equal(p.full([1.0, 1.1, 0.3]), F)
    X = cs.layout.population(np.asfortranarray(np.ones((2, 21))))
    assert X.flags.c_contiguous and X.dtype == np.float64 and X.shape == (2, 21)
    ref = simulate_population(cs, F, p.load, horizon=H).objective(Objective.ITAE)
    assert p([[1.0, 1.1, 0.3]])[0] == ref[0]
    for bad in [dict(tune=["nope"]), dict(tune=[]), dict(bounds={"area1.K2": (0, 1)}),
                dict(bounds={"area1.K1": (2, 1)}), dict(fixed={"area1.K1": 1.0}),
                dict(plants=[{"area9.Kp": 1.0}]), dict(horizon=0.015)]:
        kw = dict(tune=["area1.K1"]) | bad
        with pytest.raises(AgclabError):
            TuningProblem(cs, paper_load(LoadKind.STEP), **kw)
    with pytest.raises(ParameterError):
        p.full([[1.0, 2.0]])


def test_threshold_contract_holds(fpid):
    X = _pop(fpid, 40, seed=1)
    exact = fpid(X)
    rng = np.random.default_rng(2)
    fin = np.where(np.isfinite(exact), exact, 5.0)
    thr = fin * rng.uniform(0.2, 1.5, size=fin.size)
    thr[:3] = np.inf
    got = fpid(X, thresholds=thr)
    below = exact <= thr
    assert np.array_equal(got[below], exact[below])
    above = ~below
    assert above.sum() > 5
    assert np.all(got[above] > thr[above])
    assert np.all(got[above] <= exact[above])


def test_candidates_do_not_depend_on_their_neighbours(fpid):
    X = _pop(fpid, 37, seed=3)
    thr = np.full(37, np.inf)
    a = fpid(X, thresholds=thr)
    perm = np.random.default_rng(4).permutation(37)
    b = fpid(X[perm], thresholds=thr)
    assert np.array_equal(a[perm], b)
    assert np.array_equal(a, fpid(X))


def test_robust_mean_and_worst(system):
    cs = compile_system(system, controller=I, facts=True)
    load = paper_load(LoadKind.STEP)
    plants = [{}, {"area1.unit1.Tg": 0.12, "area2.Tp": 15.0}, {"line12.T": 0.06}]
    nominal = TuningProblem(cs, load, horizon=H)
    X = _pop(nominal, 12, seed=5)
    per = []
    for pl in plants:
        res = simulate_population(cs, nominal.full(X), load, horizon=H, plant={k: np.full(12, v) for k, v in pl.items()} or None)
        per.append(np.where(res.stable, res.objective(Objective.ITAE), np.inf))
    per = np.array(per)
    assert np.isinf(per).any() and np.isfinite(per).any()   # unstable plants enter both aggregates
    mean = TuningProblem(cs, load, horizon=H, plants=plants)
    worst = TuningProblem(cs, load, horizon=H, plants=plants, aggregate=Aggregate.WORST)
    assert np.allclose(mean(X), per.mean(axis=0), rtol=1e-12)
    assert np.array_equal(worst(X), per.max(axis=0))
    for p, ex in ((mean, per.mean(axis=0)), (worst, per.max(axis=0))):
        fin = np.where(np.isfinite(ex), ex, 5.0)
        thr = fin * np.linspace(0.3, 1.4, 12)
        got = p(X, thresholds=thr)
        below = ex <= thr
        assert np.allclose(got[below], ex[below], rtol=1e-12)
        assert np.all(got[~below] > thr[~below]) and np.all(got[~below] <= ex[~below] * (1 + 1e-12))


def test_pickle_and_describe(fpid):
    X = _pop(fpid, 5, seed=6)
    fpid(X)  # a used problem (its compiled system caches kernel modules) still pickles
    q = pickle.loads(pickle.dumps(fpid))
    kernel = get_kernels(fpid.compiled, fpid.dt).sim_o0
    compiled = len(kernel.signatures)
    assert np.array_equal(q(X), fpid(X))
    # the unpickled problem's load arrays are read-only like the original's, so numba does not
    # compile a second signature of the kernel for them (what a study pool's workers and Dask
    # workers receive: 4-9 s of compile for FPID + IPFC, once per cache)
    assert not q.load.times.flags.writeable and not q.load.values.flags.writeable
    assert len(kernel.signatures) == compiled == 1
    # and the problem's own read-only arrays, and its layout's, stay read-only (as a new one's)
    for a in (q.lower, q.upper, q.base, q.compiled.layout.lower, q.compiled.layout.upper,
              q.compiled.layout.default):
        assert not a.flags.writeable
    assert np.array_equal(q.lower, fpid.lower) and np.array_equal(q.base, fpid.base)
    d = fpid.describe()
    assert d["names"] == list(fpid.names) and d["objective"] == "itae" and d["horizon"] == H
    assert d["devices"] == ["ipfc1", "ipfc2", "ipfc3"] and d["controllers"] == ["fpid"]
    assert q.describe() == d
