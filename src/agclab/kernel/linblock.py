r"""Linear blocks: decaying states driven by one input and read only as one weighted sum.

An Oustaloup operator (:mod:`agclab.components.controllers.oustaloup`) is 2N + 1 sections

.. math::

    \dot x_k = -p_k x_k + m_k u, \qquad y = y_0 + \sum_k c_k x_k

driven by one input ``u`` (``m_k = 1`` in the deviation form, ``p_k`` in the lag form) and
read by the rest of the system only through ``y``.  The exponential-RK4 step of each
section (:func:`agclab.kernel.rk4.decay_pass`: stage inputs ``X_s``, stage values
``n_s = m u_s - r_l X_s``, update ``x' = E_2 x + f_1 n_0 + 2 f_2 (n_1 + n_2) + f_3 n_3``)
is linear in the section's state at the step's start and in the stage inputs
``u_0 .. u_3``, with weights fixed per candidate (they depend on ``p_k``, so on the tuned
fractional order, and on h):

.. math::

    X_{s,k} = \alpha_{s,k} x_k + \sum_{j<s} \beta_{s,k,j} u_j, \qquad
    x_k' = \varphi_k x_k + \sum_{j=0}^{3} G_{k,j} u_j

so the operator's output at stage ``s`` is

.. math::

    y_s = y_0 + \underbrace{\sum_k c_k \alpha_{s,k} x_k}_{\text{once per step}}
          + \sum_{j<s} D_{s,j} u_j, \qquad D_{s,j} = \sum_k c_k \beta_{s,k,j}.

The kernel computes the weights once per candidate (``_lin`` below, from the same ``_etd``
factors), and per step reads each section's state and nine weights once (the update,
which also forms the next step's four sums), instead of streaming ten rows per section at
every stage; a stage stores one input ``u`` per operator and reads one sum
(docs/benchmarks.md, 2026-12-24, the linear blocks).  The arithmetic is the same map; the
roundings differ (the sums are formed in another order), far below the integration error.

:func:`find_blocks` finds the blocks in a traced graph by their shape (nothing here knows
about controllers): a chain ``((y_0 + c_0 x_0) + c_1 x_1) + ...`` of at least
:data:`MIN_SECTIONS` terms ``c_k * x_k`` whose states decay with the same input and are
read nowhere else.  The emitter replaces the chain by ``y_0 + Y`` (``Y`` a row of the work
array) and leaves its states out of the stage.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from ..components import expr as E

__all__ = ["LinBlock", "LinField", "BlockRow", "find_blocks", "lin_pass", "lin_update", "lin_pass_loop",
           "lin_update_loop", "lin_module", "LIN_SOURCE", "MIN_SECTIONS"]

#: The fewest sections a chain needs to be run as a linear block (an Oustaloup operator of
#: order 1 has 3; a single filter state gains nothing from it).
MIN_SECTIONS = 3


class LinField(IntEnum):
    """Work-array rows (fields) of a state of a linear block, field-major like the decay
    rows (:class:`~agclab.kernel.lanes.DecayField`): field ``f`` of the ``j``-th blocked state
    is row ``oL + f n_lin + j``.  Set once per lane at a block's start."""

    A0 = 0  #: c_k alpha_{0,k} = c_k: the state's weight in the stage-0 sum
    A1 = 1  #: c_k alpha_{1,k}
    A2 = 2  #: c_k alpha_{2,k}
    A3 = 3  #: c_k alpha_{3,k}
    PHI = 4  #: phi_k, the state's weight in its own update
    G0 = 5  #: G_{k,0}, the weight of the stage-0 input in the update (G1, G2, G3 follow)
    G1 = 6
    G2 = 7
    G3 = 8


class BlockRow(IntEnum):
    """Work-array rows of one linear block (operator): ``oLB + o len(BlockRow) + row``."""

    Y = 0  #: the sum the current stage reads (sum_k c_k X_{s,k})
    U = 1  #: the input the current stage's lane loop stored
    YS1 = 2  #: the stage-1 sum, accumulating (YS2, YS3 follow)
    YS2 = 3
    YS3 = 4
    U0 = 5  #: the step's stage inputs u_0 .. u_3, for the update
    U1 = 6
    U2 = 7
    U3 = 8
    D10 = 9  #: D_{s,j}, per lane: the weight of u_j in the stage-s sum, j < s
    D20 = 10
    D21 = 11
    D30 = 12
    D31 = 13
    D32 = 14


