r"""Oustaloup's helpers and the catalogue controllers' equations, without a kernel (issue 19,
item 5: the survivors of the mutation target ``catalogue``, which runs kernel-free tests
only; the loop tests of test_catalogue_controllers.py compile a kernel per case).

What is compared, and against what:

* ``zeros_poles_gain``: the closed form of the module docstring,
  ``z_k = wb (wh/wb)^((k + N + (1 - a)/2)/(2N + 1))``, ``p_k`` with ``(1 + a)/2``,
  ``K = wh^a``, evaluated in 40-digit arithmetic (mpmath); the float result may differ by
  the rounding of ``wh/wb``, of the exponent and of the power, a few ulp (bound 1e-14
  relative: the exponent's relative error, about 2e-16, is multiplied by ln(wh/wb) <= 14
  in the power, so 3e-15 at most; measured 1.5e-15);
* ``residues``: the residues of ``K prod (s + z_k)/(s + p_k)`` at ``-p_k``,
  ``r_k = K prod_j (z_j - p_k) / prod_{j != k} (p_j - p_k)``, in 40-digit arithmetic from
  the zeros and poles of the closed form (bound 1e-13 relative: agclab's products of
  ``expm1`` factors err by about an ulp per factor, 21 factors and a division, so ~ 5e-15;
  measured 2.6e-15), and the partial-fraction identity ``K + sum r_k/(s + p_k) = K prod
  (s + z_k)/(s + p_k)`` with ``scipy.signal.freqs_zpk`` (bound 1e-9 relative: for alpha > 0
  the sum is a small difference of large terms at low frequency, the module docstring's
  reason for the integral form, with a condition (sum of the terms' sizes over the value)
  up to about 1e6, times a few roundings; measured 3.1e-10, at alpha = 1, order 5);
* ``coefficients``: the definitions of its docstring (the poles, ``c_k = r_k/p_k`` or
  ``-r_k/p_k^2``, ``g``, ``h``) and the realised transfer functions against the product
  (the lag form ``g + sum c_k p_k/(s + p_k)``; the integral form ``g/s + sum c_k
  p_k/(s + p_k)``, equal to ``s^-1`` times the product, for alpha >= 0 where it is
  used), to the same 1e-9 (measured 6.6e-11 for the lag form at alpha = 0.9, 5.1e-12 for
  the integral form);
* ``check_band``: the refusals written in it, exactly (strings);
* the equations of FOPID, TID, PIDN and FPID3, traced on symbolic leaves
  (:func:`agclab.components.base.trace`, as tests/test_device_equations.py does) and
  evaluated at dyadic numbers (so every product and sum is exact, and the comparisons are
  equalities) against the formulas of the module docstrings and of
  :func:`~agclab.components.controllers.oustaloup.chain`'s notes;
* the controllers' ``derived`` coefficients: ``coefficients`` of the documented orders
  (FOPID: ``1 - lam`` with the integral, ``mu - 1``; TID: ``-1/n``), as the transfer
  function they realise against the closed-form product of the fractional order they are
  documented to approximate (1e-9, as above).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import mpmath
import numpy as np
import pytest
import scipy.signal

from agclab import DerivativeMode
from agclab.components import expr as E
from agclab.components.controllers import oustaloup as O
from agclab.components.controllers.fopid import FOPID
from agclab.components.controllers.fpid3 import FPID3
from agclab.components.controllers.pidn import PIDN
from agclab.components.controllers.tid import TID
from agclab.errors import ConfigError
from tests.traced import evaluate, traced

mpmath.mp.dps = 40


def closed_form(alpha, order=5, wb=1e-3, wh=1e3):
    """z_k, p_k, K of the module docstring, in mpmath (k = -N .. N, ascending)."""
    a, wb_, wh_ = mpmath.mpf(alpha), mpmath.mpf(wb), mpmath.mpf(wh)
    n = 2 * order + 1
    r = wh_ / wb_
    z = [wb_ * r ** ((k + order + (1 - a) / 2) / n) for k in range(-order, order + 1)]
    p = [wb_ * r ** ((k + order + (1 + a) / 2) / n) for k in range(-order, order + 1)]
    return z, p, wh_ ** a


def closed_residues(alpha, order=5, wb=1e-3, wh=1e3):
    z, p, K = closed_form(alpha, order, wb, wh)
    n = len(p)
    r = []
    for k in range(n):
        num = K
        for j in range(n):
            num *= z[j] - p[k]
        den = mpmath.mpf(1)
        for j in range(n):
            if j != k:
                den *= p[j] - p[k]
        r.append(num / den)
    return p, r, K


def rel(a, b):
    return float(abs((mpmath.mpf(float(a)) - b) / b)) if b != 0 else abs(float(a))


ALPHAS = [-1.0, -0.5, -0.2, 0.3, 0.75, 1.0]


# ============================================================ zeros, poles, gain
@pytest.mark.parametrize("order,wb,wh", [(5, 1e-3, 1e3), (1, 0.5, 8.0), (3, 1e-2, 1e4)])
def test_zeros_poles_gain_is_the_closed_form(order, wb, wh):
    for a in ALPHAS:
        z, p, K = O.zeros_poles_gain(a, order, wb, wh)
        zc, pc, Kc = closed_form(a, order, wb, wh)
        assert z.shape == p.shape == (2 * order + 1,) and np.ndim(K) == 0
        assert max(rel(v, c) for v, c in zip(z, zc)) <= 1e-14
        assert max(rel(v, c) for v, c in zip(p, pc)) <= 1e-14
        assert rel(K, Kc) <= 1e-14
        assert (np.diff(z) > 0).all() and (np.diff(p) > 0).all()        # ascending
    # per candidate: (2N + 1, P) and (P,), each column the scalar's result
    a = np.array(ALPHAS)
    z, p, K = O.zeros_poles_gain(a, order, wb, wh)
    assert z.shape == p.shape == (2 * order + 1, len(a)) and K.shape == (len(a),)
    for i, ai in enumerate(ALPHAS):
        zi, pi, Ki = O.zeros_poles_gain(ai, order, wb, wh)
        assert (z[:, i] == zi).all() and (p[:, i] == pi).all() and K[i] == Ki


def test_integer_arguments_give_the_float_results():
    """alpha = -1 (an integrator) and a band written as integers: the same numbers as the
    floats (numpy refuses an integer to a negative integer power, so this needs the
    documented float conversion of alpha)."""
    for ints, floats in (((-1, 2, 1, 1000), (-1.0, 2, 1.0, 1000.0)), ((1, 3, 1, 100), (1.0, 3, 1.0, 100.0))):
        for got, want in zip(O.zeros_poles_gain(*ints), O.zeros_poles_gain(*floats)):
            assert np.asarray(got).dtype == np.float64 and np.array_equal(got, want)
        for integral in (False, True):
            got = O.coefficients("x", *ints, integral=integral)
            assert got == O.coefficients("x", *floats, integral=integral)


def test_zeros_poles_gain_defaults_are_order_5_over_1e_3_to_1e3():
    z, p, K = O.zeros_poles_gain(0.5)
    zc, pc, Kc = closed_form(0.5, 5, 1e-3, 1e3)
    assert len(z) == 11 and max(rel(v, c) for v, c in zip(z, zc)) <= 1e-14 and rel(K, Kc) <= 1e-14
    assert max(rel(v, c) for v, c in zip(p, pc)) <= 1e-14
    assert O.zeros_poles_gain(0.5, 3)[0].tolist() == O.zeros_poles_gain(0.5, 3, 1e-3, 1e3)[0].tolist()
    # alpha = 0: every zero is its pole, the same floating-point numbers, and K = 1
    z, p, K = O.zeros_poles_gain(0.0, 4, 0.01, 100.0)
    assert (z == p).all() and K == 1.0


# ============================================================ residues
@pytest.mark.parametrize("order,wb,wh", [(5, 1e-3, 1e3), (1, 0.5, 8.0), (3, 1e-2, 1e4)])
def test_residues_are_the_partial_fractions_of_the_product(order, wb, wh):
    w = np.logspace(math.log10(wb) - 1, math.log10(wh) + 1, 97)
    for a in ALPHAS:
        p, c, K = O.residues(a, order, wb, wh)
        pc, rc, Kc = closed_residues(a, order, wb, wh)
        assert c.shape == p.shape == (2 * order + 1,)
        assert max(rel(ck, rk / pk) for ck, rk, pk in zip(c, rc, pc)) <= 1e-13
        assert max(rel(v, x) for v, x in zip(p, pc)) <= 1e-14 and rel(K, Kc) <= 1e-14
        z, pz, Kz = O.zeros_poles_gain(a, order, wb, wh)
        _, want = scipy.signal.freqs_zpk(-z, -pz, Kz, worN=w)
        s = 1j * w[:, None]
        got = K + (c * p / (s + p)).sum(axis=1)
        assert np.max(np.abs(got - want) / np.abs(want)) <= 1e-9
    # per candidate: each column the scalar's
    a = np.array(ALPHAS)
    p, c, K = O.residues(a, order, wb, wh)
    assert c.shape == (2 * order + 1, len(a)) and c.dtype == np.float64 and K.dtype == np.float64
    for i, ai in enumerate(ALPHAS):
        assert (c[:, i] == O.residues(ai, order, wb, wh)[1]).all()


def test_residues_defaults_and_alpha_zero():
    p, c, K = O.residues(-0.5)
    pc, rc, _ = closed_residues(-0.5, 5, 1e-3, 1e3)
    assert len(c) == 11 and max(rel(ck, rk / pk) for ck, rk, pk in zip(c, rc, pc)) <= 1e-13
    p, c, K = O.residues(0.0, 2, 1.0, 10.0)
    assert (c == 0.0).all() and K == 1.0


# ============================================================ coefficients
@pytest.mark.parametrize("integral", [False, True])
def test_coefficients_are_the_documented_quantities(integral):
    order, wb, wh = 2, 1e-2, 1e2
    for a in (-0.7, 0.4, 1.0):
        d = O.coefficients("q", a, order, wb, wh, integral=integral)
        p, c, K = O.residues(a, order, wb, wh)
        assert set(d) == {f"q{t}{j}" for t in "pc" for j in range(5)} | {"qg", "qh"}
        assert [d[f"qp{j}"] for j in range(5)] == p.tolist()
        if integral:
            assert [d[f"qc{j}"] for j in range(5)] == (-c / p).tolist()
            assert d["qg"] == wb ** a and d["qh"] == np.sum(-c / p)
        else:
            assert [d[f"qc{j}"] for j in range(5)] == c.tolist()
            assert d["qg"] == K and d["qh"] == wb ** a
            # h = K + sum c_k = the product at s = 0, wb^alpha (docstring), to rounding
            assert abs(K + c.sum() - wb ** a) <= 1e-12 * (K + np.abs(c).sum())


@pytest.mark.parametrize("alpha", [-0.6, 0.35, 0.9])
def test_coefficients_realise_the_product(alpha):
    """The lag form (``g + sum c_k p_k/(s + p_k)``) and the integral form (``g/s + sum
    c_k p_k/(s + p_k)``, since h = sum c_k: ``g/s + h - sum c_k s/(s + p_k)``) against
    the closed-form product (scipy.signal.freqs_zpk), and ``1/s`` times it."""
    order, wb, wh = 3, 1e-3, 1e3
    w = np.logspace(-4, 4, 81)
    s = 1j * w[:, None]
    G = _product(alpha, order, wb, wh, w)
    d = O.coefficients("x", alpha, order, wb, wh)
    p = np.array([d[f"xp{j}"] for j in range(7)])
    c = np.array([d[f"xc{j}"] for j in range(7)])
    lag = d["xg"] + (c * p / (s + p)).sum(axis=1)
    dev = d["xh"] - (c * s / (s + p)).sum(axis=1)
    assert np.max(np.abs(lag - G) / np.abs(G)) <= 1e-9 and np.max(np.abs(dev - G) / np.abs(G)) <= 1e-9
    di = O.coefficients("i", alpha, order, wb, wh, integral=True)
    ci = np.array([di[f"ic{j}"] for j in range(7)])
    integ = di["ig"] / s[:, 0] + di["ih"] - (ci * s / (s + p)).sum(axis=1)
    if alpha >= 0:          # the integral form is documented for alpha >= 0 (the FOPID's I^lam)
        assert np.max(np.abs(integ - G / (1j * w)) / np.abs(G / w)) <= 1e-9
    # per candidate, (P,) arrays like alpha
    da = O.coefficients("x", np.array([alpha, 0.0]), order, wb, wh, integral=True)
    assert da["xg"].shape == (2,) and da["xh"][1] == 0.0 and da["xg"][1] == 1.0
    assert da["xc3"][0] == di["ic3"] and da["xh"][0] == di["ih"]


# ============================================================ check_band
def test_check_band_refusals():
    for order in (1, 15, 5, np.int64(7)):
        assert O.check_band(order, 1e-3, 1e3) is None
    assert O.MAX_ORDER == 15
    for bad in (0, 16, -1, True, 2.0, "3", None):
        with pytest.raises(ConfigError) as e:
            O.check_band(bad, 1e-3, 1e3)
        assert e.value.field == "order"
        assert e.value.detail == f"must be a whole number from 1 to 15 (2 order + 1 sections), got {bad!r}"
    for wb, wh, shown in ((10.0, 1.0, "wb = 10, wh = 1"), (2.5e-3, 2.5e-3, "wb = 0.0025, wh = 0.0025"),
                          (1e5, 1e-4, "wb = 100000, wh = 0.0001")):
        with pytest.raises(ConfigError) as e:
            O.check_band(3, wb, wh)
        assert e.value.field == "wb" and e.value.detail == f"the band needs wb < wh, got {shown} rad/s"
    assert O.check_band(1, 0.999, 1.0) is None


# ============================================================ the equations, traced
def run(comp, p_vals, x_vals, u_vals, only=None):
    """Trace ``comp`` on leaves; return (derivatives, outputs, decay rates) as numbers
    (``only``: just these derivatives, no outputs); tests/traced.py."""
    t = traced(comp, p_vals, x_vals, u_vals, "ctrl")
    if only is not None:
        return t.derivatives(only)
    return t.derivatives(), t.outputs(), t.rates()


def oustaloup_params(prefix, order, start):
    """Distinct dyadic coefficients (poles in quarters, weights in sixteenths, g and h in
    32nds and 64ths): products and sums of a few are exact in binary."""
    n = 2 * order + 1
    p = {f"{prefix}p{j}": (start + j) / 4.0 for j in range(n)}
    p.update({f"{prefix}c{j}": (start + 2 * j + 1) / 16.0 for j in range(n)})
    p[f"{prefix}g"], p[f"{prefix}h"] = (start + 3) / 32.0, (start + 5) / 64.0
    return p


def states(prefix, order, start):
    """Distinct dyadic state values of alternating sign."""
    return {f"{prefix}{j}": (-1) ** j * (start + j) / 32.0 for j in range(2 * order + 1)}


U = {"ace": 0.375, "dace": -1.25}


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("mode", [DerivativeMode.FILTERED, DerivativeMode.EXACT])
def test_fopid_equations(order, mode):
    """FOPID (module docstring, ``chain``'s notes): ``int' = ACE``; I^lam ACE =
    ``ig int + ih ACE + sum ic_k i_k`` with ``i_k' = -ip_k i_k - dACE``; filtered:
    ``dflt' = -N dflt + N dACE``, D^mu = ``dh dflt + sum dc_k d_k``, ``d_k' = -dp_k d_k -
    dflt'``; exact: D^mu = ``dg dACE + sum dc_k d_k``, ``d_k' = -dp_k d_k + dp_k dACE``;
    ``uc = -(KP ACE + KI I^lam + KD D^mu)``."""
    n = 2 * order + 1
    P = {"KP": 0.75, "KI": 1.5, "KD": 0.625, "N": 8.0}
    P.update(oustaloup_params("i", order, 1))
    P.update(oustaloup_params("d", order, 3))
    X = {"int": -0.8125, **states("i", order, 2), **states("d", order, 5)}
    if mode is DerivativeMode.FILTERED:
        X["dflt"] = 0.4375
    dx, y, rates = run(FOPID(order=order, derivative=mode), P, X, U)
    ace, dace = U["ace"], U["dace"]
    want = {"int": ace}
    vi = P["ig"] * X["int"] + P["ih"] * ace
    for j in range(n):
        want[f"i{j}"] = -P[f"ip{j}"] * X[f"i{j}"] - dace
        vi += P[f"ic{j}"] * X[f"i{j}"]
        assert rates[f"i{j}"] == P[f"ip{j}"] and rates[f"d{j}"] == P[f"dp{j}"]
    if mode is DerivativeMode.FILTERED:
        want["dflt"] = -P["N"] * X["dflt"] + P["N"] * dace
        assert rates["dflt"] == P["N"]
        de = P["dh"] * X["dflt"]
        for j in range(n):
            want[f"d{j}"] = -P[f"dp{j}"] * X[f"d{j}"] - want["dflt"]
            de += P[f"dc{j}"] * X[f"d{j}"]
    else:
        de = P["dg"] * dace
        for j in range(n):
            want[f"d{j}"] = -P[f"dp{j}"] * X[f"d{j}"] + P[f"dp{j}"] * dace
            de += P[f"dc{j}"] * X[f"d{j}"]
    assert dx == want
    assert y == {"uc": -(P["KP"] * ace + P["KI"] * vi + P["KD"] * de)}


@pytest.mark.parametrize("mode", [DerivativeMode.FILTERED, DerivativeMode.EXACT])
def test_tid_equations(mode):
    """TID: ``int' = ACE``; the tilt term ``th ACE + sum tc_k t_k`` with ``t_k' = -tp_k t_k
    - dACE``; ``dflt' = -N dflt + N dACE`` (filtered: the derivative term is ``dflt``; exact:
    dACE); ``uc = -(KT tilt + KI int + KD derivative)``."""
    order = 2
    P = {"KT": 0.875, "KI": 1.25, "KD": 0.375, "N": 16.0, **oustaloup_params("t", order, 2)}
    X = {"int": 0.5625, **states("t", order, 3)}
    if mode is DerivativeMode.FILTERED:
        X["dflt"] = -0.3125
    dx, y, rates = run(TID(order=order, derivative=mode), P, X, U)
    ace, dace = U["ace"], U["dace"]
    want = {"int": ace}
    vt = P["th"] * ace
    for j in range(5):
        want[f"t{j}"] = -P[f"tp{j}"] * X[f"t{j}"] - dace
        vt += P[f"tc{j}"] * X[f"t{j}"]
        assert rates[f"t{j}"] == P[f"tp{j}"]
    if mode is DerivativeMode.FILTERED:
        want["dflt"] = -P["N"] * X["dflt"] + P["N"] * dace
        assert rates["dflt"] == P["N"]
        de = X["dflt"]
    else:
        de = dace
    assert dx == want
    assert y == {"uc": -(P["KT"] * vt + P["KI"] * X["int"] + P["KD"] * de)}


def test_pidn_equations():
    """PIDN: ``int' = ACE``, ``dflt' = -N dflt + N dACE``, ``uc = -(KP ACE + KI int + KD dflt)``."""
    P = {"KP": 0.75, "KI": 0.5, "KD": 1.125, "N": 32.0}
    X = {"int": -0.25, "dflt": 0.1875}
    dx, y, rates = run(PIDN(), P, X, U)
    assert dx == {"int": U["ace"], "dflt": -32.0 * 0.1875 + 32.0 * U["dace"]} and rates == {"dflt": 32.0}
    assert y == {"uc": -(0.75 * U["ace"] + 0.5 * -0.25 + 1.125 * 0.1875)}


def test_fpid3_equations(monkeypatch):
    """FPID3 on its FLC output y (module docstring): ``int' = y``, ``yf' = -N yf + N y``,
    ``uc = -(KP y + KI int + KD N (y - yf))``.  The FLC is the FPID's (its own module and
    tests): here it is replaced by a leaf, so that only FPID3's output stage is traced."""
    monkeypatch.setattr(FPID3, "_flc_output", lambda self, p, x, u, dx: u.flc)
    P = {"KP": 1.25, "KI": 0.625, "KD": 0.375, "N": 4.0}
    X = {"int": 0.875, "yf": -0.0625}
    dx, y, rates = run(FPID3(), P, X, {**U, "flc": 0.4375})
    yv = 0.4375
    assert dx == {"int": yv, "yf": -4.0 * -0.0625 + 4.0 * yv} and rates == {"yf": 4.0}
    assert y == {"uc": -(1.25 * yv + 0.625 * 0.875 + 0.375 * (4.0 * (yv - -0.0625)))}


