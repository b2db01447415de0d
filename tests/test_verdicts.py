"""Verdicts a paper can print (issue 18): "stable", "settled", graded infeasibility.

What is compared, and why the tolerances are what they are:

* **eigenvalue verdicts** (:func:`agclab.verdict.eigen_verdicts`) of random populations of
  every linear controller -- I, PI, PID (``tests/test_reference_control.py``'s state-space
  model written from the spec) and PIDN, TID, FOPID (``tests/test_catalogue_controllers.py``'s
  python-control model with its own Oustaloup cascade), each with and without the IPFC --
  against numpy's eigenvalues of those independent matrices.  The verdicts must agree
  wherever the independent spectral abscissa is clear of zero by 1e-6 1/s (two
  realisations of one loop have the same eigenvalues up to rounding amplified by the
  eigenvalue condition, 1e-10 here); the spectral abscissae agree to 1e-6 (measured
  below 1e-9 on these draws);
* **trajectory verdicts** on signals whose envelope is known in closed form (a decaying,
  a growing and a sustained oscillation, a forced response), and on the FPID loop;
* **settling**: a growing oscillation, which lsiminfo's y_final = y(T) convention makes
  "settle" a few samples before T, has no settling time;
* the simulate JSON's ``stable``/``verdict``/``spectral_abscissa`` against the eigenvalues;
* a user's declared default (``N = Param(20.0)``) is the one that runs;
* graded infeasibility: finite, above :data:`~agclab.tuning.base.INFEASIBLE`, ordered by
  the spectral abscissa, and never reported as a result;
* benchmark percentiles that touch an unstable run are "unstable", not 8.99e307.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import agclab as ag
from agclab import PID
from agclab.verdict import (Basis, LoopVerdict, Verdict, VerdictCriterion, eigen_verdicts, infeasibility,
                            is_linear, loop_verdicts, quiet_time, trajectory_verdicts)

SEED = ag.load_builtin("seed-paper")
STEP = ag.paper_load(ag.LoadKind.STEP)


# ------------------------------------------------------------------ eigenvalues, independent A
def _independent_A_basic(kind, x, ipfc):
    from tests.test_reference_control import build

    return build(kind, x, ipfc)[1]


def _independent_A_catalogue(kind, x, ipfc, cs):
    from tests.test_catalogue_controllers import MAKERS, closed_loop

    ng, make = MAKERS[kind]
    names = list(cs.layout.names)
    vals = dict(zip(names, x))
    IP = (np.array([[vals[f"ipfc{k + 1}.{p}"] for p in ("T", "ka", "kb")] for k in range(3)])
          if ipfc else np.array([[1.0, 0.0, 0.0]] * 3))  # ka = kb = 0: decoupled modes at -1/T
    ctrls = []
    for a in range(3):
        own = [n for n in names if n.startswith(f"area{a + 1}.")]
        ctrls.append(make(*[vals[n] for n in own]))
    return closed_loop(IP, ctrls).A


#: (kind, ipfc) -> seed of the draw; each draw holds stable and unstable candidates (asserted)
EIG_CASES = [("i", False), ("i", True), ("pi", False), ("pi", True), ("pid", False), ("pid", True),
             ("pidn", False), ("pidn", True), ("tid", False), ("tid", True), ("fopid", False), ("fopid", True)]


@pytest.mark.parametrize("kind,ipfc", EIG_CASES, ids=[f"{k}{'+ipfc' if f else ''}" for k, f in EIG_CASES])
def test_eigen_verdicts_against_independent_eigenvalues(kind, ipfc):
    cs = ag.compile_system(SEED, ag.controller_class(kind), facts=ipfc)
    assert is_linear(cs)
    rng = np.random.default_rng(7)
    # three strata -- the controller gains (K*) in the lowest 30 % of the box, in the box,
    # up to 3x the box (an eigenvalue verdict needs no bound) -- so that every draw holds
    # stable and unstable loops; the fractional orders, N and the IPFC stay in their box
    lo, up = np.asarray(cs.layout.lower), np.asarray(cs.layout.upper)
    keep = np.array([not (n.startswith("area") and n.split(".")[-1].startswith("K")) for n in cs.layout.names])
    X = np.vstack([rng.uniform(lo, np.where(keep, up, lo + f * (up - lo)), size=(20, lo.size))
                   for f in (0.3, 1.0, 3.0)])
    got = eigen_verdicts(cs, X)
    basic = kind in ("i", "pi", "pid")
    seen = set()
    for p, v in enumerate(got):
        A = _independent_A_basic(kind, X[p], ipfc) if basic else _independent_A_catalogue(kind, X[p], ipfc, cs)
        w = np.linalg.eigvals(A)
        w = w[np.abs(w) > 1e-9 * max(1.0, np.abs(A).max())]   # the ring's conserved loop flow
        sa = float(w.real.max())
        assert v.basis is Basis.EIGENVALUES
        # the same state structure: the same eigenvalues.  The catalogue's Oustaloup
        # realisations differ (partial fractions against a cascade; FOPID's integral form
        # keeps a slow mode near -wb = -1e-3 1/s that the cascade cancels), so there only
        # the verdict is compared, where the abscissa is clear of zero by 1e-4 1/s
        margin = 1e-6 if basic else 1e-4
        if basic:
            assert v.spectral_abscissa == pytest.approx(sa, abs=1e-6), p
        if abs(sa) > margin:
            assert v.stable == (sa < 0), (p, sa)
            assert v.verdict is (Verdict.STABLE if sa < 0 else Verdict.UNSTABLE)
            seen.add(v.stable)
        # the meshed ring 1-2, 2-3, 1-3 conserves a weighted sum of the line flows (with the
        # IPFC's states on them): one zero mode, named by the states it lives on
        assert len(v.zero_modes) == 1 and set(v.zero_modes[0].split(" + ")) <= set(cs.state_names)
    assert seen == {True, False}, f"the draw of {kind} tests only one answer"


@pytest.mark.parametrize("kind,ipfc", [("pi", False), ("pid", True)])
def test_eigen_verdicts_with_storage_against_the_simulated_growth(kind, ipfc):
    """With a BESS in every area (linear without a power limit) there is no independent
    matrix in the tests, so the eigenvalue verdict is checked against the simulator
    instead: over 400 s of the step load, a loop with spectral abscissa above 0.02 1/s has
    grown by e^(0.02 x 160) = 25x between the windows [240, 320) and [320, 400] s (it is
    ``growing`` or diverged), one below -0.05 1/s has decayed by e^-12 from a response of at
    most ~1 pu (``settled``, range < 1e-4)."""
    system = ag.storage_in_every_area(SEED, "bess")
    cs = ag.compile_system(system, ag.controller_class(kind), facts=ipfc)
    assert is_linear(cs) and cs.storage
    lo, up = np.asarray(cs.layout.lower), np.asarray(cs.layout.upper)
    keep = np.array([not (n.startswith("area") and n.split(".")[-1].startswith("K")) for n in cs.layout.names])
    rng = np.random.default_rng(11)
    X = np.vstack([rng.uniform(lo, np.where(keep, up, lo + f * (up - lo)), size=(12, lo.size)) for f in (0.3, 1.0)])
    ev = eigen_verdicts(cs, X)
    tr = ag.simulate_trajectories(cs, X, STEP, horizon=400.0, stride=10)
    from agclab.verdict import verdict_signals

    idx = [tr.signal_names.index(n) for n in verdict_signals(tr.signal_names)]
    tv = trajectory_verdicts(tr.t, tr.data[:, idx, :], quiet_from=0.0)
    seen = set()
    for p, (e, t) in enumerate(zip(ev, tv)):
        if e.spectral_abscissa > 0.02:
            assert t.verdict in (Verdict.GROWING, Verdict.DIVERGED), (p, e, t)
            seen.add(False)
        elif e.spectral_abscissa < -0.05:
            assert t.verdict is Verdict.SETTLED, (p, e, t)
            seen.add(True)
    assert seen == {True, False}


def test_growing_but_finite_linear_loops_are_unstable():
    """The issue's finding: of 400 random PI candidates (no IPFC) those that do not diverge
    within 50 s are mostly growing; the verdict follows the eigenvalues, not the status."""
    cs = ag.compile_system(SEED, ag.PI, facts=False)
    X = np.random.default_rng(0).uniform(cs.layout.lower, cs.layout.upper, (400, cs.layout.size))
    res = ag.simulate_population(cs, X, STEP)
    v = loop_verdicts(cs, X, STEP, status=res.status)
    finite = np.asarray(res.stable)
    growing = [p for p in np.flatnonzero(finite) if v[p].spectral_abscissa > 0]
    assert len(growing) >= 5 and all(not v[p].stable for p in growing)
    assert all(v[p].verdict is Verdict.DIVERGED for p in np.flatnonzero(~finite))


# ------------------------------------------------------------------ trajectory verdicts
def _osc(rate, t, forced=False):
    y = np.exp(rate * t) * np.sin(2 * np.pi * 0.3 * t)
    return np.stack([y, 0.5 * y], axis=1)  # (N, K = 2 signals)


@pytest.mark.parametrize("rate,want", [(-0.5, Verdict.SETTLED), (-0.02, Verdict.DECAYING),
                                       (0.0, Verdict.OSCILLATING), (0.02, Verdict.GROWING)])
def test_trajectory_verdict_of_known_envelopes(rate, want):
    """Windows [30, 40) and [40, 50] s of a 50 s record: the range ratio of exp(rate t)
    sin(...) between them is about exp(10 rate): 0.82 (decaying past the 10 % margin),
    1 (sustained), 1.22 (growing); exp(-0.5 * 40) = 2e-9 is inside 1e-4 (settled)."""
    t = np.arange(0, 5001) * 0.01
    v = trajectory_verdicts(t, _osc(rate, t), quiet_from=0.0)[0]
    assert v.verdict is want and v.basis is Basis.TRAJECTORY
    assert v.stable == (want is Verdict.SETTLED)


def test_trajectory_verdict_forced_and_diverged():
    t = np.arange(0, 5001) * 0.01
    y = 0.01 * np.sin(t)[:, None]
    assert trajectory_verdicts(t, y, quiet_from=50.0)[0].verdict is Verdict.BOUNDED
    assert trajectory_verdicts(t, y * np.exp(0.05 * t)[:, None], quiet_from=50.0)[0].verdict is Verdict.GROWING
    bad = y.copy()
    bad[-10:] = np.nan
    assert trajectory_verdicts(t, bad)[0].verdict is Verdict.DIVERGED
    # a load step at 45 s leaves 5 s of the 20 s tail: the windows start at the step
    late = np.where(t >= 45, 0.01 * np.exp(-(t - 45)) * np.cos(3 * (t - 45)), 0.0)[:, None]
    assert trajectory_verdicts(t, late, quiet_from=45.0)[0].verdict is Verdict.BOUNDED
    assert quiet_time(STEP, 50.0) == 0.0
    with pytest.raises(ag.OptionError, match="tail must be in"):
        VerdictCriterion(tail=0.0)


def test_fpid_verdicts_from_the_free_response():
    """FPID is nonlinear: its verdict comes from its free response (the horizon, then 100 s
    with the disturbance held).  The paper's FPID + IPFC gains (Tables 6 and 7) settle, on
    the step load and on the paper's random load (which changes until late in the run, so
    its own last 20 s could not show it); a 10 s horizon gives the same verdict."""
    from tests.test_reference_solve_ivp import PAPER_FPID_IPFC

    cs = ag.compile_system(SEED, ag.FPID, facts=True)
    assert not is_linear(cs)
    x = np.asarray(PAPER_FPID_IPFC, dtype=float)[None, :]
    tr = ag.simulate_trajectories(cs, x, STEP)
    v = loop_verdicts(cs, x, STEP, trajectory=tr)[0]
    assert v.verdict is Verdict.SETTLED and v.stable and v.envelope[1] <= 1e-4
    rnd = ag.paper_load(ag.LoadKind.RANDOM, seed=0)
    assert quiet_time(rnd, 50.0) > 30.0
    assert loop_verdicts(cs, x, rnd)[0].verdict is Verdict.SETTLED
    assert loop_verdicts(cs, x, STEP, horizon=10.0)[0].verdict is Verdict.SETTLED
    # without IPFC, from the layout's default gains: K1 x 20 (the saturated ACE input) is a
    # limit cycle of constant range (0.88 measured in both windows), K3 x 0.1 still decays
    # at the end of its free response; neither is called stable
    plain = ag.compile_system(SEED, ag.FPID, facts=False)
    names = list(plain.layout.names)
    X = np.tile(np.asarray(plain.layout.default, dtype=float), (2, 1))
    for a in range(3):
        X[0, names.index(f"area{a + 1}.K1")] *= 20.0
        X[1, names.index(f"area{a + 1}.K3")] *= 0.1
    cyc, slow = loop_verdicts(plain, X, STEP)
    assert cyc.verdict is Verdict.OSCILLATING and not cyc.stable and cyc.envelope[0] > 0.1
    assert slow.verdict is Verdict.DECAYING and not slow.stable


def test_held_disturbance_holds_the_value_at_the_horizon():
    from agclab.verdict import held_disturbance

    rnd = ag.paper_load(ag.LoadKind.RANDOM, seed=0)
    h = held_disturbance(rnd, 23.0)
    t = np.array([0.0, 5.0, 22.9, 23.0, 60.0, 1e4])
    np.testing.assert_array_equal(h(t[:3]), rnd(t[:3]))
    np.testing.assert_array_equal(h(t[3:]), np.repeat(rnd(np.array([23.0])), 3, axis=0))


# ------------------------------------------------------------------ settling
def test_a_growing_oscillation_has_no_settling_time():
    from agclab.metrics import SettlingBand, signal_metrics

    t = np.arange(0, 5001) * 0.01
    grow = np.exp(0.05 * t) * np.sin(2 * np.pi * 0.3 * t)
    m = signal_metrics(t, grow)
    assert not m.settled and math.isnan(m.settling_time) and m.defined
    assert m.as_dict()["settling_time"] is None and m.as_dict()["undershoot"] is not None
    # without the hold rule (hold = 0) lsiminfo's convention "settles" it near T
    m0 = signal_metrics(t, grow, SettlingBand(hold=0.0))
    assert 49.5 < m0.settling_time <= 50.0
    # a response that settles at 2.98 s of 10 s keeps its settling time
    tt = np.linspace(0.0, 10.0, 11)
    assert signal_metrics(tt, np.where(tt < 3, 1.0, 0.0)).settling_time == pytest.approx(2.98)
    with pytest.raises(ag.OptionError, match=r"settling hold must be a fraction in \[0, 1\)"):
        SettlingBand(hold=1.0)


# ------------------------------------------------------------------ the CLI's JSON
def _simulate_json(*args):
    """``agclab simulate --study seed-paper --json ARGS`` in this process (agclab.cli.main: the
    command's code without a process's start and kernel loading; the installed entry point in
    a real process is tests/test_cli_simulate.py's)."""
    import contextlib
    import io

    from agclab.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["simulate", "--study", "seed-paper", "--json", *args])
    assert code == 0, err.getvalue()
    return json.loads(out.getvalue())


