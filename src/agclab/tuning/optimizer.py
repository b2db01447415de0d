r"""The optimiser protocol: how any optimiser plugs into agclab's studies.

Every optimiser in agclab (its own DE and PSO, the adapters to nevergrad, pymoo and cma,
and a user's) is described by a **settings object**: a frozen dataclass that subclasses
:class:`OptimizerSettings`.  It names the optimiser (:attr:`~OptimizerSettings.family`,
:attr:`~OptimizerSettings.label`), holds every setting that defines a run (budgets
included), serialises to strict JSON (``study.json``, ``runs.jsonl``) and back, and
builds the run itself as an ask/tell **generator** (:meth:`~OptimizerSettings.steps`):

.. code-block:: text

    X, thresholds = next(steps)                  # ask: a batch (n, D) inside the bounds
    X, thresholds = steps.send(values)           # tell its values (n,); ask the next
    ...                                          # StopIteration.value: the RunResult

The simulator is called by whoever drives the generator, with one batch per call:
:func:`agclab.tuning.driver.drive` (one run), :func:`agclab.tuning.lockstep.run_lockstep`
(several runs sharing one call), and the study machinery on top of them (worker
processes, Dask, ``runs.jsonl``, resume).  Neither the generator nor the
:class:`~agclab.tuning.problem.TuningProblem` knows about the other.

Writing an optimiser
--------------------
The generator form gives full control (DE and PSO are written so, to pass early-
termination thresholds and keep their documented random streams).  Most optimisers are
easier to write as an object with two methods, the :class:`AskTell` protocol::

    class MyOptimizer:
        def ask(self) -> np.ndarray: ...                      # (n, D), n >= 1
        def tell(self, X: np.ndarray, values: np.ndarray) -> None: ...
        def stop(self) -> bool: ...                           # optional

with settings that subclass :class:`AskTellSettings` and implement
:meth:`~AskTellSettings.make`.  :func:`ask_tell_steps` then does the bookkeeping that
every run needs: it counts the budget exactly (the last batch is cut to what is left,
and that cut batch is not told), keeps the best evaluated candidate (the result is
always a point that was simulated, with its exact value), the history and the stop
reason, and calls the progress callback.  ``examples/custom_optimizer.py`` is a complete
example.

Values and thresholds
---------------------
``values[i]`` is the objective of ``X[i]``: a float, ``+inf`` for an unstable candidate
(NaN is already replaced by ``+inf``).  ``ask`` may also return ``(X, thresholds)``
with per-candidate thresholds for early termination (the contract of
:mod:`agclab.tuning.base`: a value above its threshold may be a lower bound of the true
value); the drivers raise every threshold to at least the best value seen so far, so
the result and the best-so-far curve stay exact whatever an optimiser asks for.

Registering
-----------
A subclass with a class attribute ``family = "name"`` registers itself under that name
when it is defined; :func:`settings_from_dict` finds it again when a study folder is
read (``--resume``, :func:`~agclab.tuning.study_result.load_study`), so the module defining it
must be imported first.  agclab's own families (:class:`~agclab.tuning.result.Optimizer`)
are imported on demand.  Worker processes and Dask workers receive the settings object
by pickle, which imports its module by name: define user settings at module level in an
importable module (or the script run as ``__main__``).

Multi-objective optimisers
--------------------------
The protocol has one place where the number of objectives appears: the values.  A
settings object has an integer ``n_objectives`` (1 unless it says otherwise); with
``m = n_objectives > 1`` its run is told arrays ``(n, m)``, one column per objective
(``+inf`` in every column of an unstable candidate), and asks without thresholds (early
termination compares one objective).  :class:`AskTellSettings` has ``n_objectives`` as a
field: a family that can take ``m > 1`` sets the class attribute
``multi_objective = True`` and reads ``self.n_objectives`` in :meth:`~AskTellSettings.make`
(:class:`~agclab.tuning.adapters.pymoo.PymooSettings` does, for NSGA-II, NSGA-III, ...).
:func:`ask_tell_steps` then keeps, instead of the best candidate, the non-dominated set of
every candidate evaluated (:class:`agclab.tuning.pareto.ParetoArchive`), and the run
returns a :class:`~agclab.tuning.pareto.ParetoRunResult`.  The budget, the batches, the
seed, the drivers and the study machinery are the same.
"""

