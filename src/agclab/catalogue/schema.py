"""The schema of the catalogue study's ``results.json`` (``agclab-catalogue-study/1``).

The same JSON Schema subset as :mod:`agclab.reproduce.schema`, checked with its
validator; the prose documentation is docs/catalogue-study.md.
"""

from __future__ import annotations

from typing import Any

from agclab.studies.schema import EVALUATION, FINDING, SchemaError
from agclab.reproduce.schema import RESULTS_SCHEMA as _REPRODUCE
from agclab.reproduce.schema import validate as _validate

__all__ = ["RESULTS_SCHEMA", "validate", "SchemaError"]

NUM = {"type": ["number", "null"]}
_SERIES = {"type": "array", "items": NUM}
_NAMES = {"type": "array", "items": {"type": "string"}}
_SUMMARY = {"type": "object",
            "required": ["n", "n_finite", "best", "median", "q25", "q75", "iqr", "mean", "std", "worst"],
            "properties": {"n": {"type": "integer", "minimum": 1}, "n_finite": {"type": "integer", "minimum": 0},
                           **{k: NUM for k in ("best", "median", "q25", "q75", "iqr", "mean", "std", "worst")}},
            "additionalProperties": False}
_RESPONSE = {
    **EVALUATION,
    "properties": {
        **EVALUATION["properties"],
        "peaks": {"type": "object", "required": ["abs_df_hz", "abs_tie_pu", "abs_u_pu"],
                  "properties": {k: NUM for k in ("abs_df_hz", "abs_tie_pu", "abs_u_pu")}},
        "storage": {"type": "object", "additionalProperties": {
            "type": "object", "required": ["peak_abs_p_pu", "pmax_pu", "at_limit_s", "energy_pu_s"],
            "properties": {"peak_abs_p_pu": {"type": "number"}, "pmax_pu": NUM,
                           "at_limit_s": {"type": "number", "minimum": 0}, "energy_pu_s": {"type": "number"}}}},
        "sources": {"type": "object", "additionalProperties": {
            "type": "object", "required": ["peak_abs_p_pu"], "properties": {"peak_abs_p_pu": {"type": "number"}}}},
    },
}
_CONFIG = {
    "type": "object",
    "required": ["label", "controller", "study", "scenario", "storage", "sources", "facts", "optimizer", "objective",
                 "seed", "names", "bounds", "settings", "summary", "evaluations", "best", "runs", "convergence",
                 "response", "study_folder", "n_states"],
    "properties": {
        "label": {"type": "string"},
        "controller": {"enum": ["pid", "fpid", "fopid", "tid"]},
        "study": {"enum": ["seed-paper", "seed-paper-res"]},
        "scenario": {"enum": ["step", "res"]},
        "storage": _NAMES, "sources": _NAMES,
        "facts": {"enum": ["ipfc"]},
        "optimizer": {"enum": ["de"]},
        "objective": {"enum": ["itae"]},
        "seed": {"type": "integer", "minimum": 0},
        "names": _NAMES,
        "bounds": _REPRODUCE["properties"]["configurations"]["additionalProperties"]["properties"]["bounds"],
        "settings": {"type": "object"},
        "summary": _SUMMARY,
        "evaluations": {"type": "integer", "minimum": 0},
        "best": _REPRODUCE["properties"]["configurations"]["additionalProperties"]["properties"]["best"],
        "runs": _REPRODUCE["properties"]["configurations"]["additionalProperties"]["properties"]["runs"],
        "convergence": _REPRODUCE["properties"]["configurations"]["additionalProperties"]["properties"]["convergence"],
        "response": _RESPONSE,
        "study_folder": {"type": "string"},
        "n_states": {"type": "integer", "minimum": 1},
    },
}
_COMPARISON = {
    "type": "object",
    "required": ["a_key", "b_key", "a", "b", "test", "n_a", "n_b", "median_a", "median_b", "u", "p_value", "p_holm",
                 "a12", "magnitude", "alpha", "significant", "better"],
    "properties": {
        "a_key": {"type": "string"}, "b_key": {"type": "string"}, "a": {"type": "string"}, "b": {"type": "string"},
        "test": {"enum": ["mann-whitney-u two-sided"]},
        "n_a": {"type": "integer", "minimum": 1}, "n_b": {"type": "integer", "minimum": 1},
        "median_a": NUM, "median_b": NUM, "u": {"type": "number"},
        "p_value": {"type": "number", "minimum": 0}, "p_holm": {"type": "number", "minimum": 0},
        "a12": {"type": "number", "minimum": 0}, "magnitude": {"enum": ["negligible", "small", "medium", "large"]},
        "alpha": {"type": "number"}, "significant": {"type": "boolean"}, "better": {"enum": ["a", "b", None]},
        "note": {"type": ["string", "null"]},
    },
    "additionalProperties": False,
}

