"""Tuning bounds and fixed parameters (issue 24 item 1) and rank tests at too few runs (item 3).

What is checked:

* ``--bounds NAME=LO:HI`` / ``--fix NAME=VALUE`` (names or globs) and the TOML file's
  ``[tuning.bounds]`` / ``[tuning.fixed]`` tables set exactly the bounds and fixed values of
  the problem tuned, the command line overriding the file name by name;
* every refusal's full text: malformed text, a name or glob that matches nothing (with the
  closest names), LO >= HI, a bound or a fixed value outside the parameter's valid range, a
  name both bounded and fixed, every parameter fixed, a bad ``[tuning]`` table; on the
  command line each is one line on stderr with exit status 2 and no traceback;
* the issue's done-when contract: ``agclab tune --study seed-paper --controller pi --ipfc
  --bounds 'area*.KI=0:5' --fix 'ipfc*.T=0.1' --runs 2 --pop 20 --generations 10 --json
  --out DIR`` writes a best.json whose ``ipfc1.T``, ``ipfc2.T``, ``ipfc3.T`` are exactly 0.1
  and whose KI values lie in [0, 5], it and summary.json record the bounds and fixed values,
  and ``simulate --params-file DIR/best.json`` gives its objective (to 1e-12 relative: the
  tuning kernel integrates only ITAE, simulate all seven objectives);
* ``--resume`` on that folder with other bounds is refused in one line naming what differs;
* a rank test with fewer than 5 runs per group, or an exact test that cannot reach alpha,
  carries the note "too few runs (n = 3) for this test" and is never significant.
"""

from __future__ import annotations

import json

import pytest

import agclab as ag
from agclab.cli import main
from agclab.config import load_tuning
from agclab.errors import AgclabError, BoundsError, ConfigError
from agclab.tuning.bounds import BoundSpec, FixSpec, TuningInputs, apply_inputs
from agclab.tuning.problem import build_problem

NAMES = ("area1.KP, area1.KI, area2.KP, area2.KI, area3.KP, area3.KI, ipfc1.T, ipfc1.ka, ipfc1.kb, ipfc2.T, "
         "ipfc2.ka, ipfc2.kb, ipfc3.T, ipfc3.ka, ipfc3.kb")


@pytest.fixture(scope="module")
def pi_ipfc():
    return build_problem(ag.load_builtin("seed-paper"), ag.PI, facts=True)


def cli_error(capsys, *argv) -> str:
    """The one stderr line of a refused command (exit status 2, no traceback)."""
    rc = main(list(argv))
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err
    return err.rstrip("\n")


def bnd(text, lo, hi):
    return BoundSpec(text.split("=")[0], lo, hi, f"--bounds {text!r}")


def fix(text, v):
    return FixSpec(text.split("=")[0], v, f"--fix {text!r}")


# ----------------------------------------------------------------------------- what they set
def test_globs_set_bounds_and_fixed_values(pi_ipfc):
    p, r = apply_inputs(pi_ipfc, [TuningInputs(bounds=(bnd("area*.KI=0:5", 0.0, 5.0),),
                                               fixed=(fix("ipfc*.T=0.1", 0.1),))])
    assert "ipfc1.T" not in p.names and len(p.names) == 12
    assert {n: (lo, hi) for n, lo, hi in zip(p.names, p.lower, p.upper) if n.endswith(".KI")} == \
        {"area1.KI": (0.0, 5.0), "area2.KI": (0.0, 5.0), "area3.KI": (0.0, 5.0)}
    assert {n: (lo, hi) for n, lo, hi in zip(p.names, p.lower, p.upper) if n.endswith(".KP")} == \
        {"area1.KP": (0.0, 2.0), "area2.KP": (0.0, 2.0), "area3.KP": (0.0, 2.0)}
    full = p.full_params(p.lower)
    assert [full[f"ipfc{i}.T"] for i in (1, 2, 3)] == [0.1, 0.1, 0.1]
    assert r.fixed == {"ipfc1.T": 0.1, "ipfc2.T": 0.1, "ipfc3.T": 0.1}
    assert p.describe()["requested"] == ["--bounds 'area*.KI=0:5'", "--fix 'ipfc*.T=0.1'"]
    assert "requested" not in pi_ipfc.describe()  # a study without requests describes itself as before


