"""Fractional-order PID controller (Podlubny's PI^lambda D^mu).

.. math::

    u = -\\left(K_P\\,ACE + K_I\\, I^{\\lambda} ACE + K_D\\, D^{\\mu} ACE\\right), \\qquad
    I^{\\lambda} = s^{-1}\\, s^{1-\\lambda}, \\qquad
    D^{\\mu} = s^{\\mu - 1}\\, \\frac{N s}{s + N}

Podlubny, "Fractional-order systems and PI^lambda D^mu controllers", IEEE Trans. Autom.
Control 44(1), 208-214, 1999; in load-frequency control e.g. Sondhi and Hote,
"Fractional order PID controller for load frequency control", Energy Convers. Manag. 85,
343-353, 2014.  Each fractional factor ``s^alpha`` (alpha = 1 - lambda in [0, 1], alpha =
mu - 1 in [-1, 0]) is Oustaloup's recursive approximation of order N over [wb, wh]
(:mod:`agclab.components.controllers.oustaloup`; default N = 5 over [1e-3, 1e3] rad/s,
2N + 1 = 11 poles per factor), realised in partial fractions.  The integer parts are
exact: ``s^-1`` is the integrator state ``int`` (so the controller keeps a true integral
action at any lambda) and ``s`` is the exact dACE/dt, on which the second factor runs
(the operators commute, so nothing is differentiated numerically).  ``lambda = 1, KD = 0``
is the PI controller to rounding (both factors are then the identity to the bit) and
``lambda = mu = 1`` the PID with the N s/(s + N) derivative.

States per area: ``int`` (integral of ACE, pu s); ``i0 .. i{2N}``, which with ``int``
make ``s^-1 s^(1 - lambda)`` ACE (each the lag ``p_k/(s + p_k)`` of ACE minus ACE, driven
by the exact dACE/dt, see :func:`~agclab.components.controllers.oustaloup.chain`); with
the filtered derivative (default) ``dflt``, the filtered derivative ``N s/(s + N)`` ACE
(``dflt' = -N dflt + N dACE/dt``), and ``d0 .. d{2N}``, which make ``s^(mu - 1)`` of it
(driven by its exact derivative ``dflt'``).  With ``derivative = "exact"``: no ``dflt``,
and ``s^(mu - 1)`` acts on dACE/dt through its lags ``d0 .. d{2N}``.

Parameters per area, in the decision vector's order: KP, KI, KD (default bounds [0, 2]),
lambda ``lam`` and ``mu`` (default bounds [0, 1]).  Options: ``order``, ``wb``, ``wh``,
``N`` (rad/s, default 100), ``derivative``.
"""

from __future__ import annotations

from .derivative import ACE_INTEGRAL, FILTERED_DERIVATIVE, DerivativeMode
from .. import expr as E
from ..base import Controller, Param, ParamKind
from . import oustaloup as O

__all__ = ["FOPID"]

#: Why ``lam`` and ``mu`` are refused outside [0, 1] (quoted in the refusal).
_WHY = ("the range where agclab's Oustaloup approximation of {op} is documented to hold, "
        "alpha = {alpha} in {rng} (docs/catalogue.md)")


class FOPID(Controller):
    """PI^lambda D^mu with Oustaloup-approximated fractional factors.

    ``u = -(KP ACE + KI s^-1 s^(1 - lam) ACE + KD s^(mu - 1) N s/(s + N) ACE)``, each
    fractional factor Oustaloup's approximation (module docstring).

    Parameters
    ----------
    KP : float, pu/pu
        Proportional gain; tuned, default bounds [0, 2].
    KI : float, 1/s^lam
        Gain of the fractional integral ``I^lam``; tuned, [0, 2].
    KD : float, s^mu
        Gain of the fractional derivative ``D^mu``; tuned, [0, 2].
    lam, mu : float, dimensionless
        Orders of the integral and the derivative; tuned, [0, 1] (valid [0, 1]).
    N : float, rad/s
        Bandwidth of the derivative filter ``N s/(s + N)`` (option, default 100).
    wb, wh : float, rad/s
        The Oustaloup band (options, default 1e-3 and 1e3; 0 < wb < wh).
    order : int
        Oustaloup order (option, default 5: 2 order + 1 = 11 poles per factor; 1 to 15).
    derivative : DerivativeMode
        ``filtered`` (default) or ``exact`` (``s^(mu - 1)`` on dACE/dt, no filter).

    Notes
    -----
    States per area: ``int`` (pu s), ``i0 .. i{2 order}``, ``dflt`` (pu/s, filtered mode)
    and ``d0 .. d{2 order}``.  ``lam = 1, KD = 0`` is the PI and ``lam = mu = 1`` the PID,
    to rounding.  Tested against python-control in tests/test_catalogue_controllers.py.
    """

    kind_name = "fopid"
    KP = Param(0.5, "", "proportional gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KI = Param(0.5, "1/s^lam", "integral gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KD = Param(0.1, "s^mu", "derivative gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    lam = Param(1.0, "", "integral order lambda", ParamKind.TUNABLE, bounds=(0.0, 1.0), low=0.0, high=1.0,
                why=_WHY.format(op="s^(1 - lam)", alpha="1 - lam", rng="[0, 1]"))
    mu = Param(1.0, "", "derivative order mu", ParamKind.TUNABLE, bounds=(0.0, 1.0), low=0.0, high=1.0,
               why=_WHY.format(op="s^(mu - 1)", alpha="mu - 1", rng="[-1, 0]"))
    N, wb, wh, order, derivative = O.band_options(
        " per fractional factor", "filtered N s/(s + N) ACE, or exact dACE/dt, under s^(mu - 1)")

    def validate(self):
        O.check_band(self.order, self.wb, self.wh)

    def state_list(self):
        s = (ACE_INTEGRAL, *O.chain_states("i", self.order, "s^-1 s^(1 - lam), of ACE"))
        if self.derivative is DerivativeMode.FILTERED:
            s += (FILTERED_DERIVATIVE, *O.chain_states("d", self.order, "s^(mu - 1), of the filtered derivative"))
        else:
            s += O.chain_states("d", self.order, "s^(mu - 1), of dACE/dt", deviation=False)
        return s

    def derived(self, p):
        out = O.coefficients("i", 1.0 - p.lam, self.order, p.wb, p.wh, integral=True)
        out.update(O.coefficients("d", p.mu - 1.0, self.order, p.wb, p.wh))
        return out

    def equations(self, p, x, u, dx, y):
        dx.int = u.ace
        # s^-1 s^(1 - lam) ACE = wb^(1 - lam) int + positive multiples of lags of ACE
        vi = O.chain("i", self.order, p, x, dx, u.ace, dv=u.dace, integral=x.int)
        # D^mu = s^(mu - 1) N s/(s + N): the operators commute, so the fractional factor
        # runs on the filtered derivative, whose own derivative is exact (its decay as a
        # value); nothing is differentiated numerically
        if self.derivative is DerivativeMode.FILTERED:
            dx.dflt = E.decay(p.N, p.N * u.dace)
            de = O.chain("d", self.order, p, x, dx, x.dflt, dv=dx.dflt)
        else:
            de = O.chain("d", self.order, p, x, dx, u.dace)
        y.uc = -(p.KP * u.ace + p.KI * vi + p.KD * de)