from __future__ import annotations

import abc
import dataclasses
import enum
import math
import time
import typing
from typing import Any, Callable, ClassVar, Generator, Mapping, Protocol, Sequence, runtime_checkable

import numpy as np

from agclab.tuning.base import (
    ProgressCallback,
    TuningError,
    check_bounds,
)
from agclab.tuning.driver import Search, run_generations, variable_names
from agclab.tuning.registry import (
    BUILTIN_FAMILIES,
    optimizer_families,
    register_optimizer,
    registered,
    settings_class,
    settings_from_dict,
)

__all__ = [
    "Steps",
    "AskTell",
    "OptimizerSettings",
    "AskTellSettings",
    "GenerationSettings",
    "ask_tell_steps",
    "register_optimizer",
    "optimizer_families",
    "settings_class",
    "settings_from_dict",
    "settings_for",
    "resolve_settings",
    "multi_objective_labels",
]

#: An optimiser run as a generator: yields ``(X, thresholds)``, receives the values,
#: returns its :class:`~agclab.tuning.result.RunResult`.
Steps = Generator[tuple[np.ndarray, "np.ndarray | None"], np.ndarray, Any]


@runtime_checkable
class AskTell(Protocol):
    """An optimiser written as ask/tell (see the module docstring).

    ``ask()`` returns the next batch ``X`` of shape ``(n, D)``, ``n >= 1`` (or
    ``(X, thresholds)``); ``tell(X, values)`` receives the values of exactly that batch.
    An optional ``stop() -> bool`` ends the run before its budget (the optimiser has
    converged or given up).
    """

    def ask(self) -> Any:  # pragma: no cover - protocol
        ...

    def tell(self, X: np.ndarray, values: np.ndarray) -> None:  # pragma: no cover - protocol
        ...


# --------------------------------------------------------------------------- registry


def settings_for(label: str, *, pop_size: int = 50, max_evaluations: int = 5050,
                 target: float | None = None, n_objectives: int = 1) -> "OptimizerSettings":
    """The settings that ``label`` names, with a batch size and an exact budget.

    ``label`` is what the command line takes: ``"de"``, ``"pso"``, ``"cma"``,
    ``"nevergrad:NAME"``, ``"pymoo:NAME"`` or a registered user family (``"fam"`` or
    ``"fam:NAME"``).  Every family's defaults are used except the batch (population)
    size, the budget and the target (:meth:`OptimizerSettings.for_budget`), and, for
    ``n_objectives > 1``, the number of objectives
    (:meth:`OptimizerSettings.for_objectives`).

    Raises
    ------
    TuningError
        For an unknown family or name (the message lists the valid ones), a library
        that is not installed, a budget the optimiser cannot use, or ``n_objectives > 1``
        for a single-objective optimiser (the message lists the multi-objective ones).
    """
    fam, colon, name = str(label).partition(":")
    cls = settings_class(fam)
    if colon and not name:
        raise TuningError(f"optimizer: {label!r} names no algorithm after the ':'")
    s = cls.for_budget(name if colon else None, pop_size=pop_size,
                       max_evaluations=max_evaluations, target=target)
    if n_objectives != 1:
        s = s.for_objectives(n_objectives)
    return s


def multi_objective_labels() -> tuple[str, ...]:
    """Labels of the optimisers that take several objectives (pymoo's NSGA-II, NSGA-III,
    ...; registered user families with ``multi_objective = True``)."""
    # pymoo's names come from its settings class, found through the registry (an adapter
    # sits above this module: importing it here would close a circle)
    own = tuple(f"pymoo:{n}" for n in settings_class("pymoo").multi_objective_algorithms)
    users = tuple(sorted(f for f, c in registered().items()
                         if f not in BUILTIN_FAMILIES and getattr(c, "multi_objective", False)))
    return own + users


