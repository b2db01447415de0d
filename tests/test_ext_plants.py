"""Issue 5 plant blocks against an independent solve_ivp model and closed-form steady states.

The reference below is written from the literature's transfer functions, in its own
realisation (not agclab's): the dead-band governor (N1 + s N2/w0)/(1 + s Tg) through
``scipy.signal.tf2ss``, the reheater as Tr dPr/dt = Pt + Kr Tr dPt/dt - Pr, the hydro
penstock as 0.5 Tw dPm/dt = gate - Tw dgate/dt - Pm, the gas unit's lead-lag blocks by
the same derivative-feedthrough form; the communication delay by the method of steps
(one solve_ivp call per delay interval, the delayed controller output read from the
previous interval's dense output).

Systems (two compiles, shared by the module):

* ``linear``: three areas of unequal capacity (2000, 1000, 4000 MW), area 1 reheat +
  hydro + gas (participation 0.5 / 0.3 / 0.2), area 2 non-reheat + gas with c = 1.25,
  area 3 reheat with a governor dead band; lines 1-2, 2-3, 1-3 with different T; I control.
  (A dead band on area 2's non-reheat unit makes this loop unstable: the describing
  function's quadrature gain N2 < 0 is a phase lag, its zero s = -N1 w0/N2 lies in the
  right half plane.)
* ``nonlinear``: the same with a GRC on every unit and a 0.25 s AGC delay in area 1.

The dead band's describing function is not taken from agclab either: the reference uses
the backlash describing function of Slotine and Li (*Applied Nonlinear Control*, 1991,
section 5.3) at the operating point where it gives the literature's N1 = 0.8 for a 0.05 %
dead band (Tripathy, Hope and Malik 1982), and that closed form is itself checked against
the Fourier coefficients of a backlash simulated in this file.

Tolerances (measured errors, then the bound with its margin):

* ``linear`` against solve_ivp: 2.5e-8 at most (df2), so 1e-7 (4x): RK4 at dt = 0.01 on a
  linear loop;
* ``nonlinear``: df 1.62e-5 (df2), tie flows 2.7e-6 (Ptie1), so 5e-5 (3x) and 1e-5 (3.7x):
  the GRC's clip makes the right-hand side only Lipschitz, so RK4 is second order there;
* the simulated backlash's Fourier coefficients against the closed form: 1.35e-9 at most
  (trapezoidal rule over 10 periods at 1e-4 s), so 5e-9 (3.7x);
* agclab's ``deadband_df`` against the closed form: 1.1e-16, so 1e-15 (rounding).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.signal import tf2ss

import agclab as ag
from agclab.config import system_from_dict
from agclab.nonlinear import DEFAULT_AMPLITUDE, backlash_response, deadband_df

DT = 0.01
LOAD = (0.05, 0.02, 0.04)
PR = (2000.0, 1000.0, 4000.0)
LINES = ((1, 2, 0.0866), (2, 3, 0.05), (1, 3, 0.07))
DEADBAND = 0.0005
GAS_C = 1.25
DELAY = 0.25


def _config(nonlinear: bool) -> dict:
    g = {"grc": True} if nonlinear else {}
    gg = {"grc": 0.004} if nonlinear else {}
    areas = [
        {"Pr": PR[0], "units": [{"kind": "reheat", "participation": 0.5, **g},
                                {"kind": "hydro", "participation": 0.3, **g},
                                {"kind": "gas", "participation": 0.2, **gg}]},
        {"Pr": PR[1], "Kp": 100.0, "Tp": 15.0, "B": 0.5,
         "units": [{"kind": "nonreheat", "participation": 0.7, **g},
                   {"kind": "gas", "participation": 0.3, "c": GAS_C, **gg}]},
        {"Pr": PR[2], "unit": "reheat", "Tg": 0.1, "R": 3.0, "deadband": DEADBAND, **g},
    ]
    if nonlinear:
        areas[0]["delay"] = DELAY
    return {"name": "ext-" + ("nl" if nonlinear else "lin"), "areas": areas,
            "lines": [{"from": a, "to": b, "T": t} for a, b, t in LINES]}


@pytest.fixture(scope="module")
def lin():
    return ag.compile_system(system_from_dict(_config(False)), ag.I, facts=False)


@pytest.fixture(scope="module")
def nl():
    return ag.compile_system(system_from_dict(_config(True)), ag.I, facts=False)


# ------------------------------------------------------------------ the reference model
class Reference:
    """The closed loop of a System with I control, written from the transfer functions."""

    def __init__(self, system, KI):
        self.sys = system
        self.KI = np.asarray(KI, dtype=float)
        self.units = []  # (area, unit, offset, n_states, gov ss)
        n = len(system.areas)          # df
        n += len(system.areas)         # integrators
        self.i_int = n - len(system.areas)
        for i, area in enumerate(system.areas):
            for u in area.units:
                p = u.params
                ss = None
                if u.kind in (ag.Reheat, ag.NonReheat):
                    n1, n2, w0 = dead_band_gains(u.deadband) if u.deadband is not None else (1.0, 0.0, 1.0)
                    num = [n2 / w0, n1] if n2 != 0.0 else [n1]
                    ss = tf2ss(num, [p["Tg"], 1.0])
                    k = ss[0].shape[0] + 2
                elif u.kind is ag.Hydro:
                    k = 3
                else:
                    k = 4
                self.units.append((i, u, n, k, ss))
                n += k
        self.i_line = n
        n += len(system.lines)
        self.n = n

    def rhs(self, t, x, u_applied, PL):
        s = self.sys
        na = len(s.areas)
        df = x[:na]
        dx = np.zeros_like(x)
        ptie = np.zeros(na)
        for l, ln in enumerate(s.lines):
            P = x[self.i_line + l]
            ptie[ln.a] += P
            ptie[ln.b] += -s.areas[ln.a].Pr / s.areas[ln.b].Pr * P
            dx[self.i_line + l] = 2 * math.pi * ln.T * (df[ln.a] - df[ln.b])
        pm = np.zeros(na)
        for i, u, o, k, ss in self.units:
            p = u.params
            v = u.participation * u_applied[i] - df[i] / p["R"]
            clip = (lambda r: r) if u.grc is None else (lambda r, g=u.grc: min(max(r, -g), g))
            if ss is not None:
                A, Bm, C, D = ss
                ng = A.shape[0]
                xg = x[o:o + ng]
                dx[o:o + ng] = A @ xg + Bm[:, 0] * v
                pg = float((C @ xg)[0] + D[0, 0] * v)
                Pt, Pr = x[o + ng], x[o + ng + 1]
                dPt = clip((pg - Pt) / p["Tt"])
                dx[o + ng] = dPt
                if u.kind is ag.Reheat:
                    dx[o + ng + 1] = (Pt - Pr) / p["Tr"] + p["Kr"] * dPt
                    pm[i] += Pr
                else:
                    dx[o + ng + 1] = 0.0
                    pm[i] += Pt
            elif u.kind is ag.Hydro:
                x1, gate, P = x[o:o + 3]
                dx1 = (v - x1) / p["T1"]
                dgate = clip((x1 + p["TR"] * dx1 - gate) / p["T2"])
                dx[o:o + 3] = dx1, dgate, (gate - p["Tw"] * dgate - P) / (0.5 * p["Tw"])
                pm[i] += P
            else:
                vp, G, F, Pc = x[o:o + 4]
                dvp = (v - p["c"] * vp) / p["b"]
                dG = (vp + p["X"] * dvp - G) / p["Y"]
                dF = (G - p["Tcr"] * dG - F) / p["Tf"]
                dx[o:o + 4] = dvp, dG, dF, clip((F - Pc) / p["Tcd"])
                pm[i] += Pc
        for i, a in enumerate(s.areas):
            dx[i] = (a.Kp * (pm[i] - PL[i] - ptie[i]) - df[i]) / a.Tp
            dx[self.i_int + i] = a.B * df[i] + ptie[i]
        return dx, ptie, pm

    def solve(self, t_eval, PL):
        """Trajectory with each area's AGC delayed by its ``delay`` (method of steps)."""
        s = self.sys
        na = len(s.areas)
        taus = np.array([a.delay for a in s.areas])
        tau = min([t for t in taus if t > 0], default=None)
        T = float(t_eval[-1])
        edges = [0.0, T] if tau is None else list(np.arange(0.0, T, tau)) + [T]
        segs = []

        def uc_at(tq):
            out = np.zeros(na)
            for i in range(na):
                td = tq - taus[i]
                if td < 0:
                    continue
                for (a, b, sol) in segs:
                    if a - 1e-12 <= td <= b + 1e-12:
                        out[i] = -self.KI[i] * sol(td)[self.i_int + i]
                        break
            return out

        def f(t, x):
            if tau is None:
                ua = -self.KI * x[self.i_int:self.i_int + na]
            else:
                ua = uc_at(t)
                nod = taus == 0
                ua[nod] = -self.KI[nod] * x[self.i_int:self.i_int + na][nod]
            return self.rhs(t, x, ua, PL)[0]

        x0 = np.zeros(self.n)
        for a, b in zip(edges[:-1], edges[1:]):
            sol = solve_ivp(f, (a, b), x0, method="DOP853", rtol=1e-10, atol=1e-12,
                            max_step=0.02, dense_output=True)
            segs.append((a, b, sol.sol))
            x0 = sol.y[:, -1]
        X = np.empty((len(t_eval), self.n))
        for k, tq in enumerate(t_eval):
            for (a, b, sol) in segs:
                if a - 1e-12 <= tq <= b + 1e-12:
                    X[k] = sol(tq)
                    break
        return X, uc_at


