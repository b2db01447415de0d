"""The built-in components without kernels: transfer functions, declarations, validation.

Like ``test_model_mutants.py`` these tests run on every mutant of the components and the
model in mutation testing (docs/testing.md), so they use no kernel: the loops are
linearised from the emitted equations (``agclab.linear``, Python on numpy), and the
rest is Python.

What is compared
----------------
* Each generating unit, in a one-area system without AGC, cut open at its input: the
  transfer functions Pm/u and Pm/df of its state-space block against the literature's
  transfer functions written here (reheat: spec section 1; hydro: Kundur, Saikia et al.;
  gas: Saikia, Ramesh; the dead-band governor's describing function from Slotine and
  Li's closed form in ``test_ext_plants.py``), with the default parameters and with
  other values, at 31 frequencies from 1e-3 to 1e3 rad/s.  Coordinate-free: any
  realisation with the right transfer function passes, a wrong time constant, gain,
  droop or sign does not.  Tolerance 1e-12 relative to max(1, |G|): rounding of a small
  linear solve (measured 7.8e-16).
* The declarations a user gets: every built-in parameter's default, kind, tuning bounds,
  valid range (its text and where it cuts: at the ends and just beyond them), the states
  and the structural flags, against :data:`DECLARED` (the values of spec sections 1-4,
  docs/facts.md and the unit models' sources); the model's dataclass defaults.
* Validation messages (field, value, what is allowed) of parameters, options, components
  and of the component API's checks (reserved names, bounds, states, equations).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import agclab as ag
from agclab.compiled import compile_system
from agclab.components import expr as E
from agclab.components.area import PowerSystem
from agclab.components.base import Role
from agclab.components.registry import builtin, spec_of
from agclab.components.base import (Component, Controller, GeneratingUnit, Option, Param, ParamKind, Section,
                                    State, trace, with_param_kind)
from agclab.components.controllers import FPID, PI, PID, I, NoControl
from agclab.components.facts import IPFC, SSSC, TCPS, TCSC, UPFC
from agclab.components.fuzzy import FLC, MembershipSet
from agclab.components.nonlinear import GRC, Deadband, Delay
from agclab.components.tieline import TieLine as TieLineComponent
from agclab.components.units import Gas, Hydro, NonReheat, Reheat
from agclab.config import system_from_dict
from agclab.controllers import DerivativeMode
from agclab.errors import ComponentError, ConfigError
from agclab.linear import linearize
from agclab.model import UNIT_DEFAULTS, Area, FactsDevice, System, TieLine, Unit
from tests.test_ext_plants import backlash_df, dead_band_gains

W = np.logspace(-3, 3, 31)


# ----------------------------------------------------------------------------- transfer functions
def literature_tf(kind, q, s, deadband=None):
    """Pm(s) / v(s) of a unit, v = u - df / R, from the literature's transfer functions."""
    if kind == "reheat":
        gov = 1.0 / (1.0 + s * q["Tg"])
        if deadband is not None:
            N1, N2, w0 = dead_band_gains(deadband)
            gov = (N1 + s * N2 / w0) / (1.0 + s * q["Tg"])
        return gov * (1.0 + s * q["Kr"] * q["Tr"]) / ((1.0 + s * q["Tr"]) * (1.0 + s * q["Tt"]))
    if kind == "nonreheat":
        gov = 1.0 / (1.0 + s * q["Tg"])
        if deadband is not None:
            N1, N2, w0 = dead_band_gains(deadband)
            gov = (N1 + s * N2 / w0) / (1.0 + s * q["Tg"])
        return gov / (1.0 + s * q["Tt"])
    if kind == "hydro":
        return ((1.0 + s * q["TR"]) / ((1.0 + s * q["T1"]) * (1.0 + s * q["T2"]))
                * (1.0 - s * q["Tw"]) / (1.0 + 0.5 * s * q["Tw"]))
    if kind == "gas":
        return (1.0 / (q["c"] + s * q["b"]) * (1.0 + s * q["X"]) / (1.0 + s * q["Y"])
                * (1.0 - s * q["Tcr"]) / (1.0 + s * q["Tf"]) / (1.0 + s * q["Tcd"]))
    raise AssertionError(kind)


def unit_tfs(unit: dict):
    """(G_u, G_df) of the unit of a one-area system: Pm / u and Pm / df at s = j W."""
    cs = compile_system(system_from_dict({"areas": [{**unit, "controller": {"kind": "none"}}]}), facts=False)
    lm = linearize(cs, np.zeros(0), open_loop=True)
    A, Ein, C, D = lm.A[0], lm.E[0], lm.C[0], lm.D[0]
    st = [i for i, n in enumerate(lm.state_names) if n.startswith("area1.unit1.")]
    df = lm.state_names.index("df1")
    iu = lm.input_names.index("u1")
    pm = lm.output_names.index("Pm1.1")
    Auu, Bu, Bdf, Cp = A[np.ix_(st, st)], Ein[st, iu], A[st, df], C[pm, st]
    assert D[pm, iu] == 0.0 and C[pm, df] == 0.0           # Pm is a combination of the unit's states
    G = lambda b, s: Cp @ np.linalg.solve(s * np.eye(len(st)) - Auu, b)  # noqa: E731
    return cs, [G(Bu, 1j * w) for w in W], [G(Bdf, 1j * w) for w in W]


UNIT_CASES = {
    "reheat-defaults": ({"unit": "reheat"}, None),
    "reheat": ({"unit": "reheat", "Tg": 0.11, "Tt": 0.4, "Kr": 0.35, "Tr": 7.0, "R": 1.9}, None),
    "reheat-deadband": ({"unit": "reheat", "Tg": 0.11, "Tt": 0.4, "Kr": 0.35, "Tr": 7.0, "R": 1.9,
                         "deadband": 0.0008}, 0.0008),
    "nonreheat-defaults": ({"unit": "nonreheat"}, None),
    "nonreheat-deadband": ({"unit": "nonreheat", "Tg": 0.06, "Tt": 0.45, "R": 3.1, "deadband": 0.0005}, 0.0005),
    "hydro-defaults": ({"unit": "hydro"}, None),
    "hydro": ({"unit": "hydro", "T1": 41.6, "TR": 5.4, "T2": 0.41, "Tw": 1.3, "R": 2.1}, None),
    "gas-defaults": ({"unit": "gas"}, None),
    "gas": ({"unit": "gas", "X": 0.45, "Y": 1.2, "b": 0.04, "c": 1.3, "Tf": 0.3, "Tcr": 0.02, "Tcd": 0.25,
             "R": 2.9}, None),
}


