"""Symbolic expressions: what a component's equations are made of.

A component writes its equations as ordinary Python arithmetic on the objects it is
handed (``p.Tg``, ``x.Pt``, ``u.ace``).  Those objects are :class:`Expr` nodes, so
running the equations once builds an expression graph instead of numbers; the code
generator (:mod:`agclab.kernel`) turns the graph of the whole system into one
straight-line, branch-free loop body that LLVM vectorises, one candidate per SIMD lane.

Rules that keep the generated code fast and exact:

* **Branch-free.**  ``if`` on an expression raises :class:`~agclab.errors.ComponentError`;
  write :func:`select` (``a if cond else b`` as a vector select), :func:`minimum`,
  :func:`maximum`, :func:`clip` or ``abs(e)`` instead.
* **Constants fold.**  Arithmetic on two constants is done here, in Python floats (the
  same IEEE operations the machine would do), so an option or a fixed parameter costs
  nothing in the kernel.  Exact identities are applied too (``x * 1``, ``x + 0``,
  ``x - (-c)`` as ``x + c``, ``0 - x`` as ``-x``); nothing that could round differently.
* **Shared sub-expressions** (the same Python object used twice) are computed once.

The operators build the same expression tree as Python's precedence rules give for the
written formula, so ``-(p.KP * u.ace + p.KI * x.int)`` is evaluated exactly in that order.
"""

from __future__ import annotations

import itertools
import math
from typing import Iterable, Sequence

from ..errors import ComponentError

__all__ = ["Expr", "Cond", "const", "as_expr", "minimum", "maximum", "clip", "select",
           "absolute", "sqrt", "exp", "tanh", "sin", "cos", "sign", "Fold", "Delayed", "decay",
           "BRANCH_FREE_HINT", "FUNCTIONS"]

BRANCH_FREE_HINT = ("equations must be branch-free (one code path for every candidate): write "
                    "agclab.components.select(cond, a, b) instead of `a if cond else b`, and "
                    "minimum/maximum/clip instead of if/else")


class Expr:
    """A node of an expression graph (immutable once built)."""

    __slots__ = ("op", "args", "value", "name", "seq", "__weakref__")

    def __init__(self, op: str, args: tuple = (), value=None, name: str | None = None):
        self.op = op
        self.args = args
        self.value = value
        self.name = name
        # creation order: the code generator defines named values in this order (the
        # order the equations were written in), which also fixes how LLVM may reassociate
        self.seq = next(_SEQ)

    # -------------------------------------------------------------- queries
    @property
    def is_const(self) -> bool:
        return self.op == "const"

    def const_value(self) -> float | None:
        return float(self.value) if self.op == "const" else None

    def __repr__(self) -> str:
        if self.op == "const":
            return f"Expr(const {self.value!r})"
        if self.op in ("state", "coef", "signal", "port", "load", "input"):
            return f"Expr({self.op} {self.value!r})"
        return f"Expr({self.op}, {len(self.args)} args)"

    def __bool__(self):
        raise ComponentError(BRANCH_FREE_HINT)

    def __float__(self):
        if self.op == "const":
            return float(self.value)
        raise ComponentError("an equation used a per-candidate quantity as a Python float (math.tanh(x), "
                             f"float(x)?); {FUNCTIONS_HINT}. " + BRANCH_FREE_HINT)

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        """numpy's functions on an expression (``np.tanh(x.e)``): the supported ones
        (:data:`FUNCTIONS`) become expression nodes, any other is refused with the list."""
        fn = _UFUNCS.get(ufunc.__name__) if method == "__call__" and not kwargs else None
        if fn is None:
            raise ComponentError(f"numpy.{ufunc.__name__}{'' if method == '__call__' else '.' + method} "
                                 f"is not supported in an equation; {FUNCTIONS_HINT}")
        return fn(*inputs)

    __hash__ = object.__hash__  # identity: the same object is the same sub-expression

    # -------------------------------------------------------------- arithmetic
    # + - * / and their reflections are attached after the folding constructors they
    # call (_add, _sub, _mul, _div), see _arithmetic below

    def __neg__(self):
        if self.op == "const":
            return const(-self.value)
        return Expr("neg", (self,))

    def __pos__(self):
        return self

    def __abs__(self):
        if self.op == "const":
            return const(abs(self.value))
        return Expr("call", (self,), "abs")

    def __pow__(self, k):
        if isinstance(k, int) and not isinstance(k, bool) and k >= 1:
            out = self
            for _ in range(k - 1):
                out = out * self
            return out
        raise ComponentError(f"only whole positive powers (x ** 2) are supported, got ** {k!r}")

    # -------------------------------------------------------------- comparisons
    def __lt__(self, o):
        return Cond("<", self, as_expr(o))

    def __le__(self, o):
        return Cond("<=", self, as_expr(o))

    def __gt__(self, o):
        return Cond(">", self, as_expr(o))

    def __ge__(self, o):
        return Cond(">=", self, as_expr(o))


