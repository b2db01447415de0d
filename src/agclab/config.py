"""Load and validate system descriptions from TOML.

Schema (every key is checked; unknown keys are errors)::

    name = "my-system"                # optional, default: the file's stem

    [[areas]]                         # one table per area, in order (area1, area2, ...)
    name = "area1"                    # optional, default "areaN"
    Kp = 120.0                        # power-system gain, Hz/pu          (> 0)
    Tp = 20.0                         # power-system time constant, s     (> 0)
    B = 0.425                         # frequency bias, pu/Hz             (> 0)
    Pr = 2000.0                       # rated capacity, MW                (> 0)
    delay = 0.0                       # AGC communication delay, s        (>= 0)
    # either a single unit given inline (kind defaults to "reheat"):
    unit = "reheat"                   # reheat | nonreheat | hydro | gas
    Tg = 0.08                         # ... and that kind's parameters, grc, deadband
    # or several units:
    [[areas.units]]
    kind = "reheat"
    participation = 0.6               # the area's factors sum to 1
    Tg = 0.08
    grc = 0.0005                      # optional, pu/s; true = the kind's default
                                      # (3 %/min reheat, 10 %/min non-reheat, 270 %/min hydro)
    deadband = 0.0005                 # optional, backlash pu

    [[lines]]
    from = "area1"                    # area name (or 1-based number)
    to = "area2"
    T = 0.0866                        # synchronizing coefficient, pu     (> 0)

    [[facts]]
    name = "ipfc1"
    kind = "ipfc"                     # ipfc | tcsc | sssc | tcps | upfc
    line = ["area1", "area2"]         # the line it sits on (its two ends)
    src = "area1"                     # the area whose df drives it (an end of the line)
    T = 0.5                           # default parameters when not tuned
    ka = 1.0
    kb = 1.0
    gain = 1.0

    [[storage]]                       # energy storage in an area (several per area allowed)
    kind = "rfb"                      # bess | smes | rfb | ces (or file.py:Class)
    area = "area1"                    # area name or number
    name = "rfb1"                     # optional: kind + its number among that kind
    K = 0.3                           # default gain (tuned when in the loop), pu/Hz or pu/pu
    T = 0.1                           # default time constant, s
    Pmax = 0.05                       # optional power limit, pu of the area (0: none)
    input = "df"                      # "df" (default) or "ace"

    [[sources]]                       # renewable sources
    kind = "wind"                     # wind | pv (or file.py:Class)
    area = "area1"
    name = "wind1"                    # optional: kind + its number among that kind
    penetration = 0.1                 # rating / area capacity (or MW = 200)
    T = 1.5                           # s;  K = 1.0
      [sources.series]                # the available power, pu of the rating
      model = "ou"                    # "ou" (default) or "csv"
      mean = 0.6                      # ou: mean level (the value at t = 0)
      sigma = 0.1                     # ou: stationary standard deviation
      tau = 5.0                       # ou: correlation time, s
      step = 0.1                      # ou: sampling grid, s
      seed = 1                        # ou: default the source's number in [[sources]]
      # file = "wind.csv"             # csv: header, then time (s), value rows

    step_load = [0.1, 0.0]            # optional top-level key: the study's step, pu per area
    agc_period = 2.0                  # optional: the AGC cycle, s (default 0: continuous AGC);
                                      # a whole multiple of dt (docs/sampled-agc.md)

    [regulation]                      # optional: the --load regulation disturbance (pu, s)
    drift_sigma = 0.01                # slow OU drift: stationary std, pu of the area's rating
    drift_tau = 600.0                 #   and correlation time, s
    fast_sigma = 0.002                # fast OU fluctuation: std, pu
    fast_tau = 20.0                   #   and correlation time, s
    step_sigma = 0.005                # random steps: std of a step, pu
    step_interval = 300.0             #   mean time between steps (Poisson arrivals), s
    sample = 2.0                      # the grid the series is sampled on, s

    [output]                          # optional: how results are reported
    units = "mw"                      # "pu" (default) or "mw"; simulate --units overrides

    [tuning.bounds]                   # optional: tuning bounds by name or glob, [LO, HI]
    "area*.KI" = [0.0, 5.0]
    [tuning.fixed]                    # optional: parameters held at a value, not tuned
    "ipfc*.T" = 0.1

Every error names the file, the field, the bad value and what is allowed.  Entries of an
array of tables are counted from 1 and carry their name (``areas[2] (south).Tg``,
``lines[1] (north-south).T``, ``areas[2] (south).units[1] (hydro).Tw``); an unknown key is
named with the closest allowed one and the keys of that kind; every error of a file is
reported at once, up to :data:`MAX_ERRORS`, in one :class:`~agclab.errors.ConfigError`
(docs/toml.md, "Error messages").
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from .errors import ConfigError
from .model import UNIT_DEFAULTS, Area, FactsDevice, System, TieLine, Unit

__all__ = ["load_system", "system_from_dict", "load_tuning", "tuning_from_dict", "load_output_units",
           "output_units_from_dict"]

_TOP = {"name", "areas", "lines", "facts", "description", "storage", "sources", "step_load", "tuning",
        "output", "agc_period", "regulation"}
_TUNING = {"bounds", "fixed"}
_OUTPUT = {"units"}
_AREA = {"name", "Kp", "Tp", "B", "Pr", "delay", "units", "unit", "participation", "grc", "deadband",
         "controller"}
_UNIT = {"kind", "participation", "grc", "deadband"}
_LINE = {"from", "to", "T"}
#: a [[facts]] table's own keys, and the parameters the device takes as keywords
_FACTS_KEYS = {"name", "kind", "line", "src"}
_FACTS_PARAMS = {"T", "ka", "kb", "gain"}
_DEVICE = {"name", "kind", "area"}
_OU_KEYS = {"model", "mean", "sigma", "tau", "step", "seed", "low", "high"}
_CSV_KEYS = {"model", "file"}
_ALL_UNIT_PARAMS = set().union(*(set(d) for d in UNIT_DEFAULTS.values()))


#: Largest system description read (a thousand-area system is about 1 MB of TOML).
MAX_CONFIG_BYTES = 64 << 20


def load_system(path: str | Path) -> System:
    """Read a TOML system description; raise :class:`ConfigError` naming the problem."""
    p = Path(path)
    return system_from_dict(_read_toml(p), source=str(p), default_name=p.stem)


def _read_toml(path: str | Path) -> dict:
    from ._io import read_bytes_limited

    p = Path(path)
    raw = read_bytes_limited(p, "system description", MAX_CONFIG_BYTES, ConfigError)
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise ConfigError("not UTF-8 text", source=str(p)) from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"not valid TOML: {e}", source=str(p)) from None
    except RecursionError:
        raise ConfigError("not valid TOML: nested too deeply", source=str(p)) from None


def load_tuning(path: str | Path):
    """The ``[tuning]`` table of a TOML file as :class:`~agclab.tuning.bounds.TuningInputs`
    (empty when the file has none); :class:`ConfigError` naming the problem."""
    return tuning_from_dict(_read_toml(path), source=str(path))


def load_output_units(path: str | Path):
    """The ``[output]`` table's ``units`` of a TOML file as :class:`~agclab.units.Units`, or
    None when the file does not set it; :class:`ConfigError` naming the problem."""
    return output_units_from_dict(_read_toml(path), source=str(path))


def output_units_from_dict(data: dict, source: str | None = None):
    """``[output] units = "pu" | "mw"`` of parsed TOML as :class:`~agclab.units.Units` (None if absent)."""
    from .units import Units

    o = data.get("output") if isinstance(data, dict) else None
    if o is None:
        return None
    _check_keys(o, _OUTPUT, "output", source)
    if "units" not in o:
        return None
    v = o["units"]
    if not (isinstance(v, str) and v.strip().lower() in {u.value for u in Units}):
        raise ConfigError(f"expected \"pu\" (per unit of each area's rating) or \"mw\" (MW from each area's "
                          f"Pr), got {v!r}", source=source, field="output.units")
    return Units.parse(v)


def _key_text(k: str) -> str:
    """A TOML key as written in a dotted path (quoted when it is not a bare key)."""
    import re

    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else '"' + k.replace('"', '\\"') + '"'


# ----------------------------------------------------------------------------- collecting errors
#: Most errors reported from one file at once (the rest show on the next load).
MAX_ERRORS = 20


class _Stop(Exception):
    """Reading ends here: the error limit is reached, or the errors so far make later
    checks guesses (not a ConfigError, so that no ``except ConfigError`` on the way up
    collects it as one more error)."""


class _Errors:
    """The errors of one description, collected so that all are reported at once."""

    def __init__(self, src: str | None, limit: int = MAX_ERRORS):
        self.src = src
        self.limit = limit
        self.items: list[ConfigError] = []

    def __len__(self) -> int:
        return len(self.items)

    def add(self, e: ConfigError) -> None:
        for one in (e.errors or (e,)):
            self.items.append(ConfigError(one.detail, source=self.src, field=one.field))
            if len(self.items) >= self.limit:
                raise _Stop

    def attempt(self, fn, *args, **kw):
        """``fn(*args, **kw)``, or :data:`_BAD` when it raised a ConfigError (collected)."""
        try:
            return fn(*args, **kw)
        except ConfigError as e:
            self.add(e)
            return _BAD

    def error(self) -> ConfigError:
        return ConfigError.collected(self.items, source=self.src, limit=self.limit)

    def check(self) -> None:
        """Raise the collected errors, if any."""
        if self.items:
            raise self.error()


_BAD = object()  # what a check that failed returns (its error collected)


def _collecting(fn, src: str | None):
    """Run ``fn(errs)`` with a fresh collector; raise what it collected (all of it, up to
    the limit; an error raised rather than collected ends the reading and joins them)."""
    errs = _Errors(src)
    try:
        out = fn(errs)
    except _Stop:
        raise errs.error() from None
    except ConfigError as e:
        try:
            errs.add(e)
        except _Stop:
            pass
        raise errs.error() from None
    errs.check()
    return out


def _entry(table: str, k: int, label: Any = None) -> str:
    """How a message names the ``k``-th (0-based) table of an array of tables: 1-based,
    with the entry's name (an area's or device's name, a line's two ends, a unit's kind)
    in parentheses when it has one: ``areas[2] (south)``, ``lines[1] (north-south)``."""
    text = f"{table}[{k + 1}]"
    if isinstance(label, str) and label:
        text += f" ({label})"
    return text


def _closest(key: Any, allowed) -> str | None:
    """The allowed key closest to a mistyped one (the same but for case, else difflib's)."""
    import difflib

    key = str(key)
    for a in sorted(allowed):
        if a.lower() == key.lower():
            return a
    close = difflib.get_close_matches(key, sorted(allowed), n=1, cutoff=0.6)
    return close[0] if close else None


def _unknown_key(key: Any, allowed, fld: str, src: str | None, what: str = "") -> ConfigError:
    """``unknown key 'Ttt'; did you mean 'Tt'? allowed for kind 'reheat': ...``."""
    close = _closest(key, allowed)
    hint = f"; did you mean {close!r}?" if close else ";"
    return ConfigError(f"unknown key {key!r}{hint} allowed{what}: {', '.join(sorted(allowed))}",
                       source=src, field=fld)


# ----------------------------------------------------------------------------- [tuning]
def tuning_from_dict(data: dict, source: str | None = None):
    """The ``[tuning]`` table (``bounds``: NAME = [LO, HI], ``fixed``: NAME = VALUE, NAME a
    decision-vector name or a glob over them) of parsed TOML, checked for its shape; the names
    and ranges are checked against a problem by :func:`agclab.tuning.bounds.resolve_inputs`.
    Every error of the table is reported (one :class:`ConfigError`)."""
    return _collecting(lambda errs: _tuning(data, source, errs), source)


def _tuning(data: dict, src: str | None, errs: _Errors):
    from .tuning.bounds import BoundSpec, FixSpec, TuningInputs

    t = data.get("tuning") if isinstance(data, dict) else None
    if t is None:
        return TuningInputs()
    _check_keys(t, _TUNING, "tuning", src, errs)
    bounds, fixed = [], []

    def entries(table: str, what: str):
        """``(key, value, field, origin)`` of the ``[tuning.<table>]`` table (a refusal if it is not one)."""
        got = t.get(table, {})
        if not isinstance(got, dict):
            errs.add(ConfigError(f"expected a table of {what}, got {got!r}", source=src, field=f"tuning.{table}"))
            got = {}
        for k, v in got.items():
            fld = f"tuning.{table}.{_key_text(k)}"
            yield k, v, fld, (f"{src}: {fld}" if src else fld)

    for k, v, fld, origin in entries("bounds", "NAME = [LO, HI]"):
        if not (isinstance(v, list) and len(v) == 2):
            errs.add(ConfigError(f"expected [LO, HI] (two numbers), got {v!r}", source=src, field=fld))
            continue
        lo, hi = errs.attempt(_num, v[0], fld + "[1]", src), errs.attempt(_num, v[1], fld + "[2]", src)
        if lo is not _BAD and hi is not _BAD:
            bounds.append(BoundSpec(k, lo, hi, origin))
    for k, v, fld, origin in entries("fixed", "NAME = VALUE"):
        val = errs.attempt(_num, v, fld, src)
        if val is not _BAD:
            fixed.append(FixSpec(k, val, origin))
    return TuningInputs(bounds=tuple(bounds), fixed=tuple(fixed))


# ----------------------------------------------------------------------------- checks
def _num(v: Any, fld: str, src: str | None) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(f"expected a number, got {v!r}", source=src, field=fld)
    return float(v)


def _check_keys(d: Any, allowed: set[str], fld: str, src: str | None, errs: _Errors | None = None,
                what: str = "", also: set[str] = frozenset()) -> dict:
    """``d`` if it is a table; each key outside ``allowed | also`` is an error (collected in
    ``errs``, or raised together without it).  ``what`` qualifies the list of allowed keys
    (`` for kind 'reheat'``); ``also``: keys accepted here but checked elsewhere."""
    if not isinstance(d, dict):
        raise ConfigError(f"expected a table, got {d!r}", source=src, field=fld)
    found = [_unknown_key(k, allowed, fld, src, what) for k in d if k not in allowed and k not in also]
    if found:
        if errs is None:
            raise ConfigError.collected(found, source=src)
        for e in found:
            errs.add(e)
    return d


def _wrap(fn, fld: str | None, src: str | None):
    """Run a model constructor, re-raising its ConfigError with file and field context
    (``fld`` None: the constructor's own field is already the path from the top)."""
    try:
        return fn()
    except ConfigError as e:
        if fld is None:
            raise ConfigError(e.detail, source=src, field=e.field) from None
        inner = f".{e.field}" if e.field else ""
        raise ConfigError(e.detail, source=src, field=fld + inner) from None


def _kind(d: dict, key: str, role, default, fld: str, src: str | None) -> type:
    """A component kind from a config: the class a registry name (``"reheat"``, a plugin's,
    ``"file.py:Class"`` relative to the config's folder) names."""
    from .components.registry import resolve
    from .errors import ComponentError

    if not isinstance(d, dict):
        raise ConfigError(f"expected a table, got {d!r}", source=src, field=fld)
    text = d.get(key, default)
    if not isinstance(text, str) or not text:
        raise ConfigError(f"expected a name such as {default!r} or 'file.py:ClassName', got {text!r}",
                          source=src, field=f"{fld}.{key}")
    where, colon, cls = text.rpartition(":")
    if colon and (where.endswith(".py") or "/" in where) and src and not Path(where).is_absolute():
        base = Path(src).parent
        text = f"{base / where}:{cls}"
    try:
        return resolve(role, text)
    except ComponentError as e:
        raise ConfigError(str(e), source=src, field=f"{fld}.{key}") from None


def _kind_text(d: Any, key: str, default: str) -> str | None:
    """A table's kind as written (for labels and messages), None when it is no name."""
    text = d.get(key, default) if isinstance(d, dict) else None
    if not (isinstance(text, str) and text):
        return None
    where, colon, cls = text.rpartition(":")
    if colon and where.endswith(".py"):   # a user's class: its file's name, not the whole path
        return f"{Path(where).name}:{cls}"
    return text


_UNIT_EXTRA = ("participation", "grc", "deadband")


def _unit(d: dict, fld: str, src: str | None, errs: _Errors, kind_key: str = "kind", kind=None) -> Unit | object:
    """A Unit from a ``[[areas.units]]`` table (its keys checked here) or from an area's
    inline unit keys (``kind_key="unit"``, ``kind`` resolved and the keys checked by the
    area); :data:`_BAD` when an error was collected."""
    from .components.base import Role
    from .model import kind_label, unit_class

    n0 = len(errs)
    if kind is None:
        kind = _kind(d, kind_key, Role.UNIT, "reheat", fld, src)
        allowed = set(unit_class(kind).declared_parameters())
        _check_keys(d, allowed | {kind_key, *_UNIT_EXTRA}, fld, src, errs,
                    what=f" for kind {_kind_text(d, kind_key, 'reheat')!r}")
    else:
        allowed = set(unit_class(kind).declared_parameters())
    params = {}
    for k, v in d.items():
        if k in allowed:
            val = errs.attempt(_num, v, f"{fld}.{k}", src)
            if val is not _BAD:
                params[k] = val
    kw = {"kind": kind, "params": params}
    for k in _UNIT_EXTRA:
        if k in d:
            if k == "grc" and isinstance(d[k], bool):
                if d[k]:
                    from .nonlinear import GRC_DEFAULTS

                    name = kind_label(kind)
                    if name not in GRC_DEFAULTS:
                        errs.add(ConfigError(f"no default GRC for a {name} unit; give the rate in pu/s",
                                             source=src, field=f"{fld}.grc"))
                        continue
                    kw[k] = GRC_DEFAULTS[name]
                continue
            val = errs.attempt(_num, d[k], f"{fld}.{k}", src)
            if val is not _BAD:
                kw[k] = val
    if len(errs) > n0:
        return _BAD
    return _wrap(lambda: Unit(**kw), fld, src)


def _flc(d: Any, fld: str, src: str | None):
    """An FLC from ``[areas.controller.flc]``: set counts or explicit sets, and rules."""
    from .components.fuzzy import FLC, MembershipSet, uniform_rules

    _check_keys(d, {"mf", "shape", "e1", "e2", "y", "rules"}, fld, src)
    shape = d.get("shape", "triangular")
    if shape not in ("triangular", "trapezoidal"):
        raise ConfigError(f"unknown shape {shape!r}; allowed: 'triangular', 'trapezoidal'", source=src,
                          field=f"{fld}.shape")
    mf = d.get("mf", 5)
    counts = mf if isinstance(mf, list) else [mf, mf, mf]
    if len(counts) != 3 or not all(isinstance(c, int) and not isinstance(c, bool) and c >= 2 for c in counts):
        raise ConfigError(f"expected the number of membership functions (an integer >= 2, e.g. 3, 5 "
                          f"or 7) or three of them [e1, e2, y], got {mf!r}", source=src, field=f"{fld}.mf")

    def mset(key, n):
        if key in d:
            v = d[key]
            if not (isinstance(v, list) and all(isinstance(m, list) for m in v)):
                raise ConfigError("expected a list of membership functions, each [left, peak, right] or "
                                  "[left, top-left, top-right, right]", source=src, field=f"{fld}.{key}")
            return _wrap(lambda: MembershipSet(tuple(tuple(m) for m in v)), f"{fld}.{key}", src)
        if shape == "triangular" and n == 5:
            return MembershipSet.symmetric5(0.5)
        return _wrap(lambda: MembershipSet.uniform(n, shape), f"{fld}.{key}", src)

    e1, e2, y = mset("e1", counts[0]), mset("e2", counts[1]), mset("y", counts[2])
    if "rules" in d:
        rules = d["rules"]
        if not (isinstance(rules, list) and all(isinstance(r, list) for r in rules)
                and all(isinstance(v, int) and not isinstance(v, bool) for r in rules for v in r)):
            raise ConfigError("expected a table of integers (output set of each rule, -1 for none), one "
                              "row per set of e1", source=src, field=f"{fld}.rules")
    elif (e1.n, e2.n, y.n) == (5, 5, 5):
        from .components.fuzzy import PAPER_RULES

        rules = PAPER_RULES
    else:
        rules = uniform_rules(e1.n, e2.n, y.n)
    return _wrap(lambda: FLC(e1, e2, y, tuple(tuple(r) for r in rules)), fld, src)


def _controller(d: Any, fld: str, src: str | None, errs: _Errors):
    """A ControllerSpec from ``[areas.controller]``: ``kind`` and the component's options;
    :data:`_BAD` when an error was collected."""
    from .components.base import Role
    from .controllers import ControllerSpec
    from .errors import OptionError

    if not isinstance(d, dict):
        raise ConfigError(f"expected a table, got {d!r}", source=src, field=fld)
    cls = kind = _kind(d, "kind", Role.CONTROLLER, "fpid", fld, src)
    params = cls.declared_parameters()
    opts = cls.declared_options()
    allowed = {"kind"} | set(params) | set(opts)
    n0 = len(errs)
    _check_keys(d, allowed, fld, src, errs, what=f" for kind {_kind_text(d, 'kind', 'fpid')!r}")
    named: dict[str, Any] = {}
    for k, v in d.items():
        if k == "kind" or k not in allowed:
            continue
        if k in params:
            val = errs.attempt(_wrap, lambda k=k, v=v: params[k].check(v, k), fld, src)
        elif k == "flc":
            val = errs.attempt(_flc, v, f"{fld}.flc", src)
        else:
            val = errs.attempt(_wrap, lambda k=k, v=v: opts[k].parse(v, k), fld, src)
        if val is _BAD:
            continue
        named[k] = val
    if len(errs) > n0:
        return _BAD
    try:
        return ControllerSpec(kind, options=named)
    except OptionError as e:
        raise ConfigError(str(e), source=src, field=fld) from None


def _area_ref(v: Any, names: list, fld: str, src: str | None) -> int:
    """The 0-based index of the area a name or 1-based number refers to."""
    if isinstance(v, int) and not isinstance(v, bool):
        if 1 <= v <= len(names):
            return v - 1
        raise ConfigError(f"area number {v} out of range 1..{len(names)}", source=src, field=fld)
    if isinstance(v, str):
        if v in names:
            return names.index(v)
        known = ", ".join(n for n in names if isinstance(n, str))
        raise ConfigError(f"names area {v!r}, which does not exist; areas: {known}", source=src, field=fld)
    raise ConfigError(f"expected an area name or number, got {v!r}", source=src, field=fld)


def _ref_label(v: Any, names: list) -> str | None:
    """The name of the area ``v`` refers to (None when it refers to none)."""
    try:
        n = names[_area_ref(v, names, "", None)]
    except ConfigError:
        return None
    return n if isinstance(n, str) else None


def system_from_dict(data: dict, source: str | None = None, default_name: str = "system") -> System:
    """Build a :class:`System` from parsed TOML (or any nested dict), validating every field.

    Every error found is reported, up to :data:`MAX_ERRORS`: one :class:`ConfigError`
    whose message is the error itself when there is one, else ``N errors:`` and one
    indented line per error (its :attr:`~agclab.errors.ConfigError.errors` hold them).
    An error that leaves the rest unreadable (no ``[[areas]]``, a top level that is no
    table) ends the reading at once.  Entries of arrays of tables are named 1-based with
    their name: ``areas[2] (south).Tg``, ``lines[1] (north-south).T``.
    """
    return _collecting(lambda errs: _system(data, source, default_name, errs), source)


def _system(data: dict, src: str | None, default_name: str, errs: _Errors) -> System | object:
    _check_keys(data, _TOP, "(top level)", src, errs)
    _tuning(data, src, errs)  # its shape (the names are checked against the problem tuned)
    errs.attempt(output_units_from_dict, data, src)
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        errs.add(ConfigError(f"expected a non-empty string, got {name!r}", source=src, field="name"))
    if "description" in data and not isinstance(data["description"], str):
        errs.add(ConfigError(f"expected a string, got {data['description']!r}", source=src, field="description"))
    areas_raw = data.get("areas")
    if not isinstance(areas_raw, list) or not areas_raw:
        raise ConfigError("at least one [[areas]] table is required", source=src, field="areas")
    labels: dict[tuple[str, int], str] = {}   # ("facts", 0) -> "facts[1] (ipfc1)", for the System's errors
    areas, names = [], []
    for i, ad in enumerate(areas_raw):
        aname = ad.get("name", f"area{i + 1}") if isinstance(ad, dict) else None
        if isinstance(aname, str) and aname:
            if aname in names:
                errs.add(ConfigError(f"area names must be unique: {aname!r} is also "
                                     f"{_entry('areas', names.index(aname), aname)}",
                                     source=src, field=f"{_entry('areas', i, aname)}.name"))
            names.append(aname)
        else:
            names.append(None)
        fld = labels["areas", i] = _entry("areas", i, names[-1])
        areas.append(errs.attempt(_area, ad, i, fld, src, errs))
    if None in names or len(set(names)) < len(names):
        raise _Stop   # an area without a name of its own: references to areas would be guesses

    pairs: dict = {}    # the lines' ends -> the line's 0-based number (None: a line whose ends are unknown)
    lines, known = [], set()
    lines_raw = data.get("lines", [])
    if not isinstance(lines_raw, list):
        errs.add(ConfigError("expected an array of [[lines]] tables", source=src, field="lines"))
        lines_raw = []
        pairs[None] = True   # the lines are not known: "no line between" would be a guess
    for k, ld in enumerate(lines_raw):
        ends = None
        if isinstance(ld, dict):
            ends = [_ref_label(ld.get(e), names) for e in ("from", "to")]
        fld = labels["lines", k] = _entry("lines", k, "-".join(ends) if ends and all(ends) else None)
        lines.append(errs.attempt(_line, ld, k, fld, names, pairs, known, labels, src, errs))
    if len(known) < len(lines):
        pairs[None] = True   # a line whose ends are unknown: "no line between" would be a guess

    facts = []
    facts_raw = data.get("facts", [])
    if not isinstance(facts_raw, list):
        errs.add(ConfigError("expected an array of [[facts]] tables", source=src, field="facts"))
        facts_raw = []
    for k, fd in enumerate(facts_raw):
        facts.append(errs.attempt(_facts, fd, k, names, pairs, labels, src, errs))
    storage = _storage(data.get("storage", []), areas, names, labels, src, errs)
    sources = _sources(data.get("sources", []), areas, names, labels, src, errs)
    step = data.get("step_load")
    if step is not None:
        if not (isinstance(step, list) and len(step) == len(areas)):
            errs.add(ConfigError(f"expected one step per area ({len(areas)} numbers, pu), got {step!r}",
                                 source=src, field="step_load"))
        else:
            step = tuple(errs.attempt(_num, v, _entry("step_load", k, names[k]), src) for k, v in enumerate(step))
    agc = errs.attempt(_agc_period, data.get("agc_period", 0.0), src)
    regulation = errs.attempt(_regulation, data.get("regulation"), src)
    if len(errs):
        return _BAD
    try:
        return System(name=name, areas=tuple(areas), lines=tuple(lines), facts=tuple(facts),
                      storage=storage, sources=sources, step_load=step, agc_period=agc,
                      regulation=regulation)
    except ConfigError as e:
        raise ConfigError(e.detail, source=src, field=_toml_field(e.field, labels)) from None


def _toml_field(field: str | None, labels: dict) -> str | None:
    """A :class:`System`'s field path (0-based ``facts[1].name``) as the file's entries are
    named (``facts[2] (ipfc2).name``)."""
    import re

    if not field:
        return field
    m = re.match(r"(\w+)\[(\d+)\]", field)
    if m and (m[1], int(m[2])) in labels:
        return labels[m[1], int(m[2])] + field[m.end():]
    return field


def _area(ad: Any, i: int, fld: str, src: str | None, errs: _Errors) -> Area | object:
    """The ``i``-th ``[[areas]]`` table as an Area; :data:`_BAD` when an error was collected."""
    from .components.base import Role
    from .model import unit_class

    if not isinstance(ad, dict):
        raise ConfigError(f"expected a table, got {ad!r}", source=src, field=fld)
    n0 = len(errs)
    own = _AREA - {"unit", *_UNIT_EXTRA}
    inline = set(ad) & (_ALL_UNIT_PARAMS | {"unit", *_UNIT_EXTRA})
    kind = None
    if "units" in ad:
        # inline unit keys are the error below, not unknown keys
        _check_keys(ad, own, fld, src, errs, what=" for an area with [[areas.units]]",
                    also=_ALL_UNIT_PARAMS | {"unit", *_UNIT_EXTRA})
    else:
        kind = errs.attempt(_kind, ad, "unit", Role.UNIT, "reheat", fld, src)
        if kind is not _BAD:   # (else the unit's keys cannot be told from unknown ones)
            unit_params = set(unit_class(kind).declared_parameters())
            inline = set(ad) & (unit_params | {"unit", *_UNIT_EXTRA})
            _check_keys(ad, own | unit_params | {"unit", *_UNIT_EXTRA}, fld, src, errs,
                        what=f" for an area with a unit of kind {_kind_text(ad, 'unit', 'reheat')!r}")
    aname = ad.get("name", f"area{i + 1}")
    if not isinstance(aname, str) or not aname:
        errs.add(ConfigError(f"expected a non-empty string, got {aname!r}", source=src, field=f"{fld}.name"))
    units = []
    if "units" in ad:
        if inline:
            errs.add(ConfigError(
                f"give either [[areas.units]] tables or inline unit keys, not both "
                f"(inline: {', '.join(sorted(inline))})", source=src, field=fld))
        ul = ad["units"]
        if not isinstance(ul, list) or not ul:
            errs.add(ConfigError("expected a non-empty array of unit tables", source=src, field=f"{fld}.units"))
            ul = []
        for k, ud in enumerate(ul):
            ufld = f"{fld}.{_entry('units', k, _kind_text(ud, 'kind', 'reheat'))}"
            if not isinstance(ud, dict):
                errs.add(ConfigError(f"expected a table, got {ud!r}", source=src, field=ufld))
                continue
            units.append(errs.attempt(_unit, ud, ufld, src, errs))
    elif kind is not _BAD:
        ud = {k: v for k, v in ad.items() if k in inline}
        units = [errs.attempt(_unit, ud, fld, src, errs, kind_key="unit", kind=kind)]
    kw = {"name": aname, "units": tuple(units)}
    if "controller" in ad:
        kw["controller"] = errs.attempt(_controller, ad["controller"], f"{fld}.controller", src, errs)
    for k in ("Kp", "Tp", "B", "Pr", "delay"):
        if k in ad:
            kw[k] = errs.attempt(_num, ad[k], f"{fld}.{k}", src)
    if len(errs) > n0:
        return _BAD
    return _wrap(lambda: Area(**kw), fld, src)


def _line(ld: Any, k: int, fld: str, names: list, pairs: dict, known: set, labels: dict, src: str | None,
          errs: _Errors) -> TieLine | object:
    """The ``k``-th ``[[lines]]`` table as a TieLine; :data:`_BAD` when an error was collected.
    ``pairs`` gains the line's ends (unless another line has them), ``known`` its number
    when its ends are two different areas."""
    n0 = len(errs)
    _check_keys(ld, _LINE, fld, src, errs)
    ends = []
    for req in ("from", "to"):
        if req not in ld:
            errs.add(ConfigError(f"missing key {req!r} (an area name)", source=src, field=fld))
        else:
            ends.append(errs.attempt(_area_ref, ld[req], names, f"{fld}.{req}", src))
    if len(ends) == 2 and _BAD not in ends:
        a, b = ends
        if a == b:
            errs.add(ConfigError(f"a line must join two different areas, got {ld['from']!r} twice",
                                 source=src, field=fld))
        else:
            pair = frozenset((a, b))
            known.add(k)
            if pair in pairs:
                errs.add(ConfigError(f"duplicate line between {names[a]} and {names[b]} (also "
                                     f"{labels['lines', pairs[pair]]})", source=src, field=fld))
            else:
                pairs[pair] = k
    kw = {"a": ends[0] if ends else None, "b": ends[-1] if ends else None}
    if "T" in ld:
        kw["T"] = errs.attempt(_num, ld["T"], f"{fld}.T", src)
    if len(errs) > n0:
        return _BAD
    return _wrap(lambda: TieLine(**kw), fld, src)


def _agc_period(v: Any, src: str | None) -> float:
    """The top-level ``agc_period`` (s, >= 0; 0: continuous AGC)."""
    agc = _num(v, "agc_period", src)
    if agc < 0:
        raise ConfigError(f"expected the AGC cycle in seconds >= 0 (0: continuous AGC), got {agc!r}",
                          source=src, field="agc_period")
    return agc


def _regulation(raw: Any, src: str | None):
    """The ``[regulation]`` table as a :class:`~agclab.regulation.RegulationSpec` (None if absent)."""
    if raw is None:
        return None
    from .regulation import REGULATION_KEYS, RegulationSpec

    d = _check_keys(raw, set(REGULATION_KEYS), "regulation", src)
    kw = {k: _num(v, f"regulation.{k}", src) for k, v in d.items()}
    try:
        return RegulationSpec(**kw)
    except ConfigError as e:
        raise ConfigError(e.detail, source=src, field=f"regulation.{e.field}") from None


def _facts(fd: Any, k: int, names: list, pairs: dict, labels: dict, src: str | None,
           errs: _Errors) -> FactsDevice | object:
    """The ``k``-th ``[[facts]]`` table as a FactsDevice; :data:`_BAD` when an error was collected."""
    from .components.base import Role
    from .model import kind_label

    fld = labels["facts", k] = _entry("facts", k)
    if not isinstance(fd, dict):
        raise ConfigError(f"expected a table, got {fd!r}", source=src, field=fld)
    cls = kind = _kind(fd, "kind", Role.FACTS, "ipfc", fld, src)
    dname = fd.get("name", f"{kind_label(kind).split(':')[-1].lower()}{k + 1}")
    ok_name = isinstance(dname, str) and dname and "." not in dname
    fld = labels["facts", k] = _entry("facts", k, dname if ok_name else None)
    n0 = len(errs)
    if not ok_name:
        errs.add(ConfigError(f"expected a non-empty name without dots, got {dname!r}", source=src,
                             field=f"{fld}.name"))
    decl = set(cls.declared_parameters())
    extra = decl - _FACTS_PARAMS
    # the kind's own parameters, and kb (0 is what a kind without the line-flow feedback has)
    allowed = _FACTS_KEYS | {"kb"} | decl
    _check_keys(fd, allowed, fld, src, errs, what=f" for kind {_kind_text(fd, 'kind', 'ipfc')!r}")
    kw = {"name": dname, "kind": kind}
    ln = fd.get("line")
    if not (isinstance(ln, list) and len(ln) == 2):
        errs.add(ConfigError(f"expected the line's two end areas, e.g. [\"area1\", \"area2\"], got {ln!r}",
                             source=src, field=f"{fld}.line"))
    else:
        a = errs.attempt(_area_ref, ln[0], names, f"{fld}.line[1]", src)
        b = errs.attempt(_area_ref, ln[1], names, f"{fld}.line[2]", src)
        if a is not _BAD and b is not _BAD:
            li = pairs.get(frozenset((a, b)))
            if li is None and None not in pairs:
                errs.add(ConfigError(f"there is no line between {names[a]} and {names[b]}", source=src,
                                     field=f"{fld}.line"))
            s = errs.attempt(_area_ref, fd.get("src", ln[0]), names, f"{fld}.src", src)
            if s is not _BAD and s not in (a, b):
                errs.add(ConfigError(f"names area {names[s]!r}, which is not an end of the device's line "
                                     f"({names[a]}, {names[b]})", source=src, field=f"{fld}.src"))
            kw.update(line=li, src=s)
    for p in ("T", "ka", "kb", "gain"):
        if p in fd:
            kw[p] = errs.attempt(_num, fd[p], f"{fld}.{p}", src)
    if extra:
        kw["params"] = {p: errs.attempt(_num, fd[p], f"{fld}.{p}", src) for p in sorted(extra) if p in fd}
    if len(errs) > n0:
        return _BAD
    return _wrap(lambda: FactsDevice(**kw), fld, src)


def _device_common(d: Any, k: int, what: str, role, default_kind: str, names, counts, labels, src, errs):
    """kind, area index and name of a ``[[storage]]`` / ``[[sources]]`` entry (the area
    :data:`_BAD` when its reference is wrong, the error collected)."""
    from .model import kind_label

    fld = labels[what, k] = _entry(what, k)
    if not isinstance(d, dict):
        raise ConfigError(f"expected a table, got {d!r}", source=src, field=fld)
    cls = kind = _kind(d, "kind", role, default_kind, fld, src)
    base = kind_label(cls).split(":")[-1].lower()
    counts[base] = counts.get(base, 0) + 1
    dname = d.get("name", f"{base}{counts[base]}")
    ok_name = isinstance(dname, str) and dname and "." not in dname
    fld = labels[what, k] = _entry(what, k, dname if ok_name else None)
    if not ok_name:
        errs.add(ConfigError(f"expected a non-empty name without dots, got {dname!r}", source=src,
                             field=f"{fld}.name"))
    if "area" not in d:
        known = ", ".join(n for n in names if isinstance(n, str))
        errs.add(ConfigError(f"missing key 'area' (the area's name or number; areas: {known})",
                             source=src, field=fld))
        area = _BAD
    else:
        area = errs.attempt(_area_ref, d["area"], names, f"{fld}.area", src)
    return fld, kind, cls, area, dname


def _device_tables(raw: Any, table: str, src, errs: _Errors, one) -> tuple:
    """The ``[[table]]`` array's tables, each through ``one(d, k, counts)`` (``counts``: the
    device names per kind so far); :data:`_BAD` for those in error."""
    if not isinstance(raw, list):
        errs.add(ConfigError(f"expected an array of [[{table}]] tables", source=src, field=table))
        return ()
    counts: dict = {}
    return tuple(errs.attempt(one, d, k, counts) for k, d in enumerate(raw))


def _storage(raw: Any, areas, names, labels, src, errs: _Errors) -> tuple:
    """The ``[[storage]]`` tables as StorageDevice objects (:data:`_BAD` for those in error)."""
    return _device_tables(raw, "storage", src, errs,
                          lambda d, k, counts: _one_storage(d, k, names, counts, labels, src, errs))


def _one_storage(d, k, names, counts, labels, src, errs):
    from .components.base import Role
    from .model import StorageDevice

    n0 = len(errs)
    fld, kind, cls, area, dname = _device_common(d, k, "storage", Role.STORAGE, "rfb",
                                                 names, counts, labels, src, errs)
    allowed = set(cls.declared_parameters()) | set(cls.declared_options())
    _check_keys(d, _DEVICE | allowed, fld, src, errs, what=f" for kind {_kind_text(d, 'kind', 'rfb')!r}")
    params = {}
    for key, v in d.items():
        if key in _DEVICE or key not in allowed:
            continue
        params[key] = v if key in cls.declared_options() else errs.attempt(_num, v, f"{fld}.{key}", src)
    if len(errs) > n0:
        return _BAD
    return _wrap(lambda: StorageDevice(dname, kind, area, params), fld, src)


def _sources(raw: Any, areas, names, labels, src, errs: _Errors) -> tuple:
    """The ``[[sources]]`` tables as RenewableSource objects (:data:`_BAD` for those in error)."""
    return _device_tables(raw, "sources", src, errs,
                          lambda d, k, counts: _one_source(d, k, areas, names, counts, labels, src, errs))


def _one_source(d, k, areas, names, counts, labels, src, errs):
    from .components.base import Role
    from .model import RenewableSource

    n0 = len(errs)
    fld, kind, cls, area, dname = _device_common(d, k, "sources", Role.SOURCE, "wind",
                                                 names, counts, labels, src, errs)
    decl = cls.declared_parameters()
    _check_keys(d, _DEVICE | set(decl) | {"series", "MW"}, fld, src, errs,
                what=f" for kind {_kind_text(d, 'kind', 'wind')!r}")
    params = {key: errs.attempt(_num, v, f"{fld}.{key}", src) for key, v in d.items() if key in decl}
    if "MW" in d:
        if "penetration" in d:
            errs.add(ConfigError("give the source's size as penetration (a fraction of the area's "
                                 "capacity) or as MW, not both", source=src, field=f"{fld}.MW"))
        mw = errs.attempt(_num, d["MW"], f"{fld}.MW", src)
        if mw is not _BAD and mw < 0:
            errs.add(ConfigError(f"must be >= 0, got {d['MW']!r}", source=src, field=f"{fld}.MW"))
        elif mw is not _BAD and area is not _BAD and areas[area] is not _BAD:
            params["penetration"] = mw / areas[area].Pr
    series = errs.attempt(_series, d.get("series", {}), cls, k, f"{fld}.series", src, errs)
    if len(errs) > n0:
        return _BAD
    return _wrap(lambda: RenewableSource(dname, kind, area, params, series), fld, src)


def _series(d: Any, cls, k: int, fld: str, src: str | None, errs: _Errors):
    """A source's driving series from ``[sources.series]`` (default: the kind's OU model)."""
    from .renewables import OUSeries, series_csv

    if not isinstance(d, dict):
        raise ConfigError(f"expected a table, got {d!r}", source=src, field=fld)
    model = d.get("model", "ou")
    if model == "csv":
        _check_keys(d, _CSV_KEYS, fld, src, errs, what=" for a csv series")
        if not isinstance(d.get("file"), str) or not d["file"]:
            raise ConfigError("a csv series needs file = \"path.csv\" (header, then time, value rows)",
                              source=src, field=f"{fld}.file")
        path = Path(d["file"])
        if src and not path.is_absolute() and not src.startswith("<"):
            path = Path(src).parent / path
        from .errors import LoadError

        try:
            return series_csv(path)
        except LoadError as e:
            raise ConfigError(str(e), source=src, field=f"{fld}.file") from None
    if model != "ou":
        raise ConfigError(f"unknown series model {model!r}; allowed: 'ou', 'csv'", source=src,
                          field=f"{fld}.model")
    n0 = len(errs)
    _check_keys(d, _OU_KEYS, fld, src, errs, what=" for an ou series")
    kw = dict(getattr(cls, "default_series", {}))
    kw["seed"] = k + 1
    for key, v in d.items():
        if key == "model" or key not in _OU_KEYS:
            continue
        if key == "seed":
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                errs.add(ConfigError(f"expected an integer >= 0, got {v!r}", source=src, field=f"{fld}.seed"))
                continue
            kw[key] = v
        else:
            kw[key] = errs.attempt(_num, v, f"{fld}.{key}", src)
    if len(errs) > n0:
        return _BAD
    return _wrap(lambda: OUSeries(**kw), fld, src)
