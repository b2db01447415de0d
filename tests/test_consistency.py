"""Issue 18 item 7, "the consistency a user expects": each bullet's contract.

* ``[[facts]]`` in a user's TOML left out of the run: one note on stderr; ``--facts`` is
  ``--ipfc`` in every command that takes it, ``--no-facts`` leaves the devices out quietly.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from agclab.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
SEED_TOML = ROOT / "src" / "agclab" / "data" / "seed-paper.toml"


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


# --------------------------------------------------------------------------- FACTS note, --facts


@pytest.fixture
def my_toml(tmp_path):
    p = tmp_path / "My-System.toml"
    shutil.copy(SEED_TOML, p)
    return p


def test_user_toml_with_facts_left_out_gets_one_note(capsys, my_toml):
    rc, out, err = run(capsys, "linear", "--config", my_toml, "--controller", "pi", "--json")
    assert rc == 0, err
    assert err == (f"agclab linear: note: {my_toml} declares FACTS devices ipfc1, ipfc2, ipfc3; they are left "
                   "out of this run (add --facts to include them, --no-facts to silence this note)\n")
    assert json.loads(out)["ipfc"] is False


@pytest.mark.parametrize("flag", ["--no-facts", "--facts", "--ipfc"])
def test_no_note_when_the_run_says_what_it_wants(capsys, my_toml, flag):
    rc, out, err = run(capsys, "linear", "--config", my_toml, "--controller", "pi", "--json", flag)
    assert rc == 0, err
    assert err == ""
    assert json.loads(out)["ipfc"] is (flag != "--no-facts")


def test_builtin_study_gets_no_note(capsys):
    rc, out, err = run(capsys, "linear", "--study", "seed-paper", "--controller", "pi", "--json")
    assert rc == 0 and err == ""


def test_facts_is_ipfc(capsys):
    a = run(capsys, "linear", "--study", "seed-paper", "--controller", "pi", "--json", "--ipfc")
    b = run(capsys, "linear", "--study", "seed-paper", "--controller", "pi", "--json", "--facts")
    assert a == b and a[0] == 0


@pytest.mark.parametrize("cmd", ["simulate", "tune", "benchmark-optimizers", "robustness", "linear"])
def test_every_command_with_ipfc_takes_facts_and_no_facts(cmd):
    parser = build_parser()
    base = [cmd, "--study", "seed-paper"] + (["--out", "x"] if cmd == "benchmark-optimizers" else [])
    assert parser.parse_args(base + ["--ipfc"]).ipfc is True
    assert parser.parse_args(base + ["--facts"]).ipfc is True
    assert parser.parse_args(base + ["--no-facts"]).ipfc is False
    assert parser.parse_args(base).ipfc is None
    with pytest.raises(SystemExit):
        parser.parse_args(base + ["--facts", "--no-facts"])


# --------------------------------------------------------------------------- compare: system vs controllers

SMALL_TUNE = ["--runs", "2", "--pop", "6", "--generations", "2", "--horizon", "5", "--workers", "1"]


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    """Three small studies: I and PI on seed-paper, PI on a plant with another Tg."""
    root = tmp_path_factory.mktemp("cmp")
    toml = root / "slow-governor.toml"
    toml.write_text(SEED_TOML.read_text().replace("Tg = 0.08", "Tg = 0.1", 1))
    assert toml.read_text() != SEED_TOML.read_text()
    out = {}
    for key, src, ctl in (("i", ["--study", "seed-paper"], "i"), ("pi", ["--study", "seed-paper"], "pi"),
                          ("pi-tg", ["--config", toml], "pi")):
        out[key] = root / key
        assert main(["tune", *map(str, src), "--controller", ctl, *SMALL_TUNE, "--json",
                     "--out", str(out[key])]) == 0
    return out


def test_compare_controllers_differ_is_information_not_a_system_difference(capsys, studies):
    capsys.readouterr()
    rc, out, err = run(capsys, "compare", studies["i"], studies["pi"], "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["warnings"] == []
    assert d["info"] == ["the controllers differ: i vs pi (what this comparison compares)"]
    rc, out, _ = run(capsys, "compare", studies["i"], studies["pi"])
    assert "info: the controllers differ: i vs pi" in out and "differ in system" not in out


def test_compare_says_system_differs_only_for_another_plant(capsys, studies):
    capsys.readouterr()
    rc, out, err = run(capsys, "compare", studies["pi"], studies["pi-tg"], "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert len(d["warnings"]) == 1 and d["warnings"][0].startswith("the studies differ in system (the plant")
    assert d["info"] == []
    # the same plant under another controller: no system difference (the old check said so)
    rc, out, _ = run(capsys, "compare", studies["i"], studies["pi-tg"], "--json")
    d = json.loads(out)
    assert [w for w in d["warnings"] if "system" in w] and d["info"]


def test_plant_hash_does_not_stop_a_resume_of_an_older_folder(capsys, studies, tmp_path):
    """A folder written before plant_sha256 existed still resumes (the key is implied by
    system_sha256)."""
    old = tmp_path / "old"
    shutil.copytree(studies["i"], old)
    head = json.loads((old / "study.json").read_text())
    del head["problem"]["plant_sha256"]
    (old / "study.json").write_text(json.dumps(head))
    capsys.readouterr()
    rc, out, err = run(capsys, "tune", "--study", "seed-paper", "--controller", "i", *SMALL_TUNE, "--json",
                       "--out", old, "--resume")
    assert rc == 0, err


# --------------------------------------------------------------------------- FOPID lam, mu

FOPID_WHY = ("the range where agclab's Oustaloup approximation of s^(1 - lam) is documented to hold, "
             "alpha = 1 - lam in [0, 1] (docs/catalogue.md)")


def _fopid_params(lam=1.0, mu=1.0):
    return ",".join(["0.5,0.5,0.1,%r,%r" % (lam, mu)] + ["0.5,0.5,0.1,1,1"] * 2)


@pytest.mark.parametrize("lam", [1.3, -0.2])
def test_fopid_lam_outside_its_range_is_refused_as_a_value(capsys, lam):
    rc, out, err = run(capsys, "linear", "--controller", "fopid", "--params", _fopid_params(lam=lam))
    assert rc == 2 and out == ""
    assert err == (f"agclab linear: error: --params: area1.lam = {lam:g} is outside its valid range [0, 1] "
                   f"(integral order lambda; {FOPID_WHY}); give a value in [0, 1]\n")


def test_fopid_mu_outside_its_range_is_refused_from_a_params_file(capsys, tmp_path):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"area2.mu": 1.5}))
    rc, out, err = run(capsys, "linear", "--controller", "fopid", "--params-file", f)
    assert rc == 2
    assert "area2.mu = 1.5 is outside its valid range [0, 1] (derivative order mu; the range where agclab's " \
           "Oustaloup approximation of s^(mu - 1) is documented to hold, alpha = mu - 1 in [-1, 0]" in err


def test_fopid_lam_outside_its_range_is_refused_in_toml(capsys, tmp_path):
    f = tmp_path / "fo.toml"
    f.write_text('name = "x"\n[[areas]]\nname = "a1"\nunit = "reheat"\n  [areas.controller]\n  kind = "fopid"\n'
                 '  lam = 1.3\n[[areas]]\nname = "a2"\nunit = "reheat"\n[[lines]]\nfrom = "a1"\nto = "a2"\n')
    rc, out, err = run(capsys, "linear", "--config", f)
    assert rc == 2
    assert err == (f"agclab linear: error: {f}: areas[1] (a1).controller.lam: must be <= 1, got 1.3; valid [0, 1]: "
                   f"{FOPID_WHY}\n")


def test_fopid_lam_bound_outside_its_range_is_refused(capsys, tmp_path):
    rc, out, err = run(capsys, "tune", "--study", "seed-paper", "--controller", "fopid", "--bounds",
                       "area*.lam=0.5:1.2", *SMALL_TUNE, "--out", tmp_path / "t")
    assert rc == 2
    assert err == ("agclab tune: error: --bounds 'area*.lam=0.5:1.2': area1.lam's upper bound 1.2 is outside its "
                   f"valid range [0, 1] (integral order lambda; {FOPID_WHY}); give bounds within [0, 1] "
                   "(default 0:1)\n")
    assert not (tmp_path / "t").exists()


def test_fopid_inside_its_range_still_runs(capsys):
    rc, out, err = run(capsys, "linear", "--controller", "fopid", "--params", _fopid_params(lam=0.0, mu=0.0), "--json")
    assert rc == 0, err


# --------------------------------------------------------------------------- load CSV: hold, MW warning

import warnings  # noqa: E402

import numpy as np  # noqa: E402

import agclab as ag  # noqa: E402
from agclab.errors import AgclabWarning  # noqa: E402
from agclab.loads import LoadInterpolation  # noqa: E402


def test_load_csv_hold_is_sample_and_hold(tmp_path):
    p = tmp_path / "scada.csv"
    p.write_text("t,PL1,PL2\n1,0.0,0.2\n3,0.1,0.0\n4,0.1,0.3\n")
    sc = ag.load_csv(p, 2, LoadInterpolation.HOLD)
    np.testing.assert_array_equal(sc(np.array([0.0, 1.0, 2.0, 2.999, 3.0, 3.5, 4.0, 9.0])),
                                  [[0, 0], [0, 0.2], [0, 0.2], [0, 0.2], [0.1, 0], [0.1, 0], [0.1, 0.3], [0.1, 0.3]])
    assert not sc.slopes.any()
    assert sc.label == "CSV scada.csv, sample-and-hold"


def test_load_csv_repeated_time_is_a_step(tmp_path):
    """linear with a time given twice: a ramp up to the first value, then a jump; hold of
    the same samples equals linear with every step written out."""
    p = tmp_path / "ramp-step.csv"
    p.write_text("t,a\n0,0\n2,0.2\n2,0.5\n4,0.5\n")
    sc = ag.load_csv(p, 1)
    np.testing.assert_allclose(sc(np.array([0.0, 1.0, 1.999, 2.0, 3.0, 5.0]))[:, 0],
                               [0, 0.1, 0.1999, 0.5, 0.5, 0.5], rtol=0, atol=1e-12)
    h = tmp_path / "h.csv"
    h.write_text("t,a\n0,0.1\n2,0.5\n3,0.2\n")
    s = tmp_path / "s.csv"
    s.write_text("t,a\n0,0.1\n2,0.1\n2,0.5\n3,0.5\n3,0.2\n")
    a, b = ag.load_csv(h, 1, LoadInterpolation.HOLD), ag.load_csv(s, 1)
    t = np.linspace(0, 5, 501)
    np.testing.assert_array_equal(a(t), b(t))


def test_load_csv_above_one_pu_warns_mw_vs_pu(tmp_path):
    p = tmp_path / "mw.csv"
    p.write_text("t,PL1,PL2,PL3\n0,150,0.01,0.2\n10,20,0,-300\n")
    with pytest.warns(AgclabWarning) as rec:
        ag.load_csv(p, 3)
    assert len(rec) == 1
    assert str(rec[0].message) == (
        f"{p}: 'PL1' reaches 150 at t = 0 s; 'PL3' reaches -300 at t = 10 s: above 1 pu of the area's capacity. "
        "Load values are pu of the area's rated capacity, not MW: divide MW by the area's capacity in MW")
    ok = tmp_path / "pu.csv"
    ok.write_text("t,PL1,PL2,PL3\n0,1.0,0.01,-1.0\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ag.load_csv(ok, 3)


def test_cli_load_csv_mode_and_mw_warning(capsys, tmp_path):
    h = tmp_path / "h.csv"
    h.write_text("t,PL1,PL2,PL3\n0,0.1,0.01,0.2\n0.5,0.05,0,0.1\n")
    s = tmp_path / "s.csv"
    s.write_text("t,PL1,PL2,PL3\n0,0.1,0.01,0.2\n0.5,0.1,0.01,0.2\n0.5,0.05,0,0.1\n")
    common = ["simulate", "--controller", "i", "--params", "0.3,0.4,0.5", "--horizon", "1", "--json"]
    rc, hold, err = run(capsys, *common, "--load-csv", h, "--load-csv-mode", "hold")
    assert rc == 0 and err == ""
    rc, lin, _ = run(capsys, *common, "--load-csv", h, "--load-csv-mode", "linear")
    rc, steps, _ = run(capsys, *common, "--load-csv", s)
    o = lambda text: json.loads(text)["objectives"]  # noqa: E731
    assert o(hold) == o(steps) != o(lin)
    rc, out, err = run(capsys, *common, "--load-csv-mode", "hold")
    assert rc == 2 and err.startswith("agclab simulate: error: --load-csv-mode hold: needs --load-csv FILE")
    mw = tmp_path / "mw.csv"
    mw.write_text("t,PL1,PL2,PL3\n0,100,1,20\n")
    rc, out, err = run(capsys, *common, "--load-csv", mw)
    assert rc == 0
    assert err.count("\n") == 1 and err.startswith(f"agclab simulate: warning: {mw}: 'PL1' reaches 100 at t = 0 s; "
                                                  "'PL3' reaches 20 at t = 0 s: above 1 pu")


# --------------------------------------------------------------------------- robustness varies every unit's parameters

HYDRO_GAS = ('name = "hg"\n[[areas]]\nname = "a1"\nunit = "hydro"\n[[areas]]\nname = "a2"\nunit = "gas"\n'
             '[[lines]]\nfrom = "a1"\nto = "a2"\n')


def test_robustness_default_varies_hydro_and_gas_parameters(tmp_path):
    from agclab.robustness import default_parameters, parameter_groups, robust_plants

    f = tmp_path / "hg.toml"
    f.write_text(HYDRO_GAS)
    cs = ag.compile_system(ag.load_system(f), ag.PI)
    every = default_parameters(cs)
    assert every == ("Tp", "Kp", "R", "B", "T", "T1", "TR", "T2", "Tw", "X", "Y", "b", "c", "Tf", "Tcr", "Tcd")
    groups = parameter_groups(cs)
    assert list(groups) == list(every)
    assert sorted(m for g in groups.values() for m in g) == sorted(cs.plant_defaults)  # every entry, each once
    assert groups["R"] == ["area1.unit1.R", "area2.unit1.R"] and groups["Tw"] == ["area1.unit1.Tw"]
    assert len(robust_plants(cs)) == 1 + 2 * len(every)


def test_robustness_default_on_the_seed_study_is_the_literature_set():
    from agclab.robustness import PARAMETERS, default_parameters

    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.PI)
    assert default_parameters(cs) == PARAMETERS
    res = ag.compile_system(ag.load_builtin("seed-paper-res"), ag.PI)
    assert default_parameters(res) == PARAMETERS  # the sources' K, T, penetration: only when named


def test_robustness_cli_says_what_it_varies(capsys):
    argv = ["robustness", "--controller", "pi", "--samples", "3", "--no-metrics", "--horizon", "5",
            "--changes=-25,25"]
    rc, out, err = run(capsys, *argv, "--json")
    assert rc == 0, err
    s = json.loads(out)["settings"]
    assert s["params"] == ["Tg", "Tt", "Tr", "Kr", "Tp", "Kp", "R", "B", "T"] and s["varied_entries"] == 27
    rc, out, err = run(capsys, *argv)
    assert rc == 0, err
    line = [ln for ln in out.splitlines() if ln.startswith("varies:")]
    assert line == ["varies: Tg, Tt, Tr, Kr, Tp, Kp, R, B, T (27 plant entries; every parameter of the areas, "
                    "the units present and the lines)"]
    rc, out, err = run(capsys, *argv, "--vary", "Tg,line12.T")
    assert "varies: Tg, line12.T (4 plant entries)" in out


# --------------------------------------------------------------------------- run times: own, compile apart

import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402


@dataclass(frozen=True)
class _Res:
    wall_s: float


def _steps(n_calls, rows):
    t0 = time.perf_counter()
    for _ in range(n_calls):
        yield np.zeros((rows, 1)), None
    return _Res(time.perf_counter() - t0)


def test_lockstep_runs_count_their_own_time():
    """Runs in one lockstep group: their wall_s sum to the group's time (not the group's
    time once per run), each in proportion to the candidates it asked for."""
    from agclab.tuning.lockstep import run_lockstep

    def problem(X, thresholds=None):
        time.sleep(0.002 * X.shape[0])
        return np.zeros(X.shape[0])

    t0 = time.perf_counter()
    res = run_lockstep(problem, [_steps(5, 10), _steps(5, 30)], use_thresholds=False)
    total = time.perf_counter() - t0
    a, b = res[0].wall_s, res[1].wall_s
    assert a + b == pytest.approx(total, rel=0.1)
    assert b / a == pytest.approx(3.0, rel=0.2)


def test_compile_time_is_not_a_run_s_time(monkeypatch):
    """The kernels are compiled (here: a stand-in that takes 0.6 s) before the first run,
    counted in compile_s and in no run's wall_s."""
    from agclab.tuning import study as st
    from agclab.tuning.de import DESettings
    from agclab.tuning.problem import build_problem
    from agclab.tuning.result import Optimizer

    warm = st._warm_up

    def slow_warm_up(problem):
        time.sleep(0.6)
        warm(problem)

    monkeypatch.setattr(st, "_warm_up", slow_warm_up)
    problem = build_problem(ag.load_builtin("seed-paper"), ag.I, horizon=5.0)
    r = st.run_study(problem, Optimizer.DE, DESettings(pop_size=6, generations=2), runs=2, seed=1, workers=1)
    assert r.compile_s >= 0.6
    assert all(run.wall_s < 0.6 for run in r.runs)
    assert r.to_dict()["compile_s"] == r.compile_s


