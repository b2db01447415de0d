"""An agclab controller as the sampled AGC of an ANDES network, beside the reduced model.

Every AGC cycle (``agc_period`` s, default 2) at ``t_k``, per area: the frequency deviation
is the centre of inertia of the area's machines, ``df = f0 (sum M w / sum M - 1)`` (Hz);
the net tie outflow is computed from the bus voltages and angles with ANDES's own line
equations (:func:`agclab.network.case.line_flows`) and taken relative to the power flow,
``dPtie`` in pu of the area's rating; ``ACE = dPtie + B df`` with the reduced model's bias
``B``; ``dACE/dt`` is the backward difference over the last cycle.  The controller
(:class:`~agclab.network.controller.SampledController`) returns its output ``uc`` (pu of
``Pr``), which is held until ``t_k+1`` and shared among the area's governors by the
reduced model's participation factors, then written to each governor's ``paux0`` in its
input units: ``dP Pr / Sb`` (pu of Sb) for TGOV1N and IEEEG1, times the governor's ``R``
(pu of Sb) for TGOV1, whose ``paux`` is multiplied by ``1/R``.  ANDES's time-domain
simulation is advanced from one cycle to the next (``TDS.config.tf``, ``TDS.run()``, the
documented way to change setpoints during a simulation); the load step is a step of the
named PQ load's ``Ppf`` at ``at``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..components import signals
from ..errors import NetworkError
from .case import ReducedModel, corridor_inflow_b, corridor_outflow, open_case, reduce_case

__all__ = ["LoadStep", "AreaMetrics", "Trajectories", "NetworkRun", "run_network", "run_reduced", "metrics",
           "oscillation_hz", "controller_values", "tie_mode", "load_step_area"]


@dataclass(frozen=True)
class LoadStep:
    """A step of ``dP`` pu (of the system base) at the PQ load ``pq`` at ``at`` s."""

    pq: str
    dP: float
    at: float = 1.0


@dataclass(frozen=True)
class AreaMetrics:
    """One area's response: ``df_final``, ``df_nadir`` (Hz, signed), ``t_nadir`` (s, simulation
    time), ``itae`` (int (t - at) |ACE| dt from the step, pu s^2), ``ace_final`` (pu of Pr)."""

    df_final: float
    df_nadir: float
    t_nadir: float
    itae: float
    ace_final: float

    def as_dict(self) -> dict:
        return {k: (float(v) if math.isfinite(v) else None) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class Trajectories:
    """Per-area signals on a time grid: ``df`` (Hz), ``ace`` and ``ptie`` (pu of Pr), ``u``
    (the applied AGC signal, pu of Pr); arrays (n_t, n_areas)."""

    t: np.ndarray
    df: np.ndarray
    ace: np.ndarray
    ptie: np.ndarray
    u: np.ndarray


@dataclass(frozen=True)
class NetworkRun:
    """The network's trajectories, with the AGC samples and the timings (s)."""

    traj: Trajectories
    reduced: ReducedModel
    agc_t: np.ndarray
    agc_u: np.ndarray
    ptie0_check: float
    setup_s: float
    tds_s: float
    step_area: int
    losses_change: float = field(default=float("nan"))


def controller_values(cs, x, area: int) -> dict[str, float]:
    """The controller parameters of area ``area`` (0-based) in the decision vector ``x``, by
    their local names (``area1.KP`` -> ``KP``)."""
    pre = f"area{area + 1}."
    return {k[len(pre):]: float(v) for k, v in cs.layout.as_dict(x).items() if k.startswith(pre)}


def _controllers(cs, x, substeps=40):
    from .controller import SampledController

    out = []
    for i, spec in enumerate(cs.controllers):
        comp = spec.component()
        vals = {k: v for k, v in controller_values(cs, x, i).items() if k in comp.values()}
        out.append(SampledController(comp, vals, label=f"area{i + 1}", substeps=substeps))
    return out


def load_step_area(ss, rm: ReducedModel, step: LoadStep) -> tuple[int, int]:
    """``(k, area)``: the step's PQ load as ANDES's row index and the 0-based area of its bus.

    Raises :class:`~agclab.errors.NetworkError` naming the case's loads when ``step.pq`` is
    not one of them.
    """
    from .case import bus_areas

    if step.pq not in list(ss.PQ.idx.v):
        raise NetworkError(f"--step {step.pq}:{step.dP:g}: no PQ load {step.pq!r} in the case; it has "
                           f"{', '.join(map(str, ss.PQ.idx.v))}")
    k = ss.PQ.idx2uid(step.pq)
    bus = ss.Bus.idx2uid(ss.PQ.bus.v[k])
    return k, int(bus_areas(ss)[bus])


