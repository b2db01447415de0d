"""The adapters to nevergrad, pymoo and cma (issue 11): from the command line to a
reproducible best that ``agclab simulate`` re-simulates.

What is compared, and why the tolerances are what they are:

* repeatability is checked to the bit (records equal except ``wall_s``): every random
  stream the libraries use is seeded from the run seed, and a run's global random states
  are its own (lockstep groups, processes and Dask must not change a run);
* the budget is checked exactly (an integer count);
* ``agclab simulate --params-file OUT/best.json`` must give the reported objective to
  1e-9 relative, as for DE (tests/test_tuning_seed_paper.py): the same simulator
  computes both, a lane's value does not depend on its neighbours, and the only
  difference is the trajectory-recording kernel (measured agreement: ~1e-15).

Budgets and horizons are small (10 s, 1,000 evaluations at most) to keep the file fast.
nevergrad's NGOpt gets 1,000 evaluations: for budgets up to about 500 it picks its
MetaModel, which fails under NumPy >= 2.4 (docs/tuning.md).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("nevergrad")
pytest.importorskip("pymoo")
pytest.importorskip("cma")

from agclab import I, load_builtin  # noqa: E402
from agclab.cli import main  # noqa: E402
from agclab.tuning import TuningError, build_problem, minimize, run_study, settings_for  # noqa: E402
from agclab.tuning.adapters import PYMOO_ALGORITHMS, CMASettings, NevergradSettings, PymooSettings  # noqa: E402

H = "10"
ADAPTERS = ("nevergrad:NGOpt", "pymoo:GA", "cma")


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def strip(records):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in records]


@pytest.mark.parametrize("label", ADAPTERS)
@pytest.mark.parametrize("controller", ["pi", "fpid"])
def test_cli_tunes_to_a_finite_best_that_simulate_reproduces(capsys, tmp_path, label, controller):
    out = tmp_path / "study"
    # three runs: NGOpt (CMA from a random start, no restarts) stays on the unstable plateau
    # in some runs on PI + IPFC, whose box is 96 % unstable (docs/tuning.md)
    argv = ["tune", "--study", "seed-paper", "--controller", controller, "--ipfc", "--optimizer", label,
            "--runs", "3", "--pop", "50", "--max-evaluations", "1000", "--horizon", H, "--workers", "1",
            "--json", "--out", str(out)]
    rc, stdout, err = run(capsys, *argv)
    assert rc == 0, err
    d = json.loads(stdout)
    assert d["optimizer"] == label and d["settings"]["max_evaluations"] == 1000
    assert all(r["evaluations"] == 1000 for r in d["runs"])
    best = d["best"]["objective"]
    assert best is not None and np.isfinite(best)
    # in this process (the command's code, without a process's start and kernel loading);
    # tune -> simulate --params-file through a real process: tests/test_tuning_seed_paper.py
    rc, sim_out, err = run(capsys, "simulate", "--study", "seed-paper", "--controller", controller, "--ipfc",
                           "--horizon", H, "--params-file", str(out / "best.json"), "--json")
    assert rc == 0, err
    sim = json.loads(sim_out)
    assert sim["stable"] is True
    assert sim["objectives"]["itae"] == pytest.approx(best, rel=1e-9)
    # the same seed repeats the study to the bit; resume finds nothing to do
    rc, stdout2, err = run(capsys, *argv[:-2], "--out", str(tmp_path / "again"))
    assert rc == 0, err
    assert strip(json.loads(stdout2)["runs"]) == strip(d["runs"])
    rc, stdout3, err = run(capsys, *argv, "--resume")
    assert rc == 0, err
    d3 = json.loads(stdout3)
    assert d3["resumed"] == 3 and d3["runs"] == d["runs"]


@pytest.fixture(scope="module")
def problem():
    return build_problem(load_builtin("seed-paper"), I, facts=True, horizon=5.0)


@pytest.mark.parametrize("label", ["nevergrad:TwoPointsDE", "pymoo:DE", "cma"])
def test_lockstep_processes_and_resume_keep_every_run(problem, tmp_path, label):
    """Lockstep groups and worker processes give the records of runs made alone, and a
    study resumed with more runs keeps the first ones and equals a straight one."""
    s = settings_for(label, pop_size=20, max_evaluations=437)  # not a multiple: the last batch is cut
    alone = run_study(problem, settings=s, runs=3, seed=4, workers=1, lockstep=1)
    assert [r.evaluations for r in alone.runs] == [437] * 3
    group = run_study(problem, settings=s, runs=3, seed=4, workers=1, lockstep=3)
    assert strip(group.records()) == strip(alone.records())
    procs = run_study(problem, settings=s, runs=3, seed=4, workers=2, out=tmp_path / "p")
    assert strip(procs.records()) == strip(alone.records())
    part = run_study(problem, settings=s, runs=2, seed=4, workers=1, out=tmp_path / "r")
    more = run_study(problem, settings=s, runs=3, seed=4, workers=1, out=tmp_path / "r", resume=True)
    assert more.resumed == 2 and strip(more.records()) == strip(alone.records())
    assert strip(part.records()) == strip(alone.records()[:2])
    different = run_study(problem, settings=s, runs=1, seed=5, workers=1)
    assert different.runs[0].x != alone.runs[0].x


def test_dask_gives_the_same_runs(problem, tmp_path):
    pytest.importorskip("distributed")
    s = settings_for("cma", pop_size=10, max_evaluations=60)
    a = run_study(problem, settings=s, runs=2, seed=2, workers=1)
    b = run_study(problem, settings=s, runs=2, seed=2, dask="local", out=tmp_path)
    assert strip(a.records()) == strip(b.records())


def sphere(X):
    return ((np.asarray(X) - 0.7) ** 2).sum(axis=1)


@pytest.mark.parametrize("name", list(PYMOO_ALGORITHMS))
def test_every_listed_pymoo_algorithm_runs_to_the_exact_budget(name):
    s = PymooSettings(algorithm=name, pop_size=12, max_evaluations=150)
    a = minimize(sphere, np.zeros(4), np.full(4, 2.0), settings=s, seed=1)
    b = minimize(sphere, np.zeros(4), np.full(4, 2.0), settings=s, seed=1)
    assert a.evaluations == 150 and a.x == b.x and a.improvements == b.improvements
    assert np.isfinite(a.objective) and a.objective == min(f for _, f in a.improvements)
    assert all(0.0 <= v <= 2.0 for v in a.x)


def test_cma_restarts_when_it_stops_early():
    # a flat objective stops CMA-ES at once (tolflatfitness); restarts use the whole budget
    s = CMASettings(pop_size=8, max_evaluations=200)
    r = minimize(lambda X: np.ones(len(X)), np.zeros(3), np.ones(3), settings=s, seed=0)
    assert r.evaluations == 200
    r = minimize(lambda X: np.ones(len(X)), np.zeros(3), np.ones(3), settings=s.with_(restarts=False), seed=0)
    assert r.evaluations < 200 and r.stop_reason.value == "optimizer"


def test_nevergrad_sequential_optimisers_get_batches_of_one():
    s = NevergradSettings(optimizer="Cobyla", pop_size=20, max_evaluations=30)
    assert s.batch_size() == 1
    calls = []

    def f(X):
        calls.append(len(X))
        return sphere(X)

    r = minimize(f, np.zeros(3), np.full(3, 2.0), settings=s, seed=0)
    assert r.evaluations == 30 and set(calls) == {1}


def test_unknown_names_exit_2_with_the_valid_ones(capsys):
    base = ["tune", "--study", "seed-paper", "--controller", "i", "--ipfc", "--runs", "1"]
    rc, _, err = run(capsys, *base, "--optimizer", "nevergrad:NoSuchThing")
    assert rc == 2 and "valid names (" in err and "NGOpt" in err and "TwoPointsDE" in err
    assert err.count("\n") == 1
    rc, _, err = run(capsys, *base, "--optimizer", "pymoo:NoSuch")
    assert rc == 2 and "GA, DE, PSO, CMAES" in err and "NSGA2" in err
    rc, _, err = run(capsys, *base, "--optimizer", "simplex")
    assert rc == 2 and "known: de, pso, nevergrad, pymoo, cma" in err
    rc, _, err = run(capsys, *base, "--optimizer", "cma:CMA")
    assert rc == 2 and "takes no algorithm name" in err
    with pytest.raises(TuningError, match="valid names"):
        PymooSettings(algorithm="PatternSearch")
