"""Tuning bounds and fixed parameters given by name or glob (``--bounds``, ``--fix``, ``[tuning]``).

A study tunes its decision variables within default bounds (gains [0, 2], an IPFC's T
[0.02, 2] s, each component's ``Param.bounds``).  A user changes them with

* a **bound** ``NAME=LO:HI``: the variable is tuned within ``[LO, HI]``;
* a **fixed value** ``NAME=VALUE``: the variable is not tuned and takes ``VALUE``;

where ``NAME`` is a decision-vector name (``area1.KI``, ``ipfc1.T``) or an
:func:`fnmatch.fnmatchcase` glob over them (``area*.KI``, ``ipfc*.T``).  Both come from
the command line (``agclab tune --bounds ... --fix ...``) or a TOML file's
``[tuning.bounds]`` / ``[tuning.fixed]`` tables; the command line overrides the file
name by name (:func:`resolve_inputs` takes the sources as layers, lowest first).

What is refused (:class:`~agclab.errors.BoundsError`, naming the parameter and what is
allowed): a pattern that matches no variable (with the closest names and all of them),
``LO >= HI``, a bound or a value outside the parameter's valid range (its declaration,
:class:`agclab.components.base.Param`: an IPFC's ``T`` must be > 0), a variable both
bounded and fixed in one source, and every variable fixed.  The text itself is parsed
at the boundary (:mod:`agclab.cli.common`, :mod:`agclab.config`).
"""

from __future__ import annotations

import difflib
import fnmatch
import math
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar, Mapping, Sequence

from agclab.errors import BoundsError

__all__ = ["BoundSpec", "FixSpec", "TuningInputs", "ResolvedInputs", "decision_params", "in_valid_range", "describe_valid_range",
           "resolve_inputs", "apply_inputs", "apply_to_studies", "request_args", "check_problem_values",
           "tuning_record"]

_GLOB = "*?["


class _Request:
    """A bound or a fixed value as requested: where it was given, for the messages."""

    #: how a request without an origin is quoted ("bounds 'area*.KI'")
    _QUOTED: ClassVar[str]

    @property
    def where(self) -> str:
        return self.origin or f"{self._QUOTED} {self.pattern!r}"


@dataclass(frozen=True)
class BoundSpec(_Request):
    """One requested bound: variables matching ``pattern`` tuned within ``[lower, upper]``.

    Parameters
    ----------
    pattern : str
        A decision-vector name or an ``fnmatch`` glob over them.
    lower, upper : float
        The bounds (finite, ``lower < upper``; checked by :func:`resolve_inputs`).
    origin : str
        Where it was given, as the messages quote it (``--bounds 'area*.KI=0:5'``).
    """

    pattern: str
    lower: float
    upper: float
    origin: str = ""
    _QUOTED: ClassVar[str] = "bounds"


@dataclass(frozen=True)
class FixSpec(_Request):
    """One requested fixed value: variables matching ``pattern`` are not tuned and take ``value``.

    Parameters
    ----------
    pattern : str
        A decision-vector name or an ``fnmatch`` glob over them.
    value : float
        The value (finite, inside the parameter's valid range).
    origin : str
        Where it was given, as the messages quote it (``--fix 'ipfc*.T=0.1'``).
    """

    pattern: str
    value: float
    origin: str = ""
    _QUOTED: ClassVar[str] = "fixed"


@dataclass(frozen=True)
class TuningInputs:
    """The bounds and fixed values of one source (a TOML file, or the command line)."""

    bounds: tuple[BoundSpec, ...] = ()
    fixed: tuple[FixSpec, ...] = ()

    def __bool__(self) -> bool:
        return bool(self.bounds or self.fixed)


@dataclass(frozen=True)
class ResolvedInputs:
    """Requests resolved against one problem's decision vector.

    Attributes
    ----------
    tune : tuple of str
        The tuned names, in decision-vector order.
    bounds : dict name -> (lower, upper)
        The requested bounds of tuned names.
    fixed : dict name -> float
        The requested fixed values (not tuned).
    unmatched : tuple of BoundSpec or FixSpec
        Requests that matched no variable of this problem.
    """

    tune: tuple[str, ...]
    bounds: dict = field(default_factory=dict)
    fixed: dict = field(default_factory=dict)
    unmatched: tuple = ()


def decision_params(compiled) -> dict[str, Any]:
    """The declaration (:class:`~agclab.components.base.Param`) of every decision variable of a
    compiled system, by its decision-vector name."""
    names = compiled.layout.names
    out: dict[str, Any] = {}
    for blk in compiled.blocks:
        for b in (blk, *blk.modifiers):
            decl = b.component.parameters()
            for pname, src in b.sources.items():
                if src[0] == "decision" and pname in decl:
                    out[names[int(src[1])]] = decl[pname]
    return out


def in_valid_range(param, value: float) -> bool:
    """Whether a finite ``value`` is inside ``param``'s valid range (``low``/``high``, open or closed)."""
    if param is None:
        return True
    if param.low is not None and not (value > param.low if param.low_open else value >= param.low):
        return False
    if param.high is not None and not (value < param.high if param.high_open else value <= param.high):
        return False
    return True