_SEQ = itertools.count()


class Cond:
    """A comparison of two expressions, only usable as the condition of :func:`select`."""

    __slots__ = ("op", "a", "b")

    def __init__(self, op: str, a: Expr, b: Expr):
        self.op, self.a, self.b = op, a, b

    def __bool__(self):
        raise ComponentError(BRANCH_FREE_HINT)


def const(v) -> Expr:
    """A literal constant (folded into the generated code)."""
    v = float(v)
    return Expr("const", (), v)


def as_expr(v) -> Expr:
    """``v`` as an :class:`Expr` (numbers become constants)."""
    if isinstance(v, Expr):
        return v
    if isinstance(v, Cond):
        raise ComponentError("a comparison is not a number; use it as select(cond, a, b)")
    if isinstance(v, bool):
        raise ComponentError(f"expected a number or an expression, got {v!r}")
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ComponentError(f"expected a number or an expression, got {v!r}") from None
    return const(f)


def _c(e: Expr) -> float | None:
    return e.value if e.op == "const" else None


def _add(a: Expr, b: Expr) -> Expr:
    ca, cb = _c(a), _c(b)
    if ca is not None and cb is not None:
        return const(ca + cb)
    if cb == 0.0:
        return a
    if ca == 0.0:
        return b
    if b.op == "neg":                      # a + (-y) is a - y exactly
        return Expr("-", (a, b.args[0]))
    return Expr("+", (a, b))


def _sub(a: Expr, b: Expr) -> Expr:
    ca, cb = _c(a), _c(b)
    if ca is not None and cb is not None:
        return const(ca - cb)
    if cb == 0.0:
        return a
    if ca == 0.0:                          # 0 - y is -y (up to the sign of zero)
        return -b
    if cb is not None and cb < 0.0:        # x - (-c) is x + c exactly
        return Expr("+", (a, const(-cb)))
    if b.op == "neg":                      # x - (-y) is x + y exactly
        return Expr("+", (a, b.args[0]))
    return Expr("-", (a, b))


def _mul(a: Expr, b: Expr) -> Expr:
    ca, cb = _c(a), _c(b)
    if ca is not None and cb is not None:
        return const(ca * cb)
    if cb == 1.0:
        return a
    if ca == 1.0:
        return b
    return Expr("*", (a, b))


def _div(a: Expr, b: Expr) -> Expr:
    ca, cb = _c(a), _c(b)
    if ca is not None and cb is not None:
        if cb == 0.0:
            raise ComponentError("division by the constant 0 in an equation")
        return const(ca / cb)
    if cb == 1.0:
        return a
    return Expr("/", (a, b))


def _arithmetic(build, port_continues: bool):
    """``Expr``'s operator and its reflection for the constructor ``build(a, b)``.

    ``port_continues``: with a :class:`Fold` (a port) on the right, the port's own
    reflected operator continues the sum term by term, so the forward operator steps
    aside (``NotImplemented``)."""
    def forward(self, o):
        if port_continues and isinstance(o, Fold):
            return NotImplemented
        return build(self, as_expr(o))

    def reflected(self, o):
        return build(as_expr(o), self)

    return forward, reflected


