"""agclab's simulator against an independent solve_ivp reference of the seed-study loop.

What is compared
----------------
The continuous-time equations of ``shared/spec/seed-study.md`` (sections 1-4: three equal
reheat-thermal areas, tie-lines 1-2, 2-3, 1-3, one IPFC per area on the line leaving it,
controllers none / I / PI / PID with the N s/(s + N) derivative, N = 100 / FPID with the
exact dACE/dt, saturated inputs and the 25-rule Mamdani FLC) are written again here, from
the spec and not from agclab's code: their own state order, their own constants, and an
FLC whose exact centroid is computed differently from agclab's (agclab integrates each
output segment in closed form by inclusion-exclusion; here the aggregate is evaluated at
a superset of its kinks -- the peaks, the midpoints between peaks and every point where an
output set equals a clip level -- and integrated as the piecewise-linear function it is
between them).  The right-hand side is compiled with numba *without* fastmath only to
keep solve_ivp affordable.  It is integrated with ``solve_ivp`` (DOP853, rtol 1e-10,
atol 1e-12, max_step 0.05 s because |.|, sat and the FLC are non-smooth; one call per
constant-load segment, so load jumps are integration boundaries), with the four
objectives and the frequency-and-tie ITAE as quadrature states, and a terminal event at
the divergence criterion (the state's 1-norm reaches 1e4 or some |df_i| passes 5 Hz).

Nothing the reference runs on is read from agclab: the controller options (derivative
mode, N, saturation, tuned MFs) are spelled out per case in :class:`RefOptions` with the
spec's defaults, agclab's side getting the matching ``ControllerSpec``; the divergence
criterion is pinned here (a test checks agclab's constants are the same); and the loads
are spec section 7's, built in ``test_loads.py`` (which checks agclab's ``paper_load``
gives the same scenarios).

Compared with agclab at its default dt = 0.01 s (classical RK4), each tolerance being the
error measured when the tolerance was set times ``MARGIN`` = 2 (RK4 is deterministic: the
margin absorbs another CPU's rounding -- fastmath and FMA contraction change results by
about 1e-14 relative -- many times over, and fails any change that makes an error grow):

* signals, absolute, per case (``DT01``): df_i, the total line flows, Ptie_i, ACE_i and the
  IPFC outputs (``plant`` signals), and the applied AGC signal u_i.  The linear loops meet
  the spec's 1e-5 by far (1.4e-8..3.0e-6 measured); the FPID loops do not: the |ACE|,
  saturation and FLC kinks make RK4 converge at order 1-3 instead of 4, 2.5e-5 (the paper's
  gains, step load) to 5.4e-4 (random load) in the plant signals, and u, which goes through
  the exact dACE/dt, up to 8.6e-3.  Nor does a PID's u: the N = 100 rad/s derivative filter
  at h N = 1 gets RK4's factor 0.375 per step against exp(-1) = 0.368 on its fast mode, so
  KD N (ACE - x_f) is off by up to 1.2e-2 in the 0.1 s after t = 0 and after every load jump;
* objectives, relative, per case and objective for the paper's gains (``OBJ_DT01``:
  1.2e-14 with no control to 2.8e-4 for FPID + IPFC on the random load, against the
  accurate reference below, plus its own error ``REF_OBJ_ERR`` = 1e-7); for well-damped
  candidates (ITAE < 10) drawn in the bounds, for every controller, with and without
  IPFC, on the step and a random load, and for each option of spec section 2, per case
  and objective too (``DAMPED_OBJ``: 2.7e-9 to 6.7e-5, 1.8e-4 for the FPID's filtered
  derivative; issue 2 asked 1e-3), against the default reference plus its own error
  ``REF_COARSE_OBJ_ERR`` = 4.2e-6 (twice the 2.1e-6 its quadratures err by);
* the stable/unstable verdict on random populations drawn in the bounds.

How the error shrinks, and the accurate mode a user can choose:

* the convergence order as the step halves (dt, dt/2, dt/4 = 0.01, 0.005, 0.0025 s, by
  ``substeps`` 1, 2, 4 so that the output stays on the reference's 0.01 s grid; the way
  diffrax's ``test_integrate.py`` measures it): the linear loops converge at RK4's order 4
  (3.8 <= log2 of each error ratio <= 4.8; measured 4.00-4.62, the PID's filter mode
  converging a little faster while h N shrinks from 1), the FPID loops at order >= 1 from
  dt to dt/4 (measured 1.8-2.9 in the plant signals, 2.0-2.9 in u);
* ``substeps = 4`` (``--substeps 4``: four RK4 steps per dt = 0.01 output step, at four
  times the cost): per-case bounds ``SUB4`` (FPID plant signals 3.1e-7..9.8e-6, FPID u up
  to 1.5e-4, PID u 1.1e-5..2.4e-5, the paper-gain objectives within 9.7e-6 relative), each
  error at least 5 times smaller than with one step.

The reference's own error is far below these tolerances: DOP853 at rtol 1e-10 and RK45 at
rtol 1e-12 with max_step 0.01 agree to < 1e-8 in every signal on the hardest case (FPID +
IPFC, random load), the order-4 error ratios of the linear loops hold down to 5e-11, and
(the exception) the objectives' quadratures of |P_line| and |df|, whose kinks the error
control cannot see, err by up to 2.1e-6 at max_step 0.05: the paper-gain objectives are
therefore compared with an accurate reference (rtol 1e-12, max_step 0.01; DOP853 and RK45
agree to 5.3e-8 there), and
its FLC matches scikit-fuzzy's centroid (tested here on a fine universe that includes the
kinks, to 1e-12).

Two further comparisons separate *model* errors from *discretisation* errors:

* agclab is, to rounding, the classical RK4 of the reference equations: a fixed-step RK4
  written here on the reference right-hand side reproduces agclab's signals and
  objectives to 1e-13 (fastmath reassociation is the only difference);
* at a finer step (dt = 0.00125 s) agclab converges to the solve_ivp solution (plant
  signals and objectives within 1e-5, u within 1e-4, on every PID and FPID case).

Runtime: about 80 s with warm caches.  Cold, numba compiles the reference once and
agclab one kernel per configuration (about 15 here, 5-20 s each).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

import agclab as ag
from agclab import FPID, I, NoControl, PI, PID
from agclab.builtin import paper_reported
from agclab.controllers import ControllerSpec, DerivativeMode
from tests.test_loads import spec_random, spec_scenario, spec_step

# ------------------------------------------------------------------ spec constants
TG, TT, KR, TR_, KP, TP, R, B = 0.08, 0.3, 0.5, 10.0, 120.0, 20.0, 2.4, 0.425
T_SYNC = 0.0866
W_SYNC = 2.0 * math.pi * T_SYNC          # the tie-line block 2 pi T / s
# the divergence criterion, pinned here and applied to the reference's own states: the
# 1-norm of the state reaches BOUND, or some |df_i| exceeds DF_LIMIT Hz (spec section 3
# asks for "a bound far above any physical deviation"; test_divergence_criterion_is_agclabs
# checks agclab uses the same numbers)
BOUND = 1.0e4
DF_LIMIT = 5.0
NB, NS, ZE, PS, PB = range(5)
#: spec section 2, rows e1 = ACE, columns e2 = dACE
SPEC_RULES = np.array([[NB, NB, NS, NS, ZE],
                       [NB, NS, NS, ZE, PS],
                       [NS, NS, ZE, PS, PS],
                       [NS, ZE, PS, PS, PB],
                       [ZE, PS, PS, PB, PB]], dtype=np.int64)
K_NONE, K_I, K_PI, K_PID, K_FPID = range(5)
# state layout of the reference: df(3) Pg(3) Pt(3) z(3) Psync P12,P23,P13 (3) ipfc x(3)
# integrators(3) derivative filters(3) | objectives ITAE IAE ITSE ISE ITAE_FT (5)
N_X = 24
N_Y = N_X + 5
#: reference signal order
REF_SIGNALS = ("df1", "df2", "df3", "P12", "P23", "P13", "Ptie1", "Ptie2", "Ptie3",
               "ace1", "ace2", "ace3", "dace1", "dace2", "dace3", "u1", "u2", "u3",
               "ipfc1", "ipfc2", "ipfc3")
PLANT_SIGNALS = ("df1", "df2", "df3", "P12", "P23", "P13", "Ptie1", "Ptie2", "Ptie3",
                 "ace1", "ace2", "ace3")
U_SIGNALS = ("u1", "u2", "u3")
IPFC_SIGNALS = ("ipfc1", "ipfc2", "ipfc3")


# ------------------------------------------------------------------ reference FLC
@njit(cache=True)
def _trimf(x, l, p, r):
    """Triangle (l, p, r); l == p or p == r make a shoulder; 0 outside [l, r]."""
    if x < l or x > r:
        return 0.0
    if x < p:
        return (x - l) / (p - l)
    if x > p:
        return (r - x) / (r - p)
    return 1.0


@njit(cache=True)
def _sets(a):
    """NB, NS, Z, PS, PB as (left foot, peak, right foot) with NS/PS peaks at -a, a."""
    return (np.array([-1.0, -1.0, -a, 0.0, a]), np.array([-1.0, -a, 0.0, a, 1.0]),
            np.array([-a, 0.0, a, 1.0, 1.0]))


@njit(cache=True)
def ref_flc(e1, e2, a1, a2, ay, rules):
    """Mamdani FLC: AND = min, implication = min, aggregation = max, exact centroid."""
    l1, p1, r1 = _sets(a1)
    l2, p2, r2 = _sets(a2)
    l, p, r = _sets(ay)
    clip = np.zeros(5)
    for i in range(5):
        m1 = _trimf(e1, l1[i], p1[i], r1[i])
        for j in range(5):
            f = min(m1, _trimf(e2, l2[j], p2[j], r2[j]))
            k = rules[i, j]
            if f > clip[k]:
                clip[k] = f
    # every kink of y -> max_k min(clip_k, mu_k(y)) lies in this set
    pts = np.empty(59)
    n = 0
    for k in range(5):
        pts[n] = p[k]
        n += 1
    for k in range(4):
        pts[n] = 0.5 * (p[k] + p[k + 1])
        n += 1
    for m in range(5):
        for k in range(5):
            pts[n] = l[k] + clip[m] * (p[k] - l[k])
            pts[n + 1] = r[k] - clip[m] * (r[k] - p[k])
            n += 2
    pts = np.sort(pts)
    area = 0.0
    mom = 0.0
    f0 = 0.0
    y0 = 0.0
    for q in range(pts.size):
        y = pts[q]
        f = 0.0
        for k in range(5):
            f = max(f, min(clip[k], _trimf(y, l[k], p[k], r[k])))
        if q > 0:  # f is linear on [y0, y]: exact area and first moment
            h = y - y0
            area += 0.5 * h * (f0 + f)
            mom += h / 6.0 * (f0 * (2.0 * y0 + y) + f * (y0 + 2.0 * y))
        f0 = f
        y0 = y
    return mom / area if area > 0.0 else 0.0


# ------------------------------------------------------------------ reference loop
@njit(cache=True)
def ref_model(t, y, kind, G, ipfc, IP, N, filtered, saturate, MF, PL, dy, sig):
    """Right-hand side ``dy`` and signals ``sig`` (REF_SIGNALS order) of the closed loop.

    kind: K_* code; G (3, 4) gains per area; ipfc: bool; IP (3, 3) rows (T, ka, kb);
    filtered: derivative N s/(s + N) (else exact dACE/dt); MF (3, 3) peaks per area.
    """
    df = y[0:3]
    Pg = y[3:6]
    Pt = y[6:9]
    z = y[9:12]
    Ps = y[12:15]
    xd = y[15:18]
    xi = y[18:21]
    xf = y[21:24]
    dPs = np.empty(3)
    dPs[0] = W_SYNC * (df[0] - df[1])       # P12
    dPs[1] = W_SYNC * (df[1] - df[2])       # P23
    dPs[2] = W_SYNC * (df[0] - df[2])       # P13
    # IPFC k on the line leaving area k: 1->2 (+P12), 2->3 (+P23), 3->1 (P31 = -P13)
    psync = np.empty(3)
    psync[0] = Ps[0]
    psync[1] = Ps[1]
    psync[2] = -Ps[2]
    out = np.zeros(3)
    dout = np.zeros(3)
    for k in range(3):
        if ipfc:
            dxk = (-xd[k] + IP[k, 1] * df[k] + IP[k, 2] * psync[k]) / IP[k, 0]
            out[k] = xd[k]
            dout[k] = dxk
            dy[15 + k] = dxk
        else:
            dy[15 + k] = 0.0
    P12 = Ps[0] + out[0]
    P23 = Ps[1] + out[1]
    P13 = Ps[2] - out[2]
    d12 = dPs[0] + dout[0]
    d23 = dPs[1] + dout[1]
    d13 = dPs[2] - dout[2]
    Ptie = np.array([P12 + P13, -P12 + P23, -P13 - P23])
    dPtie = np.array([d12 + d13, -d12 + d23, -d13 - d23])
    ace = np.empty(3)
    dace = np.empty(3)
    u = np.zeros(3)
    for i in range(3):
        Pm = KR * Pt[i] + (1.0 - KR) * z[i]
        ddf = (KP * (Pm - PL[i] - Ptie[i]) - df[i]) / TP
        dy[i] = ddf
        ace[i] = B * df[i] + Ptie[i]
        dace[i] = B * ddf + dPtie[i]
    for i in range(3):
        e = ace[i]
        dy[18 + i] = 0.0
        dy[21 + i] = 0.0
        if filtered:
            de = N * (e - xf[i])
        else:
            de = dace[i]
        if kind == K_I:
            dy[18 + i] = e
            u[i] = -G[i, 0] * xi[i]
        elif kind == K_PI:
            dy[18 + i] = e
            u[i] = -(G[i, 0] * e + G[i, 1] * xi[i])
        elif kind == K_PID:
            dy[18 + i] = e
            if filtered:
                dy[21 + i] = de
            u[i] = -(G[i, 0] * e + G[i, 1] * xi[i] + G[i, 2] * de)
        elif kind == K_FPID:
            if filtered:
                dy[21 + i] = de
            e1 = G[i, 0] * e
            e2 = G[i, 1] * de
            if saturate:
                e1 = min(max(e1, -1.0), 1.0)
                e2 = min(max(e2, -1.0), 1.0)
            yv = ref_flc(e1, e2, MF[i, 0], MF[i, 1], MF[i, 2], SPEC_RULES)
            dy[18 + i] = yv
            u[i] = -(G[i, 2] * yv + G[i, 3] * xi[i])
    for i in range(3):
        dy[3 + i] = (u[i] - df[i] / R - Pg[i]) / TG
        dy[6 + i] = (Pg[i] - Pt[i]) / TT
        dy[9 + i] = (Pt[i] - z[i]) / TR_
        dy[12 + i] = dPs[i]
    sa = 0.0
    sq = 0.0
    ft = abs(P12) + abs(P23) + abs(P13)
    for i in range(3):
        sa += abs(ace[i])
        sq += ace[i] * ace[i]
        ft += abs(df[i])
    dy[24] = t * sa
    dy[25] = sa
    dy[26] = t * sq
    dy[27] = sq
    dy[28] = t * ft
    for i in range(3):
        sig[i] = df[i]
        sig[6 + i] = Ptie[i]
        sig[9 + i] = ace[i]
        sig[12 + i] = dace[i]
        sig[15 + i] = u[i]
        sig[18 + i] = out[i]
    sig[3] = P12
    sig[4] = P23
    sig[5] = P13


@njit(cache=True)
def ref_rk4(kind, G, ipfc, IP, N, filtered, saturate, MF, seg_t, seg_v, h, n_steps):
    """Classical fixed-step RK4 of the reference equations (load constant per step)."""
    y = np.zeros(N_Y)
    k1 = np.empty(N_Y)
    k2 = np.empty(N_Y)
    k3 = np.empty(N_Y)
    k4 = np.empty(N_Y)
    sig = np.empty(21)
    rec = np.full((n_steps + 1, 21), np.nan)
    PL = np.zeros(3)
    dead = False
    for s in range(n_steps + 1):
        t = s * h
        PL[:] = 0.0
        for q in range(seg_t.size):
            if seg_t[q] <= t + 1e-9:
                PL[:] = seg_v[q]
        ref_model(t, y, kind, G, ipfc, IP, N, filtered, saturate, MF, PL, k1, sig)
        if dead:
            break
        rec[s] = sig
        if s == n_steps:
            break
        ref_model(t + 0.5 * h, y + 0.5 * h * k1, kind, G, ipfc, IP, N, filtered, saturate, MF, PL, k2, sig)
        ref_model(t + 0.5 * h, y + 0.5 * h * k2, kind, G, ipfc, IP, N, filtered, saturate, MF, PL, k3, sig)
        ref_model(t + h, y + h * k3, kind, G, ipfc, IP, N, filtered, saturate, MF, PL, k4, sig)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        nrm = 0.0
        for r in range(N_X):
            nrm += abs(y[r])
        if not (nrm < BOUND):
            dead = True
        for i in range(3):
            if abs(y[i]) > DF_LIMIT:
                dead = True
    return rec, y[N_X:], dead


# ------------------------------------------------------------------ cases
_CODES = {NoControl: K_NONE, I: K_I, PI: K_PI,
          PID: K_PID, FPID: K_FPID}
_NGAIN = {K_NONE: 0, K_I: 1, K_PI: 2, K_PID: 3, K_FPID: 4}


@dataclass(frozen=True)
class RefOptions:
    """The controller options of spec section 2 as the reference implements them."""

    filtered: bool              # derivative N s/(s + N); else the exact dACE/dt
    N: float = 100.0            # rad/s
    saturate: bool = True       # FPID: clip e1, e2 to [-1, 1]
    tune_mf: bool = False       # FPID: the MF peaks follow the gains in x


#: spec section 2's defaults: PID with the N = 100 rad/s filter, FPID with the exact
#: derivative and saturated inputs (I, PI: no derivative)
SPEC_DEFAULTS = {NoControl: RefOptions(False), I: RefOptions(False),
                 PI: RefOptions(False), PID: RefOptions(True, N=100.0),
                 FPID: RefOptions(False, saturate=True)}


@dataclass(frozen=True)
class Case:
    """One closed loop: controller (agclab's spec, the reference's options), IPFC on/off,
    decision vector, load."""

    label: str
    spec: ControllerSpec
    opts: RefOptions
    ipfc: bool
    x: tuple
    load: str = "step"          # "step" or "random" (seed 1)

    @property
    def code(self) -> int:
        return _CODES[self.spec.kind]

    def ref_params(self):
        ng = _NGAIN[self.code]
        x = np.asarray(self.x, dtype=float)
        G = np.zeros((3, 4))
        if ng:
            G[:, :ng] = x[:3 * ng].reshape(3, ng)
        IP = np.ones((3, 3))
        off = 3 * ng
        if self.ipfc:
            IP = x[off:off + 9].reshape(3, 3).copy()
            off += 9
        MF = np.full((3, 3), 0.5)
        o = self.opts
        if o.tune_mf:
            MF = x[off:off + 9].reshape(3, 3).copy()
        return (self.code, G, self.ipfc, IP, float(o.N), o.filtered, o.saturate, MF)

    def segments(self):
        """(start times, values (S, 3)) of the piecewise-constant load of spec section 7."""
        return spec_step() if self.load == "step" else spec_random(1)

    def scenario(self) -> ag.LoadScenario:
        """The same load for agclab."""
        t, v = self.segments()
        return ag.LoadScenario(t, v, np.zeros_like(v), label=self.load)

    def compiled(self):
        return ag.compile_system(ag.load_builtin("seed-paper"), self.spec, facts=self.ipfc)


@dataclass
class RefResult:
    t: np.ndarray
    signals: dict = field(default_factory=dict)
    objectives: np.ndarray | None = None
    diverged: bool = False
    t_diverged: float = math.nan
    nfev: int = 0


def reference_solve(case: Case, horizon: float = 50.0, dt: float = 0.01, rtol: float = 1e-10,
                    atol: float = 1e-12, max_step: float = 0.05, method: str = "DOP853") -> RefResult:
    """Integrate the reference loop with solve_ivp, one call per constant-load segment."""
    pars = case.ref_params()
    seg_t, seg_v = case.segments()
    n = int(round(horizon / dt))
    grid = np.arange(n + 1) * dt
    edges = sorted({0.0, horizon, *[float(s) for s in seg_t if 0.0 < s < horizon]})
    y = np.zeros(N_Y)
    sig = np.empty(21)

    def load_at(t):
        q = np.searchsorted(seg_t, t + 1e-9, side="right") - 1
        return seg_v[q] if q >= 0 else np.zeros(3)

    def f(t, yy, PL):
        d = np.empty(N_Y)
        ref_model(t, yy, *pars, PL, d, sig)
        return d

    def beyond(t, yy, PL):  # crosses zero where agclab's divergence criterion is met
        xs = yy[:N_X]
        if not np.all(np.isfinite(xs)):
            return 1.0
        return float(max(np.sum(np.abs(xs)) / BOUND, np.max(np.abs(xs[:3])) / DF_LIMIT) - 1.0)

    beyond.terminal = True
    Ts, Ys = [], []
    nfev = 0
    for a, b in zip(edges[:-1], edges[1:]):
        PL = load_at(a)
        te = grid[(grid >= a - 1e-9) & (grid <= b + 1e-9)]
        te[0], te[-1] = a, b
        sol = solve_ivp(f, (a, b), y, method=method, t_eval=te, rtol=rtol, atol=atol,
                        max_step=max_step, args=(PL,), events=beyond)
        nfev += sol.nfev
        if sol.status == 1:
            return RefResult(t=grid, diverged=True, t_diverged=float(sol.t_events[0][0]), nfev=nfev)
        assert sol.status == 0, sol.message
        Ts.append(sol.t[:-1])
        Ys.append(sol.y.T[:-1])
        y = sol.y[:, -1].copy()
    Ts.append(np.array([horizon]))
    Ys.append(y[None, :])
    tt = np.concatenate(Ts)
    Y = np.vstack(Ys)
    S = np.empty((tt.size, 21))
    d = np.empty(N_Y)
    for k in range(tt.size):  # signals with the load after any jump at t_k (right-continuous)
        ref_model(tt[k], Y[k], *pars, load_at(tt[k]), d, S[k])
    return RefResult(t=tt, signals={nm: S[:, j] for j, nm in enumerate(REF_SIGNALS)},
                     objectives=Y[-1, N_X:], nfev=nfev)


_REF_CACHE: dict = {}
_AG_CACHE: dict = {}


def ref_of(case: Case) -> RefResult:
    if case not in _REF_CACHE:
        _REF_CACHE[case] = reference_solve(case)
    return _REF_CACHE[case]


_ACC_CACHE: dict = {}


def accurate_ref_of(case: Case) -> RefResult:
    """The reference at rtol 1e-12, atol 1e-14, max_step 0.01 (DOP853): for the objectives,
    whose |.| integrands have kinks that the default max_step 0.05 integrates to ~1e-6 only
    (see OBJ_DT01).  Costs 2.6-17.6 s per case, so only the paper-gain cases use it."""
    if case not in _ACC_CACHE:
        _ACC_CACHE[case] = reference_solve(case, rtol=1e-12, atol=1e-14, max_step=0.01)
    return _ACC_CACHE[case]


def agclab_of(case: Case, dt: float = 0.01):
    key = (case, dt)
    if key not in _AG_CACHE:
        _AG_CACHE[key] = ag.simulate_trajectories(case.compiled(), np.asarray(case.x), case.scenario(),
                                                  horizon=50.0, dt=dt)
    return _AG_CACHE[key]


def _signal_error(case: Case, names, dt: float = 0.01) -> tuple[float, str]:
    ref = ref_of(case)
    tr = agclab_of(case, dt)
    k = int(round(0.01 / dt))
    worst, where = 0.0, ""
    for nm in names:
        err = float(np.max(np.abs(tr.signal(nm, 0)[::k] - ref.signals[nm])))
        if not err <= worst:
            worst, where = err, nm
    return worst, where


def _plant_names(case: Case):
    return PLANT_SIGNALS + (IPFC_SIGNALS if case.ipfc else ())


# ------------------------------------------------------------------ the cases
_REP = paper_reported()["gains"]


def _table(name):
    return [v for a in ("area1", "area2", "area3") for v in _REP[name][a]]


PAPER_FPID_IPFC = tuple(_table("table6_fpid") + _table("table7_ipfc_with_fpid"))
PAPER_FPID = tuple(_table("table6_fpid"))

#: Well-damped candidates: drawn uniformly in the bounds (numpy.random.default_rng(5),
#: rounded to 4 decimals), ITAE < 10 on the step load, the median-ITAE one of the draws
#: that are; written out so the suite does not depend on a search.  PI without IPFC has no
#: draw with ITAE < 10 in 3000 (the best is about 17.5): its best stable draw is used.
WELL_DAMPED = {
    "i": (0.9056, 0.4762, 0.4642),
    "i+ipfc": (0.4399, 0.895, 1.3208, 0.9658, 1.4515, 0.6041, 1.5338, 0.5736, 0.3848, 0.056,
               0.6216, 1.2304),
    "pi": (0.6726, 0.2218, 0.2434, 0.1552, 0.0172, 0.4492),
    "pi+ipfc": (1.6634, 1.8573, 0.794, 1.5019, 1.2349, 0.6369, 1.1302, 0.325, 0.1777, 0.1258,
                0.5031, 0.9081, 0.0332, 1.9425, 0.2821),
    "pid": (1.4086, 0.3888, 1.4311, 0.0159, 1.2619, 1.3227, 1.8952, 1.6316, 1.9352),
    "pid+ipfc": (1.583, 1.5908, 1.7667, 0.3071, 1.8768, 1.858, 1.7045, 0.5775, 1.4266, 0.6345,
                 1.8365, 0.3816, 1.9376, 0.8409, 0.0202, 1.0044, 0.0552, 0.4992),
    "fpid": (0.8092, 1.7846, 0.2187, 0.4104, 0.9597, 1.5166, 0.154, 0.5671, 1.5623, 0.3176,
             1.6699, 1.4399),
    "fpid+ipfc": (1.0475, 0.5357, 1.1768, 1.425, 0.8288, 1.3505, 1.4334, 1.7038, 1.553, 1.2673,
                  1.9891, 0.2162, 1.273, 0.0196, 1.983, 1.6131, 1.3784, 0.3365, 1.9597, 0.6475,
                  0.4838),
}
_KIND = {"none": NoControl, "i": I, "pi": PI,
         "pid": PID, "fpid": FPID}


def _case(name: str, x, load: str, tag: str, spec: ControllerSpec | None = None,
          opts: RefOptions | None = None) -> Case:
    """A case with agclab's default controller and the spec's default options, or both given."""
    kind, _, dev = name.partition("+")
    spec = spec or ControllerSpec(_KIND[kind])
    opts = opts or SPEC_DEFAULTS[_KIND[kind]]
    return Case(f"{name}-{tag}-{load}", spec, opts, dev == "ipfc", tuple(float(v) for v in x), load)


PAPER_CASES = [c for load in ("step", "random") for c in (
    _case("fpid+ipfc", PAPER_FPID_IPFC, load, "paper"),
    _case("fpid", PAPER_FPID, load, "paper"),
    _case("none", (), load, "nocontrol"),
)]
DAMPED_CASES = [_case(name, x, load, "damped") for load in ("step", "random")
                for name, x in WELL_DAMPED.items()]
#: the spec's options, each on one well-damped candidate (step load)
OPTION_CASES = [
    _case("pid+ipfc", WELL_DAMPED["pid+ipfc"], "step", "exactD",
          ControllerSpec(PID, derivative=DerivativeMode.EXACT), RefOptions(False)),
    _case("pid", WELL_DAMPED["pid"], "step", "N50", ControllerSpec(PID, N=50.0),
          RefOptions(True, N=50.0)),
    _case("fpid+ipfc", WELL_DAMPED["fpid+ipfc"], "step", "nosat",
          ControllerSpec(FPID, saturate=False), RefOptions(False, saturate=False)),
    _case("fpid+ipfc", WELL_DAMPED["fpid+ipfc"], "step", "filteredD",
          ControllerSpec(FPID, derivative=DerivativeMode.FILTERED), RefOptions(True, N=100.0)),
    _case("fpid+ipfc", WELL_DAMPED["fpid+ipfc"] + (0.3, 0.7, 0.45, 0.6, 0.25, 0.55, 0.4, 0.5, 0.8),
          "step", "tunedMF", ControllerSpec(FPID, tune_mf=True), RefOptions(False, tune_mf=True)),
]
#: the paper's I and PI sets (Tables 8-11) and no secondary control with Table 7's IPFC:
#: unstable on this model (spec section 8); both must say so
UNSTABLE_CASES = [
    _case("i+ipfc", _table("table8_i") + _table("table9_ipfc_with_i"), "step", "paper"),
    _case("pi+ipfc", _table("table10_pi") + _table("table11_ipfc_with_pi"), "step", "paper"),
    _case("none+ipfc", _table("table7_ipfc_with_fpid"), "step", "paper"),
]
OBJ = ("itae", "iae", "itse", "ise", "itae_ft")

#: Tolerances are the measured error times this margin (see the module docstring).
MARGIN = 2.0
#: Measured at dt = 0.01 s (agclab 6238176, rounded up to two digits): the largest
#: |agclab - reference| over the 50 s of the plant signals and of u_i, per case.  The FPID
#: errors are RK4's on the non-smooth loop (order 1-3), the PID u errors RK4's on the
#: N = 100 filter at h N = 1 just after each load change (outside 0.15 s windows after the
#: changes u is within 2.2e-6, test_reference_control.py); the rest meet the spec's 1e-5.
DT01 = {
    "fpid+ipfc-paper-step": (2.5e-5, 1.9e-4),
    "fpid-paper-step": (1.4e-5, 7.1e-5),
    "none-nocontrol-step": (1.4e-8, 0.0),          # u = 0 in both: no secondary control
    "fpid+ipfc-paper-random": (5.4e-4, 8.6e-3),
    "fpid-paper-random": (4.2e-5, 8.8e-4),
    "none-nocontrol-random": (4.3e-8, 0.0),
    "i-damped-step": (2.1e-8, 1.7e-9),
    "i+ipfc-damped-step": (1.2e-7, 1.5e-8),
    "pi-damped-step": (2.8e-8, 1.1e-8),
    "pi+ipfc-damped-step": (1.9e-6, 3.0e-6),
    "pid-damped-step": (1.1e-6, 7.1e-3),
    "pid+ipfc-damped-step": (7.4e-7, 5.2e-3),
    "fpid-damped-step": (9.2e-6, 1.9e-5),
    "fpid+ipfc-damped-step": (2.4e-5, 1.7e-4),
    "i-damped-random": (7.6e-8, 1.3e-8),
    "i+ipfc-damped-random": (1.8e-7, 1.7e-8),
    "pi-damped-random": (6.8e-8, 2.4e-8),
    "pi+ipfc-damped-random": (3.0e-6, 4.7e-6),
    "pid-damped-random": (1.7e-6, 1.2e-2),
    "pid+ipfc-damped-random": (1.5e-6, 9.7e-3),
    "fpid-damped-random": (3.3e-5, 6.9e-5),
    "fpid+ipfc-damped-random": (4.4e-5, 6.9e-4),
}
#: Measured at dt = 0.01 s (agclab 07ca4db, numpy 2.4.6 / scipy 1.17.1, rounded up to two
#: digits): the relative error of each of the five objectives (ITAE, IAE, ITSE, ISE,
#: ITAE_FT) per case of the paper's gains (and no control), against the *accurate*
#: reference (:func:`accurate_ref_of`).  The default reference (max_step 0.05) is not
#: accurate enough for these: its quadrature of |P_line| across the kinks errs by up to
#: 2.1e-6 in ITAE_FT (no control, random load), more than agclab's own 7.2e-7.
OBJ_DT01 = {
    "fpid+ipfc-paper-step": (1.5e-6, 1.6e-5, 3.1e-5, 9.9e-5, 9.9e-6),
    "fpid-paper-step": (1.5e-5, 3.3e-5, 8.6e-5, 6.6e-5, 1.8e-5),
    "none-nocontrol-step": (8.6e-10, 2.1e-8, 7.6e-11, 2.3e-10, 1.2e-14),
    "fpid+ipfc-paper-random": (2.5e-5, 3.6e-6, 1.8e-4, 4.2e-5, 2.8e-4),
    "fpid-paper-random": (1.4e-5, 8.7e-6, 3.8e-5, 1.8e-5, 3.9e-6),
    "none-nocontrol-random": (8.1e-8, 8.3e-8, 1.2e-8, 1.1e-8, 7.2e-7),
}
#: The accurate reference's own error in the objectives, relative: DOP853 and RK45, both at
#: rtol 1e-12, atol 1e-14, max_step 0.01, agree to 5.3e-8 at worst (ITAE_FT of FPID + IPFC
#: on the random load; 1.8e-9 without control) -- bounded here by twice that.
REF_OBJ_ERR = 1e-7
#: Measured at dt = 0.01 s (``python -m tests.measure_catalogue_tolerances solve_ivp``,
#: agclab 3de2250, rounded up to two digits): the relative error of each objective (ITAE,
#: IAE, ITSE, ISE, ITAE_FT) of the well-damped candidates and the option cases against the
#: default reference (:func:`ref_of`, max_step 0.05).  Issue 19, item 6: these replace one
#: bound for all (2e-4 for the well-damped cases, 5e-4 for the options), which let the
#: I/PI/PID errors (<= 6.7e-6) grow 30-fold unseen.
DAMPED_OBJ = {
    "i-damped-step": (1.5e-6, 1.3e-6, 2.7e-8, 4.4e-9, 1.6e-7),
    "i+ipfc-damped-step": (1.5e-6, 1.6e-6, 1.4e-7, 4.1e-8, 2.1e-6),
    "pi-damped-step": (2.2e-7, 3.0e-7, 2.5e-8, 3.8e-9, 2.7e-7),
    "pi+ipfc-damped-step": (2.2e-6, 6.7e-6, 1.8e-7, 6.1e-7, 3.9e-7),
    "pid-damped-step": (3.6e-8, 5.2e-7, 2.0e-9, 1.1e-8, 6.2e-8),
    "pid+ipfc-damped-step": (3.2e-8, 4.9e-7, 1.2e-8, 1.8e-8, 2.9e-9),
    "fpid-damped-step": (2.2e-5, 2.2e-6, 3.9e-6, 2.4e-5, 5.4e-6),
    "fpid+ipfc-damped-step": (1.8e-5, 2.8e-5, 5.9e-5, 6.7e-5, 2.8e-5),
    "i-damped-random": (2.8e-6, 1.9e-6, 3.8e-9, 1.6e-8, 6.2e-7),
    "i+ipfc-damped-random": (9.9e-7, 1.1e-6, 4.8e-8, 3.1e-8, 5.8e-7),
    "pi-damped-random": (8.3e-7, 4.0e-7, 6.8e-9, 5.1e-9, 5.9e-7),
    "pi+ipfc-damped-random": (2.3e-6, 1.9e-6, 3.2e-7, 2.5e-7, 2.7e-6),
    "pid-damped-random": (5.6e-7, 6.0e-7, 8.5e-9, 7.7e-9, 1.1e-6),
    "pid+ipfc-damped-random": (4.8e-7, 5.3e-7, 6.5e-8, 6.5e-8, 5.1e-7),
    "fpid-damped-random": (1.1e-5, 4.8e-6, 2.2e-5, 9.6e-6, 1.4e-5),
    "fpid+ipfc-damped-random": (1.1e-5, 3.3e-6, 3.1e-5, 1.1e-5, 8.1e-6),
    "pid+ipfc-exactD-step": (1.2e-7, 5.4e-7, 6.2e-9, 1.5e-8, 6.7e-9),
    "pid-N50-step": (6.0e-8, 2.5e-7, 2.7e-9, 1.2e-8, 2.3e-8),
    "fpid+ipfc-nosat-step": (1.8e-5, 2.8e-5, 5.9e-5, 6.7e-5, 2.8e-5),
    "fpid+ipfc-filteredD-step": (2.9e-5, 6.0e-5, 7.5e-5, 1.8e-4, 3.6e-5),
    "fpid+ipfc-tunedMF-step": (6.9e-7, 7.5e-6, 4.6e-6, 6.5e-6, 8.6e-6),
}
#: The default reference's own error in the objectives, relative: its quadratures of |P_line|
#: and |df| across kinks the error control cannot see err by up to 2.1e-6 at max_step 0.05
#: (the module docstring) -- bounded here by twice that.  The measured errors above include
#: it, so an error below it does not say agclab is that accurate, only that the test cannot
#: tell; it is added to every bound instead of being multiplied by the margin.
REF_COARSE_OBJ_ERR = 4.2e-6


def damped_rtol(label: str, j: int) -> float:
    """MARGIN x the measured error of objective j, plus the default reference's own error."""
    return MARGIN * DAMPED_OBJ[label][j] + REF_COARSE_OBJ_ERR


