"""The paper's whole study, end to end (issue 4; spec sections 1-8).

:func:`run_reproduce` tunes every configuration with :func:`agclab.tuning.study.run_study`
(one resumable study folder per configuration under ``OUT/runs/``), evaluates the best
of each, the paper's published gains, the random load scenarios and the loop without
secondary control, and returns the ``results.json`` document (schema:
:mod:`agclab.reproduce.schema`, ``docs/report.md``) together with the trajectories the
figures need.  :func:`agclab.reproduce.build_report` then writes the report.

Structures
----------
Each distinct compiled structure costs a numba compile once per machine.  In
``structures="native"`` (the full study's default) every controller is compiled as
itself.  In ``"shared"`` (``--quick``'s default) I, PI and PID, with or without IPFC,
and the loop without control are all simulated on the PID + IPFC structure: I is PID
with KP = KD = 0, PI has KD = 0, and "no IPFC" is the IPFC with ka = kb = 0 (its output
then stays exactly 0).  The equations are the same; values agree with the native
structures to rounding (about 1e-12, see the tests).
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping, Sequence

import numpy as np

from agclab.components import signals
from agclab.errors import OptionError
from agclab.reproduce.configs import CONFIG_BY_KEY, CONFIGS, LOAD_KEYS, MAIN_KEYS, OBJECTIVE_KEYS, Config
from agclab.studies.kit import (
    Budget,
    Progress,
    StudyData,
    StudyOptions,
    config_seed,
    default_workers,
    environment,
    evaluate,
    finish,
    open_out,
    require_study_memory,
    tune,
    tuned_doc,
    tuning_stage,
    utc,
    worker_pool,
)

__all__ = ["Config", "CONFIGS", "MAIN_KEYS", "OBJECTIVE_KEYS", "ReproduceOptions", "StudyData",
           "run_reproduce", "config_seed", "SCHEMA_ID"]

SCHEMA_ID = "agclab-reproduce/1"


#: the quick budget (``--quick``); the full one is the paper's (PAPER_BUDGET)
QUICK_BUDGET = Budget(5, 30, 40)


@dataclass
class ReproduceOptions(StudyOptions):
    """What ``agclab reproduce`` runs.

    ``runs``, ``pop`` and ``generations`` default to the paper's 30 / 50 / 100, or to the
    quick budget with ``quick``.
    """

    out: str | os.PathLike = "results/seed-paper"
    structures: str | None = None       # native / shared (default: shared if quick)
    horizon: float = 50.0

    quick_budget: ClassVar[Budget] = QUICK_BUDGET

    def resolved(self) -> "ReproduceOptions":
        """A copy with the budget filled in, every option checked (:class:`OptionError`)."""
        o = self.resolved_budget()
        o.structures = self.structures or ("shared" if self.quick else "native")
        if o.structures not in ("native", "shared"):
            raise OptionError(f"structures: {o.structures!r}; allowed: native, shared")
        return o


# --------------------------------------------------------------------------- structures


class Structures:
    """Compiled systems and decision vectors, native or shared (see the module docstring)."""

    def __init__(self, system, mode: str):
        self.system = system
        self.mode = mode
        self._cs: dict[tuple[str, bool], Any] = {}

    def _kind(self, controller: str) -> type:
        """The component class of one of the study's controllers (i, pi, pid, fpid, none)."""
        from agclab.components.base import Role
        from agclab.components.registry import builtin

        if controller not in ("i", "pi", "pid", "fpid", "none"):
            raise KeyError(controller)  # not a controller of the paper's study
        return builtin(Role.CONTROLLER, controller)

    def key(self, controller: str, facts: bool) -> tuple[str, bool]:
        if self.mode == "shared":
            return ("fpid" if controller == "fpid" else "pid", True)
        return (controller, bool(facts))

    def compiled(self, controller: str, facts: bool):
        from agclab.compiled import compile_system

        k = self.key(controller, facts)
        if k not in self._cs:
            self._cs[k] = compile_system(self.system, self._kind(k[0]), facts=k[1])
        return self._cs[k]

    def all_keys(self, need_native_extras: bool = True) -> list[tuple[str, bool]]:
        """Structures the study uses (for warming the kernel cache)."""
        ks = {self.key(c.controller, True) for c in CONFIGS}
        ks |= {self.key("none", False), self.key("i", False), self.key("pi", False), self.key("fpid", False)}
        return sorted(ks)

    def vector(self, controller: str, facts: bool, params: Mapping[str, float]):
        """(compiled system, decision vector) for a controller's named parameters."""
        cs = self.compiled(controller, facts)
        names = cs.layout.names
        p = {k: float(v) for k, v in params.items() if k in names}
        unknown = [k for k in params if k not in names]
        if unknown and self.mode == "native":
            raise OptionError(f"parameters {unknown} are not in the {controller} layout")
        if self.mode == "shared" and controller != "fpid":
            for n in names:
                if n.startswith("area") and n not in p:
                    p[n] = 0.0  # I: KP = KD = 0; PI: KD = 0; none: all zero
        if not facts:
            for n in names:
                if n.startswith("ipfc"):
                    p[n] = 1.0 if n.endswith(".T") else 0.0
        return cs, cs.layout.vector(p)

    def problem(self, cfg: Config, load, horizon: float, dt: float):
        from agclab.objectives import Objective
        from agclab.tuning.problem import TuningProblem

        cs = self.compiled(cfg.controller, True)
        obj = Objective.parse(cfg.objective)
        if self.mode == "native" or cfg.controller in ("fpid", "pid"):
            return TuningProblem(cs, load, objective=obj, horizon=horizon, dt=dt)
        keep = {"i": ("KI",), "pi": ("KP", "KI")}[cfg.controller]
        tune = [n for n in cs.layout.names if n.startswith("ipfc") or n.split(".")[-1] in keep]
        fixed = {n: 0.0 for n in cs.layout.names if n not in tune}
        return TuningProblem(cs, load, objective=obj, horizon=horizon, dt=dt, tune=tune, fixed=fixed)


