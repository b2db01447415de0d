"""Dominance, the archive's bookkeeping and the Pareto run records, without a simulation
(issue 19, item 5: the mutation target ``pareto``, whose study tests in test_pareto.py take
10-160 s per mutant and are not run on its mutants).

Expectations come from the definitions in :mod:`agclab.tuning.pareto`'s docstrings
(dominance, the lexicographic front order, the knee's refusals, what the archive records
after each batch) and hand-made points; all comparisons are exact (no arithmetic beyond
min, max, median of a few doubles and the JSON round trip of doubles).
"""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from agclab.tuning import TuningError
from agclab.tuning.base import StopReason
from agclab.tuning.optimizer import settings_for
from agclab.tuning.pareto import (ParetoArchive, ParetoRunResult, default_pareto_label, dominates, front_order,
                                  knee_index, non_dominated, pareto_record)


def test_dominates_is_no_worse_everywhere_and_better_somewhere():
    """The definition, on lists and tuples; the result is a bool (the test's reference use
    of it in test_pareto.py only asserts it is false)."""
    assert dominates([1.0, 2.0], [2.0, 2.0]) is True
    assert dominates((1, 2), (1, 3)) is True
    assert dominates([1.0, 2.0], [1.0, 2.0]) is False            # equal: not better anywhere
    assert dominates([1.0, 3.0], [2.0, 2.0]) is False            # better in one, worse in the other
    assert dominates([2.0, 2.0], [1.0, 2.0]) is False
    assert dominates([0.0, 0.0, 0.0], [0.0, 0.0, math.inf]) is True
    assert dominates([1.0, 1.0, 1.0], [1.0, 1.0, 0.5]) is False


def test_default_pareto_label_is_nsga2_for_two_objectives_nsga3_for_more():
    assert default_pareto_label(2) == "pymoo:NSGA2"
    assert default_pareto_label("2") == "pymoo:NSGA2"
    assert default_pareto_label(3) == "pymoo:NSGA3" and default_pareto_label(7) == "pymoo:NSGA3"


def test_refusals_are_worded_as_documented():
    with pytest.raises(TuningError) as e:
        non_dominated([1.0, 2.0, 3.0])
    assert str(e.value) == "objective values must have shape (n, m), got (3,)"
    for bad in (np.zeros((0, 2)), [1.0, 2.0]):
        with pytest.raises(TuningError) as e:
            knee_index(bad)
        assert str(e.value) == "knee: the front is empty"
    for v in (math.inf, math.nan):
        with pytest.raises(TuningError) as e:
            knee_index([[1.0, 2.0], [2.0, v]])
        assert str(e.value) == "knee: the front has a non-finite value"
    a = ParetoArchive(3)
    with pytest.raises(TuningError) as e:
        a.check(np.zeros((4, 2)), 4, "pymoo:NSGA2")
    assert str(e.value) == ("pymoo:NSGA2: told values of shape (4, 2) for 4 candidates; need (4, 3): one column "
                            "per objective")
    F = a.check([[1, 2, 3]], 1, "x")
    assert F.dtype == np.float64 and F.tolist() == [[1.0, 2.0, 3.0]]


def test_non_dominated_of_integers_and_of_nothing():
    assert non_dominated(np.array([[1, 2], [2, 1], [2, 2], [1, 2]])).tolist() == [0, 1]
    e = non_dominated(np.zeros((0, 3)))
    assert e.dtype == np.int64 and e.size == 0


def test_front_order_is_lexicographic_and_stable():
    F = [[2.0, 1.0], [1.0, 5.0], [1.0, 3.0], [2.0, 0.5], [1.0, 3.0]]
    o = front_order(F)
    assert o.dtype == np.int64 and o.tolist() == [2, 4, 1, 3, 0]     # first column, then second; ties kept
    assert front_order([[0.0, 0.0, 2.0], [0.0, 0.0, 1.0], [0.0, -1.0, 9.0]]).tolist() == [2, 1, 0]
    e = front_order(np.zeros((0, 2)))
    assert e.dtype == np.int64 and e.size == 0


