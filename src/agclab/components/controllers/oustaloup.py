r"""Oustaloup's recursive approximation of a fractional operator ``s^alpha``, as states.

Oustaloup, Levron, Mathieu and Nanot, "Frequency-band complex noninteger differentiator:
characterization and synthesis", IEEE Trans. Circuits Syst. I 47(1), 25-39, 2000
(the form of Monje, Chen, Vinagre, Xue and Feliu, *Fractional-order Systems and Controls*,
Springer 2010, section 12.3.1).  Over the band [wb, wh] rad/s, with order ``N``:

.. math::

    s^\alpha \approx K \prod_{k=-N}^{N} \frac{s + z_k}{s + p_k}, \quad
    z_k = w_b \left(\frac{w_h}{w_b}\right)^{\frac{k + N + (1 - \alpha)/2}{2N + 1}}, \quad
    p_k = w_b \left(\frac{w_h}{w_b}\right)^{\frac{k + N + (1 + \alpha)/2}{2N + 1}}, \quad
    K = w_h^\alpha

for -1 <= alpha <= 1: 2N + 1 first-order sections whose zeros and poles interlace on a
geometric grid of ratio ``(wh/wb)^(1/(2N+1))``.  At alpha = 0 every zero equals its pole
and K = 1, so the product is the identity exactly (the same floating-point numbers).

Realisation: the partial fractions (Foster form), one state per pole.  With the residues
``r_k`` of the product,

.. math::

    s^\alpha \approx K + \sum_k \frac{r_k}{s + p_k}
    = K + \sum_k c_k\, w_k, \qquad \dot w_k = -p_k w_k + p_k v, \qquad c_k = r_k / p_k

so ``w_k`` is the input ``v`` through the unit-gain lag ``p_k/(s + p_k)`` (each state stays
of the size of the input).  For alpha < 0 (an integrator-like factor: the tilt term, the
FOPID's ``s^(mu - 1)``) the zeros and poles interlace with a pole first, so every ``c_k``
is positive and the sum has no cancellation.  For alpha > 0 the same sum would be a
small difference of large terms at low frequency (``K = wh^alpha``, the output ``wb^alpha``
at DC), so the FOPID's ``s^(1 - lambda)`` is never realised alone: it is realised with the
integrator in front of it,

.. math::

    \frac{1}{s}\, s^\alpha \approx \frac{w_b^\alpha}{s} + \sum_k d_k\, w_k, \qquad
    d_k = -\frac{r_k}{p_k^2} > 0

(``1/s r/(s + p) = (r/p)(1/s - 1/(s + p))``, and ``K + sum r_k/p_k = wb^alpha`` is the
product at s = 0), again a sum of positive terms: the integral ``int`` of the input times
``wb^alpha`` plus the lags.  The residues are computed as products of
``expm1((j - k - alpha) ln(wh/wb)/(2N + 1))`` factors, accurate to rounding even where a
zero nearly cancels a pole.  At alpha = 0 every residue is exactly 0 and ``K = wb^0 = 1``,
so the operator is the identity to the bit: the FOPID with lambda = 1 is the PI.

Why parallel and not a cascade of sections: each state's derivative is written
``decay(p_k, p_k v)``, and the kernel integrates a pole beyond RK4's stability limit
(``p_k h > 2.5``; at dt = 0.01 the poles above 250 rad/s) by exponential time differencing
(:func:`agclab.components.decay`), whose error is second order in its coupling with the
other states.  In the parallel form every fast state is driven by the same smooth plant
signal (ACE, dACE/dt), not by another fast state, and no output is a difference of a fast
state and its input (as ``p_k (v - w_k)`` of a differentiated cascade would be); that
keeps the error of the stiff sections near the single-lag error measured in
tests/test_decay.py.

The coefficients depend on alpha, which is a per-candidate quantity when it is tuned:
:func:`coefficients` computes them in numpy (in a component's ``derived``), so the kernel
stays branch-free.
"""

from __future__ import annotations

import math

import numpy as np

from .. import expr as E
from ..base import Option, Param, ParamKind, State
from .derivative import DerivativeMode

__all__ = ["zeros_poles_gain", "residues", "coefficients", "chain_states", "chain", "check_band",
           "band_options", "MAX_ORDER"]


# The C library's pow, log and expm1, elementwise: numpy's float64 loops of these are the C
# library's on most CPUs but SVML approximations on AVX-512 ones (NumPy allows them up to 4
# ulp), and these coefficients feed results pinned to 1e-12 (tests/golden) and printed in
# tables: with numpy's own loops a FOPID's ITAE moved by 1.4e-12 between two machines.
# About 45 calls per candidate and operator.
_pow = np.frompyfunc(math.pow, 2, 1)
_expm1 = np.frompyfunc(math.expm1, 1, 1)
_log = np.frompyfunc(math.log, 1, 1)


