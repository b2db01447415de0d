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


def _named(name: str, doc: str, fmt):
    """A signal-name function ``name`` with docstring ``doc``: ``fmt`` gives the text."""
    fmt.__name__ = fmt.__qualname__ = name
    fmt.__doc__ = doc
    return fmt


def _per_area(name: str, prefix: str, doc: str):
    """``name(area) -> "<prefix><area + 1>"``."""
    return _named(name, doc, lambda area: f"{prefix}{area + 1}")


def _per_unit(name: str, prefix: str, doc: str):
    """``name(area, unit) -> "<prefix><area + 1>.<unit + 1>"``."""
    return _named(name, doc, lambda area, unit: f"{prefix}{area + 1}.{unit + 1}")


def _per_line(name: str, prefix: str, doc: str):
    """``name(line) -> "<prefix><line>"`` for a line's label (``line12``)."""
    return _named(name, doc, lambda line: f"{prefix}{line}")


df = _per_area("df", "df", "Frequency deviation of an area (Hz): ``df1``.")
ace = _per_area("ace", "ace", "Area control error (pu): ``ace1``.")
dace = _per_area("dace", "dace", "The exact time derivative of the ACE (pu/s): ``dace1``.")
ptie = _per_area("ptie", "Ptie", "Net tie-line outflow of an area (pu; the sum of its lines' flows): ``Ptie1``.")
dptie = _per_area("dptie", "dPtie", "Time derivative of :func:`ptie` (pu/s): ``dPtie1``.")
pgen = _per_area("pgen", "Pgen",
                 "Sum of the powers entering an area's balance (units, storage, sources; pu): ``Pgen1``.")
u = _per_area("u", "u", "The AGC signal the units of an area get (after a communication delay, if any): ``u1``.")
uc = _per_area("uc", "uc", "The controller's output of an area (before the delay): ``uc1``.")
pm = _per_unit("pm", "Pm", "Mechanical power of a unit (pu): ``Pm1.1``.")
pt = _per_unit("pt", "Pt", "The quantity a unit's generation rate constraint limits (pu): ``Pt1.1``.")
flow = _per_line("flow", "flow:",
                 "The port the FACTS devices on a line add their flow to (an open sum the line reads).")
dflow = _per_line("dflow", "dflow:", "The port of the derivative of :func:`flow`.")
dline = _per_line("dline", "d", "Time derivative of a line's flow (pu/s): ``dline12``.")
