"""The result of one optimiser run, with a strict-JSON round trip."""

from __future__ import annotations

import enum
import json
import math
from dataclasses import dataclass
from typing import Any, Mapping, Union

from agclab.tuning.base import StopReason, TuningError, finite_or_none, none_to_inf

__all__ = ["Optimizer", "RunResult"]


class Optimizer(enum.Enum):
    """The optimisers agclab provides."""

    DE = "de"
    PSO = "pso"


def _settings_from_dict(optimizer: Optimizer, d: Mapping[str, Any]):
    if optimizer is Optimizer.DE:
        from agclab.tuning.de import DESettings

        return DESettings.from_dict(d)
    from agclab.tuning.pso import PSOSettings

    return PSOSettings.from_dict(d)


@dataclass(frozen=True)
class RunResult:
    """One optimiser run.

    Attributes
    ----------
    optimizer : Optimizer
        DE or PSO.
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
    settings : DESettings or PSOSettings
        The optimiser settings, budgets included.
    lower, upper : tuple of float
        The bounds the run used.
    seed : int or None
        The integer seed of the run's ``numpy.random.default_rng`` (None if a Generator
        was passed in).
    wall_s : float
        Wall time of the run in seconds.
    version : str
        agclab's version.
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
            "evaluations": int(self.evaluations),
            "wall_s": float(self.wall_s),
            "generations": int(self.generations),
            "stop_reason": self.stop_reason.value,
            "optimizer": self.optimizer.value,
            "settings": self.settings.to_dict(),
            "bounds": {"lower": list(self.lower), "upper": list(self.upper)},
            "history": {
                "best": [finite_or_none(v) for v in self.history_best],
                "median": [finite_or_none(v) for v in self.history_median],
                "evaluations": [int(v) for v in self.history_evaluations],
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
            opt = Optimizer(d["optimizer"])
            params = d["params"]
            hist = d["history"]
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
                settings=_settings_from_dict(opt, d["settings"]),
                lower=tuple(float(v) for v in d["bounds"]["lower"]),
                upper=tuple(float(v) for v in d["bounds"]["upper"]),
                seed=None if d["seed"] is None else int(d["seed"]),
                wall_s=float(d["wall_s"]),
                version=str(d["version"]),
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
