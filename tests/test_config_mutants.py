"""Reading systems from TOML data: what each key builds, and every error's exact message.

Like ``test_model_mutants.py``, these run on the mutants of ``config.py`` in mutation
testing (docs/testing.md), so they are Python only.  ``test_config_errors.py`` checks
malformed *files* by message fragments (the facts must be there, the wording may change);
here each error of :func:`agclab.config.system_from_dict` is matched in full (file, field,
value, what is allowed), because a user reads exactly that line, and each accepted key is
checked to build what it says: controllers with their options and default gains, fuzzy
rule bases, GRC defaults per unit kind, user components named by a path relative to the
file, default names and references by number.  No tolerances: built objects are compared
exactly, messages as strings.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import agclab as ag
from agclab import FPID, Gas, Hydro, I, IPFC, PID, Reheat, TCPS, TCSC
from agclab.components.fuzzy import FLC, PAPER_RULES, MembershipSet, uniform_rules
from agclab.config import load_system, system_from_dict
from agclab.controllers import ControllerSpec, DerivativeMode
from agclab.errors import ConfigError

SRC = "sys.toml"


def two(**area1):
    return {"areas": [{"name": "a", **area1}, {"name": "b"}], "lines": [{"from": "a", "to": "b"}]}


def load(doc):
    return system_from_dict(doc, source=SRC)


def fails(doc, field, message):
    with pytest.raises(ConfigError) as ei:
        load(doc)
    expect = f"{SRC}: {field}: {message}" if field else f"{SRC}: {message}"
    assert str(ei.value) == expect
    return ei.value


# ----------------------------------------------------------------------------- what keys build
def test_names_defaults_and_references():
    s = system_from_dict({"areas": [{}, {}, {"name": "c"}], "lines": [{"from": 1, "to": 2}, {"from": "c", "to": 2}],
                          "facts": [{"line": [2, 3]}, {"kind": "tcsc", "line": ["c", 2], "src": 2}]},
                         default_name="stem")
    assert s.name == "stem" and [a.name for a in s.areas] == ["area1", "area2", "c"]
    assert [(ln.a, ln.b, ln.T) for ln in s.lines] == [(0, 1, 0.0866), (2, 1, 0.0866)]
    d0, d1 = s.facts
    assert (d0.name, d0.kind, d0.line, d0.src, d0.T, d0.ka, d0.kb) == ("ipfc1", IPFC, 1, 1, 0.5, 1.0, 1.0)
    assert (d1.name, d1.kind, d1.line, d1.src, d1.kb) == ("tcsc2", TCSC, 1, 1, 0.0)
    assert system_from_dict({"areas": [{}]}).name == "system"
    assert load({"name": "n", "description": "d", "areas": [{}]}).name == "n"
    a = load(two(Kp=100.0, Tp=15, B=0.5, Pr=1000, delay=0.1)).areas[0]
    assert (a.Kp, a.Tp, a.B, a.Pr, a.delay) == (100.0, 15.0, 0.5, 1000.0, 0.1)
    assert isinstance(a.Tp, float) and isinstance(a.Pr, float)
    f = load({**two(), "facts": [{"kind": "tcps", "line": ["b", "a"], "T": 0.3, "ka": 0.2, "gain": 0.05}]}).facts[0]
    assert (f.kind, f.src, f.T, f.ka, f.gain, f.kb) == (TCPS, 1, 0.3, 0.2, 0.05, 0.0)


def test_units_inline_and_as_tables():
    a = load(two(unit="hydro", Tw=2.0, participation=1.0)).areas[0]
    assert a.units[0].kind is Hydro and a.units[0].params["Tw"] == 2.0
    a = load(two(Tg=0.1)).areas[0]
    assert a.units[0].kind is Reheat and a.units[0].params["Tg"] == 0.1
    a = load(two(units=[{"participation": 0.25}, {"kind": "gas", "participation": 0.75, "c": 1.5}])).areas[0]
    assert [u.kind for u in a.units] == [Reheat, Gas]
    assert [u.participation for u in a.units] == [0.25, 0.75] and a.units[1].params["c"] == 1.5
    # grc = true: the kind's literature rate (3 %/min reheat, 10 %/min non-reheat, 270 %/min hydro)
    for kind, rate in (("reheat", 0.03 / 60), ("nonreheat", 0.10 / 60), ("hydro", 2.70 / 60)):
        assert load(two(unit=kind, grc=True)).areas[0].units[0].grc == rate
        assert load(two(units=[{"kind": kind, "grc": True}])).areas[0].units[0].grc == rate
    assert load(two(grc=False)).areas[0].units[0].grc is None
    assert load(two(grc=0.002, deadband=0.0004)).areas[0].units[0].grc == 0.002
    assert load(two(deadband=0.0004)).areas[0].units[0].deadband == 0.0004
    assert load(two(units=[{"kind": "nonreheat", "deadband": 0}])).areas[0].units[0].deadband == 0.0


def test_controllers_from_the_config():
    s = load(two(controller={"kind": "pid", "derivative": "exact", "N": 50.0, "KP": 0.5}))
    spec = s.areas[0].controller
    assert spec == ControllerSpec(PID, derivative=DerivativeMode.EXACT, N=50.0, options={"KP": 0.5})
    assert s.areas[1].controller is None
    cs = ag.compile_system(s, facts=False)
    assert cs.controllers[1] == ControllerSpec(FPID)            # an area naming none: FPID
    assert cs.layout.default[cs.layout.names.index("area1.KP")] == 0.5
    spec = load(two(controller={"saturate": False, "tune_mf": True, "a_e1": 0.3, "K2": 1.5})).areas[0].controller
    assert spec.kind is FPID and (spec.get("saturate"), spec.get("tune_mf")) == (False, True)
    assert dict(spec.values) == {"a_e1": 0.3, "K2": 1.5} and dict(spec.options) == {"saturate": False, "tune_mf": True}
    assert spec.get("derivative") is DerivativeMode.EXACT
    spec = load(two(controller={"kind": "i"})).areas[0].controller
    assert spec == ControllerSpec(I)
    spec = load(two(controller={"kind": "pi", "KI": 1}))
    assert dict(spec.areas[0].controller.values) == {"KI": 1.0}


def test_fuzzy_rule_bases_from_the_config():
    def flc(d):
        return load(two(controller={"kind": "fpid", "flc": d})).areas[0].controller.get("flc")

    assert flc({}) == FLC(*(MembershipSet.symmetric5(0.5),) * 3, tuple(map(tuple, PAPER_RULES)))
    u3 = MembershipSet.uniform(3, "triangular")
    assert flc({"mf": 3}) == FLC(u3, u3, u3, uniform_rules(3, 3, 3))
    t = [MembershipSet.uniform(n, "trapezoidal") for n in (3, 5, 7)]
    assert flc({"mf": [3, 5, 7], "shape": "trapezoidal"}) == FLC(*t, uniform_rules(3, 5, 7))
    assert flc({"shape": "trapezoidal"}).e1 == MembershipSet.uniform(5, "trapezoidal")
    sets = [[-1.0, -1.0, 0.0], [-1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]
    rules = [[0, 0, 1], [0, 1, 2], [1, 2, 2]]
    got = flc({"mf": 3, "e1": sets, "rules": rules})
    assert got.e1 == MembershipSet(tuple(map(tuple, sets))) and got.rules == tuple(map(tuple, rules))
    assert got.e2 == u3
    rules5 = [[4 - v for v in r] for r in PAPER_RULES]
    assert flc({"rules": rules5}).rules == tuple(map(tuple, rules5))


def test_user_components_named_relative_to_the_file(tmp_path):
    (tmp_path / "comp").mkdir()
    (tmp_path / "comp" / "mine.py").write_text(
        "from agclab.components import Controller, GeneratingUnit, Param, ParamKind, State\n"
        "from agclab.components.facts.common import FirstOrderFacts\n"
        "class Gain(Controller):\n"
        "    K = Param(0.4, kind=ParamKind.TUNABLE, bounds=(0.0, 1.0))\n"
        "    def equations(self, p, x, u, dx, y):\n"
        "        y.uc = -p.K * u.ace\n"
        "class Lag(GeneratingUnit):\n"
        "    Ta = Param(0.2, kind=ParamKind.PLANT, low=0.0, low_open=True)\n"
        "    states = (State('a'),)\n"
        "    def equations(self, p, x, u, dx, y):\n"
        "        dx.a = (u.u - x.a) / p.Ta\n"
        "        y.Pm = x.a\n"
        "class Dev(FirstOrderFacts):\n"
        "    extra = Param(2.0)\n")
    text = ('[[areas]]\nunit = "comp/mine.py:Lag"\nTa = 0.3\n[areas.controller]\nkind = "comp/mine.py:Gain"\nK = 0.6\n'
            '[[areas]]\n[[areas.units]]\nkind = "comp/mine.py:Lag"\n'
            '[[lines]]\nfrom = 1\nto = 2\n'
            '[[facts]]\nkind = "comp/mine.py:Dev"\nline = [1, 2]\nextra = 3.0\n')
    path = tmp_path / "sys.toml"
    path.write_text(text)
    s = load_system(path)
    assert s.name == "sys"
    u = s.areas[0].units[0]
    assert u.kind.__name__ == "Lag" and u.params == {"Ta": 0.3}
    assert s.areas[1].units[0].params == {"Ta": 0.2}
    spec = s.areas[0].controller
    assert spec.kind.__name__ == "Gain" and dict(spec.values) == {"K": 0.6}
    dev = s.facts[0]
    assert dev.name == "dev1" and dev.values == (("extra", 3.0),)
    assert dev.component(line_T=0.0866).values()["extra"] == 3.0
    cs = ag.compile_system(s, facts=True)
    assert "area1.unit1.Ta" in cs.plant_defaults and cs.layout.names[0] == "area1.K"
    # the same name from another folder is not found
    other = tmp_path / "elsewhere"
    other.mkdir()
    (other / "sys.toml").write_text(text)
    with pytest.raises(ConfigError) as ei:
        load_system(other / "sys.toml")
    missing = f"component file '{other / 'comp' / 'mine.py'}' does not exist"
    assert str(ei.value) == (f"{other / 'sys.toml'}: 4 errors:\n"         # every use of the file, at once
                             f"  areas[1] (area1).unit: {missing}\n"
                             f"  areas[1] (area1).controller.kind: {missing}\n"
                             f"  areas[2] (area2).units[1] (mine.py:Lag).kind: {missing}\n"
                             f"  facts[1].kind: {missing}")
    assert [e.field for e in ei.value.errors] == ["areas[1] (area1).unit", "areas[1] (area1).controller.kind",
                                                   "areas[2] (area2).units[1] (mine.py:Lag).kind",
                                                   "facts[1].kind"]


# ----------------------------------------------------------------------------- every message
ALLOWED_AREA = ("B, Kp, Kr, Pr, R, Tg, Tp, Tr, Tt, controller, deadband, delay, grc, name, participation, unit, "
                "units")   # an area with one reheat unit: the area's keys and a reheat unit's


def test_top_level_and_area_messages():
    fails({"areas": [{}], "solver": 1}, "(top level)",
          "unknown key 'solver'; allowed: agc_period, areas, description, facts, lines, name, output, regulation, "
          "sources, step_load, storage, tuning")
    fails([1], "(top level)", "expected a table, got [1]")
    fails({"name": "", "areas": [{}]}, "name", "expected a non-empty string, got ''")
    fails({"name": 3, "areas": [{}]}, "name", "expected a non-empty string, got 3")
    fails({"description": 1, "areas": [{}]}, "description", "expected a string, got 1")
    fails({}, "areas", "at least one [[areas]] table is required")
    fails({"areas": []}, "areas", "at least one [[areas]] table is required")
    fails({"areas": {"a": 1}}, "areas", "at least one [[areas]] table is required")
    fails({"areas": [3]}, "areas[1]", "expected a table, got 3")
    fails({"areas": [{"bogus": 1, "zz": 2}]}, None,
          f"2 errors:\n  areas[1] (area1): unknown key 'bogus'; allowed for an area with a unit of kind 'reheat': "
          f"{ALLOWED_AREA}\n  areas[1] (area1): unknown key 'zz'; allowed for an area with a unit of kind 'reheat': "
          f"{ALLOWED_AREA}")
    fails({"areas": [{"name": ""}]}, "areas[1].name", "expected a non-empty string, got ''")
    fails({"areas": [{"name": 1}]}, "areas[1].name", "expected a non-empty string, got 1")
    fails({"areas": [{"Tg": 0.1, "units": [{}]}]}, "areas[1] (area1)",
          "give either [[areas.units]] tables or inline unit keys, not both (inline: Tg)")
    fails({"areas": [{"unit": "gas", "units": [{}]}]}, "areas[1] (area1)",
          "give either [[areas.units]] tables or inline unit keys, not both (inline: unit)")
    fails({"areas": [{"units": []}]}, "areas[1] (area1).units", "expected a non-empty array of unit tables")
    fails({"areas": [{"units": {"kind": "gas"}}]}, "areas[1] (area1).units", "expected a non-empty array of unit tables")
    fails({"areas": [{"units": [5]}]}, "areas[1] (area1).units[1]", "expected a table, got 5")
    fails({"areas": [{"Kp": "1"}]}, "areas[1] (area1).Kp", "expected a number, got '1'")
    fails({"areas": [{"delay": True}]}, "areas[1] (area1).delay", "expected a number, got True")
    fails({"areas": [{"Kp": 0}]}, "areas[1] (area1).Kp", "must be > 0, got 0.0")
    fails({"areas": [{}, {"name": "area1"}]}, "areas[2] (area1).name",
          "area names must be unique: 'area1' is also areas[1] (area1)")
    fails({"areas": [{"units": [{"participation": 0.5}]}]}, "areas[1] (area1).units",
          "participation factors must sum to 1 (within 1e-9), got 0.5")


def test_unit_messages():
    assert "'nuclear'" in fails_prefix(two(unit="nuclear"), "areas[1] (a).unit")   # registry's message
    fails(two(unit=3), "areas[1] (a).unit", "expected a name such as 'reheat' or 'file.py:ClassName', got 3")
    fails(two(unit=""), "areas[1] (a).unit", "expected a name such as 'reheat' or 'file.py:ClassName', got ''")
    fails(two(units=[{"kind": 2}]), "areas[1] (a).units[1].kind",
          "expected a name such as 'reheat' or 'file.py:ClassName', got 2")
    fails(two(units=[{"kind": "gas", "Tg": 1.0}]), "areas[1] (a).units[1] (gas)",
          "unknown key 'Tg'; allowed for kind 'gas': R, Tcd, Tcr, Tf, X, Y, b, c, deadband, grc, kind, participation")
    fails(two(unit="hydro", Tg=1.0), "areas[1] (a)",
          "unknown key 'Tg'; allowed for an area with a unit of kind 'hydro': B, Kp, Pr, R, T1, T2, TR, Tp, Tw, "
          "controller, deadband, delay, grc, name, participation, unit, units")
    fails(two(Tg="x"), "areas[1] (a).Tg", "expected a number, got 'x'")
    fails(two(grc="fast"), "areas[1] (a).grc", "expected a number, got 'fast'")
    fails(two(participation=[1]), "areas[1] (a).participation", "expected a number, got [1]")
    fails(two(unit="gas", grc=True), "areas[1] (a).grc", "no default GRC for a gas unit; give the rate in pu/s")
    fails(two(Tg=-1), "areas[1] (a).Tg", "must be > 0, got -1.0")
    fails(two(grc=-1), "areas[1] (a).grc", "must be > 0, got -1.0")
    fails(two(unit="hydro", deadband=0.1), "areas[1] (a).deadband",
          "the dead-band model (describing-function governor) is defined for thermal governors only, not for a "
          "hydro unit")


def fails_prefix(doc, field):
    with pytest.raises(ConfigError) as ei:
        load(doc)
    msg = str(ei.value)
    assert msg.startswith(f"{SRC}: {field}: "), msg
    return msg


def test_controller_messages():
    fails(two(controller=5), "areas[1] (a).controller", "expected a table, got 5")
    fails(two(controller={"kind": 1}), "areas[1] (a).controller.kind",
          "expected a name such as 'fpid' or 'file.py:ClassName', got 1")
    fails(two(controller={"kind": "pi", "KD": 1.0}), "areas[1] (a).controller",
          "unknown key 'KD'; allowed for kind 'pi': KI, KP, kind")
    fails(two(controller={"kind": "pi", "KP": "x"}), "areas[1] (a).controller.KP", "expected a number, got 'x'")
    fails(two(controller={"kind": "pid", "N": 0}), "areas[1] (a).controller.N", "must be > 0, got 0")
    fails(two(controller={"kind": "pid", "derivative": "fast"}), "areas[1] (a).controller.derivative",
          "unknown value 'fast'; allowed: 'filtered', 'exact'")
    fails(two(controller={"saturate": 1}), "areas[1] (a).controller.saturate", "expected true or false, got 1")
    fails(two(controller={"kind": "fpid", "tune_mf": True, "flc": {"mf": 3}}), "areas[1] (a).controller",
          "controller fpid: tune_mf needs the symmetric five-set membership functions (-1, -a, 0, a, 1); this FLC "
          "has other sets")
    msg = fails_prefix(two(controller={"kind": "lqr"}), "areas[1] (a).controller.kind")
    assert "'lqr'" in msg


def test_flc_messages():
    f = "areas[1] (a).controller.flc"

    def bad(d, field, message):
        fails(two(controller={"kind": "fpid", "flc": d}), field, message)
    bad(3, f, "expected a table, got 3")
    bad({"sets": 3}, f, "unknown key 'sets'; allowed: e1, e2, mf, rules, shape, y")
    bad({"shape": "gauss"}, f"{f}.shape", "unknown shape 'gauss'; allowed: 'triangular', 'trapezoidal'")
    for mf in (1, True, [3, 3], [3, 3, 1], 2.5, "5"):
        bad({"mf": mf}, f"{f}.mf", "expected the number of membership functions (an integer >= 2, e.g. 3, 5 or 7) "
                                   f"or three of them [e1, e2, y], got {mf!r}")
    bad({"e1": 3}, f"{f}.e1", "expected a list of membership functions, each [left, peak, right] or "
                              "[left, top-left, top-right, right]")
    bad({"y": [1, 2]}, f"{f}.y", "expected a list of membership functions, each [left, peak, right] or "
                                 "[left, top-left, top-right, right]")
    for rules in (3, [1, 2], [[1, "a"]], [[True]]):
        bad({"rules": rules}, f"{f}.rules", "expected a table of integers (output set of each rule, -1 for none), "
                                            "one row per set of e1")
    msg = fails_prefix(two(controller={"kind": "fpid", "flc": {"e1": [[0.0, -1.0, 1.0]]}}), f"{f}.e1")
    assert msg


def test_line_and_facts_messages():
    base = {"areas": [{"name": "a"}, {"name": "b"}, {"name": "c"}],
            "lines": [{"from": "a", "to": "b"}, {"from": "b", "to": "c"}]}
    fails({**base, "lines": "x"}, "lines", "expected an array of [[lines]] tables")
    fails({**base, "lines": [3]}, "lines[1]", "expected a table, got 3")
    fails({**base, "lines": [{"from": "a", "to": "b", "X": 1}]}, "lines[1] (a-b)", "unknown key 'X'; allowed: T, from, to")
    fails({**base, "lines": [{"to": "b"}]}, "lines[1]", "missing key 'from' (an area name)")
    fails({**base, "lines": [{"from": "a"}]}, "lines[1]", "missing key 'to' (an area name)")
    fails({**base, "lines": [{"from": "a", "to": "z"}]}, "lines[1].to", "names area 'z', which does not exist; areas: a, b, c")
    fails({**base, "lines": [{"from": 0, "to": "b"}]}, "lines[1].from", "area number 0 out of range 1..3")
    fails({**base, "lines": [{"from": 4, "to": "b"}]}, "lines[1].from", "area number 4 out of range 1..3")
    fails({**base, "lines": [{"from": True, "to": "b"}]}, "lines[1].from", "expected an area name or number, got True")
    fails({**base, "lines": [{"from": 1.0, "to": "b"}]}, "lines[1].from", "expected an area name or number, got 1.0")
    fails({**base, "lines": [{"from": "a", "to": 1}]}, "lines[1] (a-a)",
          "a line must join two different areas, got 'a' twice")
    fails({**base, "lines": [*base["lines"], {"from": "b", "to": 1}]}, "lines[3] (b-a)",
          "duplicate line between b and a (also lines[1] (a-b))")
    fails({**base, "lines": [{"from": 2, "to": 3, "T": "x"}]}, "lines[1] (b-c).T", "expected a number, got 'x'")
    fails({**base, "lines": [{"from": "a", "to": "b", "T": -1}]}, "lines[1] (a-b).T", "must be > 0, got -1.0")
    fails({**base, "lines": [{"from": "a", "to": "b"}]}, "lines",
          "the tie-line graph is not connected: ['c'] cannot be reached from a")
    fails({**base, "facts": {}}, "facts", "expected an array of [[facts]] tables")
    fails({**base, "facts": [1]}, "facts[1]", "expected a table, got 1")
    fails({**base, "facts": [{"line": ["a", "b"], "kc": 1}]}, "facts[1] (ipfc1)",
          "unknown key 'kc'; allowed for kind 'ipfc': T, gain, ka, kb, kind, line, name, src")
    fails({**base, "facts": [{"line": ["a", "b"], "KA": 1}]}, "facts[1] (ipfc1)",
          "unknown key 'KA'; did you mean 'ka'? allowed for kind 'ipfc': T, gain, ka, kb, kind, line, name, src")
    fails({**base, "facts": [{"kind": "tcsc", "line": ["a", "b"], "kb": 1}]}, "facts[1] (tcsc1).kb",
          "kb (the line-flow feedback) belongs to the IPFC model; a tcsc device is driven by df only (kb = 0)")
    for ln in (None, "a-b", ["a"], ["a", "b", "c"]):
        doc = {**base, "facts": [{"line": ln} if ln is not None else {}]}
        fails(doc, "facts[1] (ipfc1).line",
              f"expected the line's two end areas, e.g. [\"area1\", \"area2\"], got {ln!r}")
    fails({**base, "facts": [{"line": ["a", "c"]}]}, "facts[1] (ipfc1).line", "there is no line between a and c")
    fails({**base, "facts": [{"line": ["a", "q"]}]}, "facts[1] (ipfc1).line[2]",
          "names area 'q', which does not exist; areas: a, b, c")
    fails({**base, "facts": [{"line": ["q", "a"]}]}, "facts[1] (ipfc1).line[1]",
          "names area 'q', which does not exist; areas: a, b, c")
    fails({**base, "facts": [{"line": ["a", "b"], "src": "c"}]}, "facts[1] (ipfc1).src",
          "names area 'c', which is not an end of the device's line (a, b)")
    fails({**base, "facts": [{"line": ["a", "b"], "src": 7}]}, "facts[1] (ipfc1).src", "area number 7 out of range 1..3")
    for name in ("", "a.b", 3):
        fails({**base, "facts": [{"line": ["a", "b"], "name": name}]}, "facts[1].name",
              f"expected a non-empty name without dots, got {name!r}")
    fails({**base, "facts": [{"line": ["a", "b"]}, {"line": ["b", "c"], "name": "ipfc1"}]}, "facts[2] (ipfc1).name",
          "duplicate device name 'ipfc1'")
    for p in ("T", "ka", "kb", "gain"):
        fails({**base, "facts": [{"line": ["a", "b"], p: "x"}]}, f"facts[1] (ipfc1).{p}", "expected a number, got 'x'")
    fails({**base, "facts": [{"line": ["a", "b"], "T": 0}]}, "facts[1] (ipfc1).T", "must be > 0, got 0.0")
    fails({**base, "facts": [{"kind": 3, "line": ["a", "b"]}]}, "facts[1].kind",
          "expected a name such as 'ipfc' or 'file.py:ClassName', got 3")
    assert "'statcom'" in fails_prefix({**base, "facts": [{"kind": "statcom", "line": ["a", "b"]}]}, "facts[1].kind")


def test_file_messages(tmp_path):
    with pytest.raises(ConfigError) as ei:
        load_system(tmp_path / "none.toml")
    assert str(ei.value) == f"{tmp_path / 'none.toml'}: cannot read system description (No such file or directory)"
    p = tmp_path / "bad.toml"
    p.write_bytes(b"name = \"\xff\"\n")
    with pytest.raises(ConfigError) as ei:
        load_system(p)
    assert str(ei.value) == f"{p}: not UTF-8 text"
    p.write_text("name = \n")
    with pytest.raises(ConfigError) as ei:
        load_system(p)
    assert str(ei.value).startswith(f"{p}: not valid TOML: ")
    p.write_text('[[areas]]\nKp = 0.0\n')
    with pytest.raises(ConfigError) as ei:
        load_system(p)
    assert str(ei.value) == f"{p}: areas[1] (area1).Kp: must be > 0, got 0.0"
    assert ei.value.source == str(p) and ei.value.field == "areas[1] (area1).Kp" and ei.value.detail == "must be > 0, got 0.0"


def test_fuzzy_rule_bases_per_input_and_their_errors():
    def flc(d):
        return load(two(controller={"kind": "fpid", "flc": d})).areas[0].controller.get("flc")

    sets = ((-1.0, -1.0, 0.2), (-1.0, 0.2, 1.0), (0.2, 1.0, 1.0))      # not the uniform three
    other = ((-1.0, -1.0, -0.3), (-1.0, -0.3, 1.0), (-0.3, 1.0, 1.0))
    got = flc({"mf": 3, "e2": [list(m) for m in sets], "y": [list(m) for m in other]})
    assert got.e2 == MembershipSet(sets) and got.y == MembershipSet(other)
    assert got.e1 == MembershipSet.uniform(3, "triangular") != got.e2
    for counts in ([6, 5, 5], [5, 6, 5], [5, 5, 6], [2, 2, 2]):
        f = flc({"mf": counts})
        assert (f.e1.n, f.e2.n, f.y.n) == tuple(counts) and f.rules == uniform_rules(*counts)
    assert flc({"mf": 2}).e1 == MembershipSet.uniform(2, "triangular")
    fld = "areas[1] (a).controller.flc"
    fails(two(controller={"kind": "fpid", "flc": {"rules": [[0, 1], [1, 0]]}}), fld,
          "the rule table must have 5 rows (sets of e1) and 5 columns (sets of e2), got shape (2, 2)")
    fails(two(controller={"kind": "fpid", "flc": {"mf": 3, "rules": [[0, 0, 1], [0, 1, 2], [1, 2, 9]]}}), fld,
          "rule outputs must be -1 (no rule) or 0..2, got values 0..9")
    fails(two(controller={"kind": "fpid", "flc": {"e1": [[0.0, -1.0, 1.0]]}}), f"{fld}.e1",
          "membership function 0: need -1 <= a <= b <= c <= d <= 1, got (0.0, -1.0, 1.0)")


def test_component_names_resolved_against_the_file(tmp_path):
    body = ("from agclab.components import GeneratingUnit, Param, ParamKind, State\n"
            "class Lag(GeneratingUnit):\n"
            "    Ta = Param(0.2, kind=ParamKind.PLANT, low=0.0, low_open=True)\n"
            "    states = (State('a'),)\n"
            "    def equations(self, p, x, u, dx, y):\n"
            "        dx.a = (u.u - x.a) / p.Ta\n"
            "        y.Pm = x.a\n")
    (tmp_path / "mine.py").write_text(body)
    (tmp_path / "x:y").mkdir()
    (tmp_path / "x:y" / "mine.py").write_text(body)
    for kind in ("mine.py:Lag", "x:y/mine.py:Lag"):
        s = system_from_dict({"areas": [{"unit": kind, "Ta": 0.5}]}, source=str(tmp_path / "sys.toml"))
        assert s.areas[0].units[0].kind.__name__ == "Lag" and s.areas[0].units[0].params == {"Ta": 0.5}
    # a module path is not a file path: the same with and without a source file
    for src in (None, str(tmp_path / "sys.toml")):
        s = system_from_dict({"areas": [{"unit": "agclab.components.units.reheat:Reheat", "Tg": 0.1}]}, source=src)
        assert s.areas[0].units[0].params["Tg"] == 0.1
    # a missing file is named as the loader looked for it, next to the config
    with pytest.raises(ConfigError) as ei:
        system_from_dict({"areas": [{"unit": "comp/mine:Lag"}]}, source=str(tmp_path / "sys.toml"))
    assert str(ei.value) == (f"{tmp_path / 'sys.toml'}: areas[1] (area1).unit: component file "
                             f"{str(tmp_path / 'comp' / 'mine')!r} does not exist")
    # with [[areas.units]], the area's inline keys are the built-in units' (a user's unit
    # named inline does not bring its own)
    fails({"areas": [{"unit": str(tmp_path / "mine.py") + ":Lag", "Ta": 0.5, "units": [{}]}]}, None,
          "2 errors:\n"
          "  areas[1] (area1): unknown key 'Ta'; allowed for an area with [[areas.units]]: B, Kp, Pr, Tp, controller, "
          "delay, name, units\n"
          "  areas[1] (area1): give either [[areas.units]] tables or inline unit keys, not both (inline: unit)")
    fails({"areas": [{"unit": str(tmp_path / "mine.py") + ":Lag", "units": [{}]}]}, "areas[1] (area1)",
          "give either [[areas.units]] tables or inline unit keys, not both (inline: unit)")
    fails(two(Tg=0.1, R=2.0, units=[{}]), "areas[1] (a)",
          "give either [[areas.units]] tables or inline unit keys, not both (inline: R, Tg)")


def test_grc_flag_and_deadband_together_and_device_parameters():
    u = load(two(grc=True, deadband=0.0004)).areas[0].units[0]
    assert (u.grc, u.deadband) == (0.03 / 60.0, 0.0004)
    u = load(two(units=[{"grc": False, "deadband": 0.0003}])).areas[0].units[0]
    assert (u.grc, u.deadband) == (None, 0.0003)
    doc = {**two(), "facts": [{"kind": "ipfc", "line": ["a", "b"], "T": 0.3, "ka": 0.2, "kb": 0.4, "gain": 1.1}]}
    d = load(doc).facts[0]
    assert (d.T, d.ka, d.kb, d.gain, d.given()) == (0.3, 0.2, 0.4, 1.1, {"T": 0.3, "ka": 0.2, "kb": 0.4, "gain": 1.1})


def test_a_users_device_parameters_and_their_errors(tmp_path):
    (tmp_path / "dev.py").write_text("from agclab.components import Param\n"
                                     "from agclab.components.facts.common import FirstOrderFacts\n"
                                     "class Dev(FirstOrderFacts):\n"
                                     "    extra = Param(2.0)\n    more = Param(1.0)\n")
    kind = str(tmp_path / "dev.py") + ":Dev"
    d = load({**two(), "facts": [{"kind": kind, "line": ["a", "b"], "more": 3, "T": 0.7}]}).facts[0]
    assert d.given() == {"more": 3.0, "T": 0.7} and d.T == 0.7 and d.get("extra") == 2.0
    fails({**two(), "facts": [{"kind": kind, "line": ["a", "b"], "extra": "x"}]}, "facts[1] (dev1).extra",
          "expected a number, got 'x'")
    fails({**two(), "facts": [{"kind": kind, "line": ["a", "b"], "other": 1}]}, "facts[1] (dev1)",
          "unknown key 'other'; allowed for kind 'dev.py:Dev': T, extra, gain, ka, kb, kind, line, more, name, src")
