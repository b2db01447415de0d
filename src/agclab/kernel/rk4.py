"""The RK4 pieces of the simulator kernels, emitted for candidate ``b`` of a block.

One RK4 stage (:func:`emit_stage`) with the exponential-RK4 decay pass after its lane loop
(:func:`decay_pass`), the step's update and divergence check (:func:`emit_update`,
:func:`decay_update`), the whole step in one loop body for short right-hand sides
(:func:`emit_step_fused`), the signal pass of a sparse record (:func:`emit_signal_pass`)
and the sampling instant of a sampled AGC (:func:`emit_sample`).  Each returns lines of
source; :mod:`agclab.kernel.template` puts them into the kernels' loops.
"""

from __future__ import annotations

from ..components import expr as E
from ..objectives import Objective
from .emit import Emitter, _leaf, emit_rhs
from .lanes import DecayField as F
from .lanes import RunColumn as R
from .lanes import Status
from .linblock import lin_update_loop

__all__ = ["emit_stage", "emit_signal_pass", "decay_runs", "decay_pass", "emit_step_fused", "emit_check",
           "emit_sample", "emit_update", "decay_update", "ETD_THRESHOLD"]

_MAX_DF = Objective.MAX_DF.index
_EFFORT = Objective.EFFORT.index

#: rate * h above which a decay is integrated exponentially (RK4's stability limit on the
#: negative real axis is 2.785; below the threshold RK4 is stable and, coupled with the
#: other states, the more accurate of the two)
ETD_THRESHOLD = 2.5


def emit_stage(em: Emitter, ind: str, record: bool, only: int | None = None) -> list[str]:
    """Emit one RK4 stage for candidate ``b``: states from ``XS``, derivatives into ``A``.

    The enclosing loop over the stages sets ``tq`` (stage time), ``wt`` (quadrature
    weight h/6 or h/3), ``aw`` (A += aw * k; the update zeroes A, so no stage reads a
    stale accumulator), ``nxt`` (offset of the next stage's input) and the loads
    ``ld{a}``.  With ``record``, the stage-0 signals are stored in the signal rows of
    ``W`` (copied to ``REC`` on recorded steps).  ``only``: integrate that objective
    alone (index into :class:`~agclab.objectives.Objective`), so the stage does not pay
    for the four a tuning run never reads.
    """
    cs = em.cs
    n = cs.n_states
    out: list[str] = []
    L = lambda s: out.append(ind + s)  # noqa: E731
    # a linear block's states are read through its sum's row (linblock), not as stage inputs
    blocked = set(em.lin_states)
    for i in range(n):
        if i not in blocked:
            L(f"s{i} = {em.w(em.oXS + i)}")
    S = [f"s{i}" for i in range(n)]
    K = [f"k{i}" for i in range(n)]
    sg = emit_rhs(em, S, K, out, ind, lawson=True)
    decays = dict(em.decays)
    if record:
        for r, name in enumerate(cs.signal_names):
            L(f"{em.w(em.oS + r)} = {sg[name]}")
    # objective integrals: the RK4 weights at the stage times t, t+h/2, t+h/2, t+h
    for r, expr in _integrals("wt", "tq", ""):
        # the single-objective kernels integrate EFFORT too: without that use of the control
        # signals LLVM may fold their arithmetic differently (fast-math), and the objective
        # would not be the full kernel's to the bit
        if only is None or r == only or r == _EFFORT:
            L(f"{em.w(em.oJ + r)} += {expr}")
    for i in range(n):
        if i in blocked:
            continue
        if i in decays:
            # a decay faster than RK4 can take (rate h > ETD_THRESHOLD, set per candidate at
            # the block's start) is integrated by exponential time differencing RK4 (Cox and
            # Matthews 2002) for x' = -r x + n: stage inputs a = E x + Q n0, b = E x + Q n1,
            # c = E a + Q (2 n2 - n0), x_next = E2 x + f1 n0 + 2 f2 (n1 + n2) + f3 n3.  A slower
            # one has r = 0 here and its decay in n (row rl): then the weights are RK4's.
            # (the stage's n is stored here and decay_pass, a loop over the decaying states
            # after this loop over the lanes, applies the weights: one loop instead of
            # straight-line code per state keeps the kernel short to compile)
            L(f"{em.w(em.decay_row(i, F.N))} = k{i} - {em.w(em.decay_row(i, F.RATE_LEFT))} * s{i}")
            continue
        # A = 0 + k, A + 2k, A + 2k, A + k: the same roundings as keep * A + aw * k
        L(f"{em.w(em.oA + i)} += aw * k{i}")
        L(f"{em.w(em.oXS + i)} = {em.w(em.oX + i)} + nxt * k{i}")
    return out


