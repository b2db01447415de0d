"""The component API: parameters, states and equations of one block, declared as data.

Every block of a system (the power-system dynamics of an area, each generating unit,
tie-line, FACTS device, controller, and the modifiers GRC, dead band and delay) is a
:class:`Component` subclass in a file of its own.  A component declares

* its **parameters** as class attributes, :class:`Param` (name, unit, default,
  description, valid range, and whether it is a *plant* parameter that robustness
  studies vary, a *tunable* one with default bounds, or a fixed *option* folded into
  the kernel);
* its **options** (structural choices that are not numbers, such as the derivative
  mode), :class:`Option`;
* its **states**, by name (:class:`State`);
* optionally **derived coefficients**, :meth:`Component.derived`: numpy expressions of
  its parameters computed once per candidate in the coefficient builder (``1 / Tg``);
* its **equations**, :meth:`Component.equations`, real Python with named access::

      def equations(self, p, x, u, dx, y):
          dx.int = u.ace                                   # d/dt of state "int"
          y.uc = -(p.KP * u.ace + p.KI * x.int)            # the output "uc"

  ``p`` holds the parameters and derived coefficients, ``x`` the states, ``u`` the
  inputs its role defines (an area controller reads ``u.ace``), ``dx`` takes the state
  derivatives and ``y`` the outputs.  The objects are symbolic
  (:mod:`agclab.components.expr`), so the equations run once, when a system is
  compiled, and become straight-line code in the batched kernel.

What a component reads and writes is fixed by its *role* (:class:`Controller`,
:class:`GeneratingUnit`, :class:`Facts`, :class:`AreaDynamics`, :class:`TieLineDynamics`
and the modifiers); the compiler wires the blocks by signal name.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, ClassVar, Mapping

from ..checks import check_number
from ..errors import ComponentError, ConfigError
from . import expr as E
from .wiring import Role, inputs_of, outputs_of

__all__ = ["ParamKind", "Section", "Param", "Option", "State", "Component", "Role",
           "Controller", "GeneratingUnit", "Facts", "AreaDynamics", "TieLineDynamics",
           "Storage", "Source", "Modifier", "RateLimiter", "GovernorModel", "SignalDelay",
           "Trace", "trace", "AttributeView"]


class ParamKind(enum.Enum):
    """What a parameter is to the rest of agclab."""

    PLANT = "plant"        #: physical plant data: per-candidate in robustness and robust tuning
    TUNABLE = "tunable"    #: a decision variable, with default bounds
    OPTION = "option"      #: a fixed number of the structure, folded into the kernel


class Section(enum.Enum):
    """Where a tunable parameter goes in the decision vector."""

    MAIN = "main"          #: with the block's gains (controllers area by area, then devices)
    SHAPE = "shape"        #: after every device (membership-function shapes)


class _Declaration:
    """What :class:`Param` and :class:`Option` share: a descriptor that, read on a
    component, gives the component's value of the declared name (on the class: the
    declaration itself)."""

    _store: ClassVar[str]  # the component's dict of values of this kind of declaration

    def __get__(self, obj, objtype=None):
        if obj is None:
            return self
        return getattr(obj, self._store)[self.name]


@dataclass(frozen=True)
class Param(_Declaration):
    """A numeric parameter of a component (declared as a class attribute).

    Parameters
    ----------
    default : float
        Default value (finite).
    unit : str
        Unit, for the documentation (``"s"``, ``"pu"``, ``"Hz/pu"``).
    info : str
        One-line description.
    kind : ParamKind
        Plant, tunable or option.
    bounds : (float, float), optional
        Default tuning bounds (tunable parameters).
    low, high : float, optional
        Valid range; ``low_open``/``high_open`` make an end strict (``low=0, low_open=True``
        is "> 0").
    section : Section
        Decision-vector section of a tunable parameter.
    why : str, optional
        Why the valid range is what it is, quoted beside it when a value or a tuning bound
        outside it is refused (``"the range where Oustaloup's approximation holds"``).
    """

    default: float
    unit: str = ""
    info: str = ""
    kind: ParamKind = ParamKind.OPTION
    bounds: tuple[float, float] | None = None
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    section: Section = Section.MAIN
    name: str = ""
    why: str = ""
    _store: ClassVar[str] = "_values"

    def check(self, value: Any, fld: str | None = None) -> float:
        """``float(value)`` if it is a valid value of this parameter, else :class:`ConfigError`."""
        fld = fld or self.name
        v = check_number(value, fld)
        if self.low is not None:
            if self.low_open and not v > self.low:
                raise ConfigError(f"must be > {self.low:g}, got {value!r}{self._why()}", field=fld)
            if not self.low_open and not v >= self.low:
                raise ConfigError(f"must be >= {self.low:g}, got {value!r}{self._why()}", field=fld)
        if self.high is not None:
            if self.high_open and not v < self.high:
                raise ConfigError(f"must be < {self.high:g}, got {value!r}{self._why()}", field=fld)
            if not self.high_open and not v <= self.high:
                raise ConfigError(f"must be <= {self.high:g}, got {value!r}{self._why()}", field=fld)
        return v

    def _why(self) -> str:
        """``; valid [0, 1]: WHY`` when the declaration says why, else empty."""
        return f"; valid {self.describe_range()}: {self.why}" if self.why else ""

    def describe_range(self) -> str:
        """The valid range as text (``"> 0"``, ``"[0, 1]"``, ``"any"``)."""
        if self.low is None and self.high is None:
            return "finite"
        if self.high is None:
            return f"{'>' if self.low_open else '>='} {self.low:g}"
        if self.low is None:
            return f"{'<' if self.high_open else '<='} {self.high:g}"
        return f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}{')' if self.high_open else ']'}"


@dataclass(frozen=True)
class Option(_Declaration):
    """A structural, non-numeric choice of a component (a mode, a flag, a rule base).

    ``choices`` is an :class:`enum.Enum` class or a tuple of allowed values; ``kind`` a
    type the value must have (``bool``).  Strings are parsed into enum members at the
    config boundary (:meth:`parse`).
    """

    default: Any
    info: str = ""
    choices: Any = None
    kind: type | None = None
    name: str = ""
    _store: ClassVar[str] = "_options"

    def parse(self, value: Any, fld: str | None = None) -> Any:
        """Validate ``value`` (a string becomes the enum member with that value)."""
        fld = fld or self.name
        ch = self.choices
        if isinstance(ch, type) and issubclass(ch, enum.Enum):
            if isinstance(value, ch):
                return value
            try:
                return ch(value)
            except ValueError:
                allowed = ", ".join(repr(m.value) for m in ch)
                raise ConfigError(f"unknown value {value!r}; allowed: {allowed}", field=fld) from None
        if self.kind is bool:
            if not isinstance(value, bool):
                raise ConfigError(f"expected true or false, got {value!r}", field=fld)
            return value
        if self.kind is not None and not isinstance(value, self.kind):
            raise ConfigError(f"expected a {self.kind.__name__}, got {value!r}", field=fld)
        if isinstance(ch, tuple) and value not in ch:
            raise ConfigError(f"unknown value {value!r}; allowed: {', '.join(map(repr, ch))}", field=fld)
        return value


@dataclass(frozen=True)
class State:
    """A state of a component: its local name, unit and meaning.

    ``frequency``: a frequency deviation in Hz, checked against the simulator's
    ``df_limit`` divergence criterion.
    """

    name: str
    info: str = ""
    unit: str = "pu"
    frequency: bool = False


_RESERVED = {"equations", "derived", "states", "inputs", "outputs", "role", "parameters",
             "options", "state_names", "describe", "kind_name", "validate", "values", "default_outputs"}


class Component:
    """Base class of every block.  Subclass one of the roles, not this class.

    Class attributes
    ----------------
    kind_name : str
        Name in configs and on the command line (default: the class name, lower case).
    states : tuple of str or State
        The component's states (override :meth:`state_names` when they depend on options).
    """

    role: ClassVar[Role]
    kind_name: ClassVar[str] = ""
    states: ClassVar[tuple] = ()
    #: inputs ``u.<name>`` the role provides; outputs ``y.<name>`` it takes (the role's row of
    #: the wiring table, :data:`agclab.components.wiring.WIRING`)
    inputs: ClassVar[tuple[str, ...]] = ()
    outputs: ClassVar[tuple[str, ...]] = ()
    required_outputs: ClassVar[tuple[str, ...]] = ()
    _params: ClassVar[dict[str, Param]] = {}
    _opts: ClassVar[dict[str, Option]] = {}

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        params: dict[str, Param] = {}
        opts: dict[str, Option] = {}
        # each attribute gets its own declaration named by it (not __set_name__, which
        # would rename one object bound twice, K1 = K2 = Param(...), or another class's)
        for k, v in list(vars(cls).items()):
            if isinstance(v, (Param, Option)) and v.name != k:
                setattr(cls, k, replace(v, name=k))
        for base in reversed(cls.__mro__):
            for k, v in vars(base).items():
                if isinstance(v, Param):
                    params[k] = v
                elif isinstance(v, Option):
                    opts[k] = v
        label = cls.__qualname__
        for k, prm in params.items():
            if k in _RESERVED or k.startswith("_"):
                raise ComponentError(f"component {label}: parameter name {k!r} is reserved")
            try:
                d = float(prm.default)
            except (TypeError, ValueError):
                raise ComponentError(f"component {label}: parameter {k} has a non-numeric default "
                                     f"{prm.default!r}") from None
            if not math.isfinite(d):
                raise ComponentError(f"component {label}: parameter {k} has a non-finite default "
                                     f"{prm.default!r}; give a finite number")
            if prm.kind is ParamKind.TUNABLE and prm.bounds is None:
                raise ComponentError(f"component {label}: tunable parameter {k} needs default bounds, "
                                     f"e.g. Param(..., kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))")
            if prm.bounds is not None:
                lo, hi = prm.bounds
                if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                    raise ComponentError(f"component {label}: parameter {k} has invalid bounds "
                                         f"{prm.bounds!r}; need finite lower <= upper")
        cls._params = params
        cls._opts = opts
        if not cls.__dict__.get("kind_name"):
            cls.kind_name = cls.__name__.lower()
        declared = cls.__dict__.get("states", ())
        if isinstance(declared, (State, str)):
            one = f"State({declared.name!r}, ...)" if isinstance(declared, State) else repr(declared)
            raise ComponentError(
                f"component {label}: states = ({one}) is one {'State' if isinstance(declared, State) else 'string'}, "
                f"not a tuple: parentheses alone do not make a tuple in Python; add a trailing comma, "
                f"states = ({one},)")
        if not isinstance(declared, (tuple, list)):
            raise ComponentError(f"component {label}: states must be a tuple of State (or names), got "
                                 f"{type(declared).__name__}; e.g. states = (State('x', 'what it is', 'pu'),)")
        names = [s.name if isinstance(s, State) else s for s in declared]
        for n in names:
            if not isinstance(n, str) or not n.isidentifier():
                raise ComponentError(f"component {label}: state name {n!r} is not an identifier")
            if n in params:
                raise ComponentError(f"component {label}: {n!r} is both a parameter and a state; "
                                     "rename one")
        if len(set(names)) != len(names):
            raise ComponentError(f"component {label}: a state is declared twice in {names}")

    def __init__(self, **values):
        cls = type(self)
        self._values: dict[str, float] = {}
        self._options: dict[str, Any] = {}
        unknown = [k for k in values if k not in cls._params and k not in cls._opts]
        if unknown:
            have = ", ".join(list(cls._params) + list(cls._opts)) or "none"
            raise ConfigError(f"unknown parameter(s) {', '.join(map(repr, unknown))} for "
                              f"{cls.kind_name}; it has: {have}")
        for k, prm in cls._params.items():
            self._values[k] = prm.check(values[k], k) if k in values else float(prm.default)
        for k, opt in cls._opts.items():
            self._options[k] = opt.parse(values[k], k) if k in values else opt.default
        self.validate()

    # -------------------------------------------------------------- declarations
    def validate(self) -> None:
        """Check combinations of values (override; raise :class:`ConfigError`)."""

    @classmethod
    def declared_parameters(cls) -> dict[str, Param]:
        """The parameters the class declares, by name (declaration order)."""
        return dict(cls._params)

    @classmethod
    def declared_options(cls) -> dict[str, Option]:
        return dict(cls._opts)

    def parameters(self) -> dict[str, Param]:
        """This instance's parameters (override when an option changes a kind or bounds)."""
        return dict(type(self)._params)

    def state_list(self) -> tuple[State, ...]:
        """This instance's states (override when they depend on options)."""
        return tuple(s if isinstance(s, State) else State(s) for s in type(self).states)

    def state_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.state_list())

    def values(self) -> dict[str, float]:
        """Parameter values of this instance (defaults where none was given)."""
        return dict(self._values)

    def option_values(self) -> dict[str, Any]:
        return dict(self._options)

    def derived(self, p) -> Mapping[str, Any]:
        """Derived coefficients (numpy expressions of ``p``), computed per candidate.

        ``p.<name>`` is a float for a fixed value and an array (P,) for a per-candidate
        one; return a mapping name -> value.  A value that depends on no per-candidate
        quantity is folded into the kernel as a literal.
        """
        return {}

    def equations(self, p, x, u, dx, y) -> None:  # pragma: no cover - abstract
        raise ComponentError(f"component {type(self).__qualname__} defines no equations")

    def default_outputs(self, x: Mapping[str, E.Expr], y: Mapping[str, E.Expr]) -> dict[str, E.Expr]:
        """Outputs the role defines when the equations leave them unset, from the traced
        states ``x`` and outputs ``y`` (none by default)."""
        return {}

    # -------------------------------------------------------------- identity
    def _key(self):
        def opt(v):
            return v.key() if hasattr(v, "key") else v
        return (type(self), tuple(sorted(self._values.items())),
                tuple(sorted((k, opt(v)) for k, v in self._options.items())))

    def __eq__(self, other):
        return isinstance(other, Component) and self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    def __repr__(self):
        vals = ", ".join(f"{k}={v!r}" for k, v in self._values.items())
        opts = ", ".join(f"{k}={v!r}" for k, v in self._options.items())
        return f"{type(self).__name__}({', '.join(s for s in (vals, opts) if s)})"


