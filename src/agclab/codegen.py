"""Generate the simulator kernels of one compiled system.

Why generate code: a population is advanced a block of :data:`~agclab.kernels.BLOCK`
candidates at a time, and the fastest loop over a block is one whose body is
straight-line scalar code: every state, coefficient and signal a local variable,
every index a literal, every structural constant folded in.  LLVM then turns the
loop over the block into SIMD code (one candidate per lane) with no gathers and no
branches.  Writing that body by hand for every topology is impossible; generating it
from the :class:`~agclab.compiled.CompiledSystem` is easy.

The equations are emitted in one place, :func:`_emit_rhs`, and one emitted RK4 stage
makes both kernels of a system, ``sim`` (batched: objectives only; threads over blocks)
and ``sim_rec`` (trajectories: every signal recorded), so the two cannot drift apart.  The generated module is written to a cache folder named by the hash of
its source and imported from there, so numba's on-disk cache works across processes.
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from . import kernels
from .compiled import CompiledSystem
from .controllers import ControllerKind, DerivativeMode
from .model import UnitKind

__all__ = ["generate_source", "get_kernels", "cache_dir", "flc_kernel"]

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
    return repr(float(v))


class _Emitter:
    """Collects lines and knows which coefficient rows vary per candidate."""

    def __init__(self, cs: CompiledSystem):
        self.cs = cs
        self.variable = set(_variable_rows(cs))
        self.const = cs.coefficients(cs.layout.default)[:, 0]
        self.used: set[int] = set()
        # one flat work array per block: coefficients, X, XS (stage input), A (RK4
        # accumulator), J (objectives); literal offsets let LLVM prove the rows disjoint,
        # so the loop over the block vectorises without runtime alias checks
        self.B = kernels.BLOCK
        self.oX = cs.n_coef
        self.oXS = self.oX + cs.n_states
        self.oA = self.oXS + cs.n_states
        self.oJ = self.oA + cs.n_states
        self.oS = self.oJ + 5           # signals of the current stage (for recording)
        self.size = self.oS + cs.n_signals

    def w(self, row: int) -> str:
        """Element ``b`` of row ``row`` of the block's work array."""
        return f"W[{row * self.B} + b]"

    def c(self, row: int) -> str:
        """Coefficient ``row``: a per-candidate local (``c12``) or a literal."""
        if row in self.variable:
            self.used.add(row)
            return f"c{row}"
        return _lit(self.const[row])

    def cval(self, row: int) -> float | None:
        """The constant value of a structural row (None if it varies per candidate)."""
        return None if row in self.variable else float(self.const[row])


def _variable_rows(cs: CompiledSystem) -> list[int]:
    """Coefficient rows that come from decision variables or plant parameters."""
    rows = []
    for col, row, tr in cs._dec_slots:
        rows.extend([row, row + 1, row + 2] if tr == 2 else [row])
    for i, area in enumerate(cs.system.areas):
        ao = int(cs.ainfo[i, 8])
        rows += [ao, ao + 1, ao + 2]
        for k, unit in enumerate(area.units):
            uo = int(cs.uinfo[int(cs.ainfo[i, 3]) + k, 3])
            if unit.kind in (UnitKind.REHEAT, UnitKind.NONREHEAT):
                rows += [uo + r for r in (1, 2, 3, 4, 5, 6, 7)]
            elif unit.kind is UnitKind.HYDRO:
                rows += [uo + r for r in (1, 2, 3, 4, 5, 7)]
            else:
                rows += [uo + r for r in range(1, 9)]
    for l in range(len(cs.system.lines)):
        rows.append(int(cs.linfo[l, 3]))
    return rows


def _rate_limited(rate: str, grc: float | None) -> str:
    """The rate expression clipped to +-grc (the closed-loop GRC), or unchanged."""
    if grc is None:
        return rate
    r = _lit(grc)
    return f"min(max({rate}, -{r}), {r})"


