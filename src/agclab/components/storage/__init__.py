"""Energy storage in an area: one component per file (BESS, SMES, RFB, CES).

All are the first-order models of the LFC literature (docs/catalogue.md)::

    T dx/dt = -x - K e,   P = clip(x, -Pmax, Pmax),   e = df (Hz) or ACE (pu)

``P`` is injected into the area's power balance (discharge positive).
"""

from ..base import Role
from ..registry import builtin_attribute, builtin_class_names
from .common import FirstOrderStorage, StorageInput

#: the built-in classes, by the registry's lines (agclab.components.registry): a new one is
#: its file plus its registry line, and is exported here by name without an import to add
__all__ = [*builtin_class_names(Role.STORAGE), "FirstOrderStorage", "StorageInput"]


def __getattr__(name: str) -> type:
    return builtin_attribute((Role.STORAGE,), __name__, name)
