"""Time spent outside the simulator per evaluation, for every optimiser adapter.

For each optimiser (agclab's DE and PSO as the baseline, and the adapters), one run of
the paper's size (NP = 50, a budget of 5,050 evaluations) on the seed-paper FPID + IPFC
decision vector (21 variables, the spec's bounds), measured two ways:

1. **against a trivial objective** (a numpy sphere over the batch, a few microseconds
   per batch, timed and subtracted): the run's wall time per evaluation is what the
   optimiser, its library and agclab's protocol cost per evaluation (median of
   ``--repeats`` runs with different seeds);
2. **against the simulator** (the real TuningProblem, 50 s horizon, dt = 0.01 s, all
   cores): the time inside the simulator calls is accumulated, and the rest of the run's
   wall time, divided by the evaluations, is the time outside the simulator per
   evaluation in the real setting; the share of the run spent outside is printed.

Every figure is printed beside DE's, measured in the same run (the ratio column).

Usage::

    .venv/bin/python benchmarks/bench_optimizers.py                # all, 3 repeats (~5 min warm)
    .venv/bin/python benchmarks/bench_optimizers.py --quick        # 1 repeat, no simulator runs
    .venv/bin/python benchmarks/bench_optimizers.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time

import numpy as np

from agclab import FPID, load_builtin
from agclab.tuning import build_problem, minimize, settings_for
from agclab.tuning.study import cpu_count

LABELS = ("de", "pso", "nevergrad:NGOpt", "nevergrad:TwoPointsDE", "pymoo:GA", "pymoo:DE", "cma")


class Timed:
    """A batched objective that accumulates the time spent inside its calls."""

    def __init__(self, f, accepts_thresholds: bool):
        self.f = f
        self.inside = 0.0
        self.calls = 0
        self.accepts_thresholds = accepts_thresholds

    def __call__(self, X, thresholds=None):
        t = time.perf_counter()
        v = self.f(X) if thresholds is None else self.f(X, thresholds=thresholds)
        self.inside += time.perf_counter() - t
        self.calls += 1
        return v


def sphere(X):
    return ((np.asarray(X) - 0.7) ** 2).sum(axis=1)


def measure(label: str, problem, budget: int, pop: int, repeats: int, with_sim: bool) -> dict:
    s = settings_for(label, pop_size=pop, max_evaluations=budget)
    lo, hi = problem.lower, problem.upper
    trivial = []
    calls = 0
    for k in range(repeats):
        f = Timed(sphere, False)
        t = time.perf_counter()
        r = minimize(f, lo, hi, settings=s, seed=100 + k)
        wall = time.perf_counter() - t
        trivial.append((wall - f.inside) / r.evaluations)
        calls = f.calls
    out = {"label": label, "evaluations": budget, "simulator_calls": calls,
           "outside_trivial_us": 1e6 * statistics.median(trivial),
           "outside_trivial_all_us": [1e6 * v for v in trivial]}
    if with_sim:
        f = Timed(problem, True)
        t = time.perf_counter()
        r = minimize(f, lo, hi, settings=s, seed=100)
        wall = time.perf_counter() - t
        out.update({"sim_wall_s": wall, "sim_inside_s": f.inside,
                    "outside_sim_us": 1e6 * (wall - f.inside) / r.evaluations,
                    "inside_sim_us": 1e6 * f.inside / r.evaluations,
                    "outside_share": (wall - f.inside) / wall, "objective": r.objective})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one repeat, no simulator runs")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--budget", type=int, default=5050)
    ap.add_argument("--pop", type=int, default=50)
    ap.add_argument("--only", default=",".join(LABELS), help="comma-separated labels")
    ap.add_argument("--json", metavar="FILE")
    a = ap.parse_args(argv)
    repeats = 1 if a.quick else a.repeats
    problem = build_problem(load_builtin("seed-paper"), FPID, facts=True)
    problem(problem.lower[None, :])  # load the kernel before timing
    try:
        load = open("/proc/loadavg").read().split()[0]
    except OSError:
        load = "?"
    print(f"bench_optimizers: FPID + IPFC ({problem.dimension} variables), {a.budget} evaluations, batch "
          f"{a.pop}, {repeats} repeat(s); {cpu_count()} cores, Python {platform.python_version()}, load {load}")
    rows = []
    for label in [x.strip() for x in a.only.split(",") if x.strip()]:
        rows.append(measure(label, problem, a.budget, a.pop, repeats, not a.quick))
        r = rows[-1]
        msg = f"  {label:24s} outside, trivial objective: {r['outside_trivial_us']:9.1f} us/eval"
        if "outside_sim_us" in r:
            msg += (f"   with the simulator: outside {r['outside_sim_us']:9.1f} us/eval, inside "
                    f"{r['inside_sim_us']:7.1f} us/eval ({100 * r['outside_share']:.1f} % of the run outside)")
        print(msg, flush=True)
    base = next((r for r in rows if r["label"] == "de"), rows[0])
    print("\n| optimiser | simulator calls | outside the simulator, trivial objective (us/eval) | x DE |"
          + (" outside, real run (us/eval) | inside the simulator (us/eval) | share outside |" if not a.quick else ""))
    print("|---|---|---|---|" + ("---|---|---|" if not a.quick else ""))
    for r in rows:
        line = (f"| {r['label']} | {r['simulator_calls']} | {r['outside_trivial_us']:.1f} | "
                f"{r['outside_trivial_us'] / base['outside_trivial_us']:.1f} |")
        if not a.quick:
            line += f" {r['outside_sim_us']:.1f} | {r['inside_sim_us']:.1f} | {100 * r['outside_share']:.1f} % |"
        print(line)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"rows": rows, "load": load, "budget": a.budget, "pop": a.pop, "repeats": repeats}, fh,
                      indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
