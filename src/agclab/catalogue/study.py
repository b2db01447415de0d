"""The catalogue comparison (issue 10, item 7): what runs, and the ``results.json`` it gives.

:func:`run_catalogue` tunes seven configurations of the seed plant (Feleke et al. 2023:
three reheat-thermal areas with an IPFC on each line), each with the paper's DE
(DE/rand/1/bin, NP 50, 100 generations, F = 0.5, CR = 0.98) under ITAE over 30 seeded
runs by default, each in its own resumable study folder ``OUT/runs/<key>/``
(:func:`agclab.tuning.study.run_study`):

* ``pid``, ``fpid``, ``fopid``, ``tid``: PID, FPID, FOPID and TID on ``seed-paper``, step;
* ``fpid-rfb``: FPID with an RFB per area, step;
* ``fpid-res``: FPID under wind and solar fluctuations (with the step);
* ``fpid-rfb-res``: FPID with an RFB per area under wind and solar (with the step).

Every configuration has the IPFC in the loop (tuned with the controller).  The last three
use the built-in study ``seed-paper-res`` (``src/agclab/data/seed-paper-res.toml``): the
same plant with a redox-flow battery in each area (K, T tuned in [0, 1] pu/Hz and
[0.01, 1] s, power limited to 0.05 pu) and a wind farm (area 1) and a PV plant (area 2)
at 10 % penetration, driven by seeded Ornstein-Uhlenbeck fluctuations (the same path in
every run).  ``fpid-rfb`` is that study without its sources (``--no-sources``), so its RFBs
are exactly those of the wind and solar scenario, and ``fpid-res`` without its storage
(``--storage none``).  The load is the paper's step, 0.1/0.01/0.2 pu in areas 1/2/3 at
t = 0, in every configuration; the renewables come on top of it.

It then simulates the best run of each configuration (the responses, the metrics), runs
the rank tests of :data:`COMPARISONS` (two-sided Mann-Whitney U on the final ITAE of the
runs, Holm's correction over the family, Vargha-Delaney A12), derives the findings
(:mod:`agclab.catalogue.findings`) and returns the document (schema
:mod:`agclab.catalogue.schema`, docs/catalogue-study.md) with the trajectories the
figures need.  :func:`agclab.catalogue.report.build_report` writes the report.
"""

from __future__ import annotations

import os
import shlex
import sys
import time
import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar, Sequence

import numpy as np

from agclab.model import kind_label
from agclab.catalogue.configs import (COMPARISONS, CONFIG_BY_KEY, CONFIGS, CONTROLLER_KEYS, STORAGE_KEYS,
                                     Comparison, Config, Scenario)
from agclab.studies.kit import PAPER_BUDGET, Budget, StudyOptions, flag_if_changed, num

__all__ = ["Scenario", "Config", "CONFIGS", "CONFIG_BY_KEY", "CONTROLLER_KEYS", "STORAGE_KEYS", "Comparison",
           "COMPARISONS", "CatalogueOptions", "run_catalogue", "SCHEMA_ID", "QUICK", "FULL", "problem_of"]

SCHEMA_ID = "agclab-catalogue-study/1"


#: the quick budget (``--quick``) and the full one (the paper's), as dicts (runs, pop, generations)
QUICK_BUDGET = Budget(3, 20, 20)
QUICK = dataclasses.asdict(QUICK_BUDGET)
FULL = dataclasses.asdict(PAPER_BUDGET)


@dataclass
class CatalogueOptions(StudyOptions):
    """What ``agclab catalogue-study`` runs.

    ``runs``, ``pop`` and ``generations`` default to the paper's 30 / 50 / 100, or to the
    quick budget (3 / 20 / 20) with ``quick``.  ``alpha`` is the significance level of
    the rank tests (after Holm's correction).
    """

    out: str | os.PathLike = "results/catalogue"
    horizon: float = 50.0
    alpha: float = 0.05

    quick_budget: ClassVar[Budget] = QUICK_BUDGET

    def resolved(self) -> "CatalogueOptions":
        """A copy with the budget filled in, every option checked (:class:`OptionError`)."""
        o = self.resolved_budget()
        o.check_alpha()
        o.check_time(o.horizon)
        return o


def problem_of(cfg: Config, horizon: float = 50.0, dt: float = 0.01):
    """The :class:`~agclab.tuning.problem.TuningProblem` of a configuration (ITAE, the step)."""
    import agclab
    from agclab.loads import LoadKind, paper_load
    from agclab.objectives import Objective
    from agclab.tuning.problem import build_problem

    system = agclab.load_builtin(cfg.study)
    return build_problem(system, cfg.controller, facts=True, storage=cfg.storage, sources=cfg.sources,
                         objective=Objective.ITAE, load=paper_load(LoadKind.STEP), horizon=horizon, dt=dt)


