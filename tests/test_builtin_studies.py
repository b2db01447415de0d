"""The built-in studies (issue 10 item 6): ``agclab studies``, ``two-area-nonreheat`` and
``seed-paper-res``.

What is checked:

* ``agclab studies`` lists every name ``--study`` accepts, each with its one-line
  description (text and ``--json``);
* ``two-area-nonreheat`` holds the benchmark's numbers (Tg = 0.08 s, Tt = 0.3 s,
  Kp = 120 Hz/pu, Tp = 20 s, R = 2.4 Hz/pu, B = 0.425 pu/Hz, 2 pi T12 = 0.545 pu to
  1e-9, a12 = -1) and its disturbance is the 0.1 pu step in area 1;
* its classical steady states, closed forms: without secondary control both areas settle
  at df = -dPL / (beta1 + beta2) = -0.1 / 0.85 Hz and the tie-line carries
  beta2 df = -0.05 pu (beta = 1/R + 1/Kp = 0.425 pu/Hz); with PI control both return to
  zero.  Measured at t = 300 s: at most 2.8e-16 off without control, 2.8e-15 with PI; the
  bound is 1e-14 (3.6x: a stable linear loop settled to rounding);
* ``seed-paper-res`` is the seed plant plus an RFB per area (K, T tuned after the IPFCs,
  0.05 pu limit) and wind (area 1) and PV (area 2) at 10 % penetration, and simulates
  from the command line with the paper's FPID + IPFC gains.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import agclab as ag
from agclab.builtin import BUILTIN_STUDIES, paper_gains, study_info
from agclab.components.registry import spec_of
from agclab.cli import main


def test_studies_lists_every_builtin(capsys):
    assert main(["studies"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [ln.split()[0] for ln in out] == list(BUILTIN_STUDIES)
    for ln in out:
        assert len(ln.split(None, 1)[1]) > 20  # a description, not just a name
    assert main(["studies", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [s["name"] for s in d["studies"]] == list(BUILTIN_STUDIES)
    assert {s["name"]: s["areas"] for s in d["studies"]} == {"seed-paper": 3, "two-area-facts": 2,
                                                            "two-area-nonreheat": 2, "seed-paper-res": 3}
    assert all(s["description"] for s in study_info())
    for name in BUILTIN_STUDIES:
        assert ag.load_builtin(name).name == name


def test_two_area_nonreheat_holds_the_benchmark_numbers():
    s = ag.load_builtin("two-area-nonreheat")
    assert s.n_areas == 2 and len(s.lines) == 1 and not s.facts and not s.storage and not s.sources
    for a in s.areas:
        assert (a.Kp, a.Tp, a.B) == (120.0, 20.0, 0.425)
        (u,) = a.units
        assert u.kind is ag.NonReheat and u.params == {"Tg": 0.08, "Tt": 0.3, "R": 2.4}
    assert 2 * math.pi * s.lines[0].T == pytest.approx(0.545, abs=1e-9)
    assert -s.areas[0].Pr / s.areas[1].Pr == -1.0
    assert s.step_load == (0.1, 0.0)


def test_two_area_nonreheat_classical_steady_states():
    s = ag.load_builtin("two-area-nonreheat")
    load = ag.step_load(s.step_load)
    beta = 1 / 2.4 + 1 / 120.0
    none = ag.compile_system(s, ag.NoControl, facts=False)
    tr = ag.simulate_trajectories(none, np.zeros((1, 0)), load, horizon=300.0, stride=100)
    assert tr.signal("df1")[-1] == pytest.approx(-0.1 / (2 * beta), abs=1e-14)
    assert tr.signal("df2")[-1] == pytest.approx(-0.1 / (2 * beta), abs=1e-14)
    assert tr.signal("P12")[-1] == pytest.approx(beta * (-0.1 / (2 * beta)), abs=1e-14)
    pi = ag.compile_system(s, ag.PI, facts=False)
    tr = ag.simulate_trajectories(pi, pi.layout.default[None, :], load, horizon=300.0, stride=100)
    for sig in ("df1", "df2", "P12"):
        assert abs(tr.signal(sig)[-1]) < 1e-14, sig


def test_two_area_nonreheat_from_the_command_line(capsys):
    rc = main(["simulate", "--study", "two-area-nonreheat", "--controller", "pi", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["stable"] and d["load"] == "step 0.1/0 pu at t = 0"
    assert list(d["params"]) == ["area1.KP", "area1.KI", "area2.KP", "area2.KI"]
    # the study's step is what --load step means for it (the paper's step is for three areas)
    rc = main(["simulate", "--study", "two-area-nonreheat", "--controller", "pi", "--load", "case1", "--json"])
    assert rc == 2 and "3 areas" in capsys.readouterr().err


def test_seed_paper_res_is_the_seed_plant_with_rfb_wind_and_pv(capsys):
    s = ag.load_builtin("seed-paper-res")
    seed = ag.load_builtin("seed-paper")
    assert s.areas == seed.areas and s.lines == seed.lines and s.facts == seed.facts
    assert [(d.name, spec_of(d.kind), d.area) for d in s.storage] == [("rfb1", "rfb", 0), ("rfb2", "rfb", 1),
                                                                     ("rfb3", "rfb", 2)]
    assert all(d.component().values() == {"K": 0.3, "T": 0.1, "Pmax": 0.05} for d in s.storage)
    assert [(d.name, spec_of(d.kind), d.area, d.component().values()["penetration"]) for d in s.sources] == [
        ("wind1", "wind", 0, 0.1), ("pv1", "pv", 1, 0.1)]
    cs = ag.compile_system(s, ag.FPID, facts=True)
    assert cs.layout.names[12:] == ("ipfc1.T", "ipfc1.ka", "ipfc1.kb", "ipfc2.T", "ipfc2.ka", "ipfc2.kb",
                                    "ipfc3.T", "ipfc3.ka", "ipfc3.kb", "rfb1.K", "rfb1.T", "rfb2.K", "rfb2.T",
                                    "rfb3.K", "rfb3.T")
    rc = main(["simulate", "--study", "seed-paper-res", "--controller", "fpid", "--ipfc", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["stable"] and d["storage"] == ["rfb1", "rfb2", "rfb3"] and d["sources"] == ["wind1", "pv1"]
    assert d["params"] == {**cs.layout.as_dict(cs.layout.default), **paper_gains("fpid", True)}


@pytest.mark.parametrize("step, text", [([0.1], "expected one step per area (2 numbers, pu)"),
                                        ("0.1", "expected one step per area"),
                                        ([0.1, "x"], "step_load[2] (area2): expected a number")])
def test_step_load_errors_name_the_field(step, text):
    from agclab.config import system_from_dict
    from agclab.errors import ConfigError

    with pytest.raises(ConfigError, match="step_load") as e:
        system_from_dict({"areas": [{}, {}], "lines": [{"from": 1, "to": 2}], "step_load": step})
    assert text in str(e.value)
