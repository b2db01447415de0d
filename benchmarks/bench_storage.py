"""Simulation speed of the storage and renewable blocks beside the seed study's FPID + IPFC.

One process, one thread (``threads=1``: simulations per second per core), the same
population for every configuration: the paper's FPID + IPFC gains (Tables 6 + 7), each
entry scaled by a seeded factor uniform in [0.9, 1.1] (a well-damped population, so no
configuration gets cheaper by diverging early), the storage devices at their defaults.
Configurations, timed in rounds, each round in a new seeded order (the shared
machine's load hits them alike, and no position in a round is favoured), reported as
the median rate and its ratio to the FPID + IPFC baseline of the same run (and the
ratio of the fastest rounds, which the machine's load disturbs least):

* ``fpid+ipfc``: the seed study (baseline);
* ``+bess``, ``+smes``, ``+rfb``, ``+ces``: one device of that kind in every area (df
  driven, no limit);
* ``+rfb limited``: one RFB per area with a 0.05 pu power limit (the clip);
* ``+rfb (decay)``: the RFB's lag written with ``agclab.components.decay`` (exponential
  integration above dt / T = 2.5; a component defined here), what the built-in's plain
  RK4 form saves;
* ``+wind+pv``: wind in area 1 and PV in area 2 (the disturbance gains two columns);
* ``seed-paper-res``: the built-in study (RFB with limits in every area, wind, PV).

``--instructions`` counts machine instructions instead of seconds (valgrind's callgrind,
which a busy machine does not disturb), as ``benchmarks/bench_components.py`` does: each
configuration's kernel (compiled for ``haswell``, AVX2, which valgrind knows; numba's
cache filled beforehand outside valgrind) runs in its own process under valgrind for 0
and for N steps on P = 64 candidates, and the difference per candidate-step is its cost
(the start-up of Python and numba, billions of instructions, cancels but for its
run-to-run jitter; N = 20,000 steps make that jitter a few instructions per
candidate-step, where 1,000 left +-25 between identical kernels).

Run: ``.venv/bin/python benchmarks/bench_storage.py [--pop 1000] [--rounds 11]`` or
``... --instructions [--steps 20000]``.
"""

from __future__ import annotations

import argparse
import hashlib
import platform
import sys
import time

import numpy as np

import agclab as ag
from agclab import RFB
from agclab.builtin import paper_gains
from agclab.kernel import generate_source
from agclab.components import Param, ParamKind, State, Storage, decay
from agclab.components.base import Role
from agclab.components.registry import builtin_names
from agclab.model import RenewableSource, storage_in_every_area


class DecayRFB(Storage):
    """The RFB's lag written with decay(): T dx/dt = -x - K df, integrated exactly when fast."""

    kind_name = "decay-rfb"
    K = Param(0.3, "pu/Hz", kind=ParamKind.TUNABLE, bounds=(0.0, 1.0))
    T = Param(0.1, "s", kind=ParamKind.TUNABLE, bounds=(0.01, 1.0), low=0.0, low_open=True)
    states = (State("x"),)

    def derived(self, p):
        return {"iT": 1.0 / p.T, "KiT": p.K / p.T}

    def equations(self, p, x, u, dx, y):
        dx.x = decay(p.iT, -(p.KiT * u.df))
        y.P = x.x


def configurations():
    seed = ag.load_builtin("seed-paper")
    src = (RenewableSource("wind1", "wind", 0, {"penetration": 0.1}),
           RenewableSource("pv1", "pv", 1, {"penetration": 0.1}))
    out = [("fpid+ipfc", seed)]
    for k in builtin_names(Role.STORAGE):
        out.append((f"+{k}", storage_in_every_area(seed, k)))
    out.append(("+rfb limited", storage_in_every_area(seed, RFB, Pmax=0.05)))
    out.append(("+rfb (decay)", storage_in_every_area(seed, DecayRFB)))
    out.append(("+wind+pv", seed.replace(sources=src)))
    out.append(("seed-paper-res", ag.load_builtin("seed-paper-res")))
    return out


def _population(cs, gains, factors):
    X = np.tile(cs.layout.vector(gains), (factors.shape[0], 1))
    cols = [cs.layout.index(n) for n in gains]
    X[:, cols] = X[:, cols] * factors
    return X


_RUN = r"""
import sys, numpy as np
from agclab.kernel import import_source
from agclab.objectives import N_OBJECTIVES
d = np.load(sys.argv[2])
mod = import_source(open(sys.argv[1]).read())
steps = int(sys.argv[3])
c = np.ascontiguousarray(d["coef"])
P = c.shape[1]
J = np.empty((P, N_OBJECTIVES)); st = np.empty(P, dtype=np.int8)
mod.sim(c, d["TS"], d["LV"], d["LM"], 0.01, steps, np.full(P, np.inf), 0, 1e4, 5.0, 50, 0,
        np.zeros((1, 1, 1)), J, st)
"""


