"""The command line's parsing, refusals and output, checked at the level a mutant changes
(issue 19, item 5: ``python tools/mutation.py cli``; docs/testing.md explains the run and
every surviving mutant).

Each test compares with an expectation written here independently of the code: the
message a user is documented to get (one line, exit status 2, naming the option and
what to give instead), an option's documented default (``--help``, README), a value
worked out by hand (a stride, a bias sum, the paper's gains), or the library's own
answer for the same request (the CLI must add nothing and drop nothing).  None of them
compiles a kernel beyond the seed-paper PI/I loops the rest of the CLI tests load
anyway, so the mutation run can afford them on every mutant.
"""

from __future__ import annotations

import argparse
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import agclab as ag
from agclab.components.storage.common import StorageInput
from agclab.cli import _error_lines, _one_line_warnings, main
from agclab.cli import common as c
from agclab.cli import simulate as cs
from agclab.errors import (AgclabWarning, BoundsError, ConfigError, OptionError, ParameterError)


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def ns(**kw):
    return argparse.Namespace(**kw)


SEED = ag.load_builtin("seed-paper")
SEED_TOML = (Path(ag.__file__).parent / "data" / "seed-paper.toml").read_text()


# --------------------------------------------------------------------------- one line, exit 2

def test_one_line_escapes_control_characters_and_keeps_the_rest():
    """A typed argument's line breaks and tabs are shown as escapes (the error stays one
    line); spaces and printable non-ASCII text are kept as typed."""
    assert c.one_line("a\nb\tc d é") == "a\\nb\\tc d é"
    assert c.one_line(ValueError("x\ry")) == "x\\ry"
    assert c.one_line("") == ""


def test_usage_error_is_one_line_with_the_prog_and_status_2(capsys):
    """argparse's own errors (a missing value, an invalid choice) come out as the single
    line ``agclab COMMAND: error: ...`` and exit status 2, without argparse's usage block."""
    with pytest.raises(SystemExit) as ex:
        main(["simulate", "--dt"])
    assert ex.value.code == 2
    assert capsys.readouterr().err == "agclab simulate: error: argument --dt: expected one argument\n"
    with pytest.raises(SystemExit) as ex:
        main(["simulate", "--load", "x\ny"])
    assert ex.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("agclab simulate: error: argument --load: invalid choice: 'x\\ny'")


def test_tune_and_benchmark_need_a_system(capsys):
    """``tune`` and ``benchmark-optimizers`` have no default system: without ``--study`` or
    ``--config`` argparse refuses the call (status 2) before any work."""
    from agclab.cli import build_parser

    for cmd, rest in (("tune", []), ("benchmark-optimizers", ["--out", "b"])):
        with pytest.raises(SystemExit) as ex:
            build_parser().parse_args([cmd, *rest])
        assert ex.value.code == 2
        assert capsys.readouterr().err == (f"agclab {cmd}: error: one of the arguments --study --config "
                                           "is required\n")


def test_the_top_level_parser(capsys):
    """``agclab`` alone and an unknown command are refused with status 2 naming
    ``COMMAND``; ``--version`` prints ``agclab VERSION``; every subcommand runs its own
    ``cmd_*`` function."""
    from agclab.cli import build_parser
    from agclab.cli.benchmark import cmd_benchmark
    from agclab.cli.catalogue import cmd_catalogue
    from agclab.cli.linear import cmd_linear
    from agclab.cli.network import cmd_network
    from agclab.cli.reproduce import cmd_reproduce
    from agclab.cli.robustness import cmd_robustness
    from agclab.cli.standards_study import cmd_standards_study
    from agclab.cli.studies import cmd_studies
    from agclab.cli.tune import cmd_compare, cmd_tune

    with pytest.raises(SystemExit) as ex:
        main([])
    assert ex.value.code == 2
    assert capsys.readouterr().err == "agclab: error: the following arguments are required: COMMAND\n"
    with pytest.raises(SystemExit) as ex:
        main(["simulat"])
    assert ex.value.code == 2
    assert capsys.readouterr().err.startswith("agclab: error: argument COMMAND: invalid choice: 'simulat' "
                                              "(choose from 'simulate', 'tune', ")
    with pytest.raises(SystemExit) as ex:
        main(["--version"])
    assert ex.value.code == 0
    assert capsys.readouterr().out == f"agclab {ag.__version__}\n"
    p = build_parser()
    for argv, func in ((["tune", "--study", "seed-paper"], cmd_tune), (["compare", "a", "b"], cmd_compare),
                       (["benchmark-optimizers", "--study", "seed-paper", "--out", "b"], cmd_benchmark),
                       (["reproduce"], cmd_reproduce), (["catalogue-study"], cmd_catalogue),
                       (["standards-study"], cmd_standards_study), (["robustness"], cmd_robustness),
                       (["linear"], cmd_linear), (["network"], cmd_network), (["studies"], cmd_studies)):
        assert p.parse_args(argv).func is func, argv[0]


def test_user_error_is_printed_as_one_line_naming_the_command(capsys):
    """An AgclabError: ``agclab COMMAND: error: MESSAGE`` on stderr, nothing on stdout, status 2."""
    code, out, err = run(capsys, "simulate", "--controller", "pi", "--band", "zz")
    assert (code, out) == (2, "")
    assert err == ("agclab simulate: error: --band 'zz': use a percentage such as 2% or 5%, or abs:VALUE "
                   "such as abs:0.0005\n")


def test_the_errors_of_one_file_are_a_count_then_one_indented_line_each(capsys, tmp_path):
    """Several errors of one TOML file: ``FILE: N errors:`` then each ``  field: detail``
    (docs: the errors of one file together)."""
    e1 = ConfigError("must be > 0", field="areas[1].Tg")
    e2 = ConfigError("unknown key", field="areas[2].zz")
    both = ConfigError.collected([e1, e2], source="f.toml")
    assert _error_lines(both) == ["f.toml: 2 errors:", "areas[1].Tg: must be > 0", "areas[2].zz: unknown key"]
    assert _error_lines(e1) == ["areas[1].Tg: must be > 0"]
    assert _error_lines(ConfigError("a\nb")) == ["a\\nb"]
    f = tmp_path / "two.toml"
    body = SEED_TOML.replace("Tg = 0.08", "Tg = -1.0", 1).replace("Tg = 0.08", "Tg = -2.0", 1)
    f.write_text(body)
    code, out, err = run(capsys, "simulate", "--controller", "pi", "--config", str(f))
    lines = err.splitlines()
    assert code == 2 and out == ""
    assert lines[0] == f"agclab simulate: error: {f}: 2 errors:"
    assert lines[1:] == ["  areas[1] (area1).Tg: must be > 0, got -1.0", "  areas[2] (area2).Tg: must be > 0, got -2.0"]


def test_agclab_warnings_are_one_line_each_and_others_unchanged(capsys):
    """An AgclabWarning is printed as ``agclab COMMAND: warning: MESSAGE`` (one line, every
    time it is raised); other warnings keep Python's own format."""
    seen = []
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = lambda m, cat, *a, **k: seen.append((cat, str(m)))
        with _one_line_warnings("tune"):
            warnings.warn(AgclabWarning("moved\naside"))
            warnings.warn(AgclabWarning("moved\naside"))
            warnings.warn(UserWarning("plain"))
    err = capsys.readouterr().err
    assert err == "agclab tune: warning: moved\\naside\n" * 2
    assert seen == [(UserWarning, "plain")]


def test_memory_error_is_one_line_with_what_to_ask_for(capsys, monkeypatch):
    """A failed allocation: status 2 and the documented advice (a shorter --horizon, a
    larger --stride, fewer --samples, --runs or --pop)."""
    def boom(args):
        raise MemoryError("cannot allocate 9 GiB")

    monkeypatch.setattr(cs, "simulate_command", boom)
    code, out, err = run(capsys, "simulate", "--controller", "pi")
    assert code == 2
    assert err == ("agclab simulate: error: not enough memory (cannot allocate 9 GiB); ask for less (a shorter "
                   "--horizon, a larger --stride, fewer --samples, --runs or --pop)\n")
    monkeypatch.setattr(cs, "simulate_command", lambda a: (_ for _ in ()).throw(MemoryError()))
    code, out, err = run(capsys, "simulate", "--controller", "pi")
    assert code == 2 and "not enough memory (MemoryError)" in err


def test_ctrl_c_is_status_130(capsys, monkeypatch):
    """Ctrl-C while a command runs: exit status 130 (the shell's 128 + SIGINT), a line on stderr."""
    def stop(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cs, "simulate_command", stop)
    code, out, err = run(capsys, "simulate", "--controller", "pi")
    assert (code, err) == (130, "agclab: interrupted\n")
    from agclab._procs import Terminated

    def term(args):
        raise Terminated(15)

    monkeypatch.setattr(cs, "simulate_command", term)
    code, out, err = run(capsys, "simulate", "--controller", "pi")
    assert (code, err) == (143, "agclab: terminated (SIGTERM)\n")


def test_main_returns_the_commands_status(capsys, monkeypatch):
    """``main`` returns 0 for a command that succeeds (``agclab studies``), a command's own
    non-zero status as it is, and prints the command's AgclabWarnings as one line naming it."""
    code, out, err = run(capsys, "studies")
    assert code == 0 and err == ""
    monkeypatch.setattr(cs, "cmd_simulate", lambda args: 3)
    assert run(capsys, "simulate", "--controller", "pi")[0] == 3

    def warn(args):
        warnings.warn(AgclabWarning("record moved aside"))
        return 0

    monkeypatch.setattr(cs, "cmd_simulate", warn)
    code, out, err = run(capsys, "simulate", "--controller", "pi")
    assert code == 0 and err == "agclab simulate: warning: record moved aside\n"


# --------------------------------------------------------------------------- parsers of values