# ----------------------------------------------------------------------------- roles
class Controller(Component):
    """A secondary (AGC) controller of one area.

    Inputs: ``u.ace`` (area control error, pu), ``u.dace`` (its exact time derivative,
    pu/s), ``u.df`` (frequency deviation, Hz), ``u.Ptie`` (net tie-line outflow, pu).
    Output: ``y.uc``, the control signal (negative feedback is the controller's own
    business: ``uc = -(KP ACE + ...)``).  Tunable parameters are named
    ``area<i>.<name>`` in the decision vector, area by area.
    """

    role = Role.CONTROLLER
    inputs = inputs_of(Role.CONTROLLER)
    outputs = outputs_of(Role.CONTROLLER)
    required_outputs = ("uc",)


class GeneratingUnit(Component):
    """A generating unit (governor and turbine) of an area.

    Inputs: ``u.u`` (the area's AGC signal times the unit's participation factor, pu)
    and ``u.df`` (Hz).  Outputs: ``y.Pm``, the mechanical power entering the area's
    balance (pu), and optionally ``y.Pt``, the quantity a generation rate constraint
    limits (default: the :attr:`rate_limited` state).  Set :attr:`rate_limited` to the
    state whose rate a GRC clips; a thermal unit calls :meth:`governor_stage` so that a
    governor dead band can replace its governor lag.
    """

    role = Role.UNIT
    inputs = inputs_of(Role.UNIT)
    outputs = outputs_of(Role.UNIT)
    required_outputs = ("Pm",)
    #: the state whose rate a GRC clips (None: a GRC cannot be attached)
    rate_limited: ClassVar[str | None] = None
    #: whether a governor dead band can be attached (the unit calls governor_stage)
    has_governor: ClassVar[bool] = False

    def default_outputs(self, x, y):
        """``y.Pt`` when unset: the :attr:`rate_limited` state, else ``y.Pm``."""
        if "Pt" in y:
            return {}
        rl = self.rate_limited
        return {"Pt": x[rl] if rl in x else y["Pm"]}

    def governor_stage(self, p, v, xg, inv_Tg):
        """Governor lag ``Tg dxg/dt = v - xg`` with output ``xg``: ``(output, dxg/dt)``.

        Replaced by the describing-function governor when a dead band is attached
        (:class:`agclab.components.nonlinear.deadband.Deadband`).
        """
        gm = p._hook("governor")
        if gm is not None:
            return gm(v, xg, inv_Tg)
        return xg, (v - xg) * inv_Tg