def resolve_settings(optimizer: Any = None, settings: Any = None) -> "OptimizerSettings":
    """The settings object a call means: ``settings`` itself, or the defaults of ``optimizer``.

    Parameters
    ----------
    optimizer : Optimizer, str or None
        A family (``Optimizer.DE``, ``"pso"``, ...); when given with ``settings`` it must
        be the settings' family.
    settings : OptimizerSettings, optional

    Raises
    ------
    TuningError
        On a mismatch, or when neither names an optimiser.
    """
    if settings is None:
        if optimizer is None:
            optimizer = "de"
        if isinstance(optimizer, OptimizerSettings):
            return optimizer
        if not isinstance(optimizer, str):
            raise TuningError(f"optimizer: {optimizer!r} is not an Optimizer or a family name")
        return settings_class(str(optimizer))()
    if not isinstance(settings, OptimizerSettings):
        raise TuningError(
            f"settings: {type(settings).__name__} is not an OptimizerSettings (DESettings, PSOSettings, "
            "an adapter's or a subclass of agclab.tuning.optimizer.AskTellSettings)"
        )
    if optimizer is not None and str(optimizer) not in (settings.family, settings.label):
        raise TuningError(
            f"optimizer: {str(optimizer)!r} but the settings are {type(settings).__name__} "
            f"(family {settings.family!r})"
        )
    return settings


# --------------------------------------------------------------------------- settings