#: JSON Schema of ``results.json`` (schema id ``agclab-catalogue-study/1``).
RESULTS_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "agclab catalogue-study results",
    "type": "object",
    "required": ["schema", "agclab_version", "mode", "settings", "environment", "configurations", "comparisons",
                 "checks", "findings", "overview", "run_info", "report"],
    "properties": {
        "schema": {"enum": ["agclab-catalogue-study/1"]},
        "agclab_version": {"type": "string"},
        "mode": {"enum": ["quick", "full", "custom"]},
        "settings": {"type": "object",
                     "required": ["runs", "seed", "pop_size", "generations", "horizon_s", "dt_s", "alpha", "optimizer",
                                  "de", "objective", "objective_definition", "step_load_pu", "scenarios",
                                  "settling_band"],
                     "properties": {"runs": {"type": "integer", "minimum": 1},
                                    "seed": {"type": "integer", "minimum": 0},
                                    "pop_size": {"type": "integer", "minimum": 4},
                                    "generations": {"type": "integer", "minimum": 0},
                                    "horizon_s": {"type": "number"}, "dt_s": {"type": "number"},
                                    "alpha": {"type": "number"}, "optimizer": {"enum": ["de"]},
                                    "de": {"type": "object"}, "objective": {"enum": ["itae"]},
                                    "objective_definition": {"type": "string"},
                                    "step_load_pu": {"type": "array", "items": {"type": "number"}},
                                    "scenarios": {"type": "object", "required": ["step", "res"],
                                                  "additionalProperties": {"type": "string"}},
                                    "settling_band": {"type": "string"}}},
        "environment": {"type": "object", "additionalProperties": {"type": "string"}},
        "configurations": {"type": "object",
                           "required": ["pid", "fpid", "fopid", "tid", "fpid-rfb", "fpid-res", "fpid-rfb-res"],
                           "additionalProperties": _CONFIG},
        "comparisons": {"type": "object",
                        "required": ["fopid_vs_fpid", "tid_vs_fpid", "fopid_vs_pid", "tid_vs_pid", "fpid_vs_pid",
                                     "rfb_step", "rfb_res"],
                        "additionalProperties": _COMPARISON},
        "checks": {"type": "object", "required": ["pid_as_fopid"], "properties": {"pid_as_fopid": {
            "type": "object", "required": ["pid_itae", "itae", "params"],
            "properties": {"pid_itae": NUM, "itae": NUM,
                           "params": {"type": ["object", "null"], "additionalProperties": {"type": "number"}}}}}},
        "findings": {"type": "array", "items": {**FINDING, "required": FINDING["required"] + ["figure"]}},
        "overview": {"type": "array", "items": {"type": "string"}},
        "run_info": {"type": "object",
                     "required": ["started_at", "finished_at", "wall_s", "stage_wall_s", "resumed_runs", "cpu_count",
                                  "runs_wall_s_sum", "workers", "dask", "command"],
                     "properties": {"started_at": {"type": "string"}, "finished_at": {"type": ["string", "null"]},
                                    "wall_s": {"type": ["number", "null"]}, "stage_wall_s": {"type": "object"},
                                    "resumed_runs": {"type": "integer", "minimum": 0},
                                    "cpu_count": {"type": "integer", "minimum": 1},
                                    "runs_wall_s_sum": {"type": "number"},
                                    "workers": {"type": ["integer", "null"]}, "dask": {"type": ["string", "null"]},
                                    "command": {"type": "string"}}},
        "report": _REPRODUCE["properties"]["report"],
    },
}


def validate(doc: Any) -> None:
    """Raise :class:`SchemaError` listing every mismatch of ``doc`` against :data:`RESULTS_SCHEMA`."""
    _validate(doc, RESULTS_SCHEMA)
