"""The strided trajectory record, ``sim_rec_sparse`` (issue 20 item 6).

:func:`agclab.simulate.record_trajectories` with ``sparse=True`` (the CPS1 scores) and a kernel stride (``stride`` x
``substeps``) of at least :data:`agclab.simulate.SPARSE_MIN_STRIDE` runs
``sim_rec_sparse``: the batched kernel's stages (``sim``'s stage body, which stores no
signal) on every step, and on the recorded steps, before the stages, a signal pass
(:func:`agclab.kernel.rk4.emit_signal_pass`) that computes the signals from the step's start
state and writes nothing the integration reads (no state, accumulator, objective, decay
row or delay-line write; its delay-line reads come before the stage-0 write of the slot,
the held values of a sampled AGC are set before it).  Stride 1 keeps ``sim_rec`` (every
signal stored at every stage).  What is compared, on PID + IPFC, FPID + IPFC, FOPID +
IPFC (69 decaying states), FPID + IPFC with the AGC sampled every 2 s, PI + IPFC with a
0.05 s delay in every area and FPID on ``seed-paper-res`` (RFB storage, wind and PV), 20
candidates (a part-full second block), some of which diverge, over 2007 steps (not a
multiple of 2, 7 or 200; a multiple of 3, so that t = T is a row):

* **bit for bit**: the record at stride k in {2, 3, 7, 200} equals rows ``::k`` of the
  same kernel's record at stride 1 (NaNs, the diverged candidates' rows, in the same
  places), and the objectives and statuses are equal.  Exact because the integration's
  code does not depend on the stride (the test of a recorded step is outside the lane
  loops, and what it guards only writes the signal rows and ``REC``): the same compiled
  function does the same operations on the same numbers, and the signal pass is one piece
  of compiled code whichever step it runs at;
* **bit for bit**, where ``sim`` runs the stage loop (not the fused step of the small
  linear loops, :data:`agclab.kernel.template.FUSE_MAX_OPS_PER_STATE`): the objectives equal
  :func:`agclab.simulate.simulate_population`'s, the same stage body;
* **to rounding**, not to the bit: ``sim_rec`` (the previous kernel of every stride).  Its
  stage stores all 30 signals, and with fast-math reassociation LLVM compiles the same
  expressions differently when their intermediate values are also stored, so the states
  differ by an ulp or so from the first step on (measured: relative 1e-15 on the
  objectives after 5 s; ``sim_rec``'s objectives differ from ``sim``'s as much).  Bit
  equality with ``sim_rec`` would need its signal stores on every step, which is the cost
  removed.  Even the signals at t = 0, from the same (zero) state, may differ by an ulp:
  the signal pass is another context for that reassociation (FOPID + IPFC: dace2 =
  -0.0255 against -0.025500000000000002).  The statuses and NaN places are equal, and the
  signals of the stable candidates agree to 1e-9 of each signal's largest magnitude.
"""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

import agclab as ag
import agclab.simulate as sim
from agclab.kernel import generate_source, get_kernels

DT = 0.01
HORIZON = 20.07   # 2007 steps
STRIDES = (2, 3, 7, 200)


def _system(case: str):
    seed = ag.load_builtin("seed-paper")
    if case == "pid":
        return seed, "pid", True
    if case == "fpid":
        return seed, "fpid", True
    if case == "fopid":
        return seed, "fopid", True
    if case == "fpid-ts2":
        return seed.replace(agc_period=2.0), "fpid", True
    if case == "pi-delay":
        return seed.replace(areas=tuple(replace(a, delay=0.05) for a in seed.areas)), "pi", True
    if case == "fpid-res":
        return ag.load_builtin("seed-paper-res"), "fpid", False
    raise KeyError(case)


#: case -> whether ``sim`` runs the stage loop (the same stage body as sim_rec_sparse)
CASES = {"pid": False, "fpid": True, "fopid": True, "fpid-ts2": True, "pi-delay": False, "fpid-res": True}


