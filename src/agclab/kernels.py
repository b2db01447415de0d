"""Numba kernels: the closed-loop equations, written once, and the two drivers.

Layout
------
Candidates are advanced in blocks of :data:`BLOCK` at a time.  Every array that a
kernel works on is ``(rows, BLOCK)``: one row per state, coefficient or signal, one
column per candidate, so each equation is an inner loop over the block that LLVM
vectorises (the simulation is serial in time; the parallelism is across candidates).
Blocks are spread over threads with ``prange``.

:func:`rhs` holds every equation of the model (plant, tie-lines, FACTS devices,
controllers, fuzzy logic, delay); :func:`rk4_step` advances one step with it, and both
:func:`simulate_objectives` (batched, no trajectories) and :func:`simulate_record`
(trajectories) call :func:`rk4_step`, so the two modes cannot drift apart.

Integer tables (built by :mod:`agclab.compiled`)
------------------------------------------------
``ainfo[a]``  = (ctrl_kind, ctrl_state, df_state, unit_start, unit_end, deriv_mode,
                 saturate, delay_steps, area_coef, ctrl_coef)
``uinfo[u]``  = (kind, area, state, coef)
``linfo[l]``  = (a, b, state, coef)
``dinfo[d]``  = (line, sign, src_area, state, coef)
``sinfo``     = (n_states, n_signals, sig_df, sig_pline, sig_ptie, sig_ace, sig_dace,
                 sig_u, sig_pm, sig_dev, sig_uctrl)
``rules[i, j]`` = index of the output set fired by (e1 set i, e2 set j).
"""

from __future__ import annotations

import math
import os

import numba as nb
import numpy as np
from numba import njit, prange

__all__ = ["BLOCK", "simulate_objectives", "simulate_record", "flc_eval", "N_OBJ"]

#: Candidates advanced together in one block (a multiple of the SIMD width).
BLOCK = int(os.environ.get("AGCLAB_BLOCK", "16"))
N_OBJ = 5

# Controller kinds (must match agclab.compiled)
C_NONE, C_I, C_PI, C_PID, C_FPID = 0, 1, 2, 3, 4
# Unit kinds
U_REHEAT, U_NONREHEAT, U_HYDRO, U_GAS = 0, 1, 2, 3
# Status codes
ST_OK, ST_DIVERGED, ST_PRUNED = 0, 1, 2

# No 'nnan'/'ninf': divergence is detected with comparisons that must see NaN and inf.
_FM = {"nsz", "arcp", "contract", "afn", "reassoc"}
_JIT = dict(cache=True, fastmath=_FM, error_model="numpy", boundscheck=False)


@njit(inline="always", **_JIT)
def _clip01(v):
    return min(max(v, 0.0), 1.0)


@njit(**_JIT)
def _memberships(e, c, off, mu, B):
    """Five triangular sets at peaks (-1, -a, 0, a, 1), feet at the neighbouring peaks.

    ``c[off]`` = a, ``c[off+1]`` = 1/(1 - a), ``c[off+2]`` = 1/a.  Outside [-1, 1] every
    set is 0 (MATLAB's and scikit-fuzzy's ``trimf``).
    """
    for b in range(B):
        x = e[b]
        a = c[off, b]
        iw0 = c[off + 1, b]
        iw1 = c[off + 2, b]
        inside_lo = 1.0 if x >= -1.0 else 0.0
        inside_hi = 1.0 if x <= 1.0 else 0.0
        mu[0, b] = inside_lo * _clip01((-a - x) * iw0)
        mu[1, b] = max(0.0, min((x + 1.0) * iw0, -x * iw1))
        mu[2, b] = max(0.0, min((x + a) * iw1, (a - x) * iw1))
        mu[3, b] = max(0.0, min(x * iw1, (1.0 - x) * iw0))
        mu[4, b] = inside_hi * _clip01((x - a) * iw0)