#: Measured with substeps = 4 (h = 0.0025 s, output every 0.01 s): (plant signals, u,
#: the largest relative objective error) per case of the controllers that need it (the
#: linear loops without the PID filter meet every tolerance with one step).
SUB4 = {
    "fpid+ipfc-paper-step": (8.0e-7, 7.6e-6, 9.7e-6),
    "fpid-paper-step": (3.1e-7, 2.4e-6, 3.2e-6),
    "fpid+ipfc-paper-random": (9.8e-6, 1.5e-4, 9.4e-6),
    "fpid-paper-random": (3.4e-6, 5.0e-5, 4.0e-6),
    "pid-damped-step": (2.1e-9, 1.5e-5, 1.7e-8),
    "pid+ipfc-damped-step": (1.6e-9, 1.1e-5, 1.8e-8),
    "fpid-damped-step": (4.0e-7, 9.9e-7, 1.7e-6),
    "fpid+ipfc-damped-step": (5.9e-7, 5.5e-6, 1.8e-6),
    "pid-damped-random": (3.3e-9, 2.4e-5, 4.9e-8),
    "pid+ipfc-damped-random": (3.5e-9, 2.0e-5, 2.4e-7),
    "fpid-damped-random": (1.5e-6, 2.8e-6, 8.0e-7),
    "fpid+ipfc-damped-random": (3.7e-6, 4.3e-5, 2.9e-6),
}