class Facts(Component):
    """A FACTS device on a tie-line.

    Inputs: ``u.df`` (frequency deviation of the driving area, Hz) and ``u.P_sync``
    (the line's synchronizing flow in the device's direction, pu).  Outputs: ``y.flow``
    (added to the line's flow in the device's direction, pu) and ``y.dflow`` (its time
    derivative, for the exact dACE/dt).  Tunable parameters are named
    ``<device>.<name>``.
    """

    role = Role.FACTS
    inputs = inputs_of(Role.FACTS)
    outputs = outputs_of(Role.FACTS)
    required_outputs = ("flow", "dflow")


class Storage(Component):
    """An energy storage device of an area (battery, SMES, flow battery, capacitor).

    Inputs: ``u.df`` (Hz), ``u.ace`` (pu) of its area.  Output: ``y.P``, the power it
    injects into the area's balance (pu of the area's capacity; discharge positive), also
    recorded as the signal of the device's name.  Tunable parameters are named
    ``<device>.<name>`` and follow the FACTS devices' in the decision vector; a device in
    a configuration is in the loop unless a study takes it out (``storage=False``).
    """

    role = Role.STORAGE
    inputs = inputs_of(Role.STORAGE)
    outputs = outputs_of(Role.STORAGE)
    required_outputs = ("P",)