def run_network(case: str, cs, x, step: LoadStep, horizon: float = 60.0, agc_period: float = 2.0,
                control: bool = True) -> NetworkRun:
    """Run the controller of ``cs`` (decision vector ``x``) as the sampled AGC of the ANDES case.

    Parameters
    ----------
    case : str
        ``kundur``, ``ieee39`` or a case file.
    cs : CompiledSystem
        The reduced model compiled with the controller (its layout names the parameters).
    x : ndarray
        The decision vector.
    step : LoadStep
    horizon, agc_period : float
        Simulated time and AGC cycle, s.
    control : bool
        False: no AGC (the ``none`` controller), the governors' paux stay 0.
    """
    t0 = time.perf_counter()
    ss = open_case(case)
    rm = reduce_case(ss, case)
    setup = time.perf_counter() - t0
    k_pq, step_area = load_step_area(ss, rm, step)
    n = rm.system.n_areas
    f0, Sb = rm.f0, rm.Sb
    ctrls = _controllers(cs, x) if control else []
    # machines per area and their inertia weights (COI)
    gen = {}
    for m in rm.machines:
        model = getattr(ss, m.model)
        gen.setdefault(m.model, []).append((model.idx2uid(m.idx), m.area, m.M))
    bus_v, bus_a = ss.Bus.v, ss.Bus.a

    def measure_now():
        df = np.zeros(n)
        wsum = np.zeros(n)
        for model, lst in gen.items():
            w = getattr(ss, model).omega.v
            for uid, ar, M in lst:
                df[ar] += M * w[uid]
                wsum[ar] += M
        df = f0 * (df / wsum - 1.0)
        v, a = np.asarray(bus_v.v, dtype=float), np.asarray(bus_a.v, dtype=float)
        return df, _ptie(ss, rm, v, a)

    p0 = _ptie(ss, rm, np.asarray(bus_v.v, float), np.asarray(bus_a.v, float))
    ptie0_check = float(max(abs(p0[c.a] - c.P0) for c in rm.corridors)) if rm.corridors else 0.0
    # governors: per area, (model object, uid, share, scale) with paux0 = scale * uc (uc in pu of Pr)
    writers = []
    for i, area in enumerate(rm.system.areas):
        gs = [g for g in rm.governors if g.area == i]
        for g, u in zip(gs, area.units):
            model = getattr(ss, g.kind.value)
            uid = model.idx2uid(g.idx)
            scale = u.participation * rm.Pr[i] / Sb
            if g.kind.paux_before_droop:
                scale *= float(model.R.v[uid])
            writers.append((model, uid, i, scale))
    times = sorted(set([round(k * agc_period, 9) for k in range(1, int(math.floor(horizon / agc_period + 1e-9)) + 1)]
                       + [step.at, horizon]))
    times = [t for t in times if 0 < t <= horizon]
    t_tds = time.perf_counter()
    agc_t, agc_u = [0.0], [np.zeros(n)]
    ace_prev = np.zeros(n)
    u_now = np.zeros(n)
    stepped = step.at <= 0
    if stepped:
        ss.PQ.Ppf.v[k_pq] += step.dP
    for tf in times:
        ss.TDS.config.tf = tf
        ok = ss.TDS.run(no_summary=True)
        if ss.TDS.busted or ok is False:
            raise NetworkError(f"ANDES's time-domain simulation failed at t = {ss.dae.t:g} s")
        if not stepped and abs(tf - step.at) < 1e-9:
            ss.PQ.Ppf.v[k_pq] += step.dP
            stepped = True
        if control and abs(tf - round(tf / agc_period) * agc_period) < 1e-9 and tf < horizon:
            df, pt = measure_now()
            dpt = (pt - p0) * Sb / np.asarray(rm.Pr)
            ace = dpt + np.asarray(rm.beta) * df
            dace = (ace - ace_prev) / agc_period
            ace_prev = ace
            u_now = np.array([c.step({"ace": ace[i], "dace": dace[i], "df": df[i], "Ptie": dpt[i]}, agc_period)
                              for i, c in enumerate(ctrls)])
            for model, uid, i, scale in writers:
                model.paux0.v[uid] = scale * u_now[i]
            agc_t.append(tf)
            agc_u.append(u_now.copy())
    tds = time.perf_counter() - t_tds
    traj = _trajectories(ss, rm, gen, p0, np.asarray(agc_t), np.asarray(agc_u))
    # the losses' change: all the machines' mechanical power change minus the load step
    tm = 0.0
    for model, lst in gen.items():
        mdl = getattr(ss, model)
        for uid, _, _ in lst:
            tm += float(mdl.tm.v[uid] - mdl.tm0.v[uid]) if hasattr(mdl, "tm0") else 0.0
    return NetworkRun(traj, rm, np.asarray(agc_t), np.asarray(agc_u), ptie0_check, setup, tds, step_area,
                      losses_change=(tm - step.dP) * Sb)


def _ptie(ss, rm: ReducedModel, v, a) -> np.ndarray:
    """Net active power out of each area on its corridors (pu of Sb), shape (..., n_areas)."""
    n = rm.system.n_areas
    out = np.zeros(np.shape(v)[:-1] + (n,))
    for c in rm.corridors:
        out[..., c.a] += corridor_outflow(ss, c, v, a)
        out[..., c.b] += corridor_inflow_b(ss, c, v, a)
    return out