@njit(**_JIT)
def _flc_block(e1, e2, c, off_e1, off_e2, off_y, rules, mu1, mu2, clip, y, B):
    """Mamdani FLC (min AND, min implication, max aggregation) with the exact centroid.

    On each segment [q_j, q_j + w_j] between neighbouring output peaks only the sets j
    (falling) and j+1 (rising) are non-zero; with s = (y - q_j)/w_j the aggregate is
    f(s) = max(min(c_j, 1 - s), min(c_{j+1}, s)), and with g = min(c_j, c_{j+1}, 1/2)::

        int_0^1 f ds   = I(c_j) + I(c_{j+1}) - (g - g^2),      I(v) = v - v^2/2
        int_0^1 s f ds = (1 - (1 - c_j)^3)/6 + c_{j+1}/2 - c_{j+1}^3/6 - (g - g^2)/2

    (inclusion-exclusion with min(g1, g2) = min(c_j, c_{j+1}, s, 1 - s)).  The centroid
    is sum_j w_j (q_j A_j + w_j M_j) / sum_j w_j A_j, and 0 when no rule fires.
    """
    _memberships(e1, c, off_e1, mu1, B)
    _memberships(e2, c, off_e2, mu2, B)
    for k in range(5):
        for b in range(B):
            clip[k, b] = 0.0
    for i in range(5):
        for j in range(5):
            k = rules[i, j]
            for b in range(B):
                f = min(mu1[i, b], mu2[j, b])
                if f > clip[k, b]:
                    clip[k, b] = f
    for b in range(B):
        a = c[off_y, b]
        w0 = 1.0 - a
        num = 0.0
        den = 0.0
        for j in range(4):
            cj = clip[j, b]
            ck = clip[j + 1, b]
            g = min(min(cj, ck), 0.5)
            ov = g - g * g
            A = cj - 0.5 * cj * cj + ck - 0.5 * ck * ck - ov
            r = 1.0 - cj
            M = (1.0 - r * r * r) * (1.0 / 6.0) + 0.5 * ck - ck * ck * ck * (1.0 / 6.0) - 0.5 * ov
            # segment start and width: (-1, 1-a), (-a, a), (0, a), (a, 1-a)
            if j == 0:
                q = -1.0
                w = w0
            elif j == 1:
                q = -a
                w = a
            elif j == 2:
                q = 0.0
                w = a
            else:
                q = a
                w = w0
            den += w * A
            num += w * (q * A + w * M)
        y[b] = num / den if den > 0.0 else 0.0


@njit(**_JIT)
def flc_eval(e1, e2, a_e1, a_e2, a_y, rules):
    """Evaluate the FLC for arrays of inputs (for tests and tools; not the hot path).

    Parameters
    ----------
    e1, e2 : ndarray (n,)
        Inputs (not saturated here).
    a_e1, a_e2, a_y : float
        Peaks of NS/PS of each variable (0.5 = uniform sets).
    rules : int ndarray (5, 5)

    Returns
    -------
    ndarray (n,)
    """
    n = e1.size
    out = np.empty(n)
    B = 1
    c = np.empty((9, 1))
    for v, a in enumerate((a_e1, a_e2, a_y)):
        c[3 * v, 0] = a
        c[3 * v + 1, 0] = 1.0 / (1.0 - a)
        c[3 * v + 2, 0] = 1.0 / a
    mu1 = np.empty((5, 1))
    mu2 = np.empty((5, 1))
    clip = np.empty((5, 1))
    y = np.empty(1)
    x1 = np.empty(1)
    x2 = np.empty(1)
    for k in range(n):
        x1[0] = e1[k]
        x2[0] = e2[k]
        _flc_block(x1, x2, c, 0, 3, 6, rules, mu1, mu2, clip, y, B)
        out[k] = y[0]
    return out


