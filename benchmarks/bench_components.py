"""Speed of the component-generated kernel against the kernel before components (issue 9).

    python benchmarks/bench_components.py [--baseline COMMIT] [--pop 5000] [--rounds 7]
    python benchmarks/bench_components.py --instructions [--pop 64]

The baseline is agclab at ``COMMIT`` (default: the last commit before the component
refactor), checked out into a temporary git worktree.  A subprocess running *that*
agclab writes its generated FPID + IPFC kernel source (seed study) and the coefficient
matrix of a fixed population; this process imports that kernel beside its own and times
both on the same population, alternating A B A B ... on one thread, so that a busy
machine slows both alike (CPU time of this process, ``time.process_time``).  It prints simulations per second per core (median over the
rounds) and the ratio new / old, and checks that both kernels give the same objectives.

``--instructions`` counts machine instructions instead of seconds (valgrind's callgrind,
which a busy machine does not disturb): each kernel runs in its own process under
valgrind for 0 and for N steps, and the difference is the kernel's cost.  valgrind does not
know AVX-512, so both kernels are compiled for ``haswell`` (AVX2) in that mode; the ratio
is what matters.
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

ROOT = Path(__file__).resolve().parents[1]
#: the last commit before the component refactor (golden files committed, old kernels)
BASELINE = "c6def51"

_DUMP = r"""
import sys, numpy as np
import agclab as ag
from agclab.kernel import generate_source
out = sys.argv[1]; P = int(sys.argv[2]); ctrl = sys.argv[3]
cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.controller_class(ctrl), facts=True)
X = np.random.default_rng(0).uniform(cs.layout.lower, cs.layout.upper, (P, cs.layout.size))
np.save(out + "/X.npy", X)
np.save(out + "/coef.npy", cs.coefficients(X))
open(out + "/kernel.py", "w").write(generate_source(cs, 0.01))
"""


def _baseline(commit: str, P: int, ctrl: str, tmp: Path) -> Path:
    wt = tmp / "baseline"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(wt), commit],
                   check=True, capture_output=True)
    try:
        env = dict(os.environ, PYTHONPATH=str(wt / "src"))
        subprocess.run([sys.executable, "-c", _DUMP, str(tmp), str(P), ctrl], check=True, env=env)
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)],
                       capture_output=True)
    return tmp


_COUNT = r"""
import sys, numpy as np
from agclab.kernel import import_source
import agclab as ag
src, coef, steps = sys.argv[1], sys.argv[2], int(sys.argv[3])
mod = import_source(open(src).read())
c = np.ascontiguousarray(np.load(coef))
P = c.shape[1]
load = ag.paper_load(ag.LoadKind.STEP)
J = np.empty((P, 8)); st = np.empty(P, dtype=np.int8)  # room for either version's objectives
args = (load.times, load.values, load.slopes, 0.01)
tail = (np.full(P, np.inf), 0, 1e4, 5.0, 50, 0, np.zeros((1, 1, 1)), J, st)
mod.sim(c, *args, 50, *tail)          # compile (or load) outside the measured difference
mod.sim(c, *args, steps, *tail)
"""


def _instructions(tmp: Path, kernel: Path, coef: Path, steps: int) -> int:
    out = tmp / f"cg.{kernel.stem}.{steps}"
    env = dict(os.environ, NUMBA_CPU_NAME="haswell", NUMBA_CPU_FEATURES="", AGCLAB_NATIVE_VECTOR_WIDTH="0",
               AGCLAB_CACHE=str(tmp / "cache"))
    # compile into the cache first (outside valgrind), so both measured runs only load it
    subprocess.run([sys.executable, "-c", _COUNT, str(kernel), str(coef), "1"], check=True, env=env,
                   capture_output=True)
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, "-c",
                    _COUNT, str(kernel), str(coef), str(steps)], check=True, env=env, capture_output=True)
    for line in out.read_text().splitlines():
        if line.startswith("summary:") or line.startswith("totals:"):
            return int(line.split()[1])
    raise RuntimeError(f"no instruction count in {out}")


def _count_mode(a) -> int:
    import agclab as ag
    from agclab.kernel import generate_source

    with tempfile.TemporaryDirectory() as td:
        tmp = _baseline(a.baseline, a.pop, a.controller, Path(td))
        (tmp / "old.py").write_text((tmp / "kernel.py").read_text())
        np.save(tmp / "old_coef.npy", np.load(tmp / "coef.npy"))
        X = np.load(tmp / "X.npy")
        cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.controller_class(a.controller), facts=True)
        (tmp / "new.py").write_text(generate_source(cs, 0.01))
        np.save(tmp / "new_coef.npy", cs.coefficients(X))
        res = {}
        for name in ("old", "new"):
            k, c = tmp / f"{name}.py", tmp / f"{name}_coef.npy"
            res[name] = _instructions(tmp, k, c, 1000) - _instructions(tmp, k, c, 0)
    per = {k: v / (a.pop * 1000) for k, v in res.items()}
    print(f"{a.controller.upper()} + IPFC, P = {a.pop}, 1000 steps, callgrind (haswell code)")
    print(f"  before components ({a.baseline}): {per['old']:10.0f} instructions per candidate-step")
    print(f"  components (this tree)      : {per['new']:10.0f} instructions per candidate-step")
    print(f"  new / old instructions: {res['new'] / res['old']:.4f}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE)
    ap.add_argument("--pop", type=int, default=5000)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--controller", default="fpid")
    ap.add_argument("--instructions", action="store_true",
                    help="count instructions under valgrind instead of timing")
    a = ap.parse_args(argv)
    if a.instructions:
        return _count_mode(a)

    import agclab as ag
    from agclab.kernel import get_kernels, import_source

    with tempfile.TemporaryDirectory() as td:
        tmp = _baseline(a.baseline, a.pop, a.controller, Path(td))
        X = np.load(tmp / "X.npy")
        old_coef = np.ascontiguousarray(np.load(tmp / "coef.npy"))
        old = import_source((tmp / "kernel.py").read_text())
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.controller_class(a.controller), facts=True)
    new_coef = np.ascontiguousarray(cs.coefficients(X))
    new = get_kernels(cs, 0.01)
    load = ag.paper_load(ag.LoadKind.STEP)
    P = X.shape[0]

    def run(mod, coef):
        J = np.empty((P, 8))  # room for either version's objectives (5 before, 7 now)
        st = np.empty(P, dtype=np.int8)
        # CPU time of this process: on a shared machine a wall clock also counts the time
        # other jobs hold the core
        t0 = time.process_time()
        mod.sim(coef, load.times, load.values, load.slopes, 0.01, 5000, np.full(P, np.inf), 0, 1e4,
                5.0, 50, 0, np.zeros((1, 1, 1)), J, st)
        return time.process_time() - t0, J, st

    # compile / load both, and check they agree
    _, Jo, so = run(old, old_coef)
    _, Jn, sn = run(new, new_coef)
    Jo, Jn = Jo[:, :5], Jn[:, :5]    # the five objectives both versions compute
    fin = np.isfinite(Jo)
    same_status = bool(np.array_equal(so, sn))
    err = float(np.max(np.abs(Jn[fin] - Jo[fin]) / np.maximum(np.abs(Jo[fin]), 1e-300))) if fin.any() else 0.0
    to, tn = [], []
    for _ in range(a.rounds):
        to.append(run(old, old_coef)[0])
        tn.append(run(new, new_coef)[0])
    mo, mn = float(np.median(to)), float(np.median(tn))
    print(f"{a.controller.upper()} + IPFC, P = {P}, one thread, {a.rounds} alternating rounds, CPU time")
    print(f"  before components ({a.baseline}): {P / mo:8.0f} simulations/s   (median {mo:.3f} s; "
          f"range {min(to):.3f}-{max(to):.3f})")
    print(f"  components (this tree)      : {P / mn:8.0f} simulations/s   (median {mn:.3f} s; "
          f"range {min(tn):.3f}-{max(tn):.3f})")
    print(f"  new / old speed: {mo / mn:.3f}   (objectives: max relative difference {err:.2g}, "
          f"same status: {same_status})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