def _emit_rhs(em: _Emitter, S: list[str], K: list[str], out: list[str], ind: str,
              delay_write: bool = True, open_loop: bool = False) -> dict[str, str]:
    """Emit the closed-loop right-hand side at one RK4 stage.

    Parameters
    ----------
    S : names of the stage's input states;  K : names to assign the derivatives to.
    st : stage 0..3 (load values ``pl{a}_{st}``, delay-line slot).
    out : list of lines (appended to);  ind : indentation.
    open_loop : the applied AGC signal of area a is the free input ``uin{a}`` instead of
        the (delayed) controller output (used by :mod:`agclab.linear` for loop transfers).

    Returns
    -------
    dict
        Signal name -> local variable holding it at this stage.
    """
    cs = em.cs
    sysm = cs.system
    L = lambda s: out.append(ind + s)  # noqa: E731
    sg: dict[str, str] = {}
    sfx = ""
    n_a = sysm.n_areas
    ai = cs.ainfo
    df = [S[int(ai[a, 2])] for a in range(n_a)]
    for a in range(n_a):
        sg[f"df{a + 1}"] = df[a]

    # FACTS outputs and total line flows
    dev_out = []
    for d in range(len(cs.devices)):
        line, sign, src, xs, co = (int(v) for v in cs.dinfo[d])
        g = em.cval(co + 3)
        name = f"o{d}{sfx}"
        L(f"{name} = {S[xs]}" if g == 1.0 else f"{name} = {em.c(co + 3)} * {S[xs]}")
        dev_out.append(name)
        sg[sysm.facts[cs.devices[d]].name] = name
    lines_tot = []
    for l, ln in enumerate(sysm.lines):
        terms = [S[int(cs.linfo[l, 2])]]
        for d in range(len(cs.devices)):
            if int(cs.dinfo[d, 0]) == l:
                terms.append(("+ " if int(cs.dinfo[d, 1]) > 0 else "- ") + dev_out[d])
        name = f"pl{l}{sfx}"
        L(f"{name} = " + " ".join(terms))
        lines_tot.append(name)
        sg[ln.label] = name

    def area_sum(vals_by_line):
        """Net outflow of each area from per-line quantities (a_ab at the far end)."""
        acc = [[] for _ in range(n_a)]
        for l, ln in enumerate(sysm.lines):
            acc[ln.a].append(f"+ {vals_by_line[l]}")
            aab = em.cval(int(cs.linfo[l, 3]) + 1)
            acc[ln.b].append(f"- {vals_by_line[l]}" if aab == -1.0 else f"+ {_lit(aab)} * {vals_by_line[l]}")
        return [" ".join(t).lstrip("+ ") if t else "0.0" for t in acc]

    ptie = []
    for a, expr in enumerate(area_sum(lines_tot)):
        name = f"pt{a}{sfx}"
        L(f"{name} = {expr}")
        ptie.append(name)
        sg[f"Ptie{a + 1}"] = name

    # mechanical power of the units
    pm_area = [[] for _ in range(n_a)]
    for u in range(cs.uinfo.shape[0]):
        kind, area, xs, co = (int(v) for v in cs.uinfo[u])
        name = f"pm{u}{sfx}"
        if kind == 0:
            kr = em.c(co + 6)
            L(f"{name} = {kr} * {S[xs + 1]} + (1.0 - {kr}) * {S[xs + 2]}")
        elif kind == 1:
            L(f"{name} = {S[xs + 1]}")
        elif kind == 2:
            L(f"{name} = -2.0 * {S[xs + 1]} + {S[xs + 2]}")
        else:
            L(f"{name} = {S[xs + 3]}")
        pm_area[area].append(name)
        k = u - int(ai[area, 3]) + 1
        sg[f"Pm{area + 1}.{k}"] = name
        # the quantity a GRC limits: thermal turbine Pt, hydro gate, gas compressor output
        sg[f"Pt{area + 1}.{k}"] = S[xs + (3 if kind == 3 else 1)]

    # frequency equations and ACE
    ace = []
    for a in range(n_a):
        xs, ac = int(ai[a, 2]), int(ai[a, 8])
        L(f"{K[xs]} = ({em.c(ac)} * ({' + '.join(pm_area[a])} - ld{a} - {ptie[a]}) - {df[a]}) * {em.c(ac + 1)}")
        name = f"ace{a}{sfx}"
        L(f"{name} = {em.c(ac + 2)} * {df[a]} + {ptie[a]}")
        ace.append(name)
        sg[f"ace{a + 1}"] = name

    # tie-lines and FACTS device dynamics; derivative of the total flows
    dline = []
    for l, ln in enumerate(sysm.lines):
        xs, co = int(cs.linfo[l, 2]), int(cs.linfo[l, 3])
        L(f"{K[xs]} = {em.c(co)} * ({df[ln.a]} - {df[ln.b]})")
        dline.append([K[xs]])
    for d in range(len(cs.devices)):
        line, sign, src, xs, co = (int(v) for v in cs.dinfo[d])
        lx = S[int(cs.linfo[line, 2])]
        sl = lx if sign > 0 else f"(-{lx})"
        L(f"{K[xs]} = {em.c(co)} * (-{S[xs]} + {em.c(co + 1)} * {df[src]} + {em.c(co + 2)} * {sl})")
        g = em.cval(co + 3)
        term = K[xs] if g == 1.0 else f"{em.c(co + 3)} * {K[xs]}"
        dline[line].append(("" if sign > 0 else "-") + term)
    dl_names = []
    for l in range(len(sysm.lines)):
        name = f"dpl{l}{sfx}"
        L(f"{name} = " + " + ".join(f"({t})" for t in dline[l]))
        dl_names.append(name)
    dace = []
    for a, expr in enumerate(area_sum(dl_names)):
        xs, ac = int(ai[a, 2]), int(ai[a, 8])
        name = f"dace{a}{sfx}"
        L(f"{name} = {em.c(ac + 2)} * {K[xs]} + ({expr})")
        dace.append(name)
        sg[f"dace{a + 1}"] = name

    # secondary controllers
    for a, spec in enumerate(cs.controllers):
        cst, cc = int(ai[a, 1]), int(ai[a, 9])
        e = ace[a]
        uc = f"uc{a}{sfx}"
        kind = spec.kind

        def derivative(n_row):
            """D[ACE]: N (ACE - xf) with filter state xf (N in row cc + n_row), or exact."""
            if spec.derivative is not DerivativeMode.FILTERED:
                return dace[a]
            de = f"de{a}{sfx}"
            L(f"{de} = {em.c(cc + n_row)} * ({e} - {S[cst + 1]})")
            L(f"{K[cst + 1]} = {de}")
            return de
        if kind is ControllerKind.NONE:
            L(f"{uc} = 0.0")
        elif kind is ControllerKind.I:
            L(f"{K[cst]} = {e}")
            L(f"{uc} = -{em.c(cc)} * {S[cst]}")
        elif kind is ControllerKind.PI:
            L(f"{K[cst]} = {e}")
            L(f"{uc} = -({em.c(cc)} * {e} + {em.c(cc + 1)} * {S[cst]})")
        elif kind is ControllerKind.PID:
            L(f"{K[cst]} = {e}")
            de = derivative(3)
            L(f"{uc} = -({em.c(cc)} * {e} + {em.c(cc + 1)} * {S[cst]} + {em.c(cc + 2)} * {de})")
        else:
            de = derivative(4)
            e1, e2, y = f"e1_{a}{sfx}", f"e2_{a}{sfx}", f"y{a}{sfx}"
            if spec.saturate:
                L(f"{e1} = min(max({em.c(cc)} * {e}, -1.0), 1.0)")
                L(f"{e2} = min(max({em.c(cc + 1)} * {de}, -1.0), 1.0)")
            else:
                L(f"{e1} = {em.c(cc)} * {e}")
                L(f"{e2} = {em.c(cc + 1)} * {de}")
            _emit_flc(L, e1, e2, [em.c(cc + r) for r in range(5, 12)], y, f"{a}{sfx}",
                      inside=spec.saturate)
            L(f"{K[cst]} = {y}")
            L(f"{uc} = -({em.c(cc + 2)} * {y} + {em.c(cc + 3)} * {S[cst]})")
        sg[f"uc{a + 1}"] = uc
        # communication delay: exactly nd whole steps (the value of the same stage nd steps ago)
        nd = int(ai[a, 7])
        u = f"u{a}{sfx}"
        if open_loop:
            L(f"{u} = uin{a}")
        elif nd > 0:
            L(f"{u} = BUF[{a}, slot{a}, st, b]")
            if delay_write:
                L(f"BUF[{a}, slot{a}, st, b] = {uc}")
        else:
            L(f"{u} = {uc}")
        sg[f"u{a + 1}"] = u

    # generating units
    for ui in range(cs.uinfo.shape[0]):
        kind, area, xs, co = (int(v) for v in cs.uinfo[ui])
        unit = sysm.areas[area].units[ui - int(ai[area, 3])]
        alpha = em.cval(co)
        ua = f"u{area}{sfx}" if alpha == 1.0 else f"{_lit(alpha)} * u{area}{sfx}"
        v = f"v{ui}{sfx}"
        L(f"{v} = {ua} - {df[area]} * {em.c(co + 1)}")
        if kind in (0, 1):
            if unit.deadband is None:
                pg = S[xs]
                L(f"{K[xs]} = ({v} - {S[xs]}) * {em.c(co + 2)}")
            else:
                pg = f"pg{ui}{sfx}"
                L(f"{pg} = {em.c(co + 3)} * {v} + {S[xs]}")
                L(f"{K[xs]} = ({em.c(co + 4)} * {v} - {S[xs]}) * {em.c(co + 2)}")
            rate = f"({pg} - {S[xs + 1]}) * {em.c(co + 5)}"
            rate = _rate_limited(rate, unit.grc)
            L(f"{K[xs + 1]} = {rate}")
            if kind == 0:
                L(f"{K[xs + 2]} = ({S[xs + 1]} - {S[xs + 2]}) * {em.c(co + 7)}")
        elif kind == 2:
            # governor (1 + s TR)/((1 + s T1)(1 + s T2)) as g = v/(1 + s T1) and the gate
            # T2 dh/dt = g + TR dg/dt - h (GRC on the gate rate); penstock
            # (1 - s Tw)/(1 + 0.5 s Tw) = -2 + 3/(1 + 0.5 s Tw) with lag state p
            dg = f"dg{ui}{sfx}"
            L(f"{dg} = ({v} - {S[xs]}) * {em.c(co + 2)}")
            L(f"{K[xs]} = {dg}")
            rate = f"({S[xs]} - {S[xs + 1]}) * {em.c(co + 3)} + {em.c(co + 7)} * {dg}"
            rate = _rate_limited(rate, unit.grc)
            L(f"{K[xs + 1]} = {rate}")
            L(f"{K[xs + 2]} = (3.0 * {S[xs + 1]} - {S[xs + 2]}) * {em.c(co + 5)}")
        else:
            L(f"{K[xs]} = ({v} - {em.c(co + 3)} * {S[xs]}) * {em.c(co + 2)}")
            gov = f"gov{ui}{sfx}"
            L(f"{gov} = {em.c(co + 4)} * {S[xs]} + {S[xs + 1]}")
            L(f"{K[xs + 1]} = ((1.0 - {em.c(co + 4)}) * {S[xs]} - {S[xs + 1]}) * {em.c(co + 5)}")
            fuel = f"fuel{ui}{sfx}"
            L(f"{fuel} = -{em.c(co + 7)} * {gov} + {S[xs + 2]}")
            L(f"{K[xs + 2]} = ((1.0 + {em.c(co + 7)}) * {gov} - {S[xs + 2]}) * {em.c(co + 6)}")
            rate = f"({fuel} - {S[xs + 3]}) * {em.c(co + 8)}"
            rate = _rate_limited(rate, unit.grc)
            L(f"{K[xs + 3]} = {rate}")

    # objective integrands
    sa = " + ".join(f"abs({e})" for e in ace)
    sq = " + ".join(f"{e} * {e}" for e in ace)
    ft = " + ".join([f"abs({d})" for d in df] + [f"abs({p})" for p in lines_tot])
    L(f"ia{sfx} = {sa}")
    L(f"iq{sfx} = {sq}")
    L(f"if_{sfx} = {ft}")
    return sg