class OptimizerSettings(abc.ABC):
    """What every optimiser's settings provide (a frozen dataclass subclasses this).

    Subclasses set the class attribute ``family`` and implement :meth:`steps`,
    :meth:`to_dict` and :meth:`from_dict` (:class:`AskTellSettings` implements all but
    the optimiser itself).  Attributes every settings object has: ``max_evaluations``
    (int or None), ``target`` (float or None), ``generations`` (int, for progress
    displays) and ``pop_size`` (the batch size of a generation).
    """

    family: ClassVar[str]
    #: Objectives a run is told (a field of :class:`AskTellSettings`; 1 for DE and PSO).
    n_objectives = 1
    #: Whether a run tells this optimiser graded penalties for diverged candidates instead
    #: of ``+inf`` (:attr:`agclab.tuning.problem.TuningProblem.graded`): rank-based
    #: optimisers need the slope; DE and PSO keep ``+inf`` (their selection compares
    #: values, and their published results were made so).
    graded_infeasibility: ClassVar[bool] = True

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "family" in cls.__dict__:
            register_optimizer(cls)

    @property
    def label(self) -> str:
        """The optimiser's name in records and on the command line (default: the family)."""
        return self.family

    @property
    def expected_evaluations(self) -> int:
        """Evaluations of a run that is not stopped early."""
        return int(self.max_evaluations)  # type: ignore[attr-defined]

    @classmethod
    def for_budget(cls, name: str | None, *, pop_size: int, max_evaluations: int,
                   target: float | None = None) -> "OptimizerSettings":
        """This family's default settings with ``pop_size`` candidates per batch and an
        exact budget of ``max_evaluations`` (what ``--pop``/``--max-evaluations`` and the
        benchmark set); ``name`` is the part of the label after ``':'``."""
        raise TuningError(f"optimizer {cls.family}: has no settings for a given budget")

    def for_objectives(self, n_objectives: int) -> "OptimizerSettings":
        """These settings for a problem of ``n_objectives`` objectives (``self`` for one).

        Raises
        ------
        TuningError
            If the optimiser takes one objective only (the message lists those that take
            several).
        """
        if n_objectives == 1:
            return self
        raise TuningError(
            f"optimizer {self.label}: optimises one objective; for {n_objectives} objectives use "
            f"one of {', '.join(multi_objective_labels())}"
        )

    @abc.abstractmethod
    def steps(self, lower: Any, upper: Any, *, seed: int | np.random.Generator | None = None,
              names: Sequence[str] | None = None,
              callback: ProgressCallback | None = None) -> Steps:
        """One run as an ask/tell generator (see the module docstring)."""

    @abc.abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON dict of every setting (written to ``study.json`` and each record)."""

    @classmethod
    @abc.abstractmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "OptimizerSettings":
        """Inverse of :meth:`to_dict`."""


def _json_value(v: Any) -> Any:
    if isinstance(v, enum.Enum):
        return v.value
    if isinstance(v, tuple):
        return [_json_value(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        raise TuningError(f"settings: {v!r} cannot be written as strict JSON")
    return v


def _is_int(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _field_types(cls: type) -> dict[str, Any]:
    """The resolved annotations of a settings dataclass (empty where they cannot be
    resolved, e.g. a user's class annotating with names of a local scope)."""
    try:
        return typing.get_type_hints(cls)
    except Exception:  # noqa: BLE001 - unresolvable annotations: convert by the defaults
        return {}


def _from_json(hint: Any, default: Any, v: Any) -> Any:
    """A JSON value as the field's type: an enum from its value, a tuple from a list, a
    float from an integer (``3`` for ``CR: float``); by the annotation ``hint`` where it
    is known, else by the type of the field's ``default``."""
    if v is None:
        return None
    if typing.get_origin(hint) is tuple or hint is tuple or (hint is None and isinstance(default, tuple)):
        return tuple(v) if isinstance(v, list) else v
    if hint is not None:  # X, or a union X | None
        types_ = tuple(t for t in (typing.get_args(hint) or (hint,)) if isinstance(t, type)
                       and typing.get_origin(t) is None)
    else:
        types_ = (type(default),) if default is not dataclasses.MISSING and default is not None else ()
    for t in types_:
        if issubclass(t, enum.Enum):
            return t(v)
    if float in types_ and _is_int(v):
        return float(v)
    return v


def _fields_to_dict(settings: Any, *, omit: Sequence[str] = ()) -> dict[str, Any]:
    """The strict-JSON dict of a settings dataclass: every field in declaration order,
    enums as their values, tuples as lists (a non-finite float is refused: study files
    are strict JSON); ``omit`` names fields left out."""
    return {f.name: _json_value(getattr(settings, f.name)) for f in dataclasses.fields(settings)
            if f.name not in omit}


def _fields_from_dict(cls: type, d: Mapping[str, Any], *, required: Sequence[str] | None = None) -> dict[str, Any]:
    """The constructor arguments of ``cls`` read from ``d`` (the inverse of
    :func:`_fields_to_dict`), each converted to its field's type (:func:`_from_json`).

    ``required``: the fields that must be present (a KeyError names the first one
    missing); ``None``: none are, and a field missing from ``d`` keeps its default (a
    field added in a later version)."""
    hints = _field_types(cls)
    must = set(f.name for f in dataclasses.fields(cls)) if required is None else set(required)
    kw: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name not in d:
            if required is not None and f.name in must:
                raise KeyError(f.name)
            continue
        kw[f.name] = _from_json(hints.get(f.name), f.default, d[f.name])
    return kw


class GenerationSettings(OptimizerSettings):
    """The budget every generation-based optimiser's settings share (DE, PSO): a
    population of ``population_field`` candidates per generation (``pop_size`` for DE,
    ``swarm_size`` for PSO), ``generations`` after the first, an optional exact
    ``max_evaluations`` and an optional ``target``.  A frozen dataclass subclasses this
    and calls :meth:`check_budget` from its ``__post_init__``."""

    #: the name of the population-size field
    population_field: ClassVar[str] = "pop_size"

    def check_budget(self) -> None:
        """Refuse (TuningError) a ``max_evaluations`` below one population or a target that
        is not a number."""
        n = getattr(self, self.population_field)
        m = self.max_evaluations  # type: ignore[attr-defined]
        if m is not None and (not _is_int(m) or m < n):
            raise TuningError(f"max_evaluations: {m!r}; need an integer >= {self.population_field} ({n}) or None")
        tg = self.target  # type: ignore[attr-defined]
        if tg is not None and not (isinstance(tg, (int, float)) and not math.isnan(tg)):
            raise TuningError(f"target: {tg!r}; need a number or None")

    @property
    def expected_evaluations(self) -> int:
        """Evaluations of a run that is not stopped by its target: min(E, NP (G + 1))."""
        n = getattr(self, self.population_field) * (self.generations + 1)  # type: ignore[attr-defined]
        m = self.max_evaluations  # type: ignore[attr-defined]
        return n if m is None else min(n, m)

    def with_(self, **changes: Any) -> "GenerationSettings":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]

    #: fields a settings dict may lack (they were added after the first study files; a
    #: missing one keeps its default)
    optional_fields: ClassVar[tuple[str, ...]] = ("max_evaluations", "target")

    def to_dict(self) -> dict[str, Any]:
        """JSON-compatible dict of every field in declaration order (enums as their
        string values, tuples as lists)."""
        return _fields_to_dict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "GenerationSettings":
        """Inverse of :meth:`to_dict`; every field but :attr:`optional_fields` is required.

        Raises
        ------
        TuningError
            ``"<FAMILY> settings: malformed (...)"`` for a missing field or a value of
            the wrong kind; a value out of range gets the field's own message.
        """
        try:
            required = [f.name for f in dataclasses.fields(cls) if f.name not in cls.optional_fields]
            return cls(**_fields_from_dict(cls, d, required=required))
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, TuningError):
                raise
            raise TuningError(f"{cls.family.upper()} settings: malformed ({exc!r})") from exc

    @classmethod
    def for_budget(cls, name: str | None, *, pop_size: int, max_evaluations: int,
                   target: float | None = None) -> "GenerationSettings":
        """The defaults with a population of ``pop_size`` and just enough generations for
        the budget, which is then counted exactly (``max_evaluations``)."""
        if name is not None:
            raise TuningError(f"optimizer {cls.family}:{name}: {cls.family} takes no algorithm name")
        if not _is_int(pop_size) or not _is_int(max_evaluations) or max_evaluations < pop_size:
            raise TuningError(f"max_evaluations: {max_evaluations!r}; {cls.family} needs an integer "
                              f">= its population ({pop_size!r})")
        G = max(0, math.ceil(max_evaluations / pop_size) - 1)
        return cls(**{cls.population_field: pop_size}, generations=G, max_evaluations=max_evaluations,
                   target=target)