KI = (0.3, 0.2, 0.25)


# ------------------------------------------------------------------ the dead band, independently
def backlash_df(r: float) -> tuple[float, float]:
    """Describing function (N1, N2) of a unit-slope backlash of half-width b driven by
    A sin(w t), r = b / A: Slotine and Li (1991), section 5.3, the backlash example, whose
    fundamental is a1 cos + b1 sin with b1 = (A/pi) (pi/2 - asin(2r - 1) - (2r - 1)
    sqrt(1 - (2r - 1)^2)) and a1 = (4 b / pi) (r - 1); N1 = b1/A, N2 = a1/A."""
    if r >= 1.0:
        return 0.0, 0.0
    q = 2.0 * r - 1.0
    return (math.pi / 2 - math.asin(q) - q * math.sqrt(1.0 - q * q)) / math.pi, 4.0 * r * (r - 1.0) / math.pi


#: the literature's operating point: N1 = 0.8 for a 0.05 % (0.0005 pu) dead band at
#: w0 = pi rad/s (Tripathy, Hope and Malik 1982); A_LIT is the input amplitude giving it
W0_LIT = math.pi
A_LIT = 0.5 * DEADBAND / brentq(lambda r: backlash_df(r)[0] - 0.8, 0.0, 1.0, xtol=1e-15)


