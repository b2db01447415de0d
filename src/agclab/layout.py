"""Decision-vector layout: the meaning of each column of a population (P, D)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Mapping, Sequence

import numpy as np

from .checks import restore_frozen
from .errors import ParameterError

__all__ = ["DecisionLayout", "as_population"]


def as_population(X, size: int, names: Sequence[str] = ()) -> np.ndarray:
    """``X`` as a C-contiguous float array of shape (P, size); one vector (size,) is P = 1.

    Raises
    ------
    ParameterError
        Any other shape (the message names the variables when ``names`` are given).
    """
    X = np.asarray(X, dtype=float)
    if X.ndim == 1:
        X = X[None, :]
    if X.ndim != 2 or X.shape[1] != size:
        which = f" ({', '.join(names)})" if names else ""
        raise ParameterError(f"population must have shape (P, {size}){which}, got {X.shape}")
    return np.ascontiguousarray(X)


@dataclass(frozen=True)
class DecisionLayout:
    """Names, bounds and defaults of the decision vector, in the spec's order.

    Controller gains come first, area by area (``area1.K1 .. area1.K4, area2.K1, ...``),
    then the FACTS devices' parameters (``ipfc1.T, ipfc1.ka, ipfc1.kb, ipfc2.T, ...``).

    Attributes
    ----------
    names : tuple of str, length D
    lower, upper, default : ndarray, shape (D,)
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    default: np.ndarray

    _READ_ONLY: ClassVar[tuple[str, ...]] = ("lower", "upper", "default")

    def __post_init__(self):
        for f in self._READ_ONLY:
            a = np.asarray(getattr(self, f), dtype=float).copy()
            a.setflags(write=False)
            object.__setattr__(self, f, a)

    def __setstate__(self, state):
        restore_frozen(self, state, self._READ_ONLY)  # read-only after unpickling too

    @property
    def size(self) -> int:
        return len(self.names)

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise ParameterError(
                f"unknown parameter {name!r}; this layout has: {', '.join(self.names)}"
            ) from None

    def vector(self, params: Mapping[str, float] | Sequence[float] | np.ndarray | None = None) -> np.ndarray:
        """Build one decision vector (D,) from a mapping of names (missing: defaults) or a sequence."""
        if params is None:
            return np.array(self.default, dtype=float)
        if isinstance(params, Mapping):
            x = np.array(self.default, dtype=float)
            for k, v in params.items():
                try:
                    val = float(v)
                except (TypeError, ValueError, OverflowError):
                    raise ParameterError(f"parameter {k!r} must be a number, got {v!r}") from None
                if not np.isfinite(val):
                    raise ParameterError(f"parameter {k!r} must be finite, got {v!r}")
                x[self.index(k)] = val
            return x
        x = np.asarray(params, dtype=float).reshape(-1)
        if x.size != self.size:
            raise ParameterError(
                f"expected {self.size} parameters ({', '.join(self.names)}), got {x.size}"
            )
        if not np.all(np.isfinite(x)):
            raise ParameterError("parameters must be finite numbers")
        return x

    def population(self, X) -> np.ndarray:
        """Validate and return a population as a C-contiguous float array (P, D)."""
        return as_population(X, self.size)

    def as_dict(self, x) -> dict[str, float]:
        """Named parameters of one vector, in layout order."""
        x = np.asarray(x, dtype=float).reshape(-1)
        return {n: float(v) for n, v in zip(self.names, x)}

    def clip(self, X) -> np.ndarray:
        return np.clip(X, self.lower, self.upper)
