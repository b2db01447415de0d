"""The memory refusals' numbers: the hint's size against the limit, the estimates against
the arrays a request really allocates (issue 19, item 7).

What is compared, and why the bounds are what they are:

* **The Monte Carlo hint** (``--samples N at most here``, from ``robustness.max_samples``):
  under ``AGCLAB_MEMORY_LIMIT`` the N it names must be the largest sample count that
  agclab's own estimate (``mc_bytes``) lets through: ``mc_bytes(N) <= limit <
  mc_bytes(N + 1)``, an exact integer relation (a hint one too large is refused when
  followed, one far too small sends the user below what fits), above one batch (16,384
  plants) and below it (the 24 MiB case: the batch is then the whole request).  The
  refusal's message names that N, and a request of N samples passes the check, N + 1 is
  refused.
* **The Monte Carlo estimate against its kept arrays**: the part of ``mc_bytes`` that
  grows with the sample count is the kept samples, objectives and status,
  ``n (k + 7)`` doubles + ``n`` bytes; it must equal their ``nbytes`` exactly (the
  difference of the estimates at n and n + BATCH removes the per-batch part).
* **The trajectory estimate** (``simulate.trajectory_bytes``) against the memory the
  request allocates in Python, traced with ``tracemalloc`` (NumPy reports its buffers
  to it): the padded record ``n_rec x n_signals x lanes`` doubles (whole blocks of 16),
  its copy to ``P`` lanes, the coefficients.  For ``P`` not a multiple of 16 the two
  agree within 1 % (measured 0.9990..0.9994: the estimate leaves out a few KiB of the
  load table and small arrays).  For ``P`` a multiple of 16 no copy is made and the
  estimate is conservative, at most 2x the traced peak (measured 1.97x).
* **The Monte Carlo run at the hinted size fits under the limit**: its traced peak is at
  most the limit.  Before the fix of 2026-12-24 it was 1.29x..1.58x the limit (24, 32,
  64 MiB): ``mc_bytes`` charged a batch ``2 n_coef + layout + k + 6`` doubles a plant (165
  for I + IPFC) where a batch peaks at 306-313 (tracemalloc); it now charges
  ``4 n_coef + layout + 2 k + 16`` (320; ``robustness._batch_doubles`` lists the arrays).

Kernels: seed-paper I + IPFC, the ones ``test_hardening.py`` compiles.
"""

from __future__ import annotations

import re
import tracemalloc

import numpy as np
import pytest

import agclab as ag
from agclab import robustness as rb
from agclab._resources import memory_budget, require_memory
from agclab.errors import ResourceError
from agclab.simulate import check_time, trajectory_bytes


@pytest.fixture(scope="module")
def cs():
    return ag.compile_system(ag.load_builtin("seed-paper"), ag.I, facts=True)


def _k(cs):
    return len([m for grp in rb.parameter_groups(cs, None).values() for m in grp])


def _traced(f):
    tracemalloc.start()
    tracemalloc.reset_peak()
    try:
        out = f()
        return out, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("limit", ["24M", "64M", "1G"])
def test_the_monte_carlo_hint_is_the_largest_size_the_estimate_admits(cs, monkeypatch, limit):
    monkeypatch.setenv("AGCLAB_MEMORY_LIMIT", limit)
    budget, k = memory_budget(), _k(cs)
    n = rb.max_samples(cs, k)
    assert n >= 1
    assert rb.mc_bytes(cs, n, k) <= budget
    assert budget < rb.mc_bytes(cs, n + 1, k)  # the largest: one more does not fit
    with pytest.raises(ResourceError) as err:
        rb.monte_carlo(cs, cs.layout.default, ag.paper_load(ag.LoadKind.STEP), n=10 * n + 7, horizon=0.02)
    hinted = int(re.search(r"--samples ([0-9,]+) at most", str(err.value)).group(1).replace(",", ""))
    assert hinted == n
    require_memory(rb.mc_bytes(cs, n, k), "the hinted request", "")        # followed, it passes
    with pytest.raises(ResourceError):
        require_memory(rb.mc_bytes(cs, n + 1, k), "one more sample", "")


def test_the_monte_carlo_estimate_counts_the_kept_arrays_exactly(cs):
    k, n = _k(cs), 300
    names, values, res = rb.monte_carlo(cs, cs.layout.default, ag.paper_load(ag.LoadKind.STEP), n=n,
                                        horizon=0.02)
    assert len(names) == k
    kept = values.nbytes + res.objectives.nbytes + res.status.nbytes
    B = rb.MC_BATCH
    # mc_bytes(n) = kept(n) + batch(min(n, B)): above one batch only the kept part grows
    per_sample = (rb.mc_bytes(cs, 3 * B, k) - rb.mc_bytes(cs, 2 * B, k)) / B
    assert per_sample * n == kept


@pytest.mark.parametrize("P,horizon,stride", [(1, 5.0, 1), (3, 5.0, 1), (17, 5.0, 3), (40, 2.0, 1)])
def test_the_trajectory_estimate_is_the_traced_allocation(cs, P, horizon, stride):
    load = ag.paper_load(ag.LoadKind.STEP)
    X = np.tile(cs.layout.default, (P, 1))
    ag.simulate_trajectories(cs, X, load, horizon=0.05)          # the kernel loaded outside the trace
    tr, peak = _traced(lambda: ag.simulate_trajectories(cs, X, load, horizon=horizon, stride=stride))
    est = trajectory_bytes(cs, P, check_time(horizon, 0.01), stride)
    assert tr.data.shape[2] == P
    assert 0.99 <= est / peak <= 1.01, (est, peak)


def test_the_trajectory_estimate_of_whole_blocks_is_at_most_twice(cs):
    load = ag.paper_load(ag.LoadKind.STEP)
    X = np.tile(cs.layout.default, (16, 1))
    ag.simulate_trajectories(cs, X, load, horizon=0.05)
    tr, peak = _traced(lambda: ag.simulate_trajectories(cs, X, load, horizon=5.0))
    est = trajectory_bytes(cs, 16, check_time(5.0, 0.01))
    assert peak <= est <= 2.0 * peak, (est, peak)


@pytest.mark.parametrize("limit", ["24M", "32M", "64M"])
def test_the_hinted_monte_carlo_runs_within_the_limit(cs, monkeypatch, limit):
    monkeypatch.setenv("AGCLAB_MEMORY_LIMIT", limit)
    load = ag.paper_load(ag.LoadKind.STEP)
    rb.monte_carlo(cs, cs.layout.default, load, n=5, horizon=0.02)
    n = rb.max_samples(cs, _k(cs))
    _, peak = _traced(lambda: rb.monte_carlo(cs, cs.layout.default, load, n=n, horizon=0.02))
    assert peak <= memory_budget(), (peak, memory_budget())
