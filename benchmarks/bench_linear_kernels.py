"""The linear-loop kernels now (a whole RK4 step per loop body, 64-byte aligned work
arrays and stack frames) against the kernels before issue 12 (the stage loop on numba's
own allocation and stack).

    python benchmarks/bench_linear_kernels.py [--pop 512] [--rounds 9] [--offsets] [--processes 1]

I, PI and PID with IPFC on the seed study (and FPID + IPFC, which stays on the stage loop
by default) are compiled in several forms in this process:

* ``before``: the stage loop with its work arrays from ``np.zeros`` inside the kernel
  (``WORK_OFFSET_BYTES = None``) and the frame as LLVM lays it out (``ALIGN_STACK =
  False``): the generated source of the kernels before this change;
* ``stage``: the stage loop on 64-byte aligned work arrays and stack frame;
* ``fused``: a whole RK4 step per loop body, aligned the same way (the default for these
  loops);
* ``fused-nostack``: the same without the stack realignment: its register spills land
  where the caller's stack puts them (16-byte aligned; where exactly differs between
  processes);
* with ``--offsets``: ``stage+16`` ... ``fused+48``, the aligned-stack kernels with their
  work arrays deliberately 16, 32 and 48 bytes past a 64-byte boundary, the other places
  numba's allocation can land (which it is depends on the heap's state, so on the process).

All simulate the same population on one thread, in turn (A B C A B C ...), so a busy
machine slows them alike.  It prints the median time per simulation, the speed-ups against
``before`` (median and best-of), and checks that every form gives the same status and
objectives as ``before`` to 1e-12, on two populations: uniform in the bounds (like DE's
first generation; its unstable candidates stop early) and that population's stable
candidates repeated (every lane runs the whole horizon).  Times are this process's CPU
time (``time.process_time``, one thread): on a shared machine a wall clock also counts the
time other jobs hold the core.  ``--processes N`` repeats the whole measurement in N fresh
processes (numba's allocation, and so ``before``, differs between them) and ends with the
median over the processes.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import numpy as np

KINDS = ("i", "pi", "pid", "fpid")


def measure(pop: int, rounds: int, offsets: bool) -> list[dict]:
    import agclab as ag
    import agclab.kernel as kernel
    import agclab.kernel.template as cg

    sysm = ag.load_builtin("seed-paper")
    load = ag.paper_load(ag.LoadKind.STEP)
    fuse0, off0, stack0 = cg.FUSE_MAX_OPS_PER_STATE, cg.WORK_OFFSET_BYTES, cg.ALIGN_STACK
    forms = [("before", -1, None, False), ("stage", -1, 0, True), ("fused", 1e9, 0, True),
             ("fused-nostack", 1e9, 0, False)]
    if offsets:
        forms += [(f"{f}+{o}", x, o, True) for o in (16, 32, 48) for f, x in (("stage", -1), ("fused", 1e9))]
    rows = []
    for name in KINDS:
        kind = ag.controller_class(name)
        css = {}
        try:
            for form, fuse, off, stack in forms:
                cg.FUSE_MAX_OPS_PER_STATE, cg.WORK_OFFSET_BYTES, cg.ALIGN_STACK = fuse, off, stack
                cs = ag.compile_system(sysm, kind, facts=True)
                kernel.get_kernels(cs, 0.01)
                css[form] = cs
        finally:
            cg.FUSE_MAX_OPS_PER_STATE, cg.WORK_OFFSET_BYTES, cg.ALIGN_STACK = fuse0, off0, stack0
        cs0 = css["before"]
        default = "fused" if kernel.system_graph(cs0).ops_per_state() <= fuse0 else "stage"
        X = np.random.default_rng(0).uniform(cs0.layout.lower, cs0.layout.upper, (pop, cs0.layout.size))
        r0 = ag.simulate_population(cs0, X, load, threads=1)
        stable = X[np.asarray(r0.stable)]
        pops = {"uniform": X, "stable": np.resize(stable, (pop, X.shape[1])) if len(stable) else X}
        for what, Xp in pops.items():
            ref = ag.simulate_population(cs0, Xp, load, threads=1)
            f = np.isfinite(ref.objectives)
            same, err = True, 0.0
            for cs in css.values():
                r = ag.simulate_population(cs, Xp, load, threads=1)
                same &= bool(np.array_equal(ref.status, r.status))
                err = max(err, float(np.max(np.abs(ref.objectives[f] - r.objectives[f]) / np.abs(ref.objectives[f]))))
            times = {form: [] for form in css}
            for _ in range(rounds):
                for form, cs in css.items():
                    t = time.process_time()
                    ag.simulate_population(cs, Xp, load, threads=1)
                    times[form].append(time.process_time() - t)
            med = {form: float(np.median(v)) / pop * 1e6 for form, v in times.items()}
            best = {form: min(v) / pop * 1e6 for form, v in times.items()}
            rows.append({"kind": name, "population": what, "default": default, "us": med, "best_us": best,
                         "same_status": same, "max_rel_diff": err})
    return rows


def show(rows: list[dict]) -> None:
    for r in rows:
        us, b = r["us"], r["best_us"]
        now = r["default"]
        print(f"  {r['kind'].upper():4s} + IPFC, {r['population']:7s}: before {us['before']:6.1f} us | "
              + "  ".join(f"{k} {v:6.1f}" for k, v in us.items() if k != "before")
              + f" | default ({now}) speed-up {us['before'] / us[now]:.2f} (best of: {b['before'] / b[now]:.2f})"
              + f"; same status {r['same_status']}, objectives within {r['max_rel_diff']:.1g}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pop", type=int, default=512)
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--offsets", action="store_true", help="also time work arrays 16, 32, 48 bytes off a line")
    ap.add_argument("--processes", type=int, default=1, help="repeat in this many fresh processes")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)  # child -> parent
    a = ap.parse_args(argv)
    if a.json:
        print(json.dumps(measure(a.pop, a.rounds, a.offsets)))
        return 0
    print(f"P = {a.pop}, one thread, {a.rounds} rounds in turn; CPU time per simulation (median)")
    if a.processes <= 1:
        show(measure(a.pop, a.rounds, a.offsets))
        return 0
    runs = []
    for i in range(a.processes):
        cmd = [sys.executable, __file__, "--json", "--pop", str(a.pop), "--rounds", str(a.rounds)]
        out = subprocess.run(cmd + (["--offsets"] if a.offsets else []), check=True, capture_output=True, text=True)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
        print(f"process {i + 1}:")
        show(runs[-1])
    print(f"median over {a.processes} processes of each process's speed-up of the default against before:")
    for j, r in enumerate(runs[0]):
        now = r["default"]
        sp = [run[j]["us"]["before"] / run[j]["us"][now] for run in runs]
        print(f"  {r['kind'].upper():4s} + IPFC, {r['population']:7s}: {np.median(sp):.2f} "
              f"(range {min(sp):.2f}-{max(sp):.2f}; before {np.median([run[j]['us']['before'] for run in runs]):.1f} us, "
              f"{now} {np.median([run[j]['us'][now] for run in runs]):.1f} us)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
