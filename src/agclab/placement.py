"""A placement: a component class with the values of some of its parameters and options.

Every block a user places has one: an area's controller (:class:`agclab.controllers.ControllerSpec`),
a generating unit (:class:`agclab.model.Unit`), a FACTS device on a line
(:class:`agclab.model.FactsDevice`), an energy storage device or a renewable source in an
area (:class:`agclab.model.StorageDevice`, :class:`agclab.model.RenewableSource`).  Each is
a :class:`Placement` plus its role's location (a unit's participation, GRC and dead band;
a device's name and line or area; a source's series).  A placement holds what the caller
gave, by name, and nothing else: the component's declarations give the rest, so a user's
``T = Param(0.2, ...)`` runs with 0.2 unless a value is given.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from .components.base import Component
from .components.registry import spec_of
from .errors import ComponentError, ConfigError, OptionError

__all__ = ["Placement", "named_pairs", "split_given"]


def named_pairs(named: Any, what: str = "values") -> tuple[tuple[str, Any], ...]:
    """``named`` (a mapping or (name, value) pairs) as pairs sorted by name.

    Raises
    ------
    OptionError
        ``named`` is neither (the message names ``what``).
    """
    try:
        items = named.items() if isinstance(named, Mapping) else tuple(named)
        out = tuple(sorted(((str(k), v) for k, v in items), key=lambda kv: kv[0]))
    except (TypeError, ValueError):
        raise OptionError(f"{what}: expected a mapping of names to values, got {named!r}") from None
    return out


def split_given(cls: Any, given: Any) -> tuple[tuple, tuple]:
    """``given`` (a mapping or (name, value) pairs) as (values, options): the names ``cls``
    declares as parameters, and the rest (its options, or names it refuses)."""
    pairs = named_pairs(given, "values")
    params = cls.declared_parameters() if isinstance(cls, type) and issubclass(cls, Component) else {}
    return tuple((k, v) for k, v in pairs if k in params), tuple((k, v) for k, v in pairs if k not in params)


@dataclass(frozen=True)
class Placement:
    """A component class with the values of some of its parameters and options.

    What the caller gave, by name; the component's declarations give the rest (a user's
    ``N = Param(20.0, ...)`` stays 20 unless a value is given), so nothing is filled in
    here.  Where the component sits (an area, a line, a device's name) is its role's: the
    subclasses add it (:class:`agclab.controllers.ControllerSpec`, :class:`agclab.model.Unit`,
    :class:`agclab.model.FactsDevice`, :class:`agclab.model.StorageDevice`,
    :class:`agclab.model.RenewableSource`).

    Parameters
    ----------
    cls : type
        The component class.
    values : tuple of (str, float)
        Values of declared parameters, sorted by name.
    options : tuple of (str, object)
        Values of declared options (``derivative``, ``saturate``, ``flc``, ``input``, ...),
        sorted by name.

    Raises
    ------
    OptionError
        A name the class does not declare (the message lists those it does), or a value
        its declaration refuses.  The model's placements raise
        :class:`~agclab.errors.ConfigError` naming the field instead.
    """

    cls: type
    values: tuple[tuple[str, Any], ...] = ()
    options: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self):
        self._settle(self.cls, self.values, self.options)

    def _settle(self, cls: Any, values: Any, options: Any) -> None:
        """Check ``cls`` and the values and options given to it, and store them (each as its
        declaration reads it: ``"filtered"`` -> ``DerivativeMode.FILTERED``, 1 -> 1.0, so
        that equal placements compare equal); then build the component once, for its own
        checks of the values together."""
        if not (isinstance(cls, type) and issubclass(cls, Component)):
            raise OptionError(f"expected a component class, got {cls!r}")
        object.__setattr__(self, "cls", cls)
        values, options = named_pairs(values, "values"), named_pairs(options, "options")
        params, opts = cls.declared_parameters(), cls.declared_options()
        wrong = [n for n, _ in values if n not in params] + [n for n, _ in options if n not in opts]
        if wrong:
            raise self._unknown(wrong)
        try:
            values = tuple((n, params[n].check(v, n)) for n, v in values)
            options = tuple((n, opts[n].parse(v, n)) for n, v in options)
        except ConfigError as e:
            raise self._refused(e) from None
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "options", options)
        self.component()

    def _settle_given(self, cls: Any, given: Any) -> None:
        """:meth:`_settle` of ``given`` (a mapping or (name, value) pairs), each name a
        parameter of ``cls`` or else one of its options (:func:`split_given`)."""
        self._settle(cls, *split_given(cls, given))

    # what a refusal reads as: the model's placements name the field (ConfigError)
    def _unknown(self, wrong: list[str]) -> Exception:
        params, opts = self.cls.declared_parameters(), self.cls.declared_options()
        return OptionError(f"{self.kind_label} declares no {'/'.join(wrong)}; its parameters: "
                           f"{', '.join(params) or 'none'}; its options: {', '.join(opts) or 'none'}")

    def _refused(self, e: ConfigError | ComponentError) -> Exception:
        if isinstance(e, ComponentError):
            return e
        return OptionError(f"{self.cls.role.value} {self.kind_label}: {e}")

    def _rebuilt(self, given: Mapping[str, Any]) -> "Placement":
        """A placement of the same class (and location) with ``given`` as its values."""
        return type(self)(self.cls, *split_given(self.cls, given))

    @property
    def kind(self) -> type:
        """The component class."""
        return self.cls

    @property
    def component_class(self) -> type:
        """The component class (its :attr:`kind`)."""
        return self.cls

    @property
    def kind_label(self) -> str:
        """The class's registry name: the built-in's (``"pi"``), a plugin's, or ``module:Class``."""
        return spec_of(self.cls)

    def component(self):
        """The component with these values and options."""
        try:
            return self.cls(**dict(self.values), **dict(self.options))
        except (ConfigError, ComponentError) as e:
            raise self._refused(e) from None

    def get(self, name: str) -> Any:
        """The value the component runs with: given, or the declared default."""
        comp = self.component()
        vals = comp.values()
        if name in vals:
            return vals[name]
        opts = comp.option_values()
        if name in opts:
            return opts[name]
        raise OptionError(f"{self.kind_label} declares no {name!r}")

    def given(self) -> dict[str, Any]:
        """The values and options given, by name."""
        return {**dict(self.values), **dict(self.options)}

    def with_values(self, **named: Any) -> "Placement":
        """This placement (its location too) with more values or options by name,
        replacing those given."""
        return self._rebuilt({**self.given(), **named})