# ============================================================ the derived coefficients
def _realised(d, prefix, n, w, integral=False):
    s = 1j * w[:, None]
    p = np.array([d[f"{prefix}p{j}"] for j in range(n)])
    c = np.array([d[f"{prefix}c{j}"] for j in range(n)])
    if integral:
        return d[f"{prefix}g"] / s[:, 0] + d[f"{prefix}h"] - (c * s / (s + p)).sum(axis=1)
    return d[f"{prefix}h"] - (c * s / (s + p)).sum(axis=1)


def _product(alpha, order, wb, wh, w):
    zc, pc, Kc = closed_form(alpha, order, wb, wh)
    z, p = np.array([float(v) for v in zc]), np.array([float(v) for v in pc])
    return scipy.signal.freqs_zpk(-z, -p, float(Kc), worN=w)[1]


def test_fopid_derived_realises_its_documented_orders():
    """I^lam = s^-1 s^(1 - lam) (integral form) and s^(mu - 1) (deviation form), each the
    Oustaloup product of that order over the options' band, per candidate."""
    order, wb, wh = 3, 1e-2, 1e2
    lam, mu = np.array([0.25, 0.75]), np.array([0.5, 0.125])
    d = FOPID(order=order, wb=wb, wh=wh).derived(SimpleNamespace(lam=lam, mu=mu, wb=wb, wh=wh, N=100.0))
    assert set(d) == ({f"{q}{t}{j}" for q in "id" for t in "pc" for j in range(7)}
                      | {"ig", "ih", "dg", "dh"})
    w = np.logspace(-3, 3, 61)
    for i in range(2):
        di = {k: v[i] for k, v in d.items()}
        G = _product(1.0 - lam[i], order, wb, wh, w) / (1j * w)
        got = _realised(di, "i", 7, w, integral=True)
        assert np.max(np.abs(got - G) / np.abs(G)) <= 1e-9
        G = _product(mu[i] - 1.0, order, wb, wh, w)
        got = _realised(di, "d", 7, w)
        assert np.max(np.abs(got - G) / np.abs(G)) <= 1e-9
        assert di["dg"] == wh ** (mu[i] - 1.0) and di["ig"] == wb ** (1.0 - lam[i])


