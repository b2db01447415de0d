"""Integral controller (spec section 2): ``u = -KI * int(ACE) dt``."""

from __future__ import annotations

from .derivative import ACE_INTEGRAL
from ..base import Controller, Param, ParamKind

__all__ = ["I"]


class I(Controller):  # noqa: E742 - the controller's name
    """Integral AGC."""

    kind_name = "i"
    KI = Param(0.3, "1/s", "integral gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    states = (ACE_INTEGRAL,)

    def equations(self, p, x, u, dx, y):
        dx.int = u.ace
        y.uc = -p.KI * x.int
