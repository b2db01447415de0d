"""The wiring table: what every role's inputs read and where its outputs go, in one place.

A component declares its equations against named inputs (``u.ace``) and outputs (``y.uc``);
which signal an input is and which sums an output enters depends only on the component's
role and where the compiler places it (its :class:`Site`: area, unit, line, device).
:data:`WIRING` says so, one line per input or output.  The roles' ``inputs`` and
``outputs`` (:mod:`agclab.components.base`) are this table's keys, and
:func:`agclab.compiled.compile_system` resolves it at each block's site into typed
bindings (:class:`Signal`, :class:`Port`, :class:`Load`, :class:`StateRef`), which the
kernel's graph (:mod:`agclab.kernel.graph`) links.  A new role input is one line here: its
name, and the binding it gets at a site; ``u.<name>`` is then readable by every
component of that role.

The signal names come from one vocabulary, :mod:`agclab.components.signals`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Callable, Mapping, Union

from . import signals as S

__all__ = ["Role", "Signal", "Port", "Load", "StateRef", "Binding", "Site", "RoleWiring", "WIRING", "area_defaults",
           "inputs_of", "outputs_of"]


class Role(enum.Enum):
    """What a component is in a system (fixes its inputs and outputs: :data:`WIRING`)."""

    CONTROLLER = "controller"
    UNIT = "unit"
    FACTS = "facts"
    STORAGE = "storage"
    SOURCE = "source"
    AREA = "area"
    LINE = "line"
    MODIFIER = "modifier"


# ----------------------------------------------------------------------------- bindings
@dataclass(frozen=True)
class Signal:
    """A named signal (:mod:`~agclab.components.signals`), read times ``gain``; as an output
    target, the signal the output defines (``gain`` 1)."""

    name: str
    gain: float = 1.0


@dataclass(frozen=True)
class Port:
    """A sum by name: an output adds ``gain`` times itself to it; an input reads the sum
    so far as an open expression to continue (a tie-line adds its own flow to what the
    FACTS devices on it add).  A port no input reads becomes the signal of its name."""

    name: str
    gain: float = 1.0


@dataclass(frozen=True)
class Load:
    """Column ``column`` of the disturbance at the stage time: the area loads, then the
    renewable sources' driving series (:meth:`agclab.compiled.CompiledSystem.disturbance`)."""

    column: int


@dataclass(frozen=True)
class StateRef:
    """Global state ``index`` times ``sign`` (a FACTS device reads its line's flow)."""

    index: int
    sign: float = 1.0


#: What an input reads.
Binding = Union[Signal, Port, Load, StateRef]


@dataclass(frozen=True)
class Site:
    """Where a block is placed: what its wiring reads (0-based indices).

    Attributes
    ----------
    area : int
        Its area (a line's sending area; a FACTS device's driving area).
    area_to : int
        A line's receiving area.
    unit : int
        A unit's index in its area.
    line : str
        Label of its tie-line (a line, a FACTS device on it).
    name : str
        A device's or source's name (the signal of its output).
    gain : float
        A unit's participation factor; a line's ``-Pr_a / Pr_b`` (its flow's weight in the
        receiving area's sums); a FACTS device's direction on its line (+1 from ``a``).
    state : int
        The global state a block reads (a FACTS device: its line's flow).
    column : int
        A source's column of the disturbance.
    """

    area: int = 0
    area_to: int = 0
    unit: int = 0
    line: str = ""
    name: str = ""
    gain: float = 1.0
    state: int = -1
    column: int = -1


@dataclass(frozen=True)
class RoleWiring:
    """The wiring of one role: per input its binding at a site, per output its targets.

    Attributes
    ----------
    inputs : mapping name -> (Site -> Binding)
    outputs : mapping name -> (Site -> tuple of Signal or Port)
    traced_first : bool
        Its blocks are traced before the others (the FACTS devices: a line continues the
        sum of what they add to its flow, and the generated code defines theirs first).
    held : bool
        A sampled AGC (``System.agc_period > 0``) holds its inputs, sampled at each
        instant, and its outputs, computed then, over the period.
    """

    inputs: Mapping[str, Callable[[Site], Binding]] = field(default_factory=dict)
    outputs: Mapping[str, Callable[[Site], tuple]] = field(default_factory=dict)
    traced_first: bool = False
    held: bool = False

    def at(self, site: Site) -> tuple[dict[str, Binding], dict[str, tuple]]:
        """The bindings of the inputs and the targets of the outputs at ``site``."""
        return ({n: f(site) for n, f in self.inputs.items()},
                {n: tuple(f(site)) for n, f in self.outputs.items()})