def test_archive_records_size_ideal_best_and_median_after_each_batch():
    """Batch 1 holds only unstable points: the archive stays empty, its ideal is inf in
    every objective, best is inf and the median of the batch's first objective is inf;
    batch 2 brings two points, one of which dominates an earlier-told duplicate; batch 3
    a point that removes an archived one.  The order is the evaluation number."""
    a = ParetoArchive(2)
    assert a.best == math.inf and math.isnan(a.median) and a.F.shape == (0, 2)
    X1 = np.array([[0.1], [0.2]])
    a.add(X1, np.array([[np.inf, 1.0], [np.inf, np.inf]]), 2)
    assert a.hist_e == [2] and a.hist_size == [0] and a.hist_ideal == [(math.inf, math.inf)]
    assert a.best == math.inf and a.median == math.inf
    X2 = np.array([[0.3], [0.4], [0.5], [0.6]])
    F2 = np.array([[3.0, 1.0], [1.0, 4.0], [3.0, 1.0], [2.0, 2.0]])
    a.add(X2, F2, 6)
    assert a.order == [2, 3, 5] and a.X.tolist() == [[0.3], [0.4], [0.6]]
    assert a.hist_size == [0, 3] and a.hist_ideal[1] == (1.0, 1.0)
    assert a.best == 1.0 and a.median == 2.5                        # median of 3, 1, 3, 2
    a.add(np.array([[0.7], [0.8], [0.9]]), np.array([[0.5, 3.0], [3.0, 1.0], [9.0, 9.0]]), 9)
    assert a.order == [2, 5, 6] and a.F.tolist() == [[3.0, 1.0], [2.0, 2.0], [0.5, 3.0]]
    assert a.hist_e == [2, 6, 9] and a.hist_size == [0, 3, 3] and a.hist_ideal[2] == (0.5, 1.0)
    assert a.best == 0.5 and a.median == 3.0
    a.add(np.zeros((0, 1)), np.zeros((0, 2)), 9)
    assert math.isnan(a.median) and a.hist_size[-1] == 3


def _common(names=("a.Kp", "a.Ki")):
    return dict(optimizer="pymoo:NSGA2", names=names, evaluations=9, stop_reason=StopReason.EVALUATIONS,
                settings=settings_for("pymoo:NSGA2", pop_size=4, max_evaluations=9, n_objectives=2),
                lower=(0.0, 0.0), upper=(1.0, 2.0), seed=3, wall_s=0.25, version="v")


def _result():
    a = ParetoArchive(2)
    a.add(np.array([[0.1, 0.2], [0.3, 0.4]]), np.array([[2.0, 1.0], [1.0, 3.0]]), 2)
    a.add(np.array([[0.5, 0.6]]), np.array([[1.5, 1.5]]), 3)
    return a.result(**_common())


def test_archive_result_is_the_front_in_lexicographic_order():
    r = _result()
    assert r.F == ((1.0, 3.0), (1.5, 1.5), (2.0, 1.0)) and r.X == ((0.3, 0.4), (0.5, 0.6), (0.1, 0.2))
    assert r.objective_names == ("f1", "f2") and r.n_objectives == 2 and r.front_size == 3
    assert r.generations == 1 and r.history_evaluations == (2, 3) and r.history_front_size == (2, 3)
    assert r.history_ideal == ((1.0, 1.0), (1.0, 1.0))
    empty = ParetoArchive(3).result(**_common(("x", "y", "z")))
    assert empty.X == () and empty.F == () and empty.objective_names == ("f1", "f2", "f3")


def test_pareto_run_result_record_round_trip_and_refusals():
    r = _result().with_objective_names(["itae", "effort"])
    assert r.objective_names == ("itae", "effort")
    with pytest.raises(TuningError) as e:
        r.with_objective_names(["itae"])
    assert str(e.value) == "objective names: 1 names for 2 objectives"
    assert r.points()[0] == {"params": {"a.Kp": 0.3, "a.Ki": 0.4}, "objectives": {"itae": 1.0, "effort": 3.0}}
    d = r.to_dict()
    assert list(d) == ["seed", "objectives", "front", "evaluations", "wall_s", "generations", "stop_reason",
                       "optimizer", "settings", "names", "bounds", "history", "version"]
    assert (d["seed"], d["objectives"], d["names"], d["version"]) == (3, ["itae", "effort"], ["a.Kp", "a.Ki"], "v")
    assert d["bounds"] == {"lower": [0.0, 0.0], "upper": [1.0, 2.0]}
    assert d["history"] == {"evaluations": [2, 3], "front_size": [2, 3], "ideal": [[1.0, 1.0], [1.0, 1.0]]}
    assert (d["evaluations"], d["wall_s"], d["generations"], d["stop_reason"]) == (9, 0.25, 1, "evaluations")
    back = ParetoRunResult.from_dict(json.loads(json.dumps(d, allow_nan=False)))
    assert back == r
    # an empty archive's ideal (inf) is null in JSON and inf again when read
    a = ParetoArchive(2)
    a.add(np.array([[0.1, 0.1]]), np.array([[np.inf, 0.0]]), 1)
    e = a.result(**_common())
    de = e.to_dict()
    assert de["history"]["ideal"] == [[None, None]] and de["front"] == []
    assert ParetoRunResult.from_dict(json.loads(json.dumps(de, allow_nan=False))).history_ideal == (
        (math.inf, math.inf),)
    # refusals
    bad = json.loads(json.dumps(d))
    bad["front"][0]["objectives"]["itae"] = float("inf")
    with pytest.raises(TuningError) as ex:
        ParetoRunResult.from_dict(bad)
    assert str(ex.value) == "run record: a front point has a non-finite objective"
    for key in ("names", "history", "generations"):
        bad = json.loads(json.dumps(d))
        del bad[key]
        with pytest.raises(TuningError) as ex:
            ParetoRunResult.from_dict(bad)
        assert str(ex.value) == f"run record: malformed or missing field (KeyError({key!r}))"
    bad = json.loads(json.dumps(d))
    bad["evaluations"] = "many"
    with pytest.raises(TuningError) as ex:
        ParetoRunResult.from_dict(bad)
    assert str(ex.value).startswith("run record: malformed or missing field (ValueError(")