@dataclasses.dataclass(frozen=True)
class AskTellSettings(OptimizerSettings):
    """Settings base of an optimiser written as :class:`AskTell` (adapters, users).

    Parameters
    ----------
    pop_size : int
        Candidates per batch, i.e. per simulator call (>= 1), where the optimiser lets
        it be chosen (a population, a number of parallel workers).
    max_evaluations : int
        The budget E (>= 1), counted exactly: every candidate passed to the objective is
        one evaluation, and the last batch is cut to what is left.
    target : float or None
        Stop after the first batch whose best is at or below this value (one objective
        only).
    n_objectives : int
        Objectives the run is told (keyword only; default 1).  ``m > 1`` needs a family
        with ``multi_objective = True``; its values are then ``(n, m)`` and the run
        returns a :class:`~agclab.tuning.pareto.ParetoRunResult` (module docstring).

    Notes
    -----
    Subclasses add their own fields (with defaults), set ``family`` and implement
    :meth:`make`.  :meth:`to_dict` / :meth:`from_dict` handle fields of type int,
    float, str, bool, None, tuples of those and enums; override them for anything else.
    """

    pop_size: int = 50
    max_evaluations: int = 5050
    target: float | None = None
    n_objectives: int = dataclasses.field(default=1, kw_only=True)

    #: Whether the family takes ``n_objectives > 1`` (module docstring).
    multi_objective: ClassVar[bool] = False
    #: The field holding the algorithm's name in ``"family:NAME"`` labels (None: the
    #: family is one algorithm and its label has no name).
    name_field: ClassVar[str | None] = None

    def __post_init__(self) -> None:
        if not _is_int(self.pop_size) or self.pop_size < 1:
            raise TuningError(f"pop_size: {self.pop_size!r}; need an integer >= 1")
        if not _is_int(self.max_evaluations) or self.max_evaluations < 1:
            raise TuningError(f"max_evaluations: {self.max_evaluations!r}; need an integer >= 1")
        if self.target is not None and not (isinstance(self.target, (int, float))
                                            and not math.isnan(self.target)):
            raise TuningError(f"target: {self.target!r}; need a number or None")
        if not _is_int(self.n_objectives) or self.n_objectives < 1:
            raise TuningError(f"n_objectives: {self.n_objectives!r}; need an integer >= 1")
        if self.n_objectives > 1:
            if not self.multi_objective:
                raise TuningError(
                    f"optimizer {self.label}: optimises one objective (n_objectives = {self.n_objectives}); "
                    f"multi-objective optimisers: {', '.join(multi_objective_labels())}"
                )
            if self.target is not None:
                raise TuningError(f"target: {self.target!r}; a multi-objective run has no target "
                                  "(it stops on its budget)")

    @property
    def label(self) -> str:
        if self.name_field is None:
            return self.family
        return f"{self.family}:{getattr(self, self.name_field)}"

    @classmethod
    def available_names(cls) -> tuple[str, ...] | None:
        """The valid algorithm names of a ``"family:NAME"`` family (None: no names)."""
        return None

    @classmethod
    def check_name(cls, name: str) -> str:
        """``name`` if it is one of :meth:`available_names`, else a TuningError that lists them."""
        names = cls.available_names()
        if names is None or name in names:
            return name
        import difflib

        close = difflib.get_close_matches(name, names, n=5)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        raise TuningError(
            f"optimizer {cls.family}:{name}: unknown {cls.family} algorithm{hint}; "
            f"valid names ({len(names)}): {', '.join(names)}"
        )

    @classmethod
    def for_budget(cls, name: str | None, *, pop_size: int, max_evaluations: int,
                   target: float | None = None) -> "AskTellSettings":
        kw: dict[str, Any] = {}
        if cls.name_field is None:
            if name is not None:
                raise TuningError(f"optimizer {cls.family}:{name}: {cls.family} takes no algorithm name; "
                                  f"use --optimizer {cls.family}")
        elif name is not None:
            kw[cls.name_field] = cls.check_name(name)
        return cls(pop_size=pop_size, max_evaluations=max_evaluations, target=target, **kw)

    @property
    def generations(self) -> int:
        """Batches after the first at ``pop_size`` per batch (for progress displays)."""
        return max(0, math.ceil(self.max_evaluations / self.pop_size) - 1)

    @property
    def expected_evaluations(self) -> int:
        return int(self.max_evaluations)

    @abc.abstractmethod
    def make(self, lower: np.ndarray, upper: np.ndarray, seed: int) -> AskTell:
        """A fresh optimiser for one run within ``[lower, upper]`` (arrays of shape (D,)),
        all its randomness drawn from ``seed`` (an integer in [0, 2**32))."""

    def steps(self, lower: Any, upper: Any, *, seed: int | np.random.Generator | None = None,
              names: Sequence[str] | None = None,
              callback: ProgressCallback | None = None) -> Steps:
        return ask_tell_steps(self, lower, upper, seed=seed, names=names, callback=callback)

    def with_(self, **changes: Any) -> "AskTellSettings":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def for_objectives(self, n_objectives: int) -> "AskTellSettings":
        return self if n_objectives == self.n_objectives else self.with_(n_objectives=n_objectives)

    def to_dict(self) -> dict[str, Any]:
        # n_objectives is written only when it is not 1, so that the settings (and so
        # study.json) of single-objective studies read the same as before it existed
        return _fields_to_dict(self, omit=("n_objectives",) if self.n_objectives == 1 else ())

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "AskTellSettings":
        try:
            return cls(**_fields_from_dict(cls, d))  # a field added later keeps its default
        except (TypeError, ValueError) as exc:
            if isinstance(exc, TuningError):
                raise
            raise TuningError(f"{cls.__name__}: malformed settings ({exc!r})") from exc


