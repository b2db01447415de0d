"""``agclab robustness``: one-at-a-time and Monte Carlo plant variations of a tuned controller."""

from __future__ import annotations

import argparse
import json
import math

from ..errors import OptionError
from .common import (LOAD_CHOICES, OBJECTIVE_CHOICES, add_loop_args, add_time_args, add_units_arg, controller_label,
                     controllers_from_args, display_label, load_from_args, params_from_args, parse_band,
                     plant_from_args, system_from_args, units_from_args)
from .common import command_parser, print_json

__all__ = ["add_robustness_parser", "cmd_robustness"]



def add_robustness_parser(subparsers) -> argparse.ArgumentParser:
    """vary plant parameters around a tuned controller (one at a time, Monte Carlo)

    For one decision vector (a tune result, named parameters, or the paper's gains for seed-paper),
    change every parameter of the areas, of the units present (reheat: Tg, Tt, Tr, Kr, R; hydro and
    gas their own) and the lines' T one at a time by -50/-25/+25/+50 % in every area, and draw
    thousands of random plants (every entry uniform within +-spread) simulated in one batched call;
    report the distribution of the objectives and of the time-domain metrics, and the worst case.
    """
    p = command_parser(subparsers, "robustness", add_robustness_parser.__doc__)
    add_loop_args(p)
    p.add_argument("--samples", type=int, default=10000, metavar="N", help="Monte Carlo plants (default 10000; 0: none)")
    p.add_argument("--spread", type=float, default=25.0, metavar="PERCENT",
                   help="Monte Carlo: each entry uniform within +-PERCENT of nominal (default 25)")
    p.add_argument("--changes", default="-50,-25,25,50", metavar="P1,P2,...",
                   help="one-at-a-time changes in percent, e.g. --changes=-50,50 (default -50,-25,25,50)")
    p.add_argument("--vary", default=None, metavar="NAMES",
                   help="parameters to vary, comma-separated: generic (Tg,Tt,Tr,Kr,Tp,Kp,R,B,T, and any "
                        "other plant parameter's name, e.g. penetration of the renewable sources) or full "
                        "plant names (area1.unit1.Tg, line12.T, wind1.penetration); default every parameter "
                        "of the areas, of every unit kind present (reheat, hydro, gas, ...) and of the lines")
    p.add_argument("--mc-seed", type=int, default=0, metavar="S", help="seed of the Monte Carlo draws (default 0)")
    p.add_argument("--objective", choices=OBJECTIVE_CHOICES, default="itae", help="objective reported (default itae)")
    p.add_argument("--load", choices=LOAD_CHOICES, default="step", help="load scenario (default step)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of a random load pattern (default 0)")
    add_time_args(p)
    p.add_argument("--no-metrics", action="store_true",
                   help="objectives only (skip recording trajectories for settling time / under- / overshoot)")
    p.add_argument("--metric-samples", type=int, default=None, metavar="N",
                   help="time-domain metrics for the first N Monte Carlo plants only (default all)")
    p.add_argument("--band", default=None, metavar="BAND", help="settling band: 2%% (default), 5%%, abs:0.0005")
    p.add_argument("--out", metavar="DIR", help="write robustness.json and robustness.png here")
    add_units_arg(p)
    p.add_argument("--json", action="store_true", help="print one strict JSON object to stdout")
    return p


def _percent_list(text: str, what: str) -> list[float]:
    try:
        vals = [float(v) / 100.0 for v in text.split(",") if v.strip()]
    except ValueError:
        raise OptionError(f"{what}: {text!r}; expected comma-separated percentages such as -50,-25,25,50") from None
    if not vals or any(not math.isfinite(v) or v <= -1.0 for v in vals):
        raise OptionError(f"{what}: {text!r}; every change must be a number above -100")
    return vals