@pytest.mark.parametrize("case", list(UNIT_CASES))
def test_unit_transfer_functions_are_the_literatures(case):
    unit, deadband = UNIT_CASES[case]
    kind = unit["unit"]
    q = dict(DEFAULT_UNIT[kind])
    q.update({k: v for k, v in unit.items() if k in q})
    cs, Gu, Gdf = unit_tfs(unit)
    assert cs.plant_defaults == {**{f"area1.{k}": v for k, v in (("Kp", 120.0), ("Tp", 20.0), ("B", 0.425))},
                                 **{f"area1.unit1.{k}": v for k, v in q.items()}}
    for w, gu, gdf in zip(W, Gu, Gdf):
        ref = literature_tf(kind, q, 1j * w, deadband)
        assert abs(gu - ref) <= 1e-12 * max(1.0, abs(ref)), (case, w, gu, ref)
        # the droop: v = u - df / R
        assert abs(gdf + ref / q["R"]) <= 1e-12 * max(1.0, abs(ref / q["R"])), (case, w)


def test_deadband_parameters_and_host_coefficients():
    """The dead band's options (width, the assumed amplitude and frequency) reach its
    describing function, and its coefficients with the host governor's Tg."""
    for backlash, amplitude, w0 in ((0.0005, 0.0, math.pi), (0.001, 0.002, 2.0), (0.0, 0.0, math.pi)):
        db = Deadband(backlash=backlash, amplitude=amplitude, w0=w0)
        d = db.derived(None)
        if amplitude:
            N1, N2 = backlash_df(0.5 * backlash / amplitude)
        else:
            N1, N2, _ = dead_band_gains(backlash)
        assert d["n1"] == pytest.approx(N1, abs=1e-15) and d["n2w"] == pytest.approx(N2 / w0, abs=1e-15)
        hd = db.host_derived(_ns(d), _ns({"Tg": 0.08}))
        assert hd["cd"] == pytest.approx(N2 / w0 / 0.08, abs=1e-15)
        assert hd["cl"] == pytest.approx(N1 - N2 / w0 / 0.08, abs=1e-15)
    assert Deadband(backlash=0.0).derived(None) == {"n1": 1.0, "n2w": 0.0}      # an ideal governor


class _ns:
    def __init__(self, d):
        self.__dict__.update(d)


def test_grc_and_delay_components():
    grc = GRC(rate=0.002)
    e = grc.limit(_ns({"rate": 0.002}), E.Expr("state", (), 0))
    assert (e.op, e.value) == ("call", "min") and e.args[1].value == 0.002
    inner = e.args[0]
    assert (inner.op, inner.value) == ("call", "max") and inner.args[1].value == -0.002
    d = Delay(T=0.3).delay(None, E.Expr("signal", (), "uc1"))
    assert (d.op, d.value) == ("delay", 0.3) and d.args[0].value == "uc1"
    sys_ = ag.load_builtin("seed-paper")
    assert sys_.areas[0].delay_component() is None
    a = Area("a", delay=0.2)
    assert isinstance(a.delay_component(), Delay) and a.delay_component().values() == {"T": 0.2}


# ----------------------------------------------------------------------------- declarations
#: (default, kind, tuning bounds, valid range) of every built-in parameter: spec section 1
#: (power system, reheat unit, tie-line), section 2 (controllers: gains in [0, 2], PID's
#: N = 100 rad/s, FPID's MF peaks 0.5 in (0, 1), tuned in [0.05, 0.95]), section 4 and
#: docs/facts.md (devices: T = 0.5 s in [0.02, 2], ka = kb = 1 in [0, 2]); the hydro
#: (Kundur; Saikia et al.) and gas units (Saikia; Ramesh) as model.py's UNIT_DEFAULTS
#: documents them; GRC 0.0005 pu/s, a 0.05 % dead band at w0 = pi rad/s
P, T, O = ParamKind.PLANT, ParamKind.TUNABLE, ParamKind.OPTION
G2 = (0.0, 2.0)
DECLARED = {
    Reheat: {"Tg": (0.08, P, None, "> 0"), "Tt": (0.3, P, None, "> 0"), "Kr": (0.5, P, None, ">= 0"),
             "Tr": (10.0, P, None, "> 0"), "R": (2.4, P, None, "> 0")},
    NonReheat: {"Tg": (0.08, P, None, "> 0"), "Tt": (0.3, P, None, "> 0"), "R": (2.4, P, None, "> 0")},
    Hydro: {"T1": (48.7, P, None, "> 0"), "TR": (5.0, P, None, ">= 0"), "T2": (0.513, P, None, "> 0"),
            "Tw": (1.0, P, None, "> 0"), "R": (2.4, P, None, "> 0")},
    Gas: {"X": (0.6, P, None, ">= 0"), "Y": (1.0, P, None, "> 0"), "b": (0.05, P, None, "> 0"),
          "c": (1.0, P, None, "> 0"), "Tf": (0.23, P, None, "> 0"), "Tcr": (0.01, P, None, ">= 0"),
          "Tcd": (0.2, P, None, "> 0"), "R": (2.4, P, None, "> 0")},
    PowerSystem: {"Kp": (120.0, P, None, "> 0"), "Tp": (20.0, P, None, "> 0"), "B": (0.425, P, None, "> 0")},
    TieLineComponent: {"T": (0.0866, P, None, "> 0"), "a": (-1.0, O, None, "< 0")},
    NoControl: {},
    I: {"KI": (0.3, T, G2, "finite")},
    PI: {"KP": (0.2, T, G2, "finite"), "KI": (0.3, T, G2, "finite")},
    PID: {"KP": (0.2, T, G2, "finite"), "KI": (0.3, T, G2, "finite"), "KD": (0.1, T, G2, "finite"),
          "N": (100.0, O, None, "> 0")},
    FPID: {"K1": (1.0, T, G2, "finite"), "K2": (1.0, T, G2, "finite"), "K3": (1.0, T, G2, "finite"),
           "K4": (1.0, T, G2, "finite"), "N": (100.0, O, None, "> 0"),
           **{k: (0.5, O, (0.05, 0.95), "(0, 1)") for k in ("a_e1", "a_e2", "a_y")}},
    **{cls: {"T": (0.5, T, (0.02, 2.0), "> 0"), "ka": (1.0, T, G2, "finite"), "gain": (1.0, O, None, "finite")}
       for cls in (TCSC, SSSC, TCPS, UPFC)},
    IPFC: {"T": (0.5, T, (0.02, 2.0), "> 0"), "ka": (1.0, T, G2, "finite"), "gain": (1.0, O, None, "finite"),
           "kb": (1.0, T, G2, "finite")},
    GRC: {"rate": (0.0005, O, None, "> 0")},
    Deadband: {"backlash": (0.0005, O, None, ">= 0"), "amplitude": (0.0, O, None, ">= 0"),
               "w0": (math.pi, O, None, "> 0")},
    Delay: {"T": (0.0, O, None, ">= 0")},
}
#: (kind name, states (name, frequency?), the rate-limited state, has a governor)
STRUCTURE = {
    Reheat: ("reheat", (("xg", 0), ("Pt", 0), ("z", 0)), "Pt", True),
    NonReheat: ("nonreheat", (("xg", 0), ("Pt", 0)), "Pt", True),
    Hydro: ("hydro", (("g", 0), ("gate", 0), ("p", 0)), "gate", False),
    Gas: ("gas", (("vp", 0), ("xg", 0), ("xf", 0), ("Pc", 0)), "Pc", False),
    PowerSystem: ("power-system", (("df", 1),), None, None),
    TieLineComponent: ("tie-line", (("P", 0),), None, None),
    NoControl: ("none", (), None, None), I: ("i", (("int", 0),), None, None),
    PI: ("pi", (("int", 0),), None, None), PID: ("pid", (("int", 0), ("dfilt", 0)), None, None),
    FPID: ("fpid", (("int", 0),), None, None),
    TCSC: ("tcsc", (("x", 0),), None, None), SSSC: ("sssc", (("x", 0),), None, None),
    TCPS: ("tcps", (("x", 0),), None, None), UPFC: ("upfc", (("x", 0),), None, None),
    IPFC: ("ipfc", (("x", 0),), None, None),
    GRC: ("grc", (), None, None), Deadband: ("deadband", (), None, None), Delay: ("delay", (), None, None),
}
DEFAULT_UNIT = {k.__name__.lower(): {n: v[0] for n, v in d.items()}
                for k, d in DECLARED.items() if k in (Reheat, NonReheat, Hydro, Gas)}
