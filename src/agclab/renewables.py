"""Driving series of renewable sources, and the disturbance the kernels read.

A wind turbine or PV plant (:mod:`agclab.components.sources`) is driven by its
*available power* ``a(t)``, per unit of the source's rating (0 .. 1): wind-speed-derived
power, or irradiance over its rated value.  The source sees the deviation from the
operating point at t = 0, ``w(t) = a(t) - a(0)`` (the loop starts in equilibrium, as it
does for the loads).  Two ways to give ``a``:

* :class:`OUSeries`: a seeded Ornstein-Uhlenbeck fluctuation around a mean.  With
  correlation time ``tau`` and stationary standard deviation ``sigma``,

  .. math:: da = \\frac{\\mu - a}{\\tau} dt + \\sigma \\sqrt{2/\\tau}\\, dW,

  sampled exactly on a grid of ``step`` seconds from ``a_0 = mean``:
  ``a_{k+1} = mu + r (a_k - mu) + sigma sqrt(1 - r^2) eps_k``, ``r = exp(-step/tau)``,
  ``eps_k`` standard normal from ``numpy.random.default_rng(seed)`` (as the random
  loads of :mod:`agclab.loads`), then clipped to [``low``, ``high``] (default [0, 1]:
  a plant cannot deliver less than nothing or more than its rating) and interpolated
  linearly between the samples.  The draws are taken in order, so a longer horizon
  extends the same path: the first 50 s do not depend on the horizon;
* :class:`TableSeries`: samples (time, value), from a CSV file (:func:`series_csv`) or
  given in Python, interpolated linearly, held before the first and after the last.

Both are piecewise linear, so the kernels read them exactly the way they read the loads:
:func:`with_sources` resamples the area loads and every source's ``w`` onto the union of
their breakpoints as one :class:`~agclab.loads.LoadScenario` with a column per area and
then one per source (value and slope per segment: still exactly piecewise linear).  The
kernels pick the segment at the start of each step, so a breakpoint between grid points
acts from the next one; keep ``step`` a multiple of the simulation's ``dt`` (the default
0.1 s is ten steps of 0.01 s).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from .checks import check_number
from .errors import ConfigError, LoadError
from .loads import LoadScenario, ou_samples

__all__ = ["OUSeries", "TableSeries", "series_csv", "with_sources", "Samples"]


@dataclass(frozen=True)
class Samples:
    """A piecewise-linear series: ``values[k]`` at ``times[k]`` (s, strictly increasing),
    linear in between, held before the first and after the last sample."""

    times: np.ndarray
    values: np.ndarray

    def __call__(self, t) -> np.ndarray:
        return np.interp(np.asarray(t, dtype=float), self.times, self.values)

    def deviation(self) -> "Samples":
        """The same series minus its value at t = 0 (what a source sees)."""
        return Samples(self.times, self.values - float(self(0.0)))


@dataclass(frozen=True)
class OUSeries:
    """A seeded Ornstein-Uhlenbeck fluctuation of the available power (see the module docstring).

    Parameters
    ----------
    mean : float
        Mean level ``mu``, pu of the source's rating; also the value at t = 0.
    sigma : float
        Stationary standard deviation, pu of the rating (>= 0; 0 gives a constant).
    tau : float
        Correlation time, s (> 0).
    step : float
        Sampling grid, s (> 0; a multiple of the simulation step keeps it exact).
    seed : int
        Seed of ``numpy.random.default_rng``.
    low, high : float
        The samples are clipped to [low, high] (default [0, 1]).
    """

    mean: float = 0.6
    sigma: float = 0.1
    tau: float = 5.0
    step: float = 0.1
    seed: int = 0
    low: float = 0.0
    high: float = 1.0

    def __post_init__(self):
        for f in ("mean", "low", "high"):
            object.__setattr__(self, f, check_number(getattr(self, f), f))
        object.__setattr__(self, "sigma", check_number(self.sigma, "sigma", nonneg=True))
        object.__setattr__(self, "tau", check_number(self.tau, "tau", positive=True))
        object.__setattr__(self, "step", check_number(self.step, "step", positive=True))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ConfigError(f"expected an integer >= 0, got {self.seed!r}", field="seed")
        object.__setattr__(self, "seed", int(self.seed))
        if not self.low <= self.mean <= self.high:
            raise ConfigError(f"mean {self.mean:g} must lie within [low, high] = [{self.low:g}, "
                              f"{self.high:g}]", field="mean")

    @property
    def label(self) -> str:
        return (f"OU mean {self.mean:g}, sigma {self.sigma:g}, tau {self.tau:g} s, "
                f"step {self.step:g} s, seed {self.seed}")

    def sample(self, horizon: float) -> Samples:
        """The series on ``[0, horizon]`` (its grid extends to the first point >= horizon)."""
        n = int(math.ceil(float(horizon) / self.step - 1e-9))
        n = max(n, 1)
        z = ou_samples(np.random.default_rng(self.seed), n, self.sigma, self.tau, self.step)
        a = np.clip(self.mean + z, self.low, self.high)
        # whole multiples of the step, rounded so that 3 * 0.1 is 0.3 (a grid point)
        t = np.round(np.arange(n + 1) * self.step, 12)
        return Samples(t, a)


@dataclass(frozen=True)
class TableSeries:
    """Samples of the available power (pu of the rating), interpolated linearly.

    ``times`` (s, >= 0, strictly increasing) and ``values`` (finite); held before the
    first and after the last sample.
    """

    times: tuple
    values: tuple
    label: str = "table"

    def __post_init__(self):
        t = tuple(float(v) for v in self.times)
        v = tuple(float(x) for x in self.values)
        if len(t) != len(v) or not t:
            raise ConfigError(f"a series needs as many times as values (at least one), got {len(t)} "
                              f"and {len(v)}", field="series")
        if not all(math.isfinite(x) for x in t + v):
            raise ConfigError("series times and values must be finite", field="series")
        if t[0] < 0 or any(b <= a for a, b in zip(t, t[1:])):
            raise ConfigError("series times must be >= 0 and strictly increasing", field="series")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "values", v)

    def sample(self, horizon: float) -> Samples:
        return Samples(np.array(self.times), np.array(self.values))


def series_csv(path: str | Path) -> TableSeries:
    """Read a series from CSV: a header row, then ``time, value`` rows (s, pu of the rating)."""
    p = Path(path)
    try:
        with p.open(newline="") as fh:
            rd = csv.reader(fh)
            # (the file's line number, the row): blank rows are skipped, but a message names
            # the line a user sees in an editor
            rows = [(rd.line_num, r) for r in rd if r and any(c.strip() for c in r)]
    except OSError as e:
        raise LoadError(f"{p}: cannot read the series CSV ({e.strerror})") from None
    if len(rows) < 2:
        raise LoadError(f"{p}: a series CSV needs a header row and at least one data row")
    t, v = [], []
    for k, r in rows[1:]:
        if len(r) != 2:
            raise LoadError(f"{p}: line {k} has {len(r)} columns, expected 2 (time, value)")
        try:
            a, b = float(r[0]), float(r[1])
        except ValueError:
            raise LoadError(f"{p}: line {k}: not a number in {r!r}") from None
        t.append(a)
        v.append(b)
    try:
        return TableSeries(tuple(t), tuple(v), label=f"CSV {p.name}")
    except ConfigError as e:
        raise LoadError(f"{p}: {e.detail}") from None


def with_sources(load: LoadScenario, series: Sequence[Samples], label: str | None = None) -> LoadScenario:
    """The area loads and the sources' ``w`` as one piecewise-linear scenario.

    Columns: the load's areas, then one per series (in order).  The breakpoints are the
    union of the load's and every series'; on each segment every column is the same
    linear function as before (values at the segment starts and the slopes), so the
    kernels see exactly the loads and series they were given.  Before the load's first
    segment the load is 0 (as :class:`LoadScenario` defines it).
    """
    if not series:
        return load
    times = np.unique(np.concatenate([load.times] + [np.asarray(s.times, dtype=float) for s in series]))
    n_a = load.n_areas
    cols = n_a + len(series)
    V = np.zeros((times.size, cols))
    M = np.zeros((times.size, cols))
    seg = np.searchsorted(load.times, times, side="right") - 1
    ok = seg >= 0
    sk = seg[ok]
    V[ok, :n_a] = load.values[sk] + load.slopes[sk] * (times[ok] - load.times[sk])[:, None]
    M[ok, :n_a] = load.slopes[sk]
    for j, s in enumerate(series):
        st = np.asarray(s.times, dtype=float)
        sv = np.asarray(s.values, dtype=float)
        V[:, n_a + j] = np.interp(times, st, sv)
        if st.size > 1:
            slope = np.diff(sv) / np.diff(st)
            k = np.searchsorted(st, times, side="right") - 1   # the sample interval of each time
            inside = (k >= 0) & (k < st.size - 1)
            M[inside, n_a + j] = slope[k[inside]]
    return LoadScenario(times, V, M, label or load.label)
