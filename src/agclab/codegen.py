"""Generate the simulator kernels of one compiled system.

Why generate code: a population is advanced a block of :data:`~agclab.lanes.BLOCK`
candidates at a time, and the fastest loop over a block is one whose body is
straight-line scalar code: every state, coefficient and signal a local variable,
every index a literal, every structural constant folded in.  LLVM then turns the
loop over the block into SIMD code (one candidate per lane) with no gathers and no
branches.  Writing that body by hand for every topology is impossible; generating it
from the :class:`~agclab.compiled.CompiledSystem` is easy.

The equations live in the components (:mod:`agclab.components`); :func:`system_graph`
traces every placed block once into one expression graph, and :func:`emit_rhs` walks it
into straight-line code.  One emitted RK4 stage makes every kernel of a system, ``sim``
(batched: objectives only; threads over blocks), ``sim_rec`` (trajectories: every
signal recorded) and ``sim_rec_sparse`` (a strided record: ``sim``'s stage, the signals on
recorded steps only), so they cannot drift apart.  The generated module is written to a
cache folder named by the hash of its source and imported from there, so numba's
on-disk cache works across processes.
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Sequence

from . import lanes
from .compiled import CompiledSystem
from .components import expr as E
from .errors import ComponentError
from .graph import Graph, system_graph
from .objectives import N_OBJECTIVES, Objective

_MAX_DF = Objective.MAX_DF.index
_EFFORT = Objective.EFFORT.index

__all__ = ["generate_source", "get_kernels", "cache_dir", "flc_kernel", "system_graph", "Emitter",
           "emit_rhs"]

#: LLVM fast-math flags of every kernel, as source text (a fixed order: the module's hash
#: names its cache file): no 'nnan'/'ninf', so divergence tests see NaN and inf.
_FASTMATH = "{'nsz', 'arcp', 'contract', 'afn', 'reassoc'}"

_CACHE: dict[str, object] = {}


def cache_dir() -> Path:
    """Folder for generated kernel modules (``$AGCLAB_CACHE`` or ``~/.cache/agclab``)."""
    root = os.environ.get("AGCLAB_CACHE")
    if root:
        p = Path(root)
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        p = Path(base) / "agclab"
    p = p / "kernels"
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError:
        p = Path(tempfile.gettempdir()) / "agclab-kernels"
        p.mkdir(parents=True, exist_ok=True)
    return p


def _lit(v: float) -> str:
    if math.isinf(v):
        return "np.inf" if v > 0 else "-np.inf"
    if math.isnan(v):
        return "np.nan"
    return repr(float(v))


class Emitter:
    """Turns the graph's expressions into straight-line code for one candidate ``b``.

    Knows which coefficient rows are used (loaded once per lane), gives signals and
    shared sub-expressions local names, and defines each before its first use.
    """

    def __init__(self, cs: CompiledSystem | None, dt: float | None = None, overrides: dict | None = None,
                 conditional: bool = False):
        self.cs = cs
        #: selects as Python conditional expressions (code run as plain Python, where an
        #: unselected branch must not be evaluated: a division by zero there raises) instead
        #: of calls of the kernels' _sel (one basic block for numba, where IEEE arithmetic
        #: never raises)
        self.conditional = conditional
        self.graph = system_graph(cs) if cs is not None else Graph([], {})
        self.dt = dt
        self.overrides = dict(overrides or {})
        self.used: set[int] = set()
        self.delays: list[int] = []        # steps of each delay line (ring buffer)
        self._delay_of: dict[int, int] = {}
        if cs is None:
            return
        # one flat work array per block: coefficients, X, XS (stage input), A (RK4
        # accumulator), J (objectives); literal offsets let LLVM prove the rows disjoint,
        # so the loop over the block vectorises without runtime alias checks
        self.B = lanes.BLOCK
        self.oX = cs.n_coef
        self.oXS = self.oX + cs.n_states
        self.oA = self.oXS + cs.n_states
        self.oJ = self.oA + cs.n_states
        self.oS = self.oJ + N_OBJECTIVES   # signals of the current stage (for recording)
        # per decaying state: E = exp(-rate h/2), E2 = exp(-rate h), Q, f1, f2, f3 (the
        # exponential-RK4 weights), the rate left to RK4 and three scratch rows, field by
        # field (decay_row): a field of consecutive decaying states is one stretch of W
        self.oE = self.oS + cs.n_signals
        self._decay_index = {i: j for j, (i, _) in enumerate(self.graph.decays)}
        self.n_decays = len(self._decay_index)
        # a sampled AGC's held controller inputs, then its held outputs (none when continuous)
        self.oH = self.oE + _DECAY_ROWS * len(self._decay_index)
        self.held = [nm for nm, _ in self.graph.held_inputs + self.graph.held_outputs]
        self.size = self.oH + len(self.held)

    def held_row(self, name: str) -> int:
        """Work-array row of a held controller input or output (sampled AGC)."""
        return self.oH + self.held.index(name)

    def decay_row(self, state: int, field: int = 0) -> int:
        """Row of field ``field`` (0 to :data:`_DECAY_ROWS` - 1) of a decaying state.

        The rows are field-major (field ``k`` of every decaying state, then field ``k + 1``),
        so that the decay pass runs over a stretch of consecutive decaying states as one long
        loop (:func:`_decay_runs`) instead of one loop of ``B`` lanes per state."""
        return self.oE + field * self.n_decays + self._decay_index[state]

    def decay_init(self, ind: str, target: str) -> list[str]:
        """Lines computing the decay factors of lane ``b`` from its coefficients in ``target``
        (``W[...]`` or ``WA[blk, ...]``); needs ``half`` and ``b``."""
        if not self.graph.decays:
            return []
        out = []
        for i, rate in self.graph.decays:
            body: list[str] = []
            self.begin([], body, ind)  # the stages are emitted: this emitter's state is free
            self.count([rate])
            code = self.code(rate)
            loads = [f"{ind}c{r} = {target.format(row=r)}" for r in sorted(_coef_rows(rate))]
            # the rate is stashed in the stage-n row (scratch until the first stage), and one
            # loop over the decaying states computes the factors: one call site, not one per state
            out += loads + body + [f"{ind}{target.format(row=self.decay_row(i, 9))} = {code}"]
        nd = self.n_decays
        rows = ", ".join(target.format(row=f"(r_ + {k * nd})") for k in range(7))
        out += [f"{ind}for j_ in range(DECAY_ROW.shape[0]):",
                f"{ind}    r_ = DECAY_ROW[j_]",
                f"{ind}    {rows} = _etd({target.format(row=f'(r_ + {9 * nd})')}, h)"]
        return out

    def w(self, row: int) -> str:
        """Element ``b`` of row ``row`` of the block's work array."""
        return f"W[{row * self.B} + b]"

    # ------------------------------------------------------------------ one stage
    def begin(self, S: list[str], out: list[str], ind: str, tag: str = "", stage: str = "st"):
        """Start emitting one stage: state names ``S``, lines into ``out``.  ``tag`` is appended
        to every local the stage defines (several stages in one loop body) and ``stage`` is
        the stage index the delay lines use (the loop variable, or a literal)."""
        self.S, self.out, self.ind = S, out, ind
        self.tag, self.stage = tag, stage
        self.names: dict[int, str] = {}
        self.done: set[int] = set()
        self.busy: set[int] = set()
        self.writes: list[tuple[int, E.Expr]] = []
        self.n_tmp = 0
        self.refs: dict[int, int] = {}

    def count(self, roots) -> None:
        """Reference counts over the resolved graph (a node used twice gets a local)."""
        done: set[int] = set()
        stack = list(roots)
        while stack:
            e = stack.pop()
            if id(e) in done:
                continue
            done.add(id(e))
            for c in self._children(e):
                self.refs[id(c)] = self.refs.get(id(c), 0) + 1
                if id(c) not in done:
                    stack.append(c)

    def _children(self, e):
        if e.op == "signal":
            return (self._target(e.value),)
        return E.children(e)

    def _target(self, name: str):
        if name in self.overrides:
            return self.overrides[name]
        try:
            return self.graph.signals[name]
        except KeyError:
            raise ComponentError(f"no block produces the signal {name!r}") from None

    def name(self, e, name: str) -> None:
        """Give ``e`` the local ``name`` (unless it is a leaf or already named)."""
        if not _leaf(e) and id(e) not in self.names:
            self.names[id(e)] = name

    def line(self, s: str) -> None:
        self.out.append(self.ind + s)

    def code(self, e) -> str:
        """The code of ``e`` (a name, a literal or an inline expression), defining what it needs."""
        op = e.op
        if op == "const":
            return _lit(e.value)
        if op == "coef":
            self.used.add(e.value)
            return f"c{e.value}"
        if op == "state":
            return self.S[e.value]
        if op == "load":
            return f"ld{e.value}{self.tag}"
        if op == "input":
            return e.value
        if op == "signal":
            t = self._target(e.value)
            self.name(t, "g_" + "".join(ch if ch.isalnum() else "_" for ch in e.value) + self.tag)
            return self.code(t)
        k = id(e)
        nm = self.names.get(k)
        if nm is None and (self.refs.get(k, 0) > 1 or op == "delay"):
            nm = self.names[k] = f"x{self.tag}_{self.n_tmp}"
            self.n_tmp += 1
        if nm is None:
            return self._inline(e)
        if k not in self.done:
            if k in self.busy:
                raise ComponentError(f"an algebraic loop: {nm} depends on itself (a signal that feeds "
                                     "back without passing through a state)")
            self.busy.add(k)
            body = self._inline(e)
            self.busy.discard(k)
            self.done.add(k)
            if body.isidentifier() and not nm.startswith("k"):
                self.names[k] = nm = body  # an alias: no line
            else:
                self.line(f"{nm} = {body}")
        return self.names[k]

    def _inline(self, e) -> str:
        op = e.op
        if op in ("+", "-", "*", "/"):
            return f"({self.code(e.args[0])} {op} {self.code(e.args[1])})"
        if op == "neg":
            return f"(-{self.code(e.args[0])})"
        if op == "call":
            return f"{e.value}({', '.join(self.code(a) for a in e.args)})"
        if op == "select":
            ca, cb, a, b = e.args
            if self.conditional:
                return f"({self.code(a)} if {self.code(ca)} {e.value} {self.code(cb)} else {self.code(b)})"
            return f"_sel({self.code(ca)} {e.value} {self.code(cb)}, {self.code(a)}, {self.code(b)})"
        if op == "fold":
            first, terms = e.value
            acc = None if first is None else self.code(first)
            for w, t in terms:
                tc = self.code(t)
                if acc is None:
                    acc = tc if w == 1.0 else (f"(-{tc})" if w == -1.0 else f"({_lit(w)} * {tc})")
                elif w == 1.0:
                    acc = f"({acc} + {tc})"
                elif w == -1.0:
                    acc = f"({acc} - {tc})"
                else:
                    acc = f"({acc} + ({_lit(w)} * {tc}))"
            return "0.0" if acc is None else acc
        if op == "decay":  # used as a value: the whole derivative
            rate, rest = e.args
            return f"({self.code(rest)} - ({self.code(rate)} * {self.S[e.value]}))"
        if op == "delay":
            steps = 0 if self.dt is None else int(round(e.value / self.dt))
            if steps <= 0:
                return self.code(e.args[0])
            j = self._delay_of.get(id(e))
            if j is None:
                j = self._delay_of[id(e)] = len(self.delays)
                self.delays.append(steps)
            self.writes.append((j, e.args[0]))
            return f"BUF[{j}, slot{j}, {self.stage}, b]"
        raise ComponentError(f"cannot emit an expression of kind {op!r}")  # pragma: no cover


