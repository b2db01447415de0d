"""Golden tuning runs: short seeded DE and PSO runs and a lockstep study.

The runs are short (a few generations of a small population), so the file is quick to
check, but every number in them passes through the simulator, the objective and the
optimisers' update rules: a slip anywhere moves the best vector or its objective.
"""

from __future__ import annotations

import numpy as np

import agclab as ag
from agclab.tuning import DESettings, Optimizer, PSOSettings, build_problem, run_study, settings_for


def _runs(problem, optimizer, settings, runs=3, seed=11):
    res = run_study(problem, optimizer, settings, runs=runs, seed=seed, workers=1, lockstep=2)
    return [{"run": int(k), "seed": int(r.seed), "objective": float(r.objective),
             "x": [float(v) for v in r.x], "evaluations": int(r.evaluations)}
            for k, r in zip(res.indices, res.runs)]


def compute_tuning() -> dict:
    sys_ = ag.load_builtin("seed-paper")
    out = {}
    de = DESettings(pop_size=12, generations=6)
    pso = PSOSettings(swarm_size=12, generations=6)
    for label, ctrl, opt, st in (("fpid-ipfc-de", ag.FPID, Optimizer.DE, de),
                                 ("pi-ipfc-de", ag.PI, Optimizer.DE, de),
                                 ("pid-ipfc-pso", ag.PID, Optimizer.PSO, pso)):
        problem = build_problem(sys_, ctrl, facts=True)
        out[label] = _runs(problem, opt, st)
    return out


#: One tuning run per optimiser family (issue 19): the label, the batch size, the budget.
#: nevergrad's NGOpt would pick its MetaModel at so small a budget, which fails under
#: NumPy >= 2.4 (tests/test_adapters.py), so TwoPointsDE stands for nevergrad; pymoo's
#: DE for pymoo.
ADAPTER_RUNS = (("de", 10, 60), ("pso", 10, 60), ("nevergrad:TwoPointsDE", 10, 60),
                ("pymoo:DE", 10, 60), ("cma", 10, 60))
#: The adapters' runs need only these libraries; a family whose library is missing is
#: left out of both the file and the comparison.
ADAPTER_MODULES = {"nevergrad": "nevergrad", "pymoo": "pymoo", "cma": "cma"}


def adapter_problem():
    """I + IPFC on the seed plant over 5 s: cheap kernels, a short horizon."""
    return build_problem(ag.load_builtin("seed-paper"), ag.I, facts=True, horizon=5.0)


def compute_adapter_tuning(labels=None) -> dict:
    """``{label: {"seed", "objective", "x", "evaluations"}}``: one seeded run per family."""
    problem = adapter_problem()
    out = {}
    for label, pop, budget in ADAPTER_RUNS:
        if labels is not None and label not in labels:
            continue
        s = settings_for(label, pop_size=pop, max_evaluations=budget)
        res = run_study(problem, settings=s, runs=1, seed=19, workers=1, lockstep=1)
        r = res.runs[0]
        out[label] = {"seed": int(r.seed), "objective": float(r.objective),
                      "x": [float(v) for v in r.x], "evaluations": int(r.evaluations)}
    return out