def _libm(f, *args):
    out = f(*args)
    return np.asarray(out, dtype=float) if isinstance(out, np.ndarray) else np.float64(out)


def zeros_poles_gain(alpha, order: int = 5, wb: float = 1e-3, wh: float = 1e3):
    """Zeros ``z_k``, poles ``p_k`` (rad/s, the roots are ``-z_k``, ``-p_k``) and gain K.

    Parameters
    ----------
    alpha : float or array (P,)
        The fractional order, in [-1, 1].
    order : int
        N (2N + 1 sections).
    wb, wh : float
        The band, rad/s (0 < wb < wh).

    Returns
    -------
    z, p : arrays (2N + 1,) or (2N + 1, P), ascending
    K : float or array (P,)
    """
    a = np.asarray(alpha, dtype=float)
    n = 2 * order + 1
    k = np.arange(-order, order + 1, dtype=float).reshape((n,) + (1,) * a.ndim)
    r = wh / wb
    z = wb * _libm(_pow, r, (k + order + 0.5 * (1.0 - a)) / n)
    p = wb * _libm(_pow, r, (k + order + 0.5 * (1.0 + a)) / n)
    K = _libm(_pow, wh, a)
    return z, p, K


def residues(alpha, order: int = 5, wb: float = 1e-3, wh: float = 1e3):
    """Poles ``p_k`` and ``c_k = r_k / p_k`` (``r_k`` the residues) of the approximation, and K.

    ``s^alpha ~ K + sum_k r_k / (s + p_k)``; arrays (2N + 1,) or (2N + 1, P) like
    :func:`zeros_poles_gain`.  ``r_k / p_k = K prod_j expm1((j - k - alpha) L) /
    prod_{j != k} expm1((j - k) L)`` with ``L = ln(wh/wb)/(2N + 1)``: the ratios of the
    zeros and poles to ``p_k`` minus one, without cancellation.
    """
    a = np.asarray(alpha, dtype=float)
    n = 2 * order + 1
    _, p, K = zeros_poles_gain(a, order, wb, wh)
    L = _libm(_log, wh / wb) / n
    # expm1((j - k - alpha) L) depends on j - k only: 4N + 1 rows, not (2N + 1)^2
    em = {d: _libm(_expm1, (d - a) * L) for d in range(1 - n, n)}   # (z_j - p_k) / p_k
    ep = {d: _libm(_expm1, d * L) for d in range(1 - n, n) if d}    # (p_j - p_k) / p_k
    c = []
    for k in range(n):
        num = np.ones_like(a)
        den = 1.0
        for j in range(n):
            num = num * em[j - k]
            if j != k:
                den *= ep[j - k]
        c.append(K * num / den)
    return p, np.array(c), K


def coefficients(prefix: str, alpha, order: int, wb: float, wh: float, integral: bool = False) -> dict:
    """The derived coefficients of one operator (for a component's ``derived``).

    Parameters
    ----------
    prefix : str
        Names the operator's coefficients and states (``"i"``, ``"d"``, ``"t"``).
    alpha : float or array (P,)
        The fractional order per candidate, in [-1, 1].
    order : int
        Oustaloup order N (2N + 1 poles).
    wb, wh : float
        The band, rad/s.
    integral : bool
        Coefficients of ``s^-1 s^alpha`` (alpha >= 0: the FOPID's ``I^lambda``)
        instead of ``s^alpha``.

    Returns
    -------
    dict
        ``<prefix>p<k>``: the poles (rad/s); ``<prefix>c<k>``: the weights of the lags
        (``r_k/p_k`` for ``s^alpha``; ``-r_k/p_k^2`` with ``integral``);
        ``<prefix>g``: the direct term of the lag form (K on the input; ``wb^alpha`` on
        the input's integral with ``integral``); ``<prefix>h``: the input's weight in the
        deviation form (``K + sum c_k = wb^alpha``; ``sum c_k`` with ``integral``).
        Each a float or an array (P,) like ``alpha``.
    """
    a = np.asarray(alpha, dtype=float)
    p, c, K = residues(a, order, wb, wh)
    if integral:
        c = -c / p
    out = {}
    for j in range(2 * order + 1):
        out[f"{prefix}p{j}"] = p[j]
        out[f"{prefix}c{j}"] = c[j]
    # wb^0 = wh^0 = 1.0 and every c_k = 0 exactly at alpha = 0: the identity to the bit
    out[f"{prefix}g"] = _libm(_pow, wb, a) if integral else K
    out[f"{prefix}h"] = np.sum(c, axis=0) if integral else _libm(_pow, wb, a)
    return out


