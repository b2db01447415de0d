"""The study commands' command-line layer (issue 19, item 5: the ``cli-studies`` mutation target).

``agclab reproduce``, ``catalogue-study``, ``standards-study``, ``benchmark-optimizers`` and
``robustness``: each command is parsed by :func:`agclab.cli.build_parser`, its study runner is
replaced by a stand-in that records what it was handed (no study, no tuning, no simulation
runs), and the test compares

* the options handed over with the defaults the documentation states (docs/*.md, ``--help``)
  and the library's own options classes, and with the values given on the command line;
* each refusal's whole one-line message (``--OPTION: VALUE; need ...``);
* the one-line summaries and the tables the commands print.

Kernel-free: nothing here compiles or loads a kernel (robustness's ``compile_system`` is a
stand-in too).
"""

from __future__ import annotations

import sys
from types import SimpleNamespace

import pytest

from agclab.cli import build_parser
from agclab.errors import OptionError
from agclab.tuning.bounds import BoundSpec, FixSpec, TuningInputs


def parse(*argv):
    return build_parser().parse_args([str(a) for a in argv])


class _Stop(Exception):
    """Raised by a stand-in after recording what it was handed."""


# --------------------------------------------------------------------------- study_options

#: what every study command hands its options class when no flag is given (docs/*-study.md:
#: the budget None -> the paper's 30/50/100, or the quick one; seed 0; no resume; local
#: processes chosen by the study; progress on a terminal only; PNG and SVG figures)
_DEFAULTS = dict(tuning=TuningInputs(), quick=False, runs=None, pop=None, generations=None, seed=0,
                 resume=False, workers=None, dask=None, progress=None, formats=("png", "svg"))


@pytest.mark.parametrize("cmd, out", [("reproduce", "results/seed-paper"), ("catalogue-study", "results/catalogue"),
                                      ("standards-study", "results/standards")])
def test_study_options_defaults(cmd, out):
    from agclab.cli.reproduce import study_options

    assert study_options(parse(cmd)) == dict(_DEFAULTS, out=out)


def test_study_options_every_flag():
    from agclab.cli.reproduce import study_options

    a = parse("reproduce", "--quick", "--runs", 3, "--pop", 7, "--generations", 2, "--seed", 5, "--out", "o/x",
              "--resume", "--workers", 2, "--no-svg", "--no-progress", "--bounds", "Kp=0:2", "--fix", "Ki=0.5")
    assert study_options(a) == dict(tuning=TuningInputs(bounds=(BoundSpec("Kp", 0.0, 2.0, "--bounds 'Kp=0:2'"),),
                                                         fixed=(FixSpec("Ki", 0.5, "--fix 'Ki=0.5'"),)),
                                    quick=True, runs=3, pop=7, generations=2, seed=5, out="o/x", resume=True,
                                    workers=2, dask=None, progress=False, formats=("png",))
    b = study_options(parse("catalogue-study", "--dask", "local"))
    assert (b["dask"], b["workers"], b["progress"], b["formats"]) == ("local", None, None, ("png", "svg"))


def test_workers_and_dask_are_exclusive(capsys):
    with pytest.raises(SystemExit) as ex:
        parse("standards-study", "--workers", 2, "--dask", "local")
    assert ex.value.code == 2
    assert "argument --dask: not allowed with argument --workers" in capsys.readouterr().err


# --------------------------------------------------------------------------- reproduce


def _findings(*holds, prefix=""):
    return [{"claim": f"{prefix}claim {i}", "holds": h, "id": f"c{i}"} for i, h in enumerate(holds)]


def test_reproduce_hands_its_options_and_prints_one_line(monkeypatch, capsys):
    import agclab.reproduce as rp
    from agclab.cli.reproduce import cmd_reproduce

    seen = []

    def stand_in(o):
        seen.append(o)
        return {"mode": "quick", "run_info": {"wall_s": 12.4},
                "findings": _findings(True, False, None, True, True)
                + _findings(True, True, prefix="(not in the paper) ")}

    monkeypatch.setattr(rp, "reproduce", stand_in)
    assert cmd_reproduce(parse("reproduce", "--quick", "--structures", "native", "--out", "r")) == 0
    assert seen == [rp.ReproduceOptions(structures="native", **dict(_DEFAULTS, quick=True, out="r"))]
    assert capsys.readouterr().out == ("agclab reproduce: quick study in 12 s; 3/5 of the paper's claims hold; "
                                       "report: r/report.html\n")
    cmd_reproduce(parse("reproduce"))
    # --structures defaults to None (the study picks: shared with --quick, native otherwise)
    assert seen[1] == rp.ReproduceOptions(**dict(_DEFAULTS, out="results/seed-paper"))
    assert seen[1].structures is None and rp.ReproduceOptions().out == "results/seed-paper"
    assert capsys.readouterr().out.endswith("; report: results/seed-paper/report.html\n")


