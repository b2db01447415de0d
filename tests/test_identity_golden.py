"""The study identity of a set of systems, pinned: what ``study.json`` holds must not move
when the model's classes change shape (issue 23: units, FACTS devices, storage and sources
became placements).

For every built-in study and for systems with every unit kind, a GRC and a dead band,
each FACTS kind (with and without its output gain), each storage kind with parameters
and options, and wind and PV sources with their series (an OU model and a table), the
text of :func:`~agclab.tuning.identity.canonical_json` (format ``agclab-study/2``) and
:func:`~agclab.tuning.identity.legacy_sha256` (format ``agclab-study/1``) are the ones
written down at d1829b3, before the refactor (tests/data/identity_golden.json).  A mismatch means a study folder written
before would no longer resume or compare.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import agclab as ag
from agclab.builtin import BUILTIN_STUDIES, load_builtin
from agclab.components import Facts, Param, ParamKind, State, Storage
from agclab.components.storage.common import StorageInput
from agclab.config import system_from_dict
from agclab.model import Area, FactsDevice, RenewableSource, StorageDevice, System, TieLine, Unit
from agclab.renewables import OUSeries, TableSeries
from agclab.tuning.identity import canonical_json, legacy_sha256


class GoldenFacts(Facts):
    """A user's FACTS device declaring the built-ins' T and ka (same defaults) and one more."""

    __module__ = "golden_user"
    T = Param(0.5, "s", "time constant", ParamKind.TUNABLE, bounds=(0.02, 2.0), low=0.0, low_open=True)
    ka = Param(1.0, "pu/Hz", "gain", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    b = Param(0.0, "pu", "an offset gain", ParamKind.PLANT)
    states = (State("x"),)

    def equations(self, p, x, u, dx, y):
        dx.x = (-x.x + p.ka * u.df) / p.T
        y.flow = x.x + p.b * x.x
        y.dflow = dx.x


class GoldenBareFacts(Facts):
    """A user's FACTS device that declares none of T, ka, kb or gain."""

    __module__ = "golden_user"
    k = Param(2.0, "1/s", "rate", ParamKind.TUNABLE, bounds=(0.1, 5.0), low=0.0, low_open=True)
    states = (State("x"),)

    def equations(self, p, x, u, dx, y):
        dx.x = p.k * (u.df - x.x)
        y.flow = x.x
        y.dflow = dx.x


class GoldenStorage(Storage):
    """A user's storage device."""

    __module__ = "golden_user"
    K = Param(0.2, "pu/Hz", "gain", ParamKind.TUNABLE, bounds=(0.0, 1.0), low=0.0)
    T = Param(0.2, "s", "lag", ParamKind.TUNABLE, bounds=(0.01, 1.0), low=0.0, low_open=True)
    states = (State("x"),)

    def equations(self, p, x, u, dx, y):
        dx.x = (-x.x - p.K * u.df) / p.T
        y.P = x.x


def _zoo() -> System:
    """Every unit kind (given and default parameters, GRC, dead band), every FACTS kind,
    every storage kind, wind and PV with both kinds of series, built in Python."""
    a1 = Area("north", Kp=100.0, Tp=18.0, B=0.4, Pr=2000.0, delay=0.05, units=(
        Unit(ag.Reheat, params={"R": 2.0, "Tr": 8.0}, participation=0.5, grc=0.0005, deadband=0.0005),
        Unit("nonreheat", params={"Tg": 0.1}, participation=0.3, grc=0.1 / 60.0, deadband=0.0),
        Unit(ag.NonReheat, participation=0.2)))
    a2 = Area("hydro", Pr=1000.0, units=(
        Unit(ag.Hydro, params={"Tw": 1.5, "R": 2.5}, participation=0.6, grc=2.7 / 60.0),
        Unit(ag.Gas, params={"X": 0.7}, participation=0.4)))
    a3 = Area("south", units=(Unit(),))
    a4 = Area("gas", units=(Unit("gas", params={"R": 2.2, "Tcd": 0.3}),))
    lines = (TieLine(0, 1, T=0.07), TieLine(1, 2), TieLine(0, 2, T=0.05), TieLine(2, 3))
    facts = (
        FactsDevice("ipfc1", ag.IPFC, line=0, src=0, T=0.3, ka=0.9, kb=0.8),
        FactsDevice("ipfc2"),
        FactsDevice("ipfc3", "ipfc", line=2, src=2, gain=1.1),
        FactsDevice("tcsc1", ag.TCSC, line=1, src=1, T=0.1),
        FactsDevice("tcsc2", "tcsc", line=1, src=2, kb=0.0, gain=0.9),
        FactsDevice("sssc1", ag.SSSC, line=2, src=0),
        FactsDevice("tcps1", ag.TCPS, line=0, src=1, ka=1.2),
        FactsDevice("tcps2", ag.TCPS, line=2, src=2, T=0.2, gain=0.05),
        FactsDevice("upfc1", ag.UPFC, line=3, src=3, ka=1.5, gain=1.2),
        FactsDevice("upfc2", "upfc", line=3, src=2),
        FactsDevice("user1", GoldenFacts, line=0, src=0, T=0.4, params={"b": 0.1}),
        FactsDevice("user2", GoldenBareFacts, line=1, src=1, params={"k": 3.0}),
        FactsDevice("user3", GoldenBareFacts, line=3, src=2),
    )
    storage = (
        StorageDevice("bess1", ag.BESS, 0, {"K": 0.5, "T": 0.05}),
        StorageDevice("smes1", "smes", 1, {"Pmax": 0.05, "input": "ace"}),
        StorageDevice("rfb1", ag.RFB, 2, {"input": StorageInput.DF}),
        StorageDevice("rfb2", ag.RFB, 2, (("K", 0.25), ("T", 0.2))),
        StorageDevice("ces1", ag.CES, 3),
        StorageDevice("mine1", GoldenStorage, 3, {"K": 0.1}),
    )
    sources = (
        RenewableSource("wind1", ag.Wind, 0, {"penetration": 0.15, "T": 1.0}, OUSeries(mean=0.5, seed=4)),
        RenewableSource("wind2", "wind", 2),
        RenewableSource("pv1", ag.PV, 1, {"penetration": 0.1},
                        TableSeries((0.0, 5.0, 10.0), (0.7, 0.6, 0.8), label="cloud")),
        RenewableSource("pv2", "pv", 3, {"K": 0.9}, OUSeries(**ag.PV.default_series, seed=7)),
    )
    return System("zoo", (a1, a2, a3, a4), lines, facts, storage=storage, sources=sources,
                  step_load=(0.1, 0.0, 0.05, 0.0), agc_period=0.1)


