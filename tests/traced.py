"""A block's equations traced on symbolic leaves and evaluated at numbers, with no kernel.

The kernel-free equation tests (test_device_equations.py, test_catalogue_equations.py)
trace a component's ``equations`` on leaf expressions (parameters, states, inputs), then
evaluate the traced derivatives and outputs at chosen numbers (dyadic ones, so that sums
and products of a few are exact in binary) against the formulas of the component's
docstring.  This is the interpreter both use: the five arithmetic nodes, ``min``/``max``
calls, and ``decay(rate, rest)`` as the derivative ``-rate x + rest`` of its state.
"""

from __future__ import annotations

from dataclasses import dataclass

from agclab.components import expr as E
from agclab.components.base import trace

_OPS = {"+": lambda a: a[0] + a[1], "-": lambda a: a[0] - a[1], "*": lambda a: a[0] * a[1],
        "/": lambda a: a[0] / a[1], "neg": lambda a: -a[0]}


def evaluate(e, env, decays=None):
    """The value of ``e``: leaves from ``env`` (by identity); a ``decay(rate, rest)`` node
    is ``-rate x + rest`` for the state value ``decays[id(node)]``."""
    if id(e) in env:
        return env[id(e)]
    if e.op == "const":
        return float(e.value)
    a = [evaluate(x, env, decays) for x in e.args]
    if e.op == "decay":
        return -a[0] * decays[id(e)] + a[1]
    if e.op in _OPS:
        return _OPS[e.op](a)
    if e.op == "call" and e.value in ("min", "max"):
        return (min if e.value == "min" else max)(a[0], a[1])
    raise AssertionError(f"unexpected node {e!r}")


@dataclass
class Traced:
    """A component's trace with the numbers it was evaluated at."""

    trace: object
    env: dict
    decays: dict

    def value(self, e) -> float:
        return evaluate(e, self.env, self.decays)

    def derivatives(self, only=None) -> dict:
        names = self.trace.derivatives if only is None else only
        return {k: self.value(self.trace.derivatives[k]) for k in names}

    def outputs(self) -> dict:
        return {k: self.value(v) for k, v in self.trace.outputs.items()}

    def rates(self) -> dict:
        """Each decaying state's rate of decay."""
        return {k: self.value(d.args[0]) for k, d in self.trace.derivatives.items() if d.op == "decay"}


def traced(comp, p_vals: dict, x_vals: dict, u_vals: dict, label: str = "block") -> Traced:
    """``comp``'s equations traced on leaves named as the keys of ``p_vals`` (parameters and
    derived coefficients), ``x_vals`` (states) and ``u_vals`` (inputs), to be evaluated at
    those values."""
    leaves = {}
    env = {}
    for kind, vals in (("coef", p_vals), ("state", x_vals), ("signal", u_vals)):
        leaves[kind] = {k: E.Expr(kind, (), k) for k in vals}
        env.update({id(leaves[kind][k]): v for k, v in vals.items()})
    tr = trace(comp, label, leaves["coef"], leaves["state"], leaves["signal"])
    decays = {id(d): x_vals[k] for k, d in tr.derivatives.items() if d.op == "decay"}
    return Traced(tr, env, decays)
