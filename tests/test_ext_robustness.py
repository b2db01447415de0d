"""Robustness studies: plant mapping, batched Monte Carlo, CLI, robust tuning end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

import agclab as ag
from agclab.builtin import paper_gains
from agclab.robustness import (PARAMETERS, monte_carlo, one_at_a_time, parameter_groups, robust_plants,
                               robustness_study)

LOAD = ag.paper_load(ag.LoadKind.STEP)


@pytest.fixture(scope="module")
def fpid():
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.FPID, facts=True)
    return cs, cs.layout.vector(paper_gains("fpid", True))


@pytest.fixture(scope="module")
def pi():
    return ag.compile_system(ag.load_builtin("seed-paper"), ag.PI, facts=False)


def _modified(system, area_fn=None, unit_fn=None, line_fn=None):
    """The seed system with parameters changed by rebuilding the model objects."""
    areas = []
    for a in system.areas:
        units = tuple(ag.Unit(kind=u.kind, params=unit_fn(dict(u.params)) if unit_fn else u.params,
                              participation=u.participation) for u in a.units)
        kw = dict(name=a.name, Kp=a.Kp, Tp=a.Tp, B=a.B, Pr=a.Pr, units=units, delay=a.delay)
        if area_fn:
            kw = area_fn(kw)
        areas.append(ag.Area(**kw))
    lines = tuple(ag.TieLine(l.a, l.b, line_fn(l.T) if line_fn else l.T) for l in system.lines)
    return system.replace(areas=tuple(areas), lines=lines)


def test_parameter_groups(fpid):
    cs, _ = fpid
    g = parameter_groups(cs)
    assert list(g) == list(PARAMETERS)
    assert g["Tg"] == ["area1.unit1.Tg", "area2.unit1.Tg", "area3.unit1.Tg"]
    assert g["Kp"] == ["area1.Kp", "area2.Kp", "area3.Kp"]
    assert g["T"] == ["line12.T", "line23.T", "line13.T"]
    assert parameter_groups(cs, ["area2.unit1.R"]) == {"area2.unit1.R": ["area2.unit1.R"]}
    with pytest.raises(ag.ParameterError):
        parameter_groups(cs, ["area9.Kp"])
    with pytest.raises(ag.ParameterError):
        parameter_groups(cs, ["Zz"])


def test_one_at_a_time_is_the_changed_plant(fpid):
    """A +25 % Tg / -25 % Kp / +50 % T case equals the system rebuilt with those values."""
    cs, x = fpid
    oat = one_at_a_time(cs, x, LOAD, params=("Tg", "Kp", "T"), changes=(-0.25, 0.25, 0.5))
    assert oat[0]["param"] is None
    ref = ag.simulate_population(cs, x, LOAD).objectives[0]
    assert np.array_equal(oat[0]["objectives"], ref)
    s = cs.system
    cases = {("Tg", 0.25): _modified(s, unit_fn=lambda p: {**p, "Tg": p["Tg"] * 1.25}),
             ("Kp", -0.25): _modified(s, area_fn=lambda kw: {**kw, "Kp": kw["Kp"] * 0.75}),
             ("T", 0.5): _modified(s, line_fn=lambda t: t * 1.5)}
    for (p, ch), sysm in cases.items():
        c = next(c for c in oat if c["param"] == p and c["change"] == ch)
        cs2 = ag.compile_system(sysm, ag.FPID, facts=True)
        J = ag.simulate_population(cs2, x, LOAD).objectives[0]
        assert np.allclose(c["objectives"], J, rtol=1e-12, atol=0), (p, ch)


def test_monte_carlo_batched_equals_one_by_one(fpid):
    cs, x = fpid
    names, values, res = monte_carlo(cs, x, LOAD, n=40, spread=0.3, seed=3)
    assert values.shape == (40, len(names)) and res.objectives.shape == (40, 7)
    nominal = np.array([cs.plant_defaults[m] for m in names])
    assert np.all(np.abs(values / nominal - 1) <= 0.3)
    for k in (0, 17, 39):
        one = ag.simulate_population(cs, x, LOAD, plant={m: values[k, j] for j, m in enumerate(names)})
        assert np.array_equal(one.status, res.status[k:k + 1])
        if one.stable[0]:
            assert np.allclose(one.objectives[0], res.objectives[k], rtol=1e-12)
    # same seed, same plants
    assert np.array_equal(monte_carlo(cs, x, LOAD, n=40, spread=0.3, seed=3)[1], values)


def test_study_worst_case_and_json(fpid, tmp_path):
    cs, x = fpid
    r = robustness_study(cs, x, LOAD, params=("Tg", "B"), changes=(-0.25, 0.25), samples=64,
                         metric_samples=16)
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert d["nominal"] == pytest.approx(0.67027891, abs=5e-9)
    assert len(d["one_at_a_time"]) == 5
    # B - 25 % destabilises the paper's FPID + IPFC: that is the worst case
    b = next(c for c in d["one_at_a_time"] if c["param"] == "B" and c["change"] == -0.25)
    assert b["stable"] is False and b["objective"] is None
    assert d["worst"]["stable"] is False and d["worst"]["param"] == "B"
    assert d["monte_carlo"]["samples"] == 64
    assert r.mc_metrics["settling_time"].shape == (16, len(r.metric_signals))
    m = d["one_at_a_time"][0]["metrics"]["df1"]
    tr = ag.simulate_trajectories(cs, x, LOAD, stride=10)
    from agclab.metrics import trajectory_metrics

    ref = trajectory_metrics(tr, 0)["df1"]
    assert m["undershoot"] == pytest.approx(ref.undershoot, rel=1e-9)
    assert m["settling_time"] == pytest.approx(ref.settling_time, rel=1e-9)
    from agclab.plot_robustness import robustness_plot

    robustness_plot(r, tmp_path / "r.png")
    assert (tmp_path / "r.png").stat().st_size > 1000


def test_cli(tmp_path, capsys):
    from agclab.cli.robustness import add_robustness_parser, cmd_robustness
    import argparse

    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers()
    add_robustness_parser(sub)
    args = ap.parse_args(["robustness", "--controller", "fpid", "--ipfc", "--samples", "32",
                          "--metric-samples", "8", "--vary", "Tt,R", "--changes=-50,50",
                          "--json", "--out", str(tmp_path)])
    assert cmd_robustness(args) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["system"] == "seed-paper" and doc["monte_carlo"]["samples"] == 32
    assert [(c["param"], c["change"]) for c in doc["one_at_a_time"]] == [
        (None, 0.0), ("Tt", -0.5), ("Tt", 0.5), ("R", -0.5), ("R", 0.5)]
    assert (tmp_path / "robustness.json").exists() and (tmp_path / "robustness.png").exists()
    bad = ap.parse_args(["robustness", "--controller", "fpid", "--changes=-150"])
    with pytest.raises(ag.AgclabError, match="changes"):
        cmd_robustness(bad)


def test_robust_tuning_end_to_end(pi):
    """DE on the worst case over a plant set: its value is the max over those plants."""
    from agclab.tuning import DESettings, differential_evolution
    from agclab.tuning.problem import Aggregate, TuningProblem

    plants = robust_plants(pi, ("Tg", "Tp"), (-0.25, 0.25))
    assert len(plants) == 5 and plants[0] == {}
    prob = TuningProblem(pi, LOAD, plants=plants, aggregate=Aggregate.WORST, horizon=20.0)
    prob_nom = TuningProblem(pi, LOAD, horizon=20.0)
    st = DESettings(pop_size=12, generations=4)
    run = differential_evolution(prob, prob.lower, prob.upper, st, seed=1)
    x = prob.full(np.array(run.x))[0]
    oat = one_at_a_time(pi, x, LOAD, params=("Tg", "Tp"), changes=(-0.25, 0.25), horizon=20.0)
    # the tuning objective is the simulated ITAE, +inf only where the simulation diverged
    # (a plant on which the loop grows without diverging keeps its finite ITAE there; its
    # verdict, c["stable"], is what the robustness report uses)
    J = [c["objectives"][0] for c in oat]
    assert run.objective == pytest.approx(max(J), rel=1e-12)
    mean = TuningProblem(pi, LOAD, plants=plants, aggregate=Aggregate.MEAN, horizon=20.0)
    assert mean(np.array(run.x)[None])[0] == pytest.approx(np.mean(J), rel=1e-12)
    # the robust optimum's worst case is no worse than the nominal problem's value there
    assert prob_nom(np.array(run.x)[None])[0] <= run.objective