def _emit_mf(L, x, a, iw0, iw1, m, inside: bool = False):
    """Five triangular sets of one FLC input; ``iw0`` = 1/(1 - a), ``iw1`` = 1/a.

    ``inside``: the input is known to lie in [-1, 1] (saturated), so the shoulders need
    no test for leaving the universe.
    """
    lo = "" if inside else f" if {x} >= -1.0 else 0.0"
    hi = "" if inside else f" if {x} <= 1.0 else 0.0"
    L(f"{m}0 = (min(max((-{a} - {x}) * {iw0}, 0.0), 1.0){lo})")
    L(f"{m}1 = max(0.0, min(({x} + 1.0) * {iw0}, -{x} * {iw1}))")
    L(f"{m}2 = max(0.0, min(({x} + {a}) * {iw1}, ({a} - {x}) * {iw1}))")
    L(f"{m}3 = max(0.0, min({x} * {iw1}, (1.0 - {x}) * {iw0}))")
    L(f"{m}4 = (min(max(({x} - {a}) * {iw0}, 0.0), 1.0){hi})")


def _binary(op: str):
    """The method pair (x op o, o op x) of :class:`_Sym` for one operator."""

    def fwd(self, o):
        return _Sym(f"({self.e} {op} {_Sym._s(o)})")

    def rev(self, o):
        return _Sym(f"({_Sym._s(o)} {op} {self.e})")

    return fwd, rev


