"""Energy storage in an area (BESS, SMES, RFB, CES; issue 10 item 4).

What is checked:

* **against python-control** (the linear blocks): the two-area non-reheat benchmark with a
  PI controller per area and four storage devices, two per area (area 1: BESS and SMES on
  df; area 2: RFB on df and CES on ACE), is assembled here from transfer functions with
  ``control.interconnect`` (governor 1/(1 + s Tg), turbine 1/(1 + s Tt), power system
  Kp/(1 + s Tp), tie-line 2 pi T12 / s, PI, each device -K/(1 + s T)), and its exact step
  response (``forced_response``: the matrix exponential) is compared with agclab's
  trajectories at dt = 0.01 s (classical RK4), each signal relative to its peak: measured
  at most 6.3e-6 (the SMES's power: its 0.03 s lag is the fastest mode, rate h = 0.33),
  4.6e-7 for every other signal; the bound is 2e-5 (3x).  That the difference is RK4's
  own error is checked by its order: with two steps per dt it falls 16-18x (measured;
  the bound asks > 12x).  agclab's state matrix has the reference's eigenvalues to 1e-13
  relative (measured 2.1e-14: the same linear system, assembled another way; 5x).
* **against solve_ivp** (the power limit, a nonlinearity): the seed plant (three reheat
  areas, IPFCs) with PI control and an RFB in every area limited to 0.02 pu, written
  again here (numba), integrated (a) by the same classical RK4 at dt = 0.01: agclab's
  seven objectives to 5e-14 relative (measured 9.0e-15: only rounding differs; 5x) and
  (b) by DOP853 at rtol 1e-10 with steps <= 0.01 s: the six integral objectives to 5e-6
  relative (measured 1.7e-6, the ITSE: RK4 is second order across the limit's kinks, as
  across |ACE|'s, README "Accuracy"; the reference itself moves by 3e-10 at rtol 1e-11
  and steps <= 0.005 s; 3x); all three devices reach their limit, and no recorded power
  exceeds it.
* the TOML schema (defaults, names ``rfb1``, ``bess1`` counted per kind, several devices
  per area, ``input = "ace"``, ``Pmax``) and its errors; the decision vector (gains, FACTS
  devices, storage, shapes); ``--storage KIND|none``, ``--storage-input`` and
  ``--storage-pmax`` on the command line (the same objectives as the devices built in
  Python, to 1e-12: the JSON's decimal round trip); a short tune run for every kind tunes
  ``<device>.K`` and ``<device>.T`` within their bounds.
"""

from __future__ import annotations

import json
import math

import control as ct
import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp

import agclab as ag
from agclab.cli import main
from agclab.config import system_from_dict
from agclab.errors import ConfigError

KINDS = ("bess", "smes", "rfb", "ces")

# ----------------------------------------------------------------------------- python-control
TG, TT, R, KP, TP, B = 0.08, 0.3, 2.4, 120.0, 20.0, 0.425
W12 = 0.545                                   # 2 pi T12 of the benchmark
PI_GAINS = (0.3, 0.4, 0.25, 0.35)             # area1 KP, KI, area2 KP, KI
#: (name, kind, area, input, K, T)
DEVICES = (("bess1", "bess", 0, "df", 0.2, 0.1), ("smes1", "smes", 0, "df", 0.15, 0.03),
           ("rfb1", "rfb", 1, "df", 0.25, 0.08), ("ces1", "ces", 1, "ace", 0.3, 0.05))


def _two_area_with_storage():
    data = {"name": "two-storage", "step_load": [0.1, 0.0],
            "areas": [{"name": f"area{i}", "Kp": KP, "Tp": TP, "B": B, "Pr": 2000.0, "unit": "nonreheat",
                       "Tg": TG, "Tt": TT, "R": R} for i in (1, 2)],
            "lines": [{"from": "area1", "to": "area2", "T": W12 / (2 * math.pi)}],
            "storage": [{"kind": k, "area": a + 1, "input": inp, "K": K, "T": T}
                        for _, k, a, inp, K, T in DEVICES]}
    return system_from_dict(data)