def test_toml_table_and_the_command_line_overriding_it(tmp_path, pi_ipfc):
    f = tmp_path / "sys.toml"
    f.write_text('[[areas]]\n[tuning.bounds]\n"area*.KI" = [0.0, 5.0]\n"ipfc1.ka" = [0.5, 1.5]\n'
                 '[tuning.fixed]\n"ipfc*.T" = 0.2\n')
    toml = load_tuning(f)
    assert toml.bounds[0] == BoundSpec("area*.KI", 0.0, 5.0, f'{f}: tuning.bounds."area*.KI"')
    ag.load_system(f)  # the system loads with its [tuning] table
    cli = TuningInputs(bounds=(bnd("area1.KI=0:3", 0.0, 3.0), bnd("ipfc2.T=0.1:1", 0.1, 1.0)),
                       fixed=(fix("ipfc1.ka=1.2", 1.2),))
    p, r = apply_inputs(pi_ipfc, [toml, cli])
    assert r.bounds == {"area1.KI": (0.0, 3.0), "area2.KI": (0.0, 5.0), "area3.KI": (0.0, 5.0),
                        "ipfc2.T": (0.1, 1.0)}
    assert r.fixed == {"ipfc1.T": 0.2, "ipfc3.T": 0.2, "ipfc1.ka": 1.2}


# ----------------------------------------------------------------------------- every refusal
@pytest.mark.parametrize("inputs, message", [
    (TuningInputs(bounds=(bnd("area*.Kx=0:5", 0.0, 5.0),)),
     "--bounds 'area*.Kx=0:5': 'area*.Kx' matches no decision variable of this study; closest: area3.KP, area3.KI, "
     f"area2.KP; the decision variables are {NAMES} (globs such as 'area*.KI' work)"),
    (TuningInputs(bounds=(bnd("area1.Ki=0:5", 0.0, 5.0),)),
     "--bounds 'area1.Ki=0:5': 'area1.Ki' matches no decision variable of this study; closest: area1.KI, area3.KI, "
     f"area2.KI; the decision variables are {NAMES} (globs such as 'area*.KI' work)"),
    (TuningInputs(bounds=(bnd("ipfc*.T=0:2", 0.0, 2.0),)),
     "--bounds 'ipfc*.T=0:2': ipfc1.T's lower bound 0 is outside its valid range > 0 (s, device time constant); "
     "give bounds within > 0 (default 0.02:2)"),
    (TuningInputs(bounds=(bnd("area1.KI=5:0", 5.0, 0.0),)),
     "--bounds 'area1.KI=5:0': the lower bound 5 is not below the upper bound 0; give LO < HI (NAME=LO:HI), or fix "
     "the parameter with NAME=VALUE"),
    (TuningInputs(bounds=(bnd("area1.KI=1:1", 1.0, 1.0),)),
     "--bounds 'area1.KI=1:1': the lower bound 1 is not below the upper bound 1; give LO < HI (NAME=LO:HI), or fix "
     "the parameter with NAME=VALUE"),
    (TuningInputs(fixed=(fix("ipfc2.T=-1", -1.0),)),
     "--fix 'ipfc2.T=-1': ipfc2.T = -1 is outside its valid range > 0 (s, device time constant); give a value > 0"),
    (TuningInputs(bounds=(bnd("ipfc*.T=0.1:1", 0.1, 1.0),), fixed=(fix("ipfc1.T=0.3", 0.3),)),
     "--bounds 'ipfc*.T=0.1:1': ipfc1.T is also fixed (--fix 'ipfc1.T=0.3'); a parameter is either bounded "
     "(tuned) or fixed: drop one of the two"),
    (TuningInputs(fixed=(fix("*=0.3", 0.3),)),
     f"--fix '*=0.3': every tuned parameter would be fixed ({NAMES}); leave at least one to tune"),
])
def test_refusals_name_the_parameter_and_what_is_allowed(pi_ipfc, inputs, message):
    with pytest.raises(BoundsError) as ei:
        apply_inputs(pi_ipfc, [inputs])
    assert str(ei.value) == message


def test_python_api_checks_the_valid_range(pi_ipfc):
    with pytest.raises(BoundsError) as ei:
        build_problem(ag.load_builtin("seed-paper"), ag.PI, facts=True,
                      bounds={"ipfc1.T": (0.0, 2.0)})
    assert str(ei.value) == ("bounds: 'ipfc1.T' lower bound 0 is outside its valid range > 0 (s, device time "
                             "constant); give bounds within > 0")