#: ``(s, j)`` of each D row, in BlockRow order.
_D_ROWS = ((1, 0), (2, 0), (2, 1), (3, 0), (3, 1), (3, 2))


@dataclass
class LinBlock:
    """One linear block found in a graph.

    ``states[k]`` is the state of the chain's term ``weights[k] * x_k`` (the innermost term
    first), ``mults[k]`` its input's multiplier (an expression, ``const 1.0`` if the rests
    are all the same expression), ``rates[k]`` its decay rate, ``u`` the common input,
    ``head`` the chain's outermost ``+`` node and ``prefix`` what the chain adds its terms to.
    """

    states: list
    weights: list
    mults: list
    rates: list
    u: object
    head: object
    prefix: object


def _same(a, b) -> bool:
    """The same expression at the top level (the same op, value and argument objects)."""
    return a is b or (a.op == b.op and a.value == b.value and len(a.args) == len(b.args)
                      and all(x is y for x, y in zip(a.args, b.args)))


def find_blocks(graph, frequency_states=()) -> list[LinBlock]:
    """The linear blocks of a traced graph (:class:`~agclab.kernel.graph.Graph`), in the
    order of their heads' creation.

    A block is a maximal chain ``+(+(... +(prefix, c_0 x_0) ...), c_n x_n)`` of at least
    :data:`MIN_SECTIONS` terms where every ``x_k`` is a distinct state with a ``decay``
    derivative, read by nothing but its term (and its decay not used as a value), every
    term and inner ``+`` read by nothing but the next ``+`` of the chain, and the rests of
    the decays are one expression (``m_k = 1``) or ``m_k * u`` with one ``u``.  Any other
    shape is left to the decay pass.
    """
    derivs = graph.derivs
    roots = [d for d in derivs if d is not None] + list(graph.signals.values())
    roots += [e for _, e in graph.held_inputs] + [e for _, e in graph.held_outputs]
    nodes = E.walk(roots)
    parents: dict[int, list] = {}
    for n in nodes:
        for c in E.children(n):
            parents.setdefault(id(c), []).append(n)
    decays = {i for i, d in enumerate(derivs) if d is not None and d.op == "decay"}
    decays -= set(frequency_states)
    # the state node each decaying state is read through (a component's x.<name>)
    state_node: dict[int, object] = {}

    def term_state(t):
        """The decaying state of a term ``c * x`` (c a coefficient or a constant), or None."""
        if t.op != "*" or t.args[1].op != "state" or t.args[0].op not in ("coef", "const"):
            return None
        i = t.args[1].value
        return i if i in decays else None

    def link(n):
        """``n`` is a ``+`` whose right argument is a term of a decaying state."""
        return n.op == "+" and term_state(n.args[1]) is not None

    inner = {id(n.args[0]) for n in nodes if link(n) and link(n.args[0])}
    blocks = []
    for head in sorted((n for n in nodes if link(n) and id(n) not in inner), key=lambda n: n.seq):
        chain = []
        n = head
        while link(n):
            chain.append(n)
            n = n.args[0]
        if len(chain) < MIN_SECTIONS:
            continue
        chain.reverse()  # innermost first: the order the terms were written in
        terms = [c.args[1] for c in chain]
        states = [term_state(t) for t in terms]
        ok = len(set(states)) == len(states)
        for k, (c, t) in enumerate(zip(chain, terms)):
            if not ok:
                break
            s = t.args[1]
            state_node[states[k]] = s
            up = chain[k + 1] if k + 1 < len(chain) else None
            ok = (len(parents.get(id(s), ())) == 1 and len(parents.get(id(t), ())) == 1
                  and id(derivs[states[k]]) not in parents
                  and (up is None or [id(p) for p in parents.get(id(c), ())] == [id(up)]))
        if not ok:
            continue
        rests = [derivs[i].args[1] for i in states]
        if all(_same(r, rests[0]) for r in rests):
            u, mults = rests[0], [E.const(1.0)] * len(rests)
        elif all(r.op == "*" and r.args[1] is rests[0].args[1] for r in rests):
            u, mults = rests[0].args[1], [r.args[0] for r in rests]
        else:
            continue
        if any(n.op == "state" and n.value in states for n in E.walk([u] + mults)):
            continue  # an input reading the block's own states is not a fixed linear map
        blocks.append(LinBlock(states, [t.args[0] for t in terms], mults, [derivs[i].args[0] for i in states],
                               u, head, chain[0].args[0]))
    return blocks


