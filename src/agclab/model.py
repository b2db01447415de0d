"""Declarative description of a multi-area power system.

A :class:`System` is data only: areas (each with its generating units), tie-lines
between any pairs of areas and FACTS devices sitting on lines.  It knows nothing
about controllers, time steps or numba; :mod:`agclab.compiled` turns it (plus the
controllers) into the flat arrays the simulator kernels run on.

All quantities are per-unit deviations around an operating point; time constants
are in seconds, frequencies in Hz.

The default numbers are those of the reference study (spec section 1: the
three-area reheat-thermal system of Feleke et al. 2023).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from enum import Enum
from typing import Any

from .components.base import Role
from .components.facts.ipfc import IPFC
from .components.registry import builtin, builtin_names, resolve, spec_of
from .components.sources.wind import Wind
from .components.storage.rfb import RFB
from .components.units.reheat import Reheat
from .checks import check_finite, check_positive
from .errors import ComponentError, ConfigError, OptionError
from .placement import Placement, named_pairs

__all__ = [
    "Unit",
    "Area",
    "TieLine",
    "FactsDevice",
    "StorageDevice",
    "RenewableSource",
    "System",
    "UNIT_DEFAULTS",
    "kind_class",
    "kind_label",
    "storage_in_every_area",
    "with_storage_options",
]


def _unit_defaults() -> dict[type, dict[str, float]]:
    classes = (builtin(Role.UNIT, n) for n in builtin_names(Role.UNIT))
    return {c: {n: float(p.default) for n, p in c.declared_parameters().items()} for c in classes}


#: Default parameters per unit kind (the literature's standard values), read from the unit
#: components' declarations (:mod:`agclab.components.units`): reheat thermal spec section 1;
#: non-reheat the same governor/turbine; hydro (Kundur; Saikia et al.) T1 governor lag, TR reset
#: time, T2 droop time, Tw water starting time; gas (Saikia/Ramesh) valve positioner
#: 1/(c + b s), governor (1 + X s)/(1 + Y s), fuel system (1 - Tcr s)/(1 + Tf s), compressor
#: discharge 1/(1 + Tcd s).
UNIT_DEFAULTS: dict[type, dict[str, float]] = _unit_defaults()

#: Parameters that must be strictly positive although they are not time constants.
_POSITIVE = {"R", "Kp", "B", "Pr", "participation"}


def kind_class(role: Role, kind, fld: str = "kind") -> type:
    """The component class of a kind of ``role``: a class (checked) or a registry name
    (``"reheat"``, a plugin's name, ``"file.py:Class"``).

    Raises
    ------
    ConfigError
        On ``fld``: an unknown name (the message lists the allowed ones), a class of
        another role or one without equations.
    """
    try:
        return resolve(role, kind)
    except ComponentError as e:
        raise ConfigError(str(e), field=fld) from None


def unit_class(kind) -> type:
    """The component class of a unit kind (a GeneratingUnit class or a registry name)."""
    return kind_class(Role.UNIT, kind)


def kind_label(kind) -> str:
    """A kind's name in messages and JSON (its registry name: ``reheat``, or ``module:Class``)."""
    return spec_of(kind)


def _named(p: Any) -> tuple:
    """A device's ``params`` (a mapping or (name, value) pairs) as pairs sorted by name."""
    try:
        return named_pairs(p if p is not None else (), "params")
    except OptionError:
        raise ConfigError(f"expected a mapping of names to values, got {p!r}", field="params") from None


def _device_name(name: Any) -> None:
    if not isinstance(name, str) or not name or "." in name:
        raise ConfigError(f"expected a non-empty name without dots, got {name!r}", field="name")


class _Placed(Placement):
    """What the model's placements share: a refusal is a :class:`ConfigError` naming the
    field (``params`` for a name, the parameter's own for a value), as a configuration's
    messages need; ``_what`` is how a message names the block (``a reheat unit``)."""

    def _what(self) -> str:
        return f"a {self.kind_label} {self.cls.role.value}"

    def _unknown(self, wrong: list[str]) -> Exception:
        allowed = [*self.cls.declared_parameters(), *self.cls.declared_options()]
        return ConfigError(f"unknown parameter(s) {sorted(wrong)} for {self._what()}; allowed: {sorted(allowed)}",
                           field="params")

    def _refused(self, e: ConfigError | ComponentError) -> Exception:
        if isinstance(e, ComponentError):
            return ConfigError(f"{self._what()}: {e}", field="kind")
        return ConfigError(e.detail, field=e.field or "params")

    def _place(self, cls: type, given: Any) -> None:
        """Split ``given`` (a mapping or (name, value) pairs) into the class's parameters and
        options and settle them (:meth:`Placement._settle`)."""
        self._settle_given(cls, _named(given))

    def _given_text(self) -> str:
        return "".join(f", {k}={(v.value if isinstance(v, Enum) else v)!r}" for k, v in sorted(self.given().items()))


@dataclass(frozen=True, init=False)
class Unit(_Placed):
    """One generating unit of an area: a placement of a GeneratingUnit component
    (:class:`agclab.placement.Placement`) plus its share of the area's AGC signal and the
    blocks attached to it.

    ``Unit(Hydro, params={"Tw": 1.5}, participation=0.6)``.

    Parameters
    ----------
    kind : type
        Which turbine/governor model: a GeneratingUnit component class
        (:mod:`agclab.components.units`: ``Reheat``, ``NonReheat``, ``Hydro``, ``Gas``, or a
        user's own); a registry name (``"hydro"``) is resolved to its class.
    params : dict or (name, value) pairs, optional
        Values of the kind's parameters (and options, if it declares any); those not given
        are the kind's declared defaults (see :data:`UNIT_DEFAULTS`).  ``R`` is the unit's
        droop in Hz/pu.
    participation : float
        Share of the area's AGC signal this unit takes (the area's factors sum to 1).
    grc : float or None
        Generation rate constraint in pu/s (e.g. 0.0005 for 3 %/min), ``None`` for none.
        Placed inside the turbine loop (closed-loop GRC): the turbine state's rate is clipped.
    deadband : float or None
        Governor backlash (pu, e.g. 0.0005 for 0.05 %) for the describing-function
        dead-band model, ``None`` for none.

    Attributes
    ----------
    params : dict
        The parameter values the unit runs with (given, else declared), by name.
    """

    participation: float = 1.0
    grc: float | None = None
    deadband: float | None = None

    def __init__(self, kind: Any = Reheat, params: Any = None, participation: float = 1.0,
                 grc: float | None = None, deadband: float | None = None):
        cls = unit_class(kind)
        object.__setattr__(self, "participation", participation)
        object.__setattr__(self, "grc", grc)
        object.__setattr__(self, "deadband", deadband)
        self._place(cls, params)
        check_positive(self.participation, "participation", allow_zero=True)
        if self.grc is not None:
            check_positive(self.grc, "grc")
            if cls.rate_limited is None:
                raise ConfigError(f"a {kind_label(cls)} unit declares no rate-limited state, so "
                                  f"it cannot take a GRC", field="grc")
        if self.deadband is not None:
            check_positive(self.deadband, "deadband", allow_zero=True)
            if not cls.has_governor:
                raise ConfigError(
                    f"the dead-band model (describing-function governor) is defined for thermal "
                    f"governors only, not for a {kind_label(cls)} unit", field="deadband")

    def _rebuilt(self, given) -> "Unit":
        return Unit(self.cls, given, self.participation, self.grc, self.deadband)

    def __repr__(self):
        loc = "".join(f", {k}={getattr(self, k)!r}" for k in ("participation", "grc", "deadband")
                      if getattr(self, k) != (1.0 if k == "participation" else None))
        return f"Unit({self.kind_label}{self._given_text()}{loc})"

    @property
    def params(self) -> dict[str, float]:
        """The parameter values the unit runs with: given, else the kind's declared default."""
        return self.component().values()

    def modifiers(self) -> list[tuple[str, Any]]:
        """The blocks attached to the unit: its GRC and its governor dead band, by label."""
        from .components.nonlinear import GRC, Deadband

        out = []
        if self.grc is not None:
            out.append(("grc", GRC(rate=self.grc)))
        if self.deadband is not None:
            out.append(("deadband", Deadband(backlash=self.deadband)))
        return out


@dataclass(frozen=True)
class Area:
    """A control area.

    Parameters
    ----------
    name : str
        Label (``"area1"``); areas are numbered 1.. in the order given.
    Kp : float
        Power-system gain 1/D, Hz/pu.
    Tp : float
        Power-system time constant 2H/(f D), s.
    B : float
        Frequency bias beta, pu/Hz.
    Pr : float
        Rated capacity, MW (sets a_ij = -Pr_i/Pr_j on tie-lines).
    units : tuple of Unit
        The area's generating units; their participation factors must sum to 1.
    delay : float
        Communication delay of the AGC signal, s (a whole number of time steps is applied).
    controller : ControllerSpec, optional
        This area's controller (``[areas.controller]`` in TOML); ``compile_system`` uses it
        when no controller is passed.
    """

    name: str
    Kp: float = 120.0
    Tp: float = 20.0
    B: float = 0.425
    Pr: float = 2000.0
    units: tuple[Unit, ...] = (Unit(),)
    delay: float = 0.0
    #: the area's own controller (a ControllerSpec), when the configuration names one
    controller: Any = field(default=None, repr=False)

    def __post_init__(self):
        for f in ("Kp", "Tp", "B", "Pr"):
            check_positive(getattr(self, f), f)
        check_positive(self.delay, "delay", allow_zero=True)
        object.__setattr__(self, "units", tuple(self.units))
        if not self.units:
            raise ConfigError("an area needs at least one unit", field="units")
        total = sum(u.participation for u in self.units)
        if abs(total - 1.0) > 1e-9:
            raise ConfigError(
                f"participation factors must sum to 1 (within 1e-9), got {total:.12g}", field="units"
            )

    def dynamics_component(self):
        """The area's power-system dynamics (:class:`agclab.components.area.PowerSystem`)."""
        from .components.area import PowerSystem

        return PowerSystem(Kp=self.Kp, Tp=self.Tp, B=self.B)

    def delay_component(self):
        """The communication delay of the AGC signal, or None without one."""
        if self.delay <= 0:
            return None
        from .components.nonlinear import Delay

        return Delay(T=self.delay)

    @property
    def beta(self) -> float:
        """Area frequency response characteristic 1/R + D summed over units, pu/Hz."""
        return sum(1.0 / u.params["R"] for u in self.units) + 1.0 / self.Kp


@dataclass(frozen=True)
class TieLine:
    """A tie-line between areas ``a`` and ``b`` (0-based indices); flow a -> b positive.

    Parameters
    ----------
    a, b : int
        Area indices, ``a != b``.
    T : float
        Synchronizing coefficient T_ab, pu; the line state obeys
        dP_ab/dt = 2 pi T_ab (df_a - df_b).
    """

    a: int
    b: int
    T: float = 0.0866

    def __post_init__(self):
        check_positive(self.T, "T")

    @property
    def label(self) -> str:
        return f"P{self.a + 1}{self.b + 1}"

    def component(self, a_ab: float):
        """The line's dynamics; ``a_ab = -Pr_a/Pr_b`` is the far end's share."""
        from .components.tieline import TieLine as TieLineComponent

        return TieLineComponent(T=self.T, a=a_ab)


#: a FACTS device's parameters with keywords of their own (the rest go in ``params``)
_FACTS_KEYWORDS = ("T", "ka", "kb", "gain")


@dataclass(frozen=True, init=False)
class FactsDevice(_Placed):
    """A FACTS device on a tie-line: a placement of a Facts component
    (:class:`agclab.placement.Placement`) plus its name, its line and the area that drives it.

    The built-ins are first-order (IPFC, spec section 4)::

        T dx/dt = -x + ka * df_src + kb * P_line,sync
        P_line (total) = P_line,sync + gain * x       (in the device's direction)

    Per kind (docs/facts.md): the IPFC uses ``kb``; TCSC, SSSC, TCPS and UPFC are the
    literature's first-order frequency-driven forms (no ``kb``); the TCPS's output is a
    phase angle, turned into power by the line's synchronizing coefficient (its ``gain``
    is the line's ``T`` unless one is given; 1 for the others).

    Parameters
    ----------
    name : str
        Label used in decision-vector names (``"ipfc1"`` -> ``ipfc1.T``).
    kind : type
        A Facts component class (:mod:`agclab.components.facts`: ``IPFC``, ``TCSC``,
        ``SSSC``, ``TCPS``, ``UPFC``, or a user's own); a registry name is resolved.
    line : int
        Index of the line in :attr:`System.lines`.
    src : int
        Area whose frequency deviation drives the device; the device's direction is
        from ``src`` along the line (for the line 1-3 and src = 3, the device acts on P31).
    T, ka, kb, gain : float, optional
        Values of the kind's parameters of those names (time constant s, gains, output
        gain); one not given is the kind's declared default (a TCPS's gain: the line's T).
        ``kb = 0`` is accepted for a kind without the line-flow feedback.
    params : dict or (name, value) pairs, optional
        Values of the kind's other parameters and options (a user's own component's).

    Attributes
    ----------
    T, ka, kb : float
        The values the device runs with (``kb`` is 0 for a kind without it).
    gain : float or None
        The output gain given, None for the kind's (``facts_gain`` reads the one it runs with).
    """

    name: str = ""
    line: int = 0
    src: int = 0

    def __init__(self, name: str, kind: Any = IPFC, line: int = 0, src: int = 0, T: float | None = None,
                 ka: float | None = None, kb: float | None = None, gain: float | None = None,
                 params: Any = ()):
        cls = kind_class(Role.FACTS, kind)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "line", line)
        object.__setattr__(self, "src", src)
        decl = cls.declared_parameters()
        given = dict(_named(params))
        for key, v in zip(_FACTS_KEYWORDS, (T, ka, kb, gain)):
            if v is None:
                continue
            if key in given:
                raise ConfigError(f"given twice, as {key}= and in params; give it once", field=key)
            if key not in decl:
                check_finite(v, key)
                if key == "kb" and v == 0.0:
                    continue  # a device without the line-flow feedback: kb = 0 is what it has
                if key == "kb":
                    raise ConfigError(f"kb (the line-flow feedback) belongs to the IPFC model; a "
                                      f"{kind_label(cls)} device is driven by df only (kb = 0)", field="kb")
                raise ConfigError(f"a {kind_label(cls)} device declares no {key}; its parameters: "
                                  f"{', '.join(decl) or 'none'}", field=key)
            given[key] = v
        self._place(cls, given)

    def _what(self) -> str:
        return f"a {self.kind_label} FACTS device"

    def _rebuilt(self, given) -> "FactsDevice":
        return FactsDevice(self.name, self.cls, self.line, self.src, params=given)

    def __repr__(self):
        return (f"FactsDevice({self.name!r}, {self.kind_label}, line={self.line!r}, src={self.src!r}"
                f"{self._given_text()})")

    @property
    def T(self) -> float:
        """The device's time constant, s (given, else declared)."""
        return self.get("T")

    @property
    def ka(self) -> float:
        """The gain on the driving area's frequency deviation (given, else declared)."""
        return self.get("ka")

    @property
    def kb(self) -> float:
        """The gain on the line's synchronizing flow (given, else declared; 0 for a kind without it)."""
        return self.get("kb") if "kb" in self.cls.declared_parameters() else 0.0

    @property
    def gain(self) -> float | None:
        """The output gain given, None for the kind's own (a TCPS's: its line's T)."""
        return dict(self.values).get("gain")

    def component(self, line_T: float | None = None):
        """The device's component; ``line_T``, its line's T, is a phase shifter's gain
        unless one is given."""
        if line_T is not None and self.gain is None and getattr(self.cls, "gain_is_line_T", False):
            return self.with_values(gain=line_T).component()
        return super().component()