def emit_signal_pass(em: Emitter, ind: str) -> list[str]:
    """The recorded signals of candidate ``b`` at the start of a step, into the signal rows
    of ``W``: the first stage of :func:`emit_stage` with ``record`` (the same state loads
    from ``XS``, which holds ``X`` at a step's start, and the same right-hand side and
    signal stores), without anything the integration reads: no derivative, accumulator,
    stage-input, objective or decay-row store, and no delay-line write (its reads of
    ``BUF`` at stage 0 come before the stage that writes the slot, so they read what that
    stage reads).  ``sim_rec_sparse`` runs it on recorded steps only, before the stages,
    which are ``sim``'s (no signal stores)."""
    n = em.cs.n_states
    out: list[str] = []
    blocked = set(em.lin_states)  # read through their blocks' sums (row Y: stage 0's)
    for i in range(n):
        if i not in blocked:
            out.append(f"{ind}s{i} = {em.w(em.oXS + i)}")
    S = [f"s{i}" for i in range(n)]
    # only what the signals need (no derivative or objective integrand: less for LLVM to
    # compile and then find dead)
    em.begin(S, out, ind, "", "0")
    roots = [E.Expr("signal", (), s) for s in em.cs.signal_names]
    shared = [e for e in em.count(roots) if not _leaf(e) and em.refs.get(id(e), 0) > 1]
    for e in sorted(shared, key=lambda e: e.seq):
        em.code(e)
    sg = {s: em.code(E.Expr("signal", (), s)) for s in em.cs.signal_names}
    for r, name in enumerate(em.cs.signal_names):
        out.append(f"{ind}{em.w(em.oS + r)} = {sg[name]}")
    return out


def decay_runs(em: Emitter) -> list[tuple[int, int, int]]:
    """``(first decay index j, first state i, length)`` of each stretch of decaying states
    that are consecutive both among the decaying states and in the state vector (an
    Oustaloup operator's sections, with the filter before them: one stretch per area)."""
    runs: list[list[int]] = []
    for j, (i, _) in enumerate(em.decays):
        if runs and runs[-1][1] + runs[-1][2] == i:
            runs[-1][2] += 1
        else:
            runs.append([j, i, 1])
    return [tuple(r) for r in runs]