def test_simulate_json_reports_the_eigenvalue_verdict():
    cs = ag.compile_system(SEED, ag.PI, facts=False)
    X = np.random.default_rng(0).uniform(cs.layout.lower, cs.layout.upper, (400, cs.layout.size))
    res = ag.simulate_population(cs, X, STEP)
    v = eigen_verdicts(cs, X)
    grow = next(p for p in range(400) if res.stable[p] and v[p].spectral_abscissa > 1e-3)
    damp = next(p for p in range(400) if res.stable[p] and v[p].spectral_abscissa < -1e-3)
    for p, want in ((grow, False), (damp, True)):
        d = _simulate_json("--controller", "pi", "--params", ",".join(repr(float(a)) for a in X[p]))
        assert d["stable"] is want and d["verdict"] == ("stable" if want else "unstable")
        assert d["verdict_basis"] == "eigenvalues"
        assert d["spectral_abscissa"] == pytest.approx(v[p].spectral_abscissa, rel=1e-9)
        assert d["objectives"]["itae"] is not None  # the run finished: its numbers are reported


# ------------------------------------------------------------------ a user's declarations stand
def test_a_users_declared_default_is_the_one_that_runs(tmp_path):
    """A PID whose file declares N = 20 (the built-in: 100) and an exact derivative (the
    built-in PID: filtered): both stand unless the user sets them."""
    f = tmp_path / "mypid.py"
    f.write_text(textwrap.dedent('''
        from agclab.components import Controller, Option, Param, ParamKind, State
        from agclab.controllers import DerivativeMode

        class MyPID(Controller):
            KP = Param(0.2, "", "proportional gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
            KI = Param(0.3, "1/s", "integral gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
            KD = Param(0.1, "s", "derivative gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
            N = Param(20.0, "rad/s", "derivative filter bandwidth", ParamKind.OPTION, low=0.0, low_open=True)
            derivative = Option(DerivativeMode.EXACT, "filtered or exact", choices=DerivativeMode)

            def state_list(self):
                s = (State("int", "integral of ACE", "pu s"),)
                if self.derivative is DerivativeMode.FILTERED:
                    s += (State("dfilt", "derivative filter", "pu"),)
                return s

            def equations(self, p, x, u, dx, y):
                dx.int = u.ace
                if self.derivative is DerivativeMode.FILTERED:
                    dx.dfilt = p.N * (u.ace - x.dfilt)
                    d = p.N * (u.ace - x.dfilt)
                else:
                    d = u.dace
                y.uc = -(p.KP * u.ace + p.KI * x.int + p.KD * d)
    '''))
    from agclab.controllers import ControllerSpec, DerivativeMode, controller_spec

    spec = controller_spec(f"{f}:MyPID")
    comp = spec.component()
    assert comp.values()["N"] == 20.0 and comp.derivative is DerivativeMode.EXACT
    assert spec.get("N") == 20.0 and spec.get("derivative") is DerivativeMode.EXACT and spec.given() == {}
    set_ = controller_spec(f"{f}:MyPID", N=50.0, derivative="filtered")
    assert set_.component().values()["N"] == 50.0 and set_.component().derivative is DerivativeMode.FILTERED
    assert set_.given() == {"N": 50.0, "derivative": DerivativeMode.FILTERED}
    # the built-ins keep their defaults
    pid = ControllerSpec(ag.PID)
    assert pid.component().values()["N"] == 100.0 and pid.get("derivative") is DerivativeMode.FILTERED
    assert repr(pid) == "ControllerSpec(pid)"
    assert repr(ControllerSpec(ag.PID, N=50.0)) == "ControllerSpec(pid, N=50.0)"
    # and the filtered user PID at its own N = 50 is the built-in PID at N = 50, to the bit
    user = ag.compile_system(SEED, set_, facts=False)
    ref = ag.compile_system(SEED, ControllerSpec(ag.PID, N=50.0), facts=False)
    x = np.tile(ref.layout.default, (1, 1))
    from agclab.linear import linearize

    np.testing.assert_array_equal(linearize(user, x).A, linearize(ref, x).A)


