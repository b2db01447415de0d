"""A study folder's format: ``study.json``, ``runs.jsonl`` and the files written from them.

Its files (:data:`STUDY_FILES`), the header's format tag (:data:`STUDY_FORMAT`), a run's
record (:func:`run_record`, :func:`run_from_record`), the text of ``best.json``
(:func:`best_json`) and the keys every study's JSON ends with (:func:`study_fields`).
Studies (:mod:`agclab.tuning.study_result`, :mod:`agclab.tuning.study`) and the benchmark
read and write folders through this module only.

Reading ``runs.jsonl``: every line is kept, or rejected with a reason and moved aside.

A line of a study's ``runs.jsonl`` is *rejected* when

* it is not JSON, or not a run record (:func:`run_from_record` refuses it), or has no
  integer ``run`` index;
* it belongs to another study: its optimiser, settings, parameter names or bounds are
  not those of the folder's ``study.json``, its index is outside the study's runs, or
  its seed is not the one the study seed gives that index
  (:func:`agclab.tuning.study.derive_seeds`);
* it repeats a run index already read (the first line with an index is kept).

Rejected lines never reach the results.  :func:`scan_runs` returns them, each with its
file, line number and reason; :func:`report_rejected` names each in a
:class:`DamagedRecordWarning` and moves it aside into ``runs.rejected.jsonl`` beside the
file (appended, one JSON object per line with the file, line number, reason, time and
the line's text exactly as it was), then rewrites ``runs.jsonl`` without it -- both
atomically.  Nothing is deleted.
"""

from __future__ import annotations

import json
import os
import warnings
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from agclab import _io
from agclab._io import read_bytes_limited
from agclab.errors import AgclabError, AgclabWarning
from agclab.tuning.base import agclab_version
from agclab.tuning.bounds import tuning_record
from agclab.tuning.identity import IDENTITY_FORMAT, LEGACY_FORMAT
from agclab.tuning.pareto import ParetoRunResult
from agclab.tuning.result import RunResult

__all__ = ["DamagedRecordWarning", "RejectedLine", "scan_runs", "report_rejected", "REJECTED_NAME",
           "run_seed", "MAX_RUNS_FILE", "StudyError", "STUDY_FORMAT", "STUDY_FORMATS_READ", "STUDY_FILES", "study_fields",
           "study_tuning", "best_json", "run_record", "full_params_of", "run_from_record", "read_runs",
           "read_header"]

#: Where rejected lines go, beside ``runs.jsonl``.
REJECTED_NAME = "runs.rejected.jsonl"
#: Largest ``runs.jsonl`` read (a record of a 100-generation run is about 10 KB, so this
#: holds some 100,000 runs); a larger file is refused by its size before it is read.
MAX_RUNS_FILE = 1 << 30


class DamagedRecordWarning(AgclabWarning):
    """A line of ``runs.jsonl`` was rejected (named: file, line number, reason)."""


@dataclass(frozen=True)
class RejectedLine:
    """One rejected line of a ``runs.jsonl``."""

    path: str
    line: int
    reason: str
    text: str

    def message(self, moved_to: str | None = None) -> str:
        tail = f"; moved to {moved_to}" if moved_to else "; left out of the results"
        return f"{self.path} line {self.line}: {self.reason}{tail}"


def run_seed(study_seed: int, index: int) -> int:
    """The seed of run ``index`` of a study with seed ``study_seed``.

    Equal to ``derive_seeds(study_seed, n)[index]`` for every ``n > index``: child
    ``index`` of ``SeedSequence(study_seed).spawn(n)`` is
    ``SeedSequence(study_seed, spawn_key=(index,))``.
    """
    return int(np.random.SeedSequence(int(study_seed), spawn_key=(int(index),)).generate_state(1, np.uint32)[0])


def _same(a, b) -> bool:
    return json.loads(json.dumps(a)) == json.loads(json.dumps(b))


def _foreign(rec: Mapping[str, Any], k: int, header: Mapping[str, Any], n_runs: int) -> str | None:
    """Why ``rec`` (run ``k``) is not a run of the study ``header`` describes, or None."""
    if k < 0 or k >= n_runs:
        return f"run index {k} is outside this study's runs 0..{n_runs - 1}"
    if rec.get("optimizer") != header.get("optimizer"):
        return f"optimizer {rec.get('optimizer')!r}, the study's is {header.get('optimizer')!r} (another study)"
    if not _same(rec.get("settings"), header.get("settings")):
        return "optimizer settings differ from study.json's (another study)"
    prob = header.get("problem") or {}
    # a multi-objective run's record names its parameters once, beside its front
    names = rec.get("names") if "front" in rec else list(rec.get("params", {}))
    if "names" in prob and list(names or ()) != list(prob["names"]):
        return "its parameter names differ from study.json's (another study)"
    b = rec.get("bounds") or {}
    if "lower" in prob and not (_same(b.get("lower"), prob.get("lower")) and _same(b.get("upper"), prob.get("upper"))):
        return "its bounds differ from study.json's (another study)"
    if "seed" in header:
        want = run_seed(int(header["seed"]), k)
        if rec.get("seed") != want:
            return f"seed {rec.get('seed')!r}, but run {k} of this study has seed {want} (another study)"
    return None