# --------------------------------------------------------------------------- catalogue-study


@pytest.mark.parametrize("fo, phrase", [(None, "may or may not beat"), (True, "beats"), (False, "does not beat")])
def test_catalogue_hands_its_options_and_prints_one_line(monkeypatch, capsys, fo, phrase):
    import agclab.catalogue as cat
    from agclab.cli.catalogue import cmd_catalogue

    seen = []

    def stand_in(o):
        seen.append(o)
        return {"mode": "custom", "run_info": {"wall_s": 3.6},
                "findings": [{"id": "a", "holds": True}, {"id": "fopid_vs_fpid", "holds": fo},
                             {"id": "b", "holds": None}, {"id": "c", "holds": True}]}

    monkeypatch.setattr(cat, "catalogue_study", stand_in)
    assert cmd_catalogue(parse("catalogue-study", "--runs", 2, "--horizon", 20, "--dt", 0.02, "--alpha", 0.1,
                               "--out", "c")) == 0
    assert seen == [cat.CatalogueOptions(horizon=20.0, dt=0.02, alpha=0.1, **dict(_DEFAULTS, runs=2, out="c"))]
    held = 2 + (fo is True)
    assert capsys.readouterr().out == (f"agclab catalogue-study: custom study in 4 s; {held}/4 claims hold; "
                                       f"FOPID {phrase} FPID; report: c/report.html\n")


def _handed(monkeypatch, module, runner, cmd, *argv):
    """What ``cmd(parse(*argv))`` hands ``module.runner`` (replaced by a stand-in that stops there)."""
    seen = []

    def stand_in(o):
        seen.append(o)
        raise _Stop

    monkeypatch.setattr(module, runner, stand_in)
    with pytest.raises(_Stop):
        cmd(parse(*argv))
    return seen


def test_catalogue_defaults_are_the_documented_ones(monkeypatch):
    import agclab.catalogue as cat
    from agclab.cli.catalogue import cmd_catalogue

    seen = _handed(monkeypatch, cat, "catalogue_study", cmd_catalogue, "catalogue-study")
    # docs/catalogue-study.md: the paper's 50 s step, dt 0.01 s, alpha 0.05
    assert seen == [cat.CatalogueOptions(horizon=50.0, dt=0.01, alpha=0.05, **dict(_DEFAULTS, out="results/catalogue"))]
    assert seen[0] == cat.CatalogueOptions(tuning=TuningInputs())


# --------------------------------------------------------------------------- standards-study


def test_periods():
    from agclab.cli.standards_study import _periods

    assert _periods("2,4") == (2.0, 4.0) and type(_periods("2,4")) is tuple
    assert _periods(" 2 , ,0.5,") == (2.0, 0.5)
    assert _periods("6") == (6.0,)
    assert _periods(",") == () and _periods("") == ()      # refused by the options (no cycle)
    for bad in ("2,x", "2;4", "x"):
        with pytest.raises(OptionError) as ex:
            _periods(bad)
        assert str(ex.value) == f"--agc-periods: {bad!r}; need comma-separated AGC cycles in s, e.g. 2,4"


def _standards_result(*ts_verdicts, holds=(True, True, None)):
    fs = [{"id": f"x{i}", "holds": h, "verdict": "-"} for i, h in enumerate(holds)]
    fs += [{"id": f"survives_itae_tuned_ts{t}", "holds": v == "survives", "verdict": v} for t, v in ts_verdicts]
    return {"mode": "quick", "run_info": {"wall_s": 349.5}, "findings": fs}


def test_standards_study_hands_its_options_and_prints_one_line(monkeypatch, capsys):
    import agclab.standards_study as ss
    from agclab.cli.standards_study import cmd_standards_study

    seen = []

    def stand_in(o):
        seen.append(o)
        return _standards_result(("2", "survives"), ("4", "does not survive"))

    monkeypatch.setattr(ss, "standards_study", stand_in)
    assert cmd_standards_study(parse(
        "standards-study", "--quick", "--horizon", 600, "--agc-periods", "4", "--dt", 0.02, "--load-seed", 3,
        "--interconnection", "western", "--epsilon1", 0.03, "--epsilon10", 0.01, "--alpha", 0.1,
        "--out", "s")) == 0
    assert seen == [ss.StandardsStudyOptions(horizon=600.0, dt=0.02, agc_periods=(4.0,), load_seed=3,
                                             interconnection="western", epsilon1=0.03, epsilon10=0.01, alpha=0.1,
                                             **dict(_DEFAULTS, quick=True, out="s"))]
    assert capsys.readouterr().out == (
        "agclab standards-study: quick study in 350 s; 3/5 claims hold; the ITAE ranking survives CPS1 "
        "(T_s 2 s: survives; T_s 4 s: does not survive); report: s/report.html\n")