class _Sym:
    """A code expression that supports + - * with numbers and other expressions.

    The centroid coefficients below are written once as formulas in the output peak
    ``ay``: with a literal ``ay`` they are evaluated to numbers here, with a per-candidate
    ``ay`` (tuned MFs) they become emitted expressions that LLVM simplifies.
    """

    __slots__ = ("e",)

    def __init__(self, e: str):
        self.e = e

    @staticmethod
    def _s(v) -> str:
        return v.e if isinstance(v, _Sym) else _lit(float(v))

    __add__, __radd__ = _binary("+")
    __sub__, __rsub__ = _binary("-")
    __mul__, __rmul__ = _binary("*")

    def __neg__(self):
        return _Sym(f"(-{self.e})")


def _centroid_coefficients(ay):
    """Coefficients of the exact centroid as polynomials in the five clip levels.

    The output sets have peaks (-1, -ay, 0, ay, 1); segment j = 0..3 spans [q_j, q_j + w_j]
    between peaks j and j + 1, w = (1 - ay, ay, ay, 1 - ay), q = (-1, -ay, 0, ay).  On
    segment j the aggregate is f(s) = max(min(c_j, 1 - s), min(c_{j+1}, s)), s in [0, 1],
    and by inclusion-exclusion, with o_j = g - g^2 and g = min(c_j, c_{j+1}, 1/2)::

        int f ds   = I(c_j) + I(c_{j+1}) - o_j,            I(c) = c - c^2/2
        int s f ds = P(c_j) + Q(c_{j+1}) - o_j / 2,        P(c) = (1 - (1 - c)^3)/6,
                                                            Q(c) = c/2 - c^3/6

    The area is den = sum_j w_j int f ds and the first moment num = sum_j w_j (q_j int f ds
    + w_j int s f ds).  Collected per level k (P + Q = I)::

        den = sum_k c_k (d1_k + d2_k c_k)               - sum_j w_j o_j
        num = sum_k c_k (n1_k + c_k (n2_k + n3_k c_k)) - sum_j v_j o_j,   v_j = w_j q_j + w_j^2/2

    Returns ``(d1, d2, n1, n2, n3, w, v)``: lists of numbers (literal ``ay``) or
    :class:`_Sym` expressions.
    """
    wo = 1.0 - ay
    w = [wo, ay, ay, wo]
    q = [-1.0, -ay, 0.0, ay]
    wq = [w[j] * q[j] for j in range(4)]
    d1, d2, n1, n2, n3 = [], [], [], [], []
    for k in range(5):
        left, right = k - 1, k  # the segments that end / start at peak k
        alpha = (w[left] if left >= 0 else 0.0) + (w[right] if right <= 3 else 0.0)
        beta = (wq[left] if left >= 0 else 0.0) + (wq[right] if right <= 3 else 0.0)
        gamma = w[right] * w[right] if right <= 3 else 0.0  # weight of P(c_k)
        delta = w[left] * w[left] if left >= 0 else 0.0     # weight of Q(c_k)
        d1.append(alpha)
        d2.append(-0.5 * alpha)
        n1.append(beta + 0.5 * gamma + 0.5 * delta)
        n2.append(-0.5 * beta - 0.5 * gamma)
        n3.append((gamma - delta) * (1.0 / 6.0))
    v = [wq[j] + 0.5 * w[j] * w[j] for j in range(4)]
    return d1, d2, n1, n2, n3, w, v