def test_parse_band():
    """``--band``: ``2%``/``5%`` of max|y| or ``abs:VALUE`` (case and spaces ignored)."""
    from agclab.metrics import BandKind, SettlingBand

    assert c.parse_band("2%") == SettlingBand(BandKind.RELATIVE, 0.02)
    assert c.parse_band(" 5% ") == SettlingBand(BandKind.RELATIVE, 0.05)
    assert c.parse_band("ABS:0.0005") == SettlingBand(BandKind.ABSOLUTE, 0.0005)
    assert c.parse_band("10%") == SettlingBand(BandKind.RELATIVE, 0.1)
    assert c.parse_band("0.5%") == SettlingBand(BandKind.RELATIVE, 0.005)
    assert c.parse_band("abs:1.5") == SettlingBand(BandKind.ABSOLUTE, 1.5)
    for bad in ("abs:", "x%", "2", "abs:x", "rel:2"):
        with pytest.raises(OptionError) as e:
            c.parse_band(bad)
        assert str(e.value) == (f"--band {bad!r}: use a percentage such as 2% or 5%, or abs:VALUE such as "
                                "abs:0.0005")


def test_parse_bound_and_fix():
    """``--bounds NAME=LO:HI`` and ``--fix NAME=VALUE``: the name stripped, the numbers as
    floats, and ``where`` quoting the option as typed; anything else refused with the form."""
    from agclab.tuning.bounds import BoundSpec, FixSpec, TuningInputs

    assert c.parse_bound(" area*.KI = 0 : 5 ") == BoundSpec("area*.KI", 0.0, 5.0, "--bounds ' area*.KI = 0 : 5 '")
    assert c.parse_bound("a=1e-3:2", flag="--x") == BoundSpec("a", 0.001, 2.0, "--x 'a=1e-3:2'")
    for bad in ("a", "a=1", "=0:1", " =0:1", "a=x:1", "a=0:y", "a=0:1:2", "a0:1", "a=:1", "a=1:", "a=b=0:1"):
        with pytest.raises(BoundsError) as e:
            c.parse_bound(bad)
        assert str(e.value) == (f"--bounds {bad!r}: expected NAME=LO:HI (a decision-vector name or a glob, "
                                "then two numbers), e.g. --bounds 'area*.KI=0:5'")
    assert c.parse_fix(" ipfc*.T = 0.1") == FixSpec("ipfc*.T", 0.1, "--fix ' ipfc*.T = 0.1'")
    assert c.parse_fix("a=-2", flag="--y") == FixSpec("a", -2.0, "--y 'a=-2'")
    for bad in ("a", "=1", " =1", "a=", "a=x", "a1", "a=b=1"):
        with pytest.raises(BoundsError) as e:
            c.parse_fix(bad)
        assert str(e.value) == (f"--fix {bad!r}: expected NAME=VALUE (a decision-vector name or a glob, then a "
                                "number), e.g. --fix 'ipfc*.T=0.1'")
    with pytest.raises(BoundsError, match=r"^--bounds 'a\\n=1': expected"):
        c.parse_bound("a\n=1")
    got = c.tuning_inputs_from_args(ns(bounds=["a=0:1", "b=2:3"], fix=["c=4"]))
    assert got == TuningInputs(bounds=(BoundSpec("a", 0.0, 1.0, "--bounds 'a=0:1'"),
                                       BoundSpec("b", 2.0, 3.0, "--bounds 'b=2:3'")),
                               fixed=(FixSpec("c", 4.0, "--fix 'c=4'"),))
    assert c.tuning_inputs_from_args(ns()) == TuningInputs()
    assert c.tuning_layers(ns(bounds=None, fix=["c=4"])) == (TuningInputs(fixed=(FixSpec("c", 4.0, "--fix 'c=4'"),)),)


def test_tuning_layers_put_the_files_table_below_the_command_line(tmp_path):
    """--config's [tuning] table first (lowest precedence), then --bounds/--fix."""
    from agclab.config import load_tuning
    from agclab.tuning.bounds import FixSpec, TuningInputs

    f = tmp_path / "t.toml"
    f.write_text(SEED_TOML)
    got = c.tuning_layers(ns(config=str(f), bounds=None, fix=["c=4"]))
    assert got == (load_tuning(str(f)), TuningInputs(fixed=(FixSpec("c", 4.0, "--fix 'c=4'"),)))
    assert c.tuning_layers(ns(bounds=None, fix=None)) == (TuningInputs(),)


def test_finite_or_none():
    """Strict JSON has no NaN or infinity: those (and None) become null, others a float."""
    assert c.finite_or_none(None) is None
    assert c.finite_or_none(float("nan")) is None
    assert c.finite_or_none(float("inf")) is None and c.finite_or_none(-math.inf) is None
    v = c.finite_or_none(np.float32(2.5))
    assert v == 2.5 and type(v) is float
    assert c.finite_or_none(3) == 3.0 and type(c.finite_or_none(3)) is float


def test_display_label_capitalises_the_built_ins_only():
    """A built-in controller in capitals (PI, FOPID); a user's class and unknown words as written."""
    assert c.display_label("pi") == "PI"
    assert c.display_label("fopid") == "FOPID"
    assert c.display_label("pi,examples/my_pi.py:MyPI,fpid") == "PI,examples/my_pi.py:MyPI,FPID"
    assert c.display_label("Pi") == "Pi"


def test_controller_label():
    """The output names ``--controller``'s spec by its label, else its name; without one,
    the areas' controller if all share it, else theirs joined by commas."""
    class Spec:
        name = "pid"
        label = None

    assert c.controller_label(Spec(), SEED) == "pid"
    Spec.label = "examples/my_pi.py:MyPI"
    assert c.controller_label(Spec(), SEED) == "examples/my_pi.py:MyPI"

    class A:
        def __init__(self, n):
            self.controller = type("C", (), {"name": n})()

    same = type("S", (), {"areas": [A("pi"), A("pi"), A("pi")]})()
    mixed = type("S", (), {"areas": [A("pi"), A("fpid"), A("pi")]})()
    assert c.controller_label(None, same) == "pi"
    assert c.controller_label(None, mixed) == "pi,fpid,pi"
    one = type("S", (), {"areas": [A("pid")]})()
    assert c.controller_label(None, one) == "pid"


# --------------------------------------------------------------------------- options to objects

def test_facts_note_only_for_a_users_file_with_facts_left_out():
    """The note (docs: a --config file with [[facts]] gets it unless --facts or --no-facts)."""
    note = c.facts_note(ns(ipfc=None, config="my.toml"), SEED)
    assert note == ("note: my.toml declares FACTS devices ipfc1, ipfc2, ipfc3; they are left out of this run "
                    "(add --facts to include them, --no-facts to silence this note)")
    assert c.facts_note(ns(ipfc=False, config="my.toml"), SEED) is None
    assert c.facts_note(ns(ipfc=True, config="my.toml"), SEED) is None
    assert c.facts_note(ns(ipfc=None, config=None), SEED) is None            # a built-in study
    assert c.facts_note(ns(ipfc=None), SEED) is None
    # a command without the --facts/--no-facts pair (no args.ipfc) has nothing to suggest
    assert c.facts_note(ns(config="my.toml"), SEED) is None
    assert c.facts_note(ns(ipfc=None, config="my.toml"), SEED.replace(facts=())) is None


def test_system_from_args_prints_the_note_once_on_stderr(capsys, tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SEED_TOML)
    system = c.system_from_args(ns(config=str(f), ipfc=None, command="linear"))
    assert system.n_areas == 3
    err = capsys.readouterr().err
    assert err == f"agclab linear: {c.facts_note(ns(ipfc=None, config=str(f)), system)}\n"
    c.system_from_args(ns(config=str(f), ipfc=None))
    assert capsys.readouterr().err.startswith("agclab: note: ")
    assert c.system_from_args(ns(study=None)).name == "seed-paper"              # the documented default
    assert c.system_from_args(ns()).name == "seed-paper"                        # a command without --study
    assert c.system_from_args(ns(study="two-area-nonreheat", config=None)).name == "two-area-nonreheat"


def test_plant_from_args_storage_options():
    """``--storage KIND|none``, ``--storage-input df|ace``, ``--storage-pmax PU``,
    ``--no-sources`` (docs: each refusal names the option and what it accepts)."""
    res = ag.load_builtin("seed-paper-res")
    base = dict(storage=None, storage_input=None, storage_pmax=None, no_sources=False, agc_period=None, dt=0.01)
    s, storage, sources = c.plant_from_args(ns(**base), res)
    assert storage is True and sources is True and s.storage == res.storage
    # a namespace without the plant options (a command that does not add them): the system as it is
    s, storage, sources = c.plant_from_args(ns(), res)
    assert (storage, sources) == (True, True) and s.storage == res.storage
    s, storage, sources = c.plant_from_args(ns(**{**base, "storage": " None ", "no_sources": True}), res)
    assert storage is False and sources is False
    s, storage, _ = c.plant_from_args(ns(**{**base, "storage": "bess"}), SEED)
    assert storage is True and [(d.name, d.kind.__name__) for d in s.storage] == [("bess1", "BESS"), ("bess2", "BESS"), ("bess3", "BESS")]
    with pytest.raises(OptionError) as e:
        c.plant_from_args(ns(**{**base, "storage": "zz"}), SEED)
    assert str(e.value).startswith("--storage: ") and str(e.value).endswith("; or 'none'")
    s, _, _ = c.plant_from_args(ns(**{**base, "storage": "bess", "storage_input": " ACE", "storage_pmax": 0.0}), SEED)
    assert [d.given() for d in s.storage] == [{"input": StorageInput.ACE, "Pmax": 0.0}] * 3
    s, _, _ = c.plant_from_args(ns(**{**base, "storage_pmax": 0.25}), res)      # the input left as each device's
    assert [d.given() for d in s.storage] == [{**d.given(), "Pmax": 0.25} for d in res.storage]
    with pytest.raises(OptionError) as e:
        c.plant_from_args(ns(**{**base, "storage": "none", "storage_pmax": 0.1}), res)
    assert str(e.value) == ("--storage-input/--storage-pmax: no storage device in the loop (--storage none); "
                            "put one in with --storage KIND")
    with pytest.raises(OptionError) as e:
        c.plant_from_args(ns(**{**base, "storage_input": "df"}), SEED)
    assert str(e.value) == ("--storage-input/--storage-pmax: no storage device in the loop (study 'seed-paper' "
                            "has no [[storage]]); put one in with --storage KIND")
    with pytest.raises(OptionError) as e:
        c.plant_from_args(ns(**{**base, "storage": "bess", "storage_input": "freq"}), SEED)
    assert str(e.value) == ("--storage-input: 'freq'; allowed: df (the area's frequency deviation) or ace "
                            "(its area control error)")
    for bad in (-0.1, math.nan, math.inf):
        with pytest.raises(OptionError) as e:
            c.plant_from_args(ns(**{**base, "storage": "bess", "storage_pmax": bad}), SEED)
        assert str(e.value) == (f"--storage-pmax: {bad!r}; need a finite limit >= 0, pu of the area's capacity "
                                "(0: no limit)")


