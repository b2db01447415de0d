"""Secondary (AGC) controllers: what each one is, its parameters and default bounds.

Each controller is a component in its own file (:mod:`agclab.components.controllers`)
with its parameters, states and equations; this module holds :class:`ControllerSpec`, a
controller class and its options as the rest of agclab passes it around (spec section 2).
A controller's kind is its component class (``FPID``, ``PI``, or a user's own), resolved
from a name once, at the config/CLI edge, by :mod:`agclab.components.registry`.
Every controller acts on the area control error ACE_i with negative feedback,
``u_i = -(controller output)``:

========== ==================================================================
NONE       u = 0 (primary control only)
I          u = -KI * int(ACE)
PI         u = -(KP * ACE + KI * int(ACE))
PID        u = -(KP * ACE + KI * int(ACE) + KD * D[ACE]),  D = N s/(s + N) (default) or s
FPID       e1 = sat(K1 ACE), e2 = sat(K2 dACE/dt), y = FLC(e1, e2),
           u = -(K3 y + K4 int(y))
FOPID      u = -(KP ACE + KI I^lam ACE + KD D^mu ACE), Oustaloup's approximation
TID        u = -(KT s^(-1/n) + KI/s + KD N s/(s + N)) ACE
PIDN       u = -(KP + KI/s + KD N s/(s + N)) ACE with N tuned
FPID3      the FPID's FLC, u = -(KP y + KI int(y) + KD N s/(s + N) y)
========== ==================================================================

The catalogue controllers (FOPID, TID, PIDN, FPID3) are documented in docs/catalogue.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from .components.base import Component, Role
from .components.controllers.derivative import DerivativeMode
from .components.controllers.fpid import FPID
from .components.registry import resolve, spec_of
from .errors import ComponentError, OptionError

__all__ = ["DerivativeMode", "ControllerSpec", "controller_parameters", "controller_spec",
           "controller_class",
           "area_controllers"]


#: the spec's own fields that are options of the components that declare them
_SPEC_FIELDS = ("derivative", "N", "saturate", "tune_mf")
#: what an unset field reads as on a component that does not declare it
_LEGACY_DEFAULTS = {"derivative": DerivativeMode.FILTERED, "N": 100.0, "saturate": True, "tune_mf": False}


@dataclass(frozen=True, repr=False)
class ControllerSpec:
    """A controller with its options (the same in every area that uses it).

    Parameters
    ----------
    kind : type
        The controller's component class: a built-in
        (:mod:`agclab.components.controllers`: ``FPID``, ``PI``, ...) or a class of a
        user's own (:class:`agclab.components.Controller`); :func:`controller_spec`
        takes a registry name.
    derivative : DerivativeMode, optional
        PID default FILTERED (N = 100 rad/s); FPID default EXACT (spec section 2).
    N : float, optional
        Derivative filter bandwidth, rad/s.
    saturate : bool, optional
        FPID only: clip the FLC inputs to [-1, 1] (default True).
    tune_mf : bool, optional
        FPID only: make the membership-function peaks decision variables
        (symmetric peaks at (-1, -a, 0, a, 1), one ``a`` for each of e1, e2, y).
    flc : agclab.components.FLC, optional
        FPID only: the fuzzy rule base and membership functions (default the paper's).
    options : mapping, optional
        Further parameter values and options of the component by name (for a user's
        controller, or default gains such as ``{"KP": 0.5}``).

    Notes
    -----
    ``derivative``, ``N``, ``saturate`` and ``tune_mf`` left as None read as the
    component's own declared defaults (a user's ``N = Param(20.0, ...)`` stays 20) and
    are passed to the component only when set; :attr:`given` names the ones that were set.
    """

    kind: type = FPID
    derivative: DerivativeMode | None = None
    N: float | None = None
    saturate: bool | None = None
    tune_mf: bool | None = None
    flc: Any = None
    options: Any = field(default=())
    #: the fields the caller set (the others were filled from the component's declaration)
    given: frozenset = field(default=frozenset(), init=False, compare=False)

    def __post_init__(self):
        if not (isinstance(self.kind, type) and issubclass(self.kind, Component)):
            raise OptionError(f"kind must be a Controller component class (agclab.components.controllers.PI, "
                              f"a class of your own; a name goes through controller_spec), got {self.kind!r}")
        try:
            resolve(Role.CONTROLLER, self.kind)  # a controller class with equations
        except ComponentError as e:
            raise OptionError(str(e)) from None
        # A field the caller left unset takes the component's own declared default, so a
        # user's ``N = Param(20.0, ...)`` stands; a component that declares no such name
        # gets the spec's historical default (which only the study identity reads).
        given = frozenset(f for f in _SPEC_FIELDS if getattr(self, f) is not None)
        object.__setattr__(self, "given", given)
        cls = self.kind
        decl = {**cls.declared_parameters(), **cls.declared_options()}
        for f in _SPEC_FIELDS:
            if f in given:
                continue
            if f in decl:
                value = decl[f].default
            else:
                value = _LEGACY_DEFAULTS[f]
            object.__setattr__(self, f, value)
        if not (self.N > 0):
            raise OptionError(f"derivative filter N must be > 0 rad/s, got {self.N!r}")
        if self.tune_mf and not self.is_fuzzy:
            raise OptionError(f"tune_mf applies to the fuzzy controllers (those with an FLC option: "
                              f"fpid, fpid3), not to {self.name}")
        if self.flc is not None and not self.is_fuzzy:
            raise OptionError(f"flc (a fuzzy rule base) applies to the fuzzy controllers (those with an FLC "
                              f"option: fpid, fpid3), not to {self.name}")
        opts = self.options
        if isinstance(opts, Mapping):
            opts = tuple(sorted(opts.items()))
        object.__setattr__(self, "options", tuple(opts))
        self.component()  # validate the options now, with the component's own messages

    def __repr__(self):
        s = (f"ControllerSpec(kind={self.name!r}, derivative={self.derivative!r}, N={self.N!r}, "
             f"saturate={self.saturate!r}, tune_mf={self.tune_mf!r}")
        if self.flc is not None:
            s += f", flc={self.flc!r}"
        if self.options:
            s += f", options={dict(self.options)!r}"
        return s + ")"

    @property
    def is_fuzzy(self) -> bool:
        """Whether the controller has an FLC (it declares the options ``flc`` and ``tune_mf``)."""
        return "flc" in self.kind.declared_options()

    @property
    def name(self) -> str:
        """The controller's registry name: the built-in's (``"pi"``), a plugin's, or ``module:Class``."""
        return spec_of(self.kind)

    @property
    def component_class(self) -> type:
        """The controller's component class (its :attr:`kind`)."""
        return self.kind

    def component(self):
        """The controller component with these options."""
        cls = self.kind
        decl = set(cls.declared_parameters()) | set(cls.declared_options())
        # only what the caller set: the component's declarations give the rest
        kw: dict[str, Any] = {f: getattr(self, f) for f in _SPEC_FIELDS if f in self.given and f in decl}
        if self.flc is not None:
            kw["flc"] = self.flc
        kw.update(dict(self.options))
        from .errors import ConfigError

        try:
            return cls(**kw)
        except ConfigError as e:
            raise OptionError(f"controller {self.name}: {e}") from None