def test_standards_study_defaults_are_the_documented_ones(monkeypatch):
    import agclab.standards_study as ss
    from agclab.cli.standards_study import cmd_standards_study

    seen = _handed(monkeypatch, ss, "standards_study", cmd_standards_study, "standards-study")
    # docs/standards-study.md: an hour (3600 s), T_s 2 and 4 s, load seed 0, the Eastern
    # Interconnection's epsilon1 (None: the interconnection's), epsilon10 0.0073 Hz, alpha 0.05
    assert seen == [ss.StandardsStudyOptions(horizon=3600.0, dt=0.01, agc_periods=(2.0, 4.0), load_seed=0,
                                             interconnection="eastern", epsilon1=None, epsilon10=0.0073, alpha=0.05,
                                             **dict(_DEFAULTS, out="results/standards"))]
    assert seen[0] == ss.StandardsStudyOptions(tuning=TuningInputs())


# --------------------------------------------------------------------------- benchmark-optimizers

_BENCH = ("benchmark-optimizers", "--study", "seed-paper", "--controller", "pi", "--out")


def _bench_result():
    ranks = {"de": 1.25, "cma": 1.75}
    return {"problem": {"objective": "itae"}, "budget": 5050, "runs": 2, "ranking": ["de", "cma"],
            "optimizers": [{"label": "de", "summary": {"best": 0.351574, "median": 0.37251, "iqr": 0.0123456,
                                                       "worst": None}, "wall_s": {"median": 1.234}},
                           {"label": "cma", "summary": {"best": 0.4, "median": 0.5, "iqr": 0.0, "worst": 0.6},
                            "wall_s": {"median": 2.0}}],
            "friedman": {"mean_ranks": ranks, "statistic": 3.14159, "p_value": 0.0123, "note": "2 runs only"},
            "run_info": {"wall_s": 61.7}}


@pytest.fixture
def bench(monkeypatch, tmp_path):
    """benchmark-optimizers with stand-ins for the problem, the benchmark and the report."""
    import agclab.cli.tune as tune
    import agclab.tuning.benchmark as bm
    import agclab.tuning.benchmark_report as rep

    seen = {}

    def problem(args):
        seen["problem_args"] = args
        seen["the_problem"] = SimpleNamespace(compiled=SimpleNamespace(controllers=[SimpleNamespace(name="pi"),
                                                                     SimpleNamespace(name="fpid")]))
        return seen["the_problem"]

    def benchmark(problem, specs, **kw):
        seen.update(problem=problem, specs=specs, kw=kw)
        return _bench_result()

    def report(R, out, formats):
        seen["report"] = (out, formats)
        seen["report_R"] = R

    monkeypatch.setattr(tune, "problem_from_args", problem)
    monkeypatch.setattr(bm, "benchmark_optimizers", benchmark)
    monkeypatch.setattr(rep, "write_report", report)
    monkeypatch.setattr(sys, "argv", ["agclab", "benchmark-optimizers", "--out", "my dir"])
    monkeypatch.setenv("COLUMNS", "300")     # rich's width: the summary's lines are not wrapped
    seen["out"] = str(tmp_path / "b")
    return seen


def test_benchmark_hands_the_documented_defaults(bench, capsys):
    from agclab.cli.benchmark import cmd_benchmark
    from agclab.tuning.optimizer import settings_for

    out = bench["out"]
    assert cmd_benchmark(parse(*_BENCH, out)) == 0
    # docs/benchmarks.md: de,pso,nevergrad:NGOpt,pymoo:GA,cma; 30 runs; 5050 evaluations; NP 50
    labels = ["de", "pso", "nevergrad:NGOpt", "pymoo:GA", "cma"]
    assert bench["specs"] == [settings_for(lab, pop_size=50, max_evaluations=5050) for lab in labels]
    assert bench["kw"] == dict(runs=30, seed=0, out=out, resume=False, workers=None, dask=None, lockstep=1,
                               reporter=None, alpha=0.05, command="agclab benchmark-optimizers --out 'my dir'")
    assert bench["report"] == (out, ("png", "svg"))
    assert bench["problem"] is bench["the_problem"] and bench["report_R"] == _bench_result()
    assert capsys.readouterr().out.splitlines()[-1] == f"report: {out}/report.html (62 s)"