def _warm_structures(system_name: str, mode: str, keys: Sequence[tuple[str, bool]], horizon: float, dt: float) -> None:
    """Compile the trajectory kernels of ``keys`` (run in a background process)."""
    import agclab
    from agclab.loads import LoadKind, paper_load

    st = Structures(agclab.load_builtin(system_name), mode)
    load = paper_load(LoadKind.STEP)
    for c, f in keys:
        cs = st.compiled(c, f)
        agclab.simulate_trajectories(cs, cs.layout.default[None], load, horizon=dt * 10, dt=dt)


def _start_warmer(mode: str, keys, horizon: float, dt: float):
    """Start compiling the trajectory kernels in a spawned process (halves a cold start)."""
    import multiprocessing as mp

    from agclab._procs import run_child

    try:  # run_child: the compile stops when this process dies, even by kill -9
        p = mp.get_context("spawn").Process(
            target=run_child, args=(os.getpid(), _warm_structures, "seed-paper", mode, list(keys), horizon, dt),
            daemon=True)
        p.start()
        return p
    except Exception:  # pragma: no cover - no process support: compile lazily instead
        return None


# --------------------------------------------------------------------------- progress


# --------------------------------------------------------------------------- evaluation


def _paper_params(rep: Mapping, controller: str) -> tuple[dict, dict]:
    """The paper's published gains (Tables 6-11) as agclab parameter names."""
    g = rep["gains"]
    names = {"fpid": ("table6_fpid", ("K1", "K2", "K3", "K4"), "table7_ipfc_with_fpid"),
             "i": ("table8_i", ("KI",), "table9_ipfc_with_i"),
             "pi": ("table10_pi", ("KP", "KI"), "table11_ipfc_with_pi")}[controller]
    tab, cols, itab = names
    ctrl = {}
    for a in (1, 2, 3):
        for c, v in zip(cols, g[tab][f"area{a}"]):
            ctrl[f"area{a}.{c}"] = float(v)
    ipfc = {}
    for a in (1, 2, 3):
        for c, v in zip(("T", "ka", "kb"), g[itab][f"area{a}"]):
            ipfc[f"ipfc{a}.{c}"] = float(v)
    return ctrl, ipfc