@dataclass(frozen=True, init=False)
class StorageDevice(_Placed):
    """An energy storage device in an area (several may share an area): a placement of a
    Storage component (:class:`agclab.placement.Placement`) plus its name and area.

    ``StorageDevice("rfb1", RFB, area=0, params={"K": 0.4, "Pmax": 0.05})``.

    Parameters
    ----------
    name : str
        Label of its parameters in the decision vector (``"rfb1"`` -> ``rfb1.K``,
        ``rfb1.T``) and of the signal of the power it exchanges.
    kind : type
        A Storage component class (:mod:`agclab.components.storage`: ``BESS``, ``SMES``,
        ``RFB``, ``CES``, or a user's own); a registry name (``"rfb"``, ``"file.py:Class"``)
        is resolved.
    area : int
        Index of its area (0-based).
    params : dict or (name, value) pairs, optional
        Values of the component's parameters and options (the built-ins': ``K``, ``T``,
        tuned when the device is in the loop, ``Pmax``, pu, 0 for no limit, and ``input``,
        ``"df"`` or ``"ace"``); those not given are its declared defaults.
    """

    name: str = ""
    area: int = 0

    def __init__(self, name: str, kind: Any = RFB, area: int = 0, params: Any = ()):
        _device_name(name)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "area", area)
        self._place(kind_class(Role.STORAGE, kind), params)

    def _what(self) -> str:
        return f"storage {self.name}"

    def _rebuilt(self, given) -> "StorageDevice":
        return StorageDevice(self.name, self.cls, self.area, given)

    def __repr__(self):
        return f"StorageDevice({self.name!r}, {self.kind_label}, area={self.area!r}{self._given_text()})"