def chain_states(prefix: str, order: int, what: str, deviation: bool = True) -> tuple[State, ...]:
    """The 2N + 1 states ``<prefix>0 ..`` of one operator (ascending poles)."""
    form = "minus the input" if deviation else ""
    return tuple(State(f"{prefix}{j}", f"Oustaloup term {j} of {what}: the input through "
                       f"p_{j}/(s + p_{j}) {form}".rstrip(), "pu") for j in range(2 * order + 1))


def chain(prefix: str, order: int, p, x, dx, v, dv=None, integral=None):
    """The operator applied to ``v`` (an expression); writes its states' derivatives.

    Parameters
    ----------
    prefix, order
        As given to :func:`coefficients` and :func:`chain_states`.
    p, x, dx
        The component's parameters (holding the coefficients), states and state
        derivatives, as passed to ``equations``.
    v : Expr
        The operator's input (pu).
    dv : Expr, optional
        Its exact time derivative (pu/s); selects the deviation form.
    integral : Expr, optional
        The integral of ``v`` (pu s, a state), for ``coefficients(..., integral=True)``.

    Returns
    -------
    Expr
        The operator's output.

    Notes
    -----
    ``dv``: the exact time derivative of ``v``, when there is one.  Then each state is
    the deviation ``e_k = w_k - v`` of its lag from the input, ``e_k' = -p_k e_k - dv``,
    and the output is ``h v + sum c_k e_k``: a fast state is then driven by ``dv`` and is
    only of the size ``dv/p_k``, so the exponential integrator's coupling error on it is
    ``p_k`` times smaller than on the lag itself (measured 10x smaller objective errors on
    the seed plant).  Without ``dv``: the lags ``w_k' = -p_k w_k + p_k v`` and the output
    ``g v + sum c_k w_k``.  ``integral``: the integral of ``v`` (an expression: a state),
    for an operator built with ``coefficients(..., integral=True)``; its term is
    ``g * integral``.  ``p`` must hold :func:`coefficients` under the same ``prefix``.
    """
    if dv is None:
        out = p[f"{prefix}g"] * (v if integral is None else integral)
    elif integral is None:
        out = p[f"{prefix}h"] * v
    else:
        out = p[f"{prefix}g"] * integral + p[f"{prefix}h"] * v
    for j in range(2 * order + 1):
        name = f"{prefix}{j}"
        pk = p[f"{prefix}p{j}"]
        setattr(dx, name, E.decay(pk, pk * v) if dv is None else E.decay(pk, -dv))
        out = out + p[f"{prefix}c{j}"] * x[name]
    return out


#: the largest order accepted (2 * 15 + 1 = 31 sections per operator)
MAX_ORDER = 15


def band_options(sections: str, derivative: str) -> tuple[Param, Param, Param, Option, Option]:
    """The options every Oustaloup-approximated controller declares, in this order.

    ``N`` (rad/s, default 100: the derivative filter N s/(s + N)), the band ``wb``, ``wh``
    (rad/s, default 1e-3 and 1e3), the ``order`` (default 5) and the ``derivative`` mode
    (default filtered).  A controller unpacks them into its class body, so that the band and
    its defaults are declared once for the FOPID and the TID (and a user's fractional
    controller)::

        N, wb, wh, order, derivative = oustaloup.band_options(
            " per fractional factor", "filtered N s/(s + N) or exact dACE/dt")

    and checks them with :func:`check_band` in its ``validate``.

    Parameters
    ----------
    sections : str
        What follows "2N + 1 first-order sections" in the ``order`` option's description.
    derivative : str
        The ``derivative`` option's description (what the fractional factors act on).
    """
    return (Param(100.0, "rad/s", "derivative filter bandwidth (filtered mode)", ParamKind.OPTION,
                  low=0.0, low_open=True),
            Param(1e-3, "rad/s", "lower edge of the Oustaloup band", ParamKind.OPTION, low=0.0, low_open=True),
            Param(1e3, "rad/s", "upper edge of the Oustaloup band", ParamKind.OPTION, low=0.0, low_open=True),
            Option(5, f"Oustaloup order N (2N + 1 first-order sections{sections})", kind=int),
            Option(DerivativeMode.FILTERED, derivative, choices=DerivativeMode))


def check_band(order, wb: float, wh: float) -> None:
    """:class:`~agclab.errors.ConfigError` unless 1 <= order <= MAX_ORDER and 0 < wb < wh."""
    from ...errors import ConfigError

    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= order <= MAX_ORDER:
        raise ConfigError(f"must be a whole number from 1 to {MAX_ORDER} (2 order + 1 sections), "
                          f"got {order!r}", field="order")
    if not wb < wh:
        raise ConfigError(f"the band needs wb < wh, got wb = {wb:g}, wh = {wh:g} rad/s", field="wb")
