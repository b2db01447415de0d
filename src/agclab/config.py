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

Every error names the file, the field, the bad value and what is allowed.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from .errors import ConfigError
from .model import UNIT_DEFAULTS, Area, FactsDevice, FactsKind, System, TieLine, Unit, UnitKind

__all__ = ["load_system", "system_from_dict"]

_TOP = {"name", "areas", "lines", "facts", "description"}
_AREA = {"name", "Kp", "Tp", "B", "Pr", "delay", "units", "unit", "participation", "grc", "deadband"}
_UNIT = {"kind", "participation", "grc", "deadband"}
_LINE = {"from", "to", "T"}
_FACTS = {"name", "kind", "line", "src", "T", "ka", "kb", "gain"}
_ALL_UNIT_PARAMS = set().union(*(set(d) for d in UNIT_DEFAULTS.values()))


def load_system(path: str | Path) -> System:
    """Read a TOML system description; raise :class:`ConfigError` naming the problem."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as e:
        raise ConfigError(f"cannot read the file ({e.strerror})", source=str(p)) from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise ConfigError("not UTF-8 text", source=str(p)) from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"not valid TOML: {e}", source=str(p)) from None
    return system_from_dict(data, source=str(p), default_name=p.stem)


def _num(v: Any, fld: str, src: str | None) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ConfigError(f"expected a number, got {v!r}", source=src, field=fld)
    return float(v)


def _check_keys(d: Any, allowed: set[str], fld: str, src: str | None) -> dict:
    if not isinstance(d, dict):
        raise ConfigError(f"expected a table, got {d!r}", source=src, field=fld)
    unknown = sorted(set(d) - allowed)
    if unknown:
        raise ConfigError(
            f"unknown key(s) {', '.join(map(repr, unknown))}; allowed: {', '.join(sorted(allowed))}",
            source=src, field=fld)
    return d


def _wrap(fn, fld: str, src: str | None):
    """Run a model constructor, re-raising its ConfigError with file and field context."""
    try:
        return fn()
    except ConfigError as e:
        inner = f".{e.field}" if e.field else ""
        raise ConfigError(e.detail, source=src, field=fld + inner) from None


def _unit(d: dict, fld: str, src: str | None, kind_key: str = "kind") -> Unit:
    kind_s = d.get(kind_key, "reheat")
    try:
        kind = UnitKind(kind_s)
    except ValueError:
        raise ConfigError(f"unknown unit kind {kind_s!r}; allowed: {', '.join(k.value for k in UnitKind)}",
                          source=src, field=f"{fld}.{kind_key}") from None
    allowed = set(UNIT_DEFAULTS[kind])
    params = {}
    for k, v in d.items():
        if k in (kind_key, "participation", "grc", "deadband"):
            continue
        if k not in allowed:
            raise ConfigError(
                f"unknown key {k!r} for a {kind.value} unit; allowed: "
                f"{', '.join(sorted(allowed | {kind_key, 'participation', 'grc', 'deadband'}))}",
                source=src, field=f"{fld}.{k}")
        params[k] = _num(v, f"{fld}.{k}", src)
    kw = {"kind": kind, "params": params}
    for k in ("participation", "grc", "deadband"):
        if k in d:
            if k == "grc" and isinstance(d[k], bool):
                if d[k]:
                    from .nonlinear import GRC_DEFAULTS

                    if kind.value not in GRC_DEFAULTS:
                        raise ConfigError(f"no default GRC for a {kind.value} unit; give the rate "
                                          f"in pu/s", source=src, field=f"{fld}.grc")
                    kw[k] = GRC_DEFAULTS[kind.value]
                continue
            kw[k] = _num(d[k], f"{fld}.{k}", src)
    return _wrap(lambda: Unit(**kw), fld, src)


def _area_ref(v: Any, names: list[str], fld: str, src: str | None) -> int:
    if isinstance(v, int) and not isinstance(v, bool):
        if 1 <= v <= len(names):
            return v - 1
        raise ConfigError(f"area number {v} out of range 1..{len(names)}", source=src, field=fld)
    if isinstance(v, str):
        if v in names:
            return names.index(v)
        raise ConfigError(f"names area {v!r}, which does not exist; areas: {', '.join(names)}",
                          source=src, field=fld)
    raise ConfigError(f"expected an area name or number, got {v!r}", source=src, field=fld)


def system_from_dict(data: dict, source: str | None = None, default_name: str = "system") -> System:
    """Build a :class:`System` from parsed TOML (or any nested dict), validating every field."""
    src = source
    _check_keys(data, _TOP, "(top level)", src)
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise ConfigError(f"expected a non-empty string, got {name!r}", source=src, field="name")
    if "description" in data and not isinstance(data["description"], str):
        raise ConfigError(f"expected a string, got {data['description']!r}", source=src, field="description")
    areas_raw = data.get("areas")
    if not isinstance(areas_raw, list) or not areas_raw:
        raise ConfigError("at least one [[areas]] table is required", source=src, field="areas")
    areas = []
    for i, ad in enumerate(areas_raw):
        fld = f"areas[{i}]"
        if not isinstance(ad, dict):
            raise ConfigError(f"expected a table, got {ad!r}", source=src, field=fld)
        inline_unit_keys = set(ad) & (_ALL_UNIT_PARAMS | {"unit"})
        allowed = _AREA | _ALL_UNIT_PARAMS
        _check_keys(ad, allowed, fld, src)
        aname = ad.get("name", f"area{i + 1}")
        if not isinstance(aname, str) or not aname:
            raise ConfigError(f"expected a non-empty string, got {aname!r}", source=src, field=f"{fld}.name")
        if "units" in ad:
            if inline_unit_keys:
                raise ConfigError(
                    f"give either [[areas.units]] tables or inline unit keys, not both "
                    f"(inline: {', '.join(sorted(inline_unit_keys))})", source=src, field=fld)
            ul = ad["units"]
            if not isinstance(ul, list) or not ul:
                raise ConfigError("expected a non-empty array of unit tables", source=src, field=f"{fld}.units")
            units = []
            for k, ud in enumerate(ul):
                ufld = f"{fld}.units[{k}]"
                if not isinstance(ud, dict):
                    raise ConfigError(f"expected a table, got {ud!r}", source=src, field=ufld)
                units.append(_unit(ud, ufld, src))
        else:
            ud = {k: v for k, v in ad.items() if k in _ALL_UNIT_PARAMS or k in {"unit", "grc", "deadband", "participation"}}
            units = [_unit(ud, fld, src, kind_key="unit")]
        kw = {"name": aname, "units": tuple(units)}
        for k in ("Kp", "Tp", "B", "Pr", "delay"):
            if k in ad:
                kw[k] = _num(ad[k], f"{fld}.{k}", src)
        areas.append(_wrap(lambda: Area(**kw), fld, src))
    names = [a.name for a in areas]
    if len(set(names)) != len(names):
        raise ConfigError(f"area names must be unique, got {names}", source=src, field="areas")

    lines_raw = data.get("lines", [])
    if not isinstance(lines_raw, list):
        raise ConfigError("expected an array of [[lines]] tables", source=src, field="lines")
    lines = []
    seen = {}
    for k, ld in enumerate(lines_raw):
        fld = f"lines[{k}]"
        _check_keys(ld, _LINE, fld, src)
        for req in ("from", "to"):
            if req not in ld:
                raise ConfigError(f"missing key {req!r} (an area name)", source=src, field=fld)
        a = _area_ref(ld["from"], names, f"{fld}.from", src)
        b = _area_ref(ld["to"], names, f"{fld}.to", src)
        if a == b:
            raise ConfigError(f"a line must join two different areas, got {ld['from']!r} twice",
                              source=src, field=fld)
        pair = frozenset((a, b))
        if pair in seen:
            raise ConfigError(f"duplicate line between {names[a]} and {names[b]} (also lines[{seen[pair]}])",
                              source=src, field=fld)
        seen[pair] = k
        kw = {"a": a, "b": b}
        if "T" in ld:
            kw["T"] = _num(ld["T"], f"{fld}.T", src)
        lines.append(_wrap(lambda: TieLine(**kw), fld, src))

    facts_raw = data.get("facts", [])
    if not isinstance(facts_raw, list):
        raise ConfigError("expected an array of [[facts]] tables", source=src, field="facts")
    facts = []
    for k, fd in enumerate(facts_raw):
        fld = f"facts[{k}]"
        _check_keys(fd, _FACTS, fld, src)
        kind_s = fd.get("kind", "ipfc")
        try:
            kind = FactsKind(kind_s)
        except ValueError:
            raise ConfigError(f"unknown FACTS kind {kind_s!r}; allowed: {', '.join(x.value for x in FactsKind)}",
                              source=src, field=f"{fld}.kind") from None
        ln = fd.get("line")
        if not (isinstance(ln, list) and len(ln) == 2):
            raise ConfigError(f"expected the line's two end areas, e.g. [\"area1\", \"area2\"], got {ln!r}",
                              source=src, field=f"{fld}.line")
        a = _area_ref(ln[0], names, f"{fld}.line[0]", src)
        b = _area_ref(ln[1], names, f"{fld}.line[1]", src)
        li = next((j for j, t in enumerate(lines) if {t.a, t.b} == {a, b}), None)
        if li is None:
            raise ConfigError(f"there is no line between {names[a]} and {names[b]}", source=src,
                              field=f"{fld}.line")
        s = _area_ref(fd.get("src", ln[0]), names, f"{fld}.src", src)
        dname = fd.get("name", f"{kind.value}{k + 1}")
        if not isinstance(dname, str) or not dname or "." in dname:
            raise ConfigError(f"expected a non-empty name without dots, got {dname!r}", source=src,
                              field=f"{fld}.name")
        kw = {"name": dname, "kind": kind, "line": li, "src": s}
        for p in ("T", "ka", "kb", "gain"):
            if p in fd:
                kw[p] = _num(fd[p], f"{fld}.{p}", src)
        facts.append(_wrap(lambda: FactsDevice(**kw), fld, src))
    return _wrap(lambda: System(name=name, areas=tuple(areas), lines=tuple(lines), facts=tuple(facts)),
                 "(system)", src)
