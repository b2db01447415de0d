"""The compiled model without its kernels: equations, rows, coefficients and layout of a
mixed system against a reference written here, and the seed loop (FPID included) against
the right-hand side of ``test_reference_solve_ivp.py``.

Why without kernels: these tests are what mutation testing runs on every mutant of
``model.py``, ``config.py``, ``compiled.py`` and the components (docs/testing.md,
"Mutation testing"); a mutant of an equation changes the generated kernel source, and
recompiling it per mutant costs seconds to a minute.  So the closed loop is evaluated as
Python: :func:`rhs_of` runs the kernels' own emitted RK4 stage (``agclab.kernel.emit_rhs``,
the code ``sim`` and ``sim_rec`` are built from) on Python floats, with the coefficient
column that ``CompiledSystem.coefficients`` gives the kernel.  It needs no numba and
compares the generated equations, not the integrator (which ``test_reference_*`` do).

What is compared
----------------
* A three-area system that uses every built-in part (``MIXED``: reheat with a governor
  dead band, non-reheat with a GRC and gas in one area, participation 0.5/0.3/0.2;
  hydro with the default hydro GRC and a communication delay; an area of defaults;
  unequal capacities; a line given from its far end; TCSC, SSSC with its own gain,
  TCPS, UPFC and IPFC, some driven from the far end of their line; PID with N = 80, I and
  PI from ``[areas.controller]``): the derivative of every state and every recorded
  signal against :func:`reference_rhs`, the equations of the spec (section 1), the
  unit models' docstrings and docs/facts.md written again here, at random states and
  loads, for the layout's default candidate and for random candidates with *every* plant
  parameter varied per candidate (so each coefficient row must hold the right
  parameter of the right block).  The names and order of states, signals, coefficient
  rows, plant parameters and decision variables, and the decision bounds and defaults,
  are checked against lists written here.
* The seed loop (three reheat areas, IPFC) with FPID (exact derivative, saturated; and
  filtered, unsaturated, tuned membership functions), PID with the exact derivative and
  no control: agclab's derivatives and signals against ``ref_model`` of
  ``test_reference_solve_ivp.py`` (its own FLC and centroid), at random states.

Tolerance: both sides are double-precision evaluations of the same formulas in
different orders and groupings, so the bound is a rounding bound, 1e-12 relative to
max(1, |reference|).  Measured (2000 random states): 3.3e-15 on the mixed system; on the
seed loop 5.6e-15 with FPID (the reference integrates the centroid piece by piece, agclab
in closed form) and 4.2e-14 at most, PID with the exact dACE/dt, whose terms cancel (24x).
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import agclab as ag
from agclab import FPID, NoControl, PID
from agclab.components.wiring import Port, Signal, StateRef
from agclab.kernel import Emitter, emit_rhs
from agclab.compiled import compile_system
from agclab.config import system_from_dict
from agclab.controllers import ControllerSpec, DerivativeMode
from agclab.errors import ConfigError, ParameterError
from tests.test_ext_plants import dead_band_gains


# ----------------------------------------------------------------------------- evaluation
def rhs_of(cs):
    """``f(c, x, pl) -> (dx, signals)`` for one candidate: the kernels' emitted stage as Python.

    ``c`` is one column of ``cs.coefficients(...)``, ``x`` the states, ``pl`` the area
    loads; ``dx`` a list in state order, ``signals`` a dict by signal name.  A delay is
    applied with 0 steps (no time step is given).
    """
    em = Emitter(cs, None, conditional=True)   # run as plain Python below
    n = cs.n_states
    body: list[str] = []
    sg = emit_rhs(em, [f"s{i}" for i in range(n)], [f"k{i}" for i in range(n)], body, "    ",
                  delay_write=False)
    head = ["def f(C, X, LD):"]
    head += [f"    c{r} = C[{r}]" for r in sorted(em.used)]
    head += [f"    s{i} = X[{i}]" for i in range(n)]
    head += [f"    ld{a} = LD[{a}]" for a in range(cs.n_areas)]
    tail = ["    return [" + ", ".join(f"k{i}" for i in range(n)) + "], {"
            + ", ".join(f"{s!r}: {sg[s]}" for s in cs.signal_names) + "}"]
    ns = {"np": np}
    exec(compile("\n".join(head + body + tail) + "\n", f"<rhs of {cs.system.name}>", "exec"), ns)
    f = ns["f"]

    def call(c, x, pl):
        return f([float(v) for v in c], [float(v) for v in x], [float(v) for v in pl])
    return call


def close(a, b, rel):
    return abs(a - b) <= rel * max(1.0, abs(b))


# ----------------------------------------------------------------------------- the mixed system
GRC_NONREHEAT = 0.0017          # pu/s, given
GRC_HYDRO = 2.70 / 60.0         # pu/s: "grc = true" is 270 %/min for hydro (nonlinear.GRC_DEFAULTS)
DEADBAND = 0.0005               # pu
N_PID = 80.0                    # rad/s
PR = (1000.0, 2500.0, 1500.0)
SSSC_GAIN = 1.3
IPFC_KB = 0.7

MIXED = {
    "name": "mixed",
    "areas": [
        {"name": "north", "Kp": 100.0, "Tp": 18.0, "B": 0.40, "Pr": PR[0],
         "controller": {"kind": "pid", "N": N_PID},
         "units": [
             {"kind": "reheat", "participation": 0.5, "Tg": 0.09, "Tt": 0.35, "Kr": 0.4, "Tr": 9.0, "R": 2.2,
              "deadband": DEADBAND},
             {"kind": "nonreheat", "participation": 0.3, "Tg": 0.07, "Tt": 0.32, "R": 2.6, "grc": GRC_NONREHEAT},
             {"kind": "gas", "participation": 0.2, "X": 0.55, "Y": 1.1, "b": 0.06, "c": 0.9, "Tf": 0.25,
              "Tcr": 0.015, "Tcd": 0.22, "R": 2.5}]},
        {"name": "south", "Kp": 110.0, "Tp": 22.0, "B": 0.45, "Pr": PR[1], "delay": 0.05,
         "controller": {"kind": "i"},
         "unit": "hydro", "T1": 45.0, "TR": 4.5, "T2": 0.6, "Tw": 1.2, "R": 2.3, "grc": True},
        {"name": "east", "Pr": PR[2], "controller": {"kind": "pi"}},
    ],
    "lines": [{"from": "north", "to": "south", "T": 0.08}, {"from": "south", "to": "east", "T": 0.09},
              {"from": "east", "to": "north"}],
    "facts": [
        {"kind": "tcsc", "line": ["north", "south"], "src": "south"},
        {"kind": "sssc", "name": "ss", "line": ["south", "north"], "src": "north", "gain": SSSC_GAIN},
        {"kind": "tcps", "line": ["south", "east"], "src": "south"},
        {"kind": "upfc", "line": ["east", "north"], "src": "north"},
        {"kind": "ipfc", "line": ["north", "east"], "src": "east", "kb": IPFC_KB},
    ],
}

#: lines (from, to, label, plant prefix), as the config gives them
LINES = ((0, 1, "P12", "line12"), (1, 2, "P23", "line23"), (2, 0, "P31", "line31"))
#: devices (name, line, driving area, output gain); the TCPS's gain is its line's nominal T
#: (docs/facts.md: fixed at the nominal value, not varied with the line's T)
DEVICES = (("tcsc1", 0, 1, 1.0), ("ss", 0, 0, SSSC_GAIN), ("tcps3", 1, 1, 0.09), ("upfc4", 2, 0, 1.0),
           ("ipfc5", 2, 2, 1.0))
#: units per area: (kind, participation, modifier)
UNITS = ((("reheat", 0.5, "deadband"), ("nonreheat", 0.3, "grc"), ("gas", 0.2, None)),
         (("hydro", 1.0, "grc"),),
         (("reheat", 1.0, None),))
GRC_RATE = {(0, 1): GRC_NONREHEAT, (1, 0): GRC_HYDRO}

STATE_NAMES = (
    "df1", "area1.int", "area1.dfilt", "area1.unit1.xg", "area1.unit1.Pt", "area1.unit1.z",
    "area1.unit2.xg", "area1.unit2.Pt", "area1.unit3.vp", "area1.unit3.xg", "area1.unit3.xf", "area1.unit3.Pc",
    "df2", "area2.int", "area2.unit1.g", "area2.unit1.gate", "area2.unit1.p",
    "df3", "area3.int", "area3.unit1.xg", "area3.unit1.Pt", "area3.unit1.z",
    "P12", "P23", "P31", "tcsc1.x", "ss.x", "tcps3.x", "upfc4.x", "ipfc5.x")
SIGNAL_NAMES = (
    "df1", "df2", "df3", "P12", "P23", "P31", "Ptie1", "Ptie2", "Ptie3", "ace1", "ace2", "ace3",
    "dace1", "dace2", "dace3", "u1", "u2", "u3", "Pm1.1", "Pm1.2", "Pm1.3", "Pm2.1", "Pm3.1",
    "tcsc1", "ss", "tcps3", "upfc4", "ipfc5", "uc1", "uc2", "uc3", "Pt1.1", "Pt1.2", "Pt1.3", "Pt2.1", "Pt3.1")
#: plant parameters and their values: the config's, else the defaults (spec section 1: the
#: power system 120 Hz/pu, 20 s, 0.425 pu/Hz; reheat 0.08 s, 0.3 s, 0.5, 10 s, 2.4 Hz/pu;
#: tie-line 0.0866 pu)
PLANT = {
    "area1.Kp": 100.0, "area1.Tp": 18.0, "area1.B": 0.40,
    "area1.unit1.Tg": 0.09, "area1.unit1.Tt": 0.35, "area1.unit1.Kr": 0.4, "area1.unit1.Tr": 9.0,
    "area1.unit1.R": 2.2,
    "area1.unit2.Tg": 0.07, "area1.unit2.Tt": 0.32, "area1.unit2.R": 2.6,
    "area1.unit3.X": 0.55, "area1.unit3.Y": 1.1, "area1.unit3.b": 0.06, "area1.unit3.c": 0.9,
    "area1.unit3.Tf": 0.25, "area1.unit3.Tcr": 0.015, "area1.unit3.Tcd": 0.22, "area1.unit3.R": 2.5,
    "area2.Kp": 110.0, "area2.Tp": 22.0, "area2.B": 0.45,
    "area2.unit1.T1": 45.0, "area2.unit1.TR": 4.5, "area2.unit1.T2": 0.6, "area2.unit1.Tw": 1.2,
    "area2.unit1.R": 2.3,
    "area3.Kp": 120.0, "area3.Tp": 20.0, "area3.B": 0.425,
    "area3.unit1.Tg": 0.08, "area3.unit1.Tt": 0.3, "area3.unit1.Kr": 0.5, "area3.unit1.Tr": 10.0,
    "area3.unit1.R": 2.4,
    "line12.T": 0.08, "line23.T": 0.09, "line31.T": 0.0866,
}
#: the decision vector: controller gains area by area (spec section 2's defaults and the
#: bounds [0, 2]), then the devices in the config's order (docs/facts.md: T in [0.02, 2] s,
#: ka in [0, 2], the IPFC's kb in [0, 2]; defaults T = 0.5 s, ka = 1, kb as given)
LAYOUT = (("area1.KP", 0.0, 2.0, 0.2), ("area1.KI", 0.0, 2.0, 0.3), ("area1.KD", 0.0, 2.0, 0.1),
          ("area2.KI", 0.0, 2.0, 0.3), ("area3.KP", 0.0, 2.0, 0.2), ("area3.KI", 0.0, 2.0, 0.3),
          ("tcsc1.T", 0.02, 2.0, 0.5), ("tcsc1.ka", 0.0, 2.0, 1.0), ("ss.T", 0.02, 2.0, 0.5),
          ("ss.ka", 0.0, 2.0, 1.0), ("tcps3.T", 0.02, 2.0, 0.5), ("tcps3.ka", 0.0, 2.0, 1.0),
          ("upfc4.T", 0.02, 2.0, 0.5), ("upfc4.ka", 0.0, 2.0, 1.0), ("ipfc5.T", 0.02, 2.0, 0.5),
          ("ipfc5.ka", 0.0, 2.0, 1.0), ("ipfc5.kb", 0.0, 2.0, IPFC_KB))


def reference_rhs(p, d, x, PL, hits=None):
    """The mixed system's derivatives and signals, written from the equations.

    ``p`` plant values by name (:data:`PLANT`), ``d`` decision values by name
    (:data:`LAYOUT`), ``x`` states by name, ``PL`` loads; ``hits`` counts the GRC regimes.
    """
    dx, s = {}, {}
    two_pi = 2.0 * math.pi
    # FACTS (docs/facts.md): T dx/dt = -x + ka df_src [+ kb P_sync]; the line gets g x in
    # the device's direction (from src along the line)
    add = [0.0, 0.0, 0.0]
    dadd = [0.0, 0.0, 0.0]
    for name, l, src, gain in DEVICES:
        a = LINES[l][0]
        sign = 1.0 if src == a else -1.0
        psync = sign * x[LINES[l][2]]
        drive = -x[f"{name}.x"] + d[f"{name}.ka"] * x[f"df{src + 1}"]
        if name == "ipfc5":
            drive += d["ipfc5.kb"] * psync
        dxd = drive / d[f"{name}.T"]
        dx[f"{name}.x"] = dxd
        s[name] = gain * x[f"{name}.x"]
        add[l] += sign * gain * x[f"{name}.x"]
        dadd[l] += sign * gain * dxd
    # tie-lines (spec section 1): dP_ab/dt = 2 pi T (df_a - df_b); area a sees the total
    # flow, area b a_ab times it, a_ab = -Pr_a / Pr_b
    ptie, dptie = [0.0] * 3, [0.0] * 3
    for l, (a, b, lab, pre) in enumerate(LINES):
        dP = two_pi * p[f"{pre}.T"] * (x[f"df{a + 1}"] - x[f"df{b + 1}"])
        dx[lab] = dP
        F, dF = x[lab] + add[l], dP + dadd[l]
        s[lab] = F
        aab = -PR[a] / PR[b]
        ptie[a] += F
        dptie[a] += dF
        ptie[b] += aab * F
        dptie[b] += aab * dF
    ace = [p[f"area{i + 1}.B"] * x[f"df{i + 1}"] + ptie[i] for i in range(3)]
    # controllers (spec section 2): PID with N s/(s + N), I, PI
    e = ace[0]
    D = N_PID * (e - x["area1.dfilt"])
    dx["area1.int"], dx["area1.dfilt"] = e, D
    uc = [-(d["area1.KP"] * e + d["area1.KI"] * x["area1.int"] + d["area1.KD"] * D)]
    dx["area2.int"] = ace[1]
    uc.append(-d["area2.KI"] * x["area2.int"])
    dx["area3.int"] = ace[2]
    uc.append(-(d["area3.KP"] * ace[2] + d["area3.KI"] * x["area3.int"]))
    u = list(uc)  # the delay is applied with 0 steps here (no time step)
    N1, N2, w0 = dead_band_gains(DEADBAND)
    pgen = [0.0, 0.0, 0.0]
    for i, units in enumerate(UNITS):
        df = x[f"df{i + 1}"]
        for k, (kind, alpha, mod) in enumerate(units):
            pre = f"area{i + 1}.unit{k + 1}"
            q = {n.split(".")[-1]: v for n, v in p.items() if n.startswith(pre + ".")}
            v = alpha * u[i] - df / q["R"]
            xs = {n.split(".")[-1]: x[n] for n in x if n.startswith(pre + ".")}
            if kind in ("reheat", "nonreheat"):
                if mod == "deadband":
                    # the governor (N1 + s N2/w0)/(1 + s Tg) = cd + (N1 - cd)/(1 + s Tg), cd = N2/(w0 Tg)
                    cd = N2 / (w0 * q["Tg"])
                    g = cd * v + xs["xg"]
                    dx[f"{pre}.xg"] = ((N1 - cd) * v - xs["xg"]) / q["Tg"]
                else:
                    g = xs["xg"]
                    dx[f"{pre}.xg"] = (v - xs["xg"]) / q["Tg"]
                rate = (g - xs["Pt"]) / q["Tt"]
                if mod == "grc":
                    r = GRC_RATE[(i, k)]
                    if hits is not None:
                        hits[(i, k, abs(rate) > r)] = hits.get((i, k, abs(rate) > r), 0) + 1
                    rate = min(max(rate, -r), r)
                dx[f"{pre}.Pt"] = rate
                if kind == "reheat":
                    dx[f"{pre}.z"] = (xs["Pt"] - xs["z"]) / q["Tr"]
                    pm = q["Kr"] * xs["Pt"] + (1.0 - q["Kr"]) * xs["z"]
                else:
                    pm = xs["Pt"]
                pt = xs["Pt"]
            elif kind == "hydro":
                # governor (1 + s TR)/((1 + s T1)(1 + s T2)), penstock (1 - s Tw)/(1 + s Tw/2)
                dg = (v - xs["g"]) / q["T1"]
                dx[f"{pre}.g"] = dg
                rate = (xs["g"] - xs["gate"]) / q["T2"] + q["TR"] / q["T2"] * dg
                r = GRC_RATE[(i, k)]
                if hits is not None:
                    hits[(i, k, abs(rate) > r)] = hits.get((i, k, abs(rate) > r), 0) + 1
                dx[f"{pre}.gate"] = min(max(rate, -r), r)
                dx[f"{pre}.p"] = (3.0 * xs["gate"] - xs["p"]) / (0.5 * q["Tw"])
                pm = -2.0 * xs["gate"] + xs["p"]
                pt = xs["gate"]
            else:  # gas: 1/(c + s b), (1 + s X)/(1 + s Y), (1 - s Tcr)/(1 + s Tf), 1/(1 + s Tcd)
                dx[f"{pre}.vp"] = (v - q["c"] * xs["vp"]) / q["b"]
                gov = q["X"] / q["Y"] * xs["vp"] + xs["xg"]
                dx[f"{pre}.xg"] = ((1.0 - q["X"] / q["Y"]) * xs["vp"] - xs["xg"]) / q["Y"]
                fuel = -q["Tcr"] / q["Tf"] * gov + xs["xf"]
                dx[f"{pre}.xf"] = ((1.0 + q["Tcr"] / q["Tf"]) * gov - xs["xf"]) / q["Tf"]
                dx[f"{pre}.Pc"] = (fuel - xs["Pc"]) / q["Tcd"]
                pm = pt = xs["Pc"]
            s[f"Pm{i + 1}.{k + 1}"] = pm
            s[f"Pt{i + 1}.{k + 1}"] = pt
            pgen[i] += pm
    for i in range(3):
        a = f"area{i + 1}"
        ddf = (p[f"{a}.Kp"] * (pgen[i] - PL[i] - ptie[i]) - x[f"df{i + 1}"]) / p[f"{a}.Tp"]
        dx[f"df{i + 1}"] = ddf
        s[f"df{i + 1}"] = x[f"df{i + 1}"]
        s[f"Ptie{i + 1}"] = ptie[i]
        s[f"ace{i + 1}"] = ace[i]
        s[f"dace{i + 1}"] = p[f"{a}.B"] * ddf + dptie[i]
        s[f"u{i + 1}"] = u[i]
        s[f"uc{i + 1}"] = uc[i]
    return dx, s


@pytest.fixture
def mixed():
    # built for each test (50 ms): mutmut maps each test to the functions it calls, and a
    # module-scoped fixture would be built, and mapped, in the first test only
    return compile_system(system_from_dict(MIXED))


def test_mixed_system_names_rows_and_layout(mixed):
    cs = mixed
    assert cs.state_names == STATE_NAMES
    assert cs.signal_names == SIGNAL_NAMES
    assert cs.frequency_states == (0, 12, 17)
    assert cs.devices == (0, 1, 2, 3, 4)
    assert cs.plant_defaults == PLANT
    lay = cs.layout
    assert lay.names == tuple(n for n, *_ in LAYOUT)
    assert np.array_equal(lay.lower, [lo for _, lo, _, _ in LAYOUT])
    assert np.array_equal(lay.upper, [hi for _, _, hi, _ in LAYOUT])
    assert np.array_equal(lay.default, [de for *_, de in LAYOUT])
    # a row for each per-candidate parameter and each coefficient derived from one; the
    # options (N, the gains of SSSC and TCPS, the GRC rates, the dead band) are literals
    rows = set(cs.coef_names)
    assert set(PLANT) | {n for n, *_ in LAYOUT} <= rows
    derived = {"area1.inv_Tp", "area2.inv_Tp", "area3.inv_Tp", "line12.k", "line23.k", "line31.k",
               "area1.unit1.deadband.cd", "area1.unit1.deadband.cl"}
    derived |= {f"{d}.iT" for d, *_ in DEVICES}
    for pre, names in (("area1.unit1", "iR iTg iTt iTr"), ("area1.unit2", "iR iTg iTt"),
                       ("area1.unit3", "iR ib X_Y iY iTf Tcr_Tf iTcd"),
                       ("area2.unit1", "iR iT1 iT2 TR_T2 k_pen"), ("area3.unit1", "iR iTg iTt iTr")):
        derived |= {f"{pre}.{n}" for n in names.split()}
    assert rows == set(PLANT) | {n for n, *_ in LAYOUT} | derived
    assert len(cs.coef_names) == len(rows)              # each once
    assert cs.n_coef == len(rows) and cs.n_states == len(STATE_NAMES) and cs.n_signals == len(SIGNAL_NAMES)
    assert cs.n_areas == 3


#: the placed blocks: label (what an error message names), prefix, states, modifiers
BLOCKS = (
    ("area1 power system", "area1", (0,), ()), ("area1 controller pid", "area1", (1, 2), ()),
    ("area1 unit1 reheat", "area1.unit1", (3, 4, 5), (("area1 unit1 reheat deadband", "area1.unit1.deadband"),)),
    ("area1 unit2 nonreheat", "area1.unit2", (6, 7), (("area1 unit2 nonreheat grc", "area1.unit2.grc"),)),
    ("area1 unit3 gas", "area1.unit3", (8, 9, 10, 11), ()),
    ("area2 power system", "area2", (12,), ()), ("area2 controller i", "area2", (13,), ()),
    ("area2 unit1 hydro", "area2.unit1", (14, 15, 16), (("area2 unit1 hydro grc", "area2.unit1.grc"),)),
    ("area2 delay", "area2.delay", (), ()),
    ("area3 power system", "area3", (17,), ()), ("area3 controller pi", "area3", (18,), ()),
    ("area3 unit1 reheat", "area3.unit1", (19, 20, 21), ()),
    ("line P12", "line12", (22,), ()), ("line P23", "line23", (23,), ()), ("line P31", "line31", (24,), ()),
    ("tcsc1 tcsc", "tcsc1", (25,), ()), ("ss sssc", "ss", (26,), ()), ("tcps3 tcps", "tcps3", (27,), ()),
    ("upfc4 upfc", "upfc4", (28,), ()), ("ipfc5 ipfc", "ipfc5", (29,), ()))


def test_mixed_system_blocks(mixed):
    got = tuple((b.label, b.prefix, b.states, tuple((m.label, m.prefix) for m in b.modifiers)) for b in mixed.blocks)
    assert got == BLOCKS
    for b in mixed.blocks:
        for m in b.modifiers:
            assert (m.states, m.inputs, m.outputs, m.modifiers) == ((), {}, {}, ())
            assert m.role.value == "modifier"
    labels = {b.label: b for b in mixed.blocks}
    # where per-candidate values come from: plant rows, decision columns
    assert labels["area1 unit1 reheat"].sources["Tg"] == ("plant", "area1.unit1.Tg")
    assert labels["ipfc5 ipfc"].sources == {"T": ("decision", 14), "ka": ("decision", 15), "kb": ("decision", 16)}
    assert labels["area1 controller pid"].sources == {"KP": ("decision", 0), "KI": ("decision", 1),
                                                     "KD": ("decision", 2)}
    assert labels["area1 controller pid"].params["N"] == ("const", N_PID)
    assert labels["ss sssc"].params["gain"] == ("const", SSSC_GAIN)
    assert labels["tcps3 tcps"].params["gain"] == ("const", 0.09)
    assert labels["area1 unit2 nonreheat"].modifiers[0].params == {"rate": ("const", GRC_NONREHEAT)}


def test_mixed_system_wiring(mixed):
    """Where each unit, line and device output goes (Block.outputs, as documented).

    A unit's Pm is its signal and a term of its area's generation; a line's P and dP are
    its signals and terms of both ends' net tie flow, weighted 1 at the sending end and
    a12 = -Pr_from / Pr_to at the other; a device's flow is its signal and, with the
    sign of its direction along the line, a term of that line's flow.
    """
    by_prefix = {b.prefix: b for b in mixed.blocks}
    for i, units in enumerate(UNITS):
        for k, (_, part, _) in enumerate(units):
            b = by_prefix[f"area{i + 1}.unit{k + 1}"]
            assert b.outputs == {"Pm": (Signal(f"Pm{i + 1}.{k + 1}"), Port(f"Pgen{i + 1}", 1.0)),
                                 "Pt": (Signal(f"Pt{i + 1}.{k + 1}"),)}
            assert b.inputs == {"u": Signal(f"u{i + 1}", part), "df": Signal(f"df{i + 1}", 1.0)}
    for a, b_, lab, pre in LINES:
        a12 = -PR[a] / PR[b_]
        assert by_prefix[pre].outputs == {
            "P": (Signal(lab), Port(f"Ptie{a + 1}", 1.0), Port(f"Ptie{b_ + 1}", a12)),
            "dP": (Signal(f"d{lab}"), Port(f"dPtie{a + 1}", 1.0), Port(f"dPtie{b_ + 1}", a12))}
    for name, l, src, _ in DEVICES:
        lab = LINES[l][2]
        sign = 1.0 if src == LINES[l][0] else -1.0
        blk = by_prefix[name]
        assert blk.outputs == {"flow": (Signal(name), Port(f"flow:{lab}", sign)),
                               "dflow": (Port(f"dflow:{lab}", sign),)}
        assert blk.inputs == {"df": Signal(f"df{src + 1}", 1.0),
                              "P_sync": StateRef(STATE_NAMES.index(lab), sign)}


def test_mixed_system_coefficient_rows_by_name(mixed):
    """Each derived row holds its formula of the candidate's own plant values."""
    cs = mixed
    rng = np.random.default_rng(5)
    plant = {k: v * rng.uniform(0.8, 1.25, 3) for k, v in PLANT.items()}
    X = rng.uniform(cs.layout.lower, cs.layout.upper, (3, cs.layout.size))
    c = cs.coefficients(X, plant)
    assert c.shape == (cs.n_coef, 3) and c.flags.c_contiguous
    row = {n: c[i] for i, n in enumerate(cs.coef_names)}
    for k, v in plant.items():
        assert np.array_equal(row[k], v), k
    for j, n in enumerate(cs.layout.names):
        assert np.array_equal(row[n], X[:, j]), n
    q = plant
    N1, N2, w0 = dead_band_gains(DEADBAND)
    expect = {"area1.unit1.deadband.cd": N2 / (w0 * q["area1.unit1.Tg"]),
              "area1.unit1.deadband.cl": N1 - N2 / (w0 * q["area1.unit1.Tg"]),
              "area1.unit3.X_Y": q["area1.unit3.X"] / q["area1.unit3.Y"],
              "area1.unit3.Tcr_Tf": q["area1.unit3.Tcr"] / q["area1.unit3.Tf"],
              "area2.unit1.TR_T2": q["area2.unit1.TR"] / q["area2.unit1.T2"],
              "area2.unit1.k_pen": 2.0 / q["area2.unit1.Tw"]}
    for i in (1, 2, 3):
        expect[f"area{i}.inv_Tp"] = 1.0 / q[f"area{i}.Tp"]
    for _, _, _, pre in LINES:
        expect[f"{pre}.k"] = 2.0 * math.pi * q[f"{pre}.T"]
    for d, *_ in DEVICES:
        expect[f"{d}.iT"] = 1.0 / X[:, cs.layout.names.index(f"{d}.T")]
    for n in cs.coef_names:
        last = n.split(".")[-1]
        if last.startswith("i") and n not in expect and last != "iT":   # iTg = 1 / Tg, iR = 1 / R, ...
            expect[n] = 1.0 / q[n.rsplit(".", 1)[0] + "." + last[1:]]
    assert set(expect) | set(PLANT) | set(cs.layout.names) == set(cs.coef_names)
    for n, v in expect.items():
        np.testing.assert_allclose(row[n], v, rtol=1e-15, atol=0, err_msg=n)   # the same division


