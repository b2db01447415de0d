r"""Fair optimiser benchmarks: same problem, same budget, same run seeds, rank statistics.

:func:`benchmark_optimizers` runs one study (:func:`agclab.tuning.study.run_study`) per
optimiser on one :class:`~agclab.tuning.problem.TuningProblem`, and
:func:`analyse` turns their runs into the statistics of the report
(:mod:`agclab.tuning.benchmark_report`).

Fairness
--------
* **Problem**: one problem object for all (system, controller, devices, bounds, load,
  horizon, step, objective).
* **Budget**: every optimiser gets exactly E evaluations (checked:
  ``settings.expected_evaluations == E``); DE and PSO get ``ceil(E / NP) - 1``
  generations and the evaluation budget E, the adapters their libraries' budget E, and
  the last batch of every run is cut to what is left (:mod:`agclab.tuning.optimizer`).
  An optimiser that stops by itself earlier keeps the evaluations it used (recorded).
* **Seeds**: every optimiser's study has the same study seed, so run k of every
  optimiser has the same seed (:func:`~agclab.tuning.study.derive_seeds`).  The seed
  does not couple the runs of different optimisers (each library turns it into its own
  random stream), so the samples are independent.
* **Batch size**: ``pop_size`` candidates per simulator call for every optimiser that
  lets it be chosen.

Statistics (final objective of each run, lower is better; ``+inf`` = unstable, ranked last)
------------------------------------------------------------------------------------
* best, median, interquartile range (:math:`Q_{75} - Q_{25}`, ``numpy.percentile``
  with linear interpolation), mean, sample std, worst;
* **Friedman test** over all optimisers (``scipy.stats.friedmanchisquare``; the blocks
  are the run indices, i.e. the shared seeds) with each optimiser's mean rank; it asks
  whether the optimisers' ranks differ systematically.  Because the seeds do not couple
  the runs, the blocks are nominal; the **Kruskal-Wallis test** (``scipy.stats.kruskal``)
  is the test for independent samples and is reported beside it;
* **pairwise two-sided Mann-Whitney U tests** (:func:`agclab.tuning.compare.
  compare_values`) of every pair, with **Holm's step-down correction** over the
  :math:`m = k(k-1)/2` pairs: sorting the p-values :math:`p_{(1)} \le \dots \le p_{(m)}`,
  :math:`\tilde p_{(i)} = \min\big(1, \max_{j \le i} (m - j + 1)\, p_{(j)}\big)`, which
  controls the family-wise error rate at :math:`\alpha`;
* **Vargha-Delaney** :math:`\hat A_{12} = P(a < b) + \tfrac12 P(a = b)` per pair (the
  probability that a run of the first optimiser ends lower) with its magnitude;
* the **best-so-far curve** of every run at every evaluation
  (:meth:`~agclab.tuning.result.RunResult.best_so_far`, exact per evaluation), with the
  median and the interquartile band over runs;
* the **wall time** of every run (``wall_s``; with ``lockstep = 1``, the default here,
  each run's own time).
"""

from __future__ import annotations

import json
import os
import platform
import re
import sys
import time
from datetime import datetime, timezone
from typing import Any, Callable, Sequence

import numpy as np

from agclab.tuning.base import TuningError, agclab_version, finite_or_none
from agclab.tuning.optimizer import OptimizerSettings
from agclab.tuning.study import StudyError, StudyResult, Summary, _atomic_write, run_study

__all__ = ["BENCHMARK_FORMAT", "benchmark_optimizers", "analyse", "holm", "percentiles", "slug", "curve_grid"]

BENCHMARK_FORMAT = "agclab-benchmark-optimizers/1"
#: Points of the stored best-so-far curves (plus every multiple of the batch size, at most).
CURVE_POINTS = 200