def _ids(cases):
    return [c.label for c in cases]


# ------------------------------------------------------------------ the reference itself
def test_reference_flc_is_an_exact_centroid():
    """The reference FLC against scikit-fuzzy's centroid on a universe containing its kinks.

    skfuzzy's ``centroid`` is exact for a piecewise-linear set sampled at all its kinks,
    so on [-1, 1] sampled at 2001 points plus the reference's breakpoints the two agree
    to rounding (1e-12).  Also: the reference FLC equals agclab's ``flc_eval`` (1e-12).
    """
    import skfuzzy as fuzz

    from agclab.compiled import DEFAULT_RULES
    from agclab.kernel import flc_eval

    rng = np.random.default_rng(11)
    for a1, a2, ay in ((0.5, 0.5, 0.5), (0.3, 0.7, 0.4)):
        e = rng.uniform(-1.0, 1.0, size=(40, 2))
        l, p, r = _sets(ay)
        for e1, e2 in e:
            mu1 = np.array([_trimf(e1, *abc) for abc in zip(*_sets(a1))])
            mu2 = np.array([_trimf(e2, *abc) for abc in zip(*_sets(a2))])
            clip = np.zeros(5)
            for i in range(5):
                for j in range(5):
                    clip[SPEC_RULES[i, j]] = max(clip[SPEC_RULES[i, j]], min(mu1[i], mu2[j]))
            kinks = np.concatenate([p, 0.5 * (p[:-1] + p[1:]),
                                    (l[None, :] + clip[:, None] * (p - l)[None, :]).ravel(),
                                    (r[None, :] - clip[:, None] * (r - p)[None, :]).ravel()])
            u = np.unique(np.concatenate([np.linspace(-1, 1, 2001), np.clip(kinks, -1, 1)]))
            agg = np.zeros_like(u)
            for k in range(5):
                agg = np.fmax(agg, np.fmin(clip[k], fuzz.trimf(u, [l[k], p[k], r[k]])))
            want = fuzz.defuzz(u, agg, "centroid")
            assert ref_flc(e1, e2, a1, a2, ay, SPEC_RULES) == pytest.approx(want, abs=1e-12)
        got = flc_eval(e[:, 0].copy(), e[:, 1].copy(), a1, a2, ay, DEFAULT_RULES)
        ref = np.array([ref_flc(x1, x2, a1, a2, ay, SPEC_RULES) for x1, x2 in e])
        assert np.max(np.abs(got - ref)) < 1e-12


