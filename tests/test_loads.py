"""agclab.loads against the paper's load scenarios as spec section 7 states them.

What is compared
----------------
The scenarios are written here from ``shared/spec/seed-study.md`` section 7, not from
agclab's code:

* step: 0.1 / 0.01 / 0.2 pu in areas 1 / 2 / 3 at t = 0;
* random: a piecewise-constant load in [-0.2, 0.2] pu in every area, levels held 5 s
  and redrawn uniformly, over 50 s;
* case 1: area 1 random in [0.1, 0.4] pu, areas 2 and 3 held at 0.1 pu; case 2: area 2
  in [0.1, 0.6]; case 3: area 3 in [0.4, 0.9];
* seeded, so repeatable; the level duration is a parameter.

The spec does not fix the random generator.  agclab documents its draws
(``numpy.random.default_rng(seed)``, area by area, one level per hold); ``spec_random``
rebuilds a pattern from that contract, and the tests check agclab's scenarios equal it
exactly, besides the properties the spec states (ranges, hold times, held areas, zero
slopes), which hold whatever the generator.  The reference tests
(``test_reference_solve_ivp.py``, ``test_reference_control.py``) drive both sides with
the loads built here.

Interpretation to note: "applied to all areas" is read, as agclab does, as every area
carrying its own random pattern in the range (not one pattern shared by the three).

No tolerances: loads are compared exactly (the values are the same floating-point draws).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import agclab as ag
from agclab.errors import LoadError, OptionError

#: spec section 7
STEP = (0.1, 0.01, 0.2)
HORIZON = 50.0
HOLD = 5.0
RANDOM_RANGE = (-0.2, 0.2)
#: case: (random area, low, high); the other areas are held at 0.1 pu
CASES = {"case1": (0, 0.1, 0.4), "case2": (1, 0.1, 0.6), "case3": (2, 0.4, 0.9)}
HELD = 0.1


def spec_step() -> tuple[np.ndarray, np.ndarray]:
    """(times, values) of the paper's step: one segment from t = 0."""
    return np.array([0.0]), np.array([STEP])


def spec_random(seed: int, kind: str = "random", hold: float = HOLD,
                horizon: float = HORIZON) -> tuple[np.ndarray, np.ndarray]:
    """(times, values) of a random scenario: levels held ``hold`` s from t = 0 up to the
    horizon, drawn uniformly by default_rng(seed) area by area (agclab's documented draw)."""
    n = math.ceil(horizon / hold - 1e-9)
    times = hold * np.arange(n)
    rng = np.random.default_rng(seed)
    if kind == "random":
        values = np.column_stack([rng.uniform(*RANDOM_RANGE, size=n) for _ in range(3)])
    else:
        area, lo, hi = CASES[kind]
        values = np.full((n, 3), HELD)
        values[:, area] = rng.uniform(lo, hi, size=n)
    return times, values


def spec_scenario(kind: str, seed: int = 0) -> ag.LoadScenario:
    """The scenario as an agclab LoadScenario (the container the simulator takes)."""
    t, v = spec_step() if kind == "step" else spec_random(seed, kind)
    return ag.LoadScenario(t, v, np.zeros_like(v), label=f"spec {kind} (seed {seed})")


# ------------------------------------------------------------------ the paper's scenarios
def test_step_is_the_papers():
    load = ag.paper_load(ag.LoadKind.STEP)
    t, v = spec_step()
    np.testing.assert_array_equal(load.times, t)
    np.testing.assert_array_equal(load.values, v)
    assert np.all(load.slopes == 0.0)
    np.testing.assert_array_equal(load(0.0), STEP)
    np.testing.assert_array_equal(load(49.99), STEP)
    np.testing.assert_array_equal(load(-1e-9), 0.0)       # nothing before t = 0
    assert ag.loads.PAPER_STEP == STEP


@pytest.mark.parametrize("seed", [0, 1, 2, 12345])
@pytest.mark.parametrize("kind", ["random", "case1", "case2", "case3"])
def test_random_scenarios_follow_the_spec(kind, seed):
    load = ag.paper_load(ag.LoadKind(kind), seed=seed)
    t, v = spec_random(seed, kind)
    np.testing.assert_array_equal(load.times, t)
    np.testing.assert_array_equal(load.values, v)
    assert np.all(load.slopes == 0.0)
    # the properties of section 7 themselves
    assert load.times[0] == 0.0 and np.all(np.diff(load.times) == HOLD)
    assert load.times[-1] < HORIZON <= load.times[-1] + HOLD      # levels cover the horizon
    if kind == "random":
        lo, hi = RANDOM_RANGE
        assert np.all((load.values >= lo) & (load.values <= hi))
        assert load.values.min() < 0.0 < load.values.max()        # it does go both ways
        assert np.all(np.ptp(load.values, axis=0) > 0.1)           # every area is random
    else:
        area, lo, hi = CASES[kind]
        others = [i for i in range(3) if i != area]
        assert np.all(load.values[:, others] == HELD)
        assert np.all((load.values[:, area] >= lo) & (load.values[:, area] <= hi))
        assert np.ptp(load.values[:, area]) > 0.25 * (hi - lo)
    # piecewise constant: held through each 5 s level, jumping at the redraws
    mid = load(load.times + 0.5 * HOLD)
    np.testing.assert_array_equal(mid, load.values)
    np.testing.assert_array_equal(load(load.times[1:] - 1e-9), load.values[:-1])


