"""``agclab benchmark-optimizers``: the same problem, budget and seeds for every optimiser."""

from __future__ import annotations

import argparse
import shlex
import sys

from agclab.errors import OptionError

from .common import OBJECTIVE_CHOICES as _OBJECTIVES
from .common import (add_loop_args, add_parallel_args, add_study_args, add_tuning_load_args,
                     tuning_inputs_from_args)
from .common import command_parser

__all__ = ["add_benchmark_parser", "cmd_benchmark", "DEFAULT_OPTIMIZERS"]

DEFAULT_OPTIMIZERS = "de,pso,nevergrad:NGOpt,pymoo:GA,cma"


def add_benchmark_parser(subparsers) -> argparse.ArgumentParser:
    """compare optimisers fairly: same problem, budget and run seeds; rank tests; a report

    Tune one problem with every listed optimiser under the same evaluation budget and the same run
    seeds, then write OUT/report.html, report.md, results.json and tables/*.csv: best, median and
    IQR per optimiser, best-so-far curves against evaluations, box plots, a Friedman test over all
    optimisers, pairwise Mann-Whitney U tests with Holm's correction, Vargha-Delaney A12 and the
    wall time per run. Each optimiser's runs are a resumable study in OUT/runs/<optimiser>/.
    """
    p = command_parser(subparsers, "benchmark-optimizers", add_benchmark_parser.__doc__)
    add_loop_args(p, required=True, facts="put the system's FACTS devices in the loop and tune them", tuned=True)
    p.add_argument("--optimizers", default=DEFAULT_OPTIMIZERS, metavar="A,B,...",
                   help=f"comma-separated optimiser labels as tune's --optimizer takes them (default "
                        f"{DEFAULT_OPTIMIZERS})")
    p.add_argument("--max-evaluations", type=int, default=5050, metavar="E",
                   help="the evaluation budget of every run, counted exactly (default 5050)")
    add_study_args(p, runs=30, runs_help="independent runs per optimiser (default 30)",
                   pop=50, pop_help="population / batch size of every optimiser that has one (default 50)",
                   seed_help="study seed; run k has the same derived seed for every optimiser (default 0)",
                   out_required=True, out_help="output folder",
                   resume_help="continue an interrupted benchmark in DIR")
    add_parallel_args(p)
    p.add_argument("--lockstep", type=int, default=1, metavar="K",
                   help="runs per lockstep group (default 1, so that each run's wall time is its own; "
                        "larger is faster and gives the same results)")
    p.add_argument("--alpha", type=float, default=0.05, help="significance level of the tests (default 0.05)")
    p.add_argument("--no-svg", action="store_true", help="write PNG figures only")
    g = p.add_argument_group("the problem (as for tune)")
    g.add_argument("--objective", choices=_OBJECTIVES, default="itae", help="integral index (default itae)")
    add_tuning_load_args(g)
    g.add_argument("--tune-mf", action="store_true", help="fpid: also tune the membership-function peaks")
    g.add_argument("--no-early-termination", action="store_true",
                   help="simulate every DE/PSO trial to the end (same results, slower)")
    return p


def cmd_benchmark(args) -> int:
    """Handle ``agclab benchmark-optimizers``; returns the exit status (0)."""
    from agclab.tuning.benchmark import benchmark_optimizers
    from agclab.tuning.benchmark_report import write_report
    from agclab.tuning.optimizer import settings_for

    from .tune import LiveReporter, problem_from_args

    if args.runs < 1:
        raise OptionError(f"--runs: {args.runs}; need an integer >= 1")
    if args.pop < 1:
        raise OptionError(f"--pop: {args.pop}; need an integer >= 1")
    if args.max_evaluations < 1:
        raise OptionError(f"--max-evaluations: {args.max_evaluations}; need an integer >= 1")
    if args.workers is not None and args.workers < 1:
        raise OptionError(f"--workers: {args.workers}; need an integer >= 1")
    if args.lockstep < 1:
        raise OptionError(f"--lockstep: {args.lockstep}; need an integer >= 1")
    from agclab._io import check_out_dir
    from agclab.simulate import check_time

    # cheap checks first: nothing is compiled or run for a request that cannot run or an
    # output folder that cannot be written
    check_time(args.horizon, args.dt)
    check_out_dir(args.out)
    labels = [s.strip() for s in args.optimizers.split(",") if s.strip()]
    if not labels:
        raise OptionError("--optimizers: name at least one optimiser, e.g. de,pso,cma")
    tuning_inputs_from_args(args)  # the text of --bounds / --fix, before anything is compiled
    specs = [settings_for(lab, pop_size=args.pop, max_evaluations=args.max_evaluations) for lab in labels]
    problem = problem_from_args(args)
    names = ",".join(sorted({c.name for c in problem.compiled.controllers}))
    reporter = (lambda label: LiveReporter(f"{label} {names}{'+ipfc' if args.ipfc else ''}")) \
        if sys.stderr.isatty() else None
    R = benchmark_optimizers(problem, specs, runs=args.runs, seed=args.seed, out=args.out, resume=args.resume,
                             workers=args.workers, dask=args.dask, lockstep=args.lockstep, reporter=reporter,
                             alpha=args.alpha, command="agclab " + " ".join(shlex.quote(a) for a in sys.argv[1:]))
    write_report(R, args.out, formats=("png",) if args.no_svg else ("png", "svg"))
    _print_summary(R, args.out)
    return 0


def _print_summary(R: dict, out: str) -> None:
    from rich.console import Console
    from rich.table import Table

    def f(x):
        return "unstable" if x is None else f"{x:.5g}"

    con = Console(highlight=False)
    obj = R["problem"].get("objective", "").upper()
    t = Table(title=f"{obj} after {R['budget']:,} evaluations, {R['runs']} runs each")
    for c in ("optimiser", "best", "median", "IQR", "worst", "mean rank", "median wall/run (s)"):
        t.add_column(c, justify="right")
    for o in R["optimizers"]:
        s = o["summary"]
        t.add_row(o["label"], f(s["best"]), f(s["median"]), f(s["iqr"]), f(s["worst"]),
                  f"{R['friedman']['mean_ranks'][o['label']]:.2f}", f"{o['wall_s']['median']:.2f}")
    con.print(t)
    fr = R["friedman"]
    if fr.get("p_value") is not None:
        note = f" ({fr['note']})" if fr.get("note") else ""
        con.print(f"Friedman chi2 = {fr['statistic']:.4g}, p = {fr['p_value']:.3g}{note}; lowest median: "
                  f"{R['ranking'][0]}")
    con.print(f"report: {out}/report.html ({R['run_info']['wall_s']:.0f} s)")