def test_tid_derived_realises_the_tilt():
    order, wb, wh = 2, 1e-3, 1e3
    n = np.array([2.0, 3.0, 8.0])
    d = TID(order=order).derived(SimpleNamespace(n=n, wb=wb, wh=wh, N=100.0))
    assert set(d) == {f"t{t}{j}" for t in "pc" for j in range(5)} | {"tg", "th"}
    w = np.logspace(-4, 4, 81)
    for i, ni in enumerate(n):
        G = _product(-1.0 / ni, order, wb, wh, w)
        got = _realised({k: v[i] for k, v in d.items()}, "t", 5, w)
        assert np.max(np.abs(got - G) / np.abs(G)) <= 1e-9
        assert d["tg"][i] == wh ** (-1.0 / ni)


def test_fpid3_filtered_derivative_of_ace(monkeypatch):
    """With ``derivative = "filtered"`` the FLC's e2 input is the FPID's filter on ACE,
    ``dfilt' = N (ACE - dfilt)`` (fpid.py's ``derivative``), written by the real FLC stage
    from FPID3's states and derivatives: only that derivative is evaluated (the FLC output
    itself is the FPID's mamdani graph, tested with the FPID)."""
    P = {"K1": 0.5, "K2": 0.25, "KP": 1.0, "KI": 1.0, "KD": 0.5, "N": 8.0}
    P.update({f"{a}_{v}": 0.5 for a in ("a", "iw0", "iw1") for v in ("e1", "e2", "y")})
    X = {"int": 0.25, "yf": 0.125, "dfilt": -0.375}
    dfilt = run(FPID3(derivative=DerivativeMode.FILTERED), P, X, U, only=["dfilt"])
    assert dfilt == {"dfilt": 8.0 * (U["ace"] - -0.375)}