def test_seeded_random_loads_repeat_and_differ():
    for kind in (ag.LoadKind.RANDOM, ag.LoadKind.CASE1, ag.LoadKind.CASE2, ag.LoadKind.CASE3):
        a, b = ag.paper_load(kind, seed=4), ag.paper_load(kind, seed=4)
        np.testing.assert_array_equal(a.values, b.values)
        assert not np.array_equal(a.values, ag.paper_load(kind, seed=5).values)
    assert ag.paper_load(ag.LoadKind.RANDOM).values.tolist() == spec_random(0)[1].tolist()   # seed 0


@pytest.mark.parametrize("kind", ["random", "case2"])
@pytest.mark.parametrize("hold,horizon", [(2.0, 50.0), (1.0, 10.0), (3.0, 10.0), (7.5, 30.0)])
def test_level_duration_is_a_parameter(kind, hold, horizon):
    load = ag.paper_load(ag.LoadKind(kind), seed=3, hold=hold, horizon=horizon)
    t, v = spec_random(3, kind, hold=hold, horizon=horizon)
    np.testing.assert_array_equal(load.times, t)
    np.testing.assert_array_equal(load.values, v)
    assert load.times[-1] < horizon <= load.times[-1] + hold


def test_scenario_labels():
    """The labels a user sees (simulate --json "load", the report's captions)."""
    assert ag.paper_load(ag.LoadKind.STEP).label == "step 0.1/0.01/0.2 pu at t = 0"
    assert ag.paper_load(ag.LoadKind.RANDOM, seed=4).label == "random [-0.2, 0.2] pu, all areas (seed 4)"
    assert ag.paper_load(ag.LoadKind.CASE1, seed=2).label == \
        "case1: area 1 random [0.1, 0.4] pu, others 0.1 pu (seed 2)"
    assert ag.paper_load(ag.LoadKind.CASE3).label == "case3: area 3 random [0.4, 0.9] pu, others 0.1 pu (seed 0)"
    assert ag.random_load(2, seed=7, low=0.0, high=1.0).label == "random (seed 7)"
    assert ag.random_load(2, seed=7, low=0.0, high=1.0, label="mine").label == "mine"
    assert ag.step_load([0.1, 0.2], label="x").label == "x"


def test_paper_scenarios_are_for_three_areas():
    with pytest.raises(LoadError, match="3 areas; this system has 2"):
        ag.paper_load(ag.LoadKind.STEP, n_areas=2)
    with pytest.raises(LoadError, match="case1 is for 3 areas; this system has 4"):
        ag.paper_load(ag.LoadKind.CASE1, n_areas=4)
    four = ag.paper_load(ag.LoadKind.RANDOM, n_areas=4, seed=1)     # random works for any n
    assert four.n_areas == 4 and np.all(np.abs(four.values) <= 0.2)


def test_load_kind_parse():
    assert ag.LoadKind.parse(" Case2 ") is ag.LoadKind.CASE2
    with pytest.raises(OptionError, match=r"unknown load scenario 'steps'; allowed: step, random, "
                                          r"case1, case2, case3"):
        ag.LoadKind.parse("steps")


# ------------------------------------------------------------------ building blocks
def test_step_load_onsets_and_shapes():
    load = ag.step_load([0.1, -0.2, 0.3], onsets=[0.0, 2.0, 2.0])
    np.testing.assert_array_equal(load.times, [0.0, 2.0])
    np.testing.assert_array_equal(load.values, [[0.1, 0.0, 0.0], [0.1, -0.2, 0.3]])
    np.testing.assert_array_equal(load(1.99), [0.1, 0.0, 0.0])
    np.testing.assert_array_equal(load(2.0), [0.1, -0.2, 0.3])     # right-continuous
    late = ag.step_load([0.5], onsets=[3.0])
    np.testing.assert_array_equal(late.times, [0.0, 3.0])
    np.testing.assert_array_equal(late(np.array([0.0, 2.9, 3.0])), [[0.0], [0.0], [0.5]])
    assert ag.step_load([0.1, 0.2]).label == "step 0.1/0.2 pu"
    # a column of amplitudes or onsets (numpy (n, 1)) is the same load
    col = ag.step_load(np.array([[0.1], [-0.2], [0.3]]), onsets=np.array([[0.0], [2.0], [2.0]]))
    np.testing.assert_array_equal(col.values, load.values)
    np.testing.assert_array_equal(col.times, load.times)
    with pytest.raises(LoadError, match="^step load: 2 amplitudes but 1 onset times$"):
        ag.step_load([0.1, 0.2], onsets=[0.0])
    msg = "^step load: amplitudes must be finite and onset times finite and >= 0$"
    for amp, on in (([math.nan], None), ([math.inf], [0.0]), ([0.1], [math.nan]), ([0.1], [-1.0])):
        with pytest.raises(LoadError, match=msg):
            ag.step_load(amp, onsets=on)