def test_benchmark_hands_every_option(bench, monkeypatch):
    from agclab.cli.benchmark import cmd_benchmark
    from agclab.tuning.optimizer import settings_for

    out = bench["out"]
    cmd_benchmark(parse(*_BENCH, out, "--optimizers", " de, ,cma ", "--runs", 1, "--max-evaluations", 8,
                        "--pop", 4, "--seed", 4, "--resume", "--workers", 1, "--lockstep", 1, "--alpha", 0.2,
                        "--no-svg"))
    assert bench["specs"] == [settings_for(lab, pop_size=4, max_evaluations=8) for lab in ("de", "cma")]
    kw = bench["kw"]
    assert (kw["runs"], kw["seed"], kw["resume"], kw["workers"], kw["lockstep"], kw["alpha"]) == (1, 4, True, 1, 1, 0.2)
    assert bench["report"] == (out, ("png",))
    cmd_benchmark(parse(*_BENCH, out, "--dask", "local", "--lockstep", 3))
    assert (bench["kw"]["dask"], bench["kw"]["workers"], bench["kw"]["lockstep"]) == ("local", None, 3)


def test_benchmark_budget_of_one_is_accepted(bench, monkeypatch):
    import agclab.tuning.optimizer as opt
    from agclab.cli.benchmark import cmd_benchmark

    monkeypatch.setattr(opt, "settings_for", lambda lab, **kw: (lab, kw))
    cmd_benchmark(parse(*_BENCH, bench["out"], "--optimizers", "de", "--runs", 1, "--max-evaluations", 1,
                        "--pop", 1, "--workers", 1, "--lockstep", 1))
    assert bench["specs"] == [("de", dict(pop_size=1, max_evaluations=1))]
    assert (bench["kw"]["runs"], bench["kw"]["workers"], bench["kw"]["lockstep"]) == (1, 1, 1)


def test_benchmark_reporter_on_a_terminal(bench, monkeypatch):
    import agclab.cli.tune as tune
    from agclab.cli.benchmark import cmd_benchmark

    made = []
    monkeypatch.setattr(tune, "LiveReporter", lambda label: made.append(label) or label)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    cmd_benchmark(parse(*_BENCH, bench["out"], "--ipfc"))
    assert bench["kw"]["reporter"]("de") == "de fpid,pi+ipfc"
    cmd_benchmark(parse(*_BENCH, bench["out"]))
    assert bench["kw"]["reporter"]("cma") == "cma fpid,pi"


@pytest.mark.parametrize("argv, message", [
    (["--runs", "0"], "--runs: 0; need an integer >= 1"),
    (["--pop", "0"], "--pop: 0; need an integer >= 1"),
    (["--max-evaluations", "0"], "--max-evaluations: 0; need an integer >= 1"),
    (["--workers", "0"], "--workers: 0; need an integer >= 1"),
    (["--lockstep", "0"], "--lockstep: 0; need an integer >= 1"),
    (["--optimizers", " , "], "--optimizers: name at least one optimiser, e.g. de,pso,cma"),
])
def test_benchmark_refusals(bench, argv, message):
    from agclab.cli.benchmark import cmd_benchmark

    with pytest.raises(OptionError) as ex:
        cmd_benchmark(parse(*_BENCH, bench["out"], *argv))
    assert str(ex.value) == message
    assert "kw" not in bench and "problem_args" not in bench


def test_benchmark_bounds_text_is_refused_before_the_problem(bench):
    from agclab.cli.benchmark import cmd_benchmark
    from agclab.errors import AgclabError

    with pytest.raises(AgclabError, match="--bounds"):
        cmd_benchmark(parse(*_BENCH, bench["out"], "--bounds", "zz"))
    assert "problem_args" not in bench and "kw" not in bench


def test_benchmark_summary(capsys, monkeypatch):
    from agclab.cli.benchmark import _print_summary

    monkeypatch.setenv("COLUMNS", "200")

    _print_summary(_bench_result(), "out/b")
    text = capsys.readouterr().out
    lines = [ln.rstrip() for ln in text.splitlines()]
    # the title, the columns (numbers right-aligned), one row per optimiser
    assert lines[0].strip() == "ITAE after 5,050 evaluations, 2 runs each"
    assert lines[2] == "┃ optimiser ┃    best ┃  median ┃      IQR ┃    worst ┃ mean rank ┃ median wall/run (s) ┃"
    assert lines[4] == "│        de │ 0.35157 │ 0.37251 │ 0.012346 │ unstable │      1.25 │                1.23 │"
    assert lines[5] == "│       cma │     0.4 │     0.5 │        0 │      0.6 │      1.75 │                2.00 │"
    assert lines[-2] == "Friedman chi2 = 3.142, p = 0.0123 (2 runs only); lowest median: de"
    assert lines[-1] == "report: out/b/report.html (62 s)"
    R = _bench_result()
    R["friedman"].pop("note")
    _print_summary(R, "o")
    assert "Friedman chi2 = 3.142, p = 0.0123; lowest median: de\n" in capsys.readouterr().out
    R["friedman"]["p_value"] = None
    _print_summary(R, "o")
    assert "Friedman" not in capsys.readouterr().out


# --------------------------------------------------------------------------- robustness


