"""Time per DE evaluation of this tree against an older one, in fresh processes, in turn.

    git worktree add --detach /tmp/agclab-before e87bddb^1   # main before the issue-12 kernels
    python benchmarks/bench_de_eval.py --before /tmp/agclab-before [--processes 5] [--kinds i pi pid fpid]

For each controller (with IPFC, on the seed study) a child process of each tree runs the
paper-sized DE (NP = 50, 100 generations, F = 0.5, CR = 0.98, seed 0, early termination,
one thread) once to compile and warm up, then three times, and reports its median CPU
time (``time.process_time``) and wall time per evaluation.  The trees' children alternate
(before, after, before, after, ...), so a busy phase of the shared machine slows both; a
fresh process per measurement also samples where the heap puts the kernels' work arrays,
which moved the old kernels' speed by up to 1.6x (see ``bench_linear_kernels.py
--offsets``).  It prints each process's figures, then per controller the median over the
processes of both trees and their ratio, and checks that both trees find the same best
objective (to 1e-12 relative: the kernels' arithmetic order may differ in the last bits).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

CHILD = r'''
import json, sys, time
from agclab import load_builtin
try:
    from agclab import controller_class
except ImportError:  # a checkout from before kinds were classes (issue 23): the enum took the name
    from agclab import ControllerKind as controller_class
from agclab.tuning import DESettings, differential_evolution
from agclab.tuning.problem import build_problem
p = build_problem(load_builtin("seed-paper"), controller_class(sys.argv[1]), facts=True).with_threads(1)
differential_evolution(p, p.lower, p.upper, DESettings(), seed=0, accepts_thresholds=True)
cpu, wall = [], []
for _ in range(3):
    c0, t0 = time.process_time(), time.perf_counter()
    r = differential_evolution(p, p.lower, p.upper, DESettings(), seed=0, accepts_thresholds=True)
    cpu.append((time.process_time() - c0) / r.evaluations)
    wall.append((time.perf_counter() - t0) / r.evaluations)
cpu.sort(); wall.sort()
print(json.dumps({"cpu_us": cpu[1] * 1e6, "wall_us": wall[1] * 1e6, "objective": r.objective,
                  "evaluations": r.evaluations}))
'''


def child(tree: Path, kind: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree / "src"))
    out = subprocess.run([sys.executable, "-c", CHILD, kind], env=env, check=True, capture_output=True,
                         text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True, type=Path, help="a checkout of the older tree (has src/agclab)")
    ap.add_argument("--after", type=Path, default=Path(__file__).resolve().parents[1],
                    help="the newer tree (default: this one)")
    ap.add_argument("--processes", type=int, default=5, help="fresh processes per tree and controller")
    ap.add_argument("--kinds", nargs="+", default=["i", "pi", "pid"], help="controllers (with IPFC)")
    a = ap.parse_args(argv)
    for tree in (a.before, a.after):
        if not (tree / "src" / "agclab").is_dir():
            ap.error(f"--before/--after {tree}: no src/agclab there")
    try:
        load = open("/proc/loadavg").read().split()[0]
    except OSError:
        load = "?"
    print(f"before: {a.before}, after: {a.after}; {a.processes} processes each, in turn; load average {load}")
    print("us per evaluation, CPU (wall), median of 3 runs in each process")
    summary = {}
    for kind in a.kinds:
        res = {"before": [], "after": []}
        for i in range(a.processes):
            for which, tree in (("before", a.before), ("after", a.after)):
                r = child(tree, kind)
                res[which].append(r)
            b, n = res["before"][-1], res["after"][-1]
            print(f"  {kind.upper():4s} + IPFC process {i + 1}: before {b['cpu_us']:7.1f} ({b['wall_us']:7.1f})  "
                  f"after {n['cpu_us']:7.1f} ({n['wall_us']:7.1f})  ratio {b['cpu_us'] / n['cpu_us']:.2f}")
        mb = statistics.median(r["cpu_us"] for r in res["before"])
        ma = statistics.median(r["cpu_us"] for r in res["after"])
        ob, oa = res["before"][0]["objective"], res["after"][0]["objective"]
        same = abs(ob - oa) <= 1e-12 * abs(ob)
        summary[kind] = (mb, ma)
        print(f"  {kind.upper():4s} + IPFC: median before {mb:.1f} us, after {ma:.1f} us per evaluation: "
              f"{mb / ma:.2f}x (range of the per-process ratios "
              f"{min(x['cpu_us'] / y['cpu_us'] for x, y in zip(res['before'], res['after'])):.2f}-"
              f"{max(x['cpu_us'] / y['cpu_us'] for x, y in zip(res['before'], res['after'])):.2f}); "
              f"best objective {ob!r} vs {oa!r}: {'same' if same else 'DIFFERENT'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
