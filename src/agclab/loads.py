"""Load disturbance scenarios (spec section 7).

Every scenario is reduced to one representation the kernels understand: a
piecewise-linear load per area, given by segments that start at ``times[s]`` with
value ``values[s, i]`` and slope ``slopes[s, i]`` (pu/s)::

    PL_i(t) = values[s, i] + slopes[s, i] * (t - times[s]),   times[s] <= t < times[s+1]

Steps and random patterns have zero slopes; a CSV series is interpolated linearly
between its samples (``linear``) or held from each sample to the next (``hold``,
sample-and-hold as SCADA records it), and held after the last one.  Before ``times[0]``
the load is 0.

Inside the fixed-step simulator the segment is chosen by the start of each step, so
the load is exact when its breakpoints lie on the time grid (all built-in scenarios
redraw on whole seconds); a breakpoint between grid points is applied at the next one.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import ClassVar, Sequence

import numpy as np

from .checks import parse_choice, restore_frozen
from .errors import LoadError

__all__ = [
    "LoadKind",
    "LoadScenario",
    "step_load",
    "study_step",
    "random_load",
    "paper_load",
    "load_csv",
    "LoadInterpolation",
    "PAPER_STEP",
    "PAPER_SCENARIOS",
    "ou_samples",
]

#: The paper's default disturbance (its Table 5): steps at t = 0 in areas 1, 2, 3, pu.
PAPER_STEP = (0.1, 0.01, 0.2)


class LoadKind(Enum):
    """Named load scenarios: the paper's, and the seeded regulation hour
    (``REGULATION``: :func:`agclab.regulation.regulation_load`, which needs the system's
    ``[regulation]`` settings, so :func:`paper_load` does not build it)."""

    STEP = "step"
    RANDOM = "random"
    CASE1 = "case1"
    CASE2 = "case2"
    CASE3 = "case3"
    REGULATION = "regulation"

    @classmethod
    def parse(cls, text: str) -> "LoadKind":
        return parse_choice(cls, text, "load scenario")


#: The scenarios :func:`paper_load` builds (spec section 7), in the paper's order;
#: ``LoadKind.REGULATION`` is not one of them.
PAPER_SCENARIOS = (LoadKind.STEP, LoadKind.RANDOM, LoadKind.CASE1, LoadKind.CASE2, LoadKind.CASE3)


class LoadInterpolation(Enum):
    """How :func:`load_csv` fills the time between two samples."""

    LINEAR = "linear"  #: a straight line from one sample to the next
    HOLD = "hold"      #: each sample's value until the next sample (sample-and-hold, SCADA's convention)

    @classmethod
    def parse(cls, text: str) -> "LoadInterpolation":
        return parse_choice(cls, text, "load interpolation")


@dataclass(frozen=True)
class LoadScenario:
    """A piecewise-linear load per area.

    Attributes
    ----------
    times : ndarray (S,)
        Segment start times, s, strictly increasing.
    values : ndarray (S, n_areas)
        Load at each segment start, pu.
    slopes : ndarray (S, n_areas)
        Slope within each segment, pu/s.
    label : str
        Human-readable description.
    """

    times: np.ndarray
    values: np.ndarray
    slopes: np.ndarray
    label: str = "load"

    #: the arrays a scenario keeps read-only (numba reads them; see __setstate__)
    _READ_ONLY: ClassVar[tuple[str, ...]] = ("times", "values", "slopes")

    def __post_init__(self):
        t = np.ascontiguousarray(self.times, dtype=float).reshape(-1)
        v = np.ascontiguousarray(self.values, dtype=float)
        m = np.ascontiguousarray(self.slopes, dtype=float)
        if v.ndim != 2 or v.shape[0] != t.size or m.shape != v.shape:
            raise LoadError(f"load arrays disagree: times {t.shape}, values {v.shape}, slopes {m.shape}")
        if t.size == 0:
            raise LoadError("a load scenario needs at least one segment")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v)) and np.all(np.isfinite(m))):
            raise LoadError("load times and values must be finite")
        if np.any(np.diff(t) <= 0):
            raise LoadError("load segment times must be strictly increasing")
        for name, a in zip(self._READ_ONLY, (t, v, m)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def __setstate__(self, state):
        # read-only again after unpickling (a study pool's or a Dask worker's copy of a
        # problem), as a new scenario's: numba compiles one kernel signature per array flag,
        # and a writable load would compile the whole simulator a second time (4-9 s for
        # FPID + IPFC)
        restore_frozen(self, state, self._READ_ONLY)

    @property
    def n_areas(self) -> int:
        return self.values.shape[1]

    def __call__(self, t) -> np.ndarray:
        """Load at time(s) ``t``: shape (n_areas,) for a scalar, (len(t), n_areas) otherwise.

        Uses right-continuous segments (the value after a jump at a breakpoint).
        """
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        s = np.searchsorted(self.times, ts, side="right") - 1
        out = np.zeros((ts.size, self.n_areas))
        ok = s >= 0
        sk = s[ok]
        out[ok] = self.values[sk] + self.slopes[sk] * (ts[ok] - self.times[sk])[:, None]
        return out[0] if np.ndim(t) == 0 else out

    def breakpoints(self) -> np.ndarray:
        """Segment start times (where the load may jump)."""
        return self.times.copy()


def step_load(amplitudes: Sequence[float], onsets: Sequence[float] | None = None,
              label: str | None = None) -> LoadScenario:
    """Steps per area: area i steps to ``amplitudes[i]`` pu at ``onsets[i]`` s (default 0)."""
    amp = np.asarray(amplitudes, dtype=float).reshape(-1)
    n = amp.size
    on = np.zeros(n) if onsets is None else np.asarray(onsets, dtype=float).reshape(-1)
    if on.size != n:
        raise LoadError(f"step load: {n} amplitudes but {on.size} onset times")
    if not (np.all(np.isfinite(amp)) and np.all(np.isfinite(on))) or np.any(on < 0):
        raise LoadError("step load: amplitudes must be finite and onset times finite and >= 0")
    times = np.unique(np.concatenate([[0.0], on]))
    values = np.array([[amp[i] if on[i] <= t else 0.0 for i in range(n)] for t in times])
    return LoadScenario(times, values, np.zeros_like(values),
                        label or "step " + "/".join(f"{a:g}" for a in amp) + " pu")


def study_step(n_areas: int, own: Sequence[float] | None = None) -> tuple[float, ...]:
    """The step a study means by "the step load", pu per area: its own ``step_load`` (``own``)
    if it has one, the paper's 0.1/0.01/0.2 pu for three areas, else 0.1 pu in area 1."""
    if own is not None:
        return tuple(float(a) for a in own)
    if n_areas == 3:
        return tuple(PAPER_STEP)
    return (0.1,) + (0.0,) * (n_areas - 1)