#: Systems with at most this many operations per state in their right-hand side run a whole
#: RK4 step per loop body (_emit_step_fused).  Linear loops (I, PI, PID, FACTS, units, GRC)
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

#: work-array rows (fields) per decaying state, field-major (see Emitter.decay_row): E, E2,
#: Q, f1, f2, f3, the rate left to RK4, and three scratch rows (the first stage's n, the
#: stage-2 input, this stage's n, which the stage loop's decay pass reads: _decay_pass)
_DECAY_ROWS = 10
#: rate * h above which a decay is integrated exponentially (RK4's stability limit on the
#: negative real axis is 2.785; below the threshold RK4 is stable and, coupled with the
#: other states, the more accurate of the two)
_ETD_THRESHOLD = 2.5

#: The exponential-RK4 weights of x' = -rate x + n over a step h (Cox and Matthews 2002, in
#: the phi-function form of Krogstad 2005), written into a generated module that has decays.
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
    return f"_zeros_aligned({n})" + (f".reshape({shape})" if shape else "")


_SEL_SOURCE = '''
@njit(cache=True, error_model='numpy')
def _sel(c, a, b):
    return a if c else b
'''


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


def _coef_rows(e) -> set[int]:
    return {n.value for n in E.walk([e]) if n.op == "coef"}