def controller_class(kind) -> type:
    """The controller class a kind names: a registry name (``"pi"``, ``"file.py:Class"``, a
    plugin's name) or a Controller class (checked).

    Raises
    ------
    OptionError
        An unknown name (the message lists the allowed ones) or a class of another role.
    """
    try:
        return resolve(Role.CONTROLLER, kind)
    except ComponentError as e:
        raise OptionError(str(e)) from None


def controller_spec(kind, **options) -> ControllerSpec:
    """A :class:`ControllerSpec` from a name (``"pi"``, ``"file.py:Class"``, a plugin name)
    or a class; ``options`` are the spec's fields or the component's own."""
    if isinstance(kind, ControllerSpec):
        return kind
    cls = controller_class(kind)
    fields_ = {k: options.pop(k) for k in ("derivative", "N", "saturate", "tune_mf", "flc") if k in options}
    if isinstance(fields_.get("derivative"), str):
        fields_["derivative"] = DerivativeMode(fields_["derivative"])
    return ControllerSpec(cls, options=options, **fields_)


def controller_parameters(spec: ControllerSpec) -> tuple[tuple[str, float, float, float], ...]:
    """Per-area tunable parameters of a controller as ``(name, lower, upper, default)`` tuples."""
    from .components.base import ParamKind, Section

    comp = spec.component()
    vals = comp.values()
    return tuple((n, float(p.bounds[0]), float(p.bounds[1]), vals[n])
                 for n, p in comp.parameters().items()
                 if p.kind is ParamKind.TUNABLE and p.section is Section.MAIN)


def area_controllers(system, controller=None, rules=None) -> tuple[ControllerSpec, ...]:
    """The controller of every area of ``system`` (what :func:`agclab.compile_system` takes).

    ``controller``: one ControllerSpec or Controller class for every area,
    or one per area; None: each area's own (``[areas.controller]`` in TOML), FPID where an
    area names none.  ``rules``: an FPID rule table with the paper's membership functions
    (a shortcut for ``ControllerSpec(FPID, flc=...)``).
    """
    import numpy as np

    from .errors import ConfigError

    n_areas = system.n_areas
    if controller is None:
        specs = tuple(a.controller if a.controller is not None else ControllerSpec(FPID)
                      for a in system.areas)
    else:
        if isinstance(controller, type):
            controller = ControllerSpec(controller)
        if isinstance(controller, ControllerSpec):
            specs = (controller,) * n_areas
        else:
            specs = tuple(ControllerSpec(c) if isinstance(c, type) else c for c in controller)
            if len(specs) != n_areas:
                raise ConfigError(f"{len(specs)} controllers given for {n_areas} areas")
            for k, s in enumerate(specs):
                if not isinstance(s, ControllerSpec):
                    raise ConfigError(f"controller {k + 1}: expected a ControllerSpec or a Controller class "
                                      f"(agclab.components.controllers.PI, ...), got {s!r}")
    if rules is not None:
        from dataclasses import replace

        from .components.fuzzy import FLC, PAPER_RULES, MembershipSet

        r = np.asarray(rules, dtype=np.int64)
        if not np.array_equal(r, np.array(PAPER_RULES)):
            s5 = MembershipSet.symmetric5(0.5)
            flc = FLC(s5, s5, s5, tuple(map(tuple, r.tolist())))
            specs = tuple(replace(s, flc=flc) if s.kind is FPID else s for s in specs)
    return specs