_TOML = {
    "name": "toml-zoo",
    "areas": [
        {"name": "a", "units": [{"kind": "reheat", "participation": 0.7, "grc": True, "deadband": 0.0005, "R": 2.2},
                                {"kind": "hydro", "participation": 0.3, "grc": True, "Tw": 1.2}]},
        {"name": "b", "unit": "nonreheat", "Tg": 0.09, "grc": 0.002},
        {"name": "c", "unit": "gas", "controller": {"kind": "pi", "KP": 0.3}},
    ],
    "lines": [{"from": "a", "to": "b", "T": 0.08}, {"from": "b", "to": "c"}],
    "facts": [{"kind": "ipfc", "line": ["a", "b"], "T": 0.4, "ka": 1.1, "kb": 0.9},
              {"kind": "tcps", "line": ["b", "c"], "src": "c"},
              {"kind": "tcps", "line": ["b", "c"], "gain": 0.2, "name": "shift"},
              {"kind": "sssc", "line": ["a", "b"], "src": "b", "T": 0.2},
              {"kind": "tcsc", "line": ["a", "b"], "kb": 0.0},
              {"kind": "upfc", "line": ["b", "c"], "ka": 0.7}],
    "storage": [{"kind": "bess", "area": "a", "K": 0.4, "Pmax": 0.05},
                {"kind": "smes", "area": 2, "input": "ace"},
                {"kind": "rfb", "area": "c"},
                {"kind": "ces", "area": "c", "T": 0.3, "input": "df"}],
    "sources": [{"kind": "wind", "area": "a", "MW": 300.0, "series": {"sigma": 0.2, "seed": 11}},
                {"kind": "pv", "area": "b", "penetration": 0.2, "K": 0.95},
                {"kind": "wind", "area": "c", "name": "offshore", "series": {"model": "ou", "mean": 0.4}}],
}


def _systems() -> dict:
    out = {name: load_builtin(name) for name in BUILTIN_STUDIES}
    out["zoo"] = _zoo()
    out["toml-zoo"] = system_from_dict(_TOML, source="<golden>")
    return out


#: name -> {"canonical_json": the text, "legacy_sha256": of (system, storage, sources)}, written at d1829b3
GOLDEN = Path(__file__).resolve().parent / "data" / "identity_golden.json"


def _ids(system: System) -> dict[str, str]:
    return {"canonical_json": canonical_json(system),
            "legacy_sha256": legacy_sha256((system, tuple(system.storage), tuple(system.sources)))}


@pytest.fixture(scope="module")
def golden() -> dict:
    return json.loads(GOLDEN.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def systems() -> dict:
    return _systems()


@pytest.mark.parametrize("name", [*BUILTIN_STUDIES, "zoo", "toml-zoo"])
def test_the_identity_of_a_system_is_the_pinned_one(name, golden, systems):
    got = _ids(systems[name])
    assert json.loads(got["canonical_json"]) == json.loads(golden[name]["canonical_json"])  # a readable diff
    assert got == golden[name]


def test_every_built_in_study_is_pinned(golden):
    assert set(BUILTIN_STUDIES) <= set(golden)


if __name__ == "__main__":  # rewrite the file (only where the identity is meant to move: say why in the commit)
    GOLDEN.write_text(json.dumps({k: _ids(s) for k, s in _systems().items()}, indent=1, sort_keys=True) + "\n",
                      encoding="utf-8")