def decay_pass(em: Emitter, ind: str) -> list[str]:
    """The exponential-RK4 weights of every decaying state at stage ``st`` (see
    :func:`emit_stage`), as one loop per stretch of consecutive decaying states.

    The stage's lane loop stored each decaying state's ``n`` (field ``N`` of its decay rows,
    :class:`~agclab.kernel.lanes.DecayField`); this pass, after that loop, forms from it what
    the straight-line stage used to: the first stage's ``n0`` (field ``N0``), the stage-2
    input ``a`` (field ``STAGE2``), the accumulator
    ``A += w n`` with ``w = f1, 2 f2, 2 f2, f3`` (the first stage assigns ``A = f1 n0``,
    so the update need not zero it) and the next stage's input (none after the last
    stage: the update writes it).  The arithmetic is the same per element; what changes is that a system with many decaying states (the
    66 Oustaloup sections of an FOPID loop) compiles a few loops, not six lines per state.
    Each loop runs over every lane of a stretch of states (:func:`decay_runs`; the rows of
    a field and the ``X``, ``XS`` and ``A`` rows of consecutive states are consecutive), so
    it is long (23 states x ``B`` lanes for an FOPID area) and vectorises with one set of
    overlap checks, not one per state; the lanes past ``nl`` of a part-full block hold no
    candidate, and their numbers are never read.  ``DECAY_RUNS`` (a module constant, one
    row per stretch) holds the offsets in ``W`` of its field ``E`` and of its ``XS``, ``A`` and
    ``X`` rows, and its length, all times ``B``.
    """
    if not em.decays:
        return []
    step = em.n_decays * em.B
    # unsigned offsets and loop index: numba wraps a signed index that may be negative
    # (i < 0: i + n), a select per access that turns every load and store of these loops
    # into scalar code; with uint64 ones they vectorise (docs/benchmarks.md, 2026-12-24)
    # a local per field: w<field>_ (field E is the run's own offset, r_)
    w = {f: ("r_" if f is F.E else f"w{int(f)}_") for f in F}
    rows = [f"    {w[f]} = r_ + np.uint64({f * step})" for f in (F.Q, F.F1, F.F2, F.F3, F.N0, F.STAGE2, F.N)]
    e, q, f1, f2, f3, n0, a, n = (w[f] for f in (F.E, F.Q, F.F1, F.F2, F.F3, F.N0, F.STAGE2, F.N))
    lines = [
        "for q_ in range(DECAY_RUNS.shape[0]):",
        f"    {e} = DECAY_RUNS[q_, {R.FIELD_E:d}]",
        *rows,
        f"    xs_ = DECAY_RUNS[q_, {R.XS:d}]",
        f"    xa_ = DECAY_RUNS[q_, {R.A:d}]",
        f"    xx_ = DECAY_RUNS[q_, {R.X:d}]",
        f"    m_ = DECAY_RUNS[q_, {R.LENGTH:d}]",
        "    if st == 0:",
        "        for b in range(m_):",
        f"            k_ = W[{n} + b]",
        f"            W[{n0} + b] = k_",
        f"            W[xa_ + b] = W[{f1} + b] * k_",  # A = 0 + f1 n0: no stale A to read
        f"            W[xs_ + b] = W[{e} + b] * W[xx_ + b] + W[{q} + b] * k_",
        "    elif st == 1:",
        "        for b in range(m_):",
        f"            k_ = W[{n} + b]",
        f"            W[{a} + b] = W[xs_ + b]",
        f"            W[xa_ + b] += (2.0 * W[{f2} + b]) * k_",
        f"            W[xs_ + b] = W[{e} + b] * W[xx_ + b] + W[{q} + b] * k_",
        "    elif st == 2:",
        "        for b in range(m_):",
        f"            k_ = W[{n} + b]",
        f"            W[xa_ + b] += (2.0 * W[{f2} + b]) * k_",
        f"            W[xs_ + b] = W[{e} + b] * W[{a} + b] + W[{q} + b] * (2.0 * k_ - W[{n0} + b])",
        "    else:",  # the last stage: the update, not a next stage, reads A
        "        for b in range(m_):",
        f"            W[xa_ + b] += W[{f3} + b] * W[{n} + b]",
    ]
    return [ind + ln for ln in lines]


_STAGE_TIME = ("t0", "t0 + half", "t0 + half", "t0 + h")
_STAGE_WEIGHT = ("h6", "2.0 * h6", "2.0 * h6", "h6")


def _integrals(wt: str, tq: str, tag: str) -> list[tuple[int, str]]:
    """``(column, increment)`` of every integral objective at one stage, as its declaration
    says (:attr:`agclab.objectives.Objective.quadrature`): the quadrature weight ``wt``,
    times the stage time ``tq`` if it is time-weighted, times its integrand's local."""
    out = []
    for obj in sorted(Objective, key=lambda o: o.index):
        q = obj.quadrature
        if q is not None:
            out.append((obj.index, " * ".join([wt] + ([tq] if q.time_weighted else []) + [q.integrand.value + tag])))
    return out


