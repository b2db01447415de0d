"""A kind is a class (issue 23 step 1): no kind enums, names resolved once by the registry,
and a built-in is one file plus one registry line."""

from __future__ import annotations

import ast
import sys
import textwrap
from pathlib import Path

import pytest

import agclab as ag
import agclab.components.controllers as controllers_pkg
from agclab.cli import main
from agclab.cli.common import CONTROLLER_CHOICES, STORAGE_CHOICES, TUNABLE_CONTROLLER_CHOICES
from agclab.components import registry
from agclab.components.base import Role
from agclab.errors import ConfigError, OptionError

SRC = Path(__file__).resolve().parents[1] / "src" / "agclab"
ENUMS = ("ControllerKind", "UnitKind", "FactsKind", "StorageKind", "SourceKind")


def test_no_kind_enum_is_left_in_the_package():
    for p in SRC.rglob("*.py"):
        if p.name == "identity.py":  # the frozen agclab-study/1 reader writes their old reprs
            continue
        names = {n.id for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))) if isinstance(n, ast.Name)}
        names |= {n.name for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))) if isinstance(n, ast.ClassDef)}
        assert not names & set(ENUMS), p
    for e in ENUMS:
        assert not hasattr(ag, e)


def test_every_kind_field_holds_the_class():
    assert ag.Unit("hydro").kind is ag.Hydro
    assert ag.Unit().kind is ag.Reheat
    assert ag.FactsDevice("d", "tcsc").kind is ag.TCSC
    assert ag.StorageDevice("s", "ces").kind is ag.CES
    assert ag.RenewableSource("w", "pv").kind is ag.PV
    assert ag.controller_spec("FPID3").kind is ag.FPID3
    assert ag.ControllerSpec().kind is ag.FPID
    seed = ag.load_builtin("seed-paper-res")
    assert {type(d.kind) for d in seed.storage + seed.sources + seed.facts} == {type}
    assert all(u.kind is ag.Reheat for a in seed.areas for u in a.units)


def test_names_come_from_the_registry():
    assert CONTROLLER_CHOICES == registry.builtin_names(Role.CONTROLLER)
    assert STORAGE_CHOICES == registry.builtin_names(Role.STORAGE)
    assert "none" not in TUNABLE_CONTROLLER_CHOICES and len(TUNABLE_CONTROLLER_CHOICES) == len(CONTROLLER_CHOICES) - 1
    assert ag.controller_spec("none").name == "none" and ag.ControllerSpec(ag.PIDN).name == "pidn"
    for role in (Role.CONTROLLER, Role.UNIT, Role.FACTS, Role.STORAGE, Role.SOURCE):
        for n, cls in zip(registry.builtin_names(role), registry.builtin_classes(role)):
            assert registry.spec_of(cls) == n and registry.is_builtin(cls)
            assert getattr(ag, cls.__name__) is cls


def test_an_unknown_kind_is_one_clear_error():
    with pytest.raises(OptionError, match=r"unknown controller 'pj'; allowed: none, i, pi, .*fpid3"):
        ag.controller_spec("pj")
    with pytest.raises(ConfigError, match=r"unknown unit 'steam'; allowed: reheat, nonreheat, hydro, gas"):
        ag.Unit("steam")
    with pytest.raises(ConfigError, match=r"is a controller component, not a storage"):
        ag.StorageDevice("s", ag.PI)
    with pytest.raises(OptionError, match="kind must be a Controller component class"):
        ag.ControllerSpec("pi")  # a name goes through controller_spec


