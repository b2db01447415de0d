"""Nominal versus robust (worst-case) tuning of FPID + IPFC on seed-paper, judged by Monte Carlo.

Both runs use the same DE (DE/rand/1/bin, NP 50, 100 generations, seed 0). The robust one
minimises the worst ITAE over the nominal plant and Tg, Tt, B each at -25 % / +25 % in every
area (7 plants, ``robust_plants``, every population simulated with all of them in one call).
Both results are then evaluated on the same 5000 Monte Carlo plants (+-25 % on all 27 plant
entries).

    .venv/bin/python benchmarks/robust_tuning.py
"""

from __future__ import annotations

import time

import numpy as np

import agclab as ag
from agclab.robustness import monte_carlo, robust_plants
from agclab.tuning import DESettings, differential_evolution
from agclab.tuning.problem import Aggregate, TuningProblem


def main() -> None:
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.FPID, facts=True)
    load = ag.paper_load(ag.LoadKind.STEP)
    st = DESettings(pop_size=50, generations=100)
    plants = robust_plants(cs, ("Tg", "Tt", "B"), (-0.25, 0.25))
    rows = []
    for label, prob in (("nominal", TuningProblem(cs, load)),
                        ("robust (worst of 7)", TuningProblem(cs, load, plants=plants, aggregate=Aggregate.WORST))):
        t0 = time.perf_counter()
        run = differential_evolution(prob, prob.lower, prob.upper, st, seed=0)
        wall = time.perf_counter() - t0
        x = prob.full(np.array(run.x))[0]
        nom = ag.simulate_population(cs, x, load).objectives[0, 0]
        worst7 = TuningProblem(cs, load, plants=plants, aggregate=Aggregate.WORST)(np.array(x)[None])[0]
        _, _, res = monte_carlo(cs, x, load, n=5000, seed=1)
        J = np.where(res.stable, res.objectives[:, 0], np.inf)
        rows.append((label, wall, nom, worst7, int((~res.stable).sum()), np.median(J), np.percentile(J, 95), J.max()))
    print("FPID + IPFC on seed-paper, DE NP 50 x 100; Monte Carlo 5000 plants +-25 %")
    print(f"{'tuning':>20} {'wall s':>7} {'ITAE nom':>9} {'worst of 7':>10} {'MC unstable':>11} "
          f"{'MC median':>9} {'MC p95':>8} {'MC max':>8}")
    for r in rows:
        print(f"{r[0]:>20} {r[1]:7.1f} {r[2]:9.4f} {r[3]:10.4f} {r[4]:11d} {r[5]:9.4f} {r[6]:8.4f} {r[7]:8.4g}")


if __name__ == "__main__":
    main()
