"""Secondary (AGC) controllers: one component per file."""

from ..base import Role
from ..registry import builtin_attribute, builtin_class_names

#: the built-in classes, by the registry's lines (agclab.components.registry): a new one is
#: its file plus its registry line, and is exported here by name without an import to add
__all__ = [*builtin_class_names(Role.CONTROLLER)]


def __getattr__(name: str) -> type:
    return builtin_attribute((Role.CONTROLLER,), __name__, name)