def test_the_spec_ships_in_docs_and_in_the_package():
    from agclab.reproduce.report import spec_text

    docs = (ROOT / "docs" / "seed-study.md").read_text()
    assert spec_text() == docs
    assert "seed-study.md" in (ROOT / "mkdocs.yml").read_text()
    for k in range(1, 9):
        assert f'<a id="section-{k}"></a>\n\n## {k}. ' in docs
    shared = ROOT.parent / "shared" / "spec" / "seed-study.md"
    if shared.exists():  # the copy holds every line of the original (fences labelled, anchors added)
        body = [ln.replace("```text", "```") for ln in docs.splitlines()]
        assert all(ln in body for ln in shared.read_text().splitlines())


# --------------------------------------------------------------------------- components, agclab linear

from agclab.components import Controller, Param, ParamKind, State  # noqa: E402
from agclab.errors import ComponentError  # noqa: E402


def test_states_without_the_trailing_comma_says_so():
    with pytest.raises(ComponentError) as e:
        class OneState(Controller):  # noqa: F841
            KI = Param(0.3, "1/s", "integral gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
            states = (State("int", "integral of ACE", "pu s"))
    assert str(e.value) == (
        "component test_states_without_the_trailing_comma_says_so.<locals>.OneState: states = (State('int', ...)) "
        "is one State, not a tuple: parentheses alone do not make a tuple in Python; add a trailing comma, "
        "states = (State('int', ...),)")
    with pytest.raises(ComponentError, match=r"states = \('xg'\) is one string, not a tuple.*states = \('xg',\)"):
        class OneName(Controller):  # noqa: F841
            states = ("xg")


TRIG = '''
import numpy as np

from agclab.components import Controller, Param, ParamKind, State


class TrigI(Controller):
    """The I controller times sin^2 + cos^2 and sign(2 + tanh(ACE)): 1 to rounding."""

    KI = Param(0.3, unit="1/s", info="integral gain", kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
    states = (State("int", "integral of ACE", "pu s"),)

    def equations(self, p, x, u, dx, y):
        dx.int = u.ace
        one = (np.sin(x.int) ** 2 + np.cos(x.int) ** 2) * np.sign(2.0 + np.tanh(u.ace))
        y.uc = -(p.KI * x.int) * one


class Arctan(Controller):
    states = (State("int", "integral of ACE", "pu s"),)

    def equations(self, p, x, u, dx, y):
        dx.int = u.ace
        y.uc = -np.arctan(x.int)
'''


def test_numpy_tanh_sign_sin_cos_work_in_equations(tmp_path):
    from agclab.controllers import controller_spec

    f = tmp_path / "trig.py"
    f.write_text(TRIG)
    system = ag.load_builtin("seed-paper")
    cs = ag.compile_system(system, controller_spec(f"{f}:TrigI"), facts=False)
    ci = ag.compile_system(system, ag.I, facts=False)
    X = np.array([[0.3, 0.4, 0.5], [0.2, 0.2, 0.2]])
    load = ag.paper_load(ag.LoadKind.STEP)
    a = ag.simulate_population(cs, X, load, horizon=10.0).objectives
    b = ag.simulate_population(ci, X, load, horizon=10.0).objectives
    np.testing.assert_allclose(a, b, rtol=1e-12)
    from agclab.linear import linear_reasons

    assert linear_reasons(cs) and not linear_reasons(ci)  # tanh, sign: not a linear loop


def test_unsupported_function_lists_what_works(tmp_path):
    from agclab.kernel import system_graph
    from agclab.controllers import controller_spec

    f = tmp_path / "trig.py"
    f.write_text(TRIG)
    with pytest.raises(ComponentError) as e:  # when the equations are traced, before anything runs
        system_graph(ag.compile_system(ag.load_builtin("seed-paper"), controller_spec(f"{f}:Arctan"), facts=False))
    msg = str(e.value)
    assert "numpy.arctan is not supported in an equation" in msg
    for name in ("minimum", "maximum", "clip", "select", "absolute", "sqrt", "exp", "tanh", "sin", "cos", "sign"):
        assert name in msg


def test_docs_list_every_supported_function():
    from agclab.components.expr import FUNCTIONS

    doc = (ROOT / "docs" / "components.md").read_text()
    for name in FUNCTIONS:
        assert f"`{name.split(' ')[0]}(" in doc, name


def test_linear_keeps_the_case_of_a_user_s_path_and_explains_a_zero_mode(capsys):
    rc, out, err = run(capsys, "linear", "--controller", "examples/my_pi.py:MyPI", "--ipfc")
    assert rc == 0, err
    first, second = out.splitlines()[:2]
    assert first.startswith("seed-paper: examples/my_pi.py:MyPI + FACTS: ")
    assert second.startswith("1 structural zero mode (eigenvalue 0, left out of the verdict): ")
    assert "a meshed ring of tie-lines keeps a weighted sum of its line flows" in second
    rc, out, _ = run(capsys, "linear", "--controller", "pi", "--ipfc")
    assert out.startswith("seed-paper: PI + FACTS: ")


def test_linear_json_has_the_state_space_matrices(capsys):
    from agclab.linear import linearize
    from agclab.verdict import eigen_verdicts

    rc, out, err = run(capsys, "linear", "--controller", "pi", "--ipfc", "--json")
    assert rc == 0, err
    d = json.loads(out)
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.PI, facts=True)
    x = cs.layout.vector(d["params"])
    lm = linearize(cs, x)
    ss = d["state_space"]
    for k, M in (("A", lm.A[0]), ("B", lm.E[0]), ("C", lm.C[0]), ("D", lm.D[0])):
        np.testing.assert_array_equal(np.array(ss[k]), M)
    assert ss["states"] == list(cs.state_names) and ss["inputs"] == ["PL1", "PL2", "PL3"]
    assert ss["outputs"] == list(cs.signal_names)
    assert d["zero_modes"] == list(eigen_verdicts(cs, x[None, :])[0].zero_modes) and len(d["zero_modes"]) == 1