@dataclass(frozen=True, init=False)
class RenewableSource(_Placed):
    """A renewable source (wind turbine, PV plant) in an area: a placement of a Source
    component (:class:`agclab.placement.Placement`) plus its name, area and driving series.

    Parameters
    ----------
    name : str
        Label of its plant parameters (``wind1.penetration``) and of its power signal.
    kind : type
        A Source component class (:mod:`agclab.components.sources`: ``Wind``, ``PV``, or a
        user's own); a registry name is resolved.
    area : int
        Index of its area (0-based).
    params : dict or (name, value) pairs, optional
        Values of the component's parameters (the built-ins': ``penetration``, the rating
        over the area's capacity, ``K``, ``T``); those not given are its declared defaults.
    series : OUSeries or TableSeries, optional
        Its available power, pu of its rating (:mod:`agclab.renewables`); default the
        kind's Ornstein-Uhlenbeck fluctuation (``default_series``) with seed 0.
    """

    name: str = ""
    area: int = 0
    series: Any = None

    def __init__(self, name: str, kind: Any = Wind, area: int = 0, params: Any = (), series: Any = None):
        from .renewables import OUSeries, TableSeries

        _device_name(name)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "area", area)
        cls = kind_class(Role.SOURCE, kind)
        self._place(cls, params)
        if series is None:
            series = OUSeries(**dict(getattr(cls, "default_series", {})))
        if not isinstance(series, (OUSeries, TableSeries)):
            raise ConfigError(f"expected an agclab.renewables.OUSeries or TableSeries, got {series!r}",
                              field="series")
        object.__setattr__(self, "series", series)

    def _what(self) -> str:
        return f"source {self.name}"

    def _rebuilt(self, given) -> "RenewableSource":
        return RenewableSource(self.name, self.cls, self.area, given, self.series)

    def __repr__(self):
        return (f"RenewableSource({self.name!r}, {self.kind_label}, area={self.area!r}{self._given_text()}, "
                f"series={self.series!r})")