def reference_ss():
    """The closed loop from transfer functions (python-control's interconnect)."""
    s = ct.tf("s")
    blocks = []
    for i in (1, 2):
        kp, ki = PI_GAINS[2 * (i - 1)], PI_GAINS[2 * (i - 1) + 1]
        blocks += [
            ct.tf(-(kp + ki / s), inputs=f"ace{i}", outputs=f"u{i}", name=f"pi{i}"),
            ct.summing_junction([f"u{i}", f"-fd{i}"], f"gin{i}", name=f"gsum{i}"),
            ct.tf([1 / R], [1], inputs=f"df{i}", outputs=f"fd{i}", name=f"droop{i}"),
            ct.tf(1 / (1 + s * TG), inputs=f"gin{i}", outputs=f"xg{i}", name=f"gov{i}"),
            ct.tf(1 / (1 + s * TT), inputs=f"xg{i}", outputs=f"Pm{i}", name=f"turb{i}"),
            ct.tf(KP / (1 + s * TP), inputs=f"bal{i}", outputs=f"df{i}", name=f"ps{i}"),
            ct.tf([B], [1], inputs=f"df{i}", outputs=f"bdf{i}", name=f"bias{i}"),
            ct.summing_junction([f"bdf{i}", f"Ptie{i}"], f"ace{i}", name=f"acesum{i}"),
        ]
        st = [d for d in DEVICES if d[2] == i - 1]
        for name, _, _, inp, K, T in st:
            sig = f"df{i}" if inp == "df" else f"ace{i}"
            blocks.append(ct.tf(-K / (1 + s * T), inputs=sig, outputs=name, name=f"dev_{name}"))
        blocks.append(ct.summing_junction([f"Pm{i}"] + [d[0] for d in st] + [f"-PL{i}", f"-Ptie{i}"],
                                          f"bal{i}", name=f"balsum{i}"))
    blocks += [
        ct.summing_junction(["df1", "-df2"], "ddf", name="dfdiff"),
        ct.tf(W12 / s, inputs="ddf", outputs="P12", name="tie"),
        ct.tf([1], [1], inputs="P12", outputs="Ptie1", name="tie1"),
        ct.tf([-1], [1], inputs="P12", outputs="Ptie2", name="tie2"),
    ]
    outs = ["df1", "df2", "P12", "ace1", "ace2"] + [d[0] for d in DEVICES]
    return ct.interconnect(blocks, inplist=["PL1", "PL2"], outlist=outs, inputs=["PL1", "PL2"],
                           outputs=outs), outs


@pytest.fixture(scope="module")
def two_storage():
    system = _two_area_with_storage()
    cs = ag.compile_system(system, ag.PI, facts=False)
    x = cs.layout.vector({"area1.KP": PI_GAINS[0], "area1.KI": PI_GAINS[1], "area2.KP": PI_GAINS[2],
                          "area2.KI": PI_GAINS[3], **{f"{d[0]}.K": d[4] for d in DEVICES},
                          **{f"{d[0]}.T": d[5] for d in DEVICES}})
    return cs, x


def test_the_linear_loop_matches_python_control(two_storage):
    cs, x = two_storage
    assert cs.layout.names == ("area1.KP", "area1.KI", "area2.KP", "area2.KI", "bess1.K", "bess1.T",
                               "smes1.K", "smes1.T", "rfb1.K", "rfb1.T", "ces1.K", "ces1.T")
    ref, outs = reference_ss()
    errs = {}
    for sub in (1, 2):
        tr = ag.simulate_trajectories(cs, x[None, :], ag.step_load([0.1, 0.0]), horizon=30.0, substeps=sub)
        U = np.vstack([np.full(tr.t.size, 0.1), np.zeros(tr.t.size)])
        resp = ct.forced_response(ref, T=tr.t, U=U)
        errs[sub] = {n: float(np.max(np.abs(tr.signal(n) - resp.outputs[k])) / np.max(np.abs(resp.outputs[k])))
                     for k, n in enumerate(outs)}
    for n in outs:
        assert errs[1][n] < 2e-5, f"{n}: normwise error {errs[1][n]:.3g}"
        # RK4's own error: halving the step divides it by ~16 (fourth order)
        assert errs[1][n] / errs[2][n] > 12.0, f"{n}: {errs[1][n]:.3g} -> {errs[2][n]:.3g}"
    # the state matrix: the same eigenvalues (agclab's own linearisation of its equations)
    from agclab.linear import state_matrix

    ev = np.sort_complex(np.linalg.eigvals(state_matrix(cs, x)))
    ev_ref = np.sort_complex(np.linalg.eigvals(ct.ss(ref).A))
    assert ev.shape == ev_ref.shape
    assert np.max(np.abs(ev - ev_ref) / np.abs(ev_ref)) < 1e-13