def ou_samples(rng: np.random.Generator, n: int, sigma: float, tau: float, step: float) -> np.ndarray:
    """``n + 1`` exact samples of a zero-mean Ornstein-Uhlenbeck process, from 0.

    ``z[k+1] = r z[k] + sigma sqrt(1 - r^2) eps_k`` with ``r = exp(-step / tau)`` and
    ``eps_k`` the ``n`` draws of ``rng.standard_normal(n)``: the process's exact transition
    over a grid of ``step`` s (stationary standard deviation ``sigma``, correlation time
    ``tau`` s), what the regulation disturbance and the renewable series sample.
    """
    r = math.exp(-step / tau)
    eps = rng.standard_normal(n)
    out = np.zeros(n + 1)
    c = sigma * math.sqrt(max(0.0, 1.0 - r * r))
    for j in range(n):
        out[j + 1] = r * out[j] + c * eps[j]
    return out


def random_load(n_areas: int, seed: int, low: Sequence[float] | float, high: Sequence[float] | float,
                horizon: float = 50.0, hold: float = 5.0, random_areas: Sequence[int] | None = None,
                base: Sequence[float] | float = 0.0, label: str | None = None) -> LoadScenario:
    """Seeded piecewise-constant random loads.

    Each area in ``random_areas`` (default: all) holds a level drawn uniformly in
    [low_i, high_i] for ``hold`` seconds, then redraws, from t = 0 to ``horizon``;
    the other areas are held at ``base_i``.  Draws come from
    ``numpy.random.default_rng(seed)``, area by area, so a scenario is repeatable.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise LoadError(f"random load: seed must be an integer >= 0, got {seed!r}")
    if not (hold > 0 and np.isfinite(hold)):
        raise LoadError(f"random load: hold must be a positive number of seconds, got {hold!r}")
    if not (horizon > 0 and np.isfinite(horizon)):
        raise LoadError(f"random load: horizon must be positive, got {horizon!r}")
    lo = np.broadcast_to(np.asarray(low, dtype=float), (n_areas,))
    hi = np.broadcast_to(np.asarray(high, dtype=float), (n_areas,))
    bs = np.broadcast_to(np.asarray(base, dtype=float), (n_areas,))
    if np.any(hi < lo):
        raise LoadError("random load: high must be >= low")
    areas = range(n_areas) if random_areas is None else list(random_areas)
    n_seg = int(np.ceil(horizon / hold - 1e-9))
    if n_seg * n_areas > 10**8:  # 2.4 GB of segments: a horizon no simulation can take
        raise LoadError(f"random load: {n_seg:,} levels of {hold:g} s up to {horizon:g} s is too many; "
                        "shorten the horizon or hold each level longer")
    times = np.arange(n_seg) * hold
    values = np.tile(bs, (n_seg, 1)).astype(float)
    rng = np.random.default_rng(seed)
    for i in areas:
        if not 0 <= i < n_areas:
            raise LoadError(f"random load: area index {i} out of range 0..{n_areas - 1}")
        values[:, i] = rng.uniform(lo[i], hi[i], size=n_seg)
    return LoadScenario(times, values, np.zeros_like(values), label or f"random (seed {seed})")


def paper_load(kind: LoadKind, n_areas: int = 3, seed: int = 0, horizon: float = 50.0,
               hold: float = 5.0) -> LoadScenario:
    """The paper's scenarios (spec section 7) for a three-area system.

    ``STEP``: 0.1/0.01/0.2 pu at t = 0.  ``RANDOM``: every area random in [-0.2, 0.2] pu.
    ``CASE1``: area 1 random in [0.1, 0.4] pu, areas 2, 3 at 0.1 pu.  ``CASE2``: area 2 in
    [0.1, 0.6].  ``CASE3``: area 3 in [0.4, 0.9].  ``REGULATION`` is not one of the paper's:
    it needs the system's ``[regulation]`` settings, so it is refused here
    (:func:`agclab.regulation.regulation_load` builds it).
    """
    if kind is LoadKind.REGULATION:
        raise LoadError("the regulation disturbance is not one of the paper's scenarios: build it with "
                        "agclab.regulation.regulation_load(n_areas, seed=..., horizon=..., spec=...)")
    if kind is LoadKind.STEP:
        if n_areas != 3:
            raise LoadError(f"the paper's step load is for 3 areas; this system has {n_areas}")
        return step_load(PAPER_STEP, label="step 0.1/0.01/0.2 pu at t = 0")
    if kind is LoadKind.RANDOM:
        return random_load(n_areas, seed, -0.2, 0.2, horizon, hold,
                           label=f"random [-0.2, 0.2] pu, all areas (seed {seed})")
    if n_areas != 3:
        raise LoadError(f"the paper's {kind.value} is for 3 areas; this system has {n_areas}")
    area, lo, hi = {LoadKind.CASE1: (0, 0.1, 0.4), LoadKind.CASE2: (1, 0.1, 0.6),
                    LoadKind.CASE3: (2, 0.4, 0.9)}[kind]
    return random_load(3, seed, lo, hi, horizon, hold, random_areas=[area], base=0.1,
                       label=f"{kind.value}: area {area + 1} random [{lo}, {hi}] pu, others 0.1 pu (seed {seed})")


def load_csv(path: str | Path, n_areas: int,
             interpolation: LoadInterpolation = LoadInterpolation.LINEAR) -> LoadScenario:
    """Read a load time series from CSV.

    The file has a header row; the first column is time (s, >= 0, increasing), then one
    column per area (pu of the area's rated capacity).  A time may appear twice, for a
    step: the first row is the value the load reaches there, the second the value it
    jumps to.  Before the first sample the load is 0, after the last it is held.

    Parameters
    ----------
    path : path
        The CSV file.
    n_areas : int
        The system's number of areas (one column each).
    interpolation : LoadInterpolation
        ``LINEAR`` (default): a straight line from each sample to the next.  ``HOLD``:
        each sample's value until the next sample (sample-and-hold, the convention of
        SCADA historians).

    Warns
    -----
    AgclabWarning
        When a value exceeds 1 pu in magnitude: loads are pu of the area's capacity, and
        a value above it is most likely MW.
    """
    interpolation = LoadInterpolation(interpolation)
    from array import array

    from ._io import read_bytes_limited
    from ._resources import memory_budget

    p = Path(path)
    # the parsed series takes at most 3 x 8 bytes per number (times, values, slopes) and a
    # number takes at least 2 characters: a file of S bytes needs at most 12 S bytes
    budget = memory_budget()
    limit = (1 << 40) if budget is None else max(1 << 20, budget // 12)
    raw = read_bytes_limited(p, "load CSV", limit, LoadError)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise LoadError(f"{p}: not UTF-8 text; expected a CSV with a header row") from None
    del raw
    flat = array("d")
    n_rows = 0
    header = None
    width = n_areas + 1
    try:
        reader = csv.reader(io.StringIO(text, newline=""))
        for r in reader:
            if not r or not any(c.strip() for c in r):
                continue
            k = reader.line_num
            if header is None:
                header = r
                if len(header) != width:
                    raise LoadError(
                        f"{p}: header has {len(header)} columns; expected time plus one column per area "
                        f"({width} columns)")
                continue
            if len(r) != width:
                raise LoadError(f"{p}: line {k} has {len(r)} columns, expected {width}")
            try:
                vals = [float(c) for c in r]
            except ValueError:
                raise LoadError(f"{p}: line {k}: not a number in {r[:width]!r}") from None
            if not all(np.isfinite(vals)):
                raise LoadError(f"{p}: line {k}: values must be finite")
            flat.extend(vals)
            n_rows += 1
    except csv.Error as e:
        raise LoadError(f"{p}: not a valid CSV ({e})") from None
    if header is None or n_rows == 0:
        raise LoadError(f"{p}: a load CSV needs a header row and at least one data row")
    data = np.frombuffer(flat, dtype=float).reshape(n_rows, width)
    a = np.array(data)  # a copy: the array module's buffer is released
    t, v = a[:, 0], a[:, 1:]
    dt = np.diff(t)
    if t[0] < 0 or np.any(dt < 0) or np.any((dt[1:] == 0) & (dt[:-1] == 0)):
        raise LoadError(f"{p}: times must be >= 0 and increasing; a time may appear twice, for a step "
                        "(the value reached, then the value after the step)")
    _warn_mw(p, header, t, v)
    # a repeated time: the first row ends the previous segment, the second starts the next
    starts = np.ones(t.size, dtype=bool)
    starts[:-1] = dt > 0
    ends = np.ones(t.size, dtype=bool)          # the row a segment runs to (first of its time)
    ends[1:] = dt > 0
    slopes = np.zeros_like(v)
    if interpolation is LoadInterpolation.LINEAR:
        ks, ke = np.flatnonzero(starts), np.flatnonzero(ends)
        # segment j starts at row ks[j] and runs to the first row of the next time, ke[j + 1]
        slopes[ks[:-1]] = (v[ke[1:]] - v[ks[:-1]]) / (t[ke[1:]] - t[ks[:-1]])[:, None]
    t, v, slopes = t[starts], v[starts], slopes[starts]
    if t[0] > 0:  # zero load before the first sample
        t = np.concatenate([[0.0], t])
        v = np.vstack([np.zeros(n_areas), v])
        slopes = np.vstack([np.zeros(n_areas), slopes])
    label = f"CSV {p.name}" + (", sample-and-hold" if interpolation is LoadInterpolation.HOLD else "")
    return LoadScenario(t, v, slopes, label=label)


def _warn_mw(p: Path, header, t: np.ndarray, v: np.ndarray) -> None:
    """One :class:`~agclab.errors.AgclabWarning` naming the columns whose values exceed 1 pu."""
    big = np.flatnonzero(np.max(np.abs(v), axis=0) > 1.0)
    if big.size == 0:
        return
    import warnings

    from .errors import AgclabWarning

    cols = []
    for j in big:
        k = int(np.argmax(np.abs(v[:, j])))
        cols.append(f"{header[j + 1].strip() or f'column {j + 2}'!r} reaches {v[k, j]:g} at t = {t[k]:g} s")
    warnings.warn(AgclabWarning(
        f"{p}: {'; '.join(cols)}: above 1 pu of the area's capacity. Load values are pu of the area's rated "
        "capacity, not MW: divide MW by the area's capacity in MW"), stacklevel=3)
