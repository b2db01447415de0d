"""The linear loops (no control, I, PI, PID with the N = 100 filter; with and without IPFC)
against python-control's ``forced_response`` on a state-space model built here.

What is compared: the A, B, C matrices of spec sections 1, 2 and 4 are assembled in this
file from the spec (their own state order: df, Pg, Pt, z per area, the three line states,
the IPFC states, the integrators, the derivative filters; the controller is folded into A
since u is a linear function of the state).  ``forced_response`` propagates the exact
solution with the matrix exponential; it is run once per constant-load segment, so the
load steps are exact; the loads are spec section 7's step and random pattern, built in
``test_loads.py``.  Compared with agclab at dt = 0.01 s (classical RK4):

* signals df_i, line flows, Ptie_i, ACE_i and the IPFC outputs: 1e-5 absolute (RK4's
  error on these linear loops is 1e-8..3e-6, measured); for the unstable paper I gains
  (Table 8, no IPFC), whose oscillation grows to ~1e2 within 50 s, 1e-5 relative to the
  signal's peak (RK4's phase error accumulates over the growing oscillation: 2e-6
  measured);
* u_i: 1e-5 absolute for none/I/PI (3.6e-6 measured at worst, PI + IPFC); for PID the
  N = 100 rad/s filter at h N = 1 makes RK4's u wrong by up to 8.5e-3 during the first
  steps after t = 0 and after every load jump (RK4's factor 0.375 per step against
  exp(-1) = 0.368 on the filter mode), so u is checked over the whole horizon to twice the
  error measured per case (``PID_U``: 5.2e-3..8.5e-3; RK4 is deterministic, the factor
  absorbs another CPU's rounding), to 1e-5 outside 0.15 s windows after the load changes
  (measured 9e-6 at worst), and in the accurate mode a user can choose, ``substeps = 4``
  (h N = 0.25), to twice its measured error (1.1e-5..1.8e-5);
* the convergence order as the step halves (dt, dt/2, dt/4 by substeps 1, 2, 4, the way
  diffrax's ``test_integrate.py`` measures it): log2 of each error ratio in [3.8, 4.8],
  RK4's order 4 (measured 4.00-4.08 for none/I/PI; 4.05-4.62 for PID, whose filter mode
  converges faster while h N shrinks from 1);
* objectives: ITAE, IAE, ITSE, ISE and the frequency-and-tie ITAE integrated from the
  exact response on a 1 ms grid with the trapezoidal rule (its error is O(h^2): below
  2e-7 relative against a 0.25 ms grid, measured; 2.2e-7 taken as its bound): per case
  (issue 19, item 6), 2x agclab's measured error (``OBJ_MEASURED``, from
  ``PYTHONPATH=src python -m tests.measure_catalogue_tolerances reference``: 1.7e-8 (no
  control, step) to 6.8e-6 (the IAE of PI + IPFC on the step load)), and never below 2x
  the reference's own error (4.4e-7: below that the test cannot tell agclab's error from
  the reference's).  RK4 is deterministic, so the measured error is reproducible up to
  rounding (~1e-13) on another CPU; the factor 2 covers that and a change of the
  reference's library;
* the stable/unstable verdict on random gains in the bounds, against the exact response's
  verdict with the divergence criterion pinned here (within 50 s the 1-norm of the state
  reaches 1e4 or some |df_i| passes 5 Hz; a test checks that agclab uses the same), and
  consistency with the eigenvalues: a candidate whose A is Hurwitz is never flagged
  unstable.  Each draw holds both stable and unstable candidates (asserted).
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

import agclab as ag
from agclab.builtin import paper_reported
from tests.test_loads import spec_scenario

TG, TT, KR, TR, KP, TP, R, B = 0.08, 0.3, 0.5, 10.0, 120.0, 20.0, 2.4, 0.425
W = 2.0 * math.pi * 0.0866
NGAIN = {"none": 0, "i": 1, "pi": 2, "pid": 3}
#: the divergence criterion, pinned here (spec section 3 asks for "a bound far above any
#: physical deviation"; agclab's choice, checked by test_divergence_criterion_is_agclabs)
BOUND = 1.0e4        # 1-norm of the state
DF_LIMIT = 5.0       # |df_i|, Hz


def diverges(S) -> bool:
    """agclab's criterion on the exact states S (n_states, N); df_i are rows 0..2."""
    if not np.all(np.isfinite(S)):
        return True
    return bool(np.max(np.sum(np.abs(S), axis=0)) >= BOUND or np.max(np.abs(S[:3])) > DF_LIMIT)
