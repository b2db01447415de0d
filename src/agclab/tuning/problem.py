r"""The tuning problem: what is tuned, within which bounds, against which objective.

A :class:`TuningProblem` turns a compiled system (controllers and FACTS devices,
:func:`agclab.compiled.compile_system`), a load scenario and an objective into the
batched objective the optimisers minimise:

.. math:: J(X) = \operatorname{agg}_{k = 1..K}\; \mathrm{ITAE}_k(\bar x(X)),

where :math:`\bar x` puts the tuned columns of :math:`X` into the full decision vector
(the untuned entries take fixed values: the layout's defaults unless given), and
:math:`k` runs over the plants of a robust study (K = 1, the nominal plant, by
default), aggregated by their mean or their worst case (max).  A whole population
(times K plants) is simulated in one call of :func:`agclab.simulate.simulate_population`;
a diverging candidate is ``+inf``.

Early termination
-----------------
The problem accepts ``thresholds=`` (see :mod:`agclab.tuning.base`).  ITAE, IAE, ITSE
and ISE only grow with time, so each simulation may stop once its running value
passes its threshold.  With K plants the per-plant thresholds keep the contract exact:
for the worst case, plant k stops above :math:`\tau` (then :math:`\max_k J_k > \tau`);
for the mean, above :math:`K \tau` (then :math:`\tfrac1K \sum_k J_k > \tau` because
every :math:`J_k \ge 0`).  A candidate whose true value is at or below :math:`\tau` is
never stopped, so the value the optimiser keeps is exact.

How much time this saves depends on the simulator: it advances candidates in blocks
that stop only when all of their candidates have stopped (see docs/tuning.md for the
measured effect).

Several objectives
------------------
With ``objectives=(Objective.ITAE, Objective.EFFORT)`` (two or more, distinct) the
problem returns an array ``(P, m)``: the columns of those objectives from one
simulation of each candidate (the simulator integrates all seven at once), ``+inf`` in
every column of an unstable candidate, and over a plant set each column aggregated on
its own (mean or worst case).  Early termination does not apply: a threshold bounds one
objective, and a candidate cut short in one would have no exact value in the others.
:mod:`agclab.tuning.pareto` describes the multi-objective studies built on it.
"""

from __future__ import annotations

import enum
import hashlib
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping, Sequence

import numpy as np

from agclab.checks import restore_frozen
from agclab.components import signals
from agclab.errors import ParameterError
from agclab.layout import as_population
from agclab.tuning.base import TuningError

__all__ = ["Aggregate", "TuningProblem", "build_problem"]


class Aggregate(enum.Enum):
    """How a robust problem combines the objective over its plants."""

    MEAN = "mean"
    WORST = "worst"


def _objective_enum():
    from agclab.objectives import Objective

    return Objective


def _objective_types() -> tuple:
    """The objective types a problem takes: the kernel's integrals and the standards' scores."""
    from agclab.tuning.standards import StandardsObjective

    return (_objective_enum(), StandardsObjective)