@njit(**_JIT)
def rhs(x, c, pl, t, step, stage, ainfo, uinfo, linfo, dinfo, sinfo, rules,
        sig, dx, w, buf, B):
    """Right-hand side of the closed loop for one block, and its named signals.

    Parameters
    ----------
    x : (n_states, B)        states
    c : (n_coef, B)          per-candidate coefficients
    pl : (n_areas,)          load at this stage's time, pu
    step, stage : int        step index and RK4 stage 0..3 (for the delay line)
    sig : (n_signals, B)     out: signals (df, line flows, Ptie, ACE, dACE/dt, u, Pm, FACTS)
    dx : (n_states, B)       out: derivatives
    w : (n_work, B)          scratch
    buf : (n_areas, D, 4, B) delay line of the controllers' outputs (D >= 1)
    """
    n_areas = ainfo.shape[0]
    n_lines = linfo.shape[0]
    n_dev = dinfo.shape[0]
    n_units = uinfo.shape[0]
    s_df = sinfo[2]
    s_pl = sinfo[3]
    s_pt = sinfo[4]
    s_ace = sinfo[5]
    s_dace = sinfo[6]
    s_u = sinfo[7]
    s_pm = sinfo[8]
    s_dev = sinfo[9]
    s_uc = sinfo[10]

    # --- frequencies, line flows with FACTS outputs -----------------------------------
    for a in range(n_areas):
        xs = ainfo[a, 2]
        for b in range(B):
            sig[s_df + a, b] = x[xs, b]
            sig[s_pt + a, b] = 0.0
            sig[s_dace + a, b] = 0.0
    for l in range(n_lines):
        xs = linfo[l, 2]
        for b in range(B):
            sig[s_pl + l, b] = x[xs, b]
            w[l, b] = 0.0  # dP_total/dt accumulator, rows 0..n_lines-1
    for d in range(n_dev):
        l = dinfo[d, 0]
        sg = float(dinfo[d, 1])
        xs = dinfo[d, 3]
        co = dinfo[d, 4]
        for b in range(B):
            out = c[co + 3, b] * x[xs, b]
            sig[s_dev + d, b] = out
            sig[s_pl + l, b] += sg * out
    for l in range(n_lines):
        la = linfo[l, 0]
        lb = linfo[l, 1]
        co = linfo[l, 3]
        for b in range(B):
            p = sig[s_pl + l, b]
            sig[s_pt + la, b] += p
            sig[s_pt + lb, b] += c[co + 1, b] * p

    # --- mechanical power and the power-system (frequency) equation -------------------
    for u in range(n_units):
        kind = uinfo[u, 0]
        xs = uinfo[u, 2]
        co = uinfo[u, 3]
        if kind == U_REHEAT:
            for b in range(B):
                kr = c[co + 6, b]
                sig[s_pm + u, b] = kr * x[xs + 1, b] + (1.0 - kr) * x[xs + 2, b]
        elif kind == U_NONREHEAT:
            for b in range(B):
                sig[s_pm + u, b] = x[xs + 1, b]
        elif kind == U_HYDRO:
            # g: governor lag, q: droop-compensation lag, p: penstock lag
            for b in range(B):
                h = c[co + 7, b] * x[xs, b] + x[xs + 1, b]      # (TR/T2) g + q
                sig[s_pm + u, b] = -2.0 * h + x[xs + 2, b]
        else:  # U_GAS
            for b in range(B):
                sig[s_pm + u, b] = x[xs + 3, b]
    for a in range(n_areas):
        xs = ainfo[a, 2]
        ac = ainfo[a, 8]
        us = ainfo[a, 3]
        ue = ainfo[a, 4]
        pla = pl[a]
        for b in range(B):
            pm = 0.0
            for u in range(us, ue):
                pm += sig[s_pm + u, b]
            ddf = (c[ac, b] * (pm - pla - sig[s_pt + a, b]) - x[xs, b]) * c[ac + 1, b]
            dx[xs, b] = ddf
            sig[s_dace + a, b] = c[ac + 2, b] * ddf  # B * ddf; tie part added below
            sig[s_ace + a, b] = c[ac + 2, b] * x[xs, b] + sig[s_pt + a, b]

    # --- tie-lines and FACTS devices ----------------------------------------------------
    for l in range(n_lines):
        la = linfo[l, 0]
        lb = linfo[l, 1]
        xs = linfo[l, 2]
        co = linfo[l, 3]
        for b in range(B):
            dp = c[co, b] * (x[ainfo[la, 2], b] - x[ainfo[lb, 2], b])
            dx[xs, b] = dp
            w[l, b] += dp
    for d in range(n_dev):
        l = dinfo[d, 0]
        sg = float(dinfo[d, 1])
        src = dinfo[d, 2]
        xs = dinfo[d, 3]
        co = dinfo[d, 4]
        dfs = ainfo[src, 2]
        lxs = linfo[l, 2]
        for b in range(B):
            dxd = c[co, b] * (-x[xs, b] + c[co + 1, b] * x[dfs, b] + c[co + 2, b] * sg * x[lxs, b])
            dx[xs, b] = dxd
            w[l, b] += sg * c[co + 3, b] * dxd
    for l in range(n_lines):
        la = linfo[l, 0]
        lb = linfo[l, 1]
        co = linfo[l, 3]
        for b in range(B):
            sig[s_dace + la, b] += w[l, b]
            sig[s_dace + lb, b] += c[co + 1, b] * w[l, b]

    # --- secondary controllers ----------------------------------------------------------
    wo = n_lines  # scratch rows after the line accumulators
    for a in range(n_areas):
        kind = ainfo[a, 0]
        cs = ainfo[a, 1]
        filt = ainfo[a, 5] == 0
        cc = ainfo[a, 9]
        if kind == C_NONE:
            for b in range(B):
                sig[s_uc + a, b] = 0.0
        elif kind == C_I:
            for b in range(B):
                e = sig[s_ace + a, b]
                dx[cs, b] = e
                sig[s_uc + a, b] = -c[cc, b] * x[cs, b]
        elif kind == C_PI:
            for b in range(B):
                e = sig[s_ace + a, b]
                dx[cs, b] = e
                sig[s_uc + a, b] = -(c[cc, b] * e + c[cc + 1, b] * x[cs, b])
        elif kind == C_PID:
            for b in range(B):
                e = sig[s_ace + a, b]
                dx[cs, b] = e
                if filt:
                    nf = c[cc + 3, b]
                    de = nf * (e - x[cs + 1, b])
                    dx[cs + 1, b] = de
                else:
                    de = sig[s_dace + a, b]
                sig[s_uc + a, b] = -(c[cc, b] * e + c[cc + 1, b] * x[cs, b] + c[cc + 2, b] * de)
        else:  # C_FPID
            sat = ainfo[a, 6] != 0
            for b in range(B):
                e = sig[s_ace + a, b]
                if filt:
                    nf = c[cc + 4, b]
                    de = nf * (e - x[cs + 1, b])
                    dx[cs + 1, b] = de
                else:
                    de = sig[s_dace + a, b]
                e1 = c[cc, b] * e
                e2 = c[cc + 1, b] * de
                if sat:
                    e1 = min(max(e1, -1.0), 1.0)
                    e2 = min(max(e2, -1.0), 1.0)
                w[wo, b] = e1
                w[wo + 1, b] = e2
            _flc_block(w[wo], w[wo + 1], c, cc + 5, cc + 8, cc + 11, rules,
                       w[wo + 2:wo + 7], w[wo + 7:wo + 12], w[wo + 12:wo + 17], w[wo + 17], B)
            for b in range(B):
                yv = w[wo + 17, b]
                dx[cs, b] = yv
                sig[s_uc + a, b] = -(c[cc + 2, b] * yv + c[cc + 3, b] * x[cs, b])
        # communication delay of the AGC signal: exactly delay_steps steps
        nd = ainfo[a, 7]
        if nd > 0:
            slot = step % nd
            for b in range(B):
                old = buf[a, slot, stage, b]
                buf[a, slot, stage, b] = sig[s_uc + a, b]
                sig[s_u + a, b] = old
        else:
            for b in range(B):
                sig[s_u + a, b] = sig[s_uc + a, b]

    # --- generating units ------------------------------------------------------------------
    for u in range(n_units):
        kind = uinfo[u, 0]
        a = uinfo[u, 1]
        xs = uinfo[u, 2]
        co = uinfo[u, 3]
        dfs = ainfo[a, 2]
        if kind == U_REHEAT or kind == U_NONREHEAT:
            # coef: alpha, 1/R, 1/Tg, c_direct, c_lag, 1/Tt, Kr, 1/Tr, grc
            for b in range(B):
                v = c[co, b] * sig[s_u + a, b] - x[dfs, b] * c[co + 1, b]
                pg = c[co + 3, b] * v + x[xs, b]          # governor (dead band DF form)
                dx[xs, b] = c[co + 2, b] * (c[co + 4, b] * v - x[xs, b])
                r = c[co + 8, b]
                dpt = (pg - x[xs + 1, b]) * c[co + 5, b]
                dx[xs + 1, b] = min(max(dpt, -r), r)      # closed-loop GRC
            if kind == U_REHEAT:
                for b in range(B):
                    dx[xs + 2, b] = (x[xs + 1, b] - x[xs + 2, b]) * c[co + 7, b]
        elif kind == U_HYDRO:
            # coef: alpha, 1/R, 1/T1, 1/T2, 1 - TR/T2, 2/Tw, grc, TR/T2
            for b in range(B):
                v = c[co, b] * sig[s_u + a, b] - x[dfs, b] * c[co + 1, b]
                g = x[xs, b]
                dx[xs, b] = (v - g) * c[co + 2, b]
                dx[xs + 1, b] = (c[co + 4, b] * g - x[xs + 1, b]) * c[co + 3, b]
                h = c[co + 7, b] * g + x[xs + 1, b]
                r = c[co + 6, b]
                dp = (3.0 * h - x[xs + 2, b]) * c[co + 5, b]
                dx[xs + 2, b] = min(max(dp, -r), r)
        else:  # U_GAS
            # coef: alpha, 1/R, 1/b, c, X/Y, 1/Y, 1/Tf, Tcr/Tf, 1/Tcd, grc
            for b in range(B):
                v = c[co, b] * sig[s_u + a, b] - x[dfs, b] * c[co + 1, b]
                vp = x[xs, b]
                dx[xs, b] = (v - c[co + 3, b] * vp) * c[co + 2, b]       # b dvp/dt = v - c vp
                gov = c[co + 4, b] * vp + x[xs + 1, b]                    # (1 + X s)/(1 + Y s)
                dx[xs + 1, b] = ((1.0 - c[co + 4, b]) * vp - x[xs + 1, b]) * c[co + 5, b]
                fuel = -c[co + 7, b] * gov + x[xs + 2, b]                 # (1 - Tcr s)/(1 + Tf s)
                dx[xs + 2, b] = ((1.0 + c[co + 7, b]) * gov - x[xs + 2, b]) * c[co + 6, b]
                r = c[co + 9, b]
                dpc = (fuel - x[xs + 3, b]) * c[co + 8, b]
                dx[xs + 3, b] = min(max(dpc, -r), r)