def test_mixed_system_rhs_against_the_reference(mixed):
    cs = mixed
    f = rhs_of(cs)
    rng = np.random.default_rng(17)
    lay = cs.layout
    P = 4
    X = np.vstack([lay.default, rng.uniform(lay.lower, lay.upper, (P - 1, lay.size))])
    plant = {k: np.concatenate([[v], v * rng.uniform(0.8, 1.25, P - 1)]) for k, v in PLANT.items()}
    C = cs.coefficients(X, plant)
    hits: dict = {}
    worst = 0.0
    for j in range(P):
        pj = {k: v[j] for k, v in plant.items()}
        dj = dict(zip(lay.names, X[j]))
        for _ in range(40):
            scale = 10.0 ** rng.uniform(-6, -1)     # small states: a GRC inactive; large: active
            xs = rng.normal(size=cs.n_states) * scale
            pl = rng.normal(size=3) * scale
            dx, sg = f(C[:, j], xs, pl)
            rdx, rsg = reference_rhs(pj, dj, dict(zip(cs.state_names, xs)), pl, hits)
            assert set(rdx) == set(cs.state_names) and set(rsg) == set(cs.signal_names)
            for i, name in enumerate(cs.state_names):
                worst = max(worst, abs(dx[i] - rdx[name]) / max(1.0, abs(rdx[name])))
                assert close(dx[i], rdx[name], 1e-12), (j, name, dx[i], rdx[name])
            for name in cs.signal_names:
                assert close(sg[name], rsg[name], 1e-12), (j, name, sg[name], rsg[name])
    # both GRC regimes were visited for both limited units
    for key in GRC_RATE:
        assert hits.get((*key, True), 0) >= 10 and hits.get((*key, False), 0) >= 10, hits
    assert worst < 1e-12