class Source(Component):
    """A renewable source of an area (wind, photovoltaic) driven by a time series.

    Inputs: ``u.w`` (the source's driving series at the stage time: its available power's
    deviation from t = 0, pu of the source's rating, see :mod:`agclab.renewables`) and
    ``u.df``.  Output: ``y.P``, the power it injects into the area's balance (pu of the
    area's capacity), also the signal of the source's name.  Its parameters are plant
    data (``ParamKind.PLANT``, named ``<source>.<name>``), which robustness studies vary.
    """

    role = Role.SOURCE
    inputs = inputs_of(Role.SOURCE)
    outputs = outputs_of(Role.SOURCE)
    required_outputs = ("P",)


class AreaDynamics(Component):
    """The power-system dynamics of one area (its frequency).

    Inputs: ``u.Pgen`` (sum of the powers entering the area: units, storage, sources),
    ``u.PL`` (the load disturbance), ``u.Ptie`` (net tie-line outflow) and ``u.dPtie``
    (its derivative), all pu.  Outputs: ``y.df`` (Hz), ``y.ace`` and ``y.dace``.  It must
    have a state marked ``frequency=True``.
    """

    role = Role.AREA
    inputs = inputs_of(Role.AREA)
    outputs = outputs_of(Role.AREA)
    required_outputs = ("df", "ace", "dace")


