"""The generation driver every optimiser run goes through (DE, PSO and the ask/tell path).

A run is a loop of batches: ask for candidates, have them evaluated, book the values,
decide whether to go on.  Everything in that loop but the optimiser's own update maths is
the same for :func:`~agclab.tuning.de.de_steps`, :func:`~agclab.tuning.pso.pso_steps` and
:func:`~agclab.tuning.optimizer.ask_tell_steps`, and lives here:

* the stopping rules, in this order before each batch after the first: the generation
  budget (``GENERATIONS``), the evaluation budget (``EVALUATIONS``, also checked before
  the first batch), the optimiser's own ``stop()`` (``OPTIMIZER``); after each batch: the
  target (``TARGET``), the progress callback (``CALLBACK``) and a batch cut by the
  evaluation budget (``EVALUATIONS``);
* the exact evaluation count (the last batch is cut to what is left of the budget, and
  its thresholds with it);
* the progress callback (:class:`~agclab.tuning.base.GenerationInfo` after every batch,
  generation 0 being the first);
* the result's common fields (optimiser, names, counts, stop reason, settings, bounds,
  seed, wall time, version).

What differs is a :class:`Search`: how a batch is asked for (DE's trial vectors, PSO's
moved particles, an ask/tell object's ``ask()``), how its values are booked (DE's
selection, PSO's personal bests, the best-candidate or Pareto bookkeeping of the ask/tell
path) and what the result holds.  :class:`PopulationSearch` is the part DE and PSO share:
the uniform initial population and the history of the kept population.

The driver is a generator (:func:`run_generations`), so that the runs stay ask/tell
generators for :func:`drive` and :func:`agclab.tuning.lockstep.run_lockstep`.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any, Callable, Generator, Sequence

import numpy as np

from agclab.tuning.base import (
    INFEASIBLE,
    GenerationInfo,
    ProgressCallback,
    StopReason,
    TuningError,
    accepts_thresholds as takes_thresholds,  # the keyword of run_steps has the function's name
    agclab_version,
    check_bounds,
    evaluate,
    make_rng,
)
from agclab.tuning.result import RunResult

__all__ = ["Search", "PopulationSearch", "run_generations", "population_steps", "initial_population", "variable_names",
           "drive", "record_steps", "run_steps"]

Request = tuple[np.ndarray, "np.ndarray | None"]


class Search:
    """One run's update maths as the driver sees it (subclass and implement the methods).

    Attributes ``best`` and ``median`` (after the first :meth:`told`) are the values the
    target and the progress callback see.
    """

    best: float
    median: float

    def ask(self, g: int) -> Request:
        """The batch of generation ``g`` (0 = the first) and its thresholds (or None); the
        driver evaluates its first rows only when the budget is short."""
        raise NotImplementedError

    def told(self, X: np.ndarray, values: Any, evaluations: int) -> Any:
        """Book the values of the batch ``X`` (the rows evaluated); ``evaluations``: the
        count so far.  Returns the values as booked (what :meth:`tell` receives)."""
        raise NotImplementedError

    def tell(self, X: np.ndarray, values: Any) -> None:
        """The whole batch ``X`` and its values, once the run goes on (default: nothing)."""

    def stop(self) -> bool:
        """Whether the optimiser ends the run itself before the next batch (default: no)."""
        return False

    def result(self, **common: Any) -> Any:
        """The run's result, given the fields every result has."""
        raise NotImplementedError