def test_agc_period_option():
    """``--agc-period S``: a finite number >= 0 (0: continuous), a whole multiple of --dt."""
    base = dict(storage=None, storage_input=None, storage_pmax=None, no_sources=False, dt=0.01, substeps=1)
    s, _, _ = c.plant_from_args(ns(**base, agc_period=2), SEED)
    assert s.agc_period == 2.0 and type(s.agc_period) is float
    s, _, _ = c.plant_from_args(ns(**base, agc_period=0.0), SEED)
    assert s.agc_period == 0.0
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(OptionError) as e:
            c.plant_from_args(ns(**base, agc_period=bad), SEED)
        assert str(e.value) == (f"--agc-period: {bad!r}; need the AGC cycle in seconds, a finite number >= 0 "
                                "(0: continuous AGC), e.g. --agc-period 2")
    with pytest.raises(OptionError) as e:
        c.plant_from_args(ns(**base, agc_period=0.015), SEED)
    assert str(e.value).startswith("--agc-period/--dt: ")
    # the substeps do not change the cycle's check against dt (a multiple of dt, not dt/K)
    s, _, _ = c.plant_from_args(ns(**{**base, "substeps": 4}, agc_period=0.02), SEED)
    assert s.agc_period == 0.02
    with pytest.raises(OptionError):
        c.plant_from_args(ns(**{**base, "substeps": None}, agc_period=0.015), SEED)
    # a command without --dt (linear) takes the cycle unchecked; one without --agc-period
    # keeps the system's own
    plain = {k: v for k, v in base.items() if k not in ("dt", "substeps")}
    s, _, _ = c.plant_from_args(ns(**plain, agc_period=2.5), SEED)
    assert s.agc_period == 2.5
    s, _, _ = c.plant_from_args(ns(**plain), SEED.replace(agc_period=4.0))
    assert s.agc_period == 4.0


def test_controllers_from_args_refusals():
    """A system without controllers needs --controller; a controller option needs one; a
    flag of another controller names the controllers that take it."""
    import dataclasses

    assert all(a.controller is None for a in SEED.areas)
    with pytest.raises(OptionError) as e:
        c.controllers_from_args(ns(controller=None), SEED)
    assert str(e.value) == ("--controller is required: the system 'seed-paper' names no controller for "
                            "area1, area2, area3 (give --controller, or an [areas.controller] table for every "
                            "area in the TOML file)")
    spec = c.controllers_from_args(ns(controller="pi"), SEED)
    own = SEED.replace(areas=tuple(dataclasses.replace(a, controller=spec) for a in SEED.areas))
    assert c.controllers_from_args(ns(controller=None), own) is None
    assert c.controllers_from_args(ns(), own) is None
    with pytest.raises(OptionError) as e:
        c.controllers_from_args(ns(controller=None), own, N=50.0, tune_mf=True)
    assert str(e.value) == ("--N, --tune-mf need(s) --controller (the areas' own controllers take their "
                            "options from the TOML file)")
    half = SEED.replace(areas=(dataclasses.replace(SEED.areas[0], controller=spec), *SEED.areas[1:]))
    with pytest.raises(OptionError, match=r"names no controller for area2, area3 \(give"):
        c.controllers_from_args(ns(controller=None), half)
    with pytest.raises(OptionError) as e:
        c.controllers_from_args(ns(controller="pi"), SEED, N=50.0)
    takers = [n for n in c.CONTROLLER_CHOICES if "N" in {**ag.controller_class(n).declared_parameters(),
                                                         **ag.controller_class(n).declared_options()}]
    assert len(takers) >= 2
    assert str(e.value) == (f"--N applies to --controller {', '.join(takers[:-1])} or {takers[-1]} only "
                            "(a controller that declares N), not to pi")
    with pytest.raises(OptionError) as e:
        c.controllers_from_args(ns(controller="pi"), SEED, tune_mf=True)
    assert str(e.value) == "--tune-mf applies to --controller fpid or fpid3 only (a controller that declares tune_mf), not to pi"
    with pytest.raises(OptionError) as e:
        c.controllers_from_args(ns(controller="pid"), SEED, zz=1)
    assert str(e.value) == "zz applies to --controller none only (a controller that declares zz), not to pid"
    spec = c.controllers_from_args(ns(controller="pid"), SEED, N=50.0)
    assert spec.name == "pid" and spec == ag.controller_spec(ag.controller_class("pid"), N=50.0)
    assert spec != ag.controller_spec(ag.controller_class("pid"))          # the option is passed on


def test_load_csv_mode_needs_a_csv(tmp_path):
    """``--load-csv-mode`` without ``--load-csv`` is refused; with it, hold is sample-and-hold."""
    with pytest.raises(OptionError) as e:
        c.load_csv_from_args(ns(load_csv=None, load_csv_mode="hold"), SEED)
    assert str(e.value) == ("--load-csv-mode hold: needs --load-csv FILE (the named load scenarios have no samples "
                            "to interpolate)")
    assert c.load_csv_from_args(ns(load_csv=None, load_csv_mode=None), SEED) is None
    assert c.load_csv_from_args(ns(), SEED) is None
    f = tmp_path / "l.csv"
    f.write_text("t,a,b,c\n0,0,0,0\n1,0.1,0,0\n")
    from agclab.loads import LoadInterpolation

    for mode, want in ((None, LoadInterpolation.LINEAR), ("hold", LoadInterpolation.HOLD),
                       ("linear", LoadInterpolation.LINEAR)):
        got = c.load_csv_from_args(ns(load_csv=str(f), load_csv_mode=mode), SEED)
        ref = ag.load_csv(f, 3, want)
        t = np.linspace(0, 1, 11)
        np.testing.assert_array_equal(got(t), ref(t))
        assert c.load_from_args(ns(load_csv=str(f), load_csv_mode=mode, load="random", seed=3, horizon=5.0),
                                SEED).label == ref.label


def test_study_load_labels_and_seeds():
    """``--load step`` on a system with its own step is that step (its label says it);
    ``regulation`` uses the system's [regulation]; the others are the paper's with the seed."""
    from agclab.loads import LoadKind

    two = ag.load_builtin("two-area-nonreheat")
    got = c.study_load(LoadKind.STEP, two)
    assert got.label == "step " + "/".join(f"{a:g}" for a in two.step_load) + " pu at t = 0"
    assert got.label == "step 0.1/0 pu at t = 0"
    seeded = c.load_from_args(ns(load="random", seed=7, horizon=20.0), SEED)
    assert seeded.label == ag.paper_load(LoadKind.RANDOM, n_areas=3, seed=7, horizon=20.0).label
    from agclab.regulation import regulation_load

    reg = c.load_from_args(ns(load="regulation", seed=5, horizon=80.0), SEED)
    want = regulation_load(3, seed=5, horizon=80.0, spec=SEED.regulation)
    t = np.linspace(0, 80, 81)
    np.testing.assert_array_equal(reg(t), want(t))
    other = regulation_load(3, seed=6, horizon=80.0, spec=SEED.regulation)
    assert not np.array_equal(reg(t), other(t))
    # a system's own [regulation] settings (docs/sampled-agc.md) are the ones used
    from agclab.config import system_from_dict
    import tomllib

    doc = tomllib.loads(SEED_TOML + "\n[regulation]\nfast_sigma = 0.02\nstep_sigma = 0.05\n")
    mine = system_from_dict(doc)
    assert mine.regulation != SEED.regulation
    got = c.study_load(LoadKind.REGULATION, mine, seed=5, horizon=80.0)
    np.testing.assert_array_equal(got(t), regulation_load(3, seed=5, horizon=80.0, spec=mine.regulation)(t))
    assert not np.array_equal(got(t), reg(t))
    # beyond regulation_load's own default hour, the scenario covers the asked horizon
    long = c.study_load(LoadKind.REGULATION, SEED, seed=5, horizon=4000.0)
    tl = np.array([3500.0, 3700.0, 3990.0])
    np.testing.assert_array_equal(long(tl), regulation_load(3, seed=5, horizon=4000.0, spec=SEED.regulation)(tl))
    assert c.study_load(LoadKind.STEP, SEED).label == ag.paper_load(LoadKind.STEP, n_areas=3).label
    assert c.study_load(LoadKind.RANDOM, two, seed=1, horizon=10.0).n_areas == 2      # one column per area



# --------------------------------------------------------------------------- the decision vector

def _compiled(controller="pi", ipfc=False, system=SEED):
    return ag.compile_system(system, ag.controller_spec(ag.controller_class(controller)), facts=ipfc)


