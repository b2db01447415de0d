"""Simulation API: a whole population in one call, or full trajectories of a few.

Both functions run kernels generated from one set of equations (:mod:`agclab.kernel`):
classical fixed-step RK4 (default dt = 0.01 s over T = 50 s) of the closed loop, with
the objectives integrated as extra quadrature states by the same stages.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from .kernel import BLOCK, SUB_BLOCK, Status, get_kernels
from .compiled import CompiledSystem
from ._resources import usable_cores
from .errors import ParameterError
from .loads import LoadScenario
from .objectives import N_OBJECTIVES, Objective
from .units import Units, signal_units

__all__ = [
    "DF_LIMIT",
    "Status",
    "PopulationResult",
    "TrajectoryResult",
    "simulate_population",
    "simulate_trajectories",
    "record_trajectories",
    "DIVERGENCE_BOUND",
    "MAX_STEPS",
    "check_time",
    "check_agc_period",
    "trajectory_bytes",
    "require_trajectory_memory",
]

#: A state whose 1-norm (sum of |x_i|: pu deviations, Hz, integrals) passes this has diverged.
DIVERGENCE_BOUND = 1.0e4
#: So has a loop whose frequency deviation passes this many Hz in any area: 10 % of a
#: 50 Hz system, 20 times the largest deviation of the paper's scenarios, and far beyond
#: under-frequency load shedding; a growing oscillation is caught here long before the
#: state bound (the paper's I gains without IPFC reach 60 Hz in 50 s, never 1e4).
DF_LIMIT = 5.0


#: Most integration steps (horizon / dt x substeps) one simulation may take: 1e8 is
#: 11.6 days of simulated time at dt = 0.01 s, and some minutes of computing per block of
#: candidates; a request beyond it (a horizon of 1e9 s, a dt of 1e-9 s) is refused before
#: anything is allocated.  Raise it here for a deliberate very long run.
MAX_STEPS = 10**8

#: Kernel record stride (``stride`` x ``substeps``) from which :func:`record_trajectories`
#: runs ``sim_rec_sparse`` (the batched kernel's stages on every step, the signals on
#: recorded steps only) instead of ``sim_rec`` (the signals stored at every stage of
#: every step) when called with ``sparse=True``; the two agree to rounding, not to the bit
#: (tests/test_sparse_recording.py).
SPARSE_MIN_STRIDE = 2


def _number(v, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ParameterError(f"{what} must be a positive number of seconds, got {v!r}")
    return float(v)


def _check_time(horizon: float, dt: float, substeps: int = 1, extra_steps: int = 0) -> int:
    dt = _number(dt, "dt")
    horizon = _number(horizon, "horizon")
    if not (np.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt must be a positive number of seconds, got {dt!r}")
    if not (np.isfinite(horizon) and horizon > 0):
        raise ParameterError(f"horizon must be a positive number of seconds, got {horizon!r}")
    steps = horizon / dt
    if not steps * max(1, substeps) <= MAX_STEPS + extra_steps:
        from .errors import ResourceError

        raise ResourceError(
            f"horizon {horizon:g} s at dt = {dt:g} s" + (f" with {substeps} substeps" if substeps > 1 else "")
            + f" is {steps * max(1, substeps):.3g} integration steps per simulation; agclab takes at most "
            f"{MAX_STEPS:.0e} (agclab.simulate.MAX_STEPS); use a larger --dt or a shorter --horizon")
    n = int(round(steps))
    if n < 1 or abs(n * dt - horizon) > 1e-9 * max(1.0, horizon):
        raise ParameterError(f"horizon {horizon!r} s must be a whole number of steps dt = {dt!r} s")
    return n


def check_time(horizon: float, dt: float, substeps: int = 1) -> int:
    """Validate a horizon, step and substeps before any work; return the steps of ``dt``.

    Raises
    ------
    ParameterError
        ``dt`` or ``horizon`` not a positive finite number, the horizon not a whole number
        of steps, or ``substeps`` not a positive integer.
    ResourceError
        More than :data:`MAX_STEPS` integration steps.
    """
    return _steps(horizon, dt, substeps)[0]


def check_agc_period(agc_period: float, dt: float, substeps: int = 1) -> int:
    """Validate a sampled AGC cycle against the step; return it in integration steps.

    ``agc_period`` T_s (s) must be 0 (continuous AGC; returns 0) or a whole multiple of
    ``dt`` (the sampling instants t_k = k T_s then lie on the integration grid).

    Raises
    ------
    ParameterError
        T_s negative, not finite, or not a whole multiple of ``dt``.
    """
    ts = _number(agc_period, "agc_period") if agc_period != 0 else 0.0
    if not (np.isfinite(ts) and ts >= 0):
        raise ParameterError(f"agc_period must be a finite number of seconds >= 0 (0: continuous AGC), "
                             f"got {agc_period!r}")
    if ts == 0:
        return 0
    dt = _number(dt, "dt")
    m = int(round(ts / dt))
    if m < 1 or abs(m * dt - ts) > 1e-9 * max(1.0, ts):
        lo, hi = max(1, int(ts / dt)) * dt, (int(ts / dt) + 1) * dt
        raise ParameterError(f"agc_period {ts:g} s is not a whole multiple of the step dt = {dt:g} s; use a "
                             f"multiple such as {lo:.10g} or {hi:.10g} s, or a dt that divides it")
    return m * max(1, int(substeps))


def _agc_tail(cs: CompiledSystem, dt: float, substeps: int) -> tuple:
    """The sampled kernels' last argument (the AGC cycle in integration steps), or ()."""
    ts = float(getattr(cs.system, "agc_period", 0.0) or 0.0)
    return (check_agc_period(ts, dt, substeps),) if ts > 0 else ()


