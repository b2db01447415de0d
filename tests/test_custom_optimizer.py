"""A user's own optimiser, used from outside the package as a user would
(``examples/custom_optimizer.py``, imported from its file, and run as a script).

Checks: the optimiser plugs into run_study through the public protocol only; its study
folder records its family and settings and can be read back and resumed (the family is
registered by importing the module); worker processes (spawned: they import the module
by name) give the same records as this process, to the bit; the script runs end to end.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

from agclab import PI, load_builtin
from agclab.tuning import build_problem, run_study
from agclab.tuning.study import load_study

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "custom_optimizer.py"


@pytest.fixture(scope="module")
def example():
    # as a user would: the examples folder on sys.path, the module imported by name
    sys.path.insert(0, str(EXAMPLE.parent))
    try:
        spec = importlib.util.spec_from_file_location("custom_optimizer", EXAMPLE)
        mod = importlib.util.module_from_spec(spec)
        sys.modules["custom_optimizer"] = mod
        spec.loader.exec_module(mod)
        yield mod
    finally:
        sys.path.remove(str(EXAMPLE.parent))


def strip(records):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in records]


def test_user_optimiser_runs_studies_like_de(example, tmp_path):
    problem = build_problem(load_builtin("seed-paper"), PI, facts=True, horizon=5.0)
    s = example.OnePlusLambdaSettings(pop_size=20, max_evaluations=330)
    a = run_study(problem, settings=s, runs=3, seed=1, workers=1, out=tmp_path / "a")
    assert all(r.evaluations <= 330 for r in a.runs) and a.summary.n_finite >= 1
    head = json.loads((tmp_path / "a" / "study.json").read_text())
    assert head["optimizer"] == "one-plus-lambda-es" and head["settings"]["sigma0"] == 0.2
    back = load_study(tmp_path / "a")
    assert back.settings == s and strip(back.records()) == strip(a.records())
    # spawned worker processes import the module by name and give the same records
    b = run_study(problem, settings=s, runs=3, seed=1, workers=2, out=tmp_path / "b")
    assert strip(b.records()) == strip(a.records())
    # resume with one more run keeps the three
    c = run_study(problem, settings=s, runs=4, seed=1, workers=1, out=tmp_path / "a", resume=True)
    assert c.resumed == 3 and strip(c.records()[:3]) == strip(a.records())


def test_example_script_runs(tmp_path):
    out = tmp_path / "es"
    p = subprocess.run([sys.executable, str(EXAMPLE), "--runs", "2", "--horizon", "5", "--max-evaluations", "200",
                        "--pop", "20", "--workers", "1", "--out", str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "one-plus-lambda-es: 2 runs" in p.stdout
    assert json.loads((out / "best.json").read_text())