def test_storage_injects_positive_power_when_the_frequency_falls(two_storage):
    """Sign convention: a load step (df < 0) makes every df-driven device discharge (P > 0)."""
    cs, x = two_storage
    tr = ag.simulate_trajectories(cs, x[None, :], ag.step_load([0.1, 0.0]), horizon=2.0)
    k = 20  # 0.2 s: frequency falling in both areas
    assert tr.signal("df1")[k] < 0 and tr.signal("df2")[k] < 0
    for name in ("bess1", "smes1", "rfb1"):
        assert tr.signal(name)[k] > 0, name


# ----------------------------------------------------------------------------- solve_ivp
SEED_TG, SEED_TT, KR, TR_ = 0.08, 0.3, 0.5, 10.0
W_SYNC = 2.0 * math.pi * 0.0866
STEP = np.array([0.1, 0.01, 0.2])
PMAX = 0.02
#: PI per area, IPFC per area (T, ka, kb), RFB per area (K, T)
G3 = np.array([0.35, 0.5, 0.3, 0.45, 0.4, 0.55])
IP3 = np.array([[0.02856, 0.09608, 1.885], [0.1401, 1.742, 0.1071], [1.983, 0.04792, 0.9286]])
ST3 = np.array([[0.4, 0.1], [0.3, 0.06], [0.5, 0.2]])
N_Y = 3 * 6 + 3 + 3 + 6


@njit(cache=True)
def seed_rfb_model(t, y, G, IP, ST, PL, pmax, dy):
    """State: df(3) xg(3) Pt(3) z(3) P12 P23 P13, ipfc x(3), int(3), rfb x(3) | 6 objectives."""
    df = y[0:3]
    Ps = y[12:15]
    xd = y[15:18]
    dPs = np.array([W_SYNC * (df[0] - df[1]), W_SYNC * (df[1] - df[2]), W_SYNC * (df[0] - df[2])])
    psync = np.array([Ps[0], Ps[1], -Ps[2]])
    dxd = np.empty(3)
    for k in range(3):
        dxd[k] = (-xd[k] + IP[k, 1] * df[k] + IP[k, 2] * psync[k]) / IP[k, 0]
    P12, P23, P13 = Ps[0] + xd[0], Ps[1] + xd[1], Ps[2] - xd[2]
    Ptie = np.array([P12 + P13, -P12 + P23, -P13 - P23])
    ace = np.empty(3)
    u = np.empty(3)
    for i in range(3):
        Pm = KR * y[6 + i] + (1.0 - KR) * y[9 + i]
        prfb = min(max(y[21 + i], -pmax), pmax)
        dy[i] = (KP * (Pm + prfb - PL[i] - Ptie[i]) - df[i]) / TP
        ace[i] = B * df[i] + Ptie[i]
        u[i] = -(G[2 * i] * ace[i] + G[2 * i + 1] * y[18 + i])
        dy[18 + i] = ace[i]
        dy[21 + i] = (-y[21 + i] - ST[i, 0] * df[i]) / ST[i, 1]
    for i in range(3):
        dy[3 + i] = (u[i] - df[i] / R - y[3 + i]) / SEED_TG
        dy[6 + i] = (y[3 + i] - y[6 + i]) / SEED_TT
        dy[9 + i] = (y[6 + i] - y[9 + i]) / TR_
        dy[12 + i] = dPs[i]
        dy[15 + i] = dxd[i]
    sa = abs(ace[0]) + abs(ace[1]) + abs(ace[2])
    sq = ace[0] ** 2 + ace[1] ** 2 + ace[2] ** 2
    ft = abs(df[0]) + abs(df[1]) + abs(df[2]) + abs(P12) + abs(P23) + abs(P13)
    dy[24] = t * sa
    dy[25] = sa
    dy[26] = t * sq
    dy[27] = sq
    dy[28] = t * ft
    dy[29] = (u[0] - PL[0]) ** 2 + (u[1] - PL[1]) ** 2 + (u[2] - PL[2]) ** 2  # effort beyond u_ss = PL


N_SEED = 30


