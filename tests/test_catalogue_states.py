"""The catalogue controllers' state declarations (issue 19, item 5).

The first mutation run of the ``catalogue`` target (``tools/mutation.py catalogue``,
kernel-free tests) left 82 mutants of the FOPID's, TID's and FPID3's ``state_list``
alive: no test read the states' names, descriptions and units, which ``agclab
describe``, the trajectories' signal tables and the generated kernels' comments show.
They are written out here from the module docstrings (FOPID: ``int``, pu s; ``i0 ..
i{2N}`` with ``int`` making ``s^-1 s^(1 - lam)`` ACE, each a lag of ACE minus ACE; the
filtered derivative ``dflt``, pu/s, and ``d0 .. d{2N}`` making ``s^(mu - 1)`` of it, or
with the exact derivative ``d0 .. d{2N}`` on dACE/dt, plain lags; TID: ``int``, ``t0 ..
t{2N}`` the tilt term on ACE, ``dflt`` when filtered; FPID3: the integral of the FLC
output, its filtered copy ``yf`` and the derivative filter when filtered) and compared
exactly: they are strings.
"""

from __future__ import annotations

import pytest

from agclab import DerivativeMode
from agclab.components.base import State
from agclab.components.controllers.derivative import FILTER_STATE
from agclab.components.controllers.fopid import FOPID
from agclab.components.controllers.fpid3 import FPID3
from agclab.components.controllers.tid import TID

INT = State("int", "integral of ACE", "pu s")
DFLT = State("dflt", "the filtered derivative N s/(s + N) ACE", "pu/s")


def terms(prefix, order, what, deviation=True):
    tail = " minus the input" if deviation else ""
    return tuple(State(f"{prefix}{j}", f"Oustaloup term {j} of {what}: the input through p_{j}/(s + p_{j}){tail}",
                       "pu") for j in range(2 * order + 1))


@pytest.mark.parametrize("order", [1, 5])
def test_fopid_states(order):
    filt = FOPID(order=order).state_list()
    assert filt == (INT, *terms("i", order, "s^-1 s^(1 - lam), of ACE"), DFLT,
                    *terms("d", order, "s^(mu - 1), of the filtered derivative"))
    exact = FOPID(order=order, derivative=DerivativeMode.EXACT).state_list()
    assert exact == (INT, *terms("i", order, "s^-1 s^(1 - lam), of ACE"),
                     *terms("d", order, "s^(mu - 1), of dACE/dt", deviation=False))
    assert len(filt) == 4 * order + 4 and len(exact) == 4 * order + 3


@pytest.mark.parametrize("order", [1, 5])
def test_tid_states(order):
    tilt = terms("t", order, "the tilt term s^(-1/n), on ACE")
    assert TID(order=order).state_list() == (INT, *tilt, DFLT)          # filtered by default
    assert TID(order=order, derivative=DerivativeMode.EXACT).state_list() == (INT, *tilt)


def test_fpid3_states():
    own = (State("int", "integral of the FLC output", "pu s"),
           State("yf", "the FLC output through N/(s + N) (its derivative filter)", "pu"))
    assert FPID3().state_list() == own                                   # exact by default
    assert FPID3(derivative=DerivativeMode.FILTERED).state_list() == (*own, FILTER_STATE)
