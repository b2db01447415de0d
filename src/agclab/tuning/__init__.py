"""Tuners: differential evolution and particle swarm optimisation.

The optimisers (:func:`differential_evolution`, :func:`particle_swarm`) minimise a
batched objective ``f(X: (P, D)) -> (P,)`` within bounds and return a
:class:`RunResult`.  :mod:`agclab.tuning.problem` turns an AGC system, controller and
objective into such a function; :mod:`agclab.tuning.study` runs many seeded runs.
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
from agclab.tuning.problem import Aggregate, TuningProblem, build_problem
from agclab.tuning.study import StudyError, StudyResult, Summary, derive_seeds, load_study, run_study
from agclab.tuning.compare import Comparison, compare_dirs, compare_values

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
    "Aggregate",
    "TuningProblem",
    "build_problem",
    "StudyError",
    "StudyResult",
    "Summary",
    "derive_seeds",
    "load_study",
    "run_study",
    "Comparison",
    "compare_dirs",
    "compare_values",
    "minimize",
]


def minimize(objective, lower, upper, optimizer=Optimizer.DE, settings=None, **kwargs):
    """Run DE or PSO: ``differential_evolution`` or ``particle_swarm`` by ``optimizer``."""
    if optimizer is Optimizer.DE:
        return differential_evolution(objective, lower, upper, settings, **kwargs)
    if optimizer is Optimizer.PSO:
        return particle_swarm(objective, lower, upper, settings, **kwargs)
    raise TuningError(f"optimizer: {optimizer!r} is not an Optimizer")
