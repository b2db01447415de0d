"""``agclab standards-study``: the paper's controllers judged by NERC's scores under a sampled AGC."""

from __future__ import annotations

import argparse

from agclab.cli.common import add_interconnection_args, add_time_args
from agclab.cli.reproduce import add_report_flags, add_study_flags, study_options
from .common import command_parser

__all__ = ["add_standards_study_parser", "cmd_standards_study"]


def _periods(text: str) -> tuple[float, ...]:
    from agclab.errors import OptionError

    try:
        return tuple(float(v) for v in str(text).split(",") if v.strip())
    except ValueError:
        raise OptionError(f"--agc-periods: {text!r}; need comma-separated AGC cycles in s, e.g. 2,4") from None


def add_standards_study_parser(subparsers) -> argparse.ArgumentParser:
    """tune I, PI, PID, FPID (with and without IPFC) by ITAE on the step, score them by NERC
    CPS1/CPS2/BAAL on a sampled regulation hour, tune for CPS1 directly; write
    report.html/report.md/results.json

    On the seed-paper plant, tune I, PI, PID and FPID, each without and with the IPFC, by the
    paper's DE for ITAE on the paper's step (continuous AGC, N seeded runs, resumable study folders
    in OUT/runs/); score every run's best on a seeded regulation run (--horizon, default an hour)
    with the AGC sampled every T_s (--agc-periods, default 2 and 4 s): CPS1 (worst area), CPS2
    against L10, BAAL, a diverged loop reported as such; then tune each for CPS1 on that run at each
    T_s and score it the same way. The report says whether the ITAE ranking survives (Kendall's
    tau-b), whether CPS1 tuning improves CPS1 (Mann-Whitney U, Holm), with per-minute CF, ACE vs
    BAAL and 10-minute ACE vs L10 plots.
    """
    p = command_parser(subparsers, "standards-study", add_standards_study_parser.__doc__)
    add_study_flags(p, quick=(2, 8, 4), out="results/standards", runs_of="per tuning")
    p.add_argument("--horizon", type=float, default=3600.0, metavar="SECONDS",
                   help="the regulation run scored and CPS1-tuned on (default 3600; at least 120)")
    p.add_argument("--agc-periods", default="2,4", metavar="S[,S...]",
                   help="AGC cycles T_s, s, each a whole multiple of --dt (default 2,4)")
    add_time_args(p, horizon=None)
    p.add_argument("--load-seed", type=int, default=0, metavar="N",
                   help="seed of the regulation run (default 0; N + 1 is the held-out run)")
    add_interconnection_args(p, "scores CPS1 and BAAL")
    p.add_argument("--epsilon10", type=float, default=0.0073, metavar="HZ",
                   help="epsilon10 of CPS2's L10, Hz (default 0.0073, an assumed value: agclab has no NERC "
                        "epsilon10 built in)")
    p.add_argument("--alpha", type=float, default=0.05,
                   help="significance level of the tests (default 0.05)")
    add_report_flags(p)
    return p


def cmd_standards_study(args) -> int:
    """Handle ``agclab standards-study``; returns the exit status (0)."""
    from agclab.standards_study import StandardsStudyOptions, standards_study

    o = StandardsStudyOptions(horizon=args.horizon, dt=args.dt, agc_periods=_periods(args.agc_periods),
                              load_seed=args.load_seed, interconnection=args.interconnection,
                              epsilon1=args.epsilon1, epsilon10=args.epsilon10, alpha=args.alpha,
                              **study_options(args))
    R = standards_study(o)
    fs = R["findings"]
    holds = sum(1 for f in fs if f["holds"] is True)
    surv = [f"T_s {f['id'].rsplit('_ts', 1)[1]} s: {f['verdict']}" for f in fs
            if f["id"].startswith("survives_itae_tuned")]
    print(f"agclab standards-study: {R['mode']} study in {R['run_info']['wall_s']:.0f} s; {holds}/{len(fs)} claims "
          f"hold; the ITAE ranking survives CPS1 ({'; '.join(surv)}); report: {args.out}/report.html")
    return 0
