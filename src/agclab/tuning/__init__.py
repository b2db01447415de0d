"""Tuners: differential evolution, particle swarm optimisation, and any other optimiser.

The optimisers (:func:`differential_evolution`, :func:`particle_swarm`, or any settings
object through :func:`minimize`) minimise a batched objective ``f(X: (P, D)) -> (P,)``
within bounds and return a :class:`RunResult`.  :mod:`agclab.tuning.problem` turns an
AGC system, controller and objective into such a function; :mod:`agclab.tuning.study`
runs many seeded runs; :mod:`agclab.tuning.optimizer` is the protocol by which other
optimisers plug in (:mod:`agclab.tuning.adapters`: nevergrad, pymoo, cma; a user's own,
see ``examples/custom_optimizer.py``); :mod:`agclab.tuning.benchmark` compares
optimisers fairly; :mod:`agclab.tuning.pareto` holds the multi-objective side (a
problem with several ``objectives``, NSGA-II/III, Pareto fronts and their knee).
"""

from agclab.tuning.base import BoundHandling, GenerationInfo, StopReason, TuningError
from agclab.tuning.de import (
    DESettings,
    FMode,
    Strategy,
    binomial_crossover,
    differential_evolution,
    fuzzy_f,
    mutation,
    sample_indices,
    selection,
)
from agclab.tuning.pso import (
    PSOSettings,
    PSOVariant,
    inertia_weight,
    particle_swarm,
    pso_position,
    pso_velocity,
)
from agclab.tuning.result import Optimizer, RunResult
from agclab.tuning.optimizer import (
    AskTell,
    AskTellSettings,
    OptimizerSettings,
    ask_tell_steps,
    optimizer_families,
    register_optimizer,
    resolve_settings,
    settings_class,
    settings_for,
    settings_from_dict,
)
from agclab.tuning.problem import Aggregate, TuningProblem, build_problem
from agclab.tuning.study import RunPool, StudyError, StudyResult, Summary, derive_seeds, load_study, run_study
from agclab.tuning.compare import Comparison, compare_dirs, compare_values
from agclab.tuning.pareto import ParetoArchive, ParetoRunResult, knee_index, non_dominated
from agclab.tuning.study_result import ParetoStudyResult

__all__ = [
    "BoundHandling",
    "GenerationInfo",
    "StopReason",
    "TuningError",
    "DESettings",
    "FMode",
    "Strategy",
    "binomial_crossover",
    "differential_evolution",
    "fuzzy_f",
    "mutation",
    "sample_indices",
    "selection",
    "PSOSettings",
    "PSOVariant",
    "inertia_weight",
    "particle_swarm",
    "pso_position",
    "pso_velocity",
    "Optimizer",
    "RunResult",
    "AskTell",
    "AskTellSettings",
    "OptimizerSettings",
    "ask_tell_steps",
    "optimizer_families",
    "register_optimizer",
    "resolve_settings",
    "settings_class",
    "settings_for",
    "settings_from_dict",
    "Aggregate",
    "TuningProblem",
    "build_problem",
    "StudyError",
    "StudyResult",
    "Summary",
    "derive_seeds",
    "load_study",
    "run_study",
    "RunPool",
    "Comparison",
    "compare_dirs",
    "compare_values",
    "ParetoArchive",
    "ParetoRunResult",
    "ParetoStudyResult",
    "knee_index",
    "non_dominated",
    "minimize",
]


def minimize(objective, lower, upper, optimizer=None, settings=None, *, seed=None, names=None,
             callback=None, accepts_thresholds=None, init=None):
    """Minimise a batched objective with any optimiser; returns a :class:`RunResult`.

    Parameters
    ----------
    objective : callable
        ``objective(X) -> (P,)``, optionally with ``thresholds=``.
    lower, upper : array_like, shape (D,)
    optimizer : Optimizer or str, optional
        The family (default DE) when ``settings`` is not given; else it must match it.
    settings : OptimizerSettings, optional
        :class:`DESettings`, :class:`PSOSettings`, an adapter's
        (:mod:`agclab.tuning.adapters`) or a user's settings; default: the family's
        defaults.
    seed, names, callback, accepts_thresholds
        As :func:`differential_evolution`.
    init : array_like, optional
        Initial members (DE and PSO only).

    Returns
    -------
    RunResult, or ParetoRunResult for settings with ``n_objectives > 1`` (then
    ``objective`` returns ``(P, m)`` and declares ``n_objectives = m``).
    """
    s = resolve_settings(optimizer, settings)
    if isinstance(s, DESettings):
        return differential_evolution(objective, lower, upper, s, seed=seed, names=names, init=init,
                                      callback=callback, accepts_thresholds=accepts_thresholds)
    if isinstance(s, PSOSettings):
        return particle_swarm(objective, lower, upper, s, seed=seed, names=names, init=init,
                              callback=callback, accepts_thresholds=accepts_thresholds)
    if init is not None:
        raise TuningError(f"init: {s.label} takes no initial members (DE and PSO do)")
    from agclab.tuning.base import accepts_thresholds as _acc
    from agclab.tuning.driver import drive

    use_thr = _acc(objective) if accepts_thresholds is None else bool(accepts_thresholds)
    return drive(s.steps(lower, upper, seed=seed, names=names, callback=callback), objective, use_thr)