def _record(cs, X, load, stride, min_stride):
    keep = sim.SPARSE_MIN_STRIDE
    sim.SPARSE_MIN_STRIDE = min_stride
    try:
        return sim.record_trajectories(cs, X, load, horizon=HORIZON, dt=DT, stride=stride, sparse=True)
    finally:
        sim.SPARSE_MIN_STRIDE = keep


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    system, kind, facts = _system(request.param)
    cs = ag.compile_system(system, ag.controller_class(kind), facts=facts)
    rng = np.random.default_rng(1)
    lo, hi = np.array(cs.layout.lower, float), np.array(cs.layout.upper, float)
    X = rng.uniform(lo, hi, (20, cs.layout.size))
    X[:10] = lo + 0.2 * (X[:10] - lo)          # mostly stable; the rest, full bounds, partly diverge
    load = ag.paper_load(ag.LoadKind.STEP)
    every = _record(cs, X, load, 1, 1)         # sim_rec_sparse, every step recorded
    return request.param, cs, X, load, every


def test_the_population_has_stable_and_diverged_candidates(case):
    name, cs, X, load, every = case
    assert np.any(every.status == 0)
    if name not in ("pid", "pi-delay", "fpid-res"):   # the linear loops and the RFB stay stable
        assert np.any(every.status == 1)


@pytest.mark.parametrize("k", STRIDES)
def test_a_strided_record_is_the_every_step_record_s_rows_to_the_bit(case, k):
    name, cs, X, load, every = case
    tr = _record(cs, X, load, k, 2)
    assert tr.data.shape[0] == 2007 // k + 1
    assert np.array_equal(tr.data, every.data[::k], equal_nan=True)
    assert np.array_equal(tr.objectives, every.objectives, equal_nan=True)
    assert np.array_equal(tr.status, every.status)
    assert np.array_equal(tr.t, np.arange(tr.data.shape[0]) * (DT * k))


def test_the_objectives_are_the_batched_kernel_s_to_the_bit(case):
    name, cs, X, load, every = case
    pop = sim.simulate_population(cs, X, load, horizon=HORIZON, dt=DT)
    assert np.array_equal(pop.status, every.status)
    ok = every.status == 0
    if CASES[name]:
        assert np.array_equal(pop.objectives[ok], every.objectives[ok])
    else:  # sim runs the fused step here, another arithmetic order: equal to rounding, as sim_rec
        np.testing.assert_allclose(pop.objectives[ok], every.objectives[ok], rtol=1e-9, atol=0)
    # both kernels call the module's compiled helpers with int64 sizes and lane counts, so each
    # has one signature (a constant is typed Literal[int] and compiled a second time, which cost
    # the FOPID's sim_rec_sparse 6 s after its batched kernel).  In the source: no call passes a
    # bare constant.  Compiled: at most one signature each (numba lists none for kernels loaded
    # from its disk cache; CI starts from an empty one, where both kernels compile here)
    src = generate_source(cs, DT)
    assert not re.search(r"_zeros_aligned\((?!np\.int64\(|n\))", src)
    assert not re.search(r"_lin_st(?:ep|age)\(W, \w+, (?!nl\)|np\.int64\()", src)
    mod = get_kernels(cs, DT)
    for helper in ("_zeros_aligned", "_lin_step", "_lin_stage"):
        if hasattr(mod, helper):
            assert len(getattr(mod, helper).signatures) <= 1, (helper, getattr(mod, helper).signatures)


def test_sim_rec_agrees_to_rounding(case):
    name, cs, X, load, every = case
    for k in (1, 7):
        old = _record(cs, X, load, k, np.iinfo(np.int64).max)   # sim_rec
        new = every if k == 1 else _record(cs, X, load, k, 2)
        assert np.array_equal(old.status, new.status)
        assert np.array_equal(np.isnan(old.data), np.isnan(new.data))
        ok = new.status == 0
        a, b = old.data[:, :, ok], new.data[:, :, ok]
        scale = np.max(np.abs(a), axis=0, keepdims=True)   # per signal and candidate
        assert np.all(np.abs(a - b) <= 1e-9 * scale + 1e-300)
        np.testing.assert_allclose(new.objectives[ok], old.objectives[ok], rtol=1e-9, atol=0)
