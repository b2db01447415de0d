"""The DE and PSO optimisers on test functions, their pure update rules, budgets,
repeatability, bounds, infeasible objectives, early termination and the result JSON."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings as hsettings, strategies as st
from hypothesis.extra import numpy as hnp

from agclab.errors import AgclabError
from agclab.tuning import (
    BoundHandling,
    DESettings,
    FMode,
    Optimizer,
    PSOSettings,
    PSOVariant,
    RunResult,
    StopReason,
    Strategy,
    TuningError,
    binomial_crossover,
    differential_evolution,
    fuzzy_f,
    inertia_weight,
    minimize,
    mutation,
    particle_swarm,
    pso_position,
    pso_velocity,
    sample_indices,
    selection,
)
from agclab.tuning.base import accepts_thresholds, apply_bounds


def sphere(X):
    return np.sum(X**2, axis=1)


def rosenbrock(X):
    return np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2, axis=1)


def rastrigin(X):
    return 10.0 * X.shape[1] + np.sum(X**2 - 10.0 * np.cos(2 * np.pi * X), axis=1)


def run(opt, f, lo, hi, seed=0, **kw):
    if opt == "de":
        return differential_evolution(f, lo, hi, DESettings(**kw), seed=seed)
    return particle_swarm(f, lo, hi, PSOSettings(**kw), seed=seed)


# ----------------------------------------------------------------- known optima


@pytest.mark.parametrize("strategy", list(Strategy))
def test_de_sphere(strategy):
    r = run("de", sphere, [-5] * 4, [5] * 4, strategy=strategy, generations=150, CR=0.9)
    assert r.objective < 1e-8
    assert np.allclose(r.x, 0, atol=1e-4)


def test_de_rosenbrock():
    r = run("de", rosenbrock, [-2] * 3, [2] * 3, seed=3, generations=400, CR=0.9,
            strategy=Strategy.BEST_1_BIN)
    assert r.objective < 1e-6
    assert np.allclose(r.x, 1, atol=1e-2)


def test_de_rastrigin():
    # separable, so a low CR lets DE find the global optimum among many local ones
    r = run("de", rastrigin, [-5.12] * 4, [5.12] * 4, seed=2, generations=300, CR=0.1, F=0.5)
    assert r.objective < 1e-6


@pytest.mark.parametrize("variant", list(PSOVariant))
def test_pso_sphere(variant):
    r = run("pso", sphere, [-5] * 4, [5] * 4, variant=variant, generations=200)
    assert r.objective < 1e-8


def test_pso_rosenbrock_and_rastrigin():
    r = run("pso", rosenbrock, [-2] * 2, [2] * 2, seed=1, variant=PSOVariant.CONSTRICTION,
            generations=300)
    assert r.objective < 1e-6
    r = run("pso", rastrigin, [-5.12] * 2, [5.12] * 2, seed=1, generations=200)
    assert r.objective < 1e-6


def test_minimize_dispatch():
    a = minimize(sphere, [-1] * 2, [1] * 2, Optimizer.PSO, PSOSettings(generations=5), seed=1)
    assert a.optimizer is Optimizer.PSO
    b = minimize(sphere, [-1] * 2, [1] * 2, Optimizer.DE, DESettings(generations=5), seed=1)
    assert b.optimizer is Optimizer.DE


# ----------------------------------------------------------------- pure rules by hand

X4 = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0], [2.0, 4.0]])


def test_mutation_rand1_by_hand():
    r = np.array([[1, 2, 3], [0, 3, 2], [3, 1, 0], [2, 0, 1]])
    V, base = mutation(X4, r, 0.5, Strategy.RAND_1_BIN)
    # row 0: x1 + 0.5 (x2 - x3) = (1, 2) + 0.5 ((3, 1) - (2, 4)) = (1.5, 0.5)
    # row 1: x0 + 0.5 (x3 - x2) = (0, 0) + 0.5 (-1, 3)         = (-0.5, 1.5)
    # row 2: x3 + 0.5 (x1 - x0) = (2, 4) + 0.5 (1, 2)          = (2.5, 5)
    # row 3: x2 + 0.5 (x0 - x1) = (3, 1) + 0.5 (-1, -2)        = (2.5, 0)
    assert np.array_equal(V, [[1.5, 0.5], [-0.5, 1.5], [2.5, 5.0], [2.5, 0.0]])
    assert np.array_equal(base, X4[[1, 0, 3, 2]])


def test_mutation_best1_and_current_to_best_by_hand():
    r = np.array([[1, 2], [2, 3], [3, 0], [0, 1]])
    V, _ = mutation(X4, r, np.array([0.5, 1.0, 0.5, 1.0]), Strategy.BEST_1_BIN, best=2)
    # best = (3, 1); row 0: (3,1) + 0.5 ((1,2) - (3,1)) = (2, 1.5)
    # row 1: (3,1) + 1.0 ((3,1) - (2,4)) = (4, -2)
    # row 2: (3,1) + 0.5 ((2,4) - (0,0)) = (4, 3)
    # row 3: (3,1) + 1.0 ((0,0) - (1,2)) = (2, -1)
    assert np.array_equal(V, [[2.0, 1.5], [4.0, -2.0], [4.0, 3.0], [2.0, -1.0]])
    V, base = mutation(X4, r, 0.5, Strategy.CURRENT_TO_BEST_1_BIN, best=2)
    # row 0: (0,0) + 0.5 ((3,1) - (0,0)) + 0.5 ((1,2) - (3,1)) = (0.5, 1)
    # row 3: (2,4) + 0.5 ((3,1) - (2,4)) + 0.5 ((0,0) - (1,2)) = (2, 1.5)
    assert np.array_equal(V[0], [0.5, 1.0])
    assert np.array_equal(V[3], [2.0, 1.5])
    assert np.array_equal(base, X4)


def test_binomial_crossover_by_hand():
    X = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    V = np.array([[9.0, 8.0, 7.0], [6.0, 5.0, 4.0]])
    rand = np.array([[0.99, 0.5, 0.99], [0.1, 0.99, 0.98]])
    jrand = np.array([2, 1])
    U = binomial_crossover(X, V, rand, jrand, 0.98)
    # row 0: j=0 0.99 > CR -> x; j=1 0.5 <= CR -> v; j=2 is jrand -> v
    # row 1: j=0 0.1 -> v; j=1 jrand -> v; j=2 0.98 <= 0.98 -> v
    assert np.array_equal(U, [[0.0, 8.0, 7.0], [6.0, 5.0, 4.0]])
    # CR = 0: only jrand
    U0 = binomial_crossover(X, V, rand, jrand, 0.0)
    assert np.array_equal(U0, [[0.0, 0.0, 7.0], [1.0, 5.0, 1.0]])


def test_selection_keeps_ties_and_rejects_worse():
    assert selection(np.array([1.0, 2.0, np.inf, 3.0]), np.array([1.0, 3.0, np.inf, np.inf])).tolist() == [
        True, False, True, False]


def test_sample_indices_distinct_and_uniform():
    rng = np.random.default_rng(0)
    n = 7
    counts = np.zeros((n, n))
    for _ in range(2000):
        r = sample_indices(rng, n, 3)
        for i in range(n):
            row = r[i]
            assert len(set(row.tolist())) == 3 and i not in row
            counts[i, row] += 1
    off = counts[~np.eye(n, dtype=bool)]
    # each partner appears with probability 3/6 per draw
    assert np.all(np.abs(off / 2000 - 0.5) < 0.05)
    with pytest.raises(TuningError):
        sample_indices(rng, 3, 3)


def test_bounds_rules_by_hand():
    lo, hi = np.array([0.0, 0.0]), np.array([2.0, 2.0])
    V = np.array([[2.5, -0.3], [5.0, -3.0], [1.0, 2.0]])
    R = apply_bounds(V, lo, hi, BoundHandling.REFLECT)
    assert np.allclose(R, [[1.5, 0.3], [1.0, 1.0], [1.0, 2.0]])
    C = apply_bounds(V, lo, hi, BoundHandling.CLIP)
    assert np.array_equal(C, [[2.0, 0.0], [2.0, 0.0], [1.0, 2.0]])
    base = np.ones_like(V)
    u = np.full_like(V, 0.5)
    B = apply_bounds(V, lo, hi, BoundHandling.BOUNCE_BACK, base=base, u=u)
    assert np.allclose(B, [[1.5, 0.5], [1.5, 0.5], [1.0, 2.0]])
    Q = apply_bounds(V, lo, hi, BoundHandling.RANDOM, u=np.full_like(V, 0.25))
    assert np.allclose(Q, [[0.5, 0.5], [0.5, 0.5], [1.0, 2.0]])


@hsettings(max_examples=60, deadline=None)
@given(
    hnp.arrays(np.float64, (5, 3), elements=st.floats(-1e6, 1e6)),
    st.sampled_from(list(BoundHandling)),
)
def test_bounds_rules_always_inside(V, mode):
    lo, hi = np.array([0.0, -1.0, 3.0]), np.array([2.0, 1.0, 3.0])
    base = np.clip(np.zeros_like(V), lo, hi)
    u = np.random.default_rng(0).random(V.shape)
    R = apply_bounds(V, lo, hi, mode, base=base, u=u)
    assert np.all(R >= lo) and np.all(R <= hi)
    inside = (V >= lo) & (V <= hi)
    assert np.array_equal(R[inside], V[inside])


def test_fuzzy_f_and_inertia():
    assert fuzzy_f(0.0) == pytest.approx(0.8)
    assert fuzzy_f(0.25) == pytest.approx(0.65)
    assert fuzzy_f(0.5) == pytest.approx(0.5)
    assert fuzzy_f(0.75) == pytest.approx(0.4)
    assert fuzzy_f(1.0) == pytest.approx(0.3)
    assert inertia_weight(1, 100) == pytest.approx(0.9)
    assert inertia_weight(100, 100) == pytest.approx(0.4)
    assert inertia_weight(50, 99) == pytest.approx(0.9 - 0.5 * 49 / 98)


def test_pso_rules_by_hand():
    V = np.array([[1.0, -1.0]])
    X = np.array([[0.0, 1.0]])
    P = np.array([[1.0, 1.0]])
    g = np.array([2.0, 0.0])
    r1 = np.array([[0.5, 0.5]])
    r2 = np.array([[0.25, 1.0]])
    Vn = pso_velocity(V, X, P, g, 0.5, 2.0, 2.0, r1, r2)
    # 0.5 v + 2*0.5*(p - x) + 2*r2*(g - x) = (0.5 + 1 + 1, -0.5 + 0 - 2) = (2.5, -2.5)
    assert np.allclose(Vn, [[2.5, -2.5]])
    Vc = pso_velocity(V, X, P, g, 0.5, 2.0, 2.0, r1, r2, vmax=np.array([1.0, 1.0]))
    assert np.allclose(Vc, [[1.0, -1.0]])
    Xn, Vw = pso_position(X, Vn, np.array([0.0, 0.0]), np.array([2.0, 2.0]), BoundHandling.CLIP)
    assert np.allclose(Xn, [[2.0, 0.0]]) and np.allclose(Vw, [[0.0, 0.0]])
    Xr, Vr = pso_position(X, Vn, np.array([0.0, 0.0]), np.array([2.0, 2.0]), BoundHandling.REFLECT)
    assert np.allclose(Xr, [[1.5, 1.5]]) and np.allclose(Vr, [[-2.5, 2.5]])


# ----------------------------------------------------------------- budgets


class Counter:
    def __init__(self, f=sphere):
        self.f = f
        self.n = 0
        self.calls = []

    def __call__(self, X):
        self.n += X.shape[0]
        self.calls.append(X.shape[0])
        return self.f(X)


@pytest.mark.parametrize("opt", ["de", "pso"])
def test_exact_evaluation_counts(opt):
    c = Counter()
    size = "pop_size" if opt == "de" else "swarm_size"
    r = run(opt, c, [-1] * 3, [1] * 3, **{size: 12, "generations": 7})
    assert r.evaluations == c.n == 12 + 12 * 7
    assert r.generations == 7 and r.stop_reason is StopReason.GENERATIONS
    assert len(r.history_best) == len(r.history_median) == 8
    assert list(r.history_evaluations) == [12 * (k + 1) for k in range(8)]
    assert r.settings.expected_evaluations == r.evaluations

    c = Counter()
    r = run(opt, c, [-1] * 3, [1] * 3, **{size: 12, "generations": 7, "max_evaluations": 12 + 12 * 3 + 5})
    assert r.evaluations == c.n == 53 and c.calls == [12, 12, 12, 12, 5]
    assert r.generations == 4 and r.stop_reason is StopReason.EVALUATIONS
    c = Counter()
    r = run(opt, c, [-1] * 3, [1] * 3, **{size: 12, "generations": 7, "max_evaluations": 36})
    assert r.evaluations == 36 and r.generations == 2 and r.stop_reason is StopReason.EVALUATIONS

    # the paper's budget: NP + NP * G = 5050
    s = DESettings() if opt == "de" else PSOSettings()
    assert s.expected_evaluations == 5050


@pytest.mark.parametrize("opt", ["de", "pso"])
def test_target_and_callback_stop(opt):
    r = run(opt, sphere, [-5] * 2, [5] * 2, generations=500, target=1e-3)
    assert r.stop_reason is StopReason.TARGET
    assert r.objective <= 1e-3 and r.generations < 500
    assert r.history_best[-1] <= 1e-3 < r.history_best[-2]
    seen = []

    def cb(info):
        seen.append(info)
        return info.generation == 3

    f = differential_evolution if opt == "de" else particle_swarm
    r = f(sphere, [-5] * 2, [5] * 2, seed=1, callback=cb)
    assert r.stop_reason is StopReason.CALLBACK and r.generations == 3
    assert [i.generation for i in seen] == [0, 1, 2, 3]
    assert seen[-1].evaluations == r.evaluations == 200


# ----------------------------------------------------------------- repeatability


ALL_DE = [
    DESettings(generations=20),
    DESettings(generations=20, strategy=Strategy.BEST_1_BIN, f_mode=FMode.DITHER,
               bounds=BoundHandling.BOUNCE_BACK),
    DESettings(generations=20, strategy=Strategy.CURRENT_TO_BEST_1_BIN,
               f_mode=FMode.DITHER_INDIVIDUAL, bounds=BoundHandling.RANDOM),
    DESettings(generations=20, f_mode=FMode.FUZZY, bounds=BoundHandling.CLIP),
]
ALL_PSO = [
    PSOSettings(generations=20),
    PSOSettings(generations=20, variant=PSOVariant.CONSTRICTION, bounds=BoundHandling.REFLECT),
    PSOSettings(generations=20, bounds=BoundHandling.RANDOM),
]


def _strip(r: RunResult) -> dict:
    d = r.to_dict()
    d.pop("wall_s")
    return d


@pytest.mark.parametrize("s", ALL_DE + ALL_PSO, ids=lambda s: type(s).__name__)
def test_same_seed_same_run_other_seed_other_run(s):
    f = differential_evolution if isinstance(s, DESettings) else particle_swarm
    a = f(rastrigin, [-5.12] * 5, [5.12] * 5, s, seed=42)
    b = f(rastrigin, [-5.12] * 5, [5.12] * 5, s, seed=42)
    c = f(rastrigin, [-5.12] * 5, [5.12] * 5, s, seed=43)
    assert _strip(a) == _strip(b)
    assert a.x != c.x
    assert a.seed == 42


@pytest.mark.parametrize("s", ALL_DE + ALL_PSO, ids=lambda s: type(s).__name__)
def test_bounds_never_left(s):
    lo = np.array([0.0, -1.0, 0.02, 0.0])
    hi = np.array([2.0, 1.0, 2.0, 1e-3])

    def f(X):
        assert np.all(X >= lo) and np.all(X <= hi)
        # the optimum lies far outside the box, pulling everything to the walls
        return np.sum((X - np.array([10.0, -10.0, 10.0, 10.0])) ** 2, axis=1)

    fn = differential_evolution if isinstance(s, DESettings) else particle_swarm
    r = fn(f, lo, hi, s, seed=0)
    assert np.all(np.array(r.x) >= lo) and np.all(np.array(r.x) <= hi)


@pytest.mark.parametrize("s", ALL_DE + ALL_PSO, ids=lambda s: type(s).__name__)
def test_mostly_infinite_objective(s):
    # +inf (or NaN) except in a small corner: about 97 % of the box is infeasible
    def f(X):
        v = sphere(X - 0.1)
        v[np.any(X > 0.3, axis=1)] = np.inf
        v[np.any(X > 0.9, axis=1)] = np.nan
        return v

    fn = differential_evolution if isinstance(s, DESettings) else particle_swarm
    r = fn(f, [0] * 3, [1] * 3, s.with_(generations=60), seed=5)
    assert math.isfinite(r.objective) and r.objective < 0.05
    assert all(not math.isnan(v) for v in r.history_best + r.history_median)


@pytest.mark.parametrize("opt", ["de", "pso"])
def test_all_infinite_objective(opt):
    r = run(opt, lambda X: np.full(X.shape[0], np.inf), [0] * 3, [1] * 3, generations=5)
    assert r.objective == math.inf and not r.is_finite
    d = json.loads(r.to_json())
    assert d["objective"] is None
    assert RunResult.from_json(r.to_json()) == r


# ----------------------------------------------------------------- early termination


class Truncating:
    """Sphere with the threshold contract: above its threshold it returns a value
    strictly between the threshold and the true value (a lower bound)."""

    def __init__(self):
        self.thresholds = []
        self.cut = 0

    def __call__(self, X, thresholds=None):
        v = sphere(X)
        if thresholds is None:
            self.thresholds.append(None)
            return v
        self.thresholds.append(np.array(thresholds))
        over = v > thresholds
        self.cut += int(over.sum())
        return np.where(over, thresholds + 0.5 * (v - thresholds), v)


@pytest.mark.parametrize("s", ALL_DE + ALL_PSO, ids=lambda s: type(s).__name__)
def test_thresholds_leave_selection_exact(s):
    fn = differential_evolution if isinstance(s, DESettings) else particle_swarm
    t = Truncating()
    a = fn(t, [-3] * 4, [3] * 4, s, seed=9)
    b = fn(sphere, [-3] * 4, [3] * 4, s, seed=9)
    assert t.cut > 0
    assert t.thresholds[0] is None and all(x is not None for x in t.thresholds[1:])
    assert _strip(a) == _strip(b)


def test_thresholds_are_the_parents_objectives():
    seen = {}

    def f(X, thresholds=None):
        v = sphere(X)
        seen.setdefault("thr", []).append(None if thresholds is None else thresholds.copy())
        seen.setdefault("vals", []).append(v.copy())
        return v

    differential_evolution(f, [-1] * 2, [1] * 2, DESettings(pop_size=6, generations=1), seed=0)
    parents = seen["vals"][0]
    assert np.array_equal(seen["thr"][1], parents)


def test_accepts_thresholds_detection():
    assert accepts_thresholds(lambda X, thresholds=None: X)
    assert accepts_thresholds(lambda X, **kw: X)
    assert not accepts_thresholds(lambda X: X)
    assert not accepts_thresholds(sphere)
    assert accepts_thresholds(Truncating())

    class Declared:
        accepts_thresholds = False

        def __call__(self, X, **kw):
            return sphere(X)

    assert not accepts_thresholds(Declared())


# ----------------------------------------------------------------- results and settings


@pytest.mark.parametrize("s", ALL_DE + ALL_PSO, ids=lambda s: type(s).__name__)
def test_result_json_round_trip(s):
    fn = differential_evolution if isinstance(s, DESettings) else particle_swarm
    r = fn(sphere, [-1, 0], [1, 2], s.with_(generations=3), seed=7, names=["a.K1", "b.T"])
    text = r.to_json()
    d = json.loads(text)
    assert list(d)[:5] == ["seed", "objective", "params", "evaluations", "wall_s"]
    assert list(d["params"]) == ["a.K1", "b.T"]
    back = RunResult.from_json(text)
    assert back == r
    assert back.params == {"a.K1": r.x[0], "b.T": r.x[1]}
    assert r.version


def test_settings_validation():
    for bad in [dict(pop_size=3), dict(F=0.0), dict(F=2.5), dict(CR=1.5), dict(generations=-1),
                dict(max_evaluations=10), dict(dither=(1.0, 0.5)), dict(fuzzy_levels=(1, 2))]:
        with pytest.raises(AgclabError):
            DESettings(**bad)
    DESettings(pop_size=3, strategy=Strategy.BEST_1_BIN)
    for bad in [dict(swarm_size=1), dict(bounds=BoundHandling.BOUNCE_BACK), dict(c1=-1.0),
                dict(vmax_fraction=0.0)]:
        with pytest.raises(AgclabError):
            PSOSettings(**bad)
    c = PSOSettings(variant=PSOVariant.CONSTRICTION)
    assert (c.w_start, c.w_end, c.c1, c.c2) == (0.7298, 0.7298, 1.49618, 1.49618)
    i = PSOSettings()
    assert (i.w_start, i.w_end, i.c1, i.c2) == (0.9, 0.4, 2.0, 2.0)
    d = DESettings()
    assert (d.pop_size, d.generations, d.F, d.CR, d.strategy) == (50, 100, 0.5, 0.98, Strategy.RAND_1_BIN)
    with pytest.raises(TuningError):
        differential_evolution(sphere, [0, 1], [1, 0])
    with pytest.raises(TuningError):
        differential_evolution(lambda X: np.zeros(3), [0, 0], [1, 1])
    with pytest.raises(TuningError):
        differential_evolution(sphere, [0, 0], [1, 1], names=["a"])


def test_init_vectors_are_used():
    r = differential_evolution(sphere, [-1] * 2, [1] * 2, DESettings(generations=0), seed=0,
                               init=[[0.0, 0.0]])
    assert r.objective == 0.0 and r.x == (0.0, 0.0)
