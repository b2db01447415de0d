"""Per-core simulation speed of the catalogue controllers against the seed FPID + IPFC.

    python benchmarks/bench_catalogue.py [--pop 2000] [--rounds 7] [--controllers fopid,tid,pidn,fpid3]
    python benchmarks/bench_catalogue.py --quick        # P = 400, 3 rounds
    python benchmarks/bench_catalogue.py --controllers fopid,fopid:order=2,tid:order=2

A controller may carry options (``kind:name=value``, several joined by ``+``: see
:func:`parse_kind`): the Oustaloup ``order`` is how a user trades the fractional operator's
accuracy for speed (docs/catalogue.md).

Every controller runs with the IPFC on the seed-paper plant (spec sections 1-4), the step
load, 50 s at dt = 0.01 s (5000 RK4 steps), on one thread (``threads=1``), through
``simulate_population`` as a user calls it (the coefficient builder included: for FOPID
and TID that is where the Oustaloup residues are computed per candidate).

The population: random draws in the default bounds (seed 0), of which the ones that stay
stable for the 50 s are tiled to ``--pop`` candidates, so that every candidate runs all
5000 steps (an unstable one stops at the first divergence check, which would make a
controller with many unstable draws look fast).  Kernels are compiled (or loaded from the
cache) before timing.  The rounds alternate the controllers (A B C ... A B C ...), so that
a busy shared machine slows each alike; the script prints the median time per round,
simulations per second per core, and the ratio to FPID + IPFC measured in the same run.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import agclab as ag

BASE = "fpid"


def population(cs, load, P: int, seed: int = 0) -> tuple[np.ndarray, float]:
    """P stable decision vectors (stable draws, tiled) and the fraction of draws that were stable."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(cs.layout.lower, cs.layout.upper, (max(P, 500), cs.layout.size))
    ok = X[ag.simulate_population(cs, X, load).stable]
    if ok.shape[0] == 0:
        raise RuntimeError(f"no stable draw among {X.shape[0]} for {cs.controllers[0].name}")
    reps = -(-P // ok.shape[0])
    return np.tile(ok, (reps, 1))[:P], ok.shape[0] / X.shape[0]


def parse_kind(text: str):
    """``"fopid"`` or ``"fopid:order=2"`` (options ``name=value`` joined by ``+``) -> the
    controller spec and its label."""
    kind, _, opts = text.partition(":")
    options = {}
    for item in filter(None, opts.split("+")):
        name, _, value = item.partition("=")
        try:
            options[name] = int(value)
        except ValueError:
            options[name] = float(value)
    cls = ag.controller_class(kind)
    return (ag.ControllerSpec(cls, options=options) if options else cls), text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pop", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--controllers", default="fopid,tid,pidn,fpid3",
                    help="comma-separated kinds timed against fpid (default: the catalogue's)")
    ap.add_argument("--quick", action="store_true", help="P = 400 and 3 rounds")
    a = ap.parse_args(argv)
    if a.quick:
        a.pop, a.rounds = 400, 3
    kinds = [BASE] + [k for k in a.controllers.split(",") if k and k != BASE]
    seed = ag.load_builtin("seed-paper")
    load = ag.paper_load(ag.LoadKind.STEP)
    runs = {}
    for k in kinds:
        spec, _ = parse_kind(k)
        cs = ag.compile_system(seed, spec, facts=True)
        X, frac = population(cs, load, a.pop)
        ag.simulate_population(cs, X[:8], load, threads=1)        # compile / load the kernel
        runs[k] = (cs, X, frac)
    times = {k: [] for k in kinds}
    for _ in range(a.rounds):
        for k in kinds:
            cs, X, _ = runs[k]
            t0 = time.perf_counter()
            r = ag.simulate_population(cs, X, load, threads=1)
            times[k].append(time.perf_counter() - t0)
            if not r.stable.all():
                raise RuntimeError(f"{k}: a candidate of the stable population diverged")
    base = float(np.median(times[BASE]))
    print(f"seed-paper + IPFC, step load, 50 s at dt = 0.01, P = {a.pop}, one thread, "
          f"{a.rounds} alternating rounds (medians)")
    w = max(12, max(len(k) for k in kinds) + 8)
    print(f"{'controller':<{w}}{'states':>7}{'params':>7}{'stable draws':>14}{'median s':>10}"
          f"{'sims/s/core':>13}{'speed vs fpid':>15}")
    for k in kinds:
        cs, X, frac = runs[k]
        m = float(np.median(times[k]))
        print(f"{k + ' + ipfc':<{w}}{len(cs.state_names):>7}{cs.layout.size:>7}{frac:>14.2f}{m:>10.3f}"
              f"{a.pop / m:>13.0f}{base / m:>15.3f}   (range {min(times[k]):.3f}-{max(times[k]):.3f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