def test_params_default_to_the_papers_gains_on_seed_paper_only():
    """Without --params the seed-paper study takes the paper's Tables 10+11 (PI), 8+9 (I);
    PID (no table) and other systems take the layout's defaults."""
    pi = _compiled("pi")
    x = c.params_from_args(ns(params=None, params_file=None), pi, SEED, "pi", False)
    assert list(x) == [1.9999, 1.9847, 1.5061, 1.7695, 1.8295, 1.1954]          # Table 10
    ii = _compiled("i", ipfc=True)
    x = c.params_from_args(ns(params=None, params_file=None), ii.layout, SEED, "i", True)
    assert list(x) == [1.9391, 1.0153, 1.9972, 1.9999, 1.8819, 1.0027, 1.9999, 0.9999, 1.032,
                       1.9999, 1.9999, 1.341]                                            # Tables 8 + 9
    pid = _compiled("pid")
    x = c.params_from_args(ns(params=None, params_file=None), pid, SEED, "pid", False)
    np.testing.assert_array_equal(x, pid.layout.vector(None))
    two = ag.load_builtin("two-area-nonreheat")
    pi2 = _compiled("pi", system=two)
    x = c.params_from_args(ns(params=None, params_file=None), pi2, two, "pi", False)
    np.testing.assert_array_equal(x, pi2.layout.vector(None))
    res = ag.load_builtin("seed-paper-res")
    pres = ag.compile_system(res, ag.controller_spec(ag.controller_class("pi")), storage=False, sources=False)
    x = c.params_from_args(ns(params=None, params_file=None), pres, res, "pi", False)
    assert list(x[:6]) == [1.9999, 1.9847, 1.5061, 1.7695, 1.8295, 1.1954]      # the same plant
    np.testing.assert_array_equal(x[6:], pres.layout.vector(None)[6:])          # its devices' defaults


def test_params_option_and_its_refusals():
    """``--params V1,V2,...``: empty entries skipped, the count checked against the layout
    (the message lists its names), a value outside its valid range refused with the range."""
    pi = _compiled("pi")
    x = c.params_from_args(ns(params=" 1, 2,,3,4,5,6, ", params_file=None), pi, SEED, "pi", False)
    assert list(x) == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    with pytest.raises(ParameterError) as e:
        c.params_from_args(ns(params="1,2", params_file=None), pi, SEED, "pi", False)
    assert str(e.value) == ("--params: expected 6 values (area1.KP, area1.KI, area2.KP, area2.KI, area3.KP, "
                            "area3.KI), got 2")
    with pytest.raises(ParameterError) as e:
        c.params_from_args(ns(params="1,two", params_file=None), pi, SEED, "pi", False)
    assert str(e.value) == "--params must be comma-separated numbers, got '1,two'"
    fo = _compiled("fopid")
    n = fo.layout.size
    names = list(fo.layout.names)
    i = names.index("area1.lam")
    vals = list(fo.layout.vector(None))
    vals[i] = 1.3
    with pytest.raises(ParameterError) as e:
        c.params_from_args(ns(params=",".join(map(str, vals)), params_file=None), fo, SEED, "fopid", False)
    msg = str(e.value)
    assert msg.startswith("--params: area1.lam = 1.3 is outside its valid range [0, 1] (")
    assert msg.endswith("; give a value in [0, 1]")
    assert len(vals) == n
    # a one-sided range reads "give a value > 0", an interval "give a value in [0, 1]"
    pf = _compiled("pi", ipfc=True)
    w = list(pf.layout.vector(None))
    w[list(pf.layout.names).index("ipfc2.T")] = -5.0
    with pytest.raises(ParameterError) as e:
        c.params_from_args(ns(params=",".join(map(str, w)), params_file=None), pf, SEED, "pi", True)
    assert str(e.value) == ("--params: ipfc2.T = -5 is outside its valid range > 0 (s, device time constant); "
                            "give a value > 0")
    # the layout alone (no compiled system) does not check ranges
    x = c.params_from_args(ns(params=",".join(map(str, vals)), params_file=None), fo.layout, SEED, "fopid", False)
    assert x[i] == 1.3


def test_params_file_forms_and_refusals(tmp_path):
    """``--params-file``: a {name: value} object, a tune result (``best.params``,
    ``params``), best.json with its ``tuning``/``standards`` records; refusals name the file."""
    pi = _compiled("pi")
    a = ns(params=None)
    full = dict(zip(pi.layout.names, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]))
    forms = {"plain": {"area1.KP": 0.7}, "best": {"best": {"params": {"area1.KP": 0.7}}},
             "params": {"params": {"area1.KP": 0.7}, "other": 1},
             "best-plain": {"best": {"area1.KP": 0.7}},
             "bestjson": {"area1.KP": 0.7, "tuning": {"bounds": {}}, "standards": {"cps1": 1}}}
    for name, doc in forms.items():
        f = tmp_path / f"{name}.json"
        f.write_text(json.dumps(doc))
        x = c.params_from_args(ns(params=None, params_file=str(f)), pi.layout, SEED, "pi", False)
        np.testing.assert_array_equal(x, pi.layout.vector({"area1.KP": 0.7}), err_msg=name)
    f = tmp_path / "full.json"
    f.write_text(json.dumps(full))
    assert list(c.params_from_args(ns(params=None, params_file=str(f)), pi, SEED, "pi", False)) == list(full.values())
    bad = {"array.json": ("[1, 2]", "expected a JSON object of named parameters"),
           "nested.json": (json.dumps({"best": {"params": [1]}}), "unknown parameter(s) params; this configuration "
                           "has: area1.KP, area1.KI, area2.KP, area2.KI, area3.KP, area3.KI"),
           "scalar.json": ("3", "expected a JSON object of named parameters"),
           "unknown.json": (json.dumps({"area9.KI": 1, "zz": 2}),
                            "unknown parameter(s) area9.KI, zz; this configuration has: area1.KP, area1.KI, "
                            "area2.KP, area2.KI, area3.KP, area3.KI"),
           "notjson.json": ("{x", "not valid JSON (Expecting property name enclosed in double quotes, line 1)"),
           "deep.json": ("[" * 100000 + "]" * 100000, "not valid JSON (nested too deeply)"),
           "tuningbad.json": (json.dumps({"tuning": 1}), "unknown parameter(s) tuning; this configuration has: "
                              "area1.KP, area1.KI, area2.KP, area2.KI, area3.KP, area3.KI"),
           "standardsbad.json": (json.dumps({"standards": 1}), "unknown parameter(s) standards; this configuration "
                                 "has: area1.KP, area1.KI, area2.KP, area2.KI, area3.KP, area3.KI")}
    for fname, (text, want) in bad.items():
        f = tmp_path / fname
        f.write_text(text)
        with pytest.raises(ParameterError) as e:
            c.params_from_args(ns(params=None, params_file=str(f)), pi, SEED, "pi", False)
        assert str(e.value) == f"{f}: {want}", fname
    big = tmp_path / "big.json"
    with open(big, "wb") as fh:                  # sparse: refused by its size, nothing read
        fh.truncate((64 << 20) + 1)
    with pytest.raises(ParameterError) as e:
        c.params_from_args(ns(params=None, params_file=str(big)), pi, SEED, "pi", False)
    assert str(e.value).startswith(f"{big}: ") and "larger than any parameters file agclab reads" in str(e.value)
    missing = tmp_path / "absent.json"
    with pytest.raises(ParameterError) as e:
        c.params_from_args(ns(params=None, params_file=str(missing)), pi, SEED, "pi", False)
    assert str(e.value) == f"{missing}: cannot read parameters file (No such file or directory)"
    with pytest.raises(ParameterError) as e:
        c.params_from_args(ns(params=None, params_file=str(tmp_path)), pi, SEED, "pi", False)
    assert str(e.value) == f"{tmp_path}: is a folder, not a file; give the parameters file file"
    # a value outside its valid range is refused naming the file it came from
    fo = _compiled("fopid")
    f = tmp_path / "lam.json"
    f.write_text(json.dumps({"area2.lam": 1.5}))
    with pytest.raises(ParameterError) as e:
        c.params_from_args(ns(params=None, params_file=str(f)), fo, SEED, "fopid", False)
    assert str(e.value).startswith(f"{f}: area2.lam = 1.5 is outside its valid range [0, 1] (")
    f = tmp_path / "latin1.json"
    f.write_bytes(b'{"area1.KP": 1, "\xe9": 2}')
    with pytest.raises(ParameterError) as e:
        c.params_from_args(ns(params=None, params_file=str(f)), pi, SEED, "pi", False)
    assert str(e.value) == f"{f}: not UTF-8 text; expected a JSON object of named parameters"
    assert a.params is None


def test_units_from_args(tmp_path):
    """``--units`` over the --config file's [output] units, else pu (the documented default)."""
    from agclab.units import Units

    assert c.units_from_args(ns()) is Units.PU
    assert c.units_from_args(ns(units="mw")) is Units.MW
    with pytest.raises(OptionError, match=r"^--units"):      # (argparse's choices stop it first on the CLI)
        c.units_from_args(ns(units="kw"))
    f = tmp_path / "u.toml"
    f.write_text(SEED_TOML + '\n[output]\nunits = "mw"\n')
    assert c.units_from_args(ns(units=None, config=str(f))) is Units.MW
    assert c.units_from_args(ns(units="pu", config=str(f))) is Units.PU
    g = tmp_path / "n.toml"
    g.write_text(SEED_TOML)
    assert c.units_from_args(ns(units=None, config=str(g))) is Units.PU


def test_choices_are_the_registrys():
    """The CLI's spellings: the built-in controllers (all but ``none`` tunable), the load
    scenarios, the objectives and the storage kinds of the docs."""
    assert c.CONTROLLER_CHOICES[:5] == ("none", "i", "pi", "pid", "fpid")
    assert "none" not in c.TUNABLE_CONTROLLER_CHOICES
    assert set(c.TUNABLE_CONTROLLER_CHOICES) == set(c.CONTROLLER_CHOICES) - {"none"}
    assert set(c.LOAD_CHOICES) >= {"step", "random", "case1", "case2", "case3", "regulation"}
    assert set(c.STORAGE_CHOICES) == {"bess", "smes", "rfb", "ces"}
    assert "itae" in c.OBJECTIVE_CHOICES