def run_generations(search: Search, *, optimizer: Any, settings: Any, names: tuple[str, ...],
                lower: np.ndarray, upper: np.ndarray, seed: int | None, t0: float,
                callback: ProgressCallback | None = None,
                generations: int | None = None) -> Generator[Request, Any, Any]:
    """Drive ``search`` as an ask/tell generator; return its result.

    Parameters
    ----------
    search : Search
    optimizer, settings, names, lower, upper, seed
        Recorded in the result as they are.
    t0 : float
        ``time.perf_counter()`` at the start of the run (progress and wall time).
    callback : callable, optional
        Progress callback; returning True stops the run.
    generations : int, optional
        Batches after the first at most (None: no such limit).  ``settings.max_evaluations``
        (int or None) and ``settings.target`` (float or None) are the other budgets.

    Yields
    ------
    (X, thresholds)
        Each batch, cut to the evaluation budget, with its thresholds cut alike.
    """
    E = settings.max_evaluations
    E = None if E is None else int(E)
    target = settings.target
    evals = 0
    g = -1  # batches so far, less one
    while True:
        if g >= 0 and generations is not None and g >= generations:
            reason = StopReason.GENERATIONS
            break
        if E is not None and evals >= E:
            reason = StopReason.EVALUATIONS
            break
        if g >= 0 and search.stop():
            reason = StopReason.OPTIMIZER
            break
        X, thr = search.ask(g + 1)
        n = X.shape[0] if E is None else min(X.shape[0], E - evals)
        f = yield X[:n], (None if thr is None else thr[:n])
        evals += n
        g += 1
        f = search.told(X[:n], f, evals)
        if target is not None and search.best <= target:
            reason = StopReason.TARGET
            break
        if callback is not None and callback(GenerationInfo(
                g, evals, search.best, search.median, time.perf_counter() - t0)):
            reason = StopReason.CALLBACK
            break
        if n < X.shape[0]:
            reason = StopReason.EVALUATIONS
            break  # the budget cut this batch: the run is over, the partial batch is not told
        search.tell(X, f)
    return search.result(
        optimizer=optimizer,
        names=names,
        evaluations=int(evals),
        stop_reason=reason,
        settings=settings,
        lower=tuple(float(v) for v in lower),
        upper=tuple(float(v) for v in upper),
        seed=seed,
        wall_s=time.perf_counter() - t0,
        version=agclab_version(),
    )


def initial_population(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, size: int,
                       init: Any = None) -> np.ndarray:
    """``size`` vectors uniform in ``[lo, hi]`` (one ``random((size, D))`` draw), the first
    k replaced by ``init`` (shape (k, D), k <= size, clipped into the bounds)."""
    D = lo.size
    X = lo + rng.random((size, D)) * (hi - lo)
    if init is not None:
        I = np.atleast_2d(np.asarray(init, dtype=np.float64))
        if I.shape[1] != D or I.shape[0] > size:
            raise TuningError(f"init: shape {I.shape}; need (k, {D}) with k <= {size}")
        X[: I.shape[0]] = np.clip(I, lo, hi)
    return X


class PopulationSearch(Search):
    """What DE and PSO share: a first batch drawn uniformly in the bounds
    (:func:`initial_population`), then one batch a generation from :meth:`trials`, booked by
    :meth:`accept`; the history is that of the kept population (:meth:`kept`: DE's members,
    PSO's personal bests), whose best is the run's result.

    Subclasses implement :meth:`start`, :meth:`trials`, :meth:`accept` and :meth:`kept`.
    """

    def __init__(self, rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, size: int,
                 init: Any = None):
        self.rng, self.lo, self.hi = rng, lo, hi
        self.X = initial_population(rng, lo, hi, size, init)
        self.hist_b: list[float] = []
        self.hist_m: list[float] = []
        self.hist_e: list[int] = []

    # the update maths
    def start(self, f: np.ndarray) -> None:
        """Book the values of the initial population ``self.X``."""
        raise NotImplementedError

    def trials(self, g: int) -> Request:
        """The candidates of generation ``g >= 1`` and their thresholds."""
        raise NotImplementedError

    def accept(self, X: np.ndarray, f: np.ndarray) -> None:
        """Book the values ``f`` of the first ``len(f)`` candidates ``X`` of :meth:`trials`."""
        raise NotImplementedError

    def kept(self) -> tuple[np.ndarray, np.ndarray]:
        """The kept vectors and their values (the history and the result are theirs)."""
        raise NotImplementedError

    # the Search protocol
    @property
    def best(self) -> float:
        return self.hist_b[-1]

    @property
    def median(self) -> float:
        return self.hist_m[-1]

    def ask(self, g: int) -> Request:
        return (self.X, None) if g == 0 else self.trials(g)

    def told(self, X: np.ndarray, values: Any, evaluations: int) -> Any:
        if self.hist_e:
            self.accept(X, values)
        else:
            self.start(values)
        f = self.kept()[1]
        self.hist_b.append(float(f.min()))
        self.hist_m.append(float(np.median(f)))
        self.hist_e.append(evaluations)
        return values

    def result(self, **common: Any):
        X, f = self.kept()
        ib = int(np.argmin(f))
        return RunResult(
            x=tuple(float(v) for v in X[ib]),
            objective=float(f[ib]),
            generations=len(self.hist_e) - 1,
            history_best=tuple(self.hist_b),
            history_median=tuple(self.hist_m),
            history_evaluations=tuple(int(e) for e in self.hist_e),
            **common,
        )


