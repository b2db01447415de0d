"""The ``results.json`` schemas' shared parts (a JSON Schema subset) and a small validator.

The validator understands ``type`` (one or a list; ``"number"`` accepts integers),
``properties``, ``required``, ``additionalProperties`` (bool or a schema), ``items``,
``enum``, ``minimum`` and ``$ref`` to ``#/$defs/...``; that is all agclab's schemas use, so
no third-party package is needed.  :data:`EVALUATION` (one simulated controller, as
:func:`agclab.studies.kit.evaluate` writes it) and :data:`FINDING` (a claim with its
verdict) are the pieces every study's schema is made of.
"""

from __future__ import annotations

from typing import Any

__all__ = ["NUM", "METRIC", "OBJECTIVES", "EVALUATION", "FINDING", "SchemaError", "validate"]

NUM = {"type": ["number", "null"]}


METRIC = {"type": "object", "required": ["settling_time", "undershoot", "overshoot"],
           "properties": {"settling_time": NUM, "undershoot": NUM, "overshoot": NUM},
           "additionalProperties": False}


OBJECTIVES = {"type": ["object", "null"], "required": ["itae", "iae", "itse", "ise", "itae_ft"],
        "properties": {k: NUM for k in ("itae", "iae", "itse", "ise", "itae_ft")}}


EVALUATION = {
    "type": "object",
    "required": ["stable", "objectives", "metrics"],
    "properties": {
        "stable": {"type": "boolean"},
        "verdict": {"type": "string", "enum": ["stable", "unstable", "settled", "decaying", "oscillating",
                                                "bounded", "growing", "diverged"]},
        "objectives": OBJECTIVES,
        "metrics": {"type": ["object", "null"], "additionalProperties": METRIC},
        "final_abs_df_max": NUM,
        "diverged_at_s": NUM,
        "eigen": {"type": ["object", "null"], "required": ["stable", "spectral_abscissa"],
                  "properties": {"stable": {"type": "boolean"}, "spectral_abscissa": NUM}},
    },
}


FINDING = {"type": "object", "required": ["id", "claim", "holds", "text", "numbers"],
            "properties": {"id": {"type": "string"}, "claim": {"type": "string"},
                           "holds": {"type": ["boolean", "null"]}, "text": {"type": "string"},
                           "numbers": {"type": "object"}, "figure": {"type": ["string", "null"]}}}


class SchemaError(ValueError):
    """A document does not match the schema; ``errors`` lists every mismatch."""

    def __init__(self, errors: list[str]):
        super().__init__("; ".join(errors[:10]) + (f" (+{len(errors) - 10} more)" if len(errors) > 10 else ""))
        self.errors = errors


_TYPES = {"object": dict, "array": list, "string": str, "boolean": bool, "null": type(None)}


def _is(v, t: str) -> bool:
    if t == "integer":
        return isinstance(v, int) and not isinstance(v, bool)
    if t == "number":
        return isinstance(v, (int, float)) and not isinstance(v, bool)
    return isinstance(v, _TYPES[t])


def _check(v, s, path: str, errs: list[str], root) -> None:
    if "$ref" in s:
        ref = s["$ref"].split("/")[-1]
        s = root["$defs"][ref]
    if "enum" in s and v not in s["enum"]:
        errs.append(f"{path}: {v!r} not one of {s['enum']}")
        return
    if "type" in s:
        ts = s["type"] if isinstance(s["type"], list) else [s["type"]]
        if not any(_is(v, t) for t in ts):
            errs.append(f"{path}: expected {'/'.join(ts)}, got {type(v).__name__}")
            return
    if "minimum" in s and _is(v, "number") and v < s["minimum"]:
        errs.append(f"{path}: {v} < minimum {s['minimum']}")
    if isinstance(v, dict):
        for k in s.get("required", ()):
            if k not in v:
                errs.append(f"{path}: missing {k!r}")
        props = s.get("properties", {})
        add = s.get("additionalProperties", True)
        for k, x in v.items():
            if k in props:
                _check(x, props[k], f"{path}.{k}", errs, root)
            elif add is False:
                errs.append(f"{path}: unexpected key {k!r}")
            elif isinstance(add, dict):
                _check(x, add, f"{path}.{k}", errs, root)
    if isinstance(v, list) and "items" in s:
        for i, x in enumerate(v):
            _check(x, s["items"], f"{path}[{i}]", errs, root)


def validate(doc: Any, schema: dict) -> None:
    """Raise :class:`SchemaError` listing every mismatch of ``doc`` against ``schema``."""
    errs: list[str] = []
    _check(doc, schema, "$", errs, schema)
    if errs:
        raise SchemaError(errs)