# --------------------------------------------------------------------------- driver


def _seed_int(seed: int | np.random.Generator | None) -> tuple[int, int | None]:
    """An integer seed in [0, 2**32) for the run, and the seed to record."""
    if isinstance(seed, np.random.Generator):
        return int(seed.integers(0, 2**32)), None
    if seed is None:
        s = int(np.random.SeedSequence().generate_state(1, np.uint32)[0])
        return s, s
    if not _is_int(seed) or seed < 0:
        raise TuningError(f"seed: {seed!r}; use an integer >= 0")
    return int(seed) % 2**32, int(seed)


def _split_request(req: Any, D: int, label: str) -> tuple[np.ndarray, np.ndarray | None]:
    thr = None
    if isinstance(req, tuple):
        if len(req) != 2:
            raise TuningError(f"{label}: ask() returned a tuple of {len(req)}; need X or (X, thresholds)")
        req, thr = req
    X = np.array(req, dtype=np.float64, copy=True)
    if X.ndim == 1 and X.size == D:
        X = X[None, :]
    if X.ndim != 2 or X.shape[1] != D or X.shape[0] < 1:
        raise TuningError(f"{label}: ask() returned shape {np.shape(req)}; need (n, {D}) with n >= 1")
    if not np.all(np.isfinite(X)):
        raise TuningError(f"{label}: ask() returned a non-finite candidate")
    if thr is not None:
        thr = np.array(thr, dtype=np.float64, copy=True).reshape(-1)
        if thr.shape != (X.shape[0],):
            raise TuningError(f"{label}: ask() returned {thr.size} thresholds for {X.shape[0]} candidates")
    return X, thr


