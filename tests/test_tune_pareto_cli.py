"""``agclab tune --objectives``: the command-line contract of issue 11, item 3.

What is compared, and why the tolerances are what they are:

* every point of ``OUT/pareto.json`` re-simulates to its listed objectives: through
  ``simulate_population`` to the bit (the kernel the study used; a lane's value does not
  depend on its neighbours), and through ``agclab simulate --params-file`` (each point
  in-process, ``best.json`` in a subprocess) to 1e-9 relative, as the single-objective
  bests are checked (tests/test_tuning_seed_paper.py): the trajectory-recording kernel
  is another compilation of the same arithmetic (measured agreement ~1e-15);
* the front is mutually non-dominated (checked pairwise by the definition), every point
  is finite, and the knee in ``best.json`` is the point :func:`knee_index` picks;
* the same seed repeats ``pareto.json`` byte for byte, and a resumed study equals a
  straight one.

Budgets: PI + IPFC (a box that is 96 % unstable) over 5 s with NP = 20 and 9
generations (200 evaluations) gives a front of 29 points for seed 0 (13 to 29 over run
seeds 0-5), so the >= 10 of the issue holds with a margin.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("pymoo")

from agclab import PI, load_builtin  # noqa: E402
from agclab.cli import main  # noqa: E402
from agclab.compiled import compile_system  # noqa: E402
from agclab.objectives import NAMES, Objective  # noqa: E402
from agclab.simulate import simulate_population  # noqa: E402
from agclab.tuning.pareto import dominates, knee_index  # noqa: E402

H = "5"
# (no PI loop restores frequency to 1e-3 within 5 s: these tests of the front's mechanics
# take the knee among the stable points, --knee-tol 1; tests/test_verdicts.py checks the
# default tolerance on the 50 s FPID front)
BASE = ["tune", "--study", "seed-paper", "--controller", "pi", "--ipfc", "--horizon", H, "--workers", "1",
        "--knee-tol", "1"]
SMALL = BASE + ["--pop", "20", "--generations", "9"]


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def check_front(points, names):
    F = np.array([[p["objectives"][n] for n in names] for p in points], dtype=float)
    assert np.all(np.isfinite(F))
    for i in range(len(F)):
        for j in range(len(F)):
            assert i == j or not dominates(F[j], F[i]), (i, j)
    return F


def resimulate(points, names):
    cs = compile_system(load_builtin("seed-paper"), PI, facts=True)
    X = np.array([cs.layout.vector(p["params"]) for p in points])
    from agclab.loads import LoadKind, paper_load

    load = paper_load(LoadKind.STEP, n_areas=3, horizon=float(H))
    res = simulate_population(cs, X, load, horizon=float(H), dt=0.01)
    assert np.all(res.stable)
    return res.objectives[:, [Objective(n).index for n in names]]


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    out = tmp_path_factory.mktemp("pareto2") / "study"
    rc = main(SMALL + ["--objectives", "itae,effort", "--runs", "1", "--out", str(out)])
    assert rc == 0
    return out


def test_front_of_at_least_ten_points_that_resimulate(two, capsys, tmp_path):
    points = json.loads((two / "pareto.json").read_text())
    names = ["itae", "effort"]
    assert len(points) >= 10
    F = check_front(points, names)
    cs = compile_system(load_builtin("seed-paper"), PI, facts=True)
    for p in points:
        assert list(p["params"]) == list(cs.layout.names)  # the full named decision vector
        assert list(p["objectives"]) == names and p["run"] == 0
    np.testing.assert_array_equal(resimulate(points, names), F)
    # each point through 'agclab simulate --params-file' (in-process)
    for k, p in enumerate(points):
        f = tmp_path / f"p{k}.json"
        f.write_text(json.dumps(p))  # a pareto.json entry: simulate reads its "params"
        rc, out, err = run(capsys, "simulate", "--study", "seed-paper", "--controller", "pi", "--ipfc",
                           "--horizon", H, "--params-file", str(f), "--json")
        assert rc == 0, err
        sim = json.loads(out)
        assert sim["stable"] is True
        for n in names:
            assert sim["objectives"][n] == pytest.approx(p["objectives"][n], rel=1e-9, abs=0)
    # best.json is the knee, and a fresh process simulates it to its listed values
    best = json.loads((two / "best.json").read_text())
    knee = points[knee_index(F)]
    assert best == knee["params"]
    summary = json.loads((two / "summary.json").read_text())
    assert summary["knee"] == knee and summary["best"]["params"] == best
    assert "Das" in summary["knee_rule"]
    proc = subprocess.run([sys.executable, "-m", "agclab", "simulate", "--study", "seed-paper", "--controller",
                           "pi", "--ipfc", "--horizon", H, "--params-file", str(two / "best.json"), "--json"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    sim = json.loads(proc.stdout)
    for n in names:
        assert sim["objectives"][n] == pytest.approx(knee["objectives"][n], rel=1e-9, abs=0)
    for ext in ("png", "svg"):
        assert (two / f"pareto.{ext}").stat().st_size > 5000
    rec = [json.loads(line) for line in (two / "runs.jsonl").read_text().splitlines()]
    assert len(rec) == 1 and rec[0]["evaluations"] == 200 and rec[0]["objectives"] == names
    assert json.loads((two / "study.json").read_text())["optimizer"] == "pymoo:NSGA2"


def test_same_seed_same_front_to_the_bit_and_resume(two, capsys, tmp_path):
    again = tmp_path / "again"
    rc, _, err = run(capsys, *SMALL, "--objectives", "itae,effort", "--runs", "1", "--out", str(again))
    assert rc == 0, err
    assert (again / "pareto.json").read_bytes() == (two / "pareto.json").read_bytes()
    assert (again / "best.json").read_bytes() == (two / "best.json").read_bytes()
    # resume: one more run adds its front; the same as two runs at once
    rc, out, err = run(capsys, *SMALL, "--objectives", "itae,effort", "--runs", "2", "--out", str(again),
                       "--resume", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["resumed"] == 1 and d["summary"]["n"] == 2
    straight = tmp_path / "straight"
    rc, out2, err = run(capsys, *SMALL, "--objectives", "itae,effort", "--runs", "2", "--out", str(straight),
                        "--json")
    assert rc == 0, err
    assert (again / "pareto.json").read_bytes() == (straight / "pareto.json").read_bytes()
    d2 = json.loads(out2)
    assert d["pareto"] == d2["pareto"] and d["best"] == d2["best"]
    assert {p["run"] for p in d["pareto"]} <= {0, 1}
    check_front(d["pareto"], ["itae", "effort"])
    # without --resume the folder is refused
    rc, _, err = run(capsys, *SMALL, "--objectives", "itae,effort", "--runs", "2", "--out", str(straight))
    assert rc == 2 and "--resume" in err


def test_three_objectives_run_nsga3(capsys, tmp_path):
    out = tmp_path / "three"
    names = ["itae", "effort", "max_df"]
    rc, stdout, err = run(capsys, *BASE, "--pop", "24", "--generations", "5", "--objectives", ",".join(names),
                          "--runs", "1", "--out", str(out), "--json")
    assert rc == 0, err
    d = json.loads(stdout)
    assert d["optimizer"] == "pymoo:NSGA3" and d["settings"]["n_objectives"] == 3
    assert d["objectives"] == names and d["problem"]["objectives"] == names
    points = json.loads((out / "pareto.json").read_text())
    assert points == d["pareto"] and len(points) >= 10
    F = check_front(points, names)
    np.testing.assert_array_equal(resimulate(points, names), F)
    # the knee of the points that settle (here: are stable, with --knee-tol 1)
    ok = [i for i, p in enumerate(points) if p["settles"]]
    assert ok and all(points[i]["verdict"] == "stable" for i in ok)
    assert json.loads((out / "best.json").read_text()) == points[ok[knee_index(F[ok])]]["params"]
    assert (out / "pareto.png").stat().st_size > 5000 and (out / "pareto.svg").stat().st_size > 5000
    # the human-readable output names the front and the knee
    rc, text, err = run(capsys, *BASE, "--pop", "24", "--generations", "1", "--objectives", "iae,max_df",
                        "--optimizer", "pymoo:SPEA2", "--runs", "1")
    assert rc == 0, err
    assert "Pareto front" in text and "knee" in text and "IAE" in text and "MAX_DF" in text


@pytest.mark.parametrize("argv, message", [
    (["--objectives", "itae,speed"], "unknown objective(s) speed; allowed: " + ", ".join(NAMES)),
    (["--objectives", "itae"], "name two or three objectives"),
    (["--objectives", "itae,"], "allowed: " + ", ".join(NAMES)),
    (["--objectives", "itae,iae,ise,itse"], "name two or three objectives"),
    (["--objectives", "itae,effort,itae"], "named twice"),
    (["--objectives", "itae,effort", "--objective", "iae"], "not both"),
    (["--objectives", "itae,effort", "--optimizer", "de"], "pymoo:NSGA2, pymoo:NSGA3"),
    (["--objectives", "itae,effort", "--optimizer", "pymoo:GA"], "pymoo:NSGA2"),
    (["--objectives", "itae,effort", "--target", "1"], "no target"),
])
def test_bad_objectives_exit_2_with_the_allowed_names(capsys, argv, message):
    rc, out, err = run(capsys, *SMALL, "--runs", "1", *argv)
    assert rc == 2 and out == ""
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_compare_refuses_a_multi_objective_study(two, capsys):
    rc, _, err = run(capsys, "compare", str(two), str(two))
    assert rc == 2 and "multi-objective" in err