# ------------------------------------------------------------------ graded infeasibility
def test_graded_penalties_order_unstable_candidates_and_are_never_reported():
    from agclab.tuning.base import INFEASIBLE
    from agclab.tuning.problem import TuningProblem

    cs = ag.compile_system(SEED, ag.PI, facts=False)
    X = np.random.default_rng(3).uniform(cs.layout.lower, cs.layout.upper, (60, cs.layout.size))
    g = infeasibility(cs, X)
    sa = np.array([v.spectral_abscissa for v in eigen_verdicts(cs, X)])
    assert np.all((g >= 0) & (g < 1))
    up = sa > 0
    order = np.argsort(sa[up])
    assert np.all(np.diff(g[up][order]) >= 0)             # more unstable, more infeasible
    np.testing.assert_allclose(g[up], sa[up] / (1 + sa[up]), rtol=1e-12)
    plain = TuningProblem(cs, STEP)
    graded = TuningProblem(cs, STEP, graded=True)
    v0, v1 = plain(X), graded(X)
    bad = ~np.isfinite(v0)
    assert bad.any() and np.all(np.isfinite(v1))
    np.testing.assert_array_equal(v1[~bad], v0[~bad])
    assert np.all(v1[bad] >= INFEASIBLE) and np.all(v0[~bad] < INFEASIBLE)
    np.testing.assert_allclose(v1[bad], INFEASIBLE * (1 + infeasibility(cs, X[bad])), rtol=1e-15)
    assert graded.describe() == plain.describe()          # not part of the problem's identity
    # a run whose candidates are all infeasible reports +inf, not a penalty
    from agclab.tuning.driver import record_steps
    from agclab.tuning.optimizer import settings_for

    s = settings_for("cma", pop_size=8, max_evaluations=16)
    steps = record_steps(s.steps(graded.lower, graded.upper, seed=1, names=graded.names))
    Xq, _ = next(steps)
    try:
        while True:
            Xq, _ = steps.send(np.full(Xq.shape[0], INFEASIBLE * 1.5))
    except StopIteration as stop:
        r = stop.value
    assert math.isinf(r.objective) and all(math.isinf(h) for h in r.history_best)
    assert r.improvements == ()