class _BestCandidate:
    """Single-objective bookkeeping of :func:`ask_tell_steps`: the best evaluated candidate
    (the first of equal values) and the history (best so far, batch median)."""

    def __init__(self) -> None:
        self.best = math.inf
        self.x: np.ndarray | None = None
        self.hist_b: list[float] = []
        self.hist_m: list[float] = []
        self.hist_e: list[int] = []

    @property
    def median(self) -> float:
        return self.hist_m[-1]

    def check(self, values: Any, n: int, label: str) -> np.ndarray:
        return np.asarray(values, dtype=np.float64)

    def add(self, X: np.ndarray, f: np.ndarray, evaluations: int) -> None:
        i = int(np.argmin(f))
        if self.x is None or f[i] < self.best:
            self.best, self.x = float(f[i]), X[i].copy()
        self.hist_b.append(self.best)
        self.hist_m.append(float(np.median(f)))
        self.hist_e.append(evaluations)

    def result(self, **common: Any):
        from agclab.tuning.result import RunResult

        return RunResult(
            x=tuple(float(v) for v in self.x),
            objective=self.best,
            generations=len(self.hist_e) - 1,
            history_best=tuple(self.hist_b),
            history_median=tuple(self.hist_m),
            history_evaluations=tuple(self.hist_e),
            **common,
        )


