"""Requests the machine cannot hold, output locations that cannot be used, and damaged
result files (issue 12, items 1-3).

* Resources: every request whose memory (estimated from the shapes of the arrays it
  allocates) or step count exceeds what the machine allows is refused before any work
  with a one-line error saying what it would need and what to change (exit 2); the
  memory budget is lowered with ``AGCLAB_MEMORY_LIMIT`` to test the limits without
  allocating anything large.  ``--stride`` brings a refused trajectory within bounds,
  and the Monte Carlo in batches gives the plants and objectives of one big call, bit
  for bit.
* Output: ``--out`` naming an existing file, a folder under a file, a place that cannot
  be written, and a disk that fills while writing (a real file-size limit,
  ``RLIMIT_FSIZE``, on a subprocess) each give one line and exit 2, leave no half file
  and leave an existing result unchanged.
* Damaged runs.jsonl: on ``--resume``, in ``agclab compare`` and in ``reproduce
  --resume`` a line that does not parse, or is another study's, is named (file, line,
  reason), kept out of the results and moved to ``runs.rejected.jsonl``.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import agclab as ag
from agclab.cli import main
from agclab.errors import OutputError, ResourceError
from agclab.tuning.records import REJECTED_NAME, DamagedRecordWarning, run_seed, scan_runs
from agclab.tuning.study import derive_seeds

TUNE = ["tune", "--study", "seed-paper", "--controller", "i", "--ipfc", "--pop", "6", "--generations", "2",
        "--horizon", "2", "--workers", "1"]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(code, err, *needles):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


# --------------------------------------------------------------------------- resources


@pytest.mark.parametrize("args", [["--horizon", "1e9"], ["--dt", "1e-9"], ["--horizon", "50", "--substeps", "10000000"]])
def test_absurd_step_counts_are_refused(capsys, args):
    code, out, err = run(capsys, "simulate", "--controller", "i", *args, "--json")
    one_line_error(code, err, "integration steps", "MAX_STEPS", "--dt")
    assert out == ""


def test_trajectories_beyond_memory_are_refused_and_stride_fits(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("AGCLAB_MEMORY_LIMIT", "2M")
    code, out, err = run(capsys, "simulate", "--controller", "i", "--json", "--out", tmp_path / "o")
    line = one_line_error(code, err, "5,001 time points", "MiB", "AGCLAB_MEMORY_LIMIT", "--stride")
    assert "would need about" in line
    assert not (tmp_path / "o").exists()                 # refused before anything was written
    code, out, err = run(capsys, "simulate", "--controller", "fpid", "--ipfc", "--json", "--stride", "50")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["stride"] == 50 and doc["stable"] is True
    # the API refuses the same request with a ResourceError
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.I, facts=True)
    with pytest.raises(ResourceError, match="stride"):
        ag.simulate_trajectories(cs, cs.layout.default, ag.paper_load(ag.LoadKind.STEP))
    tr = ag.simulate_trajectories(cs, cs.layout.default, ag.paper_load(ag.LoadKind.STEP), stride=50)
    assert tr.t.size == 101 and tr.data.shape == (101, cs.n_signals, 1)


def test_stride_records_every_kth_step_of_the_full_record():
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.PI, facts=True)
    x, load = cs.layout.default, ag.paper_load(ag.LoadKind.STEP)
    full = ag.simulate_trajectories(cs, x, load, horizon=5.0)
    every = ag.simulate_trajectories(cs, x, load, horizon=5.0, stride=7)
    assert every.t.size == 500 // 7 + 1                     # steps 0, 7, ..., 497
    np.testing.assert_allclose(every.t, full.t[::7], rtol=1e-15, atol=0)
    np.testing.assert_array_equal(every.data, full.data[::7])
    np.testing.assert_array_equal(every.objectives, full.objectives)   # the integration is the same
    assert every.data.base is None or every.data.base.shape == every.data.shape  # no padded lanes kept


def test_population_beyond_memory_is_refused(monkeypatch):
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.I, facts=True)
    monkeypatch.setenv("AGCLAB_MEMORY_LIMIT", "1M")
    X = np.tile(cs.layout.default, (20000, 1))
    with pytest.raises(ResourceError, match=r"a population of 20,000 candidates"):
        ag.simulate_population(cs, X, ag.paper_load(ag.LoadKind.STEP), horizon=0.1)


def test_monte_carlo_is_refused_beyond_memory(capsys):
    code, out, err = run(capsys, "robustness", "--controller", "i", "--ipfc", "--samples", "1000000000",
                         "--no-metrics", "--json")
    line = one_line_error(code, err, "Monte Carlo of 1,000,000,000 plants", "GiB", "--samples")
    # the hint names a number of samples that fits
    n = int(line.split("--samples ")[1].split(" ")[0].replace(",", ""))
    assert 1000 < n < 1000000000


def test_monte_carlo_in_batches_equals_one_call(monkeypatch):
    """Batches of 7 plants give the plants and objectives of one batched call, to the bit."""
    import agclab.robustness as rb

    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.PI, facts=True)
    x, load = cs.layout.default, ag.paper_load(ag.LoadKind.STEP)
    one = rb.monte_carlo(cs, x, load, n=40, seed=3, horizon=2.0)
    monkeypatch.setattr(rb, "MC_BATCH", 7)
    many = rb.monte_carlo(cs, x, load, n=40, seed=3, horizon=2.0)
    assert one[0] == many[0]
    np.testing.assert_array_equal(one[1], many[1])
    np.testing.assert_array_equal(one[2].objectives, many[2].objectives)
    np.testing.assert_array_equal(one[2].status, many[2].status)


@pytest.mark.parametrize("what", [["--pop", "1000000000"], ["--runs", "1000000000"], ["--generations", "1000000000"]])
def test_studies_beyond_memory_are_refused(capsys, tmp_path, what):
    code, out, err = run(capsys, *TUNE, *what, "--out", tmp_path / "s")
    one_line_error(code, err, "a study of", "would need about", "--runs")
    assert not (tmp_path / "s").exists()


def test_full_report_beyond_memory_is_refused(capsys, tmp_path):
    code, out, err = run(capsys, "reproduce", "--runs", "100000000", "--out", tmp_path / "r", "--no-progress")
    one_line_error(code, err, "8 configurations x 100,000,000 runs", "TiB", "--runs")
    assert not (tmp_path / "r").exists()


def test_huge_input_files_are_refused_by_size(capsys, tmp_path):
    """A sparse terabyte as load CSV, params file and TOML: refused before it is read."""
    huge = tmp_path / "huge"
    with open(huge, "wb") as fh:
        fh.truncate(1 << 40)
    for args in (["--load-csv", huge], ["--params-file", huge], ["--config", huge]):
        code, out, err = run(capsys, "simulate", "--controller", "i", *args, "--json")
        one_line_error(code, err, str(huge), "1 TiB", "at most")


def test_memory_limit_is_parsed():
    from agclab._resources import fmt_bytes, parse_bytes

    assert parse_bytes("2G") == 2 << 30 and parse_bytes("512MiB") == 512 << 20 and parse_bytes("1500") == 1500
    assert fmt_bytes(201 * (1 << 30)) == "201 GiB"
    with pytest.raises(ResourceError, match="AGCLAB_MEMORY_LIMIT"):
        parse_bytes("lots")


# --------------------------------------------------------------------------- output locations

SIM = ["simulate", "--controller", "pi", "--ipfc", "--horizon", "2"]
ROB = ["robustness", "--controller", "pi", "--ipfc", "--horizon", "2", "--samples", "3", "--no-metrics"]


def _writers(out):
    return [[*SIM, "--out", out], [*TUNE, "--runs", "1", "--out", out], [*ROB, "--out", out],
            ["reproduce", "--quick", "--no-progress", "--out", out],
            ["benchmark-optimizers", "--study", "seed-paper", "--controller", "i", "--ipfc", "--optimizers", "de",
             "--runs", "1", "--max-evaluations", "12", "--pop", "6", "--horizon", "2", "--workers", "1",
             "--out", out]]


def test_out_that_is_an_existing_file(capsys, tmp_path):
    f = tmp_path / "results"
    f.write_text("keep me\n")
    for argv in _writers(f):
        code, out, err = run(capsys, *argv)
        one_line_error(code, err, str(f), "is an existing file")
        assert f.read_text() == "keep me\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_out_under_a_file_or_unwritable(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    for target, needle in ((f / "sub", "is a file"), (Path("/proc/agclab-test/out"), "cannot create the folder")):
        for argv in _writers(target):
            code, out, err = run(capsys, *argv)
            one_line_error(code, err, str(target), needle)


def test_check_out_dir_creates_nothing(tmp_path):
    from agclab._io import check_out_dir

    check_out_dir(tmp_path / "a" / "b" / "c")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(OutputError, match="an empty path"):
        check_out_dir("")


def _limited(limit):
    def pre():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return pre


@pytest.mark.parametrize("argv,limit,victim", [
    (SIM, 50_000, "trajectories.csv"),          # the 2 s CSV is about 88 KB
    ([*TUNE, "--runs", "2"], 1_500, "runs.jsonl"),  # one run's record is about 1.1 KB, two 2.1 KB
])
def test_disk_full_while_writing(tmp_path, argv, limit, victim):
    """A file-size limit makes a write fail as a full disk does: one line, exit 2, and no
    half-written file (Python ignores SIGXFSZ, so the write gets EFBIG).  A file written
    whole before the disk filled stays whole: runs.jsonl keeps the first run."""
    out = tmp_path / "o"
    p = subprocess.run([sys.executable, "-m", "agclab", *argv, "--out", str(out)], capture_output=True,
                       text=True, preexec_fn=_limited(limit), timeout=300)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    assert "cannot write" in lines[0] and "file too large" in lines[0] and victim in lines[0]
    assert not list(out.glob(".*.tmp"))                   # the temporary file is gone
    for f in out.glob("*.json"):
        json.loads(f.read_text())                       # what was written is whole
    if victim == "trajectories.csv":
        assert not (out / victim).exists()
    else:
        recs = [json.loads(l) for l in (out / victim).read_text().splitlines()]
        assert [r["run"] for r in recs] == [0]


def test_interrupted_write_leaves_the_old_file(tmp_path, monkeypatch):
    from agclab import _io

    p = tmp_path / "best.json"
    _io.atomic_write_text(p, '{"old": 1}\n')

    class Boom(OSError):
        pass

    def fail(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", fail)
    with pytest.raises(OutputError, match=r"best\.json: cannot write \(no space left on the device\)"):
        _io.atomic_write_text(p, '{"new": 2}\n')
    assert p.read_text() == '{"old": 1}\n'
    assert [q.name for q in tmp_path.iterdir()] == ["best.json"]


# --------------------------------------------------------------------------- damaged runs.jsonl


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("study") / "s"
    assert main([*TUNE, "--runs", "3", "--seed", "4", "--out", str(d), "--json"]) == 0
    return d


def _damage(folder: Path) -> list[str]:
    """Garble run 1's line, add another study's record and a repeat; returns the bad lines."""
    p = folder / "runs.jsonl"
    lines = p.read_text().splitlines()
    foreign = json.loads(lines[2])
    foreign["seed"] = foreign["seed"] + 1                       # run 2, but another study's seed
    bad = [lines[1][: len(lines[1]) // 2], json.dumps(foreign), lines[0], "[1, 2, 3]"]
    p.write_text("\n".join([lines[0], bad[0], bad[1], lines[2], bad[2], bad[3]]) + "\n")
    return bad


def _check_moved(folder: Path, bad, err: str):
    rej = [json.loads(l) for l in (folder / REJECTED_NAME).read_text().splitlines()]
    assert [r["text"] for r in rej] == bad                 # the lines exactly as they were
    assert [r["line"] for r in rej] == [2, 3, 5, 6]
    reasons = [r["reason"] for r in rej]
    assert "not valid JSON" in reasons[0]
    assert "another study" in reasons[1] and "seed" in reasons[1]
    assert "repeats run 0 of line 1" in reasons[2]
    assert "not a run record" in reasons[3]
    for r in rej:                                          # each named in a warning: file, line, reason
        assert f"runs.jsonl line {r['line']}: {r['reason']}; moved to " in err
    assert err.count(": warning: ") == 4


def test_resume_names_and_moves_damaged_lines(capsys, study_dir, tmp_path):
    import shutil

    d = tmp_path / "s"
    shutil.copytree(study_dir, d)
    good = [json.loads(l) for l in (d / "runs.jsonl").read_text().splitlines()]
    bad = _damage(d)
    code, out, err = run(capsys, *TUNE, "--runs", "3", "--seed", "4", "--out", d, "--resume", "--json")
    assert code == 0, err
    _check_moved(d, bad, err)
    doc = json.loads(out)
    assert doc["resumed"] == 2                              # runs 0 and 2 kept; run 1 runs again
    assert [r["seed"] for r in doc["runs"]] == list(derive_seeds(4, 3))
    assert [r["objective"] for r in doc["runs"]] == [r["objective"] for r in good]   # same seeds, same runs
    recs, rejected = scan_runs(d / "runs.jsonl", json.loads((d / "study.json").read_text()))
    assert sorted(recs) == [0, 1, 2] and rejected == []


def test_compare_names_and_moves_damaged_lines(capsys, study_dir, tmp_path):
    import shutil

    a, b = tmp_path / "a", tmp_path / "b"
    shutil.copytree(study_dir, a)
    shutil.copytree(study_dir, b)
    bad = _damage(a)
    code, out, err = run(capsys, "compare", a, b, "--json")
    assert code == 0, err
    _check_moved(a, bad, err)
    doc = json.loads(out)
    assert doc["a"]["summary"]["n"] == 2 and doc["b"]["summary"]["n"] == 3
    assert sorted(json.loads(l)["run"] for l in (a / "runs.jsonl").read_text().splitlines()) == [0, 2]


def test_read_only_study_keeps_its_lines_and_says_so(study_dir, tmp_path, monkeypatch):
    import shutil

    from agclab import _io
    from agclab.tuning.study import load_study

    d = tmp_path / "s"
    shutil.copytree(study_dir, d)
    _damage(d)
    before = (d / "runs.jsonl").read_text()

    def refuse(path, text, encoding="utf-8"):
        raise OutputError(f"{path}: cannot write (read-only)")

    monkeypatch.setattr(_io, "atomic_write_text", refuse)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        res = load_study(d)
    msgs = [str(x.message) for x in w if issubclass(x.category, DamagedRecordWarning)]
    assert any("could not move 4 damaged line(s) aside" in m for m in msgs)
    assert sum("left out of the results" in m for m in msgs) == 4
    assert res.indices == (0, 2) and (d / "runs.jsonl").read_text() == before


def test_run_seed_is_derive_seeds():
    seeds = derive_seeds(11, 40)
    assert [run_seed(11, k) for k in range(40)] == list(seeds)


def test_reproduce_resume_moves_damaged_lines(quick_report, tmp_path):
    """reproduce --resume goes through the same study code: a garbled line of one
    configuration of a copy of the quick study is named, moved aside and its run done again."""
    import shutil

    from agclab.reproduce import ReproduceOptions, reproduce

    out = tmp_path / "r"
    shutil.copytree(quick_report[0], out)
    p = out / "runs" / "de-pi" / "runs.jsonl"
    lines = p.read_text().splitlines()
    p.write_text("\n".join([lines[0], lines[1][:40], *lines[2:]]) + "\n")
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        R = reproduce(ReproduceOptions(quick=True, out=out, resume=True, progress=False, formats=("png",)))
    msgs = [str(x.message) for x in w if issubclass(x.category, DamagedRecordWarning)]
    assert len(msgs) == 1 and "de-pi/runs.jsonl line 2: not valid JSON" in msgs[0], msgs
    assert json.loads((p.parent / REJECTED_NAME).read_text())["text"] == lines[1][:40]
    runs = R["settings"]["runs"]
    assert R["run_info"]["resumed_runs"] == runs * 8 - 1
    assert len(p.read_text().splitlines()) == runs
    # the run done again is the run that was lost
    assert [json.loads(l) for l in p.read_text().splitlines()][1]["objective"] == json.loads(lines[1])["objective"]
