"""What the first-order storage models share: gain, time constant, power limit, input.

The load-frequency-control literature models a storage device in an area (battery,
SMES, redox-flow battery, capacitor bank) by one lag from a control signal of the area
to the power it exchanges (see docs/catalogue.md, "Energy storage")::

    T dx/dt = -x - K e,        P = clip(x, -Pmax, Pmax)      (Pmax = 0: no limit)

with ``e`` the area's frequency deviation df (Hz; ``input = "df"``, the default) or its
area control error (pu; ``input = "ace"``).  ``P`` is the power the device injects into
the area's balance, pu of the area's capacity: **injection (discharge) positive**, so a
falling frequency (df < 0) or a deficit (ACE < 0) makes it discharge; ``K >= 0``.  The
limit clips the output only (the lag keeps its unlimited state, as the literature's
block diagrams draw it).
"""

from __future__ import annotations

import enum

from ..base import Option, Param, ParamKind, State, Storage
from ..expr import clip

__all__ = ["StorageInput", "FirstOrderStorage"]


class StorageInput(enum.Enum):
    """The signal a storage device acts on."""

    DF = "df"      #: the area's frequency deviation, Hz (gain K in pu/Hz)
    ACE = "ace"    #: the area's control error, pu (gain K in pu/pu)


class FirstOrderStorage(Storage):
    """``T dx/dt = -x - K e``, ``P = clip(x, -Pmax, Pmax)``; ``e = df`` or ``ACE``.

    Subclasses (BESS, SMES, RFB, CES) name the device and the literature they follow; SMES
    and CES, whose converters are faster, declare their own ``T`` (default and bounds),
    BESS and RFB keep this one.  The lag is integrated by the kernel's RK4 like every
    other lag (stable for dt / T up to 2.78): the tuning bounds T >= 0.01 s keep dt / T <= 1
    at the default dt = 0.01 s; a faster device needs ``--substeps``.  (Written with
    :func:`~agclab.components.decay` it would be stable at any step, but the seed loop
    with an RFB per area then costs 12 % more instructions per step,
    benchmarks/bench_storage.py and docs/catalogue.md.)
    """

    K = Param(0.3, "pu/Hz", "gain from the input (df: pu/Hz, ACE: pu/pu)", ParamKind.TUNABLE,
              bounds=(0.0, 1.0), low=0.0)
    T = Param(0.1, "s", "time constant of the device's converter response", ParamKind.TUNABLE,
              bounds=(0.01, 1.0), low=0.0, low_open=True)
    Pmax = Param(0.0, "pu", "largest power either way, pu of the area's capacity (0: no limit)",
                 ParamKind.OPTION, low=0.0)
    input = Option(StorageInput.DF, "the signal the device acts on: df (Hz) or ace (pu)",
                   choices=StorageInput)
    states = (State("x", "the device's power before its limit", "pu"),)

    def derived(self, p):
        return {"iT": 1.0 / p.T}

    def equations(self, p, x, u, dx, y):
        e = u.ace if self.input is StorageInput.ACE else u.df
        dx.x = (-x.x - p.K * e) * p.iT
        lim = self.values()["Pmax"]
        y.P = clip(x.x, -lim, lim) if lim > 0.0 else x.x
