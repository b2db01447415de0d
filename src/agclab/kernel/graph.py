"""The traced equations of a compiled system: every placed block's equations run once on
symbolic namespaces into one expression graph (:class:`Graph`, :func:`system_graph`).

This sits between the placement (:mod:`agclab.compiled`, which traces a new system at once so
that a mistake in a component is reported where it is declared) and the kernels
(:mod:`agclab.kernel.emit` walks the graph into straight-line code; :mod:`agclab.linear`
differentiates it).  It imports neither, and knows no roles: a block's typed bindings
(:mod:`agclab.components.wiring`, resolved by the compiler from the wiring table), its
``traced_first`` and ``held`` flags and the compiler's ``signal_defaults`` say all it links.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from ..components import expr as E
from ..components.base import trace
from ..components.wiring import Load, Port, Signal, StateRef
from ..errors import ComponentError

__all__ = ["Graph", "system_graph"]


@dataclass
class Graph:
    """The traced equations of a compiled system.

    ``derivs[i]`` is the derivative of state ``i``; ``signals`` maps every signal name to
    the expression that produces it (outputs of blocks, closed port sums, aliases).
    """

    derivs: list
    signals: dict
    traces: list = None
    #: sampled AGC (``system.agc_period > 0``): ``(local name, live expression)`` of each
    #: controller input the kernel samples at t_k and holds (the controllers read the
    #: local), and of each controller output it computes at t_k and holds (the signal
    #: ``uc<i>`` is then that local); empty for continuous AGC
    held_inputs: list = field(default_factory=list)
    held_outputs: list = field(default_factory=list)

    @property
    def sampled(self) -> bool:
        return bool(self.held_inputs or self.held_outputs)

    def ops_per_state(self) -> float:
        """Operations (not leaves) in the right-hand side per state: how compute-bound it is."""
        roots = [d for d in self.derivs if d is not None] + list(self.signals.values())
        n = sum(1 for x in E.walk(roots) if x.op not in ("const", "coef", "state", "load", "signal", "input"))
        return n / max(1, len(self.derivs))

    @property
    def decays(self) -> list[tuple[int, E.Expr]]:
        """``(state, rate)`` of every state whose linear decay is integrated exactly."""
        return [(i, d.args[0]) for i, d in enumerate(self.derivs) if d is not None and d.op == "decay"]

    def nonlinear_blocks(self) -> list[str]:
        """Labels of the blocks whose equations hold a select, a delay or a function call
        (min, max, abs, sqrt, exp, tanh, sin, cos, sign: none of them linear)."""
        out = []
        for blk, tr in self.traces or ():
            roots = list(tr.derivatives.values()) + list(tr.outputs.values())
            for n in E.walk(roots):
                if n.op == "select" or n.op == "delay" or n.op == "call":
                    out.append(blk.label)
                    break
        return out


def system_graph(cs) -> Graph:  # cs: agclab.compiled.CompiledSystem (which imports this module)
    """Trace every block's equations (once per compiled system; cached, not pickled).

    Raises
    ------
    ComponentError
        A block wrote an equation for an undeclared state, left a state without one,
        read an unknown name; or the system's wiring refers to a signal nobody produces.
    """
    g = cs._kernels.get("graph")
    if g is not None:
        return g
    derivs: list = [None] * cs.n_states
    signals: dict[str, E.Expr] = {}
    ports: dict[str, E.Fold] = {}

    def port(name):
        p = ports.get(name)
        if p is None:
            p = ports[name] = E.Fold((), name)
        return p

    def pview(blk):
        p = {}
        for table in (blk.params, blk.derived):
            for n, (kind, ref) in table.items():
                p[n] = E.const(ref) if kind == "const" else E.Expr("coef", (), ref)
        return p

    # the blocks the wiring traces first (FACTS devices: the lines continue their sums)
    order = sorted(cs.blocks, key=lambda b: 0 if b.traced_first else 1)
    traces = []
    held_in: list = []
    held_out: list = []
    for blk in order:
        comp = blk.component
        p = pview(blk)
        x = {st.name: E.Expr("state", (), i) for st, i in zip(comp.state_list(), blk.states)}
        u = {}
        for n, b in blk.inputs.items():
            if isinstance(b, Signal):
                e = E.Expr("signal", (), b.name)
                u[n] = e if b.gain == 1.0 else E.const(b.gain) * e
            elif isinstance(b, Port):
                u[n] = port(b.name)
            elif isinstance(b, Load):
                u[n] = E.Expr("load", (), b.column)
            elif isinstance(b, StateRef):
                e = E.Expr("state", (), b.index)
                u[n] = e if b.sign == 1.0 else (-e if b.sign == -1.0 else E.const(b.sign) * e)
            else:  # pragma: no cover - the compiler writes these
                raise ComponentError(f"{blk.label}: unknown binding {b!r}")
        # what the block's modifiers lend its tracing (a governor model) and change after it
        # (a rate limit): each modifier says, so that this module names none of them
        mods = [(mod.component, _ro(pview(mod), mod.label)) for mod in blk.modifiers]
        hooks = {}
        for mc, mp in mods:
            hooks.update(mc.trace_hooks(mp, _ro(p, blk.label)))
        live = {}
        if blk.held:
            # a sampled AGC: the controller reads its inputs held at t_k (locals the kernel
            # sets at each sampling instant from the live signals)
            for n in list(u):
                live[n] = u[n]
                u[n] = E.Expr("input", (), _held_name(blk.prefix, n))
        tr = trace(comp, blk.label, p, x, u, hooks)
        if live:
            read = {e.value for e in E.walk(list(tr.derivatives.values()) + list(tr.outputs.values()))
                    if e.op == "input"}
            held_in += [(u[n].value, live[n]) for n in live if u[n].value in read]
        for mc, mp in mods:
            mc.modify_host(mp, comp, tr.derivatives, blk.label)
        traces.append((blk, tr))
        for st, i in zip(comp.state_list(), blk.states):
            d = tr.derivatives[st.name]
            if d.op == "decay":
                bad = [n for n in E.walk([d.args[0]]) if n.op not in ("const", "coef", "+", "-", "*", "/",
                                                                         "neg", "call")]
                if bad:
                    raise ComponentError(f"{blk.label}: the rate of decay(...) for state {st.name!r} "
                                         f"must be made of parameters and constants, not of a "
                                         f"{bad[0].op}")
                d.value = i  # the state it decays (for its value as a derivative)
            derivs[i] = d
        outs = {**tr.outputs, **comp.default_outputs(x, tr.outputs)}
        for name, targets in blk.outputs.items():
            if name not in outs:
                continue
            e = outs[name]
            if live:  # ... and its output is computed at t_k and held over the period
                held_out.append((_held_name(blk.prefix, name), e))
                e = E.Expr("input", (), held_out[-1][0])
            for t in targets:
                if isinstance(t, Signal):
                    if t.name in signals:
                        raise ComponentError(f"{blk.label}: signal {t.name!r} has two producers")
                    signals[t.name] = e
                else:
                    port(t.name).terms.append((t.gain, e))
    # closed sums (an area's generation, net tie flow and its derivative) become signals; a
    # sum an input reads (a line's FACTS flow) is that input's open expression
    read = {b.name for blk in cs.blocks for b in blk.inputs.values() if isinstance(b, Port)}
    for name, prt in ports.items():
        if name not in read and name not in signals:
            signals[name] = prt.total()
    # what a signal no block produces is (the units get the controller's output without a
    # delay block; an area without units has zero sums): the compiler's defaults
    for name, d in cs.signal_defaults:
        signals.setdefault(name, E.Expr("signal", (), d.name) if isinstance(d, Signal) else E.const(d))
    missing = sorted({n.value for n in E.walk([e for e in list(signals.values()) + derivs if e is not None])
                      if n.op == "signal" and n.value not in signals})
    if missing:
        raise ComponentError(f"{cs.system.name}: no block produces the signal(s) {', '.join(missing)}")
    g = Graph(derivs, signals, traces, held_in, held_out)
    cs._kernels["graph"] = g
    return g


def _held_name(prefix: str, name: str) -> str:
    """The kernel local of a held controller input or output (``h_area1_ace``)."""
    return "h_" + "".join(ch if ch.isalnum() else "_" for ch in f"{prefix}_{name}")


def _ro(items, label):
    from ..components.base import AttributeView

    return AttributeView(items, "parameter or derived coefficient", f"component ({label})")
