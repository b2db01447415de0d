"""Generating units: one component per file (reheat and non-reheat thermal, hydro, gas)."""

from ..base import Role
from ..registry import builtin_attribute, builtin_class_names

#: the built-in classes, by the registry's lines (agclab.components.registry): a new one is
#: its file plus its registry line, and is exported here by name without an import to add
__all__ = [*builtin_class_names(Role.UNIT)]


def __getattr__(name: str) -> type:
    return builtin_attribute((Role.UNIT,), __name__, name)
