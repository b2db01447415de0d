"""``agclab tune``'s and ``agclab compare``'s options, checked at the level a mutant of
``cli/tune.py`` changes (issue 19, item 5: ``python tools/mutation.py cli-tune``;
docs/testing.md explains the run and every surviving mutant).

Each test compares with an expectation written here, independently of the code under
test: the one-line message a user gets (exit status 2), an option's documented default
(``agclab tune --help``, docs/tuning.md: DE/rand/1/bin, NP = 50, G = 100, budget NP x
(G + 1), NSGA-II for two objectives and NSGA-III for three), or the library's own
constructor called with the documented values (the CLI must add nothing and drop
nothing).  The study itself is never run: ``run_study`` and ``compare_dirs`` are replaced
by stand-ins that record what they are handed; the only kernel loaded is seed-paper's PI
loop, which the other CLI tests load too.
"""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import pytest

import agclab as ag
from agclab.cli import build_parser, main
from agclab.cli import tune as ct
from agclab.errors import OptionError
from agclab.objectives import Objective
from agclab.tuning.de import DESettings, FMode, Strategy
from agclab.tuning.optimizer import settings_for
from agclab.tuning.pso import PSOSettings, PSOVariant
from agclab.tuning.standards import StandardsObjective, StandardsSettings

BASE = ["tune", "--study", "seed-paper", "--controller", "pi"]
ALLOWED = "itae, iae, itse, ise, itae_ft, effort, max_df, cps1"   # docs/tuning.md's objectives


def parse(*extra):
    return build_parser().parse_args([*BASE, *extra])


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def refused(capsys, argv, message, prog="tune"):
    code, out, err = run(capsys, *argv)
    assert (code, out, err) == (2, "", f"agclab {prog}: error: {message}\n")


# --------------------------------------------------------------------------- the settings

def test_de_is_the_default_with_the_papers_settings():
    label, s = ct.settings_from_args(parse())
    assert label == "de" and type(s) is DESettings
    assert s == DESettings(pop_size=50, generations=100, strategy=Strategy.RAND_1_BIN,
                           f_mode=FMode.CONSTANT, max_evaluations=None, target=None)
    label, s = ct.settings_from_args(parse("--optimizer", " de "))
    assert label == "de" and s == DESettings()


@pytest.mark.parametrize("strategy, member", [("rand1bin", Strategy.RAND_1_BIN), ("best1bin", Strategy.BEST_1_BIN),
                                              ("current-to-best1bin", Strategy.CURRENT_TO_BEST_1_BIN)])
@pytest.mark.parametrize("f_mode, fm", [("constant", FMode.CONSTANT), ("dither", FMode.DITHER),
                                        ("dither-individual", FMode.DITHER_INDIVIDUAL), ("fuzzy", FMode.FUZZY)])
def test_every_de_option_reaches_the_settings(strategy, member, f_mode, fm):
    label, s = ct.settings_from_args(parse("--optimizer", "de", "--pop", "12", "--generations", "7",
                                           "--strategy", strategy, "--f-mode", f_mode,
                                           "--max-evaluations", "60", "--target", "0.25"))
    assert label == "de"
    assert s == DESettings(pop_size=12, generations=7, strategy=member, f_mode=fm, max_evaluations=60,
                           target=0.25)


@pytest.mark.parametrize("variant, member", [(None, PSOVariant.INERTIA), ("inertia", PSOVariant.INERTIA),
                                             ("constriction", PSOVariant.CONSTRICTION)])
def test_every_pso_option_reaches_the_settings(variant, member):
    extra = ["--pso-variant", variant] if variant else []
    label, s = ct.settings_from_args(parse("--optimizer", "pso ", *extra))
    assert label == "pso" and type(s) is PSOSettings
    assert s == PSOSettings(swarm_size=50, generations=100, variant=member)
    label, s = ct.settings_from_args(parse("--optimizer", "pso", "--pop", "9", "--generations", "4",
                                           "--max-evaluations", "30", "--target", "1.5", *extra))
    assert s == PSOSettings(swarm_size=9, generations=4, variant=member, max_evaluations=30, target=1.5)


def test_another_optimizer_gets_the_batch_and_the_budget_np_times_g_plus_one():
    label, s = ct.settings_from_args(parse("--optimizer", "cma", "--pop", "8", "--generations", "3"))
    assert label == "cma" and s == settings_for("cma", pop_size=8, max_evaluations=32, target=None)
    label, s = ct.settings_from_args(parse("--optimizer", " cma", "--pop", "8", "--generations", "0",
                                           "--max-evaluations", "40", "--target", "2"))
    assert label == "cma" and s == settings_for("cma", pop_size=8, max_evaluations=40, target=2.0)
    label, s = ct.settings_from_args(parse("--optimizer", "cma"))      # 50 x 101
    assert s == settings_for("cma", pop_size=50, max_evaluations=5050)
    label, s = ct.settings_from_args(parse("--optimizer", "pymoo:GA", "--pop", "1", "--generations", "5"))
    assert label == "pymoo:GA" and s == settings_for("pymoo:GA", pop_size=1, max_evaluations=6)


@pytest.mark.parametrize("n", [1, 2])
@pytest.mark.parametrize("pop, gens", [("0", "3"), ("-1", "3"), ("4", "-1")])
def test_pop_and_generations_refusals(pop, gens, n):
    opt = ["--optimizer", "cma"] if n == 1 else []
    with pytest.raises(OptionError) as e:
        ct.settings_from_args(parse(*opt, "--pop", pop, "--generations", gens), n)
    assert str(e.value) == f"--pop {pop} / --generations {gens}: need NP >= 1 and G >= 0"


def test_the_edges_of_pop_and_generations_are_accepted():
    assert ct.settings_from_args(parse("--optimizer", "pymoo:GA", "--pop", "1", "--generations", "0"))[1] == \
        settings_for("pymoo:GA", pop_size=1, max_evaluations=1)
    assert ct.settings_from_args(parse("--pop", "1", "--generations", "0"), 2)[1] == \
        settings_for("pymoo:NSGA2", pop_size=1, max_evaluations=1, n_objectives=2)