OUTPUTS = ("df1", "df2", "df3", "P12", "P23", "P13", "Ptie1", "Ptie2", "Ptie3",
           "ace1", "ace2", "ace3", "u1", "u2", "u3", "ipfc1", "ipfc2", "ipfc3")


def build(kind: str, x, ipfc: bool, N: float = 100.0):
    """State-space (A, B, C) of the closed loop; returns the system and its state count."""
    x = np.asarray(x, dtype=float)
    ng = NGAIN[kind]
    G = x[:3 * ng].reshape(3, ng) if ng else np.zeros((3, 0))
    IP = x[3 * ng:3 * ng + 9].reshape(3, 3) if ipfc else None
    idx = {}
    n = 0
    for blk in ("df", "Pg", "Pt", "z"):
        for i in range(3):
            idx[f"{blk}{i}"] = n
            n += 1
    for ln in ("P12", "P23", "P13"):
        idx[ln] = n
        n += 1
    if ipfc:
        for k in range(3):
            idx[f"x{k}"] = n
            n += 1
    if ng:
        for i in range(3):
            idx[f"int{i}"] = n
            n += 1
    if kind == "pid":
        for i in range(3):
            idx[f"xf{i}"] = n
            n += 1

    def e(name):
        v = np.zeros(n)
        v[idx[name]] = 1.0
        return v

    zero = np.zeros(n)
    xo = [e(f"x{k}") if ipfc else zero for k in range(3)]
    p12 = e("P12") + xo[0]
    p23 = e("P23") + xo[1]
    p13 = e("P13") - xo[2]                      # IPFC 3 acts on 3 -> 1
    ptie = [p12 + p13, -p12 + p23, -p13 - p23]
    ace = [B * e(f"df{i}") + ptie[i] for i in range(3)]
    u = []
    for i in range(3):
        ui = zero.copy()
        if kind == "i":
            ui = -G[i, 0] * e(f"int{i}")
        elif kind == "pi":
            ui = -(G[i, 0] * ace[i] + G[i, 1] * e(f"int{i}"))
        elif kind == "pid":
            ui = -(G[i, 0] * ace[i] + G[i, 1] * e(f"int{i}") + G[i, 2] * N * (ace[i] - e(f"xf{i}")))
        u.append(ui)
    A = np.zeros((n, n))
    Bm = np.zeros((n, 3))
    for i in range(3):
        pm = KR * e(f"Pt{i}") + (1.0 - KR) * e(f"z{i}")
        A[idx[f"df{i}"]] = (KP * (pm - ptie[i]) - e(f"df{i}")) / TP
        Bm[idx[f"df{i}"], i] = -KP / TP
        A[idx[f"Pg{i}"]] = (u[i] - e(f"df{i}") / R - e(f"Pg{i}")) / TG
        A[idx[f"Pt{i}"]] = (e(f"Pg{i}") - e(f"Pt{i}")) / TT
        A[idx[f"z{i}"]] = (e(f"Pt{i}") - e(f"z{i}")) / TR
        if ng:
            A[idx[f"int{i}"]] = ace[i]
        if kind == "pid":
            A[idx[f"xf{i}"]] = N * (ace[i] - e(f"xf{i}"))
    A[idx["P12"]] = W * (e("df0") - e("df1"))
    A[idx["P23"]] = W * (e("df1") - e("df2"))
    A[idx["P13"]] = W * (e("df0") - e("df2"))
    if ipfc:
        psync = [e("P12"), e("P23"), -e("P13")]
        for k in range(3):
            T_, ka, kb = IP[k]
            A[idx[f"x{k}"]] = (-e(f"x{k}") + ka * e(f"df{k}") + kb * psync[k]) / T_
    C = np.vstack([e(f"df{i}") for i in range(3)] + [p12, p23, p13] + ptie + ace + u + xo)
    return ct.ss(A, Bm, C, np.zeros((C.shape[0], 3))), A


