"""How much of an FOPID or TID step its linear blocks take, against FPID + IPFC's whole step.

    python benchmarks/bench_linblock.py [--kinds fopid tid] [--pop 400] [--rounds 5]

For each controller (with IPFC, seed-paper plant, step load, 50 s at dt = 0.01 s, one
thread), in one process and in alternating rounds:

* **the whole step**: the batched kernel ``sim`` on a population of stable candidates (the
  draws of ``bench_catalogue.py``), nanoseconds per candidate and step;
* **the linear blocks alone**: the generated module's own block functions, four
  ``_lin_stage`` calls and one ``_lin_step`` per step (what the kernel calls), on a work
  array of the kernel's size with every lane in use, nanoseconds per lane and step, and
  the bytes of the rows they read per step (each section's state and its numbers, all the
  block's lanes: :mod:`agclab.kernel.linblock`);
* **FPID + IPFC's whole step**, the baseline of ``bench_catalogue.py``'s ratio.

The block functions run on numbers that are not a candidate's (uniform in [0, 0.1)), which
changes no instruction they execute (straight-line code, no branch on a value).  What it
shows (docs/benchmarks.md, 2026-12-25): the blocks' share of the step, and that their cost
per section and lane follows the bytes they read, not their arithmetic.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import agclab as ag  # noqa: E402
from agclab.kernel import Emitter, get_kernels  # noqa: E402
from agclab.kernel.linblock import LinField  # noqa: E402
from bench_catalogue import population  # noqa: E402

H = 0.01
STEPS = 5000


def _blocks_runner(mod):
    """A compiled loop of ``n`` steps of the module's block functions on ``W``."""
    from numba import njit

    stage, step = mod._lin_stage, mod._lin_step

    @njit(nogil=True)
    def run(W, NRD, n, nl):
        for _ in range(n):
            for st in range(4):
                stage(W, st, nl)
            step(W, NRD, nl)

    return run


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kinds", nargs="+", default=["fopid", "tid"])
    ap.add_argument("--pop", type=int, default=400)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args(argv)
    seed = ag.load_builtin("seed-paper")
    load = ag.paper_load(ag.LoadKind.STEP)
    whole, blocks, info = {}, {}, {}
    for k in ["fpid"] + [k for k in a.kinds if k != "fpid"]:
        cs = ag.compile_system(seed, ag.controller_class(k), facts=True)
        X, _ = population(cs, load, a.pop)
        ag.simulate_population(cs, X[:8], load, threads=1)  # compile or load the kernel
        whole[k] = (cs, X, [])
        em = Emitter(cs, H, blocks=True)
        if not em.blocks:
            continue
        mod = get_kernels(cs, H)
        run = _blocks_runner(mod)
        W = np.random.default_rng(0).uniform(0.0, 0.1, em.size * em.B)
        NRD = np.zeros(em.B)
        run(W, NRD, 2, em.B)
        blocks[k] = (run, W, NRD, em.B, [])
        info[k] = (em.n_lin, em.B, em.n_lin * (len(LinField) + 1) * em.B * 8)
    for _ in range(a.rounds):
        for k, (cs, X, ts) in whole.items():
            t0 = time.perf_counter()
            ag.simulate_population(cs, X, load, threads=1)
            ts.append((time.perf_counter() - t0) / (X.shape[0] * STEPS) * 1e9)
            if k in blocks:
                run, W, NRD, B, tb = blocks[k]
                t0 = time.perf_counter()
                run(W, NRD, STEPS, B)
                tb.append((time.perf_counter() - t0) / (B * STEPS) * 1e9)
    base = float(np.median(whole["fpid"][2]))
    print(f"seed-paper + IPFC, step load, dt = {H}, P = {a.pop}, one thread, {a.rounds} alternating "
          "rounds (medians); ns per candidate (lane) and step")
    print(f"{'controller':<14}{'whole step':>11}{'vs fpid':>9}{'blocks':>9}{'share':>7}{'sections':>10}"
          f"{'lanes':>7}{'KB read/step':>14}{'ns/section-lane':>17}")
    for k, (_, _, ts) in whole.items():
        m = float(np.median(ts))
        line = f"{k + ' + ipfc':<14}{m:>11.1f}{m / base:>9.2f}"
        if k in blocks:
            b = float(np.median(blocks[k][4]))
            n, B, nbytes = info[k]
            line += f"{b:>9.1f}{b / m:>7.0%}{n:>10}{B:>7}{nbytes / 1024:>14.1f}{b / n:>17.2f}"
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
