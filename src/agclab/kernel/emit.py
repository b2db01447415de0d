"""Emit the traced equations of a compiled system as straight-line code for one candidate.

:class:`Emitter` lays out one block's work array (coefficients, states, stage inputs, RK4
accumulator, objectives, signals, decay rows, held values) and turns expressions of the
graph (:mod:`agclab.kernel.graph`) into code: every coefficient, state and signal a local,
shared sub-expressions named once, each defined before its first use.  :func:`emit_rhs`
emits the closed-loop right-hand side at one RK4 stage; the kernels (:mod:`agclab.kernel.rk4`)
and the linearisation (:mod:`agclab.linear`, which runs it as plain Python) are built from it.
"""

from __future__ import annotations

import math
from typing import Sequence

from ..components import expr as E
from ..components import signals as vocab  # the signal vocabulary (the name "signals" is an argument here)
from ..errors import ComponentError
from ..objectives import N_OBJECTIVES, Integrand
from .graph import Graph, system_graph
from .lanes import BLOCK, DECAY_ROWS, ETD_FIELDS, DecayField
from .linblock import BlockRow, LinField, find_blocks

__all__ = ["Emitter", "emit_rhs"]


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

    def __init__(self, cs, dt: float | None = None, overrides: dict | None = None,
                 conditional: bool = False, blocks: bool = False):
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
        #: the linear blocks (:mod:`agclab.kernel.linblock`) the kernels run as such: only
        #: with ``blocks`` (the kernel template; the linearisation and the fuzzy evaluator
        #: emit every state)
        self.blocks: list = []
        self._heads: dict[int, int] = {}
        if cs is None:
            self.decays = []
            return
        if blocks:
            self.blocks = find_blocks(self.graph, cs.frequency_states)
        self._heads = {id(blk.head): o for o, blk in enumerate(self.blocks)}
        #: the states of the linear blocks, in block order (index j of their LinField rows)
        self.lin_states = [i for blk in self.blocks for i in blk.states]
        self.n_lin = len(self.lin_states)
        blocked = set(self.lin_states)
        #: ``(state, rate)`` of the decaying states the decay pass integrates (those of
        #: the graph, less the linear blocks' states)
        self.decays = [(i, r) for i, r in self.graph.decays if i not in blocked]
        # one flat work array per block: coefficients, X, XS (stage input), A (RK4
        # accumulator), J (objectives); literal offsets let LLVM prove the rows disjoint,
        # so the loop over the block vectorises without runtime alias checks
        self.B = BLOCK
        self.oX = cs.n_coef
        self.oXS = self.oX + cs.n_states
        self.oA = self.oXS + cs.n_states
        self.oJ = self.oA + cs.n_states
        self.oS = self.oJ + N_OBJECTIVES   # signals of the current stage (for recording)
        # per decaying state: E = exp(-rate h/2), E2 = exp(-rate h), Q, f1, f2, f3 (the
        # exponential-RK4 weights), the rate left to RK4 and three scratch rows, field by
        # field (decay_row): a field of consecutive decaying states is one stretch of W
        self.oE = self.oS + cs.n_signals
        self._decay_index = {i: j for j, (i, _) in enumerate(self.decays)}
        self.n_decays = len(self._decay_index)
        # a sampled AGC's held controller inputs, then its held outputs (none when continuous)
        self.oH = self.oE + DECAY_ROWS * len(self._decay_index)
        self.held = [nm for nm, _ in self.graph.held_inputs + self.graph.held_outputs]
        # the linear blocks' per-state weights (LinField, field-major), then each block's rows
        self.oL = self.oH + len(self.held)
        self.oLB = self.oL + len(LinField) * self.n_lin
        self.size = self.oLB + len(BlockRow) * len(self.blocks)

    def held_row(self, name: str) -> int:
        """Work-array row of a held controller input or output (sampled AGC)."""
        return self.oH + self.held.index(name)

    def decay_row(self, state: int, field: DecayField = DecayField.E) -> int:
        """Row of field ``field`` (:class:`~agclab.kernel.lanes.DecayField`) of a decaying state.

        The rows are field-major (field ``k`` of every decaying state, then field ``k + 1``),
        so that the decay pass runs over a stretch of consecutive decaying states as one long
        loop (:func:`decay_runs`) instead of one loop of ``B`` lanes per state."""
        return self.oE + field * self.n_decays + self._decay_index[state]

    def lin_row(self, j: int, field: LinField) -> int:
        """Row of field ``field`` of the ``j``-th state of the linear blocks."""
        return self.oL + field * self.n_lin + j

    def block_row(self, o: int, row: BlockRow) -> int:
        """Row ``row`` of linear block ``o``."""
        return self.oLB + o * len(BlockRow) + row

    def lin_init(self, ind: str, target: str) -> list[str]:
        """Lines computing the linear blocks' weights of lane ``b`` from its coefficients in
        ``target`` (as :meth:`decay_init`), and the first step's sums from its states.

        Each state's rate, output weight ``c_k`` and input multiplier ``m_k`` are stashed in
        its rows G1, G2, G3 (scratch until ``_lin`` overwrites them), then one loop over the
        states calls ``_lin`` (one call site) and adds the D weights into the block's rows.
        """
        if not self.blocks:
            return []
        F, R = LinField, BlockRow
        out = []
        j = 0
        for blk in self.blocks:
            for k in range(len(blk.states)):
                for field, e in ((F.G1, blk.rates[k]), (F.G2, blk.weights[k]), (F.G3, blk.mults[k])):
                    body: list[str] = []
                    self.begin([], body, ind)
                    self.count([e])
                    code = self.code(e)
                    out += [f"{ind}c{r} = {target.format(row=r)}" for r in sorted(_coef_rows(e))]
                    out += body + [f"{ind}{target.format(row=self.lin_row(j, field))} = {code}"]
                j += 1
        nl = self.n_lin
        fields = ", ".join(target.format(row=f"(r_ + {k * nl})") for k in F)
        d_rows = [R.D10 + q for q in range(6)]
        sums = [(R.Y, F.A0), (R.YS1, F.A1), (R.YS2, F.A2), (R.YS3, F.A3)]
        out += [f"{ind}for o_ in range(LIN_BLOCKS.shape[0]):",
                f"{ind}    q_ = {self.oLB} + o_ * {len(R)}",
                *[f"{ind}    {target.format(row=f'(q_ + {int(r)})')} = 0.0" for r in d_rows + [a for a, _ in sums]],
                f"{ind}    for j_ in range(LIN_BLOCKS[o_, 0], LIN_BLOCKS[o_, 0] + LIN_BLOCKS[o_, 1]):",
                f"{ind}        r_ = {self.oL} + j_",
                f"{ind}        {fields}, d0_, d1_, d2_, d3_, d4_, d5_ = _lin("
                + ", ".join(target.format(row=f"(r_ + {k * nl})") for k in (F.G1, F.G2, F.G3)) + ", h)",
                *[f"{ind}        {target.format(row=f'(q_ + {int(r)})')} += d{q}_" for q, r in enumerate(d_rows)],
                f"{ind}        x_ = {target.format(row='LIN_ROW[j_]')}",
                *[f"{ind}        {target.format(row=f'(q_ + {int(a)})')} += "
                  f"{target.format(row=f'(r_ + {int(w) * nl})')} * x_" for a, w in sums]]
        return out

    def decay_init(self, ind: str, target: str) -> list[str]:
        """Lines computing the decay factors of lane ``b`` from its coefficients in ``target``
        (``W[...]`` or ``WA[blk, ...]``); needs ``half`` and ``b``."""
        if not self.decays:
            return []
        out = []
        for i, rate in self.decays:
            body: list[str] = []
            self.begin([], body, ind)  # the stages are emitted: this emitter's state is free
            self.count([rate])
            code = self.code(rate)
            loads = [f"{ind}c{r} = {target.format(row=r)}" for r in sorted(_coef_rows(rate))]
            # the rate is stashed in the stage-n row (scratch until the first stage), and one
            # loop over the decaying states computes the factors: one call site, not one per state
            out += loads + body + [f"{ind}{target.format(row=self.decay_row(i, DecayField.N))} = {code}"]
        nd = self.n_decays
        rows = ", ".join(target.format(row=f"(r_ + {k * nd})") for k in ETD_FIELDS)
        out += [f"{ind}for j_ in range(DECAY_ROW.shape[0]):",
                f"{ind}    r_ = DECAY_ROW[j_]",
                f"{ind}    {rows} = _etd({target.format(row=f'(r_ + {DecayField.N * nd})')}, h)"]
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

    def count(self, roots) -> list:
        """Reference counts over the resolved graph (a node used twice gets a local);
        returns the nodes reached from ``roots``, each once, in the order of the walk
        (depth first, the last child first)."""
        done: set[int] = set()
        reached = []
        stack = list(roots)
        while stack:
            e = stack.pop()
            if id(e) in done:
                continue
            done.add(id(e))
            reached.append(e)
            for c in self._children(e):
                self.refs[id(c)] = self.refs.get(id(c), 0) + 1
                if id(c) not in done:
                    stack.append(c)
        return reached

    def _children(self, e):
        if id(e) in self._heads:  # a linear block's chain: its prefix and the sum's row
            return (self.blocks[self._heads[id(e)]].prefix,)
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
        o = self._heads.get(id(e))
        if o is not None:  # sum_k c_k x_k at this stage: row Y of the block (linblock)
            return f"({self.code(self.blocks[o].prefix)} + {self.w(self.block_row(o, BlockRow.Y))})"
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
    ace = [E.Expr("signal", (), vocab.ace(a)) for a in range(n_a)]
    dfs = [E.Expr("signal", (), vocab.df(a)) for a in range(n_a)]
    pls = [E.Expr("signal", (), ln.label) for ln in cs.system.lines]
    ia = _fold([abs(e) for e in ace])
    iq = _fold([e * e for e in ace])
    if_ = _fold([abs(e) for e in dfs] + [abs(e) for e in pls])
    # EFFORT about the steady state: the control beyond what the net disturbance demands,
    # u_a - u_ss,a with u_ss,a = PL_a - (renewable injection in area a), the control that
    # restores frequency and ACE in steady state (objectives.py)
    iu = _fold([e * e for e in _effort_terms(cs)])
    integrands = {Integrand.ABS_ACE: ia, Integrand.SQ_ACE: iq, Integrand.FREQ_TIE: if_, Integrand.EFFORT: iu}
    # a linear block's states are not stage variables (linblock): their derivatives are
    # the block's one input, stored per stage
    blocked = set(em.lin_states) if em.blocks else set()
    roots = [d for i, d in enumerate(g.derivs) if i not in blocked] + list(integrands.values())
    roots += [E.Expr("signal", (), s) for s in sig_names] + [blk.u for blk in em.blocks]
    roots_k = [d.args[1] if (lawson and d.op == "decay") else d for d in g.derivs]
    reached = em.count(roots + [d for i, d in enumerate(roots_k) if i not in blocked])
    for i, d in enumerate(roots_k):
        if i not in blocked:
            em.name(d, K[i])
    # define the shared values in the order they were written (each after what it needs)
    shared = [n for n in reached
              if not _leaf(n) and (id(n) in em.names or em.refs.get(id(n), 0) > 1)]
    for n in sorted(shared, key=lambda n: n.seq):
        em.code(n)
    for i, d in enumerate(roots_k):
        if i in blocked:
            continue
        c = em.code(d)
        if c != K[i]:
            em.line(f"{K[i]} = {c}")
    for o, blk in enumerate(em.blocks):
        em.line(f"{em.w(em.block_row(o, BlockRow.U))} = {em.code(blk.u)}")
    for ig, e in integrands.items():
        em.line(f"{ig.value}{tag} = {em.code(e)}")
    sg = {s: em.code(E.Expr("signal", (), s)) for s in sig_names}
    if delay_write:
        for j, e in em.writes:
            em.line(f"BUF[{j}, slot{j}, {stage}, b] = {em.code(e)}")
    return sg


def _effort_terms(cs) -> list:
    """``u_a - u_ss,a`` of every area (see :mod:`agclab.objectives`, EFFORT)."""
    out = []
    for a in range(cs.n_areas):
        d = E.Expr("signal", (), vocab.u(a)) - E.Expr("load", (), a)
        for j in cs.sources:
            src = cs.system.sources[j]
            if src.area == a:  # its injection covers part of the load
                d = d + E.Expr("signal", (), src.name)
        out.append(d)
    return out


def _fold(ts):
    out = ts[0] if ts else E.const(0.0)
    for t in ts[1:]:
        out = out + t
    return out
