"""Validation of TOML system descriptions: malformed files and random configurations.

What is compared:

* a battery of malformed files, each written to a temporary file and loaded with
  :func:`agclab.load_system`; the raised :class:`agclab.errors.ConfigError` must name the
  file, the offending field, the bad value and (where the case has one) what is allowed:
  each case lists the message fragments it expects (plain substring checks, so the exact
  wording may change as long as the facts stay in the message);
* a property test (hypothesis) on random configurations, built by mutating a valid
  description (values replaced by numbers, non-finite floats, strings, booleans, arrays,
  tables; keys deleted; unknown keys added), serialised to TOML and loaded from a file:
  each either loads (and then compiles and yields kernel coefficients) or raises an
  :class:`agclab.errors.AgclabError` whose message starts with the file name -- never any
  other exception.

No tolerances are involved: messages are matched as substrings.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings as hsettings, strategies as st

import agclab as ag
from agclab.errors import AgclabError, ConfigError

BASE = """\
name = "base"

[[areas]]
name = "north"
Kp = 120.0
Tp = 20.0
B = 0.425
unit = "reheat"
Tg = 0.08

[[areas]]
name = "south"

[[lines]]
from = "north"
to = "south"
T = 0.0866

[[facts]]
name = "ipfc1"
kind = "ipfc"
line = ["north", "south"]
src = "north"
T = 0.5
"""


def _write(tmp_path: Path, text: str, name: str = "system.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_base_file_loads(tmp_path):
    s = ag.load_system(_write(tmp_path, BASE))
    assert s.name == "base" and s.n_areas == 2 and len(s.lines) == 1 and len(s.facts) == 1
    assert s.areas[1].name == "south" and s.areas[1].units[0].params["Tg"] == 0.08


def _sub(old: str, new: str, text: str = BASE) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


#: (id, file text, expected fragments of the message besides the file name)
CASES = [
    # -- syntax and encoding
    ("not-toml", "name = \n[[areas]\n", ["not valid TOML"]),
    ("unknown-top-key", 'solver = "rk4"\n' + BASE, ["(top level)", "'solver'", "allowed"]),
    ("unknown-area-key", _sub('Tp = 20.0', 'Tp = 20.0\ninertia = 5.0'), ["areas[1] (north)", "'inertia'", "allowed"]),
    ("unknown-line-key", _sub('T = 0.0866', 'T = 0.0866\nX = 0.1'), ["lines[1] (north-south)", "'X'", "allowed"]),
    ("unknown-facts-key", _sub('T = 0.5', 'T = 0.5\nkc = 1.0'), ["facts[1] (ipfc1)", "'kc'", "allowed"]),
    ("unit-key-for-other-kind", _sub('Tg = 0.08', 'Tw = 1.0'), ["areas[1] (north): unknown key 'Tw'", "reheat", "allowed"]),
    ("unknown-unit-kind", _sub('unit = "reheat"', 'unit = "nuclear"'),
     ["areas[1] (north).unit", "'nuclear'", "reheat", "hydro"]),
    ("unknown-facts-kind", _sub('kind = "ipfc"', 'kind = "statcom"'), ["facts[1].kind", "'statcom'", "ipfc"]),
    # -- types
    ("string-number", _sub('Kp = 120.0', 'Kp = "120"'), ["areas[1] (north).Kp", "'120'", "number"]),
    ("bool-number", _sub('T = 0.0866', 'T = true'), ["lines[1] (north-south).T", "True", "number"]),
    ("array-number", _sub('Tg = 0.08', 'Tg = [0.08]'), ["areas[1] (north).Tg", "[0.08]", "number"]),
    ("areas-not-array", "areas = 3\n", ["areas", "[[areas]]"]),
    ("no-areas", 'name = "x"\n', ["areas", "at least one"]),
    ("area-not-table", "areas = [1, 2]\n", ["2 errors:", "areas[1]: expected a table, got 1", "areas[2]: expected a table, got 2"]),
    ("lines-not-array", 'lines = "north-south"\n' + _sub('[[lines]]\nfrom = "north"\nto = "south"\nT = 0.0866\n', ''),
     ["lines", "array"]),
    ("name-not-string", _sub('name = "base"', 'name = 7'), ["name", "7", "string"]),
    ("area-name-not-string", _sub('name = "south"', 'name = 2.5'), ["areas[2].name", "2.5", "string"]),
    # -- values
    ("nan-time-constant", _sub('Tp = 20.0', 'Tp = nan'), ["areas[1] (north).Tp", "nan", "finite"]),
    ("inf-time-constant", _sub('Tg = 0.08', 'Tg = inf'), ["areas[1] (north).Tg", "inf", "finite"]),
    ("zero-time-constant", _sub('Tg = 0.08', 'Tg = 0.0'), ["areas[1] (north).Tg", "0.0", "> 0"]),
    ("negative-time-constant", _sub('Tp = 20.0', 'Tp = -20.0'), ["areas[1] (north).Tp", "-20.0", "> 0"]),
    ("negative-zero-time-constant", _sub('Tg = 0.08', 'Tg = -0.0'), ["areas[1] (north).Tg", "-0.0", "> 0"]),
    ("zero-droop", _sub('Tg = 0.08', 'R = 0'), ["areas[1] (north).R", "0", "> 0"]),
    ("negative-Kr", _sub('Tg = 0.08', 'Kr = -0.5'), ["areas[1] (north).Kr", "-0.5", ">= 0"]),
    ("zero-bias", _sub('B = 0.425', 'B = 0.0'), ["areas[1] (north).B", "0.0", "> 0"]),
    ("negative-delay", _sub('B = 0.425', 'B = 0.425\ndelay = -0.1'), ["areas[1] (north).delay", "-0.1", ">= 0"]),
    ("zero-sync-coefficient", _sub('T = 0.0866', 'T = 0.0'), ["lines[1] (north-south).T", "0.0", "> 0"]),
    ("nan-sync-coefficient", _sub('T = 0.0866', 'T = nan'), ["lines[1] (north-south).T", "nan", "finite"]),
    ("zero-facts-time-constant", _sub('T = 0.5', 'T = 0'), ["facts[1] (ipfc1).T", "0", "> 0"]),
    ("inf-facts-gain", _sub('T = 0.5', 'T = 0.5\nka = -inf'), ["facts[1] (ipfc1).ka", "-inf", "finite"]),
    ("participation-sum", _sub('name = "south"', 'name = "south"\n[[areas.units]]\nkind = "reheat"\n'
                               'participation = 0.6\n[[areas.units]]\nkind = "hydro"\nparticipation = 0.3'),
     ["areas[2] (south)", "participation", "sum to 1", "0.9"]),
    ("units-and-inline", _sub('name = "south"', 'name = "south"\nTg = 0.1\n[[areas.units]]\nkind = "reheat"'),
     ["areas[2] (south)", "either", "Tg"]),
    ("empty-units", _sub('name = "south"', 'name = "south"\nunits = []'), ["areas[2] (south).units", "non-empty"]),
    # -- structure
    ("duplicate-area-name", _sub('name = "south"', 'name = "north"'), ["areas[2] (north).name", "unique", "north", "also areas[1] (north)"]),
    ("line-to-missing-area", _sub('to = "south"', 'to = "east"'), ["lines[1].to", "'east'", "north", "south"]),
    ("line-area-number-out-of-range", _sub('to = "south"', 'to = 3'), ["lines[1].to", "3", "1..2"]),
    ("line-missing-end", _sub('to = "south"\n', ''), ["lines[1]", "'to'"]),
    ("self-loop", _sub('to = "south"', 'to = "north"'), ["lines[1] (north-north)", "two different areas", "'north'"]),
    ("duplicate-line", BASE + '\n[[lines]]\nfrom = "south"\nto = "north"\n',
     ["lines[2] (south-north)", "duplicate", "north", "south", "(also lines[1] (north-south))"]),
    ("facts-on-missing-line", BASE.replace('[[areas]]\nname = "south"\n',
                                           '[[areas]]\nname = "south"\n\n[[areas]]\nname = "east"\n')
     .replace('[[lines]]\nfrom = "north"\nto = "south"\nT = 0.0866\n',
              '[[lines]]\nfrom = "north"\nto = "south"\nT = 0.0866\n\n[[lines]]\nfrom = "south"\nto = "east"\n')
     .replace('line = ["north", "south"]', 'line = ["north", "east"]'),
     ["facts[1] (ipfc1).line", "no line", "north", "east"]),
    ("facts-on-missing-area", _sub('line = ["north", "south"]', 'line = ["north", "west"]'),
     ["facts[1] (ipfc1).line[2]", "'west'"]),
    ("facts-line-shape", _sub('line = ["north", "south"]', 'line = "north-south"'),
     ["facts[1] (ipfc1).line", "'north-south'", "two end areas"]),
    ("facts-src-not-an-end", BASE.replace('[[areas]]\nname = "south"\n',
                                          '[[areas]]\nname = "south"\n\n[[areas]]\nname = "east"\n')
     .replace('[[lines]]\nfrom = "north"\nto = "south"\nT = 0.0866\n',
              '[[lines]]\nfrom = "north"\nto = "south"\nT = 0.0866\n\n[[lines]]\nfrom = "south"\nto = "east"\n')
     .replace('src = "north"', 'src = "east"'),
     ["facts[1] (ipfc1).src", "'east'", "not an end"]),
    ("facts-name-with-dot", _sub('name = "ipfc1"', 'name = "ipfc.1"'), ["facts[1].name", "'ipfc.1'", "dots"]),
    ("duplicate-facts-name", BASE + '\n[[facts]]\nname = "ipfc1"\nline = ["south", "north"]\nsrc = "south"\n',
     ["facts[2] (ipfc1).name", "duplicate", "'ipfc1'"]),
    ("disconnected", BASE.replace('[[areas]]\nname = "south"\n',
                                  '[[areas]]\nname = "south"\n\n[[areas]]\nname = "island"\n'),
     ["lines", "not connected", "island"]),
    ("grc-default-for-gas", _sub('name = "south"', 'name = "south"\nunit = "gas"\ngrc = true'),
     ["areas[2] (south).grc", "gas"]),
]


@pytest.mark.parametrize("text,fragments", [pytest.param(t, f, id=i) for i, t, f in CASES])
def test_malformed_file(tmp_path, text, fragments):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as ei:
        ag.load_system(path)
    msg = str(ei.value)
    assert msg.startswith(str(path)), msg               # names the file first
    if "2 errors:" not in fragments:
        assert "\n" not in msg, msg                     # one error: one line, for the CLI
    for frag in fragments:
        assert frag in msg, (frag, msg)


def test_unreadable_and_non_utf8_files(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ConfigError, match=re.escape(str(missing))):
        ag.load_system(missing)
    bad = tmp_path / "latin1.toml"
    bad.write_bytes('name = "Z\xfcrich"\n'.encode("latin-1"))
    with pytest.raises(ConfigError, match="UTF-8"):
        ag.load_system(bad)
    with pytest.raises(ConfigError, match=re.escape(str(tmp_path))):
        ag.load_system(tmp_path)                          # a directory


def test_description_must_be_a_string(tmp_path):
    with pytest.raises(ConfigError, match="description"):
        ag.load_system(_write(tmp_path, "description = 5\n" + BASE))


def test_area_and_facts_references_by_number(tmp_path):
    text = _sub('from = "north"\nto = "south"', 'from = 1\nto = 2')
    text = _sub('line = ["north", "south"]', 'line = [2, 1]', text)
    s = ag.load_system(_write(tmp_path, text))
    assert (s.lines[0].a, s.lines[0].b) == (0, 1) and s.facts[0].line == 0 and s.facts[0].src == 0


# ------------------------------------------------------------------ every error of a file at once
def test_all_errors_of_a_file_at_once_in_full(tmp_path):
    """Entries named 1-based with their name, the closest key suggested for a typo, only the
    keys of that unit kind listed, every error of the file in one message."""
    text = _sub('Tg = 0.08', 'Ttt = 0.3\nTg = -1.0', BASE)
    text = _sub('name = "south"', 'name = "south"\nunit = "hydro"\ntw = 1.0', text)
    text = _sub('T = 0.0866', 'T = 0.0', text)
    text = _sub('T = 0.5', 'T = 0.5\nKa = 2.0', text)
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as ei:
        ag.load_system(path)
    assert str(ei.value) == (
        f"{path}: 5 errors:\n"
        "  areas[1] (north): unknown key 'Ttt'; did you mean 'Tt'? allowed for an area with a unit of kind "
        "'reheat': B, Kp, Kr, Pr, R, Tg, Tp, Tr, Tt, controller, deadband, delay, grc, name, participation, unit, "
        "units\n"
        "  areas[1] (north).Tg: must be > 0, got -1.0\n"
        "  areas[2] (south): unknown key 'tw'; did you mean 'Tw'? allowed for an area with a unit of kind "
        "'hydro': B, Kp, Pr, R, T1, T2, TR, Tp, Tw, controller, deadband, delay, grc, name, participation, unit, "
        "units\n"
        "  lines[1] (north-south).T: must be > 0, got 0.0\n"
        "  facts[1] (ipfc1): unknown key 'Ka'; did you mean 'ka'? allowed for kind 'ipfc': T, gain, ka, kb, kind, "
        "line, name, src")
    e = ei.value
    assert e.source == str(path) and e.field is None and len(e.errors) == 5
    assert [x.field for x in e.errors] == ["areas[1] (north)", "areas[1] (north).Tg", "areas[2] (south)",
                                           "lines[1] (north-south).T", "facts[1] (ipfc1)"]
    assert all(x.source == str(path) and not x.errors for x in e.errors)


def test_one_error_stays_one_line(tmp_path):
    path = _write(tmp_path, _sub('Tg = 0.08', 'Ttt = 0.3', BASE))
    with pytest.raises(ConfigError) as ei:
        ag.load_system(path)
    assert str(ei.value) == (f"{path}: areas[1] (north): unknown key 'Ttt'; did you mean 'Tt'? allowed for an area "
                             "with a unit of kind 'reheat': B, Kp, Kr, Pr, R, Tg, Tp, Tr, Tt, controller, deadband, "
                             "delay, grc, name, participation, unit, units")
    assert ei.value.errors == () and ei.value.field == "areas[1] (north)"


def test_units_inside_an_area_are_named_by_their_kind(tmp_path):
    text = _sub('name = "south"', 'name = "south"\n[[areas.units]]\nkind = "reheat"\nparticipation = 0.5\n'
                'TG = 0.1\n[[areas.units]]\nkind = "hydro"\nparticipation = 0.5\nTw = -1.0', BASE)
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as ei:
        ag.load_system(path)
    assert str(ei.value) == (
        f"{path}: 2 errors:\n"
        "  areas[2] (south).units[1] (reheat): unknown key 'TG'; did you mean 'Tg'? allowed for kind 'reheat': Kr, "
        "R, Tg, Tr, Tt, deadband, grc, kind, participation\n"
        "  areas[2] (south).units[2] (hydro).Tw: must be > 0, got -1.0")


def test_errors_stop_at_the_limit(tmp_path):
    from agclab.config import MAX_ERRORS

    areas = "".join(f'[[areas]]\nname = "a{i}"\nKp = -{i + 1}.0\n' for i in range(MAX_ERRORS + 5))
    path = _write(tmp_path, areas)
    with pytest.raises(ConfigError) as ei:
        ag.load_system(path)
    lines = str(ei.value).split("\n")
    assert lines[0] == (f"{path}: {MAX_ERRORS} errors (reading stopped at the limit of {MAX_ERRORS}; "
                        "more may follow):")
    assert lines[1:] == [f"  areas[{i + 1}] (a{i}).Kp: must be > 0, got -{i + 1}.0" for i in range(MAX_ERRORS)]


def test_errors_that_make_later_checks_guesses_stop_the_reading(tmp_path):
    # not TOML: nothing else is read
    path = _write(tmp_path, "name = \n[[areas]\n")
    with pytest.raises(ConfigError) as ei:
        ag.load_system(path)
    assert "\n" not in str(ei.value) and str(ei.value).startswith(f"{path}: not valid TOML: ")
    # an area without a name of its own: the lines' and devices' references are not checked
    path = _write(tmp_path, _sub('name = "south"', 'name = 2.5\nKp = "x"'))
    with pytest.raises(ConfigError) as ei:
        ag.load_system(path)
    assert str(ei.value) == (f"{path}: 2 errors:\n  areas[2].name: expected a non-empty string, got 2.5\n"
                             "  areas[2].Kp: expected a number, got 'x'")
    # a line whose ends are unknown: a device on it is not refused for want of a line
    path = _write(tmp_path, _sub('to = "south"', 'to = "east"'))
    with pytest.raises(ConfigError) as ei:
        ag.load_system(path)
    assert str(ei.value) == f"{path}: lines[1].to: names area 'east', which does not exist; areas: north, south"
    # no [[areas]]: the error found before it, then this one
    path = _write(tmp_path, 'nmae = "x"\n[[area]]\nKp = 1.0\n')
    with pytest.raises(ConfigError) as ei:
        ag.load_system(path)
    assert str(ei.value) == (
        f"{path}: 3 errors:\n"
        "  (top level): unknown key 'nmae'; did you mean 'name'? allowed: agc_period, areas, description, facts, "
        "lines, name, output, regulation, sources, step_load, storage, tuning\n"
        "  (top level): unknown key 'area'; did you mean 'areas'? allowed: agc_period, areas, description, facts, "
        "lines, name, output, regulation, sources, step_load, storage, tuning\n"
        "  areas: at least one [[areas]] table is required")


def test_the_command_line_prints_every_error_and_one_error_as_one_line(tmp_path, capsys):
    from agclab.cli import main

    text = _sub('Tg = 0.08', 'Tg = -1.0', BASE)
    path = _write(tmp_path, _sub('T = 0.0866', 'T = 0.0', text))
    assert main(["simulate", "--config", str(path), "--controller", "pi"]) == 2
    err = capsys.readouterr().err
    assert err == (f"agclab simulate: error: {path}: 2 errors:\n"
                   "  areas[1] (north).Tg: must be > 0, got -1.0\n"
                   "  lines[1] (north-south).T: must be > 0, got 0.0\n")
    path = _write(tmp_path, text)
    assert main(["simulate", "--config", str(path), "--controller", "pi"]) == 2
    assert capsys.readouterr().err == f"agclab simulate: error: {path}: areas[1] (north).Tg: must be > 0, got -1.0\n"


# ------------------------------------------------------------------ property test
def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        r = repr(v)
        return r if any(c in r for c in ".en") else r + ".0"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(doc: dict) -> str:
    """Serialise a dict of TOML-representable values (everything inline)."""
    return "".join(f"{json.dumps(k)} = {_toml_value(v)}\n" for k, v in doc.items())


_BASE_DOC = tomllib.loads(BASE)
_BASE_DOC["areas"].append({"name": "east", "units": [
    {"kind": "hydro", "participation": 0.5}, {"kind": "gas", "participation": 0.5, "grc": 0.0017}]})
_BASE_DOC["lines"].append({"from": "south", "to": "east", "T": 0.05})
_BASE_DOC["facts"].append({"name": "tcsc1", "kind": "tcsc", "line": ["east", "south"], "src": "east"})

def test_base_of_the_random_configs_loads(tmp_path):
    """The mutated configurations start from a valid description (a base that the loader
    refused would leave the compile half of the property test untried)."""
    s = ag.load_system(_write(tmp_path, to_toml(_BASE_DOC), "base.toml"))
    assert [a.name for a in s.areas] == ["north", "south", "east"] and len(s.facts) == 2

_text = st.text(alphabet=st.characters(min_codepoint=32, max_codepoint=0x2FF,
                                       blacklist_categories=("Cs",)), max_size=8)
_names = st.sampled_from(["north", "south", "east", "area1", "ipfc", "reheat", "hydro", "gas",
                          "nonreheat", "tcsc", "ipfc1", "Tg", "T", "x.y", ""])
_scalar = st.one_of(
    st.integers(-5, 5), st.integers(-2**63, 2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e-320, 1e308, 0.5, 1.0]),
    st.booleans(), _text, _names)
_value = st.recursive(_scalar, lambda inner: st.one_of(
    st.lists(inner, max_size=3), st.dictionaries(_names, inner, max_size=3)), max_leaves=6)
_keys = st.sampled_from(sorted({"name", "kind", "unit", "units", "Kp", "Tp", "B", "Pr", "delay", "Tg",
                                "Tt", "Kr", "Tr", "R", "T1", "TR", "T2", "Tw", "X", "Y", "b", "c",
                                "Tf", "Tcr", "Tcd", "participation", "grc", "deadband", "from",
                                "to", "T", "line", "src", "ka", "kb", "gain", "areas", "lines",
                                "facts", "description", "bogus"}))


def _paths(doc, prefix=()):
    """Every (container, key) position in a nested doc."""
    out = []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out.append((doc, k))
            out += _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out.append((doc, i))
            out += _paths(v, prefix + (i,))
    return out


@st.composite
def mutated_configs(draw):
    doc = json.loads(json.dumps(_BASE_DOC))  # deep copy
    for _ in range(draw(st.integers(1, 4))):
        spots = _paths(doc)
        cont, key = spots[draw(st.integers(0, len(spots) - 1))]
        action = draw(st.sampled_from(["replace", "replace", "delete", "add", "scale"]))
        if action == "scale":  # a plausible edit, so that enough examples load and compile
            if isinstance(cont[key], (int, float)) and not isinstance(cont[key], bool):
                cont[key] = cont[key] * draw(st.floats(0.1, 10.0))
        elif action == "replace":
            cont[key] = draw(_value)
        elif action == "delete":
            del cont[key]
        else:
            tgt = cont[key]
            if isinstance(tgt, dict):
                tgt[draw(_keys)] = draw(_value)
            elif isinstance(tgt, list):
                tgt.append(draw(_value))
    return doc


@hsettings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(doc=mutated_configs())
def test_random_configs_load_or_raise_agclab_errors(tmp_path, doc):
    assume(isinstance(doc, dict))
    text = to_toml(doc)
    try:
        parsed = tomllib.loads(text)
    except tomllib.TOMLDecodeError:  # e.g. an array mixing types that TOML 1.0 forbids
        assume(False)
    assert _same(parsed, doc)                          # the serialiser is faithful
    path = _write(tmp_path, text, "random.toml")
    try:
        s = ag.load_system(path)
    except AgclabError as e:
        assert str(e).startswith(str(path)), str(e)
        event("refused by the loader")
        return
    event("loaded")  # --hypothesis-show-statistics: 16.6 % of the examples load (measured)
    # a description that loads compiles and gives finite-or-inf coefficients without errors:
    # validation belongs to the loader, so any error here (an AgclabError included) fails
    for facts in (False, True):
        cs = ag.compile_system(s, ag.PID, facts=facts)
        c = cs.coefficients(cs.layout.default[None, :])
        assert c.shape[1] == 1 and not np.any(np.isnan(c))


def _same(a, b) -> bool:
    """Structural equality with NaN == NaN and bool != int."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b
