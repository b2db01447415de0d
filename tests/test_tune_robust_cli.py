"""``agclab tune --robust``: robust tuning from the command line, end to end.

What is checked: the plant set written to ``study.json`` is the nominal plant plus each
named parameter at -/+ the change in every area (so 1 + 2 x 2 plants here), the best
objective ``tune`` reports equals the worst case over those plants recomputed here with
the simulator one plant at a time (exactly: the same kernel, the same candidates), and a
bad parameter name is a one-line user error with exit status 2.
"""

from __future__ import annotations

import json

import numpy as np

import agclab as ag
from agclab.cli import main
from agclab.robustness import robust_plants


def test_robust_tune_reports_the_worst_case(tmp_path, capsys):
    out = tmp_path / "rob"
    code = main(["tune", "--study", "seed-paper", "--controller", "i", "--ipfc", "--runs", "1",
                 "--pop", "8", "--generations", "3", "--robust", "B,Tg", "--robust-change", "20",
                 "--out", str(out), "--json"])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    study = json.loads((out / "study.json").read_text())
    plants = study["problem"]["plants"] if "problem" in study else study["plants"]
    assert len(plants) == 5
    assert (study.get("problem", study))["aggregate"] == "worst"
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.I, facts=True)
    expected = robust_plants(cs, ("B", "Tg"), (-0.2, 0.2))
    assert [dict(p) for p in plants] == [dict(p) for p in expected]
    x = cs.layout.vector(doc["best"]["params"])
    load = ag.paper_load(ag.LoadKind.STEP)
    vals = []
    for p in expected:
        r = ag.simulate_population(cs, x[None], load, plant={k: np.array([v]) for k, v in p.items()} or None)
        vals.append(r.objectives[0, 0] if r.stable[0] else np.inf)
    assert doc["best"]["objective"] == max(vals)


def test_robust_bad_name_is_a_user_error(capsys):
    assert main(["tune", "--study", "seed-paper", "--controller", "i", "--robust", "Tx", "--runs", "1"]) == 2
    err = capsys.readouterr().err
    assert "--robust" in err and "Tx" in err and len(err.strip().splitlines()) == 1
