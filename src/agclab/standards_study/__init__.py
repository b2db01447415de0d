"""``agclab standards-study``: the paper's controllers judged by NERC's scores under a sampled AGC.

>>> from agclab.standards_study import StandardsStudyOptions, standards_study
>>> results = standards_study(StandardsStudyOptions(quick=True, out="results/standards"))  # doctest: +SKIP

I, PI, PID and FPID on the seed plant, each without and with the IPFC, tuned by the
paper's DE for ITAE on the step (continuous AGC), scored on a seeded regulation hour with
the AGC sampled every T_s (CPS1, CPS2, BAAL; worst area decides), then tuned for CPS1
directly and scored again: does the ITAE ranking survive?  See
:mod:`agclab.standards_study.study` (what runs), :mod:`agclab.standards_study.findings`
(what it says), :mod:`agclab.standards_study.report` (what is written) and
docs/standards-study.md.
"""

from agclab.standards_study.configs import CONFIGS
from agclab.standards_study.study import StandardsStudyOptions, run_standards

__all__ = ["CONFIGS", "StandardsStudyOptions", "run_standards", "standards_study"]


def standards_study(options: StandardsStudyOptions) -> dict:
    """Run the study and write its report; returns the ``results.json`` document."""
    from agclab.standards_study.report import build_report

    return build_report(run_standards(options))
