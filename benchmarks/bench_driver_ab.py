"""DE's and PSO's own cost per generation in this tree against an older tree's, in fresh processes, in turn.

    git worktree add --detach /tmp/agclab-before 44e1b18
    python benchmarks/bench_driver_ab.py --before /tmp/agclab-before [--rounds 7] [--generations 400]

The kernels are timed by ``bench_kernel_ab.py``; what a change of the optimisers' code
(issue 23, step 3: one generation driver for DE, PSO and ask/tell) can cost is the work
around the objective: the mutation, crossover and selection of DE, the velocity update of
PSO, the bounds handling, the thresholds handed to the objective, the history and the
callbacks.  This benchmark isolates it: each tree runs ``differential_evolution`` and
``particle_swarm`` with the paper's population (NP = 50) on a 12-variable shifted sphere
(the size of the seed study's FPID + IPFC vector) that costs almost nothing, in a fresh
process per tree and round, alternating before/after and after/before, CPU time, one
thread.  Both trees must find the same best to the bit (the same random stream and the same
update rules), so they do the same work.

It then times, in this process, what one generation of the real problem costs the kernel
(50 stable candidates of FPID + IPFC on seed-paper, the ITAE kernel DE calls, median of
``--rounds``), and prints the ratio a whole generation would have after/before:
``(kernel + driver_after) / (kernel + driver_before)``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))   # abtree.py beside it, however this is run
from abtree import add_before, check_before, load_average  # noqa: E402

CHILD = r'''
import json, sys, time
import numpy as np
from agclab.tuning.de import DESettings, differential_evolution
from agclab.tuning.pso import PSOSettings, particle_swarm
gens, D = int(sys.argv[1]), 12
lower, upper = np.full(D, -1.0), np.full(D, 2.0)
shift = np.linspace(0.1, 0.9, D)

def sphere(X, thresholds=None):
    return ((X - shift) ** 2).sum(axis=1)

out = {}
for name, run, settings in (("de", differential_evolution, DESettings(pop_size=50, generations=gens)),
                            ("pso", particle_swarm, PSOSettings(swarm_size=50, generations=gens))):
    run(sphere, lower, upper, settings, seed=1)        # first call: imports, caches
    c0 = time.process_time()
    r = run(sphere, lower, upper, settings, seed=0)
    out[name] = [time.process_time() - c0, float(r.objective)]
print(json.dumps(out))
'''


def _child(tree: Path | None, generations: int) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    if tree is not None:
        env["PYTHONPATH"] = str(tree / "src")
    out = subprocess.run([sys.executable, "-c", CHILD, str(generations)], env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def _kernel_generation_s(rounds: int) -> float:
    """Median CPU time of one generation's objective: 50 stable FPID + IPFC candidates."""
    from agclab import LoadKind, compile_system, controller_class, load_builtin, paper_load, simulate_population
    from agclab.objectives import Objective
    from agclab.tuning.problem import build_problem

    cs = compile_system(load_builtin("seed-paper"), controller_class("fpid"), facts=True)
    p = build_problem(load_builtin("seed-paper"), controller_class("fpid"), facts=True)
    load = paper_load(LoadKind.STEP)
    rng = np.random.default_rng(0)
    X = p.lower + (p.upper - p.lower) * rng.random((400, len(p.lower)))
    X = X[simulate_population(cs, X, load, threads=1).status == 0][:50]
    t = []
    for _ in range(rounds + 1):
        c0 = time.process_time()
        simulate_population(cs, X, load, objective=Objective.ITAE, threads=1, only=True)
        t.append((time.process_time() - c0) * 50 / len(X))
    return float(np.median(t[1:]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_before(ap)
    ap.add_argument("--rounds", type=int, default=7, help="before/after rounds (fresh processes)")
    ap.add_argument("--generations", type=int, default=400, help="generations per timed run")
    a = ap.parse_args(argv)
    check_before(ap, a)
    loadavg = load_average()
    here = Path(__file__).resolve().parents[1]
    print(f"before: {a.before}; after: {here}; {a.rounds} alternating rounds of {a.generations} generations, "
          f"NP = 50, D = 12, one thread; load average {loadavg}")
    runs = {"before": [], "after": []}
    for i in range(a.rounds):
        order = (("after", here), ("before", a.before)) if i % 2 == 0 else (("before", a.before), ("after", here))
        for label, tree in order:
            runs[label].append(_child(tree, a.generations))
    kernel = _kernel_generation_s(a.rounds)
    print(f"one generation of the seed study's objective (50 FPID + IPFC simulations, ITAE kernel): "
          f"{kernel * 1e3:.2f} ms")
    for name in ("de", "pso"):
        best = {label: {r[name][1] for r in rs} for label, rs in runs.items()}
        same = len(best["before"]) == 1 and best["before"] == best["after"]
        tb = float(np.median([r[name][0] for r in runs["before"]])) / a.generations
        ta = float(np.median([r[name][0] for r in runs["after"]])) / a.generations
        ratios = [x[name][0] / y[name][0] for x, y in zip(runs["after"], runs["before"])]
        print(f"  {name.upper():3s}: driver per generation before {tb * 1e6:7.1f} us, after {ta * 1e6:7.1f} us "
              f"(after/before {ta / tb:.3f}, round range {min(ratios):.3f}-{max(ratios):.3f}); "
              f"a whole generation after/before {(kernel + ta) / (kernel + tb):.4f}; "
              f"best {'the same to the bit' if same else 'DIFFERENT: ' + repr(best)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
