"""The schema of ``results.json`` (a JSON Schema subset) and a small validator for it.

The validator understands ``type`` (one or a list; ``"number"`` accepts integers),
``properties``, ``required``, ``additionalProperties`` (bool or a schema), ``items``,
``enum``, ``minimum`` and ``$ref`` to ``#/$defs/...``; that is all this schema uses, so no
third-party package is needed.  The prose documentation is docs/report.md.
"""

from __future__ import annotations

from typing import Any

from agclab.studies.schema import EVALUATION, FINDING, NUM, SchemaError
from agclab.studies.schema import validate as _validate

__all__ = ["RESULTS_SCHEMA", "validate", "SchemaError"]

_SUMMARY = {"type": "object", "required": ["n", "n_finite", "best", "mean", "median", "std", "worst"],
            "properties": {"n": {"type": "integer", "minimum": 1}, "n_finite": {"type": "integer", "minimum": 0},
                           **{k: NUM for k in ("best", "mean", "median", "std", "worst")}}}
_SERIES = {"type": "array", "items": NUM}
_CONFIG = {
    "type": "object",
    "required": ["label", "controller", "optimizer", "objective", "role", "seed", "names", "bounds", "settings",
                 "summary", "evaluations", "best", "runs", "convergence", "step", "study_folder"],
    "properties": {
        "label": {"type": "string"},
        "controller": {"enum": ["i", "pi", "pid", "fpid"]},
        "optimizer": {"enum": ["de", "pso"]},
        "objective": {"enum": ["itae", "iae", "itse", "ise"]},
        "role": {"enum": ["main", "objective", "comparison"]},
        "facts": {"type": "string"},
        "seed": {"type": "integer", "minimum": 0},
        "names": {"type": "array", "items": {"type": "string"}},
        "bounds": {"type": "object", "required": ["lower", "upper"],
                   "properties": {"lower": {"type": "array", "items": {"type": "number"}},
                                  "upper": {"type": "array", "items": {"type": "number"}}}},
        "settings": {"type": "object"},
        "summary": _SUMMARY,
        "evaluations": {"type": "integer", "minimum": 0},
        "best": {"type": "object", "required": ["run", "seed", "objective", "params"],
                 "properties": {"run": {"type": "integer"}, "seed": {"type": ["integer", "null"]}, "objective": NUM,
                                "params": {"type": "object", "additionalProperties": {"type": "number"}}}},
        "runs": {"type": "array", "items": {
            "type": "object", "required": ["run", "seed", "objective", "evaluations", "generations", "wall_s"],
            "properties": {"run": {"type": "integer"}, "seed": {"type": ["integer", "null"]}, "objective": NUM,
                           "evaluations": {"type": "integer"}, "generations": {"type": "integer"},
                           "wall_s": {"type": "number"}}}},
        "convergence": {"type": "object", "required": ["generations", "min", "q25", "median", "q75", "max"],
                        "properties": {"generations": {"type": "array", "items": {"type": "integer"}},
                                       **{k: _SERIES for k in ("min", "q25", "median", "q75", "max")}}},
        "step": EVALUATION,
        "study_folder": {"type": "string"},
    },
}
_COMPARISON = {
    "type": "object",
    "required": ["a", "b", "a_key", "b_key", "test", "u", "p_value", "a12", "rank_biserial", "magnitude",
                 "significant", "better", "verdict"],
    "properties": {
        "a": {"type": "object", "required": ["label", "objectives", "summary"]},
        "b": {"type": "object", "required": ["label", "objectives", "summary"]},
        "a_key": {"type": "string"}, "b_key": {"type": "string"}, "test": {"type": "string"},
        "u": {"type": "number"}, "p_value": {"type": "number"}, "a12": {"type": "number"},
        "rank_biserial": {"type": "number"}, "magnitude": {"enum": ["negligible", "small", "medium", "large"]},
        "significant": {"type": "boolean"}, "better": {"enum": ["a", "b", None]}, "verdict": {"type": "string"},
        "note": {"type": ["string", "null"]},
    },
}
_PAPER_GAIN = {
    "type": "object",
    "required": ["label", "controller", "tables", "params", "with_ipfc", "without_ipfc"],
    "properties": {"label": {"type": "string"}, "controller": {"enum": ["i", "pi", "fpid"]},
                   "tables": {"type": "array", "items": {"type": "integer"}},
                   "params": {"type": "object", "additionalProperties": {"type": "number"}},
                   "with_ipfc": EVALUATION, "without_ipfc": EVALUATION},
}
_LOAD = {
    "type": "object",
    "required": ["label", "name", "seed", "hold_s", "times", "values", "controllers"],
    "properties": {"label": {"type": "string"}, "name": {"type": "string"}, "seed": {"type": "integer"},
                   "hold_s": {"type": "number"}, "times": {"type": "array", "items": {"type": "number"}},
                   "values": {"type": "array", "items": {"type": "array", "items": {"type": "number"}}},
                   "controllers": {"type": "object", "additionalProperties": EVALUATION}},
}

