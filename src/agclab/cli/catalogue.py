"""``agclab catalogue-study``: the catalogue's controllers and storage compared on the seed plant."""

from __future__ import annotations

import argparse

from agclab.cli.common import add_time_args
from agclab.cli.reproduce import add_report_flags, add_study_flags, study_options
from .common import command_parser

__all__ = ["add_catalogue_parser", "cmd_catalogue"]


def add_catalogue_parser(subparsers) -> argparse.ArgumentParser:
    """tune PID, FPID, FOPID, TID (+ IPFC) and FPID with and without RFB under the step and wind and
    solar; write report.html/report.md/results.json

    On the seed-paper plant, tune PID, FPID, FOPID and TID, each with IPFC, under the paper's step
    load, and FPID + IPFC with and without an RFB in each area under the step load and under the
    wind and solar fluctuations of the built-in study seed-paper-res, each by the paper's DE over N
    seeded runs (resumable, one study folder per configuration in OUT/runs/); then write the report:
    a table of the claims and whether they hold, best/median/IQR/worst per configuration, box plots
    of the runs, rank tests (Mann-Whitney U with Holm's correction, A12), the responses of each
    configuration's best, every sentence from the measured numbers.
    """
    p = command_parser(subparsers, "catalogue-study", add_catalogue_parser.__doc__)
    add_study_flags(p, quick=(3, 20, 20), out="results/catalogue", runs_of="per configuration",
                    workers_help="local worker processes (default: one per core; this process for small budgets)")
    add_time_args(p)
    p.add_argument("--alpha", type=float, default=0.05,
                   help="significance level of the rank tests, after Holm's correction (default 0.05)")
    add_report_flags(p)
    return p


def cmd_catalogue(args) -> int:
    """Handle ``agclab catalogue-study``; returns the exit status (0)."""
    from agclab.catalogue import CatalogueOptions, catalogue_study

    o = CatalogueOptions(horizon=args.horizon, dt=args.dt, alpha=args.alpha, **study_options(args))
    R = catalogue_study(o)
    holds = sum(1 for f in R["findings"] if f["holds"] is True)
    fo = next(f for f in R["findings"] if f["id"] == "fopid_vs_fpid")
    print(f"agclab catalogue-study: {R['mode']} study in {R['run_info']['wall_s']:.0f} s; {holds}/{len(R['findings'])} "
          f"claims hold; FOPID {'may or may not beat' if fo['holds'] is None else 'beats' if fo['holds'] else 'does not beat'} FPID; report: {args.out}/report.html")
    return 0