def test_reference_is_converged():
    """DOP853 at rtol 1e-10 against RK45 at rtol 1e-12, max_step 0.01 (FPID + IPFC, step)."""
    case = PAPER_CASES[0]
    a = ref_of(case)
    b = reference_solve(case, rtol=1e-12, atol=1e-14, max_step=0.01, method="RK45")
    for nm in REF_SIGNALS:
        assert np.max(np.abs(a.signals[nm] - b.signals[nm])) < 5e-8, nm
    assert np.all(np.abs(a.objectives - b.objectives) <= 1e-8 * np.abs(b.objectives))


# ------------------------------------------------------------------ objectives
def _rel_err(case, which):
    ref = ref_of(case)
    tr = agclab_of(case)
    assert not ref.diverged and tr.stable[0]
    j = OBJ.index(which)
    return abs(tr.objectives[0, j] - ref.objectives[j]) / abs(ref.objectives[j])


@pytest.mark.parametrize("case,which", [(c, w) for c in PAPER_CASES for w in OBJ],
                         ids=[f"{c.label}-{w}" for c in PAPER_CASES for w in OBJ])
def test_objectives_paper_gains(case, which):
    """The paper's gains (and no control): each objective within MARGIN x its error
    measured at dt = 0.01 (OBJ_DT01: 1.2e-14..2.8e-4 relative) plus the accurate
    reference's own error (REF_OBJ_ERR)."""
    j = OBJ.index(which)
    tr = agclab_of(case)
    ref = accurate_ref_of(case)
    err = abs(tr.objectives[0, j] - ref.objectives[j]) / abs(ref.objectives[j])
    assert err <= MARGIN * OBJ_DT01[case.label][j] + REF_OBJ_ERR, err