# --------------------------------------------------------------------------- kernels


def _warm(keys: Sequence[str], dt: float) -> None:
    """Compile (or load) the trajectory kernels of ``keys`` (run in a background process)."""
    import agclab

    for k in keys:
        pr = problem_of(CONFIG_BY_KEY[k], horizon=dt * 10, dt=dt)
        cs = pr.compiled
        agclab.simulate_trajectories(cs, cs.layout.default[None], pr.load, horizon=dt * 10, dt=dt)


def _start_warmer(keys: Sequence[str], dt: float):
    """Compile the report's trajectory kernels in a spawned process while the tuning runs
    (they are other kernels than the tuning's); it stops when this process dies."""
    import multiprocessing as mp

    from agclab._procs import run_child

    try:
        p = mp.get_context("spawn").Process(target=run_child, args=(os.getpid(), _warm, list(keys), dt),
                                            daemon=True)
        p.start()
        return p
    except Exception:  # pragma: no cover - no process support: compile lazily instead
        return None


# --------------------------------------------------------------------------- one configuration


class _Fixed:
    """One compiled system as the ``structures`` argument of :func:`agclab.studies.kit.evaluate`."""

    def __init__(self, cs):
        self.cs = cs

    def vector(self, controller, facts, params):
        return self.cs, self.cs.layout.vector({k: float(v) for k, v in params.items()})


def _summary(sr) -> dict:
    """Best, median, quartiles, IQR, mean, std, worst of the final objectives (inf ranks last)."""
    from agclab.tuning.benchmark import percentiles

    v = sr.objectives
    s = sr.summary.to_dict()
    q25, q75 = percentiles(v[:, None], (25, 75))
    s.update({"q25": num(q25[0]), "q75": num(q75[0]),
              "iqr": num(q75[0] - q25[0]) if np.isfinite(q75[0]) else None})
    return s


def _response(cs, system, params, load, horizon: float, dt: float):
    """The best run simulated: reproduce's record plus peaks and the storage's use."""
    from agclab.studies.kit import evaluate

    rec, tr = evaluate(_Fixed(cs), None, True, params, load, horizon, dt)
    if not rec["stable"]:
        return rec, tr
    names = tr.signal_names

    def peak(sigs):
        v = [float(np.nanmax(np.abs(tr[s][:, 0]))) for s in sigs if s in names]
        return max(v) if v else None

    df = [s for s in names if s.startswith("df")]
    tie = [s for s in names if s.startswith("P") and s[1:].isdigit() and len(s) == 3]
    u = [s for s in names if s.startswith("u") and s[1:].isdigit()]
    rec["peaks"] = {"abs_df_hz": peak(df), "abs_tie_pu": peak(tie), "abs_u_pu": peak(u)}
    pmax = {d.name: float(d.component().values().get("Pmax", 0.0)) for d in system.storage}
    sto = {}
    for name in tr.meta.get("storage", []):
        y = np.abs(tr[name][:, 0])
        lim = pmax.get(name, 0.0)
        # time spent at the converter's limit (within 1e-9 pu of it), s
        at = float(np.count_nonzero(y >= lim - 1e-9) * dt) if lim > 0 else 0.0
        sto[name] = {"peak_abs_p_pu": float(y.max()), "pmax_pu": lim or None, "at_limit_s": at,
                     "energy_pu_s": float(np.trapezoid(tr[name][:, 0], tr.t))}
    rec["storage"] = sto
    rec["sources"] = {name: {"peak_abs_p_pu": float(np.abs(tr[name][:, 0]).max())}
                      for name in tr.meta.get("sources", [])}
    return rec, tr


def _sources_doc(system) -> list[dict]:
    """The renewable sources of ``system`` and their driving series, as data."""
    import dataclasses

    out = []
    for src in system.sources:
        ser = src.series
        d = dataclasses.asdict(ser) if dataclasses.is_dataclass(ser) else {}
        out.append({"name": src.name, "kind": kind_label(src.kind), "area": src.area + 1,
                    "params": dict(src.values),
                    "series": {"model": type(ser).__name__,
                               **{k: v for k, v in d.items() if isinstance(v, (int, float, str))}}})
    return out


def _describe_res(system) -> str:
    """The wind and solar scenario in words, from the system's own sources."""
    parts = []
    for s in _sources_doc(system):
        ser = s["series"]
        what = {"wind": "a wind farm", "pv": "a PV plant"}.get(s["kind"], s["kind"])
        pen = s["params"].get("penetration")
        txt = f"{what} ({s['name']}) in area {s['area']}" + (f" at {100 * pen:g} % penetration" if pen else "")
        if ser["model"] == "OUSeries":
            txt += (f", driven by a seeded Ornstein-Uhlenbeck fluctuation of its available power (mean "
                    f"{ser['mean']:g}, sigma {ser['sigma']:g}, tau {ser['tau']:g} s, seed {ser['seed']})")
        else:
            txt += f", driven by a {ser['model']} series"
        parts.append(txt)
    return f"{system.name}: " + "; ".join(parts) + ", the same path in every run, on top of the step load"


