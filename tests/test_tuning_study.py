"""Multi-run studies: seeds, runs.jsonl, resume after kill -9, processes and Dask give
the same per-seed results, summaries and the Mann-Whitney comparison."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from agclab import I, load_builtin
from agclab.tuning import DESettings, Optimizer, PSOSettings, RunResult, TuningError
from agclab.tuning.compare import compare_dirs, compare_values
from agclab.tuning.problem import build_problem
from agclab.tuning.records import DamagedRecordWarning
from agclab.tuning.study import StudyError, Summary, derive_seeds, load_study, read_runs, run_study

H = 5.0
SETTINGS = DESettings(pop_size=8, generations=4)


@pytest.fixture(scope="module")
def problem():
    return build_problem(load_builtin("seed-paper"), I, facts=True, horizon=H)


def strip(records):
    """Records without their wall times (the only field that varies between runs)."""
    out = []
    for r in records:
        r = dict(r)
        r.pop("wall_s")
        out.append(r)
    return out


def lines(folder):
    return [json.loads(l) for l in (Path(folder) / "runs.jsonl").read_text().splitlines()]


def test_derive_seeds():
    a = derive_seeds(7, 30)
    assert a[:10] == derive_seeds(7, 10)  # growing a study keeps the earlier seeds
    assert len(set(a)) == 30 and all(0 <= s < 2**32 for s in a)
    assert derive_seeds(8, 3) != a[:3]
    # agclab's own guard, not numpy's SeedSequence error: the type and the message say so
    with pytest.raises(TuningError, match=r"^seed: -1; need an integer >= 0$"):
        derive_seeds(-1, 3)
    with pytest.raises(TuningError, match=r"^seed: True; need an integer >= 0$"):
        derive_seeds(True, 3)  # numpy would take a bool as the seed 1
    with pytest.raises(TuningError, match=r"^runs: 0; need an integer >= 1$"):
        derive_seeds(1, 0)  # numpy would return no seeds at all


def test_serial_study_files_and_summary(problem, tmp_path):
    res = run_study(problem, Optimizer.DE, SETTINGS, runs=3, seed=1, out=tmp_path, workers=1)
    recs = lines(tmp_path)
    assert [r["run"] for r in recs] == [0, 1, 2]
    assert [r["seed"] for r in recs] == list(derive_seeds(1, 3))
    for r in recs:
        assert list(r)[:6] == ["run", "seed", "objective", "params", "evaluations", "wall_s"]
        assert list(r["params"]) == list(problem.names)
        assert r["evaluations"] == 8 * 5
        RunResult.from_dict(r)
    # the summary counts a run whose best is not stable by its verdict (agclab.verdict:
    # eigenvalues of this linear loop) as unstable (+inf), whatever its 5 s ITAE
    assert len(res.verdicts) == 3
    obj = np.array([r["objective"] if v["stable"] else np.inf for r, v in zip(recs, res.verdicts)])
    s = res.summary
    assert s.n_finite == sum(v["stable"] for v in res.verdicts) >= 1
    assert s.best == obj.min() and s.worst == obj.max() and s.median == np.median(obj)
    if np.all(np.isfinite(obj)):
        assert s.mean == pytest.approx(obj.mean()) and s.std == pytest.approx(obj.std(ddof=1))
    else:
        assert math.isinf(s.mean) and math.isinf(s.std)
    best = json.loads((tmp_path / "best.json").read_text())
    assert list(best) == list(problem.compiled.layout.names)
    assert problem(np.array([list(best.values())]))[0] == s.best
    summ = json.loads((tmp_path / "summary.json").read_text())
    assert summ["best"]["objective"] == s.best and summ["summary"]["n"] == 3
    d = res.to_dict()
    assert d["best"]["params"] == best and len(d["runs"]) == 3
    json.dumps(d, allow_nan=False)
    again = load_study(tmp_path)
    assert strip(again.records()) == strip(recs)


def test_folder_guards(problem, tmp_path):
    run_study(problem, Optimizer.DE, SETTINGS, runs=2, seed=1, out=tmp_path, workers=1)
    with pytest.raises(StudyError, match="--resume"):
        run_study(problem, Optimizer.DE, SETTINGS, runs=2, seed=1, out=tmp_path, workers=1)
    with pytest.raises(StudyError, match="seed"):
        run_study(problem, Optimizer.DE, SETTINGS, runs=2, seed=2, out=tmp_path, resume=True)
    with pytest.raises(StudyError, match="generations"):
        run_study(problem, Optimizer.DE, SETTINGS.with_(generations=5), runs=2, seed=1,
                  out=tmp_path, resume=True)
    # resuming a complete study runs nothing and keeps the records
    before = lines(tmp_path)
    res = run_study(problem, Optimizer.DE, SETTINGS, runs=2, seed=1, out=tmp_path, resume=True)
    assert res.resumed == 2 and lines(tmp_path) == before
    # growing it runs only the new seeds
    res = run_study(problem, Optimizer.DE, SETTINGS, runs=3, seed=1, out=tmp_path, resume=True)
    assert res.resumed == 2 and lines(tmp_path)[:2] == before and len(res.runs) == 3


def test_unparsable_lines_are_ignored(problem, tmp_path):
    run_study(problem, Optimizer.DE, SETTINGS, runs=2, seed=1, out=tmp_path, workers=1)
    p = tmp_path / "runs.jsonl"
    p.write_text(p.read_text() + '{"run": 5, "seed": 1, "objec')
    with pytest.warns(DamagedRecordWarning, match=r"runs\.jsonl line 3: not valid JSON"):
        assert sorted(read_runs(p)) == [0, 1]       # named in a warning, never silently


_KILL_SCRIPT = textwrap.dedent(
    """
    import sys, time
    from agclab import I, load_builtin
    from agclab.tuning import DESettings, Optimizer
    from agclab.tuning.problem import build_problem
    from agclab.tuning.study import Reporter, run_study

    class Stall(Reporter):
        # two runs written, then the study stalls (its workers still computing the
        # others) until the test kills it: the kill always lands mid-study
        wants_generations = True  # with the progress manager process too
        done = 0

        def run_done(self, record):
            self.done += 1
            if self.done == 2:
                time.sleep(600)

    p = build_problem(load_builtin("seed-paper"), I, facts=True, horizon={H})
    run_study(p, Optimizer.DE, DESettings(pop_size=8, generations=40), runs=6, seed=4,
              out=sys.argv[1], workers=2, lockstep=1, reporter=Stall())
    """
)


def test_resume_after_kill_gives_the_same_runs(problem, tmp_path):
    """kill -9 of a study with 2 worker processes and a progress manager: every one of
    them exits (parent-death signal), runs.jsonl holds the 2 runs written, a temporary
    file left by a write the kill interrupted is deleted on resume, and the resumed
    study equals an uninterrupted one."""
    psutil = pytest.importorskip("psutil")
    s = DESettings(pop_size=8, generations=40)
    straight = tmp_path / "straight"
    killed = tmp_path / "killed"
    run_study(problem, Optimizer.DE, s, runs=6, seed=4, out=straight, workers=1)
    proc = subprocess.Popen([sys.executable, "-c", _KILL_SCRIPT.format(H=H), str(killed)],
                            stderr=subprocess.PIPE, text=True)
    tree = []
    try:
        deadline = time.monotonic() + 240
        p = killed / "runs.jsonl"
        while not (p.exists() and len(p.read_text().splitlines()) >= 2):
            assert proc.poll() is None, f"the study ended ({proc.returncode}): {proc.stderr.read()}"
            assert time.monotonic() < deadline, "no 2 finished runs after 240 s"
            time.sleep(0.02)
        tree = psutil.Process(proc.pid).children(recursive=True)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        # every worker (and the manager, the resource tracker) exits with its parent;
        # 10 s: the "a few seconds" (5) twice over, for a loaded machine
        _, alive = psutil.wait_procs(tree, timeout=10)
        alive = [q for q in alive if q.is_running() and q.status() != psutil.STATUS_ZOMBIE]
        assert not alive, f"outlived their parent: {[' '.join(q.cmdline()) for q in alive]}"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for q in tree:  # leave nothing behind, even when failing
            try:
                q.kill()
            except psutil.Error:
                pass
    assert len(tree) >= 4  # 2 workers, the manager, the resource tracker
    part = lines(killed)
    ref = {r["run"]: r for r in strip(lines(straight))}
    assert len(part) == 2 and all(ref[r["run"]] == r for r in strip(part))
    # the rename is atomic, so a kill mid-write leaves the old runs.jsonl and a stray
    # temporary file of the dead process; nothing reads it and resume deletes it
    stray = killed / f".runs.jsonl.{proc.pid}.tmp"
    stray.write_text(json.dumps(part[0]) + "\n" + '{"run": 1, "se')
    res = run_study(problem, Optimizer.DE, s, runs=6, seed=4, out=killed, resume=True, workers=1)
    assert res.resumed == 2
    assert not stray.exists() and not list(killed.glob(".*.tmp"))
    assert strip(lines(killed)) == strip(lines(straight))


def test_a_live_writers_temporary_file_is_kept(problem, tmp_path):
    run_study(problem, Optimizer.DE, SETTINGS, runs=1, seed=1, out=tmp_path, workers=1)
    mine = tmp_path / f".runs.jsonl.{os.getppid()}.tmp"  # a live process (pytest's parent)
    mine.write_text("partial")
    run_study(problem, Optimizer.DE, SETTINGS, runs=2, seed=1, out=tmp_path, resume=True, workers=1)
    assert mine.read_text() == "partial"


def test_a_stop_during_a_write_still_saves_the_run(problem, tmp_path, monkeypatch):
    """Ctrl-C / SIGTERM (KeyboardInterrupt) raised while runs.jsonl is being rewritten for
    a finished run: the interrupted write is redone before the study stops."""
    import agclab.tuning.study as study

    real, calls = study._write_runs, []

    def interrupted_once(path, records):
        calls.append(len(records))
        if len(calls) == 2:
            raise KeyboardInterrupt  # the second run finished; its write never happened
        real(path, records)

    monkeypatch.setattr(study, "_write_runs", interrupted_once)
    with pytest.raises(KeyboardInterrupt):
        run_study(problem, Optimizer.DE, SETTINGS, runs=4, seed=6, out=tmp_path, workers=1,
                  lockstep=1)
    assert calls == [1, 2, 2]  # the retry after the interruption
    ref = run_study(problem, Optimizer.DE, SETTINGS, runs=2, seed=6, workers=1, lockstep=1)
    assert strip(lines(tmp_path)) == strip(ref.records())


def test_harvest_passes_on_finished_unwritten_groups():
    """A stopped pool study writes the groups that finished but were not yet written."""
    from concurrent.futures import Future

    from agclab.tuning.study import _harvest

    def fut(result=None, exc=None, done=True):
        f = Future()
        if done:
            f.set_exception(exc) if exc else f.set_result(result)
        return f

    futs = {fut([{"run": 0}, {"run": 1}]): 0, fut([{"run": 2}, {"run": 3}]): 2,
            fut(done=False): 4, fut(exc=RuntimeError("worker died")): 6}
    cancelled = fut(done=False)
    cancelled.cancel()
    futs[cancelled] = 8
    got = []
    _harvest(futs, {0, 2}, lambda rec: got.append(rec["run"]))
    assert got == [1, 3]


def test_processes_give_the_same_runs(problem, tmp_path):
    a = run_study(problem, Optimizer.DE, SETTINGS, runs=4, seed=9, workers=1, lockstep=1)
    # lockstep groups of 2 + 2 in two worker processes against one run at a time in this one
    b = run_study(problem, Optimizer.DE, SETTINGS, runs=4, seed=9, workers=2, out=tmp_path)
    assert strip(a.records()) == strip(b.records())
    assert strip(lines(tmp_path)) == strip(a.records())


def test_a_run_pool_serves_several_studies_with_the_same_runs_and_the_same_workers(problem, tmp_path):
    """A :class:`RunPool` shared by two studies (as ``reproduce`` shares one over its eight
    configurations): each study's records are the same as with its own processes, and the
    second study runs on the processes the first one started (nothing is spawned again)."""
    from agclab.tuning import RunPool

    own = [strip(run_study(problem, Optimizer.DE, SETTINGS, runs=4, seed=s, workers=2).records()) for s in (3, 4)]
    with RunPool(2, generations=False) as pool:
        real, tasks = pool.executor, []

        class Counting:  # the pool's executor, counting the tasks the studies give it
            def submit(self, fn, *args, **kwargs):
                tasks.append(fn)
                return real.submit(fn, *args, **kwargs)

        pool.executor = Counting()
        first = strip(run_study(problem, Optimizer.DE, SETTINGS, runs=4, seed=3, pool=pool,
                                out=tmp_path / "a").records())
        workers = {p.pid for p in psutil.Process().children()}
        second = strip(run_study(problem, Optimizer.DE, SETTINGS, runs=4, seed=4, pool=pool).records())
        # the same processes (the two workers and multiprocessing's resource tracker)
        assert {p.pid for p in psutil.Process().children()} == workers and len(workers) >= 2
        pool.executor = real
    assert len(tasks) == 4  # two lockstep groups of two runs per study, on the pool
    assert [first, second] == own
    assert strip(lines(tmp_path / "a")) == own[0]
    with pytest.raises(TuningError, match="pool or dask"):
        run_study(problem, Optimizer.DE, SETTINGS, runs=1, pool=pool, dask="local")
    with pytest.raises(TuningError, match="workers"):
        RunPool(0)


@pytest.mark.parametrize("optimizer, settings", [
    (Optimizer.DE, DESettings(pop_size=8, generations=6)),
    (Optimizer.DE, DESettings(pop_size=8, generations=30, target=1.75)),  # runs stop apart
    (Optimizer.PSO, PSOSettings(swarm_size=8, generations=5)),
])
def test_lockstep_groups_give_the_same_runs(problem, optimizer, settings):
    """Runs evaluated together in one simulator call per generation (lockstep) are
    bit-identical to runs made one after the other: lanes never interact and each run
    has its own generator.  Groups of 3 + 2 and one group of 5, in this process (``workers=1``:
    with the default of one worker per core the groups would be split between processes,
    3 + 2 for ``lockstep=5`` on 2 cores, and every study would start a pool; lockstep groups
    in worker processes are test_processes_give_the_same_runs's)."""
    one = run_study(problem, optimizer, settings, runs=5, seed=3, workers=1, lockstep=1)
    for k in (3, 5):
        grp = run_study(problem, optimizer, settings, runs=5, seed=3, workers=1, lockstep=k)
        assert strip(grp.records()) == strip(one.records())


def test_lockstep_checks_its_argument(problem):
    with pytest.raises(TuningError, match="lockstep: 0"):
        run_study(problem, Optimizer.DE, SETTINGS, runs=2, lockstep=0)


def test_dask_local_cluster_gives_the_same_runs(problem, tmp_path):
    pytest.importorskip("distributed")
    a = run_study(problem, Optimizer.PSO, PSOSettings(swarm_size=8, generations=3), runs=3,
                  seed=2, workers=1)
    b = run_study(problem, Optimizer.PSO, PSOSettings(swarm_size=8, generations=3), runs=3,
                  seed=2, dask="local", out=tmp_path)
    assert strip(a.records()) == strip(b.records())


def test_summary_with_unstable_runs():
    s = Summary.of([1.0, np.inf, 3.0])
    assert (s.n, s.n_finite, s.best, s.median) == (3, 2, 1.0, 3.0)
    assert s.mean == np.inf and s.to_dict()["mean"] is None and s.to_dict()["worst"] is None
    assert Summary.of([2.0]).std == 0.0


def test_compare_values():
    a = [1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7]
    b = [2.0, 2.1, 2.2, 2.3, 2.4, 2.5, 2.6, np.inf]
    c = compare_values(a, b)
    assert c.a12 == 1.0 and c.rank_biserial == 1.0 and c.significant and c.better == "a"
    assert c.magnitude == "large" and c.p_value < 0.001
    r = compare_values(b, a)
    assert r.a12 == 0.0 and r.better == "b"
    same = compare_values([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
    assert same.a12 == 0.5 and not same.significant
    from scipy.stats import mannwhitneyu

    x, y = [3.1, 2.0, 5.5, 4.2, 0.3], [1.0, 2.5, 0.7, 0.1, 2.2, 0.9]
    ref = mannwhitneyu(x, y, alternative="two-sided")
    c = compare_values(x, y)
    assert c.u == ref.statistic and c.p_value == ref.pvalue
    # a12 by definition: P(x < y) + 0.5 P(x = y)
    assert c.a12 == pytest.approx(np.mean([[xi < yj for yj in y] for xi in x]))
    json.dumps(c.to_dict(), allow_nan=False)


def test_compare_dirs(problem, tmp_path):
    run_study(problem, Optimizer.DE, SETTINGS, runs=3, seed=1, out=tmp_path / "a", workers=1)
    run_study(problem, Optimizer.PSO, PSOSettings(swarm_size=8, generations=4), runs=3, seed=1,
              out=tmp_path / "b", workers=1)
    c = compare_dirs(tmp_path / "a", tmp_path / "b")
    assert len(c.a) == len(c.b) == 3 and c.objective == "itae" and not c.warnings
    assert "Mann-Whitney" in c.verdict()
    with pytest.raises(StudyError):
        compare_dirs(tmp_path / "a", tmp_path / "missing")
