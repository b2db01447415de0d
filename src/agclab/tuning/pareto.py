r"""Multi-objective tuning: Pareto fronts, the archive of a run, the knee point, studies.

A multi-objective :class:`~agclab.tuning.problem.TuningProblem` (``objectives=(ITAE,
EFFORT)``, say) returns an array ``(P, m)`` for a population: one column per objective,
all from the same simulation (``simulate_population`` integrates the seven objectives at
once), ``+inf`` in every column of an unstable candidate.  An optimiser whose settings
have ``n_objectives = m`` (:class:`~agclab.tuning.adapters.pymoo.PymooSettings` with
NSGA-II, NSGA-III, ...; or a user's, see :mod:`agclab.tuning.optimizer`) is told those
arrays; everything else in the protocol is as for one objective: one simulator call per
batch, an exact budget, seeds, lockstep groups, worker processes, Dask, ``runs.jsonl``
and ``--resume``.

Dominance and fronts
--------------------
All objectives are minimised.  :math:`a` *dominates* :math:`b` when
:math:`a_j \le b_j` for every :math:`j` and :math:`a_j < b_j` for some :math:`j`.  The
non-dominated set of a collection of points (:func:`non_dominated`) is its finite points
that no other point dominates; of points with identical objective vectors only the first
is kept (two candidates with the same values are one point of the front).

The front of a run
------------------
The driver (:func:`agclab.tuning.optimizer.ask_tell_steps`) keeps an external archive
(:class:`ParetoArchive`): the non-dominated set of **every candidate the run
evaluated**, updated after each batch.  Like the best candidate of a single-objective run
it is independent of the algorithm (whatever its population keeps or drops), every point
in it was simulated and counted, and its values are exact.  A study of N runs has N such
fronts (one per record in ``runs.jsonl``); its result (``pareto.json``) is the
non-dominated set of their union, each point labelled with the run it came from (ties
between identical vectors go to the lower run index).  Runs are independent as for one
objective, so a study may be resumed with more runs and the combined front only gains.

The knee
--------
The knee point is where the front bends most: improving one objective beyond it costs
much in the others.  :func:`knee_index` uses the maximum-distance-to-the-chord rule of
Das (1999): normalise each objective to [0, 1] over the front,
:math:`\tilde f_j = (f_j - z^*_j)/(z^{nad}_j - z^*_j)` with the ideal point
:math:`z^*` (the minimum of each objective over the front) and the nadir point
:math:`z^{nad}` (the maximum), and take the point farthest below the hyperplane
:math:`\sum_j \tilde f_j = 1` through the unit points of the normalised box, i.e. the
point with the smallest :math:`\sum_j \tilde f_j`.  With two objectives the two extreme
points of a front normalise to (0, 1) and (1, 0) exactly (a 2-D front sorted by
:math:`f_1` has :math:`f_2` falling), so the hyperplane is the chord between them and the
rule is Das's (the rule of Kneedle too, Satopää et al. 2011); with three objectives it is
the plane through the unit points, which is the plane through the three extreme points
whenever each extreme is the worst of the front in the other objectives (the rule of
KnEA, Zhang, Tian and Jin 2015, measures the distance to the plane through the extremes).
Ties go to the first point of the front in its lexicographic order.

* I. Das, "On characterizing the 'knee' of the Pareto curve based on Normal-Boundary
  Intersection", Structural Optimization 18 (1999) 107-115.
* V. Satopää, J. Albrecht, D. Irwin, B. Raghavan, "Finding a 'Kneedle' in a haystack:
  detecting knee points in system behavior", ICDCS Workshops 2011, 166-171.
* X. Zhang, Y. Tian, Y. Jin, "A knee point-driven evolutionary algorithm for
  many-objective optimization", IEEE Trans. Evol. Comput. 19(6) (2015) 761-776.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

import numpy as np

from agclab.tuning.base import StopReason, TuningError, finite_or_none, none_to_inf

__all__ = [
    "non_dominated",
    "dominates",
    "front_order",
    "knee_index",
    "KNEE_RULE",
    "ParetoArchive",
    "ParetoRunResult",
    "default_pareto_label",
]

#: How the knee is chosen (written into ``summary.json``).
KNEE_RULE = ("maximum distance below the hyperplane through the unit points of the front normalised "
             "by its ideal and nadir points (the chord between the extremes for two objectives; "
             "Das 1999): argmin of the sum of normalised objectives")

#: Rows per block in :func:`non_dominated` (bounds its memory to about rows x block x m bytes).
_BLOCK = 256


def default_pareto_label(n_objectives: int) -> str:
    """The default optimiser of an m-objective study: NSGA-II for two, NSGA-III for more."""
    return "pymoo:NSGA2" if int(n_objectives) == 2 else "pymoo:NSGA3"


def dominates(a: Any, b: Any) -> bool:
    """Whether ``a`` dominates ``b`` (minimisation): no worse anywhere, better somewhere."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return bool(np.all(a <= b) and np.any(a < b))