def slug(label: str) -> str:
    """A folder name for an optimiser label (``nevergrad:NGOpt`` -> ``nevergrad-NGOpt``)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", str(label)).strip("-")


def holm(p_values: Sequence[float]) -> np.ndarray:
    r"""Holm's step-down adjusted p-values (same order as the input).

    :math:`\tilde p_{(i)} = \min(1, \max_{j \le i} (m - j + 1) p_{(j)})` over the sorted
    p-values; reject hypothesis i at level :math:`\alpha` when :math:`\tilde p_i < \alpha`.
    """
    p = np.asarray(p_values, dtype=float)
    m = p.size
    if m == 0:
        return p.copy()
    order = np.argsort(p, kind="stable")
    adj_sorted = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * p[order]))
    out = np.empty(m)
    out[order] = adj_sorted
    return out


def curve_grid(budget: int, points: int = CURVE_POINTS) -> np.ndarray:
    """Evaluation counts at which the curves are stored: 1, ..., ``budget`` (int64)."""
    g = np.unique(np.round(np.linspace(1, budget, max(2, points))).astype(np.int64))
    return g


def percentiles(M: np.ndarray, qs: Sequence[float]) -> list[np.ndarray]:
    """Percentiles over axis 0 with ``+inf`` (an unstable run) treated as the largest value.

    A percentile that falls on or interpolates towards an unstable run is ``+inf`` ("no
    stable value"), never a number between a finite value and a stand-in for infinity."""
    fin = np.isfinite(M)
    big = np.finfo(float).max
    R = np.where(fin, M, big)
    top = np.max(np.where(fin, M, -np.inf), axis=0)  # the largest finite value per column
    out = []
    for q in qs:
        with np.errstate(over="ignore", invalid="ignore"):
            v = np.percentile(R, q, axis=0)
        out.append(np.where(v > top, np.inf, v))
    return out


def _fin(v) -> Any:
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_fin(x) for x in v]
    return finite_or_none(v)


def _check_budget(optimizers: Sequence[OptimizerSettings]) -> int:
    if not optimizers:
        raise TuningError("optimizers: need at least one optimiser to benchmark")
    labels = [s.label for s in optimizers]
    dup = sorted({l for l in labels if labels.count(l) > 1})
    if dup:
        raise TuningError(f"optimizers: {', '.join(dup)} named twice; each optimiser once")
    budgets = {s.label: int(s.expected_evaluations) for s in optimizers}
    if len(set(budgets.values())) != 1:
        raise TuningError("optimizers: the budgets differ ("
                          + ", ".join(f"{k} {v}" for k, v in budgets.items())
                          + "); a fair benchmark gives every optimiser the same evaluations")
    return next(iter(budgets.values()))


def _header(problem_desc, optimizers, seed, runs, budget) -> dict[str, Any]:
    return {
        "format": BENCHMARK_FORMAT,
        "problem": problem_desc,
        "budget": int(budget),
        "seed": int(seed),
        "runs": int(runs),
        "optimizers": [{"label": s.label, "settings": s.to_dict()} for s in optimizers],
        "version": agclab_version(),
    }


def benchmark_optimizers(
    problem,
    optimizers: Sequence[OptimizerSettings],
    *,
    runs: int = 30,
    seed: int = 0,
    out: str | os.PathLike,
    resume: bool = False,
    workers: int | None = None,
    dask: str | None = None,
    lockstep: int | None = 1,
    reporter: Callable[[str], Any] | None = None,
    alpha: float = 0.05,
    command: str | None = None,
) -> dict[str, Any]:
    """Run every optimiser on ``problem`` under the same budget and seeds; write the results.

    Parameters
    ----------
    problem : TuningProblem
    optimizers : sequence of OptimizerSettings
        Distinct labels, equal budgets (``expected_evaluations``); e.g.
        ``[settings_for(l, pop_size=50, max_evaluations=5050) for l in labels]``.
    runs : int
        Independent runs per optimiser.
    seed : int
        The study seed of every optimiser's study (so run k has the same seed in all).
    out : path
        Folder: ``benchmark.json`` (what defines the benchmark), ``runs/<label>/`` (one
        resumable study folder per optimiser), and the report files written by
        :func:`agclab.tuning.benchmark_report.write_report`.
    resume : bool
        Keep the runs already in ``out`` and run only the missing ones.
    workers, dask
        As :func:`~agclab.tuning.study.run_study`.
    lockstep : int or None
        Runs per lockstep group (default 1: each run alone, so that ``wall_s`` is its own
        wall time; a larger value is faster, and its runs' ``wall_s`` are their group's).
    reporter : callable, optional
        ``reporter(label)`` returns a :class:`~agclab.tuning.study.Reporter` for that
        optimiser's study (progress display).
    alpha : float
        Significance level of the tests.
    command : str, optional
        The command line, recorded in the results.

    Returns
    -------
    dict
        The ``results.json`` document (see :func:`analyse`).

    Raises
    ------
    StudyError
        If ``out`` holds a different benchmark, or holds runs and ``resume`` is false.
    """
    t0 = time.perf_counter()
    budget = _check_budget(optimizers)
    if not (0.0 < alpha < 1.0):
        raise TuningError(f"alpha: {alpha!r}; need a number in (0, 1)")
    from agclab._io import make_out_dir

    folder = make_out_dir(out)
    desc = problem.describe()
    head = _header(desc, optimizers, seed, runs, budget)
    head_p = folder / "benchmark.json"
    if head_p.exists():
        from agclab.tuning.records import read_header

        old = read_header(head_p)
        diffs = [k for k in ("format", "problem", "budget", "seed")
                 if json.loads(json.dumps(old.get(k))) != json.loads(json.dumps(head.get(k)))]
        if diffs:
            raise StudyError(f"{folder}: the folder holds a different benchmark (differs in "
                             f"{', '.join(diffs)}); use another --out folder, or the same options to resume")
        if not resume:
            raise StudyError(f"{folder}: already holds a benchmark; pass --resume to continue it or choose "
                             "another --out folder")
    _atomic_write(head_p, json.dumps(head, indent=2, allow_nan=False) + "\n")
    studies: list[StudyResult] = []
    walls: dict[str, float] = {}
    for s in optimizers:
        sub = folder / "runs" / slug(s.label)
        t1 = time.perf_counter()
        res = run_study(problem, settings=s, runs=runs, seed=seed, out=sub, resume=resume,
                        workers=workers, dask=dask, lockstep=lockstep,
                        reporter=None if reporter is None else reporter(s.label))
        walls[s.label] = time.perf_counter() - t1
        studies.append(res)
    R = analyse(studies, budget=budget, alpha=alpha)
    R["run_info"] = {
        "wall_s": time.perf_counter() - t0,
        "study_wall_s": walls,
        "resumed_runs": {str(st.optimizer): st.resumed for st in studies},
        "workers": workers,
        "dask": dask,
        "lockstep": lockstep,
        "command": command or "",
        "finished_at": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "environment": _environment(),
    }
    R["problem"] = desc
    R["seed"] = int(seed)
    return R


