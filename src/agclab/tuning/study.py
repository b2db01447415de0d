"""Multi-run studies: N independent seeded runs, in processes or on Dask, resumable.

Seeds
-----
Run k of a study with seed S uses the integer seed
``SeedSequence(S).spawn(N)[k].generate_state(1, uint32)[0]`` for its
``numpy.random.default_rng``.  Spawned children depend only on S and k, so the seeds of
runs 0..N-1 do not change when N grows, and a run's result depends only on the problem,
the settings and its seed: never on the backend, the number of workers or the order in
which runs finish.

Output folder
-------------
``study.json``
    What defines the results: the problem's description, the optimiser's label
    (``"de"``, ``"nevergrad:NGOpt"``, ...) and settings, the study seed (checked on
    ``resume``; the number of runs may change).
``runs.jsonl``
    One run record (:meth:`RunResult.to_dict` plus its index ``run``) per line, sorted
    by run index.  Every finished run is added at once by writing the whole file to a
    temporary name, ``fsync`` and ``os.replace``: the rename is atomic, so a crash or
    ``kill -9`` leaves either the old or the new file, never a torn record.  A kill during
    a write can leave its temporary file (``.runs.jsonl.PID.tmp``), which nothing reads;
    the next ``run_study`` on the folder deletes it.
``summary.json``
    The summary (see :meth:`StudyResult.to_dict`), rewritten at the end.
``best.json``
    The best run's full decision vector as a JSON object of named parameters, ready for
    ``agclab simulate --params-file``.
``pareto.json``
    Multi-objective studies only (:mod:`agclab.tuning.pareto`): the combined front of
    the runs, ``[{"params": {...}, "objectives": {...}, "run": k}, ...]``; ``best.json``
    is then its knee point and each record of ``runs.jsonl`` holds its run's front.

Backends
--------
``workers = 1`` runs in this process with all of the machine's cores for the
simulator's threads.  ``workers > 1`` (default: one per core) uses a pool of spawned
processes, each with ``cores // workers`` simulator threads; a :class:`RunPool` keeps
such processes for several studies (a multi-configuration study spawns them once, not once
per configuration).  Either way the runs go in
lockstep groups (``lockstep``, :mod:`agclab.tuning.lockstep`): the runs of a group share
one simulator call per generation.  ``dask = ADDRESS`` submits
each run as a task to a ``distributed`` scheduler; ``dask = "local"`` starts a
``LocalCluster`` with one single-threaded worker process per core.
"""

from __future__ import annotations

import json
import math
import os
import time
from contextlib import nullcontext
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from agclab.errors import AgclabError
from agclab.tuning.base import GenerationInfo, TuningError, accepts_thresholds, agclab_version
from agclab.tuning.driver import drive, record_steps
from agclab.tuning.lockstep import run_lockstep
from agclab.tuning.optimizer import OptimizerSettings, resolve_settings, settings_for
from agclab.tuning.pareto import default_pareto_label, pareto_record
from agclab.tuning.records import (  # noqa: F401 - StudyError, read_runs: names of this module too
    STUDY_FILES,
    STUDY_FORMAT,
    StudyError,
    best_json,
    full_params_of,
    read_header,
    read_runs,
    report_rejected,
    run_record,
    scan_runs,
)
from agclab.tuning.result import RunResult, optimizer_label
from agclab.tuning.study_result import (  # noqa: F401 - names of this module too
    ParetoStudyResult,
    StudyResult,
    Summary,
    load_study,
)

__all__ = [
    "StudyError",
    "Summary",
    "StudyResult",
    "derive_seeds",
    "run_study",
    "RunPool",
    "load_study",
    "read_runs",
    "cpu_count",
]


def cpu_count() -> int:
    """Cores this process may use (:func:`agclab._resources.usable_cores`)."""
    from agclab._resources import usable_cores

    return usable_cores()


