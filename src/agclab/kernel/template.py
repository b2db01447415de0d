"""The module template of the simulator kernels: :func:`generate_source`.

Why generate code: a population is advanced a block of :data:`~agclab.kernel.lanes.BLOCK`
candidates at a time, and the fastest loop over a block is one whose body is
straight-line scalar code: every state, coefficient and signal a local variable,
every index a literal, every structural constant folded in.  LLVM then turns the
loop over the block into SIMD code (one candidate per lane) with no gathers and no
branches.  Writing that body by hand for every topology is impossible; generating it
from the :class:`~agclab.compiled.CompiledSystem` is easy.

One emitted RK4 stage (:mod:`agclab.kernel.rk4`) makes every kernel of a system, ``sim``
(batched: objectives only; threads over blocks), ``sim_rec`` (trajectories: every
signal recorded) and ``sim_rec_sparse`` (a strided record: ``sim``'s stage, the signals on
recorded steps only), so they cannot drift apart.  This module writes the module around
them: the helpers compiled with it (select, exponential-RK4 weights, aligned allocation),
the loops over blocks, steps and stages, the check points and the packing of the running
candidates.
"""

from __future__ import annotations

import os

from ..objectives import N_OBJECTIVES
from .emit import Emitter
from .lanes import SUB_BLOCK, RunColumn, Status
from .linblock import lin_module, lin_pass_loop
from .rk4 import (ETD_THRESHOLD, decay_pass, decay_runs, decay_update, emit_sample, emit_signal_pass,
                  emit_stage, emit_step_fused, emit_update)

__all__ = ["generate_source", "FUSE_MAX_OPS_PER_STATE", "FUSE_MAX_DECAYS", "WORK_OFFSET_BYTES", "ALIGN_STACK"]

#: LLVM fast-math flags of every kernel, as source text (a fixed order: the module's hash
#: names its cache file): no 'nnan'/'ninf', so divergence tests see NaN and inf.
_FASTMATH = "{'nsz', 'arcp', 'contract', 'afn', 'reassoc'}"

#: Systems with at most this many operations per state in their right-hand side run a whole
#: RK4 step per loop body (emit_step_fused).  Linear loops (I, PI, PID, FACTS, units, GRC)
#: have 5-6 and are bound by loads and stores, which fusing removes (1.2-1.9x measured,
#: docs/tuning.md); fuzzy loops have 12-42 and are bound by arithmetic (no gain).
FUSE_MAX_OPS_PER_STATE = float(os.environ.get("AGCLAB_FUSE_MAX_OPS_PER_STATE", "10"))

#: ... and at most this many decaying states (:func:`agclab.components.expr.decay`).  A
#: fused step keeps eight values per decaying state live across its four stages and loads
#: six exponential-RK4 weights per state and lane; with the 69 of an FOPID + IPFC loop (36
#: of a TID) LLVM leaves the loop body scalar (no packed arithmetic in its machine code),
#: and the stage loop, whose decay pass is a few long vectorised loops over the decaying
#: states' rows, runs 1.6x faster (FOPID; 1.4x TID) and compiles in about half the time
#: (docs/benchmarks.md, 2026-12-24).  The PIDN's three filter states stay fused.
FUSE_MAX_DECAYS = int(os.environ.get("AGCLAB_FUSE_MAX_DECAYS", "8"))

#: Byte offset of the kernels' work arrays from a 64-byte boundary (a cache line and one
#: AVX-512 vector).  0, the default, aligns them: a row of 16 lanes is then exactly two
#: cache lines and no vector load or store splits a line.  numba's own allocation (what the
#: kernels used before) lands 0, 16, 32 or 48 bytes past a boundary depending on the heap's
#: state, and the stage loop ran up to 1.6x slower from one process to the next because of
#: it (measured in benchmarks/bench_linear_kernels.py --offsets).  ``None`` restores
#: numba's allocation; a multiple of 8 below 64 misaligns on purpose (benchmarks only).
WORK_OFFSET_BYTES: int | None = 0

#: Realign the kernels' stack frames to 64 bytes (agclab._jit.stack_align64), so that the
#: vector registers LLVM spills in the large loop bodies land on whole cache lines; without
#: it the spill slots' alignment follows the caller's stack, which moves between processes.
ALIGN_STACK = os.environ.get("AGCLAB_ALIGN_STACK", "1") != "0"