DEFAULT_UNIT["nonreheat"] = DEFAULT_UNIT.pop("nonreheat")


def _probe(rng: str):
    """(accepted, refused) values at the ends of a range text."""
    if rng == "finite":
        return (-1e6, 0.0, 1e6), (math.nan, math.inf, -math.inf)
    if rng == "> 0":
        return (1e-12, 1.0), (0.0, -1e-12)
    if rng == ">= 0":
        return (0.0, 1.0), (-1e-12, -1.0)
    if rng == "< 0":
        return (-1e-12, -1.0), (0.0, 1e-12)
    if rng == "(0, 1)":
        return (1e-12, 0.5, 1.0 - 1e-12), (0.0, 1.0, -1e-12, 1.0 + 1e-12)
    raise AssertionError(rng)


_MESSAGE = {"> 0": "must be > 0", ">= 0": "must be >= 0", "< 0": "must be < 0"}


@pytest.mark.parametrize("cls", list(DECLARED), ids=lambda c: c.__name__)
def test_declarations(cls):
    decl = cls.declared_parameters()
    assert list(decl) == list(DECLARED[cls])       # the declaration order (the layout's)
    for name, (default, kind, bounds, rng) in DECLARED[cls].items():
        p = decl[name]
        assert (p.default, p.kind, p.bounds, p.describe_range()) == (default, kind, bounds, rng), name
        assert p.name == name and p.section is (Section.SHAPE if name.startswith("a_") else Section.MAIN)
        ok, bad = _probe(rng)
        for v in ok:
            assert p.check(v, "f") == v
        for v in bad:
            with pytest.raises(ConfigError) as ei:
                p.check(v, "f")
            msg = str(ei.value)
            assert msg.startswith("f: ") and repr(v) in msg
            if math.isfinite(v):
                assert _MESSAGE.get(rng, "must be") in msg
            else:
                assert "must be finite" in msg
        if rng == "(0, 1)":
            with pytest.raises(ConfigError, match=r"^f: must be > 0, got 0\.0$"):
                p.check(0.0, "f")
            with pytest.raises(ConfigError, match=r"^f: must be < 1, got 1\.0$"):
                p.check(1.0, "f")
    name, states, rate_limited, governor = STRUCTURE[cls]
    assert cls.kind_name == name
    comp = cls()
    assert tuple((s.name, int(s.frequency)) for s in comp.state_list()) == states
    assert comp.values() == {n: v[0] for n, v in DECLARED[cls].items()}
    if rate_limited is not None:
        assert cls.rate_limited == rate_limited and cls.has_governor is governor
    assert getattr(cls, "gain_is_line_T", False) is (cls is TCPS)


def test_role_interfaces():
    """What each role hands its components and takes from them (docs/components.md)."""
    from agclab.components.base import AreaDynamics, Facts, SignalDelay, TieLineDynamics

    assert (Controller.inputs, Controller.outputs, Controller.required_outputs) == (
        ("ace", "dace", "df", "Ptie"), ("uc",), ("uc",))
    assert (GeneratingUnit.inputs, GeneratingUnit.outputs, GeneratingUnit.required_outputs) == (
        ("u", "df"), ("Pm", "Pt"), ("Pm",))
    assert GeneratingUnit.rate_limited is None and GeneratingUnit.has_governor is False
    assert (Facts.inputs, Facts.outputs, Facts.required_outputs) == (
        ("df", "P_sync"), ("flow", "dflow"), ("flow", "dflow"))
    assert (AreaDynamics.inputs, AreaDynamics.outputs, AreaDynamics.required_outputs) == (
        ("Pgen", "PL", "Ptie", "dPtie"), ("df", "ace", "dace"), ("df", "ace", "dace"))
    assert (TieLineDynamics.inputs, TieLineDynamics.outputs, TieLineDynamics.required_outputs) == (
        ("df_from", "df_to", "flow", "dflow"), ("P", "dP"), ("P", "dP"))
    assert (SignalDelay.inputs, SignalDelay.outputs, SignalDelay.required_outputs) == (("uc",), ("u",), ("u",))


