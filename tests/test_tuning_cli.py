"""``agclab tune`` and ``agclab compare``: the command-line contract of issue 3."""

from __future__ import annotations

import json
import os
import pty
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from agclab import I, load_builtin
from agclab.compiled import compile_system
from agclab.cli import main

SMALL = ["--study", "seed-paper", "--runs", "2", "--pop", "6", "--generations", "2",
         "--horizon", "5", "--workers", "1"]


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_tune_json_contract(capsys, tmp_path):
    out_dir = tmp_path / "study"
    rc, out, err = run(capsys, "tune", *SMALL, "--controller", "i", "--ipfc", "--json",
                       "--out", str(out_dir))
    assert rc == 0, err
    assert out.count("\n") == 1  # one JSON object, no progress output off a terminal
    assert err == ""
    d = json.loads(out)
    names = list(compile_system(load_builtin("seed-paper"), I, facts=True).layout.names)
    assert list(d["best"]["params"]) == names
    assert isinstance(d["best"]["objective"], float)
    assert len(d["runs"]) == 2
    for r in d["runs"]:
        for k in ("seed", "objective", "params", "evaluations", "wall_s"):
            assert k in r
        assert list(r["params"]) == names
        assert r["evaluations"] == 6 * 3
    assert d["best"]["objective"] == min(r["objective"] for r in d["runs"])
    lines = [json.loads(l) for l in (out_dir / "runs.jsonl").read_text().splitlines()]
    assert lines == d["runs"]
    assert json.loads((out_dir / "best.json").read_text()) == d["best"]["params"]

    # resume: nothing left to do, same records
    rc, out2, err = run(capsys, "tune", *SMALL, "--controller", "i", "--ipfc", "--json",
                        "--out", str(out_dir), "--resume")
    assert rc == 0, err
    d2 = json.loads(out2)
    assert d2["runs"] == d["runs"] and d2["resumed"] == 2


def test_lockstep_option_keeps_the_runs(capsys):
    """``--lockstep 1`` (one run at a time) and ``--lockstep 3`` give the same records."""
    argv = ["tune", "--study", "seed-paper", "--runs", "3", "--pop", "6", "--generations", "3",
            "--horizon", "5", "--workers", "1", "--controller", "i", "--ipfc", "--json"]
    runs = []
    for k in ("1", "3"):
        rc, out, err = run(capsys, *argv, "--lockstep", k)
        assert rc == 0, err
        runs.append([{n: v for n, v in r.items() if n != "wall_s"} for r in json.loads(out)["runs"]])
    assert runs[0] == runs[1]


def test_tune_pso_and_human_output(capsys, tmp_path):
    # (every test here uses I + IPFC: each controller/device set is one generated kernel to
    # compile on a fresh machine)
    rc, out, err = run(capsys, "tune", *SMALL, "--controller", "i", "--ipfc", "--optimizer",
                       "pso", "--objective", "ise", "--seed", "3", "--json")
    assert rc == 0, err
    d = json.loads(out)
    rc, out, err = run(capsys, "tune", *SMALL, "--controller", "i", "--ipfc", "--optimizer",
                       "pso", "--objective", "ise", "--seed", "3")
    assert rc == 0, err
    assert "ISE" in out and "PSO" in out
    if d["best"]["stable"]:   # the table of the best's parameters, and its verdict
        assert "best run" in out and "area1.KI" in out and "ipfc3.kb" in out and "stable (spectral" in out
    else:                      # a small budget may find no stable best: said, and no table
        assert "no run found a stable best" in out and "no best.json" in out and "area1.KI" not in out


def test_compare_cli(capsys, tmp_path):
    for name, opt in (("a", "de"), ("b", "pso")):
        rc, _, err = run(capsys, "tune", *SMALL, "--controller", "i", "--ipfc", "--optimizer",
                         opt, "--out", str(tmp_path / name))
        assert rc == 0, err
    rc, out, err = run(capsys, "compare", str(tmp_path / "a"), str(tmp_path / "b"), "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert {"u", "p_value", "a12", "rank_biserial", "significant"} <= set(d)
    rc, out, err = run(capsys, "compare", str(tmp_path / "a"), str(tmp_path / "b"))
    assert rc == 0 and "Mann-Whitney" in out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["tune", "--study", "seed-paper", "--controller", "i", "--resume"], "--resume needs --out"),
        (["tune", "--study", "seed-paper", "--controller", "i", "--pop", "2"], "pop_size"),
        (["tune", "--study", "seed-paper", "--controller", "i", "--runs", "0"], "--runs"),
        (["tune", "--study", "nope", "--controller", "i"], "nope"),
        (["tune", "--config", "/no/such/file.toml", "--controller", "i"], "file.toml"),
        (["tune", "--study", "seed-paper", "--controller", "i", "--horizon", "0.015"], "horizon"),
        (["compare", "/no/a", "/no/b"], "not a study folder"),
        (["tune", "--study", "seed-paper", "--controller", "i", "--lockstep", "0"], "--lockstep"),
    ],
)
def test_user_errors_are_one_line_and_status_2(capsys, argv, message):
    rc, out, err = run(capsys, *argv)
    assert rc == 2
    assert err.count("\n") == 1 and message in err
    assert "Traceback" not in err