@pytest.mark.parametrize("opt,seed", [("nevergrad:NGOpt", 3), ("nevergrad:NGOpt", 4), ("cma", 3), ("cma", 4),
                                      ("pymoo:GA", 3), ("pymoo:GA", 4)])
def test_rank_based_optimisers_find_a_stable_pi_ipfc_best(opt, seed, tmp_path):
    """PI + IPFC from a random start within 1,500 evaluations (issue 18: NGOpt never found
    a stable candidate with +inf for the unstable ones)."""
    from agclab.tuning.optimizer import settings_for
    from agclab.tuning.problem import TuningProblem
    from agclab.tuning.study import run_study

    cs = ag.compile_system(SEED, ag.PI, facts=True)
    prob = TuningProblem(cs, STEP)
    s = settings_for(opt, pop_size=30, max_evaluations=1500)
    res = run_study(prob, settings=s, runs=1, seed=seed, out=tmp_path / "o", workers=1)
    d = res.to_dict()
    assert d["best"]["stable"] is True and d["best"]["verdict"] == "stable"
    assert d["best"]["spectral_abscissa"] < 0 and d["best"]["objective"] < 1e3
    saved = json.loads((tmp_path / "o" / "best.json").read_text())
    assert saved == d["best"]["params"]


# ------------------------------------------------------------------ benchmark percentiles
def test_benchmark_percentiles_never_print_a_stand_in_for_infinity():
    from agclab.tuning.benchmark import percentiles

    M = np.array([[1.0, np.inf], [2.0, np.inf], [np.inf, 3.0], [4.0, np.inf]])
    q25, q50, q75, q100 = percentiles(M, (25, 50, 75, 100))
    # column 0: 1, 2, 4, inf -> Q25 = 1.75, Q50 = 3, Q75 interpolates towards inf
    np.testing.assert_allclose([q25[0], q50[0]], [1.75, 3.0])
    assert math.isinf(q75[0]) and math.isinf(q100[0])
    assert math.isinf(q25[1]) and math.isinf(q50[1])       # three of four unstable
    assert all(v < 1e300 or math.isinf(v) for q in (q25, q50, q75, q100) for v in q)