_NO_REC = np.zeros((1, 1, 1))

#: Called with one line just before a kernel is compiled for the first time on this
#: machine (numba has it neither in this process nor in its disk cache), so that a user
#: who waits knows why; the command line sets it to print on a terminal's stderr.  None
#: (the default): a library says nothing.
compile_notice: Callable[[str], None] | None = None


def structure_label(cs: CompiledSystem) -> str:
    """The system structure a kernel is generated for: ``seed-paper: fopid + ipfc1, ipfc2, ipfc3``."""
    ctrl = "/".join(dict.fromkeys(c.name for c in cs.controllers))
    parts = [ctrl]
    for what in ([cs.system.facts[d].name for d in cs.devices], [cs.system.storage[i].name for i in cs.storage],
                 [cs.system.sources[i].name for i in cs.sources]):
        if what:
            parts.append(", ".join(what))
    return f"{cs.system.name}: {' + '.join(parts)}"


def _announce_compile(cs: CompiledSystem, kernel) -> None:
    """Call :data:`compile_notice` if ``kernel`` (a numba dispatcher) is about to compile."""
    if compile_notice is None:
        return
    try:
        if kernel.signatures:                     # compiled (or loaded) in this process
            return
        if os.path.exists(kernel._cache._cache_file._index_path):   # on disk: a load, not a compile
            return
    except AttributeError:  # a numba without these internals: say nothing rather than guess
        return
    compile_notice(f"compiling kernels for {structure_label(cs)} (first use; cached afterwards)")


def default_threads() -> int:
    """Cores this process may run on (:func:`agclab._resources.usable_cores`)."""
    return usable_cores()


def _chunks(P: int, threads: int | None) -> list[tuple[int, int]]:
    """Split P candidates into at most ``threads`` ranges of whole sub-blocks.

    The kernels run a part-full block on only the 8-lane sub-blocks that hold
    candidates, so ranges of whole sub-blocks balance the threads more finely than
    ranges of whole blocks (50 candidates: 32 + 18 lanes = 4 + 3 sub-blocks).
    """
    n = default_threads() if threads is None else max(1, int(threads))
    U = SUB_BLOCK
    n_units = (P + U - 1) // U
    n = min(n, n_units)
    edges = [round(i * n_units / n) * U for i in range(n + 1)]
    edges[-1] = P
    return [(edges[i], min(edges[i + 1], P)) for i in range(n) if edges[i] < P]


def _chunks_sizes(sizes: list[int]) -> list[tuple[int, int]]:
    edges = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    return [(int(edges[i]), int(edges[i + 1])) for i in range(len(sizes)) if sizes[i] > 0]


_POOL: tuple[int, ThreadPoolExecutor] | None = None


def thread_pool(n: int) -> ThreadPoolExecutor:
    """A thread pool of at least ``n`` threads, kept for the process (a DE run calls the
    simulator 101 times; starting threads each time cost more than some generations)."""
    global _POOL
    if _POOL is None or _POOL[0] < n:
        _POOL = (n, ThreadPoolExecutor(n, thread_name_prefix="agclab-sim"))
    return _POOL[1]


