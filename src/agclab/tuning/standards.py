"""Standards objectives of a tuning problem: NERC BAL-001 CPS1 of the worst area.

``agclab tune --objective cps1`` tunes for the worst area's CPS1 (:func:`agclab.standards.cps1`)
and ``--objectives itae,cps1`` trades ITAE against it on a Pareto front.  The kernel's
objective columns (:mod:`agclab.objectives`) are not touched: CPS1 is computed here, in
Python, per candidate, from a strided record of the population's trajectories
(:func:`agclab.simulate.record_trajectories`), with the functions of
:mod:`agclab.standards` and the same ACE/df/bias conversions as ``agclab simulate
--standards`` (``agclab.cli.simulate._standards_doc``), so the tuner's value of a candidate
is the CPS1 that ``simulate --standards --stride K`` reports for it (K: :func:`sample_stride`).

Definition and sense
--------------------
For candidate ``x`` with per-area scores ``CPS1_i(x)`` (%, BAL-001-2 Attachment 1 over the
complete clock minutes of the horizon), the score is ``min_i CPS1_i(x)`` (the worst area),
higher is better.  The optimisers minimise, so the problem's value is its negative,
``-min_i CPS1_i(x)`` (in ``runs.jsonl`` and the ``"objective"`` of a run record); every
output meant to be read (``best.json``, the summary table, ``pareto.json``, the front's
plot and table) reports CPS1 in %.  A diverged candidate has no score: it gets the
problem's usual infeasible treatment (``+inf``, or the graded penalty).

Sampling
--------
The record keeps every K-th step: with a sampled AGC (``agc_period`` T_s > 0) K = T_s /
dt, the AGC's own scan instants (an EMS computes Reporting ACE at its scan rate); with a
continuous AGC K = 1 s / dt.  Clock-minute averages are means of those samples.  Memory:
``8 x (n_steps // K + 1) x n_signals x (lanes + P)`` bytes per simulator call of ``P``
candidates (lanes: ``P`` rounded up to whole blocks of 16), which the problem bounds by
splitting a population into calls of at most :data:`CHUNK_BYTES` each, one or more per
thread (PI or FPID + IPFC on the seed plant record 30 signals: 300 s at 2 s samples is
151 rows, 36 kB per candidate; an hour, 1,801 rows, 0.43 MB per candidate and 0.86 MB
with the kernel's copy, so 64 candidates per call, 55 MB per thread).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from agclab.components import signals
from agclab.checks import parse_choice
from agclab.errors import OptionError

__all__ = ["StandardsObjective", "StandardsSettings", "NAMES", "MIN_HORIZON_S", "MIN_LOAD_SPAN_S",
           "sample_stride", "is_standards", "reported", "population_scores", "candidate_cps1",
           "check_request"]


class StandardsObjective(Enum):
    """A score of NERC BAL-001 a tuning problem can optimise (computed in Python)."""

    CPS1 = "cps1"

    @property
    def maximised(self) -> bool:
        """CPS1 is better when higher (the problem minimises its negative)."""
        return True

    @property
    def unit(self) -> str:
        return "%"

    @classmethod
    def parse(cls, text: str) -> "StandardsObjective":
        return parse_choice(cls, text, "standards objective")


#: the names of the standards objectives (``--objective cps1``)
NAMES = tuple(o.value for o in StandardsObjective)

#: shortest horizon a standards objective accepts, s (two clock minutes)
MIN_HORIZON_S = 120.0
#: the load must still change at or after this time, s (a single step at t = 0 is a
#: step response, over after a minute: no regulation for CPS1 to score)
MIN_LOAD_SPAN_S = 60.0
#: largest trajectory record of one simulator call of a standards problem, bytes
CHUNK_BYTES = 64 << 20


def is_standards(objective: Any) -> bool:
    """Whether ``objective`` (an enum member or a name) is a standards objective."""
    if isinstance(objective, StandardsObjective):
        return True
    return isinstance(objective, str) and objective.strip().lower() in NAMES


def reported(name: str, value: float) -> float:
    """A problem value of objective ``name`` as reported (CPS1: ``-value``, %)."""
    return -float(value) if name in NAMES else float(value)


def sample_stride(dt: float, agc_period: float = 0.0) -> int:
    """Record stride, in steps of ``dt``: the AGC cycle with a sampled AGC, else 1 s."""
    period = float(agc_period) if agc_period and agc_period > 0 else 1.0
    return max(1, int(round(period / float(dt))))


@dataclass(frozen=True)
class StandardsSettings:
    """How a standards objective is scored.

    Attributes
    ----------
    interconnection : str
        Whose NERC ε1 is used (``eastern``, ``western``, ``ercot``, ``quebec``).
    epsilon1_hz : float, optional
        ε1, Hz, overriding the interconnection's.
    """

    interconnection: str = "eastern"
    epsilon1_hz: float | None = None

    def __post_init__(self) -> None:
        from agclab.standards import Interconnection

        try:
            Interconnection(self.interconnection)
        except ValueError:
            raise OptionError(f"interconnection {self.interconnection!r}: one of "
                              f"{', '.join(i.value for i in Interconnection)}") from None
        if self.epsilon1_hz is not None and not (math.isfinite(self.epsilon1_hz) and self.epsilon1_hz > 0):
            raise OptionError(f"--epsilon1: {self.epsilon1_hz:g}; need a positive frequency in Hz (e.g. 0.018)")

    @property
    def epsilon1(self) -> float:
        from agclab.standards import Interconnection

        return Interconnection(self.interconnection).epsilon1_hz if self.epsilon1_hz is None \
            else float(self.epsilon1_hz)

    def describe(self, dt: float, agc_period: float) -> dict[str, Any]:
        k = sample_stride(dt, agc_period)
        return {"interconnection": self.interconnection, "epsilon1_hz": self.epsilon1,
                "stride": k, "sample_s": k * float(dt),
                "score": "min over areas of CPS1 (%), maximised; the problem minimises -CPS1"}


def check_request(horizon: float, load, flag: str = "--objective cps1") -> None:
    """Refuse (OptionError, one line) a standards objective on too short a horizon or load."""
    if not (horizon >= MIN_HORIZON_S):
        raise OptionError(f"{flag}: --horizon {horizon:g} s is too short for CPS1 (clock-minute averages); "
                          f"pass --horizon {MIN_HORIZON_S:g} or more (e.g. --load regulation --horizon 3600)")
    last = float(np.asarray(load.times)[-1])
    if last < MIN_LOAD_SPAN_S:
        raise OptionError(f"{flag}: the load ({getattr(load, 'label', 'load')}) stops changing at {last:g} s, a "
                          f"step response, not regulation for CPS1 to score; pass --load regulation (or random, "
                          f"or a --load-csv series of at least {MIN_LOAD_SPAN_S:g} s)")


def candidate_cps1(tr, system, candidate: int, epsilon1: float) -> list[float]:
    """Per-area CPS1 (%) of one recorded candidate, as ``simulate --standards`` computes it.

    ACE in MW is the recorded ACE (pu of the area's rating) times Pr, the frequency error
    the area's own df (Hz), ``B_i = -0.1 B Pr``."""
    from agclab.standards import bias_mw_per_01hz, cps1

    out = []
    for i, area in enumerate(system.areas):
        ace_mw = tr.signal(signals.ace(i), candidate) * area.Pr
        df = tr.signal(signals.df(i), candidate)
        out.append(cps1(tr.t, ace_mw, df, bias_mw_per_01hz(area.B, area.Pr), epsilon1))
    return out


def _chunk_size(cs, n_steps: int, stride: int) -> int:
    from agclab.kernel import BLOCK

    n_rec = n_steps // stride + 1
    per = 8 * n_rec * cs.n_signals * 2  # a lane of the record and the candidate's copy
    return max(BLOCK, (CHUNK_BYTES // max(per, 1)) // BLOCK * BLOCK)


def population_scores(cs, F: np.ndarray, load, horizon: float, dt: float, settings: StandardsSettings,
                      plant=None, threads: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Simulate full decision vectors ``F`` (P, D) with a strided record and score them.

    Returns
    -------
    (objectives (P, 7), stable (P,) bool, cps1 (P, n_areas) % -- NaN for a diverged candidate)
        ``objectives`` are the kernel's integrals of the same runs (the record kernel
        integrates them too).
    """
    from agclab.simulate import thread_pool, check_time, default_threads, record_trajectories

    F = np.atleast_2d(np.asarray(F, dtype=float))
    P = F.shape[0]
    n_steps = check_time(horizon, dt)
    stride = sample_stride(dt, getattr(cs.system, "agc_period", 0.0))
    size = _chunk_size(cs, n_steps, stride)
    n_thr = default_threads() if threads is None else max(1, int(threads))
    # split into calls of whole blocks, at least one per thread, each within CHUNK_BYTES: the
    # kernel runs whole blocks of BLOCK lanes, so a call of 8 candidates costs as much as
    # one of 16 (splitting 16 candidates over 2 threads used to double the work)
    from agclab.kernel import BLOCK

    per = -(-P // n_thr)
    per = max(1, min(size, -(-per // BLOCK) * BLOCK))
    edges = list(range(0, P, per)) + [P]
    parts = [(edges[i], edges[i + 1]) for i in range(len(edges) - 1)]
    e1 = settings.epsilon1
    n_a = len(cs.system.areas)
    J = None
    stable = np.zeros(P, dtype=bool)
    scores = np.full((P, n_a), np.nan)

    def run(a: int, b: int):
        pl = None if not plant else {k: np.asarray(v)[a:b] for k, v in plant.items()}
        tr = record_trajectories(cs, F[a:b], load, horizon=horizon, dt=dt, stride=stride, plant=pl,
                                 sparse=True)
        st = np.asarray(tr.stable, dtype=bool)
        sc = np.full((b - a, n_a), np.nan)
        for p in np.flatnonzero(st):
            try:
                sc[p] = candidate_cps1(tr, cs.system, int(p), e1)
            except ValueError:  # a non-finite sample the status did not flag: no score
                st[p] = False
        return a, b, tr.objectives, st, sc

    if len(parts) == 1 or n_thr == 1:
        results = [run(a, b) for a, b in parts]
    else:
        results = list(thread_pool(min(n_thr, len(parts))).map(lambda ab: run(*ab), parts))
    for a, b, j, st, sc in results:
        if J is None:
            J = np.empty((P, j.shape[1]))
        J[a:b] = j
        stable[a:b] = st
        scores[a:b] = sc
    return J, stable, scores