Expr.__add__, Expr.__radd__ = _arithmetic(_add, True)
Expr.__sub__, Expr.__rsub__ = _arithmetic(_sub, True)
Expr.__mul__, Expr.__rmul__ = _arithmetic(_mul, True)
Expr.__truediv__, Expr.__rtruediv__ = _arithmetic(_div, False)


def minimum(a, b) -> Expr:
    """``min(a, b)`` (branch-free)."""
    a, b = as_expr(a), as_expr(b)
    if a.is_const and b.is_const:
        return const(min(a.value, b.value))
    return Expr("call", (a, b), "min")


def maximum(a, b) -> Expr:
    """``max(a, b)`` (branch-free)."""
    a, b = as_expr(a), as_expr(b)
    if a.is_const and b.is_const:
        return const(max(a.value, b.value))
    return Expr("call", (a, b), "max")


def clip(x, lo, hi) -> Expr:
    """``min(max(x, lo), hi)``: ``x`` limited to ``[lo, hi]``."""
    return minimum(maximum(x, lo), hi)


def absolute(x) -> Expr:
    """``|x|``."""
    return abs(as_expr(x))


def sqrt(x) -> Expr:
    """``sqrt(x)`` (NaN for x < 0, which the divergence check catches)."""
    x = as_expr(x)
    if x.is_const:
        return const(math.sqrt(x.value)) if x.value >= 0 else const(math.nan)
    return Expr("call", (x,), "np.sqrt")


def exp(x) -> Expr:
    """``exp(x)``."""
    x = as_expr(x)
    if x.is_const:
        return const(math.exp(x.value))
    return Expr("call", (x,), "np.exp")


def _unary(name: str, code: str, fn):
    def f(x) -> Expr:
        x = as_expr(x)
        if x.is_const:
            return const(fn(x.value))
        return Expr("call", (x,), code)

    f.__name__ = name
    return f


tanh = _unary("tanh", "np.tanh", math.tanh)
tanh.__doc__ = """``tanh(x)`` (``numpy.tanh(x)`` works too): a smooth saturation to (-1, 1)."""
sin = _unary("sin", "np.sin", math.sin)
sin.__doc__ = """``sin(x)``, x in rad (``numpy.sin(x)`` works too)."""
cos = _unary("cos", "np.cos", math.cos)
cos.__doc__ = """``cos(x)``, x in rad (``numpy.cos(x)`` works too)."""
sign = _unary("sign", "np.sign", lambda v: float(math.nan if math.isnan(v) else (v > 0) - (v < 0)))
sign.__doc__ = """``sign(x)``: -1, 0 or 1 (``numpy.sign(x)`` works too); it is discontinuous at 0."""


def select(cond: Cond, a, b) -> Expr:
    """``a`` where ``cond`` holds, else ``b``: one vector select, no branch."""
    if not isinstance(cond, Cond):
        raise ComponentError(f"select needs a comparison such as x >= 0 as its condition, got {cond!r}")
    return Expr("select", (cond.a, cond.b, as_expr(a), as_expr(b)), cond.op)


class Fold:
    """A weighted sum ``first + w_1 t_1 + w_2 t_2 + ...``, added left to right.

    What a *port* collects (the powers entering an area's balance, the FACTS outputs on
    a line): its terms come from several components.  Adding a port to an expression
    (``x.P + u.flow``) continues that expression's sum term by term; :meth:`total`
    closes the port's own sum (``(t_1 + t_2 + ...)``) as a single expression.
    """

    __slots__ = ("terms", "label")

    def __init__(self, terms: Sequence[tuple[float, Expr]] = (), label: str = ""):
        self.terms = list(terms)
        self.label = label

    def total(self) -> Expr:
        """The port's own sum (0 when nothing contributes)."""
        return Expr("fold", (), (None, tuple(self.terms)))

    def __radd__(self, o):
        return Expr("fold", (), (as_expr(o), tuple(self.terms)))

    def __add__(self, o):
        raise ComponentError(f"write `expr + port` (the port's terms continue the sum) or "
                             f"`port.total() + expr`, not `port + expr` (port {self.label!r})")

    def __rsub__(self, o):
        return Expr("fold", (), (as_expr(o), tuple((-w, t) for w, t in self.terms)))

    def __sub__(self, o):
        return self.total() - o

    def __mul__(self, o):
        return self.total() * o

    __rmul__ = __mul__

    def __neg__(self):
        return -self.total()

    def __bool__(self):
        raise ComponentError(BRANCH_FREE_HINT)