def test_pareto_defaults_nsga2_for_two_and_nsga3_for_three():
    label, s = ct.settings_from_args(parse("--pop", "6", "--generations", "2"), 2)
    assert label == "pymoo:NSGA2"
    assert s == settings_for("pymoo:NSGA2", pop_size=6, max_evaluations=18, n_objectives=2)
    label, s = ct.settings_from_args(parse(), 3)
    assert label == "pymoo:NSGA3"
    assert s == settings_for("pymoo:NSGA3", pop_size=50, max_evaluations=5050, n_objectives=3)
    label, s = ct.settings_from_args(parse("--optimizer", " pymoo:SPEA2 ", "--pop", "6", "--max-evaluations", "30"), 2)
    assert label == "pymoo:SPEA2"
    assert s == settings_for("pymoo:SPEA2", pop_size=6, max_evaluations=30, n_objectives=2)


def test_pareto_refuses_a_target():
    with pytest.raises(OptionError) as e:
        ct.settings_from_args(parse("--target", "0.5"), 2)
    assert str(e.value) == "--target: a multi-objective study has no target (it stops on its budget)"


# --------------------------------------------------------------------------- the objectives

def test_parse_objectives_maps_the_names():
    assert ct.parse_objectives("itae,effort") == (Objective.ITAE, Objective.EFFORT)
    assert ct.parse_objectives(" ITAE , Max_DF ,, ise ,") == (Objective.ITAE, Objective.MAX_DF, Objective.ISE)
    assert ct.parse_objectives("itae,cps1") == (Objective.ITAE, StandardsObjective.CPS1)
    assert ct.parse_objectives("CPS1,itae_ft") == (StandardsObjective.CPS1, Objective.ITAE_FT)
    assert type(ct.parse_objectives("iae,itse")) is tuple


@pytest.mark.parametrize("text, message", [
    ("itae,zz", "--objectives 'itae,zz': unknown objective(s) zz; allowed: " + ALLOWED),
    ("qq,itae,zz", "--objectives 'qq,itae,zz': unknown objective(s) qq, zz; allowed: " + ALLOWED),
    ("itae,ITAE", "--objectives 'itae,ITAE': an objective is named twice; allowed: " + ALLOWED),
    ("itae", "--objectives 'itae': name two or three objectives separated by commas, e.g. itae,effort "
             f"(allowed: {ALLOWED}); for one objective use --objective"),
    ("itae,iae,ise,effort", "--objectives 'itae,iae,ise,effort': name two or three objectives separated by "
                            f"commas, e.g. itae,effort (allowed: {ALLOWED}); for one objective use --objective"),
])
def test_parse_objectives_refusals(text, message):
    with pytest.raises(OptionError) as e:
        ct.parse_objectives(text)
    assert str(e.value) == message


def test_parse_objective_one_name():
    assert ct._parse_objective("itae") is Objective.ITAE
    assert ct._parse_objective("effort") is Objective.EFFORT
    assert ct._parse_objective("cps1") is StandardsObjective.CPS1
    assert ct._parse_objective(" CPS1 ") is StandardsObjective.CPS1
    with pytest.raises(Exception) as e:
        ct._parse_objective("zz")
    with pytest.raises(Exception) as e2:
        Objective.parse("zz")
    assert str(e.value) == str(e2.value) and type(e.value) is type(e2.value)


def test_standards_settings_of_a_command_line():
    args = parse("--objective", "cps1")
    assert ct._standards_from_args(args, (StandardsObjective.CPS1,)) == StandardsSettings(
        interconnection="eastern", epsilon1_hz=None)
    args = parse("--objective", "cps1", "--interconnection", "western", "--epsilon1", "0.02")
    assert ct._standards_from_args(args, (StandardsObjective.CPS1,)) == StandardsSettings(
        interconnection="western", epsilon1_hz=0.02)
    args = parse("--objectives", "itae,cps1", "--interconnection", "ercot")
    assert ct._standards_from_args(args, (Objective.ITAE, StandardsObjective.CPS1)) == StandardsSettings(
        interconnection="ercot", epsilon1_hz=None)
    assert ct._standards_from_args(parse(), (Objective.ITAE,)) is None
    assert ct._standards_from_args(parse("--interconnection", "eastern"), (Objective.ITAE,)) is None
    # a namespace without the options (another command's): no standards, no refusal
    assert ct._standards_from_args(SimpleNamespace(), (Objective.ITAE,)) is None
    assert ct._standards_from_args(SimpleNamespace(), (StandardsObjective.CPS1,)) == StandardsSettings()


@pytest.mark.parametrize("extra", [["--epsilon1", "0.02"], ["--interconnection", "western"],
                                   ["--objectives", "itae,effort", "--epsilon1", "0.02"]])
def test_standards_options_without_a_standards_objective_are_refused(capsys, extra):
    refused(capsys, [*BASE, *extra], "--interconnection/--epsilon1 apply with a standards objective only "
                                     "(--objective cps1 or --objectives itae,cps1)")


def test_standards_flag_names_the_option_given():
    assert ct._standards_flag(parse("--objective", "cps1")) == "--objective cps1"
    assert ct._standards_flag(parse("--objectives", "itae,cps1")) == "--objectives itae,cps1"
    assert ct._standards_flag(SimpleNamespace(objective="cps1")) == "--objective cps1"


# --------------------------------------------------------------------------- cmd_tune's refusals

