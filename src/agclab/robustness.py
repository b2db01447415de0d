"""Robustness of a tuned controller to plant-parameter error.

Two studies of one decision vector ``x`` (controller gains and FACTS parameters):

* **one at a time** (:func:`one_at_a_time`): each parameter (by default every parameter of
  the areas, of every unit kind present and of the lines, :func:`default_parameters`: for
  reheat units ``Tg``, ``Tt``, ``Tr``, ``Kr``, ``Tp``, ``Kp``, ``R``, ``B``, ``T`` of the
  lines, the sensitivity analysis of the AGC literature; hydro and gas units add theirs) is
  changed by -50, -25, +25 and +50 % in every area (or line) at once, the others kept
  nominal;
* **Monte Carlo** (:func:`monte_carlo`): every plant entry (each area's, unit's and line's
  own value) is drawn independently, uniform within +-``spread`` of nominal (default
  25 %), for thousands of plants -- all simulated in **one batched call** of
  :func:`agclab.simulate.simulate_population` with per-candidate plants
  (:meth:`agclab.compiled.CompiledSystem.coefficients`).

Both report every objective and stability; :func:`robustness_study` adds the time-domain
metrics (settling time, undershoot, overshoot of ``df``, ``ACE`` and the line flows; spec
section 6) from recorded trajectories, and the worst case.

Robust tuning uses the same plant sets: :func:`robust_plants` returns the plant mappings
that :class:`agclab.tuning.problem.TuningProblem` takes as ``plants=`` (mean or worst
case over them).
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ._resources import require_memory
from .errors import OptionError, ParameterError
from .objectives import Objective
from .units import Units, signal_units

__all__ = ["PARAMETERS", "CHANGES", "default_parameters", "parameter_groups", "robust_plants", "one_at_a_time",
           "monte_carlo", "RobustnessResult", "robustness_study"]

#: The reheat-thermal system's parameters (unit, area and line), in the order the studies
#: list them; :func:`default_parameters` starts with those a system has.
PARAMETERS = ("Tg", "Tt", "Tr", "Kr", "Tp", "Kp", "R", "B", "T")
#: One-at-a-time relative changes.
CHANGES = (-0.5, -0.25, 0.25, 0.5)
from .objectives import NAMES as _OBJ  # noqa: E402


def default_parameters(cs) -> tuple[str, ...]:
    """The generic names the studies vary by default: every plant parameter of the areas, of
    every unit kind present (reheat, non-reheat, hydro, gas, a user's) and of the lines
    (``T``), those of :data:`PARAMETERS` first in its order, then the others in the order of
    ``cs.plant_defaults``.  Storage devices and renewable sources are not varied by default
    (name them: ``--vary penetration``)."""
    present: list[str] = []
    for n in cs.plant_defaults:
        parts = n.split(".")
        if parts[0].startswith("line") and len(parts) == 2:
            g = "T" if parts[1] == "T" else None
        elif parts[0].startswith("area") and (len(parts) == 2 or (len(parts) == 3 and parts[1].startswith("unit"))):
            g = parts[-1]
        else:
            g = None
        if g is not None and g not in present:
            present.append(g)
    return tuple([p for p in PARAMETERS if p in present] + [p for p in present if p not in PARAMETERS])


def _params(cs, params):
    return default_parameters(cs) if params is None else tuple(params)


def parameter_groups(cs, params: Sequence[str] | None = None) -> dict[str, list[str]]:
    """Plant names (``cs.plant_defaults``) of each generic parameter.

    ``"Tg"`` -> every ``areaI.unitK.Tg``, ``"Kp"`` -> every ``areaI.Kp``, ``"T"`` -> every
    ``lineIJ.T``; a full plant name (``"area1.unit1.Tg"``) is its own group.  Generic names
    that no entry has (``Tr`` in a system without reheat units) give empty groups, which
    the studies skip.
    """
    names = list(cs.plant_defaults)
    out: dict[str, list[str]] = {}
    for p in _params(cs, params):
        if p in cs.plant_defaults:
            out[p] = [p]
            continue
        if "." in p:
            raise ParameterError(f"unknown plant parameter {p!r}; known: {', '.join(sorted(names))}")
        if p == "T":
            grp = [n for n in names if n.startswith("line") and n.endswith(".T")]
        else:
            grp = [n for n in names if n.split(".")[-1] == p and not n.startswith("line")]
        known = {n.split(".")[-1] for n in names}
        if not grp and p not in known | set(PARAMETERS):
            raise ParameterError(f"unknown plant parameter {p!r}; generic names: "
                                 f"{', '.join(sorted(known))}, or full names such as {names[0]}")
        out[p] = grp
    return out


def robust_plants(cs, params: Sequence[str] | None = None, changes: Sequence[float] = (-0.25, 0.25),
                  nominal: bool = True) -> list[dict[str, float]]:
    """Plant mappings of the one-at-a-time set, for ``TuningProblem(plants=...)``.

    Each mapping changes one generic parameter by one relative change everywhere; with
    ``nominal`` the nominal plant (an empty mapping) comes first.
    """
    out: list[dict[str, float]] = [{}] if nominal else []
    for p, grp in parameter_groups(cs, params).items():
        if not grp:
            continue
        for ch in changes:
            _check_change(ch)
            out.append({n: float(cs.plant_defaults[n]) * (1.0 + ch) for n in grp})
    return out


def _check_change(ch: float) -> None:
    if not (isinstance(ch, (int, float)) and math.isfinite(ch) and ch > -1.0):
        raise OptionError(f"a relative change must be a number > -1 (-100 %), got {ch!r}")


def _stack(cs, plants: Sequence[Mapping[str, float]]) -> dict[str, np.ndarray]:
    keys = sorted({k for p in plants for k in p})
    return {k: np.array([float(p.get(k, cs.plant_defaults[k])) for p in plants]) for k in keys}


def _simulate(cs, x, load, plant_arrays, P, horizon, dt, threads=None):
    from .simulate import simulate_population

    X = np.tile(cs.layout.population(x)[0], (P, 1))
    return simulate_population(cs, X, load, horizon=horizon, dt=dt, plant=plant_arrays, threads=threads)


def one_at_a_time(cs, x, load, params: Sequence[str] | None = None, changes: Sequence[float] = CHANGES,
                  horizon: float = 50.0, dt: float = 0.01) -> list[dict[str, Any]]:
    """Objectives of the nominal plant and of every one-at-a-time change (one batched call).

    Returns
    -------
    list of dict
        ``{"param", "change", "plant", "objectives" (5 floats, inf if diverged), "stable",
        "verdict"}`` (:func:`agclab.verdict.loop_verdicts`);
        the first entry is the nominal plant (``param`` None, ``change`` 0).
    """
    cases = [(None, 0.0, {})]
    for p, grp in parameter_groups(cs, params).items():
        for ch in changes:
            _check_change(ch)
            if grp:
                cases.append((p, float(ch), {n: float(cs.plant_defaults[n]) * (1.0 + ch) for n in grp}))
    plant = _stack(cs, [c[2] for c in cases])
    res = _simulate(cs, x, load, plant, len(cases), horizon, dt)
    verdicts = _verdicts(cs, x, load, plant, res.status, horizon, dt)
    return [{"param": p, "change": ch, "plant": pl, "objectives": [float(v) for v in res.objectives[k]],
             "stable": verdicts[k].stable, "verdict": verdicts[k].verdict.value}
            for k, (p, ch, pl) in enumerate(cases)]


def _verdicts(cs, x, load, plant_arrays, status, horizon, dt):
    """The loop verdict of ``x`` on every plant (:func:`agclab.verdict.loop_verdicts`):
    eigenvalues of a linear loop, else the trajectory's envelope."""
    from .verdict import loop_verdicts

    P = int(np.asarray(status).shape[0])
    X = np.tile(cs.layout.population(x)[0], (P, 1))
    return loop_verdicts(cs, X, load, horizon=horizon, dt=dt, plant=plant_arrays or None, status=status)


def monte_carlo(cs, x, load, n: int = 10000, spread: float = 0.25, params: Sequence[str] | None = None,
                seed: int = 0, horizon: float = 50.0, dt: float = 0.01, threads: int | None = None):
    """Objectives of ``n`` random plants in one batched simulation.

    Every plant entry of the chosen parameters is drawn independently, uniform in
    ``nominal * [1 - spread, 1 + spread]``.

    Returns
    -------
    names : list of str
        The varied plant entries.
    values : ndarray (n, len(names))
        The sampled values.
    result : PopulationResult
        Objectives (n, 7) and status (n,).
    """
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise OptionError(f"the number of Monte Carlo samples must be an integer >= 1, got {n!r}")
    if not (isinstance(spread, (int, float)) and 0.0 <= spread < 1.0):
        raise OptionError(f"spread must be a fraction in [0, 1), got {spread!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise OptionError(f"the Monte Carlo seed must be an integer >= 0, got {seed!r}")
    from .simulate import PopulationResult

    names = [m for grp in parameter_groups(cs, params).values() for m in grp]
    n = int(n)
    require_memory(mc_bytes(cs, n, len(names)), f"a Monte Carlo of {n:,} plants",
                   f"draw fewer plants (--samples {max_samples(cs, len(names)):,} at most here)")
    rng = np.random.default_rng(seed)
    nominal = np.array([cs.plant_defaults[m] for m in names], dtype=float)
    values = np.empty((n, len(names)))
    J = np.empty((n, len(_OBJ)))
    status = np.empty(n, dtype=np.int8)
    # in batches: the coefficient matrices (n_coef x batch) stay small whatever n is;
    # successive draws of one Generator are the draws of one big call, so the plants do
    # not depend on the batch size
    for lo in range(0, n, MC_BATCH):
        hi = min(n, lo + MC_BATCH)
        values[lo:hi] = nominal * rng.uniform(1.0 - spread, 1.0 + spread, size=(hi - lo, len(names)))
        plant = {m: values[lo:hi, j] for j, m in enumerate(names)}
        res = _simulate(cs, x, load, plant, hi - lo, horizon, dt, threads)
        J[lo:hi] = res.objectives
        status[lo:hi] = res.status
    return names, values, PopulationResult(J, status)


#: Monte Carlo plants simulated per call (bounded memory: n_coef x MC_BATCH doubles).
MC_BATCH = 1 << 14


def _batch_doubles(cs, k: int) -> int:
    """Doubles a Monte Carlo batch holds per plant while it is simulated: its coefficient
    matrix and the copies made from it (the plant-varied rows, the threads' chunks), about
    ``4 n_coef``; the decision vector's layout; the uniform draws and the scaled values
    (``2 k``); the objectives, status and small arrays (16).  tracemalloc peaks of one
    batch of 16,384 plants, seed-paper: 279 (PID), 306-313 (I + IPFC), 342 (FPID + IPFC)
    against 295, 320 and 367 charged here."""
    return 4 * cs.n_coef + cs.layout.size + 2 * k + 16


def mc_bytes(cs, n: int, k: int) -> float:
    """Memory of a Monte Carlo of ``n`` plants varying ``k`` entries: the kept samples,
    objectives and status (n x (k + 7) doubles + n bytes) and one batch being simulated
    (:func:`_batch_doubles` per plant)."""
    b = min(n, MC_BATCH)
    return 8.0 * n * (k + len(_OBJ)) + n + 8.0 * b * _batch_doubles(cs, k)


def max_samples(cs, k: int) -> int:
    """The most Monte Carlo plants this machine's memory budget holds."""
    from ._resources import memory_budget

    budget = memory_budget()
    if budget is None:
        return 10**9
    per = 8.0 * (k + len(_OBJ)) + 1  # kept per plant
    lane = 8.0 * _batch_doubles(cs, k)  # per plant of the batch being simulated
    if budget >= MC_BATCH * (per + lane):  # at least one whole batch: n = b + (n - b) kept
        return int((budget - 8.0 * MC_BATCH * _batch_doubles(cs, k)) / per)
    return max(0, int(budget / (per + lane)))  # one partial batch


def _metric_chunk(cs, horizon, dt, stride, threads, chunk=256) -> int:
    """Candidates per trajectory call: at most ``chunk``, fewer when a long horizon makes
    one candidate's record large (every thread holds one chunk's trajectories)."""
    from ._resources import memory_budget
    from .simulate import check_time, trajectory_bytes

    n_steps = check_time(horizon, dt)
    one = trajectory_bytes(cs, 16, n_steps, stride) / 16.0  # per candidate, in whole blocks
    budget = memory_budget()
    if budget is None:
        return chunk
    return int(max(1, min(chunk, budget // (2 * max(1, threads) * one))))


def _metrics(cs, x, load, plant_arrays, P, horizon, dt, stride, signals, band, chunk=256):
    """Metrics (P, n_signals) x 3 from trajectories, simulated in chunks on threads."""
    from .metrics import SettlingBand, default_signals, metrics_array
    from .simulate import default_threads, simulate_trajectories

    chunk = _metric_chunk(cs, horizon, dt, stride, default_threads(), chunk)

    band = band or SettlingBand()
    sel = default_signals(cs.signal_names) if signals is None else list(signals)
    for s in sel:
        cs.signal_index(s)
    idx = [cs.signal_names.index(s) for s in sel]
    out = np.full((3, P, len(sel)), np.nan)
    X = cs.layout.population(x)[0]

    def run(lo, hi):
        pl = {k: np.asarray(v)[lo:hi] if np.ndim(v) else v for k, v in plant_arrays.items()}
        tr = simulate_trajectories(cs, np.tile(X, (hi - lo, 1)), load, horizon=horizon, dt=dt,
                                   stride=stride, plant=pl)
        for j in range(hi - lo):
            ts, un, ov = metrics_array(tr.t, tr.data[:, idx, j], band)
            out[0, lo + j], out[1, lo + j], out[2, lo + j] = ts, un, ov

    spans = [(lo, min(P, lo + chunk)) for lo in range(0, P, chunk)]
    ex = ThreadPoolExecutor(max(1, min(default_threads(), len(spans))))
    try:
        list(ex.map(lambda s: run(*s), spans))
    finally:  # interrupted (Ctrl-C, SIGTERM): drop the chunks not started, wait for the running
        ex.shutdown(wait=True, cancel_futures=True)
    return sel, out


def _summary(v: np.ndarray) -> dict[str, Any]:
    fin = v[np.isfinite(v)]
    if fin.size == 0:
        return {"n": int(v.size), "finite": 0}
    q = np.percentile(fin, [5, 50, 95])
    return {"n": int(v.size), "finite": int(fin.size), "mean": float(fin.mean()), "std": float(fin.std()),
            "min": float(fin.min()), "p5": float(q[0]), "median": float(q[1]), "p95": float(q[2]),
            "max": float(fin.max())}


def _jsonable(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


@dataclass
class RobustnessResult:
    """Outcome of :func:`robustness_study`.

    Attributes
    ----------
    objective : Objective
    x : dict name -> value (the decision vector studied)
    oat : list of dict (see :func:`one_at_a_time`), with ``metrics`` when computed
    mc_names : list of str;  mc_values : (n, k);  mc_objectives : (n, 7);  mc_stable : (n,)
    mc_metrics : dict metric -> (n, n_signals) arrays, or None;  metric_signals : list of str
    metric_units : dict signal -> :class:`~agclab.units.SignalUnit` (the recorded values are
        in pu / Hz; :meth:`to_dict` converts under- and overshoots)
    settings : dict
    """

    objective: Objective
    x: dict
    oat: list
    mc_names: list
    mc_values: np.ndarray
    mc_objectives: np.ndarray
    mc_stable: np.ndarray
    mc_metrics: dict | None = None
    metric_signals: list = field(default_factory=list)
    settings: dict = field(default_factory=dict)
    metric_units: dict = field(default_factory=dict)

    @property
    def nominal(self) -> float:
        return self.oat[0]["objectives"][self.objective.index]

    def worst(self) -> dict[str, Any]:
        """The worst plant over both studies (an unstable one first)."""
        j = self.objective.index
        best = {"study": "oat", "value": self.nominal, "plant": {}, "stable": True}
        for c in self.oat[1:]:
            v = c["objectives"][j]
            if not c["stable"] or v > best["value"]:
                best = {"study": "oat", "param": c["param"], "change": c["change"], "value": v,
                        "plant": dict(c["plant"]), "stable": c["stable"]}
                if not c["stable"]:
                    break
        if self.mc_objectives.size and best["stable"]:
            v = np.where(self.mc_stable, self.mc_objectives[:, j], np.inf)
            k = int(np.argmax(v))
            if v[k] > best["value"]:
                best = {"study": "monte_carlo", "sample": k, "value": float(v[k]),
                        "plant": {m: float(self.mc_values[k, i]) for i, m in enumerate(self.mc_names)},
                        "stable": bool(self.mc_stable[k])}
        return best

    def to_dict(self, units: Units | str = Units.PU) -> dict[str, Any]:
        """The JSON document (robustness.json).

        Parameters
        ----------
        units : Units or {"pu", "mw"}
            The units of the metrics' under- and overshoots of power signals: pu of each
            signal's rating (default) or MW (:mod:`agclab.units`); settling times are in s
            and frequencies in Hz either way, and the objectives are never converted.
            The document's ``units`` and ``metric_units`` say which.
        """
        u = Units.parse(units)
        j = self.objective.index
        scale = {s: (self.metric_units[s].scale(u) if s in self.metric_units else 1.0) for s in self.metric_signals}
        if u is Units.MW and any(s not in self.metric_units for s in self.metric_signals):
            raise OptionError("this robustness result carries no signal units (metric_units); make it with "
                              "agclab.robustness_study or report it in pu")

        def conv(metric: str, s: str, v):
            return v * scale[s] if metric in ("undershoot", "overshoot") else v

        mc = {"samples": int(self.mc_objectives.shape[0]),
              "unstable": int((~self.mc_stable).sum()),
              "objectives": {o: _summary(self.mc_objectives[:, i]) for i, o in enumerate(_OBJ)}}
        if self.mc_metrics is not None:
            mc["metrics"] = {m: {s: _summary(conv(m, s, a[:, i])) for i, s in enumerate(self.metric_signals)}
                             for m, a in self.mc_metrics.items()}
            # a settling time is NaN both for a diverged plant and for one that did not
            # settle (agclab.metrics): count the second apart
            ts, un = self.mc_metrics["settling_time"], self.mc_metrics["undershoot"]
            for i, s in enumerate(self.metric_signals):
                mc["metrics"]["settling_time"][s]["not_settled"] = int(
                    (np.isfinite(un[:, i]) & ~np.isfinite(ts[:, i])).sum())
        oat = []
        for c in self.oat:
            d = {"param": c["param"], "change": c["change"], "stable": c["stable"],
                 "objective": _jsonable(c["objectives"][j]),
                 "objectives": {o: _jsonable(v) for o, v in zip(_OBJ, c["objectives"])}}
            if "metrics" in c:
                d["metrics"] = {s: {k: _jsonable(conv(k, s, v)) for k, v in m.items()}
                                for s, m in c["metrics"].items()}
            oat.append(d)
        w = self.worst()
        w = {k: (_jsonable(v) if isinstance(v, float) else v) for k, v in w.items()}
        return {"objective": self.objective.value, "params": self.x, "settings": self.settings,
                "nominal": _jsonable(self.nominal), "one_at_a_time": oat, "monte_carlo": mc, "worst": w,
                "units": u.value,
                "metric_units": {s: self.metric_units[s].label(u) for s in self.metric_signals
                                 if s in self.metric_units}}


def robustness_study(cs, x, load, *, objective: Objective = Objective.ITAE, params: Sequence[str] | None = None,
                     changes: Sequence[float] = CHANGES, samples: int = 10000, spread: float = 0.25,
                     seed: int = 0, horizon: float = 50.0, dt: float = 0.01, metrics: bool = True,
                     metric_samples: int | None = None, stride: int = 10, signals: Sequence[str] | None = None,
                     band=None) -> RobustnessResult:
    """One-at-a-time and Monte Carlo study of decision vector ``x``, with metrics.

    Parameters
    ----------
    samples : int
        Monte Carlo plants (0: none).
    metrics : bool
        Also record trajectories (every ``stride`` steps) for the time-domain metrics of the
        one-at-a-time cases and of the first ``metric_samples`` Monte Carlo plants
        (default: all of them).
    """
    from .simulate import check_time, default_threads, require_trajectory_memory

    xv = cs.layout.population(x)[0]
    params = _params(cs, params)  # None: every parameter of the areas, the units present and the lines
    n_steps = check_time(horizon, dt)
    if not (isinstance(samples, (int, np.integer)) and not isinstance(samples, bool) and samples >= 0):
        raise OptionError(f"the number of Monte Carlo samples must be an integer >= 0, got {samples!r}")
    if not (isinstance(stride, (int, np.integer)) and not isinstance(stride, bool) and stride >= 1):
        raise OptionError(f"stride must be a positive integer, got {stride!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise OptionError(f"the Monte Carlo seed must be an integer >= 0, got {seed!r}")
    # refuse before any simulation what the machine cannot hold
    k = len([m for grp in parameter_groups(cs, params).values() for m in grp])
    if samples:
        require_memory(mc_bytes(cs, int(samples), k), f"a Monte Carlo of {int(samples):,} plants",
                       f"draw fewer plants (--samples {max_samples(cs, k):,} at most here)")
    if metric_samples is not None and not (isinstance(metric_samples, (int, np.integer))
                                           and not isinstance(metric_samples, bool) and metric_samples >= 0):
        raise OptionError(f"metric_samples must be an integer >= 0 (or None: all), got {metric_samples!r}")
    if metrics:
        m = samples if metric_samples is None else min(samples, int(metric_samples))
        n_sig = len(signals) if signals is not None else cs.n_signals
        require_memory(3 * 8.0 * (m + 1) * n_sig, f"the time-domain metrics of {m:,} plants",
                       "compute them for fewer plants (--metric-samples N) or skip them (--no-metrics)")
        # one candidate's trajectories per thread, at least
        require_trajectory_memory(cs, default_threads(), n_steps, stride)
    oat = one_at_a_time(cs, xv, load, params, changes, horizon, dt)
    if samples:
        names, values, res = monte_carlo(cs, xv, load, samples, spread, params, seed, horizon, dt)
        J = res.objectives
        mc_verdicts = _verdicts(cs, xv, load, {m: values[:, j] for j, m in enumerate(names)}, res.status,
                                horizon, dt)
        st = np.array([v.stable for v in mc_verdicts], dtype=bool)
    else:
        names, values, J, st = [], np.zeros((0, 0)), np.zeros((0, len(_OBJ))), np.zeros(0, dtype=bool)
    out = RobustnessResult(objective, cs.layout.as_dict(xv), oat, names, values, J, np.asarray(st),
                           settings={"params": list(params), "varied_entries": k,
                                     "changes": [float(c) for c in changes],
                                     "samples": int(samples), "spread": float(spread), "seed": int(seed),
                                     "horizon": float(horizon), "dt": float(dt), "load": getattr(load, "label", "load")})
    if metrics:
        sel, M = _metrics(cs, xv, load, _stack(cs, [c["plant"] for c in oat]), len(oat), horizon, dt,
                          stride, signals, band)
        for k, c in enumerate(oat):
            c["metrics"] = {s: {"settling_time": float(M[0, k, i]), "undershoot": float(M[1, k, i]),
                                "overshoot": float(M[2, k, i])} for i, s in enumerate(sel)}
        out.metric_signals = sel
        su = signal_units(cs)
        out.metric_units = {s: su[s] for s in sel}
        m = samples if metric_samples is None else min(samples, int(metric_samples))
        if m:
            pl = {nm: values[:m, j] for j, nm in enumerate(names)}
            _, Mm = _metrics(cs, xv, load, pl, m, horizon, dt, stride, sel, band)
            out.mc_metrics = {"settling_time": Mm[0], "undershoot": Mm[1], "overshoot": Mm[2]}
        out.settings["metric_samples"] = int(m)
    return out
