"""``agclab linear``: eigenvalues, damping and the least damped mode of a linear closed loop."""

from __future__ import annotations

import argparse
import math

from ..errors import OptionError
from .common import (add_loop_args, controller_label, controllers_from_args, display_label, params_from_args,
                     plant_from_args, system_from_args)
from .common import command_parser, print_json

__all__ = ["add_linear_parser", "cmd_linear"]


def add_linear_parser(subparsers) -> argparse.ArgumentParser:
    """closed-loop eigenvalues, damping ratios and the least damped mode

    For a linear configuration (no GRC, no delay, a non-fuzzy controller) build the closed-loop
    state matrix from the simulator's own equations and report its eigenvalues, damping ratios, the
    least damped mode and the stability verdict.
    """
    p = command_parser(subparsers, "linear", add_linear_parser.__doc__)
    add_loop_args(p, controller="secondary controller in every area (a linear one: FPID is nonlinear)")
    p.add_argument("--json", action="store_true", help="print one strict JSON object to stdout")
    return p


def cmd_linear(args) -> int:
    from ..compiled import compile_system
    from ..linear import linearize, modal_analysis
    from ..verdict import eigen_verdicts

    system = system_from_args(args)
    if args.ipfc and not system.facts:
        raise OptionError(f"--ipfc: the system {system.name!r} has no FACTS devices")
    spec = controllers_from_args(args, system)
    system, storage, sources = plant_from_args(args, system)
    cs = compile_system(system, spec, facts=bool(args.ipfc), storage=storage, sources=sources)
    label = controller_label(spec, system)
    x = params_from_args(args, cs, system, label, bool(args.ipfc))
    lm = linearize(cs, x)
    A = lm.A[0]
    m = modal_analysis(cs, x, A=A)
    # the structural zero modes as agclab.verdict names them (the verdict simulate prints)
    zero_modes = list(eigen_verdicts(cs, x[None, :])[0].zero_modes)
    doc = m.to_dict()
    doc.update({"system": system.name, "controller": label, "ipfc": bool(args.ipfc),
                "params": cs.layout.as_dict(x), "states": list(cs.state_names),
                "zero_modes": zero_modes,
                "state_space": {"A": A.tolist(), "B": lm.E[0].tolist(), "C": lm.C[0].tolist(),
                                "D": lm.D[0].tolist(), "states": list(lm.state_names),
                                "inputs": list(lm.input_names), "outputs": list(lm.output_names)}})
    if args.json:
        print_json(_strict(doc))
        return 0
    ld = doc["least_damped"]
    print(f"{system.name}: {display_label(label)}{' + FACTS' if args.ipfc else ''}: "
          f"{'stable' if m.stable else 'UNSTABLE'}, spectral abscissa {m.spectral_abscissa:.5g} 1/s")
    if zero_modes:
        print(f"{len(zero_modes)} structural zero mode{'s' if len(zero_modes) > 1 else ''} (eigenvalue 0, left out "
              f"of the verdict): {'; '.join(zero_modes)}. A zero mode is a quantity the loop conserves and no "
              "load excites: a meshed ring of tie-lines keeps a weighted sum of its line flows (a loop flow), "
              "an integrator whose gain is 0 keeps its state.")
    print(f"least damped mode: {ld['real']:.5g} +- {abs(ld['imag']):.5g}j, damping {ld['damping']:.4g}, "
          f"{ld['frequency_hz']:.4g} Hz; participation: "
          + ", ".join(f"{k} {v:.2f}" for k, v in ld["participation"].items()))
    print(f"{'eigenvalue':>28}  {'damping':>8}  {'Hz':>7}")
    for z, d in zip(m.eigenvalues, m.damping):
        if z.imag < 0:
            continue
        zs = f"{z.real:.5g}" + (f" +- {z.imag:.5g}j" if z.imag > 0 else "")
        print(f"{zs:>28}  {'-' if d != d else f'{d:.4f}':>8}  {abs(z.imag) / 6.283185307179586:7.4f}")
    return 0


def _strict(v):
    """``v`` with every non-finite float as None (strict JSON: the spectral abscissa of a
    loop without non-zero eigenvalues is -inf, an overflowing mode's damping NaN)."""
    if isinstance(v, dict):
        return {k: _strict(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_strict(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v
