"""``agclab reproduce``: run the paper's study and write its report."""

from __future__ import annotations

import argparse
from .common import add_study_args, command_parser

__all__ = ["add_reproduce_parser", "cmd_reproduce", "add_study_flags", "add_report_flags", "study_options"]


def add_reproduce_parser(subparsers) -> argparse.ArgumentParser:
    """run the reference paper's whole study and write report.html/report.md/results.json

    Run the study of Feleke et al. (2023) on the built-in seed-paper system: DE-tuned I, PI and FPID
    with IPFC, PSO-tuned PID with IPFC (best of N runs each), FPID under ITAE/IAE/ITSE/ISE, the
    paper's published gains, random loads and the uncontrolled loop; then write the report with the
    paper's values beside agclab's.
    """
    p = command_parser(subparsers, "reproduce", add_reproduce_parser.__doc__)
    add_study_flags(p, quick=(5, 30, 40), out="results/seed-paper", runs_of="per configuration",
                    quick_note=", shared structures): about a minute", algorithm="",
                    workers_help="local worker processes")
    p.add_argument("--structures", choices=("native", "shared"), default=None,
                   help="compile each controller natively, or simulate I/PI/PID on one PID structure "
                        "(fewer numba compiles; default: shared with --quick, native otherwise)")
    add_report_flags(p)
    return p


def add_study_flags(p, *, quick: tuple[int, int, int], out: str, runs_of: str = "per configuration",
                    algorithm: str = "DE", quick_note: str = ")",
                    workers_help: str = "local worker processes (default: this process for small budgets, "
                                        "else one per core)") -> None:
    """The flags every study command shares (read by :func:`study_options`): the budget
    ``--quick``/``--runs``/``--pop``/``--generations`` (the paper's 30 / 50 / 100, or the
    study's quick ``(runs, pop, generations)``), ``--seed``, ``--out`` (default ``out``),
    ``--resume`` and ``--workers`` or ``--dask`` (not both); ``algorithm`` names the
    tuner in the help of ``--pop`` and ``--generations`` (empty: several)."""
    r, n, g = quick
    p.add_argument("--quick", action="store_true",
                   help=f"small budget for a smoke run ({r} runs, NP {n}, {g} generations{quick_note}")
    add_study_args(p, runs=None, runs_help=f"independent runs {runs_of} (default 30, the paper's; quick {r})",
                   pop=None, pop_help=f"{algorithm} population size (default 50; quick {n})".lstrip(),
                   generations=None, generations_help=f"{algorithm} generations (default 100; quick {g})".lstrip(),
                   seed_help="study seed (default 0)", out_default=out, out_help=f"output folder (default {out})",
                   resume_help="continue an interrupted study in --out, keeping its finished runs")
    par = p.add_mutually_exclusive_group()
    par.add_argument("--workers", type=int, default=None, metavar="W", help=workers_help)
    par.add_argument("--dask", default=None, metavar="ADDRESS|local",
                     help="run the tuning runs on a Dask scheduler, or 'local' for a LocalCluster")


def add_report_flags(p) -> None:
    """A study command's ``--bounds`` / ``--fix`` (applied to every configuration they match),
    ``--no-svg`` and ``--no-progress`` (read by :func:`study_options`)."""
    from .common import add_bounds_args

    add_bounds_args(p)
    _add_output_flags(p)


def _add_output_flags(p) -> None:
    p.add_argument("--no-svg", action="store_true", help="write PNG figures only")
    p.add_argument("--no-progress", action="store_true", help="no progress display")


def study_options(args) -> dict:
    """The options a study command shares (budget, seed, output, resume, parallelism,
    progress, figure formats) from its arguments, as keywords of its options class."""
    from .common import tuning_inputs_from_args

    return dict(tuning=tuning_inputs_from_args(args), quick=args.quick, runs=args.runs, pop=args.pop, generations=args.generations,
                seed=args.seed, out=args.out, resume=args.resume, workers=args.workers, dask=args.dask,
                progress=False if args.no_progress else None,
                formats=("png",) if args.no_svg else ("png", "svg"))


def cmd_reproduce(args) -> int:
    from agclab.reproduce import ReproduceOptions, reproduce

    o = ReproduceOptions(structures=args.structures, **study_options(args))
    R = reproduce(o)
    claims = [f for f in R["findings"] if not f["claim"].startswith("(not in the paper)")]
    holds = sum(1 for f in claims if f["holds"] is True)
    print(f"agclab reproduce: {R['mode']} study in {R['run_info']['wall_s']:.0f} s; "
          f"{holds}/{len(claims)} of the paper's claims hold; report: {args.out}/report.html")
    return 0