def exact_response(sys_, load: ag.LoadScenario, horizon=50.0, dt=0.01):
    """forced_response segment by segment (constant load in each): (t, outputs, states)."""
    assert np.all(load.slopes == 0.0)
    edges = sorted({0.0, horizon, *[float(s) for s in load.times if 0.0 < s < horizon]})
    x0 = np.zeros(sys_.nstates)
    ts, ys, xs = [], [], []
    for a, b in zip(edges[:-1], edges[1:]):
        m = int(round((b - a) / dt))
        t = a + dt * np.arange(m + 1)
        U = np.repeat(load(a)[:, None], t.size, axis=1)
        r = ct.forced_response(sys_, T=t, U=U, X0=x0, return_x=True)
        ts.append(t[:-1])
        ys.append(r.outputs[:, :-1])
        xs.append(r.states[:, :-1])
        x0 = r.states[:, -1]
    out = sys_.C @ x0
    ts.append(np.array([horizon]))
    ys.append(out[:, None])
    xs.append(x0[:, None])
    return np.concatenate(ts), np.hstack(ys), np.hstack(xs)


def exact_objectives(t, Y):
    ace = Y[9:12]
    df = Y[0:3]
    lines = Y[3:6]
    sa = np.abs(ace).sum(axis=0)
    sq = (ace ** 2).sum(axis=0)
    ft = np.abs(df).sum(axis=0) + np.abs(lines).sum(axis=0)
    return np.array([np.trapezoid(t * sa, t), np.trapezoid(sa, t), np.trapezoid(t * sq, t),
                     np.trapezoid(sq, t), np.trapezoid(t * ft, t)])


def _load(name):
    """Spec section 7's step, or its random pattern (seed 2), built in test_loads.py."""
    return spec_scenario("step") if name == "step" else spec_scenario("random", seed=2)


_REP = paper_reported()["gains"]
PAPER_I = [_REP["table8_i"][a][0] for a in ("area1", "area2", "area3")]
IPFC_SET = [1.2631, 1.6052, 1.6098, 1.6707, 1.9707, 1.3558, 1.4452, 1.3415, 1.0381]
GAINS = {
    ("none", False): [],
    ("i", False): [0.9056, 0.4762, 0.4642],
    ("i", True): [0.4399, 0.895, 1.3208, 0.9658, 1.4515, 0.6041, 1.5338, 0.5736, 0.3848, 0.056,
                  0.6216, 1.2304],
    ("pi", False): [0.6726, 0.2218, 0.2434, 0.1552, 0.0172, 0.4492],
    ("pi", True): [1.6634, 1.8573, 0.794, 1.5019, 1.2349, 0.6369, 1.1302, 0.325, 0.1777,
                   0.1258, 0.5031, 0.9081, 0.0332, 1.9425, 0.2821],
    ("pid", False): [1.4086, 0.3888, 1.4311, 0.0159, 1.2619, 1.3227, 1.8952, 1.6316, 1.9352],
    ("pid", True): [1.583, 1.5908, 1.7667, 0.3071, 1.8768, 1.858, 1.7045, 0.5775, 1.4266,
                    0.6345, 1.8365, 0.3816, 1.9376, 0.8409, 0.0202, 1.0044, 0.0552, 0.4992],
}
CASES = [(k, i, ld) for (k, i) in GAINS for ld in ("step", "random")]
_CACHE = {}


def _run(kind, ipfc, load, x=None):
    key = (kind, ipfc, load, None if x is None else tuple(x))
    if key not in _CACHE:
        x = GAINS[(kind, ipfc)] if x is None else x
        sys_, _ = build(kind, x, ipfc)
        ld = _load(load)
        t, Y, _ = exact_response(sys_, ld)
        cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.controller_class(kind), facts=ipfc)
        tr = ag.simulate_trajectories(cs, np.asarray(x, dtype=float).reshape(1, -1), ld)
        _CACHE[key] = (t, Y, tr)
    return _CACHE[key]


def _id(c):
    return f"{c[0]}{'+ipfc' if c[1] else ''}-{c[2]}"


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_plant_signals(case):
    kind, ipfc, load = case
    t, Y, tr = _run(*case)
    np.testing.assert_allclose(tr.t, t, atol=1e-9)
    names = OUTPUTS[:12] + (OUTPUTS[15:] if ipfc else ())
    for nm in names:
        err = np.max(np.abs(tr.signal(nm, 0) - Y[OUTPUTS.index(nm)]))
        assert err <= 1e-5, (nm, err)