@pytest.mark.parametrize("argv, message", [
    (["--bounds", "area1.KI"], "agclab tune: error: --bounds 'area1.KI': expected NAME=LO:HI (a decision-vector "
                               "name or a glob, then two numbers), e.g. --bounds 'area*.KI=0:5'"),
    (["--bounds", "area1.KI=0-5"], "agclab tune: error: --bounds 'area1.KI=0-5': expected NAME=LO:HI (a "
                                   "decision-vector name or a glob, then two numbers), e.g. --bounds 'area*.KI=0:5'"),
    (["--fix", "ipfc*.T=fast"], "agclab tune: error: --fix 'ipfc*.T=fast': expected NAME=VALUE (a decision-vector "
                                "name or a glob, then a number), e.g. --fix 'ipfc*.T=0.1'"),
    (["--bounds", "area1.KI=0:inf"], "agclab tune: error: --bounds 'area1.KI=0:inf': LO and HI must be finite "
                                     "numbers, got 0.0:inf"),
    (["--fix", "ipfc1.T=0"], "agclab tune: error: --fix 'ipfc1.T=0': ipfc1.T = 0 is outside its valid range > 0 "
                             "(s, device time constant); give a value > 0"),
])
def test_command_line_refusals_are_one_line(capsys, argv, message):
    err = cli_error(capsys, "tune", "--study", "seed-paper", "--controller", "pi", "--ipfc", "--runs", "1", *argv)
    assert err == message


@pytest.mark.parametrize("table, message", [
    ('[tuning]\nbound = 1\n', "tuning: unknown key 'bound'; did you mean 'bounds'? allowed: bounds, fixed"),
    ('[tuning.bounds]\n"area1.KI" = 5\n', 'tuning.bounds."area1.KI": expected [LO, HI] (two numbers), got 5'),
    ('[tuning.bounds]\n"area1.KI" = [0, "5"]\n', "tuning.bounds.\"area1.KI\"[2]: expected a number, got '5'"),
    ('[tuning.bounds]\n"area1.KI" = ["0", 5]\n"area*.KP" = 1\n[tuning.fixed]\nx = true\n',
     "3 errors:\n  tuning.bounds.\"area1.KI\"[1]: expected a number, got '0'\n"
     "  tuning.bounds.\"area*.KP\": expected [LO, HI] (two numbers), got 1\n  tuning.fixed.x: expected a number, got True"),
    ('[tuning.fixed]\nx = true\n', "tuning.fixed.x: expected a number, got True"),
])
def test_toml_table_refusals(tmp_path, table, message):
    f = tmp_path / "sys.toml"
    f.write_text("[[areas]]\n" + table)
    with pytest.raises(ConfigError) as ei:
        ag.load_system(f)
    assert str(ei.value) == f"{f}: {message}"


def test_a_toml_bound_that_matches_nothing_is_refused_naming_the_file(tmp_path, capsys):
    from agclab.builtin import _study_text

    f = tmp_path / "sys.toml"
    f.write_text(_study_text("seed-paper") + '\n[tuning.bounds]\n"area*.K9" = [0.0, 5.0]\n')
    err = cli_error(capsys, "tune", "--config", str(f), "--controller", "pi", "--runs", "1", "--no-facts")
    assert err == (f"agclab tune: error: {f}: tuning.bounds.\"area*.K9\": 'area*.K9' matches no decision variable "
                   "of this study; closest: area3.KP, area3.KI, area2.KP; the decision variables are area1.KP, "
                   "area1.KI, area2.KP, area2.KI, area3.KP, area3.KI (globs such as 'area*.KI' work)")


# ----------------------------------------------------------------------------- the done-when contract
@pytest.fixture(scope="module")
def done_when(tmp_path_factory):
    out = tmp_path_factory.mktemp("dw") / "study"
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["tune", "--study", "seed-paper", "--controller", "pi", "--ipfc", "--bounds", "area*.KI=0:5",
                   "--fix", "ipfc*.T=0.1", "--runs", "2", "--pop", "20", "--generations", "10", "--json",
                   "--out", str(out), "--workers", "1"])
    assert rc == 0
    return out, json.loads(buf.getvalue())