def test_percent_list():
    from agclab.cli.robustness import _percent_list

    assert _percent_list("-50,-25,25,50", "--changes") == [-0.5, -0.25, 0.25, 0.5]
    assert _percent_list(" 10 , ,-99.5,", "--changes") == [0.1, -0.995]
    assert _percent_list("0", "--changes") == [0.0]
    for bad in ("x", "10,y", "5%"):
        with pytest.raises(OptionError) as ex:
            _percent_list(bad, "--changes")
        assert str(ex.value) == f"--changes: {bad!r}; expected comma-separated percentages such as -50,-25,25,50"
    for bad in ("-100", "-150", "50,-100", "", ",", "nan", "inf", "-inf"):
        with pytest.raises(OptionError) as ex:
            _percent_list(bad, "--what")
        assert str(ex.value) == f"--what: {bad!r}; every change must be a number above -100"


@pytest.fixture
def rob(monkeypatch):
    """robustness with stand-ins for the compilation and the study: records the study's inputs."""
    import agclab.cli.robustness as cr
    import agclab.compiled as comp
    import agclab.robustness as rb

    seen = {}

    def compile_system(system, spec, **kw):
        seen["compile"] = kw
        seen["compile_args"] = (system, spec)
        return SimpleNamespace(system=system)

    def study(cs, x, load, **kw):
        seen.update(kw)
        seen["compile_facts"] = seen.pop("compile")["facts"]
        seen.pop("compile_args"), seen.pop("params_args")
        raise _Stop

    monkeypatch.setattr(comp, "compile_system", compile_system)
    monkeypatch.setattr(rb, "robustness_study", study)
    monkeypatch.setattr(cr, "params_from_args", lambda *a: seen.setdefault("params_args", a) and "x")
    return seen


def test_robustness_hands_the_documented_defaults(rob):
    from agclab.cli.robustness import cmd_robustness
    from agclab.objectives import Objective

    with pytest.raises(_Stop):
        cmd_robustness(parse("robustness", "--controller", "pi"))
    # docs/robustness.md: every parameter, -50/-25/+25/+50 %, 10,000 plants within +-25 %,
    # seed 0, ITAE, the metrics of every plant, the 2 % band, 50 s at 0.01 s
    assert rob == dict(objective=Objective.parse("itae"), params=None, changes=[-0.5, -0.25, 0.25, 0.5],
                       samples=10000, spread=0.25, seed=0, horizon=50.0, dt=0.01, metrics=True,
                       metric_samples=None, band=None, compile_facts=False)


def test_robustness_compiles_the_plant_and_controller_of_the_command(monkeypatch):
    """``compile_system`` gets the system, the controllers, the storage and the sources the
    command line names (agclab.cli.common's own readers), ``params_from_args`` the label."""
    import agclab.cli.common as common
    import agclab.cli.robustness as cr
    import agclab.compiled as comp
    import agclab.robustness as rb

    seen = {}

    def compile_system(system, spec, **kw):
        seen["compile"] = (system, spec, kw)
        return "cs"

    def params(*a):
        seen["params"] = a
        return "x"

    def study(cs, x, load, **kw):
        seen["study"] = (cs, x, load)
        raise _Stop

    monkeypatch.setattr(comp, "compile_system", compile_system)
    monkeypatch.setattr(cr, "params_from_args", params)
    monkeypatch.setattr(rb, "robustness_study", study)
    argv = ("robustness", "--study", "seed-paper", "--controller", "fpid", "--ipfc", "--storage", "rfb",
            "--load", "random", "--seed", 3)
    with pytest.raises(_Stop):
        cr.cmd_robustness(parse(*argv))
    a = parse(*argv)
    system = common.system_from_args(a)
    spec = common.controllers_from_args(a, system)
    plant, storage, sources = common.plant_from_args(a, system)
    # the plant itself (with its RFB in every area), not only its name
    assert seen["compile"][1] == spec and seen["compile"][0] == plant
    assert plant != system and seen["compile"][0].name == plant.name
    assert seen["compile"][2].keys() == {"facts", "storage", "sources"} and seen["compile"][2]["facts"] is True
    assert seen["compile"][2]["storage"] == storage and storage is not None
    assert seen["compile"][2]["sources"] == sources
    label = common.controller_label(spec, plant)
    assert seen["params"][1:] == ("cs", seen["compile"][0], label, True) and label == "fpid"
    assert seen["study"][:2] == ("cs", "x")