def _pid_as_fopid(configs: dict, problems: dict) -> dict:
    """The tuned PID's best as a FOPID with lam = mu = 1 (the same controller to rounding):
    its ITAE on the FOPID's structure, beside the PID's own."""
    from agclab.simulate import simulate_population

    pid = configs["pid"]["best"]
    out: dict[str, Any] = {"pid_itae": pid["objective"], "itae": None, "params": None}
    if pid["objective"] is None:
        return out
    pr = problems["fopid"]
    names = pr.compiled.layout.names
    params = {n: (1.0 if n.endswith((".lam", ".mu")) else float(pid["params"][n])) for n in names}
    x = pr.compiled.layout.vector(params)
    r = simulate_population(pr.compiled, x[None, :], pr.load, horizon=pr.horizon, dt=pr.dt)
    out.update({"itae": num(r.objectives[0, 0]) if bool(r.stable[0]) else None, "params": params})
    return out


# --------------------------------------------------------------------------- the study


def _require_memory(o: CatalogueOptions) -> None:
    """Refuse (ResourceError) a study whose runs and trajectories the machine cannot hold."""
    from agclab.studies.kit import require_study_memory
    from agclab.simulate import check_time

    n_steps = check_time(o.horizon, o.dt)
    dim, n_coef, n_signals = 27, 200, 40  # the largest structures (FPID + RFB, FOPID), rounded up
    traces = len(CONFIGS) * 8.0 * (n_steps + 1) * n_signals * 2
    require_study_memory(o, len(CONFIGS), dim, n_coef, traces, len(CONFIGS))


def _compare(configs: dict, objectives: dict, alpha: float) -> dict:
    """The rank tests of :data:`COMPARISONS`, Holm-corrected as one family."""
    from agclab.tuning.benchmark import holm
    from agclab.tuning.compare import compare_values

    tests = [compare_values(objectives[c.a], objectives[c.b], alpha=alpha, objective="itae",
                            label_a=configs[c.a]["label"], label_b=configs[c.b]["label"]) for c in COMPARISONS]
    padj = holm([t.p_value for t in tests])
    out = {}
    for c, t, pa in zip(COMPARISONS, tests, padj):
        sig = bool(pa < alpha) and t.note is None  # never on a test the run count cannot decide
        d = {"a_key": c.a, "b_key": c.b, "a": configs[c.a]["label"], "b": configs[c.b]["label"],
             "test": "mann-whitney-u two-sided", "n_a": len(t.a), "n_b": len(t.b),
             "median_a": configs[c.a]["summary"]["median"], "median_b": configs[c.b]["summary"]["median"],
             "u": float(t.u), "p_value": float(t.p_value), "p_holm": float(pa), "a12": float(t.a12),
             "magnitude": t.magnitude, "alpha": float(alpha), "significant": sig,
             "better": (("a" if t.a12 > 0.5 else "b") if sig else None), "note": t.note}
        out[c.id] = d
    return out