def population_steps(make_search: Callable[[np.random.Generator, np.ndarray, np.ndarray], Search],
                     optimizer: Any, settings: Any, lower: Any, upper: Any, *,
                     seed: int | np.random.Generator | None = None,
                     names: Sequence[str] | None = None,
                     callback: ProgressCallback | None = None) -> Generator[Request, Any, Any]:
    """A DE or PSO run: the seed (:func:`~agclab.tuning.base.make_rng`), the bounds and the
    names checked, then ``make_search(rng, lower, upper)`` driven by :func:`run_generations`
    for at most ``settings.generations`` generations."""
    t0 = time.perf_counter()
    rng, seed_used = make_rng(seed)
    lo, hi = check_bounds(lower, upper)
    names_t = variable_names(names, lo.size)
    return (yield from run_generations(
        make_search(rng, lo, hi), optimizer=optimizer, settings=settings, names=names_t,
        lower=lo, upper=hi, seed=seed_used, t0=t0, callback=callback, generations=settings.generations))


def variable_names(names: Sequence[str] | None, D: int) -> tuple[str, ...]:
    """``names`` as a tuple of D distinct strings (default ``x0, x1, ...``)."""
    if names is None:
        return tuple(f"x{j}" for j in range(D))
    t = tuple(str(n) for n in names)
    if len(t) != D:
        raise TuningError(f"names: {len(t)} names for {D} variables")
    if len(set(t)) != D:
        raise TuningError("names: duplicate variable names")
    return t


# --------------------------------------------------------------------------- one run


def run_steps(steps: Callable[..., Generator[Request, Any, Any]], objective: Callable[..., Any], lower: Any,
              upper: Any, settings: Any = None, *, seed: int | np.random.Generator | None = None,
              names: Sequence[str] | None = None, init: Any = None, callback: ProgressCallback | None = None,
              accepts_thresholds: bool | None = None) -> Any:
    """Minimise a batched objective with an ask/tell optimiser (what
    :func:`~agclab.tuning.de.differential_evolution` and
    :func:`~agclab.tuning.pso.particle_swarm` run).

    Parameters
    ----------
    steps : callable
        ``steps(lower, upper, settings, seed=, names=, init=, callback=)``, the optimiser's
        generator: :func:`~agclab.tuning.de.de_steps` or :func:`~agclab.tuning.pso.pso_steps`.
    objective : callable
        ``objective(X) -> (P,)`` or ``objective(X, thresholds=t) -> (P,)``; values
        may be ``+inf``.  See :mod:`agclab.tuning.base` for the threshold contract.
    lower, upper : array_like, shape (D,)
        Finite bounds; the population never leaves them.
    settings : DESettings or PSOSettings, optional
        The optimiser's settings (None: its defaults, the paper's DE/rand/1/bin for DE).
    seed : int or numpy.random.Generator, optional
        Seed of ``numpy.random.default_rng``; the same seed gives the same run.
    names : sequence of str, optional
        Variable names (default ``x0, x1, ...``).
    init : array_like, shape (k, D), optional
        Vectors that replace the first k random initial members (clipped into the
        bounds; k <= the population); the random draws are made regardless.
    callback : callable, optional
        Called with a :class:`~agclab.tuning.base.GenerationInfo` after the initial
        population and every generation; returning True stops the run.
    accepts_thresholds : bool, optional
        Force whether ``objective`` receives ``thresholds=``; detected when None.

    Returns
    -------
    RunResult
    """
    use_thr = takes_thresholds(objective) if accepts_thresholds is None else bool(accepts_thresholds)
    return drive(steps(lower, upper, settings, seed=seed, names=names, init=init, callback=callback), objective,
                 use_thr)