def _leaf(e) -> bool:
    return e.op in ("const", "coef", "state", "load", "input", "signal")


def emit_rhs(em: Emitter, S: list[str], K: list[str], out: list[str], ind: str,
             delay_write: bool = True, signals: Sequence[str] | None = None,
             lawson: bool = False, tag: str = "", stage: str = "st") -> dict[str, str]:
    """Emit the closed-loop right-hand side at one RK4 stage.

    Parameters
    ----------
    S : names of the stage's input states;  K : names to assign the derivatives to.
    out : list of lines (appended to);  ind : indentation.
    delay_write : store the controller outputs of this stage in the delay lines.
    signals : the signals to return code for (default: every recorded signal).
    lawson : for a state written as ``decay(rate, rest)``, assign ``rest`` (the part RK4
        integrates; the kernel integrates the decay exactly) instead of the whole derivative.

    Returns
    -------
    dict
        Signal name -> code (a local or a state) holding it at this stage; also the
        objective integrands ``ia`` (sum |ACE|), ``iq`` (sum ACE^2), ``if_`` (sum |df| +
        sum |P_line|) and ``iu`` (sum (u - u_ss)^2, the control effort about the steady
        state) are assigned.
    """
    cs = em.cs
    g = em.graph
    em.begin(S, out, ind, tag, stage)
    sig_names = list(cs.signal_names) if signals is None else list(signals)
    n_a = cs.n_areas
    ace = [E.Expr("signal", (), f"ace{a + 1}") for a in range(n_a)]
    dfs = [E.Expr("signal", (), f"df{a + 1}") for a in range(n_a)]
    pls = [E.Expr("signal", (), ln.label) for ln in cs.system.lines]
    ia = _fold([abs(e) for e in ace])
    iq = _fold([e * e for e in ace])
    if_ = _fold([abs(e) for e in dfs] + [abs(e) for e in pls])
    # EFFORT about the steady state: the control beyond what the net disturbance demands,
    # u_a - u_ss,a with u_ss,a = PL_a - (renewable injection in area a), the control that
    # restores frequency and ACE in steady state (objectives.py)
    iu = _fold([e * e for e in _effort_terms(cs)])
    roots = list(g.derivs) + [ia, iq, if_, iu] + [E.Expr("signal", (), s) for s in sig_names]
    roots_k = [d.args[1] if (lawson and d.op == "decay") else d for d in g.derivs]
    em.count(roots + roots_k)
    for i, d in enumerate(roots_k):
        em.name(d, K[i])
    # define the shared values in the order they were written (each after what it needs)
    shared = [n for n in _reachable(em, roots + roots_k)
              if not _leaf(n) and (id(n) in em.names or em.refs.get(id(n), 0) > 1)]
    for n in sorted(shared, key=lambda n: n.seq):
        em.code(n)
    for i, d in enumerate(roots_k):
        c = em.code(d)
        if c != K[i]:
            em.line(f"{K[i]} = {c}")
    for name, e in (("ia", ia), ("iq", iq), ("if_", if_), ("iu", iu)):
        em.line(f"{name}{tag} = {em.code(e)}")
    sg = {s: em.code(E.Expr("signal", (), s)) for s in sig_names}
    if delay_write:
        for j, e in em.writes:
            em.line(f"BUF[{j}, slot{j}, {stage}, b] = {em.code(e)}")
    return sg


