"""The standards study (issue 20, item 5): does the ITAE ranking of the paper's controllers
survive NERC's scores under a sampled AGC?

:func:`run_standards` runs three phases on the seed plant (Feleke et al. 2023, three
reheat-thermal areas), for I, PI, PID and FPID, each without and with the IPFC on its lines
(:data:`agclab.standards_study.configs.CONFIGS`):

1. **ITAE on the step, as the paper tunes.**  Each configuration is tuned by the paper's
   DE (DE/rand/1/bin, F = 0.5, CR = 0.98) over N seeded runs on the paper's step load
   (0.1/0.01/0.2 pu at t = 0, 50 s), continuous AGC, ITAE = int t sum|ACE_i| dt;
   resumable study folders ``OUT/runs/itae-<key>/``.
2. **Those gains scored on a regulation hour, sampled.**  The best of every run is
   simulated on the seeded regulation disturbance (:func:`agclab.regulation.regulation_load`,
   ``--horizon`` s, default 3600) with the AGC sampled every T_s (``--agc-periods``,
   default 2 and 4 s), recorded at the AGC's scan instants (every T_s / dt steps, the
   record ``agclab tune --objective cps1`` scores), and scored per area by
   :mod:`agclab.standards`: CPS1 (worst area decides), CPS2 against L10, BAAL.  A run
   that diverges under sampling has no score (``"diverged": true``, scores ``null``); the
   best of each configuration also gets the loop's verdict (:func:`agclab.verdict.loop_verdicts`).
3. **CPS1 tuned directly.**  Each configuration is tuned again for the worst area's CPS1
   on that hour at each T_s (the ``cps1`` objective of :mod:`agclab.tuning.standards`;
   ``OUT/runs/cps1-ts<T>-<key>/``) and scored the same way.

Every best is scored again on a second regulation hour (load seed + 1, never tuned on):
the held-out score.  Controllers I, PI and PID (with or without IPFC) share one compiled
PID + IPFC structure (I: KP = KD = 0; PI: KD = 0; no IPFC: ka = kb = 0, T = 1 s, so its
output stays exactly 0), FPID its FPID + IPFC structure, as ``agclab reproduce --structures
shared`` does.  The findings (:mod:`agclab.standards_study.findings`) compare the
rankings (Kendall's tau-b) and the two tunings (Mann-Whitney U over the runs, Holm).
"""

from __future__ import annotations

import math
import os
import platform
import shlex
import time
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from agclab.components import signals
from agclab.errors import OptionError
from agclab.studies.kit import (PAPER_BUDGET, Budget, StudyOptions, check_int, default_workers, flag_if_changed,
                               num)
from agclab.standards_study.configs import CONFIGS, TUNED, Config, phase_key, ts_key

__all__ = ["StandardsStudyOptions", "run_standards", "score_vectors", "problem_of", "SCHEMA_ID", "QUICK", "FULL",
           "EPSILON10_DEFAULT_HZ"]

SCHEMA_ID = "agclab-standards-study/1"

#: the quick budget (``--quick``) and the full one (the paper's), as dicts (runs, pop, generations)
QUICK_BUDGET = Budget(2, 8, 4)
QUICK = dataclasses.asdict(QUICK_BUDGET)
FULL = dataclasses.asdict(PAPER_BUDGET)

#: ε10 used for L10 when none is given, Hz: the worked example of docs/standards.md (the
#: NERC ε10 of an interconnection is not built into agclab; pass ``--epsilon10``).
EPSILON10_DEFAULT_HZ = 0.0073

#: The step the phase-1 tuning runs (the paper's): 50 s.
STEP_HORIZON_S = 50.0


