"""Tilt-integral-derivative controller (Lurie's TID).

.. math::

    u = -\\left(K_T\\, s^{-1/n} + \\frac{K_I}{s} + K_D \\frac{N s}{s + N}\\right) ACE

Lurie, "Three-parameter tunable tilt-integral-derivative (TID) controller", US patent
5,371,670, 1994; in load-frequency control e.g. Topno and Chanana, "Load frequency control
of a two-area multi-source power system using a tilt integral derivative controller",
J. Vib. Control 24(1), 110-125, 2018.  The tilt term ``s^(-1/n)``
(alpha = -1/n in [-1/2, -1/10] for n in [2, 10]) is Oustaloup's recursive approximation of
order N over [wb, wh], the same operator as the FOPID's
(:mod:`agclab.components.controllers.oustaloup`; default N = 5 over [1e-3, 1e3] rad/s),
applied to ACE in partial fractions: states ``t0 .. t{2N}``, each the lag
``p_k/(s + p_k)`` of ACE minus ACE, driven by the exact dACE/dt.  The integral is exact (state ``int``) and the derivative is the filtered
N s/(s + N) (state ``dflt`` = the derivative term, ``dflt' = -N dflt + N dACE/dt`` with the
exact dACE/dt; N = 100 rad/s by default) or, with ``derivative = "exact"``, dACE/dt.  With
KT = 0 it is the PID with KP = 0.

Parameters per area, in the decision vector's order: KT (pu/(pu s^(1/n))), KI (1/s), KD
(s), default bounds [0, 2], and the tilt ``n`` (default bounds [2, 10], valid > 1).
Options: ``order``, ``wb``, ``wh``, ``N``, ``derivative``.
"""

from __future__ import annotations

from .derivative import ACE_INTEGRAL, FILTERED_DERIVATIVE, DerivativeMode
from .. import expr as E
from ..base import Controller, Param, ParamKind
from . import oustaloup as O

__all__ = ["TID"]


class TID(Controller):
    """Tilt-integral-derivative AGC (tilt term by Oustaloup's approximation).

    ``u = -(KT s^(-1/n) + KI/s + KD N s/(s + N)) ACE``.

    Parameters
    ----------
    KT : float, 1/s^(1/n)
        Tilt gain; tuned, default bounds [0, 2].
    KI : float, 1/s
        Integral gain; tuned, [0, 2].
    KD : float, s
        Derivative gain; tuned, [0, 2].
    n : float, dimensionless
        The tilt: the tilt term is ``s^(-1/n)``; tuned, [2, 10] (valid n > 1).
    N : float, rad/s
        Bandwidth of the derivative filter (option, default 100).
    wb, wh, order : float, float, int
        The Oustaloup band (rad/s) and order (options; default [1e-3, 1e3], 5).
    derivative : DerivativeMode
        ``filtered`` (default) or ``exact`` dACE/dt.

    Notes
    -----
    States per area: ``int`` (pu s), ``t0 .. t{2 order}`` (pu), ``dflt`` (pu/s, filtered
    mode).  ``KT = 0`` is the PID with ``KP = 0`` to rounding.
    """

    kind_name = "tid"
    KT = Param(0.5, "1/s^(1/n)", "tilt gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KI = Param(0.5, "1/s", "integral gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KD = Param(0.1, "s", "derivative gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    n = Param(3.0, "", "tilt: the tilt term is s^(-1/n)", ParamKind.TUNABLE, bounds=(2.0, 10.0),
              low=1.0, low_open=True,
              why="the range where agclab's Oustaloup approximation of s^(-1/n) is documented to hold, "
                  "alpha = -1/n in (-1, 0) (docs/catalogue.md)")
    N, wb, wh, order, derivative = O.band_options("", "filtered N s/(s + N) or exact dACE/dt")

    def validate(self):
        O.check_band(self.order, self.wb, self.wh)

    def state_list(self):
        s = (ACE_INTEGRAL, *O.chain_states("t", self.order, "the tilt term s^(-1/n), on ACE"))
        if self.derivative is DerivativeMode.FILTERED:
            s += (FILTERED_DERIVATIVE,)
        return s

    def derived(self, p):
        return O.coefficients("t", -1.0 / p.n, self.order, p.wb, p.wh)

    def equations(self, p, x, u, dx, y):
        dx.int = u.ace
        vt = O.chain("t", self.order, p, x, dx, u.ace, dv=u.dace)
        if self.derivative is DerivativeMode.FILTERED:
            dx.dflt = E.decay(p.N, p.N * u.dace)
            de = x.dflt
        else:
            de = u.dace
        y.uc = -(p.KT * vt + p.KI * x.int + p.KD * de)
