"""Shared machinery of the tuners: objective calls, bounds, stopping, progress.

The optimisers in :mod:`agclab.tuning.de` and :mod:`agclab.tuning.pso` minimise a
*batched* objective

.. math:: f : \\mathbb{R}^{P \\times D} \\to (\\mathbb{R} \\cup \\{+\\infty\\})^{P},

called once per generation with the whole population.  A value of ``+inf`` marks an
infeasible or unstable candidate; ``NaN`` is treated as ``+inf``.

Early termination (thresholds)
------------------------------
An objective may accept a keyword argument ``thresholds``: an array of shape ``(P,)``
holding, for each candidate, the value it has to beat (its parent's objective in DE,
the particle's personal best in PSO; ``+inf`` means "no threshold").  The contract is

* if the true value :math:`f_i \\le \\tau_i`, the objective returns :math:`f_i` exactly;
* otherwise it may stop early and return any :math:`\\tilde f_i` with
  :math:`\\tau_i < \\tilde f_i \\le f_i` (a lower bound of the true value that already
  exceeds the threshold).

ITAE, IAE, ITSE and ISE are integrals of non-negative integrands, so their running
value only grows with time, and a simulation can stop as soon as the running value
passes the threshold.  Because the optimisers only compare a returned value with its
threshold (``f_trial <= f_parent`` in DE, ``f < pbest`` in PSO), selection is exactly
the same as with full evaluations, and every value that is ever *kept* (a population
member, a personal or global best, the history) is exact.

An objective without a ``thresholds`` parameter is called as ``f(X)``; support is
detected from the signature (a parameter named ``thresholds`` or ``**kwargs``) and can
be forced with ``accepts_thresholds=True/False``.
"""

from __future__ import annotations

import enum
import inspect
import math
from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np

from agclab import _version
from agclab.errors import AgclabError

__all__ = [
    "TuningError",
    "INFEASIBLE",
    "BoundHandling",
    "StopReason",
    "GenerationInfo",
    "accepts_thresholds",
    "evaluate",
    "check_bounds",
    "apply_bounds",
    "agclab_version",
]


#: Values at or above this are graded penalties of diverged candidates
#: (:attr:`agclab.tuning.problem.TuningProblem.graded`), never objectives: no candidate
#: that stays within the simulator's divergence bound (state 1-norm 1e4, |df| 5 Hz)
#: reaches it over any horizon below 1e5 s (ISE <= 1e8 pu^2 per signal-second).  The
#: run's results report them as ``+inf`` (:func:`record_steps`).
INFEASIBLE = 1e15


class TuningError(AgclabError):
    """Invalid tuner settings, bounds or objective output."""


class BoundHandling(enum.Enum):
    """What happens to a trial component that leaves ``[lower, upper]``.

    ``REFLECT``
        Mirror at the violated bound, folded periodically so that any excursion lands
        inside: with :math:`w = u - l` and :math:`y = (v - l) \\bmod 2w`,
        :math:`v' = l + y` if :math:`y \\le w` else :math:`l + 2w - y`.
    ``BOUNCE_BACK``
        Price, Storn and Lampinen's bounce-back: a uniform point between the base vector
        and the violated bound, :math:`v' = b + r (l - b)` (or :math:`(u - b)`),
        :math:`r \\sim U(0, 1)`.
    ``CLIP``
        Saturate at the bound, :math:`v' = \\min(\\max(v, l), u)`; puts mass exactly
        on the bounds, which suits problems whose optimum lies on a bound.
    ``RANDOM``
        Re-draw the component uniformly in ``[l, u]`` (what SciPy's
        ``differential_evolution`` does).
    """

    REFLECT = "reflect"
    BOUNCE_BACK = "bounce-back"
    CLIP = "clip"
    RANDOM = "random"


