"""Numbers in findings' sentences, written the same way by every study."""

from __future__ import annotations

import math

__all__ = ["g"]


def g(v, digits: int = 4) -> str:
    """``v`` with ``digits`` significant digits; ``"n/a"`` for None, ``"inf"`` for an infinity."""
    if v is None:
        return "n/a"
    if isinstance(v, float) and not math.isfinite(v):
        return "inf"
    return f"{v:.{digits}g}"
