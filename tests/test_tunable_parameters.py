"""The catalogue's new tunable parameters reach the loop: tuned, they move and improve it
(issue 19, item 7).

For each parameter the catalogue added to the tuned vector -- FOPID's orders ``lam`` and
``mu``, TID's tilt ``n``, PIDN's filter bandwidth ``N``, a storage device's ``K`` and
``T`` (BESS; SMES, CES and RFB share ``Storage``'s equations) -- a short seeded DE run
tunes *only* those parameters from their declared defaults, every gain and device
parameter held fixed (the problem's ``tune=`` and ``fixed=``): for the controllers at a
stable candidate of ``test_catalogue_controllers.py`` (``BASE``), on the seed study with
IPFC; for the storage at the seed study's PI defaults without FACTS.  The paper's step
load, 20 s.  Asserted:

* the defaults are a member of the initial population (``init``), so DE could hand them
  back: the best vector must differ from them in every area's coordinate, and in one area
  at least by 1 % of the range (not in every area: area 3's best mu lies within 0.1 % of
  its default 1, the bound, for this base and seed -- measured moves per area, in % of the
  range, the smallest over the areas: FOPID lam 15, TID n 11, PIDN N 18, BESS K 2.8, T 2.3;
  FOPID mu 66, 13 and 0.09);
* its objective (ITAE) is lower than the defaults' by at least 0.1 % (relative).  If the
  kernel ignored a parameter (its value never read into the equations, or overwritten by
  the default), every candidate would score exactly the defaults' objective and this
  fails; 0.1 % is far above rounding (the run is seeded and deterministic) and below
  every improvement measured (best / defaults: FOPID lam 0.834, mu 0.946, TID n 0.880,
  PIDN N 0.9885, BESS K 0.793, T 0.853).

Budgets are tiny (population 8, 4 generations, one seed) and the kernels are the ones
``test_catalogue_controllers.py`` and ``test_storage.py`` compile.
"""

from __future__ import annotations

import numpy as np
import pytest

import agclab as ag
from agclab.tuning.de import DESettings, differential_evolution
from agclab.tuning.problem import TuningProblem

SEED = ag.load_builtin("seed-paper")

#: the point the other parameters are held at: test_catalogue_controllers.py's stable
#: candidates (the seed study's default gains with its default IPFC diverge, so its
#: defaults are no base): FOPID case 0 (at case 1 DE's best keeps mu at its bound 1 in two
#: areas -- the bound is where that loop is best, not a fault -- so "moved" could not be
#: asserted there), TID and PIDN case 1
BASE = {
    ag.FOPID: [0.0692, 0.7923, 0.9875, 0.9892, 0.7733, 1.0372, 1.5924, 1.0321, 0.9036, 0.7852,
                              0.6985, 0.5644, 1.2645, 0.8329, 0.6247, 0.1366, 0.6752, 0.6624, 0.909, 0.5475,
                              0.167, 0.8759, 0.0466, 0.892],
    ag.TID: [1.8828, 1.4672, 0.4181, 2.1052, 0.5683, 1.2084, 0.9202, 4.4056, 0.7016, 0.4029,
                            0.7897, 5.2334, 1.5644, 0.5357, 0.894, 1.3865, 1.8309, 1.979, 1.8492, 0.8284,
                            1.7029],
    ag.PIDN: [0.039, 1.7945, 1.9019, 95.207, 0.2203, 1.9349, 0.0331, 36.5036, 0.5031, 0.5817,
                             1.9777, 166.0661, 0.6476, 1.1996, 1.4775, 0.9058, 1.5368, 0.0709, 1.229, 0.1428,
                             0.4698],
}

#: case -> (controller, storage kind or None, the parameter names tuned (every area's))
CASES = {
    "fopid-lam": (ag.FOPID, None, ("lam",)),
    "fopid-mu": (ag.FOPID, None, ("mu",)),
    "tid-n": (ag.TID, None, ("n",)),
    "pidn-N": (ag.PIDN, None, ("N",)),
    "bess-K": (ag.PI, "bess", ("K",)),
    "bess-T": (ag.PI, "bess", ("T",)),
}


def _problem(kind, storage, params):
    if storage is None:
        cs = ag.compile_system(SEED, kind, facts=True)
    else:
        cs = ag.compile_system(ag.model.storage_in_every_area(SEED, storage), kind)
    names = cs.layout.names
    tune = [n for n in names if n.split(".", 1)[1] in params and (storage is None or n.startswith(storage))]
    assert len(tune) == 3 * len(params)
    base = dict(zip(names, BASE.get(kind, cs.layout.default)))
    fixed = {n: v for n, v in base.items() if n not in tune}
    return TuningProblem(cs, ag.paper_load(ag.LoadKind.STEP), horizon=20.0, tune=tune, fixed=fixed)


@pytest.mark.parametrize("case", list(CASES))
def test_tuning_moves_the_new_parameters_and_improves_on_the_defaults(case):
    prob = _problem(*CASES[case])
    lay = prob.compiled.layout
    x0 = np.array([lay.default[lay.names.index(n)] for n in prob.names])
    f0 = float(prob(x0[None, :])[0])
    assert np.isfinite(f0)
    res = differential_evolution(prob, prob.lower, prob.upper, DESettings(pop_size=8, generations=4), seed=1,
                                 init=x0[None, :])
    best = np.asarray(res.x, dtype=float)
    moved = np.abs(best - x0) / (prob.upper - prob.lower)
    assert np.all(moved > 0.0) and np.max(moved) >= 0.01, dict(zip(prob.names, moved))
    fb = float(prob(best[None, :])[0])
    assert fb == pytest.approx(res.objective, rel=1e-12)      # the run's best is what the problem says
    assert fb <= (1.0 - 1e-3) * f0, (case, fb, f0)
