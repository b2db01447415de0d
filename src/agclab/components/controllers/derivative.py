"""The derivative of ACE that PID-type controllers use: filtered or exact.

``FILTERED``: ``D[ACE] = N s/(s + N) ACE``, realised as ``D = N (ACE - x_f)`` with the
filter state ``dx_f/dt = D`` (one extra state, ``dfilt``).  ``EXACT``: ``dACE/dt`` from
the state derivative (it does not depend on the control signal).
"""

from __future__ import annotations

from enum import Enum

from ..base import State

__all__ = ["DerivativeMode", "FILTER_STATE", "derivative", "ACE_INTEGRAL", "FILTERED_DERIVATIVE"]


class DerivativeMode(Enum):
    """How a derivative of ACE is formed (an option of the PID-type controllers)."""

    FILTERED = "filtered"  #: N s / (s + N), one extra state
    EXACT = "exact"        #: taken exactly from the state derivative

#: The state of the derivative filter.
FILTER_STATE = State("dfilt", "derivative filter state", "pu")

#: The integral of ACE, the integral action of the PID family (I, PI, PID, PIDN, FOPID, TID).
ACE_INTEGRAL = State("int", "integral of ACE", "pu s")

#: The filtered derivative itself as the state (``dflt' = -N dflt + N dACE/dt``, a decay
#: the kernel can take exactly): PIDN, and FOPID and TID in filtered mode.
FILTERED_DERIVATIVE = State("dflt", "the filtered derivative N s/(s + N) ACE", "pu/s")


def derivative(mode: DerivativeMode, p, x, u, dx):
    """D[ACE] as an expression (writes the filter state's derivative when filtered)."""
    if mode is DerivativeMode.FILTERED:
        de = p.N * (u.ace - x.dfilt)
        dx.dfilt = de
        return de
    return u.dace
