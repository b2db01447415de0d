"""States with an exactly integrated linear decay (``agclab.components.decay``).

A component writes ``dx.w = decay(rate, rest)`` for ``w' = -rate w + rest``.  Where RK4 is
stable for that decay (rate h <= 2.5) the kernel integrates it by RK4 like any state;
above, by exponential time differencing RK4 (Cox and Matthews 2002), which is stable for
any rate and exact for a constant ``rest``.  What is checked:

* rate h = 10 (a 1000 rad/s pole at dt = 0.01) with a constant input: ``w(t) = c (1 -
  exp(-rate t))`` exactly; measured 2.2e-16, bound 1e-14 (rounding of the exponential
  weights over 5000 steps);
* below the threshold the state is the RK4 one: a PID whose filter is written with
  ``decay`` gives the built-in PID's objectives to 1e-12 (measured 1.5e-14: the same
  arithmetic up to how the decay term is split);
* a stiff lag in the loop (a 1000 rad/s section (s + 600)/(s + 1000) on ACE, which plain
  RK4 cannot take at dt = 0.01) is stable, and its objectives agree with solve_ivp's
  (Radau, rtol 1e-10) to 3e-4 relative: measured 1.3e-4 at dt = 0.01, falling with the
  square of the step (2.8e-5, 9.4e-6 with 2 and 3 substeps) because the exponential stages
  coupled to the RK4 ones are second order; with 8 substeps the decay is slow enough for
  RK4 and the error is 4e-9.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import agclab as ag
from agclab.components import Controller, Param, ParamKind, State, decay

SEED = ag.load_builtin("seed-paper")
LOAD = ag.paper_load(ag.LoadKind.STEP)


class ConstantLag(Controller):
    """A probe: w' = -r w + r c; the area sees 1e-12 w (no effect on the plant)."""

    r = Param(1000.0, kind=ParamKind.OPTION)
    c = Param(0.7, kind=ParamKind.OPTION)
    states = (State("w"),)

    def equations(self, p, x, u, dx, y):
        dx.w = decay(p.r, p.r * p.c)
        y.uc = 1e-12 * x.w


def test_a_fast_decay_with_a_constant_input_is_exact():
    cs = ag.compile_system(SEED, ag.ControllerSpec(ConstantLag), facts=False)
    tr = ag.simulate_trajectories(cs, np.zeros((1, 0)), LOAD, horizon=1.0)
    w = tr["uc1"][:, 0] / 1e-12
    exact = 0.7 * (1.0 - np.exp(-1000.0 * tr.t))
    np.testing.assert_allclose(w, exact, rtol=0.0, atol=1e-14)


class DecayPID(Controller):
    """The built-in PID with its filter state written with decay (N h = 1 < 2.5: RK4)."""

    KP = Param(0.2, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KI = Param(0.3, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KD = Param(0.1, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
    N = Param(100.0, kind=ParamKind.OPTION)
    states = (State("int"), State("dfilt"))

    def equations(self, p, x, u, dx, y):
        dx.int = u.ace
        de = p.N * (u.ace - x.dfilt)
        dx.dfilt = decay(p.N, p.N * u.ace)
        y.uc = -(p.KP * u.ace + p.KI * x.int + p.KD * de)


def test_below_the_threshold_a_decay_is_rk4():
    pid = ag.compile_system(SEED, ag.PID, facts=True)
    dp = ag.compile_system(SEED, ag.ControllerSpec(DecayPID), facts=True)
    X = np.random.default_rng(4).uniform(pid.layout.lower, pid.layout.upper, (64, pid.layout.size))
    a, b = ag.simulate_population(pid, X, LOAD), ag.simulate_population(dp, X, LOAD)
    np.testing.assert_array_equal(a.status, b.status)
    assert a.stable.any() and (~a.stable).any()
    f = a.stable
    np.testing.assert_allclose(b.objectives[f], a.objectives[f], rtol=1e-12)


class StiffLagI(Controller):
    """I control on ACE passed through (s + 600)/(s + 1000): w' = -1000 w + ACE,
    ACE_f = ACE - 400 w, u = -KI * int(ACE_f)."""

    KI = Param(0.3, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
    states = (State("w"), State("int"))

    def equations(self, p, x, u, dx, y):
        dx.w = decay(1000.0, u.ace)
        dx.int = u.ace - 400.0 * x.w
        y.uc = -p.KI * x.int


def _reference(KI):
    """The seed plant (spec section 1, no FACTS) with the lag and I control, for solve_ivp."""
    TG, TT, KR, TR, KP, TP, R, B, W = 0.08, 0.3, 0.5, 10.0, 120.0, 20.0, 2.4, 0.425, 2 * np.pi * 0.0866
    PL = np.array([0.1, 0.01, 0.2])

    def f(t, y):
        df, pg, pt, z, ps, w, it = (y[0:3], y[3:6], y[6:9], y[9:12], y[12:15], y[15:18], y[18:21])
        ptie = np.array([ps[0] + ps[2], -ps[0] + ps[1], -ps[2] - ps[1]])
        ace = B * df + ptie
        u = -KI * it
        d = np.empty(26)
        d[0:3] = (KP * (KR * pt + (1 - KR) * z - PL - ptie) - df) / TP
        d[3:6] = (u - df / R - pg) / TG
        d[6:9] = (pg - pt) / TT
        d[9:12] = (pt - z) / TR
        d[12:15] = W * np.array([df[0] - df[1], df[1] - df[2], df[0] - df[2]])
        d[15:18] = -1000.0 * w + ace
        d[18:21] = ace - 400.0 * w
        sa = np.sum(np.abs(ace))
        d[21:26] = [t * sa, sa, t * np.sum(ace ** 2), np.sum(ace ** 2),
                    t * (np.sum(np.abs(df)) + abs(ps[0]) + abs(ps[1]) + abs(ps[2]))]
        return d

    sol = solve_ivp(f, (0.0, 50.0), np.zeros(26), method="Radau", rtol=1e-10, atol=1e-13)
    assert sol.status == 0
    return sol.y[21:, -1]


def test_a_stiff_lag_in_the_loop_is_stable_and_accurate():
    cs = ag.compile_system(SEED, ag.ControllerSpec(StiffLagI), facts=False)
    x = np.array([0.35, 0.35, 0.35])
    r = ag.simulate_population(cs, x, LOAD)
    assert r.stable[0]
    ref = _reference(0.35)
    np.testing.assert_allclose(r.objectives[0, :5], ref, rtol=3e-4)
    fine = ag.simulate_population(cs, x, LOAD, substeps=8)
    np.testing.assert_allclose(fine.objectives[0, :5], ref, rtol=2e-8)
    # the same loop written without decay diverges at this step (1000 * 0.01 > 2.785)
    class Plain(StiffLagI):
        def equations(self, p, x, u, dx, y):
            dx.w = -1000.0 * x.w + u.ace
            dx.int = u.ace - 400.0 * x.w
            y.uc = -p.KI * x.int
    assert not ag.simulate_population(ag.compile_system(SEED, ag.ControllerSpec(Plain), facts=False),
                                      x, LOAD).stable[0]


def test_the_rate_must_not_depend_on_a_state():
    class Bad(Controller):
        states = (State("w"),)

        def equations(self, p, x, u, dx, y):
            dx.w = decay(x.w, u.ace)
            y.uc = -x.w

    with pytest.raises(ag.AgclabError, match="rate of decay"):
        ag.compile_system(SEED, ag.ControllerSpec(Bad), facts=False)
