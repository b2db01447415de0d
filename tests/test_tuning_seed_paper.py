"""Issue 3's checks on the built-in seed-paper study.

The fast tests use a reduced generation budget (the claims hold already there); the
paper-sized runs are marked ``slow``.
"""

from __future__ import annotations

import json
import subprocess
import tomllib
from pathlib import Path
import sys

import numpy as np
import pytest

from agclab import FPID, I, load_builtin
from agclab.builtin import paper_reported
from agclab.tuning import DESettings, differential_evolution
from agclab.tuning.problem import build_problem


@pytest.fixture(scope="module")
def system():
    return load_builtin("seed-paper")


@pytest.fixture(scope="module")
def fpid(system):
    return build_problem(system, FPID, facts=True)


@pytest.fixture(scope="module")
def integral(system):
    return build_problem(system, I, facts=True)


def paper_fpid_vector(problem):
    g = paper_reported()["gains"]
    gains = {}
    for a in (1, 2, 3):
        for j, v in enumerate(g["table6_fpid"][f"area{a}"]):
            gains[f"area{a}.K{j + 1}"] = v
        for n, v in zip(("T", "ka", "kb"), g["table7_ipfc_with_fpid"][f"area{a}"]):
            gains[f"ipfc{a}.{n}"] = v
    return problem.vector(gains)


def hand_tuned_integral(integral):
    """The best common integral gain on a grid, without IPFC (ka = kb = 0 keeps the
    devices' states at zero, which is exactly the loop without them)."""
    ks = np.linspace(0.02, 1.0, 50)
    X = np.zeros((ks.size, integral.dimension))
    X[:, :3] = ks[:, None]
    X[:, 3::3] = 1.0  # time constants (irrelevant when ka = kb = 0)
    v = integral(X)
    i = int(np.argmin(v))
    return ks[i], float(v[i])


def test_de_fpid_ipfc_reaches_the_paper_gains(fpid):
    ref = float(fpid(paper_fpid_vector(fpid)[None, :])[0])
    assert np.isfinite(ref)
    r = differential_evolution(fpid, fpid.lower, fpid.upper, DESettings(generations=20), seed=1,
                               names=fpid.names)
    assert r.objective <= ref, (r.objective, ref)


def test_de_integral_ipfc_beats_a_hand_tuned_integral(integral):
    k, hand = hand_tuned_integral(integral)
    r = differential_evolution(integral, integral.lower, integral.upper,
                               DESettings(generations=10), seed=1, names=integral.names)
    assert r.objective < hand, (r.objective, hand, k)


@pytest.mark.slow
def test_paper_settings_fpid_ipfc(fpid, integral):
    """One run with exactly the paper's settings (NP = 50, 100 generations, F = 0.5,
    CR = 0.98): 5050 evaluations, below the paper's gains."""
    ref = float(fpid(paper_fpid_vector(fpid)[None, :])[0])
    r = differential_evolution(fpid, fpid.lower, fpid.upper, DESettings(), seed=0)
    assert r.evaluations == 5050 and r.objective <= ref
    _, hand = hand_tuned_integral(integral)
    r = differential_evolution(integral, integral.lower, integral.upper, DESettings(), seed=0)
    assert r.objective < hand


def _agclab_exe() -> list[str]:
    """The command line a user runs: ``python -m agclab``, the same ``agclab.cli:main`` as
    the console script (checked; no skip, so a renamed entry point fails here)."""
    meta = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert meta["project"]["scripts"]["agclab"] == "agclab.cli:main"
    exe = [sys.executable, "-m", "agclab"]
    help_ = subprocess.run([*exe, "--help"], capture_output=True, text=True)
    assert help_.returncode == 0 and "tune" in help_.stdout and "simulate" in help_.stdout, help_
    return exe


def test_tune_best_resimulates_to_the_same_objective(tmp_path, integral):
    """The best gains of ``agclab tune`` fed to ``agclab simulate --params-file`` give the
    objective that tune reported."""
    from agclab.cli import main

    out = tmp_path / "study"
    rc = main(["tune", "--study", "seed-paper", "--controller", "i", "--ipfc", "--runs", "2",
               "--pop", "10", "--generations", "3", "--workers", "1", "--out", str(out)])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    best = json.loads((out / "best.json").read_text())
    reported = summary["best"]["objective"]
    # in-process: the problem evaluates the named vector to the same value
    assert float(integral(integral.vector(best)[None, :])[0]) == reported
    exe = _agclab_exe()
    p = subprocess.run([*exe, "simulate", "--study", "seed-paper", "--controller", "i", "--ipfc",
                        "--params-file", str(out / "best.json"), "--json"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["stable"] is True
    assert d["objectives"]["itae"] == pytest.approx(reported, rel=1e-9)
