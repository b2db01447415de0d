"""The derivative of ACE that PID-type controllers use: filtered or exact.

``FILTERED``: ``D[ACE] = N s/(s + N) ACE``, realised as ``D = N (ACE - x_f)`` with the
filter state ``dx_f/dt = D`` (one extra state, ``dfilt``).  ``EXACT``: ``dACE/dt`` from
the state derivative (it does not depend on the control signal).
"""

from __future__ import annotations

from enum import Enum

from ..base import State

__all__ = ["DerivativeMode", "FILTER_STATE", "derivative"]


class DerivativeMode(Enum):
    """How a derivative of ACE is formed (an option of the PID-type controllers)."""

    FILTERED = "filtered"  #: N s / (s + N), one extra state
    EXACT = "exact"        #: taken exactly from the state derivative

#: The state of the derivative filter.
FILTER_STATE = State("dfilt", "derivative filter state", "pu")


def derivative(mode: DerivativeMode, p, x, u, dx):
    """D[ACE] as an expression (writes the filter state's derivative when filtered)."""
    if mode is DerivativeMode.FILTERED:
        de = p.N * (u.ace - x.dfilt)
        dx.dfilt = de
        return de
    return u.dace