#: The weights of one section, written into a generated module that has linear blocks.
LIN_SOURCE = '''
@njit(cache=True, error_model='numpy')
def _lin(rate, c, m, h):
    """The exponential-RK4 step of x' = -rate x + m u as a linear map (agclab.kernel.linblock):
    the stage inputs X_s and the update as vectors of weights over (x, u0, u1, u2, u3), the
    same formulas as the decay pass applied to them.  Returns c alpha_s (s = 0..3), phi,
    G_0..G_3 and c beta_{s,j} for (s, j) = (1,0), (2,0), (2,1), (3,0), (3,1), (3,2)."""
    e, e2, q, f1, f2, f3, rl = _etd(rate, h)
    x0 = np.zeros(5)
    x0[0] = 1.0
    n0 = -rl * x0
    n0[1] += m
    x1 = e * x0 + q * n0
    n1 = -rl * x1
    n1[2] += m
    x2 = e * x0 + q * n1
    n2 = -rl * x2
    n2[3] += m
    x3 = e * x1 + q * (2.0 * n2 - n0)
    n3 = -rl * x3
    n3[4] += m
    xn = e2 * x0 + f1 * n0 + 2.0 * f2 * (n1 + n2) + f3 * n3
    return (c * x0[0], c * x1[0], c * x2[0], c * x3[0], xn[0], xn[1], xn[2], xn[3], xn[4],
            c * x1[1], c * x2[1], c * x2[2], c * x3[1], c * x3[2], c * x3[3])
'''


def lin_pass(em, ind: str, lanes: str) -> list[str]:
    """After stage ``st``'s lane loop: each block's input ``u_st`` (row ``U``) kept for the
    update (row ``U<st>``), added with its weights ``D_{s,st}`` to the later stages' sums,
    and the next stage's sum put in row ``Y``; one lane loop per stage over every block.

    Straight-line code with literal rows (as the stage's), not a loop over the blocks:
    with row offsets known only at run time LLVM would need alias checks, which it does not
    add for a loop of 16 lanes, and leaves such a loop scalar (measured: 7 ns per section
    and lane in a loop over the blocks' rows, docs/benchmarks.md)."""
    if not em.blocks:
        return []
    lines = []
    for st in range(4):
        lines.append(f"{'if' if st == 0 else 'elif'} st == {st}:" if st < 3 else "else:")
        lines.append(f"    for b in range({lanes}):")
        for o in range(len(em.blocks)):
            lines += _pass_body(st, lambda r, o=o: em.w(em.block_row(o, r)), "        ")
    return [ind + ln for ln in lines]


def _pass_body(st: int, ref, ind: str) -> list[str]:
    """One block's lines of :func:`lin_pass` after stage ``st``; ``ref(row)`` is the text
    of the block's row (a literal work-array entry, or an offset from ``LIN_RUNS``)."""
    R = BlockRow
    lines = [f"{ind}u_ = {ref(R.U)}", f"{ind}{ref(R.U0 + st)} = u_"]
    for q, (s_, j) in enumerate(_D_ROWS):
        if j == st:
            lines.append(f"{ind}{ref(R.YS1 + s_ - 1)} += {ref(R.D10 + q)} * u_")
    if st < 3:
        lines.append(f"{ind}{ref(R.Y)} = {ref(R.YS1 + st)}")
    return lines