def _rule_terms(rules: np.ndarray) -> tuple[str, list[tuple[tuple[int, ...], list[tuple[int, tuple[int, ...]]]]]]:
    """Factor the max-min rule aggregation (distributivity of the min/max lattice).

    ``max_j min(mu_i, nu_j) = min(mu_i, max_j nu_j)``: for each output set, the rules of
    one row (or one column) collapse to a single min.  Returns the orientation with fewer
    operations (``"row"``: factor over e1's sets) and, per output set, its terms
    ``(i, (j, ...))``.  Exact: min and max do not round.
    """
    best = None
    for orient, R in (("row", rules), ("col", rules.T)):
        per_out = []
        groups = set()
        for k in range(5):
            terms = []
            for i in range(5):
                cols = tuple(int(j) for j in np.nonzero(R[i] == k)[0])
                if cols:
                    terms.append((i, cols))
                    if len(cols) > 1:
                        groups.add(cols)
            per_out.append(terms)
        cost = sum(len(g) - 1 for g in groups) + sum(2 * len(t) - 1 for t in per_out if t)
        if best is None or cost < best[0]:
            best = (cost, orient, per_out)
    return best[1], best[2]


def _is_zero(v) -> bool:
    return not isinstance(v, _Sym) and float(v) == 0.0


def _times(coef, x: str) -> str:
    """``coef * x`` as code ('' when the literal coefficient is 0)."""
    if _is_zero(coef):
        return ""
    if not isinstance(coef, _Sym) and float(coef) == 1.0:
        return x
    return f"{_Sym._s(coef)} * {x}"


def _horner(x: str, coefs) -> str:
    """``x * (a1 + x * (a2 + x * a3 ...))`` as code, literal zeros dropped ('' if all 0)."""
    coefs = list(coefs)
    while coefs and _is_zero(coefs[-1]):
        coefs.pop()
    if not coefs:
        return ""
    inner = _Sym._s(coefs[-1])
    for a in reversed(coefs[:-1]):
        inner = f"{x} * {inner}" if _is_zero(a) else f"({_Sym._s(a)} + {x} * {inner})"
    return f"{x} * {inner}" if inner[0] == "(" or inner[0].isalpha() else f"{inner} * {x}"