def test_folder_with_other_study_is_refused(capsys, tmp_path):
    rc, _, err = run(capsys, "tune", *SMALL, "--controller", "i", "--ipfc", "--out", str(tmp_path))
    assert rc == 0, err
    rc, _, err = run(capsys, "tune", *SMALL, "--controller", "pi", "--ipfc", "--out",
                     str(tmp_path), "--resume")
    assert rc == 2 and "different study" in err


def test_lead_cli_wires_tune():
    import argparse

    from agclab.cli import build_parser

    p = build_parser()
    assert isinstance(p, argparse.ArgumentParser)
    ns = p.parse_args(["tune", "--study", "seed-paper", "--controller", "fpid", "--ipfc"])
    assert ns.controller == "fpid" and ns.ipfc and ns.runs == 30
    ns = p.parse_args(["compare", "a", "b"])
    assert (ns.dir_a, ns.dir_b) == ("a", "b")


def test_live_progress_only_on_a_terminal(capsys, monkeypatch, tmp_path):
    """On a terminal the live line goes to stderr (stdout keeps the result); off one,
    nothing but the result is printed (checked by the JSON test above)."""
    from agclab.cli import tune as tcli

    monkeypatch.setattr(tcli.sys.stdout, "isatty", lambda: True, raising=False)
    seen = []
    orig = tcli.LiveReporter.generation

    def spy(self, *a):
        seen.append(a)
        return orig(self, *a)

    monkeypatch.setattr(tcli.LiveReporter, "generation", spy)
    rc, out, err = run(capsys, "tune", *SMALL, "--controller", "i", "--ipfc", "--json")
    assert rc == 0, err
    json.loads(out)
    assert len(seen) == 2 * 3  # two runs, generations 0..2
    assert {s[1] for s in seen} == {0, 1, 2}


def _drain(fd: int, chunks: list) -> None:
    while True:
        try:
            b = os.read(fd, 4096)
        except OSError:          # EIO: the child closed its end of the terminal
            return
        if not b:
            return
        chunks.append(b)


def test_live_progress_line_on_stderr_of_a_terminal():
    """A real ``agclab tune`` with stdout and stderr on two pseudo-terminals: the live line
    (label, runs done, best so far, rate) is drawn on stderr, ends with the final best and
    is erased (transient); stdout carries the JSON result alone."""
    out_m, out_s = pty.openpty()
    err_m, err_s = pty.openpty()
    env = dict(os.environ, TERM="xterm", COLUMNS="150")
    proc = subprocess.Popen([sys.executable, "-m", "agclab", "tune", *SMALL, "--controller", "i", "--ipfc",
                             "--json"], stdin=subprocess.DEVNULL, stdout=out_s, stderr=err_s, env=env)
    os.close(out_s)
    os.close(err_s)
    chunks = ([], [])
    readers = [threading.Thread(target=_drain, args=(fd, c)) for fd, c in zip((out_m, err_m), chunks)]
    for t in readers:
        t.start()
    try:
        rc = proc.wait(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
        for t in readers:
            t.join(timeout=10)
        os.close(out_m)
        os.close(err_m)
    out, err = (b"".join(c).decode() for c in chunks)
    assert rc == 0, err
    doc = json.loads(out)
    assert "eval/s" not in out
    # a cold kernel cache first prints the compile notice as a line of its own ("compiling
    # kernels for ... (first use; cached afterwards)\r\n"): the live line's first frame then
    # starts after that newline
    frames = [f.replace("\x1b[2K", "").lstrip("\n") for f in err.split("\r")]
    lines = [f for f in frames if "eval/s" in f]
    assert lines, err
    assert all(f.removeprefix("\x1b[?25l").startswith("de i+ipfc  runs ") for f in lines), lines
    assert "runs 0/2" in lines[0] and any("gen " in f for f in lines)
    best = f"best {doc['summary']['best']:.6g} "
    assert "runs 2/2" in lines[-1] and best in lines[-1], (lines[-1], best)
    assert err.rfind("\x1b[2K") > err.rfind("eval/s")    # transient: erased at the end
