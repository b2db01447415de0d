"""What the adapters hand to nevergrad, pymoo and cma, and what they do with the answers
(issue 19, item 5: the survivors of the mutation target ``adapters``).

The expectations are the adapters' module docstrings (``agclab.tuning.adapters.cma``,
``.nevergrad``, ``.pymoo``, ``._common``) read against the libraries' own objects and
API: the options are read back from the object the adapter built (cma's
``CMAEvolutionStrategy.opts``, nevergrad's parametrization and optimiser, pymoo's
algorithm and problem), the reference directions are compared with pymoo's own
``get_reference_directions``, and what a run does with a library's answers (restarts,
the loss cap, the errors, pymoo's empty asks) is checked with a small stand-in for the
library object that records its calls.  Every comparison is exact: the values are
copied, counted or computed by the same arithmetic on both sides (no tolerance is
needed, and none is used).  No kernel is compiled; the file runs in a few seconds.
"""

from __future__ import annotations

import importlib
import math
import random
import threading

import numpy as np
import pytest

pytest.importorskip("nevergrad")
pytest.importorskip("pymoo")
pytest.importorskip("cma")

import cma  # noqa: E402
import nevergrad as ng  # noqa: E402
from pymoo.util.ref_dirs import get_reference_directions  # noqa: E402

from agclab.tuning import TuningError  # noqa: E402
from agclab.tuning.adapters import _common  # noqa: E402
from agclab.tuning.adapters import cma as cma_adapter  # noqa: E402
from agclab.tuning.adapters import nevergrad as ng_adapter  # noqa: E402
from agclab.tuning.adapters import pymoo as pm_adapter  # noqa: E402
from agclab.tuning.adapters._common import PrivateGlobalRandom, Start, require, start_point  # noqa: E402
from agclab.tuning.adapters.cma import CMASettings  # noqa: E402
from agclab.tuning.adapters.nevergrad import LOSS_CAP, NevergradSettings  # noqa: E402
from agclab.tuning.adapters.pymoo import (PYMOO_ALGORITHMS, PYMOO_MULTI_OBJECTIVE, PymooSettings,  # noqa: E402
                                          _partitions, reference_directions)

LO = np.array([0.0, -1.0, 2.0])
HI = np.array([1.0, 1.0, 6.0])
INSTALL = "install the optimisers extra: pip install 'agclab[optimizers]'"


def _block(monkeypatch, *names):
    """Make ``require`` fail to import the given modules, as if they were not installed."""
    real = importlib.import_module

    def fake(name, *a, **k):
        if name in names:
            raise ModuleNotFoundError(f"No module named '{name}'")
        return real(name, *a, **k)

    monkeypatch.setattr(_common.importlib, "import_module", fake)


# ---------------------------------------------------------------------------------------
# _common: require, PrivateGlobalRandom


def test_require_returns_the_module_or_says_how_to_install_it(monkeypatch):
    assert require("math", "x") is math
    with pytest.raises(TuningError) as e:
        require("agclab_no_such_pkg.sub.mod", "nevergrad:NGOpt")
    assert str(e.value) == ("optimizer nevergrad:NGOpt: needs the 'agclab_no_such_pkg' package "
                            "(No module named 'agclab_no_such_pkg'); " + INSTALL)
    assert e.value.__cause__ is None and e.value.__suppress_context__   # raised "from None"


@pytest.mark.parametrize("blocked, make, label", [
    ("cma", lambda: CMASettings(pop_size=4, max_evaluations=8).make(LO, HI, 0), "cma"),
    ("nevergrad", lambda: NevergradSettings(optimizer="TwoPointsDE").batch_size(), "nevergrad"),
    ("nevergrad", lambda: NevergradSettings.available_names(), "nevergrad"),
    ("pymoo", lambda: PymooSettings(pop_size=4, max_evaluations=8).make(LO, HI, 0), "pymoo"),
    ("pymoo.algorithms.soo.nonconvex.de", lambda: PymooSettings(algorithm="DE").make(LO, HI, 0), "pymoo:DE"),
    ("pymoo.core.problem", lambda: PymooSettings(pop_size=4, max_evaluations=8).make(LO, HI, 0), "pymoo"),
])
def test_each_adapter_names_its_missing_library(monkeypatch, blocked, make, label):
    _block(monkeypatch, blocked)
    with pytest.raises(TuningError) as e:
        make()
    top = blocked.split(".")[0]
    assert str(e.value) == f"optimizer {label}: needs the '{top}' package (No module named '{blocked}'); " + INSTALL


