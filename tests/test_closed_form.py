"""Closed-form properties of the loop (spec sections 1, 4 and 8).

What is compared, and why the tolerances are what they are:

* **No-control steady state** of the seed study: with u = 0 the steady state is
  df_i = -(sum PL)/(sum beta) = -0.31/1.275 Hz in every area, ACE_i = -PL_i (because
  B = beta), Ptie_i = -beta df - PL_i and, with the loop flow P12 + P23 - P13 = 0, the
  line flows P12 = (Ptie1 - Ptie2)/3, P23 = Ptie2 + P12, P13 = P12 + P23.  The simulation
  runs 300 s: the transient is below 1e-11 after 200 s (measured), so the values are
  compared to 1e-9 absolute.
* **Conserved loop flow**: d/dt (P12 + P23 - P13) = 2 pi T ((df1 - df2) + (df2 - df3) -
  (df1 - df3)) = 0 for the synchronizing components, under any controller, IPFC and load,
  so it stays at its initial 0 up to rounding (1e-12; RK4 is linear in the states, so the
  combination is propagated exactly up to floating-point error).  With equal areas the
  net flows also cancel: Ptie1 + Ptie2 + Ptie3 = 0 (1e-12).
* **The paper's gains** (Table 6 FPID + Table 7 IPFC) give a stable loop on every load
  scenario of spec section 7, with the step-load ITAE of the exact solution (0.67027985,
  solve_ivp of the independent equations in test_reference_solve_ivp.py; agclab is 1.4e-6
  relative from it, checked to 1e-5): 2.63 times the paper's 0.2545, the same order (spec
  section 8: "not the same value"); and the integral action brings df_i and ACE_i back to
  0 (below 7.9e-7 after 50 s, measured; checked to 4e-6).
* **Unequal areas** (different R, Kp, Tp, B, Pr, several units per area, a one-area and a
  two-area system): without control df = -sum_i Pr_i PL_i / sum_i Pr_i beta_i (MW balance
  with the tie-line flows in each area's own per-unit base, a_ij = -Pr_i/Pr_j), each
  unit's Pm = -df/R_unit, ACE_i = (B_i - beta_i) df - PL_i; with integral control df, the
  net tie flows and ACE go to 0 and every area carries its own load (Pm_i = PL_i), each
  unit its participation share.  1e-9 absolute after 300 s (the transient is below 1e-11
  after 200 s in both cases, measured).
"""

from __future__ import annotations

import numpy as np
import pytest

import agclab as ag
from agclab import NonReheat, Reheat
from agclab.builtin import paper_reported
from agclab.model import Area, System, TieLine, Unit

PL = np.array([0.1, 0.01, 0.2])
BETA = 1.0 / 2.4 + 1.0 / 120.0        # 0.425


def _final(tr, name):
    return tr.signal(name, 0)[-1]


@pytest.fixture(scope="module")
def nocontrol_300s():
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.NoControl, facts=False)
    return ag.simulate_trajectories(cs, np.zeros((1, 0)), ag.paper_load(ag.LoadKind.STEP),
                                    horizon=300.0, stride=100)


def test_no_control_steady_state(nocontrol_300s):
    tr = nocontrol_300s
    # the built-in system carries the spec's beta = 1/R + 1/Kp = 0.425 and B = beta in every
    # area (so ACE_i = -PL_i below); df_ss is the spec's -0.31/1.275 = -0.2431 Hz
    for area in ag.load_builtin("seed-paper").areas:
        assert area.beta == pytest.approx(BETA, rel=1e-15) and area.B == 0.425
    df_ss = -PL.sum() / (3 * BETA)
    for i in range(3):
        assert _final(tr, f"df{i + 1}") == pytest.approx(df_ss, abs=1e-9)
        assert _final(tr, f"ace{i + 1}") == pytest.approx(-PL[i], abs=1e-9)
    ptie = -BETA * df_ss - PL
    for i in range(3):
        assert _final(tr, f"Ptie{i + 1}") == pytest.approx(ptie[i], abs=1e-9)
    p12 = (ptie[0] - ptie[1]) / 3.0
    p23 = ptie[1] + p12
    p13 = p12 + p23
    assert _final(tr, "P12") == pytest.approx(p12, abs=1e-9)
    assert _final(tr, "P23") == pytest.approx(p23, abs=1e-9)
    assert _final(tr, "P13") == pytest.approx(p13, abs=1e-9)
    # each unit's mechanical power is its droop response, -df/R
    for i in range(3):
        assert _final(tr, f"Pm{i + 1}.1") == pytest.approx(-df_ss / 2.4, abs=1e-9)


