"""DE and PSO replayed step by step from their documented algorithms, and the settings'
and helpers' contracts.

What is compared
----------------
``de_steps`` and ``pso_steps`` are driven by hand (ask/tell) on a shifted sphere with an
infeasible (+inf) region, and every population they ask for is compared with a replay
written here from the module docstrings of :mod:`agclab.tuning.de` and
:mod:`agclab.tuning.pso` -- not from their code: the same seed's
``numpy.random.default_rng`` is consumed in the documented order (DE: the F draws, one
``integers`` call per partner column, crossover uniforms, j_rand, bound-handling
uniforms; PSO: r1, r2, bound-handling uniforms), and the update equations, bound rules
(reflect, bounce-back, clip, random), crossover, greedy selection (ties to the trial),
personal-best rule (strictly better, or the old best infinite), inertia schedule,
velocity clamp, fuzzy-adapted F, ``init`` rows, evaluation budgets and targets are
written again.  The thresholds each optimiser passes (parents' values / personal bests)
and the final :class:`RunResult` (best vector, objective, histories, counts, stop
reason) must match too.  The bounds have a non-zero lower bound, ranges below and above
1 and one fixed variable (lower == upper), and the replays run with warnings as errors.

Tolerance: the replay may order a few floating-point operations differently (the
fuzzy F, the reflection), so vectors are compared to 1e-12 absolute on ranges of order
1 (measured: 0 in every case here, the replay happens to be bit-identical); counts,
stop reasons and selections exactly.

The mutation run of tools/mutation.py (docs/testing.md) found which of these were
missing: the tests of ``test_tuning_optimizers.py`` converge on test functions whatever
F, the inertia schedule or the velocity clamp are, and its bound rules were checked on
[0, 2] only, where ``upper - lower`` equals ``upper + lower``.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest

import agclab
from agclab.tuning import (
    BoundHandling,
    DESettings,
    FMode,
    PSOSettings,
    PSOVariant,
    StopReason,
    Strategy,
    TuningError,
    differential_evolution,
    particle_swarm,
    sample_indices,
)
from agclab.tuning import base as tbase
from agclab.tuning.base import accepts_thresholds, apply_bounds, check_bounds, evaluate, make_rng
from agclab.tuning.de import de_steps, mutation
from agclab.tuning.pso import inertia_weight, pso_position, pso_steps

LO = np.array([-1.0, 0.5, 2.0, 1.5, -3.0])
HI = np.array([1.0, 0.9, 5.0, 1.5, -2.0])      # ranges 2, 0.4, 3, 0 (fixed), 1
CENTRE = np.array([0.9, 0.55, 4.5, 1.5, -2.95])  # near the walls: repairs happen often
ATOL = 1e-12


def objective(X):
    """Shifted sphere, +inf where x0 > 0.7 (an infeasible band near the optimum)."""
    v = np.sum((X - CENTRE) ** 2, axis=1)
    return np.where(X[:, 0] > 0.7, np.inf, v)


# ------------------------------------------------------------------ the DE replay
def replay_indices(rng, n, k):
    """Docstring of sample_indices: column c is integers(0, n - 1 - c) (one call for all
    rows), mapped past the row's excluded indices ({i} and its earlier picks) in
    ascending order."""
    out = np.empty((n, k), dtype=int)
    for c in range(k):
        r = rng.integers(0, n - 1 - c, size=n)
        for i in range(n):
            v = int(r[i])
            for e in sorted([i, *out[i, :c]]):
                if v >= e:
                    v += 1
            out[i, c] = v
    return out


def reflect(v, lo, hi):
    """Docstring of BoundHandling.REFLECT: y = (v - l) mod 2w, l + y or l + 2w - y."""
    w = hi - lo
    out = v.copy()
    for (i, j), x in np.ndenumerate(v):
        if lo[j] <= x <= hi[j]:
            continue
        if w[j] == 0:
            out[i, j] = lo[j]
            continue
        y = math.fmod(x - lo[j], 2 * w[j])
        y = y + 2 * w[j] if y < 0 else y
        out[i, j] = lo[j] + (y if y <= w[j] else 2 * w[j] - y)
    return out


def repair(V, base, u, mode):
    """The four rules of BoundHandling, component by component."""
    if mode is BoundHandling.REFLECT:
        return reflect(V, LO, HI)
    out = V.copy()
    for (i, j), x in np.ndenumerate(V):
        if x < LO[j]:
            b = LO[j]
        elif x > HI[j]:
            b = HI[j]
        else:
            continue
        if mode is BoundHandling.CLIP:
            out[i, j] = b
        elif mode is BoundHandling.BOUNCE_BACK:
            out[i, j] = base[i, j] + u[i, j] * (b - base[i, j])
        else:  # RANDOM
            out[i, j] = LO[j] + u[i, j] * (HI[j] - LO[j])
    return out


def fuzzy(p, levels):
    """The fuzzy F: linear from F_e at p = 0 through F_m at 0.5 to F_l at 1."""
    fe, fm, fl = levels
    p = min(max(p, 0.0), 1.0)
    return fe + (fm - fe) * p / 0.5 if p <= 0.5 else fm + (fl - fm) * (p - 0.5) / 0.5


class DEReplay:
    def __init__(self, s: DESettings, seed: int, init=None):
        self.s, self.rng = s, np.random.default_rng(seed)
        NP, D = s.pop_size, LO.size
        self.X = LO + self.rng.random((NP, D)) * (HI - LO)
        if init is not None:
            init = np.atleast_2d(init)
            self.X[: init.shape[0]] = np.clip(init, LO, HI)

    def trials(self, g, fX):
        s, rng, X = self.s, self.rng, self.X
        NP, D = X.shape
        if s.f_mode is FMode.CONSTANT:
            F = np.full(NP, s.F)
        elif s.f_mode is FMode.DITHER:
            F = np.full(NP, rng.uniform(*s.dither))
        elif s.f_mode is FMode.DITHER_INDIVIDUAL:
            F = rng.uniform(*s.dither, size=NP)
        else:
            F = np.full(NP, fuzzy(g / max(s.generations, 1), s.fuzzy_levels))
        r = replay_indices(rng, NP, 3 if s.strategy is Strategy.RAND_1_BIN else 2)
        best = X[int(np.argmin(fX))]
        V, base = np.empty_like(X), np.empty_like(X)
        for i in range(NP):
            if s.strategy is Strategy.RAND_1_BIN:
                base[i] = X[r[i, 0]]
                V[i] = X[r[i, 0]] + F[i] * (X[r[i, 1]] - X[r[i, 2]])
            elif s.strategy is Strategy.BEST_1_BIN:
                base[i] = best
                V[i] = best + F[i] * (X[r[i, 0]] - X[r[i, 1]])
            else:
                base[i] = X[i]
                V[i] = X[i] + F[i] * (best - X[i]) + F[i] * (X[r[i, 0]] - X[r[i, 1]])
        cr = rng.random((NP, D))
        jrand = rng.integers(0, D, size=NP)
        u = rng.random((NP, D)) if s.bounds in (BoundHandling.BOUNCE_BACK, BoundHandling.RANDOM) else None
        V = repair(V, base, u, s.bounds)
        U = X.copy()
        for i in range(NP):
            for j in range(D):
                if cr[i, j] <= s.CR or j == jrand[i]:
                    U[i, j] = V[i, j]
        return U


DE_CASES = {
    "rand1-constant-bounce": DESettings(pop_size=6, generations=4, F=0.7, CR=0.9),
    "best1-dither-random": DESettings(pop_size=6, generations=4, CR=0.5, strategy=Strategy.BEST_1_BIN,
                                      f_mode=FMode.DITHER, dither=(0.4, 0.9), bounds=BoundHandling.RANDOM),
    "ctb1-dither-individual-reflect": DESettings(pop_size=5, generations=4, CR=1.0,
                                                 strategy=Strategy.CURRENT_TO_BEST_1_BIN,
                                                 f_mode=FMode.DITHER_INDIVIDUAL, dither=(0.3, 1.2),
                                                 bounds=BoundHandling.REFLECT),
    "rand1-fuzzy-clip": DESettings(pop_size=6, generations=4, CR=0.0, f_mode=FMode.FUZZY,
                                   fuzzy_levels=(0.9, 0.6, 0.2), bounds=BoundHandling.CLIP),
    "rand1-fuzzy-one-generation": DESettings(pop_size=4, generations=1, f_mode=FMode.FUZZY),
    "budget-partial-generation": DESettings(pop_size=6, generations=5, max_evaluations=6 * 3 + 4),
    "target": DESettings(pop_size=6, generations=50, target=0.5),
}


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("name", list(DE_CASES))
def test_de_matches_its_documented_algorithm(name):
    s = DE_CASES[name]
    init = [[0.0, 0.6, 9.0, 0.0, -2.5]] if name.startswith("budget") else None   # clipped into the box
    rep = DEReplay(s, seed=11, init=init)
    gen = de_steps(LO, HI, s, seed=11, init=init)
    X, thr = next(gen)
    np.testing.assert_allclose(X, rep.X, rtol=0, atol=ATOL)
    assert thr is None
    fX = objective(rep.X)
    assert np.isinf(fX).any() and np.isfinite(fX).any()
    hist_b, hist_m, evals, g = [fX.min()], [np.median(fX)], rep.X.shape[0], 0
    try:
        U, thr = gen.send(objective(X))
        while True:
            g += 1
            want = rep.trials(g, fX)
            n = U.shape[0]
            np.testing.assert_allclose(U, want[:n], rtol=0, atol=ATOL, err_msg=f"generation {g}")
            np.testing.assert_array_equal(thr, fX[:n])                  # the parents' values
            fU = objective(want[:n])
            keep = np.flatnonzero(fU <= fX[:n])                        # ties go to the trial
            rep.X[keep], fX[keep] = want[keep], fU[keep]
            evals += n
            hist_b.append(fX.min())
            hist_m.append(np.median(fX))
            U, thr = gen.send(objective(U))
    except StopIteration as stop:
        res = stop.value
    assert res.generations == g and res.evaluations == evals
    assert res.evaluations == (s.pop_size * 3 + 4 if name.startswith("budget") else s.pop_size * (g + 1))
    ib = int(np.argmin(fX))
    np.testing.assert_allclose(res.x, rep.X[ib], rtol=0, atol=ATOL)
    assert res.objective == pytest.approx(fX[ib], abs=ATOL)
    np.testing.assert_allclose(res.history_best, hist_b, rtol=0, atol=ATOL)
    np.testing.assert_allclose(res.history_median, hist_m, rtol=0, atol=ATOL)
    want_stop = {"target": StopReason.TARGET, "budget-partial-generation": StopReason.EVALUATIONS}
    assert res.stop_reason is want_stop.get(name, StopReason.GENERATIONS)
    if name == "target":
        assert hist_b[-1] <= 0.5 < hist_b[-2] and g < s.generations
    assert res.lower == tuple(LO) and res.upper == tuple(HI) and res.seed == 11


# ------------------------------------------------------------------ the PSO replay
class PSOReplay:
    def __init__(self, s: PSOSettings, seed: int, init=None):
        self.s, self.rng = s, np.random.default_rng(seed)
        S, D = s.swarm_size, LO.size
        self.X = LO + self.rng.random((S, D)) * (HI - LO)
        if init is not None:
            init = np.atleast_2d(init)
            self.X[: init.shape[0]] = np.clip(init, LO, HI)
        self.V = np.zeros((S, D))

    def move(self, g, P, fP):
        s, rng = self.s, self.rng
        S, D = self.X.shape
        G = s.generations
        w = s.w_start if G <= 1 else s.w_start - (s.w_start - s.w_end) * (g - 1) / (G - 1)
        r1, r2 = rng.random((S, D)), rng.random((S, D))
        gb = P[int(np.argmin(fP))]
        vmax = s.vmax_fraction * (HI - LO)
        V = np.clip(w * self.V + s.c1 * r1 * (P - self.X) + s.c2 * r2 * (gb - self.X), -vmax, vmax)
        u = rng.random((S, D)) if s.bounds is BoundHandling.RANDOM else None
        Xn = self.X + V
        out = (Xn < LO) | (Xn > HI)
        if s.bounds is BoundHandling.CLIP:
            Xn, V = np.clip(Xn, LO, HI), np.where(out, 0.0, V)
        elif s.bounds is BoundHandling.REFLECT:
            Xn, V = reflect(Xn, LO, HI), np.where(out, -V, V)
        else:
            Xn, V = np.where(out, LO + u * (HI - LO), Xn), np.where(out, 0.0, V)
        self.X, self.V = Xn, V
        return Xn


PSO_CASES = {
    "inertia-clip": PSOSettings(swarm_size=5, generations=4),
    "constriction-reflect": PSOSettings(swarm_size=5, generations=4, variant=PSOVariant.CONSTRICTION,
                                        bounds=BoundHandling.REFLECT),
    "custom-random": PSOSettings(swarm_size=6, generations=4, w_start=0.8, w_end=0.3, c1=1.5, c2=2.5,
                                 vmax_fraction=0.1, bounds=BoundHandling.RANDOM),
    "one-iteration": PSOSettings(swarm_size=5, generations=1),
    "budget-partial-iteration": PSOSettings(swarm_size=5, generations=5, max_evaluations=5 * 3 + 2),
    "target": PSOSettings(swarm_size=6, generations=50, target=0.5),
    "ties": PSOSettings(swarm_size=6, generations=6),     # a coarse objective: many f == f(p)
}


def coarse(X):
    """The objective rounded down to whole units: ties between a position and its
    personal best are common, and must leave the personal best where it is."""
    return np.floor(objective(X))


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("name", list(PSO_CASES))
def test_pso_matches_its_documented_algorithm(name):
    s = PSO_CASES[name]
    init = [[0.0, 0.6, 9.0, 0.0, -2.5]] if name.startswith("budget") else None
    objective = coarse if name == "ties" else globals()["objective"]
    rep = PSOReplay(s, seed=5, init=init)
    gen = pso_steps(LO, HI, s, seed=5, init=init)
    X, thr = next(gen)
    np.testing.assert_allclose(X, rep.X, rtol=0, atol=ATOL)
    assert thr is None
    fX = objective(rep.X)
    P, fP = rep.X.copy(), fX.copy()
    hist_b, hist_m, evals, g, ties = [fP.min()], [np.median(fP)], rep.X.shape[0], 0, 0
    try:
        Xa, thr = gen.send(objective(X))
        while True:
            g += 1
            want = rep.move(g, P, fP)
            n = Xa.shape[0]
            np.testing.assert_allclose(Xa, want[:n], rtol=0, atol=ATOL, err_msg=f"iteration {g}")
            np.testing.assert_array_equal(thr, fP[:n])                  # the personal bests
            f = objective(want[:n])
            ties += int(np.sum(f == fP[:n]))
            imp = np.flatnonzero((f < fP[:n]) | np.isinf(fP[:n]))       # strictly better, or never feasible
            P[imp], fP[imp] = want[imp], f[imp]
            evals += n
            hist_b.append(fP.min())
            hist_m.append(np.median(fP))
            Xa, thr = gen.send(objective(Xa))
    except StopIteration as stop:
        res = stop.value
    assert res.generations == g and res.evaluations == evals
    ib = int(np.argmin(fP))
    np.testing.assert_allclose(res.x, P[ib], rtol=0, atol=ATOL)
    assert res.objective == pytest.approx(fP[ib], abs=ATOL)
    np.testing.assert_allclose(res.history_best, hist_b, rtol=0, atol=ATOL)
    np.testing.assert_allclose(res.history_median, hist_m, rtol=0, atol=ATOL)
    want_stop = {"target": StopReason.TARGET, "budget-partial-iteration": StopReason.EVALUATIONS}
    assert res.stop_reason is want_stop.get(name, StopReason.GENERATIONS)
    if name == "target":
        assert hist_b[-1] <= 0.5 < hist_b[-2]
    if name == "ties":
        assert ties >= 5, ties             # the case does exercise the rule (23 ties, measured)


def test_pso_personal_best_keeps_ties_with_the_old_best():
    """f == f(p) does not move p (strictly better only): a constant objective never moves
    the personal bests from the initial positions."""
    r = particle_swarm(lambda X: np.ones(X.shape[0]), LO, HI, PSOSettings(swarm_size=4, generations=3), seed=2)
    first = LO + np.random.default_rng(2).random((4, LO.size)) * (HI - LO)
    np.testing.assert_array_equal(r.x, first[0])


# ------------------------------------------------------------------ run-level contracts
@pytest.mark.parametrize("fn,settings", [(differential_evolution, DESettings(pop_size=5, generations=2)),
                                         (particle_swarm, PSOSettings(swarm_size=5, generations=2))])
def test_callback_info_and_wall_time(fn, settings):
    seen = []
    t0 = time.perf_counter()
    r = fn(objective, LO, HI, settings, seed=1, callback=seen.append)
    elapsed = time.perf_counter() - t0
    assert [i.generation for i in seen] == [0, 1, 2]
    assert [i.evaluations for i in seen] == list(r.history_evaluations)
    assert [i.best for i in seen] == list(r.history_best)
    assert [i.median for i in seen] == list(r.history_median)
    assert all(0.0 <= i.elapsed_s <= elapsed for i in seen)
    assert [i.elapsed_s for i in seen] == sorted(i.elapsed_s for i in seen)
    assert 0.0 <= r.wall_s <= elapsed and r.version == agclab.__version__


@pytest.mark.parametrize("fn,settings", [(differential_evolution, DESettings(pop_size=4, generations=3)),
                                         (particle_swarm, PSOSettings(swarm_size=4, generations=3))])
def test_target_met_by_the_initial_population(fn, settings):
    r = fn(lambda X: np.zeros(X.shape[0]), LO, HI, settings.with_(target=0.0), seed=0)
    assert r.stop_reason is StopReason.TARGET and r.generations == 0 and r.evaluations == 4


@pytest.mark.parametrize("fn,settings", [(differential_evolution, DESettings(pop_size=4, generations=1)),
                                         (particle_swarm, PSOSettings(swarm_size=4, generations=1))])
def test_forced_threshold_support(fn, settings):
    class Obj:
        accepts_thresholds = False      # declared unsupported, though the signature takes it

        def __init__(self):
            self.got = []

        def __call__(self, X, thresholds=None):
            self.got.append(thresholds is not None)
            return objective(X)

    o = Obj()
    fn(o, LO, HI, settings, seed=0)
    assert o.got == [False, False]                       # detected: never passed
    o = Obj()
    fn(o, LO, HI, settings, seed=0, accepts_thresholds=True)
    assert o.got == [False, True]                        # forced: passed from the first generation
    o = Obj()
    fn(o, LO, HI, settings, seed=0, accepts_thresholds=False)
    assert o.got == [False, False]


@pytest.mark.parametrize("fn,settings", [(differential_evolution, DESettings(pop_size=4, generations=0)),
                                         (particle_swarm, PSOSettings(swarm_size=4, generations=0))])
def test_init_rows(fn, settings):
    # k rows of init replace the first k members (clipped both ways); the rest are the draws
    init = [[-5.0, 0.7, 9.0, 1.5, -2.5], [0.5, 0.0, 3.0, 0.0, -9.0]]
    seen = []
    fn(lambda X: seen.append(X.copy()) or np.zeros(X.shape[0]), LO, HI, settings, seed=3, init=init)
    draws = LO + np.random.default_rng(3).random((4, LO.size)) * (HI - LO)
    np.testing.assert_array_equal(seen[0][:2], np.clip(init, LO, HI))
    np.testing.assert_array_equal(seen[0][2:], draws[2:])
    wide = np.zeros((1, 7))
    full = np.tile(LO, (4, 1))
    fn(lambda X: np.zeros(X.shape[0]), LO, HI, settings, seed=3, init=full)      # k == NP is allowed
    for bad in (wide, np.tile(LO, (5, 1))):
        with pytest.raises(TuningError, match=rf"^init: shape \({bad.shape[0]}, {bad.shape[1]}\); need "
                                              rf"\(k, 5\) with k <= 4$"):
            fn(objective, LO, HI, settings, seed=3, init=bad)
    # more variables than members: the row count is what is limited
    lo7, hi7 = np.zeros(7), np.ones(7)
    fn(lambda X: np.zeros(X.shape[0]), lo7, hi7, settings, seed=3, init=np.full((1, 7), 0.5))


# ------------------------------------------------------------------ pure rules: the cases the
# by-hand tests of test_tuning_optimizers.py did not reach
def test_bound_rules_with_a_non_zero_lower_bound():
    lo, hi = np.array([1.0, -3.0]), np.array([1.5, -2.0])      # ranges 0.5 and 1, lower != 0
    V = np.array([[1.7, -3.25], [0.6, -0.5], [1.5, -3.0], [1.2, -2.5]])
    R = apply_bounds(V, lo, hi, BoundHandling.REFLECT)
    # 1.7 -> 1.5 - 0.2 = 1.3; -3.25 -> -3 + 0.25 = -2.75; 0.6 -> 1 + 0.4 = 1.4;
    # -0.5 is 2.5 above -3: mod 2 = 0.5 -> -2.5; points on a bound and inside stay
    np.testing.assert_allclose(R, [[1.3, -2.75], [1.4, -2.5], [1.5, -3.0], [1.2, -2.5]], rtol=0, atol=1e-15)
    base = np.array([[1.25, -2.5]] * 4)
    u = np.full_like(V, 0.2)
    B = apply_bounds(V, lo, hi, BoundHandling.BOUNCE_BACK, base=base, u=u)
    # b + u (bound - b): 1.25 + 0.2 * 0.25 = 1.3, -2.5 + 0.2 * (-0.5) = -2.6, 1.25 - 0.05 = 1.2
    np.testing.assert_allclose(B, [[1.3, -2.6], [1.2, -2.4], [1.5, -3.0], [1.2, -2.5]], rtol=0, atol=1e-15)
    Q = apply_bounds(V, lo, hi, BoundHandling.RANDOM, u=u)
    np.testing.assert_allclose(Q, [[1.1, -2.8], [1.1, -2.8], [1.5, -3.0], [1.2, -2.5]], rtol=0, atol=1e-15)
    C = apply_bounds(V, lo, hi, BoundHandling.CLIP)
    np.testing.assert_array_equal(C, [[1.5, -3.0], [1.0, -2.0], [1.5, -3.0], [1.2, -2.5]])


@pytest.mark.filterwarnings("error")
def test_fixed_variable_reflects_to_its_value_without_warnings():
    lo, hi = np.array([2.0, 0.0]), np.array([2.0, 1.0])
    R = apply_bounds(np.array([[2.5, 0.5], [1.0, 1.5]]), lo, hi, BoundHandling.REFLECT)
    np.testing.assert_array_equal(R, [[2.0, 0.5], [2.0, 0.5]])


def test_bound_rule_errors():
    V, lo, hi = np.array([[2.0]]), np.zeros(1), np.ones(1)
    msg = "^bounce-back bound handling needs the base vectors and uniforms$"
    for kw in (dict(), dict(base=V), dict(u=V)):
        with pytest.raises(TuningError, match=msg):
            apply_bounds(V, lo, hi, BoundHandling.BOUNCE_BACK, **kw)
    with pytest.raises(TuningError, match="^random bound handling needs uniforms$"):
        apply_bounds(V, lo, hi, BoundHandling.RANDOM)
    with pytest.raises(TuningError, match="^unknown bound handling 'clip'$"):
        apply_bounds(V, lo, hi, "clip")
    with pytest.raises(TuningError, match="^PSO cannot use bound handling <BoundHandling.BOUNCE_BACK"):
        pso_position(V, V, lo, hi, BoundHandling.BOUNCE_BACK)


def test_pso_walls_on_and_off_the_bounds():
    lo, hi = np.zeros(2), np.ones(2)
    X, V = np.array([[0.5, 0.5]]), np.array([[0.5, -0.5]])      # lands exactly on both walls
    for mode in (BoundHandling.CLIP, BoundHandling.REFLECT, BoundHandling.RANDOM):
        Xn, Vn = pso_position(X, V, lo, hi, mode, u=np.full((1, 2), 0.3))
        np.testing.assert_array_equal(Xn, [[1.0, 0.0]])        # on a wall is inside: untouched
        np.testing.assert_array_equal(Vn, V)
    Xn, Vn = pso_position(X, np.array([[0.7, 0.1]]), lo, hi, BoundHandling.RANDOM, u=np.full((1, 2), 0.3))
    np.testing.assert_allclose(Xn, [[0.3, 0.6]], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(Vn, [[0.0, 0.1]])            # only the component that left is stopped


def test_inertia_schedule_edges():
    assert inertia_weight(1, 1) == 0.9 and inertia_weight(1, 1, 0.7, 0.2) == 0.7
    assert inertia_weight(1, 2) == 0.9 and inertia_weight(2, 2) == 0.4
    assert inertia_weight(3, 2) == 0.4 and inertia_weight(0, 5) == 0.9     # clamped to the schedule
    assert inertia_weight(2, 3, 1.0, 0.0) == 0.5


def test_sample_indices_smallest_population_and_message():
    rng = np.random.default_rng(0)
    r = sample_indices(rng, 4, 3)                                  # n = k + 1: each row takes the others
    assert all(sorted(r[i].tolist()) == sorted(set(range(4)) - {i}) for i in range(4))
    assert r.dtype == np.int64
    with pytest.raises(TuningError, match="^population of 3 is too small to draw 3 distinct partners$"):
        sample_indices(rng, 3, 3)


def test_mutation_errors_and_integer_scale_factor():
    X = np.array([[0.0, 1.0], [2.0, 3.0], [4.0, 6.0]])
    r = np.array([[1, 2], [2, 0], [0, 1]])
    with pytest.raises(TuningError, match="^best/1/bin needs the index of the best member$"):
        mutation(X, r, 0.5, Strategy.BEST_1_BIN)
    with pytest.raises(TuningError, match="^unknown strategy 'rand'$"):
        mutation(X, np.array([[1, 2, 0]] * 3), 0.5, "rand", best=0)
    V, _ = mutation(X.astype(int), r, np.array([1, 1, 1]), Strategy.BEST_1_BIN, best=0)
    assert V.dtype == np.float64


# ------------------------------------------------------------------ helpers of tuning.base
def test_check_bounds_contract():
    lo, hi = check_bounds([[0, 1]], [[1, 1]])                    # equal bounds: a fixed variable
    assert lo.dtype == hi.dtype == np.float64 and lo.shape == hi.shape == (2,)
    assert check_bounds([3], [4])[0].tolist() == [3.0]          # one variable
    for lower, upper, msg in (
        ([0, 0], [1], r"^bounds: lower has 2 entries and upper 1; need the same number >= 1$"),
        ([], [], r"^bounds: lower has 0 entries and upper 0; need the same number >= 1$"),
        ([0, 0], [1, np.inf], r"^bounds: every lower and upper bound must be finite$"),
        ([np.nan, 0], [1, 1], r"^bounds: every lower and upper bound must be finite$"),
        ([0, 2], [1, 1], r"^bounds: lower\[1\] = 2.0 is above upper\[1\] = 1.0$"),
    ):
        with pytest.raises(TuningError, match=msg):
            check_bounds(lower, upper)


def test_evaluate_sanitises_without_touching_the_callers_array():
    X = np.zeros((3, 2))
    kept = np.array([1.0, np.nan, 2.0])
    out = evaluate(lambda X: kept, X, None, False)
    np.testing.assert_array_equal(out, [1.0, np.inf, 2.0])
    assert np.isnan(kept[1])                                     # the objective's own array is unchanged
    col = evaluate(lambda X: np.array([[1], [2], [3]]), X, None, False)   # (P, 1) and integers are fine
    assert col.dtype == np.float64 and col.tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(TuningError, match=r"^objective returned shape \(2,\) for a population of 3; expected \(3,\)$"):
        evaluate(lambda X: np.zeros(2), X, None, False)
    with pytest.raises(TuningError, match=r"^objective returned -inf; values must be finite or \+inf$"):
        evaluate(lambda X: np.array([0.0, -np.inf, 1.0]), X, None, False)
    got = []
    evaluate(lambda X, thresholds=None: got.append(thresholds) or np.zeros(3), X, np.ones(3), True)
    evaluate(lambda X, thresholds=None: got.append(thresholds) or np.zeros(3), X, np.ones(3), False)
    evaluate(lambda X, thresholds=None: got.append(thresholds) or np.zeros(3), X, None, True)
    assert got[0].tolist() == [1.0, 1.0, 1.0] and got[1] is None and got[2] is None


def test_accepts_thresholds_without_a_signature():
    assert not accepts_thresholds(math.hypot)                    # a builtin inspect cannot read


def test_version_and_rng_helpers(monkeypatch):
    from agclab import _version

    assert tbase.agclab_version() == agclab.__version__
    monkeypatch.setattr(_version, "__version__", "9.8.7")
    assert tbase.agclab_version() == "9.8.7"
    monkeypatch.setattr(_version, "__version__", "")
    import importlib.metadata as md

    assert tbase.agclab_version() == md.version("agclab")
    monkeypatch.setattr(md, "version", lambda name: (_ for _ in ()).throw(md.PackageNotFoundError(name)))
    assert tbase.agclab_version() == "unknown"
    rng, seed = make_rng(None)
    assert isinstance(seed, int) and 0 <= seed < 2**32
    with pytest.raises(TuningError, match="^seed: -3 is negative; use an integer >= 0$"):
        make_rng(-3)
    g = np.random.default_rng(1)
    assert make_rng(g) == (g, None)


# ------------------------------------------------------------------ settings
def _de_err(**kw):
    return pytest.raises(TuningError, match="^" + kw.pop("_msg") + "$")


@pytest.mark.parametrize("kw,msg", [
    (dict(pop_size=3), r"pop_size: 3; rand/1/bin needs an integer >= 4"),
    (dict(pop_size=10.5), r"pop_size: 10.5; rand/1/bin needs an integer >= 4"),
    (dict(pop_size=2, strategy=Strategy.BEST_1_BIN), r"pop_size: 2; best/1/bin needs an integer >= 3"),
    (dict(generations=-1), r"generations: -1; need an integer >= 0"),
    (dict(generations=True), r"generations: True; need an integer >= 0"),
    (dict(F=0.0), r"F: 0.0; need a number in \(0, 2\]"),
    (dict(F=2.5), r"F: 2.5; need a number in \(0, 2\]"),
    (dict(F="0.5"), r"F: '0.5'; need a number in \(0, 2\]"),
    (dict(F=math.nan), r"F: nan; need a number in \(0, 2\]"),
    (dict(CR=1.5), r"CR: 1.5; need a number in \[0, 1\]"),
    (dict(CR=-0.1), r"CR: -0.1; need a number in \[0, 1\]"),
    (dict(dither=(1.0, 0.5)), r"dither: \(1.0, 0.5\); need \(lo, hi\) with 0 < lo <= hi <= 2"),
    (dict(dither=(0.0, 0.5)), r"dither: \(0.0, 0.5\); need \(lo, hi\) with 0 < lo <= hi <= 2"),
    (dict(dither=(0.5, 2.5)), r"dither: \(0.5, 2.5\); need \(lo, hi\) with 0 < lo <= hi <= 2"),
    (dict(dither=(0.5,)), r"dither: \(0.5,\); need \(lo, hi\) with 0 < lo <= hi <= 2"),
    (dict(fuzzy_levels=(1, 2)), r"fuzzy_levels: \(1, 2\); need three numbers in \(0, 2\]"),
    (dict(fuzzy_levels=(0.0, 0.5, 0.3)), r"fuzzy_levels: \(0.0, 0.5, 0.3\); need three numbers in \(0, 2\]"),
    (dict(fuzzy_levels=(0.8, 2.5, 0.3)), r"fuzzy_levels: \(0.8, 2.5, 0.3\); need three numbers in \(0, 2\]"),
    (dict(fuzzy_levels=(0.8, "a", 0.3)), r"fuzzy_levels: \(0.8, 'a', 0.3\); need three numbers in \(0, 2\]"),
    (dict(max_evaluations=10), r"max_evaluations: 10; need an integer >= pop_size \(50\) or None"),
    (dict(target=math.nan), r"target: nan; need a number or None"),
    (dict(target="1"), r"target: '1'; need a number or None"),
    (dict(strategy="rand/1/bin"), r"strategy: 'rand/1/bin' is not a Strategy"),
    (dict(f_mode="constant"), r"f_mode: 'constant' is not an FMode"),
    (dict(bounds="clip"), r"bounds: 'clip' is not a BoundHandling"),
])
def test_de_settings_refused_with_their_message(kw, msg):
    with pytest.raises(TuningError, match="^" + msg + "$"):
        DESettings(**kw)


def test_de_settings_edges_accepted_and_round_trip():
    for kw in (dict(F=2.0), dict(CR=0.0), dict(CR=1.0), dict(dither=(0.5, 0.5)), dict(dither=(0.5, 2.0)),
               dict(fuzzy_levels=(2.0, 1.0, 0.1)), dict(max_evaluations=50), dict(target=-1.5)):
        DESettings(**kw)
    s = DESettings(pop_size=7, generations=3, F=0.6, CR=0.4, strategy=Strategy.CURRENT_TO_BEST_1_BIN,
                   f_mode=FMode.DITHER, dither=(0.3, 0.9), fuzzy_levels=(1.0, 0.6, 0.2),
                   bounds=BoundHandling.REFLECT, max_evaluations=20, target=0.25)
    assert s.dither == (0.3, 0.9) and all(type(v) is float for v in s.dither + s.fuzzy_levels)
    assert type(DESettings(dither=(1, 2)).dither[0]) is float
    lv = DESettings(fuzzy_levels=[1, 1, 1])             # a list of ints: stored as a tuple of floats
    assert lv.fuzzy_levels == (1.0, 1.0, 1.0) and all(type(v) is float for v in lv.fuzzy_levels)
    hash(lv)                                            # frozen settings stay hashable
    d = s.to_dict()
    assert d == {"pop_size": 7, "generations": 3, "F": 0.6, "CR": 0.4, "strategy": "current-to-best/1/bin",
                 "f_mode": "dither", "dither": [0.3, 0.9], "fuzzy_levels": [1.0, 0.6, 0.2],
                 "bounds": "reflect", "max_evaluations": 20, "target": 0.25}
    assert DESettings.from_dict(d) == s
    assert DESettings.from_dict({**d, "max_evaluations": None, "target": None}) == s.with_(max_evaluations=None,
                                                                                              target=None)
    assert s.with_(F=0.9).F == 0.9 and s.with_(F=0.9).CR == 0.4
    with pytest.raises(TuningError, match=r"^DE settings: malformed \(KeyError\('CR'\)\)$"):
        DESettings.from_dict({k: v for k, v in d.items() if k != "CR"})
    with pytest.raises(TuningError, match="^CR: 3.0; need a number in"):   # its own message, not "malformed"
        DESettings.from_dict({**d, "CR": 3})


@pytest.mark.parametrize("kw,msg", [
    (dict(swarm_size=1), r"swarm_size: 1; need an integer >= 2"),
    (dict(swarm_size=4.5), r"swarm_size: 4.5; need an integer >= 2"),
    (dict(generations=-2), r"generations: -2; need an integer >= 0"),
    (dict(bounds=BoundHandling.BOUNCE_BACK), r"bounds: <BoundHandling.BOUNCE_BACK: 'bounce-back'>; "
                                             r"PSO allows clip, reflect or random"),
    (dict(bounds="clip"), r"bounds: 'clip'; PSO allows clip, reflect or random"),
    (dict(variant="inertia"), r"variant: 'inertia' is not a PSOVariant"),
    (dict(c1=-1.0), r"c1, c2: -1.0, 2.0; need numbers >= 0"),
    (dict(c2=-0.5), r"c1, c2: 2.0, -0.5; need numbers >= 0"),
    (dict(w_start=math.inf), r"w_start: inf; need a finite number"),
    (dict(c1="2"), r"c1: '2'; need a finite number"),
    (dict(vmax_fraction=0.0), r"vmax_fraction: 0.0; need a number > 0"),
    (dict(max_evaluations=49), r"max_evaluations: 49; need an integer >= swarm_size \(50\) or None"),
    (dict(target=math.nan), r"target: nan; need a number or None"),
])
def test_pso_settings_refused_with_their_message(kw, msg):
    with pytest.raises(TuningError, match="^" + msg + "$"):
        PSOSettings(**kw)


def test_pso_settings_defaults_edges_and_round_trip():
    i, c = PSOSettings(), PSOSettings(variant=PSOVariant.CONSTRICTION)
    assert (i.w_start, i.w_end, i.c1, i.c2, i.vmax_fraction) == (0.9, 0.4, 2.0, 2.0, 0.2)
    assert (c.w_start, c.w_end, c.c1, c.c2, c.vmax_fraction) == (0.7298, 0.7298, 1.49618, 1.49618, 1.0)
    for kw in (dict(c1=0.0, c2=0.0), dict(max_evaluations=50), dict(swarm_size=2), dict(generations=0)):
        PSOSettings(**kw)
    assert type(PSOSettings(c1=1).c1) is float and PSOSettings(swarm_size=7).pop_size == 7
    s = PSOSettings(swarm_size=6, generations=4, variant=PSOVariant.CONSTRICTION, w_start=0.6, w_end=0.5,
                    c1=1.2, c2=1.8, vmax_fraction=0.3, bounds=BoundHandling.RANDOM, max_evaluations=20, target=0.1)
    d = s.to_dict()
    assert d == {"swarm_size": 6, "generations": 4, "variant": "constriction", "w_start": 0.6, "w_end": 0.5,
                 "c1": 1.2, "c2": 1.8, "vmax_fraction": 0.3, "bounds": "random", "max_evaluations": 20,
                 "target": 0.1}
    assert PSOSettings.from_dict(d) == s
    assert PSOSettings.from_dict({**d, "max_evaluations": None, "target": None}) == \
        s.with_(max_evaluations=None, target=None)
    assert s.with_(c1=0.5).c1 == 0.5 and s.with_(c1=0.5).c2 == 1.8
    assert s.expected_evaluations == 20 and dataclasses.replace(s, max_evaluations=None).expected_evaluations == 30
    with pytest.raises(TuningError, match=r"^PSO settings: malformed \(KeyError\('c2'\)\)$"):
        PSOSettings.from_dict({k: v for k, v in d.items() if k != "c2"})
    with pytest.raises(TuningError, match="^swarm_size: 1; need an integer >= 2$"):
        PSOSettings.from_dict({**d, "swarm_size": 1, "max_evaluations": None})


def test_names_checked():
    with pytest.raises(TuningError, match="^names: 1 names for 5 variables$"):
        differential_evolution(objective, LO, HI, DESettings(pop_size=4, generations=0), names=["a"])
    with pytest.raises(TuningError, match="^names: duplicate variable names$"):
        particle_swarm(objective, LO, HI, PSOSettings(swarm_size=4, generations=0), names=list("aabcd"))
    r = differential_evolution(objective, LO, HI, DESettings(pop_size=4, generations=0), names=list("abcde"))
    assert r.names == tuple("abcde")
    r = particle_swarm(objective, LO, HI, PSOSettings(swarm_size=4, generations=0))
    assert r.names == ("x0", "x1", "x2", "x3", "x4")