# --------------------------------------------------------------------------- simulate

def test_auto_stride():
    """Without --stride a run records at most 72,000 rows: every step up to 72,000 steps
    (720 s at 0.01 s), beyond the smallest K that keeps 72,000 (an hour: every 5th)."""
    assert cs.AUTO_RECORD_STEPS == 72_000
    assert [cs.auto_stride(n) for n in (0, 1, 72_000, 72_001, 144_000, 144_001, 360_000)] == [1, 1, 1, 2, 2, 3, 5]
    assert cs.auto_stride(72_000.9) == 1


def test_standards_settings_refusals_and_defaults():
    """--epsilon1/--epsilon10 need --standards; --standards needs --horizon >= 60; the
    interconnection's epsilon1 unless --epsilon1 (docs/standards.md: eastern 0.018 Hz)."""
    from agclab.standards import Interconnection

    assert cs._standards_settings(ns(standards=False, epsilon1=None, epsilon10=None)) is None
    assert cs._standards_settings(ns()) is None
    with pytest.raises(OptionError) as e:
        cs._standards_settings(ns(standards=False, epsilon1=None, epsilon10=0.007))
    assert str(e.value) == "--epsilon1/--epsilon10 apply with --standards only; add --standards"
    with pytest.raises(OptionError):
        cs._standards_settings(ns(standards=False, epsilon1=0.02, epsilon10=None))
    with pytest.raises(OptionError) as e:
        cs._standards_settings(ns(standards=True, horizon=59.5, interconnection="eastern"))
    assert str(e.value) == ("--standards: --horizon 59.5 s is shorter than one clock minute; CPS1 and BAAL need "
                            "at least --horizon 60 (CPS2 needs 600)")
    got = cs._standards_settings(ns(standards=True, horizon=60.0, interconnection="eastern"))
    assert got == {"interconnection": Interconnection.EASTERN, "epsilon1": 0.018, "epsilon10": None}
    got = cs._standards_settings(ns(standards=True, horizon=600.0, interconnection="western", epsilon1=0.02,
                                    epsilon10=0.007))
    assert got == {"interconnection": Interconnection.WESTERN, "epsilon1": 0.02, "epsilon10": 0.007}
    for flag, bad, ex in (("--epsilon1", 0.0, "0.018"), ("--epsilon1", -1.0, "0.018"),
                          ("--epsilon10", math.nan, "0.0073"), ("--epsilon10", math.inf, "0.0073")):
        with pytest.raises(OptionError) as e:
            cs._standards_settings(ns(standards=True, horizon=60.0, interconnection="eastern",
                                      **{flag[2:]: bad}))
        assert str(e.value) == f"{flag}: {bad:g}; need a positive frequency in Hz (e.g. {ex})"
    assert type(cs._positive_hz(1, "--x", "1")) is float and cs._positive_hz(None, "--x", "1") is None


def test_bias_sum_is_the_areas_biases():
    """B_s (MW/0.1 Hz) is the sum over the areas of -0.1 B Pr... as agclab.standards defines
    each area's; seed-paper: three areas of B = 0.425 pu/Hz on 2000 MW."""
    from agclab.standards import bias_mw_per_01hz

    want = sum(bias_mw_per_01hz(a.B, a.Pr) for a in SEED.areas)
    assert cs._bias_sum(SEED) == want and type(cs._bias_sum(SEED)) is float
    assert want == pytest.approx(3 * bias_mw_per_01hz(SEED.areas[0].B, SEED.areas[0].Pr))


PI_PARAMS = ["--params", "0.1,0.3,0.1,0.3,0.1,0.3"]


def _sim(*extra):
    from agclab.cli import build_parser

    return cs.simulate_command(build_parser().parse_args(["simulate", "--controller", "pi", *PI_PARAMS, *extra]))


def test_simulate_document_is_the_librarys_run():
    """``simulate --json``: the objectives, metrics (band, units), verdict and echo of the
    options are those of the library's own run of the same request."""
    from agclab.metrics import BandKind, SettlingBand, trajectory_metrics
    from agclab.units import Units
    from agclab.verdict import loop_verdicts

    doc = _sim("--load", "random", "--seed", "3", "--horizon", "5", "--band", "5%", "--units", "mw",
               "--stride", "2")
    tr = doc.pop("_trajectory")
    pi = _compiled("pi")
    x = np.array([[0.1, 0.3, 0.1, 0.3, 0.1, 0.3]])
    load = ag.paper_load(ag.LoadKind.RANDOM, n_areas=3, seed=3, horizon=5.0)
    ref = ag.simulate_trajectories(pi, x, load, horizon=5.0, dt=0.01, substeps=1, stride=2)
    np.testing.assert_array_equal(tr.t, ref.t)
    from agclab.objectives import NAMES

    assert NAMES[:4] == ("itae", "iae", "itse", "ise")
    assert doc["objectives"] == dict(zip(NAMES, map(float, ref.objectives[0])))
    v = loop_verdicts(pi, x, load, horizon=5.0, dt=0.01, trajectory=ref)[0]
    assert doc["stable"] is v.stable is True and doc["verdict"] == v.verdict.value
    assert doc["verdict_basis"] == v.as_dict()["basis"] and doc["spectral_abscissa"] == v.as_dict()["spectral_abscissa"]
    assert doc["zero_modes"] == v.as_dict()["zero_modes"]
    scale = dict(zip(ref.signal_names, ref.scale(Units.MW)))
    for name, m in trajectory_metrics(ref, 0, band=SettlingBand(BandKind.RELATIVE, 0.05)).items():
        d = m.as_dict()
        got = doc["signals"][name]
        assert got["settling_time"] == c.finite_or_none(d["settling_time"])
        assert got["undershoot"] == pytest.approx(d["undershoot"] * scale[name], rel=1e-15)
        assert got["overshoot"] == pytest.approx(d["overshoot"] * scale[name], rel=1e-15)
    assert scale["P12"] == 2000.0 and scale["df1"] == 1.0
    assert set(doc["signals"]["df1"]) > {"rocof_hz_per_s", "nadir_hz", "t_nadir_s"}
    assert "rocof_hz_per_s" not in doc["signals"]["ace1"]
    assert {k: doc[k] for k in ("system", "controller", "ipfc", "load", "horizon", "dt", "substeps", "stride",
                                "units", "agc_period")} == {
        "system": "seed-paper", "controller": "pi", "ipfc": False, "load": load.label, "horizon": 5.0,
        "dt": 0.01, "substeps": 1, "stride": 2, "units": "mw", "agc_period": 0.0}
    assert doc["params"] == dict(zip(pi.layout.names, [0.1, 0.3, 0.1, 0.3, 0.1, 0.3]))
    assert doc["signal_units"] == ref.unit_labels(Units.MW) and doc["signal_units"]["P12"] == "MW"
    assert "standards" not in doc and "storage" not in doc and "sources" not in doc
    d2 = _sim("--horizon", "2")
    assert d2["stride"] == 1 and d2["units"] == "pu" and d2["load"] == ag.paper_load(ag.LoadKind.STEP).label


def test_frequency_event_rocof_over_half_a_second():
    """Each area's df carries RoCoF over 0.5 s (agclab.standards.rocof) and the nadir; a
    record shorter than the window has no RoCoF; a diverged run has none of them."""
    from agclab.standards import nadir, rocof

    assert cs.ROCOF_WINDOW_S == 0.5
    doc = _sim("--horizon", "3")
    tr = doc["_trajectory"]
    df = tr.signal("df2")
    v, tv = nadir(tr.t, df)
    assert doc["signals"]["df2"]["rocof_hz_per_s"] == rocof(tr.t, df, 0.5)
    assert doc["signals"]["df2"]["nadir_hz"] == v and doc["signals"]["df2"]["t_nadir_s"] == tv
    assert cs._frequency_event(tr, "df2", False) == {"rocof_hz_per_s": None, "nadir_hz": None, "t_nadir_s": None}
    short = _sim("--horizon", "0.4")
    assert short["signals"]["df1"]["rocof_hz_per_s"] is None and short["signals"]["df1"]["nadir_hz"] is not None
    half = _sim("--horizon", "0.5")
    assert half["signals"]["df1"]["rocof_hz_per_s"] is not None


def test_simulate_refusals_before_any_work(capsys, monkeypatch):
    """--stride < 1, --substeps < 1 and --ipfc on a system without FACTS: exit 2, one line
    naming the option."""
    import agclab.kernel.cache as kc

    monkeypatch.setattr(kc, "get_kernels", lambda *a, **k: (_ for _ in ()).throw(AssertionError("kernel")))
    code, out, err = run(capsys, "simulate", "--controller", "pi", "--stride", "0")
    assert code == 2 and err == "agclab simulate: error: --stride: 0; need an integer >= 1 (record every K-th step)\n"
    code, out, err = run(capsys, "simulate", "--controller", "pi", "--study", "two-area-nonreheat", "--ipfc")
    assert code == 2 and err == "agclab simulate: error: --ipfc: the system 'two-area-nonreheat' has no FACTS devices\n"
    code, out, err = run(capsys, "linear", "--controller", "pi", "--study", "two-area-nonreheat", "--ipfc")
    assert code == 2 and err == "agclab linear: error: --ipfc: the system 'two-area-nonreheat' has no FACTS devices\n"
    # --substeps is checked with the horizon and dt, before the system is even read
    monkeypatch.setattr(cs, "system_from_args", lambda *a, **k: (_ for _ in ()).throw(AssertionError("system")))
    code, out, err = run(capsys, "simulate", "--controller", "pi", "--substeps", "0")
    assert code == 2 and err == "agclab simulate: error: substeps must be a positive integer, got 0\n"