def _steps(horizon: float, dt: float, substeps: int, extra_steps: int = 0) -> tuple[int, float, int]:
    """(steps of dt, integration step h = dt/substeps, substeps), validated."""
    if not (isinstance(substeps, (int, np.integer)) and not isinstance(substeps, bool) and substeps >= 1):
        raise ParameterError(f"substeps must be a positive integer, got {substeps!r}")
    n = _check_time(horizon, dt, int(substeps), extra_steps)
    return n, float(dt) / int(substeps), int(substeps)


def _check_load(cs: CompiledSystem, load: LoadScenario) -> None:
    if load.n_areas != cs.n_areas:
        raise ParameterError(f"the load has {load.n_areas} areas, the system {cs.n_areas}")


def trajectory_bytes(cs: CompiledSystem, P: int, n_steps: int, stride: int = 1) -> int:
    """Memory of :func:`simulate_trajectories` for ``P`` candidates: the record array
    ``(n_steps // stride + 1) x n_signals x P`` doubles, padded to whole blocks of
    :data:`~agclab.kernel.BLOCK` lanes while the kernel runs, plus the coefficients."""
    n_rec = n_steps // max(1, stride) + 1
    lanes = ((max(P, 1) + BLOCK - 1) // BLOCK) * BLOCK
    return 8 * (n_rec * cs.n_signals * (lanes + P) + cs.n_coef * P)


def require_trajectory_memory(cs: CompiledSystem, P: int, n_steps: int, stride: int = 1) -> None:
    """Refuse (:class:`~agclab.errors.ResourceError`) trajectories the machine cannot hold."""
    from ._resources import require_memory

    n_rec = n_steps // max(1, stride) + 1
    require_memory(trajectory_bytes(cs, P, n_steps, stride),
                   f"recording {n_rec:,} time points x {cs.n_signals} signals x {P:,} candidate(s)",
                   "record every k-th step (--stride K, or stride=K), shorten the horizon, or simulate "
                   "fewer candidates at a time")


def _require_population(cs: CompiledSystem, P: int) -> None:
    """Refuse a population whose coefficient matrix (n_coef x P doubles, and its copies
    per thread) the machine cannot hold."""
    from ._resources import require_memory

    require_memory(8.0 * P * (2 * cs.n_coef + N_OBJECTIVES + 1),
                   f"a population of {P:,} candidates ({cs.n_coef} coefficients each)",
                   "simulate it in batches (fewer candidates per call: a smaller --pop, --samples or "
                   "population)")


@dataclass(frozen=True)
class PopulationResult:
    """Objectives and stability of a population.

    Attributes
    ----------
    objectives : ndarray (P, 7)
        ITAE, IAE, ITSE, ISE, ITAE_FT, EFFORT, MAX_DF (:class:`~agclab.objectives.Objective`
        order); +inf where the candidate diverged.  For a pruned
        candidate (status 2) the values are lower bounds, above its threshold.
    status : ndarray (P,) int8
        :class:`Status` codes.
    """

    objectives: np.ndarray
    status: np.ndarray

    @property
    def stable(self) -> np.ndarray:
        """(P,) bool: did not diverge."""
        return self.status != Status.DIVERGED

    @property
    def complete(self) -> np.ndarray:
        """(P,) bool: ran the whole horizon (neither diverged nor pruned)."""
        return self.status == Status.OK

    def objective(self, which: Objective = Objective.ITAE) -> np.ndarray:
        """(P,) values of one objective."""
        return self.objectives[:, which.index]


def simulate_population(cs: CompiledSystem, X, load: LoadScenario, horizon: float = 50.0,
                        dt: float = 0.01, thresholds=None, objective: Objective = Objective.ITAE,
                        plant: Mapping[str, float | np.ndarray] | None = None,
                        coef: np.ndarray | None = None, bound: float = DIVERGENCE_BOUND,
                        df_limit: float = DF_LIMIT, check_every: int = 50,
                        threads: int | None = None, substeps: int = 1,
                        only: bool = False) -> PopulationResult:
    """Simulate a population and return its objectives, without storing trajectories.

    Parameters
    ----------
    cs : CompiledSystem
    X : array (P, D)
        Decision vectors (see ``cs.layout``).
    load : LoadScenario
    horizon, dt : float
        Simulated time T and step, s (T must be a whole number of steps).
    thresholds : array (P,), optional
        Stop a candidate once ``objective`` exceeds its threshold (a DE trial whose
        running ITAE passes its parent's has lost: the objectives only grow with time).
    objective : Objective
        Which objective the thresholds refer to.
    plant : mapping, optional
        Per-candidate plant parameters (see :meth:`CompiledSystem.coefficients`).
    coef : array (n_coef, P), optional
        Precomputed coefficients (skips ``X``/``plant``).
    bound : float
        Divergence bound on the 1-norm of the state.
    df_limit : float
        A frequency deviation beyond this many Hz in any area also counts as divergence
        (use ``np.inf`` to rely on ``bound`` alone).
    threads : int, optional
        Threads to spread the blocks over (default: every core this process may use).
    substeps : int
        RK4 steps per ``dt`` (default 1).  The controller's kinks (|ACE|, saturation, the
        FLC's piecewise-linear sets) make RK4's error fall with h^2 rather than h^4 on a
        fuzzy loop; ``substeps = 4`` brings FPID signals to about 1e-6 of the exact
        solution at four times the cost (see tests/test_reference_solve_ivp.py).
    only : bool
        Integrate ``objective`` alone (the tuning path, a few per cent faster); the
        other columns of the result are NaN.  The value of ``objective`` is bit-identical
        either way.

    Returns
    -------
    PopulationResult
    """
    n_steps, h, k = _steps(horizon, dt, substeps)
    if coef is None:
        _require_population(cs, int(np.shape(X)[0]) if np.ndim(X) == 2 else 1)
        coef = cs.coefficients(X, plant)
    P = coef.shape[1]
    if thresholds is None:
        thr = np.full(P, np.inf)
    else:
        # a writable copy: a read-only array would be a second numba specialisation
        thr = np.array(np.broadcast_to(np.asarray(thresholds, dtype=float), (P,)), dtype=float)
    if P == 0:
        return PopulationResult(np.zeros((0, N_OBJECTIVES)), np.zeros(0, dtype=np.int8))
    _check_load(cs, load)
    mod = get_kernels(cs, h)
    coef = np.ascontiguousarray(coef, dtype=float)
    dist = cs.disturbance(load, horizon)  # the loads, then each renewable source's series
    args = (dist.times, dist.values, dist.slopes, h, n_steps * k)
    tail = (objective.index, float(bound), float(df_limit), max(1, int(check_every)) * k)
    kernel = getattr(mod, f"sim_o{objective.index}") if only else mod.sim
    _announce_compile(cs, kernel)
    agc = _agc_tail(cs, dt, k)

    def run(lo: int, hi: int):
        c = np.ascontiguousarray(coef[:, lo:hi])
        Jc = np.empty((hi - lo, N_OBJECTIVES))
        sc = np.empty(hi - lo, dtype=np.int8)
        kernel(c, *args, np.ascontiguousarray(thr[lo:hi]), *tail, 0, _NO_REC, Jc, sc, *agc)
        if only:
            keep = Jc[:, objective.index].copy()
            Jc[:] = np.nan
            Jc[:, objective.index] = keep
        return Jc, sc

    chunks = _chunks(P, threads)
    if len(chunks) == 1:
        J, st = run(*chunks[0])
        return PopulationResult(J, st)
    # The kernel releases the GIL: one thread per core.  With thresholds, the candidates
    # most likely to run the whole horizon are those with the highest thresholds (a DE
    # trial against a poor parent); dealing them out in that order splits the long
    # runners evenly over the threads, which is what bounds a generation's wall time.
    # Lanes never interact, so the order changes no number.
    if thresholds is not None:
        order = np.argsort(-thr, kind="stable")
        n = len(chunks)
        order = np.concatenate([order[i::n] for i in range(n)])
        coef, thr = coef[:, order], thr[order]
        chunks = _chunks_sizes([len(range(i, P, n)) for i in range(n)])
    else:
        order = None
    futures = [thread_pool(len(chunks) - 1).submit(run, *c) for c in chunks[1:]]
    parts = [run(*chunks[0])] + [f.result() for f in futures]  # this thread runs one part
    J = np.concatenate([p_[0] for p_ in parts])
    st = np.concatenate([p_[1] for p_ in parts])
    if order is not None:
        Ju, su = np.empty_like(J), np.empty_like(st)
        Ju[order], su[order] = J, st
        J, st = Ju, su
    return PopulationResult(J, st)


@dataclass(frozen=True)
class TrajectoryResult:
    """Recorded signals of a few candidates.

    Attributes
    ----------
    t : ndarray (N,)
        Time, s.
    data : ndarray (N, n_signals, P)
        Signals (NaN after a candidate diverged).
    signal_names : tuple of str
        ``df1..`` (Hz), line flows ``P12..`` (pu, with FACTS outputs), ``Ptie1..``,
        ``ace1..``, ``dace1..``, ``u1..`` (applied AGC signal), ``Pm1.1..`` (unit
        mechanical power), ``Pt1.1..`` (each unit's rate-limited quantity: thermal
        turbine output, hydro gate, gas output), FACTS outputs by device name, ``uc1..``
        (controller output before any communication delay), then the power each storage
        device and renewable source injects into its area, by its name (pu, injection
        positive).  Power signals are in pu of a rating, ``meta["signal_units"]`` says
        which (:mod:`agclab.units`); :meth:`to_csv`, :meth:`to_dataframe` and
        :meth:`plot` convert them to MW with ``units="mw"``.
    objectives : ndarray (P, 7)
    status : ndarray (P,) int8
    params : ndarray (P, D)
    param_names : tuple of str
    load : LoadScenario
    """

    t: np.ndarray
    data: np.ndarray
    signal_names: tuple[str, ...]
    objectives: np.ndarray
    status: np.ndarray
    params: np.ndarray
    param_names: tuple[str, ...]
    load: LoadScenario
    meta: dict = field(default_factory=dict)

    @property
    def stable(self) -> np.ndarray:
        return self.status != Status.DIVERGED

    def __getitem__(self, name: str) -> np.ndarray:
        """Signal ``name`` as (N, P)."""
        try:
            return self.data[:, self.signal_names.index(name), :]
        except ValueError:
            raise KeyError(f"unknown signal {name!r}; have {', '.join(self.signal_names)}") from None

    def signal(self, name: str, candidate: int = 0) -> np.ndarray:
        """Signal ``name`` of one candidate, (N,)."""
        return self[name][:, candidate]

    def load_signal(self) -> np.ndarray:
        """The load disturbance at the recorded times, (N, n_areas)."""
        return self.load(self.t)

    def _units_table(self) -> dict:
        su = self.meta.get("signal_units")
        if su is None:
            raise ParameterError("this TrajectoryResult carries no signal units (meta['signal_units']); "
                                 "make it with agclab.simulate_trajectories")
        return su

    def unit_labels(self, units: Units | str = Units.PU) -> dict[str, str]:
        """The unit of each column of :meth:`to_csv`: ``{"t": "s", "df1": "Hz", "P12": "pu", ...}``.

        Parameters
        ----------
        units : Units or {"pu", "mw"}
            Per unit of each signal's rating (default) or MW (see :mod:`agclab.units`).
        """
        u = Units.parse(units)
        return {"t": "s", **{n: s.label(u) for n, s in self._units_table().items()}}

    def scale(self, units: Units | str = Units.PU) -> np.ndarray:
        """(n_signals,) factors from the recorded values (pu, Hz) to ``units``: each
        signal's rating in MW for a power in ``"mw"``, 1 for a frequency or in ``"pu"``."""
        u = Units.parse(units)
        su = self._units_table()
        return np.array([su[n].scale(u) for n in self.signal_names])

    def _table(self, candidate: int, units) -> tuple[list[str], list[str], np.ndarray]:
        """(names, unit labels, values (N, 1 + n_signals + n_areas)): time, the signals of
        one candidate and the loads, in ``units``."""
        P = self.data.shape[2]
        if isinstance(candidate, bool) or not isinstance(candidate, (int, np.integer)) or not 0 <= candidate < P:
            raise ParameterError(f"candidate {candidate!r}: this result holds candidates 0..{P - 1}; "
                                 "give one of those")
        u = Units.parse(units)
        su = self._units_table()
        n_a = self.load.n_areas
        pl_names = [f"PL{i + 1}" for i in range(n_a)]
        names = ["t", *self.signal_names, *pl_names]
        labels = ["s"] + [su[n].label(u) for n in names[1:]]
        pl = self.load_signal() * np.array([su[n].scale(u) for n in pl_names])
        values = np.column_stack([self.t, self.data[:, :, candidate] * self.scale(u), pl])
        return names, labels, values

    def to_csv(self, path, candidate: int = 0, units: Units | str = Units.PU):
        """Write one candidate's trajectories as CSV (what ``agclab simulate --out`` writes).

        The header names each column with its unit, ``t [s]``, ``df1 [Hz]``, ``P12 [pu]``
        (``[MW]`` with ``units="mw"``), ..., then the loads ``PL1 [pu]``..; one row per
        recorded time.  The file is written atomically.

        Parameters
        ----------
        path : path
        candidate : int
            Which candidate (column of ``data``), default the first.
        units : Units or {"pu", "mw"}
            Per unit of each signal's rating (default) or MW from each area's rating
            (frequencies stay in Hz; see :mod:`agclab.units` for each signal's base).

        Returns
        -------
        pathlib.Path

        Raises
        ------
        ParameterError
            ``candidate`` out of range.
        OptionError
            ``units`` not one of "pu", "mw".
        OutputError
            The file cannot be written.
        """
        import csv

        from ._io import atomic_file

        names, labels, values = self._table(candidate, units)
        with atomic_file(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([f"{n} [{u}]" for n, u in zip(names, labels)])
            for row in values:
                w.writerow([f"{row[0]:.6g}"] + [f"{v:.10g}" for v in row[1:]])
        return Path(path)

    def to_dataframe(self, candidate: int = 0, units: Units | str = Units.PU):
        """One candidate's trajectories as a :class:`pandas.DataFrame` (pandas is optional).

        Columns as in :meth:`to_csv` (``df1 [Hz]``, ``P12 [pu]`` or ``[MW]``, ...,
        ``PL1 [..]``), indexed by the time ``t [s]``; the unit of each column is also in
        ``df.attrs["units"]`` (``{"df1": "Hz", ...}``).

        Parameters
        ----------
        candidate : int
        units : Units or {"pu", "mw"}

        Raises
        ------
        ImportError
            pandas is not installed (``pip install pandas``).
        """
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("TrajectoryResult.to_dataframe needs pandas, an optional dependency of agclab: "
                              "pip install pandas (or use to_csv, which does not)") from e
        names, labels, values = self._table(candidate, units)
        cols = [f"{n} [{u}]" for n, u in zip(names[1:], labels[1:])]
        df = pd.DataFrame(values[:, 1:], columns=cols, index=pd.Index(values[:, 0], name="t [s]"))
        df.attrs["units"] = dict(zip(names, labels))
        return df

    def plot(self, candidates: Sequence[int] | None = None, *, labels: Sequence[str] | None = None,
             colors: Sequence[str] | None = None, groups: Sequence[str] = ("df", "tie", "ace"),
             title: str | None = None, show_load: bool = False, path: str | Path | None = None,
             units: Units | str = Units.PU):
        """Plot the responses: :func:`agclab.plotting.response_plot` of this result.

        Parameters
        ----------
        candidates, labels, colors, groups, title, show_load, path, units
            As :func:`agclab.plotting.response_plot`, which documents them: the candidates
            (columns) to draw, a legend label and colour for each, the panels top to bottom
            (``"df"``, ``"tie"``, ``"ace"``, ``"u"``, ``"ptie"``, ``"load"``, ``"storage"``,
            ``"sources"``), the title, a load panel, where to save, and pu or MW.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from .plotting import response_plot

        return response_plot(self, candidates, labels=labels, colors=colors, groups=groups, title=title,
                             show_load=show_load, path=path, units=units)


def simulate_trajectories(cs: CompiledSystem, X, load: LoadScenario, horizon: float = 50.0,
                          dt: float = 0.01, stride: int = 1,
                          plant: Mapping[str, float | np.ndarray] | None = None,
                          bound: float = DIVERGENCE_BOUND, df_limit: float = DF_LIMIT,
                          substeps: int = 1, disturbance: LoadScenario | None = None) -> TrajectoryResult:
    """Simulate a few candidates and record all their signals.

    Parameters
    ----------
    stride : int
        Record every ``stride``-th step (the integration step stays ``dt``).
    bound, df_limit : float
        Divergence criteria, as in :func:`simulate_population`.
    substeps : int
        RK4 steps per ``dt``, as in :func:`simulate_population` (signals are still
        recorded on the ``dt`` grid).
    disturbance : LoadScenario, optional
        The whole scenario the kernels read -- the area loads, then the driving series of
        the renewable sources in the loop (``cs.n_load_columns`` columns) -- instead of
        ``cs.disturbance(load, horizon)``; ``load`` is still the result's ``load``.  (The
        verdicts' free response, :mod:`agclab.verdict`, holds it constant.)

    Returns
    -------
    TrajectoryResult
    """
    return record_trajectories(cs, X, load, horizon=horizon, dt=dt, stride=stride, plant=plant, bound=bound,
                               df_limit=df_limit, substeps=substeps, disturbance=disturbance)


def record_trajectories(cs: CompiledSystem, X, load: LoadScenario, horizon: float = 50.0,
                        dt: float = 0.01, stride: int = 1,
                        plant: Mapping[str, float | np.ndarray] | None = None,
                        bound: float = DIVERGENCE_BOUND, df_limit: float = DF_LIMIT,
                        substeps: int = 1, disturbance: LoadScenario | None = None,
                        extra_steps: int = 0, sparse: bool = False) -> TrajectoryResult:
    """:func:`simulate_trajectories` itself (the same arguments and result): what agclab's
    own analyses (the verdicts' free response) call, so that wrapping the public function
    (a test cutting horizons, a user's instrumentation) leaves them as they are.
    ``extra_steps``: steps this call may take beyond :data:`MAX_STEPS` (the free response
    added to a horizon the user asked for).  ``sparse``: from a kernel stride (``stride`` x
    ``substeps``) of :data:`SPARSE_MIN_STRIDE`, run ``sim_rec_sparse`` (the batched
    kernel's stages, the signals on recorded steps only: 1.4x faster at the CPS1 path's
    stride 200) instead of ``sim_rec``; the paths that record long runs sparsely call for
    it (the CPS1 scores), and the others keep ``sim_rec``, so that ``agclab simulate``
    (whose verdicts record a strided free response) compiles one record kernel, not two."""
    n_steps, h, k = _steps(horizon, dt, substeps, int(extra_steps))
    agc = _agc_tail(cs, dt, k)
    if not (isinstance(stride, (int, np.integer)) and not isinstance(stride, bool) and stride >= 1):
        raise ParameterError(f"stride must be a positive integer, got {stride!r}")
    P0 = int(np.shape(X)[0]) if np.ndim(X) == 2 else 1
    require_trajectory_memory(cs, P0, n_steps, int(stride))
    X = cs.layout.population(X)
    coef = cs.coefficients(X, plant)
    _check_load(cs, load)
    mod = get_kernels(cs, h)
    P = coef.shape[1]
    n_rec = n_steps // stride + 1
    B = BLOCK
    rec = np.full((n_rec, cs.n_signals, ((P + B - 1) // B) * B), np.nan)  # whole blocks
    J = np.empty((P, N_OBJECTIVES))
    st = np.empty(P, dtype=np.int8)
    if disturbance is None:
        dist = cs.disturbance(load, horizon)
    else:
        dist = disturbance
        if dist.values.shape[1] != cs.n_load_columns:
            raise ParameterError(f"the disturbance has {dist.values.shape[1]} columns; this loop reads "
                                 f"{cs.n_load_columns} (the area loads, then the sources' series)")
    # a sparse strided record runs sim's stages and computes the signals on recorded steps
    # only (sim_rec_sparse; the same numbers as sim_rec to rounding)
    kern = mod.sim_rec_sparse if (sparse and int(stride) * k >= SPARSE_MIN_STRIDE) else mod.sim_rec
    _announce_compile(cs, kern)
    kern(coef, dist.times, dist.values, dist.slopes, h, n_steps * k, np.full(P, np.inf),
                0, float(bound), float(df_limit), 50 * k, int(stride) * k, rec, J, st, *agc)
    # a copy, not a view: the padding lanes (up to 15 of 16 for one candidate) are freed.
    # Rows are steps 0, stride, 2 stride, ... <= n_steps (the kernel records every one)
    rec = np.ascontiguousarray(rec[:, :, :P]) if rec.shape[2] != P else rec
    t = np.arange(rec.shape[0]) * (dt * stride)
    return TrajectoryResult(t=t, data=rec, signal_names=cs.signal_names, objectives=J, status=st,
                            params=X, param_names=cs.layout.names, load=load,
                            meta={"dt": dt, "horizon": horizon, "substeps": k,
                                  "signal_units": signal_units(cs),
                                  "storage": [cs.system.storage[i].name for i in cs.storage],
                                  "sources": [cs.system.sources[i].name for i in cs.sources]})
