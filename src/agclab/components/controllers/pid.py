"""PID controller (spec section 2): ``u = -(KP ACE + KI int(ACE) dt + KD D[ACE])``.

``D`` is the filtered derivative ``N s/(s + N)`` (default, N = 100 rad/s) or the exact
one (:mod:`agclab.components.controllers.derivative`).
"""

from __future__ import annotations

from ..base import Controller, Option, Param, ParamKind
from .derivative import ACE_INTEGRAL, FILTER_STATE, DerivativeMode, derivative

__all__ = ["PID"]


class PID(Controller):
    """PID AGC with a filtered (default) or exact derivative."""

    kind_name = "pid"
    KP = Param(0.2, "", "proportional gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KI = Param(0.3, "1/s", "integral gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KD = Param(0.1, "s", "derivative gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    N = Param(100.0, "rad/s", "derivative filter bandwidth", ParamKind.OPTION, low=0.0, low_open=True)
    derivative = Option(DerivativeMode.FILTERED, "filtered N s/(s + N) or exact dACE/dt",
                        choices=DerivativeMode)

    def state_list(self):
        s = (ACE_INTEGRAL,)
        return s + ((FILTER_STATE,) if self.derivative is DerivativeMode.FILTERED else ())

    def equations(self, p, x, u, dx, y):
        dx.int = u.ace
        de = derivative(self.derivative, p, x, u, dx)
        y.uc = -(p.KP * u.ace + p.KI * x.int + p.KD * de)
