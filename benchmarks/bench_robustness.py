"""Robustness Monte Carlo speed: 10,000 plants of a tuned FPID + IPFC in one batched call.

The controller is the paper's tuned FPID + IPFC (its Tables 6 + 7) on seed-paper, step load,
T = 50 s, dt = 0.01 s (5000 RK4 steps per plant); every plant entry (Tg, Tt, Tr, Kr, Tp,
Kp, R, B of each area and T of each line: 27 values) is drawn uniform within +-25 %.

Prints (and with ``--json FILE`` saves), all measured in this run, after a warm-up call
that compiles (or loads) the kernel:

1. the batched Monte Carlo (:func:`agclab.robustness.monte_carlo`, one
   ``simulate_population`` call) on all cores and on one core;
2. the baseline: the same plants simulated one per call (the loop a user would write
   around a one-plant simulator, here agclab's own kernel), timed on a subset and
   extrapolated per plant; the ratio of the times per plant;
3. the time-domain metrics (trajectories recorded every 10 steps) for 1000 plants.

Usage::

    .venv/bin/python benchmarks/bench_robustness.py [--samples 10000] [--baseline 200] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

import agclab as ag
from agclab.builtin import paper_gains
from agclab.robustness import monte_carlo, robustness_study
from agclab.simulate import default_threads


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10000)
    ap.add_argument("--baseline", type=int, default=200, help="plants simulated one per call")
    ap.add_argument("--metric-samples", type=int, default=1000)
    ap.add_argument("--json", metavar="FILE")
    a = ap.parse_args()

    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.FPID, facts=True)
    x = cs.layout.vector(paper_gains("fpid", True))
    load = ag.paper_load(ag.LoadKind.STEP)
    monte_carlo(cs, x, load, n=32, seed=99)  # warm-up: compile or load the kernel

    out = {"samples": a.samples, "threads": default_threads(), "cpu": platform.processor() or platform.machine(),
           "cpu_count": os.cpu_count()}
    t0 = time.perf_counter()
    names, values, res = monte_carlo(cs, x, load, n=a.samples, seed=0)
    out["batched_all_cores_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    monte_carlo(cs, x, load, n=a.samples, seed=0, threads=1)
    out["batched_one_core_s"] = time.perf_counter() - t0
    J = res.objectives[:, 0]
    out["unstable"] = int((~res.stable).sum())
    out["itae_median"] = float(np.median(J[res.stable]))
    out["itae_p95"] = float(np.percentile(J[res.stable], 95))

    nb = min(a.baseline, a.samples)
    t0 = time.perf_counter()
    for k in range(nb):
        ag.simulate_population(cs, x, load, plant={m: values[k, j] for j, m in enumerate(names)}, threads=1)
    per = (time.perf_counter() - t0) / nb
    out["one_per_call_per_plant_s"] = per
    out["one_per_call_extrapolated_s"] = per * a.samples
    out["ratio_one_core"] = per * a.samples / out["batched_one_core_s"]
    out["ratio_all_cores"] = per * a.samples / out["batched_all_cores_s"]

    t0 = time.perf_counter()
    robustness_study(cs, x, load, samples=a.metric_samples, metrics=True)
    out["study_with_metrics_s"] = time.perf_counter() - t0
    out["study_with_metrics_samples"] = a.metric_samples

    print(f"seed-paper FPID + IPFC (paper Tables 6+7), {a.samples} plants +-25 %, T = 50 s, dt = 0.01 s")
    print(f"  batched Monte Carlo, {out['threads']} threads: {out['batched_all_cores_s']:.2f} s "
          f"({out['batched_all_cores_s'] / a.samples * 1e3:.3f} ms/plant)")
    print(f"  batched Monte Carlo, 1 thread:  {out['batched_one_core_s']:.2f} s")
    print(f"  baseline, one plant per call:   {per * 1e3:.2f} ms/plant -> {per * a.samples:.1f} s "
          f"for {a.samples} (measured on {nb})")
    print(f"  ratio (baseline / batched):     {out['ratio_one_core']:.1f}x on 1 thread, "
          f"{out['ratio_all_cores']:.1f}x on {out['threads']}")
    print(f"  unstable plants: {out['unstable']}; ITAE median {out['itae_median']:.4f}, p95 {out['itae_p95']:.4f}")
    print(f"  full study (OAT + {a.metric_samples} MC plants, with metrics): {out['study_with_metrics_s']:.2f} s")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