def _states():
    return np.random.get_state()[1].copy(), np.random.get_state()[2], random.getstate()


def test_private_global_random_is_the_seeded_state_and_leaves_the_callers_alone():
    """Inside ``with scope`` the globals are those of ``np.random.seed(seed % 2**32)`` and
    ``random.seed(seed)``; outside, the caller's states are untouched, and each scope
    continues its own streams from one ``with`` to the next."""
    np.random.seed(123)
    random.seed(123)
    before = _states()
    seed = 2**32 + 7                      # numpy takes it modulo 2**32, random as it is
    scope = PrivateGlobalRandom(seed)
    after = _states()
    assert (after[0] == before[0]).all() and after[1:] == before[1:]   # construction swaps nothing in
    np.random.seed(7)
    random.seed(seed)
    expect = np.random.random(4).tolist() + [random.random() for _ in range(4)]
    np.random.seed(123)
    random.seed(123)
    outer = np.random.random(2).tolist() + [random.random() for _ in range(2)]
    np.random.seed(123)
    random.seed(123)
    with scope as s:
        assert s is scope
        got = np.random.random(2).tolist() + [random.random() for _ in range(2)]
    mid = np.random.random(2).tolist() + [random.random() for _ in range(2)]
    with scope:
        got2 = np.random.random(2).tolist() + [random.random() for _ in range(2)]
    assert got[:2] + got2[:2] == expect[:4] and got[2:] + got2[2:] == expect[4:]
    assert mid == outer                   # the caller's streams went on where they were


def test_private_global_random_nests_and_excludes_other_threads():
    a, b = PrivateGlobalRandom(1), PrivateGlobalRandom(2)
    np.random.seed(99)
    ref = np.random.get_state()[1].copy()
    with a:
        with b:
            np.random.random()
        inner = np.random.get_state()       # b's exit put a's (untouched) state back
        assert (inner[1] == a._np[1]).all() and inner[2] == a._np[2] == 624
    assert (np.random.get_state()[1] == ref).all()
    entered = threading.Event()

    def other():
        with b:
            entered.set()

    with a:
        t = threading.Thread(target=other, daemon=True)
        t.start()
        assert not entered.wait(0.2)      # the lock keeps the other thread out
    t.join(5)
    assert entered.is_set()
    with pytest.raises(RuntimeError):     # __exit__ released the lock it held
        with a:
            raise RuntimeError("x")
    t = threading.Thread(target=other, daemon=True)
    entered.clear()
    t.start()
    t.join(5)
    assert entered.is_set()


# ---------------------------------------------------------------------------------------
# cma


def test_cma_gets_the_documented_options():
    s = CMASettings(pop_size=6, max_evaluations=40, sigma0=0.3)
    run = s.make(LO, HI, 3)
    es = run.es
    assert isinstance(es, cma.CMAEvolutionStrategy)
    assert es.sigma0 == 0.3 and es.popsize == 6
    assert es.opts["maxfevals"] == 40 and es.opts["seed"] == 4 and es.opts["verbose"] == -9
    assert es.opts["bounds"] == [0.0, 1.0]
    assert es.x0.tolist() == start_point(Start.RANDOM, np.zeros(3), np.ones(3), np.random.default_rng(3)).tolist()
    assert run.restarts == 0 and run.stop() is False
    assert CMASettings(start=Start.CENTER).make(LO, HI, 3).es.x0.tolist() == [0.5] * 3
    # the largest seed is shifted into [1, 2**32 - 1]: cma reads 0 as "seed from the clock"
    assert CMASettings().make(LO, HI, 2**32 - 2).es.opts["seed"] == 2**32 - 1
    assert CMASettings().make(LO, HI, 2**32 - 1).es.opts["seed"] == 1


class _FakeES:
    """Records what the cma adapter passes, asks fixed points, stops when told to."""

    made: list = []
    stops: list = []

    def __init__(self, x0, sigma0, opts):
        self.x0, self.sigma0, self.opts = np.array(x0), sigma0, dict(opts)
        self.told = []
        self.global_state = np.random.get_state()[1][:4].tolist()
        _FakeES.made.append(self)

    def ask(self):
        n = self.opts["popsize"]
        return [np.full(3, (k + 1) / (n + 1)) for k in range(n)]

    def tell(self, Z, values):
        self.told.append((Z, values))

    def stop(self):
        return _FakeES.stops.pop(0) if _FakeES.stops else {}