@pytest.mark.parametrize("extra, message", [
    (["--resume"], "--resume needs --out DIR (the folder of the study to resume)"),
    (["--knee-tol", "0"], "--knee-tol: 0; need a positive number (Hz and pu at the horizon)"),
    (["--knee-tol", "-0.5"], "--knee-tol: -0.5; need a positive number (Hz and pu at the horizon)"),
    (["--knee-tol", "nan"], "--knee-tol: nan; need a positive number (Hz and pu at the horizon)"),
    (["--knee-tol", "inf"], "--knee-tol: inf; need a positive number (Hz and pu at the horizon)"),
    (["--runs", "0"], "--runs: 0; need an integer >= 1"),
    (["--runs", "-3"], "--runs: -3; need an integer >= 1"),
    (["--workers", "0"], "--workers: 0; need an integer >= 1"),
    (["--lockstep", "0"], "--lockstep: 0; need an integer >= 1 (runs per group)"),
    (["--objective", "cps1", "--horizon", "60"],
     "--objective cps1: --horizon 60 s is too short for CPS1 (clock-minute averages); pass --horizon 120 "
     "or more (e.g. --load regulation --horizon 3600)"),
    (["--objectives", "ITAE, CPS1", "--horizon", "119.5"],
     "--objectives ITAE, CPS1: --horizon 119.5 s is too short for CPS1 (clock-minute averages); pass "
     "--horizon 120 or more (e.g. --load regulation --horizon 3600)"),
    (["--objective", "cps1", "--horizon", "120", "--target", "-100"],
     "--target with --objective cps1: a standards score has no target; leave --target out (the run stops "
     "on its budget)"),
    (["--objectives", "itae,cps1", "--horizon", "200", "--target", "1"],
     "--target with --objectives itae,cps1: a standards score has no target; leave --target out (the run "
     "stops on its budget)"),
    (["--objective", "cps1", "--horizon", "150", "--load", "step"],
     "--objective cps1: the load (step 0.1/0.01/0.2 pu at t = 0) stops changing at 0 s, a step response, "
     "not regulation for CPS1 to score; pass --load regulation (or random, or a --load-csv series of at "
     "least 60 s)"),
    (["--objectives", "itae,cps1", "--horizon", "150", "--load", "step"],
     "--objectives itae,cps1: the load (step 0.1/0.01/0.2 pu at t = 0) stops changing at 0 s, a step "
     "response, not regulation for CPS1 to score; pass --load regulation (or random, or a --load-csv "
     "series of at least 60 s)"),
    (["--objective", "iae", "--objectives", "itae,effort"],
     "--objective and --objectives: give one objective or a list, not both"),
])
def test_tune_refusals_are_one_line(capsys, monkeypatch, extra, message):
    monkeypatch.setattr("agclab.tuning.study.run_study", _no_study)
    refused(capsys, [*BASE, *extra], message)


def _no_study(*a, **k):
    raise AssertionError("run_study reached")


def test_problem_refusals(capsys, monkeypatch):
    monkeypatch.setattr("agclab.tuning.study.run_study", _no_study)
    refused(capsys, ["tune", "--study", "two-area-nonreheat", "--controller", "pi", "--ipfc"],
            "--ipfc: the system 'two-area-nonreheat' has no FACTS devices")
    refused(capsys, [*BASE[:-1], "none"], "--controller none has nothing to tune; choose a controller or add "
                                          "--ipfc (or storage devices)")
    known = "Tg, Tt, Tr, Kr, Tp, Kp, R, B, T"
    refused(capsys, [*BASE, "--robust", "Tg, zz"],
            "--robust: unknown plant parameter 'zz'; generic names: B, Kp, Kr, R, T, Tg, Tp, Tr, Tt, or full "
            f"names such as area1.Kp; or all ({known})")
    for change in ("0", "100", "-5", "150"):
        refused(capsys, [*BASE, "--robust", "Tg", "--robust-change", change],
                f"--robust-change must be a percentage in (0, 100), got {float(change)!r}")


def test_controller_none_is_allowed_with_ipfc():
    p = ct.problem_from_args(build_parser().parse_args(["tune", "--study", "seed-paper", "--controller", "none",
                                                        "--ipfc"]))
    assert p.names and all(not n.endswith(("KP", "KI")) for n in p.names)


# --------------------------------------------------------------------------- the problem

def _library_problem(**kw):
    from agclab.loads import LoadKind
    from agclab.tuning.problem import build_problem
    from agclab.cli.common import study_load

    system = ag.load_builtin("seed-paper")
    load = study_load(LoadKind.parse(kw.pop("load", "step")), system, seed=kw.pop("load_seed", 0),
                      horizon=kw.get("horizon", 50.0))
    return build_problem(system, ag.controller_spec("pi"), load=load, **kw)


def _same(a, b):
    assert a.identity() == b.identity()
    for f in ("names", "objective", "objectives", "horizon", "dt", "early_termination", "standards", "plants",
              "aggregate", "fixed", "tune"):
        assert getattr(a, f) == getattr(b, f), f
    assert a.load.label == b.load.label
    assert list(a.lower) == list(b.lower) and list(a.upper) == list(b.upper)


def test_the_default_problem_is_the_librarys():
    _same(ct.problem_from_args(parse()), _library_problem(objective=Objective.ITAE))


def test_every_problem_option_reaches_the_problem():
    got = ct.problem_from_args(parse("--objective", "iae", "--horizon", "20", "--dt", "0.02",
                                     "--no-early-termination", "--load", "random", "--load-seed", "4"))
    _same(got, _library_problem(objective=Objective.IAE, horizon=20.0, dt=0.02, early_termination=False,
                                load="random", load_seed=4))
    got = ct.problem_from_args(parse("--objectives", "itae,effort", "--horizon", "10"))
    _same(got, _library_problem(objective=Objective.ITAE, objectives=(Objective.ITAE, Objective.EFFORT),
                                horizon=10.0))
    got = ct.problem_from_args(parse("--ipfc", "--horizon", "5"))
    _same(got, _library_problem(facts=True, objective=Objective.ITAE, horizon=5.0))


def test_a_standards_objective_reaches_the_problem():
    got = ct.problem_from_args(parse("--objective", "cps1", "--load", "regulation", "--horizon", "120",
                                     "--interconnection", "western"))
    _same(got, _library_problem(objective=StandardsObjective.CPS1, load="regulation", horizon=120.0,
                                standards=StandardsSettings(interconnection="western")))
    got = ct.problem_from_args(parse("--objectives", "itae,cps1", "--load", "regulation", "--horizon", "120"))
    _same(got, _library_problem(objective=Objective.ITAE, objectives=(Objective.ITAE, StandardsObjective.CPS1),
                                load="regulation", horizon=120.0, standards=StandardsSettings()))


@pytest.mark.parametrize("robust, names", [("Tg, Kp,", ("Tg", "Kp")), (" ALL ", None), ("all", None),
                                           ("area1.Kp", ("area1.Kp",))])
