"""Renewable sources in an area: one component per file (wind turbine, PV plant).

Both are first-order lags from a driving series (:mod:`agclab.renewables`)::

    T dP/dt = -P + K * penetration * w(t)

``P`` is injected into the area's power balance.
"""

from ..base import Role
from ..registry import builtin_attribute, builtin_class_names
from .common import FirstOrderSource

#: the built-in classes, by the registry's lines (agclab.components.registry): a new one is
#: its file plus its registry line, and is exported here by name without an import to add
__all__ = [*builtin_class_names(Role.SOURCE), "FirstOrderSource"]


def __getattr__(name: str) -> type:
    return builtin_attribute((Role.SOURCE,), __name__, name)