def test_robustness_hands_every_option(rob):
    from agclab.cli.common import parse_band
    from agclab.cli.robustness import cmd_robustness
    from agclab.objectives import Objective

    with pytest.raises(_Stop):
        cmd_robustness(parse("robustness", "--controller", "pi", "--ipfc", "--objective", "iae", "--vary", " Tg, ,R",
                             "--changes=-50,50", "--samples", 0, "--spread", 0, "--mc-seed", 7, "--horizon", 20,
                             "--dt", 0.02, "--no-metrics", "--metric-samples", 0, "--band", "5%"))
    assert rob == dict(objective=Objective.parse("iae"), params=("Tg", "R"), changes=[-0.5, 0.5], samples=0,
                       spread=0.0, seed=7, horizon=20.0, dt=0.02, metrics=False, metric_samples=0,
                       band=parse_band("5%"), compile_facts=True)
    with pytest.raises(_Stop):
        cmd_robustness(parse("robustness", "--controller", "pi", "--spread", 99.5, "--metric-samples", 3))
    assert (rob["spread"], rob["metric_samples"], rob["compile_facts"]) == (0.995, 3, False)


@pytest.mark.parametrize("argv, message", [
    (["--samples", "-1"], "--samples: -1; need an integer >= 0"),
    (["--metric-samples", "-1"], "--metric-samples: -1; need an integer >= 0"),
    (["--spread", "100"], "--spread: 100.0; need a percentage in [0, 100)"),
    (["--spread", "-0.5"], "--spread: -0.5; need a percentage in [0, 100)"),
    (["--spread", "nan"], "--spread: nan; need a percentage in [0, 100)"),
    (["--changes=-100"], "--changes: '-100'; every change must be a number above -100"),
    (["--changes", "a"], "--changes: 'a'; expected comma-separated percentages such as -50,-25,25,50"),
])
def test_robustness_refusals(rob, argv, message):
    from agclab.cli.robustness import cmd_robustness

    with pytest.raises(OptionError) as ex:
        cmd_robustness(parse("robustness", "--controller", "pi", *argv))
    assert str(ex.value) == message
    assert rob == {}


def test_robustness_ipfc_without_facts(rob):
    from agclab.cli.robustness import cmd_robustness

    with pytest.raises(OptionError) as ex:
        cmd_robustness(parse("robustness", "--study", "two-area-nonreheat", "--controller", "pi", "--ipfc"))
    assert str(ex.value) == "--ipfc: the system 'two-area-nonreheat' has no FACTS devices"
    assert rob == {}


def _rob_doc(mc_samples=32, finite=True, worst=None, ipfc=True):
    oat = [{"param": None, "change": 0.0, "objective": 0.67, "stable": True},
           {"param": "Tg", "change": -0.5, "objective": 0.612344, "stable": True},
           {"param": "Tg", "change": 0.5, "objective": 9.9, "stable": False},
           {"param": "B", "change": -0.25, "objective": 0.8, "stable": True}]
    return {"system": "seed-paper", "controller": "fpid", "ipfc": ipfc, "objective": "itae", "nominal": 0.670123,
            "settings": {"params": ["Tg", "B"], "varied_entries": 4},
            "one_at_a_time": oat,
            "monte_carlo": {"samples": mc_samples, "unstable": 2,
                            "objectives": {"itae": {"finite": finite, "mean": 0.66, "median": 0.664, "p95": 1.18,
                                                    "max": 2.5}}},
            "worst": worst or {"study": "oat", "param": "Tg", "change": 0.5, "value": None, "stable": False}}


def test_robustness_print(capsys, monkeypatch):
    from agclab.cli.robustness import _print

    monkeypatch.setenv("COLUMNS", "200")     # rich's width: no line wrapped

    _print(_rob_doc(), parse("robustness", "--vary", "Tg,B", "--spread", 30, "--out", "rob"))
    lines = [ln.rstrip() for ln in capsys.readouterr().out.splitlines()]
    assert lines[0] == "seed-paper: FPID + FACTS, nominal ITAE = 0.67012"
    assert lines[1] == "varies: Tg, B (4 plant entries)"
    assert lines[2].strip() == "one at a time: ITAE"
    # a column per change (sorted), a row per parameter in the study's order; "-" where a
    # parameter was not changed by that much, "unstable" where the plant was
    assert lines[4] == "┃ parameter ┃    -50% ┃ -25% ┃     +50% ┃"
    assert lines[6] == "│ Tg        │ 0.61234 │    - │ unstable │"
    assert lines[7] == "│ B         │       - │  0.8 │        - │"
    assert len(lines) == 12
    assert lines[-3] == ("Monte Carlo: 32 plants (+-30 %), 2 unstable; ITAE mean 0.66, median 0.664, p95 1.18, "
                         "max 2.5")
    assert lines[-2] == "worst case: Tg +50%: ITAE = unstable (unstable)"
    assert lines[-1] == "wrote rob/robustness.json and robustness.png"