def test_simulate_controller_options_reach_the_spec(monkeypatch):
    """--derivative, --N, --no-saturation and --tune-mf are passed to the controller as
    its options (derivative mode, N, saturate=False, tune_mf=True); none by default."""
    from agclab.cli import build_parser
    from agclab.controllers import DerivativeMode

    seen = {}

    def spy(args, system, **opts):
        seen.clear()
        seen.update(opts)
        raise OptionError("stop")

    monkeypatch.setattr(cs, "controllers_from_args", spy)
    p = build_parser()
    for argv, want in ((["--controller", "pid"], {}),
                       (["--controller", "pid", "--derivative", "exact", "--N", "50"],
                        {"derivative": DerivativeMode.EXACT, "N": 50.0}),
                       (["--controller", "fpid", "--no-saturation", "--tune-mf", "--derivative", "filtered"],
                        {"saturate": False, "tune_mf": True, "derivative": DerivativeMode.FILTERED})):
        with pytest.raises(OptionError):
            cs.simulate_command(p.parse_args(["simulate", *argv]))
        assert seen == want


def test_simulate_table_output(capsys, monkeypatch):
    """The table (no --json): the headline names the study, the controller in capitals,
    the load, T and dt and the power units, then the verdict, the objectives and metrics."""
    monkeypatch.setenv("COLUMNS", "250")
    code, out, err = run(capsys, "simulate", "--controller", "pi", *PI_PARAMS, "--horizon", "20")
    assert code == 0, err
    doc = _sim("--horizon", "20")
    head = out.splitlines()[0]
    assert head == (f"seed-paper: PI, load {doc['load']}, T = 20.0 s, dt = 0.01 s, power in pu of each area")
    assert out.splitlines()[1].startswith(f"{doc['verdict']} (eigenvalues: spectral abscissa ")
    assert f"{doc['spectral_abscissa']:.5g} 1/s)" in out.splitlines()[1]
    for k, v in doc["objectives"].items():
        assert k.upper() in out and f"{v:.6g}" in out
    for name, m in doc["signals"].items():
        row = [ln for ln in out.splitlines() if ln.split("│")[1:2] and ln.split("│")[1].strip() == name]
        assert len(row) == 1, name
        cells = [x.strip() for x in row[0].split("│")[1:-1]]
        assert cells == [name, doc["signal_units"][name], f"{m['settling_time']:.5g}" if m["settling_time"] is not None
                         else "not settled", f"{m['undershoot']:.5g}", f"{m['overshoot']:.5g}"]
    code, out, err = run(capsys, "simulate", "--controller", "pi", *PI_PARAMS, "--horizon", "2", "--units", "mw")
    assert out.splitlines()[0].endswith(", power in MW")


# --------------------------------------------------------------------------- linear, studies, the tty notice

def _modal(controller, params, system=SEED):
    from agclab.linear import linearize, modal_analysis

    cp = _compiled(controller, system=system)
    x = np.asarray(params, dtype=float)
    return modal_analysis(cp, x, A=linearize(cp, x).A[0])


def test_linear_text_output_is_the_modal_analysis(capsys):
    """``agclab linear`` (no --json): the verdict and spectral abscissa, the structural zero
    modes (one: "mode"; two: "modes"), the least damped mode, then one row per eigenvalue
    with Im >= 0 (a conjugate pair once), its damping ("-" for a zero mode) and |Im|/(2 pi) Hz;
    all the numbers those of agclab.linear's modal analysis of the same loop."""
    params = [0.1, 0.3, 0.1, 0.3, 0.1, 0.3]
    code, out, err = run(capsys, "linear", "--controller", "pi", "--params", ",".join(map(str, params)))
    assert code == 0, err
    m = _modal("pi", params)
    lines = out.splitlines()
    assert lines[0] == f"seed-paper: PI: stable, spectral abscissa {m.spectral_abscissa:.5g} 1/s"
    from agclab.verdict import eigen_verdicts

    zero = eigen_verdicts(_compiled("pi"), np.asarray([params], dtype=float))[0].zero_modes
    assert len(zero) == 1 and zero[0].startswith("P")      # the ring's loop flow
    assert lines[1] == ("1 structural zero mode (eigenvalue 0, left out of the verdict): " + zero[0]
                        + ". A zero mode is a quantity the loop conserves and no load excites: a meshed ring "
                        "of tie-lines keeps a weighted sum of its line flows (a loop flow), an integrator "
                        "whose gain is 0 keeps its state.")
    k = m.least_damped
    z = m.eigenvalues[k]
    assert lines[2] == (f"least damped mode: {z.real:.5g} +- {abs(z.imag):.5g}j, damping {m.damping[k]:.4g}, "
                        f"{m.frequency_hz[k]:.4g} Hz; participation: "
                        + ", ".join(f"{n} {v:.2f}" for n, v in m.participation.items()))
    assert lines[3].split() == ["eigenvalue", "damping", "Hz"]
    rows = lines[4:]
    upper = [(z, d) for z, d in zip(m.eigenvalues, m.damping) if z.imag >= 0]
    assert len(rows) == len(upper) < len(m.eigenvalues)
    for row, (z, d) in zip(rows, upper):
        cells = row.split()
        assert float(cells[0]) == pytest.approx(z.real, rel=1e-4, abs=1e-12)
        if z.imag > 0:
            assert cells[1] == "+-" and float(cells[2].rstrip("j")) == pytest.approx(z.imag, rel=1e-4)
        else:                                               # a real eigenvalue: no "+- 0j"
            assert len(cells) == 3, row
        assert cells[-2] == ("-" if d != d else f"{d:.4f}")
        assert float(cells[-1]) == pytest.approx(abs(z.imag) / (2 * math.pi), abs=6e-5)
    assert rows[-1].split()[-2] == "-"                     # the zero mode: NaN damping
    code, out, err = run(capsys, "linear", "--controller", "i", "--params", "0,0.3,0.3")
    assert out.splitlines()[1].startswith("2 structural zero modes (eigenvalue 0, left out of the verdict): "
                                          "area1.int; P")
    code, out, err = run(capsys, "linear", "--controller", "i")          # the paper's I gains, no IPFC
    assert code == 0 and out.splitlines()[0].startswith("seed-paper: I: UNSTABLE, spectral abscissa ")
    code, out, err = run(capsys, "linear", "--controller", "i", "--study", "two-area-nonreheat")
    assert "structural zero mode" not in out and out.splitlines()[1].startswith("least damped mode: ")


def test_linear_json_is_strict_and_complete(capsys):
    """``linear --json``: strict JSON (a zero mode's NaN damping as null), the modal
    analysis, the echo of the request and the state-space matrices of agclab.linear."""
    from agclab.linear import linearize

    params = [0.1, 0.3, 0.1, 0.3, 0.1, 0.3]
    code, out, err = run(capsys, "linear", "--controller", "pi", "--params", ",".join(map(str, params)), "--json")
    assert code == 0, err
    assert "NaN" not in out and "Infinity" not in out
    doc = json.loads(out)
    m = _modal("pi", params)
    want = json.loads(json.dumps(m.to_dict(), allow_nan=True).replace("NaN", "null"))
    for k, v in want.items():
        assert doc[k] == v, k
    cp = _compiled("pi")
    lm = linearize(cp, np.asarray(params))
    assert doc["system"] == "seed-paper" and doc["controller"] == "pi" and doc["ipfc"] is False
    assert doc["params"] == dict(zip(cp.layout.names, params)) and doc["states"] == list(cp.state_names)
    assert doc["zero_modes"] and len(doc["zero_modes"]) == 1
    ss = doc["state_space"]
    assert ss["A"] == lm.A[0].tolist() and ss["B"] == lm.E[0].tolist() and ss["C"] == lm.C[0].tolist()
    assert ss["D"] == lm.D[0].tolist()
    assert (ss["states"], ss["inputs"], ss["outputs"]) == (list(lm.state_names), list(lm.input_names),
                                                         list(lm.output_names))
    from agclab.cli.linear import _strict

    assert _strict({"a": [1.0, math.nan, (math.inf, 2)], "b": -math.inf, "c": "x"}) == \
        {"a": [1.0, None, [None, 2]], "b": None, "c": "x"}