@dataclass(frozen=True)
class System:
    """A multi-area interconnected power system.

    Parameters
    ----------
    name : str
    areas : tuple of Area
        At least one.
    lines : tuple of TieLine
        Any connected graph over the areas; no duplicate pairs, no self-loops.
    facts : tuple of FactsDevice
        Devices available on the lines (a study enables them or not).
    storage : tuple of StorageDevice
        Energy storage in the areas (in the loop unless a study takes it out:
        ``compile_system(..., storage=False)``, ``--storage none``).
    sources : tuple of RenewableSource
        Wind and PV plants in the areas (in the loop unless taken out).
    step_load : tuple of float, optional
        The study's own step load, pu per area (what ``--load step`` means for it); None:
        the paper's 0.1/0.01/0.2 pu for three areas.
    agc_period : float
        The AGC cycle T_s, s (TOML key ``agc_period``, ``--agc-period``).  0, the default:
        continuous-time AGC.  T_s > 0: every area's controller is a sampled loop with a
        zero-order hold; its inputs (ACE, dACE/dt, df, Ptie) are sampled at t_k = k T_s,
        its states integrate the held inputs over [t_k, t_k+1) and its output, computed
        at t_k, is held over the period (``docs/sampled-agc.md``).  Must be a whole
        multiple of the integration step (checked when the loop is simulated).
    regulation : RegulationSpec, optional
        The parameters of the seeded regulation disturbance (TOML ``[regulation]``,
        ``--load regulation``); None: :class:`agclab.regulation.RegulationSpec`'s defaults.
    """

    name: str
    areas: tuple[Area, ...]
    lines: tuple[TieLine, ...] = ()
    facts: tuple[FactsDevice, ...] = ()
    # repr=False: a system without storage or sources prints (and hashes in study
    # headers) as it did before they existed; TuningProblem.describe adds them
    storage: tuple = field(default=(), repr=False)
    sources: tuple = field(default=(), repr=False)
    step_load: tuple | None = field(default=None, repr=False)
    # repr=False as above: a continuous-AGC system prints and hashes as before;
    # TuningProblem.describe adds a sampled cycle to the problem's identity
    agc_period: float = field(default=0.0, repr=False)
    regulation: object = field(default=None, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "areas", tuple(self.areas))
        object.__setattr__(self, "lines", tuple(self.lines))
        object.__setattr__(self, "facts", tuple(self.facts))
        object.__setattr__(self, "storage", tuple(self.storage))
        object.__setattr__(self, "sources", tuple(self.sources))
        n = len(self.areas)
        if n < 1:
            raise ConfigError("a system needs at least one area", field="areas")
        names = [a.name for a in self.areas]
        if len(set(names)) != n:
            raise ConfigError(f"area names must be unique, got {names}", field="areas")
        seen = set()
        for k, ln in enumerate(self.lines):
            for end in ("a", "b"):
                idx = getattr(ln, end)
                if not (isinstance(idx, int) and 0 <= idx < n):
                    raise ConfigError(
                        f"names area index {idx!r}, but the system has areas 0..{n - 1}",
                        field=f"lines[{k}].{end}",
                    )
            if ln.a == ln.b:
                raise ConfigError(f"a line must join two different areas, got {ln.a} and {ln.b}",
                                  field=f"lines[{k}]")
            pair = frozenset((ln.a, ln.b))
            if pair in seen:
                raise ConfigError(
                    f"duplicate line between {names[ln.a]} and {names[ln.b]}", field=f"lines[{k}]"
                )
            seen.add(pair)
        if n > 1:
            # connectivity (BFS over the tie-line graph)
            adj = {i: set() for i in range(n)}
            for ln in self.lines:
                adj[ln.a].add(ln.b)
                adj[ln.b].add(ln.a)
            reached, todo = {0}, [0]
            while todo:
                for j in adj[todo.pop()]:
                    if j not in reached:
                        reached.add(j)
                        todo.append(j)
            if len(reached) != n:
                missing = sorted(names[i] for i in range(n) if i not in reached)
                raise ConfigError(
                    f"the tie-line graph is not connected: {missing} cannot be reached from "
                    f"{names[0]}", field="lines"
                )
        dnames = set()
        for k, d in enumerate(self.facts):
            if d.name in dnames:
                raise ConfigError(f"duplicate device name {d.name!r}", field=f"facts[{k}].name")
            dnames.add(d.name)
            if not (isinstance(d.line, int) and 0 <= d.line < len(self.lines)):
                raise ConfigError(
                    f"sits on line {d.line!r}, but the system has lines 0..{len(self.lines) - 1}",
                    field=f"facts[{k}].line",
                )
            ln = self.lines[d.line]
            if d.src not in (ln.a, ln.b):
                raise ConfigError(
                    f"src area {d.src!r} is not an end of line {ln.label}",
                    field=f"facts[{k}].src",
                )
        for what, devs, cls in (("storage", self.storage, StorageDevice), ("sources", self.sources, RenewableSource)):
            for k, d in enumerate(devs):
                if not isinstance(d, cls):
                    raise ConfigError(f"expected an agclab.model.{cls.__name__}, got {d!r}", field=f"{what}[{k}]")
                if d.name in dnames:
                    raise ConfigError(f"duplicate device name {d.name!r} (FACTS devices, storage and sources "
                                      "share one name space)", field=f"{what}[{k}].name")
                dnames.add(d.name)
                if not (isinstance(d.area, int) and not isinstance(d.area, bool) and 0 <= d.area < n):
                    raise ConfigError(f"names area index {d.area!r}, but the system has areas 0..{n - 1}",
                                      field=f"{what}[{k}].area")
        ts = self.agc_period
        if isinstance(ts, bool) or not isinstance(ts, (int, float)) or not math.isfinite(ts) or ts < 0:
            raise ConfigError(f"expected the AGC cycle in seconds, a finite number >= 0 (0: continuous AGC), "
                              f"got {ts!r}", field="agc_period")
        object.__setattr__(self, "agc_period", float(ts))
        if self.regulation is not None:
            from .regulation import RegulationSpec

            if not isinstance(self.regulation, RegulationSpec):
                raise ConfigError(f"expected an agclab.regulation.RegulationSpec, got {self.regulation!r}",
                                  field="regulation")
        if self.step_load is not None:
            sl = self.step_load
            if not (isinstance(sl, (tuple, list)) and len(sl) == n):
                raise ConfigError(f"expected one step per area ({n} numbers), got {sl!r}", field="step_load")
            object.__setattr__(self, "step_load", tuple(check_finite(v, "step_load") for v in sl))

    @property
    def n_areas(self) -> int:
        return len(self.areas)

    def line_between(self, a: int, b: int) -> int:
        """Index of the line joining areas ``a`` and ``b``; ``ValueError`` if none."""
        for k, ln in enumerate(self.lines):
            if {ln.a, ln.b} == {a, b}:
                return k
        raise ConfigError(f"no line between areas {a + 1} and {b + 1}")

    def replace(self, **changes) -> "System":
        """Return a copy with fields replaced (dataclasses.replace with validation)."""
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        kw.update(changes)
        return System(**kw)


