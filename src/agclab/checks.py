"""Checks of the numbers a model or a configuration is given, each naming its field, and
of the names a user picks from an enum (:func:`parse_choice`).

A number is an ``int`` or ``float`` (NumPy's too), not a ``bool``; it must be finite, and
where asked, > 0 (``positive``) or >= 0 (``nonneg``).  A refusal is a
:class:`~agclab.errors.ConfigError` with the field, the value and what is allowed.
"""

from __future__ import annotations

import math
from enum import Enum
from typing import Any, TypeVar

import numpy as np

from .errors import ConfigError, OptionError

__all__ = ["check_number", "check_positive", "check_finite", "parse_choice", "restore_frozen"]

E = TypeVar("E", bound=Enum)


def check_number(value: Any, fld: str, *, positive: bool = False, nonneg: bool = False) -> float:
    """``float(value)`` if it is a finite number (> 0 with ``positive``, >= 0 with ``nonneg``).

    Raises
    ------
    ConfigError
        Naming the field, the value and what is allowed.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(f"expected a number, got {value!r}", field=fld)
    v = float(value)
    if not math.isfinite(v):
        raise ConfigError(f"must be finite, got {value!r}", field=fld)
    if positive and not v > 0:
        raise ConfigError(f"must be > 0, got {value!r}", field=fld)
    if nonneg and not v >= 0:
        raise ConfigError(f"must be >= 0, got {value!r}", field=fld)
    return v


def check_positive(value: Any, fld: str, *, allow_zero: bool = False) -> float:
    """``float(value)`` if it is finite and > 0 (>= 0 with ``allow_zero``); see :func:`check_number`."""
    return check_number(value, fld, positive=not allow_zero, nonneg=allow_zero)


def check_finite(value: Any, fld: str) -> float:
    """``float(value)`` if it is a finite number; see :func:`check_number`."""
    return check_number(value, fld)


def parse_choice(cls: type[E], text: Any, noun: str) -> E:
    """The member of the enum ``cls`` whose value is ``text`` (stripped, any case).

    Raises
    ------
    OptionError
        ``unknown <noun> 'text'; allowed: a, b, c`` (the members' values in order).
    """
    try:
        return cls(str(text).strip().lower())
    except ValueError:
        allowed = ", ".join(str(m.value) for m in cls)
        raise OptionError(f"unknown {noun} {text!r}; allowed: {allowed}") from None


def restore_frozen(obj: Any, state: dict, read_only: tuple[str, ...]) -> None:
    """Unpickle a frozen dataclass: set its fields from ``state``, the arrays named in
    ``read_only`` read-only again.

    numpy restores every array writable, and pickle restores the fields without
    ``__post_init__``, which made them read-only.  A class whose instances keep read-only
    arrays calls this from ``__setstate__``, so that an unpickled copy (a study pool's or a
    Dask worker's) keeps the instance's promise; for arrays a kernel reads it also keeps
    numba from compiling a second signature for writable ones.
    """
    for name, v in state.items():
        if name in read_only and isinstance(v, np.ndarray):
            v.setflags(write=False)
        object.__setattr__(obj, name, v)