@dataclass
class StandardsStudyOptions(StudyOptions):
    """What ``agclab standards-study`` runs.

    ``runs``, ``pop`` and ``generations`` (each phase's DE budget) default to the paper's
    30 / 50 / 100, or to the quick budget (2 / 8 / 4) with ``quick``.  ``horizon`` (s) is
    the regulation run of phases 2 and 3, ``agc_periods`` (s) the AGC cycles it is
    sampled at, ``load_seed`` the regulation hour's seed (``load_seed + 1`` is the held-out
    hour), ``interconnection`` / ``epsilon1`` / ``epsilon10`` (Hz) the standards' constants,
    ``alpha`` the significance level of the tests.
    """

    out: str | os.PathLike = "results/standards"
    horizon: float = 3600.0
    agc_periods: tuple[float, ...] = (2.0, 4.0)
    load_seed: int = 0
    interconnection: str = "eastern"
    epsilon1: float | None = None
    epsilon10: float = EPSILON10_DEFAULT_HZ
    alpha: float = 0.05

    quick_budget: ClassVar[Budget] = QUICK_BUDGET

    def resolved(self) -> "StandardsStudyOptions":
        """A copy with the budget filled in, every option checked (:class:`OptionError`)."""
        from agclab.errors import ParameterError
        from agclab.simulate import check_agc_period
        from agclab.tuning.standards import MIN_HORIZON_S, StandardsSettings

        o = self.resolved_budget()
        o.load_seed = check_int(self.load_seed, "--load-seed", 0, "an integer >= 0")
        o.check_alpha()
        if not (isinstance(o.horizon, (int, float)) and math.isfinite(o.horizon) and o.horizon >= MIN_HORIZON_S):
            raise OptionError(f"--horizon {o.horizon:g} s is too short for CPS1 (clock-minute averages); pass "
                              f"--horizon {MIN_HORIZON_S:g} or more (the study's default: 3600)")
        if not (isinstance(o.dt, (int, float)) and math.isfinite(o.dt) and o.dt > 0):
            raise OptionError(f"--dt: {o.dt!r}; need a positive integration step in s (e.g. 0.01)")
        periods = tuple(float(v) for v in o.agc_periods)
        if not periods:
            raise OptionError("--agc-periods: give at least one AGC cycle in s, e.g. --agc-periods 2,4")
        if len(set(periods)) != len(periods):
            raise OptionError(f"--agc-periods: {','.join(f'{v:g}' for v in periods)} names a cycle twice")
        for ts in periods:
            if not (math.isfinite(ts) and ts > 0):
                raise OptionError(f"--agc-periods: {ts:g}; need positive AGC cycles in s (a sampled AGC), "
                                  "e.g. --agc-periods 2,4")
            try:
                check_agc_period(ts, o.dt)
            except ParameterError as e:
                raise OptionError(f"--agc-periods/--dt: {e}") from None
        o.agc_periods = periods
        if not (isinstance(o.epsilon10, (int, float)) and math.isfinite(o.epsilon10) and o.epsilon10 > 0):
            raise OptionError(f"--epsilon10: {o.epsilon10!r}; need a positive frequency in Hz (e.g. 0.0073)")
        StandardsSettings(o.interconnection, o.epsilon1)  # checks both (OptionError)
        o.check_time(o.horizon, STEP_HORIZON_S)  # last: the per-option checks above name their option first
        return o

    @property
    def standards(self):
        from agclab.tuning.standards import StandardsSettings

        return StandardsSettings(self.interconnection, self.epsilon1)


# --------------------------------------------------------------------------- structures


class _Structures:
    """The compiled PID + IPFC and FPID + IPFC structures, per AGC cycle (0: continuous)."""

    def __init__(self):
        import agclab

        self.system = agclab.load_builtin("seed-paper")
        self._cs: dict[tuple[str, float], Any] = {}

    def compiled(self, controller: str, agc_period: float):
        from agclab.compiled import compile_system
        from agclab.components.base import Role
        from agclab.components.registry import builtin

        k = ("fpid" if controller == "fpid" else "pid", float(agc_period))
        if k not in self._cs:
            kind = builtin(Role.CONTROLLER, k[0])
            self._cs[k] = compile_system(self.system.replace(agc_period=k[1]), kind, facts=True)
        return self._cs[k]


