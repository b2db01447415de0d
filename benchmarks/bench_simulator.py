"""Simulator speed: full FPID + IPFC simulations of seed-paper per second.

Measures, in one process:

* agclab's batched kernel (50 s at dt = 0.01, RK4) at P = 50 and P = 5000, on one core
  (threads=1) and on all cores, as candidate-simulations per second (median of repeats);
* baseline 1, a plain ``solve_ivp`` simulation of the same loop (RK45, rtol 1e-6,
  atol 1e-9, the right-hand side in numpy with the FLC's exact centroid in Python), timed
  on a few simulations;
* baseline 2, a scikit-fuzzy FLC step (``interp_membership`` + ``defuzz`` centroid on a
  1001-point universe), timed on a small sample and extrapolated to the 60,000 FLC
  evaluations of one simulation (3 areas x 4 RK4 stages x 5,000 steps);
* a warm ``agclab simulate`` process, wall time (JIT cache on disk).

Run: ``.venv/bin/python benchmarks/bench_simulator.py [--quick]``.  Prints ratios against
the baselines measured in the same run, so the shared machine's load mostly cancels.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

import agclab as ag
from agclab.kernel import BLOCK
from agclab.builtin import paper_gains

RULES = ag.compiled.DEFAULT_RULES


def _median_rate(fn, n_items, repeats):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return n_items / float(np.median(ts)), float(np.median(ts))


# ----------------------------------------------------------------- baseline 1
def _tri(x, l, p, r):
    if x < l or x > r:
        return 0.0
    if x == p:
        return 1.0
    return (x - l) / (p - l) if x < p else (r - x) / (r - p)


PEAKS = (-1.0, -0.5, 0.0, 0.5, 1.0)
SETS = [(PEAKS[max(k - 1, 0)], PEAKS[k], PEAKS[min(k + 1, 4)]) for k in range(5)]


def flc_plain(e1, e2):
    """Exact Mamdani centroid, written plainly (piecewise-linear integration on a fine grid of kinks)."""
    m1 = [_tri(e1, *s) for s in SETS]
    m2 = [_tri(e2, *s) for s in SETS]
    clip = [0.0] * 5
    for i in range(5):
        for j in range(5):
            k = RULES[i, j]
            clip[k] = max(clip[k], min(m1[i], m2[j]))
    u = np.linspace(-1, 1, 401)
    agg = np.zeros_like(u)
    for k, (l, p, r) in enumerate(SETS):
        mu = np.interp(u, [l, p, r], [1.0 if l == p else 0.0, 1.0, 1.0 if r == p else 0.0])
        agg = np.maximum(agg, np.minimum(mu, clip[k]))
    den = np.trapezoid(agg, u) if hasattr(np, "trapezoid") else np.trapz(agg, u)
    if den <= 0:
        return 0.0
    num = np.trapezoid(agg * u, u) if hasattr(np, "trapezoid") else np.trapz(agg * u, u)
    return num / den


def plain_rhs(t, y, G, IP, PL):
    """The seed loop (3 reheat areas, 3 lines, 3 IPFCs, FPID) as a user would write it."""
    Tg, Tt, Kr, Tr, Kp, Tp, R, B, T = 0.08, 0.3, 0.5, 10.0, 120.0, 20.0, 2.4, 0.425, 0.0866
    df, xg, pt, z, yi = (y[5 * a:5 * a + 5] for a in range(3)), None, None, None, None
    st = y.reshape(-1)
    area = [st[5 * a:5 * a + 5] for a in range(3)]
    P12, P23, P13 = st[15:18]
    x1, x2, x3 = st[18:21]
    dy = np.zeros_like(st)
    Pl = np.array([P12 + x1, P23 + x2, P13 - x3])
    ptie = np.array([Pl[0] + Pl[2], -Pl[0] + Pl[1], -Pl[2] - Pl[1]])
    dfs = np.array([area[a][0] for a in range(3)])
    dP = 2 * np.pi * T * np.array([dfs[0] - dfs[1], dfs[1] - dfs[2], dfs[0] - dfs[2]])
    dx = np.array([(-x1 + IP[0, 1] * dfs[0] + IP[0, 2] * P12) / IP[0, 0],
                   (-x2 + IP[1, 1] * dfs[1] + IP[1, 2] * P23) / IP[1, 0],
                   (-x3 + IP[2, 1] * dfs[2] + IP[2, 2] * (-P13)) / IP[2, 0]])
    dPl = dP + np.array([dx[0], dx[1], -dx[2]])
    dptie = np.array([dPl[0] + dPl[2], -dPl[0] + dPl[1], -dPl[2] - dPl[1]])
    for a in range(3):
        f, g, p, zz, yint = area[a]
        pm = Kr * p + (1 - Kr) * zz
        ddf = (Kp * (pm - PL[a] - ptie[a]) - f) / Tp
        ace = B * f + ptie[a]
        dace = B * ddf + dptie[a]
        k1, k2, k3, k4 = G[a]
        yv = flc_plain(min(max(k1 * ace, -1), 1), min(max(k2 * dace, -1), 1))
        u = -(k3 * yv + k4 * yint)
        dy[5 * a:5 * a + 5] = [ddf, (u - f / R - g) / Tg, (g - p) / Tt, (p - zz) / Tr, yv]
    dy[15:18] = dP
    dy[18:21] = dx
    return dy


def plain_simulation(x):
    G = np.asarray(x[:12]).reshape(3, 4)
    IP = np.asarray(x[12:21]).reshape(3, 3)
    return solve_ivp(plain_rhs, (0.0, 50.0), np.zeros(21), method="RK45", rtol=1e-6, atol=1e-9,
                     args=(G, IP, np.array([0.1, 0.01, 0.2])))


# ----------------------------------------------------------------- baseline 2
def skfuzzy_step_time(n=200):
    import skfuzzy as fuzz

    u = np.linspace(-1, 1, 1001)
    out_sets = [fuzz.trimf(u, list(s)) for s in SETS]
    rng = np.random.default_rng(0)
    E = rng.uniform(-1, 1, (n, 2))

    def one(e1, e2):
        m1 = [fuzz.interp_membership(u, fuzz.trimf(u, list(s)), e1) for s in SETS]
        m2 = [fuzz.interp_membership(u, fuzz.trimf(u, list(s)), e2) for s in SETS]
        agg = np.zeros_like(u)
        for i in range(5):
            for j in range(5):
                agg = np.fmax(agg, np.fmin(min(m1[i], m2[j]), out_sets[RULES[i, j]]))
        return fuzz.defuzz(u, agg, "centroid")

    t0 = time.perf_counter()
    for e1, e2 in E:
        one(e1, e2)
    return (time.perf_counter() - t0) / n


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and a smaller P")
    args = ap.parse_args(argv)
    reps = 3 if args.quick else 5
    big = 1000 if args.quick else 5000

    sysm = ag.load_builtin("seed-paper")
    cs = ag.compile_system(sysm, ag.FPID, facts=True)
    load = ag.paper_load(ag.LoadKind.STEP)
    x0 = cs.layout.vector(paper_gains("fpid"))
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    ag.simulate_population(cs, x0[None], load)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}, block {BLOCK}")
    print(f"first call (compile or load from the disk cache): {time.perf_counter() - t0:.2f} s")

    rows = []
    for P in (50, big):
        X = x0 * rng.uniform(0.9, 1.0, (P, x0.size))  # stable, near the paper's gains
        for threads, label in ((1, "1 core"), (None, "all cores")):
            rate, _ = _median_rate(lambda: ag.simulate_population(cs, X, load, threads=threads), P, reps)
            rows.append((P, label, rate))
            print(f"agclab FPID+IPFC  P={P:5d}  {label:9s}: {rate:9.0f} simulations/s")

    n_plain = 1 if args.quick else 2
    t0 = time.perf_counter()
    for _ in range(n_plain):
        sol = plain_simulation(x0)
    t_plain = (time.perf_counter() - t0) / n_plain
    print(f"baseline 1: plain solve_ivp (RK45 rtol 1e-6, {sol.nfev} rhs calls): {t_plain:.2f} s per simulation")
    t_sk = skfuzzy_step_time(100 if args.quick else 300)
    n_flc = 3 * 4 * 5000
    print(f"baseline 2: scikit-fuzzy FLC step {t_sk * 1e6:.0f} us x {n_flc} per simulation "
          f"= {t_sk * n_flc:.1f} s per simulation (extrapolated)")
    best1 = max(r for P, lab, r in rows if lab == "1 core")
    print(f"speed-up per core vs baseline 1: {best1 * t_plain:,.0f}x; vs baseline 2: {best1 * t_sk * n_flc:,.0f}x")

    env = dict(os.environ)
    cmd = [sys.executable, "-m", "agclab", "simulate", "--study", "seed-paper", "--controller", "fpid",
           "--ipfc", "--json"]
    subprocess.run(cmd, env=env, capture_output=True, check=True)  # warm the cache
    ws = []
    for _ in range(reps):
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, capture_output=True, check=True)
        ws.append(time.perf_counter() - t0)
    print(f"warm 'agclab simulate --json' process: median {np.median(ws):.2f} s")


if __name__ == "__main__":
    main()