def dead_band_gains(backlash: float) -> tuple[float, float, float]:
    """(N1, N2, w0) of a dead band of total width ``backlash`` at the literature's point."""
    return (*backlash_df(0.5 * backlash / A_LIT), W0_LIT)


def play(x, b: float, y0: float = 0.0):
    """A backlash as the play operator: y_k = min(max(y_{k-1}, x_k - b), x_k + b)."""
    y = np.empty_like(x)
    yk = y0
    for k in range(x.size):
        yk = min(max(yk, x[k] - b), x[k] + b)
        y[k] = yk
    return y


def _ref_signals(cs, horizon, KI=KI):
    ref = Reference(cs.system, KI)
    t = np.arange(0.0, horizon + 1e-9, 0.05)
    X, _ = ref.solve(t, LOAD)
    na = cs.n_areas
    out = {f"df{i + 1}": X[:, i] for i in range(na)}
    pt = np.array([ref.rhs(0, x, np.zeros(na), LOAD)[1] for x in X])
    for i in range(na):
        out[f"Ptie{i + 1}"] = pt[:, i]
    return t, out, ref


def _agclab(cs, horizon, KI=KI, stride=5):
    return ag.simulate_trajectories(cs, np.array(KI), ag.step_load(list(LOAD)), horizon=horizon,
                                    dt=DT, stride=stride)


@pytest.mark.parametrize("which", ["lin", "nl"])
def test_against_solve_ivp(which, request):
    """df and tie flows of the mixed, unequal-capacity system (with GRC and delay: ``nl``)."""
    cs = request.getfixturevalue(which)
    t, ref, _ = _ref_signals(cs, 30.0)
    tr = _agclab(cs, 30.0)
    assert np.allclose(tr.t, t)
    # measured: lin 2.5e-8 (df2); nl 1.62e-5 in df (df2), 2.7e-6 in the tie flows (Ptie1);
    # bounds 4x, 3x and 3.7x those (see the module docstring)
    tol = {"df": 1e-7, "Ptie": 1e-7} if which == "lin" else {"df": 5e-5, "Ptie": 1e-5}
    for name, y in ref.items():
        err = np.max(np.abs(tr.signal(name) - y))
        assert err < tol[name.rstrip("0123456789")], (name, err)


