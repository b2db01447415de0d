"""The study kit: what every multi-configuration study of agclab is built from.

A *study* (``agclab reproduce``, ``agclab catalogue-study``, ``agclab standards-study``) is
a declaration on this kit: its configurations, how each is tuned, its findings and its
report.  The kit holds what they share:

* the output folder, checked and made before any work (:func:`open_out`), the memory the
  budget needs refused up front (:func:`require_study_memory`), and the worker choice
  (:func:`default_workers`);
* one configuration's seeded, resumable tuning runs (:func:`tune`, a
  :func:`agclab.tuning.study.run_study` study folder under ``OUT/runs/<key>``), with its
  entry of ``results.json`` (:func:`tuned_doc`: summary, best, per-run records and the
  convergence percentiles, :func:`convergence`), seeded per configuration
  (:func:`config_seed`);
* one controller simulated and judged (:func:`evaluate`: objectives, the loop's verdict
  from :mod:`agclab.verdict`, settling metrics of stable loops, where an unstable one
  diverged);
* the progress display (:class:`Progress`: a live display on a terminal, a line per
  configuration otherwise), the environment a study ran on (:func:`environment`) and
  the study's data for its report (:class:`StudyData`, :func:`finish`).

The report side is :mod:`agclab.studies.report`, the ``results.json`` validator
:mod:`agclab.studies.schema`, number formatting of findings :mod:`agclab.studies.findings`.
"""

from __future__ import annotations

import dataclasses
import math
import os
import platform
import time
import zlib
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, ClassVar, Mapping, Sequence

import numba
import numpy as np
import scipy

from agclab._io import check_out_dir, make_out_dir
from agclab._resources import require_memory, study_bytes
from agclab.errors import OptionError, ParameterError
from agclab.linear import modal_analysis
from agclab.metrics import trajectory_metrics
from agclab.objectives import Objective
from agclab.simulate import check_time, simulate_trajectories
from agclab.tuning.bounds import request_args
from agclab.tuning.study import Reporter, RunPool, StudyError, cpu_count, run_study
from agclab.verdict import loop_verdicts

__all__ = ["Budget", "PAPER_BUDGET", "StudyOptions", "check_int", "resolve_budget", "config_seed", "utc", "num", "Progress", "StudyData", "evaluate", "modal", "convergence", "check_out",
           "require_study_memory", "open_out", "default_workers", "worker_pool", "tune", "tuned_doc", "abort", "environment",
           "finish"]


@dataclass(frozen=True)
class Budget:
    """A study's tuning budget per configuration: ``runs`` seeded DE runs of ``pop``
    candidates and ``generations`` generations after the first (``pop (generations + 1)``
    simulations a run)."""

    runs: int
    pop: int
    generations: int

    def mode(self, quick: "Budget", full: "Budget" = None) -> str:
        """``"full"``, ``"quick"`` or ``"custom"``: which of a study's budgets this is."""
        if self == (PAPER_BUDGET if full is None else full):
            return "full"
        return "quick" if self == quick else "custom"


#: The paper's DE budget (30 runs, NP = 50, 100 generations): every study's full budget.
PAPER_BUDGET = Budget(30, 50, 100)


def check_int(v: Any, option: str, low: int, need: str) -> int:
    """``v`` as an int if it is an integer >= ``low``, else :class:`OptionError` naming the
    option and ``need`` (what it takes)."""
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
        raise OptionError(f"{option}: {v!r}; need {need}")
    return int(v)


