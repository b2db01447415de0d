"""The golden cases: every built-in structure on fixed populations.

Each case is a compiled system (a study, a controller per area, FACTS devices on or
off, unit kinds, GRC, dead band, delay), a fixed population drawn from a seeded
generator inside the layout's bounds (plus the layout's defaults), and a load.
:mod:`tests.golden.generate` writes their outputs to ``tests/golden/*.npz``; the test
``tests/test_golden.py`` recomputes them and compares to 1e-12 relative.

The cases are defined here once, by name, so the generator and the test cannot drift
apart.  They are built through the public API only (``load_builtin``, ``load_system`` /
``system_from_dict``, ``compile_system``), so a refactor of the internals keeps them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

import agclab as ag
from agclab.config import system_from_dict
from agclab.model import kind_label

#: Candidates per population (plus the layout's default vector as candidate 0).
POP = 48
#: Candidates whose trajectories are stored.
N_TRAJ = 2
#: Trajectory horizon and recording stride (the objectives use the full 50 s).
TRAJ_HORIZON = 20.0
TRAJ_STRIDE = 20
#: Recording stride of a ``traj_only`` case's population run (50 s: t = 0, 25, 50 s).
POP_TRAJ_STRIDE = 2500


def _plants_config(nonlinear: bool) -> dict:
    """Three unequal areas with every unit kind (tests/test_ext_plants.py's systems)."""
    g = {"grc": True} if nonlinear else {}
    gg = {"grc": 0.004} if nonlinear else {}
    areas = [
        {"Pr": 2000.0, "units": [{"kind": "reheat", "participation": 0.5, **g},
                                 {"kind": "hydro", "participation": 0.3, **g},
                                 {"kind": "gas", "participation": 0.2, **gg}]},
        {"Pr": 1000.0, "Kp": 100.0, "Tp": 15.0, "B": 0.5,
         "units": [{"kind": "nonreheat", "participation": 0.7, **g},
                   {"kind": "gas", "participation": 0.3, "c": 1.25, **gg}]},
        {"Pr": 4000.0, "unit": "reheat", "Tg": 0.1, "R": 3.0, "deadband": 0.0005, **g},
    ]
    if nonlinear:
        areas[0]["delay"] = 0.25
        areas[2]["delay"] = 0.1
    return {"name": "golden-" + ("nl" if nonlinear else "lin"), "areas": areas,
            "lines": [{"from": 1, "to": 2, "T": 0.0866}, {"from": 2, "to": 3, "T": 0.05},
                      {"from": 1, "to": 3, "T": 0.07}],
            "facts": [{"name": "tcps1", "kind": "tcps", "line": [1, 2], "src": 2},
                      {"name": "upfc1", "kind": "upfc", "line": [2, 3], "src": 3, "T": 0.2}]}


def _seed():
    return ag.load_builtin("seed-paper")


def _two():
    return ag.load_builtin("two-area-facts")


def _res():
    return ag.load_builtin("seed-paper-res")


def _seed_storage(kind: str):
    """The seed plant with one ``kind`` device (its defaults) in every area."""
    return lambda: ag.storage_in_every_area(_seed(), kind)


def _hydro_only():
    """A two-area hydro-thermal system, GRC on both (hydro gate and thermal turbine)."""
    return system_from_dict({
        "name": "golden-hydro",
        "areas": [{"unit": "hydro", "grc": True, "Tw": 1.5},
                  {"unit": "nonreheat", "grc": True, "R": 2.0}],
        "lines": [{"from": 1, "to": 2, "T": 0.0707}],
        "facts": [{"name": "sssc1", "kind": "sssc", "line": [1, 2], "src": 1}]})


CS, DM = ag.ControllerSpec, ag.DerivativeMode


@dataclass(frozen=True)
class Case:
    name: str
    system: Callable[[], "ag.System"]
    controller: object          # a Controller class, a ControllerSpec or one per area
    facts: object = False
    load: str = "step"          # step | random | ramp
    plant_spread: float = 0.0   # > 0: per-candidate plant parameters drawn within +-spread
    linear: bool = False        # also store the closed-loop state matrix
    n_obj: int = 5              # objective columns stored (5: the classic ones; 7: all)
    #: trajectories of the first N_TRAJ *stable* candidates (their indices stored as
    #: ``traj_index``) instead of candidates 0 and 1, which may both diverge
    stable_traj: bool = False
    #: the population through the trajectory kernel only (objectives and status over the
    #: full horizon, no tuning path): the batched kernels of FOPID and TID take about a
    #: minute each to compile cold, the trajectory kernel a third of that
    traj_only: bool = False

    def compile(self):
        return ag.compile_system(self.system(), self.controller, facts=self.facts)

    def make_load(self, cs):
        n = cs.n_areas
        if self.load == "random":
            return ag.paper_load(ag.LoadKind.RANDOM, n_areas=n, seed=3)
        if self.load == "ramp":  # piecewise-linear segments with slopes (a CSV-like series)
            t = np.array([0.0, 2.0, 7.5, 20.0])
            vals = np.array([[0.0] * n, [0.05] * n, [0.02] * n, [0.04] * n])
            vals[:, 0] *= 1.5
            slopes = np.zeros_like(vals)
            slopes[:-1] = np.diff(vals, axis=0) / np.diff(t)[:, None]
            return ag.LoadScenario(t, vals, slopes, label="golden ramp")
        if n == 3:
            return ag.paper_load(ag.LoadKind.STEP)
        return ag.step_load([0.1] + [0.05] * (n - 1))

    def population(self, cs) -> np.ndarray:
        lay = cs.layout
        rng = np.random.default_rng(abs(hash_name(self.name)) % (2**32))
        X = rng.uniform(lay.lower, lay.upper, (POP, lay.size))
        return np.vstack([lay.default[None, :], X])

    def plant(self, cs, P: int):
        if self.plant_spread <= 0:
            return None
        rng = np.random.default_rng(7 + abs(hash_name(self.name)) % 1000)
        out = {}
        for k, v in sorted(cs.plant_defaults.items()):
            out[k] = float(v) * (1.0 + rng.uniform(-self.plant_spread, self.plant_spread, P))
        return out


def hash_name(name: str) -> int:
    """A stable (not salted) hash of a case name."""
    import hashlib

    return int(hashlib.sha256(name.encode()).hexdigest()[:8], 16)


CASES: tuple[Case, ...] = (
    # the seed study: every controller, with and without its IPFCs
    *(Case(f"seed-{kind_label(k)}-{'ipfc' if f else 'plain'}", _seed, k, f, linear=k is not ag.FPID)
      for k in (ag.NoControl, ag.I, ag.PI, ag.PID, ag.FPID) for f in (False, True)),
    Case("seed-pid-exact-ipfc", _seed, CS(ag.PID, derivative=DM.EXACT), True, linear=True),
    Case("seed-pid-n50-ipfc", _seed, CS(ag.PID, N=50.0), True),
    Case("seed-fpid-filtered-ipfc", _seed, CS(ag.FPID, derivative=DM.FILTERED), True),
    Case("seed-fpid-nosat-ipfc", _seed, CS(ag.FPID, saturate=False), True),
    Case("seed-fpid-tunemf-ipfc", _seed, CS(ag.FPID, tune_mf=True), True),
    Case("seed-fpid-ipfc-random", _seed, ag.FPID, True, load="random"),
    Case("seed-pid-ipfc-ramp", _seed, ag.PID, True, load="ramp"),
    Case("seed-fpid-ipfc-plants", _seed, ag.FPID, True, plant_spread=0.3),
    Case("seed-pi-ipfc-plants", _seed, ag.PI, True, plant_spread=0.3, linear=True),
    # a controller per area
    Case("seed-mixed-ipfc", _seed, (CS(ag.FPID), CS(ag.PI), CS(ag.PID)), True),
    Case("seed-mixed2-plain", _seed, (CS(ag.I), CS(ag.NoControl), CS(ag.FPID, tune_mf=True)), False),
    # the two-area FACTS study: each device alone, and all five
    *(Case(f"two-{dev}", _two, ag.PI, (dev,), linear=True)
      for dev in ("ipfc1", "tcsc1", "sssc1", "tcps1", "upfc1")),
    Case("two-all-fpid", _two, ag.FPID, True),
    # every unit kind, unequal areas, dead band; then GRC and delay on top
    Case("plants-lin-i", lambda: system_from_dict(_plants_config(False)), ag.I, True, linear=True),
    Case("plants-lin-pid", lambda: system_from_dict(_plants_config(False)), ag.PID, True),
    Case("plants-nl-i", lambda: system_from_dict(_plants_config(True)), ag.I, True),
    Case("plants-nl-fpid", lambda: system_from_dict(_plants_config(True)), ag.FPID, True),
    Case("plants-nl-pi-plants", lambda: system_from_dict(_plants_config(True)), ag.PI, True,
         plant_spread=0.2),
    Case("hydro-grc-pid", _hydro_only, ag.PID, True),
    # issue 19: the newer controllers, each storage kind, the wind/PV study; all seven
    # objectives (the cases above keep the five their files were written with)
    *(Case(f"seed-{kind_label(k)}-ipfc", _seed, k, True, linear=lin, n_obj=7, stable_traj=True,
           traj_only=k in (ag.FOPID, ag.TID))
      for k, lin in ((ag.FOPID, True), (ag.TID, True), (ag.PIDN, True), (ag.FPID3, False))),
    *(Case(f"seed-pi-{kind}", _seed_storage(kind), ag.PI, False, linear=True, n_obj=7, stable_traj=True)
      for kind in ("bess", "smes", "rfb", "ces")),
    Case("res-pi-ipfc", _res, ag.PI, True, n_obj=7, stable_traj=True),
)


def case(name: str) -> Case:
    for c in CASES:
        if c.name == name:
            return c
    raise KeyError(name)


def compute(c: Case, golden: dict | None = None) -> dict[str, np.ndarray]:
    """Every number the golden file of ``c`` holds.

    The tuning path's thresholds are an input of the case: the median of the finite ITAEs.
    Given the ``golden`` file, they are taken from its stored objectives, so a candidate
    whose ITAE *is* the median is compared with the same number it was generated with
    (recomputing the median would let a last-bit change flip that candidate's status).
    """
    cs = c.compile()
    load = c.make_load(cs)
    X = c.population(cs)
    P = X.shape[0]
    plant = c.plant(cs, P)
    out: dict[str, np.ndarray] = {"X": X, "names": np.array(cs.layout.names),
                                  "signals": np.array(cs.signal_names)}
    if c.traj_only:
        res = ag.simulate_trajectories(cs, X, load, stride=POP_TRAJ_STRIDE, plant=plant)
    else:
        res = ag.simulate_population(cs, X, load, plant=plant)
    out["objectives"] = res.objectives[:, :c.n_obj]  # the first five, or all seven
    out["status"] = res.status.astype(np.int64)
    if not c.traj_only:
        # the tuning path: one objective only, with thresholds (pruned candidates)
        ref = res.objectives[:, 0] if golden is None else golden["objectives"][:, 0]
        fin = ref[np.isfinite(ref)]
        thr = np.full(P, np.median(fin) if fin.size else np.inf)
        for obj in (ag.Objective.ITAE,):
            r2 = ag.simulate_population(cs, X, load, plant=plant, thresholds=thr, objective=obj, only=True)
            out[f"only_{obj.value}"] = r2.objective(obj)
            out[f"only_{obj.value}_status"] = r2.status.astype(np.int64)
    # trajectories of the first candidates (the defaults and one random draw), or of the
    # first stable ones (their indices from the golden file when given, as the thresholds)
    idx = np.arange(N_TRAJ)
    if c.stable_traj:
        if golden is not None:
            idx = np.asarray(golden["traj_index"])
        else:
            idx = np.argsort(out["status"] != 0, kind="stable")[:N_TRAJ].astype(np.int64)
        out["traj_index"] = idx
    pl1 = None if plant is None else {k: v[idx] for k, v in plant.items()}
    tr = ag.simulate_trajectories(cs, X[idx], load, horizon=TRAJ_HORIZON, stride=TRAJ_STRIDE,
                                  plant=pl1)
    out["traj_t"] = tr.t
    out["traj"] = tr.data
    out["traj_objectives"] = tr.objectives[:, :c.n_obj]
    if c.linear:
        from agclab.linear import state_matrix

        out["A"] = state_matrix(cs, X[0])
    return out
