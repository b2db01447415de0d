"""Session check: no process started by the test run outlives it.

Every process the suite starts -- a CLI subprocess, a study's worker pool, its progress
manager, a Dask ``LocalCluster`` -- inherits the environment variable set below, also
after its parent died and it was re-parented to init, so at the end of the session the
processes that carry this session's token are exactly the survivors.  They get a few
seconds to finish exiting; any still alive are listed with the test that was running
when each was started, killed, and the session fails.  The only exceptions are this
process's own multiprocessing resource tracker, which exits when pytest does, and, under
pytest-xdist (``make test`` runs ``-n auto --dist loadfile``), the controller's own workers: each worker
sets a token of its own and checks the processes its tests started.

Needs psutil (installed with ``distributed``); without it the check is skipped with a
note.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import uuid

import pytest

pytest_plugins = ["pytester"]  # tests/test_stopping.py runs an inner session

TOKEN_VAR = "AGCLAB_TEST_SESSION"
TOKEN = uuid.uuid4().hex
os.environ[TOKEN_VAR] = TOKEN  # before any test starts a process

#: Seconds the survivors get to finish exiting (a worker killed by the last test).
SETTLE_S = 5.0

_started: list[list] = []  # [start, end, test id] of every test, on the clock of _now
_report: list[str] = []  # the survivors (fails the session)
_notes: list[str] = []


def _clocks():
    """(now, start of a psutil.Process) on one clock.  Linux: seconds since boot, as /proc
    counts a process's start (``create_time`` minus psutil's boot time, which is whole
    seconds and would misplace a start by up to 1 s); elsewhere the wall clock."""
    try:
        import psutil

        time.clock_gettime(time.CLOCK_BOOTTIME)
        boot = psutil.boot_time()
        return (lambda: time.clock_gettime(time.CLOCK_BOOTTIME),
                lambda p: p.create_time() - boot)
    except (ImportError, AttributeError, OSError):
        return time.time, lambda p: p.create_time()


_now, _start_of = _clocks()


def pytest_runtest_logstart(nodeid, location):
    _started.append([_now(), None, nodeid])


def pytest_runtest_logfinish(nodeid, location):
    if _started and _started[-1][2] == nodeid:
        _started[-1][1] = _now()


def session_processes():
    """Processes other than this one that carry this session's token (psutil.Process)."""
    import psutil

    me = os.getpid()
    out = []
    for p in psutil.process_iter(["ppid", "cmdline"]):
        if p.pid == me:
            continue
        try:
            if p.environ().get(TOKEN_VAR) != TOKEN:
                continue
        except (psutil.Error, OSError):  # another user's process, a zombie, or gone
            continue
        cmd = " ".join(p.info["cmdline"] or ())
        if p.info["ppid"] == me and "multiprocessing.resource_tracker" in cmd:
            continue  # this process's own tracker: it ends with us
        if p.info["ppid"] == me and "exec(eval(sys.stdin.readline()))" in cmd:
            # a pytest-xdist worker of this (controller) process, started by execnet: it ends
            # with the session, and runs this check on the processes its own tests started
            # (each worker's conftest sets a token of its own)
            continue
        out.append(p)
    return out


def _test_at(t: float) -> str:
    """The test(s) running at time ``t`` (a process start, known to 10 ms)."""
    tick = 0.01
    hits = [nodeid for start, end, nodeid in _started
            if start - tick <= t and (end is None or t <= end + tick)]
    return " or ".join(hits) if hits else "(between tests)"


@pytest.hookimpl(tryfirst=True)
def pytest_sessionfinish(session, exitstatus):
    try:
        import psutil
    except ImportError:
        _notes.append("leftover-process check skipped: psutil is not installed")
        return
    procs = session_processes()
    if not procs:
        return
    _, alive = psutil.wait_procs(procs, timeout=SETTLE_S)
    alive = [p for p in alive if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    if not alive:
        return
    for p in alive:
        try:
            desc = f"pid {p.pid} (parent {p.ppid()}): {' '.join(p.cmdline())[:160]}"
            started = _start_of(p)
        except psutil.Error:
            continue
        _report.append(f"{desc}\n    started during {_test_at(started)}")
        try:
            p.kill()
        except psutil.Error:
            pass
    if _report:
        _report.insert(0, f"{len(alive)} process(es) started by the tests outlived them "
                          f"(killed now):")
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter):
    for line in _notes:
        terminalreporter.write_line(line)
    if _report:
        terminalreporter.section("leftover processes", sep="=", red=True)
        for line in _report:
            terminalreporter.write_line(line)


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory, worker_id):
    """``agclab reproduce --quick`` once per session, as a user runs it: (folder, results).

    About a minute (two thirds of it numba compiles on a cold cache); the browser test opens
    its report, ``test_hardening.py`` resumes a copy of it.  Tests must not change it.
    Once per session, not once per pytest-xdist worker: the workers share the run through
    the session's common temporary folder, the first to ask runs it under a file lock and
    the others wait for it and read the same folder and output.
    """
    import fcntl

    root = tmp_path_factory.getbasetemp()
    if worker_id != "master":   # a worker's basetemp is a folder of the session's
        root = root.parent
    out = root / "quick-report" / "seed-paper"
    stdout = out.parent / "stdout.txt"
    with open(root / "quick-report.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)   # released when the file closes
        if not stdout.exists():            # (a failed run writes none: the next asker retries)
            out.parent.mkdir(parents=True, exist_ok=True)
            p = subprocess.run([sys.executable, "-m", "agclab", "reproduce", "--quick", "--no-progress", "--out",
                                str(out)], capture_output=True, text=True, timeout=1200)
            assert p.returncode == 0, p.stderr[-3000:]
            stdout.write_text(p.stdout)
    text = stdout.read_text()
    assert "of the paper's claims hold" in text
    # not a terminal: a line per tuned configuration, in order, instead of minutes of silence
    from agclab.reproduce.study import CONFIGS

    tuned = [ln for ln in text.splitlines() if ln.startswith("agclab reproduce: tuned ")]
    assert [ln.split(" ")[3] for ln in tuned] == [f"{k}/{len(CONFIGS)}" for k in range(1, len(CONFIGS) + 1)]
    assert all(f" {c.label}: " in ln for ln, c in zip(tuned, CONFIGS))
    return out, json.loads((out / "results.json").read_text())