def test_mixed_system_delay_in_whole_steps(mixed):
    """The communication delay of area 2 (0.05 s) is round(0.05 / dt) steps, and the kernel's
    stage keeps one delay line of that length."""
    cs = mixed
    assert list(cs.delay_steps(0.01)) == [0, 5, 0]
    assert list(cs.delay_steps(0.03)) == [0, 2, 0]
    em = Emitter(cs, 0.01)
    n = cs.n_states
    emit_rhs(em, [f"s{i}" for i in range(n)], [f"k{i}" for i in range(n)], [], "")
    assert em.delays == [5]
    assert [lab for lab in (b.label for b in cs.blocks) if "delay" in lab] == ["area2 delay"]


def test_coefficients_plant_overrides_and_errors(mixed):
    cs = mixed
    X = cs.layout.default
    base = cs.coefficients(X)
    assert base.shape == (cs.n_coef, 1)
    r = cs.coef_names.index("area2.unit1.Tw")
    k = cs.coef_names.index("area2.unit1.k_pen")
    # a scalar and a one-element array apply to every candidate
    for v in (1.5, np.array([1.5])):
        c = cs.coefficients(np.vstack([X, X]), {"area2.unit1.Tw": v})
        assert np.array_equal(c[r], [1.5, 1.5]) and np.array_equal(c[k], [2.0 / 1.5, 2.0 / 1.5])
        other = [i for i in range(cs.n_coef) if i not in (r, k)]
        assert np.array_equal(c[other], np.repeat(base[other], 2, axis=1))
    c = cs.coefficients(np.vstack([X, X]), {"area2.unit1.Tw": [1.1, 1.3]})
    assert np.array_equal(c[r], [1.1, 1.3])
    with pytest.raises(ParameterError, match=r"^unknown plant parameter 'area9.Kp'; known: area1\.B, area1\.Kp"):
        cs.coefficients(X, {"area9.Kp": 1.0})
    with pytest.raises(ParameterError, match=r"^plant parameter 'area1.Kp' must be a scalar or have 2 values$"):
        cs.coefficients(np.vstack([X, X]), {"area1.Kp": [1.0, 2.0, 3.0]})
    with pytest.raises(ParameterError, match=r"^plant parameter 'area1.Kp' must be a scalar or have 1 values$"):
        cs.coefficients(X, {"area1.Kp": [[1.0]]})
    # the defaults are not changed by an override
    assert cs.plant_defaults == PLANT