def test_unequal_capacities_steady_frequency(lin):
    """No secondary control (KI = 0): df = -sum(Pr PL) / sum(Pr beta) in every area."""
    sys_ = lin.system
    beta = []
    for a in sys_.areas:
        b = 1.0 / a.Kp
        for u in a.units:
            gain = 1.0
            if u.kind is ag.Gas:
                gain = 1.0 / u.params["c"]
            if u.deadband is not None:
                gain = dead_band_gains(u.deadband)[0]
            b += gain / u.params["R"]
        beta.append(b)
    pr = np.array(PR)
    df_ss = -np.dot(pr, LOAD) / np.dot(pr, beta)
    tr = _agclab(lin, 1000.0, KI=(0.0, 0.0, 0.0), stride=500)
    for i in range(3):
        assert abs(tr.signal(f"df{i + 1}")[-1] - df_ss) < 1e-6 * abs(df_ss) + 1e-9
    # tie-line power balance in MW: sum_i Pr_i Ptie_i = 0 and Ptie_i = -beta_i df - PL_i
    pt = np.array([tr.signal(f"Ptie{i + 1}")[-1] for i in range(3)])
    assert abs(np.dot(pr, pt)) < 1e-8 * pr.sum()
    assert np.allclose(pt, -np.array(beta) * df_ss - np.array(LOAD), atol=1e-6)


def test_hydro_and_gas_steady_state_participation(lin):
    """With integral control: df = 0, Ptie = 0 and each unit supplies alpha_k PL of its area."""
    tr = _agclab(lin, 1000.0, stride=500)
    for i in range(3):
        assert abs(tr.signal(f"df{i + 1}")[-1]) < 1e-6
        assert abs(tr.signal(f"Ptie{i + 1}")[-1]) < 1e-6
    for a, area in enumerate(lin.system.areas):
        u_end = tr.signal(f"u{a + 1}")[-1]
        total = 0.0
        for k, unit in enumerate(area.units):
            pm = tr.signal(f"Pm{a + 1}.{k + 1}")[-1]
            # closed forms: hydro and reheat/non-reheat static gain 1 (dead band: N1), gas 1/c
            g = 1.0 / unit.params["c"] if unit.kind is ag.Gas else 1.0
            if unit.deadband is not None:
                g = dead_band_gains(unit.deadband)[0]
            assert abs(pm - g * unit.participation * u_end) < 1e-6, (a, k, pm)
            total += pm
        assert abs(total - LOAD[a]) < 1e-6


def test_grc_limits_every_unit(nl):
    """No unit's rate-limited turbine quantity changes faster than its GRC, and it binds."""
    tr = ag.simulate_trajectories(nl, np.array((0.3, 0.3, 0.3)), ag.step_load([0.03, 0.01, 0.03]),
                                  horizon=20.0, dt=DT)
    bound = False
    for a, area in enumerate(nl.system.areas):
        for k, unit in enumerate(area.units):
            y = tr.signal(f"Pt{a + 1}.{k + 1}")
            rate = np.abs(np.diff(y)) / DT
            assert rate.max() <= unit.grc * (1 + 1e-9), (a, k, rate.max(), unit.grc)
            bound |= rate.max() > 0.999 * unit.grc
    assert bound
    # the defaults of `grc = true`: 3 %/min reheat, 10 %/min non-reheat, 270 %/min hydro
    assert nl.system.areas[2].units[0].grc == pytest.approx(0.0005)
    assert nl.system.areas[1].units[0].grc == pytest.approx(0.1 / 60)
    assert nl.system.areas[0].units[1].grc == pytest.approx(2.7 / 60)


def test_delay_is_exactly_whole_steps(nl):
    """u1 is the controller output uc1 exactly round(delay/dt) steps earlier (0 before)."""
    tr = ag.simulate_trajectories(nl, np.array(KI), ag.step_load(list(LOAD)), horizon=5.0, dt=DT)
    N = int(round(DELAY / DT))
    u, uc = tr.signal("u1"), tr.signal("uc1")
    assert np.all(u[:N] == 0.0)
    assert np.array_equal(u[N:], uc[:-N])
    assert np.array_equal(tr.signal("u2"), tr.signal("uc2"))   # no delay in area 2
    assert np.any(uc[:N] != 0.0)