_ALIGN_SOURCE = '''
@njit(cache=True, nogil=True)
def _zeros_aligned(n):
    """n zeros starting OFFSET bytes past a 64-byte boundary."""
    raw = np.zeros(n + 16)
    off = ((64 - raw.ctypes.data % 64) % 64) // 8 + OFFSET // 8
    return raw[off:off + n]
'''


def _work_alloc(n: str, shape: str | None = None) -> str:
    """Source of a zeroed work array of ``n`` float64 (an expression), reshaped to
    ``shape``, allocated as WORK_OFFSET_BYTES says."""
    off = WORK_OFFSET_BYTES
    if off is None:
        return f"np.zeros({shape or n})"
    if off not in (0, 8, 16, 24, 32, 40, 48, 56):
        raise ValueError(f"WORK_OFFSET_BYTES = {off!r}: use None or a multiple of 8 in [0, 56]")
    # np.int64(): a constant size would be typed Literal[int] and compile a second signature
    # of _zeros_aligned beside the batched kernels' run-time sizes
    return f"_zeros_aligned(np.int64({n}))" + (f".reshape({shape})" if shape else "")


_SEL_SOURCE = '''
@njit(cache=True, error_model='numpy')
def _sel(c, a, b):
    return a if c else b
'''


#: The exponential-RK4 weights of x' = -rate x + n over a step h (Cox and Matthews 2002, in
#: the phi-function form of Krogstad 2005), written into a generated module that has decays.
_ETD_SOURCE = '''
@njit(cache=True, error_model='numpy')
def _phi(z):
    """phi_1, phi_2, phi_3 of z (<= 0): their series for |z| < 1 (no cancellation), else
    the closed forms."""
    if abs(z) < 1.0:
        p1 = 0.0
        p2 = 0.0
        p3 = 0.0
        t = 1.0
        for j in range(30):
            p1 += t / _FACT[j + 1]
            p2 += t / _FACT[j + 2]
            p3 += t / _FACT[j + 3]
            t *= z
        return p1, p2, p3
    e = np.exp(z)
    return (e - 1.0) / z, (e - 1.0 - z) / (z * z), (e - 1.0 - z - 0.5 * z * z) / (z * z * z)


@njit(cache=True, error_model='numpy')
def _etd(rate, h):
    """For x' = -rate x + n over a step h: E = exp(-r h/2), E2 = exp(-r h),
    Q = (h/2) phi1(-r h/2), f1 = h (phi1 - 3 phi2 + 4 phi3), f2 = h (phi2 - 2 phi3),
    f3 = h (4 phi3 - phi2), and rate - r, where r = rate above the threshold, else 0."""
    r = rate if rate * h > THRESHOLD else 0.0
    z = -r * h
    q1, q2, q3 = _phi(0.5 * z)
    p1, p2, p3 = _phi(z)
    return (np.exp(0.5 * z), np.exp(z), 0.5 * h * q1, h * (p1 - 3.0 * p2 + 4.0 * p3),
            h * (p2 - 2.0 * p3), h * (4.0 * p3 - p2), rate - r)


_FACT = np.array([float(np.prod(np.arange(1, k + 1))) for k in range(40)])
'''


def _kernel_head(name: str, sig_tail: str, B: int, doc: str) -> list[str]:
    """The first lines of a kernel: the decorator, the signature every kernel shares (plus
    the sampled AGC's ``sig_tail``), its docstring and the step constants."""
    return [
        "@njit(cache=True, nogil=True, fastmath=_FM, error_model='numpy', boundscheck=False)",
        f"def {name}(coef, TS, LV, LM, h, n_steps, thr, obj, bound, df_limit, check_every, stride, REC, Jout, "
        f"stout{sig_tail}):",
        f'    """{doc}; see agclab.codegen."""',
        *(["    stack_align64()"] if ALIGN_STACK else []),
        f"    B = {B}",
        "    P = coef.shape[1]",
        "    n_coef = coef.shape[0]",
        "    n_seg = TS.shape[0]",
        "    half = 0.5 * h",
        "    h6 = h / 6.0",
    ]