@njit(cache=True)
def _rk4_seed(G, IP, ST, PL, pmax, h, n):
    y = np.zeros(N_SEED)
    k1, k2, k3, k4 = np.empty(N_SEED), np.empty(N_SEED), np.empty(N_SEED), np.empty(N_SEED)
    mdf = 0.0
    for s in range(n):
        t = s * h
        seed_rfb_model(t, y, G, IP, ST, PL, pmax, k1)
        seed_rfb_model(t + 0.5 * h, y + 0.5 * h * k1, G, IP, ST, PL, pmax, k2)
        seed_rfb_model(t + 0.5 * h, y + 0.5 * h * k2, G, IP, ST, PL, pmax, k3)
        seed_rfb_model(t + h, y + h * k3, G, IP, ST, PL, pmax, k4)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        mdf = max(mdf, abs(y[0]), abs(y[1]), abs(y[2]))
    out = np.empty(7)
    out[:6] = y[24:]
    out[6] = mdf
    return out


@pytest.fixture(scope="module")
def seed_rfb():
    system = ag.model.storage_in_every_area(ag.load_builtin("seed-paper"), ag.RFB,
                                            Pmax=PMAX)
    cs = ag.compile_system(system, ag.PI, facts=True)
    x = np.concatenate([G3, IP3.reshape(-1), ST3.reshape(-1)])
    assert cs.layout.names[-6:] == ("rfb1.K", "rfb1.T", "rfb2.K", "rfb2.T", "rfb3.K", "rfb3.T")
    return cs, x


def test_limited_rfb_loop_against_the_independent_model(seed_rfb):
    cs, x = seed_rfb
    load = ag.step_load(STEP)
    J = ag.simulate_population(cs, x, load).objectives[0]
    rk = _rk4_seed(G3, IP3, ST3, STEP, PMAX, 0.01, 5000)
    np.testing.assert_allclose(J, rk, rtol=5e-14)

    def f(t, y):
        d = np.empty(N_SEED)
        seed_rfb_model(t, y, G3, IP3, ST3, STEP, PMAX, d)
        return d

    sol = solve_ivp(f, (0.0, 50.0), np.zeros(N_SEED), method="DOP853", rtol=1e-10, atol=1e-12,
                    max_step=0.01)
    assert sol.status == 0
    np.testing.assert_allclose(J[:6], sol.y[24:, -1], rtol=5e-6)
    # the limit binds (the test exercises the clip) and is never exceeded
    tr = ag.simulate_trajectories(cs, x[None, :], load)
    for i in (1, 2, 3):
        assert np.max(np.abs(tr.signal(f"rfb{i}"))) == PMAX


# ----------------------------------------------------------------------------- schema
BASE = {"areas": [{"name": "north"}, {"name": "south"}], "lines": [{"from": "north", "to": "south"}]}


def _sys(storage, **extra):
    return system_from_dict({**BASE, "storage": storage, **extra})


def test_toml_names_defaults_and_several_devices_per_area():
    s = _sys([{"kind": "rfb", "area": "north"}, {"kind": "smes", "area": "north", "input": "ace"},
              {"kind": "rfb", "area": 2, "Pmax": 0.05, "K": 0.5}, {"kind": "bess", "area": "south", "name": "b"}])
    assert [d.name for d in s.storage] == ["rfb1", "smes1", "rfb2", "b"]
    assert [d.area for d in s.storage] == [0, 0, 1, 1]
    comp = s.storage[1].component()
    assert comp.option_values()["input"].value == "ace"
    assert comp.values()["T"] == 0.03                     # the SMES's own default
    assert s.storage[2].component().values() == {"K": 0.5, "T": 0.1, "Pmax": 0.05}
    cs = ag.compile_system(s, ag.I, facts=False)
    assert cs.layout.names == ("area1.KI", "area2.KI", "rfb1.K", "rfb1.T", "smes1.K", "smes1.T",
                               "rfb2.K", "rfb2.T", "b.K", "b.T")
    assert cs.signal_names[-4:] == ("rfb1", "smes1", "rfb2", "b")
    for n, cls in zip(("rfb1.K", "rfb1.T"), ("K", "T")):
        j = cs.layout.index(n)
        assert (cs.layout.lower[j], cs.layout.upper[j]) == ag.components.resolve(
            ag.components.Role.STORAGE, "rfb").declared_parameters()[cls].bounds
    off = ag.compile_system(s, ag.I, facts=False, storage=False)
    assert off.layout.names == ("area1.KI", "area2.KI") and not off.storage
    one = ag.compile_system(s, ag.I, facts=False, storage=["smes1"])
    assert one.layout.names[2:] == ("smes1.K", "smes1.T")


