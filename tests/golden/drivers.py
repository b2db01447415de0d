"""Golden runs of the optimisers' generation drivers (DE, PSO and the ask/tell path).

Pins, to the bit, what a run of each driver does: every candidate and threshold it asks
for (a digest of their bytes, in order), its best vector and objective, its evaluation
and generation counts, its stop reason, its histories, its improvements (the
best-so-far records of :func:`agclab.tuning.base.record_steps`) and the progress events
its callback receives.  Written before the drivers were merged into one
(:mod:`agclab.tuning.driver`, issue 23) so that the merge can be shown to change nothing.

Cases: DE and PSO on the seed-paper I + IPFC and FPID + IPFC problems (tiny budgets,
early termination on), DE and PSO variants on a numpy test function whose objective
honours the threshold contract (every strategy, scale-factor mode and bound rule, budget
cuts, target and callback stops), lockstep, and the ask/tell path (the example's
(1 + lambda)-ES, nevergrad, cma, pymoo GA and NSGA-II).

The runs of the third-party libraries (:data:`LIBRARY_CASES`: nevergrad, cma, pymoo) are
pinned by their requests themselves instead of a digest, and compared to 1e-12 relative
(``tests/test_golden_drivers.py``): those libraries compute their candidates with numpy's
float64 ``power``, ``exp`` and ``log``, whose loops are SVML approximations on AVX-512 CPUs
(up to 4 ulp from the C library's), so their requests are not the same to the bit on every
machine (pymoo's GA's differed in the last bits between two machines, with the same best,
histories and events); what agclab's driver does with them still shows at 1e-12.

Regenerate with ``python -m tests.golden.drivers`` (only when a change of the numbers
is intended).
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
PATH = HERE / "drivers.json"
#: the cases whose candidates a third-party library computes (pinned to 1e-12, see above)
LIBRARY_CASES = frozenset({"nevergrad-TwoPointsDE", "cma", "pymoo-GA", "pymoo-NSGA2"})


class Recorder:
    """A batched objective that digests every request (X, thresholds) it answers."""

    def __init__(self, f, thresholds=True, n_objectives=1):
        self.f = f
        self.h = hashlib.sha256()
        self.calls = 0
        self.requests: list = []          # [X rows, thresholds or None] per call
        self.accepts_thresholds = thresholds
        if n_objectives != 1:
            self.n_objectives = n_objectives

    def __call__(self, X, thresholds=None):
        X = np.ascontiguousarray(X, dtype=np.float64)
        self.h.update(str(X.shape).encode())
        self.h.update(X.tobytes())
        if thresholds is None:
            self.h.update(b"none")
            self.requests.append([X.tolist(), None])
            out = self.f(X)
        else:
            t = np.ascontiguousarray(thresholds, dtype=np.float64)
            self.h.update(t.tobytes())
            self.requests.append([X.tolist(), [_f(v) for v in t]])
            out = self.f(X, thresholds=t)
        self.calls += 1
        return out

    def digest(self) -> str:
        return self.h.hexdigest()


def rastrigin(X, thresholds=None):
    """Rastrigin (shifted), with the threshold contract: a value above its threshold is
    returned as a lower bound above it (half-way), as an early-terminated simulation would."""
    Z = X - 0.3
    f = 10.0 * X.shape[1] + np.sum(Z * Z - 10.0 * np.cos(2.0 * np.pi * Z), axis=1)
    f = np.where(np.abs(X[:, 0]) > 4.5, np.inf, f)  # an "unstable" corner
    thr = thresholds
    if thr is not None:
        over = f > thr
        f = np.where(over & np.isfinite(thr), 0.5 * (thr + np.where(np.isfinite(f), f, thr + 2.0)), f)
    return f


def two_objectives(X):
    return np.stack([np.sum((X - 1.0) ** 2, axis=1), np.sum((X + 1.0) ** 2, axis=1)], axis=1)


def _f(v):
    return None if v is None else (float(v) if math.isfinite(v) else repr(float(v)))


def summarise(res, rec: Recorder | None, events, digest: bool = True) -> dict:
    out = {
        "optimizer": str(getattr(res.optimizer, "value", res.optimizer)),
        "evaluations": int(res.evaluations),
        "generations": int(res.generations),
        "stop_reason": res.stop_reason.value,
        "history_evaluations": [int(e) for e in res.history_evaluations],
        "seed": res.seed,
    }
    if hasattr(res, "F"):  # a Pareto result
        out["X"] = [[float(v) for v in r] for r in res.X]
        out["F"] = [[float(v) for v in r] for r in res.F]
        out["history_front_size"] = [int(v) for v in res.history_front_size]
        out["history_ideal"] = [[_f(v) for v in r] for r in res.history_ideal]
    else:
        out["objective"] = _f(res.objective)
        out["x"] = [float(v) for v in res.x]
        out["history_best"] = [_f(v) for v in res.history_best]
        out["history_median"] = [_f(v) for v in res.history_median]
        out["improvements"] = [[int(n), _f(v)] for n, v in res.improvements]
    if rec is not None:
        out["calls"] = rec.calls
        if digest:
            out["requests_sha256"] = rec.digest()
        else:
            out["requests"] = rec.requests
    if events is not None:
        out["events"] = [[e.generation, e.evaluations, _f(e.best), _f(e.median)] for e in events]
    return out


def _callback(events, stop_at=None):
    def cb(info):
        events.append(info)
        return stop_at is not None and info.generation >= stop_at
    return cb


def _run(fn, objective, lower, upper, settings, seed, *, stop_at=None, names=None, init=None):
    events: list = []
    rec = Recorder(objective)
    res = fn(rec, lower, upper, settings, seed=seed, names=names, init=init,
             callback=_callback(events, stop_at))
    return summarise(res, rec, events)


def _steps_run(settings, objective, lower, upper, seed, *, stop_at=None, n_objectives=1, digest=True):
    from agclab.tuning.base import accepts_thresholds
    from agclab.tuning.driver import drive

    events: list = []
    rec = Recorder(objective, thresholds=n_objectives == 1, n_objectives=n_objectives)
    steps = settings.steps(lower, upper, seed=seed, callback=_callback(events, stop_at))
    res = drive(steps, rec, accepts_thresholds(rec))
    return summarise(res, rec, events, digest)


def numpy_cases() -> dict:
    from agclab.tuning import (BoundHandling, DESettings, FMode, PSOSettings, PSOVariant, Strategy,
                               differential_evolution, particle_swarm)

    lo, hi = -np.full(4, 5.0), np.full(4, 5.0)
    out = {}
    k = 0
    for strategy in Strategy:
        for f_mode in FMode:
            for bounds in BoundHandling:
                s = DESettings(pop_size=7, generations=5, strategy=strategy, f_mode=f_mode, bounds=bounds)
                out[f"de-{strategy.value}-{f_mode.value}-{bounds.value}"] = _run(
                    differential_evolution, rastrigin, lo, hi, s, 100 + k)
                k += 1
    out["de-budget-cut"] = _run(differential_evolution, rastrigin, lo, hi,
                                DESettings(pop_size=6, generations=10, max_evaluations=33), 5)
    out["de-budget-exact"] = _run(differential_evolution, rastrigin, lo, hi,
                                  DESettings(pop_size=6, generations=10, max_evaluations=36), 5)
    out["de-budget-full"] = _run(differential_evolution, rastrigin, lo, hi,
                                 DESettings.for_budget(None, pop_size=6, max_evaluations=42), 5)
    out["de-target"] = _run(differential_evolution, rastrigin, lo, hi,
                            DESettings(pop_size=10, generations=40, target=25.0), 6)
    out["de-target-initial"] = _run(differential_evolution, rastrigin, lo, hi,
                                    DESettings(pop_size=10, generations=40, target=1e9), 6)
    out["de-callback"] = _run(differential_evolution, rastrigin, lo, hi,
                              DESettings(pop_size=6, generations=10), 7, stop_at=3)
    out["de-callback-initial"] = _run(differential_evolution, rastrigin, lo, hi,
                                      DESettings(pop_size=6, generations=10), 7, stop_at=0)
    out["de-zero-generations"] = _run(differential_evolution, rastrigin, lo, hi,
                                      DESettings(pop_size=6, generations=0), 8)
    out["de-init"] = _run(differential_evolution, rastrigin, lo, hi, DESettings(pop_size=6, generations=4), 9,
                          init=[[0.3, 0.3, 0.3, 0.3], [9.0, -9.0, 0.0, 1.0]], names=["a", "b", "c", "d"])
    out["de-generator-seed"] = _run(differential_evolution, rastrigin, lo, hi,
                                    DESettings(pop_size=6, generations=3), np.random.default_rng(12))
    for variant in PSOVariant:
        for bounds in (BoundHandling.CLIP, BoundHandling.REFLECT, BoundHandling.RANDOM):
            s = PSOSettings(swarm_size=7, generations=6, variant=variant, bounds=bounds)
            out[f"pso-{variant.value}-{bounds.value}"] = _run(particle_swarm, rastrigin, lo, hi, s, 200 + k)
            k += 1
    out["pso-budget-cut"] = _run(particle_swarm, rastrigin, lo, hi,
                                 PSOSettings(swarm_size=6, generations=10, max_evaluations=33), 5)
    out["pso-budget-exact"] = _run(particle_swarm, rastrigin, lo, hi,
                                   PSOSettings(swarm_size=6, generations=10, max_evaluations=36), 5)
    out["pso-target"] = _run(particle_swarm, rastrigin, lo, hi,
                             PSOSettings(swarm_size=10, generations=40, target=25.0), 6)
    out["pso-callback"] = _run(particle_swarm, rastrigin, lo, hi,
                               PSOSettings(swarm_size=6, generations=10), 7, stop_at=3)
    out["pso-one-generation"] = _run(particle_swarm, rastrigin, lo, hi,
                                     PSOSettings(swarm_size=6, generations=1), 8)
    out["pso-init"] = _run(particle_swarm, rastrigin, lo, hi, PSOSettings(swarm_size=6, generations=4), 9,
                           init=[[0.3, 0.3, 0.3, 0.3]])
    return out


def lockstep_cases() -> dict:
    from agclab.tuning import DESettings, PSOSettings
    from agclab.tuning.driver import record_steps
    from agclab.tuning.de import de_steps
    from agclab.tuning.lockstep import run_lockstep
    from agclab.tuning.pso import pso_steps

    lo, hi = -np.full(3, 5.0), np.full(3, 5.0)
    rec = Recorder(rastrigin)
    steps = [record_steps(de_steps(lo, hi, DESettings(pop_size=6, generations=4, max_evaluations=27), seed=1)),
             record_steps(pso_steps(lo, hi, PSOSettings(swarm_size=5, generations=6), seed=2)),
             record_steps(de_steps(lo, hi, DESettings(pop_size=8, generations=2), seed=3))]
    res = run_lockstep(rec, steps)
    return {"lockstep": {"runs": [summarise(r, None, None) for r in res], "calls": rec.calls,
                         "requests_sha256": rec.digest()}}


def ask_tell_cases() -> dict:
    out = {}
    lo, hi = -np.full(4, 5.0), np.full(4, 5.0)
    ex = HERE.parents[1] / "examples" / "custom_optimizer.py"
    spec = importlib.util.spec_from_file_location("custom_optimizer", ex)
    mod = sys.modules.get("custom_optimizer")
    if mod is None:
        mod = importlib.util.module_from_spec(spec)
        sys.modules["custom_optimizer"] = mod
        spec.loader.exec_module(mod)
    ES = mod.OnePlusLambdaSettings
    out["es"] = _steps_run(ES(pop_size=6, max_evaluations=45), rastrigin, lo, hi, 3)
    out["es-target"] = _steps_run(ES(pop_size=6, max_evaluations=400, target=30.0), rastrigin, lo, hi, 3)
    out["es-callback"] = _steps_run(ES(pop_size=6, max_evaluations=400), rastrigin, lo, hi, 3, stop_at=2)
    out["es-stop"] = _steps_run(ES(pop_size=6, max_evaluations=4000, sigma0=0.01, min_sigma=0.005),
                                rastrigin, lo, hi, 4)
    out["es-generator-seed"] = _steps_run(ES(pop_size=5, max_evaluations=20), rastrigin, lo, hi,
                                          np.random.default_rng(5))
    from agclab.tuning.adapters.cma import CMASettings
    from agclab.tuning.adapters.nevergrad import NevergradSettings
    from agclab.tuning.adapters.pymoo import PymooSettings

    out["nevergrad-TwoPointsDE"] = _steps_run(NevergradSettings(pop_size=6, max_evaluations=40,
                                                                optimizer="TwoPointsDE"), rastrigin, lo, hi, 2,
                                              digest=False)
    out["cma"] = _steps_run(CMASettings(pop_size=6, max_evaluations=40), rastrigin, lo, hi, 2, digest=False)
    out["pymoo-GA"] = _steps_run(PymooSettings(pop_size=6, max_evaluations=40, algorithm="GA"),
                                 rastrigin, lo, hi, 2, digest=False)
    out["pymoo-NSGA2"] = _steps_run(PymooSettings(pop_size=6, max_evaluations=40, algorithm="NSGA2",
                                                  n_objectives=2), two_objectives, lo, hi, 2, n_objectives=2,
                                    digest=False)
    assert set(out) >= LIBRARY_CASES
    return out


def seed_paper_cases() -> dict:
    import agclab as ag
    from agclab.tuning import DESettings, PSOSettings, build_problem, differential_evolution, particle_swarm

    sys_ = ag.load_builtin("seed-paper")
    out = {}
    for label, ctrl in (("i-ipfc", ag.I), ("fpid-ipfc", ag.FPID)):
        p = build_problem(sys_, ctrl, facts=True, horizon=10.0)
        out[f"de-{label}"] = _run(differential_evolution, p, p.lower, p.upper,
                                  DESettings(pop_size=8, generations=3, max_evaluations=30), 1, names=p.names)
        out[f"pso-{label}"] = _run(particle_swarm, p, p.lower, p.upper,
                                   PSOSettings(swarm_size=8, generations=3), 1, names=p.names)
    return out


def compute_drivers() -> dict:
    out = {}
    out.update(numpy_cases())
    out.update(lockstep_cases())
    out.update(ask_tell_cases())
    out.update(seed_paper_cases())
    return out


if __name__ == "__main__":
    PATH.write_text(json.dumps(compute_drivers(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {PATH}")