def generate_source(cs, dt: float) -> str:
    """Python source of the kernels of ``cs`` at time step ``dt`` (delays in whole steps).

    Kernels with one body, all built from the same emitted stage:

    * ``sim`` (``stride = 0``): the batched mode, objectives and status only; its stage
      stores no signals (34 % faster on FPID + IPFC than storing them), and at every check
      point it packs the candidates still running into the fewest blocks, so candidates
      that passed their thresholds or diverged stop costing time;
    * ``sim_o0`` ... ``sim_o4``: ``sim`` integrating one objective only (the tuning
      path: the other four columns of ``Jout`` are left 0);
    * ``sim_rec`` (``stride >= 1``): also writes every signal into ``REC`` every
      ``stride`` steps (steps 0, stride, ... <= n_steps; the trajectory mode); its stage
      stores every signal into the work array at every stage of every step (a test in
      the lane loop would stop vectorisation), so it costs the same at any stride;
    * ``sim_rec_sparse`` (the same arguments and rows; what
      :func:`agclab.simulate.record_trajectories` runs with ``sparse=True`` from a kernel
      stride of :data:`agclab.simulate.SPARSE_MIN_STRIDE`: the CPS1 scores, stride 200): ``sim``'s stage,
      which stores no signal, on every step, and on recorded steps only, before the
      stages, a signal pass (:func:`emit_signal_pass`) that writes nothing the
      integration reads.  Its integration is ``sim``'s stage loop to the bit; against
      ``sim_rec`` it agrees to rounding, not to the bit (fast-math compiles the stage
      differently with the stores; tests/test_sparse_recording.py).

    numba compiles each on its first call, so a tuning run never pays for ``sim_rec`` and
    a stride-1 ``agclab simulate`` never for ``sim_rec_sparse``.
    """
    em = Emitter(cs, dt, blocks=True)
    stage_plain = emit_stage(em, " " * 20, record=False)
    stage_only = [emit_stage(em, " " * 20, record=False, only=k) for k in range(N_OBJECTIVES)]
    stage_rec = emit_stage(em, " " * 20, record=True)
    signal_pass = emit_signal_pass(em, " " * 20)
    update = emit_update(em, " " * 16)
    update_only = [emit_update(em, " " * 16, only=k) for k in range(N_OBJECTIVES)]
    # small systems (linear controllers) run a whole step per loop body: their stage loop is
    # bound by loads and stores, not arithmetic
    # (linear blocks, linblock, run in the stage loop's passes: a system with one is not fused)
    fuse = (em.graph.ops_per_state() <= FUSE_MAX_OPS_PER_STATE
            and len(em.graph.decays) <= FUSE_MAX_DECAYS and not em.blocks)
    fused_plain = emit_step_fused(em, " " * 20) if fuse else None
    fused_only = [(emit_step_fused(em, " " * 20, only=k) if fuse else None) for k in range(N_OBJECTIVES)]
    sampled = em.graph.sampled
    # a sampled AGC: the sampling instant (before the stages of every step k T_s / h), and
    # the held values every stage reads; the kernels take the period in steps, agc_steps,
    # as a last argument (one compiled kernel serves every period)
    sample_pre, sample_body = emit_sample(em, "") if sampled else ([], [])
    coef_loads = [f"c{r} = {em.w(r)}" for r in sorted(em.used)]
    coef_loads += [f"{nm} = {em.w(em.held_row(nm))}" for nm in em.held]
    delays = list(em.delays)
    sig_tail = ", agc_steps" if sampled else ""

    def sampling(ind_, lanes):
        """The sampling instant's lines at indentation ``ind_`` (empty when continuous)."""
        if not sampled:
            return []
        return [f"{ind_}if step % agc_steps == 0:",
                *[f"{ind_}    {ln}" for ln in sample_pre],
                f"{ind_}    for b in range({lanes}):",
                *[f"{ind_}        {ln}" for ln in sample_body]]
    n_buf = max(1, len(delays))
    dmax = max([1] + delays)
    ind = " " * 12
    # the generated text still names agclab.codegen, this package's former home: a new name
    # would re-key every cached kernel (and tests/golden/sources.json); it changes with the
    # next change of the generated code
    src = [
        '"""Generated by agclab.codegen for one compiled system; do not edit."""',
        "import numpy as np",
        "from numba import njit",
        "",
        f"_FM = {_FASTMATH}  # no 'nnan'/'ninf': divergence tests see NaN",
        _SEL_SOURCE,
        *([f"THRESHOLD = {ETD_THRESHOLD!r}", _ETD_SOURCE] if em.graph.decays else []),
        *([f"DECAY_ROW = np.array({[em.decay_row(i) for i, _ in em.decays]!r}, dtype=np.int64)",
           # the stage loop's decay pass and update index the block's work array with these
           # unsigned element offsets (row times B): see decay_pass
           f"DECAY_XX = np.array({[(em.oX + i) * em.B for i, _ in em.decays]!r}, dtype=np.uint64)",
           "DECAY_RUNS = np.array({!r}, dtype=np.uint64)".format(
               [[{RunColumn.FIELD_E: (em.oE + j) * em.B, RunColumn.XS: (em.oXS + i) * em.B,
                  RunColumn.A: (em.oA + i) * em.B, RunColumn.X: (em.oX + i) * em.B,
                  RunColumn.LENGTH: n * em.B}[c] for c in RunColumn]
                for j, i, n in decay_runs(em)]), ""]
          if em.decays else []),
        *([_ALIGN_SOURCE.replace("OFFSET", str(WORK_OFFSET_BYTES))] if WORK_OFFSET_BYTES is not None else []),
        *lin_module(em),
        *(["from agclab._jit import stack_align64", ""] if ALIGN_STACK else []),
        "",
        "",
    ]

    def loads_at(ind_, tvar):
        """The load columns at time ``tvar``, interpolated in the current segment."""
        return [f"{ind_}ld{a} = (LV[seg, {a}] + LM[seg, {a}] * ({tvar} - TS[seg])) if seg >= 0 else 0.0"
                for a in range(cs.n_load_columns)]

    def copy_out(ind_):
        """A recorded step's signals from their rows of W into REC (NaN for a diverged lane)."""
        return [f"{ind_}for r in range({cs.n_signals}):",
                f"{ind_}    for b in range(B):",
                f"{ind_}        REC[ri, r, b0 + b] = W[({em.oS} + r) * B + b] if ST[b] != {Status.DIVERGED:d} else np.nan"]

    def function(name, stage, rec, sparse=False):
        return [
        *_kernel_head(name, sig_tail, em.B, "Advance P candidates (columns of coef) block by block"),
        "    recording = stride > 0",
        "    n_rec = (n_steps // stride + 1) if recording else 0",
        "    for blk in range((P + B - 1) // B):",
        "        b0 = blk * B",
        "        nb = min(B, P - b0)",
        f"        W = {_work_alloc(str(em.size * em.B))}",
        "        for r in range(n_coef):",
        "            for b in range(B):",
        "                W[r * B + b] = coef[r, b0 + min(b, nb - 1)]",
        *(["        for b in range(B):"] + em.decay_init(" " * 12, "W[{row} * B + b]")
          + ([" " * 12 + "_lin_setup(W, b, h)"] if em.blocks else [])
          if em.graph.decays else []),
        "        ST = np.zeros(B, dtype=np.int8)",
        *(["        NRD = np.zeros(B)"] if em.graph.decays else []),
        f"        BUF = {_work_alloc(f'{n_buf * dmax * 4} * B', f'({n_buf}, {dmax}, 4, B)')}",
        "        TH = np.empty(B)",
        "        for b in range(B):",
        "            TH[b] = thr[b0 + min(b, nb - 1)]",
        "        seg = -1",
        "        for step in range(n_steps + (1 if recording else 0)):",
        "            last = step == n_steps  # recording only: signals at t = T, no integration",
        "            ri = (step // stride) if recording else 0",
        "            record = recording and step % stride == 0",
        f"{ind}t0 = step * h",
        f"{ind}while seg + 1 < n_seg and TS[seg + 1] <= t0 + 1e-9:",
        f"{ind}    seg += 1",
        *[f"{ind}slot{j} = step % {d}" for j, d in enumerate(delays)],
        *sampling(ind, "B"),
        # sim_rec_sparse: the signals of a recorded step, from the step's start state, by a
        # pass with no side effects before the stages (see emit_signal_pass)
        *([f"{ind}if record:",
           *loads_at(f"{ind}    ", "t0"),
           f"{ind}    for b in range(B):",
           *[f"{ind}        {ln}" for ln in coef_loads],
           *signal_pass,
           *copy_out(f"{ind}    ")]
          if sparse else []),
        f"{ind}for st in range(4):",
        f"{ind}    if last and st > 0:",
        f"{ind}        break",
        f"{ind}    tq = t0 if st == 0 else (t0 + h if st == 3 else t0 + half)",
        f"{ind}    wt = 0.0 if last else (h6 if (st == 0 or st == 3) else 2.0 * h6)",
                f"{ind}    aw = 2.0 if (st == 1 or st == 2) else 1.0",
        f"{ind}    nxt = half if st < 2 else (h if st == 2 else 0.0)",
        f"{ind}    rec_now = record and st == 0",
        *loads_at(f"{ind}    ", "tq"),
        f"{ind}    for b in range(B):",
        *[f"{ind}        {ln}" for ln in coef_loads],
        *stage,
        *decay_pass(em, f"{ind}    "),
        # the trajectory kernel runs the blocks' loops (cheap to compile: the first
        # simulate compiles only it), sim_rec_sparse the batched kernels' functions (its
        # integration is sim's to the bit)
        *(lin_pass_loop(em, f"{ind}    ") if not sparse else [f"{ind}    _lin_stage(W, st, np.int64(B))"] if em.blocks else []),
        # sim_rec: the stage's signals sit in rows of W (stored unconditionally: a test
        # inside the loop would stop vectorisation); recorded steps copy them out here
        *([f"{ind}    if rec_now:", *copy_out(f"{ind}        ")] if rec else []),
        f"{ind}if last:",
        f"{ind}    break",
        *decay_update(em, ind, "B", loops=not sparse),
        f"{ind}for b in range(B):",
        *update,
        "            if (step + 1) % check_every == 0:",
        "                alive = 0",
        "                for b in range(B):",
        f"                    if ST[b] == {Status.OK:d}:",
        f"                        if W[({em.oJ} + obj) * B + b] > TH[b]:",
        f"                            ST[b] = {Status.PRUNED:d}",
        "                        else:",
        "                            alive += 1",
        "                if alive == 0 and not recording:",
        "                    break",
        "        for b in range(nb):",
        "            s_ = ST[b]",
        f"            if s_ == {Status.OK:d} and W[({em.oJ} + obj) * B + b] > TH[b]:",
        f"                s_ = {Status.PRUNED:d}",
        "            stout[b0 + b] = s_",
        f"            for r in range({N_OBJECTIVES}):",
        f"                Jout[b0 + b, r] = np.inf if s_ == {Status.DIVERGED:d} else W[({em.oJ} + r) * B + b]",
        "",
        ]

    def _stage_loop(stage, update):
        return [
        "                for st in range(4):",
        "                    tq = t0 if st == 0 else (t0 + h if st == 3 else t0 + half)",
        "                    wt = h6 if (st == 0 or st == 3) else 2.0 * h6",
        "                    aw = 2.0 if (st == 1 or st == 2) else 1.0",
        "                    nxt = half if st < 2 else (h if st == 2 else 0.0)",
        *loads_at(" " * 20, "tq"),
        "                    for b in range(nl):",
        *[f"                        {ln}" for ln in coef_loads],
        *["    " + ln for ln in stage],
        *decay_pass(em, " " * 20),
        *([" " * 20 + "_lin_stage(W, st, nl)"] if em.blocks else []),
        *decay_update(em, " " * 16, "nl"),
        "                for b in range(nl):",
        *["    " + ln for ln in update],
        ]

    def _fused_step(prelude, body):
        return [
        *[f"                {ln}" for ln in prelude],
        "                for b in range(nl):",
        *[f"                    {ln}" for ln in coef_loads],
        *body,
        ]

    def compacting(name, stage, update, fused=None):
        """The batched kernel: each block runs alone from one check point to the next (its
        work array stays in L1), and at every check point the candidates still running are
        packed into the fewest blocks, so those that passed their thresholds (or diverged)
        stop costing time; a part-full last block runs only the SUB-lane groups that hold
        candidates (its loop has a runtime trip count of 8 or 16: half the cost when <= 8
        remain).  Lanes never interact, so a candidate's numbers do not depend on which
        lane or block it runs in."""
        lane_rows = em.size
        sub = SUB_BLOCK
        return [
        *_kernel_head(name, sig_tail, em.B, "Objectives and status of P candidates (columns of coef)"),
        "    nblk = (P + B - 1) // B",
        f"    WA = {_work_alloc(f'nblk * {lane_rows * em.B}', f'(nblk, {lane_rows * em.B})')}",
        "    STA = np.zeros((nblk, B), dtype=np.int8)",
        *(["    NRD = np.zeros(B)"] if em.graph.decays else []),
        f"    BUFA = {_work_alloc(f'nblk * {n_buf * dmax * 4} * B', f'(nblk, {n_buf}, {dmax}, 4, B)')}",
        "    THA = np.empty((nblk, B))",
        "    IDX = np.empty((nblk, B), dtype=np.int64)  # candidate of each lane, -1: none",
        "    for blk in range(nblk):",
        "        b0 = blk * B",
        "        nb = min(B, P - b0)",
        "        for b in range(B):",
        "            src = b0 + min(b, nb - 1)  # padding lanes repeat the last candidate",
        "            IDX[blk, b] = b0 + b if b < nb else -1",
        "            THA[blk, b] = thr[src]",
        "            for r in range(n_coef):",
        "                WA[blk, r * B + b] = coef[r, src]",
        *em.decay_init(" " * 12, "WA[blk, {row} * B + b]"),
        *([" " * 12 + "_lin_setup(WA[blk], b, h)"] if em.blocks else []),
        "    seg0 = -1",
        "    nact = nblk",
        f"    SUB = {sub}  # lanes of one vectorised sub-block; a block is B // SUB of them",
        "    # the last block may be part full: it runs only the sub-blocks that hold lanes",
        "    ns_last = (P - (nblk - 1) * B + SUB - 1) // SUB",
        "    # each block runs alone from one check point to the next, so its work array",
        "    # stays in L1; lanes never interact, so the order changes no number",
        "    for step0 in range(0, n_steps, check_every):",
        "        step1 = min(step0 + check_every, n_steps)",
        "        for blk in range(nact):",
        "            W = WA[blk]",
        "            ST = STA[blk]",
        "            BUF = BUFA[blk]",
        "            seg = seg0",
        "            nl = B if blk < nact - 1 else ns_last * SUB",
        "            for step in range(step0, step1):",
        "                t0 = step * h",
        "                while seg + 1 < n_seg and TS[seg + 1] <= t0 + 1e-9:",
        "                    seg += 1",
        *[f"                slot{j} = step % {d}" for j, d in enumerate(delays)],
        *sampling(" " * 16, "nl"),
        *(_stage_loop(stage, update) if fused is None else _fused_step(*fused)),
        "        step = step1 - 1",
        "        while seg0 + 1 < n_seg and TS[seg0 + 1] <= step * h + 1e-9:",
        "            seg0 += 1",
        "        if (step + 1) % check_every == 0 or step == n_steps - 1:",
        "            # retire finished lanes (diverged, or above their threshold) ...",
        "            last = step == n_steps - 1",
        "            for blk in range(nact):",
        "                for b in range(B):",
        "                    i = IDX[blk, b]",
        "                    if i < 0:",
        "                        continue",
        "                    s_ = STA[blk, b]",
        f"                    if s_ == {Status.OK:d} and WA[blk, ({em.oJ} + obj) * B + b] > THA[blk, b]:",
        f"                        s_ = {Status.PRUNED:d}",
        f"                    if s_ != {Status.OK:d} or last:",
        "                        stout[i] = s_",
        f"                        for r in range({N_OBJECTIVES}):",
        f"                            Jout[i, r] = np.inf if s_ == {Status.DIVERGED:d} else WA[blk, ({em.oJ} + r) * B + b]",
        "                        IDX[blk, b] = -1",
        "            # ... and pack the running ones into the first blocks: the last running lanes",
        "            # fill the holes, so a check point moves at most one lane per hole",
        "            lo = 0",
        "            hi = nact * B - 1",
        "            while True:",
        "                while lo <= hi and IDX[lo // B, lo % B] >= 0:",
        "                    lo += 1",
        "                while hi > lo and IDX[hi // B, hi % B] < 0:",
        "                    hi -= 1",
        "                if lo >= hi:",
        "                    break",
        "                tb, tl, sb, sl = lo // B, lo % B, hi // B, hi % B",
        f"                for r in range({lane_rows}):",
        "                    WA[tb, r * B + tl] = WA[sb, r * B + sl]",
        "                for a_ in range(BUFA.shape[1]):",
        "                    for d_ in range(BUFA.shape[2]):",
        "                        for s4 in range(4):",
        "                            BUFA[tb, a_, d_, s4, tl] = BUFA[sb, a_, d_, s4, sl]",
        "                STA[tb, tl] = STA[sb, sl]",
        "                THA[tb, tl] = THA[sb, sl]",
        "                IDX[tb, tl] = IDX[sb, sl]",
        "                IDX[sb, sl] = -1",
        "            pos = lo  # lanes below lo run, none from lo on",
        "            nact = (pos + B - 1) // B",
        "            ns_last = (pos - (nact - 1) * B + SUB - 1) // SUB",
        "            if nact == 0:",
        "                break",
        "",
        ]

    src += compacting("sim", stage_plain, update, fused_plain)
    for k, stage_k in enumerate(stage_only):  # numba compiles only the ones called
        src += compacting(f"sim_o{k}", stage_k, update_only[k], fused_only[k])
    src += function("sim_rec", stage_rec, True)
    src += function("sim_rec_sparse", stage_plain, False, sparse=True)
    return "\n".join(src)