def _tuned_and_fixed(cs, cfg: Config) -> tuple[list[str], dict[str, float]]:
    names = cs.layout.names
    keep = TUNED[cfg.controller]
    tune, fixed = [], {}
    for n in names:
        if n.startswith("ipfc"):
            if cfg.ipfc:
                tune.append(n)
            else:  # the IPFC out of the loop: ka = kb = 0 (its output stays 0), T any valid value
                fixed[n] = 1.0 if n.endswith(".T") else 0.0
        elif keep is None or n.split(".")[-1] in keep:
            tune.append(n)
        else:
            fixed[n] = 0.0  # I: KP = KD = 0; PI: KD = 0
    return tune, fixed


def problem_of(structs: _Structures, cfg: Config, *, agc_period: float, load, horizon: float, dt: float,
               standards=None):
    """The tuning problem of a configuration: ITAE (``standards`` None) on the continuous
    loop (``agc_period`` 0), or the worst area's CPS1 with ``standards`` at ``agc_period``."""
    from agclab.objectives import Objective
    from agclab.tuning.problem import TuningProblem
    from agclab.tuning.standards import StandardsObjective

    cs = structs.compiled(cfg.controller, agc_period)
    tune, fixed = _tuned_and_fixed(cs, cfg)
    obj = Objective.ITAE if standards is None else StandardsObjective.CPS1
    return TuningProblem(cs, load, objective=obj, horizon=horizon, dt=dt, tune=tune, fixed=fixed,
                         standards=standards)


# --------------------------------------------------------------------------- scoring


def _bias_sum(system) -> float:
    from agclab.standards import bias_mw_per_01hz

    return float(sum(bias_mw_per_01hz(a.B, a.Pr) for a in system.areas))


def _clean(v) -> list[float | None]:
    return [num(x) for x in np.asarray(v, dtype=float)]


def score_vectors(cs, X: np.ndarray, load, horizon: float, dt: float, epsilon1: float, epsilon10: float,
                  series: bool = False, chunk: int = 64) -> list[dict]:
    """NERC scores of decision vectors ``X`` (P, D) on ``load``, recorded at the AGC's cycle.

    The record keeps every K-th step, K = T_s / dt (:func:`agclab.tuning.standards.sample_stride`:
    1 s without a sampled AGC), as ``agclab tune --objective cps1`` scores; ACE in MW is
    the recorded ACE (pu) times Pr, the frequency error the area's df (Hz), ``B_i = -0.1 B
    Pr`` (MW/0.1 Hz) and ``B_s`` their sum.

    Returns
    -------
    list of dict, one per candidate
        ``{"diverged", "areas": {name: {"cps1", "cf", "cps2", "l10_mw", "baal_minutes",
        "baal_longest_minutes", "baal_compliant"}}, "worst_area", "cps1_min", "cps2_min",
        "baal_compliant"}`` (scores ``None`` for a diverged candidate); with ``series``
        also ``"series"``: the worst area's per-minute CF (CF_minute / ε1², dimensionless),
        clock-minute ACE (MW) and BAAL_low / BAAL_high (MW, ``None`` where the limit does
        not exist), and clock-ten-minute average ACE (MW).
    """
    from agclab.simulate import record_trajectories
    from agclab.standards import baal, bias_mw_per_01hz, cps1_details, cps2_details, l10
    from agclab.tuning.standards import sample_stride

    system = cs.system
    X = np.atleast_2d(np.asarray(X, dtype=float))
    stride = sample_stride(dt, getattr(system, "agc_period", 0.0))
    b_s = _bias_sum(system)
    out: list[dict] = []
    for a in range(0, X.shape[0], chunk):
        # sparse: the kernel the cps1 objective scores with, so a study's score of a gain set
        # is the tuner's value of it to the bit (and an hour costs what the tuning's does)
        tr = record_trajectories(cs, X[a:a + chunk], load, horizon=horizon, dt=dt, stride=stride, sparse=True)
        for p in range(X[a:a + chunk].shape[0]):
            doc: dict[str, Any] = {"diverged": not bool(tr.stable[p]), "areas": {}, "worst_area": None,
                                   "cps1_min": None, "cps2_min": None, "baal_compliant": None}
            if not doc["diverged"]:
                try:
                    details = []
                    for i, area in enumerate(system.areas):
                        b_i = bias_mw_per_01hz(area.B, area.Pr)
                        ace = tr.signal(signals.ace(i), p) * area.Pr
                        df = tr.signal(signals.df(i), p)
                        c1 = cps1_details(tr.t, ace, df, b_i, epsilon1)
                        lim = l10(epsilon10, b_i, b_s)
                        c2 = cps2_details(tr.t, ace, lim) if tr.t[-1] >= 600.0 * (1 - 1e-9) else None
                        ba = baal(tr.t, ace, df, b_i, epsilon1)
                        details.append((area.name, c1, c2, ba, lim))
                except ValueError:  # a non-finite sample the status did not flag: no score
                    doc["diverged"] = True
            if not doc["diverged"]:
                for name, c1, c2, ba, lim in details:
                    doc["areas"][name] = {"cps1": num(c1.cps1_percent), "cf": num(c1.cf),
                                          "cps2": None if c2 is None else num(c2.cps2_percent), "l10_mw": num(lim),
                                          "baal_minutes": ba.minutes_beyond,
                                          "baal_longest_minutes": ba.longest_run_minutes,
                                          "baal_compliant": bool(ba.compliant)}
                w = min(range(len(details)), key=lambda j: details[j][1].cps1_percent)
                name, c1, c2, ba, lim = details[w]
                doc["worst_area"] = name
                doc["cps1_min"] = num(c1.cps1_percent)
                c2s = [d[2].cps2_percent for d in details if d[2] is not None]
                doc["cps2_min"] = num(min(c2s)) if c2s else None
                doc["baal_compliant"] = all(bool(d[3].compliant) for d in details)
                if series:
                    doc["series"] = {
                        "area": name, "epsilon1_hz": epsilon1, "l10_mw": num(lim),
                        "cf_minute": _clean(c1.cf_minute_hz2 / (epsilon1 * epsilon1)),
                        "ace_minute_mw": _clean(ba.ace_minute_mw), "baal_low_mw": _clean(ba.baal_low_mw),
                        "baal_high_mw": _clean(ba.baal_high_mw),
                        "ace_10min_mw": [] if c2 is None else _clean(c2.ace_10min_mw)}
            out.append(doc)
    return out


