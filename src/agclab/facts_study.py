"""Compare FACTS devices under the same tuner (built-in study ``two-area-facts``).

:func:`compare_facts` tunes one controller for the loop without a device and for the loop
with each device in turn (one at a time on the same line), with the same optimiser, the
same settings, budget, seeds and load, and reports the best objective of each with its
parameters and time-domain metrics.  The devices' equations are in docs/facts.md.

Run it from the shell::

    python -m agclab.facts_study --controller pid --runs 3 --generations 50
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, Sequence

import numpy as np

__all__ = ["compare_facts"]


def compare_facts(system=None, controller="pid", devices: Sequence[str] | None = None, *, runs: int = 1,
                  settings=None, seed: int = 0, load=None, horizon: float = 50.0, dt: float = 0.01,
                  objective=None, include_none: bool = True) -> dict[str, Any]:
    """Tune ``controller`` with no device and with each device alone; same tuner for all.

    Parameters
    ----------
    system : System, optional
        Default: the built-in ``two-area-facts``.
    controller : str, Controller class or ControllerSpec
        A registry name (``"pid"``), a class or a spec.
    devices : device names (default: every device of the system)
    runs : independent DE runs per configuration (seeds ``seed .. seed + runs - 1``)
    settings : DESettings (default: the paper's DE/rand/1/bin, NP 50, 100 generations)

    Returns
    -------
    dict
        ``{"system", "controller", "settings", "results": [{"device", "kind", "objective",
        "params", "metrics", "runs": [objectives]}...]}``, sorted as given (no device first).
    """
    from .builtin import load_builtin
    from .controllers import ControllerSpec, controller_spec
    from .model import kind_label
    from .metrics import trajectory_metrics
    from .simulate import simulate_trajectories
    from .tuning import DESettings, differential_evolution
    from .tuning.problem import build_problem

    system = system or load_builtin("two-area-facts")
    spec = controller if isinstance(controller, ControllerSpec) else (
        ControllerSpec(controller) if isinstance(controller, type) else controller_spec(controller))
    names = [d.name for d in system.facts] if devices is None else list(devices)
    settings = settings or DESettings()
    configs = ([None] if include_none else []) + names
    results = []
    for dev in configs:
        prob = build_problem(system, spec, facts=[dev] if dev else False, objective=objective, load=load,
                             horizon=horizon, dt=dt)
        best = None
        vals = []
        for r in range(runs):
            run = differential_evolution(prob, prob.lower, prob.upper, settings, seed=seed + r)
            vals.append(float(run.objective))
            if best is None or run.objective < best.objective:
                best = run
        x = prob.full(np.array(best.x))[0]
        entry = {"device": dev or "none",
                 "kind": "none" if dev is None else next(kind_label(d.kind) for d in system.facts if d.name == dev),
                 "objective": float(best.objective) if np.isfinite(best.objective) else None,
                 "params": prob.compiled.layout.as_dict(x), "runs": vals}
        if np.isfinite(best.objective):
            tr = simulate_trajectories(prob.compiled, x, prob.load, horizon=horizon, dt=dt, stride=5)
            entry["metrics"] = {s: m.as_dict() for s, m in trajectory_metrics(tr, 0).items()}
        results.append(entry)
    return {"system": system.name, "controller": spec.name, "runs": runs,
            "settings": {"pop_size": settings.pop_size, "generations": settings.generations,
                         "F": settings.F, "CR": settings.CR, "seed": seed},
            "load": getattr(results and prob.load, "label", "load"), "results": results}


def main(argv: Sequence[str] | None = None) -> int:
    from .tuning import DESettings

    ap = argparse.ArgumentParser(prog="python -m agclab.facts_study", description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="pid", choices=("i", "pi", "pid", "fpid"))
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--pop", type=int, default=50)
    ap.add_argument("--generations", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    doc = compare_facts(controller=a.controller, runs=a.runs, seed=a.seed,
                        settings=DESettings(pop_size=a.pop, generations=a.generations))
    if a.json:
        sys.stdout.write(json.dumps(doc, allow_nan=False) + "\n")
        return 0
    print(f"{doc['system']}: {doc['controller'].upper()}, DE NP {a.pop} x {a.generations} generations, "
          f"{a.runs} run(s) each, load {doc['load']}")
    for e in doc["results"]:
        m = e.get("metrics", {}).get("df1", {})
        print(f"  {e['device']:>6} ({e['kind']:>4}): ITAE {e['objective'] if e['objective'] is None else round(e['objective'], 5)}"
              f"   df1 undershoot {m.get('undershoot')}, settling {m.get('settling_time')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
