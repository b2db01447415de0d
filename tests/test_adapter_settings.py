"""The adapters' shared start point and CMA-ES's settings checks, without a library call
(issue 19, item 5: survivors of the mutation target ``adapters``).

The start point is specified in ``agclab.tuning.adapters._common.start_point``'s
docstring and :class:`Start`'s: uniform in the box from the run's generator, or the
middle of the box, with exactly one ``rng.random(D)`` draw either way (so the rest of a
run's stream does not depend on the choice).  The refusals are the messages written in
``CMASettings.__post_init__``.  Exact comparisons: the same draws, one multiply-add.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from agclab.tuning import TuningError
from agclab.tuning.adapters._common import Start, start_point
from agclab.tuning.adapters.cma import CMASettings


def test_start_point_random_and_center_take_one_draw():
    lo, hi = np.array([0.0, -2.0, 10.0]), np.array([1.0, 2.0, 14.0])
    u = np.random.default_rng(5).random(3)
    rng = np.random.default_rng(5)
    assert start_point(Start.RANDOM, lo, hi, rng).tolist() == (lo + u * (hi - lo)).tolist()
    after_random = rng.random()
    rng = np.random.default_rng(5)
    assert start_point(Start.CENTER, lo, hi, rng).tolist() == [0.5, 0.0, 12.0]
    assert rng.random() == after_random              # the same single draw was taken
    assert [s.value for s in Start] == ["random", "center"]


def test_cma_settings_refusals():
    assert CMASettings(pop_size=2).pop_size == 2
    with pytest.raises(TuningError) as e:
        CMASettings(pop_size=1)
    assert str(e.value) == "pop_size: 1; CMA-ES needs popsize >= 2"
    for bad in (0.0, -0.1, 1.5, math.inf, math.nan, "0.3", None):
        with pytest.raises(TuningError) as e:
            CMASettings(sigma0=bad)
        assert str(e.value) == f"sigma0: {bad!r}; need a fraction of the range in (0, 1]"
    assert CMASettings(sigma0=1.0).sigma0 == 1.0 and CMASettings(sigma0=1).sigma0 == 1
    for bad in (1, "yes", None):
        with pytest.raises(TuningError) as e:
            CMASettings(restarts=bad)
        assert str(e.value) == f"restarts: {bad!r}; need True or False"
    for bad in ("random", None):
        with pytest.raises(TuningError) as e:
            CMASettings(start=bad)
        assert str(e.value) == f"start: {bad!r} is not a Start (random, center)"
    assert CMASettings(start=Start.CENTER, restarts=False).start is Start.CENTER
