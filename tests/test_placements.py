"""Units, FACTS devices, storage and sources are placements (issue 23 step 1): a component
class with the values given to it by name, plus the role's location; a value not given is
the component's declared default, never one the model fills in.

The first test failed before: ``FactsDevice`` had its own ``T = 0.5``, ``ka = 1.0`` and
``kb = 1.0`` fields, which overrode what a user's FACTS component declared (the class of
bug the controller's default override was, issue 22).
"""

from __future__ import annotations

import pytest

import agclab as ag
from agclab.compiled import compile_system, facts_gain
from agclab.components import Facts, Param, ParamKind, State, Storage
from agclab.components.storage.common import StorageInput
from agclab.config import system_from_dict
from agclab.errors import ConfigError
from agclab.model import (Area, FactsDevice, RenewableSource, StorageDevice, System, TieLine, Unit,
                          with_storage_options)
from agclab.placement import Placement
from tests.test_identity_golden import GoldenBareFacts as BareFacts  # declares none of T, ka, kb, gain


class SlowFacts(Facts):
    """A user's FACTS device whose defaults are not the built-ins' 0.5 s / 1.0 / 1.0 / 1.0."""

    T = Param(0.2, "s", "time constant", ParamKind.TUNABLE, bounds=(0.02, 2.0), low=0.0, low_open=True)
    ka = Param(0.8, "pu/Hz", "gain on df", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    kb = Param(0.3, "pu/pu", "gain on the line's flow", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    gain = Param(2.0, "pu", "output gain", ParamKind.OPTION)
    states = (State("x"),)

    def equations(self, p, x, u, dx, y):
        dx.x = (-x.x + p.ka * u.df + p.kb * u.P_sync) / p.T
        y.flow = p.gain * x.x
        y.dflow = p.gain * dx.x


class MyStorage(Storage):
    K = Param(0.7, "pu/Hz", "gain", ParamKind.TUNABLE, bounds=(0.0, 1.0), low=0.0)
    states = (State("x"),)

    def equations(self, p, x, u, dx, y):
        dx.x = -x.x - p.K * u.df
        y.P = x.x


def _two_areas(**kw) -> System:
    return System("two", (Area("a"), Area("b")), (TieLine(0, 1),), **kw)


def test_a_user_facts_component_runs_with_its_declared_defaults():
    dev = FactsDevice("slow1", SlowFacts, line=0, src=0)
    assert (dev.T, dev.ka, dev.kb, dev.gain) == (0.2, 0.8, 0.3, None)
    assert dev.component(line_T=0.0866).values() == {"T": 0.2, "ka": 0.8, "kb": 0.3, "gain": 2.0}
    system = _two_areas(facts=(dev,))
    assert facts_gain(system, dev) == 2.0
    lay = compile_system(system, ag.ControllerSpec(ag.PI)).layout
    assert {n: lay.default[lay.index(n)] for n in ("slow1.T", "slow1.ka", "slow1.kb")} == \
        {"slow1.T": 0.2, "slow1.ka": 0.8, "slow1.kb": 0.3}
    # a value given is the value
    assert FactsDevice("slow2", SlowFacts, T=0.4).component().values()["T"] == 0.4


def test_a_user_facts_component_from_a_config_runs_with_its_declared_defaults(tmp_path):
    (tmp_path / "slow.py").write_text(
        "from agclab.components import Facts, Param, ParamKind, State\n"
        "class Slow(Facts):\n"
        "    T = Param(0.2, 's', 'lag', ParamKind.TUNABLE, bounds=(0.02, 2.0), low=0.0, low_open=True)\n"
        "    ka = Param(0.8, 'pu/Hz', 'gain', ParamKind.TUNABLE, bounds=(0.0, 2.0))\n"
        "    states = (State('x'),)\n"
        "    def equations(self, p, x, u, dx, y):\n"
        "        dx.x = (-x.x + p.ka * u.df) / p.T\n"
        "        y.flow = x.x\n"
        "        y.dflow = dx.x\n"
        "class Bare(Facts):\n"
        "    k = Param(2.0, '1/s', 'rate', ParamKind.TUNABLE, bounds=(0.1, 5.0), low=0.0, low_open=True)\n"
        "    states = (State('x'),)\n"
        "    def equations(self, p, x, u, dx, y):\n"
        "        dx.x = p.k * (u.df - x.x)\n"
        "        y.flow = x.x\n"
        "        y.dflow = dx.x\n", encoding="utf-8")
    src = str(tmp_path / "study.toml")
    system = system_from_dict({"areas": [{}, {}], "lines": [{"from": 1, "to": 2}],
                               "facts": [{"kind": "slow.py:Slow", "line": [1, 2]},
                                         {"kind": "slow.py:Slow", "line": [1, 2], "ka": 1.5, "name": "fast"}]},
                              source=src)
    assert [(d.T, d.ka, d.kb) for d in system.facts] == [(0.2, 0.8, 0.0), (0.2, 1.5, 0.0)]
    with pytest.raises(ConfigError, match=r"facts\[1\] \(slow1\)\.kb: kb \(the line-flow feedback\) belongs to the "
                                          r"IPFC model"):
        system_from_dict({"areas": [{}, {}], "lines": [{"from": 1, "to": 2}],
                          "facts": [{"kind": "slow.py:Slow", "line": [1, 2], "kb": 0.5}]}, source=src)
    # a key the kind does not declare is an unknown key (T was taken and dropped before)
    with pytest.raises(ConfigError, match=r"facts\[1\] \(bare1\): unknown key 'T'; allowed for kind 'slow.py:Bare': "
                                          r"k, kb, kind, line, name, src$"):
        system_from_dict({"areas": [{}, {}], "lines": [{"from": 1, "to": 2}],
                          "facts": [{"kind": "slow.py:Bare", "line": [1, 2], "T": 0.3}]}, source=src)
    bare = system_from_dict({"areas": [{}, {}], "lines": [{"from": 1, "to": 2}],
                             "facts": [{"kind": "slow.py:Bare", "line": [1, 2], "kb": 0.0, "k": 3.0}]},
                            source=src).facts[0]
    assert bare.given() == {"k": 3.0} and bare.kb == 0.0


def test_every_placement_holds_only_what_was_given():
    u = Unit(ag.Hydro, params={"Tw": 1.5}, participation=0.5)
    d = FactsDevice("t", ag.TCPS, T=0.3)
    s = StorageDevice("s", ag.SMES, 0, {"input": "ace", "K": 0.2})
    r = RenewableSource("w", ag.Wind, 0, {"penetration": 0.2})
    for p in (u, d, s, r):
        assert isinstance(p, Placement)
    assert u.values == (("Tw", 1.5),) and u.options == ()
    assert u.params["Tw"] == 1.5 and u.params["R"] == ag.Hydro.declared_parameters()["R"].default
    assert d.given() == {"T": 0.3} and d.gain is None
    assert s.values == (("K", 0.2),) and s.options == (("input", StorageInput.ACE),)
    assert s.get("T") == ag.SMES.declared_parameters()["T"].default and s.get("input") is StorageInput.ACE
    assert r.get("penetration") == 0.2 and r.given() == {"penetration": 0.2}
    # equal when given the same values, however they were written
    assert StorageDevice("s", "smes", 0, (("K", 0.2), ("input", StorageInput.ACE))) == s
    assert hash(StorageDevice("s", "smes", 0, {"K": 0.2, "input": "ace"})) == hash(s)
    assert Unit(kind="hydro", params={"Tw": 1.5}, participation=0.5) == u
    # with_values keeps the location
    s2 = s.with_values(Pmax=0.05)
    assert (s2.name, s2.area, s2.given()) == ("s", 0, {"K": 0.2, "Pmax": 0.05, "input": StorageInput.ACE})
    u2 = u.with_values(R=2.0)
    assert (u2.participation, u2.params["R"], u2.params["Tw"]) == (0.5, 2.0, 1.5)
    assert repr(s) == "StorageDevice('s', smes, area=0, K=0.2, input='ace')"
    assert repr(u) == "Unit(hydro, Tw=1.5, participation=0.5)"


def test_a_storage_device_of_a_users_kind_runs_with_its_declared_defaults():
    system = _two_areas(storage=(StorageDevice("m1", MyStorage, 1),))
    assert system.storage[0].get("K") == 0.7
    assert with_storage_options(_two_areas(storage=(StorageDevice("r1", ag.RFB, 0, {"K": 0.4}),)),
                                input="ace", Pmax=0.1).storage[0].given() == \
        {"K": 0.4, "Pmax": 0.1, "input": StorageInput.ACE}
    with pytest.raises(ConfigError, match=r"^storage\[0\]\.params: unknown parameter\(s\) \['Pmax'\] for storage m1; "
                                          r"allowed: \['K'\]$"):
        with_storage_options(system, Pmax=0.1)


def test_the_model_placements_name_the_field_of_what_they_refuse():
    with pytest.raises(ConfigError, match=r"^params: unknown parameter\(s\) \['Q'\] for storage s; allowed: "
                                          r"\['K', 'Pmax', 'T', 'input'\]$"):
        StorageDevice("s", ag.RFB, 0, {"Q": 1.0})
    with pytest.raises(ConfigError, match=r"^input: unknown value 'soc'; allowed: 'df', 'ace'$"):
        StorageDevice("s", ag.RFB, 0, {"input": "soc"})
    with pytest.raises(ConfigError, match=r"^penetration: must be >= 0, got -0\.1$"):
        RenewableSource("w", ag.Wind, 0, {"penetration": -0.1})
    with pytest.raises(ConfigError, match=r"^params: expected a mapping of names to values, got 3$"):
        StorageDevice("s", ag.RFB, 0, 3)
    with pytest.raises(ConfigError, match=r"^name: expected a non-empty name without dots"):
        StorageDevice("a.b", ag.RFB, 0)
    with pytest.raises(ConfigError, match=r"^T: a .*BareFacts device declares no T; its parameters: k$"):
        FactsDevice("d", BareFacts, T=0.1)
    assert FactsDevice("d", BareFacts, kb=0.0).kb == 0.0  # kb = 0: what a device without the feedback has