def emit_step_fused(em: Emitter, ind: str, only: int | None = None) -> tuple[list[str], list[str]]:
    """One whole RK4 step for candidate ``b`` in one loop body (the four stages unrolled).

    The stage inputs and the RK4 accumulator stay in registers: per state and step one load
    and one store, instead of three loads and two stores per stage in the stage-loop form,
    which is what bounds the small (linear-controller) kernels.  The arithmetic is the
    stage loop's, in the same order: ``A = k1; A + 2 k2; A + 2 k3; A + k4`` and
    ``x + h/6 A``.  Returns the scalar prelude of a step (stage times, weights, loads) and
    the body.
    """
    cs = em.cs
    n = cs.n_states
    decays = dict(em.decays)
    pre = []
    for t in range(4):
        pre.append(f"tq{t} = {_STAGE_TIME[t]}")
        pre.append(f"wt{t} = {_STAGE_WEIGHT[t]}")
        pre += [f"ld{a}_{t} = (LV[seg, {a}] + LM[seg, {a}] * (tq{t} - TS[seg])) if seg >= 0 else 0.0"
                for a in range(cs.n_load_columns)]
    out: list[str] = []
    L = lambda s_: out.append(ind + s_)  # noqa: E731
    for i in range(n):
        L(f"s{i} = {em.w(em.oX + i)}")
    for i in decays:
        for k, nm in ((F.E, "e"), (F.Q, "q"), (F.F1, "f1"), (F.F2, "f2"), (F.F3, "f3"), (F.RATE_LEFT, "rl")):
            L(f"{nm}{i} = {em.w(em.decay_row(i, k))}")
    xin = [f"s{i}" for i in range(n)]
    for t in range(4):
        K = [f"k{i}_{t}" for i in range(n)]
        emit_rhs(em, xin, K, out, ind, lawson=True, tag=f"_{t}", stage=str(t))
        for r, expr in _integrals(f"wt{t}", f"tq{t}", f"_{t}"):
            if only is None or r == only or r == _EFFORT:  # EFFORT: see emit_stage
                L(f"{em.w(em.oJ + r)} += {expr}")
        nxt = []
        for i in range(n):
            k = f"k{i}_{t}"
            if i in decays:  # exponential RK4, as in emit_stage
                L(f"{k} = {k} - rl{i} * {xin[i]}")
                if t == 0:
                    L(f"n0_{i} = {k}")
                    L(f"a{i} = f1{i} * {k}")
                    nxt.append(f"e{i} * s{i} + q{i} * {k}")
                elif t == 1:
                    L(f"as{i} = {xin[i]}")
                    L(f"a{i} += 2.0 * f2{i} * {k}")
                    nxt.append(f"e{i} * s{i} + q{i} * {k}")
                elif t == 2:
                    L(f"a{i} += 2.0 * f2{i} * {k}")
                    nxt.append(f"e{i} * as{i} + q{i} * (2.0 * {k} - n0_{i})")
                else:
                    L(f"a{i} += f3{i} * {k}")
                continue
            if t == 0:
                L(f"a{i} = 0.0 + 1.0 * {k}")
            else:
                L(f"a{i} = a{i} + {'2.0' if t < 3 else '1.0'} * {k}")
            if t < 3:
                nxt.append(f"s{i} + {'h' if t == 2 else 'half'} * {k}")
        if t < 3:
            for i in range(n):
                L(f"y{i}_{t} = {nxt[i]}")
            xin = [f"y{i}_{t}" for i in range(n)]
    # x_next, the divergence test, the running maximum of |df|
    for i in range(n):
        if i in decays:
            L(f"n{i} = {em.w(em.decay_row(i, F.E2))} * s{i} + a{i}")
        else:
            L(f"n{i} = s{i} + h6 * a{i}")
    out += emit_check(em, ind, only)
    return pre, out


def _max_chain(r: str, states) -> str:
    """``max(max(r, |n_i|), |n_j|) ...``: two-argument maxima, which vectorise (numba's
    many-argument ``max`` is a loop that does not)."""
    acc = r
    for i in states:
        acc = f"max({acc}, abs(n{i}))"
    return acc