@dataclass(frozen=True, eq=False)
class TuningProblem:
    """A batched objective over (a subset of) a compiled system's decision vector.

    Parameters
    ----------
    compiled : agclab.compiled.CompiledSystem
        System, controllers and FACTS devices; its ``layout`` is the full decision
        vector (names, default bounds, defaults).
    load : agclab.loads.LoadScenario
        The disturbance.
    objective : agclab.objectives.Objective
        ITAE (default), IAE, ITSE, ISE, ITAE_FT (the frequency-and-tie form), EFFORT or
        MAX_DF.
    objectives : sequence of Objective, optional
        Two or more distinct objectives: the problem is then multi-objective and returns
        ``(P, m)`` (module docstring); ``objective`` is the first of them.
    horizon, dt : float
        Simulated time and step, s (defaults 50 and 0.01).
    tune : sequence of str, optional
        Names of the tuned variables (default: all); kept in decision-vector order.
    bounds : mapping name -> (lower, upper), optional
        Overrides of the layout's default bounds for tuned variables.
    fixed : mapping name -> float, optional
        Values of untuned variables (default: the layout's defaults).
    plants : sequence of mappings, optional
        Plant-parameter overrides (names of ``compiled.plant_defaults``, e.g.
        ``{"area1.unit1.Tg": 0.1}``), one mapping per plant of a robust study; empty
        (default) means the nominal plant only.
    aggregate : Aggregate
        Mean or worst case over the plants.
    early_termination : bool
        Pass the optimiser's thresholds to the simulator (default True).
    threads : int, optional
        Simulator threads per call (default: the simulator's, every core).  Studies set
        it to ``cores // workers`` in each worker process.
    graded : bool
        Single objective: give a diverged candidate the finite value
        ``INFEASIBLE * (1 + g)`` (:data:`agclab.tuning.base.INFEASIBLE`, above every value
        a candidate that did not diverge can have) with ``g`` in [0, 1) growing with how
        unstable it is (:func:`agclab.verdict.infeasibility`) instead of ``+inf``, so a
        rank-based optimiser (CMA-ES, NGOpt, GA) sees a slope out of the unstable region
        instead of a plateau.  Runs set it for the optimisers that ask for it
        (``settings.graded_infeasibility``); the run's results map such values back to
        ``+inf`` (:func:`agclab.tuning.driver.record_steps`), so a penalty is never reported
        as an objective.  Not part of the problem's identity (:meth:`describe`).
    standards : agclab.tuning.standards.StandardsSettings, optional
        With a standards objective (``StandardsObjective.CPS1``, alone or among
        ``objectives``): the interconnection / ε1 it is scored with (default: eastern).
        Such a problem simulates with a strided trajectory record and scores CPS1 in
        Python (:mod:`agclab.tuning.standards`); its value for CPS1 is ``-min_i CPS1_i``.
    requested : tuple of str
        The user's bound and fixed-value requests as given (``--bounds 'area*.KI=0:5'``,
        set by :func:`agclab.tuning.bounds.apply_inputs`); recorded by :meth:`describe`
        (and so in ``study.json``, ``summary.json`` and ``best.json``) when not empty.
    """

    compiled: Any
    load: Any
    objective: Any = None
    horizon: float = 50.0
    dt: float = 0.01
    tune: Sequence[str] | None = None
    bounds: Mapping[str, tuple[float, float]] | None = None
    fixed: Mapping[str, float] | None = None
    plants: Sequence[Mapping[str, float]] = ()
    aggregate: Aggregate = Aggregate.MEAN
    early_termination: bool = True
    threads: int | None = None
    objectives: Sequence[Any] = ()
    graded: bool = False
    requested: tuple[str, ...] = ()
    standards: Any = None
    # derived
    names: tuple[str, ...] = field(init=False)
    lower: np.ndarray = field(init=False)
    upper: np.ndarray = field(init=False)
    columns: np.ndarray = field(init=False)
    base: np.ndarray = field(init=False)
    #: the derived arrays kept read-only (here and after unpickling, __setstate__)
    _READ_ONLY: ClassVar[tuple[str, ...]] = ("lower", "upper", "base")

    def __post_init__(self) -> None:
        Objective = _objective_enum()
        types = _objective_types()
        objs = tuple(self.objectives or ())
        if objs:
            bad = [o for o in objs if not isinstance(o, types)]
            if bad:
                raise TuningError(f"objectives: {bad[0]!r} is not an agclab.objectives.Objective")
            if len(objs) < 2:
                raise TuningError(f"objectives: ({objs[0].value},) is one objective; give two or more "
                                  "(or objective= for one)")
            if len(set(objs)) != len(objs):
                raise TuningError(f"objectives: {', '.join(o.value for o in objs)} names one twice")
            if self.objective is not None and self.objective is not objs[0]:
                raise TuningError(f"objective: {self.objective!r} with objectives {[o.value for o in objs]}; "
                                  "give one or the other (objective is then the first of objectives)")
            object.__setattr__(self, "objective", objs[0])
        object.__setattr__(self, "objectives", objs)
        if self.objective is None:
            object.__setattr__(self, "objective", Objective.ITAE)
        if not isinstance(self.objective, types):
            raise TuningError(f"objective: {self.objective!r} is not an agclab.objectives.Objective")
        if self.uses_standards:
            from agclab.tuning.standards import StandardsSettings

            if self.standards is None:
                object.__setattr__(self, "standards", StandardsSettings())
            elif not isinstance(self.standards, StandardsSettings):
                raise TuningError(f"standards: {self.standards!r} is not a StandardsSettings")
        elif self.standards is not None:
            raise TuningError("standards: settings given without a standards objective (cps1)")
        if not isinstance(self.aggregate, Aggregate):
            raise TuningError(f"aggregate: {self.aggregate!r} is not an Aggregate")
        lay = self.compiled.layout
        all_names = tuple(lay.names)
        if self.tune is None:
            cols = list(range(len(all_names)))
        else:
            wanted = list(self.tune)
            if not wanted:
                raise TuningError("tune: at least one variable must be tuned")
            for n in wanted:
                if n not in all_names:
                    raise ParameterError(
                        f"tune: unknown parameter {n!r}; this layout has: {', '.join(all_names)}"
                    )
            if len(set(wanted)) != len(wanted):
                raise TuningError("tune: a variable is named twice")
            cols = sorted(all_names.index(n) for n in wanted)
        if not cols:
            raise TuningError("nothing to tune: the system's controllers and devices have no tunable "
                              "parameter (choose a controller with gains, or put FACTS devices in the loop)")
        cols_a = np.array(cols, dtype=np.int64)
        lo = np.array(lay.lower, dtype=float)[cols_a]
        hi = np.array(lay.upper, dtype=float)[cols_a]
        names = tuple(all_names[c] for c in cols)
        for n, b in dict(self.bounds or {}).items():
            if n not in names:
                raise ParameterError(
                    f"bounds: {n!r} is not a tuned parameter; tuned: {', '.join(names)}"
                )
            try:
                l_, h_ = (float(b[0]), float(b[1]))
            except (TypeError, ValueError, IndexError):
                raise TuningError(f"bounds: {n!r} needs (lower, upper), got {b!r}") from None
            if not (math.isfinite(l_) and math.isfinite(h_) and l_ <= h_):
                raise TuningError(f"bounds: {n!r} = ({b[0]!r}, {b[1]!r}); need finite lower <= upper")
            j = names.index(n)
            lo[j], hi[j] = l_, h_
        base = np.array(lay.default, dtype=float)
        for n, v in dict(self.fixed or {}).items():
            if n not in all_names:
                raise ParameterError(f"fixed: unknown parameter {n!r}; this layout has: {', '.join(all_names)}")
            if n in names:
                raise TuningError(f"fixed: {n!r} is tuned; it cannot also be fixed")
            v = float(v)
            if not math.isfinite(v):
                raise TuningError(f"fixed: {n!r} = {v!r}; need a finite number")
            base[all_names.index(n)] = v
        if self.bounds or self.fixed:  # inside each parameter's valid range (its declaration)
            from agclab.tuning.bounds import check_problem_values

            check_problem_values(self.compiled, {n: (lo[names.index(n)], hi[names.index(n)])
                                                 for n in dict(self.bounds or {})},
                                 {n: base[all_names.index(n)] for n in dict(self.fixed or {})})
        plants = tuple(dict(p) for p in self.plants)
        known = set(self.compiled.plant_defaults)
        for k, p in enumerate(plants):
            for n, v in p.items():
                if n not in known:
                    raise ParameterError(
                        f"plants[{k}]: unknown plant parameter {n!r}; known: {', '.join(sorted(known))}"
                    )
                if not (isinstance(v, (int, float)) and math.isfinite(float(v))):
                    raise TuningError(f"plants[{k}]: {n!r} = {v!r}; need a finite number")
        for name, a in zip(self._READ_ONLY, (lo, hi, base)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "plants", plants)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "columns", cols_a)
        # validate time grid early (raises ParameterError)
        from agclab.simulate import check_time

        check_time(self.horizon, self.dt)

    def __getstate__(self) -> dict[str, Any]:
        """Pickle without the compiled system's in-process kernel cache (a dict of
        imported modules, which cannot be pickled; workers rebuild it from disk)."""
        import copy

        state = self.__dict__.copy()
        cs = state.get("compiled")
        if getattr(cs, "_kernels", None):
            cs2 = copy.copy(cs)
            object.__setattr__(cs2, "_kernels", {})
            state["compiled"] = cs2
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        # the bounds and the base vector read-only after unpickling too, as __post_init__ made them
        restore_frozen(self, state, self._READ_ONLY)

    # ------------------------------------------------------------------ shape
    @property
    def dimension(self) -> int:
        """Number of tuned variables."""
        return len(self.names)

    @property
    def n_objectives(self) -> int:
        """Columns of the values: 1, or the number of ``objectives``."""
        return max(1, len(self.objectives))

    @property
    def objective_names(self) -> tuple[str, ...]:
        """The objectives' names (``("itae",)``, ``("itae", "effort")``)."""
        return tuple(o.value for o in (self.objectives or (self.objective,)))

    @property
    def accepts_thresholds(self) -> bool:
        """Whether the optimiser should pass thresholds (``early_termination``, one objective
        of the kernel's: a standards score is not monotone in time)."""
        return bool(self.early_termination) and not self.objectives and not self.uses_standards

    @property
    def uses_standards(self) -> bool:
        """Whether an objective is a standards score (CPS1), computed from a trajectory record."""
        from agclab.tuning.standards import is_standards

        return any(is_standards(o) for o in (self.objectives or (self.objective,)))

    @property
    def n_plants(self) -> int:
        return max(1, len(self.plants))

    def full(self, X: Any) -> np.ndarray:
        """Full decision vectors (P, D_full) from tuned ones (P, d) or (d,)."""
        X = as_population(X, self.dimension, self.names)
        F = np.tile(self.base, (X.shape[0], 1))
        F[:, self.columns] = X
        return F

    def params(self, x: Any) -> dict[str, float]:
        """The tuned variables of one vector by name, in decision-vector order."""
        x = np.asarray(x, dtype=float).reshape(-1)
        return {n: float(v) for n, v in zip(self.names, x)}

    def full_params(self, x: Any) -> dict[str, float]:
        """The whole decision vector by name (what ``agclab simulate --params-file`` reads)."""
        f = self.full(x)[0]
        return {n: float(v) for n, v in zip(self.compiled.layout.names, f)}

    def vector(self, params: Mapping[str, float]) -> np.ndarray:
        """A tuned vector (d,) from named values (missing tuned names: fixed/default values)."""
        full = self.compiled.layout.vector(dict(params))
        return full[self.columns]

    # ------------------------------------------------------------------ evaluation
    def __call__(self, X: Any, thresholds: Any = None) -> np.ndarray:
        """Objective values (P,) of a population of tuned vectors, or (P, m) with several
        ``objectives``; ``+inf`` if unstable."""
        F = self.full(X)
        P = F.shape[0]
        if self.uses_standards:
            V = self._simulate_standards(F)
            return V if self.objectives else V[:, 0]
        if self.objectives:
            if thresholds is not None:
                raise TuningError("thresholds: a multi-objective problem has no early termination")
            return self._simulate_many(F)
        if thresholds is not None and self.early_termination:
            thr = np.broadcast_to(np.asarray(thresholds, dtype=float), (P,)).copy()
            return self._simulate(F, thr)
        return self._simulate(F, None)

    def _sim_kw(self) -> dict[str, Any]:
        return {} if self.threads is None else {"threads": int(self.threads)}

    def with_threads(self, threads: int | None) -> "TuningProblem":
        """The same problem with another simulator thread count (values are unchanged)."""
        from dataclasses import replace

        return replace(self, threads=threads)

    def _plant_values(self, P: int) -> dict[str, np.ndarray]:
        """The ``plant`` argument of the simulation of ``P`` candidates tiled once per plant
        of :attr:`plants`: every parameter any plant sets, (K P,), plant k's value (or the
        default) in rows k P to (k + 1) P - 1."""
        plant = {}
        for n in sorted({n for p in self.plants for n in p}):
            d = float(self.compiled.plant_defaults[n])
            plant[n] = np.repeat([float(p.get(n, d)) for p in self.plants], P)
        return plant

    def _simulate(self, F: np.ndarray, thr: np.ndarray | None) -> np.ndarray:
        from agclab.simulate import simulate_population

        P = F.shape[0]
        if not self.plants:
            res = simulate_population(self.compiled, F, self.load, horizon=self.horizon, dt=self.dt,
                                      thresholds=thr, objective=self.objective, only=True,
                                      **self._sim_kw())
            v = np.array(res.objective(self.objective), dtype=float)
            v[~np.asarray(res.stable)] = np.inf
            v[np.isnan(v)] = np.inf
            return self._grade(v, F, None)
        K = len(self.plants)
        FK = np.tile(F, (K, 1))
        plant = self._plant_values(P)
        thrK = None
        if thr is not None:
            scale = float(K) if self.aggregate is Aggregate.MEAN else 1.0
            thrK = np.tile(thr * scale, K)
        res = simulate_population(self.compiled, FK, self.load, horizon=self.horizon, dt=self.dt,
                                  thresholds=thrK, objective=self.objective, plant=plant, only=True,
                                  **self._sim_kw())
        v = np.array(res.objective(self.objective), dtype=float)
        v[~np.asarray(res.stable)] = np.inf
        v[np.isnan(v)] = np.inf
        v = self._grade(v, FK, plant)
        return self._over_plants(v.reshape(K, P))

    def _simulate_many(self, F: np.ndarray) -> np.ndarray:
        """(P, m) values of ``objectives``: every column from one full simulation."""
        from agclab.simulate import simulate_population

        cols = [o.index for o in self.objectives]
        P = F.shape[0]
        K = len(self.plants)
        FK, plant = self._tiled(F)
        res = simulate_population(self.compiled, FK, self.load, horizon=self.horizon, dt=self.dt,
                                  plant=plant, **self._sim_kw())
        V = np.array(res.objectives[:, cols], dtype=float)
        V[~np.asarray(res.stable)] = np.inf
        V[np.isnan(V)] = np.inf
        return V if not K else self._over_plants(V.reshape(K, P, len(cols)))

    def _tiled(self, F: np.ndarray):
        """``F`` repeated once per robust plant (plant-major) and the plants' values; ``F``
        and ``None`` without robust plants."""
        if not self.plants:
            return F, None
        return np.tile(F, (len(self.plants), 1)), self._plant_values(F.shape[0])

    def _over_plants(self, V: np.ndarray) -> np.ndarray:
        """Aggregate ``V`` (K, P, ...) over the K robust plants: the worst or the mean."""
        if self.aggregate is Aggregate.WORST:
            return V.max(axis=0)
        with np.errstate(invalid="ignore"):
            return V.mean(axis=0)

    def _simulate_standards(self, F: np.ndarray) -> np.ndarray:
        """(P, m) values of a problem with a standards objective: one strided record of the
        population per plant; CPS1's column is ``-min_i CPS1_i`` (%), a kernel objective's
        its integral; ``+inf`` (or, one objective and ``graded``, the graded penalty) for a
        diverged candidate."""
        from agclab.tuning.standards import is_standards, population_scores

        objs = tuple(self.objectives or (self.objective,))
        P = F.shape[0]
        K = len(self.plants)
        FK, plant = self._tiled(F)
        J, stable, cps1 = population_scores(self.compiled, FK, self.load, self.horizon, self.dt, self.standards,
                                            plant=plant, threads=self.threads)
        V = np.empty((FK.shape[0], len(objs)))
        for j, o in enumerate(objs):
            V[:, j] = -np.min(cps1, axis=1) if is_standards(o) else J[:, o.index]
        V[~stable] = np.inf
        V[np.isnan(V)] = np.inf
        if not self.objectives:
            V[:, 0] = self._grade(V[:, 0], FK, plant)
        return V if not K else self._over_plants(V.reshape(K, P, len(objs)))

    def standards_scores(self, F_full: Any) -> list[dict[str, Any]]:
        """Per-area CPS1 (%) of full decision vectors on the nominal plant, as ``agclab
        simulate --standards --stride K`` reports them (K: the record stride of
        :meth:`describe`'s ``standards``); ``None`` scores for a diverged vector."""
        from agclab.tuning.standards import StandardsSettings, population_scores

        F = np.atleast_2d(np.asarray(F_full, dtype=float))
        st = self.standards or StandardsSettings()
        _, stable, cps1 = population_scores(self.compiled, F, self.load, self.horizon, self.dt, st,
                                            threads=self.threads)
        names = [a.name for a in self.compiled.system.areas]
        out = []
        for p in range(F.shape[0]):
            ok = bool(stable[p])
            out.append({"cps1": {n: (float(v) if ok else None) for n, v in zip(names, cps1[p])},
                        "cps1_min": float(np.min(cps1[p])) if ok else None})
        return out

    def settle_checks(self, F_full: Any, tol: float = 1e-3) -> list[dict[str, Any]]:
        """Whether full decision vectors (P, D_full) do the control job: their verdict on
        the problem's plants (:meth:`verdicts`) and, on the nominal plant, the largest
        |df_i| (Hz) and |ACE_i| (pu) at the horizon; ``settles`` when the verdict is stable
        and both are at most ``tol``.  What the Pareto knee is chosen among.

        Returns
        -------
        list of dict
            ``{"verdict", "stable", "df_end", "ace_end", "tolerance", "settles"}`` per vector.
        """
        from agclab.simulate import simulate_trajectories

        F = np.atleast_2d(np.asarray(F_full, dtype=float))
        if F.shape[0] == 0:
            return []
        verdicts = self.verdicts(F)
        n_steps = int(round(self.horizon / self.dt))
        tr = simulate_trajectories(self.compiled, F, self.load, horizon=self.horizon, dt=self.dt,
                                   stride=max(1, n_steps))   # t = 0 and t = T only
        names = list(tr.signal_names)
        df = [names.index(signals.df(a)) for a in range(self.compiled.n_areas)]
        ace = [names.index(signals.ace(a)) for a in range(self.compiled.n_areas)]
        end = tr.data[-1]                                      # (n_signals, P)
        out = []
        for p, v in enumerate(verdicts):
            d = float(np.max(np.abs(end[df, p])))
            a = float(np.max(np.abs(end[ace, p])))
            fin = math.isfinite(d) and math.isfinite(a)
            out.append({"verdict": v.verdict.value, "stable": v.stable,
                        "df_end": d if fin else None, "ace_end": a if fin else None,
                        "tolerance": float(tol), "settles": bool(v.stable and fin and d <= tol and a <= tol)})
        return out

    def _grade(self, v: np.ndarray, F: np.ndarray, plant) -> np.ndarray:
        """``v`` with its ``+inf`` entries replaced by graded penalties when ``graded``."""
        bad = ~np.isfinite(v)
        if not (self.graded and bad.any()):
            return v
        from agclab.tuning.base import INFEASIBLE
        from agclab.verdict import infeasibility

        pl = None if not plant else {k: np.asarray(a)[bad] for k, a in plant.items()}
        v = v.copy()
        v[bad] = INFEASIBLE * (1.0 + infeasibility(self.compiled, F[bad], pl))
        return v

    evaluate = __call__

    def verdicts(self, F_full: Any) -> list:
        """The loop verdict of full decision vectors (P, D_full) on the problem's plants
        (:func:`agclab.verdict.loop_verdicts`): a vector is stable only if it is on every
        plant; the first plant's verdict that is not stable is the one returned.

        Costs one eigenvalue problem per vector and plant for a linear loop, one recorded
        simulation for other loops: meant for finalists (each run's best), not for every
        evaluation.
        """
        from agclab.verdict import loop_verdicts

        F = np.atleast_2d(np.asarray(F_full, dtype=float))
        P = F.shape[0]
        if not self.plants:
            return loop_verdicts(self.compiled, F, self.load, horizon=self.horizon, dt=self.dt)
        K = len(self.plants)
        V = loop_verdicts(self.compiled, np.tile(F, (K, 1)), self.load, horizon=self.horizon, dt=self.dt,
                          plant=self._plant_values(P))
        out = []
        for p in range(P):
            vs = [V[k * P + p] for k in range(K)]
            out.append(next((v for v in vs if not v.stable), vs[0]))
        return out

    # ------------------------------------------------------------------ description
    def _identity_keys(self) -> tuple[Any, Any]:
        """What the two identity hashes hash: (the loop, the plant).

        The loop: the system (its name, areas, lines and FACTS devices), the controllers,
        the FACTS devices in the loop, the storage and sources in the loop and a sampled
        AGC cycle.  The plant: the areas (without their controllers), the lines and the
        storage and sources in the loop; not the system's name, the controllers or the
        FACTS devices (what a comparison compares).
        """
        cs = self.compiled
        system = cs.system
        sto = tuple(system.storage[i] for i in getattr(cs, "storage", ()))
        srcs = tuple(system.sources[i] for i in getattr(cs, "sources", ()))
        agc = float(getattr(system, "agc_period", 0.0) or 0.0)
        loop = {"system": {"name": system.name, "areas": system.areas, "lines": system.lines,
                           "facts": system.facts},
                "controllers": cs.controllers, "devices": cs.devices, "storage": sto, "sources": srcs,
                "agc_period": agc}
        plant = {"areas": system.areas, "lines": system.lines, "storage": sto, "sources": srcs}
        return loop, plant

    def identity(self) -> dict[str, str]:
        """The problem's identity in study.json (format ``agclab-study/2``): the sha256 of
        the canonical JSON of the loop and of the plant (:mod:`agclab.tuning.identity`)."""
        from agclab.tuning.identity import canonical_sha256

        loop, plant = self._identity_keys()
        return {"system_sha256": canonical_sha256(loop), "plant_sha256": canonical_sha256(plant)}

    def legacy_identity(self) -> dict[str, str]:
        """The identity a folder of format ``agclab-study/1`` holds for this problem: the
        repr hashes of the objects as they printed when the kinds were enums (frozen in
        :func:`agclab.tuning.identity.legacy_sha256`), to resume and compare such folders."""
        from agclab.tuning.identity import legacy_sha256

        cs = self.compiled
        # the key as agclab-study/1 built it: storage and sources only when in the loop,
        # the AGC cycle only when sampled (a system without them hashed as it always had)
        key = (cs.system, cs.controllers, cs.devices)
        sto = [cs.system.storage[i] for i in getattr(cs, "storage", ())]
        srcs = [cs.system.sources[i] for i in getattr(cs, "sources", ())]
        if sto or srcs:
            key = key + (tuple(sto), tuple(srcs))
        agc = float(getattr(cs.system, "agc_period", 0.0) or 0.0)
        if agc > 0:
            key = key + (("agc_period", agc),)
        plant = (cs.system.areas, cs.system.lines, tuple(sto), tuple(srcs))
        return {"system_sha256": legacy_sha256(key), "plant_sha256": legacy_sha256(plant)}

    def describe(self) -> dict[str, Any]:
        """A JSON-compatible description (identifies the problem in a study folder)."""
        cs = self.compiled
        ld = self.load
        h = hashlib.sha256()
        for a in (ld.times, ld.values, ld.slopes):
            h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        sto = [cs.system.storage[i] for i in getattr(cs, "storage", ())]
        srcs = [cs.system.sources[i] for i in getattr(cs, "sources", ())]
        agc = float(getattr(cs.system, "agc_period", 0.0) or 0.0)
        ident = self.identity()
        extra = {}
        if agc > 0:
            extra["agc_period"] = agc
        if sto:
            extra["storage"] = [d.name for d in sto]
        if srcs:
            extra["sources"] = [d.name for d in srcs]
        return {
            "system": getattr(cs.system, "name", "system"),
            "system_sha256": ident["system_sha256"],
            "plant_sha256": ident["plant_sha256"],
            "controllers": sorted({c.name for c in cs.controllers}),
            "devices": [cs.system.facts[d].name for d in cs.devices],
            "names": list(self.names),
            "lower": [float(v) for v in self.lower],
            "upper": [float(v) for v in self.upper],
            "fixed": {n: float(v) for n, v in zip(cs.layout.names, self.base)
                      if n not in self.names},
            "objective": self.objective.value,
            "horizon": float(self.horizon),
            "dt": float(self.dt),
            "load": getattr(ld, "label", "load"),
            "load_sha256": h.hexdigest()[:16],
            "plants": [dict(p) for p in self.plants],
            "aggregate": self.aggregate.value,
            **extra,
            # only for several objectives: single-objective descriptions (and so the
            # study.json of their folders) stay as they were
            **({"objectives": list(self.objective_names)} if self.objectives else {}),
            # only with --bounds / --fix / [tuning]: other descriptions stay as they were
            **({"requested": list(self.requested)} if self.requested else {}),
            # only with a standards objective (cps1): how it is scored
            **({"standards": self.standards.describe(self.dt, agc)} if self.uses_standards else {}),
        }