@pytest.mark.parametrize("case", DAMPED_CASES, ids=_ids(DAMPED_CASES))
def test_objectives_well_damped(case):
    """Well-damped candidates: each objective within its own bound (``damped_rtol``:
    MARGIN x the error measured per case and objective, ``DAMPED_OBJ``, plus the default
    reference's own 4.2e-6).  Issue 2 asked 1e-3; measured 6.7e-5 at worst (FPID + IPFC,
    step load), 2.9e-9..6.7e-6 for I/PI/PID, so the bounds run from 4.2e-6 to 1.4e-4."""
    ref = ref_of(case)
    if case.load == "step" and not case.label.startswith("pi-"):
        assert ref.objectives[0] < 10.0            # it is well damped
    errs = [_rel_err(case, w) for w in OBJ]
    bounds = [damped_rtol(case.label, j) for j in range(len(OBJ))]
    assert all(e <= b for e, b in zip(errs, bounds)), dict(zip(OBJ, zip(errs, bounds)))


@pytest.mark.parametrize("case", UNSTABLE_CASES, ids=_ids(UNSTABLE_CASES))
def test_paper_sets_that_diverge(case):
    """The paper's I/PI sets and no control with Table 7's IPFC diverge in both."""
    ref = ref_of(case)
    res = ag.simulate_population(case.compiled(), np.asarray(case.x), case.scenario())
    assert ref.diverged
    assert not res.stable[0] and np.all(np.isinf(res.objectives[0]))


