"""The optimiser registry: family name -> settings class.

A settings class registers itself under its ``family`` when it is defined (by subclassing
:class:`~agclab.tuning.optimizer.OptimizerSettings`); agclab's own families are imported
on demand, by module name, so that this registry sits below every optimiser and below the
results and records that rebuild settings from a study folder
(:func:`settings_from_dict`).  It imports nothing of agclab but :mod:`agclab.tuning.base`.
"""

from __future__ import annotations

import importlib
import re
from typing import Any, Mapping

from agclab.tuning.base import TuningError

__all__ = ["register_optimizer", "optimizer_families", "settings_class", "settings_from_dict",
           "registered", "BUILTIN_FAMILIES"]

_REGISTRY: dict[str, type] = {}
#: agclab's own families, imported when first asked for.
_BUILTIN_MODULES = {
    "de": "agclab.tuning.de",
    "pso": "agclab.tuning.pso",
    "nevergrad": "agclab.tuning.adapters.nevergrad",
    "pymoo": "agclab.tuning.adapters.pymoo",
    "cma": "agclab.tuning.adapters.cma",
}
_FAMILY_RE = re.compile(r"^[a-z][a-z0-9_.-]*$")


def register_optimizer(cls: type) -> type:
    """Register a settings class under its ``family`` (done by subclassing; returns ``cls``).

    Raises
    ------
    TuningError
        If the family name is malformed (lower-case letters, digits, ``_ . -``, no
        colon) or another class already holds it.
    """
    fam = getattr(cls, "family", None)
    if not isinstance(fam, str) or not _FAMILY_RE.match(fam):
        raise TuningError(
            f"family: {fam!r} on {cls.__qualname__}; need a lower-case name of letters, digits, "
            "'_', '.' or '-' (no ':'), e.g. family = 'my-search'"
        )
    old = _REGISTRY.get(fam)
    if old is not None and old is not cls and (old.__module__, old.__qualname__) != (
            cls.__module__, cls.__qualname__):
        raise TuningError(
            f"family: {fam!r} is already registered by {old.__module__}.{old.__qualname__}; "
            "choose another name"
        )
    _REGISTRY[fam] = cls
    return cls


def optimizer_families() -> tuple[str, ...]:
    """Registered families, agclab's own first (whether or not their library is installed)."""
    own = tuple(_BUILTIN_MODULES)
    return own + tuple(sorted(f for f in _REGISTRY if f not in own))


def settings_class(family: str) -> type:
    """The settings class of a family (importing agclab's own on demand).

    Raises
    ------
    TuningError
        For an unknown family (the message lists the known ones).
    """
    fam = str(family)
    if fam not in _REGISTRY and fam in _BUILTIN_MODULES:
        importlib.import_module(_BUILTIN_MODULES[fam])
    try:
        return _REGISTRY[fam]
    except KeyError:
        raise TuningError(
            f"optimizer: unknown family {fam!r}; known: {', '.join(optimizer_families())} "
            "(a user's optimiser must be imported, and so registered, first)"
        ) from None


def settings_from_dict(label: str, d: Mapping[str, Any]) -> Any:
    """Rebuild the settings of a record from its optimiser label and settings dict.

    Raises
    ------
    TuningError
        If the family is unknown, the dict malformed, or the label does not match the
        settings (``"nevergrad:CMA"`` with settings naming another optimiser).
    """
    fam = str(label).partition(":")[0]
    cls = settings_class(fam)
    s = cls.from_dict(d)
    if str(label) != fam and s.label != str(label):
        raise TuningError(f"optimizer: the record says {label!r} but its settings describe {s.label!r}")
    return s


#: agclab's own optimiser families (imported when first asked for).
BUILTIN_FAMILIES = tuple(_BUILTIN_MODULES)


def registered() -> dict[str, type]:
    """The families registered so far and their settings classes (a copy)."""
    return dict(_REGISTRY)