def build_problem(
    system,
    controller,
    *,
    facts: bool | Sequence[str] = False,
    storage: bool | Sequence[str] = True,
    sources: bool | Sequence[str] = True,
    objective=None,
    load=None,
    horizon: float = 50.0,
    dt: float = 0.01,
    **kwargs: Any,
) -> TuningProblem:
    """A :class:`TuningProblem` from a system and a controller (convenience).

    Parameters
    ----------
    system : agclab.model.System
        E.g. ``agclab.load_builtin("seed-paper")`` or ``agclab.load_system(path)``.
    controller : Controller class or ControllerSpec (or one per area)
    facts : bool or sequence of device names
        Which FACTS devices are in the loop (and tuned).
    storage, sources : bool or sequence of names
        Which storage devices (tuned with the rest) and renewable sources are in the loop
        (default all of the system's, as :func:`agclab.compiled.compile_system`).
    objective : Objective, optional
        Default ITAE.
    load : LoadScenario, optional
        Default: the system's own ``step_load`` if it has one, else the paper's step
        (0.1/0.01/0.2 pu) for three areas, else 0.1 pu in area 1.
    **kwargs
        Passed to :class:`TuningProblem` (``tune``, ``bounds``, ``fixed``, ``plants``,
        ``aggregate``, ``early_termination``).
    """
    from agclab.compiled import compile_system
    from agclab.loads import LoadKind, paper_load, step_load, study_step

    cs = compile_system(system, controller=controller, facts=facts, storage=storage, sources=sources)
    if load is None:
        if system.step_load is None and system.n_areas == 3:
            load = paper_load(LoadKind.STEP)
        else:
            load = step_load(study_step(system.n_areas, system.step_load))
    return TuningProblem(cs, load, objective=objective, horizon=horizon, dt=dt, **kwargs)