def test_no_control_itae_definition():
    """The 'without controller' ITAE (spec section 8: about 396 at T = 50 s with sum|ACE|)."""
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.NoControl, facts=False)
    r = ag.simulate_population(cs, np.zeros((1, 0)), ag.paper_load(ag.LoadKind.STEP))
    assert r.stable[0]
    # 395.935 measured; the spec's 396 is rounded to 3 figures (half a unit: 1.3e-3 relative)
    assert r.objectives[0, 0] == pytest.approx(396.0, rel=1.3e-3)


def _loop_and_net(tr, ipfc: bool):
    s = lambda n: tr.signal(n, 0)  # noqa: E731
    p12, p23, p13 = s("P12"), s("P23"), s("P13")
    if ipfc:  # remove the IPFC outputs: 1 -> 2, 2 -> 3 and 3 -> 1 (= -P13)
        p12 = p12 - s("ipfc1")
        p23 = p23 - s("ipfc2")
        p13 = p13 + s("ipfc3")
    return p12 + p23 - p13, s("Ptie1") + s("Ptie2") + s("Ptie3")


LOOP_CASES = [
    ("none", False, "step"), ("i", True, "random"), ("pi", False, "case2"),
    ("pid", True, "case3"), ("fpid", True, "random"), ("fpid", False, "case1"),
]


@pytest.mark.parametrize("kind,ipfc,load", LOOP_CASES)
def test_conserved_loop_flow_and_net_tie_flow(kind, ipfc, load):
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.controller_class(kind), facts=ipfc)
    rng = np.random.default_rng(4)
    x = cs.layout.lower + (cs.layout.upper - cs.layout.lower) * rng.uniform(0.2, 0.8, cs.layout.size)
    tr = ag.simulate_trajectories(cs, x, ag.paper_load(ag.LoadKind(load), seed=3))
    finite = np.isfinite(tr.signal("df1", 0))
    assert finite.sum() > 100
    loop, net = _loop_and_net(tr, ipfc)
    scale = max(1.0, float(np.nanmax(np.abs(tr.signal("P12", 0)))))
    assert np.nanmax(np.abs(loop)) <= 1e-12 * scale
    assert np.nanmax(np.abs(net)) <= 1e-12 * scale


def _paper_fpid_ipfc():
    g = paper_reported()["gains"]
    return np.array([v for t in ("table6_fpid", "table7_ipfc_with_fpid")
                     for a in ("area1", "area2", "area3") for v in g[t][a]])


def test_paper_gains_are_stable_on_every_scenario():
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.FPID, facts=True)
    x = _paper_fpid_ipfc()
    assert cs.layout.names[:4] == ("area1.K1", "area1.K2", "area1.K3", "area1.K4")
    assert cs.layout.names[12:15] == ("ipfc1.T", "ipfc1.ka", "ipfc1.kb")
    for kind in ag.PAPER_SCENARIOS:     # the regulation hour is not the paper's (test_regulation)
        for seed in (0, 1):
            r = ag.simulate_population(cs, x, ag.paper_load(kind, seed=seed))
            assert r.stable[0] and np.all(np.isfinite(r.objectives[0])), (kind, seed)
    step = ag.simulate_population(cs, x, ag.paper_load(ag.LoadKind.STEP))
    itae = step.objectives[0, 0]
    # the value of the exact solution: solve_ivp (DOP853, rtol 1e-10) of the independent
    # equations of test_reference_solve_ivp.py gives 0.67027985; agclab at dt = 0.01 is
    # 1.4e-6 relative from it (measured), so 1e-5 (7x).  That is 2.63 times the paper's
    # 0.2545: "the same order, not the same value" (spec section 8)
    assert itae == pytest.approx(0.67027985, rel=1e-5)
    tr = ag.simulate_trajectories(cs, x, ag.paper_load(ag.LoadKind.STEP))
    # the integral action brings df_i and ACE_i back to 0: at 50 s |df_i| <= 7.9e-7 and
    # |ACE_i| <= 5.4e-7 (measured), so 4e-6 (5x; a controller without integral action
    # leaves df at -0.24 Hz)
    for i in range(1, 4):
        assert abs(_final(tr, f"df{i}")) < 4e-6
        assert abs(_final(tr, f"ace{i}")) < 4e-6