def scan_runs(path: str | os.PathLike, header: Mapping[str, Any] | None = None,
              n_runs: int | None = None) -> tuple[dict[int, dict[str, Any]], list[RejectedLine]]:
    """Parse a ``runs.jsonl``; return (records by run index, rejected lines).

    Parameters
    ----------
    path : path
        The file (a missing file has no records).
    header : mapping, optional
        The study's ``study.json`` (its ``optimizer``, ``settings``, ``problem`` and
        ``seed``): records that do not fit it are rejected as another study's.
    n_runs : int, optional
        The study's number of runs (indices ``0..n_runs-1``); default the header's
        ``runs``.
    """

    p = Path(path)
    out: dict[int, dict[str, Any]] = {}
    bad: list[RejectedLine] = []
    if not p.exists():
        return out, bad
    raw = read_bytes_limited(p, "run records (runs.jsonl)", MAX_RUNS_FILE, StudyError)
    if header is not None and n_runs is None:
        try:
            n_runs = int(header.get("runs"))
        except (TypeError, ValueError):
            n_runs = None
    first: dict[int, int] = {}
    for no, bline in enumerate(raw.split(b"\n"), start=1):
        text = bline.decode("utf-8", errors="replace")
        if not text.strip():
            continue

        def reject(reason: str) -> None:
            bad.append(RejectedLine(str(p), no, reason, text))

        try:
            rec = json.loads(text)
        except (ValueError, RecursionError) as exc:
            reject(f"not valid JSON ({getattr(exc, 'msg', exc)})")
            continue
        if not isinstance(rec, dict):
            reject(f"not a run record (a JSON {type(rec).__name__}, not an object)")
            continue
        k = rec.get("run")
        if isinstance(k, bool) or not isinstance(k, int):
            reject(f"no integer run index (run = {k!r})")
            continue
        try:
            run_from_record(rec)
        except AgclabError as exc:
            reject(str(exc))
            continue
        if header is not None:
            why = _foreign(rec, k, header, n_runs if n_runs is not None else k + 1)
            if why:
                reject(why)
                continue
        if k in out:
            reject(f"repeats run {k} of line {first[k]}")
            continue
        first[k] = no
        out[k] = rec
    return out, bad


def report_rejected(path: str | os.PathLike, rejected: list[RejectedLine],
                    records: Mapping[int, Mapping[str, Any]] | None = None, move: bool = True) -> None:
    """Warn about each rejected line and (``move``) move them aside.

    The lines are appended to ``runs.rejected.jsonl`` beside ``path``; then ``path`` is
    rewritten with ``records`` only (sorted by run index).  If the folder cannot be
    written (a read-only copy of a study), the lines stay where they are and the warning
    says so.
    """
    if not rejected:
        return

    p = Path(path)
    dest = p.with_name(REJECTED_NAME)
    moved = None
    if move:
        stamp = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
        try:
            old = dest.read_text(encoding="utf-8") if dest.exists() else ""
            if old and not old.endswith("\n"):
                old += "\n"
            new = "".join(json.dumps({"file": p.name, "line": r.line, "reason": r.reason, "rejected_at": stamp,
                                      "text": r.text}, ensure_ascii=False) + "\n" for r in rejected)
            _io.atomic_write_text(dest, old + new)  # through the module: a test makes it fail
            if records is not None:
                lines = [json.dumps(records[k], allow_nan=False, separators=(",", ":")) for k in sorted(records)]
                _io.atomic_write_text(p, "".join(line + "\n" for line in lines))
            moved = str(dest)
        except (OSError, AgclabError) as exc:
            warnings.warn(f"{p}: could not move {len(rejected)} damaged line(s) aside ({exc}); "
                          "they stay in the file and out of the results", DamagedRecordWarning, stacklevel=2)
    for r in rejected:
        warnings.warn(r.message(moved), DamagedRecordWarning, stacklevel=2)


# --------------------------------------------------------------------------- the folder


#: The format tag of the study.json this agclab writes: ``agclab-study/2``, whose problem
#: identity is a hash of canonical JSON (:mod:`agclab.tuning.identity`).
STUDY_FORMAT = IDENTITY_FORMAT
#: The format tags a study folder may carry: ``agclab-study/1`` (a repr hash) still resumes
#: and compares, through :func:`agclab.tuning.identity.legacy_sha256`.
STUDY_FORMATS_READ = (LEGACY_FORMAT, IDENTITY_FORMAT)