def test_done_when_best_json_holds_the_fixed_values_and_the_bounds(done_when, capsys):
    out, d = done_when
    best = json.loads((out / "best.json").read_text())
    assert [best[f"ipfc{i}.T"] for i in (1, 2, 3)] == [0.1, 0.1, 0.1]
    assert all(0.0 <= best[f"area{i}.KI"] <= 5.0 for i in (1, 2, 3))
    rec = {"bounds": {**{f"area{i}.{g}": [0.0, 2.0 if g == "KP" else 5.0] for i in (1, 2, 3) for g in ("KP", "KI")},
                      **{f"ipfc{i}.{g}": [0.0, 2.0] for i in (1, 2, 3) for g in ("ka", "kb")}},
           "fixed": {"ipfc1.T": 0.1, "ipfc2.T": 0.1, "ipfc3.T": 0.1},
           "requested": ["--bounds 'area*.KI=0:5'", "--fix 'ipfc*.T=0.1'"]}
    assert best["tuning"]["bounds"] == rec["bounds"] and best["tuning"] == rec
    summary = json.loads((out / "summary.json").read_text())
    assert summary["tuning"] == rec and d["tuning"] == rec
    # simulate --params-file reads best.json (its "tuning" record skipped) and gives its objective
    assert main(["simulate", "--study", "seed-paper", "--controller", "pi", "--ipfc", "--params-file",
                 str(out / "best.json"), "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)
    assert sim["objectives"]["itae"] == pytest.approx(summary["best"]["objective"], rel=1e-12, abs=0)


def test_resume_with_other_bounds_is_refused_naming_them(done_when, capsys):
    out, _ = done_when
    err = cli_error(capsys, "tune", "--study", "seed-paper", "--controller", "pi", "--ipfc", "--bounds",
                    "area*.KI=0:3", "--runs", "2", "--pop", "20", "--generations", "10", "--out", str(out),
                    "--resume", "--workers", "1")
    assert err == (f"agclab tune: error: {out}: the folder holds a study tuned with other bounds or fixed values: "
                   "area1.KI bounds [0, 5] there, bounds [0, 3] now; area2.KI bounds [0, 5] there, bounds [0, 3] now; "
                   "area3.KI bounds [0, 5] there, bounds [0, 3] now; ipfc1.T fixed at 0.1 there, bounds [0.02, 2] "
                   "now; and 2 more. Use another --out folder, or the same --bounds/--fix (and [tuning] table) to "
                   "resume.")


# ----------------------------------------------------------------------------- rank tests at too few runs
def test_mann_whitney_at_three_runs_is_never_significant():
    from agclab.tuning.compare import compare_values

    c = compare_values([1.0, 2.0, 3.0], [4.0, 5.0, 6.0])
    assert c.note == "too few runs (n = 3) for this test" and c.significant is False and c.better is None
    assert c.verdict() == ("Mann-Whitney U = 0, p = 0.1 (two-sided, n = 3 and 3); P(A < B) = 1.000, rank-biserial "
                           "r = +1.000 (large). No conclusion at alpha = 0.05: too few runs (n = 3) for this test.")
    assert c.to_dict()["note"] == "too few runs (n = 3) for this test"
    five = compare_values([1.0, 2.0, 3.0, 4.0, 5.0], [6.0, 7.0, 8.0, 9.0, 10.0])
    assert five.note is None and five.significant and five.better == "a"


def test_an_exact_test_that_cannot_reach_alpha_says_so():
    from agclab.tuning.compare import compare_values, mann_whitney_min_p, too_few_runs

    assert mann_whitney_min_p(5, 5) == 2 / 252
    assert too_few_runs([5, 5], 0.001, mann_whitney_min_p(5, 5)) == (
        "too few runs (n = 5) for this test: its smallest possible p is 0.00794, not below alpha = 0.001")
    c = compare_values([1.0, 2.0, 3.0, 4.0, 5.0], [6.0, 7.0, 8.0, 9.0, 10.0], alpha=0.001)
    assert c.significant is False


def test_a_catalogue_claim_never_holds_on_a_test_with_too_few_runs():
    from agclab.catalogue.findings import verdict_of

    c = {"median_a": 1.0, "median_b": 2.0, "better": None, "note": "too few runs (n = 3) for this test"}
    assert verdict_of(c) is None