def test_controller_options_and_states():
    assert PID().option_values() == {"derivative": DerivativeMode.FILTERED}
    assert PID(derivative=DerivativeMode.EXACT).state_names() == ("int",)
    assert PID(derivative="exact").state_names() == ("int",)          # parsed from its value
    opts = FPID().option_values()
    assert (opts["derivative"], opts["saturate"], opts["tune_mf"]) == (DerivativeMode.EXACT, True, False)
    assert opts["flc"] == FLC.paper()
    assert FPID(derivative=DerivativeMode.FILTERED).state_names() == ("int", "dfilt")
    # tune_mf makes the three peaks tunable (in the shape section), nothing else
    ps = FPID(tune_mf=True).parameters()
    assert [n for n, p in ps.items() if p.kind is ParamKind.TUNABLE] == ["K1", "K2", "K3", "K4", "a_e1", "a_e2",
                                                                           "a_y"]
    assert all(ps[n].section is Section.SHAPE and ps[n].bounds == (0.05, 0.95) for n in ("a_e1", "a_e2", "a_y"))
    assert FPID().parameters()["a_e1"].kind is ParamKind.OPTION
    assert FPID.declared_parameters()["a_e1"].kind is ParamKind.OPTION      # the class is not changed
    d = FPID(a_e1=0.25, a_e2=0.4, a_y=0.8).derived(_ns({"a_e1": 0.25, "a_e2": 0.4, "a_y": 0.8}))
    assert d == {"iw0_e1": 1 / 0.75, "iw1_e1": 4.0, "iw0_e2": 1 / 0.6, "iw1_e2": 1 / 0.4,
                 "iw0_y": 1 / (1 - 0.8), "iw1_y": 1 / 0.8}
    with pytest.raises(ConfigError, match=r"^tune_mf needs the symmetric five-set membership functions"):
        FPID(tune_mf=True, flc=FLC.uniform(3))
    # the options are parsed and type-checked (a string is the enum member with that value)
    assert FPID(derivative="filtered").state_names() == ("int", "dfilt")
    assert FPID(derivative="filtered").option_values()["derivative"] is DerivativeMode.FILTERED
    for kw, msg in (({"flc": 5}, r"^flc: expected a FLC, got 5$"),
                    ({"tune_mf": 1}, r"^tune_mf: expected true or false, got 1$"),
                    ({"saturate": "yes"}, r"^saturate: expected true or false, got 'yes'$"),
                    ({"derivative": "fast"}, r"^derivative: unknown value 'fast'; allowed: 'filtered', 'exact'$")):
        with pytest.raises(ConfigError, match=msg):
            FPID(**kw)
    FPID(tune_mf=True, flc=FLC(MembershipSet.symmetric5(0.3), MembershipSet.symmetric5(0.6),
                               MembershipSet.symmetric5(0.5), FLC.paper().rules))


def test_model_defaults_and_unit_defaults():
    assert UNIT_DEFAULTS == {builtin(Role.UNIT, k): v for k, v in DEFAULT_UNIT.items()}
    a = Area("a")
    assert (a.Kp, a.Tp, a.B, a.Pr, a.delay, a.controller) == (120.0, 20.0, 0.425, 2000.0, 0.0, None)
    assert len(a.units) == 1 and a.units[0].kind is Reheat
    u = Unit()
    assert (u.participation, u.grc, u.deadband, u.params) == (1.0, None, None, DEFAULT_UNIT["reheat"])
    assert TieLine(0, 1).T == 0.0866
    d = FactsDevice("d")
    assert (d.kind, d.line, d.src, d.T, d.ka, d.kb, d.gain, d.given()) == (IPFC, 0, 0, 0.5, 1.0, 1.0,
                                                                           None, {})
    assert FactsDevice("d", kind=TCSC).kb == 0.0
    assert Param(1.0).kind is ParamKind.OPTION and Param(1.0).section is Section.MAIN
    assert (Param(1.0).low_open, Param(1.0).high_open, Param(1.0).bounds) == (False, False, None)
    assert State("s").frequency is False
    # a_ab of a line: -Pr_a / Pr_b, the far end's share
    assert TieLine(0, 1, T=0.05).component(-0.5).values() == {"T": 0.05, "a": -0.5}
    assert TieLineComponent().derived(_ns({"T": 0.05})) == {"k": 2.0 * math.pi * 0.05}
    assert PowerSystem().derived(_ns({"Tp": 16.0})) == {"inv_Tp": 1 / 16.0}


def test_facts_components_from_the_devices():
    sys_ = system_from_dict({"areas": [{}, {}], "lines": [{"from": 1, "to": 2, "T": 0.07}],
                             "facts": [{"kind": "tcps", "line": [1, 2]}, {"kind": "tcps", "line": [1, 2], "gain": 0.3},
                                       {"kind": "ipfc", "line": [1, 2], "T": 0.4, "ka": 0.6, "kb": 0.2},
                                       {"kind": "upfc", "line": [1, 2], "ka": 1.5}]})
    comps = [d.component(line_T=0.07) for d in sys_.facts]
    assert comps[0].values() == {"T": 0.5, "ka": 1.0, "gain": 0.07}          # a TCPS: the line's T
    assert comps[1].values() == {"T": 0.5, "ka": 1.0, "gain": 0.3}
    assert comps[2].values() == {"T": 0.4, "ka": 0.6, "gain": 1.0, "kb": 0.2}
    assert comps[3].values() == {"T": 0.5, "ka": 1.5, "gain": 1.0}
    from agclab.compiled import facts_gain

    assert [facts_gain(sys_, d) for d in sys_.facts] == [0.07, 0.3, 1.0, 1.0]
    with pytest.raises(ConfigError, match=r"^kb: kb \(the line-flow feedback\) belongs to the IPFC model; a tcsc "
                                          r"device is driven by df only \(kb = 0\)$"):
        FactsDevice("d", kind=TCSC, kb=0.5)
    FactsDevice("d", kind=TCSC, kb=0.0)
    with pytest.raises(ConfigError, match=r"^T: must be > 0, got 0\.0$"):
        FactsDevice("d", T=0.0)
    with pytest.raises(ConfigError, match=r"^ka: must be finite, got inf$"):
        FactsDevice("d", ka=math.inf)
    with pytest.raises(ConfigError, match=r"^kb: expected a number, got 'x'$"):
        FactsDevice("d", kb="x")
    with pytest.raises(ConfigError, match=r"^gain: must be finite, got nan$"):
        FactsDevice("d", gain=math.nan)
    assert FactsDevice("d", params={"kb": 0.5, "T": 0.3}).values == (("T", 0.3), ("kb", 0.5))
    with pytest.raises(ConfigError, match=r"^params: unknown parameter\(s\) \['a', 'b'\] for a ipfc FACTS device; "
                                          r"allowed: \['T', 'gain', 'ka', 'kb'\]$"):
        FactsDevice("d", params={"b": 2.0, "a": 1.0})
    with pytest.raises(ConfigError, match=r"^T: given twice, as T= and in params; give it once$"):
        FactsDevice("d", T=0.2, params={"T": 0.3})
    with pytest.raises(ConfigError, match=r"^kind: .*'nope'"):
        FactsDevice("d", kind="nope")