def _effort_terms(cs) -> list:
    """``u_a - u_ss,a`` of every area (see :mod:`agclab.objectives`, EFFORT)."""
    out = []
    for a in range(cs.n_areas):
        d = E.Expr("signal", (), f"u{a + 1}") - E.Expr("load", (), a)
        for j in cs.sources:
            src = cs.system.sources[j]
            if src.area == a:  # its injection covers part of the load
                d = d + E.Expr("signal", (), src.name)
        out.append(d)
    return out


def _reachable(em: Emitter, roots):
    seen: set[int] = set()
    out = []
    stack = list(roots)
    while stack:
        e = stack.pop()
        if id(e) in seen:
            continue
        seen.add(id(e))
        out.append(e)
        stack.extend(em._children(e))
    return out


def _fold(ts):
    out = ts[0] if ts else E.const(0.0)
    for t in ts[1:]:
        out = out + t
    return out


def _emit_stage(em: Emitter, ind: str, record: bool, only: int | None = None) -> list[str]:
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
    for i in range(n):
        L(f"s{i} = {em.w(em.oXS + i)}")
    S = [f"s{i}" for i in range(n)]
    K = [f"k{i}" for i in range(n)]
    sg = emit_rhs(em, S, K, out, ind, lawson=True)
    decays = dict(em.graph.decays)
    if record:
        for r, name in enumerate(cs.signal_names):
            L(f"{em.w(em.oS + r)} = {sg[name]}")
    # objective integrals: the RK4 weights at the stage times t, t+h/2, t+h/2, t+h
    for r, expr in enumerate(("wt * tq * ia", "wt * ia", "wt * tq * iq", "wt * iq", "wt * tq * if_",
                              "wt * iu")):
        # the single-objective kernels integrate EFFORT too: without that use of the control
        # signals LLVM may fold their arithmetic differently (fast-math), and the objective
        # would not be the full kernel's to the bit
        if only is None or r == only or r == _EFFORT:
            L(f"{em.w(em.oJ + r)} += {expr}")
    for i in range(n):
        if i in decays:
            # a decay faster than RK4 can take (rate h > _ETD_THRESHOLD, set per candidate at
            # the block's start) is integrated by exponential time differencing RK4 (Cox and
            # Matthews 2002) for x' = -r x + n: stage inputs a = E x + Q n0, b = E x + Q n1,
            # c = E a + Q (2 n2 - n0), x_next = E2 x + f1 n0 + 2 f2 (n1 + n2) + f3 n3.  A slower
            # one has r = 0 here and its decay in n (row rl): then the weights are RK4's.
            # (the stage's n is stored here and _decay_pass, a loop over the decaying states
            # after this loop over the lanes, applies the weights: one loop instead of
            # straight-line code per state keeps the kernel short to compile)
            L(f"{em.w(em.decay_row(i, 9))} = k{i} - {em.w(em.decay_row(i, 6))} * s{i}")
            continue
        # A = 0 + k, A + 2k, A + 2k, A + k: the same roundings as keep * A + aw * k
        L(f"{em.w(em.oA + i)} += aw * k{i}")
        L(f"{em.w(em.oXS + i)} = {em.w(em.oX + i)} + nxt * k{i}")
    return out