def derive_seeds(study_seed: int, runs: int) -> tuple[int, ...]:
    """Integer seeds of runs 0..runs-1 of a study (see the module docstring)."""
    if not isinstance(study_seed, (int, np.integer)) or isinstance(study_seed, bool) or study_seed < 0:
        raise TuningError(f"seed: {study_seed!r}; need an integer >= 0")
    if not isinstance(runs, (int, np.integer)) or runs < 1:
        raise TuningError(f"runs: {runs!r}; need an integer >= 1")
    children = np.random.SeedSequence(int(study_seed)).spawn(int(runs))
    return tuple(int(c.generate_state(1, np.uint32)[0]) for c in children)


# --------------------------------------------------------------------------- summary


# --------------------------------------------------------------------------- files


def _atomic_write(path: Path, text: str) -> None:
    """Write ``text`` atomically (:func:`agclab._io.atomic_write_text`: temporary file
    ``.NAME.PID.tmp``, fsync, rename; a failed write is an OutputError)."""
    from agclab._io import atomic_write_text

    atomic_write_text(path, text)


def _pid_alive(pid: int) -> bool:
    if os.name != "posix":  # pragma: no cover - a folder is used by one process at a time
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - someone else's process
        return True
    return True


def _remove_stale_temps(folder: Path) -> list[Path]:
    """Delete the temporary files (``.NAME.PID.tmp``) of writes that a kill interrupted.

    Such a file is harmless (readers only open the real names, which the atomic rename
    leaves old or new, never torn) but it is litter; a file of a process still alive is
    kept.  Returns the files deleted.
    """
    gone = []
    for name in STUDY_FILES:
        for p in folder.glob(f".{name}.*.tmp"):
            pid = p.name[len(name) + 2:-len(".tmp")]
            if not pid.isdigit() or int(pid) == os.getpid() or _pid_alive(int(pid)):
                continue
            try:
                p.unlink()
            except OSError:  # pragma: no cover - gone already, or not ours to delete
                continue
            gone.append(p)
    return gone


def _write_runs(path: Path, records: Mapping[int, Mapping[str, Any]]) -> None:
    lines = [json.dumps(records[k], allow_nan=False, separators=(",", ":")) for k in sorted(records)]
    _atomic_write(path, "".join(line + "\n" for line in lines))


def _study_header(problem_desc, settings, seed, runs) -> dict[str, Any]:
    return {
        "format": STUDY_FORMAT,
        "problem": problem_desc,
        "optimizer": settings.label,
        "settings": settings.to_dict(),
        "seed": int(seed),
        "runs": int(runs),
        "version": agclab_version(),
    }


_BOUND_KEYS = ("names", "lower", "upper", "fixed")


def _bounds_diff(old: Mapping[str, Any], new: Mapping[str, Any]) -> str:
    """How two problem descriptions' bounds and fixed values differ, name by name
    (``area1.KI [0, 2] there, [0, 5] now; ipfc1.T tuned there, fixed at 0.1 now``)."""
    def table(desc):
        t = {n: f"bounds [{lo:g}, {hi:g}]" for n, lo, hi in zip(desc.get("names") or (), desc.get("lower") or (),
                                                         desc.get("upper") or ())}
        t.update({n: f"fixed at {v:g}" for n, v in dict(desc.get("fixed") or {}).items()})
        return t

    a, b = table(old), table(new)
    out = [f"{n} {a.get(n, 'absent')} there, {b.get(n, 'absent')} now"
           for n in list(a) + [n for n in b if n not in a] if a.get(n) != b.get(n)]
    return "; ".join(out[:4]) + (f"; and {len(out) - 4} more" if len(out) > 4 else "")


def _upgrade_header(old: Mapping[str, Any], new: Mapping[str, Any], legacy) -> Mapping[str, Any]:
    """``old`` as the current format would have written it, when it is an
    ``agclab-study/1`` header whose repr-hash identity is this problem's (``legacy()``:
    :meth:`TuningProblem.legacy_identity`); otherwise ``old`` unchanged, so that a
    changed problem still differs."""
    from agclab.tuning.identity import LEGACY_FORMAT

    po = old.get("problem")
    if old.get("format") != LEGACY_FORMAT or legacy is None or not isinstance(po, dict):
        return old
    ids = legacy()
    if po.get("system_sha256") != ids["system_sha256"]:
        return old
    if "plant_sha256" in po and po["plant_sha256"] != ids["plant_sha256"]:
        return old
    pn = new.get("problem") or {}
    up = dict(old)
    up["format"] = new.get("format")
    up["problem"] = {**po, **{k: pn[k] for k in ("system_sha256", "plant_sha256") if k in pn}}
    return up