@pytest.fixture
def fake_cma(monkeypatch):
    class Mod:
        CMAEvolutionStrategy = _FakeES
    _FakeES.made, _FakeES.stops = [], []
    monkeypatch.setattr(cma_adapter, "require", lambda module, label: Mod)
    return _FakeES


def test_cma_run_scales_asks_tells_and_restarts(fake_cma):
    s = CMASettings(pop_size=4, max_evaluations=10, sigma0=0.5)
    run = s.make(LO, HI, 9)
    rng = np.random.default_rng(9)
    es = fake_cma.made[0]
    assert es.sigma0 == 0.5 and type(es.sigma0) is float
    assert es.opts == {"bounds": [0.0, 1.0], "popsize": 4, "maxfevals": 10, "seed": 10, "verbose": -9}
    assert es.x0.tolist() == rng.random(3).tolist()
    # made inside the run's own global state
    np.random.seed(9)
    assert es.global_state == np.random.get_state()[1][:4].tolist()
    X = run.ask()
    Z = np.array(es.ask())
    assert X.tolist() == (LO + Z * (HI - LO)).tolist()
    fake_cma.stops[:] = [{"tolfun": 1e-11}]
    run.tell(X, np.array([3, np.inf, 1, 2]))
    assert [z.tolist() for z in es.told[0][0]] == Z.tolist()
    assert es.told[0][1] == [3.0, math.inf, 1.0, 2.0] and all(type(v) is float for v in es.told[0][1])
    assert run.used == 4 and len(fake_cma.made) == 2 and run.restarts == 1 and not run.stop()
    es2 = fake_cma.made[1]               # a new start: the budget left, the next seed, a new x0
    assert es2.opts == {"bounds": [0.0, 1.0], "popsize": 4, "maxfevals": 6, "seed": 11, "verbose": -9}
    assert es2.x0.tolist() == rng.random(3).tolist()
    run.ask()
    run.tell(X, np.zeros(4))              # no stop: the same ES goes on
    assert run.used == 8 and len(fake_cma.made) == 2
    fake_cma.stops[:] = [{"maxfevals": 10}]
    run.ask()
    run.tell(X[:2], np.zeros(2))          # stops exactly at the budget: no new start
    assert run.used == 10 and len(fake_cma.made) == 2 and run.restarts == 1 and not run.stop()


def test_cma_without_restarts_stops(fake_cma):
    run = CMASettings(pop_size=4, max_evaluations=10, restarts=False).make(LO, HI, 0)
    X = run.ask()
    fake_cma.stops[:] = [{"tolx": 1e-11}]
    run.tell(X, np.zeros(4))
    assert run.stop() and len(fake_cma.made) == 1 and run.restarts == 0


# ---------------------------------------------------------------------------------------
# nevergrad


def test_nevergrad_settings_refusals_and_names():
    for bad in ("", 5, None):
        with pytest.raises(TuningError) as e:
            NevergradSettings(optimizer=bad)
        assert str(e.value) == f"optimizer: {bad!r}; need a nevergrad optimiser name"
    for bad in ("center", None):
        with pytest.raises(TuningError) as e:
            NevergradSettings(start=bad)
        assert str(e.value) == f"start: {bad!r} is not a Start (random, center)"
    assert NevergradSettings.available_names() == tuple(sorted(ng.optimizers.registry))
    reg = ng.optimizers.registry
    assert reg["Cobyla"].no_parallelization and not reg["TwoPointsDE"].no_parallelization
    assert NevergradSettings(optimizer="TwoPointsDE", pop_size=7).batch_size() == 7
    assert NevergradSettings(optimizer="Cobyla", pop_size=7).batch_size() == 1
    with pytest.raises(TuningError, match=r"^optimizer nevergrad:TwoPointDE: unknown nevergrad algorithm "
                                          r"\(did you mean TwoPointsDE"):
        NevergradSettings(optimizer="TwoPointDE").batch_size()


