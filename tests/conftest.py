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


#: Seconds each of the heaviest test files took from an empty kernel cache (the sum of its
#: tests' durations, setup included: ``pytest -n 2 --dist loadfile --durations=0`` at
#: a5402d8 on the 2-core machine, 2026-12-24); the rest took under 8 s each.
#: Under pytest-xdist's ``--dist loadfile`` (``make test``) the files are handed to the
#: workers in this order, the heaviest first, and the others after them in the order they
#: were collected: no long file starts last and leaves the other core idle at the end.
#: xdist's own default instead sorts the files by their number of tests, which put
#: test_doc_examples (16 tests, 146 s) near the end.  The order among the first five also
#: keeps files that compile the same kernels apart in time (test_reference_solve_ivp and
#: test_cli_sweep share 18 kernels, about 69 s of compiles: started together, as xdist's
#: order did, both workers compiled three of them at once).  A file's place changes only
#: when its tests run, never what they check.
FILE_SECONDS = {
    "test_golden.py": 259, "test_doc_examples.py": 146, "test_reference_solve_ivp.py": 140,
    "test_catalogue_controllers.py": 149, "test_cli_sweep.py": 113, "test_sparse_recording.py": 92,
    "test_stopping.py": 58, "test_sampled_agc.py": 53, "test_hardening.py": 46, "test_adapters.py": 41,
    "test_storage.py": 35, "test_ext_facts.py": 30, "test_verdicts.py": 29, "test_renewables.py": 27,
    "test_reproduce.py": 26, "test_catalogue_study.py": 23, "test_decay.py": 23,
    "test_user_components.py": 22, "test_network.py": 20, "test_reference_control.py": 19,
    "test_standards_study.py": 18, "test_pareto.py": 18, "test_ext_plants.py": 18,
    "test_simulate_batch.py": 17, "test_adapters_optimise.py": 16, "test_fuzzy_data.py": 14,
    "test_tuning_study.py": 11, "test_benchmark_optimizers.py": 11, "test_closed_form.py": 11,
    "test_custom_optimizer.py": 10, "test_tuning_cli.py": 10, "test_tuning_problem.py": 9,
    "test_report_browser.py": 9, "test_import_structure.py": 8, "test_consistency.py": 8,
}
#: the first five in this order (not by their seconds): see FILE_SECONDS
FIRST = ("test_golden.py", "test_doc_examples.py", "test_reference_solve_ivp.py",
         "test_catalogue_controllers.py", "test_cli_sweep.py")


def _file_rank(name: str) -> tuple:
    if name in FIRST:
        return (0, FIRST.index(name))
    return (1, -FILE_SECONDS.get(name, 0))


def pytest_configure(config):
    # --dist loadfile: the files go to the workers in the order of pytest_collection_modifyitems
    # below, not re-sorted by their number of tests (xdist's default, --loadscope-reorder)
    if getattr(config.option, "dist", "no") == "loadfile":
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(session, config, items):
    """The heaviest files first (FILE_SECONDS); the tests of a file keep their order."""
    if getattr(config.option, "dist", "no") != "loadfile" and not os.environ.get("PYTEST_XDIST_WORKER"):
        return
    files = {}
    for it in items:
        files.setdefault(it.path, []).append(it)
    order = sorted(files, key=lambda path: _file_rank(path.name))   # stable: the rest keep
    items[:] = [it for path in order for it in files[path]]        # the collection order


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