def test_random_load_defaults():
    """random_load's defaults: 50 s in levels of 5 s, the areas not drawn held at 0."""
    load = ag.random_load(3, seed=2, low=0.1, high=0.2, random_areas=[1])
    np.testing.assert_array_equal(load.times, np.arange(10) * 5.0)
    assert np.all(load.values[:, [0, 2]] == 0.0)
    np.testing.assert_array_equal(load.values[:, 1], np.random.default_rng(2).uniform(0.1, 0.2, 10))
    short = ag.random_load(1, seed=0, low=0, high=1, horizon=0.5)           # less than one hold
    assert short.times.tolist() == [0.0]


def test_random_load_arguments():
    load = ag.random_load(2, seed=9, low=[0.0, 1.0], high=[0.5, 1.0], horizon=9.0, hold=3.0)
    np.testing.assert_array_equal(load.times, [0.0, 3.0, 6.0])
    rng = np.random.default_rng(9)
    np.testing.assert_array_equal(load.values[:, 0], rng.uniform(0.0, 0.5, 3))
    np.testing.assert_array_equal(load.values[:, 1], rng.uniform(1.0, 1.0, 3))     # low == high
    base = ag.random_load(3, seed=1, low=0.0, high=1.0, random_areas=[2], base=[0.3, 0.4, 0.0])
    assert np.all(base.values[:, 0] == 0.3) and np.all(base.values[:, 1] == 0.4)
    # a horizon that is not a whole number of holds still gets its last, partial level
    assert ag.random_load(1, seed=0, low=0, high=1, horizon=10.5, hold=5.0).times.tolist() == [0.0, 5.0, 10.0]
    assert ag.random_load(1, seed=0, low=0, high=1, horizon=10.0, hold=5.0).times.tolist() == [0.0, 5.0]
    for kw, msg in ((dict(hold=0.0), "hold must be a positive number of seconds, got 0.0"),
                    (dict(hold=math.inf), "hold must be a positive number of seconds, got inf"),
                    (dict(horizon=-1.0), "horizon must be positive, got -1.0"),
                    (dict(horizon=0.0), "horizon must be positive, got 0.0"),
                    (dict(horizon=math.nan), "horizon must be positive, got nan"),
                    (dict(low=1.0, high=0.0), "high must be >= low"),
                    (dict(random_areas=[3]), r"area index 3 out of range 0..2"),
                    (dict(random_areas=[-1]), r"area index -1 out of range 0..2")):
        args = dict(n_areas=3, seed=0, low=0.0, high=1.0) | kw
        with pytest.raises(LoadError, match="^random load: " + msg + "$"):
            ag.random_load(**args)


def test_scenario_validation_and_evaluation():
    sc = ag.LoadScenario([0.0, 1.0], [[0.0, 1.0], [2.0, 3.0]], [[1.0, 0.0], [0.0, -1.0]])
    # PL_i(t) = values[s, i] + slopes[s, i] (t - times[s]) on the segment holding t
    np.testing.assert_allclose(sc(np.array([0.0, 0.5, 1.0, 3.0])),
                               [[0.0, 1.0], [0.5, 1.0], [2.0, 3.0], [2.0, 1.0]], rtol=0, atol=1e-15)
    assert sc(0.25).shape == (2,) and sc([0.25]).shape == (1, 2)
    assert sc.n_areas == 2 and sc.breakpoints().tolist() == [0.0, 1.0]
    with pytest.raises(ValueError):
        sc.times[0] = 5.0                                             # frozen arrays
    # integer input is stored as float arrays; a column of times is the same scenario
    ints = ag.LoadScenario(np.array([[0], [1]]), [[0, 1], [2, 3]], [[1, 0], [0, -1]])
    assert ints.times.dtype == ints.values.dtype == ints.slopes.dtype == np.float64
    assert ints.times.shape == (2,)
    np.testing.assert_array_equal(ints(np.array([0, 3])), sc(np.array([0.0, 3.0])))
    for t, v, m, msg in (([0.0], [[1.0]], [[0.0, 0.0]], r"load arrays disagree: times \(1,\), values \(1, 1\), "
                                                        r"slopes \(1, 2\)"),
                         ([0.0], [1.0], [0.0], r"load arrays disagree: times \(1,\), values \(1,\), slopes \(1,\)"),
                         ([0.0, 1.0], [[1.0]], [[0.0]], r"load arrays disagree"),
                         ([], np.zeros((0, 1)), np.zeros((0, 1)), "a load scenario needs at least one segment"),
                         ([0.0, math.nan], [[1.0], [1.0]], [[0.0], [0.0]], "load times and values must be finite"),
                         ([0.0], [[math.inf]], [[0.0]], "load times and values must be finite"),
                         ([0.0], [[1.0]], [[math.nan]], "load times and values must be finite"),
                         ([0.0, 0.0], [[1.0], [1.0]], [[0.0], [0.0]], "load segment times must be strictly increasing")):
        with pytest.raises(LoadError, match="^" + msg):
            ag.LoadScenario(t, v, m)