def test_nevergrad_gets_the_documented_parametrization():
    s = NevergradSettings(optimizer="TwoPointsDE", pop_size=5, max_evaluations=40)
    run = s.make(LO, HI, 3)
    opt = run.opt
    assert isinstance(opt, type(ng.optimizers.registry["TwoPointsDE"](parametrization=2, budget=1)))
    assert opt.budget == 40 and opt.num_workers == 5 and run.batch == 5 and run.label == "nevergrad:TwoPointsDE"
    p = opt.parametrization
    x0 = start_point(Start.RANDOM, LO, HI, np.random.default_rng(3))
    assert p.value.tolist() == x0.tolist()
    assert p.sigma.value.tolist() == ((HI - LO) / 6.0).tolist()
    assert [b.tolist() for b in p.bounds] == [LO.tolist(), HI.tolist()]
    bound = [layer for layer in p._layers if type(layer).__name__ == "Bound"][0]
    assert bound.uniform_sampling is True and bound._method == "bouncing"
    ref = np.random.RandomState(3).get_state()
    assert p.random_state.get_state()[1].tolist() == ref[1].tolist() and p.random_state.get_state()[2] == ref[2]
    centre = NevergradSettings(optimizer="TwoPointsDE", start=Start.CENTER).make(LO, HI, 3)
    assert centre.opt.parametrization.value.tolist() == ((LO + HI) / 2).tolist()
    seq = NevergradSettings(optimizer="Cobyla", pop_size=5, max_evaluations=40).make(LO, HI, 3)
    assert seq.opt.num_workers == 1 and seq.batch == 1


class _FakeNG:
    """A stand-in nevergrad optimiser: records its arguments and tells, fails on demand."""

    no_parallelization = False
    fail: str | None = None
    last = None

    def __init__(self, parametrization, budget, num_workers):
        if _FakeNG.fail == "init":
            raise ValueError("no such budget")
        self.parametrization, self.budget, self.num_workers = parametrization, budget, num_workers
        self.told, self.k = [], 0
        _FakeNG.last = self

    def ask(self):
        if _FakeNG.fail == "ask":
            raise RuntimeError("ask broke")
        self.k += 1
        c = self.parametrization.spawn_child()
        c.value = LO + self.k / 4 * (HI - LO)
        return c

    def tell(self, c, loss):
        if _FakeNG.fail == "tell":
            raise FloatingPointError("tell broke")
        self.told.append((c.value.tolist(), loss))


@pytest.fixture
def fake_ng(monkeypatch):
    reg = dict(ng.optimizers.registry)
    reg["Fake"] = _FakeNG
    monkeypatch.setattr(ng_adapter, "_registry", lambda: (ng, reg))
    _FakeNG.fail, _FakeNG.last = None, None
    return _FakeNG


def test_an_optimiser_without_the_sequential_flag_gets_whole_batches(fake_ng, monkeypatch):
    """A class registered in nevergrad's registry without ``no_parallelization`` (a user's
    optimiser) is batched: the flag's absence means parallel, as in nevergrad's base class."""
    class Plain:
        pass

    assert not hasattr(Plain, "no_parallelization")
    _, reg = ng_adapter._registry()
    monkeypatch.setitem(reg, "Plain", Plain)
    assert NevergradSettings(optimizer="Plain", pop_size=6).batch_size() == 6


def test_nevergrad_run_asks_a_batch_and_caps_the_losses(fake_ng):
    run = NevergradSettings(optimizer="Fake", pop_size=3, max_evaluations=12).make(LO, HI, 0)
    assert fake_ng.last.budget == 12 and fake_ng.last.num_workers == 3
    X = run.ask()
    rows = [(LO + k / 4 * (HI - LO)).tolist() for k in (1, 2, 3)]
    assert X.dtype == np.float64 and X.tolist() == rows
    run.tell(X, np.array([np.inf, 5e20, 2.5]))
    assert fake_ng.last.told == [(rows[0], LOSS_CAP), (rows[1], LOSS_CAP), (rows[2], 2.5)]
    assert all(type(v) is float for _, v in fake_ng.last.told) and LOSS_CAP == 1e20
    assert run.pending == []


@pytest.mark.parametrize("where, what, exc", [("init", "refused the run", "ValueError: no such budget"),
                                              ("ask", "failed in ask()", "RuntimeError: ask broke"),
                                              ("tell", "failed in tell()", "FloatingPointError: tell broke")])
