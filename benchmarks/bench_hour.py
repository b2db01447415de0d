"""An hour of FPID + IPFC against the 50 s step: cost per simulated second, and 1,000 plants' memory.

    python benchmarks/bench_hour.py [--pop 50] [--rounds 3] [--mc 1000] [--json FILE]
    python benchmarks/bench_hour.py --quick        # P = 16, 1 round, 100 plants, 600 s "hour"

Issue 20, item 6: "an hour of FPID + IPFC at the default dt for a DE population costs no
more per simulated second than today's 50 s runs (>= 0.9x, measured in one benchmark run);
one hour for 1,000 Monte Carlo plants fits in memory."  In one process, on the seed-paper
plant with the IPFC, dt = 0.01 s, a DE population of ``--pop`` candidates (all of which
stay stable, so every candidate runs every step: a diverged one stops early and would make
a path look fast), every simulator call on all threads, the kernels compiled (or loaded)
before timing, the paths alternated round by round (medians):

* ``step50``: :func:`agclab.simulate_population` on the paper's step, 50 s, continuous
  AGC (what ``agclab tune`` runs today);
* ``hour_itae``: the same kernel on a seeded regulation hour (``--load regulation
  --horizon 3600``, ITAE objective);
* ``step50_ts2``: the step with the AGC sampled every 2 s (the baseline of the next);
* ``hour_cps1``: :func:`agclab.tuning.standards.population_scores` on the hour with the
  AGC sampled every 2 s: the strided trajectory record and the CPS1 scoring that
  ``agclab tune --objective cps1`` runs per population (the record kernel
  ``sim_rec_sparse``: the batched kernel's stages, the signals on recorded steps only);
* ``hour_cps1_rec``: the same with the record kernel of every step, ``sim_rec`` (what the
  CPS1 path ran before 2026-12-24: every signal stored at every stage), for the before/after.

It prints the cost per candidate-second simulated and the ratio "50 s cost / hour cost"
(>= 0.9: the hour costs no more than 1/0.9 of the 50 s per simulated second).  Then an
hour for ``--mc`` Monte Carlo plants (:func:`agclab.robustness.monte_carlo`, the paper's
FPID + IPFC gains, +-25 % on every plant entry) with the process's peak RSS before and
after and the arrays it keeps.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import sys
import time

import numpy as np

import agclab as ag
from agclab.regulation import regulation_load
from agclab.simulate import default_threads, simulate_population
from agclab.tuning.standards import StandardsSettings, population_scores


def peak_rss_mb() -> float:
    """The process's peak resident set size so far, MB (Linux: ru_maxrss in kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def stable_population(cs, runs, P: int, scale: float, seed: int = 0) -> np.ndarray:
    """P decision vectors that stay stable in every ``(load, horizon)`` of ``runs``: draws
    with the controller gains in ``scale`` x their bounds (the IPFC in its full bounds), tiled."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array(cs.layout.lower, float), np.array(cs.layout.upper, float)
    gains = np.array([n.startswith("area") for n in cs.layout.names])
    hi = np.where(gains, lo + scale * (hi - lo), hi)
    for _ in range(5):
        X = rng.uniform(lo, hi, (max(4 * P, 64), cs.layout.size))
        for load, horizon in runs:
            X = X[simulate_population(cs, X, load, horizon=horizon).stable]
        if X.shape[0]:
            return np.tile(X, (-(-P // X.shape[0]), 1))[:P]
        hi = np.where(gains, lo + 0.5 * (hi - lo), hi)
    raise RuntimeError("no draw stable in every run")


def every_step_record(f):
    """``f()`` with :func:`agclab.simulate.record_trajectories` on ``sim_rec`` at every stride."""
    import agclab.simulate as sim

    keep = sim.SPARSE_MIN_STRIDE
    sim.SPARSE_MIN_STRIDE = sys.maxsize
    try:
        return f()
    finally:
        sim.SPARSE_MIN_STRIDE = keep


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pop", type=int, default=50, help="DE population size (default 50, the paper's NP)")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds (default 3)")
    ap.add_argument("--hour", type=float, default=3600.0, help="the long run, s (default 3600)")
    ap.add_argument("--mc", type=int, default=1000, help="Monte Carlo plants over the long run (default 1000)")
    ap.add_argument("--quick", action="store_true", help="P = 16, 1 round, 100 plants, a 600 s long run")
    ap.add_argument("--json", default=None, metavar="FILE", help="also write the numbers as JSON")
    a = ap.parse_args(argv)
    if a.quick:
        a.pop, a.rounds, a.mc, a.hour = 16, 1, 100, 600.0
    dt = 0.01
    seed = ag.load_builtin("seed-paper")
    step = ag.paper_load(ag.LoadKind.STEP)
    reg = regulation_load(seed.n_areas, seed=0, horizon=a.hour, spec=seed.regulation)
    cs0 = ag.compile_system(seed, ag.FPID, facts=True)
    cs2 = ag.compile_system(seed.replace(agc_period=2.0), ag.FPID, facts=True)
    rss0 = peak_rss_mb()
    # populations: stable on the step and over the long run (ITAE: continuous AGC; CPS1: sampled every 2 s)
    X0 = stable_population(cs0, [(step, 50.0), (reg, a.hour)], a.pop, scale=1.0)
    X2 = stable_population(cs2, [(step, 50.0), (reg, a.hour)], a.pop, scale=0.25)
    st = StandardsSettings()
    paths = {
        "step50": lambda: simulate_population(cs0, X0, step, horizon=50.0, dt=dt),
        "hour_itae": lambda: simulate_population(cs0, X0, reg, horizon=a.hour, dt=dt),
        "step50_ts2": lambda: simulate_population(cs2, X2, step, horizon=50.0, dt=dt),
        "hour_cps1": lambda: population_scores(cs2, X2, reg, a.hour, dt, st),
        "hour_cps1_rec": lambda: every_step_record(lambda: population_scores(cs2, X2, reg, a.hour, dt, st)),
    }
    seconds = {"step50": 50.0, "hour_itae": a.hour, "step50_ts2": 50.0, "hour_cps1": a.hour,
               "hour_cps1_rec": a.hour}
    for f in paths.values():  # warm-up: compile or load every kernel, first touches
        f()
    times: dict[str, list[float]] = {k: [] for k in paths}
    rss_before = peak_rss_mb()
    for _ in range(a.rounds):
        for k, f in paths.items():
            t0 = time.perf_counter()
            r = f()
            times[k].append(time.perf_counter() - t0)
            stable = r[1] if isinstance(r, tuple) else r.stable
            if not np.all(stable):
                raise RuntimeError(f"{k}: a candidate of the stable population diverged")
    med = {k: float(np.median(v)) for k, v in times.items()}
    per = {k: med[k] / (a.pop * seconds[k]) for k in paths}  # s of wall per candidate-second
    ratio_itae = per["step50"] / per["hour_itae"]
    ratio_cps1 = per["step50_ts2"] / per["hour_cps1"]
    ratio_cps1_vs_today = per["step50"] / per["hour_cps1"]
    ratio_cps1_rec = per["step50_ts2"] / per["hour_cps1_rec"]
    rss_timed = peak_rss_mb()
    print(f"seed-paper FPID + IPFC, dt = {dt:g} s, P = {a.pop}, {default_threads()} threads, "
          f"{a.rounds} alternating rounds (medians); long run {a.hour:g} s of regulation (seed 0)")
    print(f"{'path':<12}{'simulated s':>12}{'median s':>10}{'us per cand.-s':>16}   range")
    for k in paths:
        print(f"{k:<12}{seconds[k]:>12g}{med[k]:>10.3f}{1e6 * per[k]:>16.2f}   "
              f"{min(times[k]):.3f}-{max(times[k]):.3f} s")
    print(f"ratio 50 s / hour per simulated second: ITAE path {ratio_itae:.3f}x; CPS1 path (Ts = 2 s) against "
          f"the sampled 50 s step {ratio_cps1:.3f}x, against today's continuous 50 s step {ratio_cps1_vs_today:.3f}x "
          f"(>= 0.9 asked); CPS1 path with sim_rec (every step recorded) {ratio_cps1_rec:.3f}x")

    from agclab.builtin import paper_gains
    from agclab.robustness import monte_carlo

    x = cs0.layout.vector(paper_gains("fpid"))
    t0 = time.perf_counter()
    names, values, res = monte_carlo(cs0, x, reg, n=a.mc, horizon=a.hour, dt=dt)
    mc_s = time.perf_counter() - t0
    rss_mc = peak_rss_mb()
    kept = values.nbytes + res.objectives.nbytes + res.status.nbytes
    coef = 8.0 * min(a.mc, 1 << 14) * (2 * cs0.n_coef + cs0.layout.size + len(names) + 6)
    print(f"Monte Carlo: {a.mc} plants x {a.hour:g} s (paper FPID + IPFC gains, +-25 % on {len(names)} entries): "
          f"{mc_s:.1f} s, {int(np.count_nonzero(res.stable))} stable; peak RSS {rss_timed:.0f} MB before, "
          f"{rss_mc:.0f} MB after (+{rss_mc - rss_timed:.0f} MB); arrays kept {kept / 1e6:.2f} MB, one batch's "
          f"coefficients {coef / 1e6:.2f} MB; no trajectory is recorded")
    doc = {"date": time.strftime("%Y-%m-%d"), "platform": platform.platform(terse=True), "pop": a.pop,
           "rounds": a.rounds, "threads": default_threads(), "hour_s": a.hour, "median_s": med,
           "us_per_candidate_second": {k: 1e6 * v for k, v in per.items()}, "ratio_itae": ratio_itae,
           "ratio_cps1_vs_sampled_step": ratio_cps1, "ratio_cps1_vs_continuous_step": ratio_cps1_vs_today,
           "ratio_cps1_sim_rec_vs_sampled_step": ratio_cps1_rec,
           "peak_rss_mb": {"start": rss0, "before_timing": rss_before, "after_timing": rss_timed,
                           "after_mc": rss_mc},
           "mc": {"plants": a.mc, "wall_s": mc_s, "stable": int(np.count_nonzero(res.stable)),
                  "kept_mb": kept / 1e6, "batch_coef_mb": coef / 1e6}}
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(doc, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