def emit_check(em: Emitter, ind: str, only: int | None) -> list[str]:
    """The divergence test and MAX_DF on the new state ``n{i}``, and its store."""
    n = em.cs.n_states
    out = []
    dfs = em.cs.frequency_states
    if dfs and (only is None or only == _MAX_DF):
        r = em.w(em.oJ + _MAX_DF)
        out.append(f"{ind}{r} = {_max_chain(r, dfs)}")
    out.append(f"{ind}nrm = " + " + ".join(f"abs(n{i})" for i in range(n)))
    out.append(f"{ind}dfm = " + (" + ".join(f"(0.0 if abs(n{i}) <= df_limit else 1.0)" for i in dfs) or "0.0"))
    out.append(f"{ind}bad = (not (nrm < bound)) | (dfm > 0.0) | (ST[b] == {Status.DIVERGED:d})")
    out.append(f"{ind}ST[b] = {Status.DIVERGED:d} if bad else ST[b]")
    for i in range(n):
        out.append(f"{ind}{em.w(em.oX + i)} = n{i}")
    return out


def emit_sample(em: Emitter, ind: str) -> tuple[list[str], list[str]]:
    """The sampling instant of a sampled AGC, for candidate ``b`` (``docs/sampled-agc.md``).

    At t_k = k T_s, before the step's RK4 stages: every held controller input is set to
    its live value at t_k (from the step's start state ``X`` and the loads at ``t0``),
    then every controller output is computed from the controller's states at t_k and
    those inputs, and both are stored in the held rows of the work array, where the
    stages read them until the next instant (zero-order hold).  Returns the scalar
    prelude (the loads at ``t0``: ``ld<a>_h``) and the body.
    """
    cs = em.cs
    g = em.graph
    saved_used = em.used
    em.used = set()
    out: list[str] = []
    L = lambda s_: out.append(ind + s_)  # noqa: E731
    em.begin([em.w(em.oX + i) for i in range(cs.n_states)], out, ind, tag="_h", stage="0")
    roots = [e for _, e in g.held_inputs] + [e for _, e in g.held_outputs]
    reached = em.count(roots)
    # a live input reading a held output (a unit with a feedthrough) reads the value held so far
    outs = {nm for nm, _ in g.held_outputs}
    for nm in sorted({n.value for n in reached if n.op == "input" and n.value in outs}):
        L(f"{nm} = {em.w(em.held_row(nm))}")
    for nm, e in g.held_inputs:
        L(f"{nm} = {em.code(e)}")
        L(f"{em.w(em.held_row(nm))} = {nm}")
    for nm, e in g.held_outputs:
        L(f"{em.w(em.held_row(nm))} = {em.code(e)}")
    loads = sorted({n.value for n in reached if n.op == "load"})
    pre = [f"ld{a}_h = (LV[seg, {a}] + LM[seg, {a}] * (t0 - TS[seg])) if seg >= 0 else 0.0" for a in loads]
    body = [f"{ind}c{r} = {em.w(r)}" for r in sorted(em.used)] + out
    em.used = saved_used
    return pre, body


