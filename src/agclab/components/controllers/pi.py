"""Proportional-integral controller (spec section 2): ``u = -(KP * ACE + KI * int(ACE) dt)``."""

from __future__ import annotations

from .derivative import ACE_INTEGRAL
from ..base import Controller, Param, ParamKind

__all__ = ["PI"]


class PI(Controller):
    """PI AGC."""

    kind_name = "pi"
    KP = Param(0.2, "", "proportional gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KI = Param(0.3, "1/s", "integral gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    states = (ACE_INTEGRAL,)

    def equations(self, p, x, u, dx, y):
        dx.int = u.ace
        y.uc = -(p.KP * u.ace + p.KI * x.int)