def test_runs_boxplot_of_all_unstable_runs_draws():
    from agclab.plotting import runs_boxplot

    fig = runs_boxplot([{"label": "a", "color": "C0", "values": [np.inf, np.inf]},
                        {"label": "b", "color": "C1", "values": [1.0, 2.0, np.inf]}])
    labels = [t.get_text() for t in fig.axes[0].get_xticklabels()]
    assert labels == ["a\n(all unstable)", "b\n(1 unstable)"]
    fig.savefig(__import__("io").BytesIO(), format="png")


# ------------------------------------------------------------------ effort about the steady state
@pytest.mark.parametrize("study,kind", [("seed-paper", "i"), ("seed-paper-res", "pi")])
def test_effort_is_the_control_beyond_the_steady_state(study, kind):
    """EFFORT = int sum_i (u_i - u_ss,i)^2 dt with u_ss,i = PL_i - (renewable injection in
    area i), against the trapezoidal rule on the recorded u, loads and source injections
    (every 0.01 s).  The kernel integrates the same integrand by RK4's quadrature; the
    trapezoid's error on the jump of (u - PL)^2 at the step (u = 0, PL = 0.1 pu at t = 0+)
    is about h/2 (0.1^2 + 0.01^2 + 0.2^2) = 2.5e-4 absolute, the rest O(h^2): 1e-3 relative."""
    system = ag.load_builtin(study)
    cs = ag.compile_system(system, ag.controller_class(kind), facts=False)  # with its sources
    assert bool(cs.sources) == (study == "seed-paper-res")
    x = np.asarray(cs.layout.default, dtype=float)
    load = ag.step_load([0.1, 0.01, 0.2][:system.n_areas])
    tr = ag.simulate_trajectories(cs, x[None, :], load)
    PL = tr.load_signal()
    dev = np.zeros((tr.t.size, system.n_areas))
    for a in range(system.n_areas):
        dev[:, a] = tr.signal(f"u{a + 1}") - PL[:, a]
        for j in cs.sources:
            src = system.sources[j]
            if src.area == a:
                dev[:, a] += tr.signal(src.name)
    want = np.trapezoid(np.sum(dev ** 2, axis=1), tr.t)
    got = tr.objectives[0, ag.Objective.EFFORT.index]
    assert got == pytest.approx(want, rel=1e-3)
    # and it is not the old int sum u^2 (which counts the steady control u_ss itself)
    old = np.trapezoid(np.sum(np.stack([tr.signal(f"u{a + 1}") for a in range(system.n_areas)], 1) ** 2, 1), tr.t)
    assert abs(got - old) > 0.1 * old