def _check_header(old: Mapping[str, Any], new: Mapping[str, Any], folder: Path, legacy=None) -> None:
    """Raise :class:`StudyError` unless the folder's header ``old`` is the study ``new``.

    ``legacy``: a callable giving the problem's ``agclab-study/1`` identity, with which a
    folder of that format is matched (:func:`_upgrade_header`)."""
    old = _upgrade_header(old, new, legacy)

    def norm(k, h):
        v = json.loads(json.dumps(h.get(k)))
        if k == "problem" and isinstance(v, dict):
            v.pop("requested", None)  # how the bounds were asked for: the values below decide
            v.pop("plant_sha256", None)  # implied by system_sha256 (folders written before it lack it)
        return v

    diffs = [k for k in ("format", "problem", "optimizer", "settings", "seed") if norm(k, old) != norm(k, new)]
    if diffs == ["problem"] and isinstance(old.get("problem"), dict) and isinstance(new.get("problem"), dict):
        po, pn = norm("problem", old), norm("problem", new)
        sub = sorted(s for s in set(po) | set(pn) if po.get(s) != pn.get(s))
        if sub and set(sub) <= set(_BOUND_KEYS):
            raise StudyError(
                f"{folder}: the folder holds a study tuned with other bounds or fixed values: "
                f"{_bounds_diff(po, pn)}. Use another --out folder, or the same --bounds/--fix "
                "(and [tuning] table) to resume.")
    if diffs:
        detail = []
        for k in diffs:
            if k in ("problem", "settings") and isinstance(old.get(k), dict):
                o_, n_ = norm(k, old), norm(k, new)
                sub = sorted(s for s in set(o_) | set(n_) if o_.get(s) != n_.get(s))
                detail.append(f"{k} ({', '.join(sub)})")
            else:
                detail.append(f"{k} ({old.get(k)!r} there, {new.get(k)!r} now)")
        raise StudyError(
            f"{folder}: the folder holds a different study; differs in {'; '.join(detail)}. "
            "Use another --out folder, or the same options to resume."
        )


# --------------------------------------------------------------------------- tasks


def run_task(problem, settings: OptimizerSettings, seed: int, index: int,
             threads: int | None = None, queue=None) -> dict[str, Any]:
    """Run one optimisation and return its record (executed in workers; picklable).

    Parameters
    ----------
    problem : TuningProblem
    settings : OptimizerSettings
        Which optimiser, with its settings.
    seed : int
        The run's seed.
    index : int
        The run's index in the study.
    threads : int, optional
        Simulator threads for this run (``TuningProblem.threads``).
    queue : queue-like, optional
        Receives ``(index, generation, evaluations, best)`` after every generation.
    """
    if threads is not None and hasattr(problem, "with_threads"):
        problem = problem.with_threads(max(1, int(threads)))
    return _run_one(problem, settings, seed, index, queue)


def _run_one(problem, settings: OptimizerSettings, seed: int, index: int,
             queue=None) -> dict[str, Any]:
    """One optimisation of ``problem`` and its record (one simulator call per batch)."""

    steps = settings.steps(problem.lower, problem.upper, seed=seed, names=problem.names,
                           callback=_progress(queue, index))
    r = drive(steps, problem, accepts_thresholds(problem))
    return _record_of(index, r, problem)


def _record_of(index: int, r, problem) -> dict[str, Any]:
    """The record of a run of ``problem``: its best (a RunResult), or its front (a
    multi-objective run's :class:`~agclab.tuning.pareto.ParetoRunResult`)."""
    if isinstance(r, RunResult):
        return run_record(index, r, problem.full_params(r.x))

    return pareto_record(index, r, problem)


