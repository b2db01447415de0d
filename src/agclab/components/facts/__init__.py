"""FACTS devices on tie-lines: one component per file (IPFC, TCSC, SSSC, TCPS, UPFC).

All are the first-order models of the LFC literature (see docs/facts.md):

.. math::  T \\dot x = -x + k_a \\Delta f_{src} [+ k_b P_{line,sync}], \\qquad
           P_{line} = P_{line,sync} + g\\,x

in the device's direction along its line.
"""

from ..base import Role
from ..registry import builtin_attribute, builtin_class_names

#: the built-in classes, by the registry's lines (agclab.components.registry): a new one is
#: its file plus its registry line, and is exported here by name without an import to add
__all__ = [*builtin_class_names(Role.FACTS)]


def __getattr__(name: str) -> type:
    return builtin_attribute((Role.FACTS,), __name__, name)
