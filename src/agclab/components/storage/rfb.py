"""Redox-flow battery (RFB), first-order form.

.. math::  T \\dot x = -x - K e, \\qquad P = \\mathrm{clip}(x, -P_{max}, P_{max})

Sasaki, Kadoya and Enomoto proposed redox-flow batteries for load-frequency control
("Study on load frequency control using redox flow batteries", IEEE Trans. Power
Systems 19(1), 2004, 660-667); Chidambaram and Paramasivam put one in each area of a
two-area reheat system beside an IPFC, as the lag K_RFB/(1 + s T_RFB) driven by the
area's frequency deviation ("Control performance standards based load-frequency
controller considering redox flow batteries coordinate with interline power flow
controller", J. Power Sources 219, 2012, 292-304; "Optimized load-frequency simulation
in restructured power system with redox flow batteries and interline power flow
controller", Int. J. Electr. Power Energy Syst. 50, 2013, 9-24; with a UPFC: "Design of
load-frequency controller using artificial bee colony algorithm for an interconnected
power system coordinated with UPFC and RFB", Int. J. Computer Applications 36(5), 2011).
Parameters, bounds and tests: docs/catalogue.md, "Energy storage".
"""

from __future__ import annotations

from .common import FirstOrderStorage

__all__ = ["RFB"]


class RFB(FirstOrderStorage):
    """Redox-flow battery: one lag K/(1 + sT) from df (or ACE) to the power it injects."""

    kind_name = "rfb"