def test_deadband_describing_function_definition():
    """The closed form is the first Fourier coefficients of a backlash (the play operator,
    simulated here) driven by A sin(w0 t), and agclab's N1, N2 are that closed form."""
    w = math.pi
    t = np.linspace(0.0, 40.0, 400001)
    for D, A in ((0.0005, A_LIT), (0.0005, 0.002), (0.001, 0.0008), (0.0, 0.001), (0.0019, 0.001)):
        x = A * np.sin(w * t)
        y = play(x, 0.5 * D)
        np.testing.assert_array_equal(backlash_response(x, D), y)   # agclab's helper too
        m = t >= 20.0                                              # 10 periods after 5
        n1 = 2 / 20 * np.trapezoid(y[m] * np.sin(w * t[m]), t[m]) / A
        n2 = 2 / 20 * np.trapezoid(y[m] * np.cos(w * t[m]), t[m]) / A
        c1, c2 = backlash_df(0.5 * D / A)
        assert abs(n1 - c1) < 5e-9 and abs(n2 - c2) < 5e-9, (D, A, n1, c1, n2, c2)
        N1, N2, w0 = deadband_df(D, amplitude=A)
        assert w0 == w
        assert abs(N1 - c1) < 1e-15 and abs(N2 - c2) < 1e-15, (D, A, N1, c1, N2, c2)
    # the default operating point is the literature's: N1 = 0.8 for 0.0005 pu
    assert DEFAULT_AMPLITUDE == pytest.approx(A_LIT, rel=1e-12)
    assert deadband_df(0.0005) == pytest.approx(dead_band_gains(0.0005), rel=1e-14)
    assert dead_band_gains(0.0005)[0] == pytest.approx(0.8, rel=1e-14)
    assert dead_band_gains(0.0005)[1] == pytest.approx(-0.2413, abs=1e-4)   # not the rounded -0.2
    assert deadband_df(0.01, amplitude=0.001) == (0.0, 0.0, w)


def test_deadband_governor_transfer_function(lin):
    """The simulator's governor realisation has G(jw) = (N1 + jw N2/w0)/(1 + jw Tg)."""
    from agclab.linear import linearize

    lm = linearize(lin)
    names = lin.state_names
    # governor of area 3 (its only unit): read the block alone from A: states xg with input
    # df3 (v = u - df3/R), output pg into the turbine's rate dPt/dt = (pg - Pt)/Tt
    ixg, ipt = names.index("area3.unit1.xg"), names.index("area3.unit1.Pt")
    idf = names.index("df3")
    A = lm.A[0]
    unit = lin.system.areas[2].units[0]
    R, Tg, Tt = unit.params["R"], unit.params["Tg"], unit.params["Tt"]
    a, b = A[ixg, ixg], A[ixg, idf]           # dxg = a xg + b df
    cx, cd = A[ipt, ixg] * Tt, A[ipt, idf] * Tt   # pg = cx xg + cd df  (dPt = (pg - Pt)/Tt)
    N1, N2, w0 = dead_band_gains(DEADBAND)
    for w in (0.1, 1.0, 3.0, 30.0):
        s = 1j * w
        G = (cx * b / (s - a) + cd) * (-R)      # from v = -df/R
        assert abs(G - (N1 + s * N2 / w0) / (1 + s * Tg)) < 1e-12


def test_deadband_only_for_thermal_governors():
    with pytest.raises(ag.ConfigError, match="thermal"):
        ag.Unit(kind=ag.Hydro, deadband=0.0005)


def test_facts_kinds_forms():
    """kb is the IPFC's alone; a TCPS's output gain defaults to its line's T."""
    from agclab.compiled import facts_gain

    s = ag.load_builtin("seed-paper")
    tcps = ag.FactsDevice("p", kind=ag.TCPS, line=1, src=1)
    assert tcps.kb == 0.0 and facts_gain(s, tcps) == s.lines[1].T
    assert ag.FactsDevice("q").kb == 1.0
    with pytest.raises(ag.ConfigError, match="kb"):
        ag.FactsDevice("t", kind=ag.TCSC, kb=0.5)