def test_compiled_system_pickles_without_its_kernels(mixed):
    cs = mixed
    cs._kernels["probe"] = object()
    try:
        back = pickle.loads(pickle.dumps(cs))
    finally:
        cs._kernels.pop("probe")
    assert back._kernels == {}
    assert back.state_names == cs.state_names and back.coef_names == cs.coef_names
    X = cs.layout.default
    assert np.array_equal(back.coefficients(X), cs.coefficients(X))
    f, g = rhs_of(cs), rhs_of(back)
    x = np.linspace(-1e-3, 1e-3, cs.n_states)
    assert f(cs.coefficients(X)[:, 0], x, [0.01, 0.0, 0.02]) == g(back.coefficients(X)[:, 0], x, [0.01, 0.0, 0.02])


def test_facts_selection_by_name(mixed):
    sys_ = mixed.system
    cs = compile_system(sys_, facts=["ipfc5", "tcsc1"])
    assert cs.devices == (4, 0)
    assert cs.layout.names[-5:] == ("ipfc5.T", "ipfc5.ka", "ipfc5.kb", "tcsc1.T", "tcsc1.ka")
    assert cs.state_names[-2:] == ("ipfc5.x", "tcsc1.x") and cs.signal_names.count("ipfc5") == 1
    assert "ss" not in cs.signal_names
    none = compile_system(sys_, facts=False)
    assert none.devices == () and not any(n.endswith(".x") for n in none.state_names)
    assert compile_system(sys_, facts=None).devices == ()
    with pytest.raises(ConfigError, match=r"^unknown FACTS device 'ipfc1'; the system has: tcsc1, ss, tcps3, upfc4, ipfc5$"):
        compile_system(sys_, facts=["ipfc1"])
    with pytest.raises(ConfigError, match=r"the system has: none$"):
        compile_system(sys_.replace(facts=()), facts=["x"])