@dataclass
class StudyOptions:
    """The options every study command shares (``agclab reproduce``, ``catalogue-study``,
    ``standards-study``); a study's own options dataclass subclasses it, adds its fields
    and redeclares ``out`` with its default folder.

    ``runs``, ``pop`` and ``generations`` (None: the quick budget with ``quick``, else the
    paper's; :func:`resolve_budget`), the study ``seed``, the output folder ``out`` and
    whether to ``resume`` it, ``workers`` local processes or a ``dask`` scheduler (not
    both), the time step ``dt`` (s), ``progress`` (None: a live display on a terminal
    only), the figure ``formats`` and ``tuning`` (:class:`agclab.tuning.bounds.TuningInputs`:
    ``--bounds`` / ``--fix``, applied where they match).
    """

    quick: bool = False
    runs: int | None = None
    pop: int | None = None
    generations: int | None = None
    seed: int = 0
    out: str | os.PathLike = "results"
    resume: bool = False
    workers: int | None = None
    dask: str | None = None
    dt: float = 0.01
    progress: bool | None = None
    formats: tuple[str, ...] = ("png", "svg")
    tuning: Any = None

    #: the study's ``--quick`` budget (its full budget is the paper's, :data:`PAPER_BUDGET`)
    quick_budget: ClassVar[Budget]

    @property
    def mode(self) -> str:
        """``"full"``, ``"quick"`` or ``"custom"``: which budget these (resolved) options run."""
        return Budget(self.runs, self.pop, self.generations).mode(self.quick_budget)

    def resolved_budget(self):
        """A copy with the budget filled in and checked, with ``seed``, ``workers`` and
        ``dask`` (:func:`resolve_budget`): where a study's ``resolved`` starts."""
        o = self.copy()
        resolve_budget(o, self.quick_budget)
        return o

    def check_alpha(self) -> None:
        """``alpha`` in (0, 1), else :class:`OptionError` naming ``--alpha``."""
        alpha = getattr(self, "alpha")
        if isinstance(alpha, bool) or not (isinstance(alpha, (int, float)) and 0.0 < float(alpha) < 1.0):
            raise OptionError(f"--alpha: {alpha!r}; need a number in (0, 1)")

    def check_time(self, *horizons: float) -> None:
        """Each of ``horizons`` (s) with the step ``dt`` (:func:`agclab.simulate.check_time`),
        an :class:`OptionError` naming ``--horizon/--dt`` if one is refused."""
        for horizon in horizons:
            try:
                check_time(horizon, self.dt)
            except ParameterError as e:
                raise OptionError(f"--horizon/--dt: {e}") from None

    def copy(self):
        """A shallow copy (what ``resolved`` fills in and checks)."""
        return dataclasses.replace(self)

    def argv(self, own: Sequence[str] = (), *, out: bool = True) -> list[str]:
        """The command line that runs these (resolved) options again: ``--quick``, the
        budget and the seed, the study's ``own`` flags, ``--bounds``/``--fix``, then
        ``--out`` (unless ``out`` is False)."""
        a = ["--quick"] if self.quick else []
        a += ["--runs", str(self.runs), "--pop", str(self.pop), "--generations", str(self.generations),
              "--seed", str(self.seed), *own]
        if self.tuning:
            a += request_args(self.tuning)
        if out:
            a += ["--out", str(self.out)]
        return a


def flag_if_changed(flag: str, value: float, default: float) -> list[str]:
    """``[flag, "<value:g>"]`` where ``value`` is not the default, else ``[]`` (a study's
    command line names what was changed only)."""
    return [] if value == default else [flag, f"{value:g}"]


def resolve_budget(o: Any, quick: Budget, full: Budget = PAPER_BUDGET) -> None:
    """Fill in and check a study's options ``o`` in place: ``runs``, ``pop``,
    ``generations`` (None: ``quick``'s with ``o.quick``, else ``full``'s), ``seed``,
    ``workers`` and ``dask`` (not both); an :class:`OptionError` names the option."""
    base = quick if o.quick else full
    o.runs = check_int(base.runs if o.runs is None else o.runs, "--runs", 1, "an integer >= 1")
    o.pop = check_int(base.pop if o.pop is None else o.pop, "--pop", 4, "an integer >= 4 (DE/rand/1 draws three others)")
    o.generations = check_int(base.generations if o.generations is None else o.generations, "--generations", 0,
                              "an integer >= 0")
    o.seed = check_int(o.seed, "--seed", 0, "an integer >= 0")
    if o.workers is not None:
        o.workers = check_int(o.workers, "--workers", 1, "an integer >= 1")
        if o.dask is not None:
            raise OptionError("choose either --workers or --dask, not both")