@pytest.mark.parametrize("argv, message", [
    (["simulate", "--study", "seed-paper", "--controller", "pj"], "unknown controller 'pj'; allowed: none, i, pi"),
    (["tune", "--study", "seed-paper", "--controller", "pi", "--storage", "flywheel"],
     "unknown storage 'flywheel'; allowed: bess, smes, rfb, ces"),
])
def test_the_cli_refuses_an_unknown_kind_in_one_line(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_a_built_in_is_one_file_plus_one_registry_line(tmp_path, monkeypatch):
    """A new file (here a module on the path, as a file of the package would be) and one
    line in the registry's table: the name resolves, the packages export the class, the
    results name it by its registry name; nothing else was edited."""
    (tmp_path / "agclab_test_awpi.py").write_text(textwrap.dedent('''
        from agclab.components import Controller, Param, ParamKind, State

        class AWPI(Controller):
            KP = Param(0.5, bounds=(0.0, 2.0), kind=ParamKind.TUNABLE)
            KI = Param(0.5, bounds=(0.0, 2.0), kind=ParamKind.TUNABLE)
            states = (State("int", "integral of ACE"),)
            inputs = ("ace",)

            def equations(self, p, x, u, dx, y):
                dx.int = u.ace
                y.uc = -(p.KP * u.ace + p.KI * x.int)
    '''), encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    table = dict(registry._BUILTIN[Role.CONTROLLER])
    table["aw-pi"] = "agclab_test_awpi:AWPI"
    monkeypatch.setitem(registry._BUILTIN, Role.CONTROLLER, table)
    try:
        cls = registry.resolve(Role.CONTROLLER, "aw-pi")
        assert cls.__name__ == "AWPI" and registry.is_builtin(cls) and registry.spec_of(cls) == "aw-pi"
        assert ag.AWPI is cls and controllers_pkg.AWPI is cls
        assert "aw-pi" in registry.names(Role.CONTROLLER)
        spec = ag.controller_spec("aw-pi")
        assert spec.name == "aw-pi"
        cs = ag.compile_system(ag.load_builtin("seed-paper"), spec)
        assert "area1.KP" in cs.layout.names
    finally:
        sys.modules.pop("agclab_test_awpi", None)


@pytest.mark.parametrize("argv, message", [
    (["simulate", "--study", "seed-paper", "--controller", "pi", "--tune-mf"],
     "--tune-mf applies to --controller fpid or fpid3 only (a controller that declares tune_mf), not to pi"),
    (["tune", "--study", "seed-paper", "--controller", "pid", "--tune-mf"], "--tune-mf applies to --controller fpid or"),
    (["simulate", "--study", "seed-paper", "--controller", "i", "--derivative", "exact"],
     "--derivative applies to --controller pid, fpid, fopid, tid or fpid3 only"),
])
def test_a_flag_of_another_controller_is_refused_in_one_line(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_the_fpid_era_fields_are_options_of_the_components_that_declare_them():
    """No field is filled in by the spec: a value not given is the class's own default, and
    a name the class does not declare is refused (the verdicts issue's override bug)."""
    from agclab.placement import Placement

    spec = ag.ControllerSpec(ag.FPID, saturate=False, N=50.0, options={"K1": 2.0})
    assert isinstance(spec, Placement)
    assert spec.values == (("K1", 2.0), ("N", 50.0)) and spec.options == (("saturate", False),)
    assert spec.get("derivative") is ag.DerivativeMode.EXACT and spec.get("tune_mf") is False
    assert ag.ControllerSpec(ag.PID, derivative="exact") == ag.ControllerSpec(ag.PID, derivative=ag.DerivativeMode.EXACT)
    assert ag.ControllerSpec(ag.PID, N=100) == ag.ControllerSpec(ag.PID, N=100.0)
    with pytest.raises(OptionError, match=r"^pi declares no tune_mf; its parameters: KP, KI; its options: none$"):
        ag.ControllerSpec(ag.PI, tune_mf=True)
    with pytest.raises(OptionError, match=r"^controller pid: N: must be > 0, got 0"):
        ag.ControllerSpec(ag.PID, N=0.0)
    assert spec.with_values(N=20.0).get("N") == 20.0 and spec.with_values(N=20.0).get("saturate") is False