class StopReason(enum.Enum):
    """Why a run stopped (``OPTIMIZER``: an ask/tell optimiser ended the run itself)."""

    GENERATIONS = "generations"
    EVALUATIONS = "evaluations"
    TARGET = "target"
    CALLBACK = "callback"
    OPTIMIZER = "optimizer"


@dataclass(frozen=True)
class GenerationInfo:
    """What a progress callback receives after every generation (0 = initial population).

    Attributes
    ----------
    generation : int
        Generations completed (0 after the initial population).
    evaluations : int
        Objective evaluations so far (each candidate counts one, whether or not it was
        stopped early).
    best : float
        Best objective so far (exact).
    median : float
        Median objective of the current population (DE) or of the personal bests (PSO).
    elapsed_s : float
        Wall time since the start of the run.
    """

    generation: int
    evaluations: int
    best: float
    median: float
    elapsed_s: float


ProgressCallback = Callable[[GenerationInfo], Optional[bool]]


def accepts_thresholds(objective: Callable[..., Any]) -> bool:
    """Whether ``objective`` can be called as ``objective(X, thresholds=...)``.

    True when the signature has a parameter named ``thresholds`` or a ``**kwargs``;
    an object may also declare it with a boolean attribute ``accepts_thresholds``.
    """
    flag = getattr(objective, "accepts_thresholds", None)
    if isinstance(flag, bool):
        return flag
    try:
        sig = inspect.signature(objective)
    except (TypeError, ValueError):
        return False
    for p in sig.parameters.values():
        if p.kind is inspect.Parameter.VAR_KEYWORD:
            return True
        if p.name == "thresholds" and p.kind in (
            inspect.Parameter.KEYWORD_ONLY,
            inspect.Parameter.POSITIONAL_OR_KEYWORD,
        ):
            return True
    return False


def evaluate(
    objective: Callable[..., Any],
    X: np.ndarray,
    thresholds: np.ndarray | None,
    use_thresholds: bool,
) -> np.ndarray:
    """Call a batched objective and sanitise its output.

    Parameters
    ----------
    objective : callable
        ``objective(X) -> (P,)`` or ``objective(X, thresholds=t) -> (P,)``; an objective
        with an integer attribute ``n_objectives = m > 1`` (a multi-objective
        :class:`~agclab.tuning.problem.TuningProblem`) returns ``(P, m)``.
    X : ndarray, shape (P, D)
        Candidates.
    thresholds : ndarray, shape (P,), or None
        Per-candidate thresholds, passed only when ``use_thresholds`` is true and not
        None.
    use_thresholds : bool
        Whether the objective supports the ``thresholds`` keyword.

    Returns
    -------
    ndarray, shape (P,) or (P, m), float64
        The values, with NaN replaced by ``+inf``.

    Raises
    ------
    TuningError
        If the objective returns the wrong shape or a value of ``-inf``.
    """
    if use_thresholds and thresholds is not None:
        out = objective(X, thresholds=thresholds)
    else:
        out = objective(X)
    m = getattr(objective, "n_objectives", 1)
    m = int(m) if isinstance(m, (int, np.integer)) and not isinstance(m, bool) else 1
    vals = np.array(out, dtype=np.float64, copy=True)
    if m == 1:
        vals = vals.reshape(-1)
    want = (X.shape[0],) if m == 1 else (X.shape[0], m)
    if vals.shape != want:
        raise TuningError(
            f"objective returned shape {np.shape(out)} for a population of {X.shape[0]}; "
            f"expected {want}"
        )
    vals[np.isnan(vals)] = np.inf
    if np.any(vals == -np.inf):
        raise TuningError("objective returned -inf; values must be finite or +inf")
    return vals