def test_signal_index_and_rules(mixed):
    cs = mixed
    assert cs.signal_index("ace2") == SIGNAL_NAMES.index("ace2")
    with pytest.raises(ParameterError, match=r"^unknown signal 'ace9'; have df1, df2, df3, P12"):
        cs.signal_index("ace9")
    # no FPID: the paper's table; an FPID with its own table: that one
    paper = np.array([[0, 0, 1, 1, 2], [0, 1, 1, 2, 3], [1, 1, 2, 3, 3], [1, 2, 3, 3, 4], [2, 3, 3, 4, 4]])
    assert np.array_equal(cs.rules, paper)
    mine = np.array(paper[::-1])
    fp = compile_system(ag.load_builtin("seed-paper"), FPID, facts=False, rules=mine)
    assert np.array_equal(fp.rules, mine) and fp.rules.dtype == np.int64


# ----------------------------------------------------------------------------- the seed loop
#: what the reference model takes for a controller that declares no such option
_REF_DEFAULTS = {"derivative": DerivativeMode.FILTERED, "N": 100.0, "saturate": True, "tune_mf": False}


def _opt(spec, name):
    """The controller's value of ``name`` (given or declared default), or the reference
    model's default where the controller has no such parameter or option."""
    decl = {**spec.kind.declared_parameters(), **spec.kind.declared_options()}
    return spec.get(name) if name in decl else _REF_DEFAULTS[name]