def test_load_csv_interpolates_and_holds(tmp_path):
    p = tmp_path / "loads.csv"
    # blank, whitespace-only and all-empty lines are skipped; Windows line ends are fine
    p.write_bytes(b"t,a1,a2\r\n1,0.0,0.2\r\n   \r\n3,0.1,0.0\r\n\r\n,,\r\n4,0.1,0.3\r\n")
    sc = ag.load_csv(p, 2)
    # zero before the first sample, linear between samples, held after the last
    np.testing.assert_allclose(sc(np.array([0.0, 0.99, 1.0, 2.0, 3.0, 3.5, 4.0, 9.0])),
                               [[0, 0], [0, 0], [0.0, 0.2], [0.05, 0.1], [0.1, 0.0], [0.1, 0.15],
                                [0.1, 0.3], [0.1, 0.3]], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(sc.times, [0.0, 1.0, 3.0, 4.0])
    assert sc.label == "CSV loads.csv"
    at0 = tmp_path / "at0.csv"
    at0.write_text("t,a\n0,0.5\n2,0.5\n")
    assert ag.load_csv(at0, 1).times.tolist() == [0.0, 2.0]          # no extra zero segment


@pytest.mark.parametrize("text,n,msg", [
    ("t,a\n", 1, "a load CSV needs a header row and at least one data row"),
    ("t,a,b\n0,1\n", 1, "header has 3 columns; expected time plus one column per area (2 columns)"),
    ("t,a\n0,1\n1,2,3\n", 1, "line 3 has 3 columns, expected 2"),
    ("t,a\n0,x\n", 1, "line 2: not a number"),
    ("t,a\n0,nan\n", 1, "line 2: values must be finite"),
    ("t,a\n1,0\n1,0\n1,0\n", 1, "times must be >= 0 and increasing; a time may appear twice, for a step"),
    ("t,a\n2,0\n1,0\n", 1, "times must be >= 0 and increasing"),
    ("t,a\n-1,0\n", 1, "times must be >= 0"),
])
def test_load_csv_errors(tmp_path, text, n, msg):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(LoadError, match="^" + str(p).replace(".", r"\.") + ": "
                       + msg.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")):
        ag.load_csv(p, n)


def test_load_csv_unreadable(tmp_path):
    with pytest.raises(LoadError, match=r"missing\.csv: cannot read load CSV \(No such file or directory\)$"):
        ag.load_csv(tmp_path / "missing.csv", 3)


@pytest.mark.parametrize("study, expected", [
    ("seed-paper", (0.1, 0.01, 0.2)),          # the paper's step (spec section 1)
    ("two-area-nonreheat", (0.1, 0.0)),        # its own step_load = [0.1, 0.0]
    ("two-area-facts", (0.1, 0.0)),            # no step_load, two areas: 0.1 pu in area 1 (docs/facts.md)
])
def test_the_step_of_each_study_is_the_same_on_the_cli_and_in_the_api(study, expected):
    """``--load step`` (the CLI's default) and ``build_problem``'s default load are the study's
    step: the values written in the study files and docs, not read back from the code.
    (two-area-facts was refused by the CLI: "the paper's step load is for 3 areas".)"""
    from agclab.cli.common import study_load
    from agclab.loads import LoadKind
    from agclab.tuning.problem import build_problem

    system = ag.load_builtin(study)
    cli = study_load(LoadKind.STEP, system)
    api = build_problem(system, ag.controller_spec("pi")).load
    for scenario in (cli, api):
        assert tuple(scenario(5.0)) == expected
        assert tuple(scenario(0.0)) == expected
    assert ag.loads.study_step(system.n_areas, system.step_load) == expected
