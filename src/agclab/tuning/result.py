"""The result of one optimiser run, with a strict-JSON round trip."""

from __future__ import annotations

import enum
import json
import math
from dataclasses import dataclass
from typing import Any, Mapping, Union

import numpy as np

from agclab.tuning.base import StopReason, TuningError, finite_or_none, none_to_inf
from agclab.tuning.registry import settings_from_dict

__all__ = ["Optimizer", "RunResult", "optimizer_label"]


class Optimizer(enum.StrEnum):
    """The optimiser families agclab provides (a string enum: ``Optimizer.DE == "de"``).

    ``DE`` and ``PSO`` are agclab's own; ``NEVERGRAD``, ``PYMOO`` and ``CMA`` are the
    adapters of :mod:`agclab.tuning.adapters` (``pip install agclab[optimizers]``).  A
    user's optimiser registers a family of its own (:mod:`agclab.tuning.optimizer`).
    """

    DE = "de"
    PSO = "pso"
    NEVERGRAD = "nevergrad"
    PYMOO = "pymoo"
    CMA = "cma"


def _settings_from_dict(optimizer: Any, d: Mapping[str, Any]):
    """The settings object of a record: ``optimizer`` is a family or a label
    (``"de"``, ``"nevergrad:NGOpt"``), ``d`` the settings' :meth:`to_dict`."""
    return settings_from_dict(str(optimizer), d)


def optimizer_label(label: str) -> "Optimizer | str":
    """A record's optimiser label as the :class:`Optimizer` member when it is one."""
    try:
        return Optimizer(label)
    except ValueError:
        return str(label)


def _run_fields(run) -> dict[str, Any]:
    """The keys a run record shares, single- or multi-objective (in the record's order):
    evaluations, wall time, generations, stop reason, optimizer and its settings."""
    return {
        "evaluations": int(run.evaluations),
        "wall_s": float(run.wall_s),
        "generations": int(run.generations),
        "stop_reason": run.stop_reason.value,
        "optimizer": str(run.optimizer),
        "settings": run.settings.to_dict(),
    }


def _record_tail(d: Mapping[str, Any], opt) -> dict[str, Any]:
    """The constructor keywords a run record's ``from_dict`` ends with, single- or
    multi-objective: settings (of optimizer ``opt``), bounds, seed, wall time, version
    (raises KeyError, TypeError or ValueError on a malformed record, as the caller's do)."""
    return dict(
        settings=_settings_from_dict(opt, d["settings"]),
        lower=tuple(float(v) for v in d["bounds"]["lower"]),
        upper=tuple(float(v) for v in d["bounds"]["upper"]),
        seed=None if d["seed"] is None else int(d["seed"]),
        wall_s=float(d["wall_s"]),
        version=str(d["version"]),
    )