def _seed_case(spec, ipfc):
    from tests import test_reference_solve_ivp as R

    cs = compile_system(ag.load_builtin("seed-paper"), spec, facts=ipfc)
    kind = R._CODES[spec.kind]
    filtered = _opt(spec, "derivative") is DerivativeMode.FILTERED
    return cs, kind, filtered, R


#: agclab's state name -> index of the reference's state (df, Pg, Pt, z, lines, IPFC, int, filter)
def _ref_index(name):
    fixed = {"P12": 12, "P23": 13, "P13": 14}
    if name in fixed:
        return fixed[name]
    if name.startswith("df"):
        return int(name[2]) - 1
    if name.startswith("ipfc"):
        return 15 + int(name[4]) - 1
    i = int(name[4]) - 1
    tail = name.split(".")[-1]
    return {"xg": 3, "Pt": 6, "z": 9, "int": 18, "dfilt": 21}[tail] + i


SEED_CASES = {
    "fpid+ipfc": (ControllerSpec(FPID), True),
    "fpid-filtered-unsaturated-tuned-mf+ipfc": (ControllerSpec(FPID, derivative=DerivativeMode.FILTERED,
                                                               N=60.0, saturate=False, tune_mf=True), True),
    "pid-exact": (ControllerSpec(PID, derivative=DerivativeMode.EXACT), False),
    "pid-N37+ipfc": (ControllerSpec(PID, N=37.0), True),
    "none+ipfc": (ControllerSpec(NoControl), True),
}


