r"""pymoo: its algorithms through a vectorised ``Problem`` and pymoo's ask/tell interface.

``--optimizer pymoo:NAME`` (``PymooSettings(algorithm=NAME)``, ``NAME`` in
:data:`PYMOO_ALGORITHMS`) runs one of pymoo's algorithms with its defaults, except the
population size, on a ``pymoo.core.problem.Problem`` with ``n_var = D``, ``n_obj = 1``,
``xl = l``, ``xu = u`` whose ``_evaluate`` is vectorised (``elementwise=False``): it
receives a whole batch and returns its values.  The run follows pymoo's ask-and-tell
pattern::

    algorithm.setup(problem, termination=("n_evals", E), seed=seed)
    while ...:
        pop = algorithm.ask()                        # the infills
        X = pop.get("X")                             # -> one simulator call
        algorithm.evaluator.eval(problem, pop)       # problem._evaluate(X) -> those values
        algorithm.tell(infills=pop)

so pymoo's evaluator calls the problem once per batch (with exactly the candidates it
has not evaluated yet) and keeps its own evaluation count, and the simulator is called
once per batch too.  Individuals pymoo hands back already evaluated are not simulated
again.

Population sizes: ``pop_size`` is passed as the algorithm's population (GA, DE, PSO,
G3PCX, NSGA2, NSGA3, UNSGA3, SMSEMOA, AGEMOEA, SPEA2: ``pop_size``; CMAES: ``popsize``;
ES, SRES, ISRES: ``n_offsprings``, the offspring per generation).  pymoo's batches are
not always that size: GA-like algorithms eliminate duplicates and may ask fewer, CMAES
and the ES family first evaluate an initial sample of another size, and **G3PCX** makes
two offspring per generation (its ``n_offsprings = 2``, the G3 model's), so after its
initial population it calls the simulator once per two evaluations: that is the
algorithm, and pymoo's ask/tell cannot batch across its generations.

Several objectives: ``PymooSettings(algorithm="NSGA2", n_objectives=m)`` (``NAME`` in
:data:`PYMOO_MULTI_OBJECTIVE`; ``agclab tune --objectives itae,effort`` uses NSGA-II for
two objectives and NSGA-III for three) sets ``n_obj = m`` and tells pymoo the ``(n, m)``
values.  An unstable candidate (``+inf`` in every column) is told as **infeasible**: the
problem has one inequality constraint, ``G = 1`` for a non-finite row and ``G = 0``
otherwise, so pymoo's survival puts every stable candidate before every unstable one
and never computes crowding distances, hypervolumes or NSGA-III's normalisation with the
infinities (each of those survivals filters the infeasible first).  NSGA-III and U-NSGA-III
get Das and Dennis's reference directions from ``pymoo.util.ref_dirs``
(``get_reference_directions("das-dennis", m, n_partitions=p)``) with the largest ``p``
whose C(p + m - 1, m - 1) directions do not exceed the population (NP = 50: 50
directions for two objectives, 45 for three).

Every run deep-copies its algorithm object before ``setup``: pymoo's constructors take
their operators as default arguments, created once per process, and SPEA2's survival
keeps state (its normalisation's ideal, worst and extreme points), so without the copy a
SPEA2 run would depend on the SPEA2 runs before it in the same process (lockstep groups,
worker processes), and fail after one with another number of objectives.

Seeding: ``setup(seed=seed)``; pymoo 0.6.2 draws everything from the
``numpy.random.default_rng(seed)`` that it keeps in ``algorithm.random_state`` (and the
run has its own global states anyway, :class:`~agclab.tuning.adapters._common.
PrivateGlobalRandom`), except CMAES, which runs the ``cma`` package with its ``seed``
option: that is set to ``seed + 1``, as in :mod:`~agclab.tuning.adapters.cma`, because
cma reads 0 as "seed from the clock" (a run of seed 0 did not repeat).  Unstable candidates are told as ``+inf`` (pymoo ranks them
last).  No early-termination thresholds: survival is internal to each algorithm.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import math
from typing import Any, ClassVar

import numpy as np

from agclab.tuning.adapters._common import PrivateGlobalRandom, require
from agclab.tuning.base import TuningError
from agclab.tuning.optimizer import AskTellSettings
from agclab.tuning.result import Optimizer

__all__ = ["PymooSettings", "PYMOO_ALGORITHMS", "PYMOO_MULTI_OBJECTIVE", "reference_directions"]

#: The pymoo algorithms agclab runs on a single objective: name -> (module, class,
#: keyword that takes ``pop_size`` or None).  The multi-objective ones (NSGA2, ...)
#: work on one objective too (NSGA3/UNSGA3 with the single reference direction [1]).
#: NelderMead and PatternSearch are left out: their ask/tell paths fail in pymoo 0.6.2
#: (they compare a Population where they expect an Individual).
PYMOO_ALGORITHMS: dict[str, tuple[str, str, str | None]] = {
    "GA": ("pymoo.algorithms.soo.nonconvex.ga", "GA", "pop_size"),
    "DE": ("pymoo.algorithms.soo.nonconvex.de", "DE", "pop_size"),
    "PSO": ("pymoo.algorithms.soo.nonconvex.pso", "PSO", "pop_size"),
    "CMAES": ("pymoo.algorithms.soo.nonconvex.cmaes", "CMAES", "popsize"),
    "ES": ("pymoo.algorithms.soo.nonconvex.es", "ES", "n_offsprings"),
    "SRES": ("pymoo.algorithms.soo.nonconvex.sres", "SRES", "n_offsprings"),
    "ISRES": ("pymoo.algorithms.soo.nonconvex.isres", "ISRES", "n_offsprings"),
    "G3PCX": ("pymoo.algorithms.soo.nonconvex.g3pcx", "G3PCX", "pop_size"),
    "NSGA2": ("pymoo.algorithms.moo.nsga2", "NSGA2", "pop_size"),
    "NSGA3": ("pymoo.algorithms.moo.nsga3", "NSGA3", "pop_size"),
    "UNSGA3": ("pymoo.algorithms.moo.unsga3", "UNSGA3", "pop_size"),
    "SMSEMOA": ("pymoo.algorithms.moo.sms", "SMSEMOA", "pop_size"),
    "AGEMOEA": ("pymoo.algorithms.moo.age", "AGEMOEA", "pop_size"),
    "SPEA2": ("pymoo.algorithms.moo.spea2", "SPEA2", "pop_size"),
}
_REF_DIRS = ("NSGA3", "UNSGA3")
#: The algorithms that take several objectives (``n_objectives > 1``).
PYMOO_MULTI_OBJECTIVE = ("NSGA2", "NSGA3", "UNSGA3", "SMSEMOA", "AGEMOEA", "SPEA2")
#: asks in a row that return only already-evaluated individuals before we give up
_MAX_EMPTY_ASKS = 1000


@dataclasses.dataclass(frozen=True)
class PymooSettings(AskTellSettings):
    """A pymoo algorithm (family ``"pymoo"``, label ``"pymoo:NAME"``).

    Parameters
    ----------
    algorithm : str
        A key of :data:`PYMOO_ALGORITHMS` (default ``"GA"``).
    pop_size : int
        The algorithm's population (or offspring) size, see the module docstring.
    max_evaluations : int
        The exact budget (pymoo's termination ``("n_evals", E)``).
    target : float or None
        Stop once the best is at or below this value.
    n_objectives : int
        Objectives (keyword only, default 1); more than one needs an algorithm of
        :data:`PYMOO_MULTI_OBJECTIVE`.
    """

    algorithm: str = "GA"

    family: ClassVar[str] = Optimizer.PYMOO.value
    name_field: ClassVar[str | None] = "algorithm"
    multi_objective: ClassVar[bool] = True
    #: the algorithms that take several objectives (:data:`PYMOO_MULTI_OBJECTIVE`)
    multi_objective_algorithms: ClassVar[tuple[str, ...]] = PYMOO_MULTI_OBJECTIVE

    def __post_init__(self) -> None:
        super().__post_init__()
        self.check_name(self.algorithm)  # NelderMead has no population: pop_size is unused
        if self.n_objectives > 1:
            if self.algorithm not in PYMOO_MULTI_OBJECTIVE:
                raise TuningError(
                    f"optimizer pymoo:{self.algorithm}: optimises one objective; for {self.n_objectives} "
                    f"objectives use pymoo:{', pymoo:'.join(PYMOO_MULTI_OBJECTIVE)}"
                )
            if self.algorithm in _REF_DIRS and _partitions(self.n_objectives, self.pop_size) < 1:
                raise TuningError(
                    f"pop_size: {self.pop_size} for pymoo:{self.algorithm} with {self.n_objectives} "
                    f"objectives; need at least {self.n_objectives} (one reference direction per "
                    "individual, at least one partition)"
                )

    @classmethod
    def available_names(cls) -> tuple[str, ...]:
        return tuple(PYMOO_ALGORITHMS)

    def make(self, lower: np.ndarray, upper: np.ndarray, seed: int) -> "_PymooRun":
        return _PymooRun(self, lower, upper, seed)


def _partitions(m: int, pop_size: int) -> int:
    """The largest p with C(p + m - 1, m - 1) <= pop_size (0 if even p = 1 is too many)."""
    p = 0
    while math.comb(p + 1 + m - 1, m - 1) <= pop_size:
        p += 1
    return p


def reference_directions(m: int, pop_size: int) -> np.ndarray:
    """NSGA-III's reference directions for ``m`` objectives and a population of ``pop_size``
    (Das-Dennis, the largest partition count that gives at most ``pop_size`` directions)."""
    if m == 1:
        return np.array([[1.0]])
    from pymoo.util.ref_dirs import get_reference_directions

    return get_reference_directions("das-dennis", int(m), n_partitions=_partitions(m, pop_size))


def _problem_class():
    Problem = require("pymoo.core.problem", "pymoo").Problem

    class BatchProblem(Problem):
        """A vectorised pymoo problem whose batch values come from agclab's simulator."""

        def __init__(self, lower: np.ndarray, upper: np.ndarray, n_obj: int = 1):
            # several objectives: unstable candidates are infeasible (module docstring)
            super().__init__(n_var=int(lower.size), n_obj=int(n_obj), n_ieq_constr=0 if n_obj == 1 else 1,
                             xl=lower, xu=upper, vtype=float, elementwise=False)
            self.X: np.ndarray | None = None
            self.F: np.ndarray | None = None

        def _evaluate(self, X, out, *args, **kwargs):
            if self.X is None or X.shape != self.X.shape or not np.array_equal(X, self.X):
                raise TuningError("pymoo asked for values of candidates agclab did not simulate")
            if self.n_obj == 1:
                out["F"] = self.F[:, None]
            else:
                out["F"] = self.F
                out["G"] = np.where(np.isfinite(self.F).all(axis=1), 0.0, 1.0)[:, None]

    return BatchProblem


class _PymooRun:
    """One pymoo algorithm, asked and told a population at a time."""

    def __init__(self, s: PymooSettings, lower: np.ndarray, upper: np.ndarray, seed: int):
        require("pymoo", "pymoo")
        from pymoo.config import Config

        Config.warnings["not_compiled"] = False  # pymoo would print to stdout
        mod, cls, popkw = PYMOO_ALGORITHMS[s.algorithm]
        Alg = getattr(require(mod, f"pymoo:{s.algorithm}"), cls)
        kw: dict[str, Any] = {}
        if popkw is not None:
            kw[popkw] = int(s.pop_size)
        if s.algorithm in _REF_DIRS:
            kw["ref_dirs"] = reference_directions(s.n_objectives, s.pop_size)
        from pymoo.core.individual import Individual
        from pymoo.core.population import Population
        from pymoo.termination import get_termination

        self._Individual, self._Population = Individual, Population
        self.scope = PrivateGlobalRandom(seed)
        self.problem = _problem_class()(lower, upper, s.n_objectives)
        with self.scope:
            try:
                # a deep copy: pymoo's constructors take operator objects as default
                # arguments, made once per process, and some keep state (SPEA2's survival
                # keeps its normalisation's ideal and nadir points across runs)
                self.alg = copy.deepcopy(Alg(**kw))
                self.alg.setup(self.problem, termination=get_termination("n_evals", int(s.max_evaluations)),
                               seed=int(seed), verbose=False)
                if s.algorithm == "CMAES":
                    # pymoo passes its seed on as the cma package's ``seed`` option, which
                    # reads 0 as "seed from the clock": a run of seed 0 would not repeat.
                    # The cma adapter's shift (+1) keeps every run seed its own stream.
                    self.alg.options["seed"] = int(seed) % (2**32 - 1) + 1
            except Exception as exc:
                raise TuningError(f"optimizer pymoo:{s.algorithm}: pymoo refused the run "
                                  f"({type(exc).__name__}: {exc})") from None
        self.label = s.label
        self.pop = None

    def _todo(self, pop) -> np.ndarray:
        # exactly the individuals pymoo's Evaluator will pass to the problem
        return np.array([i for i, ind in enumerate(pop)
                         if not all(e in ind.evaluated for e in ("F", "G", "H"))], dtype=np.int64)

    @contextlib.contextmanager
    def _library(self):
        """A call into pymoo: its random state swapped in, numpy quiet (pymoo computes
        crowding distances etc. on values that may be +inf), and an error of pymoo's own
        turned into one :class:`TuningError` naming the optimiser (agclab's pass)."""
        with self.scope, np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            try:
                yield
            except TuningError:
                raise
            except Exception as exc:
                hint = ""
                if self.problem.n_obj == 1 and "at least 2 columns" in str(exc):
                    hint = ("; its hypervolume selection breaks on one objective once many candidates are "
                            "unstable (+inf): use pymoo:GA, de or cma for one objective")
                msg = f"optimizer {self.label}: pymoo failed ({type(exc).__name__}: {exc}){hint}"
                raise TuningError(msg) from None

    def ask(self) -> np.ndarray:
        with self._library():
            for _ in range(_MAX_EMPTY_ASKS):
                pop = self.alg.ask()
                if isinstance(pop, self._Individual):
                    pop = self._Population.create(pop)
                todo = self._todo(pop)
                if todo.size:
                    self.pop = pop
                    self.problem.X = np.array(pop[todo].get("X"), dtype=float)
                    return self.problem.X.copy()
                self.alg.tell(infills=pop)  # nothing new to evaluate: let it go on
        raise TuningError(f"{self.label}: pymoo asked for nothing new {_MAX_EMPTY_ASKS} times in a row")

    def tell(self, X: np.ndarray, values: np.ndarray) -> None:
        self.problem.F = np.asarray(values, dtype=float)
        with self._library():
            self.alg.evaluator.eval(self.problem, self.pop)
            self.alg.tell(infills=self.pop)
        self.problem.X = self.problem.F = None
        self.pop = None

    def stop(self) -> bool:
        return not self.alg.has_next()  # reads the termination only: no random draws