# ----------------------------------------------------------------------------- validation
def test_param_check_types_and_messages():
    p = Param(1.0, low=-1.0, high=2.0)
    assert p.describe_range() == "[-1, 2]"
    assert p.check(np.float32(0.5), "x") == 0.5 and p.check(np.int64(2), "x") == 2.0 and p.check(-1, "x") == -1.0
    for v, m in ((True, "expected a number, got True"), ("1", "expected a number, got '1'"),
                 (None, "expected a number, got None"), (math.nan, "must be finite, got nan"),
                 (2.5, "must be <= 2, got 2.5"), (-1.5, "must be >= -1, got -1.5")):
        with pytest.raises(ConfigError) as ei:
            p.check(v, "x")
        assert str(ei.value) == f"x: {m}" and ei.value.field == "x"
    q = Param(1.0, low=-1.0, high=2.0, low_open=True, high_open=True)
    assert q.describe_range() == "(-1, 2)"
    assert Param(1.0, high=3.0).describe_range() == "<= 3" and Param(1.0, high=3.0, high_open=True).describe_range() == "< 3"
    assert Param(1.0, low=0.5).describe_range() == ">= 0.5"

    class C(Controller):
        k = Param(1.0, low=0.0)

        def equations(self, p, x, u, dx, y):
            y.uc = 0.0
    with pytest.raises(ConfigError, match=r"^k: must be >= 0, got -1$"):
        C(k=-1)
    assert C.declared_parameters()["k"].check(0.0) == 0.0            # the field defaults to the name
    with pytest.raises(ConfigError, match=r"^k: must be >= 0"):
        C.declared_parameters()["k"].check(-2.0)


def test_option_parse():
    o = Option(DerivativeMode.EXACT, choices=DerivativeMode, name="mode")
    assert o.parse("filtered") is DerivativeMode.FILTERED and o.parse(DerivativeMode.EXACT) is DerivativeMode.EXACT
    with pytest.raises(ConfigError, match=r"^mode: unknown value 'fast'; allowed: 'filtered', 'exact'$"):
        o.parse("fast")
    b = Option(True, kind=bool, name="flag")
    assert b.parse(False) is False
    with pytest.raises(ConfigError, match=r"^flag: expected true or false, got 1$"):
        b.parse(1)
    t = Option("a", choices=("a", "b"), kind=str, name="pick")
    assert t.parse("b") == "b"
    with pytest.raises(ConfigError, match=r"^pick: unknown value 'c'; allowed: 'a', 'b'$"):
        t.parse("c")
    with pytest.raises(ConfigError, match=r"^pick: expected a str, got 3$"):
        t.parse(3)
    with pytest.raises(ConfigError, match=r"^other: expected a str"):
        t.parse(3, "other")


def test_component_construction_errors():
    with pytest.raises(ConfigError, match=r"^unknown parameter\(s\) 'Kx', 'Ky' for pi; it has: KP, KI$"):
        PI(Kx=1.0, Ky=2.0)
    with pytest.raises(ConfigError, match=r"^unknown parameter\(s\) 'K' for none; it has: none$"):
        NoControl(K=1.0)
    with pytest.raises(ConfigError, match=r"^Tg: must be > 0, got 0$"):
        Reheat(Tg=0)
    with pytest.raises(ConfigError, match=r"^derivative: unknown value 'x'"):
        PID(derivative="x")
    assert Reheat(Tg=0.1).values()["Tg"] == 0.1 and Reheat(Tg=0.1) == Reheat(Tg=0.1)
    assert Reheat(Tg=0.1) != Reheat(Tg=0.2) and hash(Reheat(Tg=0.1)) == hash(Reheat(Tg=0.1))
    assert Reheat() != NonReheat()
    assert repr(PI(KP=0.5)) == "PI(KP=0.5, KI=0.3)"
    assert repr(PID()) == "PID(KP=0.2, KI=0.3, KD=0.1, N=100.0, derivative=<DerivativeMode.FILTERED: 'filtered'>)"


_RESERVED = ("equations", "derived", "states", "inputs", "outputs", "role", "parameters", "options",
             "state_names", "describe", "kind_name", "validate", "values")


@pytest.mark.parametrize("name", _RESERVED + ("_hidden",))
def test_reserved_parameter_names(name):
    with pytest.raises(ComponentError, match=rf"^component .*Bad: parameter name {name!r} is reserved$"):
        type("Bad", (Controller,), {name: Param(1.0)})


def test_declaration_errors():
    cases = [
        ({"k": Param("x")}, r"parameter k has a non-numeric default 'x'"),
        ({"k": Param(math.inf)}, r"parameter k has a non-finite default inf; give a finite number"),
        ({"k": Param(1.0, kind=ParamKind.TUNABLE)}, r"tunable parameter k needs default bounds"),
        ({"k": Param(1.0, bounds=(2.0, 1.0))}, r"parameter k has invalid bounds \(2\.0, 1\.0\); need finite lower <= upper"),
        ({"k": Param(1.0, bounds=(0.0, math.inf))}, r"parameter k has invalid bounds"),
        ({"k": Param(1.0, bounds=(-math.inf, 0.0))}, r"parameter k has invalid bounds"),
        ({"states": ("1x",)}, r"state name '1x' is not an identifier"),
        ({"k": Param(1.0), "states": ("k",)}, r"'k' is both a parameter and a state; rename one"),
        ({"states": ("a", State("a"))}, r"a state is declared twice in \['a', 'a'\]"),
    ]
    for ns, msg in cases:
        with pytest.raises(ComponentError, match=r"^component .*Bad: " + msg):
            type("Bad", (Controller,), dict(ns))
    ok = type("Ok", (Controller,), {"k": Param(1.0, bounds=(1.0, 1.0), kind=ParamKind.TUNABLE)})
    assert ok.kind_name == "ok" and ok.declared_parameters()["k"].bounds == (1.0, 1.0)
    named = type("Named", (Controller,), {"kind_name": "mine"})
    assert named.kind_name == "mine"
    # an inherited parameter is a parameter of the subclass; a subclass may override it
    sub = type("Sub", (PI,), {"KI": Param(0.7, kind=ParamKind.TUNABLE, bounds=(0.0, 1.0))})
    assert list(sub.declared_parameters()) == ["KP", "KI"] and sub().values() == {"KP": 0.2, "KI": 0.7}
    assert sub.kind_name == "sub" and PI.declared_parameters()["KI"].default == 0.3


