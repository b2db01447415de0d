"""Multi-objective tuning (issue 11, item 3): dominance, the archive, the knee, the
problem's (P, m) values, the settings, and studies (lockstep, processes, resume, Dask).

What is compared, and why the tolerances are what they are:

* :func:`non_dominated` against three independent references: a plain double loop over
  the definition of dominance, pymoo's ``NonDominatedSorting`` (first front) and
  moocore's ``is_nondominated`` (which keeps the first of duplicates, as we do), on
  random point sets with duplicates, ties in single coordinates and infinities; exact
  (sets of indices);
* the archive of a run against :func:`non_dominated` applied once to everything the run
  evaluated (it must not depend on how the candidates came in batches); exact;
* :func:`knee_index` against the knee of Das (1999) computed directly as geometry: the
  perpendicular distance to the chord through the two extreme points (2-D, with a 2-D
  cross product) or to the plane through the unit points (3-D, with its normal vector),
  in the normalised front; exact argmax (random fronts whose largest distance is not
  tied within 1e-9), and the closed-form knee of f2 = 1/f1;
* a multi-objective problem's values against the columns of ``simulate_population`` for
  the same candidates, to the bit: the same kernel, and a lane's value does not depend on
  its neighbours (tests/test_simulate_batch.py); over a plant set, against the
  per-plant values aggregated by hand, to the bit;
* studies: records equal to the bit (except ``wall_s``) whether runs go alone, in
  lockstep, in worker processes, on Dask or resumed, and for the same seed.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from agclab import I, PI, load_builtin
from agclab.objectives import Objective
from agclab.simulate import simulate_population
from agclab.tuning import TuningError, build_problem, run_study, settings_for
from agclab.tuning.pareto import (ParetoArchive, ParetoRunResult, dominates, front_order, knee_index,
                                  non_dominated)

pymoo = pytest.importorskip("pymoo")


def brute_non_dominated(F):
    F = np.asarray(F, dtype=float)
    out = []
    for i in range(F.shape[0]):
        if not np.all(np.isfinite(F[i])):
            continue
        if any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in range(F.shape[0])
               if np.all(np.isfinite(F[j]))):
            continue
        if any(np.array_equal(F[j], F[i]) for j in range(i)):
            continue
        out.append(i)
    return out


point_sets = st.integers(1, 60).flatmap(lambda n: st.integers(2, 3).flatmap(
    lambda m: st.lists(st.lists(st.sampled_from([0.0, 1.0, 2.0, 3.0, 2.5, math.inf]) |
                                st.floats(0, 5, allow_nan=False), min_size=m, max_size=m),
                       min_size=n, max_size=n)))


@settings(max_examples=200, deadline=None)
@given(point_sets)
def test_non_dominated_is_the_definition(rows):
    F = np.array(rows, dtype=float)
    assert non_dominated(F).tolist() == brute_non_dominated(F)


def test_non_dominated_agrees_with_pymoo_and_spans_blocks():
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    rng = np.random.default_rng(3)
    for n, m in ((700, 2), (600, 3), (50, 2)):  # more rows than one block (256)
        F = np.round(rng.random((n, m)), 2)  # coarse: duplicates and coordinate ties
        F[rng.random(n) < 0.05] = np.inf
        fin = np.flatnonzero(np.isfinite(F).all(axis=1))
        ref = fin[NonDominatedSorting().do(F[fin], only_non_dominated_front=True)]
        mine = non_dominated(F)
        # pymoo keeps every copy of a duplicated point; we keep the first, as moocore does
        assert {tuple(F[i]) for i in ref} == {tuple(F[i]) for i in mine}
        moocore = pytest.importorskip("moocore")  # pymoo's own dependency
        assert mine.tolist() == fin[moocore.is_nondominated(F[fin], keep_weakly=False)].tolist()
        assert len({tuple(F[i]) for i in mine}) == mine.size
        for i in mine:
            assert not any(dominates(F[j], F[i]) for j in fin)


@pytest.mark.parametrize("m, decimals", [(2, 3), (2, 1), (3, 1), (3, 4)])
def test_archive_is_the_front_of_everything_evaluated(m, decimals):
    """Merged batch by batch (O(k n) per batch), the archive is the non-dominated set of
    everything at once; coarse rounding makes duplicates within and across batches."""
    rng = np.random.default_rng(7 + m + decimals)
    X = rng.random((700, 4))
    F = np.round(rng.random((700, m)) + X[:, :m] ** 2, decimals)
    F[rng.random(700) < 0.2] = np.inf
    F[rng.random(700) < 0.05, 0] = np.inf  # a single non-finite column
    a = ParetoArchive(m)
    done = 0
    for n in (17, 50, 1, 300, 2, 330):
        a.add(X[done:done + n], F[done:done + n], done + n)
        done += n
    ref = non_dominated(F)
    assert a.order == ref.tolist()  # the archive keeps evaluation order
    np.testing.assert_array_equal(a.F, F[ref])
    np.testing.assert_array_equal(a.X, X[ref])
    assert a.hist_e == [17, 67, 68, 368, 370, 700]


def chord_knee_2d(F):
    z, nad = F.min(0), F.max(0)
    G = (F - z) / (nad - z)
    a, b = G[np.argmin(G[:, 0])], G[np.argmin(G[:, 1])]  # the extreme points
    d = b - a
    dist = ((G[:, 0] - a[0]) * d[1] - (G[:, 1] - a[1]) * d[0]) / np.hypot(*d)  # signed, below = +
    return dist


def plane_knee_3d(F):
    z, nad = F.min(0), F.max(0)
    G = (F - z) / (nad - z)
    e = np.eye(3)
    nrm = np.cross(e[1] - e[0], e[2] - e[0])
    nrm = nrm / np.linalg.norm(nrm)
    return (e[0] - G) @ nrm  # distance below the plane through the unit points


@pytest.mark.parametrize("m", [2, 3])
def test_knee_is_the_farthest_point_below_the_chord_or_plane(m):
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(200):
        k = int(rng.integers(3, 40))
        if m == 2:
            t = np.sort(rng.random(k))
            p = rng.uniform(0.2, 0.95)  # convex (p < 1): a knee inside the front
            F = np.c_[t, (1 - t ** p) ** (1 / p)] * rng.uniform(0.5, 20, 2)
        else:
            W = rng.dirichlet(np.ones(3), k)
            F = W ** rng.uniform(0.5, 2.0) * rng.uniform(0.5, 20, 3)
        F = F[non_dominated(F)]
        F = F[front_order(F)]
        if F.shape[0] < 3 or np.any(F.max(0) == F.min(0)):
            continue
        dist = chord_knee_2d(F) if m == 2 else plane_knee_3d(F)
        top = np.sort(dist)[::-1]
        if top[0] - top[1] < 1e-9:
            continue  # a tie: either point is a knee
        assert knee_index(F) == int(np.argmax(dist))
        checked += 1
    assert checked > 100


def test_knee_closed_form_and_edge_cases():
    f1 = np.array([0.25, 0.5, 1.0, 2.0, 4.0])
    assert knee_index(np.c_[f1, 1 / f1]) == 2  # (1, 1): the symmetric bend of f2 = 1/f1
    assert knee_index([[3.0, 4.0]]) == 0
    assert knee_index([[1.0, 2.0], [2.0, 1.0]]) == 0  # a tie: the first
    assert knee_index([[1.0, 5.0, 2.0], [2.0, 5.0, 1.0], [1.5, 5.0, 1.2]]) == 2  # a constant objective
    with pytest.raises(TuningError):
        knee_index(np.zeros((0, 2)))
    with pytest.raises(TuningError):
        knee_index([[1.0, math.inf]])


# --------------------------------------------------------------------------- the problem

H = 5.0
OBJ2 = (Objective.ITAE, Objective.EFFORT)


@pytest.fixture(scope="module")
def problem():
    return build_problem(load_builtin("seed-paper"), PI, facts=True, horizon=H, objectives=OBJ2)


def test_problem_values_are_the_simulators_columns(problem):
    rng = np.random.default_rng(0)
    X = rng.uniform(problem.lower, problem.upper, (64, problem.dimension))
    V = problem(X)
    assert V.shape == (64, 2)
    res = simulate_population(problem.compiled, problem.full(X), problem.load, horizon=H, dt=problem.dt)
    ref = res.objectives[:, [Objective.ITAE.index, Objective.EFFORT.index]]
    st_ = np.asarray(res.stable)
    assert st_.any() and (~st_).any()  # the PI + IPFC box has both
    np.testing.assert_array_equal(V[st_], ref[st_])
    assert np.all(V[~st_] == np.inf)
    assert problem.n_objectives == 2 and problem.objective_names == ("itae", "effort")
    assert problem.accepts_thresholds is False
    assert problem.describe()["objectives"] == ["itae", "effort"]
    assert "objectives" not in build_problem(load_builtin("seed-paper"), PI, facts=True,
                                             horizon=H).describe()  # old study.json files still match
    with pytest.raises(TuningError, match="no early termination"):
        problem(X, thresholds=np.ones(64))


def test_robust_problem_aggregates_each_column(problem):
    from dataclasses import replace

    from agclab.tuning.problem import Aggregate

    plants = ({}, {"area1.unit1.Tg": 0.1}, {"area2.B": 0.3})
    rng = np.random.default_rng(1)
    X = rng.uniform(problem.lower, problem.upper, (40, problem.dimension))
    per = []
    for p in plants:
        plant = {n: np.full(40, v) for n, v in p.items()} or None
        res = simulate_population(problem.compiled, problem.full(X), problem.load, horizon=H, dt=problem.dt,
                                  plant=plant)
        v = res.objectives[:, [0, 5]].copy()
        v[~np.asarray(res.stable)] = np.inf
        per.append(v)
    per = np.array(per)
    worst = replace(problem, plants=plants, aggregate=Aggregate.WORST)
    np.testing.assert_array_equal(worst(X), per.max(axis=0))
    mean = replace(problem, plants=plants, aggregate=Aggregate.MEAN)
    np.testing.assert_array_equal(mean(X), per.mean(axis=0))


def test_problem_objectives_are_validated():
    sysm = load_builtin("seed-paper")
    with pytest.raises(TuningError, match="one objective"):
        build_problem(sysm, PI, objectives=(Objective.ITAE,))
    with pytest.raises(TuningError, match="twice"):
        build_problem(sysm, PI, objectives=(Objective.ITAE, Objective.ITAE))
    with pytest.raises(TuningError, match="one or the other"):
        build_problem(sysm, PI, objective=Objective.IAE, objectives=OBJ2)


# --------------------------------------------------------------------------- settings


def test_settings_take_a_number_of_objectives():
    from agclab.tuning.adapters import PymooSettings
    from agclab.tuning.adapters.pymoo import reference_directions
    from agclab.tuning.optimizer import settings_from_dict

    s = settings_for("pymoo:NSGA2", pop_size=20, max_evaluations=100, n_objectives=2)
    assert s.n_objectives == 2 and s.to_dict()["n_objectives"] == 2
    assert settings_from_dict(s.label, s.to_dict()) == s
    assert "n_objectives" not in PymooSettings().to_dict()  # single-objective records unchanged
    for label in ("de", "pso", "cma", "pymoo:GA", "nevergrad:CMA"):
        with pytest.raises(TuningError, match="pymoo:NSGA2, pymoo:NSGA3"):
            settings_for(label, n_objectives=2)
    with pytest.raises(TuningError, match="no target"):
        PymooSettings(algorithm="NSGA2", n_objectives=2, target=1.0)
    with pytest.raises(TuningError, match="need at least 3"):
        PymooSettings(algorithm="NSGA3", n_objectives=3, pop_size=2)
    assert reference_directions(2, 50).shape == (50, 2)
    assert reference_directions(3, 50).shape == (45, 3)  # C(10, 2) = 45 <= 50 < C(11, 2)
    np.testing.assert_allclose(reference_directions(3, 50).sum(axis=1), 1.0)


def test_study_refuses_an_optimiser_with_another_number_of_objectives(problem):
    with pytest.raises(TuningError, match="takes 1 objective"):
        run_study(problem, settings=settings_for("pymoo:GA", pop_size=10, max_evaluations=20), runs=1)
    single = build_problem(load_builtin("seed-paper"), PI, facts=True, horizon=H)
    with pytest.raises(TuningError, match="problem has 1"):
        run_study(single, settings=settings_for("pymoo:NSGA2", pop_size=10, max_evaluations=20,
                                                n_objectives=2), runs=1)


# --------------------------------------------------------------------------- studies


def strip(records):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in records]


@pytest.mark.parametrize("algorithm", ["NSGA2", "SMSEMOA", "SPEA2", "AGEMOEA", "UNSGA3"])
def test_every_multi_objective_algorithm_runs_to_an_exact_budget(problem, algorithm):
    s = settings_for(f"pymoo:{algorithm}", pop_size=12, max_evaluations=61, n_objectives=2)
    r = run_study(problem, settings=s, runs=1, seed=2, workers=1).runs[0]
    assert isinstance(r, ParetoRunResult) and r.evaluations == 61
    F = np.array(r.F)
    assert F.shape[0] >= 1 and np.all(np.isfinite(F))
    assert non_dominated(F).tolist() == list(range(F.shape[0]))


def test_lockstep_processes_resume_and_seed_keep_every_front(problem, tmp_path):
    s = settings_for("pymoo:NSGA2", pop_size=16, max_evaluations=101, n_objectives=2)  # a cut last batch
    alone = run_study(problem, settings=s, runs=3, seed=5, workers=1, lockstep=1)
    assert [r.evaluations for r in alone.runs] == [101] * 3
    group = run_study(problem, settings=s, runs=3, seed=5, workers=1, lockstep=3)
    assert strip(group.records()) == strip(alone.records())
    procs = run_study(problem, settings=s, runs=3, seed=5, workers=2, out=tmp_path / "p")
    assert strip(procs.records()) == strip(alone.records())
    part = run_study(problem, settings=s, runs=2, seed=5, workers=1, out=tmp_path / "r")
    assert strip(part.records()) == strip(alone.records()[:2])
    more = run_study(problem, settings=s, runs=3, seed=5, workers=1, out=tmp_path / "r", resume=True)
    assert more.resumed == 2 and strip(more.records()) == strip(alone.records())
    assert (tmp_path / "r" / "pareto.json").read_text() == (tmp_path / "p" / "pareto.json").read_text()
    assert more.front == alone.front and more.knee == alone.knee
    from agclab.tuning import load_study

    back = load_study(tmp_path / "r")
    assert back.front == alone.front and strip(back.records()) == strip(alone.records())
    # the combined front is the non-dominated set of the runs' fronts, labelled with its run
    allF = np.concatenate([np.array(r.F) for r in alone.runs])
    names = alone.objective_names
    got = np.array([[p["objectives"][n] for n in names] for p in alone.front])
    np.testing.assert_array_equal(got, allF[non_dominated(allF)][front_order(allF[non_dominated(allF)])])
    for p in alone.front:
        r = alone.runs[alone.indices.index(p["run"])]
        assert tuple(p["objectives"][n] for n in names) in r.F
    other = run_study(problem, settings=s, runs=1, seed=6, workers=1)
    assert other.runs[0].X != alone.runs[0].X


def test_dask_gives_the_same_fronts(problem, tmp_path):
    pytest.importorskip("distributed")
    s = settings_for("pymoo:NSGA2", pop_size=10, max_evaluations=40, n_objectives=2)
    a = run_study(problem, settings=s, runs=2, seed=2, workers=1)
    b = run_study(problem, settings=s, runs=2, seed=2, dask="local", out=tmp_path)
    assert strip(a.records()) == strip(b.records())
    assert json.loads((tmp_path / "pareto.json").read_text()) == a.front


def test_a_study_without_a_stable_candidate_has_an_empty_front(tmp_path):
    # I + IPFC with KI = 50 in every area diverges whatever the IPFC does
    p = build_problem(load_builtin("seed-paper"), I, facts=True, horizon=H, objectives=OBJ2)
    from dataclasses import replace

    p = replace(p, bounds={n: (50.0, 50.0) for n in p.names if n.endswith("KI")})
    s = settings_for("pymoo:NSGA2", pop_size=6, max_evaluations=12, n_objectives=2)
    res = run_study(p, settings=s, runs=1, seed=0, workers=1, out=tmp_path)
    assert res.front == [] and res.knee is None and res.to_dict()["best"] is None
    assert json.loads((tmp_path / "pareto.json").read_text()) == []
    assert not (tmp_path / "best.json").exists()


# --------------------------------------------------------------------------- a user's optimiser

import dataclasses  # noqa: E402
from typing import ClassVar  # noqa: E402

from agclab.tuning import AskTellSettings, minimize  # noqa: E402


class _RandomSearch:
    def __init__(self, lower, upper, n, seed, m):
        self.lo, self.hi, self.n, self.m = lower, upper, n, m
        self.rng = np.random.default_rng(seed)

    def ask(self):
        return self.lo + self.rng.random((self.n, self.lo.size)) * (self.hi - self.lo)

    def tell(self, X, values):
        assert values.shape == (X.shape[0], self.m)  # the protocol's (n, m)


@dataclasses.dataclass(frozen=True)
class MORandomSettings(AskTellSettings):
    family: ClassVar[str] = "test-mo-random"
    multi_objective: ClassVar[bool] = True

    def make(self, lower, upper, seed):
        return _RandomSearch(lower, upper, self.pop_size, seed, self.n_objectives)


@dataclasses.dataclass(frozen=True)
class SORandomSettings(AskTellSettings):
    family: ClassVar[str] = "test-so-random"

    def make(self, lower, upper, seed):
        return _RandomSearch(lower, upper, self.pop_size, seed, 1)


class TwoParabolas:
    n_objectives = 2

    def __call__(self, X):
        X = np.asarray(X)
        return np.c_[(X ** 2).sum(axis=1), ((X - 1) ** 2).sum(axis=1)]


def test_a_users_multi_objective_optimiser_gets_the_archive_and_the_exact_budget():
    s = MORandomSettings(pop_size=30, max_evaluations=250, n_objectives=2)
    r = minimize(TwoParabolas(), np.zeros(2), np.ones(2), settings=s, seed=1)
    assert isinstance(r, ParetoRunResult) and r.evaluations == 250
    assert r.history_evaluations == (30, 60, 90, 120, 150, 180, 210, 240, 250)
    # the front is the non-dominated set of every candidate the run evaluated
    rng = np.random.default_rng(1)  # the run's seed, as make() received it
    X = np.concatenate([rng.random((30, 2)) for _ in range(9)])[:250]
    F = TwoParabolas()(X)
    ref = non_dominated(F)
    o = front_order(F[ref])
    np.testing.assert_array_equal(np.array(r.X), X[ref][o])
    np.testing.assert_array_equal(np.array(r.F), F[ref][o])
    back = ParetoRunResult.from_dict(json.loads(json.dumps(r.to_dict(), allow_nan=False)))
    assert back == r
    from agclab.tuning.optimizer import multi_objective_labels

    assert "test-mo-random" in multi_objective_labels()
    with pytest.raises(TuningError, match="optimises one objective"):
        SORandomSettings(n_objectives=2)
    with pytest.raises(TuningError, match=r"need \(30, 2\): one column per objective"):
        minimize(lambda X: np.zeros(len(X)), np.zeros(2), np.ones(2),  # a one-objective function
                 settings=MORandomSettings(pop_size=30, max_evaluations=30, n_objectives=2), seed=1)


def test_a_run_does_not_depend_on_the_runs_before_it_in_the_process(problem):
    """pymoo's SPEA2 shares one stateful survival object among all its instances (a
    default argument); the adapter copies it per run, so a run after others equals the
    same run first, and a run with another number of objectives does not break it."""
    two = settings_for("pymoo:SPEA2", pop_size=10, max_evaluations=40, n_objectives=2)
    first = run_study(problem, settings=two, runs=1, seed=3, workers=1)
    run_study(problem, settings=two, runs=2, seed=4, workers=1)
    minimize(lambda X: (np.asarray(X) ** 2).sum(axis=1), np.zeros(3), np.ones(3),
             settings=settings_for("pymoo:SPEA2", pop_size=10, max_evaluations=30), seed=0)
    again = run_study(problem, settings=two, runs=1, seed=3, workers=1)
    assert strip(again.records()) == strip(first.records())