def storage_in_every_area(system: System, kind, **params) -> System:
    """``system`` with its storage replaced by one ``kind`` device in every area.

    The devices are named ``<kind><area number>`` (``rfb1``, ``rfb2``, ...) and take the
    kind's default parameters unless ``params`` gives others (``K``, ``T``, ``Pmax``,
    ``input``).  What ``--storage KIND`` does on the command line.
    """
    cls = kind_class(Role.STORAGE, kind)
    base = kind_label(cls).split(":")[-1].lower()
    devs = tuple(StorageDevice(f"{base}{i + 1}", cls, i, params) for i in range(system.n_areas))
    return system.replace(storage=devs)


def with_storage_options(system: System, *, input=None, Pmax=None) -> System:
    """``system`` with the input (``"df"``/``"ace"``) and/or the power limit (pu, 0: none)
    of every storage device set; None leaves a device's own.  What ``--storage-input`` and
    ``--storage-pmax`` do on the command line."""
    set_ = {k: v for k, v in (("input", input), ("Pmax", Pmax)) if v is not None}
    if not set_:
        return system
    devs = []
    for k, d in enumerate(system.storage):
        try:
            devs.append(d.with_values(**set_))
        except ConfigError as e:
            raise ConfigError(e.detail, field=f"storage[{k}].{e.field}" if e.field else f"storage[{k}]") from None
    return system.replace(storage=tuple(devs))