def test_storage_comes_after_facts_and_before_shapes():
    cs = ag.compile_system(ag.model.storage_in_every_area(ag.load_builtin("seed-paper"), "ces"),
                           ag.ControllerSpec(ag.FPID, tune_mf=True), facts=True)
    names = cs.layout.names
    assert names[12:21] == ("ipfc1.T", "ipfc1.ka", "ipfc1.kb", "ipfc2.T", "ipfc2.ka", "ipfc2.kb",
                            "ipfc3.T", "ipfc3.ka", "ipfc3.kb")
    assert names[21:27] == ("ces1.K", "ces1.T", "ces2.K", "ces2.T", "ces3.K", "ces3.T")
    assert names[27:] == ("area1.a_e1", "area1.a_e2", "area1.a_y", "area2.a_e1", "area2.a_e2", "area2.a_y",
                          "area3.a_e1", "area3.a_e2", "area3.a_y")


@pytest.mark.parametrize("storage, message", [
    ([{"kind": "flywheel", "area": 1}], "storage[1].kind: unknown storage 'flywheel'; allowed: bess, smes, rfb, ces, "
                                        "or a class of your own as path/to/file.py:ClassName or package.module:ClassName"),
    ([{"kind": "rfb"}], "storage[1] (rfb1): missing key 'area' (the area's name or number; areas: north, south)"),
    ([{"kind": "rfb", "area": "west"}],
     "storage[1] (rfb1).area: names area 'west', which does not exist; areas: north, south"),
    ([{"kind": "rfb", "area": 1, "T": 0.0}], "storage[1] (rfb1).T: must be > 0, got 0.0"),
    ([{"kind": "rfb", "area": 1, "K": -1.0}], "storage[1] (rfb1).K: must be >= 0, got -1.0"),
    ([{"kind": "rfb", "area": 1, "Pmax": -0.1}], "storage[1] (rfb1).Pmax: must be >= 0, got -0.1"),
    ([{"kind": "rfb", "area": 1, "input": "speed"}], "storage[1] (rfb1).input: unknown value 'speed'; allowed: 'df', 'ace'"),
    ([{"kind": "rfb", "area": 1, "Kx": 1.0}],
     "storage[1] (rfb1): unknown key 'Kx'; did you mean 'K'? allowed for kind 'rfb': K, Pmax, T, area, input, kind, name"),
    ([{"kind": "rfb", "area": 1}, {"kind": "bess", "area": 2, "name": "rfb1"}],
     "storage[2] (rfb1).name: duplicate device name 'rfb1' (FACTS devices, storage and sources share one name space)"),
    ([{"kind": "rfb", "area": 1, "name": "a.b"}], "storage[1].name: expected a non-empty name without dots, got 'a.b'"),
    ({"kind": "rfb"}, "storage: expected an array of [[storage]] tables"),
    ([{"kind": "rfb", "area": 3, "T": "x"}, {"kind": "ces", "area": 1, "input": "speed"}],
     "3 errors:\n  storage[1] (rfb1).area: area number 3 out of range 1..2\n  storage[1] (rfb1).T: expected a number, "
     "got 'x'\n  storage[2] (ces1).input: unknown value 'speed'; allowed: 'df', 'ace'"),
])
def test_config_errors_name_the_field(storage, message):
    """Each entry named 1-based with its name, every error of the tables at once."""
    with pytest.raises(ConfigError) as e:
        _sys(storage)
    assert str(e.value) == message