def _emit_flc(L, e1, e2, mf, y, tag, inside: bool = False):
    """Emit the Mamdani FLC of spec section 2 with the exact centroid, inline.

    Memberships: five triangles at (-1, -a, 0, a, 1), feet at the neighbouring peaks,
    zero outside [-1, 1].  AND = min, implication = min, aggregation = max over the 25
    rules of :data:`~agclab.compiled.DEFAULT_RULES`, factored as in :func:`_rule_terms`
    (33 min/max instead of 45).  The centroid of the clipped, max-aggregated output sets
    is integrated exactly, as polynomials in the clip levels (:func:`_centroid_coefficients`);
    0 when no rule fires.  Inline code (no calls) keeps the loop over the block
    vectorisable.
    """
    a1, p1, q1, a2, p2, q2, ay = mf
    mx, my = f"fa{tag}_", f"fb{tag}_"
    _emit_mf(L, e1, a1, p1, q1, mx, inside)
    _emit_mf(L, e2, a2, p2, q2, my, inside)
    from .compiled import DEFAULT_RULES
    orient, per_out = _rule_terms(DEFAULT_RULES)
    outer, inner = (mx, my) if orient == "row" else (my, mx)
    made: dict[tuple[int, ...], str] = {}
    cl = []
    for k in range(5):
        terms = []
        for i, cols in per_out[k]:
            if len(cols) == 1:
                v = f"{inner}{cols[0]}"
            else:
                v = made.get(cols)
                if v is None:
                    v = made[cols] = f"nv{tag}_{''.join(map(str, cols))}"
                    expr = f"{inner}{cols[0]}"
                    for j in cols[1:]:
                        expr = f"max({expr}, {inner}{j})"
                    L(f"{v} = {expr}")
            terms.append(f"min({outer}{i}, {v})")
        expr = terms[0] if terms else "0.0"
        for t_ in terms[1:]:
            expr = f"max({expr}, {t_})"
        name = f"cl{tag}_{k}"
        L(f"{name} = {expr}")
        cl.append(name)
    try:
        ayv = float(ay)
    except ValueError:
        ayv = _Sym(ay)
    d1, d2, n1, n2, n3, w, v = _centroid_coefficients(ayv)
    dens = [_horner(c, (d1[k], d2[k])) for k, c in enumerate(cl)]
    nums = [_horner(c, (n1[k], n2[k], n3[k])) for k, c in enumerate(cl)]
    for j in range(4):
        g, ov = f"sg{tag}_{j}", f"so{tag}_{j}"
        L(f"{g} = min(min({cl[j]}, {cl[j + 1]}), 0.5)")
        L(f"{ov} = {g} * (1.0 - {g})")
        dens.append(_times(-w[j], ov))
        nums.append(_times(-v[j], ov))
    dens = [t for t in dens if t] or ["0.0"]
    nums = [t for t in nums if t] or ["0.0"]
    L(f"den{tag} = " + " + ".join(dens))
    L(f"num{tag} = " + " + ".join(nums))
    L(f"{y} = num{tag} / den{tag} if den{tag} > 0.0 else 0.0")


def _emit_stage(em: _Emitter, ind: str, record: bool, only: int | None = None) -> list[str]:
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
    sg = _emit_rhs(em, S, K, out, ind)
    if record:
        for r, name in enumerate(cs.signal_names):
            L(f"{em.w(em.oS + r)} = {sg[name]}")
    # objective integrals: the RK4 weights at the stage times t, t+h/2, t+h/2, t+h
    for r, expr in enumerate(("wt * tq * ia", "wt * ia", "wt * tq * iq", "wt * iq", "wt * tq * if_")):
        if only is None or r == only:
            L(f"{em.w(em.oJ + r)} += {expr}")
    for i in range(n):
        # A = 0 + k, A + 2k, A + 2k, A + k: the same roundings as keep * A + aw * k
        L(f"{em.w(em.oA + i)} += aw * k{i}")
        L(f"{em.w(em.oXS + i)} = {em.w(em.oX + i)} + nxt * k{i}")
    return out