def _emit_signal_pass(em: Emitter, ind: str) -> list[str]:
    """The recorded signals of candidate ``b`` at the start of a step, into the signal rows
    of ``W``: the first stage of :func:`_emit_stage` with ``record`` (the same state loads
    from ``XS``, which holds ``X`` at a step's start, and the same right-hand side and
    signal stores), without anything the integration reads: no derivative, accumulator,
    stage-input, objective or decay-row store, and no delay-line write (its reads of
    ``BUF`` at stage 0 come before the stage that writes the slot, so they read what that
    stage reads).  ``sim_rec_sparse`` runs it on recorded steps only, before the stages,
    which are ``sim``'s (no signal stores)."""
    n = em.cs.n_states
    out: list[str] = []
    for i in range(n):
        out.append(f"{ind}s{i} = {em.w(em.oXS + i)}")
    S = [f"s{i}" for i in range(n)]
    # only what the signals need (no derivative or objective integrand: less for LLVM to
    # compile and then find dead)
    em.begin(S, out, ind, "", "0")
    roots = [E.Expr("signal", (), s) for s in em.cs.signal_names]
    em.count(roots)
    shared = [e for e in _reachable(em, roots) if not _leaf(e) and em.refs.get(id(e), 0) > 1]
    for e in sorted(shared, key=lambda e: e.seq):
        em.code(e)
    sg = {s: em.code(E.Expr("signal", (), s)) for s in em.cs.signal_names}
    for r, name in enumerate(em.cs.signal_names):
        out.append(f"{ind}{em.w(em.oS + r)} = {sg[name]}")
    return out


def _decay_runs(em: Emitter) -> list[tuple[int, int, int]]:
    """``(first decay index j, first state i, length)`` of each stretch of decaying states
    that are consecutive both among the decaying states and in the state vector (an
    Oustaloup operator's sections, with the filter before them: one stretch per area)."""
    runs: list[list[int]] = []
    for j, (i, _) in enumerate(em.graph.decays):
        if runs and runs[-1][1] + runs[-1][2] == i:
            runs[-1][2] += 1
        else:
            runs.append([j, i, 1])
    return [tuple(r) for r in runs]


def _decay_pass(em: Emitter, ind: str) -> list[str]:
    """The exponential-RK4 weights of every decaying state at stage ``st`` (see
    :func:`_emit_stage`), as one loop per stretch of consecutive decaying states.

    The stage's lane loop stored each decaying state's ``n`` (field 9 of its decay rows);
    this pass, after that loop, forms from it what the straight-line stage used to: the
    first stage's ``n0`` (field 7), the stage-2 input ``a`` (field 8), the accumulator
    ``A += w n`` with ``w = f1, 2 f2, 2 f2, f3`` (the first stage assigns ``A = f1 n0``,
    so the update need not zero it) and the next stage's input (none after the last
    stage: the update writes it).  The arithmetic is the same per element; what changes is that a system with many decaying states (the
    66 Oustaloup sections of an FOPID loop) compiles a few loops, not six lines per state.
    Each loop runs over every lane of a stretch of states (:func:`_decay_runs`; the rows of
    a field and the ``X``, ``XS`` and ``A`` rows of consecutive states are consecutive), so
    it is long (23 states x ``B`` lanes for an FOPID area) and vectorises with one set of
    overlap checks, not one per state; the lanes past ``nl`` of a part-full block hold no
    candidate, and their numbers are never read.  ``DECAY_RUNS`` (a module constant, one
    row per stretch) holds the offsets in ``W`` of its field 0 and of its ``XS``, ``A`` and
    ``X`` rows, and its length, all times ``B``.
    """
    if not em.graph.decays:
        return []
    step = em.n_decays * em.B
    # unsigned offsets and loop index: numba wraps a signed index that may be negative
    # (i < 0: i + n), a select per access that turns every load and store of these loops
    # into scalar code; with uint64 ones they vectorise (docs/benchmarks.md, 2026-12-24)
    rows = [f"    w{k}_ = r_ + np.uint64({k * step})" for k in (2, 3, 4, 5, 7, 8, 9)]
    lines = [
        "for q_ in range(DECAY_RUNS.shape[0]):",
        "    r_ = DECAY_RUNS[q_, 0]",
        *rows,
        "    xs_ = DECAY_RUNS[q_, 1]",
        "    xa_ = DECAY_RUNS[q_, 2]",
        "    xx_ = DECAY_RUNS[q_, 3]",
        "    m_ = DECAY_RUNS[q_, 4]",
        "    if st == 0:",
        "        for b in range(m_):",
        "            k_ = W[w9_ + b]",
        "            W[w7_ + b] = k_",
        "            W[xa_ + b] = W[w3_ + b] * k_",  # A = 0 + f1 n0: no stale A to read
        "            W[xs_ + b] = W[r_ + b] * W[xx_ + b] + W[w2_ + b] * k_",
        "    elif st == 1:",
        "        for b in range(m_):",
        "            k_ = W[w9_ + b]",
        "            W[w8_ + b] = W[xs_ + b]",
        "            W[xa_ + b] += (2.0 * W[w4_ + b]) * k_",
        "            W[xs_ + b] = W[r_ + b] * W[xx_ + b] + W[w2_ + b] * k_",
        "    elif st == 2:",
        "        for b in range(m_):",
        "            k_ = W[w9_ + b]",
        "            W[xa_ + b] += (2.0 * W[w4_ + b]) * k_",
        "            W[xs_ + b] = W[r_ + b] * W[w8_ + b] + W[w2_ + b] * (2.0 * k_ - W[w7_ + b])",
        "    else:",  # the last stage: the update, not a next stage, reads A
        "        for b in range(m_):",
        "            W[xa_ + b] += W[w5_ + b] * W[w9_ + b]",
    ]
    return [ind + ln for ln in lines]