class StudyError(AgclabError):
    """A study folder is inconsistent with the requested study, or unreadable."""


#: The files of a study folder (each written by :func:`_atomic_write`).
STUDY_FILES = ("study.json", "runs.jsonl", "summary.json", "best.json", "pareto.json")


def study_fields(st) -> dict[str, Any]:
    """The keys a study's ``to_dict`` ends with, single- or multi-objective: the run
    records, the problem, optimizer and settings, the seed, the evaluations, wall time,
    resumed runs, the folder and agclab's version."""
    return {
        "runs": st.records(),
        "problem": st.problem,
        "tuning": study_tuning(st.problem),
        "optimizer": str(st.optimizer),
        "settings": st.settings.to_dict(),
        "seed": st.seed,
        "evaluations": st.evaluations,
        "wall_s": st.wall_s,
        "compile_s": float(getattr(st, "compile_s", 0.0)),
        "resumed": st.resumed,
        "out": st.out,
        "version": agclab_version(),
    }


def study_tuning(desc: Mapping[str, Any]) -> dict[str, Any]:
    """What a study records of its bounds and fixed values (``"tuning"`` of ``summary.json``
    and ``--json``; of ``best.json`` when they were requested): ``{"bounds": {tuned name:
    [lo, hi]}, "fixed": {untuned name: value}}``, and ``"requested"``, the requests as given
    (``--bounds 'area*.KI=0:5'``), when there were any."""
    rec = tuning_record(desc)
    if desc.get("requested"):
        rec["requested"] = list(desc["requested"])
    return rec


def best_json(d: Mapping[str, Any]) -> str:
    """The text of ``best.json`` from a study's ``to_dict``: the best (or knee) full decision
    vector by name, which ``agclab simulate --params-file`` reads; with requested bounds or
    fixed values also ``"tuning"`` (:func:`study_tuning`), which ``--params-file`` skips."""
    out = dict(d["best"]["params"])
    if d["problem"].get("requested"):
        out["tuning"] = d["tuning"]
    if d["problem"].get("standards"):  # a standards objective: the best's scores in %, and how
        std = dict(d["problem"]["standards"])
        b = d["best"]
        if "objectives" in b:  # a front's knee
            std.update({n: v for n, v in b["objectives"].items()})
        else:
            std[d["problem"]["objective"]] = b.get(d["problem"]["objective"])
        if b.get("standards") is not None:
            std.update(b["standards"])
        out["standards"] = std
    return json.dumps(out, indent=2, allow_nan=False) + "\n"


def run_record(index: int, r: RunResult, full_params: Mapping[str, float]) -> dict[str, Any]:
    """The record of run ``index`` (a line of ``runs.jsonl``): ``{"run": index}`` and
    ``r.to_dict()``, with ``"full_params"`` (the full decision vector by name) when tuned
    names are fewer than the decision vector's."""
    d = r.to_dict()
    rec = {"run": int(index)}
    rec.update(d)
    if list(full_params) != list(d["params"]):
        rec["full_params"] = dict(full_params)
    return rec


def full_params_of(rec: Mapping[str, Any]) -> dict:
    """A run record's best as the full decision vector by name."""
    return dict(rec.get("full_params") or rec["params"])


def run_from_record(d: Mapping[str, Any]):
    """A run record (a line of ``runs.jsonl``) as its result: a :class:`RunResult`, or a
    :class:`~agclab.tuning.pareto.ParetoRunResult` for the record of a multi-objective run
    (it has a ``front``).

    Raises
    ------
    TuningError
        If the record is malformed.
    """
    if isinstance(d, Mapping) and "front" in d:
        return ParetoRunResult.from_dict(d)
    return RunResult.from_dict(d)


def read_runs(path: str | os.PathLike, header: Mapping[str, Any] | None = None) -> dict[int, dict[str, Any]]:
    """Run records of a ``runs.jsonl`` by run index.

    A damaged line (not JSON, not a run record, or -- given the study's ``header`` --
    another study's) is left out and named in a
    :class:`~agclab.tuning.records.DamagedRecordWarning` (file, line number, reason); this
    function never changes the file (:func:`agclab.tuning.records.report_rejected` moves
    such lines aside).
    """
    out, bad = scan_runs(path, header)
    report_rejected(path, bad, move=False)
    return out


def read_header(path: Path) -> dict[str, Any]:
    """A folder's ``study.json`` as a dict; :class:`StudyError` if it is not one."""
    raw = read_bytes_limited(path, "study header (study.json)", 1 << 24, StudyError)
    try:
        head = json.loads(raw.decode("utf-8"))
    except (ValueError, RecursionError):
        raise StudyError(f"{path}: not valid JSON") from None
    if not isinstance(head, dict):
        raise StudyError(f"{path}: not a study header (a JSON {type(head).__name__}, not an object)")
    return head