def test_the_pareto_knee_restores_frequency(tmp_path):
    """The issue's command: the knee of an ITAE-effort front is chosen among the points
    that settle, best.json's record says which constraint it met, and the knee
    re-simulated has |df| and |ACE| at t = 50 s below 1e-3."""
    out = tmp_path / "front"
    p = subprocess.run([sys.executable, "-m", "agclab", "tune", "--study", "seed-paper", "--controller", "fpid",
                        "--ipfc", "--objectives", "itae,effort", "--runs", "2", "--pop", "40", "--generations", "25",
                        "--workers", "1", "--json", "--out", str(out)], capture_output=True, text=True, timeout=1200)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    c = d["best"]["constraint"]
    assert c["met"] and c["tolerance"] == 1e-3 and c["df_end"] <= 1e-3 and c["ace_end"] <= 1e-3
    assert d["knee"]["settles"] and d["summary"]["settling_points"] >= 1
    s = _simulate_json("--controller", "fpid", "--ipfc", "--params-file", str(out / "best.json"))
    end = {k: v for k, v in s["signals"].items()}
    assert s["stable"] is True
    cs = ag.compile_system(SEED, ag.FPID, facts=True)
    x = cs.layout.vector(json.loads((out / "best.json").read_text()))
    tr = ag.simulate_trajectories(cs, x[None, :], STEP)
    for a in range(3):
        assert abs(tr.signal(f"df{a + 1}")[-1]) <= 1e-3 and abs(tr.signal(f"ace{a + 1}")[-1]) <= 1e-3
    assert end  # the simulate run reported its metrics