def ask_tell_steps(settings: AskTellSettings, lower: Any, upper: Any, *,
                   seed: int | np.random.Generator | None = None,
                   names: Sequence[str] | None = None,
                   callback: ProgressCallback | None = None,
                   optimizer: AskTell | None = None) -> Steps:
    """Run an :class:`AskTell` optimiser as an ask/tell generator with exact bookkeeping.

    Parameters
    ----------
    settings : AskTellSettings
        Budget, batch size, target, number of objectives; recorded in the result.
    lower, upper : array_like, shape (D,)
        Finite bounds.  Candidates are clipped into them (the adapters' libraries keep
        them inside; the clip only guards against rounding).
    seed : int or numpy.random.Generator, optional
        The run's seed, passed to ``settings.make``.
    names : sequence of str, optional
        Variable names.
    callback : callable, optional
        Called with a :class:`~agclab.tuning.base.GenerationInfo` after every batch
        (generation 0 = the first batch); returning True stops the run.  With several
        objectives its ``best`` and ``median`` are those of the first objective (the
        lowest on the front, the batch median).
    optimizer : AskTell, optional
        Use this optimiser object instead of ``settings.make(lower, upper, seed)``.

    Yields
    ------
    (X, thresholds)
        A batch of at most the remaining budget, and its thresholds (raised to at least
        the best value so far) or None (always None with several objectives).

    Returns
    -------
    RunResult or ParetoRunResult
        One objective: ``x``/``objective``, the best evaluated candidate (the first of
        equal values); ``generations``: batches after the first; ``history_median``: the
        median of each batch's values; ``stop_reason``: ``EVALUATIONS`` (the budget),
        ``OPTIMIZER`` (``stop()`` said so), ``TARGET`` or ``CALLBACK``.  Several
        objectives (``settings.n_objectives > 1``): the non-dominated set of every
        evaluated candidate (:class:`~agclab.tuning.pareto.ParetoArchive`), its size and
        ideal point after each batch.
    """
    from agclab.tuning.result import optimizer_label

    t0 = time.perf_counter()
    lo, hi = check_bounds(lower, upper)
    names_t = variable_names(names, lo.size)
    seed_int, seed_used = _seed_int(seed)
    m = int(getattr(settings, "n_objectives", 1))
    if m > 1:
        from agclab.tuning.pareto import ParetoArchive

        book: Any = ParetoArchive(m)
    else:
        book = _BestCandidate()
    opt = settings.make(lo, hi, seed_int) if optimizer is None else optimizer
    return (yield from run_generations(
        _AskTellSearch(opt, book, lo, hi, settings.label, m), optimizer=optimizer_label(settings.label),
        settings=settings, names=names_t, lower=lo, upper=hi, seed=seed_used, t0=t0, callback=callback))


class _AskTellSearch(Search):
    """An :class:`AskTell` object for the generation driver: its batches (clipped into the
    bounds, thresholds raised to the best so far), booked by ``book`` (the best candidate
    or the Pareto archive), told to the object while the run goes on."""

    def __init__(self, opt: AskTell, book: Any, lo: np.ndarray, hi: np.ndarray, label: str, m: int):
        self.opt, self.book, self.lo, self.hi, self.label, self.m = opt, book, lo, hi, label, m
        self.stop_fn: Callable[[], Any] | None = getattr(opt, "stop", None)

    @property
    def best(self) -> float:
        return self.book.best

    @property
    def median(self) -> float:
        return self.book.median

    def stop(self) -> bool:
        return bool(self.stop_fn is not None and self.stop_fn())

    def ask(self, g: int):
        X, thr = _split_request(self.opt.ask(), self.lo.size, self.label)
        if thr is not None and self.m > 1:
            raise TuningError(f"{self.label}: ask() returned thresholds, but early termination compares "
                              f"one objective and this run has {self.m}")
        np.clip(X, self.lo, self.hi, out=X)
        if thr is not None:
            thr = np.maximum(thr, self.book.best)
        return X, thr

    def told(self, X: np.ndarray, values: Any, evaluations: int) -> Any:
        f = self.book.check(values, X.shape[0], self.label)
        self.book.add(X, f, evaluations)
        return f

    def tell(self, X: np.ndarray, values: Any) -> None:
        self.opt.tell(X, values)

    def result(self, **common: Any):
        if not self.book.hist_e:
            raise TuningError(f"{self.label}: the optimiser stopped before asking for a single candidate")
        return self.book.result(**common)