@njit(**_JIT)
def _load_at(tq, ts, lv, lm, seg, pl):
    """Load of segment ``seg`` at time ``tq`` into ``pl`` (no load before the first)."""
    n_areas = pl.shape[0]
    if seg < 0:
        for a in range(n_areas):
            pl[a] = 0.0
    else:
        for a in range(n_areas):
            pl[a] = lv[seg, a] + lm[seg, a] * (tq - ts[seg])


@njit(**_JIT)
def _integrands(sig, sinfo, n_areas, n_lines, t, g, B):
    """Objective integrands at one stage: rows ITAE, IAE, ITSE, ISE, ITAE_FT."""
    s_df = sinfo[2]
    s_pl = sinfo[3]
    s_ace = sinfo[5]
    for b in range(B):
        sa = 0.0
        sq = 0.0
        ft = 0.0
        for a in range(n_areas):
            e = sig[s_ace + a, b]
            sa += abs(e)
            sq += e * e
            ft += abs(sig[s_df + a, b])
        for l in range(n_lines):
            ft += abs(sig[s_pl + l, b])
        g[0, b] = t * sa
        g[1, b] = sa
        g[2, b] = t * sq
        g[3, b] = sq
        g[4, b] = t * ft


@njit(**_JIT)
def rk4_step(x, c, t, h, step, ts, lv, lm, seg, ainfo, uinfo, linfo, dinfo, sinfo, rules,
             sig, sig0, k, acc, xs, w, buf, pl, J, g, B, record):
    """One classical RK4 step of states ``x`` and objective integrals ``J``, in place.

    The load segment ``seg`` is the one containing [t, t + h) and is used at all four
    stages (so a jump on the grid is applied exactly).  ``sig0`` receives the signals at
    the start of the step.
    """
    n_s = x.shape[0]
    n_areas = ainfo.shape[0]
    n_lines = linfo.shape[0]
    half = 0.5 * h
    for st in range(4):
        if st == 0:
            tq = t
            src = x
        elif st == 3:
            tq = t + h
            src = xs
        else:
            tq = t + half
            src = xs
        _load_at(tq, ts, lv, lm, seg, pl)
        rhs(src, c, pl, tq, step, st, ainfo, uinfo, linfo, dinfo, sinfo, rules, sig, k, w, buf, B)
        _integrands(sig, sinfo, n_areas, n_lines, tq, g, B)
        if st == 0 and record:
            for r in range(sig.shape[0]):
                for b in range(B):
                    sig0[r, b] = sig[r, b]
        wt = 1.0 if (st == 0 or st == 3) else 2.0
        nxt = half if st < 2 else h
        for r in range(n_s):
            for b in range(B):
                kv = k[r, b]
                if st == 0:
                    acc[r, b] = kv
                else:
                    acc[r, b] += wt * kv
                if st < 3:
                    xs[r, b] = x[r, b] + nxt * kv
        for r in range(N_OBJ):
            for b in range(B):
                J[r, b] += (h / 6.0) * wt * g[r, b]
    for r in range(n_s):
        for b in range(B):
            x[r, b] += (h / 6.0) * acc[r, b]