_STAGE_TIME = ("t0", "t0 + half", "t0 + half", "t0 + h")
_STAGE_WEIGHT = ("h6", "2.0 * h6", "2.0 * h6", "h6")
_INTEGRANDS = ("wt{t} * tq{t} * ia_{t}", "wt{t} * ia_{t}", "wt{t} * tq{t} * iq_{t}", "wt{t} * iq_{t}",
               "wt{t} * tq{t} * if__{t}", "wt{t} * iu_{t}")


def _emit_step_fused(em: Emitter, ind: str, only: int | None = None) -> tuple[list[str], list[str]]:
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
    decays = dict(em.graph.decays)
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
        for k, nm in ((0, "e"), (2, "q"), (3, "f1"), (4, "f2"), (5, "f3"), (6, "rl")):
            L(f"{nm}{i} = {em.w(em.decay_row(i, k))}")
    xin = [f"s{i}" for i in range(n)]
    for t in range(4):
        K = [f"k{i}_{t}" for i in range(n)]
        emit_rhs(em, xin, K, out, ind, lawson=True, tag=f"_{t}", stage=str(t))
        for r, expr in enumerate(_INTEGRANDS):
            if only is None or r == only or r == _EFFORT:  # EFFORT: see _emit_stage
                L(f"{em.w(em.oJ + r)} += {expr.format(t=t)}")
        nxt = []
        for i in range(n):
            k = f"k{i}_{t}"
            if i in decays:  # exponential RK4, as in _emit_stage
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
            L(f"n{i} = {em.w(em.decay_row(i, 1))} * s{i} + a{i}")
        else:
            L(f"n{i} = s{i} + h6 * a{i}")
    out += _emit_check(em, ind, only)
    return pre, out


def _max_chain(r: str, states) -> str:
    """``max(max(r, |n_i|), |n_j|) ...``: two-argument maxima, which vectorise (numba's
    many-argument ``max`` is a loop that does not)."""
    acc = r
    for i in states:
        acc = f"max({acc}, abs(n{i}))"
    return acc


def _emit_check(em: Emitter, ind: str, only: int | None) -> list[str]:
    """The divergence test and MAX_DF on the new state ``n{i}``, and its store."""
    n = em.cs.n_states
    out = []
    dfs = em.cs.frequency_states
    if dfs and (only is None or only == _MAX_DF):
        r = em.w(em.oJ + _MAX_DF)
        out.append(f"{ind}{r} = {_max_chain(r, dfs)}")
    out.append(f"{ind}nrm = " + " + ".join(f"abs(n{i})" for i in range(n)))
    out.append(f"{ind}dfm = " + (" + ".join(f"(0.0 if abs(n{i}) <= df_limit else 1.0)" for i in dfs) or "0.0"))
    out.append(f"{ind}bad = (not (nrm < bound)) | (dfm > 0.0) | (ST[b] == 1)")
    out.append(f"{ind}ST[b] = 1 if bad else ST[b]")
    for i in range(n):
        out.append(f"{ind}{em.w(em.oX + i)} = n{i}")
    return out


def _emit_sample(em: Emitter, ind: str) -> tuple[list[str], list[str]]:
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
    em.count(roots)
    reached = _reachable(em, roots)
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


def _emit_update(em: Emitter, ind: str, only: int | None = None) -> list[str]:
    """Emit x += h/6 (k1 + 2 k2 + 2 k3 + k4), the divergence check and the running maximum
    of |df| (objective MAX_DF) for candidate ``b``."""
    n = em.cs.n_states
    decays = dict(em.graph.decays)
    # the decaying states were updated by _decay_update before this loop over the lanes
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
    out.append(f"{ind}bad = (not (nrm < bound)) | (dfm > 0.0) | (ST[b] == 1)")
    out.append(f"{ind}ST[b] = 1 if bad else ST[b]")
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


