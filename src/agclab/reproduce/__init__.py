"""``agclab reproduce``: the paper's whole study, its report, and what it says.

>>> from agclab.reproduce import ReproduceOptions, reproduce
>>> results = reproduce(ReproduceOptions(quick=True, out="results/seed-paper"))  # doctest: +SKIP

See :mod:`agclab.reproduce.study` (what runs), :mod:`agclab.reproduce.report` (what is
written), :mod:`agclab.reproduce.schema` (``results.json``) and
:mod:`agclab.reproduce.findings`.
"""

from agclab.reproduce.study import CONFIGS, MAIN_KEYS, ReproduceOptions, StudyData, run_reproduce

__all__ = ["CONFIGS", "MAIN_KEYS", "ReproduceOptions", "StudyData", "run_reproduce", "reproduce"]


def reproduce(options: ReproduceOptions) -> dict:
    """Run the study and write its report; returns the ``results.json`` document."""
    from agclab.reproduce.report import build_report

    data = run_reproduce(options)
    return build_report(data)
