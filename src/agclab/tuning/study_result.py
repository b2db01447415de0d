"""What a study produced: its runs, their statistics and its best (or, with several
objectives, its combined front and knee), and reading it back from a study folder.

:class:`StudyResult` (one objective) and :class:`ParetoStudyResult` (several) are what
:func:`agclab.tuning.study.run_study` returns and :func:`load_study` reads; both write the
same folder format (:mod:`agclab.tuning.records`).  This module runs nothing: the runner,
its back-ends and its reporter are :mod:`agclab.tuning.study`.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from agclab.tuning.base import finite_or_none
from agclab.tuning.pareto import KNEE_RULE, ParetoRunResult, front_order, knee_index, non_dominated
from agclab.tuning.records import (
    StudyError,
    best_json,
    full_params_of,
    read_header,
    report_rejected,
    run_record,
    scan_runs,
    study_fields,
)
from agclab.tuning.registry import settings_from_dict
from agclab.tuning.result import RunResult, optimizer_label
from agclab.tuning.standards import reported

__all__ = ["Summary", "StudyRuns", "StudyResult", "ParetoStudyResult", "load_study", "with_saved_checks"]


@dataclass(frozen=True)
class Summary:
    """Statistics of the objective over a study's runs.

    ``std`` is the sample standard deviation (ddof = 1; 0 for a single run).  A run
    that found no stable candidate has objective ``inf``; it makes ``mean``, ``std``
    and ``worst`` infinite (``null`` in JSON) and is counted in ``n - n_finite``.
    """

    n: int
    n_finite: int
    best: float
    mean: float
    median: float
    std: float
    worst: float

    @classmethod
    def of(cls, values: Sequence[float]) -> "Summary":
        v = np.asarray(values, dtype=float)
        if v.size == 0:
            raise StudyError("no finished runs to summarise")
        fin = np.isfinite(v)
        if fin.all():
            mean = float(v.mean())
            std = float(v.std(ddof=1)) if v.size > 1 else 0.0
        else:
            mean = std = math.inf
        return cls(int(v.size), int(fin.sum()), float(v.min()), mean, float(np.median(v)), std,
                   float(v.max()))

    def to_dict(self) -> dict[str, Any]:
        return {
            "n": self.n,
            "n_finite": self.n_finite,
            "best": finite_or_none(self.best),
            "mean": finite_or_none(self.mean),
            "median": finite_or_none(self.median),
            "std": finite_or_none(self.std),
            "worst": finite_or_none(self.worst),
        }


@dataclass(frozen=True)
class StudyRuns:
    """What every study's result holds: its runs and what defines them.

    Attributes
    ----------
    problem : dict
        The problem's description (:meth:`TuningProblem.describe`; a multi-objective
        study's has ``objectives``).
    optimizer : str
        The optimiser's label (``settings.label``; an :class:`Optimizer` member for
        agclab's own families).
    settings : OptimizerSettings
    seed : int
        The study seed.
    indices : tuple of int
        Run indices, ascending.
    runs : tuple of RunResult or ParetoRunResult
        The runs, in the order of ``indices`` (a multi-objective run is one front).
    full_params : tuple
        Per run, its best (a multi-objective run: each front point) as the full decision
        vector by name (untuned entries fixed).
    wall_s : float
        Wall time of this invocation (0 for a study loaded from disk).
    out : str or None
        The output folder.
    resumed : int
        Runs found already done in the folder.
    """

    problem: dict
    optimizer: Any
    settings: Any
    seed: int
    indices: tuple[int, ...]
    runs: tuple
    full_params: tuple
    wall_s: float = 0.0
    out: str | None = None
    resumed: int = 0


@dataclass(frozen=True)
class StudyResult(StudyRuns):
    """The runs of a single-objective study (:class:`StudyRuns`), their verdicts and compile time.

    Attributes
    ----------
    verdicts : tuple
        Per run, its best's verdict (:mod:`agclab.verdict`); empty when not computed.
    compile_s : float
        Of ``wall_s``, the time spent compiling (or loading from the disk cache) the
        simulator kernels before the first run, which no run's ``wall_s`` counts.
    standards_best : dict or None
        A standards objective (cps1): the best's per-area scores.
    """

    verdicts: tuple = ()
    compile_s: float = 0.0
    #: a standards objective (cps1): the best's per-area scores
    #: (:meth:`~agclab.tuning.problem.TuningProblem.standards_scores`), else None
    standards_best: dict | None = None

    @property
    def objectives(self) -> np.ndarray:
        """Each run's best objective; ``inf`` for a run whose best is not stable by its
        verdict (:mod:`agclab.verdict`), when the verdicts were computed."""
        v = np.array([r.objective for r in self.runs], dtype=float)
        if self.verdicts:
            v[~np.array([bool(d["stable"]) for d in self.verdicts], dtype=bool)] = np.inf
        return v

    @property
    def summary(self) -> Summary:
        return Summary.of(self.objectives)

    @property
    def best_position(self) -> int:
        """Position (in ``runs``) of the best run (the lowest index among ties)."""
        return int(np.argmin(self.objectives))

    @property
    def best(self) -> RunResult:
        return self.runs[self.best_position]

    @property
    def evaluations(self) -> int:
        return int(sum(r.evaluations for r in self.runs))

    def records(self) -> list[dict[str, Any]]:
        """The run records (as in ``runs.jsonl``), by run index."""
        return [run_record(k, r, fp) for k, r, fp in zip(self.indices, self.runs, self.full_params)]

    def to_dict(self) -> dict[str, Any]:
        """The ``agclab tune --json`` object.

        ``{"best": {"objective", "params", "run", "seed"}, "summary": {...},
        "runs": [run records], "problem", "optimizer", "settings", "seed", ...}``;
        ``params`` are the full decision vector, in decision-vector order.
        """
        b = self.best_position
        br = self.runs[b]
        best = {
            "objective": finite_or_none(self.objectives[b]),
            "params": dict(self.full_params[b]),
            "run": self.indices[b],
            "seed": br.seed,
        }
        if self.verdicts:
            vd = self.verdicts[b]
            best.update({"stable": bool(vd["stable"]), "verdict": vd["verdict"],
                         "spectral_abscissa": vd["spectral_abscissa"]})
        out = {
            "best": best,
            "summary": self.summary.to_dict(),
            **study_fields(self),
        }
        name = self.problem.get("objective")
        if self.problem.get("standards") and name:
            # a standards score (cps1): the problem minimised -CPS1; report CPS1 in % too
            v = best["objective"]
            best[name] = None if v is None else reported(name, v)
            if self.standards_best is not None:
                best["standards"] = {name + "_areas": self.standards_best.get(name)}
            s = out["summary"]
            out["summary_" + name] = {"n": s.get("n"), **{
                k: (None if s.get(j) is None else reported(name, s[j]))
                for k, j in (("best", "best"), ("worst", "worst"), ("mean", "mean"), ("median", "median"))},
                "std": s.get("std"), "unit": "%", "sense": "higher is better"}
        return out


@dataclass(frozen=True)
class ParetoStudyResult(StudyRuns):
    """The runs of a multi-objective study (:class:`StudyRuns`: each run one front,
    ``full_params`` the front points' full decision vectors) and their combined front.
    """

    #: per point of :attr:`front` (same order), whether it does the control job
    #: (:meth:`agclab.tuning.problem.TuningProblem.settle_checks`); empty when not checked
    checks: tuple = ()

    @classmethod
    def from_records(cls, problem: dict, settings: Any, seed: int, indices: Sequence[int],
                     records: Sequence[Mapping[str, Any]], **kw: Any) -> "ParetoStudyResult":
        """The result of a study from its run records (as in ``runs.jsonl``)."""
        runs = tuple(ParetoRunResult.from_dict(r) for r in records)
        fulls = tuple(tuple(dict(p.get("full_params") or p["params"]) for p in r["front"])
                      for r in records)
        return cls(problem=problem, optimizer=optimizer_label(settings.label), settings=settings,
                   seed=int(seed), indices=tuple(int(k) for k in indices), runs=runs,
                   full_params=fulls, **kw)

    @property
    def objective_names(self) -> tuple[str, ...]:
        names = self.problem.get("objectives")
        if names:
            return tuple(names)
        return self.runs[0].objective_names if self.runs else ()

    @property
    def evaluations(self) -> int:
        return int(sum(r.evaluations for r in self.runs))

    def _combined(self) -> tuple[np.ndarray, list[tuple[int, int]]]:
        m = len(self.objective_names)
        F = [np.asarray(r.F, dtype=float).reshape(-1, m) for r in self.runs]
        src = [(pos, i) for pos, r in enumerate(self.runs) for i in range(len(r.F))]
        allF = np.concatenate(F) if F else np.zeros((0, m))
        keep = non_dominated(allF)
        o = front_order(allF[keep])
        keep = keep[o]
        return allF[keep], [src[i] for i in keep]

    @property
    def front(self) -> list[dict[str, Any]]:
        """The combined front: ``[{"params": {full vector}, "objectives": {...}, "run": k}]``,
        mutually non-dominated and finite, in the lexicographic order of the objectives."""
        F, src = self._combined()
        names = self.objective_names
        rep = self._reported
        out = [{"params": dict(self.full_params[pos][i]),
                "objectives": {n: rep(n, v) for n, v in zip(names, f)},
                "run": int(self.indices[pos])}
               for f, (pos, i) in zip(F, src)]
        if self.checks:  # whether each point does the control job (see knee_position)
            for pt, c in zip(out, self.checks):
                pt.update({"verdict": c["verdict"], "settles": c["settles"], "df_end": c["df_end"],
                           "ace_end": c["ace_end"]})
        return out

    def _reported(self, name: str, value: float) -> float:
        """A front value as reported: a standards score (cps1) in %, higher better (the
        runs minimised its negative); the kernel's objectives as they are."""
        if self.problem.get("standards"):
            return reported(name, value)
        return float(value)

    @property
    def knee_position(self) -> int | None:
        """Position of the knee in :attr:`front` (:func:`knee_index`), or None if it is empty.

        With :attr:`checks`, the knee is chosen among the points that settle (stable, and
        |df| and |ACE| at the horizon within the tolerance): a controller that does not
        restore frequency is no compromise; None when no point settles."""
        F, _ = self._combined()
        if not F.shape[0]:
            return None
        if not self.checks:
            return knee_index(F)
        ok = np.flatnonzero([bool(c["settles"]) for c in self.checks])
        if ok.size == 0:
            return None
        return int(ok[knee_index(F[ok])])

    @property
    def knee(self) -> dict[str, Any] | None:
        """The knee point of the combined front (:func:`knee_index`), or None if it is empty."""
        k = self.knee_position
        return None if k is None else self.front[k]

    def records(self) -> list[dict[str, Any]]:
        """The run records (as in ``runs.jsonl``), by run index."""
        out = []
        for k, r, fulls in zip(self.indices, self.runs, self.full_params):
            rec = {"run": int(k)}
            rec.update(r.to_dict())
            for p, full in zip(rec["front"], fulls):
                if list(full) != list(p["params"]):
                    p["full_params"] = dict(full)
            out.append(rec)
        return out

    def to_dict(self) -> dict[str, Any]:
        """The ``agclab tune --objectives ... --json`` object.

        ``{"pareto": [points], "knee": point, "best": {"params", "objectives", "run",
        "seed"} (the knee; what ``simulate --params-file`` reads), "summary": {...},
        "runs": [run records], "problem", "optimizer", "settings", "seed", ...}``.
        """
        front = self.front
        F, _ = self._combined()
        k = self.knee_position
        knee = front[k] if k is not None else None
        best = None
        if knee is not None:
            pos = self.indices.index(knee["run"])
            best = {"params": dict(knee["params"]), "objectives": dict(knee["objectives"]),
                    "run": knee["run"], "seed": self.runs[pos].seed}
            if self.checks:
                c = self.checks[k]
                best["constraint"] = {"rule": "settles: a stable verdict and max |df_i(T)| (Hz) and "
                                              "max |ACE_i(T)| (pu) at most the tolerance",
                                      "tolerance": c["tolerance"], "df_end": c["df_end"],
                                      "ace_end": c["ace_end"], "verdict": c["verdict"], "met": True}
        return {
            "objectives": list(self.objective_names),
            "pareto": front,
            "knee": knee,
            "knee_rule": KNEE_RULE,
            "best": best,
            "summary": {
                "n": len(self.runs),
                "front_size": len(front),
                "run_front_sizes": [r.front_size for r in self.runs],
                "ideal": {n: self._reported(n, v) for n, v in zip(self.objective_names, F.min(axis=0))}
                if front else None,
                "nadir": {n: self._reported(n, v) for n, v in zip(self.objective_names, F.max(axis=0))}
                if front else None,
                **({"settling_points": int(sum(bool(c["settles"]) for c in self.checks))} if self.checks else {}),
            },
            **study_fields(self),
        }

    def files(self) -> dict[str, str]:
        """The files a study folder gets: ``pareto.json``, ``summary.json`` and (when the
        front is not empty) ``best.json``, the knee's full decision vector."""
        d = self.to_dict()
        out = {"pareto.json": json.dumps(d["pareto"], indent=2, allow_nan=False) + "\n"}
        summary = {k: v for k, v in d.items() if k not in ("runs", "pareto")}
        out["summary.json"] = json.dumps(summary, indent=2, allow_nan=False) + "\n"
        if d["best"] is not None:
            out["best.json"] = best_json(d)
        return out


def load_study(folder: str | os.PathLike) -> StudyResult:
    """Read a study folder (``study.json`` and ``runs.jsonl``).

    Raises
    ------
    StudyError
        If the folder has no readable study.
    """
    d = Path(folder)
    head_p = d / "study.json"
    if not head_p.exists():
        raise StudyError(f"{d}: not a study folder (no study.json)")
    head = read_header(head_p)
    try:
        opt = optimizer_label(str(head["optimizer"]))
        settings = settings_from_dict(str(head["optimizer"]), head["settings"])
        seed = int(head.get("seed", 0))
        problem = dict(head.get("problem") or {})
    except (ValueError, KeyError, TypeError) as exc:
        raise StudyError(f"{head_p}: unreadable ({exc!r})") from None
    recs, bad = scan_runs(d / "runs.jsonl", head)
    report_rejected(d / "runs.jsonl", bad, recs)  # named, and moved aside
    if not recs:
        raise StudyError(f"{d}: no finished runs in runs.jsonl")
    idx = tuple(sorted(recs))
    if getattr(settings, "n_objectives", 1) > 1:
        res = ParetoStudyResult.from_records(head.get("problem", {}), settings, int(head.get("seed", 0)),
                                             idx, [recs[k] for k in idx], out=str(d))
        return with_saved_checks(res, d)
    return StudyResult(
        problem=problem,
        optimizer=opt,
        settings=settings,
        seed=seed,
        indices=idx,
        runs=tuple(RunResult.from_dict(recs[k]) for k in idx),
        full_params=tuple(full_params_of(recs[k]) for k in idx),
        out=str(d),
    )


def with_saved_checks(res, folder: Path):
    """A Pareto study read from ``folder`` with the settle checks its ``pareto.json`` holds
    (written by :func:`run_study`), so its knee is the one the study chose."""
    p = folder / "pareto.json"
    try:
        saved = json.loads(p.read_text()) if p.exists() else None
    except (OSError, ValueError):
        return res
    front = res.front
    keys = ("verdict", "settles", "df_end", "ace_end")
    if not (isinstance(saved, list) and saved and len(saved) == len(front)
            and all(isinstance(q, dict) and all(k in q for k in keys) for q in saved)
            and all(q.get("params") == f["params"] for q, f in zip(saved, front))):
        return res
    tol = 1e-3
    try:
        tol = float(json.loads((folder / "summary.json").read_text())["best"]["constraint"]["tolerance"])
    except (OSError, ValueError, KeyError, TypeError):
        pass
    checks = tuple({"verdict": q["verdict"], "stable": q["verdict"] in ("stable", "settled"),
                    "df_end": q["df_end"], "ace_end": q["ace_end"], "tolerance": tol,
                    "settles": bool(q["settles"])} for q in saved)
    return replace(res, checks=checks)
