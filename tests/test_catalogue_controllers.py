"""The catalogue controllers (issue 10): FOPID, TID, PIDN and FPID3 against independent models.

What is compared, and why the tolerances are what they are:

* **Oustaloup's approximation** (``agclab.components.controllers.oustaloup``) against the
  exact ``(j w)^alpha``, over [10 wb, wh/10].  The expected error of order N over the band
  is derived here, not fitted: the 2N + 1 sections sit on a geometric grid of log-spacing
  ``D = ln(wh/wb)/(2N + 1)``; on an infinite grid the product is ``(j w)^alpha`` times a
  periodic ripple whose first harmonic (Poisson summation of one section's phase
  ``atan(e^u)``, whose Fourier transform is ``pi/(2 cosh(pi k/2))``, and of its log
  magnitude) has amplitude ``|sin(pi alpha)|/cosh(pi^2/D)`` rad in phase and
  ``|sin(pi alpha)|/sinh(pi^2/D)`` neper in magnitude; truncating the grid at the band
  edges misses the sections beyond them, which to first order cost
  ``(w/wh + wb/w) sinh(|alpha| D/2)/sinh(D/2)`` rad of phase and
  ``((w/wh)^2 + (wb/w)^2)/2 sinh(|alpha| D)/sinh(D)`` neper of magnitude.  For the default
  order 5 over 6 decades (D = 1.256) that is a ripple of 0.044 deg and 0.0067 dB (alpha =
  1/2) and, at the edges of [10 wb, wh/10], 2.77 deg and 0.025 dB (|alpha| = 1/2) or
  5.73 deg and 0.043 dB (|alpha| = 1).  The measured error is below this bound at every
  frequency of the test grid for every alpha in [-1, 1], to within 6e-5 of it (the
  neglected higher-order terms); the tolerance is the bound times 1.01.  The realisations
  the components use (partial fractions; the deviation form; the integral form of the
  FOPID) give the product's frequency response to 1e-9 relative (measured 1e-10 at
  alpha = 1, where the plain partial-fraction form of a differentiator cancels; the forms
  the components use measure <= 3e-13).
* **FOPID, TID, PIDN with IPFC** (linear loops) against python-control: the closed loop
  is assembled here as a state-space model from the spec (sections 1 and 4) and the
  controller transfer functions, with the Oustaloup factors written again from the
  formula as a cascade of first-order ``ct.tf`` sections (an independent realisation:
  agclab uses partial fractions).  The exact response (``forced_response``, the matrix
  exponential per constant-load segment, ``tests/test_reference_control.py``) gives the
  objectives on a 1 ms grid (trapezoidal rule, its own error < 2.2e-7 relative) and the
  signals on agclab's 10 ms grid.  agclab at dt = 0.01 s (RK4; the Oustaloup poles above
  250 rad/s by exponential time differencing, see ``agclab.components.decay``):

  The tolerances are per case (issue 19, item 6), from the errors measured by
  ``PYTHONPATH=src python -m tests.measure_catalogue_tolerances linear signals`` (agclab
  4c9f637).  Both sides use the same Oustaloup approximation, so its error against the
  fractional operator is not part of this comparison (it is the next bullet's); what
  separates them is RK4's error at dt = 0.01 (deterministic: the same machine code gives
  the same numbers, another CPU or compiler moves them by rounding, ~1e-13) and, for the
  objectives, the reference's trapezoidal rule (< 2.2e-7 relative).  So a tolerance is 2x
  the measured error (``MEASURED``, ``SIGNALS``), and never below 2x the reference's own
  error (4.4e-7: the test cannot resolve agclab's error below that):

  - objectives, relative: FOPID 1.5e-6 and 2.4e-7 on the well-damped cases, 4.0e-5 and
    7.1e-5 on the two least damped (damping ratios 8e-5 and 1.1e-3: RK4's phase error
    grows over an oscillation that lasts the 50 s); TID 3.7e-6, 6.1e-7; PIDN 3.5e-6, 1.3e-6;
  - on the first case of each: plant signals df, line flows, Ptie, ACE, absolute: FOPID
    1.08e-6, TID 7.7e-7, PIDN 5.6e-7; the control signal u from 0.15 s on, per area:
    FOPID <= 2.6e-6, TID <= 8.8e-7, PIDN <= 2.1e-6.  In the first steps after the load
    step the N s/(s + N) filter at N h >= 1 makes RK4's u wrong by up to 1.5e-2 (PIDN
    case 0, area 1, N = 155; the built-in PID has the same,
    tests/test_reference_control.py): measured per area (FOPID 9.7e-4, 2.1e-4, 1.8e-3;
    TID 7.3e-5, 3.2e-4, 5.4e-3; PIDN 1.5e-2, 6.3e-4, 6.6e-7), bounded at 2x.  (On the
    two lightly damped FOPID cases the phase error grows to 4.6e-5 in the plant signals;
    they are checked through the objectives.)
* **How close the approximation is to the fractional controller** (python-control only):
  the FOPID's and TID's C(j w) against the exact fractional expressions (<= 3.4e-2 relative
  over [1e-2, 1e2] rad/s, <= 4.8e-3 over [0.1, 10]), and the loop's objectives at order 5
  against orders 8 and 10 over wider bands (FOPID 2.1e-2, TID 1.9e-3, shrinking with the
  order).
* **FPID3 with IPFC** (nonlinear: the FLC) against solve_ivp of the loop written again
  here with the reference FLC of ``tests/test_reference_solve_ivp.py`` (a sampled-kink
  exact centroid, not agclab's polynomial one): fixed-step RK4 of that model at dt = 0.01
  gives agclab's objectives to 5e-14 relative (the same method: rounding only, measured
  <= 1.9e-14); DOP853 (rtol 1e-10, steps <= 0.01 s; its own error 1e-8, measured against
  rtol 1e-12) to 1e-3 (measured 3.6e-4 and 1.2e-4: 2.8x), and agclab with 4 RK4 substeps per
  0.01 s to 6e-5 (measured 2.0e-5 and 5.9e-6: 3x).  The error falls roughly as h^2 (3.6e-4,
  7.5e-5, 2.0e-5 at 1, 2, 4 substeps): the FLC's kinks, and the filtered derivative of its
  output at N h = 1, make RK4 second order here, as for the FPID
  (tests/test_reference_solve_ivp.py).
* **Limits that are known controllers**, to rounding (``python -m
  tests.measure_catalogue_tolerances limits cli``): FOPID with lambda = 1, KD = 0 is PI
  from the command line (issue 10 asked 1e-9; measured 1.55e-15 relative = 11 ulp on the
  objectives, 3.1e-15 on the signals' settling times and extrema; bounded at 5e-15 and
  1e-14); FOPID with lambda = mu = 1 is PID, TID with KT = 0 is PID with KP = 0, PIDN
  with N = 100 is PID (the states are linear changes of variables of each other, which RK4
  preserves up to the order of the roundings: measured 3.6e-14, 2.6e-14, 3.0e-14 relative,
  up to 317 ulp over 5000 steps; bounded at 3x, ``LIMIT_RTOL``: a random walk of
  roundings whose largest value over ~250 objectives moves with the compiled code's
  operation order); FPID3 with KD = 0 is FPID exactly (its only extra term is
  0 x the filtered derivative, and x + 0.0 == x: measured bit-identical, asserted so).
* each controller is selectable from TOML and the command line and tunable (a short
  ``agclab tune``).

Runtime: a few minutes with warm kernel caches; cold, numba compiles the FOPID kernels for
several minutes each (90 states, 66 of them Oustaloup lags).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import control as ct
import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

import agclab as ag
from agclab.cli import main
from agclab.components.controllers import oustaloup as O
from tests.test_loads import spec_scenario
from tests.test_reference_control import OUTPUTS, exact_objectives, exact_response
from tests.test_reference_solve_ivp import SPEC_RULES, ref_flc

ROOT = Path(__file__).resolve().parents[1]
TG, TT, KR, TR_, KP, TP, R, B = 0.08, 0.3, 0.5, 10.0, 120.0, 20.0, 2.4, 0.425
W_SYNC = 2.0 * math.pi * 0.0866
STEP = np.array([0.1, 0.01, 0.2])
SEED = ag.load_builtin("seed-paper")


# ============================================================ Oustaloup's approximation
def _bounds(alpha, w, order, wb, wh):
    """The derived error bound (module docstring): (phase rad, magnitude neper) per w."""
    D = math.log(wh / wb) / (2 * order + 1)
    a = abs(alpha)
    ripple_ph = abs(math.sin(math.pi * alpha)) / math.cosh(math.pi ** 2 / D)
    ripple_mag = abs(math.sin(math.pi * alpha)) / math.sinh(math.pi ** 2 / D)
    ph = (w / wh + wb / w) * math.sinh(a * D / 2) / math.sinh(D / 2) + ripple_ph
    mag = 0.5 * ((w / wh) ** 2 + (wb / w) ** 2) * math.sinh(a * D) / math.sinh(D) + ripple_mag
    return ph, mag


def _product(alpha, w, order=5, wb=1e-3, wh=1e3):
    z, p, K = O.zeros_poles_gain(alpha, order, wb, wh)
    s = 1j * w[:, None]
    return K * np.prod((s + z) / (s + p), axis=1)


@pytest.mark.parametrize("order,wb,wh", [(5, 1e-3, 1e3), (3, 1e-3, 1e3), (8, 1e-2, 1e2), (5, 1e-4, 1e4)])
def test_oustaloup_meets_its_error_bound_inside_the_band(order, wb, wh):
    w = np.logspace(math.log10(10 * wb), math.log10(wh / 10), 3001)
    for alpha in np.linspace(-1.0, 1.0, 41):
        ratio = _product(alpha, w, order, wb, wh) / (1j * w) ** alpha
        ph_b, mag_b = _bounds(alpha, w, order, wb, wh)
        assert np.all(np.abs(np.angle(ratio)) <= 1.01 * ph_b + 1e-15), alpha
        assert np.all(np.abs(np.log(np.abs(ratio))) <= 1.01 * mag_b + 1e-15), alpha


def test_oustaloup_default_error_in_degrees_and_db():
    """The numbers the docs state for order 5 over [1e-3, 1e3] rad/s, in [1e-2, 1e2]."""
    w = np.logspace(-2, 2, 4001)
    for alpha, deg, db in ((0.5, 2.77, 0.025), (-0.5, 2.77, 0.025), (1.0, 5.73, 0.0434), (-1.0, 5.73, 0.0434)):
        ratio = _product(alpha, w) / (1j * w) ** alpha
        assert np.max(np.abs(np.degrees(np.angle(ratio)))) <= deg
        assert np.max(np.abs(20 * np.log10(np.abs(ratio)))) <= db
    # mid-band the magnitude error is the ripple itself (the edge terms are second order
    # there); the phase keeps the first-order edge tails (0.17 deg at w = 10^(+-1/2))
    mid = np.logspace(-0.5, 0.5, 501)
    ratio = _product(0.5, mid) / (1j * mid) ** 0.5
    assert 0.0067 * 0.95 <= np.max(np.abs(20 * np.log10(np.abs(ratio)))) <= 0.0067 * 1.05


#: 2.2e-16: every realisation is a sum of 13 terms at most, each a few roundings away from exact
EPS = np.finfo(float).eps


def _forms(alpha, w):
    """The three realisations at s = j w: (name, value, sum of |terms|, the product it
    should equal).  lag: ``g + sum c_k p_k/(s + p_k)`` (the lags w_k; the FOPID's
    s^(mu - 1) on dACE/dt with the exact derivative); dev: ``h - sum c_k s/(s + p_k)``
    (the deviations e_k = w_k - v; TID, the FOPID's s^(mu - 1) on the filtered derivative);
    integral: ``g/s + h - sum c_k s/(s + p_k)`` for s^-1 s^alpha (the FOPID's I^lambda)."""
    s = 1j * w[:, None]
    G = _product(alpha, w)
    d = O.coefficients("x", alpha, 5, 1e-3, 1e3)
    p = np.array([d[f"xp{k}"] for k in range(11)])
    c = np.array([d[f"xc{k}"] for k in range(11)])
    lag_t = np.hstack([np.full((len(w), 1), d["xg"]), c * p / (s + p)])
    dev_t = np.hstack([np.full((len(w), 1), d["xh"]), -c * s / (s + p)])
    di = O.coefficients("i", alpha, 5, 1e-3, 1e3, integral=True)
    ci = np.array([di[f"ic{k}"] for k in range(11)])
    int_t = np.hstack([di["ig"] / s, np.full((len(w), 1), di["ih"]), -ci * s / (s + p)])
    return [(nm, T.sum(axis=1), np.abs(T).sum(axis=1), want)
            for nm, T, want in (("lag", lag_t, G), ("dev", dev_t, G), ("integral", int_t, G / (1j * w)))]


#: where each form runs (alpha ranges of the components that use it)
USED = {"lag": (-1.0, 0.0), "dev": (-1.0, 0.0), "integral": (0.0, 1.0)}


@pytest.mark.parametrize("alpha", [-1.0, -0.73, -0.5, -0.1, 1e-9, 0.1, 0.37, 0.5, 0.9, 1.0])
def test_realisations_give_the_product(alpha):
    """Each form equals the product to rounding: |form - product| <= 32 eps (sum |terms|
    + |product|), the error of summing 13 terms and of the 11-section product (measured
    <= 15.3 eps (...) over these alphas and [1e-4, 1e4] rad/s: a margin of 2).  The sum
    of |terms| over |product| (the condition of the sum) is what turns that into a
    relative error: at most 1.41 for the lag form on alpha <= 0, where every c_k > 0
    (measured; the lags' phases lie in (-90, 0] deg, so they cannot cancel); the dev form
    on alpha <= 0 and the integral form on alpha >= 0 reach 2e6 and 4.7e5 (at alpha = -1
    and 0.1: a large DC gain against a small high-frequency one), so their relative error
    is <= 32 eps 2e6 = 1.4e-8 (measured <= 1.4e-9).  In a simulation that is an error of
    eps times the largest term's size, far below the time step's (1e-5, below)."""
    w = np.logspace(-4, 4, 161)
    for nm, val, size, want in _forms(alpha, w):
        assert np.all(np.abs(val - want) <= 32 * EPS * (size + np.abs(want))), nm
        lo, hi = USED[nm]
        if lo <= alpha <= hi:
            rel = np.max(np.abs(val - want) / np.abs(want))
            assert rel <= 1.4e-8, (nm, rel)
            if nm == "lag":
                assert np.max(size / np.abs(want)) <= 1.42
    if alpha <= 0:
        assert np.all(O.residues(alpha)[1] >= 0.0)          # the lags' weights c_k
    if alpha >= 0:
        di = O.coefficients("i", alpha, 5, 1e-3, 1e3, integral=True)
        assert all(di[f"ic{k}"] >= 0.0 for k in range(11))  # the integral form's weights


def test_alpha_zero_is_the_identity_to_the_bit():
    for integral in (False, True):
        d = O.coefficients("x", 0.0, 5, 1e-3, 1e3, integral=integral)
        assert all(d[f"xc{k}"] == 0.0 for k in range(11))
        assert d["xg"] == 1.0 and d["xh"] == (0.0 if integral else 1.0)


def test_band_and_order_are_checked():
    for kw, msg in (({"order": 0}, "order"), ({"order": 2.5}, "order"), ({"wb": 10.0, "wh": 1.0}, "wb < wh"),
                    ({"wb": -1.0}, "wb")):
        with pytest.raises(ag.AgclabError, match=msg):
            ag.ControllerSpec(ag.FOPID, options=kw)


# ============================================================ the linear loops, python-control
def _plant(ipfc):
    """Open loop of spec sections 1 and 4 (own state order): df, Pg, Pt, z per area, P12,
    P23, P13, the IPFC states.  Returns A, B_u, B_load, the 9 output rows df, line flows,
    Ptie, and the ACE rows."""
    n = 18
    idx = {f"{nm}{i}": 3 * b + i for b, nm in enumerate(("df", "Pg", "Pt", "z")) for i in range(3)}
    idx.update({"P12": 12, "P23": 13, "P13": 14, "x0": 15, "x1": 16, "x2": 17})
    e = lambda k: np.eye(n)[idx[k]]  # noqa: E731
    IP = np.asarray(ipfc, dtype=float).reshape(3, 3)
    p12, p23, p13 = e("P12") + e("x0"), e("P23") + e("x1"), e("P13") - e("x2")   # ipfc3 on 3 -> 1
    ptie = [p12 + p13, -p12 + p23, -p13 - p23]
    A, Bu, Bl = np.zeros((n, n)), np.zeros((n, 3)), np.zeros((n, 3))
    for i in range(3):
        A[idx[f"df{i}"]] = (KP * (KR * e(f"Pt{i}") + (1 - KR) * e(f"z{i}") - ptie[i]) - e(f"df{i}")) / TP
        Bl[idx[f"df{i}"], i] = -KP / TP
        A[idx[f"Pg{i}"]] = (-e(f"df{i}") / R - e(f"Pg{i}")) / TG
        Bu[idx[f"Pg{i}"], i] = 1.0 / TG
        A[idx[f"Pt{i}"]] = (e(f"Pg{i}") - e(f"Pt{i}")) / TT
        A[idx[f"z{i}"]] = (e(f"Pt{i}") - e(f"z{i}")) / TR_
    A[12], A[13], A[14] = W_SYNC * (e("df0") - e("df1")), W_SYNC * (e("df1") - e("df2")), W_SYNC * (e("df0") - e("df2"))
    psync = [e("P12"), e("P23"), -e("P13")]
    for k in range(3):
        T, ka, kb = IP[k]
        A[15 + k] = (-e(f"x{k}") + ka * e(f"df{k}") + kb * psync[k]) / T
    Cy = np.vstack([e(f"df{i}") for i in range(3)] + [p12, p23, p13] + ptie)
    Cace = np.vstack([B * e(f"df{i}") + ptie[i] for i in range(3)])
    return A, Bu, Bl, Cy, Cace


def closed_loop(ipfc, ctrls):
    """u_i = -C_i [ACE_i, dACE_i/dt]: each C_i a python-control state space with one input
    (ACE) or two (ACE and its exact derivative, which the plant gives as Cace (A x + B_load PL)
    since Cace B_u = 0).  Outputs in OUTPUTS order: df, lines, Ptie, ACE, u."""
    A, Bu, Bl, Cy, Cace = _plant(ipfc)
    assert np.allclose(Cace @ Bu, 0.0)
    n = A.shape[0]
    m = n + sum(c.nstates for c in ctrls)
    Acl, Bcl, Ccl = np.zeros((m, m)), np.zeros((m, 3)), np.zeros((18, m))
    Acl[:n, :n], Bcl[:n] = A, Bl
    Ccl[:9, :n], Ccl[9:12, :n] = Cy, Cace
    o = n
    for i, c in enumerate(ctrls):
        a, b, cc, d = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (c.A, c.B, c.C, c.D))
        k = a.shape[0]
        # the controller's inputs as (rows on the loop state, columns on the load)
        inx = [np.concatenate([Cace[i], np.zeros(m - n)])]
        inl = [np.zeros(3)]
        if c.ninputs == 2:
            inx.append(np.concatenate([Cace[i] @ A, np.zeros(m - n)]))
            inl.append(Cace[i] @ Bl)
        ux = -(np.concatenate([np.zeros(o), cc[0], np.zeros(m - o - k)]) + sum(d[0, j] * inx[j] for j in range(len(inx))))
        ul = -sum(d[0, j] * inl[j] for j in range(len(inl)))
        for j in range(len(inx)):
            Acl[o:o + k] += np.outer(b[:, j], inx[j])
            Bcl[o:o + k] += np.outer(b[:, j], inl[j])
        Acl[o:o + k, o:o + k] += a
        Acl[:n] += np.outer(Bu[:, i], ux)
        Bcl[:n] += np.outer(Bu[:, i], ul)
        Ccl[12 + i] = ux
        o += k
    return ct.ss(Acl, Bcl, Ccl, np.zeros((18, 3)))


def oustaloup_tf(alpha, order=5, wb=1e-3, wh=1e3):
    """s^alpha by Oustaloup et al. (IEEE TCS-I 47(1), 2000), written again here: K times
    the cascade of (s + z_k)/(s + p_k), each section a python-control tf."""
    r = wh / wb
    G = ct.ss([], [], [], [[wh ** alpha]])
    for k in range(-order, order + 1):
        z = wb * r ** ((k + order + 0.5 * (1 - alpha)) / (2 * order + 1))
        p = wb * r ** ((k + order + 0.5 * (1 + alpha)) / (2 * order + 1))
        G = ct.series(G, ct.ss(ct.tf([1.0, z], [1.0, p])))
    return G


def _gain(k):
    return ct.ss([], [], [], [[k]])


def c_fopid(kp, ki, kd, lam, mu, N=100.0, order=5, exact=False, band=(1e-3, 1e3)):
    """KP + KI s^-1 s^(1 - lam) + KD s^(mu - 1) (N s/(s + N) or, exact, s on dACE/dt)."""
    pi = ct.parallel(_gain(kp), ki * ct.series(ct.ss(ct.tf([1.0], [1.0, 0.0])),
                                               oustaloup_tf(1 - lam, order, *band)))
    if exact:   # two inputs: ACE, dACE/dt
        return _two_input(pi, kd * oustaloup_tf(mu - 1, order, *band))
    return ct.parallel(pi, kd * ct.series(oustaloup_tf(mu - 1, order, *band), ct.ss(ct.tf([N, 0.0], [1.0, N]))))


def _two_input(on_ace, on_dace):
    """[on_ace, on_dace] as one system with inputs (ACE, dACE/dt) and their sum as output."""
    both = ct.append(on_ace, on_dace)
    return ct.series(both, ct.ss([], [], [], [[1.0, 1.0]]))


def c_tid(kt, ki, kd, n, N=100.0, order=5, band=(1e-3, 1e3)):
    """KT s^(-1/n) + KI/s + KD N s/(s + N)."""
    return ct.parallel(ct.parallel(kt * oustaloup_tf(-1.0 / n, order, *band), ct.ss(ct.tf([ki], [1.0, 0.0]))),
                       ct.ss(ct.tf([kd * N, 0.0], [1.0, N])))


def c_pidn(kp, ki, kd, N):
    return ct.ss(ct.tf([kp], [1.0]) + ct.tf([ki], [1.0, 0.0]) + ct.tf([kd * N, 0.0], [1.0, N]))


#: candidates in the default bounds, drawn at random (seed 5, 3000 draws, rounded to 4 digits):
#: the best ITAE and one from the middle of the stable ones; for FOPID also the two least
#: damped of the asymptotically stable draws (draws 2117 and 907: oscillatory modes with
#: damping ratios 8e-5 and 1.1e-3).  Stable means every eigenvalue of the exact closed loop
#: in the left half plane (checked in _exact), not only "did not diverge in 50 s".
CASES = {
    "fopid": [
        [0.0692, 0.7923, 0.9875, 0.9892, 0.7733, 1.0372, 1.5924, 1.0321, 0.9036, 0.7852, 0.6985, 0.5644,
         1.2645, 0.8329, 0.6247, 0.1366, 0.6752, 0.6624, 0.909, 0.5475, 0.167, 0.8759, 0.0466, 0.892],
        [0.5441, 0.8616, 1.3005, 0.3927, 0.8575, 1.8154, 1.8491, 1.921, 0.5952, 0.563, 0.7239, 0.3602,
         0.3051, 0.5212, 0.5574, 1.8525, 0.1576, 0.5041, 1.1291, 0.0667, 0.5182, 1.4996, 0.3273, 1.3166],
        [0.0056, 1.2232, 1.2153, 0.2252, 0.7507, 1.7392, 0.5854, 1.2016, 0.1466, 0.5167, 1.223, 0.4337,
         1.1004, 0.2745, 0.7947, 0.5346, 0.2637, 1.0597, 0.0925, 1.6331, 1.7989, 1.4998, 1.7677, 1.9563],
        [0.0292, 1.2908, 1.5356, 0.355, 0.7603, 0.2505, 1.1632, 0.5738, 0.7924, 0.7502, 1.6759, 1.4434,
         1.6626, 0.1401, 0.9374, 0.0201, 1.4025, 1.1408, 0.3771, 0.8119, 1.7824, 0.8117, 1.3889, 0.1827],
    ],
    "tid": [
        [1.9798, 1.6906, 0.0396, 2.1445, 1.1147, 0.7026, 1.131, 4.9596, 1.5222, 1.9227, 1.5343, 2.5187,
         1.2689, 1.085, 0.1038, 0.1681, 0.3365, 0.2362, 1.1254, 1.7134, 1.3742],
        [1.8828, 1.4672, 0.4181, 2.1052, 0.5683, 1.2084, 0.9202, 4.4056, 0.7016, 0.4029, 0.7897, 5.2334,
         1.5644, 0.5357, 0.894, 1.3865, 1.8309, 1.979, 1.8492, 0.8284, 1.7029],
    ],
    "pidn": [
        [1.8925, 1.9056, 1.0458, 155.4581, 1.9004, 1.3353, 1.4206, 102.7316, 0.9348, 1.7817, 0.0123, 40.2314,
         0.3382, 1.1304, 0.2083, 0.6982, 0.9625, 1.6785, 1.2748, 0.1963, 1.9511],
        [0.039, 1.7945, 1.9019, 95.207, 0.2203, 1.9349, 0.0331, 36.5036, 0.5031, 0.5817, 1.9777, 166.0661,
         0.6476, 1.1996, 1.4775, 0.9058, 1.5368, 0.0709, 1.229, 0.1428, 0.4698],
    ],
}
MAKERS = {"fopid": (5, c_fopid), "tid": (4, c_tid), "pidn": (4, c_pidn)}
#: measured max over the 5 objectives of |agclab / exact - 1| per case (module docstring;
#: ``python -m tests.measure_catalogue_tolerances linear``, agclab 4c9f637, rounded up)
MEASURED = {("fopid", 0): 1.51e-6, ("fopid", 1): 2.44e-7, ("fopid", 2): 3.96e-5, ("fopid", 3): 7.08e-5,
            ("tid", 0): 3.65e-6, ("tid", 1): 6.09e-7, ("pidn", 0): 3.49e-6, ("pidn", 1): 1.31e-6}
#: the reference's own error on the objectives (trapezoidal rule on the 1 ms grid)
REF_OBJ_ERR = 2.2e-7
MARGIN = 2.0


def obj_rtol(kind, j):
    """MARGIN x the measured error, and not below MARGIN x the reference's own error."""
    return MARGIN * max(MEASURED[(kind, j)], REF_OBJ_ERR)


#: case 0 of each kind (``... signals``): max |error| of the 12 plant signals; of u_i from
#: 0.15 s on, per area; of u_i over the whole horizon, per area (the filter's first steps)
SIGNALS = {"fopid": (1.08e-6, (1.73e-6, 2.62e-6, 1.82e-6), (9.71e-4, 2.06e-4, 1.75e-3)),
           "tid": (7.70e-7, (5.22e-8, 2.01e-7, 8.75e-7), (7.34e-5, 3.15e-4, 5.36e-3)),
           "pidn": (5.61e-7, (8.28e-7, 2.07e-6, 6.11e-8), (1.52e-2, 6.32e-4, 6.59e-7))}
LINEAR = [(k, j) for k in CASES for j in range(len(CASES[k]))]
_EXACT: dict = {}


def _exact(kind, j):
    key = (kind, j)
    if key not in _EXACT:
        x = np.array(CASES[kind][j])
        ng, mk = MAKERS[kind]
        sys_ = closed_loop(x[3 * ng:], [mk(*x[ng * i:ng * i + ng]) for i in range(3)])
        ev = np.linalg.eigvals(sys_.A)
        # the one zero eigenvalue is the lines' invariant P12 + P23 - P13 (a loop of three lines)
        assert np.sum(np.abs(ev) < 1e-9) == 1 and np.max(ev.real[np.abs(ev) >= 1e-9]) < 0.0
        load = spec_scenario("step")
        t, Y, _ = exact_response(sys_, load, dt=0.001)
        t10, Y10, _ = exact_response(sys_, load, dt=0.01)
        _EXACT[key] = (exact_objectives(t, Y), t10, Y10)
    return _EXACT[key]


@pytest.mark.parametrize("kind,j", LINEAR, ids=[f"{k}-{j}" for k, j in LINEAR])
def test_linear_loop_objectives_against_python_control(kind, j):
    want, _, _ = _exact(kind, j)
    cs = ag.compile_system(SEED, ag.controller_class(kind), facts=True)
    r = ag.simulate_population(cs, np.array([CASES[kind][j]]), spec_scenario("step"))
    assert r.stable[0]
    np.testing.assert_allclose(r.objectives[0, :5], want, rtol=obj_rtol(kind, j))


@pytest.mark.parametrize("kind", list(CASES))
def test_linear_loop_signals_against_python_control(kind):
    """Absolute errors on agclab's 10 ms grid against the exact response there (the matrix
    exponential per segment: its own error ~1e-12, negligible): MARGIN x SIGNALS."""
    _, t, Y = _exact(kind, 0)
    cs = ag.compile_system(SEED, ag.controller_class(kind), facts=True)
    tr = ag.simulate_trajectories(cs, np.array([CASES[kind][0]]), spec_scenario("step"))
    plant, u_late, u_all = SIGNALS[kind]
    for nm in OUTPUTS[:12]:
        assert np.max(np.abs(tr.signal(nm, 0) - Y[OUTPUTS.index(nm)])) <= MARGIN * plant, nm
    late = t >= 0.15
    for i, nm in enumerate(("u1", "u2", "u3")):
        err = np.abs(tr.signal(nm, 0) - Y[OUTPUTS.index(nm)])
        assert np.max(err[late]) <= MARGIN * u_late[i], (nm, np.max(err[late]))
        assert np.max(err) <= MARGIN * u_all[i], (nm, np.max(err))


@pytest.mark.parametrize("kind", ["fopid", "tid"])
def test_how_close_the_approximated_controller_is_to_the_fractional_one(kind):
    """How far the Oustaloup-approximated controller is from the exact fractional operator
    (python-control only; agclab is checked against the approximated loop above).

    In frequency: the controller's response C(j w) against the exact KP + KI (j w)^-lam +
    KD (j w)^mu N/(j w + N) (FOPID) or KT (j w)^(-1/n) + KI/(j w) + KD N j w/(j w + N)
    (TID), relative error over [1e-2, 1e2] rad/s and over the band that matters for the
    loop, [0.1, 10] rad/s (the seed plant's crossover is near 1-6 rad/s).  Measured on the
    first case of each, areas 1-3: FOPID 2.2e-2 / 2.1e-3, 2.0e-2 / 1.9e-3, 3.4e-2 / 3.1e-3;
    TID 7.5e-3 / 4.8e-3, 7.6e-4 / 7.2e-4, 1.8e-3 / 1.6e-3; bounded here at 1.5x (the
    per-operator bound of the first test gives <= 0.1 at |alpha| = 1 at the edges).
    In time: the objectives of the loop with the default approximation (order 5 over
    [1e-3, 1e3]) against order 8 over [1e-4, 1e4] and order 10 over [1e-5, 1e5]; the
    differences shrink (FOPID case 0: 2.1e-2, then 2.2e-3; TID: 1.9e-3, then 1.4e-4), so
    the default approximation's objectives are within about 2% (FOPID; 2-5% on the other
    cases, the least damped the most) and 0.2% (TID) of the fractional controller's.
    The FOPID's slow fractional integral (lambda < 1, tails beyond the 50 s horizon) is
    what the band's lower edge cuts.
    """
    x = np.array(CASES[kind][0])
    w = np.logspace(-2, 2, 801)
    s = 1j * w
    mid = (w >= 0.1) & (w <= 10.0)
    want = {"fopid": [(2.2e-2, 2.1e-3), (2.0e-2, 1.9e-3), (3.4e-2, 3.1e-3)],
            "tid": [(7.5e-3, 4.8e-3), (7.6e-4, 7.2e-4), (1.8e-3, 1.6e-3)]}[kind]
    for i in range(3):
        if kind == "fopid":
            kp, ki, kd, lam, mu = x[5 * i:5 * i + 5]
            C = c_fopid(kp, ki, kd, lam, mu)
            exact = kp + ki * s ** (-lam) + kd * s ** (mu - 1.0) * (100.0 * s / (s + 100.0))
        else:
            kt, ki, kd, n = x[4 * i:4 * i + 4]
            C = c_tid(kt, ki, kd, n)
            exact = kt * s ** (-1.0 / n) + ki / s + kd * 100.0 * s / (s + 100.0)
        rel = np.abs(np.squeeze(ct.frequency_response(C, w).complex) / exact - 1.0)
        assert np.max(rel) <= 1.5 * want[i][0] and np.max(rel[mid]) <= 1.5 * want[i][1], (i, rel.max())
    ng, mk = MAKERS[kind]

    def objectives(order, band):
        cs = [mk(*x[ng * i:ng * i + ng], order=order, band=band) for i in range(3)]
        t, Y, _ = exact_response(closed_loop(x[3 * ng:], cs), spec_scenario("step"), dt=0.001)
        return exact_objectives(t, Y)

    o5, o8, o10 = objectives(5, (1e-3, 1e3)), objectives(8, (1e-4, 1e4)), objectives(10, (1e-5, 1e5))
    d58, d810 = np.max(np.abs(o5 / o8 - 1.0)), np.max(np.abs(o8 / o10 - 1.0))
    assert d58 <= {"fopid": 3e-2, "tid": 3e-3}[kind], d58          # measured 2.1e-2, 1.9e-3
    assert d810 <= d58 / 5.0, (d58, d810)                           # measured /9.4, /14


def test_fopid_options_exact_derivative_and_order_against_python_control():
    """derivative = "exact" (s^(mu - 1) on dACE/dt, no filter) and order 2 (5 poles per factor)."""
    x = np.array(CASES["fopid"][0])
    spec = ag.ControllerSpec(ag.FOPID, derivative=ag.DerivativeMode.EXACT, options={"order": 2})
    cs = ag.compile_system(SEED, spec, facts=True)
    # the controller's states (area1.<name>; the unit's are area1.unit1.<name>)
    assert sum(n.startswith("area1.") and n.count(".") == 1 for n in cs.state_names) == 1 + 5 + 5
    ctrls = [c_fopid(*x[5 * i:5 * i + 5], order=2, exact=True) for i in range(3)]
    t, Y, _ = exact_response(closed_loop(x[15:], ctrls), spec_scenario("step"), dt=0.001)
    r = ag.simulate_population(cs, x[None], spec_scenario("step"))
    assert r.stable[0]
    # not measured per case: the bound of the least damped FOPID case (2 x 7.08e-5), as before
    np.testing.assert_allclose(r.objectives[0, :5], exact_objectives(t, Y), rtol=obj_rtol("fopid", 3))


# ============================================================ FPID3, solve_ivp
@njit(cache=True)
def fpid3_model(t, y, G, IP, N, PL, dy):
    """FPID3 + IPFC on the seed plant.  G (3, 5): K1, K2, KP, KI, KD per area; IP (3, 3):
    T, ka, kb.  State: df(3) Pg(3) Pt(3) z(3) P12 P23 P13, ipfc x(3), int(3), the lag of y
    (3) | ITAE IAE ITSE ISE ITAE_FT."""
    df = y[0:3]
    Ps = y[12:15]
    xd = y[15:18]
    dPs = np.array([W_SYNC * (df[0] - df[1]), W_SYNC * (df[1] - df[2]), W_SYNC * (df[0] - df[2])])
    psync = np.array([Ps[0], Ps[1], -Ps[2]])
    dxd = np.empty(3)
    for k in range(3):
        dxd[k] = (-xd[k] + IP[k, 1] * df[k] + IP[k, 2] * psync[k]) / IP[k, 0]
    P12, P23, P13 = Ps[0] + xd[0], Ps[1] + xd[1], Ps[2] - xd[2]
    d12, d23, d13 = dPs[0] + dxd[0], dPs[1] + dxd[1], dPs[2] - dxd[2]
    Ptie = np.array([P12 + P13, -P12 + P23, -P13 - P23])
    dPtie = np.array([d12 + d13, -d12 + d23, -d13 - d23])
    ace = np.empty(3)
    for i in range(3):
        Pm = KR * y[6 + i] + (1.0 - KR) * y[9 + i]
        dy[i] = (KP * (Pm - PL[i] - Ptie[i]) - df[i]) / TP
        ace[i] = B * df[i] + Ptie[i]
        dace = B * dy[i] + dPtie[i]
        e1 = min(max(G[i, 0] * ace[i], -1.0), 1.0)
        e2 = min(max(G[i, 1] * dace, -1.0), 1.0)
        yv = ref_flc(e1, e2, 0.5, 0.5, 0.5, SPEC_RULES)
        dyv = N * (yv - y[21 + i])                 # N s/(s + N) y
        dy[18 + i] = yv
        dy[21 + i] = dyv
        u = -(G[i, 2] * yv + G[i, 3] * y[18 + i] + G[i, 4] * dyv)
        dy[3 + i] = (u - df[i] / R - y[3 + i]) / TG
        dy[6 + i] = (y[3 + i] - y[6 + i]) / TT
        dy[9 + i] = (y[6 + i] - y[9 + i]) / TR_
        dy[12 + i] = dPs[i]
        dy[15 + i] = dxd[i]
    sa = abs(ace[0]) + abs(ace[1]) + abs(ace[2])
    sq = ace[0] ** 2 + ace[1] ** 2 + ace[2] ** 2
    ft = abs(df[0]) + abs(df[1]) + abs(df[2]) + abs(P12) + abs(P23) + abs(P13)
    dy[24] = t * sa
    dy[25] = sa
    dy[26] = t * sq
    dy[27] = sq
    dy[28] = t * ft


@njit(cache=True)
def _fpid3_rk4(G, IP, N, PL, h, n):
    y = np.zeros(29)
    k1, k2, k3, k4 = np.empty(29), np.empty(29), np.empty(29), np.empty(29)
    for s in range(n):
        t = s * h
        fpid3_model(t, y, G, IP, N, PL, k1)
        fpid3_model(t + 0.5 * h, y + 0.5 * h * k1, G, IP, N, PL, k2)
        fpid3_model(t + 0.5 * h, y + 0.5 * h * k2, G, IP, N, PL, k3)
        fpid3_model(t + h, y + h * k3, G, IP, N, PL, k4)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y[24:]


#: FPID3 + IPFC candidates (random draws in the bounds, seed 5: the best of 3000 and a median one)
FPID3_CASES = [
    [1.9481, 0.1101, 0.6009, 1.6358, 0.4289, 1.2351, 0.915, 0.8527, 1.999, 0.3346, 1.9663, 1.8261, 1.743,
     1.9061, 1.5979, 0.2971, 1.6357, 1.5003, 0.9037, 1.0446, 1.7409, 0.835, 1.4616, 0.9577],
    [0.2216, 0.3171, 1.0509, 0.8299, 1.2163, 0.5814, 0.0221, 0.195, 1.8305, 0.4969, 1.5121, 1.5975, 0.3597,
     1.674, 1.5211, 1.5211, 0.8307, 1.6555, 1.3657, 1.9871, 0.2791, 0.1368, 0.221, 1.2928],
]


@pytest.mark.parametrize("j", range(len(FPID3_CASES)))
def test_fpid3_against_rk4_and_solve_ivp_of_the_equations(j):
    x = np.array(FPID3_CASES[j])
    G, IP = x[:15].reshape(3, 5), x[15:].reshape(3, 3)
    cs = ag.compile_system(SEED, ag.FPID3, facts=True)
    r = ag.simulate_population(cs, x[None], ag.step_load(STEP))
    assert r.stable[0]
    J = r.objectives[0, :5]
    np.testing.assert_allclose(J, _fpid3_rk4(G, IP, 100.0, STEP, 0.01, 5000), rtol=5e-14)

    def f(t, y):
        d = np.empty(29)
        fpid3_model(t, y, G, IP, 100.0, STEP, d)
        return d

    sol = solve_ivp(f, (0.0, 50.0), np.zeros(29), method="DOP853", rtol=1e-10, atol=1e-12, max_step=0.01)
    assert sol.status == 0
    np.testing.assert_allclose(J, sol.y[24:, -1], rtol=1e-3)
    r4 = ag.simulate_population(cs, x[None], ag.step_load(STEP), substeps=4)
    np.testing.assert_allclose(r4.objectives[0, :5], sol.y[24:, -1], rtol=6e-5)


# ============================================================ limits that are known controllers
PI_PARAMS = [1.55, 1.5, 0.0284, 0.586, 1.24, 1.82, 0.979, 0.0397, 0.375, 0.145, 1.73, 1.91, 0.0261, 0.726, 1.95]


def _cli(*args):
    p = subprocess.run([sys.executable, "-m", "agclab", *args], capture_output=True, text=True, cwd=ROOT)
    return p.returncode, p.stdout, p.stderr


def test_fopid_with_lambda_1_and_kd_0_is_pi_from_the_cli():
    """Issue 10: ``--controller fopid`` with lam = 1, KD = 0 equals ``--controller pi`` to 1e-9."""
    g, ipfc = PI_PARAMS[:6], PI_PARAMS[6:]
    fo = []
    for i in range(3):
        fo += [g[2 * i], g[2 * i + 1], 0.0, 1.0, 0.37]      # KP, KI, KD = 0, lam = 1, any mu
    fo += ipfc
    rc1, out1, err1 = _cli("simulate", "--controller", "fopid", "--ipfc", "--params", ",".join(map(str, fo)), "--json")
    rc2, out2, err2 = _cli("simulate", "--controller", "pi", "--ipfc", "--params", ",".join(map(str, PI_PARAMS)),
                           "--json")
    assert rc1 == 0 and rc2 == 0, (err1, err2)
    a, b = json.loads(out1), json.loads(out2)
    assert a["stable"] and b["stable"] and a["controller"] == "fopid"
    assert list(a["params"])[:5] == ["area1.KP", "area1.KI", "area1.KD", "area1.lam", "area1.mu"]
    # measured (tests.measure_catalogue_tolerances cli): objectives <= 1.55e-15 relative
    # (11 ulp, ITAE), signal metrics <= 3.1e-15 (a settling time); bounds 3x (module docstring)
    for k in b["objectives"]:
        assert a["objectives"][k] == pytest.approx(b["objectives"][k], rel=5e-15, abs=0.0), k
    for sig in b["signals"]:
        for m in ("settling_time", "undershoot", "overshoot"):
            assert a["signals"][sig][m] == pytest.approx(b["signals"][sig][m], rel=1e-14, abs=0.0), (sig, m)


def _random(cs, n, seed):
    return np.random.default_rng(seed).uniform(cs.layout.lower, cs.layout.upper, (n, cs.layout.size))


#: 3x the measured max relative difference over the stable candidates' objectives
#: (tests.measure_catalogue_tolerances limits: 3.6e-14, 2.55e-14, 2.95e-14; FPID3: 0)
LIMIT_RTOL = {"fopid": 1.1e-13, "tid": 8e-14, "pidn": 9e-14, "fpid3": 0.0}


def _same(a, b, kind):
    np.testing.assert_array_equal(a.status, b.status)
    f = a.stable
    assert f.sum() >= 5
    if LIMIT_RTOL[kind] == 0.0:
        np.testing.assert_array_equal(b.objectives[f], a.objectives[f])
    else:
        np.testing.assert_allclose(b.objectives[f], a.objectives[f], rtol=LIMIT_RTOL[kind], atol=0.0)


def _interleave(parts):
    """Per-area blocks side by side: parts = list of (P, 3 * k_j) arrays, area-major."""
    cols = []
    for i in range(3):
        for arr, k in parts:
            cols.append(arr[:, k * i:k * i + k])
    return np.hstack(cols)


def test_fopid_with_integer_orders_is_pid():
    load = ag.paper_load(ag.LoadKind.STEP)
    pid = ag.compile_system(SEED, ag.PID, facts=True)
    X = _random(pid, 60, 11)
    ones = np.ones((60, 6))
    Xf = np.hstack([_interleave([(X[:, :9], 3), (ones, 2)]), X[:, 9:]])
    fo = ag.compile_system(SEED, ag.FOPID, facts=True)
    _same(ag.simulate_population(pid, X, load), ag.simulate_population(fo, Xf, load), "fopid")


def test_tid_without_its_tilt_is_pid_without_kp():
    load = ag.paper_load(ag.LoadKind.STEP)
    pid = ag.compile_system(SEED, ag.PID, facts=True)
    X = _random(pid, 60, 12)
    X[:, [0, 3, 6]] = 0.0
    n = np.random.default_rng(0).uniform(2.0, 10.0, (60, 3))
    Xt = np.hstack([_interleave([(np.zeros((60, 3)), 1), (np.delete(X[:, :9], [0, 3, 6], axis=1), 2), (n, 1)]),
                    X[:, 9:]])
    tid = ag.compile_system(SEED, ag.TID, facts=True)
    _same(ag.simulate_population(pid, X, load), ag.simulate_population(tid, Xt, load), "tid")


def test_pidn_at_n_100_is_pid():
    load = ag.paper_load(ag.LoadKind.STEP)
    pid = ag.compile_system(SEED, ag.PID, facts=True)
    X = _random(pid, 60, 13)
    Xn = np.hstack([_interleave([(X[:, :9], 3), (np.full((60, 3), 100.0), 1)]), X[:, 9:]])
    pidn = ag.compile_system(SEED, ag.PIDN, facts=True)
    _same(ag.simulate_population(pid, X, load), ag.simulate_population(pidn, Xn, load), "pidn")


def test_fpid3_without_kd_is_fpid():
    load = ag.paper_load(ag.LoadKind.STEP)
    fpid = ag.compile_system(SEED, ag.FPID, facts=True)
    X = _random(fpid, 60, 14)
    X3 = np.hstack([_interleave([(X[:, :12], 4), (np.zeros((60, 3)), 1)]), X[:, 12:]])
    f3 = ag.compile_system(SEED, ag.FPID3, facts=True)
    _same(ag.simulate_population(fpid, X, load), ag.simulate_population(f3, X3, load), "fpid3")


# ============================================================ TOML, CLI, tuning
TOML = """
name = "catalogue"
{areas}
[[lines]]
from = "a1"
to = "a2"
[[lines]]
from = "a2"
to = "a3"
[[lines]]
from = "a1"
to = "a3"
"""


def _area(i, table):
    return f'\n[[areas]]\nname = "a{i}"\nunit = "reheat"\n  [areas.controller]\n{table}\n'


def test_each_controller_from_toml_with_its_options(tmp_path):
    areas = (_area(1, '  kind = "fopid"\n  order = 2\n  wb = 0.01\n  wh = 100.0\n  derivative = "exact"')
             + _area(2, '  kind = "tid"\n  order = 1\n  KT = 0.7')
             + _area(3, '  kind = "pidn"'))
    p = tmp_path / "c.toml"
    p.write_text(TOML.format(areas=areas))
    cs = ag.compile_system(ag.load_system(p), facts=False)
    assert [c.name for c in cs.controllers] == ["fopid", "tid", "pidn"]
    assert cs.layout.names == ("area1.KP", "area1.KI", "area1.KD", "area1.lam", "area1.mu", "area2.KT",
                               "area2.KI", "area2.KD", "area2.n", "area3.KP", "area3.KI", "area3.KD", "area3.N")
    per = {a: [n for n in cs.state_names if n.startswith(a + ".") and n.count(".") == 1]
           for a in ("area1", "area2", "area3")}
    assert len(per["area1"]) == 1 + 5 + 5            # int, i0..i4, d0..d4 (exact: no dflt)
    assert len(per["area2"]) == 1 + 3 + 1            # int, t0..t2, dflt
    assert len(per["area3"]) == 2
    lo, hi = cs.layout.lower, cs.layout.upper
    assert (lo[3], hi[3]) == (0.0, 1.0) and (lo[4], hi[4]) == (0.0, 1.0)              # lam, mu
    assert (lo[8], hi[8]) == (2.0, 10.0) and (lo[12], hi[12]) == (1.0, 200.0)      # n, N
    assert cs.layout.default[5] == 0.7                                               # KT from the TOML
    # the options reach the equations: the loop against python-control with the same order,
    # band and derivative per area (no FACTS: an IPFC with ka = kb = 0 in the reference)
    x = np.array([0.3, 0.4, 0.2, 0.7, 0.6, 0.7, 0.4, 0.1, 4.0, 0.3, 0.5, 0.1, 60.0])
    ctrls = [c_fopid(*x[:5], order=2, exact=True, band=(0.01, 100.0)), c_tid(*x[5:9], order=1),
             c_pidn(*x[9:])]
    ref = closed_loop([1.0, 0.0, 0.0] * 3, ctrls)
    tt, Y, _ = exact_response(ref, ag.step_load(STEP), dt=0.001)
    r = ag.simulate_population(cs, x[None], ag.step_load(STEP))
    assert r.stable[0]
    # measured 1.1e-6 relative (9x margin); with the default band and order in the
    # reference instead the objectives differ by up to 20%
    np.testing.assert_allclose(r.objectives[0, :5], exact_objectives(tt, Y), rtol=1e-5)


def test_fpid3_from_toml_takes_the_fuzzy_options(tmp_path):
    areas = "".join(_area(i, '  kind = "fpid3"\n  tune_mf = true\n  N = 50.0\n    [areas.controller.flc]\n'
                             '    mf = 5') for i in (1, 2, 3))
    p = tmp_path / "f.toml"
    p.write_text(TOML.format(areas=areas))
    cs = ag.compile_system(ag.load_system(p), facts=False)
    assert cs.layout.names[:5] == ("area1.K1", "area1.K2", "area1.KP", "area1.KI", "area1.KD")
    assert cs.layout.names[-9:-6] == ("area1.a_e1", "area1.a_e2", "area1.a_y")


@pytest.mark.parametrize("bad,msg", [('kind = "fopid"\n  order = 0', "order"),
                                     ('kind = "tid"\n  n = 1.0', "must be > 1"),
                                     ('kind = "fopid"\n  lam = 1.5', "must be <= 1"),
                                     ('kind = "pidn"\n  tune_mf = true', "tune_mf")])
def test_bad_options_are_one_clear_line(tmp_path, bad, msg):
    areas = _area(1, "  " + bad) + _area(2, '  kind = "pi"') + _area(3, '  kind = "pi"')
    p = tmp_path / "bad.toml"
    p.write_text(TOML.format(areas=areas))
    rc, out, err = _cli("simulate", "--config", str(p))
    assert rc == 2 and "Traceback" not in err and msg in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("kind", ["fopid", "tid", "pidn", "fpid3"])
def test_each_controller_is_tunable_from_the_cli(kind, tmp_path, capsys):
    out = tmp_path / kind
    rc = main(["tune", "--study", "seed-paper", "--controller", kind, "--ipfc", "--runs", "1", "--pop", "8",
               "--generations", "2", "--horizon", "10", "--workers", "1", "--out", str(out), "--json"])
    o, err = capsys.readouterr()
    assert rc == 0, err
    doc = json.loads(o)
    best = doc["runs"][0]["objective"]    # the run's own (the study's best is null if unstable)
    assert np.isfinite(best)
    # best.json is written only for a best that is stable by its verdict (agclab.verdict)
    assert (out / "best.json").exists() == bool(doc["best"]["stable"])
    f = tmp_path / "params.json"
    f.write_text(json.dumps(doc["best"]["params"]))
    rc = main(["simulate", "--controller", kind, "--ipfc", "--horizon", "10", "--params-file",
               str(f), "--json"])
    sim = json.loads(capsys.readouterr().out)
    assert rc == 0 and sim["controller"] == kind
    assert sim["objectives"]["itae"] == pytest.approx(best, rel=1e-12)