@pytest.mark.parametrize("change, aggregate", [(None, "worst"), ("10", "mean")])
def test_robust_options_reach_the_problem(robust, names, change, aggregate):
    from dataclasses import replace

    from agclab.robustness import default_parameters, robust_plants
    from agclab.tuning.problem import Aggregate

    extra = (["--robust-change", change] if change else []) + (["--aggregate", aggregate] if change else [])
    got = ct.problem_from_args(parse("--robust", robust, "--horizon", "5", *extra))
    base = _library_problem(objective=Objective.ITAE, horizon=5.0)
    names = names or default_parameters(base.compiled)
    c = float(change) / 100 if change else 0.25
    want = replace(base, plants=tuple(robust_plants(base.compiled, names, (-c, c))), aggregate=Aggregate(aggregate))
    _same(got, want)
    assert len(got.plants) > 1


def test_tune_mf_is_passed_to_the_controller():
    got = ct.problem_from_args(build_parser().parse_args(["tune", "--study", "seed-paper", "--controller", "fpid",
                                                          "--tune-mf", "--horizon", "5"]))
    assert {"area1.a_e1", "area1.a_e2", "area1.a_y"} <= set(got.names)
    got = ct.problem_from_args(build_parser().parse_args(["tune", "--study", "seed-paper", "--controller", "fpid",
                                                          "--horizon", "5"]))
    assert not {"area1.a_e1", "area1.a_e2", "area1.a_y"} & set(got.names)


# --------------------------------------------------------------------------- what cmd_tune hands run_study

class _Study:
    def __init__(self, doc, runs=3, resumed=0):
        self.doc, self.runs, self.resumed = doc, [None] * runs, resumed

    def to_dict(self):
        return self.doc


DOC = {"optimizer": "de", "evaluations": 1234, "wall_s": 2.345, "out": None,
       "problem": {"system": "seed-paper", "controllers": ["pi"], "devices": [], "objective": "itae",
                   "horizon": 50.0},
       "summary": {"n": 3, "best": 0.123456789, "mean": 0.2, "median": 0.19, "std": 0.05, "worst": 0.3},
       "best": {"run": 1, "seed": 7, "objective": 0.123456789, "stable": True, "verdict": "stable",
                "spectral_abscissa": -0.123456, "params": {"area1.KP": 0.5, "area1.KI": 0.3141592}}}


def _capture(monkeypatch, doc=DOC):
    seen = {}

    def fake(problem, **kw):
        seen.update(kw, problem=problem, result=_Study(doc))
        return seen["result"]

    monkeypatch.setattr("agclab.tuning.study.run_study", fake)
    return seen


def test_cmd_tune_hands_run_study_every_option(capsys, monkeypatch, tmp_path):
    seen = _capture(monkeypatch)
    out = tmp_path / "o"
    code, so, err = run(capsys, *BASE, "--runs", "4", "--seed", "9", "--out", str(out), "--workers", "1",
                        "--lockstep", "2", "--knee-tol", "0.01", "--pop", "6", "--generations", "2", "--json")
    assert code == 0, err
    assert json.loads(so) == DOC and so.endswith("}\n") and so.count("\n") == 1
    problem = seen.pop("problem")
    seen.pop("result")
    _same(problem, _library_problem(objective=Objective.ITAE))
    assert seen == {"settings": DESettings(pop_size=6, generations=2), "runs": 4, "seed": 9, "out": str(out),
                    "resume": False, "workers": 1, "dask": None, "reporter": None, "lockstep": 2,
                    "knee_tol": 0.01}
    seen.clear()
    out.mkdir()
    code, so, err = run(capsys, *BASE, "--out", str(out), "--resume", "--json")
    assert code == 0, err
    seen.pop("problem"), seen.pop("result")
    assert seen == {"settings": DESettings(), "runs": 30, "seed": 0, "out": str(out), "resume": True,
                    "workers": None, "dask": None, "reporter": None, "lockstep": None, "knee_tol": 1e-3}


def test_cmd_tune_defaults_and_a_pareto_request(capsys, monkeypatch):
    seen = _capture(monkeypatch)
    code, so, err = run(capsys, *BASE, "--objectives", "itae,effort", "--pop", "4", "--generations", "1", "--json",
                        "--dask", "local")
    assert code == 0, err
    assert seen["settings"] == settings_for("pymoo:NSGA2", pop_size=4, max_evaluations=8, n_objectives=2)
    assert seen["dask"] == "local" and seen["workers"] is None
    assert seen["problem"].objectives == (Objective.ITAE, Objective.EFFORT)