def _instructions(a, rows) -> int:
    import os
    import subprocess
    import tempfile
    from pathlib import Path

    load = ag.paper_load(ag.LoadKind.STEP)
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        env = dict(os.environ, NUMBA_CPU_NAME="haswell", NUMBA_CPU_FEATURES="", AGCLAB_NATIVE_VECTOR_WIDTH="0",
                   AGCLAB_CACHE=str(tmp / "cache"))
        res = []
        for k, (label, cs, X) in enumerate(rows):
            src, dat = tmp / f"k{k}.py", tmp / f"d{k}.npz"
            src.write_text(generate_source(cs, 0.01))
            dist = cs.disturbance(load, 50.0)
            np.savez(dat, coef=cs.coefficients(X), TS=dist.times, LV=dist.values, LM=dist.slopes)
            # compile into the cache outside valgrind (same CPU target), then count
            subprocess.run([sys.executable, "-c", _RUN, str(src), str(dat), "10"], check=True, env=env)
            counts = []
            for steps in (0, a.steps):
                out = tmp / f"cg{k}.{steps}"
                subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable,
                                "-c", _RUN, str(src), str(dat), str(steps)], check=True, env=env,
                               capture_output=True)
                line = next(ln for ln in out.read_text().splitlines()
                            if ln.startswith(("summary:", "totals:")))
                counts.append(int(line.split()[1]))
            per = (counts[1] - counts[0]) / (X.shape[0] * a.steps)
            res.append((label, cs.n_states, per))
            print(f"  {label}: {per:,.0f} instructions per candidate-step", file=sys.stderr)
    base = res[0][2]
    print(f"FPID + IPFC on seed-paper, P = {rows[0][2].shape[0]}, {a.steps} steps, callgrind (haswell code)")
    print(f"{'configuration':<18} {'states':>6} {'instr./cand.-step':>18} {'ratio':>6}")
    for label, n, per in res:
        print(f"{label:<18} {n:>6} {per:>18,.0f} {per / base:>6.3f}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pop", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=11)
    ap.add_argument("--instructions", action="store_true",
                    help="count instructions under valgrind (P = 64) instead of timing")
    ap.add_argument("--steps", type=int, default=20000, help="steps counted with --instructions")
    a = ap.parse_args(argv)
    load = ag.paper_load(ag.LoadKind.STEP)
    rng = np.random.default_rng(0)
    gains = paper_gains("fpid", True)
    factors = rng.uniform(0.9, 1.1, (64 if a.instructions else a.pop, len(gains)))
    if a.instructions:
        rows = []
        for label, system in configurations():
            cs = ag.compile_system(system, ag.FPID, facts=True)
            rows.append((label, cs, _population(cs, gains, factors)))
        return _instructions(a, rows)
    runs = []
    for label, system in configurations():
        cs = ag.compile_system(system, ag.FPID, facts=True)
        X = _population(cs, gains, factors)
        src = generate_source(cs, 0.01)
        res = ag.simulate_population(cs, X, load, threads=1)  # compile (or load) before timing
        runs.append({"label": label, "cs": cs, "X": X, "times": [], "stable": float(res.stable.mean()),
                     "kernel": hashlib.sha256(src.encode()).hexdigest()[:10], "states": cs.n_states})
    order = np.random.default_rng(1)
    for _ in range(a.rounds):
        for k in order.permutation(len(runs)):  # a new order each round: no position is favoured
            r = runs[k]
            t0 = time.perf_counter()
            ag.simulate_population(r["cs"], r["X"], load, threads=1)
            r["times"].append(time.perf_counter() - t0)
    base = float(np.median(runs[0]["times"]))
    base_min = min(runs[0]["times"])
    print(f"FPID + IPFC on seed-paper, P = {a.pop}, 50 s at dt = 0.01 (RK4), one thread, {a.rounds} "
          f"rounds in shuffled order; {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    # the median and its ratio; the fastest round's ratio too, the least disturbed on a shared
    # machine (the load only ever adds time)
    print(f"{'configuration':<18} {'states':>6} {'sims/s/core':>12} {'ratio':>6} {'ratio(min)':>10} "
          f"{'range (s)':>15} {'stable':>6}  kernel")
    for r in runs:
        m = float(np.median(r["times"]))
        print(f"{r['label']:<18} {r['states']:>6} {a.pop / m:>12,.0f} {base / m:>6.3f} "
              f"{base_min / min(r['times']):>10.3f} {min(r['times']):>7.3f}-{max(r['times']):.3f} "
              f"{r['stable']:>6.0%}  {r['kernel']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