def non_dominated(F: Any) -> np.ndarray:
    """Indices of the non-dominated rows of ``F``, ascending.

    Parameters
    ----------
    F : array_like, shape (n, m)
        Objective vectors (minimised).

    Returns
    -------
    ndarray of int64
        The rows that are finite in every column, not dominated by any other row, and not
        equal to an earlier row.
    """
    F = np.asarray(F, dtype=np.float64)
    if F.ndim != 2:
        raise TuningError(f"objective values must have shape (n, m), got {F.shape}")
    fin = np.flatnonzero(np.isfinite(F).all(axis=1))
    G = F[fin]
    k = G.shape[0]
    keep = np.ones(k, dtype=bool)
    rows = np.arange(k)[:, None]
    for s in range(0, k, _BLOCK):
        blk = G[s:s + _BLOCK]
        le = (G[:, None, :] <= blk[None, :, :]).all(axis=2)  # [j, i]: row j no worse than i
        lt = (G[:, None, :] < blk[None, :, :]).any(axis=2)  # [j, i]: row j better somewhere
        dominated = (le & lt).any(axis=0)
        equal_earlier = (le & ~lt & (rows < np.arange(s, s + blk.shape[0])[None, :])).any(axis=0)
        keep[s:s + blk.shape[0]] = ~(dominated | equal_earlier)
    return fin[keep].astype(np.int64)


def _covered(P: np.ndarray, Q: np.ndarray, strict: bool) -> np.ndarray:
    """For each row q of Q: does some row p of P dominate it (``strict``), or dominate or
    equal it (not ``strict``)?"""
    out = np.zeros(Q.shape[0], dtype=bool)
    if P.shape[0] == 0:
        return out
    for s in range(0, Q.shape[0], _BLOCK):
        blk = Q[s:s + _BLOCK]
        le = (P[:, None, :] <= blk[None, :, :]).all(axis=2)
        if strict:
            le &= (P[:, None, :] < blk[None, :, :]).any(axis=2)
        out[s:s + blk.shape[0]] = le.any(axis=0)
    return out


def front_order(F: Any) -> np.ndarray:
    """The order that sorts the rows of ``F`` lexicographically (first column first; stable)."""
    F = np.asarray(F, dtype=np.float64)
    if F.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    return np.lexsort(F.T[::-1]).astype(np.int64)


def knee_index(F: Any) -> int:
    """The knee of a front (see the module docstring); ``F`` is (k, m), finite, k >= 1.

    Returns
    -------
    int
        The row of ``F`` with the smallest sum of normalised objectives (the first of equal
        sums in the order of the rows).
    """
    F = np.asarray(F, dtype=np.float64)
    if F.ndim != 2 or F.shape[0] == 0:
        raise TuningError("knee: the front is empty")
    if not np.all(np.isfinite(F)):
        raise TuningError("knee: the front has a non-finite value")
    z = F.min(axis=0)
    r = F.max(axis=0) - z
    r[r == 0] = 1.0  # an objective constant over the front normalises to 0
    return int(np.argmin(((F - z) / r).sum(axis=1)))


# --------------------------------------------------------------------------- the archive