def test_linear_with_facts_storage_sources_and_the_areas_own_controllers(capsys, tmp_path):
    """``agclab linear`` builds the loop the options name, which needs no compiled kernel
    (agclab.linear evaluates the simulator's equations in plain Python): with ``--ipfc``
    the FACTS devices and the paper's Tables 10+11 (PI with IPFC), "+ FACTS" in the
    headline; on seed-paper-res ``--storage smes`` one SMES per area and its sources,
    ``--storage none`` and ``--no-sources`` without them; without
    ``--controller`` each area's ``[areas.controller]`` of the ``--config`` file, named
    "pi,i,pi".  Each document's eigenvalues and states are agclab.linear's for that loop."""
    from agclab.linear import modal_analysis

    def spectrum(doc, cp, x):
        m = modal_analysis(cp, np.asarray(x, dtype=float))
        want = json.loads(json.dumps(m.to_dict(), allow_nan=True).replace("NaN", "null"))
        assert doc["states"] == list(cp.state_names)
        assert doc["eigenvalues"] == want["eigenvalues"] and doc["spectral_abscissa"] == want["spectral_abscissa"]

    table11 = [1.9999, 1.9847, 1.5061, 1.7695, 1.8295, 1.1954,                 # Table 10 (PI)
               0.4524, 1.9999, 1.8535, 1.9718, 0.0012, 1.2057, 0.4383, 0.0043, 0.001]   # Table 11 (IPFC)
    code, out, err = run(capsys, "linear", "--controller", "pi", "--ipfc", "--json")
    assert code == 0, err
    doc = json.loads(out)
    cp = _compiled("pi", ipfc=True)
    assert doc["ipfc"] is True and doc["controller"] == "pi"
    assert doc["params"] == dict(zip(cp.layout.names, table11))
    assert [n for n in doc["states"] if n.startswith("ipfc")] == ["ipfc1.x", "ipfc2.x", "ipfc3.x"]
    spectrum(doc, cp, table11)
    code, out, err = run(capsys, "linear", "--controller", "pi", "--ipfc")
    assert code == 0 and out.splitlines()[0].startswith("seed-paper: PI + FACTS: "), out

    res = ag.load_builtin("seed-paper-res")                  # its RFBs are nonlinear (a limiter): SMES
    smes = ag.model.storage_in_every_area(res, "smes")
    pi = ag.controller_spec(ag.controller_class("pi"))
    x = [0.1, 0.3] * 3
    xs = x + [0.5, 0.3] * 3                                  # and each SMES's K, T
    for extra, cp, given in ((("--storage", "smes"), ag.compile_system(smes, pi, facts=False), xs),
                             (("--storage", "none"), ag.compile_system(res, pi, facts=False, storage=False), x),
                             (("--storage", "smes", "--no-sources"),
                              ag.compile_system(smes, pi, facts=False, sources=False), xs)):
        code, out, err = run(capsys, "linear", "--study", "seed-paper-res", "--controller", "pi",
                             "--params", ",".join(map(str, given)), "--json", *extra)
        assert code == 0, err
        doc = json.loads(out)
        spectrum(doc, cp, given)
        assert any(n.startswith("smes1.") for n in doc["states"]) is (extra[1] == "smes"), extra
        assert any(n.startswith("wind1.") for n in doc["states"]) is ("--no-sources" not in extra), extra

    f = tmp_path / "own.toml"
    text = SEED_TOML
    for i, kind in enumerate(("pi", "i", "pi")):            # a controller table after each area's R
        head, sep, rest = text.partition(f'name = "area{i + 1}"')
        rest = rest.replace("R = 2.4\n", f'R = 2.4\n  [areas.controller]\n  kind = "{kind}"\n', 1)
        text = head + sep + rest
    f.write_text(text)
    own = [0.2, 0.4, 0.3, 0.1, 0.5]                          # area1 KP, KI; area2 KI; area3 KP, KI
    code, out, err = run(capsys, "linear", "--config", str(f), "--params", ",".join(map(str, own)), "--json")
    assert code == 0, err
    doc = json.loads(out)
    cp = ag.compile_system(ag.load_system(f), None, facts=False)
    assert doc["controller"] == "pi,i,pi" and list(doc["params"]) == ["area1.KP", "area1.KI", "area2.KI",
                                                                     "area3.KP", "area3.KI"]
    spectrum(doc, cp, own)
    code, out, err = run(capsys, "linear", "--config", str(f), "--params", ",".join(map(str, own)))
    assert code == 0 and out.splitlines()[0].startswith("seed-paper: PI,I,PI: "), out


def test_studies_lists_every_study_aligned(capsys):
    """``agclab studies``: one line per built-in study, its name padded to the longest
    (two-area-nonreheat, 18 characters) then two spaces and its description; ``--json``
    the same list with areas and file."""
    from agclab.builtin import BUILTIN_STUDIES, study_info

    code, out, err = run(capsys, "studies")
    info = study_info()
    assert code == 0 and [s["name"] for s in info] == list(BUILTIN_STUDIES)
    assert out.splitlines() == [f"{s['name']:<18}  {s['description']}" for s in info]
    code, out, err = run(capsys, "studies", "--json")
    assert code == 0 and json.loads(out) == {"studies": info} and out.endswith("}\n") and out.count("\n") == 1


def test_a_terminal_gets_the_compile_notice(capsys, monkeypatch):
    """At a terminal the first run's compile notice goes to stderr, one line each (not at
    a pipe: the notice hook is left alone)."""
    import sys

    import agclab.cli as cli
    import agclab.simulate as agsim

    monkeypatch.setattr(agsim, "compile_notice", agsim.compile_notice)
    before = agsim.compile_notice
    main(["studies"])
    assert agsim.compile_notice is before
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    main(["studies"])
    assert agsim.compile_notice is cli._compile_line
    capsys.readouterr()
    agsim.compile_notice("compiling the kernels (first run)")
    assert capsys.readouterr() == ("", "compiling the kernels (first run)\n")


# --------------------------------------------------------------------------- simulate --standards

#: the per-area keys docs/standards.md lists for the CLI's JSON
STANDARDS_KEYS = {"cps1", "cps2", "l10_mw", "baal_minutes", "baal_longest_minutes", "baal_compliant", "cf",
                  "minutes", "cps2_periods", "cps2_violations", "B_mw_per_01hz", "notes"}


def test_standards_entries_are_the_documented_keys_with_the_modules_values():
    """``--standards`` over exactly one clock-ten-minute period: every area has the keys
    docs/standards.md lists, no other, each the agclab.standards value on the trajectory;
    the note counts the minutes."""
    from agclab import standards as std

    doc = _sim("--horizon", "600", "--standards", "--epsilon10", "0.0073")
    tr = doc["_trajectory"]
    b = [std.bias_mw_per_01hz(a.B, a.Pr) for a in SEED.areas]
    assert b == [pytest.approx(-85.0, abs=1e-12)] * 3
    assert list(doc["standards"]) == ["area1", "area2", "area3"]
    for i, (name, e) in enumerate(doc["standards"].items()):
        assert set(e) == STANDARDS_KEYS
        ace = tr.signal(f"ace{i + 1}") * SEED.areas[i].Pr
        df = tr.signal(f"df{i + 1}")
        c1 = std.cps1_details(tr.t, ace, df, b[i], 0.018)
        ba = std.baal(tr.t, ace, df, b[i], 0.018)
        c2 = std.cps2_details(tr.t, ace, std.l10(0.0073, b[i], sum(b)))
        assert (e["cf"], e["minutes"], e["baal_compliant"]) == (c1.cf, 10, ba.compliant)
        assert e["baal_compliant"] is True
        assert (e["cps2"], e["cps2_periods"], e["cps2_violations"]) == (c2.cps2_percent, 1, c2.violations)
        assert e["B_mw_per_01hz"] == b[i]
        assert e["notes"] == ("10 clock minute(s), not the 12-month window CPS1 is defined on (CPS2: a month): the "
                              "scores the area would get if every minute of the window were like these")
    assert doc["standards_settings"]["B_s_mw_per_01hz"] == sum(b)


def test_standards_of_a_diverged_loop_are_null_with_a_note():
    """A run that diverged gets no scores (never made-up numbers): every area, each score
    null, the bias given, the note saying why."""
    from agclab.cli import build_parser

    doc = cs.simulate_command(build_parser().parse_args(["simulate", "--controller", "i", "--horizon", "60",
                                                         "--standards"]))
    assert doc["verdict"] == "diverged"
    assert list(doc["standards"]) == ["area1", "area2", "area3"]
    for e in doc["standards"].values():
        assert e == {**{k: None for k in STANDARDS_KEYS}, "B_mw_per_01hz": pytest.approx(-85.0, abs=1e-12),
                     "notes": "the closed loop diverged: no scores"}


def test_table_verdict_lines_and_the_standards_table(capsys, monkeypatch):
    """The verdict line of the table: "diverged: ... no objectives" (and no objectives
    table), "not stable: VERDICT (eigenvalues: ...); the objectives below are those of
    this horizon only"; with --standards the NERC table titled by the interconnection and
    epsilon1, one row per area, then each area's notes."""
    monkeypatch.setenv("COLUMNS", "400")
    code, out, err = run(capsys, "simulate", "--controller", "i")
    lines = out.splitlines()
    assert code == 0 and lines[1] == "diverged: the simulation diverged; no objectives"
    assert "ITAE" not in out and not any(ln.strip() == "objectives" for ln in lines)
    assert sum(1 for ln in lines if ln.count("│") == 6 and ln.split("│")[3].strip() == "-") == 9
    code, out, err = run(capsys, "simulate", "--controller", "i", "--horizon", "2")
    lines = out.splitlines()
    assert lines[1].startswith("not stable: unstable (eigenvalues: spectral abscissa ")
    assert lines[1].endswith(" 1/s); the objectives below are those of this horizon only")
    assert "ITAE" in out and "not settled" in out
    code, out, err = run(capsys, "simulate", "--controller", "pi", *PI_PARAMS, "--horizon", "60", "--standards",
                         "--interconnection", "western")
    doc = _sim("--horizon", "60", "--standards", "--interconnection", "western")
    lines = out.splitlines()
    assert any(ln.strip() == "NERC BAL-001 (western, epsilon1 = 0.0228 Hz)" for ln in lines)
    head = [ln for ln in lines if "CPS1 %" in ln][0]
    assert [x.strip() for x in head.split("┃")[1:-1]] == ["area", "CPS1 %", "CPS2 %", "L10 MW", "BAAL min",
                                                         "longest run"]
    for area, e in doc["standards"].items():
        row = [ln for ln in lines if ln.startswith("│") and ln.split("│")[1].strip() == area]
        assert len(row) == 1
        assert [x.strip() for x in row[0].split("│")[2:-1]] == [
            f"{e['cps1']:.5g}", "-", "-", f"{e['baal_minutes']:.5g}", f"{e['baal_longest_minutes']:.5g}"]
        assert f"{area}: {e['notes']}" in lines


# --------------------------------------------------------------------------- simulate --out, --json