def _decay_update(em: Emitter, ind: str, lanes: str) -> list[str]:
    """The step's update of every decaying state, ``x = E2 x + A`` (exponential RK4), as
    one loop per stretch of consecutive decaying states (as :func:`_decay_pass`), before the
    lane loop of :func:`_emit_update`; their 1-norm, summed in the states' order, goes to
    ``NRD`` (that update's divergence test adds it).  ``A`` is not zeroed: the first stage's
    pass assigns it."""
    if not em.graph.decays:
        return []
    lines = [
        "for q_ in range(DECAY_RUNS.shape[0]):",  # unsigned indices: see _decay_pass
        f"    w1_ = DECAY_RUNS[q_, 0] + np.uint64({em.n_decays * em.B})",
        "    xs_ = DECAY_RUNS[q_, 1]",
        "    xa_ = DECAY_RUNS[q_, 2]",
        "    xx_ = DECAY_RUNS[q_, 3]",
        "    for b in range(DECAY_RUNS[q_, 4]):",
        "        n_ = W[w1_ + b] * W[xx_ + b] + W[xa_ + b]",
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
    return [ind + ln for ln in lines]


def generate_source(cs: CompiledSystem, dt: float) -> str:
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
      stages, a signal pass (:func:`_emit_signal_pass`) that writes nothing the
      integration reads.  Its integration is ``sim``'s stage loop to the bit; against
      ``sim_rec`` it agrees to rounding, not to the bit (fast-math compiles the stage
      differently with the stores; tests/test_sparse_recording.py).

    numba compiles each on its first call, so a tuning run never pays for ``sim_rec`` and
    a stride-1 ``agclab simulate`` never for ``sim_rec_sparse``.
    """
    em = Emitter(cs, dt)
    stage_plain = _emit_stage(em, " " * 20, record=False)
    stage_only = [_emit_stage(em, " " * 20, record=False, only=k) for k in range(N_OBJECTIVES)]
    stage_rec = _emit_stage(em, " " * 20, record=True)
    signal_pass = _emit_signal_pass(em, " " * 20)
    update = _emit_update(em, " " * 16)
    update_only = [_emit_update(em, " " * 16, only=k) for k in range(N_OBJECTIVES)]
    # small systems (linear controllers) run a whole step per loop body: their stage loop is
    # bound by loads and stores, not arithmetic
    fuse = (em.graph.ops_per_state() <= FUSE_MAX_OPS_PER_STATE
            and len(em.graph.decays) <= FUSE_MAX_DECAYS)
    fused_plain = _emit_step_fused(em, " " * 20) if fuse else None
    fused_only = [(_emit_step_fused(em, " " * 20, only=k) if fuse else None) for k in range(N_OBJECTIVES)]
    sampled = em.graph.sampled
    # a sampled AGC: the sampling instant (before the stages of every step k T_s / h), and
    # the held values every stage reads; the kernels take the period in steps, agc_steps,
    # as a last argument (one compiled kernel serves every period)
    sample_pre, sample_body = _emit_sample(em, "") if sampled else ([], [])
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
    src = [
        '"""Generated by agclab.codegen for one compiled system; do not edit."""',
        "import numpy as np",
        "from numba import njit",
        "",
        f"_FM = {_FASTMATH}  # no 'nnan'/'ninf': divergence tests see NaN",
        _SEL_SOURCE,
        *([f"THRESHOLD = {_ETD_THRESHOLD!r}", _ETD_SOURCE] if em.graph.decays else []),
        *([f"DECAY_ROW = np.array({[em.decay_row(i) for i, _ in em.graph.decays]!r}, dtype=np.int64)",
           # the stage loop's decay pass and update index the block's work array with these
           # unsigned element offsets (row times B): see _decay_pass
           f"DECAY_XX = np.array({[(em.oX + i) * em.B for i, _ in em.graph.decays]!r}, dtype=np.uint64)",
           "DECAY_RUNS = np.array({!r}, dtype=np.uint64)".format(
               [[(em.oE + j) * em.B, (em.oXS + i) * em.B, (em.oA + i) * em.B, (em.oX + i) * em.B, n * em.B]
                for j, i, n in _decay_runs(em)]), ""]
          if em.graph.decays else []),
        *([_ALIGN_SOURCE.replace("OFFSET", str(WORK_OFFSET_BYTES))] if WORK_OFFSET_BYTES is not None else []),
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
                f"{ind_}        REC[ri, r, b0 + b] = W[({em.oS} + r) * B + b] if ST[b] != 1 else np.nan"]

    def function(name, stage, rec, sparse=False):
        return [
        "@njit(cache=True, nogil=True, fastmath=_FM, error_model='numpy', boundscheck=False)",
        f"def {name}(coef, TS, LV, LM, h, n_steps, thr, obj, bound, df_limit, check_every, stride, REC, Jout, "
        f"stout{sig_tail}):",
        '    """Advance P candidates (columns of coef) block by block; see agclab.codegen."""',
        *(["    stack_align64()"] if ALIGN_STACK else []),
        f"    B = {em.B}",
        "    P = coef.shape[1]",
        "    n_coef = coef.shape[0]",
        "    n_seg = TS.shape[0]",
        "    half = 0.5 * h",
        "    h6 = h / 6.0",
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
        # pass with no side effects before the stages (see _emit_signal_pass)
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
        *_decay_pass(em, f"{ind}    "),
        # sim_rec: the stage's signals sit in rows of W (stored unconditionally: a test
        # inside the loop would stop vectorisation); recorded steps copy them out here
        *([f"{ind}    if rec_now:", *copy_out(f"{ind}        ")] if rec else []),
        f"{ind}if last:",
        f"{ind}    break",
        *_decay_update(em, ind, "B"),
        f"{ind}for b in range(B):",
        *update,
        "            if (step + 1) % check_every == 0:",
        "                alive = 0",
        "                for b in range(B):",
        "                    if ST[b] == 0:",
        f"                        if W[({em.oJ} + obj) * B + b] > TH[b]:",
        "                            ST[b] = 2",
        "                        else:",
        "                            alive += 1",
        "                if alive == 0 and not recording:",
        "                    break",
        "        for b in range(nb):",
        "            s_ = ST[b]",
        f"            if s_ == 0 and W[({em.oJ} + obj) * B + b] > TH[b]:",
        "                s_ = 2",
        "            stout[b0 + b] = s_",
        f"            for r in range({N_OBJECTIVES}):",
        f"                Jout[b0 + b, r] = np.inf if s_ == 1 else W[({em.oJ} + r) * B + b]",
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
        *_decay_pass(em, " " * 20),
        *_decay_update(em, " " * 16, "nl"),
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
        sub = lanes.SUB_BLOCK
        return [
        "@njit(cache=True, nogil=True, fastmath=_FM, error_model='numpy', boundscheck=False)",
        f"def {name}(coef, TS, LV, LM, h, n_steps, thr, obj, bound, df_limit, check_every, stride, REC, Jout, "
        f"stout{sig_tail}):",
        '    """Objectives and status of P candidates (columns of coef); see agclab.codegen."""',
        *(["    stack_align64()"] if ALIGN_STACK else []),
        f"    B = {em.B}",
        "    P = coef.shape[1]",
        "    n_coef = coef.shape[0]",
        "    n_seg = TS.shape[0]",
        "    half = 0.5 * h",
        "    h6 = h / 6.0",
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
        f"                    if s_ == 0 and WA[blk, ({em.oJ} + obj) * B + b] > THA[blk, b]:",
        "                        s_ = 2",
        "                    if s_ != 0 or last:",
        "                        stout[i] = s_",
        f"                        for r in range({N_OBJECTIVES}):",
        f"                            Jout[i, r] = np.inf if s_ == 1 else WA[blk, ({em.oJ} + r) * B + b]",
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


def _import_source(src: str):
    """Write ``src`` to the cache folder (named by its hash) and import it once."""
    key = hashlib.sha256(src.encode()).hexdigest()[:20]
    mod = _CACHE.get(key)
    if mod is not None:
        return mod
    path = cache_dir() / f"agk_{key}.py"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        try:
            tmp.write_text(src)
            os.replace(tmp, path)  # atomic: concurrent processes never see a torn module
        except OSError as e:  # a full disk: one line, not a traceback
            from .errors import OutputError

            tmp.unlink(missing_ok=True)
            raise OutputError(f"{path.parent}: cannot write the kernel cache ({e.strerror}); free some "
                              "space or set XDG_CACHE_HOME to a writable folder") from None
    name = f"agclab_generated_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    _CACHE[key] = mod
    return mod


def get_kernels(cs: CompiledSystem, dt: float):
    """The generated kernel module of ``cs`` at step ``dt`` (built, cached and imported once).

    The module has ``sim``, ``sim_o0`` ... ``sim_o4``, ``sim_rec`` and ``sim_rec_sparse``
    (see :func:`generate_source`); numba compiles
    each on its first call and caches the machine code next to the module, so later
    processes load it.
    """
    key = float(dt)
    mod = cs._kernels.get(key)
    if mod is None:  # generating the source costs ~1 ms: once per system and step
        mod = cs._kernels[key] = _import_source(generate_source(cs, dt))
    return mod


def flc_kernel(flc=None, saturate: bool = False):
    """A compiled ``flc_eval(E1, E2, a_e1, a_e2, a_y) -> y`` of the kernels' FLC code.

    Built from the same expressions (:func:`agclab.components.fuzzy.mamdani`) and with the
    same floating-point flags as the simulator kernels.  ``saturate``: clip the inputs to
    [-1, 1] first, as the FPID does by default (the sets' universe tests are then left
    out, as in the kernel).  The peaks ``a_*`` are used by symmetric five-set FLCs only.
    """
    from .components.fuzzy import FLC, mamdani

    flc = FLC.paper() if flc is None else flc
    e1, e2 = E.Expr("input", (), "e1"), E.Expr("input", (), "e2")
    if saturate:
        e1, e2 = E.clip(e1, -1.0, 1.0), E.clip(e2, -1.0, 1.0)
    peaks = tuple(tuple(E.Expr("input", (), f"{n}{v}") for n in ("a", "p", "q")) for v in ("1", "2", "y"))
    y = mamdani(e1, e2, flc, peaks, inside=saturate)
    em = Emitter(None)
    body: list[str] = []
    em.begin([], body, " " * 8)
    em.count([y])
    res = em.code(y)
    src = "\n".join([
        '"""Generated by agclab.codegen: the FLC alone; do not edit."""',
        "import numpy as np",
        "from numba import njit",
        "",
        f"_FM = {_FASTMATH}",
        _SEL_SOURCE,
        "@njit(cache=True, fastmath=_FM, error_model='numpy')",
        "def flc_eval(E1, E2, a1, a2, ay):",
        "    p1 = 1.0 / (1.0 - a1)",
        "    q1 = 1.0 / a1",
        "    p2 = 1.0 / (1.0 - a2)",
        "    q2 = 1.0 / a2",
        "    py = 1.0 / (1.0 - ay)",
        "    qy = 1.0 / ay",
        "    out = np.empty(E1.shape[0])",
        "    for b in range(E1.shape[0]):",
        "        e1 = E1[b]",
        "        e2 = E2[b]",
        *body,
        f"        out[b] = {res}",
        "    return out",
        "",
    ])
    return _import_source(src).flc_eval