# ------------------------------------------------------------------ signals
SIGNAL_CASES = PAPER_CASES + DAMPED_CASES


@pytest.mark.parametrize("case", SIGNAL_CASES, ids=_ids(SIGNAL_CASES))
def test_plant_signals(case):
    """df_i, line flows, Ptie_i, ACE_i (and IPFC outputs) within MARGIN x the error measured
    at dt = 0.01 (DT01: 1.4e-8..3.0e-6 for the linear loops, 9.2e-6..5.4e-4 for FPID)."""
    err, where = _signal_error(case, _plant_names(case))
    assert err <= MARGIN * DT01[case.label][0], f"max |error| {err:.3g} in {where}"


@pytest.mark.parametrize("case", SIGNAL_CASES, ids=_ids(SIGNAL_CASES))
def test_control_signals(case):
    """The applied AGC signals u_i within MARGIN x the error measured at dt = 0.01 (DT01:
    up to 4.7e-6 for I and PI, 1.9e-5..8.6e-3 for FPID, 5.2e-3..1.2e-2 for the PID's filter)."""
    err, where = _signal_error(case, U_SIGNALS)
    assert err <= MARGIN * DT01[case.label][1], f"max |error| {err:.3g} in {where}"


def _errors_at(case, substeps: int) -> tuple[float, float]:
    """(plant, u) max |error| against the reference on its 0.01 s grid, with ``substeps``
    RK4 steps per dt = 0.01."""
    if substeps == 1:
        tr = agclab_of(case)
    else:
        key = (case, "substeps", substeps)
        if key not in _AG_CACHE:
            _AG_CACHE[key] = ag.simulate_trajectories(case.compiled(), np.asarray(case.x), case.scenario(),
                                                      horizon=50.0, dt=0.01, substeps=substeps)
        tr = _AG_CACHE[key]
    ref = ref_of(case)
    return tuple(max(float(np.max(np.abs(tr.signal(nm, 0) - ref.signals[nm]))) for nm in names)
                 for names in (_plant_names(case), U_SIGNALS))


