"""Cost of a multi-objective run against single-objective DE, measured in the same process.

One run of the paper's size (NP = 50, 5,050 evaluations) on the seed-paper FPID + IPFC
decision vector, 50 s horizon, all cores, for:

* ``de``: the paper's DE on ITAE (early termination on: the default), the baseline;
* ``de, no ET``: the same without early termination (every candidate runs the whole
  horizon, as every candidate of a multi-objective run does);
* ``NSGA-II``: ``pymoo:NSGA2`` on ITAE + EFFORT (what ``agclab tune --objectives
  itae,effort`` runs).

For each: the run's wall time, the time inside the simulator calls, and the rest per
evaluation (the optimiser, its library and agclab's bookkeeping: for NSGA-II the
Pareto archive too); medians of ``--repeats`` runs (seeds 0, 1, ...), with the ratio to
DE's wall time.

Usage::

    .venv/bin/python benchmarks/bench_pareto.py                  # 3 repeats (~1 min warm)
    .venv/bin/python benchmarks/bench_pareto.py --repeats 5 --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from dataclasses import replace

import numpy as np

from agclab import FPID, load_builtin
from agclab.objectives import Objective
from agclab.tuning import build_problem, minimize, settings_for
from agclab.tuning.base import accepts_thresholds


class Timed:
    """A batched objective that accumulates the time spent inside its calls."""

    def __init__(self, f):
        self.f = f
        self.inside = 0.0
        self.accepts_thresholds = accepts_thresholds(f)
        self.n_objectives = getattr(f, "n_objectives", 1)

    def __call__(self, X, thresholds=None):
        t = time.perf_counter()
        try:
            return self.f(X) if thresholds is None else self.f(X, thresholds=thresholds)
        finally:
            self.inside += time.perf_counter() - t


def one(problem, label, seed, m):
    s = settings_for(label, pop_size=50, max_evaluations=5050, n_objectives=m)
    f = Timed(problem)
    t = time.perf_counter()
    r = minimize(f, problem.lower, problem.upper, settings=s, seed=seed, names=problem.names)
    wall = time.perf_counter() - t
    extra = {"front": r.front_size} if m > 1 else {"best": r.objective}
    return {"wall_s": wall, "inside_s": f.inside, "outside_us_per_eval": (wall - f.inside) / r.evaluations * 1e6,
            **extra}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args()
    system = load_builtin("seed-paper")
    so = build_problem(system, FPID, facts=True)
    cases = [("de", "de", so, 1), ("de, no ET", "de", replace(so, early_termination=False), 1),
             ("NSGA-II itae,effort", "pymoo:NSGA2",
              build_problem(system, FPID, facts=True, objectives=(Objective.ITAE, Objective.EFFORT)),
              2)]
    for _, label, p, m in cases:  # compile / load every kernel first
        one(replace(p, horizon=1.0), label, 0, m)
    rows: dict[str, list[dict]] = {c[0]: [] for c in cases}
    for rep in range(args.repeats):
        for name, label, p, m in cases:  # interleaved, so that load changes hit all alike
            rows[name].append(one(p, label, rep, m))
    base = statistics.median(r["wall_s"] for r in rows["de"])
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.1f}; medians of {args.repeats} runs of 5,050 evaluations (FPID + IPFC, 50 s)")
    print(f"{'run':<22}{'wall s':>9}{'x DE':>7}{'simulator s':>13}{'outside us/eval':>17}  result")
    out = {}
    for name, rs in rows.items():
        med = {k: statistics.median(r[k] for r in rs) for k in ("wall_s", "inside_s", "outside_us_per_eval")}
        res = (f"front {int(statistics.median(r['front'] for r in rs))} points" if "front" in rs[0]
               else f"best ITAE {statistics.median(r['best'] for r in rs):.4f}")
        print(f"{name:<22}{med['wall_s']:>9.2f}{med['wall_s'] / base:>7.2f}{med['inside_s']:>13.2f}"
              f"{med['outside_us_per_eval']:>17.0f}  {res}")
        out[name] = {"runs": rs, **med, "ratio_to_de": med["wall_s"] / base}
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2, allow_nan=False)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
