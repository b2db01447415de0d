"""Several independent runs in lockstep: one simulator call per generation for all of them.

A DE run of the paper's size evaluates 50 trials per generation.  About a third of
them beat their parents and so run the whole horizon, while early termination stops
the rest part-way; a single run therefore spends much of every generation on one
part-full block of lanes, and a second core has little to share.  Runs of a study are
independent, so nothing stops us from evaluating the trials of K runs together: each
run keeps its own optimiser, random generator and state in its own thread, and a
:class:`LockstepObjective` gathers their objective calls into one call of the batched
problem (K x 50 candidates: full blocks, balanced threads).

Why the results do not change
-----------------------------
The simulator's lanes never interact, so a candidate's objective is bit-identical
whether it is simulated alone or beside 499 others (``tests/test_simulate_batch.py``),
and each run draws only from its own ``numpy.random.Generator``.  A run's record is
therefore the same, to the bit, as when it runs alone; only its ``wall_s`` (now the time
the group took) differs.  ``tests/test_tuning_study.py`` checks this.
"""

from __future__ import annotations

import threading
from typing import Any, Callable, Sequence

import numpy as np

__all__ = ["LockstepObjective", "run_lockstep"]


class _Failed(RuntimeError):
    pass


class LockstepObjective:
    """Gathers the calls of ``n`` concurrent runs into single calls of ``problem``.

    Every member calls its proxy (:meth:`member`) once per generation; the call that
    completes the set of active members evaluates all of them at once (rows stacked in
    member order) and hands each member its slice.  A member that finishes its run calls
    :meth:`leave`, so the others never wait for it again.

    Parameters
    ----------
    problem : callable
        ``problem(X, thresholds=None) -> (P,)``, e.g. a
        :class:`~agclab.tuning.problem.TuningProblem`.
    n : int
        Number of members.
    """

    def __init__(self, problem, n: int):
        self.problem = problem
        self._cond = threading.Condition()
        self._active = set(range(n))
        self._pending: dict[int, tuple[np.ndarray, np.ndarray | None]] = {}
        self._results: dict[int, np.ndarray] = {}
        self._error: BaseException | None = None
        #: simulator calls made and candidates evaluated (for reports and tests)
        self.calls = 0
        self.candidates = 0

    def member(self, k: int) -> Callable[..., np.ndarray]:
        """The objective member ``k`` minimises (accepts ``thresholds``)."""

        def objective(X, thresholds=None):
            return self._call(k, X, thresholds)

        return objective

    def _call(self, k: int, X, thresholds) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        thr = None if thresholds is None else np.broadcast_to(
            np.asarray(thresholds, dtype=float), (X.shape[0],)).copy()
        with self._cond:
            if self._error is not None:
                raise _Failed("another run of the group failed") from self._error
            self._pending[k] = (X, thr)
            if len(self._pending) == len(self._active):
                self._flush()
            while k not in self._results and self._error is None:
                self._cond.wait()
            if k not in self._results:
                raise _Failed("another run of the group failed") from self._error
            return self._results.pop(k)

    def leave(self, k: int, error: BaseException | None = None) -> None:
        """Member ``k`` is done (or failed with ``error``: the group stops)."""
        with self._cond:
            self._active.discard(k)
            if error is not None and self._error is None:
                self._error = error
                self._cond.notify_all()
                return
            if self._pending and len(self._pending) == len(self._active) and self._error is None:
                self._flush()

    def _flush(self) -> None:
        """Evaluate every pending member in one call (the lock is held: the others wait)."""
        keys = sorted(self._pending)
        Xs = [self._pending[k][0] for k in keys]
        if all(self._pending[k][1] is None for k in keys):
            thr = None
        else:
            thr = np.concatenate([
                np.full(x.shape[0], np.inf) if self._pending[k][1] is None else self._pending[k][1]
                for k, x in zip(keys, Xs)])
        try:
            X = np.concatenate(Xs, axis=0)
            v = np.asarray(self.problem(X, thr) if thr is not None else self.problem(X), dtype=float)
        except BaseException as exc:  # hand the failure to every waiting member
            self._error = exc
            self._pending.clear()
            self._cond.notify_all()
            raise
        self.calls += 1
        self.candidates += X.shape[0]
        lo = 0
        for k, x in zip(keys, Xs):
            self._results[k] = v[lo:lo + x.shape[0]].copy()
            lo += x.shape[0]
        self._pending.clear()
        self._cond.notify_all()


def run_lockstep(problem, tasks: Sequence[Any], run: Callable[[Callable, Any], Any],
                 done: Callable[[Any, Any], None] | None = None) -> list[Any]:
    """Run ``run(objective, task)`` for every task concurrently, sharing simulator calls.

    Parameters
    ----------
    problem : callable
        The batched objective the runs minimise.
    tasks : sequence
        One entry per run (e.g. its index and seed).
    run : callable
        ``run(objective, task) -> result``: one complete optimisation of ``objective``.
    done : callable, optional
        ``done(task, result)``, called (under a lock) as soon as a run finishes, so a
        study can write each result at once.

    Returns
    -------
    list
        The results, in the order of ``tasks``.

    Raises
    ------
    BaseException
        The first exception a run raised; the other runs of the group stop.
    """
    n = len(tasks)
    group = LockstepObjective(problem, n)
    results: list[Any] = [None] * n
    errors: list[BaseException] = []
    lock = threading.Lock()

    def body(k: int) -> None:
        try:
            r = run(group.member(k), tasks[k])
        except _Failed:
            group.leave(k)
            return
        except BaseException as exc:  # noqa: BLE001 - re-raised in the caller
            with lock:
                errors.append(exc)
            group.leave(k, exc)
            return
        results[k] = r
        group.leave(k)
        if done is not None:
            with lock:
                done(tasks[k], r)

    threads = [threading.Thread(target=body, args=(k,), name=f"agclab-run-{k}", daemon=True)
               for k in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    return results