def cmd_robustness(args) -> int:
    """Handle ``agclab robustness``; returns the exit status (0)."""
    from ..compiled import compile_system
    from ..objectives import Objective
    from ..robustness import robustness_study

    from ..simulate import check_time

    # cheap checks first: nothing is compiled or simulated for a request that cannot run
    check_time(args.horizon, args.dt)
    if args.samples < 0:
        raise OptionError(f"--samples: {args.samples}; need an integer >= 0")
    if args.metric_samples is not None and args.metric_samples < 0:
        raise OptionError(f"--metric-samples: {args.metric_samples}; need an integer >= 0")
    if not (0.0 <= args.spread < 100.0):
        raise OptionError(f"--spread: {args.spread}; need a percentage in [0, 100)")
    changes = _percent_list(args.changes, "--changes")
    units = units_from_args(args)
    if args.out:
        from .._io import check_out_dir

        check_out_dir(args.out)
    system = system_from_args(args)
    spec = controllers_from_args(args, system)
    if args.ipfc and not system.facts:
        raise OptionError(f"--ipfc: the system {system.name!r} has no FACTS devices")
    vary = None if args.vary is None else tuple(v.strip() for v in args.vary.split(",") if v.strip())
    system, storage, sources = plant_from_args(args, system)
    cs = compile_system(system, spec, facts=bool(args.ipfc), storage=storage, sources=sources)
    label = controller_label(spec, system)
    x = params_from_args(args, cs, system, label, bool(args.ipfc))
    load = load_from_args(args, system)
    band = parse_band(args.band) if args.band else None
    res = robustness_study(cs, x, load, objective=Objective.parse(args.objective), params=vary,
                           changes=changes, samples=args.samples, spread=args.spread / 100.0,
                           seed=args.mc_seed, horizon=args.horizon, dt=args.dt, metrics=not args.no_metrics,
                           metric_samples=args.metric_samples, band=band)
    doc = res.to_dict(units)
    doc.update({"system": system.name, "controller": label, "ipfc": bool(args.ipfc)})
    if args.out:
        from .._io import atomic_write_text, make_out_dir

        out = make_out_dir(args.out)
        atomic_write_text(out / "robustness.json", json.dumps(doc, indent=2, allow_nan=False) + "\n")
        from ..plot_robustness import robustness_plot

        fig = robustness_plot(res, out / "robustness.png")
        import matplotlib.pyplot as plt

        plt.close(fig)
    if args.json:
        print_json(doc)
    else:
        _print(doc, args)
    return 0


def _f(v) -> str:
    return "unstable" if v is None else f"{v:.5g}"


def _print(doc, args) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console()
    obj = doc["objective"].upper()
    con.print(f"[bold]{doc['system']}[/]: {display_label(doc['controller'])}{' + FACTS' if doc['ipfc'] else ''}, "
              f"nominal {obj} = {_f(doc['nominal'])}")
    s = doc["settings"]
    con.print(f"varies: {', '.join(s['params'])} ({s['varied_entries']} plant entries"
              f"{'' if args.vary else '; every parameter of the areas, the units present and the lines'})",
              soft_wrap=True)
    t = Table(title=f"one at a time: {obj}")
    changes = sorted({c["change"] for c in doc["one_at_a_time"][1:]})
    t.add_column("parameter")
    for ch in changes:
        t.add_column(f"{ch:+.0%}", justify="right")
    params = []
    for c in doc["one_at_a_time"][1:]:
        if c["param"] not in params:
            params.append(c["param"])
    for p in params:
        row = {c["change"]: (c["objective"] if c["stable"] else None)  # "unstable" by the verdict
               for c in doc["one_at_a_time"][1:] if c["param"] == p}
        t.add_row(p, *(_f(row.get(ch)) if ch in row else "-" for ch in changes))
    con.print(t)
    mc = doc["monte_carlo"]
    if mc["samples"]:
        s = mc["objectives"][doc["objective"]]
        con.print(f"Monte Carlo: {mc['samples']} plants (+-{args.spread:g} %), {mc['unstable']} unstable; "
                  + (f"{obj} mean {s['mean']:.5g}, median {s['median']:.5g}, p95 {s['p95']:.5g}, max {s['max']:.5g}"
                     if s.get("finite") else "none stable"))
    w = doc["worst"]
    where = (f"{w.get('param')} {w.get('change', 0):+.0%}" if w["study"] == "oat"
             else f"Monte Carlo sample {w.get('sample')}")
    con.print(f"worst case: {where}: {obj} = {_f(w['value'])}{'' if w['stable'] else ' (unstable)'}")
    if args.out:
        con.print(f"wrote {args.out}/robustness.json and robustness.png")