def _trace(cls_body, x=(), u=None, outputs=None):
    cls = type("T", (Controller,), cls_body)
    return trace(cls(), "lbl", {"k": E.const(2.0)}, {n: E.Expr("state", (), i) for i, n in enumerate(x)},
                 u or {"ace": E.Expr("signal", (), "ace1")})


def test_trace_checks_what_equations_write():
    owner = r"^component T \(lbl\): "

    def eq(body):
        return {"equations": body, "states": ("s",)}
    cases = [
        (lambda self, p, x, u, dx, y: setattr(dx, "q", 1.0), r"an equation for an undeclared state 'q'; declared: s"),
        (lambda self, p, x, u, dx, y: (setattr(dx, "s", 1.0), setattr(dx, "s", 2.0)),
         r"state 's' is given two equations"),
        (lambda self, p, x, u, dx, y: (setattr(dx, "s", dx.s),), r"state 's' is read before its equation is written"),
        (lambda self, p, x, u, dx, y: (setattr(dx, "s", 1.0), getattr(y, "zz")), r"no output 'zz'"),
        (lambda self, p, x, u, dx, y: setattr(y, "uc", 0.0), r"state\(s\) 's' have no derivative; write dx"),
        (lambda self, p, x, u, dx, y: setattr(dx, "s", 0.0), r"output\(s\) 'uc' are not set; a controller must "
                                                              r"write y\.uc = \.\.\."),
        (lambda self, p, x, u, dx, y: (setattr(dx, "s", p.nope)), r"no parameter or derived coefficient 'nope'; "
                                                                  r"it has: k"),
        (lambda self, p, x, u, dx, y: (setattr(dx, "s", u.Ptie)), r"no input 'Ptie'; it has: ace"),
        (lambda self, p, x, u, dx, y: (setattr(dx, "s", x.t)), r"no state 't'; it has: s"),
        (lambda self, p, x, u, dx, y: setattr(p, "k", 1.0), r"parameter or derived coefficients are read-only in "
                                                            r"the equations \(tried to set 'k'\)"),
        (lambda self, p, x, u, dx, y: 1 / 0, r"its equations raised ZeroDivisionError: division by zero$"),
        (lambda self, p, x, u, dx, y: (setattr(dx, "s", 1.0), setattr(y, "uc", E.decay(1.0, 0.0))),
         r"decay\(\.\.\.\) is the derivative of a state; output 'uc' cannot be one$"),
        (lambda self, p, x, u, dx, y: (setattr(dx, "s", x.s), setattr(y, "uc", 1.0 if x.s else 0.0)),
         r"equations must be branch-free"),
    ]
    for body, msg in cases:
        with pytest.raises(ComponentError, match=owner + msg):
            _trace(eq(body), x=("s",))
    tr = _trace(eq(lambda self, p, x, u, dx, y: (setattr(dx, "s", p.k * u.ace), setattr(y, "uc", -x.s))), x=("s",))
    assert set(tr.derivatives) == {"s"} and set(tr.outputs) == {"uc"}
    d = tr.derivatives["s"]
    assert d.op == "*" and d.args[0].value == 2.0 and d.args[1].value == "ace1"
    assert tr.outputs["uc"].op == "neg"
    # reading a state's derivative after writing it (dACE/dt = B ddf/dt + ...): the expression
    tr = _trace(eq(lambda self, p, x, u, dx, y: (setattr(dx, "s", u.ace), setattr(y, "uc", dx.s))), x=("s",))
    assert tr.outputs["uc"] is tr.derivatives["s"]
    assert "s" in (tr.derivatives)


def test_units_validated_by_the_model():
    with pytest.raises(ConfigError, match=r"^params: unknown parameter\(s\) \['Tx'\] for a reheat unit; allowed: "
                                          r"\['Kr', 'R', 'Tg', 'Tr', 'Tt'\]$"):
        Unit(params={"Tx": 1.0})
    with pytest.raises(ConfigError, match=r"^Tg: must be > 0, got -1\.0$"):
        Unit(params={"Tg": -1.0})
    assert Unit(kind=Hydro, params={"Tw": 2.0}).params == {**DEFAULT_UNIT["hydro"], "Tw": 2.0}
    with pytest.raises(ConfigError, match=r"^participation: must be >= 0, got -0\.1$"):
        Unit(participation=-0.1)
    Unit(participation=0.0)
    with pytest.raises(ConfigError, match=r"^grc: must be > 0, got 0\.0$"):
        Unit(grc=0.0)
    with pytest.raises(ConfigError, match=r"^deadband: must be >= 0, got -1e-05$"):
        Unit(deadband=-1e-5)
    assert Unit(deadband=0.0).modifiers()[0][0] == "deadband"
    for kind in (Hydro, Gas):
        with pytest.raises(ConfigError, match=rf"^deadband: the dead-band model \(describing-function governor\) "
                                              rf"is defined for thermal governors only, not for a {spec_of(kind)} unit$"):
            Unit(kind=kind, deadband=0.0005)
    Unit(kind=NonReheat, deadband=0.0005)

    class NoLimit(GeneratingUnit):
        states = ("a",)

        def equations(self, p, x, u, dx, y):
            dx.a = u.u - x.a
            y.Pm = x.a
    with pytest.raises(ConfigError, match=r"^grc: a .*NoLimit unit declares no rate-limited state, so it "
                                          r"cannot take a GRC$"):
        Unit(kind=NoLimit, grc=0.001)
    with pytest.raises(ConfigError, match=r"^kind: .*'no-such-unit'"):
        Unit(kind="no-such-unit")
    mods = Unit(grc=0.001, deadband=0.0004).modifiers()
    assert [m[0] for m in mods] == ["grc", "deadband"]
    assert mods[0][1].values() == {"rate": 0.001} and mods[1][1].values()["backlash"] == 0.0004
    assert Unit(params={"Tg": 0.1}) == Unit(params={"Tg": 0.1}) and hash(Unit(params={"Tg": 0.1})) == hash(
        Unit(params={"Tg": 0.1}))
    assert Unit().get("Tr") == 10.0 and Unit().component() == Reheat()


