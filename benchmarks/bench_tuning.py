"""Tuning speed on seed-paper, beside a SciPy baseline measured in the same run.

Prints (and with ``--json FILE`` saves):

1. the wall time (``wall_s`` of the run record) of one paper-sized DE run (NP = 50,
   100 generations, F = 0.5, CR = 0.98: 5050 evaluations) for FPID + IPFC and for
   I + IPFC, on one core and on all cores, with and without early termination;
2. a whole warm ``agclab tune`` process for one FPID + IPFC run;
3. the paper's 30-run study for FPID + IPFC (and I + IPFC) over all cores: the default
   backend (worker processes running lockstep groups) beside one run at a time per worker
   and beside lockstep groups in one process;
4. SciPy's ``differential_evolution`` driving a competent ``solve_ivp`` objective
   (linear I + IPFC loop as a matrix right-hand side, RK45, rtol 1e-6, atol 1e-9, a
   terminal divergence event), its time per evaluation measured on a small budget,
   extrapolated to a paper-sized run, and the ratio of the times per evaluation.

Usage::

    .venv/bin/python benchmarks/bench_tuning.py            # everything (~1-2 min warm)
    .venv/bin/python benchmarks/bench_tuning.py --quick    # smaller study, scipy budget
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from agclab import FPID, I, load_builtin
from agclab.tuning import DESettings, Optimizer, differential_evolution
from agclab.tuning.problem import build_problem
from agclab.tuning.study import LOCKSTEP, cpu_count, run_study


def machine() -> str:
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        load = " (load average %s when started)" % open("/proc/loadavg").read().split()[0]
    except OSError:
        load = ""
    return f"{cpu}, {cpu_count()} cores, Python {platform.python_version()}, {platform.system()}{load}"


# --------------------------------------------------------------------------- scipy baseline


class SolveIvpITAE:
    """ITAE of the linear I + IPFC loop of spec sections 1-4, with solve_ivp.

    States (21): per area (df, Pg, Pt, z, c = int ACE), then P12, P23, P13 (synchronizing
    parts), then the IPFC states x1..x3.  Everything linear except |ACE|, which only
    enters the ITAE quadrature state; the right-hand side is ``A x + b`` with
    ``A``, ``b`` built once per candidate.
    """

    Tg, Tt, Kr, Tr, Kp, Tp, R, B, T = 0.08, 0.3, 0.5, 10.0, 120.0, 20.0, 2.4, 0.425, 0.0866
    PL = np.array([0.1, 0.01, 0.2])

    def __init__(self, horizon=50.0, rtol=1e-6, atol=1e-9):
        self.horizon, self.rtol, self.atol = horizon, rtol, atol
        self.n = 21
        self.calls = 0

    def matrices(self, x):
        KI = x[0:3]
        TI, ka, kb = x[3::3], x[4::3], x[5::3]
        n = self.n
        A = np.zeros((n, n))
        b = np.zeros(n)
        df = [5 * i for i in range(3)]
        L12, L23, L13 = 15, 16, 17
        X = [18, 19, 20]
        # total line flows as rows over the state
        tot = {L12: np.zeros(n), L23: np.zeros(n), L13: np.zeros(n)}
        tot[L12][L12] = 1.0
        tot[L12][X[0]] = 1.0
        tot[L23][L23] = 1.0
        tot[L23][X[1]] = 1.0
        tot[L13][L13] = 1.0
        tot[L13][X[2]] = -1.0  # IPFC 3 adds to the flow 3 -> 1
        ptie = [tot[L12] + tot[L13], -tot[L12] + tot[L23], -tot[L13] - tot[L23]]
        C = np.zeros((3, n))
        for i in range(3):
            d, pg, pt, z, c = df[i], df[i] + 1, df[i] + 2, df[i] + 3, df[i] + 4
            ace = ptie[i].copy()
            ace[d] += self.B
            C[i] = ace
            A[pg, c] += -KI[i] / self.Tg
            A[pg, d] += -1.0 / (self.R * self.Tg)
            A[pg, pg] += -1.0 / self.Tg
            A[pt, pg] += 1.0 / self.Tt
            A[pt, pt] += -1.0 / self.Tt
            A[z, pt] += 1.0 / self.Tr
            A[z, z] += -1.0 / self.Tr
            A[d, pt] += self.Kp * self.Kr / self.Tp
            A[d, z] += self.Kp * (1 - self.Kr) / self.Tp
            A[d] += -self.Kp / self.Tp * ptie[i]
            A[d, d] += -1.0 / self.Tp
            b[d] = -self.Kp / self.Tp * self.PL[i]
            A[c] = ace
        w = 2 * np.pi * self.T
        for L, (i, j) in ((L12, (0, 1)), (L23, (1, 2)), (L13, (0, 2))):
            A[L, df[i]] += w
            A[L, df[j]] -= w
        sync = [(L12, 1.0), (L23, 1.0), (L13, -1.0)]  # P12, P23, P31 = -P13
        for k in range(3):
            L, sgn = sync[k]
            A[X[k], X[k]] = -1.0 / TI[k]
            A[X[k], df[k]] += ka[k] / TI[k]
            A[X[k], L] += sgn * kb[k] / TI[k]
        return A, b, C

    def __call__(self, x):
        from scipy.integrate import solve_ivp

        self.calls += 1
        A, b, C = self.matrices(np.asarray(x, dtype=float))

        def rhs(t, y):
            s = y[:-1]
            out = np.empty_like(y)
            out[:-1] = A @ s + b
            out[-1] = t * np.abs(C @ s).sum()
            return out

        def diverged(t, y):
            return 1e4 - np.abs(y[:-1]).max()

        diverged.terminal = True
        sol = solve_ivp(rhs, (0.0, self.horizon), np.zeros(self.n + 1), method="RK45",
                        rtol=self.rtol, atol=self.atol, events=diverged)
        if sol.status != 0 or not np.isfinite(sol.y[-1, -1]):
            return np.inf
        return float(sol.y[-1, -1])


def scipy_baseline(problem, budget_iter: int, popsize: int):
    from scipy.optimize import differential_evolution as scipy_de

    f = SolveIvpITAE()
    # the baseline is competent: it agrees with agclab on the paper-ish default vector
    x0 = problem.lower + np.random.default_rng(0).random(problem.dimension) * (problem.upper - problem.lower)
    check = (f(x0), float(problem(x0[None, :])[0]))
    f.calls = 0
    bounds = list(zip(problem.lower, problem.upper))
    t = time.perf_counter()
    c0 = time.process_time()
    r = scipy_de(f, bounds, strategy="rand1bin", maxiter=budget_iter, popsize=popsize,
                 mutation=0.5, recombination=0.98, seed=0, polish=False, init="random", tol=0)
    wall = time.perf_counter() - t
    cpu = time.process_time() - c0
    return {"evaluations": int(r.nfev), "wall_s": wall, "per_eval_s": wall / r.nfev,
            "cpu_s": cpu, "per_eval_cpu_s": cpu / r.nfev,
            "paper_run_s": wall / r.nfev * 5050, "check_itae_scipy": check[0],
            "check_itae_agclab": check[1]}


# --------------------------------------------------------------------------- agclab


def one_run(problem, threads: int, early: bool, reps: int = 3) -> dict:
    """The same seeded run ``reps`` times: the median ``wall_s`` (the shared machine's
    load moves single timings by up to 1.5x; the results are identical every time)."""
    p = problem.with_threads(threads)
    walls, cpus = [], []
    for _ in range(reps):
        c0 = time.process_time()
        r = differential_evolution(p, p.lower, p.upper, DESettings(), seed=0,
                                   accepts_thresholds=early)
        cpus.append(time.process_time() - c0)
        walls.append(r.wall_s)
    wall, cpu = float(np.median(walls)), float(np.median(cpus))
    return {"wall_s": wall, "wall_s_all": walls, "cpu_s": cpu, "evaluations": r.evaluations,
            "objective": r.objective, "per_eval_s": wall / r.evaluations}


def cli_process(controller: str, tmp: str) -> float:
    exe = shutil.which("agclab", path=os.path.dirname(sys.executable))
    base = [exe] if exe else [sys.executable, "-m", "agclab"]
    try:
        help_ = subprocess.run(base + ["--help"], capture_output=True, text=True)
        if "tune" not in help_.stdout:
            base = [sys.executable, "-m", "agclab"]
    except OSError:
        base = [sys.executable, "-m", "agclab"]
    cmd = base + ["tune", "--study", "seed-paper", "--controller", controller, "--ipfc",
                  "--runs", "1", "--json"]
    subprocess.run(cmd, capture_output=True, text=True, check=True)  # warm the caches
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t
    rec = json.loads(p.stdout)["runs"][0]
    return {"process_s": wall, "run_wall_s": rec["wall_s"], "command": " ".join(["agclab"] + cmd[len(base):])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smaller study and scipy budget")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    ap.add_argument("--no-study", action="store_true", help="skip the 30-run studies")
    args = ap.parse_args(argv)

    cores = cpu_count()
    system = load_builtin("seed-paper")
    probs = {"fpid": build_problem(system, FPID, facts=True),
             "i": build_problem(system, I, facts=True)}
    for p in probs.values():  # compile / load the kernels before timing (both signatures)
        X0 = np.tile(p.base[p.columns], (2, 1))
        p(X0)
        p(X0, thresholds=np.full(2, np.inf))
    out: dict = {"machine": machine(), "cores": cores, "runs": {}, "study": {}, "cli": {}}
    print(f"machine: {out['machine']}")
    print("\none paper-sized DE run (NP = 50, G = 100, 5050 evaluations), wall_s of the run "
          "(median of 3 repeats; 1 with --quick):")
    print(f"  {'loop':<12}{'cores':>6}{'early stop':>12}{'wall s':>9}{'cpu s':>8}{'us/eval':>9}{'ITAE':>10}")
    for name, p in probs.items():
        for threads in sorted({1, cores}):
            for early in (True, False):
                r = one_run(p, threads, early, reps=1 if args.quick else 3)
                out["runs"][f"{name}+ipfc/{threads}/{'early' if early else 'full'}"] = r
                print(f"  {name + ' + ipfc':<12}{threads:>6}{'yes' if early else 'no':>12}"
                      f"{r['wall_s']:>9.3f}{r['cpu_s']:>8.2f}{r['per_eval_s'] * 1e6:>9.1f}"
                      f"{r['objective']:>10.4f}")

    with tempfile.TemporaryDirectory() as tmp:
        for c in ("fpid",):
            r = cli_process(c, tmp)
            out["cli"][c] = r
            print(f"\nwarm '{r['command']}' as a whole process: {r['process_s']:.2f} s "
                  f"(its run: {r['run_wall_s']:.3f} s)")

    if not args.no_study:
        runs = 6 if args.quick else 30
        print(f"\nthe paper's {runs}-run study (seeds from study seed 0): the default backend "
              f"({cores} worker processes, lockstep groups of at most {LOCKSTEP} runs) beside "
              f"the same workers running one run at a time (lockstep 1) and this process "
              f"alone (workers 1, lockstep groups, {cores} simulator threads); all three must "
              f"give identical records:")
        variants = (("default", {}), ("one run at a time", {"lockstep": 1}),
                    ("in-process", {"workers": 1}))
        for name in ("fpid", "i"):
            walls, recs = {}, {}
            for label, kw in variants:
                t = time.perf_counter()
                res = run_study(probs[name], Optimizer.DE, DESettings(), runs=runs, seed=0, **kw)
                walls[label] = time.perf_counter() - t
                recs[label] = [{k: v for k, v in r.items() if k != "wall_s"} for r in res.records()]
                if label == "default":
                    s = res.summary
                    evaluations = res.evaluations
            same = all(recs[l] == recs["default"] for l, _ in variants)
            out["study"][f"{name}+ipfc"] = {"runs": runs, "wall_s": walls["default"],
                                            "wall_s_variants": walls, "identical_records": same,
                                            "best": s.best, "mean": s.mean, "median": s.median,
                                            "std": s.std, "worst": s.worst,
                                            "evaluations": evaluations}
            others = ", ".join(f"{l} {walls[l]:.2f} s" for l, _ in variants[1:])
            print(f"  {name + ' + ipfc':<12} {walls['default']:6.2f} s  ({others}; identical "
                  f"records: {same})\n               ITAE best {s.best:.4f}  median {s.median:.4f}  "
                  f"mean {s.mean:.4f}  std {s.std:.4f}  worst {s.worst:.4f}")

    it, ps = (1, 1) if args.quick else (2, 2)
    print(f"\nscipy.optimize.differential_evolution on solve_ivp (I + IPFC, RK45, rtol 1e-6), "
          f"maxiter = {it}, popsize = {ps} (x 12 variables):")
    sb = scipy_baseline(probs["i"], it, ps)
    out["scipy"] = sb
    ours = out["runs"]["i+ipfc/1/early"]["per_eval_s"]
    ours_full = out["runs"]["i+ipfc/1/full"]["per_eval_s"]
    print(f"  {sb['evaluations']} evaluations in {sb['wall_s']:.2f} s: {sb['per_eval_s'] * 1e3:.2f} ms "
          f"per evaluation, {sb['paper_run_s']:.0f} s for a paper-sized run (extrapolated)")
    print(f"  check: ITAE of one vector, solve_ivp {sb['check_itae_scipy']:.6f} vs agclab "
          f"{sb['check_itae_agclab']:.6f}")
    ours_cpu = out["runs"]["i+ipfc/1/early"]["cpu_s"] / 5050
    out["speedup_per_eval_one_core_cpu_time"] = sb["per_eval_cpu_s"] / ours_cpu
    out["speedup_per_eval_one_core"] = sb["per_eval_s"] / ours
    out["speedup_per_eval_one_core_no_early_stop"] = sb["per_eval_s"] / ours_full
    print(f"  agclab I + IPFC on one core: {ours * 1e6:.1f} us per evaluation -> "
          f"{out['speedup_per_eval_one_core']:.0f} x less time per evaluation "
          f"({out['speedup_per_eval_one_core_no_early_stop']:.0f} x without early termination)")
    print(f"  in CPU time: scipy {sb['per_eval_cpu_s'] * 1e3:.2f} ms, agclab {ours_cpu * 1e6:.1f} us per "
          f"evaluation -> {out['speedup_per_eval_one_core_cpu_time']:.0f} x")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
