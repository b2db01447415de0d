"""Units of the recorded signals: per unit of each area's rating, or MW.

The simulator works in per unit (pu) of each area's rated capacity ``Pr`` (MW) and in Hz
for the frequency deviations.  :class:`Units` says in which units a trajectory, its
metrics and its files are reported; :func:`signal_units` tells, for every recorded
signal of a :class:`~agclab.compiled.CompiledSystem`, what quantity it is and which
rating its pu refer to.

Bases (the rating a pu value is a fraction of)
----------------------------------------------
* ``df1..``: Hz, the same in both systems of units.
* ``Ptie{i}``, ``ace{i}``, ``u{i}``, ``uc{i}``, ``Pm{i}.{k}``, ``Pt{i}.{k}``, the load
  ``PL{i}``: pu of area i's rating ``Pr_i``; ``dace{i}``: pu/s of it (MW/s).
* a tie-line flow ``P{a}{b}``: pu of the rating of the line's **from** area a (its first
  area in the TOML ``[[lines]]`` table).  That is how the model defines it: the flow
  enters area a's balance with weight 1 and area b's with ``a_ab = -Pr_a / Pr_b``
  (:mod:`agclab.compiled`), so ``P_ab Pr_a`` MW leave area a and the same MW arrive in
  area b; ``Ptie{i} Pr_i`` is then the sum of the MW flows out of area i.
* a FACTS device's output (``ipfc1``): pu of the same base as the flow of its line (the
  line's from area), since it is a term of that flow.
* a storage device's or renewable source's injection (``rfb1``, ``wind1``): pu of its
  area's rating.
* ``Pt{i}.{k}`` of a hydro unit is its gate position, counted in MW of the power it
  admits in steady state (pu of the area's rating, as the linear model takes it).

The objectives (ITAE, ...) mix Hz and pu as the literature defines them and are never
converted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from .errors import OptionError
from .components import signals as S

__all__ = ["Units", "Quantity", "SignalUnit", "signal_units"]


class Units(Enum):
    """The units signals are reported in (frequency deviations are in Hz either way)."""

    PU = "pu"  #: per unit of each signal's rating (see the module's docstring)
    MW = "mw"  #: MW (MW/s for rates)

    @classmethod
    def parse(cls, value: "Units | str", where: str = "units") -> "Units":
        """A :class:`Units` from itself or its name (``"pu"``, ``"mw"``, any case).

        Raises
        ------
        OptionError
            Any other value; the message names ``where`` and the choices.
        """
        if isinstance(value, cls):
            return value
        if isinstance(value, str):
            try:
                return cls(value.strip().lower())
            except ValueError:
                pass
        raise OptionError(f"{where}: {value!r} is not a system of units; use \"pu\" (per unit of each "
                          f"area's rating, the default) or \"mw\" (MW from each area's rating Pr)")


class Quantity(Enum):
    """What a recorded signal measures."""

    FREQUENCY = "frequency"  #: Hz in both systems of units
    POWER = "power"  #: pu of a rating, or MW
    POWER_RATE = "power_rate"  #: pu/s of a rating, or MW/s


_LABELS = {
    (Quantity.FREQUENCY, Units.PU): "Hz", (Quantity.FREQUENCY, Units.MW): "Hz",
    (Quantity.POWER, Units.PU): "pu", (Quantity.POWER, Units.MW): "MW",
    (Quantity.POWER_RATE, Units.PU): "pu/s", (Quantity.POWER_RATE, Units.MW): "MW/s",
}


@dataclass(frozen=True)
class SignalUnit:
    """The quantity of one signal and the rating its pu refer to.

    Attributes
    ----------
    quantity : Quantity
    base_mw : float
        The rating (MW) one pu of the signal stands for; NaN for a frequency.
    """

    quantity: Quantity
    base_mw: float = math.nan

    def label(self, units: Units) -> str:
        """The unit's text: ``"Hz"``, ``"pu"``, ``"MW"``, ``"pu/s"`` or ``"MW/s"``."""
        return _LABELS[(self.quantity, units)]

    def scale(self, units: Units) -> float:
        """The factor from the simulator's value (pu or Hz) to ``units``."""
        if units is Units.PU or self.quantity is Quantity.FREQUENCY:
            return 1.0
        return float(self.base_mw)


_HZ = SignalUnit(Quantity.FREQUENCY)


def signal_units(cs) -> dict[str, SignalUnit]:
    """Quantity and base of every recorded signal of a compiled system, and of the loads.

    Parameters
    ----------
    cs : CompiledSystem

    Returns
    -------
    dict of str to SignalUnit
        One entry per name of ``cs.signal_names``, then ``PL1..`` (the load of each area).
    """
    system = cs.system
    pr = [float(a.Pr) for a in system.areas]
    out: dict[str, SignalUnit] = {}
    for i, p in enumerate(pr):
        out[S.df(i)] = _HZ
        for name in (S.ptie, S.ace, S.u, S.uc):
            out[name(i)] = SignalUnit(Quantity.POWER, p)
        out[S.dace(i)] = SignalUnit(Quantity.POWER_RATE, p)
        for k in range(len(system.areas[i].units)):
            out[S.pm(i, k)] = SignalUnit(Quantity.POWER, p)
            out[S.pt(i, k)] = SignalUnit(Quantity.POWER, p)
    for ln in system.lines:
        out[ln.label] = SignalUnit(Quantity.POWER, pr[ln.a])
    for d in cs.devices:
        dev = system.facts[d]
        out[dev.name] = SignalUnit(Quantity.POWER, pr[system.lines[dev.line].a])
    for s in cs.storage:
        out[system.storage[s].name] = SignalUnit(Quantity.POWER, pr[system.storage[s].area])
    for s in cs.sources:
        out[system.sources[s].name] = SignalUnit(Quantity.POWER, pr[system.sources[s].area])
    missing = [n for n in cs.signal_names if n not in out]
    if missing:  # a signal this module does not know: a bug here, not the user's
        raise AssertionError(f"agclab.units: no unit for signal(s) {', '.join(missing)}")
    ordered = {n: out[n] for n in cs.signal_names}
    for i, p in enumerate(pr):
        ordered[f"PL{i + 1}"] = SignalUnit(Quantity.POWER, p)
    return ordered