def test_areas_lines_and_systems_validated_by_the_model():
    for f in ("Kp", "Tp", "B", "Pr"):
        with pytest.raises(ConfigError, match=rf"^{f}: must be > 0, got 0\.0$"):
            Area("a", **{f: 0.0})
        with pytest.raises(ConfigError, match=rf"^{f}: expected a number, got True$"):
            Area("a", **{f: True})
    with pytest.raises(ConfigError, match=r"^delay: must be >= 0, got -0\.1$"):
        Area("a", delay=-0.1)
    with pytest.raises(ConfigError, match=r"^units: an area needs at least one unit$"):
        Area("a", units=())
    half = Unit(participation=0.5)
    assert Area("a", units=[half, half]).units == (half, half)
    Area("a", units=(Unit(participation=0.5 + 4e-10), half))
    with pytest.raises(ConfigError, match=r"^units: participation factors must sum to 1 \(within 1e-9\), "
                                          r"got 1\.000000002$"):
        Area("a", units=(Unit(participation=0.5 + 2e-9), half))
    with pytest.raises(ConfigError, match=r"^units: participation factors must sum to 1 \(within 1e-9\), got 0\.9$"):
        Area("a", units=(Unit(participation=0.4), half))
    a = Area("a", Kp=100.0, units=(Unit(participation=0.5, params={"R": 2.0}),
                                   Unit(kind=Hydro, participation=0.5, params={"R": 4.0})))
    assert a.beta == 1 / 2.0 + 1 / 4.0 + 1 / 100.0
    assert a.dynamics_component().values() == {"Kp": 100.0, "Tp": 20.0, "B": 0.425}
    with pytest.raises(ConfigError, match=r"^T: must be > 0, got 0\.0$"):
        TieLine(0, 1, T=0.0)
    assert TieLine(2, 0).label == "P31"
    A = [Area(f"a{i}") for i in range(3)]
    bad = [
        (dict(areas=()), r"^areas: a system needs at least one area$"),
        (dict(areas=(A[0], A[0])), r"^areas: area names must be unique, got \['a0', 'a0'\]$"),
        (dict(areas=A[:2], lines=(TieLine(0, 2),)), r"^lines\[0\]\.b: names area index 2, but the system has areas 0\.\.1$"),
        (dict(areas=A[:2], lines=(TieLine(-1, 1),)), r"^lines\[0\]\.a: names area index -1"),
        (dict(areas=A[:2], lines=(TieLine(1.0, 0),)), r"^lines\[0\]\.a: names area index 1\.0"),
        (dict(areas=A[:2], lines=(TieLine(1, 1),)), r"^lines\[0\]: a line must join two different areas, got 1 and 1$"),
        (dict(areas=A[:2], lines=(TieLine(0, 1), TieLine(1, 0))), r"^lines\[1\]: duplicate line between a1 and a0$"),
        (dict(areas=A, lines=(TieLine(1, 2),)), r"^lines: the tie-line graph is not connected: \['a1', 'a2'\] cannot "
                                                 r"be reached from a0$"),
        (dict(areas=A, lines=(TieLine(0, 1),)), r"^lines: the tie-line graph is not connected: \['a2'\]"),
        (dict(areas=A[:2], lines=(TieLine(0, 1),), facts=(FactsDevice("d"), FactsDevice("d"))),
         r"^facts\[1\]\.name: duplicate device name 'd'$"),
        (dict(areas=A[:2], lines=(TieLine(0, 1),), facts=(FactsDevice("d", line=1),)),
         r"^facts\[0\]\.line: sits on line 1, but the system has lines 0\.\.0$"),
        (dict(areas=A[:2], lines=(TieLine(0, 1),), facts=(FactsDevice("d", line=-1),)), r"^facts\[0\]\.line: sits on line -1"),
        (dict(areas=A, lines=(TieLine(0, 1), TieLine(1, 2)), facts=(FactsDevice("e"), FactsDevice("d", line=1, src=0))),
         r"^facts\[1\]\.src: src area 0 is not an end of line P23$"),
    ]
    for kw, msg in bad:
        with pytest.raises(ConfigError, match=msg):
            System("s", **kw)
    s = System("s", A, (TieLine(0, 1), TieLine(2, 1)), (FactsDevice("d", line=1, src=1),))
    assert s.n_areas == 3 and s.line_between(1, 2) == 1 and s.line_between(1, 0) == 0
    with pytest.raises(ConfigError, match=r"^no line between areas 1 and 3$"):
        s.line_between(0, 2)
    r = s.replace(name="t")
    assert r.name == "t" and r.areas == s.areas and r.lines == s.lines and r.facts == s.facts
    with pytest.raises(ConfigError, match=r"^lines\[0\]"):
        s.replace(lines=(TieLine(0, 0),))
    assert System("one", (A[0],)).lines == ()
    with pytest.raises(ConfigError, match=r"^lines: the tie-line graph is not connected: \['a1'\] cannot be reached "
                                          r"from a0$"):
        System("s", A[:2])
    # lists become tuples (the system is hashable and cannot change)
    s = System("s", list(A[:2]), [TieLine(0, 1)], [FactsDevice("d")])
    assert (type(s.areas), type(s.lines), type(s.facts)) == (tuple, tuple, tuple)
    assert hash(s) == hash(System("s", tuple(A[:2]), (TieLine(0, 1),), (FactsDevice("d"),)))


def test_a_component_class_declared_at_run_time():
    """What the component API does when a class is created (``__init_subclass__``), on a
    class created here: the built-ins were created at import."""
    from agclab import model

    cls = type("MyUnit", (GeneratingUnit,), {
        "Ta": Param(0.2, "s", "lag", ParamKind.PLANT, low=0.0, low_open=True),
        "g": Param(1.5),
        "mode": Option("a", choices=("a", "b")),
        "states": (State("a"), "b"),
        "rate_limited": "a",
        "equations": lambda self, p, x, u, dx, y: (setattr(dx, "a", (u.u - x.a) / p.Ta), setattr(dx, "b", x.a),
                                                    setattr(y, "Pm", p.g * x.b)),
    })
    assert cls.kind_name == "myunit"
    assert list(cls.declared_parameters()) == ["Ta", "g"] and list(cls.declared_options()) == ["mode"]
    assert cls.declared_parameters()["Ta"].name == "Ta" and cls.declared_options()["mode"].name == "mode"
    assert isinstance(cls.Ta, Param) and isinstance(cls.mode, Option)       # on the class: the declaration
    c = cls(Ta=0.4, mode="b")
    assert (c.Ta, c.g, c.mode) == (0.4, 1.5, "b")                           # on an instance: the value
    assert c.state_names() == ("a", "b") and c.option_values() == {"mode": "b"}
    with pytest.raises(ConfigError, match=r"^mode: unknown value 'c'; allowed: 'a', 'b'$"):
        cls(mode="c")
    with pytest.raises(ConfigError, match=r"^Ta: must be > 0, got 0$"):
        cls(Ta=0)
    sub = type("Sub", (cls,), {"g": Param(2.5)})
    assert sub.kind_name == "sub" and sub().values() == {"Ta": 0.2, "g": 2.5}
    assert cls().values() == {"Ta": 0.2, "g": 1.5}
    # a system with it: the unit's plant parameter is a plant row, its option a literal
    s = System("s", (Area("a", units=(Unit(kind=cls, params={"Ta": 0.3}, grc=0.01),)),))
    cs = compile_system(s, ag.I, facts=False)
    assert cs.plant_defaults["area1.unit1.Ta"] == 0.3 and "area1.unit1.g" not in cs.coef_names
    assert cs.state_names == ("df1", "area1.int", "area1.unit1.a", "area1.unit1.b")
    # UNIT_DEFAULTS is computed from the declarations (at import; recomputed here)
    assert model._unit_defaults() == {builtin(Role.UNIT, k): v for k, v in DEFAULT_UNIT.items()}