def test_nevergrad_errors_name_the_optimiser_and_drop_it(fake_ng, where, what, exc):
    msg = (f"optimizer nevergrad:Fake: nevergrad {what} ({exc}); "
           "choose another nevergrad optimiser (docs/tuning.md lists known failures)")
    if where == "init":
        fake_ng.fail = "init"
        with pytest.raises(TuningError) as e:
            NevergradSettings(optimizer="Fake", pop_size=2).make(LO, HI, 0)
        assert str(e.value) == msg and e.value.__cause__ is None and e.value.__suppress_context__
        return
    run = NevergradSettings(optimizer="Fake", pop_size=2).make(LO, HI, 0)
    X = run.ask() if where == "tell" else None
    fake_ng.fail = where
    with pytest.raises(TuningError) as e:
        run.ask() if where == "ask" else run.tell(X, np.zeros(2))
    assert str(e.value) == msg
    assert run.opt is None and run.pending == []


# ---------------------------------------------------------------------------------------
# pymoo: settings, reference directions, the problem, the run


def test_pymoo_settings_refusals():
    assert PymooSettings.available_names() == tuple(PYMOO_ALGORITHMS)
    with pytest.raises(TuningError) as e:
        PymooSettings(algorithm="GA", n_objectives=2)
    assert str(e.value) == ("optimizer pymoo:GA: optimises one objective; for 2 objectives use "
                            "pymoo:NSGA2, pymoo:NSGA3, pymoo:UNSGA3, pymoo:SMSEMOA, pymoo:AGEMOEA, pymoo:SPEA2")
    assert PYMOO_MULTI_OBJECTIVE == ("NSGA2", "NSGA3", "UNSGA3", "SMSEMOA", "AGEMOEA", "SPEA2")
    for alg in ("NSGA3", "UNSGA3"):
        with pytest.raises(TuningError) as e:
            PymooSettings(algorithm=alg, pop_size=2, n_objectives=3)
        assert str(e.value) == (f"pop_size: 2 for pymoo:{alg} with 3 objectives; need at least 3 (one "
                                "reference direction per individual, at least one partition)")
        assert PymooSettings(algorithm=alg, pop_size=3, n_objectives=3).pop_size == 3   # p = 1: 3 directions
    assert PymooSettings(algorithm="NSGA2", pop_size=2, n_objectives=3).pop_size == 2   # no directions
    with pytest.raises(TuningError, match=r"^optimizer pymoo:NSGA: unknown pymoo algorithm"):
        PymooSettings(algorithm="NSGA")


def test_partitions_and_reference_directions_are_pymoos_largest_that_fit():
    """``_partitions(m, NP)`` is the largest p whose Das-Dennis set (counted by pymoo itself)
    has at most NP directions; ``reference_directions`` is pymoo's set for that p."""
    for m in (2, 3, 4, 5):
        for n in range(1, 61):
            p = _partitions(m, n)
            if p == 0:
                assert math.comb(m, m - 1) > n          # even one partition gives m directions
                continue
            assert len(get_reference_directions("das-dennis", m, n_partitions=p)) <= n
            assert len(get_reference_directions("das-dennis", m, n_partitions=p + 1)) > n
            got = reference_directions(m, n)
            want = get_reference_directions("das-dennis", m, n_partitions=p)
            assert got.shape == want.shape and (got == want).all()
    assert len(reference_directions(2, 50)) == 50 and len(reference_directions(3, 50)) == 45   # the docstring
    assert reference_directions(1, 50).tolist() == [[1.0]]


def test_the_pymoo_problem_is_the_box_and_the_batch():
    Problem = pm_adapter._problem_class()
    one = Problem(LO, HI)
    assert (one.n_var, one.n_obj, one.n_ieq_constr) == (3, 1, 0)
    assert one.xl.tolist() == LO.tolist() and one.xu.tolist() == HI.tolist()
    assert one.vtype is float and one.elementwise is False
    msg = "pymoo asked for values of candidates agclab did not simulate"
    X = np.array([[0.5, 0.0, 3.0], [0.25, 0.5, 4.0]])
    out: dict = {}
    with pytest.raises(TuningError, match=f"^{msg}$"):
        one._evaluate(X, out)                               # nothing simulated yet
    one.X, one.F = X.copy(), np.array([1.0, 2.0])
    for other in (X[:1], X + [[0, 0, 1e-9], [0, 0, 0]]):
        with pytest.raises(TuningError, match=f"^{msg}$"):
            one._evaluate(other, out)
    one._evaluate(X.copy(), out)
    assert out["F"].tolist() == [[1.0], [2.0]] and "G" not in out
    two = Problem(LO, HI, 2)
    assert (two.n_obj, two.n_ieq_constr) == (2, 1)
    two.X, two.F = X, np.array([[1.0, 2.0], [np.inf, np.inf]])
    out = {}
    two._evaluate(X, out)
    assert out["F"] is two.F and out["G"].tolist() == [[0.0], [1.0]]