def _progress(queue, index: int):
    """A generation callback that forwards progress to ``queue`` (or None)."""
    if queue is None:
        return None

    def cb(info: GenerationInfo):
        try:
            queue.put((index, info.generation, info.evaluations, info.best))
        except Exception:  # a broken progress channel must not kill a run
            pass
        return None

    return cb


def _steps(problem, settings: OptimizerSettings, seed: int, index: int, queue=None):
    """The ask/tell generator of one run (for :func:`agclab.tuning.lockstep.run_lockstep`),
    wrapped in :func:`~agclab.tuning.driver.record_steps` as :func:`_run_one`'s is."""

    return record_steps(settings.steps(problem.lower, problem.upper, seed=seed,
                                       names=problem.names, callback=_progress(queue, index)))


class Reporter:
    """Receives study progress (the CLI's live display implements it); no-op here."""

    wants_generations = False

    def start(self, total: int, done: int, settings) -> None:  # noqa: D401
        pass

    def generation(self, index: int, generation: int, evaluations: int, best: float) -> None:
        pass

    def run_done(self, record: Mapping[str, Any]) -> None:
        pass

    def close(self) -> None:
        pass


def _drain(q, reporter: Reporter) -> None:
    if q is None:
        return
    import queue as _q

    while True:
        try:
            item = q.get_nowait()
        except (_q.Empty, EOFError, OSError):
            return
        except Exception:
            return
        reporter.generation(*item)