#: JSON Schema of ``results.json`` (schema id ``agclab-reproduce/1``).
RESULTS_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "agclab reproduce results",
    "type": "object",
    "required": ["schema", "agclab_version", "study", "mode", "settings", "environment", "configurations",
                 "paper_gains", "no_control", "loads", "comparisons", "paper_reported", "findings", "run_info",
                 "report"],
    "properties": {
        "schema": {"enum": ["agclab-reproduce/1"]},
        "agclab_version": {"type": "string"},
        "study": {"type": "string"},
        "mode": {"enum": ["quick", "full", "custom"]},
        "settings": {"type": "object",
                     "required": ["runs", "seed", "pop_size", "generations", "horizon_s", "dt_s", "structures", "de",
                                  "pso", "load_seed", "settling_band", "objective_definitions"],
                     "properties": {"runs": {"type": "integer", "minimum": 1}, "seed": {"type": "integer", "minimum": 0},
                                    "pop_size": {"type": "integer"}, "generations": {"type": "integer"},
                                    "horizon_s": {"type": "number"}, "dt_s": {"type": "number"},
                                    "structures": {"enum": ["native", "shared"]}, "de": {"type": "object"},
                                    "pso": {"type": "object"}, "load_seed": {"type": "integer"},
                                    "settling_band": {"type": "string"},
                                    "objective_definitions": {"type": "object",
                                                              "additionalProperties": {"type": "string"}}}},
        "environment": {"type": "object", "additionalProperties": {"type": "string"}},
        "configurations": {"type": "object",
                           "required": ["de-fpid", "de-pi", "de-i", "pso-pid", "de-pid", "de-fpid-iae", "de-fpid-itse",
                                        "de-fpid-ise"],
                           "additionalProperties": _CONFIG},
        "paper_gains": {"type": "object", "required": ["fpid", "i", "pi"], "additionalProperties": _PAPER_GAIN},
        "no_control": {**EVALUATION, "required": ["stable", "objectives", "metrics", "itae_definitions"],
                       "properties": {**EVALUATION["properties"], "itae_definitions": {
                           "type": "object", "additionalProperties": {
                               "type": "object", "required": ["value", "definition"],
                               "properties": {"value": {"type": "number"}, "definition": {"type": "string"}}}}}},
        "loads": {"type": "object", "required": ["random", "case1", "case2", "case3"], "additionalProperties": _LOAD},
        "comparisons": {"type": "object", "required": ["de_vs_pso_pid"], "additionalProperties": _COMPARISON},
        "paper_reported": {"type": "object", "required": ["gains", "time_response", "table16_itae"]},
        "findings": {"type": "array", "items": FINDING},
        "run_info": {"type": "object", "required": ["started_at", "finished_at", "wall_s", "stage_wall_s"],
                     "properties": {"started_at": {"type": "string"}, "finished_at": {"type": ["string", "null"]},
                                    "wall_s": {"type": ["number", "null"]}, "stage_wall_s": {"type": "object"},
                                    "resumed_runs": {"type": "integer"}}},
        "report": {"type": "object", "required": ["figures", "tables", "files"],
                   "properties": {
                       "figures": {"type": "object", "additionalProperties": {
                           "type": "object", "required": ["title", "png", "svg"],
                           "properties": {"title": {"type": "string"}, "png": {"type": "string"},
                                          "svg": {"type": ["string", "null"]}}}},
                       "tables": {"type": "object", "additionalProperties": {
                           "type": "object", "required": ["title", "csv", "columns"],
                           "properties": {"title": {"type": "string"}, "csv": {"type": "string"},
                                          "columns": {"type": "array", "items": {"type": "string"}}}}},
                       "files": {"type": "object"}}},
    },
}


def validate(doc: Any, schema: dict | None = None) -> None:
    """Raise :class:`SchemaError` listing every mismatch of ``doc`` against the schema
    (default :data:`RESULTS_SCHEMA`, ``agclab reproduce``'s)."""
    _validate(doc, RESULTS_SCHEMA if schema is None else schema)