def test_chain_with_an_integral_and_no_derivative():
    """``chain`` without ``dv`` and with ``integral`` (its notes): the lags ``w_k' = -p_k w_k
    + p_k v`` and the output ``g * integral + sum c_k w_k`` (the integral replaces v in the
    direct term)."""
    order = 1
    P = oustaloup_params("q", order, 1)
    leaf = lambda kind, k: E.Expr(kind, (), k)  # noqa: E731
    p = {k: leaf("coef", k) for k in P}
    X = states("q", order, 2)
    x = {k: leaf("state", k) for k in X}
    v, integ = leaf("signal", "v"), leaf("state", "int")
    env = {id(p[k]): P[k] for k in P}
    env.update({id(x[k]): X[k] for k in X})
    env.update({id(v): 0.625, id(integ): -1.5})
    dx = SimpleNamespace()
    out = O.chain("q", order, p, x, dx, v, integral=integ)
    decays = {id(getattr(dx, k)): X[k] for k in X}
    want = P["qg"] * -1.5
    for j in range(3):
        assert evaluate(getattr(dx, f"q{j}"), env, decays) == -P[f"qp{j}"] * X[f"q{j}"] + P[f"qp{j}"] * 0.625
        want += P[f"qc{j}"] * X[f"q{j}"]
    assert evaluate(out, env, decays) == want
    # without the integral: g v in the direct term (the FOPID's exact-derivative s^(mu - 1))
    out = O.chain("q", order, p, x, SimpleNamespace(), v)
    want = P["qg"] * 0.625 + sum(P[f"qc{j}"] * X[f"q{j}"] for j in range(3))
    assert evaluate(out, env, decays) == want