def test_cmd_tune_refuses_before_any_work(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr("agclab.tuning.study.run_study", _no_study)
    f = tmp_path / "file"
    f.write_text("x")
    code, out, err = run(capsys, *BASE, "--out", str(f))
    assert code == 2 and out == "" and err.count("\n") == 1 and str(f) in err
    code, out, err = run(capsys, *BASE, "--bounds", "KP=1")
    assert code == 2 and out == "" and err.count("\n") == 1 and "--bounds" in err
    code, out, err = run(capsys, *BASE, "--dt", "0")
    assert code == 2 and out == "" and err.count("\n") == 1 and "dt" in err


def test_cmd_tune_prints_the_study_table(capsys, monkeypatch):
    _capture(monkeypatch)
    code, out, err = run(capsys, *BASE)
    assert code == 0, err
    lines = out.splitlines()
    assert _title(lines) == "DE on seed-paper: pi, ITAE over 50 s"
    assert _row(lines) == ["3", "0.123457", "0.2", "0.19", "0.05", "0.3"]
    assert "best run 1 (seed 7): ITAE = 0.123457, stable (spectral abscissa -0.1235 1/s)" in lines
    assert "1,234 evaluations in 3 runs; 2.35 s wall" in lines
    assert any(l.replace("│", " ").split() == ["area1.KI", "0.314159"] for l in lines)
    assert not any(l.startswith("results in") for l in lines)


# --------------------------------------------------------------------------- the printing helpers

def test_fmt_and_the_optimizer_titles():
    assert ct._fmt(None) == "unstable"
    assert ct._fmt(0.123456789) == "0.123457"
    assert ct._fmt(1234567.0) == "1.23457e+06"
    assert ct._fmt(2.0) == "2"
    assert [ct._optimizer_title(x) for x in ("de", "pso", "cma", "nevergrad:NGOpt", "pymoo:GA", "DE")] == \
        ["DE", "PSO", "CMA", "nevergrad:NGOpt", "pymoo:GA", "DE"]


def test_runs_line():
    d = {"evaluations": 1234567, "wall_s": 12.345}
    assert ct._runs_line(d, SimpleNamespace(runs=[1, 2, 3], resumed=0)) == \
        "1,234,567 evaluations in 3 runs; 12.35 s wall"
    assert ct._runs_line(d, SimpleNamespace(runs=[1, 2, 3, 4, 5], resumed=2)) == \
        "1,234,567 evaluations in 5 runs (2 resumed, 3 run now); 12.35 s wall"


def test_params_table():
    from rich.console import Console

    con = Console(record=True, width=60, highlight=False)
    t = ct._params_table({"area1.KP": 0.123456789, "area2.KI": 12345678.0}, title="knee point")
    assert t.title == "knee point"
    con.print(t)
    lines = [l for l in con.export_text().splitlines() if l.strip()]
    assert lines[0].strip() == "knee point"
    cells = [l.replace("│", " ").replace("┃", " ").split() for l in lines]
    assert ["parameter", "value"] in cells
    assert ["area1.KP", "0.123457"] in cells and ["area2.KI", "1.23457e+07"] in cells
    # the values are right-aligned: both end in the same column
    vals = [l for l in lines if "area1.KP" in l or "area2.KI" in l]
    assert len({l.rstrip().rstrip("│").rstrip().__len__() for l in vals}) == 1
    assert ct._params_table({}).title is None


# --------------------------------------------------------------------------- compare

@pytest.mark.parametrize("alpha", ["0", "1", "-0.1", "1.5", "nan"])
def test_compare_refuses_an_alpha_outside_0_1(capsys, alpha):
    refused(capsys, ["compare", "a", "b", "--alpha", alpha], f"--alpha: {float(alpha)}; need a number in (0, 1)",
            prog="compare")


class _Comparison:
    def __init__(self, doc):
        self.doc = doc

    def to_dict(self):
        return self.doc

    def verdict(self):
        return "the verdict line"


CMP = {"objective": "itae", "info": ["one info"], "warnings": ["one warning"],
       "a": {"summary": {"n": 3, "best": 0.1234567, "median": 0.2, "mean": 0.25, "worst": None}},
       "b": {"summary": {"n": 4, "best": 1.0, "median": 2.0, "mean": 3.0, "worst": 4.0}}}


def test_compare_hands_the_alpha_and_prints(capsys, monkeypatch):
    seen = {}

    def fake(a, b, alpha):
        seen.update(a=a, b=b, alpha=alpha)
        return _Comparison(CMP)

    monkeypatch.setattr("agclab.tuning.compare.compare_dirs", fake)
    code, out, err = run(capsys, "compare", "A1", "B1", "--json")
    assert code == 0 and seen == {"a": "A1", "b": "B1", "alpha": 0.05}
    assert json.loads(out) == CMP and out.count("\n") == 1 and out.endswith("}\n")
    code, out, err = run(capsys, "compare", "A1", "B1", "--alpha", "0.1")
    assert code == 0 and seen["alpha"] == 0.1
    lines = out.splitlines()
    assert _title(lines) == "ITAE: A = A1, B = B1"
    rows = [l.replace("│", " ").split() for l in lines]
    assert ["A", "3", "0.123457", "0.2", "0.25", "unstable"] in rows
    assert ["B", "4", "1", "2", "3", "4"] in rows
    assert lines[-3:] == ["the verdict line", "info: one info", "note: one warning"]
    monkeypatch.setattr("agclab.tuning.compare.compare_dirs", lambda a, b, alpha: _Comparison(
        {**CMP, "objective": None, "info": [], "warnings": []}))
    code, out, err = run(capsys, "compare", "A1", "B1")
    assert out.splitlines()[0].strip() == "objective: A = A1, B = B1" and out.splitlines()[-1] == "the verdict line"


# --------------------------------------------------------------------------- the study's and the front's text

def _title(lines):
    """A rich table's title (wrapped to the table's width) as one line."""
    head = []
    for line in lines:
        if line.lstrip().startswith("┏"):
            break
        head.append(line.strip())
    return " ".join(head)


def _row(lines):
    """The cells of a rich table's first row (the line below the header's rule)."""
    i = next(i for i, line in enumerate(lines) if line.lstrip().startswith("┡"))
    return lines[i + 1].replace("│", " ").split()


def _study_text(capsys, monkeypatch, doc, runs=3, resumed=0):
    monkeypatch.setenv("COLUMNS", "300")        # no line is wrapped
    ct._print_study(doc, _Study(doc, runs, resumed))
    return capsys.readouterr().out.splitlines()


def test_study_text_with_devices_an_out_folder_and_no_verdict(capsys, monkeypatch):
    doc = {**DOC, "optimizer": "nevergrad:NGOpt", "out": "res",
           "problem": {**DOC["problem"], "controllers": ["pi", "i"], "devices": ["ipfc", "rfb"], "horizon": 12.5},
           "best": {k: v for k, v in DOC["best"].items() if k not in ("verdict", "spectral_abscissa")}}
    lines = _study_text(capsys, monkeypatch, doc, runs=5, resumed=2)
    assert _title(lines) == "nevergrad:NGOpt on seed-paper: pi+i + ipfc, rfb, ITAE over 12.5 s"
    assert "best run 1 (seed 7): ITAE = 0.123457" in lines
    assert lines[-2:] == ["1,234 evaluations in 5 runs (2 resumed, 3 run now); 2.35 s wall",
                          "results in res/ (runs.jsonl, summary.json, best.json)"]
    doc["best"] = {**DOC["best"], "spectral_abscissa": None}
    assert "best run 1 (seed 7): ITAE = 0.123457, stable" in _study_text(capsys, monkeypatch, doc)


def test_study_text_without_a_stable_best(capsys, monkeypatch):
    doc = {**DOC, "out": "res", "best": {**DOC["best"], "stable": False, "verdict": "unstable"},
           "summary": {**DOC["summary"], "best": None, "worst": None}}
    lines = _study_text(capsys, monkeypatch, doc)
    assert _row(lines) == ["3", "unstable", "0.2", "0.19", "0.05", "unstable"]
    assert lines[-3:] == ["no run found a stable best (the lowest ITAE is unstable by its verdict); nothing is "
                          "written as a result (no best.json)",
                          "1,234 evaluations in 3 runs; 2.35 s wall", "runs in res/ (runs.jsonl, summary.json)"]
    doc["out"] = None
    lines = _study_text(capsys, monkeypatch, doc)
    assert lines[-1] == "1,234 evaluations in 3 runs; 2.35 s wall"
    assert not any("area1.KP" in l for l in lines)


def test_study_text_of_a_standards_score(capsys, monkeypatch):
    doc = {**DOC, "problem": {**DOC["problem"], "objective": "cps1", "standards": {"interconnection": "eastern"},
                              "horizon": 120.0},
           "summary": {"n": 3, "best": -180.0, "mean": -150.0, "median": -151.0, "std": 9.0, "worst": -120.0},
           "summary_cps1": {"n": 3, "best": 180.0, "mean": 150.0, "median": 151.0, "std": 9.0, "worst": 120.0},
           "best": {**DOC["best"], "objective": -180.0, "cps1": 180.0,
                    "standards": {"cps1_areas": {"area1": 180.0, "area2": 190.123456, "area3": None}}}}
    lines = _study_text(capsys, monkeypatch, doc)
    assert _title(lines) == "DE on seed-paper: pi, CPS1 of the worst area (%, higher is better) over 120 s"
    assert _row(lines) == ["3", "180", "150", "151", "9", "120"]
    assert ("best run 1 (seed 7): CPS1 = 180 % (worst area), stable (spectral abscissa -0.1235 1/s); per area: "
            "area1 180, area2 190.12") in lines
    doc["best"] = {**doc["best"], "standards": None}
    assert "best run 1 (seed 7): CPS1 = 180 % (worst area), stable (spectral abscissa -0.1235 1/s)" in \
        _study_text(capsys, monkeypatch, doc)
    # a standards problem whose summary has no standards table: the objective's
    doc = {**doc, "summary_cps1": None, "best": {**DOC["best"]}}
    lines = _study_text(capsys, monkeypatch, doc)
    assert _title(lines) == "DE on seed-paper: pi, CPS1 over 120 s"
    assert _row(lines) == ["3", "-180", "-150", "-151", "9", "-120"]


PARETO = {"optimizer": "pymoo:NSGA2", "evaluations": 60, "wall_s": 1.0, "out": None, "objectives": ["itae", "effort"],
          "problem": {"system": "seed-paper", "controllers": ["pi"], "devices": ["ipfc"], "objective": "itae",
                      "horizon": 20.0},
          "summary": {"n": 2, "front_size": 5, "run_front_sizes": [3, 4], "settling_points": 4,
                      "ideal": {"itae": 0.1234567, "effort": 2.0}, "nadir": {"itae": 0.5, "effort": 9.87654321}},
          "pareto": [{}], "best": {"constraint": {"tolerance": 0.001}},
          "knee": {"run": 1, "objectives": {"itae": 0.25, "effort": 4.5}, "params": {"area1.KP": 0.75}}}


def _pareto_text(capsys, monkeypatch, doc):
    monkeypatch.setenv("COLUMNS", "300")
    ct._print_pareto(doc, _Study(doc, 2))
    return capsys.readouterr().out.splitlines()


def test_pareto_text(capsys, monkeypatch):
    lines = _pareto_text(capsys, monkeypatch, PARETO)
    assert lines[0] == "pymoo:NSGA2 on seed-paper: pi + ipfc, ITAE vs EFFORT over 20 s"
    assert _title(lines[1:]) == "Pareto front: 5 non-dominated points from 2 run(s) (per run: 3, 4)"
    rows = [l.replace("│", " ").replace("┃", " ").split() for l in lines]
    assert ["ITAE", "EFFORT"] in rows
    assert ["ideal", "0.123457", "2"] in rows and ["nadir", "0.5", "9.87654"] in rows
    assert ["knee", "(run", "1)", "0.25", "4.5"] in rows
    assert ("4 of 5 front points settle (stable, |df| and |ACE| at the horizon within 0.001); the knee is chosen "
            "among them") in lines
    assert "knee point" in [l.strip() for l in lines] and ["area1.KP", "0.75"] in rows
    assert lines[-1] == "60 evaluations in 2 runs; 1.00 s wall"
    lines = _pareto_text(capsys, monkeypatch, {**PARETO, "out": "f"})
    assert lines[-1] == ("results in f/ (pareto.json, pareto.png/.svg, best.json = the knee, runs.jsonl, "
                         "summary.json)")


def test_pareto_text_without_a_knee_or_a_front(capsys, monkeypatch):
    doc = {**PARETO, "knee": None, "best": None, "problem": {**PARETO["problem"], "devices": []}}
    lines = _pareto_text(capsys, monkeypatch, doc)
    assert lines[0] == "pymoo:NSGA2 on seed-paper: pi, ITAE vs EFFORT over 20 s"
    assert not any(l.replace("│", " ").split()[:1] == ["knee"] for l in lines)
    assert ("4 of 5 front points settle (stable, |df| and |ACE| at the horizon within the tolerance); the knee "
            "is chosen among them") in lines
    assert "no point of the front settles: no knee, nothing is written as a result (no best.json)" in lines
    assert "knee point" not in [l.strip() for l in lines]
    summary = {k: v for k, v in PARETO["summary"].items() if k != "settling_points"}
    lines = _pareto_text(capsys, monkeypatch, {**doc, "summary": summary})
    assert not any("front points settle" in l for l in lines)
    lines = _pareto_text(capsys, monkeypatch, {**doc, "pareto": [], "out": "f"})
    assert lines[1:] == ["no stable candidate in any run: the front is empty (no best.json)",
                         "60 evaluations in 2 runs; 1.00 s wall",
                         "results in f/ (pareto.json, pareto.png/.svg, best.json = the knee, runs.jsonl, "
                         "summary.json)"]


def test_cmd_tune_prints_the_front_and_plots_it_with_out(capsys, monkeypatch, tmp_path):
    seen = _capture(monkeypatch, PARETO)
    plotted = []
    monkeypatch.setattr("agclab.plot_pareto.save_pareto_plot", lambda res, out: plotted.append(out))
    monkeypatch.setenv("COLUMNS", "300")
    code, out, err = run(capsys, *BASE, "--objectives", "itae,effort")
    assert code == 0, err
    assert out.splitlines()[0] == "pymoo:NSGA2 on seed-paper: pi + ipfc, ITAE vs EFFORT over 20 s"
    assert plotted == []
    monkeypatch.setattr("agclab.plot_pareto.save_pareto_plot",
                        lambda res, out: plotted.append(out) if res is seen["result"] else None)
    code, out, err = run(capsys, *BASE, "--objectives", "itae,effort", "--out", str(tmp_path / "o"), "--json")
    assert code == 0 and plotted == [str(tmp_path / "o")]        # the study's result is plotted
    _capture(monkeypatch, {**PARETO, "pareto": []})
    code, out, err = run(capsys, *BASE, "--objectives", "itae,effort", "--out", str(tmp_path / "p"), "--json")
    assert code == 0 and plotted == [str(tmp_path / "o")]
    _capture(monkeypatch, DOC)
    code, out, err = run(capsys, *BASE, "--out", str(tmp_path / "q"), "--json")
    assert code == 0 and plotted == [str(tmp_path / "o")]


# --------------------------------------------------------------------------- the live line

def test_live_reporter_line(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(ct.time, "perf_counter", lambda: now[0])
    r = ct.LiveReporter("de pi")
    assert (r.label, r.best_name, r.live) == ("de pi", "", None)
    r.total, r.done, r.G, r.active, r.evals_done, r.best, r.t0 = 4, 1, 10, {}, 0, math.inf, 98.0
    assert r._render().plain == "de pi  runs 1/4    best -  0 eval/s  2.0 s"
    r.generation(0, 3, 2000, 5.0)
    r.generation(2, 5, 1000, 7.0)
    assert r.best == 5.0
    assert r._render().plain == "de pi  runs 1/4  gen 3-5/10  best 5  1,500 eval/s  2.0 s"
    r.generation(2, 3, 1000, 4.25)
    assert r._render().plain == "de pi  runs 1/4  gen 3/10  best 4.25  1,500 eval/s  2.0 s"
    r.run_done({"run": "2", "evaluations": 1100.0, "objective": 1.5})
    assert (r.done, r.evals_done, r.best, sorted(r.active)) == (2, 1100, 1.5, [0])
    r.run_done({"run": 0, "evaluations": 10, "objective": None})
    assert (r.done, r.evals_done, r.best, r.active) == (3, 1110, 1.5, {})
    r.run_done({"run": 5, "evaluations": 10, "objective": 9.0})
    assert r.best == 1.5
    r.t0 = now[0]
    assert r._render().plain == "de pi  runs 4/4    best 1.5  0 eval/s  0.0 s"
    r2 = ct.LiveReporter("x", "itae")
    r2.total, r2.done, r2.G, r2.active, r2.evals_done, r2.best, r2.t0 = 1, 0, 2, {0: (1, 9, 0.5)}, 0, 0.5, 99.0
    assert r2._render().plain == "x  runs 0/1  gen 1/2  best itae 0.5  9 eval/s  1.0 s"
    r2.close()
    assert r2.live is None


def test_live_reporter_start_refresh_close(monkeypatch):
    made = []

    class FakeLive:
        def __init__(self, renderable, **kw):
            self.kw, self.updates, self.started, self.stopped = kw, [renderable.plain], 0, 0
            made.append(self)

        def start(self):
            self.started += 1

        def update(self, renderable, refresh):
            self.updates.append((renderable.plain, refresh))

        def stop(self):
            self.stopped += 1

    import rich.live

    monkeypatch.setattr(rich.live, "Live", FakeLive)
    now = [50.0]
    monkeypatch.setattr(ct.time, "perf_counter", lambda: now[0])
    r = ct.LiveReporter("lbl")
    r.start(6, 2, SimpleNamespace(generations=8, expected_evaluations=900))
    (live,) = made
    assert (r.total, r.done, r.G, r.per_run, r.active, r.evals_done, r.best, r.t0, r._last) == \
        (6, 2, 8, 900, {}, 0, math.inf, 50.0, 0.0)
    assert live.started == 1 and live.updates == ["lbl  runs 2/6    best -  0 eval/s  0.0 s"]
    assert live.kw["transient"] is True and live.kw["auto_refresh"] is False
    assert live.kw["refresh_per_second"] == 8 and live.kw["console"].stderr
    now[0] = 50.05      # less than 0.1 s after the last refresh (at 0): none
    r._last = 50.0
    r.generation(0, 1, 100, 3.0)
    assert len(live.updates) == 1
    now[0] = 50.2
    r.generation(0, 2, 200, 2.0)
    assert live.updates[-1] == ("lbl  runs 2/6  gen 2/8  best 2  1,000 eval/s  0.2 s", True) and r._last == 50.2
    now[0] = 50.21
    r.run_done({"run": 0, "evaluations": 200, "objective": 2.0})     # forced
    assert live.updates[-1][0].startswith("lbl  runs 3/6    best 2  ") and len(live.updates) == 3
    r.close()
    r.close()
    assert live.stopped == 1 and r.live is None


def test_bounds_and_fix_reach_the_problem():
    got = ct.problem_from_args(parse("--bounds", "area*.KP=0.1:0.5", "--fix", "area2.KI=0.3", "--horizon", "5"))
    assert got.names == ("area1.KP", "area1.KI", "area2.KP", "area3.KP", "area3.KI")
    kp = [i for i, n in enumerate(got.names) if n.endswith(".KP")]
    assert [float(got.lower[i]) for i in kp] == [0.1] * 3 and [float(got.upper[i]) for i in kp] == [0.5] * 3
    assert got.fixed == {"area2.KI": 0.3}


@pytest.mark.parametrize("extra, label, best_name", [
    ([], "de pi", ""),
    (["--ipfc", "--optimizer", "pso"], "pso pi+ipfc", ""),
    (["--objectives", "itae,effort"], "pymoo:NSGA2 pi itae,effort", "itae"),
    (["--objective", "cps1", "--load", "regulation", "--horizon", "120"], "de pi", "-cps1"),
])
def test_a_terminal_gets_the_live_line(capsys, monkeypatch, extra, label, best_name):
    import sys

    seen = _capture(monkeypatch, PARETO if "--objectives" in extra else DOC)
    monkeypatch.setattr(sys.stdout, "isatty", lambda: True)
    code, out, err = run(capsys, *BASE, *extra, "--json")
    assert code == 0, err
    r = seen["reporter"]
    assert type(r) is ct.LiveReporter and (r.label, r.best_name, r.live) == (label, best_name, None)


def _header_and_alignment(lines, header):
    """The header cells of a rich table are ``header``; every row's cells end where their
    column's header ends (right-aligned columns, as docs/tuning.md's tables)."""
    i = next(i for i, line in enumerate(lines) if line.lstrip().startswith("┏"))
    head = lines[i + 1]
    assert head.replace("┃", " ").split() == header
    rule = lines[i + 2]
    ends = [j for j, ch in enumerate(rule) if ch in "╇┩"]          # the column borders
    for row in lines[i + 3:]:
        if not row.lstrip().startswith("│"):
            break
        for end in ends:
            assert row[end] == "│" and row[end - 2] != " ", (row, end)   # one space of padding, then the value


def test_study_and_compare_tables_have_their_headers_right_aligned(capsys, monkeypatch):
    lines = _study_text(capsys, monkeypatch, DOC)
    _header_and_alignment(lines, ["runs", "best", "mean", "median", "std", "worst"])
    monkeypatch.setattr("agclab.tuning.compare.compare_dirs", lambda a, b, alpha: _Comparison(CMP))
    monkeypatch.setenv("COLUMNS", "300")
    code, out, err = run(capsys, "compare", "A1", "B1")
    lines = out.splitlines()
    i = next(i for i, line in enumerate(lines) if line.lstrip().startswith("┏"))
    assert lines[i].count("┳") == 5          # six columns, the first without a header
    _header_and_alignment(lines, ["runs", "best", "median", "mean", "worst"])


def test_pareto_table_is_right_aligned_and_names_every_controller_and_device(capsys, monkeypatch):
    doc = {**PARETO, "problem": {**PARETO["problem"], "controllers": ["pi", "fpid"], "devices": ["ipfc", "rfb"]}}
    lines = _pareto_text(capsys, monkeypatch, doc)
    assert lines[0] == "pymoo:NSGA2 on seed-paper: pi+fpid + ipfc, rfb, ITAE vs EFFORT over 20 s"
    i = next(i for i, line in enumerate(lines) if line.lstrip().startswith("┏"))
    rule = lines[i + 2]
    ends = [j for j, ch in enumerate(rule) if ch in "╇┩"][1:]
    for row in lines[i + 3:i + 6]:
        for end in ends:
            assert row[end] == "│" and row[end - 2] != " ", (row, end)


def test_live_line_with_three_runs_at_different_generations(monkeypatch):
    monkeypatch.setattr(ct.time, "perf_counter", lambda: 3.0)
    r = ct.LiveReporter("de pi")
    r.total, r.done, r.G, r.evals_done, r.best, r.t0 = 3, 0, 9, 0, math.inf, 1.0
    r.active = {0: (2, 10, 1.0), 1: (4, 10, 1.0), 2: (7, 10, 1.0)}
    r.best = 1.0
    assert r._render().plain == "de pi  runs 0/3  gen 2-7/9  best 1  15 eval/s  2.0 s"
    r.active = {0: (3, 10, 1.0), 1: (3, 10, 1.0), 2: (5, 10, 1.0)}
    assert r._render().plain == "de pi  runs 0/3  gen 3-5/9  best 1  15 eval/s  2.0 s"


def test_the_first_of_the_objectives_is_the_problems_objective():
    got = ct.problem_from_args(parse("--objectives", "effort,itae", "--horizon", "5"))
    _same(got, _library_problem(objective=Objective.EFFORT, objectives=(Objective.EFFORT, Objective.ITAE),
                                horizon=5.0))
    assert got.objective is Objective.EFFORT


def test_load_csv_reaches_the_problem(tmp_path):
    import numpy as np
    from agclab.loads import LoadInterpolation

    f = tmp_path / "load.csv"
    f.write_text("t,a1,a2,a3\n0,0,0,0\n1,0.1,0,0\n50,0.1,0,0\n")
    for extra, mode, label in (([], LoadInterpolation.LINEAR, "CSV load.csv"),
                               (["--load-csv-mode", "hold"], LoadInterpolation.HOLD, "CSV load.csv, sample-and-hold")):
        got = ct.problem_from_args(parse("--load-csv", str(f), "--horizon", "5", *extra))
        want = ag.load_csv(f, 3, mode)
        assert got.load.label == want.label == label
        np.testing.assert_array_equal(got.load.times, want.times)
        np.testing.assert_array_equal(got.load.values, want.values)
        np.testing.assert_array_equal(got.load.slopes, want.slopes)


def test_lockstep_one_is_one_run_at_a_time(capsys, monkeypatch):
    seen = _capture(monkeypatch)
    code, out, err = run(capsys, *BASE, "--lockstep", "1", "--json")
    assert code == 0, err
    assert seen["lockstep"] == 1


def test_a_benchmark_command_line_builds_the_same_problem():
    """``agclab benchmark-optimizers`` builds its problem with the same function: its
    namespace has no --objectives, --robust or standards options."""
    args = build_parser().parse_args(["benchmark-optimizers", "--study", "seed-paper", "--controller", "pi",
                                      "--out", "b", "--horizon", "5"])
    _same(ct.problem_from_args(args), _library_problem(objective=Objective.ITAE, horizon=5.0))