def lin_update(em, ind: str, lanes: str) -> list[str]:
    """The step's update of every blocked state, ``x = phi x + sum_j G_j u_j``, its
    absolute value added to ``NRD`` (the divergence test's 1-norm), and the next step's
    sums ``Y = sum c_k x_k`` and ``YS_s = sum c_k alpha_s x_k`` formed from the new
    states in the same lane loop (one read of each state and its nine weights per step).
    Straight-line code with literal rows, for the reason :func:`lin_pass` gives."""
    if not em.blocks:
        return []
    F = LinField
    R = BlockRow
    lines = []
    L = lambda s_: lines.append("    " + s_)  # noqa: E731
    j = 0
    for o, blk in enumerate(em.blocks):
        # one lane loop per block: in one loop for all of them (the 66 sections of an FOPID
        # + IPFC loop) LLVM left the loop scalar
        lines.append(f"for b in range({lanes}):")
        new = []
        w = lambda r: em.w(em.block_row(o, r))  # noqa: E731
        for t in range(4):
            L(f"u{t}_ = {w(R.U0 + t)}")
        first = j
        for i in blk.states:
            f = lambda k: em.w(em.lin_row(j, k))  # noqa: E731
            L(f"l{j}_ = ({f(F.PHI)} * {em.w(em.oX + i)} + {f(F.G0)} * u0_ + {f(F.G1)} * u1_"
              f" + {f(F.G2)} * u2_ + {f(F.G3)} * u3_)")
            L(f"{em.w(em.oX + i)} = l{j}_")
            new.append(f"l{j}_")
            j += 1
        for row, field in ((R.Y, F.A0), (R.YS1, F.A1), (R.YS2, F.A2), (R.YS3, F.A3)):
            L(f"{w(row)} = " + " + ".join(f"{em.w(em.lin_row(q, field))} * l{q}_" for q in range(first, j)))
        L("NRD[b] += " + " + ".join(f"abs({v})" for v in new))
    return [ind + ln for ln in lines]


def lin_pass_loop(em, ind: str) -> list[str]:
    """:func:`lin_pass` as loops over the blocks' rows (offsets from ``LIN_RUNS``), for the
    trajectory kernel ``sim_rec``: a few lines for numba to compile instead of the
    straight-line function (LLVM leaves these loops of 16 lanes scalar, which costs a
    trajectory of a few candidates little; the first ``agclab simulate`` compiles only
    this).  The same arithmetic, the sums in another order: ``sim_rec`` agrees with ``sim``
    to rounding, as it already did (its stage stores the signals)."""
    if not em.blocks:
        return []
    R = BlockRow
    r = {f: f"(r_ + np.uint64({int(f) * em.B}))" for f in R}
    # unsigned offsets and lane index, as in decay_pass
    lines = [f"bu_ = np.uint64({em.B})",
             "for o_ in range(LIN_RUNS.shape[0]):",
             "    r_ = LIN_RUNS[o_, 2]"]
    for st in range(4):
        lines.append(f"    {'if' if st == 0 else 'elif'} st == {st}:" if st < 3 else "    else:")
        lines.append("        for b in range(bu_):")
        lines += _pass_body(st, lambda row: f"W[{r[row]} + b]", "            ")
    return [ind + ln for ln in lines]