@dataclass(frozen=True)
class RunResult:
    """One optimiser run.

    Attributes
    ----------
    optimizer : str
        The optimiser's label: ``"de"`` / ``"pso"`` (:class:`Optimizer` members, which
        are strings), ``"nevergrad:NGOpt"``, ``"pymoo:GA"``, ``"cma"`` or a user's
        family; ``settings.label``.
    names : tuple of str
        Decision-variable names, in decision-vector order.
    x : tuple of float
        The best decision vector found (same order as ``names``).
    objective : float
        Its objective value (exact, never an early-terminated bound); ``inf`` if no
        candidate was ever finite.
    evaluations : int
        Objective evaluations used (one per candidate passed to the objective).
    generations : int
        Generations (iterations) completed after the initial population; a final
        generation cut short by the evaluation budget counts.
    stop_reason : StopReason
        Which budget or target ended the run.
    history_best, history_median : tuple of float
        Best-so-far and population median after each generation, index 0 being the
        initial population (length ``generations + 1``).
    history_evaluations : tuple of int
        Cumulative evaluations after each generation.
    settings : OptimizerSettings
        The optimiser settings, budgets included (:class:`DESettings`,
        :class:`PSOSettings`, an adapter's or a user's settings).
    lower, upper : tuple of float
        The bounds the run used.
    seed : int or None
        The integer seed of the run's ``numpy.random.default_rng`` (None if a Generator
        was passed in).
    wall_s : float
        Wall time of the run in seconds.
    version : str
        agclab's version.
    improvements : tuple of (int, float), or None
        The best-so-far curve at the resolution of single evaluations: ``(e, f)`` when
        evaluation number ``e`` (1-based, in the order the candidates were passed to the
        objective) lowered the best value so far to ``f`` (exact; see
        :func:`agclab.tuning.driver.record_steps`).  None for records written before it
        was recorded (their curve is :attr:`history_best` at generation ends).
    """

    optimizer: Optimizer
    names: tuple[str, ...]
    x: tuple[float, ...]
    objective: float
    evaluations: int
    generations: int
    stop_reason: StopReason
    history_best: tuple[float, ...]
    history_median: tuple[float, ...]
    history_evaluations: tuple[int, ...]
    settings: Any
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    seed: Union[int, None]
    wall_s: float
    version: str
    improvements: Union[tuple[tuple[int, float], ...], None] = None

    @property
    def params(self) -> dict[str, float]:
        """The best vector as ``{name: value}`` in decision-vector order."""
        return dict(zip(self.names, self.x))

    def to_dict(self) -> dict[str, Any]:
        """A strict-JSON-compatible dict (non-finite numbers become ``null``).

        The leading keys are the run record of the ``agclab tune --json`` contract:
        ``seed``, ``objective``, ``params``, ``evaluations``, ``wall_s``.
        """
        return {
            "seed": self.seed,
            "objective": finite_or_none(self.objective),
            "params": {n: float(v) for n, v in zip(self.names, self.x)},
            **_run_fields(self),
            "bounds": {"lower": list(self.lower), "upper": list(self.upper)},
            "history": {
                "best": [finite_or_none(v) for v in self.history_best],
                "median": [finite_or_none(v) for v in self.history_median],
                "evaluations": [int(v) for v in self.history_evaluations],
                **({} if self.improvements is None else
                   {"improvements": [[int(e), float(f)] for e, f in self.improvements]}),
            },
            "version": self.version,
        }

    def to_json(self) -> str:
        """One line of strict JSON (``allow_nan=False``)."""
        return json.dumps(self.to_dict(), allow_nan=False, separators=(",", ":"))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "RunResult":
        """Inverse of :meth:`to_dict`.

        Raises
        ------
        TuningError
            If a required key is missing or malformed.
        """
        try:
            opt = optimizer_label(str(d["optimizer"]))
            params = d["params"]
            hist = d["history"]
            imp = hist.get("improvements")
            return cls(
                optimizer=opt,
                names=tuple(str(k) for k in params),
                x=tuple(float(v) for v in params.values()),
                objective=none_to_inf(d["objective"]),
                evaluations=int(d["evaluations"]),
                generations=int(d["generations"]),
                stop_reason=StopReason(d["stop_reason"]),
                history_best=tuple(none_to_inf(v) for v in hist["best"]),
                history_median=tuple(none_to_inf(v) for v in hist["median"]),
                history_evaluations=tuple(int(v) for v in hist["evaluations"]),
                **_record_tail(d, opt),
                improvements=None if imp is None else tuple((int(e), float(f)) for e, f in imp),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            if isinstance(exc, TuningError):
                raise
            raise TuningError(f"run record: malformed or missing field ({exc!r})") from exc

    @classmethod
    def from_json(cls, text: str) -> "RunResult":
        """Inverse of :meth:`to_json`."""
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise TuningError(f"run record: not JSON ({exc})") from exc
        return cls.from_dict(d)

    @property
    def is_finite(self) -> bool:
        """Whether a finite (stable) candidate was found."""
        return math.isfinite(self.objective)

    def best_so_far(self, evaluations: Any) -> np.ndarray:
        """The best objective found within the first ``e`` evaluations, for each ``e``.

        Parameters
        ----------
        evaluations : array_like of int
            Evaluation counts (>= 0).

        Returns
        -------
        ndarray of float, the shape of ``evaluations``
            ``+inf`` before the first finite value.  From :attr:`improvements` when the
            record has them (exact at every evaluation); otherwise from the generation
            history, so a value is known only at the end of each generation (between two
            generation ends the curve holds the earlier value).
        """
        e = np.asarray(evaluations)
        if self.improvements is not None:
            ev = np.array([i for i, _ in self.improvements], dtype=np.int64)
            fv = np.array([f for _, f in self.improvements], dtype=float)
        else:
            ev = np.asarray(self.history_evaluations, dtype=np.int64)
            fv = np.asarray(self.history_best, dtype=float)
        k = np.searchsorted(ev, e, side="right")  # number of points at or before e
        vals = np.concatenate([[np.inf], fv])
        return vals[k]