@njit(**_JIT)
def _segment(ts, t, seg):
    """Advance ``seg`` so that ts[seg] <= t < ts[seg+1] (t non-decreasing)."""
    n = ts.shape[0]
    eps = 1e-9
    while seg + 1 < n and ts[seg + 1] <= t + eps:
        seg += 1
    return seg


@njit(**_JIT)
def _check(x, bound, status, J, B):
    """Flag diverged candidates (non-finite or beyond ``bound``) and zero their state."""
    n_s = x.shape[0]
    for b in range(B):
        bad = False
        for r in range(n_s):
            if not (abs(x[r, b]) < bound):  # also true for NaN and inf
                bad = True
        if bad:
            status[b] = 1
        if status[b] == 1:
            for r in range(n_s):
                x[r, b] = 0.0
            for r in range(N_OBJ):
                J[r, b] = 0.0


@njit(parallel=True, **_JIT)
def simulate_objectives(coef, n_states, n_sig, n_work, dmax, ainfo, uinfo, linfo, dinfo,
                        sinfo, rules, ts, lv, lm, h, n_steps, thresholds, obj, bound,
                        check_every):
    """Batched simulation returning the objectives and a status per candidate.

    Parameters
    ----------
    coef : (n_coef, P)
    thresholds : (P,)
        A candidate stops once objective ``obj`` exceeds its threshold (status 2, the
        returned value is then a lower bound).  Use +inf to run every candidate through.
    bound : float
        Divergence bound on every state.

    Returns
    -------
    J : (P, 5)  ITAE, IAE, ITSE, ISE, ITAE_FT (inf for diverged candidates)
    status : (P,) int8   0 ok, 1 diverged, 2 stopped above its threshold
    """
    P = coef.shape[1]
    B = BLOCK
    n_blocks = (P + B - 1) // B
    n_coef = coef.shape[0]
    n_areas = ainfo.shape[0]
    Jout = np.empty((P, N_OBJ))
    stout = np.zeros(P, dtype=np.int8)
    for blk in prange(n_blocks):
        b0 = blk * B
        nb_ = min(B, P - b0)
        c = np.empty((n_coef, B))
        for r in range(n_coef):
            for b in range(B):
                c[r, b] = coef[r, b0 + min(b, nb_ - 1)]  # pad with the last candidate
        thr = np.empty(B)
        for b in range(B):
            thr[b] = thresholds[b0 + min(b, nb_ - 1)]
        x = np.zeros((n_states, B))
        k = np.empty((n_states, B))
        acc = np.empty((n_states, B))
        xs = np.empty((n_states, B))
        sig = np.empty((n_sig, B))
        sig0 = np.empty((n_sig, B))
        w = np.empty((n_work, B))
        buf = np.zeros((n_areas, dmax, 4, B))
        pl = np.empty(n_areas)
        J = np.zeros((N_OBJ, B))
        g = np.empty((N_OBJ, B))
        status = np.zeros(B, dtype=np.int8)
        seg = -1
        for step in range(n_steps):
            t = step * h
            seg = _segment(ts, t, seg)
            rk4_step(x, c, t, h, step, ts, lv, lm, seg, ainfo, uinfo, linfo, dinfo, sinfo,
                     rules, sig, sig0, k, acc, xs, w, buf, pl, J, g, B, False)
            _check(x, bound, status, J, B)
            if (step + 1) % check_every == 0:
                alive = 0
                for b in range(B):
                    if status[b] == 0:
                        if J[obj, b] > thr[b]:
                            status[b] = 2
                        else:
                            alive += 1
                if alive == 0:
                    break
        for b in range(nb_):
            st = status[b]
            if st == 0 and J[obj, b] > thr[b]:
                st = 2
            stout[b0 + b] = st
            for r in range(N_OBJ):
                Jout[b0 + b, r] = np.inf if st == 1 else J[r, b]
    return Jout, stout


