"""The lane layout of the simulator kernels: how many candidates advance together.

A population is advanced :data:`BLOCK` candidates at a time, one candidate per SIMD lane
(:mod:`agclab.kernel.template`); the batched kernel runs a block's lanes in :data:`SUB_BLOCK`
groups.  Every module of :mod:`agclab.kernel` reads these; none of them imports anything
above the kernel package.
"""

from __future__ import annotations

import os

__all__ = ["BLOCK", "SUB_BLOCK"]

#: Candidates advanced together in one block (a multiple of the SIMD width).
BLOCK = int(os.environ.get("AGCLAB_BLOCK", "16"))
if BLOCK < 1:
    raise ValueError(f"AGCLAB_BLOCK must be a positive integer, got {BLOCK}")
#: Lanes of one vectorised sub-block (8 doubles: one AVX-512 register).  A block whose
#: live candidates fit in fewer sub-blocks runs only those: after the batched kernel packs
#: the running candidates, a last block with 1-8 of them costs about 55 % of a full one.
SUB_BLOCK = 8 if BLOCK % 8 == 0 else BLOCK