#: Measured at dt = 0.01 s (agclab 6238176, rounded up): the largest |u_i - exact| of the
#: PID loops over the 50 s, and with substeps = 4.
PID_U = {"pid-step": 7.1e-3, "pid-random": 8.6e-3, "pid+ipfc-step": 5.2e-3, "pid+ipfc-random": 8.6e-3}
PID_U_SUB4 = {"pid-step": 1.5e-5, "pid-random": 1.8e-5, "pid+ipfc-step": 1.1e-5, "pid+ipfc-random": 1.8e-5}
MARGIN = 2.0


def _u_error(tr, Y) -> float:
    return max(float(np.max(np.abs(tr.signal(nm, 0) - Y[OUTPUTS.index(nm)]))) for nm in ("u1", "u2", "u3"))


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_control_signals(case):
    """u_i over the whole horizon: 1e-5 for none/I/PI, MARGIN x the measured error for PID."""
    t, Y, tr = _run(*case)
    tol = MARGIN * PID_U[_id(case)] if case[0] == "pid" else 1e-5
    assert _u_error(tr, Y) <= tol


def _substeps(case, k):
    kind, ipfc, load = case
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.controller_class(kind), facts=ipfc)
    x = np.asarray(GAINS[(kind, ipfc)], dtype=float).reshape(1, -1)
    return ag.simulate_trajectories(cs, x, _load(load), substeps=k)


PID_CASES = [c for c in CASES if c[0] == "pid"]


@pytest.mark.parametrize("case", PID_CASES, ids=[_id(c) for c in PID_CASES])
def test_pid_control_signal_with_substeps_4(case):
    """The accurate mode: 4 RK4 steps per dt (h N = 0.25) bring the filtered derivative's u
    to MARGIN x its measured error (1.1e-5..1.8e-5), over 300 times closer than one step."""
    t, Y, tr1 = _run(*case)
    tr = _substeps(case, 4)
    np.testing.assert_allclose(tr.t, t, atol=1e-9)
    err = _u_error(tr, Y)
    assert err <= MARGIN * PID_U_SUB4[_id(case)]
    assert err * 300 <= _u_error(tr1, Y)


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_rk4_convergence_order(case):
    """Each halving of the step (dt, dt/2, dt/4) divides the error of the plant signals and
    of u by 2^order with order in [3.8, 4.8]: RK4's fourth order on these linear loops."""
    kind, ipfc, load = case
    t, Y, tr1 = _run(*case)
    names = OUTPUTS[:12] + (OUTPUTS[15:] if ipfc else ())
    errs = []
    for tr in (tr1, _substeps(case, 2), _substeps(case, 4)):
        plant = max(float(np.max(np.abs(tr.signal(nm, 0) - Y[OUTPUTS.index(nm)]))) for nm in names)
        errs.append((plant, _u_error(tr, Y)))
    for i in (0, 1):
        if errs[0][i] == 0.0:        # no control: u = 0 exactly in both
            continue
        orders = [math.log2(errs[j][i] / errs[j + 1][i]) for j in (0, 1)]
        assert all(3.8 <= o <= 4.8 for o in orders), (i, orders, errs)


@pytest.mark.parametrize("case", [c for c in CASES if c[0] == "pid"], ids=[_id(c) for c in CASES if c[0] == "pid"])
def test_pid_control_signal_outside_filter_transients(case):
    t, Y, tr = _run(*case)
    keep = np.ones(t.size, dtype=bool)
    for tb in _load(case[2]).times:
        keep &= ~((t >= tb - 1e-9) & (t < tb + 0.15))
    for nm in ("u1", "u2", "u3"):
        err = np.abs(tr.signal(nm, 0) - Y[OUTPUTS.index(nm)])
        assert np.max(err[keep]) <= 1e-5, nm
        assert np.max(err) <= 2e-2, nm        # and bounded inside the windows


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_objectives(case):
    kind, ipfc, load = case
    x = GAINS[(kind, ipfc)]
    sys_, _ = build(kind, x, ipfc)
    t, Y, _ = exact_response(sys_, _load(load), dt=0.001)
    want = exact_objectives(t, Y)
    _, _, tr = _run(*case)
    tol = 2.0 * max(OBJ_MEASURED[_id(case)], REF_OBJ_ERR)
    np.testing.assert_allclose(tr.objectives[0, :5], want, rtol=tol)