@pytest.mark.parametrize("case", list(SEED_CASES))
def test_seed_loop_rhs_against_the_solve_ivp_reference(case):
    spec, ipfc = SEED_CASES[case]
    cs, kind, filtered, R = _seed_case(spec, ipfc)
    f = rhs_of(cs)
    rng = np.random.default_rng(23)
    lay = cs.layout
    ng = R._NGAIN[kind]
    X = np.vstack([lay.default, rng.uniform(lay.lower, lay.upper, (3, lay.size))])
    C = cs.coefficients(X)
    ref_sig = list(R.REF_SIGNALS)
    idx = [_ref_index(n) for n in cs.state_names]
    sat = [0, 0]
    for j in range(X.shape[0]):
        x = X[j]
        G = np.zeros((3, 4))
        G[:, :ng] = x[:3 * ng].reshape(3, ng) if ng else 0.0
        IP = x[3 * ng:3 * ng + 9].reshape(3, 3) if ipfc else np.ones((3, 3))
        MF = np.full((3, 3), 0.5)
        if _opt(spec, "tune_mf"):
            MF = x[3 * ng + 9 * ipfc:].reshape(3, 3)
        assert lay.size == 3 * ng + 9 * ipfc + (9 if _opt(spec, "tune_mf") else 0)
        for _ in range(30):
            xs = rng.normal(size=cs.n_states) * 10.0 ** rng.uniform(-4, 0.5)
            pl = rng.normal(size=3) * 0.05
            y = np.zeros(R.N_Y)
            y[idx] = xs
            dy = np.zeros(R.N_Y)
            sig = np.zeros(len(ref_sig))
            R.ref_model.py_func(0.0, y, kind, G, ipfc, IP, _opt(spec, "N"), filtered, _opt(spec, "saturate"), MF, pl,
                                dy, sig)
            dx, sg = f(C[:, j], xs, pl)
            rel = 1e-12
            for i, name in enumerate(cs.state_names):
                assert close(dx[i], dy[idx[i]], rel), (case, j, name, dx[i], dy[idx[i]])
            names = [s for s in ref_sig if s in cs.signal_names]
            assert len(names) == (21 if ipfc else 18)
            for name in names:
                assert close(sg[name], sig[ref_sig.index(name)], rel), (case, j, name)
            if kind == R.K_FPID:
                e1 = np.abs(G[:, 0] * sig[9:12])
                sat[0] += int(np.sum(e1 > 1.0))
                sat[1] += int(np.sum(e1 < 1.0))
    if kind == R.K_FPID:
        # e1 = K1 ACE both inside [-1, 1] and beyond it (saturated, or outside the universe)
        assert min(sat) >= 20, sat