def test_robustness_print_variants(capsys, monkeypatch):
    from agclab.cli.robustness import _print

    monkeypatch.setenv("COLUMNS", "200")

    _print(_rob_doc(mc_samples=0, ipfc=False, worst={"study": "mc", "sample": 17, "value": 1.5, "stable": True}),
           parse("robustness"))
    lines = [ln.rstrip() for ln in capsys.readouterr().out.splitlines()]
    assert lines[0] == "seed-paper: FPID, nominal ITAE = 0.67012"
    assert lines[1] == ("varies: Tg, B (4 plant entries; every parameter of the areas, the units present and the "
                        "lines)")
    assert not any(ln.startswith("Monte Carlo") for ln in lines)
    assert lines[-1] == "worst case: Monte Carlo sample 17: ITAE = 1.5"
    _print(_rob_doc(finite=False), parse("robustness"))
    lines = [ln.rstrip() for ln in capsys.readouterr().out.splitlines()]
    assert "Monte Carlo: 32 plants (+-25 %), 2 unstable; none stable" in lines
    assert not any(ln.startswith("wrote") for ln in lines)


@pytest.fixture
def rob_out(monkeypatch):
    """robustness to its output: the study's stand-in returns a result whose ``to_dict`` is a
    small document; the plot's stand-in records where it was asked to draw."""
    import matplotlib.figure

    import agclab.cli.robustness as cr
    import agclab.compiled as comp
    import agclab.plot_robustness as pr
    import agclab.robustness as rb

    seen = {"units": [], "plots": [], "printed": [], "print_args": []}
    result = SimpleNamespace(to_dict=lambda units: seen["units"].append(units) or {"objective": "itae", "nominal": 0.5})
    monkeypatch.setattr(comp, "compile_system", lambda system, spec, **kw: SimpleNamespace(system=system))
    monkeypatch.setattr(rb, "robustness_study", lambda *a, **kw: result)
    monkeypatch.setattr(cr, "params_from_args", lambda *a: "x")
    monkeypatch.setattr(pr, "robustness_plot", lambda res, path: seen["plots"].append((res, path))
                        or matplotlib.figure.Figure())
    monkeypatch.setattr(cr, "_print", lambda doc, args: seen["printed"].append(doc) or seen["print_args"].append(args))
    seen["result"] = result
    return seen


def test_robustness_writes_and_prints_the_document(rob_out, tmp_path, capsys):
    import json

    from agclab.cli.robustness import cmd_robustness

    out = tmp_path / "rob"
    # docs/robustness.md: robustness.json and robustness.png in --out; --json prints one object
    assert cmd_robustness(parse("robustness", "--controller", "pi", "--ipfc", "--units", "mw", "--json",
                                "--out", out)) == 0
    doc = {"objective": "itae", "nominal": 0.5, "system": "seed-paper", "controller": "pi", "ipfc": True}
    assert capsys.readouterr().out == json.dumps(doc) + "\n"
    assert (out / "robustness.json").read_text() == json.dumps(doc, indent=2) + "\n"
    assert rob_out["plots"] == [(rob_out["result"], out / "robustness.png")]
    from agclab.units import Units

    assert rob_out["units"] == [Units.MW] and rob_out["printed"] == []
    assert cmd_robustness(parse("robustness", "--controller", "pi")) == 0
    assert rob_out["printed"] == [dict(doc, ipfc=False)] and capsys.readouterr().out == ""
    assert [a.controller for a in rob_out["print_args"]] == ["pi"]   # the command's own options
    assert len(rob_out["plots"]) == 1 and rob_out["units"][1] in (None, Units.PU)


def test_robustness_table_keeps_a_parameter_changed_once(capsys, monkeypatch):
    """The first parameter of the one-at-a-time study, changed by one amount only, has its row
    (the nominal row, the first of ``one_at_a_time``, is the only one left out)."""
    from agclab.cli.robustness import _print

    monkeypatch.setenv("COLUMNS", "200")
    doc = _rob_doc()
    doc["one_at_a_time"] = [doc["one_at_a_time"][0], doc["one_at_a_time"][3], *doc["one_at_a_time"][1:3]]
    _print(doc, parse("robustness"))
    lines = [ln.rstrip() for ln in capsys.readouterr().out.splitlines()]
    assert lines[6] == "│ B         │       - │  0.8 │        - │"
    assert lines[7] == "│ Tg        │ 0.61234 │    - │ unstable │"


# --------------------------------------------------------------------------- help texts


def _subparser(cmd):
    import argparse

    top = build_parser()
    sub = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    return sub, sub.choices[cmd]


@pytest.mark.parametrize("cmd, module", [("reproduce", "agclab.reproduce.study"),
                                         ("catalogue-study", "agclab.catalogue.study"),
                                         ("standards-study", "agclab.standards_study.study")])