def _itae_definitions(tr) -> dict:
    """ITAE of the uncontrolled loop under several definitions (Table 16's 187.58)."""
    t = tr.t
    def itae(y):
        return float(np.trapezoid(t * y, t))
    def iae(y):
        return float(np.trapezoid(y, t))
    df = sum(np.abs(tr[signals.df(i)][:, 0]) for i in range(3))
    tie = sum(np.abs(tr[s][:, 0]) for s in ("P12", "P23", "P13"))
    d = {
        "itae_sum_abs_ace": {"value": float(tr.objectives[0, 0]),
                             "definition": "int_0^50 t * sum_i |ACE_i| dt (agclab's ITAE, spec section 3)"},
        "itae_sum_abs_df": {"value": itae(df), "definition": "int_0^50 t * sum_i |df_i| dt"},
        "itae_ft": {"value": float(tr.objectives[0, 4]),
                    "definition": "int_0^50 t * (sum_i |df_i| + sum_lines |P_ij|) dt (ITAE_FT)"},
        "itae_sum_abs_tie": {"value": itae(tie), "definition": "int_0^50 t * sum_lines |P_ij| dt"},
        "iae_sum_abs_ace": {"value": float(tr.objectives[0, 1]), "definition": "int_0^50 sum_i |ACE_i| dt"},
        "itae_abs_ace_area_mean": {"value": float(tr.objectives[0, 0]) / 3.0,
                                   "definition": "(1/3) int_0^50 t * sum_i |ACE_i| dt (mean over areas)"},
    }
    return d


def _load_label(key: str) -> str:
    return {"random": "random load in all areas", "case1": "case 1", "case2": "case 2", "case3": "case 3"}[key]


# --------------------------------------------------------------------------- the study


#: Trajectories the report keeps: 8 configurations, 6 paper-gain loops, no control and
#: 4 random loads x 4 controllers.
N_TRACES = len(CONFIGS) + 6 + 1 + len(LOAD_KEYS) * len(MAIN_KEYS)


def _require_memory(o: ReproduceOptions) -> None:
    """Refuse (ResourceError) a study whose runs and trajectories the machine cannot hold."""
    from agclab.simulate import check_time

    n_steps = check_time(o.horizon, o.dt)
    dim, n_coef, n_signals = 21, 70, 32  # the largest structure of the study (FPID + IPFC), rounded up
    traces = N_TRACES * 8.0 * (n_steps + 1) * n_signals + 8.0 * 16 * (n_steps + 1) * n_signals
    require_study_memory(o, len(CONFIGS), dim, n_coef, traces, N_TRACES)


