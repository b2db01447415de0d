"""The public optimiser protocol (agclab.tuning.optimizer) and the run recorder.

What is compared, and why exactly: the protocol's bookkeeping is integer counting and
copying of values, so every check is exact (no tolerance): the budget, the evaluation
numbers of the best-so-far curve against a brute-force cumulative minimum, the best
point against the values the objective returned, the JSON round trip.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from agclab.tuning import (AskTellSettings, DESettings, OptimizerSettings, PSOSettings, RunResult,
                           StopReason, TuningError, minimize, resolve_settings, settings_for,
                           settings_from_dict)
from agclab.tuning.driver import drive, record_steps
from agclab.tuning.benchmark import holm
from agclab.tuning.optimizer import ask_tell_steps, register_optimizer


class Log:
    """A batched objective that records every call (rows in order) and can cut values."""

    def __init__(self):
        self.calls = []

    def __call__(self, X, thresholds=None):
        X = np.asarray(X, float)
        self.calls.append((X.copy(), None if thresholds is None else np.asarray(thresholds).copy()))
        v = ((X - 0.3) ** 2).sum(axis=1)
        v[X[:, 0] > 0.9] = np.inf  # an "unstable" corner
        return v


class RandomBatches:
    """A toy ask/tell optimiser: uniform batches of a fixed size; records what it was told."""

    def __init__(self, lower, upper, n, seed, stop_after=None, thresholds=None):
        self.rng = np.random.default_rng(seed)
        self.lo, self.hi, self.n = lower, upper, n
        self.told = []
        self.stop_after = stop_after
        self.thr = thresholds

    def ask(self):
        X = self.lo + self.rng.random((self.n, self.lo.size)) * (self.hi - self.lo)
        return X if self.thr is None else (X, np.full(self.n, self.thr))

    def tell(self, X, values):
        self.told.append((X.copy(), values.copy()))

    def stop(self):
        return self.stop_after is not None and len(self.told) >= self.stop_after


@dataclasses.dataclass(frozen=True)
class RandomBatchSettings(AskTellSettings):
    family = "test-random-batches"
    stop_after: int | None = None
    threshold: float | None = None

    def make(self, lower, upper, seed):
        return RandomBatches(lower, upper, self.pop_size, seed, self.stop_after, self.threshold)


LO, HI = np.zeros(3), np.ones(3)


def _run(settings, f=None, **kw):
    f = f or Log()
    return minimize(f, LO, HI, settings=settings, seed=7, **kw), f


def test_budget_is_exact_and_the_cut_batch_is_not_told():
    s = RandomBatchSettings(pop_size=7, max_evaluations=30)
    opt = RandomBatches(LO, HI, 7, 7)
    f = Log()
    r = drive(ask_tell_steps(s, LO, HI, seed=7, optimizer=opt), f, True)
    sizes = [c[0].shape[0] for c in f.calls]
    assert sizes == [7, 7, 7, 7, 2] and r.evaluations == 30 == sum(sizes)
    assert len(opt.told) == 4  # the last batch, cut to 2, is not told
    assert r.stop_reason is StopReason.EVALUATIONS
    assert r.history_evaluations == (7, 14, 21, 28, 30) and r.generations == 4


def test_result_is_the_best_evaluated_point_with_its_exact_value():
    r, f = _run(RandomBatchSettings(pop_size=5, max_evaluations=40))
    X = np.concatenate([c[0] for c in f.calls])
    v = ((X - 0.3) ** 2).sum(axis=1)
    v[X[:, 0] > 0.9] = np.inf
    i = int(np.argmin(v))
    assert r.x == tuple(X[i]) and r.objective == v[i]
    # the per-evaluation curve is the cumulative minimum of the values, exactly
    imp = r.improvements
    cm = np.minimum.accumulate(v)
    assert [e for e, _ in imp] == [int(k) + 1 for k in range(v.size)
                                   if k == 0 and np.isfinite(cm[0]) or k > 0 and cm[k] < cm[k - 1]]
    assert np.array_equal(r.best_so_far(np.arange(1, v.size + 1)), cm)
    assert r.best_so_far([0])[0] == np.inf


def test_stop_target_and_callback_reasons():
    r, _ = _run(RandomBatchSettings(pop_size=4, max_evaluations=400, stop_after=3))
    assert r.stop_reason is StopReason.OPTIMIZER and r.evaluations == 12
    r, _ = _run(RandomBatchSettings(pop_size=4, max_evaluations=400, target=0.2))
    assert r.stop_reason is StopReason.TARGET and r.objective <= 0.2
    seen = []
    r, _ = _run(RandomBatchSettings(pop_size=4, max_evaluations=400),
                callback=lambda info: seen.append(info) or info.generation == 2)
    assert r.stop_reason is StopReason.CALLBACK and r.evaluations == 12
    assert [i.evaluations for i in seen] == [4, 8, 12] and seen[-1].best == r.objective


def test_thresholds_are_raised_to_the_best_so_far():
    # the optimiser asks for threshold 0 (below anything): the driver passes the best so far
    r, f = _run(RandomBatchSettings(pop_size=5, max_evaluations=20, threshold=0.0))
    thr = [c[1] for c in f.calls]
    assert np.all(thr[0] == np.inf)  # nothing evaluated yet
    bests = [float(np.min(np.concatenate([((c[0] - 0.3) ** 2).sum(1) for c in f.calls[:k]])))
             for k in range(1, 4)]
    for k in range(1, 4):
        assert np.all(thr[k] == bests[k - 1])


def test_record_steps_leaves_de_and_pso_unchanged():
    # DE's and PSO's thresholds are never below the best: the recorder changes nothing
    for s in (DESettings(pop_size=6, generations=5), PSOSettings(swarm_size=6, generations=5)):
        f1, f2 = Log(), Log()
        a = drive(s.steps(LO, HI, seed=3), f1, True)

        def raw(steps, f):
            try:
                X, t = next(steps)
                while True:
                    X, t = steps.send(f(X, thresholds=t))
            except StopIteration as e:
                return e.value

        b = raw(s.steps(LO, HI, seed=3), f2)
        assert a.x == b.x and a.objective == b.objective and a.history_best == b.history_best
        for (x1, t1), (x2, t2) in zip(f1.calls, f2.calls, strict=True):
            assert np.array_equal(x1, x2) and (t1 is None and t2 is None or np.array_equal(t1, t2))
        assert b.improvements is None and a.improvements[-1][1] == a.objective


def test_bad_asks_are_clear_errors():
    class Bad(RandomBatches):
        def ask(self):
            return np.zeros((2, 5))

    s = RandomBatchSettings(pop_size=2, max_evaluations=4)
    with pytest.raises(TuningError, match=r"need \(n, 3\)"):
        drive(ask_tell_steps(s, LO, HI, seed=1, optimizer=Bad(LO, HI, 2, 1)), Log(), True)


def test_settings_round_trip_and_registry():
    s = RandomBatchSettings(pop_size=9, max_evaluations=99, stop_after=4)
    d = json.loads(json.dumps(s.to_dict()))
    assert settings_from_dict("test-random-batches", d) == s
    assert s.label == "test-random-batches" and s.generations == 10
    assert isinstance(s, OptimizerSettings)
    with pytest.raises(TuningError, match="already registered"):
        type("Other", (AskTellSettings,), {"family": "test-random-batches", "make": lambda *a: None,
                                            "__module__": "elsewhere"})
    with pytest.raises(TuningError, match="family"):
        register_optimizer(type("Bad", (), {"family": "Has:Colon"}))
    with pytest.raises(TuningError, match="unknown family 'nope'; known: de, pso, nevergrad, pymoo, cma"):
        settings_from_dict("nope", {})
    assert resolve_settings("de", None) == DESettings()
    with pytest.raises(TuningError, match="family 'pso'"):
        resolve_settings("de", PSOSettings())


def test_settings_for_gives_every_family_the_same_budget():
    de = settings_for("de", pop_size=50, max_evaluations=5050)
    pso = settings_for("pso", pop_size=50, max_evaluations=5050)
    assert (de.generations, de.expected_evaluations) == (100, 5050)
    assert (pso.generations, pso.expected_evaluations) == (100, 5050)
    odd = settings_for("de", pop_size=50, max_evaluations=437)
    assert odd.expected_evaluations == 437
    with pytest.raises(TuningError, match="takes no algorithm name"):
        settings_for("de:rand1bin")


def test_old_records_without_improvements_still_load():
    r = minimize(Log(), LO, HI, settings=DESettings(pop_size=6, generations=3), seed=1)
    d = r.to_dict()
    assert "improvements" in d["history"]
    del d["history"]["improvements"]
    old = RunResult.from_dict(json.loads(json.dumps(d)))
    assert old.improvements is None
    # the fallback curve holds the generation-end values
    e = np.array(old.history_evaluations)
    assert np.array_equal(old.best_so_far(e), np.array(old.history_best))
    assert old.best_so_far([e[0] - 1])[0] == np.inf
    assert RunResult.from_dict(json.loads(r.to_json())) == r


def test_holm_worked_example():
    # sorted p = 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1 = 0.02, 0.03, 0.06, 0.04;
    # running maximum 0.02, 0.03, 0.06, 0.06 (Holm 1979's step-down rule)
    got = holm([0.01, 0.04, 0.03, 0.005])
    assert np.allclose(got, [0.03, 0.06, 0.06, 0.02], rtol=0, atol=1e-15)
    assert np.array_equal(holm([0.5, 0.9]), [1.0, 1.0])  # 2 x 0.5 = 1, and the maximum carries on