def Delayed(e, seconds: float) -> Expr:
    """``e`` as it was ``seconds`` ago (a whole number of steps; 0 s is ``e`` itself).

    The generated kernel keeps a ring buffer per delayed signal; the delay is rounded to
    whole integration steps when the kernel is generated for a time step.
    """
    s = float(seconds)
    if not (math.isfinite(s) and s >= 0):
        raise ComponentError(f"a delay must be a finite number of seconds >= 0, got {seconds!r}")
    return Expr("delay", (as_expr(e),), s)


def decay(rate, rest) -> Expr:
    """A state derivative ``-rate * x + rest`` whose linear decay is integrated exactly.

    Write ``dx.x = decay(p.a, u.v - ...)`` for a state with a fast linear decay (a filter
    pole at ``rate`` rad/s, an Oustaloup section): the kernel integrates that state by
    exponential time differencing RK4 (Cox and Matthews, J. Comput. Phys. 176, 2002):
    ``exp(-rate t)`` exactly and the rest by a fourth-order scheme, so the step needs no
    ``rate * h < 2.8`` for stability and a fast pole neither rings nor loses accuracy when
    the state follows its input.  ``rate`` (>= 0, 1/s) must be made of parameters, derived
    coefficients and constants (no state, no signal); ``rest`` is any expression.
    """
    return Expr("decay", (as_expr(rate), as_expr(rest)), None)


def walk(roots: Iterable[Expr]):
    """Every node reachable from ``roots`` (each once), children before parents."""
    seen: set[int] = set()
    out: list[Expr] = []
    stack = [(r, False) for r in roots]
    while stack:
        e, done = stack.pop()
        if done:
            out.append(e)
            continue
        if id(e) in seen:
            continue
        seen.add(id(e))
        stack.append((e, True))
        for c in children(e):
            if id(c) not in seen:
                stack.append((c, False))
    return out


def children(e: Expr) -> tuple[Expr, ...]:
    if e.op == "fold":
        first, terms = e.value
        return ((first,) if first is not None else ()) + tuple(t for _, t in terms)
    return e.args


#: The functions an equation may call, by the name ``agclab.components`` exports them under
#: (numpy's ufunc of the same meaning works too: ``np.tanh(x.e)``, ``np.abs(u.ace)``).
FUNCTIONS = ("minimum", "maximum", "clip", "select", "absolute (abs)", "sqrt", "exp", "tanh", "sin", "cos",
             "sign", "Delayed", "decay")
FUNCTIONS_HINT = ("an equation may use + - * / ** (whole powers) and these functions of agclab.components: "
                  + ", ".join(FUNCTIONS) + " (numpy's np.abs, np.absolute, np.sqrt, np.exp, np.tanh, np.sin, "
                  "np.cos, np.sign, np.minimum, np.maximum work too)")

#: numpy ufuncs an expression accepts, by ufunc name.
_UFUNCS = {
    "absolute": absolute, "sqrt": sqrt, "exp": exp, "tanh": tanh, "sin": sin, "cos": cos, "sign": sign,
    "minimum": minimum, "maximum": maximum,
    "add": lambda a, b: as_expr(a) + b, "subtract": lambda a, b: as_expr(a) - b,
    "multiply": lambda a, b: as_expr(a) * b, "true_divide": lambda a, b: as_expr(a) / b,
    "divide": lambda a, b: as_expr(a) / b, "negative": lambda a: -as_expr(a), "positive": lambda a: as_expr(a),
    "power": lambda a, b: as_expr(a) ** b,
    "less": lambda a, b: as_expr(a) < b, "less_equal": lambda a, b: as_expr(a) <= b,
    "greater": lambda a, b: as_expr(a) > b, "greater_equal": lambda a, b: as_expr(a) >= b,
}
