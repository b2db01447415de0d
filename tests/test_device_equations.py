"""The storage and source components' equations and derived coefficients, evaluated
without a kernel (issue 19, item 5: the mutation target ``devices`` runs kernel-free tests
only, and the loop tests of test_storage.py and test_renewables.py compile kernels).

Each component's ``equations`` are traced on symbolic leaves (:func:`agclab.components.
base.trace`) and the traced expressions evaluated here at hand-picked numbers, against
the formulas of the modules' docstrings (docs/catalogue.md):

* storage (BESS, SMES, RFB, CES): ``T dx/dt = -x - K e`` with ``e = df`` (default) or
  ``ACE``, and ``P = clip(x, -Pmax, Pmax)``, ``Pmax = 0`` meaning no limit;
* sources (wind, PV): ``T dP/dt = -P + K penetration w``, output ``P``.

The numbers are dyadic (0.25, 0.5, 2, ...), so every product and sum is exact and the
comparisons are equalities.
"""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from agclab.components.sources import PV, Wind
from agclab.components.storage import BESS, CES, RFB, SMES

from tests.traced import traced


def run(comp, p_vals, x_vals, u_vals):
    """Trace ``comp`` on leaves and evaluate its derivatives and outputs (tests/traced.py)."""
    t = traced(comp, p_vals, x_vals, u_vals, "dev")
    return t.derivatives(), t.outputs()


STORAGE = [BESS, SMES, RFB, CES]


@pytest.mark.parametrize("cls", STORAGE)
def test_storage_derived_coefficient_is_the_reciprocal_time_constant(cls):
    assert cls().derived(SimpleNamespace(T=0.25, K=0.5)) == {"iT": 4.0}


@pytest.mark.parametrize("cls", STORAGE)
@pytest.mark.parametrize("signal", ["df", "ace"])
def test_storage_lag_follows_its_input(cls, signal):
    """dx/dt = (-x - K e) / T, e = df or ACE as chosen (the other input is ignored);
    without a limit P = x, for a state inside and outside +-1."""
    kw = {} if signal == "df" else {"input": "ace"}
    e = {"df": -0.5, "ace": 0.25}
    for xv in (0.125, -3.0):
        dx, y = run(cls(**kw), {"K": 0.75, "iT": 4.0}, {"x": xv}, e)
        assert dx == {"x": (-xv - 0.75 * e[signal]) * 4.0}
        assert y == {"P": xv}


@pytest.mark.parametrize("cls", STORAGE)
def test_storage_limit_clips_the_output_only(cls):
    """Pmax = 0.5: P = clip(x, -0.5, 0.5) on both sides and inside, the derivative
    unchanged (the lag keeps its unlimited state)."""
    for xv, pv in ((0.75, 0.5), (-2.0, -0.5), (0.25, 0.25), (0.5, 0.5), (-0.5, -0.5)):
        dx, y = run(cls(Pmax=0.5), {"K": 0.25, "iT": 2.0}, {"x": xv}, {"df": 1.0, "ace": 0.0})
        assert y == {"P": pv}, xv
        assert dx == {"x": (-xv - 0.25) * 2.0}


@pytest.mark.parametrize("cls", [Wind, PV])
def test_source_derived_coefficients(cls):
    """iT = 1/T and Kpen = K x penetration (the gain from the available power)."""
    assert cls().derived(SimpleNamespace(T=0.5, K=0.75, penetration=0.25)) == {"iT": 2.0, "Kpen": 0.1875}


@pytest.mark.parametrize("cls", [Wind, PV])
def test_source_lag_from_the_available_power(cls):
    """dP/dt = (Kpen w - P) / T, output P; df (given to sources too) is not used."""
    for pv, w in ((0.25, 0.5), (-1.0, -2.0)):
        dx, y = run(cls(), {"iT": 2.0, "Kpen": 0.75}, {"P": pv}, {"w": w, "df": 8.0})
        assert dx == {"P": (0.75 * w - pv) * 2.0}
        assert y == {"P": pv}