#: The wiring of every role; a new role input is one line in its ``inputs``.
WIRING: dict[Role, RoleWiring] = {
    Role.AREA: RoleWiring(
        inputs={"Pgen": lambda s: Signal(S.pgen(s.area)),
                "PL": lambda s: Load(s.area),
                "Ptie": lambda s: Signal(S.ptie(s.area)),
                "dPtie": lambda s: Signal(S.dptie(s.area))},
        outputs={"df": lambda s: (Signal(S.df(s.area)),),
                 "ace": lambda s: (Signal(S.ace(s.area)),),
                 "dace": lambda s: (Signal(S.dace(s.area)),)}),
    Role.CONTROLLER: RoleWiring(
        inputs={"ace": lambda s: Signal(S.ace(s.area)),
                "dace": lambda s: Signal(S.dace(s.area)),
                "df": lambda s: Signal(S.df(s.area)),
                "Ptie": lambda s: Signal(S.ptie(s.area))},
        outputs={"uc": lambda s: (Signal(S.uc(s.area)),)},
        held=True),
    Role.UNIT: RoleWiring(
        inputs={"u": lambda s: Signal(S.u(s.area), s.gain),
                "df": lambda s: Signal(S.df(s.area))},
        outputs={"Pm": lambda s: (Signal(S.pm(s.area, s.unit)), Port(S.pgen(s.area))),
                 "Pt": lambda s: (Signal(S.pt(s.area, s.unit)),)}),
    # the one modifier wired into the signals: an area's communication delay
    # (agclab.components.base.SignalDelay); a GRC and a dead band act inside their unit
    Role.MODIFIER: RoleWiring(
        inputs={"uc": lambda s: Signal(S.uc(s.area))},
        outputs={"u": lambda s: (Signal(S.u(s.area)),)}),
    Role.LINE: RoleWiring(
        inputs={"df_from": lambda s: Signal(S.df(s.area)),
                "df_to": lambda s: Signal(S.df(s.area_to)),
                "flow": lambda s: Port(S.flow(s.line)),
                "dflow": lambda s: Port(S.dflow(s.line))},
        outputs={"P": lambda s: (Signal(s.line), Port(S.ptie(s.area)), Port(S.ptie(s.area_to), s.gain)),
                 "dP": lambda s: (Signal(S.dline(s.line)), Port(S.dptie(s.area)),
                                  Port(S.dptie(s.area_to), s.gain))}),
    Role.FACTS: RoleWiring(
        inputs={"df": lambda s: Signal(S.df(s.area)),
                "P_sync": lambda s: StateRef(s.state, s.gain)},
        outputs={"flow": lambda s: (Signal(s.name), Port(S.flow(s.line), s.gain)),
                 "dflow": lambda s: (Port(S.dflow(s.line), s.gain),)},
        traced_first=True),
    Role.STORAGE: RoleWiring(
        inputs={"df": lambda s: Signal(S.df(s.area)),
                "ace": lambda s: Signal(S.ace(s.area))},
        outputs={"P": lambda s: (Signal(s.name), Port(S.pgen(s.area)))}),
    Role.SOURCE: RoleWiring(
        inputs={"w": lambda s: Load(s.column),
                "df": lambda s: Signal(S.df(s.area))},
        outputs={"P": lambda s: (Signal(s.name), Port(S.pgen(s.area)))}),
}


def area_defaults(area: int) -> tuple[tuple[str, Signal | float], ...]:
    """The signals of an area that are something else when no block produces them: without a
    delay block the units get the controller's output, and an area without units, lines or
    devices has zero sums."""
    return ((S.u(area), Signal(S.uc(area))), (S.pgen(area), 0.0), (S.ptie(area), 0.0), (S.dptie(area), 0.0))


def inputs_of(role: Role) -> tuple[str, ...]:
    """The input names of ``role`` (the ``inputs`` of its base class)."""
    return tuple(WIRING[role].inputs)


def outputs_of(role: Role) -> tuple[str, ...]:
    """The output names of ``role`` (the ``outputs`` of its base class)."""
    return tuple(WIRING[role].outputs)