def run_study(
    problem,
    optimizer: Any = None,
    settings: OptimizerSettings | None = None,
    *,
    runs: int = 30,
    seed: int = 0,
    out: str | os.PathLike | None = None,
    resume: bool = False,
    workers: int | None = None,
    dask: str | None = None,
    reporter: Reporter | None = None,
    lockstep: int | None = None,
    knee_tol: float = 1e-3,
    pool: "RunPool | None" = None,
) -> StudyResult:
    """Run (or resume) a multi-run study.

    Parameters
    ----------
    problem : TuningProblem
    optimizer : Optimizer or str, optional
        The optimiser family (default DE); may be left out when ``settings`` is given
        (and must match it otherwise).  A settings object may also be passed here.
    settings : OptimizerSettings, optional
        :class:`~agclab.tuning.de.DESettings`, :class:`~agclab.tuning.pso.PSOSettings`,
        an adapter's (:mod:`agclab.tuning.adapters`) or a user's
        (:class:`~agclab.tuning.optimizer.AskTellSettings`).  Defaults: the family's
        (the paper's DE; inertia PSO on the same budget).
    runs : int
        Number of independent runs (30 in the paper).
    seed : int
        Study seed; run seeds are derived from it (:func:`derive_seeds`).
    out : path, optional
        Output folder (created); without it nothing is written and nothing resumes.
    resume : bool
        Keep the runs already in ``out/runs.jsonl`` and run only the missing ones.
        Without it, a folder that already holds runs is an error.
    workers : int, optional
        Local worker processes (default: one per core, at most one per pending run), each
        with ``cores // workers`` simulator threads; ``1`` runs everything in this process
        on all cores.
    dask : str, optional
        A ``distributed`` scheduler address, or ``"local"`` for a ``LocalCluster``.
    reporter : Reporter, optional
        Progress sink.
    knee_tol : float
        Several objectives: the knee is chosen among the front points that are stable and
        end with max |df_i| (Hz) and max |ACE_i| (pu) at most this at the horizon
        (default 1e-3; :meth:`~agclab.tuning.problem.TuningProblem.settle_checks`).
    pool : RunPool, optional
        Worker processes to run on instead of spawning ``workers`` new ones (their number
        is the pool's; not with ``dask``).  The pool outlives the study: a study of
        several configurations passes the same pool to each.
    lockstep : int, optional
        At most this many runs per lockstep group (default :data:`LOCKSTEP`; 1 = one run
        at a time).  The runs of a group evaluate their generations in one simulator call
        (:mod:`agclab.tuning.lockstep`): the same results to the bit, in less time.  With
        worker processes the groups are sized so that every worker gets the same number
        (30 runs on 2 workers: 8 + 8 + 7 + 7); a group's runs are written together when it
        finishes, so a kill loses at most the groups in flight.

    Returns
    -------
    StudyResult or ParetoStudyResult
        A :class:`~agclab.tuning.study_result.ParetoStudyResult` for a multi-objective problem
        (``problem.n_objectives > 1``; default optimiser NSGA-II for two objectives,
        NSGA-III for more), which also writes ``pareto.json`` and the knee as
        ``best.json``.

    Raises
    ------
    StudyError
        If ``out`` holds a different study, or holds runs and ``resume`` is false.
    TuningError
        If the optimiser's number of objectives is not the problem's.
    """
    m = int(getattr(problem, "n_objectives", 1))
    if not (isinstance(knee_tol, (int, float)) and not isinstance(knee_tol, bool) and math.isfinite(knee_tol)
            and knee_tol > 0):
        raise TuningError(f"knee_tol: {knee_tol!r}; need a positive number (Hz and pu at the horizon)")
    if m > 1 and optimizer is None and settings is None:

        settings = settings_for(default_pareto_label(m), n_objectives=m)
    settings = resolve_settings(optimizer, settings)
    if m == 1 and getattr(settings, "graded_infeasibility", False) and hasattr(problem, "graded"):
        from dataclasses import replace as _replace

        # rank-based optimisers get a slope out of the unstable region (not in describe())
        problem = _replace(problem, graded=True)
    if int(getattr(settings, "n_objectives", 1)) != m:
        raise TuningError(
            f"optimizer {settings.label}: takes {getattr(settings, 'n_objectives', 1)} objective(s), the "
            f"problem has {m}; use settings for {m} (settings_for(label, n_objectives={m}) or "
            "settings.for_objectives)"
        )
    if workers is not None and (not isinstance(workers, (int, np.integer)) or workers < 1):
        raise TuningError(f"workers: {workers!r}; need an integer >= 1")
    if workers is not None and dask is not None:
        raise TuningError("choose either workers or dask, not both")
    if pool is not None and dask is not None:
        raise TuningError("choose either a worker pool or dask, not both")
    if pool is not None:
        workers = pool.workers
    if lockstep is not None and (not isinstance(lockstep, (int, np.integer)) or lockstep < 1):
        raise TuningError(f"lockstep: {lockstep!r}; need an integer >= 1 (runs per group)")
    from agclab._resources import require_study_memory

    require_study_memory(problem, settings, runs, lockstep, workers)  # before any allocation
    reporter = reporter or Reporter()
    t0 = time.perf_counter()
    seeds = derive_seeds(seed, runs)
    desc = problem.describe()
    header = _study_header(desc, settings, seed, runs)

    records: dict[int, dict[str, Any]] = {}
    folder = None
    if out is not None:
        from agclab._io import make_out_dir

        folder = make_out_dir(out)
        head_p = folder / "study.json"
        runs_p = folder / "runs.jsonl"

        old = read_header(head_p) if head_p.exists() else None
        n_old = old.get("runs") if old is not None else None
        n_known = max(runs, n_old if isinstance(n_old, int) and not isinstance(n_old, bool) else 0)
        existing, rejected = scan_runs(runs_p, header, n_known)
        if old is not None:
            if existing and not resume:
                raise StudyError(
                    f"{folder}: already holds {len(existing)} finished run(s); "
                    "pass --resume to continue it or choose another --out folder"
                )
            _check_header(old, header, folder, getattr(problem, "legacy_identity", None))
        elif existing:
            raise StudyError(f"{folder}: runs.jsonl without study.json; choose another --out folder")
        if resume:
            records = dict(existing)
        # damaged lines and other studies' records: named, kept out, moved aside
        report_rejected(runs_p, rejected, records)
        _remove_stale_temps(folder)
        _atomic_write(head_p, json.dumps(header, indent=2, allow_nan=False) + "\n")
    resumed = sum(1 for k in records if k < runs)
    pending = [k for k in range(runs) if k not in records]

    unsaved = [False]  # a record not yet on disk (a stop that interrupted the write)

    def finished(rec: dict[str, Any]) -> None:
        records[int(rec["run"])] = rec
        if folder is not None:
            unsaved[0] = True
            _write_runs(folder / "runs.jsonl", records)
            unsaved[0] = False
        reporter.run_done(rec)

    compile_s = 0.0
    if pending and dask is None and hasattr(problem, "compiled"):
        # compile (or load) the kernels before the first run: no run's time counts them
        tc = time.perf_counter()
        _warm_up(problem)
        compile_s = time.perf_counter() - tc
    reporter.start(runs, resumed, settings)
    try:
        if pending:
            if dask is not None:
                _run_dask(problem, settings, seeds, pending, dask, finished)
            else:
                cores = cpu_count()
                w = min(cores if workers is None else int(workers), len(pending))
                size = LOCKSTEP if lockstep is None else int(lockstep)
                if w <= 1 and pool is None:
                    q = _DirectQueue(reporter) if reporter.wants_generations else None
                    _run_groups(problem, settings, seeds, pending, size, finished, q)
                else:  # on the given pool, or on this study's own
                    with nullcontext(pool) if pool is not None else \
                            RunPool(w, generations=reporter.wants_generations) as runner:
                        _run_tasks(runner, problem, settings, seeds, pending, max(1, cores // runner.workers),
                                   finished, reporter, size)
    except BaseException:
        if unsaved[0]:  # Ctrl-C or SIGTERM arrived while runs.jsonl was being written
            _write_runs(folder / "runs.jsonl", records)
        raise
    finally:
        reporter.close()

    idx = tuple(k for k in sorted(records) if k < runs)
    if m > 1:

        presult = ParetoStudyResult.from_records(
            desc, settings, int(seed), idx, [records[k] for k in idx], wall_s=time.perf_counter() - t0,
            out=None if folder is None else str(folder), resumed=resumed)
        if hasattr(problem, "settle_checks"):
            # the knee is chosen among the front points that do the control job
            from dataclasses import replace as _replace

            names = list(problem.compiled.layout.names)
            front = presult.front
            F = np.array([[float(pt["params"][n]) for n in names] for pt in front], dtype=float)
            presult = _replace(presult, checks=tuple(problem.settle_checks(F, tol=knee_tol)) if front else ())
        if folder is not None:
            for name, text in presult.files().items():
                _atomic_write(folder / name, text)
        return presult
    full = tuple(full_params_of(records[k]) for k in idx)
    result = StudyResult(
        problem=desc,
        optimizer=optimizer_label(settings.label),
        settings=settings,
        seed=int(seed),
        indices=idx,
        runs=tuple(RunResult.from_dict(records[k]) for k in idx),
        full_params=full,
        wall_s=time.perf_counter() - t0,
        out=None if folder is None else str(folder),
        resumed=resumed,
        verdicts=_run_verdicts(problem, full),
        compile_s=compile_s,
    )
    if getattr(problem, "uses_standards", False) and full:
        from dataclasses import replace as _replace

        names = list(problem.compiled.layout.names)
        fb = result.full_params[result.best_position]
        sc = problem.standards_scores(np.array([[float(fb[n]) for n in names]]))[0]
        result = _replace(result, standards_best=sc)
    if folder is not None:
        d = result.to_dict()
        summary = {k: v for k, v in d.items() if k != "runs"}
        _atomic_write(folder / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
        if d["best"].get("stable", True):
            _atomic_write(folder / "best.json", best_json(d))
        else:  # a best that is not stable is never written as a result
            (folder / "best.json").unlink(missing_ok=True)
    return result


def _run_verdicts(problem, full_params) -> tuple:
    """The verdict (as a dict) of each run's best on the problem's plants; a run whose best
    never had a finite objective is "diverged" without a simulation."""
    if not full_params or not hasattr(problem, "verdicts"):
        return ()
    names = list(problem.compiled.layout.names)
    F = np.array([[float(fp[n]) for n in names] for fp in full_params], dtype=float)
    return tuple(v.as_dict() for v in problem.verdicts(F))


def _warm_up(problem) -> None:
    """Compile (or load from numba's disk cache) the simulator kernel once in this
    process before spawning workers, so that a cold cache is filled once instead of
    by every worker at the same time."""
    try:
        from agclab.simulate import simulate_population

        F = problem.full(np.asarray(problem.lower)[None, :])
        if getattr(problem, "uses_standards", False):  # the record kernel (a strided trajectory)
            from agclab.simulate import record_trajectories

            # stride 2: the strided record's kernel (sim_rec_sparse), which the scores run
            record_trajectories(problem.compiled, F, problem.load, horizon=problem.dt, dt=problem.dt, stride=2,
                                sparse=True)
            return
        if getattr(problem, "n_objectives", 1) > 1:  # all objectives, no thresholds
            simulate_population(problem.compiled, F, problem.load, horizon=problem.dt, dt=problem.dt)
            return
        for thr in (None, np.full(1, np.inf)):  # both kernel specialisations
            simulate_population(problem.compiled, F, problem.load, horizon=problem.dt,
                                dt=problem.dt, thresholds=thr, objective=problem.objective,
                                only=True)
    except AgclabError:
        pass


class _DirectQueue:
    def __init__(self, reporter: Reporter):
        self.reporter = reporter

    def put(self, item) -> None:
        self.reporter.generation(*item)


#: Default runs per lockstep group: 10 runs of NP = 50 fill 32 blocks of 16 lanes per
#: generation (both cores busy to the end of every generation), and a kill loses at most
#: one group's work.
LOCKSTEP = 10


def _groups(pending: Sequence[int], size: int) -> list[list[int]]:
    """Split the pending runs into groups of at most ``size``, as even as possible."""
    n = max(1, math.ceil(len(pending) / size))
    base, extra = divmod(len(pending), n)
    out, i = [], 0
    for g in range(n):
        m = base + (1 if g < extra else 0)
        out.append(list(pending[i:i + m]))
        i += m
    return [g for g in out if g]


def _worker_groups(pending: Sequence[int], size: int, workers: int) -> list[list[int]]:
    """Groups of at most ``size`` runs, their number a multiple of ``workers`` where the
    runs allow (30 runs, 2 workers, size 10: 4 groups of 8, 8, 7, 7, two per worker)."""
    n = workers * max(1, math.ceil(len(pending) / (workers * size)))
    return _groups(pending, max(1, math.ceil(len(pending) / n)))


def run_group_task(problem, settings: OptimizerSettings, seeds: Sequence[int],
                   indices: Sequence[int], threads: int | None = None,
                   queue=None, size: int | None = None) -> list[dict[str, Any]]:
    """Run a group of runs in lockstep in a worker and return their records (picklable)."""
    if threads is not None and hasattr(problem, "with_threads"):
        problem = problem.with_threads(max(1, int(threads)))
    out: list[dict[str, Any]] = []
    seed_of = dict(zip(indices, seeds))
    _run_groups(problem, settings, seed_of, list(indices),
                len(indices) if size is None else size, out.append, queue)
    return out


def _run_groups(problem, settings, seeds, pending, size: int, finished, queue) -> None:
    """Run the pending runs in this process, ``size`` at a time in lockstep."""

    use_thr = accepts_thresholds(problem)
    for group in _groups(pending, size):
        if len(group) == 1:
            k = group[0]
            finished(_run_one(problem, settings, seeds[k], k, queue))
            continue
        steps = [_steps(problem, settings, seeds[k], k, queue) for k in group]
        run_lockstep(problem, steps,
                     done=lambda j, r: finished(_record_of(group[j], r, problem)),
                     use_thresholds=use_thr)


class RunPool:
    """Spawned worker processes for the runs of one or more studies.

    :func:`run_study` with ``workers > 1`` spawns its processes and stops them at the end;
    a command that runs several studies one after another (``agclab reproduce``: eight
    configurations) opens one pool for all of them instead, so that each worker starts
    Python, imports agclab and loads each kernel once, not once per configuration (about
    1 s of wall time per configuration on two cores, docs/benchmarks.md).

    Use it as a context manager: leaving the block normally waits for the workers to
    exit; leaving it by an exception (Ctrl-C, SIGTERM, a failed run) terminates them
    without waiting.  The workers exit when this process dies, even by ``kill -9``.

    Parameters
    ----------
    workers : int
        Worker processes (>= 1).
    generations : bool
        Also start the queue that carries per-generation progress from the workers to a
        :class:`Reporter` (a manager process); without it only finished runs are reported.
    """

    def __init__(self, workers: int, generations: bool = True):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        from agclab._procs import manager as _manager
        from agclab._procs import watch_parent

        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
            raise TuningError(f"workers: {workers!r}; need an integer >= 1")
        self.workers = int(workers)
        ctx = mp.get_context("spawn")  # numba's thread pools are not fork-safe
        self._manager = _manager(ctx) if generations else None
        self.queue = self._manager.Queue() if self._manager is not None else None
        self.executor = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx, initializer=watch_parent,
                                            initargs=(os.getpid(),))

    def close(self, terminate: bool = False) -> None:
        """Stop the workers: wait for them to exit, or (``terminate``) kill them at once."""
        try:
            if terminate:
                procs = list((getattr(self.executor, "_processes", None) or {}).values())
                self.executor.shutdown(wait=False, cancel_futures=True)
                for pr in procs:
                    try:
                        pr.terminate()
                    except Exception:  # pragma: no cover
                        pass
            else:
                self.executor.shutdown(wait=True)
        finally:
            if self._manager is not None:
                self._manager.shutdown()
                self._manager = None

    def __enter__(self) -> "RunPool":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(terminate=exc_type is not None)


def _run_tasks(pool: RunPool, problem, settings, seeds, pending, threads, finished,
               reporter: Reporter, size: int = 1) -> None:
    """Run the pending runs as lockstep-group tasks on ``pool``'s workers.  On an error or an
    interrupt, the runs that had finished are passed on and the exception goes on to whoever
    owns the pool, which stops the workers (:meth:`RunPool.close`; a future cancelled here
    while its task is already queued to a worker would break the executor's own thread)."""
    from concurrent.futures import FIRST_COMPLETED, wait

    q = pool.queue if reporter.wants_generations else None
    futs: dict = {}
    written: set[int] = set()

    def done(rec):
        finished(rec)
        written.add(int(rec["run"]))

    clean = False
    try:
        # each task is a lockstep group (one run when size = 1); a group's runs are
        # written together when it finishes
        for g in _worker_groups(pending, size, pool.workers):
            futs[pool.executor.submit(run_group_task, problem, settings, [seeds[k] for k in g],
                                      g, threads, q)] = g[0]
        todo = set(futs)
        while todo:
            ready, todo = wait(todo, timeout=0.1, return_when=FIRST_COMPLETED)
            _drain(q, reporter)
            for f in sorted(ready, key=lambda f: futs[f]):
                for rec in f.result():
                    done(rec)
        clean = True
    finally:
        if not clean:  # interrupted or a run failed: do not wait for the runs still going
            _harvest(futs, written, done)


def _harvest(futs: Mapping, written: set[int], done) -> None:
    """Pass on the runs that finished but were not yet written when a study was stopped."""
    for f in sorted(futs, key=futs.get):
        if f.done() and not f.cancelled() and f.exception() is None:
            for rec in f.result():
                if int(rec["run"]) not in written:
                    done(rec)


def _run_dask(problem, settings, seeds, pending, address: str, finished) -> None:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:  # pragma: no cover - optional dependency
        raise StudyError("--dask needs the 'distributed' package: pip install 'agclab[dask]'") from None
    cluster = None
    if address == "local":
        cluster = LocalCluster(n_workers=cpu_count(), threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(address, timeout="10s")
        except OSError as exc:
            raise StudyError(f"--dask {address}: cannot reach the scheduler ({exc})") from None
    try:
        pfut = client.scatter(problem, broadcast=True)
        futs = [client.submit(run_task, pfut, settings, seeds[k], k, 1, None,
                              pure=False, key=f"agclab-run-{k}-{seeds[k]}-{time.time_ns()}")
                for k in pending]
        for f in as_completed(futs):
            finished(f.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