def _verdicts(cs, X: np.ndarray, load, horizon: float, dt: float) -> list[dict]:
    """The loop's verdict (:func:`agclab.verdict.loop_verdicts`) of each vector: a sampled
    loop's comes from its free response after the horizon."""
    from agclab.verdict import loop_verdicts

    return [{"verdict": v.verdict.value, "stable": bool(v.stable)}
            for v in loop_verdicts(cs, np.atleast_2d(X), load, horizon=horizon, dt=dt)]


# --------------------------------------------------------------------------- the study folder


def _require_memory(o: StandardsStudyOptions) -> None:
    """Refuse (ResourceError) a study whose runs and records the machine cannot hold: the
    tunings (the FPID + IPFC structure's size, rounded up) and one scoring call's record (64
    candidates at the shortest AGC cycle, twice for the kernel's copy)."""
    from agclab.studies.kit import require_study_memory
    from agclab.tuning.standards import sample_stride

    n_rows = int(round(o.horizon / o.dt)) // sample_stride(o.dt, min(o.agc_periods)) + 1
    record = 2 * 8.0 * n_rows * 32 * 64
    require_study_memory(o, len(CONFIGS) * (1 + len(o.agc_periods)), 21, 70, record, 64)


def _open_out(o: StandardsStudyOptions) -> Path:
    """The output folder, checked and made before any work (:func:`agclab.studies.kit.open_out`:
    its path, the memory, an unfinished study there without ``--resume`` refused, a finished
    one's runs replaced)."""
    from agclab.studies.kit import open_out

    return open_out(o, _require_memory)