def test_out_writes_the_documented_files(capsys, monkeypatch, tmp_path):
    """``--out DIR``: trajectories.csv (TrajectoryResult.to_csv in the run's units),
    metrics.json (the --json document), response.png and .svg of the df, tie and ace
    groups (and storage when a device is in the loop), nothing else; the table run says
    what it wrote."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    import agclab.plotting as pl

    seen = []

    def plot(tr, groups, units):
        seen.append((tuple(groups), units.value, len(tr.t)))       # the run's own trajectory
        fig = Figure(figsize=(1, 1))
        fig.subplots().plot([0, 1])
        return fig

    monkeypatch.setattr(pl, "response_plot", plot)
    d = tmp_path / "o"
    code, out, err = run(capsys, "simulate", "--controller", "pi", *PI_PARAMS, "--horizon", "1", "--units", "mw",
                         "--out", str(d))
    assert code == 0, err
    assert out.splitlines()[-1] == f"wrote {d}/trajectories.csv, metrics.json, response.png/.svg"
    assert sorted(p.name for p in d.iterdir()) == ["metrics.json", "response.png", "response.svg", "trajectories.csv"]
    assert seen == [(("df", "tie", "ace"), "mw", 101)]
    assert (d / "response.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (d / "response.svg").read_bytes()[:500]
    doc = _sim("--horizon", "1", "--units", "mw")
    tr = doc.pop("_trajectory")
    assert json.loads((d / "metrics.json").read_text()) == json.loads(json.dumps(doc))
    assert (d / "metrics.json").read_text().endswith("}\n")
    ref = tmp_path / "ref.csv"
    from agclab.units import Units

    tr.to_csv(ref, 0, Units.MW)
    assert (d / "trajectories.csv").read_text() == ref.read_text()
    code, out, err = run(capsys, "simulate", "--controller", "pi", *PI_PARAMS, "--horizon", "1", "--json",
                         "--out", str(tmp_path / "j"))
    assert code == 0 and out.count("\n") == 1 and "wrote" not in out
    assert json.loads(out) == json.loads((tmp_path / "j" / "metrics.json").read_text())
    seen.clear()
    tr.meta["storage"], tr.meta["sources"] = ["bess1"], []     # as a run with a device in the loop records it
    cs._write_out(tmp_path / "s", tr, doc, Units.PU)
    assert seen == [(("df", "tie", "ace", "storage"), "pu", 101)]
    tr.meta["sources"] = ["wind1"]
    import matplotlib.pyplot as plt

    mine = plt.figure()                    # a caller's own pyplot figure stays open
    cs._write_out(tmp_path / "s", tr, doc, Units.PU)
    assert plt.fignum_exists(mine.number)
    plt.close(mine)
    assert seen[-1] == (("df", "tie", "ace", "storage", "sources"), "pu", 101)

def test_json_is_one_strict_line_without_the_trajectory(capsys):
    """``--json``: one line of strict JSON (a diverged run's metrics as null, never NaN),
    without the in-memory trajectory."""
    code, out, err = run(capsys, "simulate", "--controller", "i", "--json")
    assert code == 0 and out.count("\n") == 1 and out.endswith("}\n")
    doc = json.loads(out)
    assert "_trajectory" not in doc and doc["verdict"] == "diverged" and doc["stable"] is False
    assert all(v is None for v in doc["objectives"].values())
    assert all(v is None for m in doc["signals"].values() for v in m.values())


def _table(capsys, monkeypatch, doc):
    monkeypatch.setenv("COLUMNS", "400")
    cs._print_table(doc)
    return capsys.readouterr().out.splitlines()


def _doc_by_hand(**kw):
    doc = {"system": "my-sys", "controller": "pi,examples/my_pi.py:MyPI", "ipfc": True, "load": "step 0.1 pu",
           "horizon": 20.0, "dt": 0.005, "units": "mw", "storage": ["bess1", "bess2"], "sources": ["wind1"],
           "verdict": "settled", "stable": True, "spectral_abscissa": None, "verdict_basis": "trajectory envelope",
           "objectives": {"itae": 1.23456789, "ise": 2e-7},
           "signals": {"df1": {"settling_time": 3.14159265, "undershoot": -0.0123456, "overshoot": 0.5},
                       "P12": {"settling_time": None, "undershoot": -1.0, "overshoot": 2.0},
                       "ace1": {"settling_time": None, "undershoot": None, "overshoot": None}},
           "signal_units": {"df1": "Hz", "P12": "MW"}}
    doc.update(kw)
    return doc


def _cells(line, sep="│"):
    return [x.strip() for x in line.split(sep)[1:-1]]


def test_table_of_a_document_written_by_hand(capsys, monkeypatch):
    """_print_table on a document written here: the headline lists the controller label in
    display form, + IPFC, + the storage and source devices, the load, T, dt and "power in
    MW"; a verdict without eigenvalues names its basis; objectives in 6 significant digits;
    metrics in 5, "not settled" for a signal with values but no settling time, "-" for none."""
    lines = _table(capsys, monkeypatch, _doc_by_hand())
    assert lines[0] == ("my-sys: PI,examples/my_pi.py:MyPI + IPFC + bess1, bess2 + wind1, load step 0.1 pu, "
                        "T = 20.0 s, dt = 0.005 s, power in MW")
    assert lines[1] == "settled (trajectory envelope)"
    head = [ln for ln in lines if "ITAE" in ln][0]
    assert _cells(head, "┃") == ["ITAE", "ISE"]
    vals = lines[lines.index(head) + 2]
    assert _cells(vals) == ["1.23457", "2e-07"]
    rows = {(_cells(ln) or [""])[0]: _cells(ln) for ln in lines if ln.startswith("│")}
    assert rows["df1"] == ["df1", "Hz", "3.1416", "-0.012346", "0.5"]
    assert rows["P12"] == ["P12", "MW", "not settled", "-1", "2"]
    assert rows["ace1"] == ["ace1", "", "-", "-", "-"]
    # every column is right-aligned (numbers line up on their last digit), headers too
    raw = {ln.split("│")[1].strip(): ln.split("│")[1:-1] for ln in lines if ln.startswith("│")}
    # (a cell: one space of padding each side, the text right-justified in the widest entry)
    def right(text, width):
        return " " + text.rjust(width) + " "

    assert raw["df1"][0] == right("df1", len("signal")) and raw["df1"][1] == right("Hz", len("unit"))
    assert raw["ace1"][2] == right("-", len("settling time (s)"))
    assert raw["P12"][3] == right("-1", len("undershoot"))
    assert head.split("┃")[1] == right("ITAE", len("1.23457")) and vals.split("│")[2] == right("2e-07", len("2e-07"))
    assert _cells([ln for ln in lines if "signal" in ln and "┃" in ln][0], "┃") == [
        "signal", "unit", "settling time (s)", "undershoot", "overshoot"]
    assert any(ln.strip() == "objectives" for ln in lines) and any(ln.strip() == "time-domain metrics" for ln in lines)
    lines = _table(capsys, monkeypatch, _doc_by_hand(ipfc=False, storage=[], sources=None, units="pu",
                                                     controller="fopid", spectral_abscissa=-0.5, verdict="stable"))
    assert lines[0] == "my-sys: FOPID, load step 0.1 pu, T = 20.0 s, dt = 0.005 s, power in pu of each area"
    assert lines[1] == "stable (eigenvalues: spectral abscissa -0.5 1/s)"
    d = _doc_by_hand(stable=False, verdict="unstable", spectral_abscissa=0.123456789)
    d.pop("units")
    lines = _table(capsys, monkeypatch, d)
    assert lines[0].endswith("power in pu of each area")
    assert lines[1] == ("not stable: unstable (eigenvalues: spectral abscissa 0.12346 1/s); the objectives below "
                        "are those of this horizon only")
    d = _doc_by_hand(stable=False, verdict="unstable")
    d.pop("verdict_basis")
    assert _table(capsys, monkeypatch, d)[1] == ("not stable: unstable (trajectory); the objectives below are those "
                                                 "of this horizon only")
    d = _doc_by_hand(stable=False, verdict="diverged")
    d.pop("signal_units")
    lines = _table(capsys, monkeypatch, d)
    assert lines[1] == "diverged: the simulation diverged; no objectives" and not any("ITAE" in ln for ln in lines)
    assert {(_cells(ln) or [""])[0]: _cells(ln) for ln in lines if ln.startswith("│")}["df1"][1] == ""


def test_standards_table_of_a_document_written_by_hand(capsys, monkeypatch):
    """The NERC table: titled by the interconnection and epsilon1, the five score columns
    in 5 significant digits ("-" for null), then one line of notes per area that has them."""
    std = {"area1": {"cps1": 187.654321, "cps2": 93.1234567, "l10_mw": 12.3456789, "baal_minutes": 2,
                     "baal_longest_minutes": 1, "notes": "two minutes"},
           "area2": {"cps1": None, "cps2": None, "l10_mw": None, "baal_minutes": None, "baal_longest_minutes": None,
                     "notes": None}}
    lines = _table(capsys, monkeypatch, _doc_by_hand(standards=std, standards_settings={
        "interconnection": "ercot", "epsilon1_hz": 0.03}))
    assert any(ln.strip() == "NERC BAL-001 (ercot, epsilon1 = 0.03 Hz)" for ln in lines)
    assert _cells([ln for ln in lines if "CPS1 %" in ln][0], "┃") == ["area", "CPS1 %", "CPS2 %", "L10 MW",
                                                                      "BAAL min", "longest run"]
    rows = {(_cells(ln) or [""])[0]: _cells(ln) for ln in lines if ln.startswith("│")}
    assert rows["area1"] == ["area1", "187.65", "93.123", "12.346", "2", "1"]
    assert rows["area2"] == ["area2", "-", "-", "-", "-", "-"]
    raw = [ln.split("│")[1:-1] for ln in lines if ln.startswith("│") and "area1" in ln][0]
    assert raw[4] == " " + "2".rjust(len("BAAL min")) + " " and raw[5] == " " + "1".rjust(len("longest run")) + " "
    assert lines[-1] == "area1: two minutes" and not any(ln.startswith("area2:") for ln in lines)
    lines = _table(capsys, monkeypatch, _doc_by_hand(standards={}))
    assert not any("NERC" in ln for ln in lines)


def test_simulate_command_without_a_stride_records_every_step():
    """``simulate_command`` is public (agclab.cli): a namespace without ``stride`` (a
    caller's own, built before the option existed) records every step, as ``--stride 1``."""
    from agclab.cli import build_parser

    args = build_parser().parse_args(["simulate", "--controller", "pi", *PI_PARAMS, "--horizon", "1"])
    del args.stride
    doc = cs.simulate_command(args)
    assert doc["stride"] == 1 and doc["_trajectory"].t.size == 101