@pytest.mark.parametrize("case", SIGNAL_CASES, ids=_ids(SIGNAL_CASES))
def test_rk4_convergence_order(case):
    """The error as the step halves (dt, dt/2, dt/4): RK4's order 4 on the linear loops,
    at least order 1 on the non-smooth FPID loops.

    Orders are log2 of the error ratios, as diffrax's test_integrate.py measures them.
    Linear loops (no control, I, PI, PID): 3.8 <= order <= 4.8 on each halving (measured
    4.00-4.08, and 4.09-4.62 for the PID whose filter mode converges faster while h N
    shrinks from 1).  FPID: the kinks of |ACE|, saturation and the FLC make the order
    erratic from one halving to the next (0.04-4.9 measured), so the test is the order over
    both halvings, >= 1 (measured 1.8-2.9 in the plant signals, 2.0-2.9 in u).
    """
    e = {k: _errors_at(case, k) for k in (1, 2, 4)}
    for i, what in enumerate(("plant", "u")):
        if e[1][i] == 0.0:      # no control: u = 0 exactly in both
            assert e[2][i] == e[4][i] == 0.0
            continue
        if case.spec.kind is FPID:
            order = 0.5 * math.log2(e[1][i] / e[4][i])
            assert order >= 1.0, (what, order, e)
        else:
            orders = [math.log2(e[1][i] / e[2][i]), math.log2(e[2][i] / e[4][i])]
            assert all(3.8 <= o <= 4.8 for o in orders), (what, orders, e)


SUB4_CASES = [c for c in SIGNAL_CASES if c.label in SUB4]


@pytest.mark.parametrize("case", SUB4_CASES, ids=_ids(SUB4_CASES))
def test_substeps_4_accurate_mode(case):
    """The accurate mode a user can choose: ``substeps = 4`` (``--substeps 4``), four RK4
    steps per dt = 0.01 output step.  Plant signals, u and (for the paper's gains) the
    objectives within MARGIN x the errors measured in this mode (SUB4: FPID plant
    3.1e-7..9.8e-6, FPID u up to 1.5e-4, PID u 1.1e-5..2.4e-5, objectives 9.7e-6), each
    signal error at least 5 times smaller than with one step (measured 12x to 500x)."""
    tr = ag.simulate_trajectories(case.compiled(), np.asarray(case.x), case.scenario(), horizon=50.0,
                                  dt=0.01, substeps=4)
    ref = ref_of(case)
    np.testing.assert_allclose(tr.t, ref.t, rtol=0, atol=1e-9)     # output still every 0.01 s
    plant, u = _errors_at(case, 4)
    want_p, want_u, want_obj = SUB4[case.label]
    assert plant <= MARGIN * want_p and u <= MARGIN * want_u, (plant, u)
    one = _errors_at(case, 1)
    assert plant * 5 <= one[0] and u * 5 <= one[1], (plant, u, one)
    if case.label in OBJ_DT01:
        np.testing.assert_allclose(tr.objectives[0, :5], accurate_ref_of(case).objectives,
                                   rtol=MARGIN * want_obj + REF_OBJ_ERR)


