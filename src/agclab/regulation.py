"""A seeded regulation disturbance: the load variability AGC follows over hours.

Per area, the load deviation (pu of the area's rating ``Pr``, as every load of agclab)
is the sum of three independent parts, each zero at t = 0 (the loop starts in
equilibrium):

* **slow drift** ``d(t)``: an Ornstein-Uhlenbeck process with correlation time
  ``drift_tau`` (minutes) and stationary standard deviation ``drift_sigma``,

  .. math:: dd = -\\frac{d}{\\tau_d} dt + \\sigma_d \\sqrt{2/\\tau_d}\\, dW;

* **fast fluctuation** ``f(t)``: an Ornstein-Uhlenbeck process with correlation time
  ``fast_tau`` (seconds to tens of seconds) and standard deviation ``fast_sigma``;
* **random steps** ``s(t)``: a compound Poisson process: steps arrive at the rate
  ``1 / step_interval`` (mean time between steps, s), each of a size drawn from
  N(0, ``step_sigma``^2), and stay (a load switched on or off, a unit's set point).

Both OU parts are sampled *exactly* on a grid of ``sample`` seconds (default 2 s),
``x_{j+1} = r x_j + sigma sqrt(1 - r^2) eps_j`` with ``r = exp(-sample / tau)`` and
``x_0 = 0`` (so their variance grows as ``sigma^2 (1 - exp(-2 t / tau))`` towards the
stationary value), and interpolated linearly between the samples; the steps are counted
per grid interval (Poisson(``sample / step_interval``) arrivals, the sum of their sizes
applied at the interval's end): the compound Poisson process observed on the grid.  The
result is one piecewise-linear :class:`~agclab.loads.LoadScenario` with a segment per
grid interval (1,800 segments for an hour at 2 s), so the kernels read it exactly (keep
``sample`` a multiple of the simulation's ``dt``).

Draws come from ``numpy.random.default_rng`` seeded with ``SeedSequence(seed)``'s
children, four per area (drift, fluctuation, step counts, step sizes), taken in time order: a scenario is repeatable, a
longer horizon extends the same path, and an area's series does not depend on how many
areas the system has after it.

Limits: the parts are Gaussian and stationary (no daily load shape, no ramps of
scheduled interchange, no heavy-tailed fluctuation); the steps accumulate, so over
many hours they wander (their standard deviation after t seconds is
``step_sigma sqrt(t / step_interval)``); the defaults are plausible magnitudes for a
2,000 MW area, not fitted to any measured system.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .errors import ConfigError, LoadError
from .loads import LoadScenario, ou_samples

__all__ = ["RegulationSpec", "regulation_load", "REGULATION_KEYS"]


@dataclass(frozen=True)
class RegulationSpec:
    """Amplitudes and time constants of the regulation disturbance (module docstring).

    Parameters
    ----------
    drift_sigma : float
        Stationary standard deviation of the slow drift, pu of the area's rating (>= 0).
    drift_tau : float
        Correlation time of the slow drift, s (> 0; default 600 s = 10 minutes).
    fast_sigma : float
        Standard deviation of the fast fluctuation, pu (>= 0).
    fast_tau : float
        Correlation time of the fast fluctuation, s (> 0; default 20 s).
    step_sigma : float
        Standard deviation of a random step's size, pu (>= 0; 0: no steps).
    step_interval : float
        Mean time between random steps, s (> 0; default 300 s: twelve an hour).
    sample : float
        The grid the parts are sampled on, s (> 0; default 2 s; a multiple of ``dt``).
    """

    drift_sigma: float = 0.01
    drift_tau: float = 600.0
    fast_sigma: float = 0.002
    fast_tau: float = 20.0
    step_sigma: float = 0.005
    step_interval: float = 300.0
    sample: float = 2.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ConfigError(f"expected a number, got {v!r}", field=f.name)
            x = float(v)
            positive = f.name.endswith(("tau", "interval")) or f.name == "sample"
            if not math.isfinite(x) or (x <= 0 if positive else x < 0):
                what = "> 0 s" if positive else ">= 0 pu of the area's rating"
                raise ConfigError(f"must be finite and {what}, got {v!r}", field=f.name)
            object.__setattr__(self, f.name, x)

    @property
    def label(self) -> str:
        return (f"regulation (drift {self.drift_sigma:g} pu/{self.drift_tau:g} s, fast {self.fast_sigma:g} pu/"
                f"{self.fast_tau:g} s, steps {self.step_sigma:g} pu every {self.step_interval:g} s on average)")


#: The keys of a TOML ``[regulation]`` table (the fields of :class:`RegulationSpec`).
REGULATION_KEYS = tuple(f.name for f in fields(RegulationSpec))


def regulation_load(n_areas: int, seed: int = 0, horizon: float = 3600.0,
                    spec: RegulationSpec | None = None) -> LoadScenario:
    """The seeded regulation disturbance of every area as a piecewise-linear scenario.

    Parameters
    ----------
    n_areas : int
    seed : int
        Seed (>= 0) of the draws (module docstring).
    horizon : float
        Covered time, s (> 0); after the last grid point the load is held.
    spec : RegulationSpec, optional
        Amplitudes and time constants (default :class:`RegulationSpec`'s).

    Returns
    -------
    LoadScenario
        Segments start every ``spec.sample`` s from t = 0; values in pu of each area's
        rating, slopes in pu/s.
    """
    spec = RegulationSpec() if spec is None else spec
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise LoadError(f"regulation load: seed must be an integer >= 0, got {seed!r}")
    if not (isinstance(horizon, (int, float)) and math.isfinite(horizon) and horizon > 0):
        raise LoadError(f"regulation load: horizon must be a positive number of seconds, got {horizon!r}")
    h = spec.sample
    n = int(math.ceil(horizon / h - 1e-9))
    if n * n_areas > 10**8:
        raise LoadError(f"regulation load: {n:,} samples of {h:g} s up to {horizon:g} s is too many; "
                        "sample more coarsely ([regulation] sample) or shorten the horizon")
    kids = np.random.SeedSequence(int(seed)).spawn(4 * n_areas)
    cont = np.zeros((n + 1, n_areas))
    steps = np.zeros((n + 1, n_areas))
    lam = h / spec.step_interval
    for i in range(n_areas):
        g_d, g_f, g_n, g_z = (np.random.default_rng(kids[4 * i + k]) for k in range(4))
        cont[:, i] = (ou_samples(g_d, n, spec.drift_sigma, spec.drift_tau, h)
                      + ou_samples(g_f, n, spec.fast_sigma, spec.fast_tau, h))
        # arrivals per grid interval, and the sizes of the arrivals in order (two streams:
        # a longer horizon extends both)
        counts = g_n.poisson(lam, size=n)
        sizes = g_z.normal(0.0, spec.step_sigma, size=int(counts.sum()))
        total = np.concatenate([[0.0], np.cumsum(sizes)])
        steps[1:, i] = total[np.cumsum(counts)]
    times = np.arange(n + 1) * h
    values = cont + steps
    slopes = np.zeros_like(values)
    slopes[:-1] = np.diff(cont, axis=0) / h
    return LoadScenario(times, values, slopes, label=f"{spec.label}, seed {seed}")
