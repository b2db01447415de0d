"""The seeded regulation disturbance (agclab.regulation, ``--load regulation``).

Its parts are checked one at a time (the others set to 0) against what they are
documented to be: the OU parts' exact AR(1) sampling (variance and lag-1 correlation of a
long path), the compound Poisson steps' count and sizes, zero at t = 0, repeatability, a
longer horizon extending the same path, and the piecewise-linear scenario reproducing the
grid samples.  Statistical tolerances are 5 standard errors of the estimate.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agclab.errors import ConfigError, LoadError
from agclab.loads import LoadKind
from agclab.regulation import RegulationSpec, regulation_load

ROOT = Path(__file__).resolve().parents[1]
OFF = {"drift_sigma": 0.0, "fast_sigma": 0.0, "step_sigma": 0.0}


def _grid(load):
    return load.values


def test_defaults_and_shape_of_an_hour():
    ld = regulation_load(3, seed=0, horizon=3600.0)
    assert ld.times.size == 1801 and ld.times[1] == 2.0 and ld.n_areas == 3
    assert np.all(ld.values[0] == 0.0)                    # the loop starts in equilibrium
    assert ld.label.startswith("regulation (drift 0.01 pu/600 s")
    s = RegulationSpec()
    assert (s.drift_sigma, s.drift_tau, s.fast_sigma, s.fast_tau, s.step_sigma, s.step_interval, s.sample) == \
        (0.01, 600.0, 0.002, 20.0, 0.005, 300.0, 2.0)
    # the scenario is the piecewise-linear interpolation of the samples (plus the steps)
    t = np.arange(0.0, 3600.0, 0.37)
    v = ld(t)
    assert np.all(np.isfinite(v)) and np.max(np.abs(v)) < 0.2


def test_seeded_repeatable_and_extended_by_a_longer_horizon():
    a = regulation_load(3, seed=5, horizon=600.0)
    b = regulation_load(3, seed=5, horizon=600.0)
    c = regulation_load(3, seed=5, horizon=1200.0)
    d = regulation_load(3, seed=6, horizon=600.0)
    assert np.array_equal(a.values, b.values) and np.array_equal(a.slopes, b.slopes)
    n = a.times.size
    assert np.array_equal(c.values[:n], a.values) and np.array_equal(c.slopes[:n - 1], a.slopes[:n - 1])
    assert not np.array_equal(a.values, d.values)
    # an area's series does not depend on the areas after it
    two = regulation_load(2, seed=5, horizon=600.0)
    assert np.array_equal(two.values, a.values[:, :2])


@pytest.mark.parametrize("part", ["drift", "fast"])
def test_ou_part_is_the_exact_ar1_of_the_documented_process(part):
    sigma, tau = (0.01, 600.0) if part == "drift" else (0.002, 20.0)
    spec = RegulationSpec(**{**OFF, f"{part}_sigma": sigma, f"{part}_tau": tau})
    horizon = 2.0e6 if part == "drift" else 2.0e5
    x = regulation_load(1, seed=1, horizon=horizon, spec=spec).values[:, 0]
    assert x[0] == 0.0
    x = x[int(10 * tau / spec.sample):]                   # past the start from 0
    r = math.exp(-spec.sample / tau)
    n_eff = x.size * (1 - r) / (1 + r)                     # effective samples of an AR(1)
    assert abs(np.std(x) / sigma - 1.0) <= 5 / math.sqrt(2 * n_eff)
    rho = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert abs(rho - r) <= 5 * math.sqrt((1 - r * r) / x.size) + 5e-3 * (part == "drift")


def test_steps_are_compound_poisson():
    spec = RegulationSpec(**{**OFF, "step_sigma": 0.005, "step_interval": 300.0})
    horizon = 3.0e6
    ld = regulation_load(1, seed=2, horizon=horizon, spec=spec)
    assert np.all(ld.slopes == 0.0)                       # steps only: piecewise constant
    jumps = np.diff(ld.values[:, 0])
    k = np.count_nonzero(jumps)
    lam = horizon / 300.0
    # intervals with at least one arrival: n (1 - exp(-sample/interval))
    n = ld.times.size - 1
    p1 = 1 - math.exp(-2.0 / 300.0)
    assert abs(k - n * p1) <= 5 * math.sqrt(n * p1)
    # total variance of the sizes: step_sigma^2 per arrival
    assert abs(np.sum(jumps ** 2) / (lam * 0.005 ** 2) - 1.0) <= 5 * math.sqrt(2 / lam) + 0.02


def test_spec_is_checked():
    with pytest.raises(ConfigError, match="fast_tau"):
        RegulationSpec(fast_tau=0.0)
    with pytest.raises(ConfigError, match="drift_sigma"):
        RegulationSpec(drift_sigma=-1.0)
    with pytest.raises(ConfigError, match="sample"):
        RegulationSpec(sample=float("inf"))
    with pytest.raises(LoadError, match="seed"):
        regulation_load(3, seed=-1)
    with pytest.raises(LoadError, match="horizon"):
        regulation_load(3, horizon=0.0)


def test_load_kind_and_the_system_settings():
    import agclab as ag
    from agclab.cli.common import study_load

    assert LoadKind.parse("regulation") is LoadKind.REGULATION
    system = ag.load_builtin("seed-paper")
    a = study_load(LoadKind.REGULATION, system, seed=3, horizon=120.0)
    assert np.array_equal(a.values, regulation_load(3, seed=3, horizon=120.0).values)
    own = system.replace(regulation=RegulationSpec(sample=1.0, step_sigma=0.0))
    b = study_load(LoadKind.REGULATION, own, seed=3, horizon=120.0)
    assert b.times[1] == 1.0
    # the paper's loads do not build it (they cannot see the system's [regulation] table)
    with pytest.raises(ag.LoadError, match=r"^the regulation disturbance is not one of the paper's scenarios: "
                                           r"build it with agclab\.regulation\.regulation_load"):
        ag.paper_load(LoadKind.REGULATION, seed=3, horizon=120.0)


def test_cli_lists_regulation():
    r = subprocess.run([sys.executable, "-m", "agclab", "simulate", "--help"], capture_output=True, text=True,
                       cwd=ROOT, env={**__import__("os").environ, "PYTHONPATH": str(ROOT / "src")})
    assert r.returncode == 0 and "regulation" in r.stdout and "--agc-period" in r.stdout


# ----------------------------------------------------------------- issue 19, item 5: mutation run
def test_the_scenario_replays_the_documented_draws():
    """The whole scenario written again from the module docstring: per area four children
    of ``SeedSequence(seed)`` (drift, fluctuation, step counts, step sizes), each OU part
    ``x_{j+1} = r x_j + sigma sqrt(1 - r^2) eps_j`` from 0, the steps' running sum at
    each interval's end; values = drift + fluctuation + steps, slopes = the OU parts'
    difference / sample (the steps are jumps, not ramps).  The same operations in the same
    order, so equal to rounding of the sum's association: 1e-15 absolute (values ~1e-2).
    The first mutation run (``tools/mutation.py regulation``) let the noise's sign,
    ``cont - steps`` and ``slopes * h`` through: the tests compared statistics only."""
    spec = RegulationSpec(drift_sigma=0.01, drift_tau=600.0, fast_sigma=0.002, fast_tau=20.0,
                          step_sigma=0.005, step_interval=30.0, sample=2.0)
    n_areas, seed, horizon = 2, 7, 300.0
    ld = regulation_load(n_areas, seed=seed, horizon=horizon, spec=spec)
    n = 150
    kids = np.random.SeedSequence(seed).spawn(4 * n_areas)

    def ou(rng, sigma, tau):
        r = np.exp(-2.0 / tau)
        eps = rng.standard_normal(n)
        x = [0.0]
        for e in eps:
            x.append(r * x[-1] + sigma * np.sqrt(1.0 - r * r) * e)
        return np.array(x)

    for i in range(n_areas):
        g = [np.random.default_rng(kids[4 * i + k]) for k in range(4)]
        cont = ou(g[0], 0.01, 600.0) + ou(g[1], 0.002, 20.0)
        counts = g[2].poisson(2.0 / 30.0, size=n)
        sizes = g[3].normal(0.0, 0.005, size=int(counts.sum()))
        steps = np.zeros(n + 1)
        k = 0
        for j, c in enumerate(counts):
            steps[j + 1] = steps[j] + sizes[k:k + c].sum()
            k += c
        assert np.any(steps != 0.0) and np.any(cont != 0.0)
        np.testing.assert_allclose(ld.values[:, i], cont + steps, rtol=0, atol=1e-15)
        np.testing.assert_allclose(ld.slopes[:-1, i], np.diff(cont) / 2.0, rtol=0, atol=1e-15)
        assert ld.slopes[-1, i] == 0.0
    np.testing.assert_array_equal(ld.times, np.arange(n + 1) * 2.0)


def test_horizons_below_a_second():
    """A horizon > 0 is enough (0.5 s: one 2 s interval).  (The 10^8-sample refusal is
    not tested for its bound: every mutant that loosens it allocates gigabytes and loops
    10^8 times in Python before a mutation run's timeout, and the bound itself, exactly
    10^8 accepted, would need 1.6 GB of arrays; ``test_spec_is_checked`` covers the
    other refusals.)"""
    ld = regulation_load(1, seed=0, horizon=0.5)
    assert ld.times.tolist() == [0.0, 2.0]


@pytest.mark.parametrize("kw,msg", [
    ({"step_interval": 0.0}, "step_interval: must be finite and > 0 s, got 0.0"),
    ({"sample": 0.0}, "sample: must be finite and > 0 s, got 0.0"),
    ({"drift_tau": -1.0}, "drift_tau: must be finite and > 0 s, got -1.0"),
    ({"drift_sigma": "a"}, "drift_sigma: expected a number, got 'a'"),
    ({"fast_sigma": -1.0}, "fast_sigma: must be finite and >= 0 pu of the area's rating, got -1.0"),
])
def test_spec_refusals_name_the_field_and_the_range(kw, msg):
    """Every field's refusal in full, and its ``field``: intervals, time constants and the
    sample are > 0 s, amplitudes >= 0 pu (a zero step interval or sample was untested)."""
    with pytest.raises(ConfigError) as e:
        RegulationSpec(**kw)
    assert str(e.value) == msg and e.value.field == next(iter(kw))


@pytest.mark.parametrize("seed", [1.5, True, -1])
def test_seeds_are_integers(seed):
    with pytest.raises(LoadError) as e:
        regulation_load(1, seed=seed, horizon=10.0)
    assert str(e.value) == f"regulation load: seed must be an integer >= 0, got {seed!r}"


def test_the_defaults_are_seed_0_over_an_hour():
    """``regulation_load(n)`` is seed 0 over 3600 s (the documented defaults; the after-run
    of the mutation target left a changed default seed and horizon alive)."""
    ld = regulation_load(1)
    assert ld.times[-1] == 3600.0 and ld.label.endswith("seed 0")
    np.testing.assert_array_equal(ld.values, regulation_load(1, seed=0, horizon=3600.0).values)
    assert not np.array_equal(ld.values, regulation_load(1, seed=1, horizon=3600.0).values)