def lin_update_loop(em, ind: str) -> list[str]:
    """:func:`lin_update` as loops over the blocks and their states (``LIN_RUNS``,
    ``LIN_X``), for ``sim_rec`` (see :func:`lin_pass_loop`)."""
    if not em.blocks:
        return []
    F = LinField
    R = BlockRow
    nl = em.n_lin * em.B
    f = {k: f"(f_ + np.uint64({int(k) * nl}))" for k in F}
    r = {k: f"(r_ + np.uint64({int(k) * em.B}))" for k in R}
    acc = [(R.Y, F.A0), (R.YS1, F.A1), (R.YS2, F.A2), (R.YS3, F.A3)]
    lines = [
        f"bu_ = np.uint64({em.B})",
        "for o_ in range(LIN_RUNS.shape[0]):",
        "    r_ = LIN_RUNS[o_, 2]",
        "    for b in range(bu_):",
        *[f"        W[{r[a]} + b] = 0.0" for a, _ in acc],
        "    for j_ in range(LIN_RUNS[o_, 0], LIN_RUNS[o_, 0] + LIN_RUNS[o_, 1]):",
        f"        f_ = np.uint64({em.oL * em.B}) + j_ * np.uint64({em.B})",
        "        xx_ = LIN_X[j_]",
        "        for b in range(bu_):",
        f"            n_ = (W[{f[F.PHI]} + b] * W[xx_ + b] + W[{f[F.G0]} + b] * W[{r[R.U0]} + b]"
        f" + W[{f[F.G1]} + b] * W[{r[R.U1]} + b] + W[{f[F.G2]} + b] * W[{r[R.U2]} + b]"
        f" + W[{f[F.G3]} + b] * W[{r[R.U3]} + b])",
        "            W[xx_ + b] = n_",
        "            NRD[b] += abs(n_)",
        *[f"            W[{r[a]} + b] += W[{f[w]} + b] * n_" for a, w in acc],
    ]
    return [ind + ln for ln in lines]


#: The decorator of the generated module's block functions: the kernels' (numba compiles
#: each once per process and cache, however many kernels call it)
_DECORATOR = "@njit(cache=True, nogil=True, fastmath=_FM, error_model='numpy', boundscheck=False)"


def lin_module(em) -> list[str]:
    """The module-level source of a system's linear blocks: ``_lin``, the constants its
    init reads, and three functions the kernels call, ``_lin_setup(W, b, h)`` (lane ``b``'s
    weights and first sums, :meth:`~agclab.kernel.emit.Emitter.lin_init`),
    ``_lin_stage(W, st, nl)`` (:func:`lin_pass`) and ``_lin_step(W, NRD, nl)``
    (:func:`lin_update`).

    Functions, not lines in each kernel: their straight-line bodies (about 400 lines for the
    66 sections of an FOPID + IPFC loop) doubled the first ``agclab simulate``'s compile
    when written into the kernel (numba's SSA and liveness passes cost the kernel's basic
    blocks times its variables); a function is compiled once, with few blocks of its own,
    and every kernel of the process and the cache shares it (docs/benchmarks.md).
    """
    if not em.blocks:
        return []
    return [
        LIN_SOURCE,
        # the weights' init: per block its first state j and its number of states; per state
        # of the blocks its X row
        "LIN_BLOCKS = np.array({!r}, dtype=np.int64)".format(
            [[sum(len(b.states) for b in em.blocks[:o]), len(blk.states)] for o, blk in enumerate(em.blocks)]),
        f"LIN_ROW = np.array({[em.oX + i for i in em.lin_states]!r}, dtype=np.int64)",
        # the loops of sim_rec (lin_pass_loop, lin_update_loop): per block its first state,
        # its number of states and the offset of its rows, per state its X row's offset,
        # unsigned (times B)
        "LIN_RUNS = np.array({!r}, dtype=np.uint64)".format(
            [[sum(len(b.states) for b in em.blocks[:o]), len(blk.states), em.block_row(o, 0) * em.B]
             for o, blk in enumerate(em.blocks)]),
        f"LIN_X = np.array({[(em.oX + i) * em.B for i in em.lin_states]!r}, dtype=np.uint64)",
        "",
        "",
        _DECORATOR,
        "def _lin_setup(W, b, h):",
        '    """The linear blocks\' weights of lane b from its coefficients, and its first sums."""',
        f"    B = {em.B}",
        *em.lin_init("    ", "W[{row} * B + b]"),
        "",
        "",
        _DECORATOR,
        "def _lin_stage(W, st, nl):",
        '    """After stage st\'s lane loop: the blocks\' inputs kept, the next stage\'s sums."""',
        *lin_pass(em, "    ", "nl"),
        "",
        "",
        _DECORATOR,
        "def _lin_step(W, NRD, nl):",
        '    """The step\'s update of the blocks\' states, their 1-norm into NRD, the next sums."""',
        *lin_update(em, "    ", "nl"),
        "",
    ]