class ParetoArchive:
    """The non-dominated set of everything a run evaluated (bookkeeping of the driver).

    The driver calls :meth:`check` on every batch's values and :meth:`add` with the
    candidates; :attr:`best` and :attr:`median` feed the progress callback (the first
    objective: the lowest value in the archive, and the batch median), and
    :meth:`result` builds the run's :class:`ParetoRunResult`.

    Parameters
    ----------
    n_objectives : int
        m >= 2.
    """

    def __init__(self, n_objectives: int):
        self.m = int(n_objectives)
        self.X: np.ndarray | None = None
        self.F = np.zeros((0, self.m))
        self.order: list[int] = []  # evaluation number (0-based) of each archived point
        self.hist_e: list[int] = []
        self.hist_size: list[int] = []
        self.hist_ideal: list[tuple[float, ...]] = []
        self.median = math.nan
        self._evals = 0

    @property
    def best(self) -> float:
        """The lowest first objective on the archive (``+inf`` while it is empty)."""
        return float(self.F[:, 0].min()) if self.F.shape[0] else math.inf

    def check(self, values: Any, n: int, label: str) -> np.ndarray:
        F = np.asarray(values, dtype=np.float64)
        if F.shape != (n, self.m):
            raise TuningError(f"{label}: told values of shape {F.shape} for {n} candidates; "
                              f"need ({n}, {self.m}): one column per objective")
        return F

    def add(self, X: np.ndarray, F: np.ndarray, evaluations: int) -> None:
        """Merge one evaluated batch (its rows in evaluation order).

        The result is ``non_dominated`` of the archive followed by the batch (archived
        points win ties), computed in O(k n) for an archive of k and a batch of n: the
        new points that an archived one dominates or equals are dropped, the rest are
        filtered among themselves, and the archived points they dominate are removed.
        """
        X = np.asarray(X, dtype=np.float64)
        F = np.asarray(F, dtype=np.float64)
        if self.X is None:
            self.X = np.zeros((0, X.shape[1]))
        num = self._evals + np.arange(X.shape[0], dtype=np.int64)
        new = np.flatnonzero(np.isfinite(F).all(axis=1))
        new = new[~_covered(self.F, F[new], strict=False)]
        new = new[non_dominated(F[new])]
        old = ~_covered(F[new], self.F, strict=True)
        self.X = np.concatenate([self.X[old], X[new]])
        self.F = np.concatenate([self.F[old], F[new]])
        self.order = [v for v, k in zip(self.order, old) if k] + [int(v) for v in num[new]]
        self._evals = int(evaluations)
        self.hist_e.append(int(evaluations))
        self.hist_size.append(int(self.F.shape[0]))
        self.hist_ideal.append(tuple(float(v) for v in self.F.min(axis=0)) if self.F.shape[0]
                               else (math.inf,) * self.m)
        with np.errstate(invalid="ignore"):
            self.median = float(np.median(F[:, 0])) if F.shape[0] else math.nan

    def result(self, **common: Any) -> "ParetoRunResult":
        o = front_order(self.F)
        X = self.X if self.X is not None else np.zeros((0, len(common["names"])))
        return ParetoRunResult(
            X=tuple(tuple(float(v) for v in X[i]) for i in o),
            F=tuple(tuple(float(v) for v in self.F[i]) for i in o),
            objective_names=tuple(f"f{j + 1}" for j in range(self.m)),
            generations=len(self.hist_e) - 1,
            history_evaluations=tuple(self.hist_e),
            history_front_size=tuple(self.hist_size),
            history_ideal=tuple(self.hist_ideal),
            **common,
        )


# --------------------------------------------------------------------------- one run