def drive(steps, objective: Callable[..., Any], use_thresholds: bool):
    """Run an optimiser's ask/tell generator against ``objective``; return its result.

    The optimisers are written as generators (``de_steps``, ``pso_steps``,
    :meth:`agclab.tuning.optimizer.OptimizerSettings.steps`) that yield
    ``(X, thresholds)`` evaluation requests and receive the values; this loop answers
    each request with one call of :func:`evaluate` (the generator runs inside
    :func:`record_steps`).  :mod:`agclab.tuning.lockstep` answers the requests of
    several runs with one batched call instead.
    """
    steps = record_steps(steps)
    try:
        X, thr = next(steps)
        while True:
            X, thr = steps.send(evaluate(objective, X, thr, use_thresholds))
    except StopIteration as stop:
        return stop.value


def record_steps(steps):
    """Wrap an optimiser generator: exact per-evaluation best-so-far, safe thresholds.

    Passes every request and value through unchanged except for two things:

    * a threshold below the best value seen so far is raised to it.  A value above its
      threshold may be a lower bound of the true value (the contract of :mod:`agclab.tuning.base`); with every
      threshold at or above the best so far, such a value can never become the best, so
      the best-so-far curve and the run's result are exact.  DE's thresholds (the
      parents' values) and PSO's (the personal bests) are never below the best, so for
      them nothing changes;
    * the returned :class:`~agclab.tuning.result.RunResult` gets ``improvements``: the
      ``(evaluation number, value)`` pairs at which the best so far fell (evaluation
      numbers count from 1 in the order of the requests and of the rows within each);
    * values at or above :data:`INFEASIBLE` (graded penalties of diverged candidates) are
      ``+inf`` in the improvements and in the result's objective and histories.
    """
    best = math.inf
    n = 0
    imp: list[tuple[int, float]] = []
    try:
        X, thr = next(steps)
        while True:
            if thr is not None:
                thr = np.maximum(np.asarray(thr, dtype=np.float64), best)
            vals = yield X, thr
            v = np.asarray(vals, dtype=np.float64)
            v = np.where(v >= INFEASIBLE, np.inf, v)  # a graded penalty is not a value
            if v.ndim == 1 and v.size:  # one objective (a multi-objective run has no curve)
                run = np.minimum.accumulate(np.minimum(v, best))
                prev = np.concatenate([[best], run[:-1]])
                for i in np.flatnonzero(run < prev):
                    imp.append((n + int(i) + 1, float(run[i])))
                best = float(run[-1])
            n += v.size
            X, thr = steps.send(vals)
    except StopIteration as stop:
        res = stop.value
        if isinstance(res, RunResult):
            def clean(x):
                return math.inf if x >= INFEASIBLE else x

            res = replace(res, improvements=tuple(imp), objective=clean(res.objective),
                          history_best=tuple(clean(x) for x in res.history_best),
                          history_median=tuple(clean(x) for x in res.history_median))
        return res