def test_quick_help_states_the_budget_the_study_runs(cmd, module):
    """``--quick``, ``--runs``, ``--pop`` and ``--generations`` say in ``--help`` the quick
    budget the study module runs (the CLI writes the numbers again so that building the
    parser imports no study)."""
    import importlib

    b = importlib.import_module(module).QUICK_BUDGET
    helps = {a.dest: a.help for a in _subparser(cmd)[1]._actions}
    assert f"({b.runs} runs, NP {b.pop}, {b.generations} generations" in helps["quick"]
    assert helps["runs"].endswith(f"(default 30, the paper's; quick {b.runs})")
    assert helps["pop"].endswith(f"population size (default 50; quick {b.pop})")
    assert helps["generations"].endswith(f"generations (default 100; quick {b.generations})")


@pytest.mark.parametrize("cmd, module, fn", [("reproduce", "reproduce", "add_reproduce_parser"),
                                             ("catalogue-study", "catalogue", "add_catalogue_parser"),
                                             ("standards-study", "standards_study", "add_standards_study_parser"),
                                             ("benchmark-optimizers", "benchmark", "add_benchmark_parser"),
                                             ("robustness", "robustness", "add_robustness_parser")])
def test_study_command_help_is_the_docstring_of_its_parser_function(cmd, module, fn):
    """docs/architecture.md: a subcommand's one-line help (``agclab --help``) is the first
    paragraph of its ``add_<name>_parser`` docstring, its description the others."""
    import importlib
    import inspect

    doc = getattr(importlib.import_module(f"agclab.cli.{module}"), fn).__doc__
    paras = [" ".join(t.split()) for t in inspect.cleandoc(doc).split("\n\n") if t.strip()]
    assert len(paras) >= 2
    sub, p = _subparser(cmd)
    assert p.description == " ".join(paras[1:])
    assert next(a.help for a in sub._choices_actions if a.dest == cmd) == paras[0]


def test_robustness_json_is_strict(rob_out, tmp_path):
    """docs/robustness.md: ``--json`` and ``robustness.json`` are strict JSON; a NaN in the
    document (there should be none: non-finite values are null) is an error, never a bare
    ``NaN`` token in the output."""
    from agclab.cli.robustness import cmd_robustness

    rob_out["result"].to_dict = lambda units: {"objective": "itae", "nominal": float("nan")}
    with pytest.raises(ValueError, match="JSON compliant"):
        cmd_robustness(parse("robustness", "--controller", "pi", "--json"))
    with pytest.raises(ValueError, match="JSON compliant"):
        cmd_robustness(parse("robustness", "--controller", "pi", "--out", tmp_path / "r"))


def test_robustness_varies_line_is_not_wrapped(capsys, monkeypatch):
    """The "varies:" line (a long list of parameters) is one line on a narrow terminal too
    (``soft_wrap``), so that it can be read back and copied into ``--vary``."""
    from agclab.cli.robustness import _print

    monkeypatch.setenv("COLUMNS", "40")
    _print(_rob_doc(), parse("robustness"))
    lines = capsys.readouterr().out.splitlines()
    varies = [ln for ln in lines if ln.startswith("varies:")]
    assert varies == ["varies: Tg, B (4 plant entries; every parameter of the areas, the units present and the "
                      "lines)"]


def test_robustness_on_the_areas_own_controllers(monkeypatch, tmp_path):
    """Without ``--controller``: a built-in study that names no controller is refused with the
    areas it lacks; a ``--config`` file whose areas have ``[areas.controller]`` tables runs
    with those (no spec) and is labelled by them (``pi,i,pi``)."""
    from pathlib import Path

    import agclab
    import agclab.cli.robustness as cr
    import agclab.compiled as comp
    import agclab.robustness as rb

    with pytest.raises(OptionError, match=r"^--controller is required: the system 'seed-paper' names no "
                                          r"controller for area1, area2, area3 "):
        cr.cmd_robustness(parse("robustness"))

    text = (Path(agclab.__file__).parent / "data" / "seed-paper.toml").read_text()
    for i, kind in enumerate(("pi", "i", "pi")):            # a controller table after each area's R
        head, sep, rest = text.partition(f'name = "area{i + 1}"')
        text = head + sep + rest.replace("R = 2.4\n", f'R = 2.4\n  [areas.controller]\n  kind = "{kind}"\n', 1)
    f = tmp_path / "own.toml"
    f.write_text(text)
    seen = {}

    def compile_system(system, spec, **kw):
        seen["spec"] = spec
        return "cs"

    def params(*a):
        seen["label"] = a[3]
        raise _Stop

    monkeypatch.setattr(comp, "compile_system", compile_system)
    monkeypatch.setattr(cr, "params_from_args", params)
    monkeypatch.setattr(rb, "robustness_study", lambda *a, **kw: pytest.fail("no study"))
    with pytest.raises(_Stop):
        cr.cmd_robustness(parse("robustness", "--config", f))
    assert seen == {"spec": None, "label": "pi,i,pi"}
