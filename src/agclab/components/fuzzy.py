"""Mamdani fuzzy logic controllers configured by data, with the exact centroid.

An :class:`FLC` is two inputs and one output on the universe [-1, 1], each with 3, 5 or
7 (or any number >= 2 of) triangular or trapezoidal membership functions, and a rule
table: ``rules[i][j]`` is the output set fired by input-1 set ``i`` and input-2 set ``j``
(``-1``: no rule).  Inference is MATLAB's default Mamdani system: AND = min, implication
= min (clipping), aggregation = max, and the centroid of the aggregated output set.

The centroid is exact.  The output sets must form a *strong fuzzy partition* (adjacent
sets cross on complementary ramps, as every uniform triangular or trapezoidal family
does), so on each ramp only two clipped sets are non-zero and the aggregate is
``max(min(c_j, 1 - s), min(c_{j+1}, s))``; on a plateau it is the clip level.  Both
integrate in closed form as polynomials in the clip levels (:func:`centroid_coefficients`),
so the kernel evaluates them with no branch and no sampling.

The paper's controller (spec section 2) is :meth:`FLC.paper`: five triangles per
variable at (-1, -0.5, 0, 0.5, 1) and its 25 rules.  Its sets can be made tunable (one
symmetric peak ``a`` per variable, sets at (-1, -a, 0, a, 1)), see
:class:`~agclab.components.controllers.fpid.FPID`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from . import expr as E

__all__ = ["MembershipSet", "FLC", "PAPER_RULES", "uniform_rules", "centroid_coefficients",
           "memberships", "mamdani", "rule_terms"]

#: The spec's 25-rule base (rows e1 = ACE, columns e2 = dACE; 0..4 = NB, NS, Z, PS, PB).
PAPER_RULES = ((0, 0, 1, 1, 2),
               (0, 1, 1, 2, 3),
               (1, 1, 2, 3, 3),
               (1, 2, 3, 3, 4),
               (2, 3, 3, 4, 4))


@dataclass(frozen=True)
class MembershipSet:
    """The membership functions of one variable on [-1, 1], in ascending order.

    Each function is ``(a, b, c, d)``: zero left of ``a``, rising to 1 at ``b``, 1 up to
    ``c``, falling to zero at ``d`` (a triangle has ``b == c``).  The first may be a left
    shoulder (``a == b == -1``), the last a right shoulder (``c == d == 1``); outside
    [-1, 1] every membership is 0 (scikit-fuzzy's convention on its universe).

    ``symmetric_peak``: the set is the symmetric five-triangle family (-1, -a, 0, a, 1)
    whose peak ``a`` may be a per-candidate parameter (tuned MF shapes).
    """

    mfs: tuple[tuple[float, float, float, float], ...]
    symmetric_peak: bool = False

    def __post_init__(self):
        mfs = []
        for k, m in enumerate(self.mfs):
            t = tuple(float(v) for v in m)
            if len(t) == 3:
                t = (t[0], t[1], t[1], t[2])
            if len(t) != 4:
                raise ConfigError(f"membership function {k}: give (left, peak, right) or "
                                  f"(left, top-left, top-right, right), got {m!r}")
            a, b, c, d = t
            if not all(math.isfinite(v) for v in t) or not (-1.0 <= a <= b <= c <= d <= 1.0):
                raise ConfigError(f"membership function {k}: need -1 <= a <= b <= c <= d <= 1, got {m!r}")
            if a == b and a != -1.0:
                raise ConfigError(f"membership function {k}: a vertical rising edge is allowed only "
                                  f"at the universe's left end -1 (a left shoulder), got {m!r}")
            if c == d and d != 1.0:
                raise ConfigError(f"membership function {k}: a vertical falling edge is allowed only "
                                  f"at the universe's right end 1 (a right shoulder), got {m!r}")
            mfs.append(t)
        if len(mfs) < 2:
            raise ConfigError(f"a variable needs at least 2 membership functions, got {len(mfs)}")
        object.__setattr__(self, "mfs", tuple(mfs))

    @classmethod
    def uniform(cls, n: int, shape: str = "triangular", top: float = 0.5) -> "MembershipSet":
        """``n`` evenly spaced sets on [-1, 1] forming a strong partition.

        ``shape = "triangular"``: peaks at -1, ..., 1 (shoulders at the ends).
        ``"trapezoidal"``: each set has a flat top of ``top`` times the spacing, ramps
        shared with its neighbours.
        """
        if not isinstance(n, int) or isinstance(n, bool) or n < 2:
            raise ConfigError(f"the number of membership functions must be an integer >= 2, got {n!r}")
        h = 2.0 / (n - 1)
        if shape == "triangular":
            pk = [-1.0 + k * h for k in range(n)]
            pk[-1] = 1.0
            return cls(tuple((pk[max(k - 1, 0)], pk[k], pk[k], pk[min(k + 1, n - 1)]) for k in range(n)))
        if shape == "trapezoidal":
            if not (0.0 < top < 1.0):
                raise ConfigError(f"the flat top must be a fraction in (0, 1) of the spacing, got {top!r}")
            half = 0.5 * top * h
            cen = [-1.0 + k * h for k in range(n)]
            cen[-1] = 1.0
            out = []
            for k in range(n):
                b = max(cen[k] - half, -1.0)
                c = min(cen[k] + half, 1.0)
                a = -1.0 if k == 0 else min(cen[k - 1] + half, 1.0)
                d = 1.0 if k == n - 1 else max(cen[k + 1] - half, -1.0)
                if k == 0:
                    a, b = -1.0, -1.0
                if k == n - 1:
                    c, d = 1.0, 1.0
                out.append((a, b, c, d))
            return cls(tuple(out))
        raise ConfigError(f"unknown membership-function shape {shape!r}; allowed: 'triangular', 'trapezoidal'")

    @classmethod
    def symmetric5(cls, a: float = 0.5) -> "MembershipSet":
        """Five triangles at (-1, -a, 0, a, 1) (the paper's sets for a = 0.5)."""
        return cls(((-1.0, -1.0, -1.0, -a), (-1.0, -a, -a, 0.0), (-a, 0.0, 0.0, a), (0.0, a, a, 1.0),
                    (a, 1.0, 1.0, 1.0)), symmetric_peak=True)

    @property
    def n(self) -> int:
        return len(self.mfs)

    def is_partition(self) -> bool:
        """Whether the sets form a strong fuzzy partition (needed for the exact centroid)."""
        m = self.mfs
        if m[0][0] != -1.0 or m[0][1] != -1.0 or m[-1][2] != 1.0 or m[-1][3] != 1.0:
            return False
        return all(m[k][2] == m[k + 1][0] and m[k][3] == m[k + 1][1] and m[k][2] < m[k][3]
                   for k in range(len(m) - 1))

    def key(self):
        return (self.mfs, self.symmetric_peak)

    def membership(self, x) -> np.ndarray:
        """Numpy membership degrees (len(x), n): a reference evaluation for tests and docs."""
        x = np.asarray(x, dtype=float)
        out = np.zeros(x.shape + (self.n,))
        for k, (a, b, c, d) in enumerate(self.mfs):
            with np.errstate(divide="ignore", invalid="ignore"):
                rise = np.where(b > a, (x - a) / (b - a if b > a else 1.0), 1.0)
                fall = np.where(d > c, (d - x) / (d - c if d > c else 1.0), 1.0)
            mu = np.clip(np.minimum(np.minimum(rise, fall), 1.0), 0.0, 1.0)
            mu = np.where((x < -1.0) | (x > 1.0), 0.0, mu)
            out[..., k] = mu
        return out


def uniform_rules(n1: int, n2: int, n_out: int) -> tuple[tuple[int, ...], ...]:
    """The usual diagonal (PD-type) rule table.

    Input sets ``i`` (0..n1-1) and ``j`` (0..n2-1) fire the output set nearest to
    ``v = (i/(n1-1) + j/(n2-1)) / 2 * (n_out - 1)``, ties rounded away from the middle
    set (so the table is odd-symmetric).  For 5 x 5 -> 5 this is the paper's table
    (:data:`PAPER_RULES`); for 3 x 3 -> 3 it is N N Z / N Z P / Z P P.
    """
    from fractions import Fraction

    mid = Fraction(n_out - 1, 2)
    half = Fraction(1, 2)
    out = []
    for i in range(n1):
        row = []
        for j in range(n2):  # exact arithmetic: the ties are exact ties
            v = (Fraction(i, n1 - 1) + Fraction(j, n2 - 1)) / 2 * (n_out - 1)
            row.append(math.floor(v + half) if v >= mid else math.ceil(v - half))
        out.append(tuple(row))
    return tuple(out)


@dataclass(frozen=True)
class FLC:
    """A two-input Mamdani FLC on [-1, 1] (data only; see the module docstring).

    Parameters
    ----------
    e1, e2 : MembershipSet
        The inputs' sets (FPID: e1 = K1 ACE, e2 = K2 dACE/dt).
    y : MembershipSet
        The output's sets (a strong partition).
    rules : tuple of tuple of int, shape (e1.n, e2.n)
        Output set of each rule, -1 for none.
    """

    e1: MembershipSet
    e2: MembershipSet
    y: MembershipSet
    rules: tuple[tuple[int, ...], ...]

    def __post_init__(self):
        r = np.asarray(self.rules)
        if r.ndim != 2 or r.shape != (self.e1.n, self.e2.n):
            raise ConfigError(f"the rule table must have {self.e1.n} rows (sets of e1) and "
                              f"{self.e2.n} columns (sets of e2), got shape {r.shape}")
        if not np.issubdtype(r.dtype, np.integer):
            raise ConfigError("the rule table must hold integers (output set indices, -1 for no rule)")
        if r.size and (r.min() < -1 or r.max() >= self.y.n):
            raise ConfigError(f"rule outputs must be -1 (no rule) or 0..{self.y.n - 1}, got values "
                              f"{int(r.min())}..{int(r.max())}")
        if not self.y.is_partition():
            raise ConfigError("the output's membership functions must form a strong fuzzy partition "
                              "(adjacent sets share complementary ramps, shoulders at -1 and 1) for the "
                              "exact centroid; uniform triangular or trapezoidal sets do")
        object.__setattr__(self, "rules", tuple(tuple(int(v) for v in row) for row in r))

    @classmethod
    def paper(cls) -> "FLC":
        """The spec's FLC: five triangles per variable at (-1, -0.5, 0, 0.5, 1), 25 rules."""
        s = MembershipSet.symmetric5(0.5)
        return cls(s, s, s, PAPER_RULES)

    @classmethod
    def uniform(cls, n: int = 5, shape: str = "triangular", rules=None, n_out: int | None = None) -> "FLC":
        """``n`` uniform sets per input (``n_out`` for the output, default ``n``), and a rule
        table (default :func:`uniform_rules`; the paper's table for the 5-set triangles)."""
        m = n if n_out is None else n_out
        if shape == "triangular" and n == 5 and m == 5:
            s = MembershipSet.symmetric5(0.5)
            return cls(s, s, s, PAPER_RULES if rules is None else rules)
        si, so = MembershipSet.uniform(n, shape), MembershipSet.uniform(m, shape)
        return cls(si, si, so, uniform_rules(n, n, m) if rules is None else rules)

    @property
    def is_symmetric5(self) -> bool:
        return all(s.symmetric_peak and s.n == 5 for s in (self.e1, self.e2, self.y))

    def key(self):
        return (self.e1.key(), self.e2.key(), self.y.key(), self.rules)

    def __repr__(self):
        if self == FLC.paper():
            return "FLC.paper()"
        return (f"FLC(e1={self.e1.mfs!r}, e2={self.e2.mfs!r}, y={self.y.mfs!r}, "
                f"rules={self.rules!r})")


# ----------------------------------------------------------------------------- emission
def _shape_exprs(mset: MembershipSet, peak=None):
    """Breakpoints (a, b, c, d) of each set as expressions, and the reciprocal slopes.

    For a symmetric set the breakpoints are written in ``peak`` (a per-candidate
    coefficient, or a constant); the slope reciprocals ``1/(1 - a)`` and ``1/a`` come with
    it as ``peak = (a, 1/(1 - a), 1/a)``.
    """
    if mset.symmetric_peak and peak is not None:
        a, iw0, iw1 = peak
        m1 = E.const(-1.0)
        p1 = E.const(1.0)
        z = E.const(0.0)
        na = -a
        pts = [(m1, m1, m1, na), (m1, na, na, z), (na, z, z, a), (z, a, a, p1), (a, p1, p1, p1)]
        rec = [(None, iw0), (iw0, iw1), (iw1, iw1), (iw1, iw0), (iw0, None)]
        return pts, rec
    pts, rec = [], []
    for (a, b, c, d) in mset.mfs:
        pts.append(tuple(E.const(v) for v in (a, b, c, d)))
        rec.append((E.const(1.0 / (b - a)) if b > a else None, E.const(1.0 / (d - c)) if d > c else None))
    return pts, rec


def memberships(x: E.Expr, mset: MembershipSet, peak=None, inside: bool = False) -> list[E.Expr]:
    """Membership degrees of ``x`` in each set of ``mset`` (branch-free expressions).

    ``inside``: ``x`` is known to lie in [-1, 1] (saturated), so the shoulders need no
    test for leaving the universe.
    """
    pts, rec = _shape_exprs(mset, peak)
    out = []
    for (a, b, c, d), (rr, rf), raw in zip(pts, rec, mset.mfs):
        left_sh = raw[0] == raw[1] == -1.0
        right_sh = raw[2] == raw[3] == 1.0
        if left_sh and right_sh:
            mu = E.const(1.0)
            if not inside:
                mu = E.select(x >= -1.0, E.select(x <= 1.0, 1.0, 0.0), 0.0)
        elif left_sh:
            mu = E.clip((d - x) * rf, 0.0, 1.0)
            if not inside:
                mu = E.select(x >= -1.0, mu, 0.0)
        elif right_sh:
            mu = E.clip((x - a) * rr, 0.0, 1.0)
            if not inside:
                mu = E.select(x <= 1.0, mu, 0.0)
        elif raw[1] == raw[2]:
            mu = E.maximum(0.0, E.minimum((x - a) * rr, (d - x) * rf))
        else:
            mu = E.maximum(0.0, E.minimum(E.minimum((x - a) * rr, (d - x) * rf), 1.0))
        out.append(mu)
    return out


def rule_terms(rules) -> tuple[str, list[list[tuple[int, tuple[int, ...]]]]]:
    """Factor the max-min rule aggregation (distributivity of the min/max lattice).

    ``max_j min(mu_i, nu_j) = min(mu_i, max_j nu_j)``: for each output set, the rules of
    one row (or one column) collapse to a single min.  Returns the orientation with fewer
    operations (``"row"``: factor over e1's sets) and, per output set, its terms
    ``(i, (j, ...))``.  Exact: min and max do not round.
    """
    R0 = np.asarray(rules)
    n_out = int(R0.max()) + 1 if R0.size else 0
    best = None
    for orient, R in (("row", R0), ("col", R0.T)):
        per_out = []
        groups = set()
        for k in range(n_out):
            terms = []
            for i in range(R.shape[0]):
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


def centroid_coefficients(ramps, plateaus=()):
    """Coefficients of the exact centroid as polynomials in the output sets' clip levels.

    ``ramps``: per ramp j (between output sets j and j + 1), its start ``q_j`` and width
    ``w_j``; ``plateaus``: per set k, ``(start, width)`` of its flat top (triangles: none).
    On ramp j the aggregate is f(s) = max(min(c_j, 1 - s), min(c_{j+1}, s)), s in [0, 1],
    and by inclusion-exclusion, with o_j = g - g^2 and g = min(c_j, c_{j+1}, 1/2)::

        int f ds   = I(c_j) + I(c_{j+1}) - o_j,            I(c) = c - c^2/2
        int s f ds = P(c_j) + Q(c_{j+1}) - o_j / 2,        P(c) = (1 - (1 - c)^3)/6,
                                                            Q(c) = c/2 - c^3/6

    The area is den = sum_j w_j int f ds (+ plateau widths times their levels) and the
    first moment num = sum_j w_j (q_j int f ds + w_j int s f ds) (+ plateau moments).
    Collected per level k (P + Q = I)::

        den = sum_k c_k (d1_k + d2_k c_k)               - sum_j w_j o_j
        num = sum_k c_k (n1_k + c_k (n2_k + n3_k c_k)) - sum_j v_j o_j,   v_j = w_j q_j + w_j^2/2

    Returns ``(d1, d2, n1, n2, n3, w, v)``: numbers or expressions (per-candidate shapes).
    """
    q = [r[0] for r in ramps]
    w = [r[1] for r in ramps]
    nr = len(w)
    wq = [w[j] * q[j] for j in range(nr)]
    d1, d2, n1, n2, n3 = [], [], [], [], []
    for k in range(nr + 1):
        left, right = k - 1, k  # the ramps that end / start at set k
        alpha = (w[left] if left >= 0 else 0.0) + (w[right] if right < nr else 0.0)
        beta = (wq[left] if left >= 0 else 0.0) + (wq[right] if right < nr else 0.0)
        gamma = w[right] * w[right] if right < nr else 0.0  # weight of P(c_k)
        delta = w[left] * w[left] if left >= 0 else 0.0     # weight of Q(c_k)
        a1 = alpha
        b1 = beta + 0.5 * gamma + 0.5 * delta
        if k < len(plateaus) and plateaus[k] is not None:
            ps, pw = plateaus[k]
            a1 = a1 + pw
            b1 = b1 + (ps * pw + 0.5 * pw * pw)
        d1.append(a1)
        d2.append(-0.5 * alpha)
        n1.append(b1)
        n2.append(-0.5 * beta - 0.5 * gamma)
        n3.append((gamma - delta) * (1.0 / 6.0))
    v = [wq[j] + 0.5 * w[j] * w[j] for j in range(nr)]
    return d1, d2, n1, n2, n3, w, v


def _zero(v) -> bool:
    """A literal zero coefficient (dropped: its term costs nothing)."""
    return (not isinstance(v, E.Expr) and float(v) == 0.0) or (
        isinstance(v, E.Expr) and v.is_const and v.value == 0.0)


def _times(coef, x: E.Expr):
    """``coef * x`` (None when the literal coefficient is 0)."""
    if _zero(coef):
        return None
    if _lit(coef) == 1.0:
        return x
    return E.as_expr(coef) * x


def _lit(v):
    if isinstance(v, E.Expr):
        return v.value if v.is_const else None
    return float(v)


def _horner(x: E.Expr, coefs):
    """``x * (a1 + x * (a2 + x * a3 ...))`` with literal zeros dropped (None if all are 0).

    Written so that the expression tree is the one the kernels have always evaluated:
    a dropped middle coefficient leaves the product ``x * x * a`` left to right.
    """
    coefs = list(coefs)
    while coefs and _zero(coefs[-1]):
        coefs.pop()
    if not coefs:
        return None
    # ``inner`` is a product of factors (left to right), or one parenthesised sum
    inner: list = [E.as_expr(coefs[-1])]
    for a in reversed(coefs[:-1]):
        if _zero(a):
            inner = [x] + inner
        else:
            inner = [E.as_expr(a) + _product([x] + inner)]
    if len(inner) == 1 and inner[0].is_const:
        return inner[0] * x
    return _product([x] + inner)


def _product(fs):
    out = fs[0]
    for f in fs[1:]:
        out = out * f
    return out


def mamdani(e1: E.Expr, e2: E.Expr, flc: FLC, peaks=(None, None, None), inside: bool = False) -> E.Expr:
    """The FLC's output for inputs ``e1``, ``e2`` (an expression; 0 when no rule fires).

    ``peaks``: for symmetric sets, ``(a, 1/(1 - a), 1/a)`` of e1, e2 and y (expressions:
    constants or per-candidate coefficients).  The rule aggregation is factored as in
    :func:`rule_terms`; the centroid is :func:`centroid_coefficients` in Horner form.
    """
    mx = memberships(e1, flc.e1, peaks[0], inside)
    my = memberships(e2, flc.e2, peaks[1], inside)
    orient, per_out = rule_terms(flc.rules)
    outer, inner = (mx, my) if orient == "row" else (my, mx)
    made: dict[tuple[int, ...], E.Expr] = {}
    n_out = flc.y.n
    cl = []
    for k in range(n_out):
        terms = []
        for i, cols in (per_out[k] if k < len(per_out) else []):
            if len(cols) == 1:
                v = inner[cols[0]]
            else:
                v = made.get(cols)
                if v is None:
                    v = inner[cols[0]]
                    for j in cols[1:]:
                        v = E.maximum(v, inner[j])
                    made[cols] = v
            terms.append(E.minimum(outer[i], v))
        acc = terms[0] if terms else E.const(0.0)
        for t in terms[1:]:
            acc = E.maximum(acc, t)
        cl.append(acc)
    ramps, plateaus = _output_geometry(flc.y, peaks[2])
    d1, d2, n1, n2, n3, w, v = centroid_coefficients(ramps, plateaus)
    dens = [_horner(c, (d1[k], d2[k])) for k, c in enumerate(cl)]
    nums = [_horner(c, (n1[k], n2[k], n3[k])) for k, c in enumerate(cl)]
    for j in range(len(w)):
        g = E.minimum(E.minimum(cl[j], cl[j + 1]), 0.5)
        ov = g * (1.0 - g)
        dens.append(_times(-w[j], ov))
        nums.append(_times(-v[j], ov))
    den = _sum([t for t in dens if t is not None])
    num = _sum([t for t in nums if t is not None])
    return E.select(den > 0.0, num / den, 0.0)


def _sum(ts):
    if not ts:
        return E.const(0.0)
    out = ts[0]
    for t in ts[1:]:
        out = out + t
    return out


def _output_geometry(y: MembershipSet, peak):
    """Ramps ``(q_j, w_j)`` and plateaus of the output partition (numbers or expressions)."""
    if y.symmetric_peak and peak is not None:
        ay = peak[0]
        if ay.is_const:
            ay = ay.value
        wo = 1.0 - ay
        w = [wo, ay, ay, wo]
        q = [-1.0, -ay, 0.0, ay]
        return list(zip(q, w)), ()
    m = y.mfs
    ramps = [(m[k][2], m[k][3] - m[k][2]) for k in range(len(m) - 1)]
    plateaus = [((b, c - b) if c > b else None) for (a, b, c, d) in m]
    return ramps, plateaus