# ------------------------------------------------------------------ model vs discretisation
ALL_CASES = PAPER_CASES + DAMPED_CASES + OPTION_CASES


@pytest.mark.parametrize("case", ALL_CASES, ids=_ids(ALL_CASES))
def test_agclab_is_rk4_of_the_reference_equations(case):
    """A fixed-step RK4 of the reference equations reproduces agclab at dt = 0.01.

    Measured: signals 1.7e-14 relative to max(1, max |y|), objectives 1.9e-14 relative
    (rounding: fastmath reassociation and FMA contraction in agclab's kernel), so 1e-13.
    """
    seg_t, seg_v = case.segments()
    rec, J, dead = ref_rk4(*case.ref_params(), seg_t, seg_v, 0.01, 5000)
    tr = agclab_of(case)
    assert not dead and tr.stable[0]
    for j, nm in enumerate(REF_SIGNALS):
        if nm.startswith("ipfc") and not case.ipfc:
            continue
        scale = max(1.0, float(np.max(np.abs(rec[:, j]))))
        assert np.max(np.abs(tr.signal(nm, 0) - rec[:, j])) <= 1e-13 * scale, nm
    np.testing.assert_allclose(tr.objectives[0, :5], J, rtol=1e-13)  # the reference has the classic five


FINE_DT = 0.00125
#: the controllers whose dt = 0.01 results miss a tolerance (the others meet every
#: tolerance at dt = 0.01 already)
FINE_CASES = [c for c in PAPER_CASES + DAMPED_CASES if c.spec.kind in (PID, FPID)]


@pytest.mark.parametrize("case", FINE_CASES, ids=_ids(FINE_CASES))
def test_converges_to_reference_at_fine_dt(case):
    """At dt = 0.00125 s agclab matches solve_ivp: plant signals 1e-5, objectives 1e-5.

    u_i gets 1e-4: through the exact dACE/dt the FPID's u amplifies the state error about
    10x.  Measured at this dt (the paper's FPID + IPFC gains, random load, worst in each):
    plant 3.0e-6, u 3.7e-5, objectives 1.5e-6 relative, so margins of 3.4x, 2.7x, 6.7x.
    """
    err, where = _signal_error(case, _plant_names(case), dt=FINE_DT)
    assert err <= 1e-5, f"max |error| {err:.3g} in {where}"
    err, where = _signal_error(case, U_SIGNALS, dt=FINE_DT)
    assert err <= 1e-4, f"max |error| {err:.3g} in {where}"
    ref = ref_of(case)
    tr = agclab_of(case, FINE_DT)
    np.testing.assert_allclose(tr.objectives[0, :5], ref.objectives, rtol=1e-5)


@pytest.mark.parametrize("case", OPTION_CASES, ids=_ids(OPTION_CASES))
def test_controller_options(case):
    """Each option of spec section 2 at dt = 0.01: each objective within ``damped_rtol``
    (MARGIN x its measured error, ``DAMPED_OBJ``, plus the reference's own 4.2e-6; before:
    5e-4 for all).  Measured 1.74e-4 at worst (FPID with the filtered derivative, ISE),
    2.7e-9..8.6e-6 for the PID options and the tuned MFs."""
    errs = [_rel_err(case, w) for w in OBJ]
    bounds = [damped_rtol(case.label, j) for j in range(len(OBJ))]
    assert all(e <= b for e, b in zip(errs, bounds)), dict(zip(OBJ, zip(errs, bounds)))


# ------------------------------------------------------------------ stability verdict
#: seeds of the 8-candidate draws: the first (from 100 + the case's index, by 10) whose
#: draw holds both stable and unstable candidates
POP_SEEDS = {("i", False): 100, ("i", True): 101, ("pi", False): 182, ("pi", True): 103,
             ("pid", True): 104, ("fpid", False): 105, ("fpid", True): 106}
POP_SPECS = list(POP_SEEDS)
POP_SIZE = 8
#: FPID without IPFC never diverges in the bounds (0 of 4000 uniform draws: its inputs are
#: saturated and the FLC output is bounded); with the output integral gains K4 in
#: [0, 10] 22 % of the draws diverge, so its draw widens K4's range to test both verdicts
POP_UPPER = {("fpid", False): {"K4": 10.0}}


def test_divergence_criterion_is_agclabs():
    """The criterion pinned above is agclab's default (a change must be deliberate)."""
    from agclab.simulate import DF_LIMIT as ag_df_limit, DIVERGENCE_BOUND

    assert (DIVERGENCE_BOUND, ag_df_limit) == (BOUND, DF_LIMIT)


@pytest.mark.parametrize("name,ipfc", POP_SPECS, ids=[f"{n}{'+ipfc' if i else ''}" for n, i in POP_SPECS])
def test_stability_verdict_on_random_population(name, ipfc):
    """Random candidates in the bounds: agclab's stable flag equals the reference's verdict.

    Same criterion in both: within the 50 s horizon the 1-norm of the state reaches 1e4,
    some |df_i| passes 5 Hz, or a state becomes non-finite.
    The reference runs with RK45 at rtol 1e-6 here (only the verdict and, for the stable
    candidates with ITAE < 10, the ITAE within 1e-3 are checked; at this tolerance the
    reference ITAE is within 1e-4 of its rtol-1e-10 value, 6e-5 at worst when measured).
    Every draw holds both stable and unstable candidates (asserted; see POP_UPPER).
    """
    spec = ControllerSpec(_KIND[name])
    cs = ag.compile_system(ag.load_builtin("seed-paper"), spec, facts=ipfc)
    upper = cs.layout.upper.copy()
    for gain, hi in POP_UPPER.get((name, ipfc), {}).items():
        upper[[k for k, n in enumerate(cs.layout.names) if n.endswith("." + gain)]] = hi
    rng = np.random.default_rng(POP_SEEDS[(name, ipfc)])
    X = rng.uniform(cs.layout.lower, upper, size=(POP_SIZE, cs.layout.size))
    res = ag.simulate_population(cs, X, spec_scenario("step"))
    verdicts = []
    for p in range(POP_SIZE):
        case = Case(f"pop-{name}-{p}", spec, SPEC_DEFAULTS[spec.kind], ipfc, tuple(X[p]), "step")
        ref = reference_solve(case, rtol=1e-6, atol=1e-9, method="RK45")
        verdicts.append(not ref.diverged)
        if not ref.diverged and ref.objectives[0] < 10.0:
            assert res.objectives[p, 0] == pytest.approx(ref.objectives[0], rel=1e-3)
        if ref.diverged:
            assert np.all(np.isinf(res.objectives[p]))
    assert list(res.stable) == verdicts
    assert any(verdicts) and not all(verdicts), verdicts   # the draw tests both answers


def test_population_and_trajectory_modes_agree():
    """simulate_population and simulate_trajectories give the same objectives and status."""
    for case in (PAPER_CASES[0], PAPER_CASES[3], DAMPED_CASES[5], UNSTABLE_CASES[0]):
        res = ag.simulate_population(case.compiled(), np.asarray(case.x), case.scenario())
        tr = agclab_of(case)
        assert res.status[0] == tr.status[0]
        np.testing.assert_allclose(res.objectives[0], tr.objectives[0], rtol=1e-12)
