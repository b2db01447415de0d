r"""Do two sets of runs differ?  Mann-Whitney U with effect sizes.

For final objectives :math:`a_1..a_m` (study A) and :math:`b_1..b_n` (study B), the
two-sided Mann-Whitney U test (Wilcoxon rank-sum; ``scipy.stats.mannwhitneyu``, exact
p-value for small samples without ties, normal approximation with tie correction
otherwise) tests whether one tends to be larger.  Effect sizes, for minimisation:

.. math::

    \hat A_{AB} = \frac{\#\{a_i < b_j\} + \tfrac12 \#\{a_i = b_j\}}{m n}
               = 1 - \frac{U_A}{m n}, \qquad r = 2 \hat A_{AB} - 1,

where :math:`U_A` is SciPy's statistic for A (pairs with :math:`a_i > b_j`).
:math:`\hat A_{AB}` (Vargha and Delaney's A) is the probability that a run of A ends
lower (better) than a run of B; :math:`r` is the rank-biserial correlation (Cliff's
delta), from -1 (B always better) to +1 (A always better).  Vargha and Delaney's
thresholds for :math:`|\hat A - 0.5|`: 0.06 small, 0.14 medium, 0.21 large.  Unstable
runs (objective ``inf``) rank last.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from agclab.tuning.base import finite_or_none
from agclab.tuning.study import StudyError, Summary, load_study

__all__ = ["Comparison", "compare_values", "compare_dirs", "MIN_RUNS", "too_few_runs",
           "mann_whitney_min_p"]

#: Fewest runs per group for a rank test to decide anything (fewer: the test is reported
#: with a note and no claim rests on it).
MIN_RUNS = 5


def mann_whitney_min_p(n_a: int, n_b: int) -> float:
    """The smallest two-sided p-value the exact Mann-Whitney U test can give with samples of
    ``n_a`` and ``n_b`` runs (complete separation, no ties): ``2 / C(n_a + n_b, n_a)``."""
    return min(1.0, 2.0 / math.comb(int(n_a) + int(n_b), int(n_a)))


def too_few_runs(sizes: Sequence[int], alpha: float, min_p: float | None = None) -> str | None:
    """The note a rank test gets beside its p-value when its groups are too small to decide:
    fewer than :data:`MIN_RUNS` runs in a group, or (``min_p``, the smallest p-value the exact
    test can reach at these sizes) a test that cannot reach ``alpha``; None otherwise.

    >>> too_few_runs([3, 3], 0.05)
    'too few runs (n = 3) for this test'
    """
    n = min(int(v) for v in sizes) if len(sizes) else 0
    if n < MIN_RUNS:
        return f"too few runs (n = {n}) for this test"
    if min_p is not None and min_p >= alpha:
        return (f"too few runs (n = {n}) for this test: its smallest possible p is {min_p:.3g}, "
                f"not below alpha = {alpha:g}")
    return None


def _magnitude(a12: float) -> str:
    d = abs(a12 - 0.5)
    if d < 0.06:
        return "negligible"
    if d < 0.14:
        return "small"
    if d < 0.21:
        return "medium"
    return "large"


@dataclass(frozen=True)
class Comparison:
    """Result of comparing two samples of final objectives.

    Attributes
    ----------
    a, b : tuple of float
        The samples.
    u : float
        SciPy's U statistic for A.
    p_value : float
        Two-sided p-value.
    a12 : float
        Probability that a run of A ends lower than a run of B.
    rank_biserial : float
        :math:`2 A_{12} - 1`.
    alpha : float
        Significance level of :meth:`verdict`.
    objective : str or None
        The objective both studies minimise.
    warnings : tuple of str
        Differences between the two studies' problems that make them less comparable
        (objective, horizon, step, load, plant).
    info : tuple of str
        Differences that are what a comparison compares (controllers, FACTS devices in the
        loop, optimisers), stated for the record.
    """

    a: tuple[float, ...]
    b: tuple[float, ...]
    u: float
    p_value: float
    a12: float
    rank_biserial: float
    alpha: float = 0.05
    objective: str | None = None
    warnings: tuple[str, ...] = ()
    label_a: str = "A"
    label_b: str = "B"
    info: tuple[str, ...] = ()

    @property
    def note(self) -> str | None:
        """``too few runs (n = 3) for this test`` when a sample has fewer than
        :data:`MIN_RUNS` runs or the exact test cannot reach ``alpha`` at these sizes;
        the difference is then never called significant."""
        return too_few_runs((len(self.a), len(self.b)), self.alpha,
                            mann_whitney_min_p(len(self.a), len(self.b)))

    @property
    def significant(self) -> bool:
        """p below alpha, with enough runs for the test (:attr:`note` None)."""
        return self.p_value < self.alpha and self.note is None

    @property
    def magnitude(self) -> str:
        """negligible / small / medium / large (Vargha-Delaney thresholds)."""
        return _magnitude(self.a12)

    @property
    def better(self) -> str | None:
        """'a' or 'b' when the difference is significant, else None."""
        if not self.significant:
            return None
        return "a" if self.a12 > 0.5 else "b"

    def verdict(self) -> str:
        """One sentence for humans."""
        head = (f"Mann-Whitney U = {self.u:g}, p = {self.p_value:.3g} (two-sided, n = "
                f"{len(self.a)} and {len(self.b)}); P(A < B) = {self.a12:.3f}, rank-biserial "
                f"r = {self.rank_biserial:+.3f} ({self.magnitude}).")
        if self.note is not None:
            return head + f" No conclusion at alpha = {self.alpha:g}: {self.note}."
        if self.better is None:
            return head + f" No significant difference at alpha = {self.alpha:g}."
        who = self.label_a if self.better == "a" else self.label_b
        return head + f" {who} ends lower (better) at alpha = {self.alpha:g}."

    def to_dict(self) -> dict[str, Any]:
        return {
            "objective": self.objective,
            "a": {"label": self.label_a, "objectives": [finite_or_none(v) for v in self.a],
                  "summary": Summary.of(self.a).to_dict()},
            "b": {"label": self.label_b, "objectives": [finite_or_none(v) for v in self.b],
                  "summary": Summary.of(self.b).to_dict()},
            "test": "mann-whitney-u two-sided",
            "u": float(self.u),
            "p_value": float(self.p_value),
            "a12": float(self.a12),
            "rank_biserial": float(self.rank_biserial),
            "magnitude": self.magnitude,
            "alpha": self.alpha,
            "significant": self.significant,
            "better": self.better,
            "note": self.note,
            "warnings": list(self.warnings),
            "info": list(self.info),
        }


def compare_values(a: Sequence[float], b: Sequence[float], *, alpha: float = 0.05,
                   objective: str | None = None, warnings: Sequence[str] = (),
                   label_a: str = "A", label_b: str = "B", info: Sequence[str] = ()) -> Comparison:
    """Mann-Whitney U and effect sizes of two samples (lower is better).

    Raises
    ------
    StudyError
        If a sample is empty.
    """
    from scipy.stats import mannwhitneyu

    av = np.asarray(a, dtype=float)
    bv = np.asarray(b, dtype=float)
    if av.size == 0 or bv.size == 0:
        raise StudyError("compare: both studies need at least one finished run")
    # inf ranks last; replace by a common huge value so ties among unstable runs count as ties
    big = np.nextafter(np.finfo(float).max, 0)
    ar = np.where(np.isfinite(av), av, big)
    br = np.where(np.isfinite(bv), bv, big)
    if np.all(ar == ar[0]) and np.all(br == ar[0]):
        u, p = av.size * bv.size / 2.0, 1.0
    else:
        res = mannwhitneyu(ar, br, alternative="two-sided")
        u, p = float(res.statistic), float(res.pvalue)
    a12 = 1.0 - u / (av.size * bv.size)
    return Comparison(tuple(float(x) for x in av), tuple(float(x) for x in bv), u, p, a12,
                      2.0 * a12 - 1.0, alpha, objective, tuple(warnings), label_a, label_b, tuple(info))


def compare_dirs(dir_a, dir_b, *, alpha: float = 0.05) -> Comparison:
    """Compare the final objectives of two study folders (``agclab tune --out``).

    Differences in objective, horizon, step, load or plant between the two problems are
    reported in ``warnings`` (the values are then on different scales, or of other
    systems): "the studies differ in system" means the plant differs (areas, units, lines,
    storage and sources in the loop).  That the controllers, the FACTS devices in the loop
    or the optimisers differ is the point of a comparison: ``info`` states it.  A folder
    written before agclab recorded the plant's hash (``plant_sha256``) is compared by its
    whole system's hash when both studies tune the same controllers and devices.  The
    hashes of two folders are compared when both are of one identity format: a folder of
    ``agclab-study/1`` (a repr hash) against one of ``agclab-study/2`` (canonical JSON,
    :mod:`agclab.tuning.identity`) is compared by its system's name, and ``info`` says so.
    """
    from pathlib import Path

    from agclab.tuning.identity import IDENTITY_FORMAT
    from agclab.tuning.records import read_header

    A = load_study(dir_a)
    B = load_study(dir_b)
    fmt_a, fmt_b = (read_header(Path(d) / "study.json").get("format") for d in (dir_a, dir_b))
    for d, S in ((dir_a, A), (dir_b, B)):
        if getattr(S.settings, "n_objectives", 1) > 1:
            raise StudyError(f"{d}: a multi-objective study (its result is the front in pareto.json); "
                             "compare takes two single-objective studies")
    pa, pb = A.problem, B.problem
    warns = []
    for k in ("objective", "horizon", "dt", "load_sha256"):
        if pa.get(k) != pb.get(k):
            warns.append(f"the studies differ in {k.replace('_sha256', '')}: "
                         f"{pa.get(k)!r} vs {pb.get(k)!r}")
    info = []
    same_loop = (sorted(pa.get("controllers") or ()) == sorted(pb.get("controllers") or ())
                 and list(pa.get("devices") or ()) == list(pb.get("devices") or ()))
    if fmt_a != fmt_b:
        # the two hashes are of different texts: equal plants hash differently
        old_one = dir_a if fmt_a != IDENTITY_FORMAT else dir_b
        if pa.get("system") != pb.get("system"):
            warns.append(f"the studies differ in system: {pa.get('system')!r} vs {pb.get('system')!r}")
        info.append(f"the plants could not be compared by hash ({old_one} was written in study format "
                    f"{fmt_a if old_one == dir_a else fmt_b}, the other in {fmt_b if old_one == dir_a else fmt_a}; "
                    f"resuming it rewrites it in the current format); compared by system name: "
                    f"{pa.get('system')!r} vs {pb.get('system')!r}")
    elif "plant_sha256" in pa and "plant_sha256" in pb:
        if pa["plant_sha256"] != pb["plant_sha256"]:
            warns.append(f"the studies differ in system (the plant: areas, units, lines, storage or sources): "
                         f"{pa.get('system')!r} ({pa['plant_sha256']}) vs {pb.get('system')!r} "
                         f"({pb['plant_sha256']})")
    elif pa.get("system_sha256") != pb.get("system_sha256"):
        if same_loop:
            warns.append(f"the studies differ in system: {pa.get('system_sha256')!r} vs {pb.get('system_sha256')!r}")
        else:
            info.append("the plants could not be compared (a study folder from before agclab recorded "
                        "plant_sha256); compare system names: "
                        f"{pa.get('system')!r} vs {pb.get('system')!r}")
    ca, cb = "+".join(pa.get("controllers") or ()) or "none", "+".join(pb.get("controllers") or ()) or "none"
    if sorted(pa.get("controllers") or ()) != sorted(pb.get("controllers") or ()):
        info.append(f"the controllers differ: {ca} vs {cb} (what this comparison compares)")
    if list(pa.get("devices") or ()) != list(pb.get("devices") or ()):
        da = ", ".join(pa.get("devices") or ()) or "none"
        db = ", ".join(pb.get("devices") or ()) or "none"
        info.append(f"the FACTS devices in the loop differ: {da} vs {db} (what this comparison compares)")
    if A.optimizer != B.optimizer:
        info.append(f"the optimisers differ: {A.optimizer} vs {B.optimizer}")
    obj = pa.get("objective") if pa.get("objective") == pb.get("objective") else None
    la = f"A ({A.optimizer}, {'+'.join(pa.get('controllers', []))})"
    lb = f"B ({B.optimizer}, {'+'.join(pb.get('controllers', []))})"
    return compare_values(A.objectives, B.objectives, alpha=alpha, objective=obj, warnings=warns,
                          label_a=la, label_b=lb, info=info)