def _tuning_doc(problem, sr, seed: int, folder: str, cps1: bool) -> dict:
    """A tuning's entry in ``results.json`` (``cps1``: the objective is -CPS1 and the
    readable ``"cps1"`` values are given beside it)."""
    v = sr.objectives
    recs = sr.records()
    runs = []
    for k, r in enumerate(recs):
        ob = num(v[k])
        d = {"run": int(r["run"]), "seed": r["seed"], "objective": ob, "tuner_value": r["objective"],
             "evaluations": r["evaluations"], "wall_s": r["wall_s"]}
        if cps1:
            d["cps1"] = None if ob is None else -ob
        runs.append(d)
    b = sr.best_position
    best = {"run": int(sr.indices[b]), "objective": num(v[b]), "params": dict(sr.full_params[b])}
    if cps1:
        best["cps1"] = None if best["objective"] is None else -best["objective"]
    return {"seed": seed, "folder": f"runs/{folder}", "names": list(problem.names),
            "bounds": {"lower": [float(x) for x in problem.lower], "upper": [float(x) for x in problem.upper]},
            "requested": list(problem.requested), "summary": sr.summary.to_dict(),
            "evaluations": sr.evaluations, "best": best, "runs": runs,
            "wall_s": float(sum(r["wall_s"] for r in recs)), "compile_s": float(getattr(sr, "compile_s", 0.0))}


def _environment() -> dict:
    import numba
    import scipy

    return {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
            "numba": numba.__version__, "platform": platform.platform(terse=True)}


def _say(show: bool, text: str) -> None:
    if show:
        print(f"agclab standards-study: {text}", flush=True)


# --------------------------------------------------------------------------- the study


