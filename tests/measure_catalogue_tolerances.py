"""Measure the errors the catalogue and reference-control tests bound (issue 19, item 6).

Not a test (pytest collects test_*.py only).  Run from the repository root:

    PYTHONPATH=src python -m tests.measure_catalogue_tolerances [linear|signals|limits|cli|reference|fpid3|solve_ivp ...]

Prints one line per case: what is compared, the measured error.  The tests' tolerances are
these numbers times the margins their comments state.
"""

from __future__ import annotations

import json
import sys

import numpy as np

import agclab as ag
from tests import test_catalogue_controllers as C
from tests import test_reference_control as RC
from tests.test_loads import spec_scenario

EPS = np.finfo(float).eps


def linear():
    for kind, j in C.LINEAR:
        want, _, _ = C._exact(kind, j)
        cs = ag.compile_system(C.SEED, ag.controller_class(kind), facts=True)
        r = ag.simulate_population(cs, np.array([C.CASES[kind][j]]), spec_scenario("step"))
        rel = np.abs(r.objectives[0, :5] / want - 1.0)
        print(f"linear objectives {kind}-{j}: max rel {rel.max():.3g}  per objective {' '.join(f'{v:.3g}' for v in rel)}",
              flush=True)


def signals():
    for kind in C.CASES:
        _, t, Y = C._exact(kind, 0)
        cs = ag.compile_system(C.SEED, ag.controller_class(kind), facts=True)
        tr = ag.simulate_trajectories(cs, np.array([C.CASES[kind][0]]), spec_scenario("step"))
        plant = max(float(np.max(np.abs(tr.signal(nm, 0) - Y[RC.OUTPUTS.index(nm)]))) for nm in RC.OUTPUTS[:12])
        late = t >= 0.15
        ul, ue = [], []
        for nm in ("u1", "u2", "u3"):
            err = np.abs(tr.signal(nm, 0) - Y[RC.OUTPUTS.index(nm)])
            ul.append(float(np.max(err[late])))
            ue.append(float(np.max(err)))
        print(f"signals {kind}-0: plant {plant:.3g}  u from 0.15 s {' '.join(f'{v:.3g}' for v in ul)}"
              f"  u whole {' '.join(f'{v:.3g}' for v in ue)}", flush=True)


def _same(a, b, label):
    f = a.stable
    assert np.array_equal(a.status, b.status)
    A, Bv = a.objectives[f], b.objectives[f]
    d = np.abs(A - Bv)
    ulps = d / np.spacing(np.abs(Bv))
    print(f"limit {label}: stable {f.sum()}/{f.size}  max rel {np.max(d / np.abs(Bv)):.3g}  max ulps {ulps.max():.3g}"
          f"  identical {np.array_equal(A, Bv)}  share of entries exactly equal {np.mean(d == 0):.3f}", flush=True)


def limits():
    load = ag.paper_load(ag.LoadKind.STEP)
    pid = ag.compile_system(C.SEED, ag.PID, facts=True)
    X = C._random(pid, 60, 11)
    Xf = np.hstack([C._interleave([(X[:, :9], 3), (np.ones((60, 6)), 2)]), X[:, 9:]])
    fo = ag.compile_system(C.SEED, ag.FOPID, facts=True)
    _same(ag.simulate_population(pid, X, load), ag.simulate_population(fo, Xf, load), "fopid lam=mu=1 vs pid")
    X = C._random(pid, 60, 12)
    X[:, [0, 3, 6]] = 0.0
    n = np.random.default_rng(0).uniform(2.0, 10.0, (60, 3))
    Xt = np.hstack([C._interleave([(np.zeros((60, 3)), 1), (np.delete(X[:, :9], [0, 3, 6], axis=1), 2), (n, 1)]),
                    X[:, 9:]])
    tid = ag.compile_system(C.SEED, ag.TID, facts=True)
    _same(ag.simulate_population(pid, X, load), ag.simulate_population(tid, Xt, load), "tid KT=0 vs pid KP=0")
    X = C._random(pid, 60, 13)
    Xn = np.hstack([C._interleave([(X[:, :9], 3), (np.full((60, 3), 100.0), 1)]), X[:, 9:]])
    pidn = ag.compile_system(C.SEED, ag.PIDN, facts=True)
    _same(ag.simulate_population(pid, X, load), ag.simulate_population(pidn, Xn, load), "pidn N=100 vs pid")
    fpid = ag.compile_system(C.SEED, ag.FPID, facts=True)
    X = C._random(fpid, 60, 14)
    X3 = np.hstack([C._interleave([(X[:, :12], 4), (np.zeros((60, 3)), 1)]), X[:, 12:]])
    f3 = ag.compile_system(C.SEED, ag.FPID3, facts=True)
    _same(ag.simulate_population(fpid, X, load), ag.simulate_population(f3, X3, load), "fpid3 KD=0 vs fpid")


def cli():
    g, ipfc = C.PI_PARAMS[:6], C.PI_PARAMS[6:]
    fo = []
    for i in range(3):
        fo += [g[2 * i], g[2 * i + 1], 0.0, 1.0, 0.37]
    fo += ipfc
    _, o1, e1 = C._cli("simulate", "--controller", "fopid", "--ipfc", "--params", ",".join(map(str, fo)), "--json")
    _, o2, e2 = C._cli("simulate", "--controller", "pi", "--ipfc", "--params", ",".join(map(str, C.PI_PARAMS)), "--json")
    a, b = json.loads(o1), json.loads(o2)
    for k in b["objectives"]:
        x, y = a["objectives"][k], b["objectives"][k]
        print(f"cli fopid-as-pi objective {k}: rel {abs(x / y - 1):.3g}  ulps {abs(x - y) / np.spacing(abs(y)):.3g}",
              flush=True)
    for sig in b["signals"]:
        for m in ("settling_time", "undershoot", "overshoot"):
            x, y = a["signals"][sig][m], b["signals"][sig][m]
            if x is None or y is None:
                print(f"cli {sig} {m}: {x} {y}")
                continue
            print(f"cli fopid-as-pi {sig} {m}: {x!r} {y!r}  diff {abs(x - y):.3g}", flush=True)


def reference():
    for case in RC.CASES:
        kind, ipfc, load = case
        x = RC.GAINS[(kind, ipfc)]
        sys_, _ = RC.build(kind, x, ipfc)
        t, Y, _ = RC.exact_response(sys_, RC._load(load), dt=0.001)
        want = RC.exact_objectives(t, Y)
        _, _, tr = RC._run(*case)
        rel = np.abs(tr.objectives[0, :5] / want - 1.0)
        print(f"reference objectives {RC._id(case)}: max rel {rel.max():.3g}", flush=True)


def solve_ivp():
    """The per-case objective errors of test_reference_solve_ivp.py's well-damped and
    option cases (agclab at dt = 0.01 against the rtol-1e-10 reference)."""
    from tests import test_reference_solve_ivp as SI

    for case in SI.DAMPED_CASES + SI.OPTION_CASES:
        errs = [SI._rel_err(case, w) for w in SI.OBJ]
        print(f"solve_ivp {case.label}: " + " ".join(f"{e:.3g}" for e in errs) + f"  max {max(errs):.3g}",
              flush=True)


if __name__ == "__main__":
    for what in sys.argv[1:] or ["linear", "signals", "limits", "cli", "reference"]:
        globals()[what]()
