r"""Differential evolution (Storn and Price, 1997) on a batched objective.

The default is DE/rand/1/bin with the settings of the paper (spec section 5):
NP = 50, 100 generations, F = 0.5, CR = 0.98.

Algorithm
---------
Initialisation draws :math:`x_{j,i,0} = l_j + U_{ij}(0,1)\,(u_j - l_j)` and evaluates
the NP vectors.  Each generation :math:`g = 1 \dots G` then builds, for every target
:math:`i`, a mutant

.. math::

    \text{rand/1:}\quad & v_i = x_{r_1} + F\,(x_{r_2} - x_{r_3}) \\
    \text{best/1:}\quad & v_i = x_{best} + F\,(x_{r_1} - x_{r_2}) \\
    \text{current-to-best/1:}\quad & v_i = x_i + F\,(x_{best} - x_i) + F\,(x_{r_1} - x_{r_2})

with :math:`r_1, r_2, r_3` distinct, uniformly drawn and different from :math:`i`,
repairs it into the bounds (:class:`~agclab.tuning.base.BoundHandling`, the base
vector being :math:`x_{r_1}`, :math:`x_{best}` or :math:`x_i`), crosses it over
binomially

.. math::

    u_{j,i} = \begin{cases} v_{j,i} & \text{if } U_{ij}(0,1) \le CR \text{ or } j = j_{rand,i}\\
                            x_{j,i} & \text{otherwise,}\end{cases}

and keeps the trial when it is no worse, :math:`x_i \leftarrow u_i` if
:math:`f(u_i) \le f(x_i)` (synchronous generations: the whole trial population is
evaluated in one call, with the parents' values as early-termination thresholds, see
:mod:`agclab.tuning.base`).

Scale factor
------------
``FMode.CONSTANT``: :math:`F`.  ``FMode.DITHER``: one :math:`F \sim U(F_{lo}, F_{hi})`
per generation (Das et al. 2005); ``FMode.DITHER_INDIVIDUAL``: one per target vector.
``FMode.FUZZY``: the fuzzy-adapted F of the paper's pseudocode.  Its equations (11)-(12)
are garbled in the published text, so agclab implements the system they describe: a
zero-order Sugeno system whose single input is the progress :math:`p = g / G` with three
triangular sets EARLY = (0, 0, 0.5), MIDDLE = (0, 0.5, 1), LATE = (0.5, 1, 1) and
singleton outputs :math:`(F_e, F_m, F_l)` (default 0.8, 0.5, 0.3), defuzzified as the
weighted average

.. math:: F(p) = \frac{\sum_k \mu_k(p)\, F_k}{\sum_k \mu_k(p)},

which falls piecewise linearly from :math:`F_e` at the start through :math:`F_m` at
mid-run to :math:`F_l` at the end: large steps to explore first, small ones to refine.

Random stream
-------------
Per generation, in this order: the F draws (dither only), the index draws (one
``integers`` call per index column), ``random((NP, D))`` for crossover,
``integers(0, D, NP)`` for :math:`j_{rand}`, and ``random((NP, D))`` for bound handling
(``BOUNCE_BACK`` and ``RANDOM`` only).  A seed therefore fixes the run to the bit for a
given agclab and NumPy version.

Evaluation count
----------------
Exactly :math:`NP + NP \cdot G` without a target or evaluation budget (5050 for the
paper's settings).  With ``max_evaluations = E`` (E >= NP) the last generation evaluates
only its first ``E - evaluations`` trials (the others keep their parents), so a run uses
exactly :math:`\min(E, NP\,(G + 1))`; a ``target`` stops after the first generation
whose best is at or below it.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Generator, Sequence

import numpy as np

from agclab.tuning.base import (
    BoundHandling,
    ProgressCallback,
    TuningError,
    apply_bounds,
)
from agclab.tuning.driver import PopulationSearch, run_steps, population_steps, variable_names
from agclab.tuning.optimizer import GenerationSettings, _is_int
from agclab.tuning.result import Optimizer, RunResult

__all__ = [
    "Strategy",
    "FMode",
    "DESettings",
    "differential_evolution",
    "de_steps",
    "de_trials",
    "sample_indices",
    "mutation",
    "binomial_crossover",
    "selection",
    "fuzzy_f",
]


class Strategy(enum.Enum):
    """DE mutation strategy (all with binomial crossover)."""

    RAND_1_BIN = "rand/1/bin"
    BEST_1_BIN = "best/1/bin"
    CURRENT_TO_BEST_1_BIN = "current-to-best/1/bin"

    @property
    def n_indices(self) -> int:
        """How many random distinct indices the mutation needs."""
        return 3 if self is Strategy.RAND_1_BIN else 2


class FMode(enum.Enum):
    """How the scale factor F is chosen each generation."""

    CONSTANT = "constant"
    DITHER = "dither"
    DITHER_INDIVIDUAL = "dither-individual"
    FUZZY = "fuzzy"


@dataclass(frozen=True)
class DESettings(GenerationSettings):
    r"""Settings of a DE run (defaults: the paper's DE/rand/1/bin); family ``"de"``.

    Parameters
    ----------
    pop_size : int
        NP, the population size (>= 4 for rand/1, >= 3 otherwise).
    generations : int
        G, the generation budget (>= 0).
    F : float
        Scale factor for ``FMode.CONSTANT``, in (0, 2].
    CR : float
        Crossover rate, in [0, 1].
    strategy : Strategy
        Mutation strategy.
    f_mode : FMode
        Constant, dithered or fuzzy-adapted F.
    dither : (float, float)
        The range of F for the dither modes.
    fuzzy_levels : (float, float, float)
        Singleton outputs (F_early, F_middle, F_late) of the fuzzy F system.
    bounds : BoundHandling
        Repair rule for mutants that leave the bounds; default bounce-back
        (:math:`v' = b + r\,(l - b)` between the base vector and the violated bound),
        which on seed-paper gave the lowest median ITAE of the four rules for FPID + IPFC
        and ties for I + IPFC (docs/tuning.md).
    max_evaluations : int or None
        Evaluation budget (>= pop_size); None for no limit beyond the generations.
    target : float or None
        Stop as soon as the best objective is at or below this value.
    """

    graded_infeasibility: ClassVar[bool] = False  # +inf for a diverged candidate (see OptimizerSettings)

    pop_size: int = 50
    generations: int = 100
    F: float = 0.5
    CR: float = 0.98
    strategy: Strategy = Strategy.RAND_1_BIN
    f_mode: FMode = FMode.CONSTANT
    dither: tuple[float, float] = (0.5, 1.0)
    fuzzy_levels: tuple[float, float, float] = (0.8, 0.5, 0.3)
    bounds: BoundHandling = BoundHandling.BOUNCE_BACK
    max_evaluations: int | None = None
    target: float | None = None

    family: ClassVar[str] = Optimizer.DE.value

    def __post_init__(self) -> None:
        s = self
        if not isinstance(s.strategy, Strategy):
            raise TuningError(f"strategy: {s.strategy!r} is not a Strategy")
        if not isinstance(s.f_mode, FMode):
            raise TuningError(f"f_mode: {s.f_mode!r} is not an FMode")
        if not isinstance(s.bounds, BoundHandling):
            raise TuningError(f"bounds: {s.bounds!r} is not a BoundHandling")
        need = s.strategy.n_indices + 1
        if not _is_int(s.pop_size) or s.pop_size < need:
            raise TuningError(
                f"pop_size: {s.pop_size!r}; {s.strategy.value} needs an integer >= {need}"
            )
        if not _is_int(s.generations) or s.generations < 0:
            raise TuningError(f"generations: {s.generations!r}; need an integer >= 0")
        if not (_finite(s.F) and 0.0 < s.F <= 2.0):
            raise TuningError(f"F: {s.F!r}; need a number in (0, 2]")
        if not (_finite(s.CR) and 0.0 <= s.CR <= 1.0):
            raise TuningError(f"CR: {s.CR!r}; need a number in [0, 1]")
        d = tuple(s.dither)
        if len(d) != 2 or not all(_finite(v) for v in d) or not (0.0 < d[0] <= d[1] <= 2.0):
            raise TuningError(f"dither: {s.dither!r}; need (lo, hi) with 0 < lo <= hi <= 2")
        object.__setattr__(self, "dither", (float(d[0]), float(d[1])))
        fl = tuple(s.fuzzy_levels)
        if len(fl) != 3 or not all(_finite(v) and 0.0 < v <= 2.0 for v in fl):
            raise TuningError(
                f"fuzzy_levels: {s.fuzzy_levels!r}; need three numbers in (0, 2]"
            )
        object.__setattr__(self, "fuzzy_levels", tuple(float(v) for v in fl))
        self.check_budget()

    def steps(self, lower: Any, upper: Any, *, seed: int | np.random.Generator | None = None,
              names: Sequence[str] | None = None, callback: ProgressCallback | None = None):
        """:func:`de_steps` with these settings (the :class:`OptimizerSettings` protocol)."""
        return de_steps(lower, upper, self, seed=seed, names=names, callback=callback)


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v)


# --------------------------------------------------------------------------- pure rules


def sample_indices(rng: np.random.Generator, n: int, k: int) -> np.ndarray:
    """For each row ``i`` of a population of ``n``, ``k`` distinct indices, none equal to ``i``.

    Exactly uniform over the ordered k-subsets of ``{0..n-1} \\ {i}``: column ``c`` is
    drawn as ``integers(0, n - 1 - c)`` and mapped past the already excluded indices
    in ascending order.

    Returns
    -------
    ndarray, shape (n, k), int64
    """
    if n < k + 1:
        raise TuningError(f"population of {n} is too small to draw {k} distinct partners")
    out = np.empty((n, k), dtype=np.int64)
    excl = np.arange(n, dtype=np.int64)[:, None]
    for c in range(k):
        r = rng.integers(0, n - 1 - c, size=n, dtype=np.int64)
        for e in range(excl.shape[1]):
            r = r + (r >= excl[:, e])
        out[:, c] = r
        excl = np.sort(np.concatenate([excl, r[:, None]], axis=1), axis=1)
    return out


def mutation(
    X: np.ndarray,
    r: np.ndarray,
    F: float | np.ndarray,
    strategy: Strategy = Strategy.RAND_1_BIN,
    best: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    r"""Mutant vectors of a whole population (pure).

    Parameters
    ----------
    X : ndarray, shape (NP, D)
        Current population.
    r : ndarray, shape (NP, k)
        Random partner indices (k = 3 for rand/1, 2 otherwise).
    F : float or ndarray, shape (NP,)
        Scale factor, one per target or shared.
    strategy : Strategy
        rand/1: :math:`x_{r_1} + F (x_{r_2} - x_{r_3})`;
        best/1: :math:`x_{best} + F (x_{r_1} - x_{r_2})`;
        current-to-best/1: :math:`x_i + F (x_{best} - x_i) + F (x_{r_1} - x_{r_2})`.
    best : int, optional
        Row of the best member (best/1 and current-to-best/1).

    Returns
    -------
    V : ndarray, shape (NP, D)
        Mutants (not yet repaired into the bounds).
    base : ndarray, shape (NP, D)
        The base vector of each mutant (for bounce-back repair).
    """
    Fv = np.asarray(F, dtype=np.float64)
    if Fv.ndim == 1:
        Fv = Fv[:, None]
    if strategy is Strategy.RAND_1_BIN:
        base = X[r[:, 0]]
        return base + Fv * (X[r[:, 1]] - X[r[:, 2]]), base
    if best is None:
        raise TuningError(f"{strategy.value} needs the index of the best member")
    xb = X[best][None, :]
    if strategy is Strategy.BEST_1_BIN:
        base = np.broadcast_to(xb, X.shape).copy()
        return base + Fv * (X[r[:, 0]] - X[r[:, 1]]), base
    if strategy is Strategy.CURRENT_TO_BEST_1_BIN:
        base = X.copy()
        return X + Fv * (xb - X) + Fv * (X[r[:, 0]] - X[r[:, 1]]), base
    raise TuningError(f"unknown strategy {strategy!r}")


def binomial_crossover(
    X: np.ndarray, V: np.ndarray, rand: np.ndarray, jrand: np.ndarray, CR: float
) -> np.ndarray:
    r"""Binomial crossover (pure): :math:`u_{ji} = v_{ji}` if :math:`U_{ij} \le CR` or
    :math:`j = j_{rand,i}`, else :math:`x_{ji}`.

    Parameters
    ----------
    X, V : ndarray, shape (NP, D)
        Targets and mutants.
    rand : ndarray, shape (NP, D)
        Uniform numbers in [0, 1).
    jrand : ndarray, shape (NP,)
        The component each trial takes from its mutant whatever ``rand`` says.
    CR : float
        Crossover rate.

    Returns
    -------
    ndarray, shape (NP, D)
    """
    mask = rand <= CR
    mask[np.arange(X.shape[0]), jrand] = True
    return np.where(mask, V, X)


def selection(f_parent: np.ndarray, f_trial: np.ndarray) -> np.ndarray:
    """Greedy one-to-one selection (pure): True where the trial replaces its parent,
    :math:`f(u_i) \\le f(x_i)`.

    An early-terminated trial returns a value strictly above its parent's, so it is
    rejected exactly as its full value would be.
    """
    return f_trial <= f_parent


def fuzzy_f(progress: float, levels: Sequence[float] = (0.8, 0.5, 0.3)) -> float:
    r"""Fuzzy-adapted scale factor at run progress :math:`p = g/G \in [0, 1]`.

    Zero-order Sugeno system: triangular sets EARLY = (0, 0, 0.5), MIDDLE = (0, 0.5, 1),
    LATE = (0.5, 1, 1) on :math:`p`, singleton outputs ``levels`` =
    :math:`(F_e, F_m, F_l)`, weighted-average defuzzification
    :math:`F = \sum_k \mu_k F_k / \sum_k \mu_k`.
    """
    p = min(max(float(progress), 0.0), 1.0)
    mu_e = max(0.0, 1.0 - p / 0.5)
    mu_m = max(0.0, 1.0 - abs(p - 0.5) / 0.5)
    mu_l = max(0.0, (p - 0.5) / 0.5)
    s = mu_e + mu_m + mu_l
    fe, fm, fl = levels
    return (mu_e * fe + mu_m * fm + mu_l * fl) / s


def _scale_factor(settings: DESettings, rng: np.random.Generator, g: int, n: int):
    m = settings.f_mode
    if m is FMode.CONSTANT:
        return settings.F
    if m is FMode.DITHER:
        lo, hi = settings.dither
        return float(rng.uniform(lo, hi))
    if m is FMode.DITHER_INDIVIDUAL:
        lo, hi = settings.dither
        return rng.uniform(lo, hi, size=n)
    G = max(settings.generations, 1)
    return fuzzy_f(g / G, settings.fuzzy_levels)


# --------------------------------------------------------------------------- run


def differential_evolution(objective: Callable[..., Any], lower: Any, upper: Any,
                           settings: DESettings | None = None, **options: Any) -> RunResult:
    """Minimise a batched objective with differential evolution.

    :func:`~agclab.tuning.driver.run_steps` of :func:`de_steps`.

    Parameters
    ----------
    objective : callable
        ``objective(X) -> (P,)`` or ``objective(X, thresholds=t) -> (P,)``; values
        may be ``+inf``.  See :mod:`agclab.tuning.base` for the threshold contract.
    lower, upper : array_like, shape (D,)
        Finite bounds; the population never leaves them.
    settings : DESettings, optional
        Defaults to the paper's DE/rand/1/bin.
    **options
        Keyword only, as :func:`~agclab.tuning.driver.run_steps`: ``seed`` (int or
        Generator; the same seed gives the same run), ``names`` (variable names),
        ``init`` (array (k, D): vectors that replace the first k random initial members,
        k <= NP), ``callback`` (called with a :class:`~agclab.tuning.base.GenerationInfo`
        after every generation; True stops the run), ``accepts_thresholds`` (force whether
        ``objective`` receives ``thresholds=``).

    Returns
    -------
    RunResult
    """
    return run_steps(de_steps, objective, lower, upper, settings, **options)


def de_steps(lower: Any, upper: Any, settings: DESettings | None = None, *, init: Any = None,
             **options: Any) -> Generator[tuple[np.ndarray, np.ndarray | None], np.ndarray, RunResult]:
    """Differential evolution as an ask/tell generator (what :func:`differential_evolution`
    runs).

    Yields ``(X, thresholds)``: the candidates to evaluate and, for trials, their
    parents' values (``None`` for the initial population); receives their values
    (``+inf`` for infeasible, NaN already replaced); returns the :class:`RunResult`.
    ``init`` and the keyword ``options`` (``seed``, ``names``, ``callback``) as
    :func:`~agclab.tuning.driver.run_steps`.
    """
    s = settings if settings is not None else DESettings()
    return (yield from population_steps(lambda rng, lo, hi: _DESearch(rng, lo, hi, s, init), Optimizer.DE, s,
                                        lower, upper, **options))


def de_trials(rng: np.random.Generator, X: np.ndarray, fX: np.ndarray, g: int,
              lo: np.ndarray, hi: np.ndarray, settings: DESettings) -> np.ndarray:
    """The trial vectors of generation ``g`` (mutation, bound repair, binomial crossover).

    Draws from ``rng`` in the documented order (module docstring, "Random stream"): the F
    draws, the partner indices, the crossover uniforms, :math:`j_{rand}` and the
    bound-handling uniforms.

    Returns
    -------
    ndarray, shape (NP, D)
    """
    s = settings
    NP, D = X.shape
    F = _scale_factor(s, rng, g, NP)
    r = sample_indices(rng, NP, s.strategy.n_indices)
    best = int(np.argmin(fX))
    V, base = mutation(X, r, F, s.strategy, best)
    cr_rand = rng.random((NP, D))
    jrand = rng.integers(0, D, size=NP)
    u = rng.random((NP, D)) if s.bounds in (BoundHandling.BOUNCE_BACK, BoundHandling.RANDOM) else None
    V = apply_bounds(V, lo, hi, s.bounds, base=base, u=u)
    return binomial_crossover(X, V, cr_rand, jrand, s.CR)


class _DESearch(PopulationSearch):
    """DE's update maths for the generation driver: trials with the parents' values as
    thresholds, greedy one-to-one selection."""

    def __init__(self, rng, lo, hi, settings: DESettings, init):
        super().__init__(rng, lo, hi, settings.pop_size, init)
        self.s = settings

    def start(self, f):
        self.fX = f

    def trials(self, g):
        return de_trials(self.rng, self.X, self.fX, g, self.lo, self.hi, self.s), self.fX

    def accept(self, U, fU):
        n = fU.shape[0]
        idx = np.flatnonzero(selection(self.fX[:n], fU))
        self.X[idx] = U[idx]
        self.fX[idx] = fU[idx]

    def kept(self):
        return self.X, self.fX


_names = variable_names  # the name older callers import