#: measured max over the 5 objectives of |agclab / exact - 1| (agclab 4c9f637, rounded up)
OBJ_MEASURED = {"none-step": 1.66e-8, "none-random": 3.56e-7, "i-step": 1.70e-6, "i-random": 2.73e-6,
                "i+ipfc-step": 1.63e-6, "i+ipfc-random": 1.85e-6, "pi-step": 7.86e-7, "pi-random": 6.93e-7,
                "pi+ipfc-step": 6.78e-6, "pi+ipfc-random": 2.85e-6, "pid-step": 4.24e-7, "pid-random": 8.17e-7,
                "pid+ipfc-step": 5.54e-7, "pid+ipfc-random": 1.65e-6}
#: the trapezoidal rule's error on the 1 ms grid, relative (module docstring)
REF_OBJ_ERR = 2.2e-7


def test_unstable_paper_i_gains_follow_the_exact_growth():
    """Table 8's I gains without IPFC: unstable (an eigenvalue in the right half plane).
    agclab flags it; with the frequency limit lifted (the state's 1-norm stays below 1e4
    in 50 s) it follows the exact growing response."""
    sys_, A = build("i", PAPER_I, False)
    assert np.max(np.linalg.eigvals(A).real) > 0.0
    t, Y, X = exact_response(sys_, _load("step"))
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.I, facts=False)
    x = np.array([PAPER_I])
    assert ag.simulate_population(cs, x, _load("step")).stable[0] == (not diverges(X))
    tr = ag.simulate_trajectories(cs, x, _load("step"), df_limit=np.inf)
    assert tr.stable[0]
    for nm in OUTPUTS[:12]:
        y = Y[OUTPUTS.index(nm)]
        assert np.max(np.abs(tr.signal(nm, 0) - y)) <= 1e-5 * np.max(np.abs(y)), nm
    assert np.max(np.abs(Y[0])) > 10.0       # it really grows


def test_no_control_with_ipfc_set_is_unstable():
    """No secondary control with Table 7's IPFC set: unstable, and agclab says so."""
    sys_, A = build("none", IPFC_SET, True)
    assert np.max(np.linalg.eigvals(A).real) > 0.0
    t, Y, X = exact_response(sys_, _load("step"))
    assert diverges(X)
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.NoControl, facts=True)
    r = ag.simulate_population(cs, np.array([IPFC_SET]), _load("step"))
    assert not r.stable[0]


def test_divergence_criterion_is_agclabs():
    """The criterion pinned above is agclab's default (a change must be deliberate)."""
    from agclab.simulate import DF_LIMIT as ag_df_limit, DIVERGENCE_BOUND

    assert (DIVERGENCE_BOUND, ag_df_limit) == (BOUND, DF_LIMIT)


#: seeds of the 12-candidate draws: the first (from 40 + n_gains + 10 ipfc, by 100) whose
#: draw holds both stable and unstable candidates (the PID loops are stable for 99.4 %
#: / 85 % of the box without / with IPFC, so their first seeds drew none unstable)
VERDICT_SEEDS = {("i", False): 41, ("i", True): 51, ("pi", False): 42, ("pi", True): 52,
                 ("pid", False): 843, ("pid", True): 153}


@pytest.mark.parametrize("kind,ipfc", list(VERDICT_SEEDS))
def test_stability_verdict_and_eigenvalues(kind, ipfc):
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.controller_class(kind), facts=ipfc)
    rng = np.random.default_rng(VERDICT_SEEDS[(kind, ipfc)])
    X = rng.uniform(cs.layout.lower, cs.layout.upper, size=(12, cs.layout.size))
    res = ag.simulate_population(cs, X, _load("step"))
    verdicts = []
    for p in range(X.shape[0]):
        sys_, A = build(kind, X[p], ipfc)
        _, _, S = exact_response(sys_, _load("step"))
        exact_stable = not diverges(S)
        verdicts.append(exact_stable)
        assert res.stable[p] == exact_stable, (p, np.max(np.sum(np.abs(S), axis=0)))
        if np.max(np.linalg.eigvals(A).real) < 0.0:
            assert res.stable[p]
    assert any(verdicts) and not all(verdicts), verdicts   # the draw tests both answers