def describe_valid_range(param) -> str:
    """``> 0 (s, device time constant)``: the valid range with the unit and meaning."""
    what = ", ".join(t for t in (param.unit, param.info) if t)
    why = getattr(param, "why", "")
    if why:
        what = f"{what}; {why}" if what else why
    return param.describe_range() + (f" ({what})" if what else "")


def _match(pattern: str, names: Sequence[str]) -> list[str]:
    if pattern in names:
        return [pattern]
    if any(c in pattern for c in _GLOB):
        return [n for n in names if fnmatch.fnmatchcase(n, pattern)]
    return []


def _nothing_matched(spec, names: Sequence[str], what: str) -> BoundsError:
    lower = {n.lower(): n for n in names}
    close = [lower[c] for c in difflib.get_close_matches(spec.pattern.lower(), list(lower), n=3, cutoff=0.5)]
    hint = f"closest: {', '.join(close)}; " if close else ""
    return BoundsError(f"{spec.where}: {spec.pattern!r} matches no {what}; {hint}"
                       f"the decision variables are {', '.join(names)} (globs such as 'area*.KI' work)")


def _fmt(v: float) -> str:
    return f"{v:g}"


def resolve_inputs(compiled, layers: Sequence[TuningInputs], *, tune: Sequence[str] | None = None,
                   strict: bool = True) -> ResolvedInputs:
    """Resolve requested bounds and fixed values against a compiled system's decision vector.

    Parameters
    ----------
    compiled : agclab.compiled.CompiledSystem
    layers : sequence of TuningInputs
        The sources, lowest precedence first (the TOML file's ``[tuning]``, then the
        command line): a later source's request for a name replaces an earlier one's.
    tune : sequence of str, optional
        The names the problem tunes before these requests (default all); a bound of a
        name outside it is a request that does not apply to this problem.
    strict : bool
        Raise on a request that matches nothing (default); False lists it in
        ``unmatched`` (a study of several configurations checks that every request
        applies to one of them).

    Raises
    ------
    BoundsError
        ``LO >= HI``, a bound or value outside a parameter's valid range, a name both
        bounded and fixed in one source, every variable fixed, or (``strict``) a request
        that matches no variable.
    """
    lay = compiled.layout
    names = tuple(lay.names)
    base_tune = names if tune is None else tuple(n for n in names if n in set(tune))
    decl = decision_params(compiled)
    bounds: dict[str, tuple[float, float, BoundSpec]] = {}
    fixed: dict[str, tuple[float, FixSpec]] = {}
    unmatched: list = []
    for layer in layers:
        lf: dict[str, tuple[float, FixSpec]] = {}
        for spec in layer.fixed:
            v = float(spec.value)
            if not math.isfinite(v):
                raise BoundsError(f"{spec.where}: the value must be a finite number, got {spec.value!r}")
            hit = _match(spec.pattern, names)
            if not hit:
                unmatched.append(spec)
                continue
            for n in hit:
                p = decl.get(n)
                if not in_valid_range(p, v):
                    raise BoundsError(f"{spec.where}: {n} = {_fmt(v)} is outside its valid range {describe_valid_range(p)}; "
                                      f"give a value {p.describe_range()}")
                lf[n] = (v, spec)
        lb: dict[str, tuple[float, float, BoundSpec]] = {}
        for spec in layer.bounds:
            lo, hi = float(spec.lower), float(spec.upper)
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise BoundsError(f"{spec.where}: LO and HI must be finite numbers, got {spec.lower!r}:{spec.upper!r}")
            if lo >= hi:
                raise BoundsError(f"{spec.where}: the lower bound {_fmt(lo)} is not below the upper bound "
                                  f"{_fmt(hi)}; give LO < HI (NAME=LO:HI), or fix the parameter with NAME=VALUE")
            hit = _match(spec.pattern, names)
            if not hit:
                unmatched.append(spec)
                continue
            for n in hit:
                if n in lf:
                    raise BoundsError(f"{spec.where}: {n} is also fixed ({lf[n][1].where}); a parameter is "
                                      "either bounded (tuned) or fixed: drop one of the two")
                p = decl.get(n)
                for which, v in (("lower", lo), ("upper", hi)):
                    if not in_valid_range(p, v):
                        j = names.index(n)
                        raise BoundsError(
                            f"{spec.where}: {n}'s {which} bound {_fmt(v)} is outside its valid range "
                            f"{describe_valid_range(p)}; give bounds within {p.describe_range()} (default "
                            f"{_fmt(float(lay.lower[j]))}:{_fmt(float(lay.upper[j]))})")
                lb[n] = (lo, hi, spec)
        for n, f in lf.items():
            fixed[n] = f
            bounds.pop(n, None)
        for n, b in lb.items():
            bounds[n] = b
            fixed.pop(n, None)
    # bounds of names this problem does not tune (a study that fixes them itself)
    for n in [n for n in bounds if n not in base_tune]:
        spec = bounds.pop(n)[2]
        if strict:
            raise BoundsError(f"{spec.where}: {n} is not tuned in this study; bounds apply to tuned "
                              f"parameters: {', '.join(base_tune)}")
    for layer in layers:  # a bound whose every match this problem does not tune does not apply to it
        for spec in layer.bounds:
            hit = _match(spec.pattern, names)
            if hit and not any(n in base_tune for n in hit):
                unmatched.append(spec)
    if strict and unmatched:
        raise _nothing_matched(unmatched[0], names, "decision variable of this study")
    new_tune = tuple(n for n in base_tune if n not in fixed)
    if not new_tune and base_tune:
        last = next(s for _, s in reversed(list(fixed.values())))
        raise BoundsError(f"{last.where}: every tuned parameter would be fixed ({', '.join(base_tune)}); "
                          "leave at least one to tune")
    return ResolvedInputs(tune=new_tune, bounds={n: (b[0], b[1]) for n, b in bounds.items()},
                          fixed={n: f[0] for n, f in fixed.items()}, unmatched=tuple(unmatched))