@njit(**_JIT)
def simulate_record(coef, n_states, n_sig, n_work, dmax, ainfo, uinfo, linfo, dinfo, sinfo,
                    rules, ts, lv, lm, h, n_steps, stride, bound):
    """Simulate a few candidates and record every signal every ``stride`` steps.

    Returns
    -------
    rec : (n_rec, n_sig, P)   signals at t = 0, stride*h, ..., (n_rec = n_steps//stride + 1)
    J : (P, 5)                objectives (inf if diverged)
    status : (P,) int8
    """
    P = coef.shape[1]
    B = BLOCK
    n_coef = coef.shape[0]
    n_areas = ainfo.shape[0]
    n_rec = n_steps // stride + 1
    rec = np.full((n_rec, n_sig, P), np.nan)
    Jout = np.empty((P, N_OBJ))
    stout = np.zeros(P, dtype=np.int8)
    for b0 in range(0, P, B):
        nb_ = min(B, P - b0)
        c = np.empty((n_coef, B))
        for r in range(n_coef):
            for b in range(B):
                c[r, b] = coef[r, b0 + min(b, nb_ - 1)]
        x = np.zeros((n_states, B))
        k = np.empty((n_states, B))
        acc = np.empty((n_states, B))
        xs = np.empty((n_states, B))
        sig = np.empty((n_sig, B))
        sig0 = np.empty((n_sig, B))
        w = np.empty((n_work, B))
        buf = np.zeros((n_areas, dmax, 4, B))
        pl = np.empty(n_areas)
        J = np.zeros((N_OBJ, B))
        g = np.empty((N_OBJ, B))
        status = np.zeros(B, dtype=np.int8)
        seg = -1
        for step in range(n_steps):
            t = step * h
            seg = _segment(ts, t, seg)
            rk4_step(x, c, t, h, step, ts, lv, lm, seg, ainfo, uinfo, linfo, dinfo, sinfo,
                     rules, sig, sig0, k, acc, xs, w, buf, pl, J, g, B, True)
            if step % stride == 0:
                ri = step // stride
                for r in range(n_sig):
                    for b in range(nb_):
                        rec[ri, r, b0 + b] = np.nan if status[b] == 1 else sig0[r, b]
            _check(x, bound, status, J, B)
        # signals at the final time (stage-0 evaluation at t = T; the delay line is not
        # advanced further because this evaluation is never integrated)
        if n_steps % stride == 0:
            t = n_steps * h
            seg = _segment(ts, t, seg)
            _load_at(t, ts, lv, lm, seg, pl)
            bufc = buf.copy()
            rhs(x, c, pl, t, n_steps, 0, ainfo, uinfo, linfo, dinfo, sinfo, rules, sig, k, w, bufc, B)
            for r in range(n_sig):
                for b in range(nb_):
                    rec[n_rec - 1, r, b0 + b] = np.nan if status[b] == 1 else sig[r, b]
        for b in range(nb_):
            stout[b0 + b] = status[b]
            for r in range(N_OBJ):
                Jout[b0 + b, r] = np.inf if status[b] == 1 else J[r, b]
    return rec, Jout, stout