def run_catalogue(options: CatalogueOptions):
    """Run the study; returns :class:`agclab.reproduce.study.StudyData` (the results
    document without ``report``, and the trajectories of the bests for the figures)."""
    import agclab
    from agclab.objectives import Objective
    from agclab.studies.kit import (Progress, config_seed, default_workers, environment, finish, open_out, tune,
                                    tuned_doc, tuning_stage, utc, worker_pool)
    from agclab.tuning import DESettings, Optimizer
    from agclab.tuning.study import cpu_count

    o = options.resolved()
    from agclab.tuning.bounds import TuningInputs, apply_to_studies

    # every configuration's problem first: a --bounds / --fix that matches none is refused before any run
    tuned_problems = apply_to_studies({cfg.key: problem_of(cfg, o.horizon, o.dt) for cfg in CONFIGS},
                                      o.tuning or TuningInputs())
    # before any work: the output folder, the memory, an unfinished study without --resume
    out = open_out(o, _require_memory)
    started = utc()
    t_start = time.perf_counter()
    show = sys.stderr.isatty() if o.progress is None else bool(o.progress)
    prog = Progress(show, o.runs * len(CONFIGS), o.generations)
    de = DESettings(pop_size=o.pop, generations=o.generations)
    workers = default_workers(o)
    warmer = _start_warmer([c.key for c in CONFIGS], o.dt) if o.dask is None else None

    configs: dict[str, Any] = {}
    problems: dict[str, Any] = {}
    objectives: dict[str, np.ndarray] = {}
    tuning_wall: dict[str, float] = {}
    compile_s = 0.0
    resumed = 0
    with tuning_stage(warmer, prog, "responses"), worker_pool(o, workers, prog.enabled) as pool:
        for cfg in CONFIGS:
            t0 = time.perf_counter()
            problem = tuned_problems[cfg.key]
            problems[cfg.key] = problem
            cseed = config_seed(o.seed, cfg.key)
            sr = tune(problem, Optimizer.DE, de, o, cseed, out, cfg.key, workers, prog.reporter(cfg.label), pool)
            tuning_wall[cfg.key] = time.perf_counter() - t0
            prog.configuration_done("catalogue-study", cfg.label, len(tuning_wall), len(CONFIGS), sr.summary,
                                    tuning_wall[cfg.key])
            compile_s += float(getattr(sr, "compile_s", 0.0))
            resumed += sr.resumed
            objectives[cfg.key] = sr.objectives
            cs = problem.compiled
            system = agclab.load_builtin(cfg.study)
            configs[cfg.key] = {
                "label": cfg.label,
                "controller": kind_label(cfg.controller),
                "study": cfg.study,
                "scenario": cfg.scenario.value,
                "storage": [d.name for d in system.storage] if cfg.storage else [],
                "sources": [s.name for s in system.sources] if cfg.sources else [],
                "facts": "ipfc",
                "optimizer": "de",
                "objective": Objective.ITAE.value,
                **tuned_doc(problem, de, sr, cseed, cfg.key, _summary(sr), sr.full_params[sr.best_position]),
                "n_states": int(cs.n_states),
            }

    t0 = time.perf_counter()
    traces: dict[str, Any] = {}
    for cfg in CONFIGS:
        c = configs[cfg.key]
        pr = problems[cfg.key]
        if c["best"]["objective"] is None:
            c["response"] = {"stable": False, "objectives": None, "metrics": None}
            continue
        rec, tr = _response(pr.compiled, agclab.load_builtin(cfg.study), c["best"]["params"], pr.load,
                            o.horizon, o.dt)
        c["response"] = rec
        traces[cfg.key] = tr
    comparisons = _compare(configs, objectives, o.alpha)
    checks = {"pid_as_fopid": _pid_as_fopid(configs, problems)}
    eval_wall = time.perf_counter() - t0

    res_system = agclab.load_builtin(CONFIG_BY_KEY["fpid-res"].study)
    step_pu = [float(v) for v in problems["fpid"].load.values[0]]
    results: dict[str, Any] = {
        "schema": SCHEMA_ID,
        "agclab_version": agclab.__version__,
        "mode": o.mode,
        "settings": {
            "runs": o.runs, "seed": o.seed, "pop_size": o.pop, "generations": o.generations,
            "horizon_s": o.horizon, "dt_s": o.dt, "alpha": o.alpha, "optimizer": "de", "de": de.to_dict(),
            "objective": "itae", "objective_definition": "int_0^T t * sum_i |ACE_i| dt",
            "step_load_pu": step_pu,
            "scenarios": {"step": f"the paper's step load: {', '.join(f'{v:g}' for v in step_pu)} pu in areas "
                                  f"1-{len(step_pu)} at t = 0",
                          "res": _describe_res(res_system)},
            "sources": _sources_doc(res_system),
            "storage": [{"name": d.name, "kind": kind_label(d.kind), "area": d.area + 1,
                         "pmax_pu": float(d.component().values().get("Pmax", 0.0))}
                        for d in res_system.storage],
            "settling_band": "2 % of max|y| (spec section 6)",
        },
        "environment": environment(),
        "configurations": configs,
        "comparisons": comparisons,
        "checks": checks,
        "run_info": {
            "started_at": started, "finished_at": None, "wall_s": None,
            "stage_wall_s": {"tuning": tuning_wall, "responses": eval_wall},
            "resumed_runs": resumed, "cpu_count": cpu_count(),
            "runs_wall_s_sum": float(sum(r["wall_s"] for c in configs.values() for r in c["runs"])),
            "compile_s_sum": compile_s,
            "workers": None if o.dask else workers, "dask": o.dask,
            "command": "agclab catalogue-study " + " ".join(shlex.quote(a) for a in _argv_of(o)),
        },
    }
    from agclab.catalogue.findings import findings, overview

    results["findings"] = findings(results)
    results["overview"] = overview(results)
    return finish(results, traces, o, prog, t_start)


def _argv_of(o: CatalogueOptions) -> list[str]:
    return o.argv([*flag_if_changed("--horizon", o.horizon, 50.0), *flag_if_changed("--dt", o.dt, 0.01),
                   *flag_if_changed("--alpha", o.alpha, 0.05)])