class TieLineDynamics(Component):
    """A tie-line between two areas (flow from ``a`` to ``b`` positive).

    Inputs: ``u.df_from``, ``u.df_to`` (Hz) and the ports ``u.flow`` / ``u.dflow``
    (what the FACTS devices on the line add, and its derivative; add them to an
    expression, ``x.P + u.flow``, to continue the sum).  Outputs: ``y.P`` (total flow)
    and ``y.dP`` (its derivative).
    """

    role = Role.LINE
    inputs = inputs_of(Role.LINE)
    outputs = outputs_of(Role.LINE)
    required_outputs = ("P", "dP")


class Modifier(Component):
    """A block that modifies another block's equations (GRC, dead band, delay).

    Modifiers have no states of their own and are attached to a host (a unit, or an
    area's control path) by the compiler.
    """

    role = Role.MODIFIER

    def host_derived(self, p, host_p) -> Mapping[str, Any]:
        """Derived coefficients that need the host's parameters (``host_p``)."""
        return {}

    def trace_hooks(self, p, host_p) -> Mapping[str, Callable]:
        """Hooks this modifier lends its host's tracing, by name (``"governor"``: what
        :meth:`GeneratingUnit.governor_stage` calls); ``p`` and ``host_p`` are its own and
        its host's parameters.  None by default."""
        return {}

    def modify_host(self, p, host: "Component", derivatives: dict, label: str) -> None:
        """Change the host's traced derivatives (state name -> expression) in place after
        its tracing (a rate limit); ``label`` names the host in errors.  Nothing by default."""