def emit_update(em: Emitter, ind: str, only: int | None = None) -> list[str]:
    """Emit x += h/6 (k1 + 2 k2 + 2 k3 + k4), the divergence check and the running maximum
    of |df| (objective MAX_DF) for candidate ``b``."""
    n = em.cs.n_states
    # the linear blocks' states are decaying states updated by their own pass (linblock)
    decays = dict(em.decays) | {i: None for i in em.lin_states}
    # the decaying states were updated by decay_update before this loop over the lanes
    # (their 1-norm is in NRD); the frequency states read here are never among them in
    # practice, but read the updated value if one is
    out = [(f"{ind}n{i} = {em.w(em.oX + i)}" if i in decays
            else f"{ind}n{i} = {em.w(em.oX + i)} + h6 * {em.w(em.oA + i)}")
           for i in range(n) if i not in decays or i in em.cs.frequency_states]
    dfs = em.cs.frequency_states
    if dfs and (only is None or only == _MAX_DF):
        r = em.w(em.oJ + _MAX_DF)
        out.append(f"{ind}{r} = {_max_chain(r, dfs)}")
    # divergence: the 1-norm of the state (NaN and inf propagate through the sum)
    out.append(f"{ind}nrm = " + " + ".join((["NRD[b]"] if decays else [])
                                             + [f"abs(n{i})" for i in range(n) if i not in decays]))
    # ... and a frequency deviation no power system survives (|df_i| > df_limit Hz)
    dfs = em.cs.frequency_states
    out.append(f"{ind}dfm = " + (" + ".join(f"(0.0 if abs(n{i}) <= df_limit else 1.0)" for i in dfs) or "0.0"))
    out.append(f"{ind}bad = (not (nrm < bound)) | (dfm > 0.0) | (ST[b] == {Status.DIVERGED:d})")
    out.append(f"{ind}ST[b] = {Status.DIVERGED:d} if bad else ST[b]")
    # a diverged lane is flagged, not reset: it runs on (to inf or NaN, which cost no
    # more than finite numbers) until the next check point retires it, and its numbers
    # are never reported (+inf objectives, NaN signals)
    for i in range(n):
        if i in decays:
            continue
        out.append(f"{ind}{em.w(em.oX + i)} = n{i}")
        out.append(f"{ind}{em.w(em.oXS + i)} = n{i}")
        out.append(f"{ind}{em.w(em.oA + i)} = 0.0")
    return out


def decay_update(em: Emitter, ind: str, lanes: str, loops: bool = False) -> list[str]:
    """The step's update of every decaying state, ``x = E2 x + A`` (exponential RK4), as
    one loop per stretch of consecutive decaying states (as :func:`decay_pass`), before the
    lane loop of :func:`emit_update`; their 1-norm, summed in the states' order, goes to
    ``NRD`` (that update's divergence test adds it).  ``A`` is not zeroed: the first stage's
    pass assigns it.  The linear blocks' states follow (``_lin_step``,
    :func:`agclab.kernel.linblock.lin_update`, which adds theirs to ``NRD``; with ``loops``,
    the loops of :func:`~agclab.kernel.linblock.lin_update_loop` instead, for ``sim_rec``)."""
    # the lane count as an int64 even where it is the constant B (sim_rec_sparse): a literal
    # would be typed Literal[int] and compile _lin_step a second time beside the batched kernels'
    step = [f"{ind}_lin_step(W, NRD, np.int64({lanes}))"]
    blocks = (lin_update_loop(em, ind) if loops else step) if em.blocks else []
    if not em.decays:
        return [f"{ind}for b in range({lanes}):", f"{ind}    NRD[b] = 0.0", *blocks] if em.blocks else []
    lines = [
        "for q_ in range(DECAY_RUNS.shape[0]):",  # unsigned indices: see decay_pass
        f"    w{F.E2:d}_ = DECAY_RUNS[q_, {R.FIELD_E:d}] + np.uint64({F.E2 * em.n_decays * em.B})",
        f"    xs_ = DECAY_RUNS[q_, {R.XS:d}]",
        f"    xa_ = DECAY_RUNS[q_, {R.A:d}]",
        f"    xx_ = DECAY_RUNS[q_, {R.X:d}]",
        f"    for b in range(DECAY_RUNS[q_, {R.LENGTH:d}]):",
        f"        n_ = W[w{F.E2:d}_ + b] * W[xx_ + b] + W[xa_ + b]",
        "        W[xx_ + b] = n_",
        "        W[xs_ + b] = n_",
        f"for b in range({lanes}):",
        "    NRD[b] = 0.0",
        f"nu_ = np.uint64({lanes})",
        "for j_ in range(DECAY_XX.shape[0]):",
        "    xx_ = DECAY_XX[j_]",
        "    for b in range(nu_):",
        "        NRD[b] += abs(W[xx_ + b])",
    ]
    return [ind + ln for ln in lines] + blocks