# ----------------------------------------------------------------------------- compiler checks
def _controller(body):
    from agclab.components.base import Controller, Param, ParamKind, State

    ns = {"k": Param(1.0, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0)), "m": Param(0.5),
          "states": (State("s"),),
          "equations": lambda self, p, x, u, dx, y: (setattr(dx, "s", u.ace), setattr(y, "uc", -p.k * x.s))}
    ns.update(body)
    return type("Probe", (Controller,), ns)


def test_compiler_checks_of_a_users_controller():
    from agclab.components.base import ParamKind, with_param_kind

    sys_ = ag.load_builtin("seed-paper")
    ok = compile_system(sys_, _controller({}), facts=False)
    assert ok.layout.names == ("area1.k", "area2.k", "area3.k")
    assert "area1.m" not in ok.coef_names and "area1.k" in ok.coef_names
    # an option made tunable by parameters() without bounds
    bad = _controller({"parameters": lambda self: with_param_kind(type(self)._params, ("m",), ParamKind.TUNABLE)})
    with pytest.raises(ConfigError, match=r"^area1: tunable parameter m of .*Probe has no default bounds$"):
        compile_system(sys_, bad, facts=False)
    clash = _controller({"derived": lambda self, p: {"k": 2.0 * p.k}})
    with pytest.raises(ConfigError, match=r"^area1: derived coefficient 'k' of .*Probe has the name of a "
                                          r"parameter; rename it$"):
        compile_system(sys_, clash, facts=False)
    by_item = compile_system(sys_, _controller({"derived": lambda self, p: {"q": p["k"] * p["m"]}}), facts=False)
    assert np.array_equal(by_item.coefficients(np.array([0.2, 0.4, 0.6]))[by_item.coef_names.index("area2.q")], [0.2])
    unknown = _controller({"derived": lambda self, p: {"q": p.nope}})
    with pytest.raises(ConfigError, match=r"^no parameter 'nope'; have k, m$"):
        compile_system(sys_, unknown, facts=False)
    # a derived coefficient of a tunable parameter is a row per candidate; of a fixed one, a literal
    both = compile_system(sys_, _controller({"derived": lambda self, p: {"q": 2.0 * p.k, "r": 3.0 * p.m}}), facts=False)
    assert "area2.q" in both.coef_names and "area2.r" not in both.coef_names
    X = np.array([[0.1, 0.2, 0.3], [1.0, 1.5, 2.0]])
    c = both.coefficients(X)
    assert np.array_equal(c[both.coef_names.index("area3.q")], [0.6, 4.0])
    blk = [b for b in both.blocks if b.prefix == "area1" and b.role.value == "controller"][0]
    assert blk.derived["r"] == ("const", 1.5) and blk.params["m"] == ("const", 0.5)
    assert blk.sources == {"k": ("decision", 0)}


def test_a_users_controller_reads_df_and_ptie_and_a_users_unit_is_tuned():
    """The inputs a controller gets besides ACE (``u.df``, ``u.Ptie``, unit weight), and a
    unit's own tunable parameter in the decision vector (after its area's controller gains,
    before the next area's)."""
    from agclab.components.base import GeneratingUnit, Param, ParamKind, State

    ctrl = _controller({"equations": lambda self, p, x, u, dx, y: (
        setattr(dx, "s", u.ace), setattr(y, "uc", -(p.k * u.df + p.m * u.Ptie + 0.1 * u.dace)))})
    unit = type("Tuned", (GeneratingUnit,), {
        "g": Param(0.7, kind=ParamKind.TUNABLE, bounds=(0.0, 1.0)),
        "Ta": Param(0.4, kind=ParamKind.PLANT, low=0.0, low_open=True),
        "states": (State("a"),), "rate_limited": "a",
        "equations": lambda self, p, x, u, dx, y: (setattr(dx, "a", (p.g * u.u - u.df / 2.0 - x.a) / p.Ta),
                                                    setattr(y, "Pm", x.a))})
    from agclab.model import Area, FactsDevice, System, TieLine, Unit

    s = System("u", (Area("a1", units=(Unit(kind=unit),)), Area("a2", units=(Unit(kind=unit),))), (TieLine(0, 1),),
               (FactsDevice("ipfc1"),))
    cs = compile_system(s, ctrl)
    assert cs.layout.names == ("area1.k", "area1.unit1.g", "area2.k", "area2.unit1.g", "ipfc1.T", "ipfc1.ka",
                               "ipfc1.kb")
    assert list(cs.layout.default) == [1.0, 0.7, 1.0, 0.7, 0.5, 1.0, 1.0]
    f = rhs_of(cs)
    rng = np.random.default_rng(3)
    X = rng.uniform(cs.layout.lower, cs.layout.upper)
    c = cs.coefficients(X)[:, 0]
    for _ in range(10):
        xs = rng.normal(size=cs.n_states) * 1e-2
        dx, sg = f(c, xs, [0.01, -0.02])
        for i in (1, 2):
            k, g = X[cs.layout.names.index(f"area{i}.k")], X[cs.layout.names.index(f"area{i}.unit1.g")]
            uc = -(k * sg[f"df{i}"] + 0.5 * sg[f"Ptie{i}"] + 0.1 * sg[f"dace{i}"])
            assert close(sg[f"uc{i}"], uc, 1e-12) and sg[f"u{i}"] == sg[f"uc{i}"]
            a = xs[cs.state_names.index(f"area{i}.unit1.a")]
            ref = (g * sg[f"u{i}"] - sg[f"df{i}"] / 2.0 - a) / 0.4
            assert close(dx[cs.state_names.index(f"area{i}.unit1.a")], ref, 1e-12)