def _emit_update(em: _Emitter, ind: str) -> list[str]:
    """Emit x += h/6 (k1 + 2 k2 + 2 k3 + k4) and the divergence check for candidate ``b``."""
    n = em.cs.n_states
    out = [f"{ind}n{i} = {em.w(em.oX + i)} + h6 * {em.w(em.oA + i)}" for i in range(n)]
    # divergence: the 1-norm of the state (NaN and inf propagate through the sum)
    out.append(f"{ind}nrm = " + " + ".join(f"abs(n{i})" for i in range(n)))
    # ... and a frequency deviation no power system survives (|df_i| > df_limit Hz)
    dfs = [int(em.cs.ainfo[a, 2]) for a in range(em.cs.n_areas)]
    out.append(f"{ind}dfm = " + " + ".join(f"(0.0 if abs(n{i}) <= df_limit else 1.0)" for i in dfs))
    out.append(f"{ind}bad = (not (nrm < bound)) | (dfm > 0.0) | (ST[b] == 1)")
    out.append(f"{ind}ST[b] = 1 if bad else ST[b]")
    # a diverged lane is flagged, not reset: it runs on (to inf or NaN, which cost no
    # more than finite numbers) until the next check point retires it, and its numbers
    # are never reported (+inf objectives, NaN signals)
    for i in range(n):
        out.append(f"{ind}{em.w(em.oX + i)} = n{i}")
        out.append(f"{ind}{em.w(em.oXS + i)} = n{i}")
        out.append(f"{ind}{em.w(em.oA + i)} = 0.0")
    return out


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
      ``stride`` steps and at t = T (the trajectory mode).

    numba compiles each on its first call, so a tuning run never pays for ``sim_rec``.
    """
    delays = cs.delay_steps(dt)
    ainfo = cs.ainfo.copy()
    ainfo[:, 7] = delays
    cs_d = _with_ainfo(cs, ainfo)
    em = _Emitter(cs_d)
    stage_plain = _emit_stage(em, " " * 20, record=False)
    stage_only = [_emit_stage(em, " " * 20, record=False, only=k) for k in range(5)]
    stage_rec = _emit_stage(em, " " * 20, record=True)
    update = _emit_update(em, " " * 16)
    coef_loads = [f"c{r} = {em.w(r)}" for r in sorted(em.used)]
    n_a = cs.n_areas
    dmax = max(1, int(delays.max()) if delays.size else 1)
    ind = " " * 12
    src = [
        '"""Generated by agclab.codegen for one compiled system; do not edit."""',
        "import numpy as np",
        "from numba import njit",
        "",
        "_FM = {'nsz', 'arcp', 'contract', 'afn', 'reassoc'}  # no 'nnan'/'ninf': divergence tests see NaN",
        "",
        "",
    ]

    def function(name, stage, rec):
        return [
        "@njit(cache=True, nogil=True, fastmath=_FM, error_model='numpy', boundscheck=False)",
        f"def {name}(coef, TS, LV, LM, h, n_steps, thr, obj, bound, df_limit, check_every, stride, REC, Jout, stout):",
        '    """Advance P candidates (columns of coef) block by block; see agclab.codegen."""',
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
        f"        W = np.zeros({em.size * em.B})",
        "        for r in range(n_coef):",
        "            for b in range(B):",
        "                W[r * B + b] = coef[r, b0 + min(b, nb - 1)]",
        "        ST = np.zeros(B, dtype=np.int8)",
        f"        BUF = np.zeros(({n_a}, {dmax}, 4, B))",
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
        *[f"{ind}slot{a} = step % {int(delays[a])}" for a in range(n_a) if delays[a] > 0],
        f"{ind}for st in range(4):",
        f"{ind}    if last and st > 0:",
        f"{ind}        break",
        f"{ind}    tq = t0 if st == 0 else (t0 + h if st == 3 else t0 + half)",
        f"{ind}    wt = 0.0 if last else (h6 if (st == 0 or st == 3) else 2.0 * h6)",
                f"{ind}    aw = 2.0 if (st == 1 or st == 2) else 1.0",
        f"{ind}    nxt = half if st < 2 else (h if st == 2 else 0.0)",
        f"{ind}    rec_now = record and st == 0",
        *[f"{ind}    ld{a} = (LV[seg, {a}] + LM[seg, {a}] * (tq - TS[seg])) if seg >= 0 else 0.0"
          for a in range(n_a)],
        f"{ind}    for b in range(B):",
        *[f"{ind}        {ln}" for ln in coef_loads],
        *stage,
        # sim_rec: the stage's signals sit in rows of W (stored unconditionally: a test
        # inside the loop would stop vectorisation); recorded steps copy them out here
        *([f"{ind}    if rec_now:",
           f"{ind}        for r in range({cs.n_signals}):",
           f"{ind}            for b in range(B):",
           f"{ind}                REC[ri, r, b0 + b] = W[({em.oS} + r) * B + b] if ST[b] != 1 else np.nan"]
          if rec else []),
        f"{ind}if last:",
        f"{ind}    break",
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
        "            for r in range(5):",
        f"                Jout[b0 + b, r] = np.inf if s_ == 1 else W[({em.oJ} + r) * B + b]",
        "",
        ]

    def compacting(name, stage):
        """The batched kernel: each block runs alone from one check point to the next (its
        work array stays in L1), and at every check point the candidates still running are
        packed into the fewest blocks, so those that passed their thresholds (or diverged)
        stop costing time; a part-full last block runs only the SUB-lane groups that hold
        candidates (its loop has a runtime trip count of 8 or 16: half the cost when <= 8
        remain).  Lanes never interact, so a candidate's numbers do not depend on which
        lane or block it runs in."""
        lane_rows = em.size
        sub = kernels.SUB_BLOCK
        return [
        "@njit(cache=True, nogil=True, fastmath=_FM, error_model='numpy', boundscheck=False)",
        f"def {name}(coef, TS, LV, LM, h, n_steps, thr, obj, bound, df_limit, check_every, stride, REC, Jout, stout):",
        '    """Objectives and status of P candidates (columns of coef); see agclab.codegen."""',
        f"    B = {em.B}",
        "    P = coef.shape[1]",
        "    n_coef = coef.shape[0]",
        "    n_seg = TS.shape[0]",
        "    half = 0.5 * h",
        "    h6 = h / 6.0",
        "    nblk = (P + B - 1) // B",
        f"    WA = np.zeros((nblk, {lane_rows * em.B}))",
        "    STA = np.zeros((nblk, B), dtype=np.int8)",
        f"    BUFA = np.zeros((nblk, {n_a}, {dmax}, 4, B))",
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
        *[f"                slot{a} = step % {int(delays[a])}" for a in range(n_a) if delays[a] > 0],
        "                for st in range(4):",
        "                    tq = t0 if st == 0 else (t0 + h if st == 3 else t0 + half)",
        "                    wt = h6 if (st == 0 or st == 3) else 2.0 * h6",
        "                    aw = 2.0 if (st == 1 or st == 2) else 1.0",
        "                    nxt = half if st < 2 else (h if st == 2 else 0.0)",
        *[f"                    ld{a} = (LV[seg, {a}] + LM[seg, {a}] * (tq - TS[seg])) if seg >= 0 else 0.0"
          for a in range(n_a)],
        "                    for b in range(nl):",
        *[f"                        {ln}" for ln in coef_loads],
        *["    " + ln for ln in stage],
        "                for b in range(nl):",
        *["    " + ln for ln in update],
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
        "                        for r in range(5):",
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

    src += compacting("sim", stage_plain)
    for k, stage_k in enumerate(stage_only):  # numba compiles only the ones called
        src += compacting(f"sim_o{k}", stage_k)
    src += function("sim_rec", stage_rec, True)
    return "\n".join(src)


def _with_ainfo(cs: CompiledSystem, ainfo: np.ndarray) -> CompiledSystem:
    from dataclasses import replace

    return replace(cs, ainfo=ainfo)


def _import_source(src: str):
    """Write ``src`` to the cache folder (named by its hash) and import it once."""
    key = hashlib.sha256(src.encode()).hexdigest()[:20]
    mod = _CACHE.get(key)
    if mod is not None:
        return mod
    path = cache_dir() / f"agk_{key}.py"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(src)
        os.replace(tmp, path)  # atomic: concurrent processes never see a torn module
    name = f"agclab_generated_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    _CACHE[key] = mod
    return mod


def get_kernels(cs: CompiledSystem, dt: float):
    """The generated kernel module of ``cs`` at step ``dt`` (built, cached and imported once).

    The module has ``sim`` and ``sim_rec`` (see :func:`generate_source`); numba compiles
    each on its first call and caches the machine code next to the module, so later
    processes load it.
    """
    key = float(dt)
    mod = cs._kernels.get(key)
    if mod is None:  # generating the source costs ~1 ms: once per system and step
        mod = cs._kernels[key] = _import_source(generate_source(cs, dt))
    return mod


def flc_kernel():
    """A compiled ``flc_eval(e1, e2, a_e1, a_e2, a_y)`` built from the kernels' FLC code."""
    body: list[str] = []
    L = lambda s: body.append(" " * 8 + s)  # noqa: E731
    L("e1 = E1[b]")
    L("e2 = E2[b]")
    _emit_flc(L, "e1", "e2", ["a1", "p1", "q1", "a2", "p2", "q2", "ay"], "y", "")
    L("out[b] = y")
    src = "\n".join([
        '"""Generated by agclab.codegen: the FLC alone; do not edit."""',
        "import numpy as np",
        "from numba import njit",
        "",
        "@njit(cache=True, error_model='numpy')",
        "def flc_eval(E1, E2, a1, a2, ay):",
        "    p1 = 1.0 / (1.0 - a1)",
        "    q1 = 1.0 / a1",
        "    p2 = 1.0 / (1.0 - a2)",
        "    q2 = 1.0 / a2",
        "    out = np.empty(E1.shape[0])",
        "    for b in range(E1.shape[0]):",
        *body,
        "    return out",
        "",
    ])
    return _import_source(src).flc_eval