def config_seed(study_seed: int, key: str) -> int:
    """The study seed of one configuration (depends only on the study seed and the key)."""
    ss = np.random.SeedSequence([int(study_seed), zlib.crc32(key.encode())])
    return int(ss.generate_state(1, np.uint32)[0])


def utc() -> str:
    return datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


class Progress:
    """Rich progress display on stderr (a no-op when disabled)."""

    def __init__(self, enabled: bool, total_runs: int, generations: int):
        self.enabled = enabled
        self.p = None
        if enabled:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            self.p = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                              TimeElapsedColumn(), console=Console(stderr=True), transient=False)
            self.p.start()
            self.runs = self.p.add_task("tuning runs", total=total_runs)
            self.gen = self.p.add_task("  generation", total=max(1, generations))
            self.stage = self.p.add_task("stage: tuning", total=None)

    def stage_name(self, text: str) -> None:
        if self.p:
            self.p.update(self.stage, description=f"stage: {text}")

    def reporter(self, label: str):
        outer = self

        class R(Reporter):
            wants_generations = outer.enabled

            def start(self, total, done, settings):
                if outer.p:
                    outer.p.update(outer.runs, advance=done, description=f"tuning runs ({label})")

            def generation(self, index, generation, evaluations, best):
                if outer.p:
                    b = f"{best:.4g}" if math.isfinite(best) else "-"
                    outer.p.update(outer.gen, completed=generation,
                                   description=f"  run {index} generation, best {b}")

            def run_done(self, record):
                if outer.p:
                    outer.p.update(outer.runs, advance=1)

        return R()

    def configuration_done(self, command: str, label: str, k: int, n: int, summary, wall_s: float) -> None:
        """Without the live display (not a terminal, or ``--no-progress``), one line on stdout
        per tuned configuration, so that a log of a long study is not silent for minutes."""
        if self.enabled:
            return
        best = summary.best if math.isfinite(summary.best) else None
        print(f"agclab {command}: tuned {k}/{n} {label}: {summary.n} runs, best "
              f"{'unstable' if best is None else f'{best:.6g}'}, {wall_s:.0f} s", flush=True)

    def close(self) -> None:
        if self.p:
            self.p.update(self.stage, description="stage: done", total=1, completed=1)
            self.p.stop()


@dataclass
class StudyData:
    """The ``results.json`` document and what the figures need beyond it."""

    results: dict
    traces: dict = field(default_factory=dict)   # name -> TrajectoryResult (one candidate)
    options: Any = None  # the study's options (ReproduceOptions, CatalogueOptions, ...)


def evaluate(structs: Any, controller: str | None, facts: bool, params: Mapping[str, float], load,
             horizon: float, dt: float, linear: bool = False):
    """Simulate one controller and judge it; returns ``(record, TrajectoryResult)``.

    ``structs.vector(controller, facts, params)`` gives the compiled system and the
    decision vector (:class:`agclab.reproduce.study.Structures` does; any object with that
    method will).  The record has ``stable`` and ``verdict`` (the loop's verdict,
    :func:`agclab.verdict.loop_verdicts`), the objectives, and for a stable loop the
    settling metrics of every frequency, ACE and tie-line signal and the largest
    ``|df|`` over the last 5 s; for another, the time it diverged (None if it did not
    within the horizon); with ``linear`` the least damped mode (:func:`modal`).
    """
    cs, x = structs.vector(controller, facts, params)
    tr = simulate_trajectories(cs, x[None, :], load, horizon=horizon, dt=dt)
    # "stable" is the loop's verdict (agclab.verdict: eigenvalues of a linear loop, the
    # free response of another), not "did not diverge within the horizon"
    verdict = loop_verdicts(cs, x[None, :], load, horizon=horizon, dt=dt, trajectory=tr)[0]
    stable = verdict.stable
    rec: dict[str, Any] = {
        "stable": stable,
        "verdict": verdict.verdict.value,
        "objectives": {o.value: num(tr.objectives[0, o.index]) for o in Objective},
        "metrics": None,
    }
    if stable:
        sig = [s for s in ("df1", "df2", "df3", "ace1", "ace2", "ace3", "P12", "P23", "P13") if s in tr.signal_names]
        rec["metrics"] = {s: m.as_dict() for s, m in trajectory_metrics(tr, 0, signals=sig).items()}
        k = tr.t >= horizon - 5.0
        rec["final_abs_df_max"] = num(np.nanmax(np.abs(np.stack([tr[s][k, 0] for s in ("df1", "df2", "df3")]))))
    else:
        good = np.isfinite(tr["df1"][:, 0])
        rec["diverged_at_s"] = num(tr.t[int(np.argmin(good))]) if not good.all() else None
    if linear:
        rec["eigen"] = modal(cs, x)
    return rec, tr