class RateLimiter(Modifier):
    """Limits the rate of a unit's :attr:`~GeneratingUnit.rate_limited` state."""

    def limit(self, p, rate: E.Expr) -> E.Expr:  # pragma: no cover - abstract
        raise NotImplementedError

    def modify_host(self, p, host, derivatives, label):
        st = getattr(host, "rate_limited", None)
        if st not in derivatives:
            raise ComponentError(f"{label}: a rate limit needs the unit's rate_limited state, got {st!r}")
        derivatives[st] = E.as_expr(self.limit(p, derivatives[st]))


class GovernorModel(Modifier):
    """Replaces a unit's governor lag (:meth:`GeneratingUnit.governor_stage`)."""

    def governor(self, p, host_p, v, xg, inv_Tg):  # pragma: no cover - abstract
        raise NotImplementedError

    def trace_hooks(self, p, host_p):
        return {"governor": lambda v, xg, inv_Tg: self.governor(p, host_p, v, xg, inv_Tg)}


class SignalDelay(Modifier):
    """Delays an area's control signal on its way to the units: input ``u.uc``, output ``y.u``."""

    # the one wired modifier: its row of the wiring table is Role.MODIFIER's
    inputs = inputs_of(Role.MODIFIER)
    outputs = outputs_of(Role.MODIFIER)
    required_outputs = ("u",)

    def delay(self, p, uc: E.Expr) -> E.Expr:  # pragma: no cover - abstract
        raise NotImplementedError

    def equations(self, p, x, u, dx, y):
        y.u = self.delay(p, u.uc)


# ----------------------------------------------------------------------------- tracing
class AttributeView:
    """Attribute access to a fixed set of names (a clear error for any other)."""

    __slots__ = ("_items", "_what", "_owner", "_hooks")

    def __init__(self, items: Mapping[str, Any], what: str, owner: str, hooks: Mapping | None = None):
        object.__setattr__(self, "_items", dict(items))
        object.__setattr__(self, "_what", what)
        object.__setattr__(self, "_owner", owner)
        object.__setattr__(self, "_hooks", dict(hooks or {}))

    def _hook(self, name: str):
        """A compiler-supplied replacement of a sub-model (the dead band's governor), or None."""
        return self._hooks.get(name)

    def __getattr__(self, name):
        try:
            return self._items[name]
        except KeyError:
            have = ", ".join(self._items) or "none"
            raise ComponentError(f"{self._owner}: no {self._what} {name!r}; it has: {have}") from None

    def __getitem__(self, name):
        return self.__getattr__(name)

    def __setattr__(self, name, value):
        raise ComponentError(f"{self._owner}: {self._what}s are read-only in the equations "
                             f"(tried to set {name!r})")

    def __contains__(self, name):
        return name in self._items

    def __iter__(self):
        return iter(self._items)