def test_pareto_record_names_the_objectives_and_adds_the_full_vector_where_it_differs():
    """A problem (stand-in) whose full vector adds an untuned entry: every point carries
    ``full_params``; one whose full vector is the tuned one: none does."""
    r = _result()
    fixed = SimpleNamespace(objective_names=("itae", "effort"),
                            full_params=lambda x: {"a.Kp": float(x[0]), "a.Ki": float(x[1]), "a.Kd": 0.0})
    rec = pareto_record(4, r, fixed)
    assert list(rec)[:3] == ["run", "seed", "objectives"] and rec["run"] == 4
    assert rec["objectives"] == ["itae", "effort"]
    assert rec["front"][1] == {"params": {"a.Kp": 0.5, "a.Ki": 0.6}, "objectives": {"itae": 1.5, "effort": 1.5},
                               "full_params": {"a.Kp": 0.5, "a.Ki": 0.6, "a.Kd": 0.0}}
    same = SimpleNamespace(objective_names=("itae", "effort"),
                           full_params=lambda x: {"a.Kp": float(x[0]), "a.Ki": float(x[1])})
    assert all("full_params" not in p for p in pareto_record(0, r, same)["front"])
    reordered = SimpleNamespace(objective_names=("itae", "effort"),
                                full_params=lambda x: {"a.Ki": float(x[1]), "a.Kp": float(x[0])})
    assert all("full_params" in p for p in pareto_record(0, r, reordered)["front"])   # the order counts


def test_batches_and_archives_larger_than_two_blocks():
    """More than 2 x 256 rows on either side of a merge: 600 points on the line f1 + f2 = 1
    (none dominates another) all enter; a point below them all then removes every one
    (the archive is compared in blocks: a mutant that stops after the first block, or
    loops over the columns, keeps rows 256 or 512 onwards); 600 points it dominates are
    then all refused."""
    t = np.arange(600) / 600.0
    a = ParetoArchive(2)
    a.add(np.c_[t, t], np.c_[t, 1.0 - t], 600)
    assert a.F.shape == (600, 2) and a.order == list(range(600))
    a.add(np.array([[9.0, 9.0]]), np.array([[-1.0, -1.0]]), 601)
    assert a.order == [600] and a.F.tolist() == [[-1.0, -1.0]] and a.X.tolist() == [[9.0, 9.0]]
    a.add(np.c_[t, t], np.c_[t, 1.0 - t], 1201)
    assert a.order == [600] and a.hist_size == [600, 1, 1]


def test_a_front_of_one_point():
    """front_order of one row is [0] (a mutant returned no order for it, emptying a
    one-point front); the run's result keeps that point."""
    assert front_order([[3.0, 1.0]]).tolist() == [0]
    a = ParetoArchive(2)
    a.add(np.array([[0.5]]), np.array([[3.0, 1.0]]), 1)
    r = a.result(**_common(("a.Ki",)))
    assert r.F == ((3.0, 1.0),) and r.X == ((0.5,),) and knee_index(r.F) == 0


def test_the_knee_does_not_depend_on_where_the_front_lies():
    """(0, 64), (28, 34), (64, 0) normalise to (0, 1), (0.4375, 0.53125), (1, 0): sums 1,
    0.96875, 1, so the knee is the middle point; shifted by 2^52 every coordinate is still
    exact and so is F - z, so the knee is the same (a mutant normalising F + z instead of
    F - z rounds the shifted sums and picks the first point)."""
    F = np.array([[0.0, 64.0], [28.0, 34.0], [64.0, 0.0]])
    shifted = F + 2.0 ** 52
    assert np.array_equal(shifted - 2.0 ** 52, F)
    assert knee_index(F) == 1 and knee_index(shifted) == 1


def test_an_empty_batch_leaves_the_median_nan_without_a_warning():
    """The progress median of an empty batch is nan, not numpy's 'Mean of empty slice'
    warning (a mutant took the median of the empty column)."""
    import warnings

    a = ParetoArchive(2)
    a.add(np.array([[0.1]]), np.array([[1.0, 2.0]]), 1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        a.add(np.zeros((0, 1)), np.zeros((0, 2)), 1)
        a.add(np.array([[0.2], [0.3]]), np.array([[np.inf, 1.0], [np.inf, 0.0]]), 3)
    assert a.median == math.inf
    a.add(np.zeros((0, 1)), np.zeros((0, 2)), 3)
    assert math.isnan(a.median)