def modal(cs, x) -> dict | None:
    try:
        m = modal_analysis(cs, x)
        lam = m.eigenvalues[m.least_damped]
        return {"stable": bool(m.stable), "spectral_abscissa": num(m.spectral_abscissa),
                "least_damped": {"real": float(lam.real), "imag": float(lam.imag),
                                 "damping": num(m.damping[m.least_damped])}}
    except Exception:  # the linear analysis is optional for this report
        return None


def convergence(records: Sequence[Mapping]) -> dict:
    H = []
    for r in records:
        h = np.array([np.inf if v is None else v for v in r["history"]["best"]], dtype=float)
        H.append(h)
    L = max(len(h) for h in H)
    A = np.full((len(H), L), np.nan)
    for i, h in enumerate(H):
        A[i, :len(h)] = h
        A[i, len(h):] = h[-1]
    # nearest-rank percentiles over the runs (order statistics of monotone runs are
    # monotone); an unstable run (inf) ranks last, via a huge stand-in mapped back to None
    big = 1e300
    B = np.where(np.isfinite(A), A, big)

    def q(p):
        v = np.percentile(B, p, axis=0, method="nearest")  # always one run's value
        return [None if x >= big else float(x) for x in v]

    return {"generations": list(range(L)), "min": q(0), "q25": q(25), "median": q(50), "q75": q(75),
            "max": q(100)}


def check_out(out: Path, resume: bool) -> None:
    runs = out / "runs"
    if resume or not runs.is_dir():
        return
    complete = (out / "results.json").exists()
    has_runs = any((d / "runs.jsonl").exists() for d in runs.iterdir() if d.is_dir())
    if has_runs and not complete:
        raise OptionError(
            f"{out} holds the runs of an unfinished study; pass --resume to continue it, "
            "or choose another --out folder (or delete that one)")
    if has_runs:
        import shutil

        shutil.rmtree(runs)  # a finished study we overwrite (use --resume to reuse its runs)


def require_study_memory(o, n_configs: int, dim: int, n_coef: int, trace_bytes: float, n_traces: int) -> None:
    """Refuse (ResourceError) ``n_configs`` studies of ``o``'s budget (the largest structure:
    ``dim`` decision variables, ``n_coef`` coefficient rows) and ``trace_bytes`` of the
    report's ``n_traces`` trajectories, if the machine cannot hold them."""
    studies = n_configs * study_bytes(o.runs, o.pop, o.generations, dim, n_coef, min(o.runs, 10))
    require_memory(studies + trace_bytes, f"the study ({n_configs} configurations x {o.runs:,} runs x NP {o.pop:,} "
                   f"x {o.generations:,} generations, and {n_traces} trajectories for the report)",
                   "ask for fewer --runs, a smaller --pop or fewer --generations")


def open_out(o, require_memory) -> Path:
    """The output folder of options ``o``, checked and made before any work: its path,
    then ``require_memory(o)``, then an unfinished study without --resume."""
    out = Path(o.out)
    check_out_dir(out)
    require_memory(o)
    check_out(out, o.resume)
    make_out_dir(out)
    return out


