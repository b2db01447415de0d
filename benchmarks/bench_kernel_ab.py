"""The tuning kernel of this tree against an older tree's, in one process, in turn.

    git worktree add --detach /tmp/agclab-before a84c208
    python benchmarks/bench_kernel_ab.py --before /tmp/agclab-before [--kinds i pid fpid] [--rounds 15]

``bench_de_eval.py`` times whole DE runs in fresh processes, which samples where the heap
puts the kernels' work arrays (a spread of up to 1.6x between processes on this machine);
that spread hides a change of a few per cent in the generated code.  This benchmark takes
the other way: the older tree generates its kernel module for the same system (seed study,
IPFC, dt = 0.01 s) in a child process, and this process imports both modules and times the
single-objective ITAE kernel (``sim_o0``, what DE and PSO call) of each on the same
population, alternating A-B, B-A for ``--rounds`` rounds, CPU time, one thread.  The
population is drawn uniformly in the default bounds (seed 0) and keeps only the candidates
that run the whole horizon, so both kernels do the same work.  It refuses modules whose
kernels are not called the same way (the signature line of ``sim_o0`` differs).

Prints per controller the median microseconds per simulation of each and the ratio
after/before of the time (below 1: this tree is faster), and checks that both give the same
ITAE to 1e-12 relative.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))   # abtree.py beside it, however this is run
from abtree import add_before, check_before, load_average  # noqa: E402

GEN = r'''
import sys
from agclab import compile_system, load_builtin
try:
    from agclab import controller_class
except ImportError:  # a checkout from before kinds were classes (issue 23): the enum took the name
    from agclab import ControllerKind as controller_class
try:  # the older tree may predate the kernel package
    from agclab.kernel import generate_source
except ImportError:
    from agclab.codegen import generate_source
cs = compile_system(load_builtin("seed-paper"), controller_class(sys.argv[1]), facts=True)
open(sys.argv[2], "w").write(generate_source(cs, 0.01))
'''


def _signature(src: str) -> str:
    return next(line for line in src.splitlines() if line.startswith("def sim_o0("))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_before(ap)
    ap.add_argument("--kinds", nargs="+", default=["i", "pid", "fpid"], help="controllers (with IPFC)")
    ap.add_argument("--rounds", type=int, default=15, help="A-B rounds per controller")
    ap.add_argument("--population", type=int, default=400, help="candidates drawn (before the stable filter)")
    a = ap.parse_args(argv)
    check_before(ap, a)

    from agclab import LoadKind, compile_system, controller_class, load_builtin, paper_load, simulate_population
    from agclab.kernel import get_kernels, import_source
    from agclab.objectives import Objective
    from agclab.tuning.problem import build_problem

    loadavg = load_average()
    print(f"before: {a.before}; {a.rounds} alternating rounds per controller, one thread; load average {loadavg}")
    load = paper_load(LoadKind.STEP)
    env = dict(os.environ, PYTHONPATH=str(a.before / "src"))
    for kind in a.kinds:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "before.py"
            subprocess.run([sys.executable, "-c", GEN, kind, str(path)], env=env, check=True)
            before_src = path.read_text()
        cs = compile_system(load_builtin("seed-paper"), controller_class(kind), facts=True)
        after = get_kernels(cs, 0.01)
        if _signature(before_src) != _signature(Path(after.__file__).read_text()):
            print(f"  {kind.upper()}: the two trees' kernels are called differently; not comparable here "
                  f"(use bench_de_eval.py)")
            continue
        before = import_source(before_src)
        p = build_problem(load_builtin("seed-paper"), controller_class(kind), facts=True)
        rng = np.random.default_rng(0)
        X = p.lower + (p.upper - p.lower) * rng.random((a.population, len(p.lower)))
        full = simulate_population(cs, X, load, threads=1)
        X = X[full.status == 0]   # ran the whole horizon

        def run(mod):
            cs._kernels[0.01] = mod
            c0 = time.process_time()
            r = simulate_population(cs, X, load, objective=Objective.ITAE, threads=1, only=True)
            return time.process_time() - c0, r.objective(Objective.ITAE)

        ja, jb = run(after)[1], run(before)[1]   # compile both first
        ta, tb = [], []
        for i in range(a.rounds):
            order = ((after, ta), (before, tb)) if i % 2 == 0 else ((before, tb), (after, ta))
            for mod, acc in order:
                acc.append(run(mod)[0])
        cs._kernels[0.01] = after
        ma, mb = float(np.median(ta)), float(np.median(tb))
        same = np.allclose(ja, jb, rtol=1e-12, atol=0.0)
        print(f"  {kind.upper():4s} + IPFC ({len(X)} candidates): before {mb * 1e6 / len(X):7.1f} us, "
              f"after {ma * 1e6 / len(X):7.1f} us per simulation; time after/before {ma / mb:.3f} "
              f"(range of the round ratios {min(x / y for x, y in zip(ta, tb)):.3f}-"
              f"{max(x / y for x, y in zip(ta, tb)):.3f}); ITAE {'same' if same else 'DIFFERENT'} to 1e-12")
    return 0


if __name__ == "__main__":
    sys.exit(main())
