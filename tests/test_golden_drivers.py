"""The optimisers' generation drivers against their golden runs (``tests/golden/drivers.py``).

Exact: every request digest, vector, objective, history, improvement and progress event
must be the same to the bit as when the file was written; for the runs whose candidates a
third-party library computes (``drivers.LIBRARY_CASES``) every integer and string is exact
and every number within 1e-12 relative (4 ulp is 9e-16: what numpy's AVX-512 float64 loops
may differ from the C library's, amplified by a few generations of the library's own
arithmetic; a slip in agclab's driver moves a request by far more, or changes a count).
"""

from __future__ import annotations

import json
import math

import pytest

from tests.golden import drivers

WANT = json.loads(drivers.PATH.read_text())
RTOL = 1e-12


def _close(got, want, where: str) -> None:
    """``got == want`` with every float within RTOL relative (ints, strings, None exact)."""
    if isinstance(want, float) and isinstance(got, float):
        assert math.isclose(got, want, rel_tol=RTOL, abs_tol=0.0), f"{where}: {got!r} != {want!r}"
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), f"{where}: length or type differs"
        for i, (g, w) in enumerate(zip(got, want)):
            _close(g, w, f"{where}[{i}]")
    elif isinstance(want, dict):
        assert isinstance(got, dict) and sorted(got) == sorted(want), f"{where}: keys differ"
        for key in want:
            _close(got[key], want[key], f"{where}.{key}")
    else:
        assert type(got) is type(want) and got == want, f"{where}: {got!r} != {want!r}"


def _check(got: dict) -> None:
    assert got, "no cases"
    for k in sorted(got):
        assert k in WANT, f"{k}: not in the golden file"
        if k in drivers.LIBRARY_CASES:
            _close(got[k], WANT[k], k)
        else:
            assert got[k] == WANT[k], f"{k}: differs from the golden run"


def test_close_is_not_equality_of_everything():
    """The 1e-12 comparison of the library cases still fails on what a driver slip does."""
    _close({"a": [1.0, 2, "x", None]}, {"a": [1.0 + 1e-15, 2, "x", None]}, "w")
    for bad in ({"a": [1.0 + 1e-9, 2, "x", None]}, {"a": [1.0, 3, "x", None]}, {"a": [1.0, 2, "y", None]},
                {"a": [1.0, 2, "x"]}, {"a": [1.0, 2.0, "x", None]}, {"b": [1.0, 2, "x", None]}):
        with pytest.raises(AssertionError):
            _close(bad, {"a": [1.0, 2, "x", None]}, "w")


def test_de_and_pso_on_a_test_function():
    _check(drivers.numpy_cases())


def test_lockstep():
    _check(drivers.lockstep_cases())


def test_ask_tell():
    for m in ("nevergrad", "cma", "pymoo"):
        pytest.importorskip(m)
    _check(drivers.ask_tell_cases())


def test_seed_paper():
    _check(drivers.seed_paper_cases())