def default_workers(o) -> int | None:
    """``o.workers``, or where neither it nor ``o.dask`` is given: in-process runs for small
    budgets (spawning workers costs more than it saves), else one per CPU."""
    workers = o.workers
    if workers is None and o.dask is None:
        workers = 1 if o.pop * (o.generations + 1) * o.runs <= 20000 else cpu_count()
    return workers


@contextmanager
def worker_pool(o, workers: int | None, generations: bool):
    """The worker processes every configuration of a study runs on (a
    :class:`~agclab.tuning.study.RunPool`, spawned once; ``generations``: with the queue of
    per-generation progress), or None where the runs stay in this process (``workers`` 1)
    or go to Dask."""
    n = workers or cpu_count()
    if o.dask is not None or n <= 1:
        yield None
        return
    with RunPool(n, generations=generations) as pool:
        yield pool


def tune(problem, opt, settings, o, seed: int, out: Path, key: str, workers, reporter, pool=None):
    """One configuration's seeded runs (:func:`agclab.tuning.study.run_study`) in
    ``out/runs/<key>``, on ``pool``'s workers when given (:func:`worker_pool`); a study
    error becomes an :class:`OptionError` naming the key."""
    try:
        return run_study(problem, opt, settings, runs=o.runs, seed=seed, out=out / "runs" / key,
                         resume=o.resume, workers=None if o.dask else workers, dask=o.dask,
                         reporter=reporter, pool=pool)
    except StudyError as exc:
        raise OptionError(f"{key}: {exc}") from None


def tuned_doc(problem, settings, sr, seed: int, key: str, summary: dict, best_params: Mapping) -> dict:
    """The tuning part of a configuration's entry in ``results.json``, from ``seed`` to
    ``study_folder`` (``sr`` the :class:`~agclab.tuning.study_result.StudyResult`)."""
    recs = sr.records()
    return {
        "seed": seed,
        "names": list(problem.names),
        "bounds": {"lower": [float(v) for v in problem.lower], "upper": [float(v) for v in problem.upper]},
        "fixed": problem.describe()["fixed"],
        "requested": list(problem.requested),
        "settings": settings.to_dict(),
        "summary": summary,
        "evaluations": sr.evaluations,
        "best": {"run": int(sr.indices[sr.best_position]), "seed": sr.best.seed,
                 "objective": num(sr.best.objective), "params": dict(best_params)},
        "runs": [{"run": int(r["run"]), "seed": r["seed"], "objective": r["objective"],
                  "evaluations": r["evaluations"], "generations": r["generations"],
                  "wall_s": r["wall_s"]} for r in recs],
        "convergence": convergence(recs),
        "study_folder": f"runs/{key}",
    }


def abort(warmer, prog) -> None:
    """On an interrupted tuning: stop the background compile (do not wait for it) and the display."""
    if warmer is not None and warmer.is_alive():
        warmer.terminate()
    prog.close()


@contextmanager
def tuning_stage(warmer, prog, next_stage: str):
    """The tuning of a study's configurations: on an exception (an interrupt too) the
    background compile ``warmer`` is stopped and the display closed (:func:`abort`);
    otherwise the compile is waited for and the display moves on to ``next_stage``."""
    try:
        yield
    except BaseException:
        abort(warmer, prog)
        raise
    if warmer is not None:
        warmer.join()
    prog.stage_name(next_stage)


def environment() -> dict:
    """The versions and platform the study ran on."""
    return {"python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__,
            "platform": platform.platform(terse=True)}


def finish(results: dict, traces: dict, o, prog, t_start: float) -> StudyData:
    """The study's data, its wall time stamped, the display on to the report stage."""
    results["run_info"]["wall_s"] = time.perf_counter() - t_start
    prog.stage_name("report")
    data = StudyData(results, traces, o)
    data._progress = prog  # type: ignore[attr-defined]
    data._t_start = t_start  # type: ignore[attr-defined]
    return data