def check_bounds(lower: Any, upper: Any) -> tuple[np.ndarray, np.ndarray]:
    """Validate bounds and return them as float64 arrays of shape (D,).

    Raises
    ------
    TuningError
        If the shapes differ, a bound is not finite, or ``lower > upper`` somewhere.
    """
    lo = np.array(lower, dtype=np.float64).reshape(-1)
    hi = np.array(upper, dtype=np.float64).reshape(-1)
    if lo.shape != hi.shape or lo.size == 0:
        raise TuningError(
            f"bounds: lower has {lo.size} entries and upper {hi.size}; need the same number >= 1"
        )
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise TuningError("bounds: every lower and upper bound must be finite")
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        j = int(bad[0])
        raise TuningError(f"bounds: lower[{j}] = {lo[j]} is above upper[{j}] = {hi[j]}")
    return lo, hi


def apply_bounds(
    V: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    mode: BoundHandling,
    base: np.ndarray | None = None,
    u: np.ndarray | None = None,
) -> np.ndarray:
    """Bring every component of ``V`` back into ``[lower, upper]`` (pure function).

    Parameters
    ----------
    V : ndarray, shape (P, D)
        Mutant (donor) or trial vectors.
    lower, upper : ndarray, shape (D,)
        Bounds.
    mode : BoundHandling
        The rule, see :class:`BoundHandling`.
    base : ndarray, shape (P, D), optional
        The base vectors (needed by ``BOUNCE_BACK``), assumed inside the bounds.
    u : ndarray, shape (P, D), optional
        Uniform numbers in [0, 1) (needed by ``BOUNCE_BACK`` and ``RANDOM``).

    Returns
    -------
    ndarray, shape (P, D)
        A new array inside the bounds; components already inside are unchanged.
    """
    below = V < lower
    above = V > upper
    if not (below.any() or above.any()):
        return V.copy()
    if mode is BoundHandling.CLIP:
        return np.clip(V, lower, upper)
    if mode is BoundHandling.REFLECT:
        w = upper - lower
        with np.errstate(invalid="ignore", divide="ignore"):
            y = np.mod(V - lower, 2.0 * w)
            y = np.where(y > w, 2.0 * w - y, y)
            R = np.where(w > 0, lower + y, lower)
        out = np.where(below | above, R, V)
        return np.clip(out, lower, upper)  # guard against rounding at the edges
    if mode is BoundHandling.BOUNCE_BACK:
        if base is None or u is None:
            raise TuningError("bounce-back bound handling needs the base vectors and uniforms")
        out = np.where(below, base + u * (lower - base), V)
        out = np.where(above, base + u * (upper - base), out)
        return np.clip(out, lower, upper)
    if mode is BoundHandling.RANDOM:
        if u is None:
            raise TuningError("random bound handling needs uniforms")
        R = lower + u * (upper - lower)
        return np.where(below | above, R, V)
    raise TuningError(f"unknown bound handling {mode!r}")


def agclab_version() -> str:
    """agclab's version as records write it: :data:`agclab._version.__version__` (what
    ``agclab.__version__`` is), else the installed distribution's, else ``"unknown"``."""
    v = getattr(_version, "__version__", None)
    if isinstance(v, str) and v:
        return v
    try:
        from importlib.metadata import version

        return version("agclab")
    except Exception:  # pragma: no cover - not installed and no version file
        return "unknown"


def finite_or_none(x: float) -> float | None:
    """``x`` as a float, or None when it is not finite (strict JSON has no inf)."""
    x = float(x)
    return x if math.isfinite(x) else None


def none_to_inf(x: Any) -> float:
    """Inverse of :func:`finite_or_none`: None becomes ``+inf``."""
    return math.inf if x is None else float(x)


def make_rng(seed: int | np.random.Generator | None) -> tuple[np.random.Generator, int | None]:
    """A Generator and the integer seed to record (None when a Generator was passed)."""
    if isinstance(seed, np.random.Generator):
        return seed, None
    if seed is None:
        seed = int(np.random.SeedSequence().generate_state(1, np.uint32)[0])
    seed = int(seed)
    if seed < 0:
        raise TuningError(f"seed: {seed} is negative; use an integer >= 0")
    return np.random.default_rng(seed), seed