def run_reproduce(options: ReproduceOptions) -> StudyData:
    """Run the study; returns the results document and the trajectories for the report."""
    import agclab
    from agclab.builtin import paper_reported
    from agclab.loads import LoadKind, paper_load
    from agclab.tuning import DESettings, Optimizer, PSOSettings
    from agclab.tuning.compare import compare_values
    from agclab.tuning.study import cpu_count

    o = options.resolved()
    system = agclab.load_builtin("seed-paper")
    structs = Structures(system, o.structures)
    step = paper_load(LoadKind.STEP)
    from agclab.tuning.bounds import TuningInputs, apply_to_studies

    # every configuration's problem first: a --bounds / --fix that matches none is refused before any run
    tuned_problems = apply_to_studies({cfg.key: structs.problem(cfg, step, o.horizon, o.dt) for cfg in CONFIGS},
                                      o.tuning or TuningInputs())
    # before any work: the output folder, and the memory of the eight studies and the report
    out = open_out(o, _require_memory)
    started = utc()
    t_start = time.perf_counter()
    stage_wall: dict[str, Any] = {"tuning": {}}
    rep = paper_reported()
    show = sys.stderr.isatty() if o.progress is None else bool(o.progress)
    prog = Progress(show, o.runs * len(CONFIGS), o.generations)

    warmer = None
    if o.dask is None:
        traj_keys = structs.all_keys()
        warmer = _start_warmer(o.structures, traj_keys, o.horizon, o.dt)

    de = DESettings(pop_size=o.pop, generations=o.generations)
    pso = PSOSettings(swarm_size=o.pop, generations=o.generations)
    workers = default_workers(o)

    configs: dict[str, Any] = {}
    studies: dict[str, Any] = {}
    resumed_runs = 0
    with tuning_stage(warmer, prog, "trajectories"), worker_pool(o, workers, prog.enabled) as pool:
        for cfg in CONFIGS:
            t0 = time.perf_counter()
            problem = tuned_problems[cfg.key]
            opt = Optimizer.DE if cfg.optimizer == "de" else Optimizer.PSO
            settings = de if opt is Optimizer.DE else pso
            cseed = config_seed(o.seed, cfg.key)
            sr = tune(problem, opt, settings, o, cseed, out, cfg.key, workers, prog.reporter(cfg.label), pool)
            resumed_runs += sr.resumed
            studies[cfg.key] = sr
            stage_wall["tuning"][cfg.key] = time.perf_counter() - t0
            prog.configuration_done("reproduce", cfg.label, len(studies), len(CONFIGS), sr.summary,
                                    stage_wall["tuning"][cfg.key])
            configs[cfg.key] = {
                "label": cfg.label,
                "controller": cfg.controller,
                "optimizer": cfg.optimizer,
                "objective": cfg.objective,
                "role": cfg.role,
                "facts": "ipfc",
                **tuned_doc(problem, settings, sr, cseed, cfg.key, sr.summary.to_dict(), sr.best.params),
            }

    t0 = time.perf_counter()
    traces: dict[str, Any] = {}
    # best of every configuration under the step
    for cfg in CONFIGS:
        c = configs[cfg.key]
        if c["best"]["objective"] is None:
            c["step"] = {"stable": False, "objectives": None, "metrics": None}
            continue
        rec, tr = evaluate(structs, cfg.controller, True, c["best"]["params"], step, o.horizon, o.dt,
                            linear=cfg.controller != "fpid")
        c["step"] = rec
        traces[cfg.key] = tr

    # the paper's published gains on agclab's model
    paper_gains = {}
    for ctrl, label, tabs in (("fpid", "FPID", (6, 7)), ("i", "I", (8, 9)), ("pi", "PI", (10, 11))):
        cp, ip = _paper_params(rep, ctrl)
        entry = {"label": f"paper's {label} gains (Table {tabs[0]})", "controller": ctrl, "tables": list(tabs),
                 "params": {**cp, **ip}}
        rec, tr = evaluate(structs, ctrl, True, {**cp, **ip}, step, o.horizon, o.dt, linear=ctrl != "fpid")
        entry["with_ipfc"] = rec
        traces[f"paper-{ctrl}"] = tr
        rec2, tr2 = evaluate(structs, ctrl, False, cp, step, o.horizon, o.dt, linear=ctrl != "fpid")
        entry["without_ipfc"] = rec2
        traces[f"paper-{ctrl}-noipfc"] = tr2
        paper_gains[ctrl] = entry

    # the loop without secondary control (and without IPFC)
    rec, tr = evaluate(structs, "none", False, {}, step, o.horizon, o.dt, linear=True)
    rec["itae_definitions"] = _itae_definitions(tr)
    rec["label"] = "without secondary control (no IPFC)"
    traces["none"] = tr
    no_control = rec

    # random loads: every main controller; the FPID + IPFC is the paper's subject
    kinds = {"random": LoadKind.RANDOM, "case1": LoadKind.CASE1, "case2": LoadKind.CASE2, "case3": LoadKind.CASE3}
    loads_doc = {}
    for lk in LOAD_KEYS:
        ld = paper_load(kinds[lk], seed=o.seed, horizon=o.horizon)
        entry = {"label": ld.label, "name": _load_label(lk), "seed": o.seed, "hold_s": 5.0,
                 "times": [float(v) for v in ld.times], "values": [[float(x) for x in row] for row in ld.values],
                 "controllers": {}}
        for key in MAIN_KEYS:
            cfg = CONFIG_BY_KEY[key]
            c = configs[key]
            if c["best"]["objective"] is None:
                entry["controllers"][key] = {"stable": False, "objectives": None, "metrics": None}
                continue
            r, trl = evaluate(structs, cfg.controller, True, c["best"]["params"], ld, o.horizon, o.dt)
            entry["controllers"][key] = r
            traces[f"{lk}:{key}"] = trl
        loads_doc[lk] = entry

    # statistics and rank tests
    def cmp(a, b):
        A, B = studies[a], studies[b]
        c = compare_values(A.objectives, B.objectives, objective="itae", label_a=configs[a]["label"],
                           label_b=configs[b]["label"])
        d = c.to_dict()
        d.update({"a_key": a, "b_key": b, "verdict": c.verdict()})
        return d

    comparisons = {
        "de_vs_pso_pid": cmp("de-pid", "pso-pid"),
        "fpid_vs_pi": cmp("de-fpid", "de-pi"),
        "pi_vs_i": cmp("de-pi", "de-i"),
        "de_pi_vs_pso_pid": cmp("de-pi", "pso-pid"),
    }
    stage_wall["evaluation"] = time.perf_counter() - t0

    results = {
        "schema": SCHEMA_ID,
        "agclab_version": agclab.__version__,
        "study": "seed-paper",
        "mode": o.mode,
        "settings": {
            "runs": o.runs, "seed": o.seed, "pop_size": o.pop, "generations": o.generations,
            "horizon_s": o.horizon, "dt_s": o.dt, "structures": o.structures,
            "de": de.to_dict(), "pso": pso.to_dict(),
            "step_load_pu": [0.1, 0.01, 0.2], "load_seed": o.seed, "random_hold_s": 5.0,
            "settling_band": "2 % of max|y| (spec section 6)",
            "objective_definitions": {
                "itae": "int_0^T t * sum_i |ACE_i| dt", "iae": "int_0^T sum_i |ACE_i| dt",
                "itse": "int_0^T t * sum_i ACE_i^2 dt", "ise": "int_0^T sum_i ACE_i^2 dt",
                "itae_ft": "int_0^T t * (sum_i |df_i| + sum_lines |P_ij|) dt"},
        },
        "environment": environment(),
        "configurations": configs,
        "paper_gains": paper_gains,
        "no_control": no_control,
        "loads": loads_doc,
        "comparisons": comparisons,
        "paper_reported": rep,
        "run_info": {
            "started_at": started, "finished_at": None, "wall_s": None, "stage_wall_s": stage_wall,
            "resumed_runs": resumed_runs, "cpu_count": cpu_count(),
            "runs_wall_s_sum": float(sum(r["wall_s"] for c in configs.values() for r in c["runs"])),
            "compile_s_sum": float(sum(getattr(sr, "compile_s", 0.0) for sr in studies.values())),
            "workers": None if o.dask else workers, "dask": o.dask,
            "command": "agclab reproduce " + " ".join(_argv_of(o)),
        },
    }
    from agclab.reproduce.findings import findings

    results["findings"] = findings(results)
    return finish(results, traces, o, prog, t_start)


def _argv_of(o: ReproduceOptions) -> list[str]:
    return o.argv(["--structures", str(o.structures)], out=False)