def run_standards(options: StandardsStudyOptions):
    """Run the study; returns :class:`agclab.studies.kit.StudyData` (the results
    document without ``report``; the figures read their series from it)."""
    import agclab
    from agclab.loads import LoadKind, paper_load
    from agclab.regulation import regulation_load
    from agclab.studies.kit import StudyData, config_seed, tune, worker_pool
    from agclab.standards import bias_mw_per_01hz, l10
    from agclab.tuning import DESettings, Optimizer
    from agclab.tuning.bounds import TuningInputs, apply_to_studies
    from agclab.tuning.study import cpu_count

    o = options.resolved()
    structs = _Structures()
    system = structs.system
    step = paper_load(LoadKind.STEP)
    reg = regulation_load(system.n_areas, seed=o.load_seed, horizon=o.horizon, spec=system.regulation)
    held_out = regulation_load(system.n_areas, seed=o.load_seed + 1, horizon=o.horizon, spec=system.regulation)
    std = o.standards
    e1, e10 = std.epsilon1, float(o.epsilon10)
    problems: dict[str, Any] = {}
    for cfg in CONFIGS:
        problems[phase_key("itae", cfg.key)] = problem_of(structs, cfg, agc_period=0.0, load=step,
                                                          horizon=STEP_HORIZON_S, dt=o.dt)
        for ts in o.agc_periods:
            problems[phase_key("cps1", cfg.key, ts)] = problem_of(structs, cfg, agc_period=ts, load=reg,
                                                                  horizon=o.horizon, dt=o.dt, standards=std)
    # a --bounds / --fix that matches no configuration is refused before any run
    problems = apply_to_studies(problems, o.tuning or TuningInputs())
    out = _open_out(o)
    t_start = time.perf_counter()
    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    show = o.progress is not False
    de = DESettings(pop_size=o.pop, generations=o.generations)
    stage: dict[str, Any] = {"itae_tuning": {}, "cps1_tuning": {}}
    resumed = 0

    def vectors(cfg, ts, params_list):
        cs = structs.compiled(cfg.controller, ts)
        return cs, np.array([cs.layout.vector({k: float(v) for k, v in p.items()}) for p in params_list])

    # one set of worker processes for every tuning of both phases (spawned once)
    workers = default_workers(o)
    with worker_pool(o, workers, False) as pool:
        # phase 1: ITAE on the step, continuous AGC
        itae: dict[str, Any] = {}
        itae_sr: dict[str, Any] = {}
        for k, cfg in enumerate(CONFIGS):
            t0 = time.perf_counter()
            folder = phase_key("itae", cfg.key)
            seed = config_seed(o.seed, folder)
            sr = tune(problems[folder], Optimizer.DE, de, o, seed, out, folder, workers, None, pool)
            resumed += sr.resumed
            itae_sr[cfg.key] = sr
            itae[cfg.key] = _tuning_doc(problems[folder], sr, seed, folder, cps1=False)
            stage["itae_tuning"][cfg.key] = time.perf_counter() - t0
            b = itae[cfg.key]["best"]["objective"]
            _say(show, f"ITAE-tuned {k + 1}/{len(CONFIGS)} {cfg.label}: "
                       + (f"best ITAE {b:.6g}" if b is not None else "no stable run")
                       + f", {stage['itae_tuning'][cfg.key]:.0f} s")

        # phase 3 (tuned before the scoring so that an interrupted study resumes its runs): CPS1 at each Ts
        cps1: dict[str, dict[str, Any]] = {}
        cps1_sr: dict[str, dict[str, Any]] = {}
        for ts in o.agc_periods:
            tk = ts_key(ts)
            cps1[tk], cps1_sr[tk] = {}, {}
            stage["cps1_tuning"][tk] = {}
            for k, cfg in enumerate(CONFIGS):
                t0 = time.perf_counter()
                folder = phase_key("cps1", cfg.key, ts)
                seed = config_seed(o.seed, folder)
                sr = tune(problems[folder], Optimizer.DE, de, o, seed, out, folder, workers, None, pool)
                resumed += sr.resumed
                cps1_sr[tk][cfg.key] = sr
                cps1[tk][cfg.key] = _tuning_doc(problems[folder], sr, seed, folder, cps1=True)
                stage["cps1_tuning"][tk][cfg.key] = time.perf_counter() - t0
                b = cps1[tk][cfg.key]["best"].get("cps1")
                _say(show, f"CPS1-tuned at Ts = {ts:g} s {k + 1}/{len(CONFIGS)} {cfg.label}: "
                           + (f"best CPS1 {b:.6g} %" if b is not None else "no run's best is stable by its verdict")
                           + f", {stage['cps1_tuning'][tk][cfg.key]:.0f} s")

    # phase 2 and the scores of phase 3: every run's best on the regulation hour, sampled
    t0 = time.perf_counter()
    scores: dict[str, dict[str, Any]] = {}
    for ts in o.agc_periods:
        tk = ts_key(ts)
        scores[tk] = {}
        for cfg in CONFIGS:
            # one simulator call for every run's best of both tunings, one for the two bests'
            # held-out run, one for their verdicts (a call of one candidate costs a whole block)
            pair = (("itae_tuned", itae_sr[cfg.key]), ("cps1_tuned", cps1_sr[tk][cfg.key]))
            cs, X = vectors(cfg, ts, [p for _, sr in pair for p in sr.full_params])
            allruns = score_vectors(cs, X, reg, o.horizon, o.dt, e1, e10, series=True)
            n1 = len(pair[0][1].full_params)
            picks, entry = [], {}
            for j, (tuned, sr) in enumerate(pair):
                off = 0 if j == 0 else n1
                runs = allruns[off:off + len(sr.full_params)]
                b = sr.best_position  # ITAE: the lowest ITAE among runs stable by their verdict
                if tuned == "cps1_tuned":
                    # CPS1: the highest score among the runs' bests that did not diverge (the
                    # verdict of a sampled loop's free response is reported beside it, not used)
                    c = [-math.inf if r["cps1_min"] is None else r["cps1_min"] for r in runs]
                    if max(c) > -math.inf:
                        b = int(np.argmax(c))
                    cps1[tk][cfg.key]["best"] = {
                        "run": int(sr.indices[b]), "objective": cps1[tk][cfg.key]["runs"][b]["tuner_value"],
                        "cps1": runs[b]["cps1_min"], "params": dict(sr.full_params[b]),
                        "selected_by": "the highest worst-area CPS1 of the runs' bests that did not diverge"}
                best = dict(runs[b])
                best["run"] = int(sr.indices[b])
                picks.append(off + b)
                entry[tuned] = {"best": best,
                                "runs": [{"run": int(i), "diverged": r["diverged"], "cps1_min": r["cps1_min"],
                                          "cps2_min": r["cps2_min"], "baal_compliant": r["baal_compliant"]}
                                         for i, r in zip(sr.indices, runs)]}
            ho = score_vectors(cs, X[picks], held_out, o.horizon, o.dt, e1, e10)
            vd = _verdicts(cs, X[picks], reg, o.horizon, o.dt)
            for j, (tuned, _) in enumerate(pair):
                entry[tuned]["best"].update(vd[j])
                entry[tuned]["best"]["held_out"] = {k: ho[j][k] for k in ("diverged", "cps1_min", "cps2_min",
                                                                         "baal_compliant", "worst_area")}
            scores[tk][cfg.key] = entry
        _say(show, f"scored Ts = {ts:g} s")
    stage["scoring"] = time.perf_counter() - t0

    results: dict[str, Any] = {
        "schema": SCHEMA_ID,
        "agclab_version": agclab.__version__,
        "mode": o.mode,
        "settings": {
            "runs": o.runs, "seed": o.seed, "pop_size": o.pop, "generations": o.generations, "dt_s": o.dt,
            "de": de.to_dict(), "alpha": o.alpha, "study": "seed-paper",
            "step_horizon_s": STEP_HORIZON_S, "step_load_pu": [float(v) for v in step.values[0]],
            "itae_definition": "int_0^T t * sum_i |ACE_i| dt (continuous AGC, the paper's step)",
            "horizon_s": o.horizon, "agc_periods_s": list(o.agc_periods), "load_seed": o.load_seed,
            "held_out_load_seed": o.load_seed + 1, "regulation": reg.label,
            "interconnection": o.interconnection, "epsilon1_hz": e1, "epsilon10_hz": e10,
            "epsilon10_assumed": o.epsilon10 == EPSILON10_DEFAULT_HZ,
            "b_s_mw_per_01hz": _bias_sum(system),
            "l10_mw": {a.name: l10(e10, bias_mw_per_01hz(a.B, a.Pr), _bias_sum(system)) for a in system.areas},
            "record": "every T_s / dt steps (the AGC's scan instants), as tune --objective cps1 scores",
            "cps1_definition": "min over areas of CPS1 (%), BAL-001-2 Attachment 1 over the complete clock "
                               "minutes of the horizon; tuned as -CPS1",
            "structures": "I, PI, PID on the PID + IPFC structure (unused gains 0), FPID on FPID + IPFC; "
                          "no IPFC: ka = kb = 0, T = 1 s",
        },
        "configurations": {c.key: {"label": c.label, "controller": c.controller, "ipfc": c.ipfc}
                           for c in CONFIGS},
        "itae_tuning": itae,
        "cps1_tuning": cps1,
        "scores": scores,
        "environment": _environment(),
        "run_info": {
            "started_at": started, "finished_at": None, "wall_s": None, "stage_wall_s": stage,
            "resumed_runs": resumed, "cpu_count": cpu_count(),
            "runs_wall_s_sum": float(sum(d["wall_s"] for d in itae.values())
                                     + sum(d["wall_s"] for t in cps1.values() for d in t.values())),
            "compile_s_sum": float(sum(d["compile_s"] for d in itae.values())
                                   + sum(d["compile_s"] for t in cps1.values() for d in t.values())),
            "workers": workers, "dask": o.dask,
            "command": "agclab standards-study " + " ".join(shlex.quote(a) for a in _argv_of(o)),
        },
    }
    from agclab.standards_study.findings import analyse

    results.update(analyse(results))
    results["run_info"]["wall_s"] = time.perf_counter() - t_start
    data = StudyData(results, {}, o)
    data._t_start = t_start  # type: ignore[attr-defined]
    return data


def _argv_of(o: StandardsStudyOptions) -> list[str]:
    own = ["--horizon", f"{o.horizon:g}", "--agc-periods", ",".join(f"{v:g}" for v in o.agc_periods),
           "--load-seed", str(o.load_seed), *flag_if_changed("--dt", o.dt, 0.01)]
    if o.interconnection != "eastern":
        own += ["--interconnection", o.interconnection]
    if o.epsilon1 is not None:
        own += ["--epsilon1", f"{o.epsilon1:g}"]
    return o.argv([*own, *flag_if_changed("--epsilon10", o.epsilon10, EPSILON10_DEFAULT_HZ),
                   *flag_if_changed("--alpha", o.alpha, 0.05)])