def apply_inputs(problem, layers: Sequence[TuningInputs], *, strict: bool = True):
    """``(problem with the requests applied, resolved requests)``.

    The problem keeps what it tunes and fixes already (a study's own subset); fixed names
    leave the tuned set, bounds replace the defaults.  ``layers`` empty (or all empty)
    returns the problem unchanged.
    """
    if not any(layers):
        return problem, ResolvedInputs(tune=tuple(problem.names))
    r = resolve_inputs(problem.compiled, layers, tune=problem.names, strict=strict)
    names = problem.compiled.layout.names
    old_fixed = {n: float(problem.base[names.index(n)]) for n in names if n not in problem.names}
    old_bounds = dict(problem.bounds or {})
    requested = tuple(s.where for layer in layers for s in (*layer.bounds, *layer.fixed))
    new = replace(problem, tune=r.tune,
                  bounds={**{n: b for n, b in old_bounds.items() if n in r.tune}, **r.bounds},
                  fixed={**old_fixed, **r.fixed}, requested=tuple(problem.requested) + requested)
    return new, r


def check_problem_values(compiled, bounds: Mapping[str, tuple[float, float]], fixed: Mapping[str, float]) -> None:
    """Refuse bounds and fixed values outside their parameters' valid ranges (the Python API's
    check; :func:`resolve_inputs` makes the same one with the command line's wording)."""
    decl = decision_params(compiled)
    for n, (lo, hi) in bounds.items():
        p = decl.get(n)
        for which, v in (("lower", lo), ("upper", hi)):
            if not in_valid_range(p, float(v)):
                raise BoundsError(f"bounds: {n!r} {which} bound {_fmt(float(v))} is outside its valid range "
                                  f"{describe_valid_range(p)}; give bounds within {p.describe_range()}")
    for n, v in fixed.items():
        p = decl.get(n)
        if not in_valid_range(p, float(v)):
            raise BoundsError(f"fixed: {n!r} = {_fmt(float(v))} is outside its valid range {describe_valid_range(p)}; "
                              f"give a value {p.describe_range()}")


def tuning_record(desc: Mapping[str, Any]) -> dict[str, Any]:
    """What a study's files record of its bounds and fixed values, from a problem description
    (:meth:`TuningProblem.describe`): ``{"bounds": {name: [lo, hi]} of every tuned name,
    "fixed": {name: value} of every untuned one}``."""
    names = list(desc.get("names") or ())
    lo, hi = list(desc.get("lower") or ()), list(desc.get("upper") or ())
    return {"bounds": {n: [float(a), float(b)] for n, a, b in zip(names, lo, hi)},
            "fixed": {n: float(v) for n, v in dict(desc.get("fixed") or {}).items()}}


def apply_to_studies(problems: Mapping[str, Any], inputs: TuningInputs) -> dict[str, Any]:
    """Apply one source of requests to every configuration of a study of several
    (``agclab reproduce``, ``catalogue-study``): a request applies where it matches (an
    ``area*.KI`` bound does nothing to an FPID), and must match in at least one of them.

    Returns the problems by key, with the requests applied; raises :class:`BoundsError`
    as :func:`resolve_inputs` does, and for a request that matches in no configuration.
    """
    if not inputs:
        return dict(problems)
    out, missing, names = {}, None, []
    for key, pr in problems.items():
        new, r = apply_inputs(pr, [inputs], strict=False)
        out[key] = new
        ids = {id(s) for s in r.unmatched}
        missing = ids if missing is None else missing & ids
        names += [n for n in pr.compiled.layout.names if n not in names]
    if missing:
        spec = next(s for s in (*inputs.bounds, *inputs.fixed) if id(s) in missing)
        raise _nothing_matched(spec, names, "decision variable of any configuration of this study")
    return out


def request_args(inputs: TuningInputs) -> list[str]:
    """The command-line arguments that give ``inputs`` (``--bounds area*.KI=0:5 --fix ...``)."""
    a: list[str] = []
    for b in inputs.bounds:
        a += ["--bounds", f"{b.pattern}={b.lower!r}:{b.upper!r}"]
    for f in inputs.fixed:
        a += ["--fix", f"{f.pattern}={f.value!r}"]
    return a