@pytest.mark.parametrize("name", list(PYMOO_ALGORITHMS))
def test_pymoo_gets_the_population_seed_and_budget(name):
    from pymoo.config import Config

    Config.warnings["not_compiled"] = True
    run = PymooSettings(algorithm=name, pop_size=12, max_evaluations=77).make(LO, HI, 5)
    assert Config.warnings["not_compiled"] is False          # pymoo would print to stdout
    _, cls, popkw = PYMOO_ALGORITHMS[name]
    alg = run.alg
    assert type(alg).__name__ == cls and alg.seed == 5 and alg.termination.n_max_evals == 77
    if name == "CMAES":
        assert alg.options["popsize"] == 12 and alg.options["seed"] == 6   # seed + 1, as for cma
    else:
        size = getattr(alg, popkw)
        assert getattr(size, "value", size) == 12        # G3PCX keeps it as a pymoo Integer variable
    if name in ("NSGA3", "UNSGA3"):
        assert alg.ref_dirs.tolist() == [[1.0]]
    assert run.problem.n_obj == 1 and run.problem.xl.tolist() == LO.tolist() and run.label == f"pymoo:{name}"
    assert run.pop is None and not run.stop()


def test_pymoo_cmaes_seed_is_shifted_past_zero():
    assert PymooSettings(algorithm="CMAES").make(LO, HI, 0).alg.options["seed"] == 1
    assert PymooSettings(algorithm="CMAES").make(LO, HI, 2**32 - 1).alg.options["seed"] == 1


def test_pymoo_nsga3_with_three_objectives_gets_its_directions():
    run = PymooSettings(algorithm="NSGA3", pop_size=12, max_evaluations=50, n_objectives=3).make(LO, HI, 0)
    want = get_reference_directions("das-dennis", 3, n_partitions=3)    # 10 <= 12 < 15
    assert (run.alg.ref_dirs == want).all() and run.problem.n_obj == 3 and run.problem.n_ieq_constr == 1


def test_pymoo_refusal_is_one_line(monkeypatch):
    from pymoo.algorithms.soo.nonconvex.ga import GA

    def boom(self, *a, **k):
        raise KeyError("termination")

    monkeypatch.setattr(GA, "setup", boom)
    with pytest.raises(TuningError) as e:
        PymooSettings(algorithm="GA").make(LO, HI, 0)
    assert str(e.value) == "optimizer pymoo:GA: pymoo refused the run (KeyError: 'termination')"
    assert e.value.__cause__ is None and e.value.__suppress_context__


def test_pymoo_run_simulates_exactly_the_unevaluated_and_tells_them():
    from pymoo.core.individual import Individual
    from pymoo.core.population import Population

    run = PymooSettings(algorithm="GA", pop_size=6, max_evaluations=30).make(LO, HI, 1)
    X = run.ask()
    assert X.shape == (6, 3) and (X >= LO).all() and (X <= HI).all()
    assert run.problem.X is not X and (run.problem.X == X).all()          # a copy goes out
    pop = run.pop
    run.tell(X, ((X - 0.5) ** 2).sum(axis=1))
    assert run.problem.X is None and run.problem.F is None and run.pop is None
    assert pop.get("F")[:, 0].tolist() == ((X - 0.5) ** 2).sum(axis=1).tolist()
    assert run.alg.evaluator.n_eval == 6
    # _todo: the individuals whose F, G or H pymoo has not evaluated
    a, b, c = Individual(X=np.zeros(3)), Individual(X=np.ones(3)), Individual(X=np.ones(3))
    b.evaluated.update({"F", "G", "H"})
    c.evaluated.update({"F", "G"})
    todo = run._todo(Population.create(a, b, c))
    assert todo.dtype == np.int64 and todo.tolist() == [0, 2]
    none = run._todo(Population.create(b))
    assert none.dtype == np.int64 and none.size == 0        # an index array even when empty


