"""The lane layout of the simulator kernels: how many candidates advance together, the rows
of a decaying state and the per-candidate status codes.

A population is advanced :data:`BLOCK` candidates at a time, one candidate per SIMD lane
(:mod:`agclab.kernel.template`); the batched kernel runs a block's lanes in :data:`SUB_BLOCK`
groups.  Every module of :mod:`agclab.kernel` reads these; none of them imports anything
above the kernel package.
"""

from __future__ import annotations

import os
from enum import IntEnum

__all__ = ["BLOCK", "SUB_BLOCK", "Status", "DecayField", "RunColumn", "ETD_FIELDS", "DECAY_ROWS"]

#: Candidates advanced together in one block (a multiple of the SIMD width).
BLOCK = int(os.environ.get("AGCLAB_BLOCK", "16"))
if BLOCK < 1:
    raise ValueError(f"AGCLAB_BLOCK must be a positive integer, got {BLOCK}")
#: Lanes of one vectorised sub-block (8 doubles: one AVX-512 register).  A block whose
#: live candidates fit in fewer sub-blocks runs only those: after the batched kernel packs
#: the running candidates, a last block with 1-8 of them costs about 55 % of a full one.
SUB_BLOCK = 8 if BLOCK % 8 == 0 else BLOCK


class Status(IntEnum):
    """Per-candidate outcome codes of the kernels (their ``stout``; ``int8``).

    The kernels are emitted with the integer values (:mod:`agclab.kernel.template`), and the
    results compare them with these members.
    """

    OK = 0  #: ran the whole horizon
    DIVERGED = 1  #: its state or a frequency deviation passed the divergence bounds
    PRUNED = 2  #: stopped early once its objective exceeded the given threshold


class DecayField(IntEnum):
    """The work-array rows (fields) of a state integrated by exponential RK4.

    Field-major: field ``k`` of every decaying state, then field ``k + 1``
    (:meth:`agclab.kernel.emit.Emitter.decay_row`), so that the decay pass runs over a
    stretch of consecutive decaying states as one long loop.  The first seven are what the
    generated ``_etd(rate, h)`` returns, in its order, set once per lane at a block's start;
    the last three are scratch rows the stage loop's decay pass reads
    (:func:`agclab.kernel.rk4.decay_pass`).
    """

    E = 0  #: exp(-r h/2)
    E2 = 1  #: exp(-r h)
    Q = 2  #: (h/2) phi1(-r h/2)
    F1 = 3  #: h (phi1 - 3 phi2 + 4 phi3)
    F2 = 4  #: h (phi2 - 2 phi3)
    F3 = 5  #: h (4 phi3 - phi2)
    RATE_LEFT = 6  #: the rate left to RK4 (all of it below the threshold, else 0)
    N0 = 7  #: the first stage's n
    STAGE2 = 8  #: the stage-2 input
    N = 9  #: this stage's n (also the rate, before the first stage)


class RunColumn(IntEnum):
    """The columns of a generated module's ``DECAY_RUNS``: one row per stretch of decaying
    states consecutive in the state vector (:func:`agclab.kernel.rk4.decay_runs`), element
    offsets in the block's work array (rows times ``B``)."""

    FIELD_E = 0  #: the stretch's first row of field E (the other fields follow, field-major)
    XS = 1  #: its first stage-input row
    A = 2  #: its first RK4 accumulator row
    X = 3  #: its first state row
    LENGTH = 4  #: its number of states times B


#: The fields ``_etd`` returns (E to RATE_LEFT), in its order.
ETD_FIELDS = tuple(f for f in DecayField if f <= DecayField.RATE_LEFT)
#: Work-array rows per decaying state.
DECAY_ROWS = len(DecayField)