class _Sink:
    """Write-once attribute targets (state derivatives, outputs)."""

    __slots__ = ("_allowed", "_got", "_what", "_owner")

    def __init__(self, allowed, what: str, owner: str):
        object.__setattr__(self, "_allowed", tuple(allowed))
        object.__setattr__(self, "_got", {})
        object.__setattr__(self, "_what", what)
        object.__setattr__(self, "_owner", owner)

    def __setattr__(self, name, value):
        if name not in self._allowed:
            have = ", ".join(self._allowed) or "none"
            raise ComponentError(f"{self._owner}: an equation for an undeclared {self._what} "
                                 f"{name!r}; declared: {have}")
        if name in self._got:
            raise ComponentError(f"{self._owner}: {self._what} {name!r} is given two equations")
        if isinstance(value, E.Fold):
            value = value.total()
        value = E.as_expr(value)
        if value.op == "decay" and self._what != "state":
            raise ComponentError(f"{self._owner}: decay(...) is the derivative of a state; "
                                 f"output {name!r} cannot be one")
        self._got[name] = value

    __setitem__ = __setattr__

    def __getattr__(self, name):
        try:
            return self._got[name]
        except KeyError:
            if name in self._allowed:
                raise ComponentError(f"{self._owner}: {self._what} {name!r} is read before its "
                                     "equation is written") from None
            raise ComponentError(f"{self._owner}: no {self._what} {name!r}") from None


@dataclass
class Trace:
    """The equations of one block as expressions: derivatives and outputs by local name."""

    derivatives: dict[str, E.Expr] = field(default_factory=dict)
    outputs: dict[str, E.Expr] = field(default_factory=dict)


def trace(comp: Component, label: str, p: Mapping[str, E.Expr], x: Mapping[str, E.Expr],
          u: Mapping[str, Any], hooks: Mapping | None = None) -> Trace:
    """Run ``comp.equations`` on symbolic namespaces and check what it wrote.

    Raises
    ------
    ComponentError
        Naming the component: an equation for an undeclared state or output, a state
        without a derivative, a missing required output, an unknown name read, or a
        Python error inside the equations.
    """
    owner = f"component {type(comp).__qualname__} ({label})"
    pv = AttributeView(p, "parameter or derived coefficient", owner, hooks)
    xv, uv = AttributeView(x, "state", owner), AttributeView(u, "input", owner)
    dx = _Sink(tuple(x), "state", owner)
    y = _Sink(type(comp).outputs, "output", owner)
    try:
        comp.equations(pv, xv, uv, dx, y)
    except ComponentError as exc:
        if str(exc).startswith(owner):
            raise
        raise ComponentError(f"{owner}: {exc}") from None
    except Exception as exc:  # a user's equations: report the component, not a traceback
        raise ComponentError(f"{owner}: its equations raised {type(exc).__name__}: {exc}") from None
    missing = [s for s in x if s not in dx._got]
    if missing:
        raise ComponentError(f"{owner}: state(s) {', '.join(map(repr, missing))} have no derivative; "
                             "write dx.<state> = ... for each declared state")
    miss_out = [o for o in type(comp).required_outputs if o not in y._got]
    if miss_out:
        raise ComponentError(f"{owner}: output(s) {', '.join(map(repr, miss_out))} are not set; a "
                             f"{comp.role.value} must write y.{miss_out[0]} = ...")
    return Trace(dict(dx._got), dict(y._got))


def with_param_kind(params: Mapping[str, Param], names, kind: ParamKind) -> dict[str, Param]:
    """A copy of ``params`` with the kind of ``names`` changed (an option making a shape tunable)."""
    out = dict(params)
    for n in names:
        out[n] = replace(out[n], kind=kind)
    return out