# ------------------------------------------------------------------ progress where a user waits
def test_a_first_compile_is_announced_once(tmp_path, monkeypatch):
    """Issue 22 item 3: with an empty kernel cache the first simulation of a structure
    calls ``agclab.simulate.compile_notice`` once, naming the structure; the second
    simulation (compiled in this process) and a new process (numba's disk cache) do not."""
    import agclab.kernel.cache as cg
    import agclab.simulate as sim
    from agclab.config import system_from_dict

    monkeypatch.setenv("AGCLAB_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(cg, "_CACHE", {})
    said: list[str] = []
    monkeypatch.setattr(sim, "compile_notice", said.append)
    one = system_from_dict({"name": "one-area-notice", "areas": [{"unit": "nonreheat"}], "lines": []})
    cs = ag.compile_system(one, ag.I, facts=False)
    x = np.asarray(cs.layout.default)[None, :]
    load = ag.step_load([0.01])
    ag.simulate_trajectories(cs, x, load, horizon=1.0)
    ag.simulate_trajectories(cs, x, load, horizon=1.0)
    assert said == ["compiling kernels for one-area-notice: i (first use; cached afterwards)"]
    code = ("import numpy as np, agclab as ag, agclab.simulate as sim\n"
            "from agclab.config import system_from_dict\n"
            "said = []; sim.compile_notice = said.append\n"
            "one = system_from_dict({'name': 'one-area-notice', 'areas': [{'unit': 'nonreheat'}], 'lines': []})\n"
            "cs = ag.compile_system(one, ag.I, facts=False)\n"
            "ag.simulate_trajectories(cs, np.asarray(cs.layout.default)[None, :], ag.step_load([0.01]), horizon=1.0)\n"
            "print(said)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                       env={**__import__("os").environ, "AGCLAB_CACHE": str(tmp_path / "cache")})
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]"          # loaded from numba's disk cache: nothing to say


def test_simulate_json_for_nonlinear_loops():
    """The done-when of issue 18 through the command line: an FPID loop in a limit cycle
    (K1 x 20 of the layout's defaults) prints "stable": false, "oscillating"; the layout's
    default FPID gains settle and print true; both decided from the free response."""
    cs = ag.compile_system(SEED, ag.FPID, facts=False)
    names = list(cs.layout.names)
    x = np.asarray(cs.layout.default, dtype=float)
    cyc = x.copy()
    for a in range(3):
        cyc[names.index(f"area{a + 1}.K1")] *= 20.0
    for vec, stable, verdict in ((cyc, False, "oscillating"), (x, True, "settled")):
        d = _simulate_json("--controller", "fpid", "--params", ",".join(repr(float(v)) for v in vec))
        assert d["stable"] is stable and d["verdict"] == verdict and d["verdict_basis"] == "trajectory"
        assert d["spectral_abscissa"] is None
