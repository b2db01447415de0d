"""The signal vocabulary: the name of every signal the compiler wires and the kernels record.

Areas and units are numbered from 1 in the names (``df1`` is area 1's frequency deviation)
and passed here by their 0-based index (``df(0) == "df1"``), so that this is the one place
that adds the 1.  The names are what :attr:`agclab.compiled.CompiledSystem.signal_names`
holds, what trajectory files and :meth:`agclab.simulate.TrajectoryResult.signal` take,
and the ports the wiring table (:mod:`agclab.components.wiring`) sums into.

A tie-line's flow is the signal of its label (``line12``) and a FACTS, storage or source
device's output the signal of its name (``ipfc1``); neither needs a function here.
"""

from __future__ import annotations

__all__ = ["df", "ace", "dace", "ptie", "dptie", "pgen", "u", "uc", "pm", "pt", "flow", "dflow", "dline"]


def df(area: int) -> str:
    """Frequency deviation of an area (Hz): ``df1``."""
    return f"df{area + 1}"


def ace(area: int) -> str:
    """Area control error (pu): ``ace1``."""
    return f"ace{area + 1}"


def dace(area: int) -> str:
    """The exact time derivative of the ACE (pu/s): ``dace1``."""
    return f"dace{area + 1}"


def ptie(area: int) -> str:
    """Net tie-line outflow of an area (pu; the sum of its lines' flows): ``Ptie1``."""
    return f"Ptie{area + 1}"


def dptie(area: int) -> str:
    """Time derivative of :func:`ptie` (pu/s): ``dPtie1``."""
    return f"dPtie{area + 1}"


def pgen(area: int) -> str:
    """Sum of the powers entering an area's balance (units, storage, sources; pu): ``Pgen1``."""
    return f"Pgen{area + 1}"


def u(area: int) -> str:
    """The AGC signal the units of an area get (after a communication delay, if any): ``u1``."""
    return f"u{area + 1}"


def uc(area: int) -> str:
    """The controller's output of an area (before the delay): ``uc1``."""
    return f"uc{area + 1}"


def pm(area: int, unit: int) -> str:
    """Mechanical power of a unit (pu): ``Pm1.1``."""
    return f"Pm{area + 1}.{unit + 1}"


def pt(area: int, unit: int) -> str:
    """The quantity a unit's generation rate constraint limits (pu): ``Pt1.1``."""
    return f"Pt{area + 1}.{unit + 1}"


def flow(line: str) -> str:
    """The port the FACTS devices on a line add their flow to (an open sum the line reads)."""
    return f"flow:{line}"


def dflow(line: str) -> str:
    """The port of the derivative of :func:`flow`."""
    return f"dflow:{line}"


def dline(line: str) -> str:
    """Time derivative of a line's flow (pu/s): ``dline12``."""
    return f"d{line}"
