"""An independent model of the sampled AGC loop of the seed study (tests only).

The plant of ``shared/spec/seed-study.md`` (three equal reheat-thermal areas, tie-lines
1-2, 2-3, 1-3, one IPFC per area on the line leaving it) is written here again, from the
spec and not from agclab's code, as a linear state-space system with the AGC signals
``u`` and the area loads ``PL`` as inputs.  Between two sampling instants both inputs are
constant (u is held; the test loads are steps at t = 0), so the plant's exact
zero-order-hold solution over any sub-interval tau is ``x(t + tau) = Phi(tau) x(t) +
Gamma(tau) [u; PL]`` (the matrix exponential of the augmented system, scipy ``expm``).

The controllers:

* I, PI, PID (filtered derivative N s/(s + N)): their continuous state-space model with ACE
  as input is discretised by python-control's ``c2d(..., method="zoh")`` -- exactly what a
  controller whose states integrate the held ACE is;
* FPID: written by hand as a sampled loop, ``e1 = sat(K1 ACE_k)``, ``e2 = sat(K2 dACE_k)``
  with the exact dACE/dt of the plant at t_k, ``y_k = FLC(e1, e2)`` evaluated by
  :func:`agclab.kernel.flc_eval` (the one thing taken from agclab: its FLC is tested
  against an independent centroid in ``test_reference_solve_ivp.py``), ``z_k+1 = z_k +
  Ts y_k``, ``u_k = -(K3 y_k + K4 z_k)``.

Nothing else is read from agclab: the constants below are the spec's.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

TG, TT, KR, TR_, KP, TP, R, B = 0.08, 0.3, 0.5, 10.0, 120.0, 20.0, 2.4, 0.425
W_SYNC = 2.0 * math.pi * 0.0866

#: reference state order: df(3) Pg(3) Pt(3) z(3) P12 P23 P13 ipfc x(3)
N_PLANT = 18
SIGNALS = ("df1", "df2", "df3", "P12", "P23", "P13", "ace1", "ace2", "ace3", "dace1", "dace2", "dace3")


def plant(ipfc: np.ndarray | None):
    """``(A, Bu, Bl, C, Dl)`` of the open loop: dx = A x + Bu u + Bl PL; the outputs
    (:data:`SIGNALS`) y = C x + Dl PL (dACE depends on the load through d df/dt).

    ``ipfc``: rows (T, ka, kb) of the three devices, or None (no IPFC: their states stay 0).
    """
    n = N_PLANT

    def e(i):
        v = np.zeros(n)
        v[i] = 1.0
        return v

    df = [e(i) for i in range(3)]
    pg = [e(3 + i) for i in range(3)]
    pt = [e(6 + i) for i in range(3)]
    z = [e(9 + i) for i in range(3)]
    ps = [e(12), e(13), e(14)]
    xd = [e(15 + k) for k in range(3)]
    on = ipfc is not None
    zero = np.zeros(n)
    out = [xd[k] if on else zero for k in range(3)]
    A = np.zeros((n, n))
    Bu = np.zeros((n, 3))
    Bl = np.zeros((n, 3))
    dps = [W_SYNC * (df[0] - df[1]), W_SYNC * (df[1] - df[2]), W_SYNC * (df[0] - df[2])]
    psync = [ps[0], ps[1], -ps[2]]             # IPFC 3 acts on the line 3 -> 1
    dout = []
    for k in range(3):
        if on:
            T_, ka, kb = ipfc[k]
            A[15 + k] = (-xd[k] + ka * df[k] + kb * psync[k]) / T_
            dout.append(A[15 + k].copy())
        else:
            dout.append(zero)
    p12, p23, p13 = ps[0] + out[0], ps[1] + out[1], ps[2] - out[2]
    d12, d23, d13 = dps[0] + dout[0], dps[1] + dout[1], dps[2] - dout[2]
    ptie = [p12 + p13, -p12 + p23, -p13 - p23]
    dptie = [d12 + d13, -d12 + d23, -d13 - d23]
    C = np.zeros((len(SIGNALS), n))
    Dl = np.zeros((len(SIGNALS), 3))
    for i in range(3):
        pm = KR * pt[i] + (1.0 - KR) * z[i]
        A[i] = (KP * (pm - ptie[i]) - df[i]) / TP
        Bl[i, i] = -KP / TP
        A[3 + i] = (-df[i] / R - pg[i]) / TG
        Bu[3 + i, i] = 1.0 / TG
        A[6 + i] = (pg[i] - pt[i]) / TT
        A[9 + i] = (pt[i] - z[i]) / TR_
        A[12 + i] = dps[i]
        C[i] = df[i]
        C[6 + i] = B * df[i] + ptie[i]
        C[9 + i] = B * A[i] + dptie[i]
        Dl[9 + i, i] = B * Bl[i, i]
    C[3], C[4], C[5] = p12, p23, p13
    return A, Bu, Bl, C, Dl


def zoh(A, Bm, tau):
    """``(Phi, Gamma)`` of dx = A x + Bm v with v constant over tau (exact)."""
    n, m = Bm.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = Bm
    E = expm(M * tau)
    return E[:n, :n], E[:n, n:]


def controller_ss(kind: str, g, N: float = 100.0):
    """``(Ac, Bc, Cc, Dc)`` of one area's controller with ACE as input, u as output."""
    if kind == "i":
        return np.zeros((1, 1)), np.ones((1, 1)), np.array([[-g[0]]]), np.zeros((1, 1))
    if kind == "pi":
        return np.zeros((1, 1)), np.ones((1, 1)), np.array([[-g[1]]]), np.array([[-g[0]]])
    if kind == "pid":  # states: integral, filter; D = N (ace - xf)
        kp, ki, kd = g
        return (np.array([[0.0, 0.0], [0.0, -N]]), np.array([[1.0], [N]]), np.array([[-ki, kd * N]]),
                np.array([[-(kp + kd * N)]]))
    raise ValueError(kind)