# ------------------------------------------------------------------ unequal areas
def _unequal_system():
    reheat = Unit(Reheat, {"Tg": 0.1, "Tt": 0.35, "Kr": 0.4, "Tr": 8.0, "R": 2.0})
    a1 = Area("north", Kp=100.0, Tp=18.0, B=0.3, Pr=1500.0, units=(reheat,))
    a2 = Area("south", Kp=80.0, Tp=25.0, B=0.6, Pr=3000.0, units=(
        Unit(Reheat, {"R": 3.0}, participation=0.6),
        Unit(NonReheat, {"R": 2.5, "Tg": 0.07}, participation=0.4)))
    a3 = Area("west", Kp=120.0, Tp=20.0, B=0.425, Pr=1000.0,
              units=(Unit(NonReheat, {"R": 2.4}),))
    return System("unequal", (a1, a2, a3), (TieLine(0, 1, 0.07), TieLine(1, 2, 0.1)))


def _expected_df(sysm, pl):
    pr = np.array([a.Pr for a in sysm.areas])
    beta = np.array([a.beta for a in sysm.areas])
    return -np.sum(pr * pl) / np.sum(pr * beta), beta


def test_unequal_areas_no_control_steady_state():
    sysm = _unequal_system()
    pl = np.array([0.05, 0.02, 0.08])
    cs = ag.compile_system(sysm, ag.NoControl, facts=False)
    tr = ag.simulate_trajectories(cs, np.zeros((1, 0)), ag.step_load(pl, onsets=[0.0, 2.0, 5.0]),
                                  horizon=300.0, stride=100)
    df, beta = _expected_df(sysm, pl)
    assert beta[1] == pytest.approx(1 / 3.0 + 1 / 2.5 + 1 / 80.0)
    for i, area in enumerate(sysm.areas):
        assert _final(tr, f"df{i + 1}") == pytest.approx(df, abs=1e-9)
        ptie = -beta[i] * df - pl[i]
        assert _final(tr, f"Ptie{i + 1}") == pytest.approx(ptie, abs=1e-9)
        assert _final(tr, f"ace{i + 1}") == pytest.approx((area.B - beta[i]) * df - pl[i], abs=1e-9)
        for k, unit in enumerate(area.units):
            assert _final(tr, f"Pm{i + 1}.{k + 1}") == pytest.approx(-df / unit.params["R"], abs=1e-9)
    # MW balance of the tie flows (a_ij = -Pr_i/Pr_j)
    pr = np.array([a.Pr for a in sysm.areas])
    assert sum(pr[i] * _final(tr, f"Ptie{i + 1}") for i in range(3)) == pytest.approx(0.0, abs=1e-9)


def test_unequal_areas_integral_control_returns_to_schedule():
    sysm = _unequal_system()
    pl = np.array([0.05, 0.02, 0.08])
    cs = ag.compile_system(sysm, ag.I, facts=False)
    tr = ag.simulate_trajectories(cs, np.array([[0.2, 0.2, 0.2]]), ag.step_load(pl),
                                  horizon=300.0, stride=100)
    assert tr.stable[0]
    for i, area in enumerate(sysm.areas):
        assert abs(_final(tr, f"df{i + 1}")) < 1e-9
        assert abs(_final(tr, f"ace{i + 1}")) < 1e-9
        assert abs(_final(tr, f"Ptie{i + 1}")) < 1e-9
        pm = sum(_final(tr, f"Pm{i + 1}.{k + 1}") for k in range(len(area.units)))
        assert pm == pytest.approx(pl[i], abs=1e-9)
        for k, unit in enumerate(area.units):   # units share the AGC signal by participation
            assert _final(tr, f"Pm{i + 1}.{k + 1}") == pytest.approx(unit.participation * pl[i], abs=1e-9)


def test_single_area_and_two_area_systems():
    one = System("one", (Area("a", units=(Unit(Reheat),)),))
    cs = ag.compile_system(one, ag.NoControl, facts=False)
    tr = ag.simulate_trajectories(cs, np.zeros((1, 0)), ag.step_load([0.1]), horizon=300.0, stride=100)
    assert _final(tr, "df1") == pytest.approx(-0.1 / BETA, abs=1e-9)
    two = System("two", (Area("a", Pr=1000.0), Area("b", Pr=4000.0, B=0.5)), (TieLine(0, 1),))
    cs = ag.compile_system(two, ag.NoControl, facts=False)
    pl = np.array([0.0, 0.1])
    tr = ag.simulate_trajectories(cs, np.zeros((1, 0)), ag.step_load(pl), horizon=300.0, stride=100)
    df, beta = _expected_df(two, pl)
    assert _final(tr, "df1") == pytest.approx(df, abs=1e-9)
    assert _final(tr, "df2") == pytest.approx(df, abs=1e-9)
    # the line carries area 1's surplus, in area 1's base: P12 = Ptie1 = -beta df
    assert _final(tr, "P12") == pytest.approx(-beta[0] * df, abs=1e-9)
    assert _final(tr, "Ptie2") == pytest.approx(-1000.0 / 4000.0 * _final(tr, "P12"), abs=1e-9)