def _trajectories(ss, rm, gen, p0, agc_t, agc_u) -> Trajectories:
    ts = ss.dae.ts
    t = np.asarray(ts.t, dtype=float)
    n = rm.system.n_areas
    num = np.zeros((t.size, n))
    den = np.zeros(n)
    for model, lst in gen.items():
        om = ts.x[:, getattr(ss, model).omega.a]
        for j, (uid, ar, M) in enumerate(lst):
            num[:, ar] += M * om[:, uid]
            den[ar] += M
    df = rm.f0 * (num / den - 1.0)
    v = ts.y[:, ss.Bus.v.a]
    a = ts.y[:, ss.Bus.a.a]
    pt = (_ptie(ss, rm, v, a) - p0) * rm.Sb / np.asarray(rm.Pr)
    ace = pt + np.asarray(rm.beta) * df
    idx = np.searchsorted(agc_t, t, side="right") - 1
    u = agc_u[np.clip(idx, 0, len(agc_u) - 1)]
    # ANDES stores t = 0 twice (before and after initialisation): keep the last of equal times
    keep = np.r_[np.diff(t) > 0, True]
    return Trajectories(t[keep], df[keep], ace[keep], pt[keep], u[keep])


def run_reduced(cs, x, rm: ReducedModel, step: LoadStep, step_area: int, horizon: float,
                dt: float = 0.01) -> Trajectories:
    """The reduced model's response to the same step (continuous AGC, agclab's RK4)."""
    from ..loads import step_load
    from ..simulate import simulate_trajectories

    n = rm.system.n_areas
    amp = [0.0] * n
    amp[step_area] = step.dP * rm.Sb / rm.Pr[step_area]
    on = [step.at] * n
    load = step_load(amp, on)
    tr = simulate_trajectories(cs, np.asarray(x)[None, :], load, horizon=horizon, dt=dt)
    t = tr.t
    df = np.stack([tr.signal(signals.df(i)) for i in range(n)], axis=1)
    ace = np.stack([tr.signal(signals.ace(i)) for i in range(n)], axis=1)
    pt = np.stack([tr.signal(signals.ptie(i)) for i in range(n)], axis=1)
    u = np.stack([tr.signal(signals.u(i)) for i in range(n)], axis=1)
    return Trajectories(t, df, ace, pt, u)


def metrics(tr: Trajectories, at: float) -> list[AreaMetrics]:
    """Each area's :class:`AreaMetrics`."""
    out = []
    sel = tr.t >= at
    t = tr.t[sel]
    for i in range(tr.df.shape[1]):
        df = tr.df[sel, i]
        ace = tr.ace[sel, i]
        k = int(np.argmax(np.abs(df)))
        y = (t - at) * np.abs(ace)
        itae = float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t))) if t.size > 1 else 0.0
        out.append(AreaMetrics(float(tr.df[-1, i]), float(df[k]), float(t[k]), itae, float(tr.ace[-1, i])))
    return out


def oscillation_hz(tr: Trajectories, at: float, window: float = 10.0) -> float | None:
    """The inter-area oscillation's frequency, Hz: mean spacing of the zero crossings of
    ``df1 - df2`` minus its linear trend over ``window`` seconds after the step (None when
    it crosses fewer than 3 times)."""
    if tr.df.shape[1] < 2:
        return None
    sel = (tr.t >= at) & (tr.t <= at + window)
    t = tr.t[sel]
    d = tr.df[sel, 0] - tr.df[sel, 1]
    if t.size < 10:
        return None
    d = d - np.polyval(np.polyfit(t, d, 1), t)
    s = np.signbit(d)
    z = np.nonzero(s[1:] != s[:-1])[0]
    if z.size < 3:
        return None
    # linear interpolation of each crossing
    tz = t[z] - d[z] * (t[z + 1] - t[z]) / (d[z + 1] - d[z])
    return float(1.0 / (2.0 * np.mean(np.diff(tz))))


def tie_mode(cs, x) -> dict | None:
    """The reduced loop's tie mode from its linear model (:func:`agclab.linear.state_matrix`, the
    continuous loop): of the oscillatory eigenvalues (Im > 0), the one in which the tie-line
    states ``P12 ...`` participate most.  ``{"frequency_hz", "real", "damping",
    "participation"}``; None for a nonlinear or sampled loop, or without an oscillatory mode."""
    from ..linear import linear_reasons, state_matrix

    if linear_reasons(cs):
        return None
    A = state_matrix(cs, x)
    w, V = np.linalg.eig(A)
    try:
        W = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        return None
    names = list(cs.state_names)
    tie = [k for k, nm in enumerate(names) if nm.startswith("P") and nm[1:].isdigit()]
    osc = np.flatnonzero(w.imag > 1e-9)
    if not tie or not osc.size:
        return None
    part = np.abs(V * W.T)                      # participation of state k in mode m: |v_km w_mk|
    part = part / part.sum(axis=0, keepdims=True)
    score = part[tie][:, osc].sum(axis=0)
    m = int(osc[int(np.argmax(score))])
    lam = w[m]
    return {"frequency_hz": float(lam.imag / (2 * np.pi)), "real": float(lam.real),
            "damping": float(-lam.real / abs(lam)), "participation": float(score.max())}