def test_command_line_storage_switch(capsys):
    seed = ["--study", "seed-paper", "--controller", "pi", "--ipfc"]
    rc = main(["simulate", *seed, "--storage", "smes", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["storage"] == ["smes1", "smes2", "smes3"] and d["stable"]
    assert list(d["params"])[-6:] == ["smes1.K", "smes1.T", "smes2.K", "smes2.T", "smes3.K", "smes3.T"]
    rc = main(["simulate", "--study", "seed-paper-res", "--controller", "pi", "--ipfc", "--storage", "none",
               "--no-sources", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and "storage" not in d and "sources" not in d and "rfb1.K" not in d["params"]
    rc = main(["simulate", *seed, "--storage", "flywheel", "--json"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "--storage" in err and "bess, smes, rfb, ces" in err


def test_command_line_storage_input_and_limit(capsys):
    """``--storage-input`` and ``--storage-pmax`` set every device's input and limit: the
    command line's objectives are those of the same devices built in Python."""
    x = np.concatenate([G3, IP3.reshape(-1), ST3.reshape(-1)])   # a well-damped loop
    params = ["--params", ",".join(repr(float(v)) for v in x)]
    argv = ["simulate", "--study", "seed-paper", "--controller", "pi", "--ipfc", "--storage", "rfb", *params,
            "--storage-input", "ace", "--storage-pmax", "0.01", "--json"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    system = ag.model.storage_in_every_area(ag.load_builtin("seed-paper"), "rfb", input="ace", Pmax=0.01)
    assert [dv.component().option_values()["input"].value for dv in system.storage] == ["ace"] * 3
    cs = ag.compile_system(system, ag.PI, facts=True)
    res = ag.simulate_population(cs, x, ag.paper_load(ag.LoadKind.STEP))
    assert d["stable"] and d["objectives"]["itae"] == pytest.approx(float(res.objectives[0, 0]), rel=1e-12)
    assert main(argv[:-5] + ["--json"]) == 0  # df-driven, no limit: another loop
    other = json.loads(capsys.readouterr().out)["objectives"]["itae"]
    assert other != pytest.approx(d["objectives"]["itae"], rel=1e-6)
    # --storage-pmax 0 means "no limit" (issue 19, item 7): the same loop as a limit no device
    # reaches (1e9 pu), to rounding (another kernel: measured 4 ulp = 7.4e-16 relative on the
    # ITAE, <= 6.7e-16 on the others; bound 3x, 3e-15), while a limit that binds (1e-3 pu)
    # gives a worse loop (ITAE measured 1.0155x the unlimited one; asserted >= 1.01x)
    got = {}
    for pm in ("0", "1e9", "0.001"):
        assert main(argv[:-5] + ["--storage-pmax", pm, "--json"]) == 0
        got[pm] = json.loads(capsys.readouterr().out)
        assert got[pm]["stable"]
    for k, v in got["1e9"]["objectives"].items():
        assert got["0"]["objectives"][k] == pytest.approx(v, rel=3e-15, abs=0.0), k
    assert got["0.001"]["objectives"]["itae"] >= 1.01 * got["0"]["objectives"]["itae"]
    # on the study's own devices (seed-paper-res: RFBs limited to 0.05 pu)
    assert main(["simulate", "--study", "seed-paper-res", "--controller", "pi", "--ipfc", "--storage-pmax", "0",
                 "--json"]) == 0
    capsys.readouterr()
    for bad, text in ((["--storage-pmax", "-1"], "need a finite limit >= 0"),
                      (["--storage", "none", "--storage-input", "ace"], "no storage device in the loop"),
                      (["--storage", "rfb", "--storage-input", "speed"], "allowed: df")):
        rc = main(["simulate", "--study", "seed-paper", "--controller", "pi", "--ipfc",
                   *(["--storage", "rfb"] if bad[0] == "--storage-pmax" else []), *bad, "--json"])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and text in err, err
    rc = main(["simulate", "--study", "seed-paper", "--controller", "pi", "--ipfc", "--storage-input", "ace"])
    err = capsys.readouterr().err
    assert rc == 2 and "has no [[storage]]" in err, err


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_tunes_from_the_command_line(kind, tmp_path, capsys):
    out = tmp_path / kind
    rc = main(["tune", "--study", "two-area-nonreheat", "--controller", "pi", "--storage", kind,
               "--runs", "1", "--pop", "6", "--generations", "2", "--horizon", "10", "--workers", "1",
               "--out", str(out), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["problem"]["storage"] == [f"{kind}1", f"{kind}2"]
    best = json.loads((out / "best.json").read_text())
    cls = ag.components.resolve(ag.components.Role.STORAGE, kind)
    for i in (1, 2):
        for p in ("K", "T"):
            lo, hi = cls.declared_parameters()[p].bounds
            assert lo <= best[f"{kind}{i}.{p}"] <= hi
    assert math.isfinite(d["best"]["objective"])
