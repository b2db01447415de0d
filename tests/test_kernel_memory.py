"""Where the kernels' numbers live: aligned work arrays and the nominal plant's coefficients.

What is checked, and why the tolerances are zero:

* The generated kernels take their work arrays from ``_zeros_aligned``: they start exactly
  ``WORK_OFFSET_BYTES`` past a 64-byte boundary (0 by default), whatever numba's allocator
  returns, for every size (the check is an address, so exact).  Misaligned work arrays
  made the stage loop 1.55x slower (``benchmarks/bench_linear_kernels.py --offsets``);
  the arithmetic is the same, so the golden files (``test_golden.py``, 1e-12) hold.
  ``WORK_OFFSET_BYTES = None`` emits the kernels as they were before (``np.zeros``), for
  the benchmarks' before-and-after.
* ``CompiledSystem.coefficients`` computes the rows of blocks that read no decision
  variable once per compiled system (on the nominal plant) and only the others per call.
  The same functions run on the same values, so the matrix must equal, bit for bit, the
  one built block by block, which is what a plant override (``plant=``) still does.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import agclab as ag
import agclab.kernel.cache as kc
import agclab.kernel.template as cg
from agclab.components.base import Role
from agclab.components.registry import builtin_classes
from agclab.model import kind_label


def _aligned_module(offset):
    src = "import numpy as np\nfrom numba import njit\n" + cg._ALIGN_SOURCE.replace("OFFSET", str(offset)) + (
        "\n@njit\ndef probe(n):\n    a = _zeros_aligned(n)\n    return a.ctypes.data % 64, a.size, a.sum()\n")
    return kc.import_source(src)


@pytest.mark.parametrize("offset", [0, 16, 48])
def test_work_arrays_start_at_the_offset_from_a_cache_line(offset):
    mod = _aligned_module(offset)
    seen = set()
    for n in (1, 7, 16, 160, 2560, 40_960, 1 << 20):
        for _ in range(3):  # the allocator's own alignment varies with the size and the heap
            addr, size, total = mod.probe(n)
            assert (addr, size, total) == (offset, n, 0.0)
            seen.add(addr)
    assert seen == {offset}


def test_work_allocation_source():
    old = cg.WORK_OFFSET_BYTES
    try:
        cg.WORK_OFFSET_BYTES = 0
        # the size as an int64 even when it is a constant: one signature of _zeros_aligned
        assert (cg._work_alloc("nblk * 2560", "(nblk, 2560)")
                == "_zeros_aligned(np.int64(nblk * 2560)).reshape((nblk, 2560))")
        assert cg._work_alloc("2560") == "_zeros_aligned(np.int64(2560))"
        cg.WORK_OFFSET_BYTES = None  # the kernels before the alignment: numpy's allocation
        assert cg._work_alloc("nblk * 2560", "(nblk, 2560)") == "np.zeros((nblk, 2560))"
        assert cg._work_alloc("2560") == "np.zeros(2560)"
        cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.PI, facts=True)
        src = cg.generate_source(cs, 0.01)
        assert "_zeros_aligned" not in src and "WA = np.zeros((nblk, " in src
        cg.WORK_OFFSET_BYTES = 0
        src = cg.generate_source(cs, 0.01)
        assert "def _zeros_aligned" in src and "WA = _zeros_aligned(np.int64(nblk * " in src
        body = src.split("def sim_o0")[1].split("\ndef ")[0]
        assert "WA = np.zeros" not in body and "BUFA = np.zeros" not in body
        for bad in (4, 64, -8):
            cg.WORK_OFFSET_BYTES = bad
            with pytest.raises(ValueError, match=f"WORK_OFFSET_BYTES = {bad}: use None or a multiple of 8"):
                cg._work_alloc("16")
    finally:
        cg.WORK_OFFSET_BYTES = old


CASES = [("seed-paper", k) for k in builtin_classes(Role.CONTROLLER)] + [
    ("two-area-nonreheat", ag.PID), ("seed-paper-res", ag.FPID)]


@pytest.mark.parametrize("study,kind", CASES, ids=[f"{s}-{kind_label(k)}" for s, k in CASES])
def test_nominal_coefficients_equal_the_block_by_block_matrix(study, kind):
    cs = ag.compile_system(ag.load_builtin(study), kind, facts=True)
    X = np.random.default_rng(5).uniform(cs.layout.lower, cs.layout.upper, (37, cs.layout.size))
    full = cs.coefficients(X, plant=dict(cs.plant_defaults))  # every block, per call
    fast = cs.coefficients(X)
    assert fast.shape == (cs.n_coef, 37) and fast.flags.c_contiguous
    assert np.array_equal(fast, full, equal_nan=True)
    # P = 1: numpy's vectorised transcendentals (the Oustaloup sections' powers) take a
    # scalar path for one column and a SIMD path for many, which may differ in the last
    # bit (1 ulp measured for FOPID with numpy 2.4): equal to 2 ulp, NaN in the same places
    one, col = cs.coefficients(X[:1]), full[:, :1]
    np.testing.assert_array_equal(np.isnan(one), np.isnan(col))
    ok = np.isfinite(col)
    np.testing.assert_array_equal(one[~ok & ~np.isnan(col)], col[~ok & ~np.isnan(col)])
    assert np.all(np.abs(one[ok] - col[ok]) <= 2 * np.spacing(np.abs(col[ok])))
    # the cached column is the same after pickling (the cache is dropped and rebuilt)
    assert np.array_equal(pickle.loads(pickle.dumps(cs)).coefficients(X), full, equal_nan=True)
    static, dynamic = cs._static_coefficients()
    if kind is not ag.NoControl:  # the controllers (and the FACTS devices) are tuned
        assert dynamic and all(any(s[0] == "decision" for s in b.sources.values()) or b.modifiers
                               for b in dynamic)
    # a candidate's gain moves only its own block's rows; the plant's rows are the nominal ones
    const = [i for i in range(cs.n_coef) if np.all(full[i] == full[i, 0])]
    assert np.array_equal(fast[const, 0], full[const, 0])


def test_a_plant_override_still_reaches_the_plant_rows():
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.I, facts=True)
    X = np.tile(cs.layout.default, (3, 1))
    name = next(k for k in cs.plant_defaults if k.endswith(".Tg"))
    nominal = cs.coefficients(X)
    varied = cs.coefficients(X, plant={name: [0.05, 0.08, 0.12]})
    moved = np.flatnonzero(np.any(varied != nominal, axis=1))
    assert moved.size >= 1
    assert cs.plant_defaults[name] == 0.08  # the seed study's Tg: candidate 1 keeps the nominal rows
    assert np.array_equal(varied[moved, 1], nominal[moved, 1])
    assert not np.array_equal(varied[moved, 0], varied[moved, 2])
    assert np.array_equal(cs.coefficients(X), nominal)  # the override did not leak into the cache


def test_stack_align64_realigns_the_frame():
    """The intrinsic the kernels call first: on x86-64 the function's prologue aligns the
    stack pointer down to 64 bytes (``and $-64, %rsp``), without it LLVM keeps the ABI's 16."""
    import platform
    import re

    from numba import njit

    from agclab._jit import stack_align64

    @njit
    def with_(a):
        stack_align64()
        return a.sum()

    @njit
    def without(a):
        return a.sum()

    x = np.arange(10.0)
    assert with_(x) == without(x) == 45.0
    if platform.machine() in ("x86_64", "AMD64"):
        realign = re.compile(r"and\w*\s+\$-64,\s*%rsp")
        assert realign.search(with_.inspect_asm(with_.signatures[0]))
        assert not realign.search(without.inspect_asm(without.signatures[0]))


def test_kernels_call_stack_align64_first():
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.I, facts=True)
    old = cg.ALIGN_STACK
    try:
        cg.ALIGN_STACK = True
        src = cg.generate_source(cs, 0.01)
        kernels = src.split("\ndef sim")[1:]
        assert len(kernels) >= 3
        for body in kernels:
            lines = body.splitlines()
            assert lines[1].strip().startswith('"""') and lines[2].strip() == "stack_align64()"
        cg.ALIGN_STACK = False
        assert "stack_align64" not in cg.generate_source(cs, 0.01)
    finally:
        cg.ALIGN_STACK = old