@dataclass(frozen=True)
class ParetoRunResult:
    """One multi-objective run: its front, with a strict-JSON round trip.

    Attributes
    ----------
    optimizer : str
        The optimiser's label (``"pymoo:NSGA2"``, ...).
    names : tuple of str
        Tuned variables, in decision-vector order.
    objective_names : tuple of str
        The objectives (``("itae", "effort")``; ``f1, f2, ...`` for a plain function).
    X : tuple of tuples, (k, d)
        The front's decision vectors (tuned variables), in the lexicographic order of
        their objective vectors.
    F : tuple of tuples, (k, m)
        Their objective values (exact, finite).
    evaluations, generations, stop_reason, settings, lower, upper, seed, wall_s, version
        As in :class:`~agclab.tuning.result.RunResult`.
    history_evaluations : tuple of int
        Cumulative evaluations after each batch.
    history_front_size : tuple of int
        Points on the archive after each batch.
    history_ideal : tuple of tuples
        The ideal point of the archive after each batch (``inf`` while it is empty).
    """

    optimizer: Any
    names: tuple[str, ...]
    objective_names: tuple[str, ...]
    X: tuple[tuple[float, ...], ...]
    F: tuple[tuple[float, ...], ...]
    evaluations: int
    generations: int
    stop_reason: StopReason
    history_evaluations: tuple[int, ...]
    history_front_size: tuple[int, ...]
    history_ideal: tuple[tuple[float, ...], ...]
    settings: Any
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    seed: int | None
    wall_s: float
    version: str

    @property
    def n_objectives(self) -> int:
        return len(self.objective_names)

    @property
    def front_size(self) -> int:
        return len(self.F)

    def with_objective_names(self, names: Sequence[str]) -> "ParetoRunResult":
        """The same result with its objectives named (a study names them after its problem)."""
        names = tuple(str(n) for n in names)
        if len(names) != self.n_objectives:
            raise TuningError(f"objective names: {len(names)} names for {self.n_objectives} objectives")
        return replace(self, objective_names=names)

    def points(self) -> list[dict[str, Any]]:
        """The front as ``[{"params": {tuned name: value}, "objectives": {name: value}}]``."""
        return [{"params": {n: float(v) for n, v in zip(self.names, x)},
                 "objectives": {n: float(v) for n, v in zip(self.objective_names, f)}}
                for x, f in zip(self.X, self.F)]

    def to_dict(self) -> dict[str, Any]:
        """A strict-JSON dict (a line of ``runs.jsonl`` without the study's ``run``)."""
        from agclab.tuning.result import _run_fields

        return {
            "seed": self.seed,
            "objectives": list(self.objective_names),
            "front": self.points(),
            **_run_fields(self),
            "names": list(self.names),
            "bounds": {"lower": list(self.lower), "upper": list(self.upper)},
            "history": {
                "evaluations": [int(v) for v in self.history_evaluations],
                "front_size": [int(v) for v in self.history_front_size],
                "ideal": [[finite_or_none(v) for v in z] for z in self.history_ideal],
            },
            "version": self.version,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "ParetoRunResult":
        """Inverse of :meth:`to_dict`.

        Raises
        ------
        TuningError
            If a required key is missing or malformed, or a front point is not finite.
        """
        from agclab.tuning.result import _record_tail, optimizer_label

        try:
            opt = optimizer_label(str(d["optimizer"]))
            names = tuple(str(n) for n in d["names"])
            onames = tuple(str(n) for n in d["objectives"])
            X, F = [], []
            for p in d["front"]:
                X.append(tuple(float(p["params"][n]) for n in names))
                F.append(tuple(float(p["objectives"][n]) for n in onames))
            if not all(math.isfinite(v) for f in F for v in f):
                raise TuningError("run record: a front point has a non-finite objective")
            hist = d["history"]
            return cls(
                optimizer=opt,
                names=names,
                objective_names=onames,
                X=tuple(X),
                F=tuple(F),
                evaluations=int(d["evaluations"]),
                generations=int(d["generations"]),
                stop_reason=StopReason(d["stop_reason"]),
                history_evaluations=tuple(int(v) for v in hist["evaluations"]),
                history_front_size=tuple(int(v) for v in hist["front_size"]),
                history_ideal=tuple(tuple(none_to_inf(v) for v in z) for z in hist["ideal"]),
                **_record_tail(d, opt),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            if isinstance(exc, TuningError):
                raise
            raise TuningError(f"run record: malformed or missing field ({exc!r})") from exc


def pareto_record(index: int, r: ParetoRunResult, problem) -> dict[str, Any]:
    """The ``runs.jsonl`` record of a multi-objective run of ``problem``.

    The objectives are named after the problem's, and every point whose full decision
    vector has untuned entries carries it as ``full_params`` (what ``pareto.json`` and
    ``best.json`` list).
    """
    r = r.with_objective_names(problem.objective_names)
    rec = {"run": int(index)}
    rec.update(r.to_dict())
    for p, x in zip(rec["front"], r.X):
        full = problem.full_params(x)
        if list(full) != list(p["params"]):
            p["full_params"] = full
    return rec


# --------------------------------------------------------------------------- a study