def sampled_loop(kind: str, gains, ipfc, PL, Ts: float, horizon: float, dt: float, flc=None,
                 delay: float = 0.0):
    """The exact sampled loop on the grid ``t = j dt``, ``0 <= t <= horizon``.

    ``gains``: (3, n_gains) per area; ``PL``: the constant loads (3,) from t = 0; ``flc``:
    ``flc_eval`` for the FPID; ``delay``: the communication delay (a whole number of dt),
    ``u(t) = uc(t - delay)``, 0 before.  The plant input is constant over every dt step
    (the held output changes at t_k, the delayed one at t_k + delay, both on the grid),
    so stepping the plant's exact ZOH solution over dt is exact.  Returns ``(t,
    signals)``: a dict of :data:`SIGNALS`, ``uc1..uc3`` (the held controller outputs)
    and ``u1..u3`` (what the units get), each (N,).
    """
    import control as ct

    A, Bu, Bl, C, Dl = plant(ipfc)
    m = int(round(Ts / dt))
    d = int(round(delay / dt))
    n_steps = int(round(horizon / dt))
    Phi, Gam = zoh(A, np.hstack([Bu, Bl]), dt)
    ctrls = []
    if kind != "fpid":
        for i in range(3):
            Ac, Bc, Cc, Dc = controller_ss(kind, gains[i])
            dsys = ct.c2d(ct.ss(Ac, Bc, Cc, Dc), Ts, method="zoh")
            ctrls.append(tuple(np.asarray(v) for v in (dsys.A, dsys.B, dsys.C, dsys.D)))
        xc = [np.zeros(c[0].shape[0]) for c in ctrls]
    else:
        G = np.asarray(gains, dtype=float)
        zi = np.zeros(3)
    x = np.zeros(N_PLANT)
    t = np.arange(n_steps + 1) * dt
    UC = np.zeros((n_steps + 1, 3))
    Y = np.full((n_steps + 1, len(SIGNALS)), np.nan)
    U = np.zeros((n_steps + 1, 3))
    PL = np.asarray(PL, dtype=float)
    uc = np.zeros(3)
    for r in range(n_steps + 1):
        y = C @ x + Dl @ PL
        Y[r] = y
        if r % m == 0:  # a sampling instant t_k
            ace = y[6:9]
            if kind == "fpid":
                e1 = np.clip(G[:, 0] * ace, -1.0, 1.0)
                e2 = np.clip(G[:, 1] * y[9:12], -1.0, 1.0)   # the exact dACE/dt at t_k
                yv = flc(e1, e2, 0.5, 0.5, 0.5)
                uc = -(G[:, 2] * yv + G[:, 3] * zi)
                zi = zi + Ts * yv
            else:
                uc = np.empty(3)
                for i in range(3):
                    Ad, Bd, Cd, Dd = ctrls[i]
                    uc[i] = (Cd @ xc[i] + Dd[:, 0] * ace[i])[0]
                    xc[i] = Ad @ xc[i] + Bd[:, 0] * ace[i]
        UC[r] = uc
        U[r] = UC[r - d] if r >= d else 0.0
        x = Phi @ x + Gam @ np.concatenate([U[r], PL])
    out = {nm: Y[:, q] for q, nm in enumerate(SIGNALS)}
    out.update({f"uc{i + 1}": UC[:, i] for i in range(3)})
    out.update({f"u{i + 1}": U[:, i] for i in range(3)})
    return t, out


def spectral_radius(kind: str, gains, ipfc, Ts: float) -> float:
    """Spectral radius of the exact sampled closed loop (linear controllers) without the
    lines' conserved mode: < 1 is stable."""
    import control as ct

    A, Bu, Bl, C, Dl = plant(ipfc)
    Phi, Gam = zoh(A, np.hstack([Bu, Bl]), Ts)
    Gu = Gam[:, :3]
    blocks = []
    for i in range(3):
        Ac, Bc, Cc, Dc = controller_ss(kind, gains[i])
        d = ct.c2d(ct.ss(Ac, Bc, Cc, Dc), Ts, method="zoh")
        blocks.append(tuple(np.asarray(v) for v in (d.A, d.B, d.C, d.D)))
    nc = sum(b[0].shape[0] for b in blocks)
    n = N_PLANT + nc
    M = np.zeros((n, n))
    M[:N_PLANT, :N_PLANT] = Phi
    off = N_PLANT
    for i, (Ad, Bd, Cd, Dd) in enumerate(blocks):
        q = Ad.shape[0]
        ace_row = C[6 + i]
        # u_i = Cd xc + Dd ace;  x+ = Phi x + Gu u;  xc+ = Ad xc + Bd ace
        M[:N_PLANT, :N_PLANT] += np.outer(Gu[:, i], Dd[0, 0] * ace_row)
        M[:N_PLANT, off:off + q] += np.outer(Gu[:, i], Cd[0])
        M[off:off + q, :N_PLANT] = np.outer(Bd[:, 0], ace_row)
        M[off:off + q, off:off + q] = Ad
        off += q
    ev = np.linalg.eigvals(M)
    # the ring of lines' conserved mode (an eigenvalue 0 of A, 1 of Phi) is left out
    ev = ev[np.abs(ev - 1.0) > 1e-7]
    return float(np.max(np.abs(ev)))
