"""Battery energy storage (BESS) in the first-order form of the LFC literature.

.. math::  T \\dot x = -x - K e, \\qquad P = \\mathrm{clip}(x, -P_{max}, P_{max})

Aditya and Das modelled a battery in each area of an interconnected reheat system, its
converter set by a control signal of the area (S. K. Aditya and D. Das, "Battery energy
storage for load frequency control of an interconnected power system", Electric Power
Systems Research 58(3), 2001, 179-186); the reduced form later multi-area studies use is
one lag K/(1 + sT) from that signal to the power: df (the default) or ACE (``input``).
Parameters, bounds and tests: docs/catalogue.md, "Energy storage".
"""

from __future__ import annotations

from .common import FirstOrderStorage

__all__ = ["BESS"]


class BESS(FirstOrderStorage):
    """Battery energy storage: one lag from df (or ACE) to the power it injects."""

    kind_name = "bess"
