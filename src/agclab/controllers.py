"""Secondary (AGC) controllers: what each one is, its parameters and default bounds.

Each controller is a component in its own file (:mod:`agclab.components.controllers`)
with its parameters, states and equations; this module holds :class:`ControllerSpec`, a
controller's placement (:class:`agclab.placement.Placement`: its component class with the
parameter values and options given to it by name) as the rest of agclab passes it around
(spec section 2).  The FPID's ``derivative``, ``N``, ``saturate``, ``tune_mf`` and ``flc``
are options and parameters of the components that declare them, like any other.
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

from dataclasses import dataclass
from typing import Any, Mapping

from .components.base import Component, Role
from .components.controllers.derivative import DerivativeMode
from .components.controllers.fpid import FPID
from .components.registry import resolve
from .errors import ComponentError, OptionError
from .placement import Placement, named_pairs

__all__ = ["DerivativeMode", "ControllerSpec", "controller_parameters", "controller_spec", "controller_class",
           "area_controllers"]


@dataclass(frozen=True, init=False)
class ControllerSpec(Placement):
    """A controller placement: its class with its gains and options (the same in every
    area that uses it).

    ``ControllerSpec(FPID, saturate=False, N=50.0)``: every keyword is a parameter or an
    option the class declares (``derivative``, ``N``, ``saturate``, ``tune_mf``, ``flc`` for
    the fuzzy ones; ``{"KP": 0.5}`` as ``options=`` too); what is not given is the class's
    own default.

    Parameters
    ----------
    kind : type
        The controller's component class: a built-in
        (:mod:`agclab.components.controllers`: ``FPID``, ``PI``, ...) or a class of a
        user's own (:class:`agclab.components.Controller`); :func:`controller_spec`
        takes a registry name.
    options : mapping, optional
        Values by name, as the keywords.
    **named
        Values of the class's parameters and options by name.
    """

    def __init__(self, kind: type = FPID, options: Mapping[str, Any] | None = None, **named: Any):
        if not (isinstance(kind, type) and issubclass(kind, Component)):
            raise OptionError(f"kind must be a Controller component class (agclab.components.controllers.PI, "
                              f"a class of your own; a name goes through controller_spec), got {kind!r}")
        try:
            resolve(Role.CONTROLLER, kind)  # a controller class with equations
        except ComponentError as e:
            raise OptionError(str(e)) from None
        self._settle_given(kind, {**dict(named_pairs(options or (), "options")), **named})

    def _rebuilt(self, given: Mapping[str, Any]) -> "ControllerSpec":
        return ControllerSpec(self.cls, options=given)

    def __repr__(self):
        inner = "".join(f", {k}={v!r}" for k, v in sorted(self.given().items()))
        return f"ControllerSpec({self.name}{inner})"

    @property
    def name(self) -> str:
        """The controller's registry name: the built-in's (``"pi"``), a plugin's, or ``module:Class``."""
        return self.kind_label

    @property
    def is_fuzzy(self) -> bool:
        """Whether the controller has an FLC (it declares the options ``flc`` and ``tune_mf``)."""
        return "flc" in self.cls.declared_options()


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
    or a class; ``options`` are the component's parameters and options by name."""
    if isinstance(kind, ControllerSpec):
        return kind
    return ControllerSpec(controller_class(kind), options=options)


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
        from .components.fuzzy import FLC, PAPER_RULES, MembershipSet

        r = np.asarray(rules, dtype=np.int64)
        if not np.array_equal(r, np.array(PAPER_RULES)):
            s5 = MembershipSet.symmetric5(0.5)
            flc = FLC(s5, s5, s5, tuple(map(tuple, r.tolist())))
            specs = tuple(s.with_values(flc=flc) if s.kind is FPID else s for s in specs)
    return specs
