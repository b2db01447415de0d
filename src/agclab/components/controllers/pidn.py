"""PID controller with a tunable derivative filter (PIDN).

.. math::

    u = -\\left(K_P + \\frac{K_I}{s} + K_D \\frac{N s}{s + N}\\right) ACE

The parallel PID with a first-order derivative filter (the form of MATLAB's PID Controller
block, filter coefficient N), as the load-frequency-control literature tunes it with the
filter coefficient among the decision variables (e.g. Sahu, Panda and Rout, "DE optimized
parallel 2-DOF PID controller for load frequency control of power system with governor
dead-band nonlinearity", Int. J. Electr. Power Energy Syst. 49, 19-33, 2013).
States per area: ``int`` (integral of ACE) and ``dflt``, the derivative term itself:
``dflt' = -N dflt + N dACE/dt`` with the exact dACE/dt.  At a fixed N it is the built-in
``pid`` (N s/(s + N), the same RK4 solution to rounding: the two states are a linear change
of variables of each other).  Above N h = 2.5 (N > 250 rad/s at dt = 0.01 s, outside the
default bounds) the filter is integrated by exponential time differencing, so a wide
range stays stable.

Parameters per area, in the decision vector's order: KP (pu/pu), KI (1/s), KD (s), default
bounds [0, 2], and N (rad/s), default bounds [1, 200].
"""

from __future__ import annotations

from .. import expr as E
from .derivative import ACE_INTEGRAL, FILTERED_DERIVATIVE
from ..base import Controller, Param, ParamKind

__all__ = ["PIDN"]


class PIDN(Controller):
    """PID AGC whose derivative filter bandwidth N is a decision variable.

    ``u = -(KP + KI/s + KD N s/(s + N)) ACE``.

    Parameters
    ----------
    KP : float, pu/pu
        Proportional gain; tuned, default bounds [0, 2].
    KI : float, 1/s
        Integral gain; tuned, [0, 2].
    KD : float, s
        Derivative gain; tuned, [0, 2].
    N : float, rad/s
        Derivative filter bandwidth; tuned, [1, 200] (valid N > 0).

    Notes
    -----
    States per area: ``int`` (pu s) and ``dflt`` (pu/s), the filtered derivative.  At
    N = 100 it is the built-in ``pid`` to rounding.
    """

    kind_name = "pidn"
    KP = Param(0.2, "", "proportional gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KI = Param(0.3, "1/s", "integral gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KD = Param(0.1, "s", "derivative gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    N = Param(100.0, "rad/s", "derivative filter bandwidth", ParamKind.TUNABLE, bounds=(1.0, 200.0),
              low=0.0, low_open=True)
    states = (ACE_INTEGRAL, FILTERED_DERIVATIVE)

    def equations(self, p, x, u, dx, y):
        dx.int = u.ace
        dx.dflt = E.decay(p.N, p.N * u.dace)
        y.uc = -(p.KP * u.ace + p.KI * x.int + p.KD * x.dflt)
