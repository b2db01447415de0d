"""A tuning problem's identity in its study folder: hashes of canonical JSON.

``study.json`` names the problem it was tuned on by two hashes (``system_sha256``: the
system, the controllers, the FACTS devices, storage and sources in the loop and the AGC
cycle; ``plant_sha256``: the plant alone, what ``agclab compare`` compares).  Since study
format ``agclab-study/2`` (:data:`IDENTITY_FORMAT`) each is the sha256 of canonical JSON
(:func:`canonical_json`): sorted keys, components by their registry name, enums by value,
floats as Python writes them (``repr``, the shortest text that reads back to the same
number), so the identity does not depend on how an object prints.

Folders written before (``agclab-study/1``) hashed the ``repr`` of the same objects while
the kinds were enums.  :func:`legacy_sha256` is that hash, frozen: it writes the old
``repr`` text from today's objects (the kinds as the enum members they were) so that such
a folder still resumes and compares (tests/data/legacy_studies, written at 0112ed4, check
it byte for byte).  It is read-only history: change nothing in it.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import json
import math
from typing import Any

import numpy as np

from agclab.components.base import Component, Role
from agclab.components.controllers.derivative import DerivativeMode
from agclab.components.registry import is_builtin, spec_of
from agclab.controllers import ControllerSpec
from agclab.model import FactsDevice, RenewableSource, StorageDevice, Unit
from agclab.placement import Placement

__all__ = ["IDENTITY_FORMAT", "LEGACY_FORMAT", "canonical", "canonical_json", "canonical_sha256",
           "legacy_sha256"]

#: The study format whose identity is a hash of canonical JSON.
IDENTITY_FORMAT = "agclab-study/2"
#: The study format whose identity was a hash of ``repr`` (read by :func:`legacy_sha256`).
LEGACY_FORMAT = "agclab-study/1"

#: fields left out of a dataclass's canonical form: an area's controller is hashed as one of
#: the loop's controllers (and the plant hash leaves the controllers out)
_SKIP = {"Area": frozenset({"controller"})}

#: what a FACTS device held for T, ka and kb when its kind declares none (its own fields,
#: before devices were placements), so that such a device hashes as it did
_FACTS_UNDECLARED = {"T": 0.5, "ka": 1.0, "kb": 0.0}
_FACTS_KEYWORDS = ("T", "ka", "kb", "gain")


def _plain(v: Any) -> Any:
    return v.value if isinstance(v, enum.Enum) else v


def _placement_fields(obj: Placement) -> dict[str, Any]:
    """A unit's, FACTS device's, storage device's or source's fields as the dataclasses
    they were before they became placements (issue 23) held them, in that order: the
    form both identities hash, so that a system hashes as it did.

    A unit: its kind, the parameter values it runs with, participation, GRC and dead band
    (and the option values it runs with when some are given: a unit could not take any
    before).  A FACTS device: name, kind, line, src, the T, ka and kb it runs with, the
    gain given (None: its kind's) and the other values given as sorted pairs.  Storage and
    sources: name, kind, area, the values and options given as sorted pairs (an enum by
    its value), and a source's series.
    """
    given = sorted(((k, _plain(v)) for k, v in obj.given().items()), key=lambda kv: kv[0])
    if isinstance(obj, Unit):
        comp = obj.component()
        out = {"kind": obj.cls, "params": comp.values(), "participation": obj.participation, "grc": obj.grc,
               "deadband": obj.deadband}
        if obj.options:
            out["options"] = comp.option_values()
        return out
    if isinstance(obj, FactsDevice):
        vals = obj.component().values()
        out = {"name": obj.name, "kind": obj.cls, "line": obj.line, "src": obj.src}
        out.update({k: vals.get(k, d) for k, d in _FACTS_UNDECLARED.items()})
        out["gain"] = obj.gain
        out["params"] = tuple((k, v) for k, v in given if k not in _FACTS_KEYWORDS)
        return out
    if isinstance(obj, (StorageDevice, RenewableSource)):
        out = {"name": obj.name, "kind": obj.cls, "area": obj.area, "params": tuple(given)}
        if isinstance(obj, RenewableSource):
            out["series"] = obj.series
        return out
    # a placement of a new role: give it its form here (a bug of agclab's, not the user's)
    raise TypeError(f"agclab.tuning.identity: no canonical form for a {type(obj).__name__}")


def canonical(obj: Any) -> Any:
    """``obj`` as plain JSON values (dicts, lists, strings, numbers, booleans, None).

    A component class is ``{"component": <registry name>}``; a controller spec is its
    component's name, parameter values and options (defaults included); a unit, FACTS
    device, storage device or source is its fields as they were before they became
    placements (:func:`_placement_fields`); a dataclass is
    ``{"type": <class name>, <field>: ...}`` over its compared fields; an enum is its
    value; tuples, lists and numpy arrays are lists; a mapping's keys are strings.
    A float that JSON cannot hold (nan, inf) is its ``repr`` text.
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, type) and issubclass(obj, Component):
        return {"component": spec_of(obj)}
    if isinstance(obj, enum.Enum):
        return canonical(obj.value)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else repr(v)
    if isinstance(obj, ControllerSpec):
        # by what runs, not by the spec's layout: the component's every parameter value and
        # option (defaults included), so that the identity outlives the spec's fields
        comp = obj.component()
        return {"type": "controller", "component": spec_of(obj.kind), "values": canonical(comp.values()),
                "options": canonical(comp.option_values())}
    if isinstance(obj, Placement):
        return {"type": type(obj).__name__, **{k: canonical(v) for k, v in _placement_fields(obj).items()}}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        skip = _SKIP.get(type(obj).__name__, frozenset())
        out = {"type": type(obj).__name__}
        out.update({f.name: canonical(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                    if f.compare and f.name not in skip})
        return out
    if isinstance(obj, dict):
        return {str(k): canonical(v) for k, v in obj.items()}
    if isinstance(obj, (tuple, list, np.ndarray)):
        return [canonical(v) for v in obj]
    if isinstance(obj, (set, frozenset)):
        return sorted((canonical(v) for v in obj), key=lambda v: json.dumps(v, sort_keys=True))
    # an option value of a user's own type: its text (what the older repr hash read too)
    return {"repr": repr(obj)}


def canonical_json(obj: Any) -> str:
    """The canonical JSON text of ``obj`` (sorted keys, no spaces)."""
    return json.dumps(canonical(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


def canonical_sha256(obj: Any) -> str:
    """The first 16 hex digits of the sha256 of :func:`canonical_json` (what study.json holds)."""
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:16]


# --------------------------------------------------------------------------- agclab-study/1

#: the kind enums' class names at 0112ed4, by role (their members were the registry's
#: built-in names in capitals: ``ControllerKind.FPID = "fpid"``)
_LEGACY_ENUMS = {Role.CONTROLLER: "ControllerKind", Role.UNIT: "UnitKind", Role.FACTS: "FactsKind",
                 Role.STORAGE: "StorageKind", Role.SOURCE: "SourceKind"}
#: the built-ins those enums had
_LEGACY_MEMBERS = {
    Role.CONTROLLER: ("none", "i", "pi", "pid", "fpid", "fopid", "tid", "pidn", "fpid3"),
    Role.UNIT: ("reheat", "nonreheat", "hydro", "gas"),
    Role.FACTS: ("ipfc", "tcsc", "sssc", "tcps", "upfc"),
    Role.STORAGE: ("bess", "smes", "rfb", "ces"),
    Role.SOURCE: ("wind", "pv"),
}
#: the fields each dataclass's repr showed at 0112ed4, in order
_LEGACY_FIELDS = {
    "System": ("name", "areas", "lines", "facts"),
    "Area": ("name", "Kp", "Tp", "B", "Pr", "units", "delay"),
    "Unit": ("kind", "params", "participation", "grc", "deadband"),
    "TieLine": ("a", "b", "T"),
    "FactsDevice": ("name", "kind", "line", "src", "T", "ka", "kb", "gain"),
    "StorageDevice": ("name", "kind", "area", "params"),
    "RenewableSource": ("name", "kind", "area", "params", "series"),
}


def _legacy_kind(cls: type) -> str | None:
    """A built-in class as the enum member's repr it was (``<UnitKind.REHEAT: 'reheat'>``)."""
    role = getattr(cls, "role", None)
    name = spec_of(cls)
    if role in _LEGACY_MEMBERS and name in _LEGACY_MEMBERS[role]:
        return f"<{_LEGACY_ENUMS[role]}.{name.upper()}: {name!r}>"
    return None


#: the FPID-era fields ControllerSpec had at 0112ed4, and what they read as on a
#: controller that does not declare them
_LEGACY_SPEC_FIELDS = ("derivative", "N", "saturate", "tune_mf")
_LEGACY_DEFAULTS = {"derivative": DerivativeMode.FILTERED, "N": 100.0, "saturate": True, "tune_mf": False}


def _legacy_controller(spec) -> str:
    # ControllerSpec.__repr__ at 0112ed4: kind, the four FPID-era fields, flc and options
    # when set.  A built-in's fields held what was given, else its declared default, else
    # _LEGACY_DEFAULTS; a user's class (from a config) had every key in options and the
    # fields at its declared defaults.
    cls = spec.kind
    given = spec.given()
    builtin = is_builtin(cls)
    decl = {**cls.declared_parameters(), **cls.declared_options()}
    fields = {}
    for f in _LEGACY_SPEC_FIELDS:
        if builtin and f in given:
            fields[f] = given[f]
        elif f in decl:
            fields[f] = decl[f].default
        else:
            fields[f] = _LEGACY_DEFAULTS[f]
    own = _LEGACY_SPEC_FIELDS + ("flc",) if builtin else ()
    flc = given.get("flc") if builtin else None
    options = {k: v for k, v in sorted(given.items()) if k not in own}
    kind = _legacy_kind(cls) or repr(f"<class {spec.name!r}>")
    s = (f"ControllerSpec(kind={kind}, derivative={fields['derivative']!r}, N={fields['N']!r}, "
         f"saturate={fields['saturate']!r}, tune_mf={fields['tune_mf']!r}")
    if flc is not None:
        s += f", flc={flc!r}"
    if options:
        s += f", options={options!r}"
    return s + ")"


def _legacy_repr(obj: Any) -> str:
    if isinstance(obj, type) and issubclass(obj, Component):
        return _legacy_kind(obj) or repr(obj)
    name = type(obj).__name__
    if name == "ControllerSpec":
        return _legacy_controller(obj)
    if name in _LEGACY_FIELDS and isinstance(obj, Placement):
        held = _placement_fields(obj)
        inner = ", ".join(f"{f}={_legacy_repr(held[f])}" for f in _LEGACY_FIELDS[name])
        return f"{name}({inner})"
    if name in _LEGACY_FIELDS and dataclasses.is_dataclass(obj):
        inner = ", ".join(f"{f}={_legacy_repr(getattr(obj, f))}" for f in _LEGACY_FIELDS[name])
        return f"{name}({inner})"
    if isinstance(obj, tuple):
        items = [_legacy_repr(v) for v in obj]
        return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"
    if isinstance(obj, list):
        return "[" + ", ".join(_legacy_repr(v) for v in obj) + "]"
    if isinstance(obj, dict):
        return "{" + ", ".join(f"{_legacy_repr(k)}: {_legacy_repr(v)}" for k, v in obj.items()) + "}"
    return repr(obj)


def legacy_sha256(obj: Any) -> str:
    """The identity hash of study format ``agclab-study/1``: the first 16 hex digits of the
    sha256 of ``repr(obj)`` as it read when the kinds were enums (0112ed4)."""
    return hashlib.sha256(_legacy_repr(obj).encode()).hexdigest()[:16]