class _FakeAlg:
    """Hands out the same individuals: evaluated ones (``done``) or a fresh Individual."""

    def __init__(self, done, single=False):
        from pymoo.core.individual import Individual
        from pymoo.core.population import Population

        self.tells = 0
        self.single = single
        ind = Individual(X=np.array([0.5, 0.0, 3.0]))
        if done:
            ind.evaluated.update({"F", "G", "H"})
        self.pop = ind if single else Population.create(ind)

    def ask(self):
        return self.pop

    def tell(self, infills):
        assert infills is self.pop       # the evaluated batch goes back to pymoo, so it moves on
        self.tells += 1


def test_pymoo_ask_skips_evaluated_batches_and_gives_up_after_1000():
    run = PymooSettings(algorithm="GA", pop_size=6, max_evaluations=30).make(LO, HI, 1)
    run.alg = _FakeAlg(done=True)
    with pytest.raises(TuningError) as e:
        run.ask()
    assert str(e.value) == "pymoo:GA: pymoo asked for nothing new 1000 times in a row"
    assert run.alg.tells == 1000 == pm_adapter._MAX_EMPTY_ASKS
    run.alg = _FakeAlg(done=False, single=True)      # one Individual, not a Population
    X = run.ask()
    assert X.tolist() == [[0.5, 0.0, 3.0]] and len(run.pop) == 1 and run.alg.tells == 0


def test_pymoo_runs_do_not_share_the_constructors_operators():
    """pymoo's constructors take their operators as default arguments, made once per
    process (two ``SPEA2()`` share one survival object, which keeps its normalisation's
    points): every run works on its own deep copy (module docstring)."""
    from pymoo.algorithms.moo.spea2 import SPEA2

    assert SPEA2().survival is SPEA2().survival                 # the library's sharing
    a = PymooSettings(algorithm="SPEA2", pop_size=10).make(LO, HI, 0)
    b = PymooSettings(algorithm="SPEA2", pop_size=10).make(LO, HI, 0)
    assert a.alg.survival is not b.alg.survival and a.alg.survival is not SPEA2().survival


@pytest.mark.parametrize("name", ["NSGA2", "NSGA3", "SPEA2"])
def test_pymoo_is_quiet_on_unstable_candidates(name, capsys):
    """+inf values (unstable candidates) make these survivals compute inf - inf and
    inf / inf (measured: NSGA-II's crowding distance, NSGA-III's and SPEA2's
    normalisation), which the adapter runs under ``np.errstate(invalid="ignore")``: no
    warning reaches the user, and pymoo prints nothing (``verbose=False``)."""
    import warnings

    from agclab.tuning import minimize

    def f(X):
        v = ((X - 0.3) ** 2).sum(axis=1)
        v[X[:, 0] > 0.5] = np.inf
        return v

    s = PymooSettings(algorithm=name, pop_size=10, max_evaluations=200)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = minimize(f, np.zeros(3), np.ones(3), settings=s, seed=1)
    assert r.evaluations == 200 and np.isfinite(r.objective)
    assert capsys.readouterr().out == ""


def test_smsemoa_on_one_objective_survives_mostly_unstable_candidates():
    """The module docstring: unstable candidates are told as +inf and pymoo ranks them last;
    a run should reach its budget (as GA, NSGA-II, ... do here) or fail with a one-line
    TuningError naming the optimiser.  (Found by the mutation work, docs/testing.md: pymoo's
    SMS-EMOA on one objective fails in its hypervolume code, 'input points must have at least
    2 columns', once enough candidates are +inf, and the adapter let the ValueError through.)"""
    from agclab.tuning import minimize

    def f(X):
        v = ((X - 0.3) ** 2).sum(axis=1)
        v[X[:, 0] < 0.8] = np.inf            # 80 % of the box unstable
        return v

    s = PymooSettings(algorithm="SMSEMOA", pop_size=6, max_evaluations=300)
    try:
        r = minimize(f, np.zeros(3), np.ones(3), settings=s, seed=1)
    except TuningError as e:
        assert str(e).startswith("optimizer pymoo:SMSEMOA: pymoo failed (ValueError: ")
        assert "\n" not in str(e) and str(e).endswith("use pymoo:GA, de or cma for one objective")
    else:
        assert r.evaluations == 300
