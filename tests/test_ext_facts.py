"""FACTS devices (IPFC, TCSC, SSSC, TCPS, UPFC) against solve_ivp; the two-area comparison study."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import agclab as ag
from agclab.components.registry import spec_of

KI = (0.3, 0.3)
LOAD = (0.1, 0.0)


@pytest.fixture(scope="module")
def all_devices():
    """two-area-facts with all five devices on the tie-line at once (sum of their outputs)."""
    return ag.compile_system(ag.load_builtin("two-area-facts"), ag.I, facts=True)


def _reference(system, x_dev, t_eval):
    """Two reheat areas, I control, line 1-2 with devices: written from docs/facts.md.

    Device d (time constant T, gains ka, kb): T dx/dt = -x + ka df1 + kb P12,sync, with
    kb = 0 except for the IPFC; its output adds g x to the flow 1 -> 2, g = T12 for the
    TCPS (phase angle -> power), 1 otherwise.
    """
    a = system.areas[0]
    u0 = a.units[0].params
    Tg, Tt, Kr, Tr, R = u0["Tg"], u0["Tt"], u0["Kr"], u0["Tr"], u0["R"]
    T12 = system.lines[0].T
    devs = []
    for d in system.facts:
        T, ka, kb = x_dev[f"{d.name}.T"], x_dev[f"{d.name}.ka"], x_dev.get(f"{d.name}.kb", 0.0)
        g = T12 if d.kind is ag.TCPS else 1.0
        devs.append((T, ka, kb, g))
    nd = len(devs)

    def f(t, y):
        df = y[0:2]
        Pg, Pt, Prh = y[2:4], y[4:6], y[6:8]
        ci = y[8:10]
        Ps = y[10]
        xd = y[11:11 + nd]
        P12 = Ps + sum(g * xd[k] for k, (_, _, _, g) in enumerate(devs))
        ptie = np.array([P12, -P12])
        ace = a.B * df + ptie
        u = -np.array(KI) * ci
        dPt = (Pg - Pt) / Tt
        dy = np.empty_like(y)
        dy[0:2] = (a.Kp * (Prh - np.array(LOAD) - ptie) - df) / a.Tp
        dy[2:4] = (u - df / R - Pg) / Tg
        dy[4:6] = dPt
        dy[6:8] = (Pt - Prh) / Tr + Kr * dPt     # (1 + s Kr Tr)/(1 + s Tr)
        dy[8:10] = ace
        dy[10] = 2 * math.pi * T12 * (df[0] - df[1])
        for k, (T, ka, kb, _) in enumerate(devs):
            dy[11 + k] = (-xd[k] + ka * df[0] + kb * Ps) / T
        return dy

    sol = solve_ivp(f, (0, t_eval[-1]), np.zeros(11 + nd), method="DOP853", rtol=1e-10, atol=1e-12,
                    t_eval=t_eval, max_step=0.02)
    Y = sol.y.T
    out = {"df1": Y[:, 0], "df2": Y[:, 1]}
    P12 = Y[:, 10] + sum(g * Y[:, 11 + k] for k, (_, _, _, g) in enumerate(devs))
    out["P12"] = P12
    for k, d in enumerate(system.facts):
        out[d.name] = devs[k][3] * Y[:, 11 + k]
    return out


def test_each_device_against_solve_ivp(all_devices):
    cs = all_devices
    rng = np.random.default_rng(2)
    lay = cs.layout
    x = lay.vector({"area1.KI": KI[0], "area2.KI": KI[1]})
    for j, n in enumerate(lay.names):
        if not n.startswith("area"):
            x[j] = rng.uniform(max(lay.lower[j], 0.05), min(lay.upper[j], 1.0))
    tr = ag.simulate_trajectories(cs, x, ag.step_load(list(LOAD)), horizon=20.0, stride=10)
    ref = _reference(cs.system, lay.as_dict(x), tr.t)
    assert set(ref) - {"df1", "df2", "P12"} == {"ipfc1", "tcsc1", "sssc1", "tcps1", "upfc1"}
    for name, y in ref.items():   # measured 2.1e-8 at most (P12): RK4 at dt = 0.01, so 1e-7 (4.8x)
        err = np.max(np.abs(tr.signal(name) - y))
        assert err < 1e-7, (name, err)
    # the device outputs differ: the TCPS's carries T12, the IPFC's its line-flow feedback
    assert not np.allclose(tr.signal("tcps1"), tr.signal("tcsc1"))
    assert "ipfc1.kb" in lay.names and "tcsc1.kb" not in lay.names


def test_compare_facts_under_the_same_tuner():
    from agclab.facts_study import compare_facts
    from agclab.tuning import DESettings

    doc = compare_facts(controller="i", devices=["ipfc1", "tcsc1", "upfc1"], runs=1,
                        settings=DESettings(pop_size=10, generations=5), seed=4, horizon=20.0)
    res = {e["device"]: e for e in doc["results"]}
    assert list(res) == ["none", "ipfc1", "tcsc1", "upfc1"]
    assert all(e["objective"] is not None and e["objective"] > 0 for e in res.values())
    # TCSC and UPFC have the same first-order form and bounds: same tuner, same seed, same run
    assert res["tcsc1"]["objective"] == res["upfc1"]["objective"]
    assert "df1" in res["ipfc1"]["metrics"]
    assert set(res["ipfc1"]["params"]) == {"area1.KI", "area2.KI", "ipfc1.T", "ipfc1.ka", "ipfc1.kb"}


def test_builtin_registered():
    from agclab.builtin import BUILTIN_STUDIES

    assert "two-area-facts" in BUILTIN_STUDIES
    s = ag.load_builtin("two-area-facts")
    assert [spec_of(d.kind) for d in s.facts] == ["ipfc", "tcsc", "sssc", "tcps", "upfc"]