def _environment() -> dict[str, str]:
    env = {"python": platform.python_version(), "platform": platform.platform(),
           "agclab": agclab_version()}
    for mod in ("numpy", "scipy", "numba", "nevergrad", "pymoo", "cma"):
        m = sys.modules.get(mod)
        v = getattr(m, "__version__", None) if m is not None else None
        if v is None:
            try:
                from importlib.metadata import version

                v = version(mod)
            except Exception:
                continue
        env[mod] = str(v)
    return env


def analyse(studies: Sequence[StudyResult], *, budget: int, alpha: float = 0.05) -> dict[str, Any]:
    """The statistics of a benchmark from its studies (one per optimiser, same seeds).

    Returns
    -------
    dict
        ``{"format", "budget", "runs", "alpha", "optimizers": [{"label", "settings",
        "summary": {n, n_finite, best, median, q25, q75, iqr, mean, std, worst},
        "wall_s": {median, mean, min, max, total}, "evaluations": {min, max, mean},
        "stop_reasons", "runs": [{run, seed, objective, evaluations, wall_s, stop_reason}],
        "curve": {median, q25, q75, min, max}}], "curve_evaluations", "friedman",
        "kruskal", "pairwise": [...], "ranking"}``; non-finite numbers are ``null``.
    """
    from scipy import stats

    from agclab.tuning.compare import compare_values, too_few_runs

    if not studies:
        raise TuningError("analyse: no studies")
    common = set(studies[0].indices)
    for st in studies[1:]:
        common &= set(st.indices)
    idx = sorted(common)
    if not idx:
        raise StudyError("benchmark: the optimisers have no run index in common")
    grid = curve_grid(budget)
    labels = [st.settings.label for st in studies]
    samples: list[np.ndarray] = []
    out_opts = []
    for st in studies:
        pos = {k: i for i, k in enumerate(st.indices)}
        rr = [st.runs[pos[k]] for k in idx]
        v = np.array([r.objective for r in rr], dtype=float)
        samples.append(v)
        q25, q50, q75 = percentiles(v[:, None], (25, 50, 75))
        summ = Summary.of(v).to_dict()
        summ.update({"q25": finite_or_none(q25[0]), "q75": finite_or_none(q75[0]),
                     "iqr": finite_or_none(q75[0] - q25[0]) if np.isfinite(q75[0]) else None})
        w = np.array([r.wall_s for r in rr], dtype=float)
        ev = np.array([r.evaluations for r in rr], dtype=np.int64)
        C = np.stack([r.best_so_far(grid) for r in rr])
        c25, c50, c75, c0, c100 = percentiles(C, (25, 50, 75, 0, 100))
        reasons: dict[str, int] = {}
        for r in rr:
            reasons[r.stop_reason.value] = reasons.get(r.stop_reason.value, 0) + 1
        out_opts.append({
            "label": st.settings.label,
            "settings": st.settings.to_dict(),
            "summary": summ,
            "wall_s": {"median": float(np.median(w)), "mean": float(w.mean()), "min": float(w.min()),
                       "max": float(w.max()), "total": float(w.sum())},
            "evaluations": {"min": int(ev.min()), "max": int(ev.max()), "mean": float(ev.mean())},
            "stop_reasons": reasons,
            "curve": {"median": _fin(c50), "q25": _fin(c25), "q75": _fin(c75), "min": _fin(c0),
                      "max": _fin(c100)},
            "runs": [{"run": int(k), "seed": r.seed, "objective": finite_or_none(r.objective),
                      "evaluations": int(r.evaluations), "wall_s": float(r.wall_s),
                      "stop_reason": r.stop_reason.value,
                      "params": dict(st.full_params[pos[k]])} for k, r in zip(idx, rr)],
        })
    k = len(studies)
    big = np.nextafter(np.finfo(float).max, 0)
    ranked = [np.where(np.isfinite(v), v, big) for v in samples]
    # mean rank of each optimiser within each block (run index), 1 = best
    ranks = stats.rankdata(np.stack(ranked, axis=1), axis=1)
    mean_ranks = ranks.mean(axis=0)
    friedman: dict[str, Any] = {"test": "friedman", "k": k, "n_blocks": len(idx),
                                "mean_ranks": {l: float(r) for l, r in zip(labels, mean_ranks)}}
    if k >= 3 and len(idx) >= 2:
        if np.all(np.stack(ranked, axis=1) == ranked[0][:, None]):
            fs, fp = 0.0, 1.0
        else:
            res = stats.friedmanchisquare(*ranked)
            fs, fp = float(res.statistic), float(res.pvalue)
        few = too_few_runs([len(idx)], alpha)
        friedman.update({"statistic": fs, "p_value": fp, "df": k - 1, "significant": fp < alpha and few is None,
                         "note": few})
    else:
        friedman.update({"statistic": None, "p_value": None, "df": k - 1, "significant": None,
                         "note": "the Friedman test needs at least 3 optimisers and 2 runs"})
    kruskal: dict[str, Any] = {"test": "kruskal-wallis", "k": k}
    if k >= 2:
        allv = np.concatenate(ranked)
        if np.all(allv == allv[0]):
            ks, kp = 0.0, 1.0
        else:
            r2 = stats.kruskal(*ranked)
            ks, kp = float(r2.statistic), float(r2.pvalue)
        few = too_few_runs([len(v) for v in samples], alpha)
        kruskal.update({"statistic": ks, "p_value": kp, "df": k - 1, "significant": kp < alpha and few is None,
                        "note": few})
    pairs = []
    for i in range(k):
        for j in range(i + 1, k):
            c = compare_values(samples[i], samples[j], alpha=alpha, label_a=labels[i], label_b=labels[j])
            pairs.append(c)
    padj = holm([c.p_value for c in pairs])
    pairwise = []
    for c, pa in zip(pairs, padj):
        better = None
        sig = bool(pa < alpha) and c.note is None  # never on a test the run count cannot decide
        if sig:
            better = c.label_a if c.a12 > 0.5 else c.label_b
        pairwise.append({
            "a": c.label_a, "b": c.label_b, "u": float(c.u), "p_value": float(c.p_value),
            "p_holm": float(pa), "a12": float(c.a12), "magnitude": c.magnitude,
            "significant": sig, "better": better, "note": c.note,
            "median_a": finite_or_none(float(np.median(c.a))), "median_b": finite_or_none(float(np.median(c.b))),
        })
    med = [float(np.median(v)) for v in samples]
    ranking = [labels[i] for i in sorted(range(k), key=lambda i: (med[i], mean_ranks[i], labels[i]))]
    return {
        "format": BENCHMARK_FORMAT,
        "budget": int(budget),
        "runs": len(idx),
        "alpha": float(alpha),
        "curve_evaluations": [int(e) for e in grid],
        "optimizers": out_opts,
        "friedman": friedman,
        "kruskal": kruskal,
        "pairwise": pairwise,
        "ranking": ranking,
        "version": agclab_version(),
    }