def test_equality_hash_and_repr_of_components():
    assert PID() == PID() and hash(PID()) == hash(PID()) and FPID() == FPID() and hash(FPID()) == hash(FPID())
    assert FPID() != FPID(saturate=False) and PID() != PID(derivative=DerivativeMode.EXACT)
    assert FPID() != FPID(flc=FLC.uniform(3)) and FPID(flc=FLC.uniform(3)) == FPID(flc=FLC.uniform(3))
    assert TCSC() != SSSC() and TCSC() == TCSC() and TCSC() != "TCSC()"   # the class is part of the identity
    two = type("TwoOpts", (Controller,), {"a": Option(1, kind=int), "b": Option("x", kind=str),
                                          "equations": lambda self, p, x, u, dx, y: setattr(y, "uc", 0.0)})
    assert repr(two()) == "TwoOpts(a=1, b='x')"
    assert repr(NoControl()) == "NoControl()"


def test_trace_messages_list_every_name():
    def eq(body, states=("s", "t")):
        return {"equations": body, "states": states}
    owner = r"^component T \(lbl\): "
    with pytest.raises(ComponentError, match=owner + r"state\(s\) 's', 't' have no derivative; write dx\.<state> = "
                                                     r"\.\.\. for each declared state$"):
        _trace(eq(lambda self, p, x, u, dx, y: setattr(y, "uc", 0.0)), x=("s", "t"))
    with pytest.raises(ComponentError, match=owner + r"no input 'Ptie'; it has: ace, df$"):
        _trace(eq(lambda self, p, x, u, dx, y: setattr(dx, "s", u.Ptie)), x=("s", "t"),
               u={"ace": E.Expr("signal", (), "ace1"), "df": E.Expr("signal", (), "df1")})
    with pytest.raises(ComponentError, match=owner + r"no state 'q'; it has: none$"):
        _trace(eq(lambda self, p, x, u, dx, y: setattr(y, "uc", x.q), ()), x=())
    # two required outputs missing: both named, the role's first in the hint
    from agclab.components.base import Facts

    dev = type("D", (Facts,), {"equations": lambda self, p, x, u, dx, y: None})
    with pytest.raises(ComponentError, match=r"^component D \(d\): output\(s\) 'flow', 'dflow' are not set; a facts "
                                             r"must write y\.flow = \.\.\.$"):
        trace(dev(), "d", {}, {}, {})
    # the views: item access, membership, iteration
    seen = {}

    def body(self, p, x, u, dx, y):
        seen["p"] = (p["k"] is p.k, "k" in p, "z" in p, list(p), list(u), list(x))
        dx.s, dx.t = x.s, x.t
        y.uc = 0.0
    _trace(eq(body), x=("s", "t"))
    assert seen["p"] == (True, True, False, ["k"], ["ace"], ["s", "t"])
    # a component that writes no equations of its own
    with pytest.raises(ComponentError, match=r"^component T \(lbl\): component T defines no equations$"):
        _trace({"states": ()})


def test_a_declaration_bound_to_two_names():
    """One Param or Option object under two names (``K1 = K2 = Param(...)``), or taken from
    another class: each attribute reads its own value, messages name the attribute, and
    the class it came from is unchanged (a shared declaration used to read the last
    name's value, and a borrowed one broke its first class)."""
    shared, flag = Param(1.0, low=0.0), Option(False, kind=bool)
    cls = type("Twin", (Controller,), {"K1": shared, "K2": shared, "m1": flag, "m2": flag, "states": (State("s"),),
                                       "equations": lambda self, p, x, u, dx, y: None})
    c = cls(K1=0.5, K2=2.0, m1=True)
    assert (c.K1, c.K2, c.m1, c.m2) == (0.5, 2.0, True, False)
    assert [p.name for p in cls.declared_parameters().values()] == ["K1", "K2"]
    assert [o.name for o in cls.declared_options().values()] == ["m1", "m2"]
    with pytest.raises(ConfigError, match=r"^K1: must be >= 0, got -1$"):
        cls(K1=-1)
    with pytest.raises(ConfigError, match=r"^m1: expected true or false, got 1$"):
        cls(m1=1)
    other = type("Borrower", (Controller,), {"KX": cls.K1, "states": (State("s"),),
                                             "equations": lambda self, p, x, u, dx, y: None})
    assert other(KX=3.0).KX == 3.0 and cls(K1=0.25).K1 == 0.25 and cls.K1.name == "K1"
    with pytest.raises(ConfigError, match=r"^KX: must be >= 0, got -2$"):
        other(KX=-2)


def test_controller_state_declarations():
    """The integrator states' description and unit (pu s: the integral of a pu signal)."""
    from agclab.components.controllers.derivative import FILTER_STATE

    assert FILTER_STATE == State("dfilt", "derivative filter state", "pu")
    assert PID().state_list() == (State("int", "integral of ACE", "pu s"), FILTER_STATE)
    assert PID(derivative=DerivativeMode.EXACT).state_list() == (State("int", "integral of ACE", "pu s"),)
    assert FPID().state_list() == (State("int", "integral of the FLC output", "pu s"),)
    assert FPID(derivative=DerivativeMode.FILTERED).state_list() == (
        State("int", "integral of the FLC output", "pu s"), FILTER_STATE)
