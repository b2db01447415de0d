"""Sampled AGC (``agc_period``, issue 20 item 1) against an independent model, and the
continuous kernels left byte-identical.

The independent model (``tests/sampled_reference.py``) is the seed plant written from the
spec as a state-space system, solved exactly between samples (its zero-order-hold matrix
exponential over each dt: the plant's inputs, the held AGC signal and the step load, are
constant over every step), with the I, PI and PID controllers discretised by
python-control's ``c2d(..., "zoh")`` and the FPID written as a sampled loop by hand
(``flc_eval`` for the FLC, the exact dACE/dt at t_k).  The reference's own error is
rounding (expm and c2d are exact to ~1e-14 here), so what is measured is agclab's: the
classical RK4 at dt = 0.01 s of a plant whose inputs are constant over each step.

Tolerances: each is the largest error measured over Ts = 1, 2, 4 s (seed-paper without
IPFC, step load 0.1/0.01/0.2 pu, 60 s, 2026-12 on this tree) times the project's margin
of 2 (RK4 is deterministic; the margin absorbs another CPU's rounding many times over):

========  ==============================  =======================
          plant signals (df, ACE, P12)     AGC signal u (held)
========  ==============================  =======================
I         2.5e-8 measured -> 5e-8          8.2e-9 -> 2e-8
PI        2.5e-8 -> 5e-8                   7.0e-9 -> 2e-8
PID       2.1e-8 -> 5e-8                   4.9e-9 -> 2e-8
FPID      3.7e-8 -> 8e-8                   2.8e-8 -> 6e-8
========  ==============================  =======================

That the error is RK4's is checked too: with two RK4 steps per dt it falls by >= 10
(order 4 gives 16).  The gains are moderate ones for which the exact sampled loop is
stable at every Ts (its spectral radius is checked < 1): the paper's gains, tuned for a
continuous AGC, are not (I: 1.31 at Ts = 1 s; the FPID limit-cycles from Ts = 0.2 s).
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import agclab as ag
from agclab import controller_class
from agclab.compiled import compile_system
from agclab.controllers import ControllerSpec
from agclab.errors import ConfigError, ParameterError
from agclab.kernel import flc_eval
from agclab.simulate import simulate_population, simulate_trajectories
from tests import sampled_reference as R
from tests.golden.sources import continuous_hashes, continuous_structures, recorded_continuous_hashes

ROOT = Path(__file__).resolve().parents[1]
PL = (0.1, 0.01, 0.2)
DT = 0.01
HORIZON = 60.0
GAINS = {"i": ((0.2,),) * 3, "pi": ((0.1, 0.2),) * 3, "pid": ((0.1, 0.2, 0.002),) * 3,
         "fpid": ((0.5, 0.5, 0.3, 0.3),) * 3}
NAMES = {"i": ("KI",), "pi": ("KP", "KI"), "pid": ("KP", "KI", "KD"), "fpid": ("K1", "K2", "K3", "K4")}
TOL_PLANT = {"i": 5e-8, "pi": 5e-8, "pid": 5e-8, "fpid": 8e-8}
TOL_U = {"i": 2e-8, "pi": 2e-8, "pid": 2e-8, "fpid": 6e-8}
PLANT = ("df1", "df2", "df3", "ace1", "ace2", "ace3", "P12", "P23", "P13")


# --------------------------------------------------------------------------- Ts = 0: unchanged
#: sha256 of ``agclab.kernel.generate_source(cs, 0.01)`` of the continuous structures.
#: First pinned at main's d2c77e4 (the tree the sampled AGC was merged into; it had started
#: from 4c2ef51, whose hashes matched too), so that the sampled AGC provably left every
#: continuous kernel as it was.  Re-pinned on purpose on 2026-12-24, when the code generator
#: changed for compile time (selects as calls of ``_sel``, the decaying states' stage weights
#: and update as loops): the numbers did not move (the golden files at 1e-12; FOPID + IPFC
#: trajectories of 24 candidates bit-identical to the previous tree's), and a change of the
#: generated source must again be deliberate, with this table re-pinned in the same commit
#: (default environment: no AGCLAB_FUSE_MAX_OPS_PER_STATE or AGCLAB_ALIGN_STACK set).
#: Same source = same numba cache file = same numbers.  Re-pinned on purpose on 2026-12-24
#: again, when every module gained ``sim_rec_sparse`` (the strided record,
#: tests/test_sparse_recording.py): the previous source of each structure is a prefix of
#: the new one (the new function is appended; no other line changed).  Re-pinned on purpose
#: on 2026-12-24 (seventh session): the work-array sizes and the linear blocks' lane count
#: are passed as ``np.int64(...)``, so that numba compiles one signature of each helper; no
#: other line changed, and the golden files hold at 1e-12.  Since then the table is
#: tests/golden/continuous_sources.json, written by ``python -m tests.golden.sources`` together
#: with tests/golden/sources.json (one command re-pins both; the second had been missed once).
MAIN_BEFORE = recorded_continuous_hashes()


def test_continuous_kernel_source_is_byte_identical_to_main():
    assert sorted(MAIN_BEFORE) == sorted(k for k, _ in continuous_structures()), \
        "the structures changed: run `python -m tests.golden.sources`"
    assert continuous_hashes() == MAIN_BEFORE, ("a continuous kernel's source moved: if on purpose, run "
                                                "`python -m tests.golden.sources` and say why in the commit")


def test_a_sampled_kernel_is_another_module():
    from agclab.kernel import generate_source

    for key, cs in continuous_structures(agc_period=2.0):
        src = generate_source(cs, DT)
        assert hashlib.sha256(src.encode()).hexdigest() != MAIN_BEFORE[key]
        assert "agc_steps" in src and "h_area1_uc" in src
        break


# --------------------------------------------------------------------------- the model
def _compiled(kind: str, Ts: float, facts: bool = False, delay: float = 0.0):
    system = ag.load_builtin("seed-paper").replace(agc_period=Ts)
    if delay:
        from dataclasses import replace

        system = system.replace(areas=tuple(replace(a, delay=delay) for a in system.areas))
    return compile_system(system, ControllerSpec(controller_class(kind)), facts=facts)


def _x(cs, kind):
    return cs.layout.vector({f"area{i + 1}.{n}": GAINS[kind][i][j] for i in range(3)
                             for j, n in enumerate(NAMES[kind])})


def _run(kind, Ts, substeps=1, delay=0.0, horizon=HORIZON):
    cs = _compiled(kind, Ts, delay=delay)
    tr = simulate_trajectories(cs, _x(cs, kind)[None], ag.step_load(PL), horizon=horizon, dt=DT,
                               substeps=substeps)
    t, ref = R.sampled_loop(kind, GAINS[kind], None, PL, Ts, horizon, DT, flc=flc_eval, delay=delay)
    assert np.allclose(tr.t, t)
    return cs, tr, ref


def _errors(tr, ref):
    plant = max(float(np.max(np.abs(tr.signal(s) - ref[s]))) for s in PLANT)
    u = max(float(np.max(np.abs(tr.signal(f"u{i}") - ref[f"u{i}"]))) for i in (1, 2, 3))
    return plant, u


@pytest.mark.parametrize("Ts", [1.0, 2.0, 4.0])
@pytest.mark.parametrize("kind", ["i", "pi", "pid", "fpid"])
def test_sampled_loop_matches_the_independent_model(kind, Ts):
    if kind != "fpid":
        assert R.spectral_radius(kind, GAINS[kind], None, Ts) < 0.95  # a stable sampled loop
    cs, tr, ref = _run(kind, Ts)
    assert tr.status[0] == 0
    plant, u = _errors(tr, ref)
    assert plant <= TOL_PLANT[kind], (kind, Ts, plant)
    assert u <= TOL_U[kind], (kind, Ts, u)
    # the output is held: constant over every period, a new value at every t_k it changes
    m = int(round(Ts / DT))
    u1 = tr.signal("uc1")
    for k in range(0, u1.size - 1, m):
        assert np.all(u1[k:k + m] == u1[k])
    assert np.max(np.abs(ref["df1"])) > 0.3  # a real transient, not a trivially small one


def test_pi_is_the_sampled_recursion():
    """z_k+1 = z_k + Ts ace_k, u_k = -(KP ace_k + KI z_k), on agclab's own ACE samples."""
    Ts, kp, ki = 2.0, *GAINS["pi"][0]
    cs = _compiled("pi", Ts)
    tr = simulate_trajectories(cs, _x(cs, "pi")[None], ag.step_load(PL), horizon=HORIZON, dt=DT)
    m = int(round(Ts / DT))
    for a in (1, 2, 3):
        ace = tr.signal(f"ace{a}")[::m]
        u = tr.signal(f"u{a}")[::m]
        z = np.concatenate([[0.0], np.cumsum(Ts * ace)[:-1]])
        assert np.max(np.abs(u - (-(kp * ace + ki * z)))) <= 1e-13


def test_the_error_is_rk4s():
    _, _, ref = _run("pi", 2.0)
    e1 = _errors(_run("pi", 2.0)[1], ref)
    e2 = _errors(_run("pi", 2.0, substeps=2)[1], ref)
    assert e2[0] <= e1[0] / 10 and e2[1] <= e1[1] / 10, (e1, e2)


def test_sampled_with_a_communication_delay():
    """u(t) = uc(t - Td) of the held uc: against the model, and the shift itself exactly."""
    Ts, Td = 2.0, 0.5
    cs, tr, ref = _run("pi", Ts, delay=Td)
    plant, u = _errors(tr, ref)
    assert plant <= TOL_PLANT["pi"] and u <= TOL_U["pi"], (plant, u)
    d = int(round(Td / DT))
    for a in (1, 2, 3):
        uc, ua = tr.signal(f"uc{a}"), tr.signal(f"u{a}")
        assert np.all(ua[d:] == uc[:-d]) and np.all(ua[:d] == 0.0)


@pytest.mark.parametrize("kind", ["pi", "fpid"])
def test_population_kernels_agree_with_the_trajectory_kernel(kind):
    """The batched kernels (fused step for PI, stage loop for FPID; and the single-objective
    one of the tuning path) sample the same way as the recording one."""
    cs = _compiled(kind, 2.0)
    x = _x(cs, kind)
    X = np.vstack([x * f for f in (1.0, 0.8, 1.2)])
    load = ag.step_load(PL)
    tr = simulate_trajectories(cs, X, load, horizon=30.0, dt=DT)
    pop = simulate_population(cs, X, load, horizon=30.0, dt=DT, threads=1)
    assert np.all(pop.status == 0)
    assert np.allclose(pop.objectives, tr.objectives, rtol=1e-9, atol=0)
    one = simulate_population(cs, X, load, horizon=30.0, dt=DT, threads=1, only=True)
    assert np.allclose(one.objectives[:, 0], tr.objectives[:, 0], rtol=1e-9, atol=0)


# --------------------------------------------------------------------------- checks and refusals
def test_agc_period_must_be_a_multiple_of_dt():
    from agclab.simulate import check_agc_period

    assert check_agc_period(0.0, DT) == 0
    assert check_agc_period(2.0, DT) == 200
    assert check_agc_period(2.0, DT, substeps=4) == 800
    with pytest.raises(ParameterError, match="not a whole multiple of the step dt = 0.01 s; use a multiple such as"):
        check_agc_period(0.015, DT)
    with pytest.raises(ConfigError, match="agc_period"):
        ag.load_builtin("seed-paper").replace(agc_period=-1.0)
    cs = _compiled("pi", 0.015)
    with pytest.raises(ParameterError, match="whole multiple"):
        simulate_population(cs, _x(cs, "pi")[None], ag.step_load(PL), horizon=1.0, dt=DT)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "agclab", *args], capture_output=True, text=True, cwd=ROOT,
                          env={**__import__("os").environ, "PYTHONPATH": str(ROOT / "src")})


def test_cli_refuses_a_period_off_the_grid_and_linear_refuses_a_sampled_loop():
    r = _cli("simulate", "--controller", "pi", "--agc-period", "0.015", "--json")
    assert r.returncode == 2 and r.stdout == ""
    assert "--agc-period/--dt" in r.stderr and "whole multiple" in r.stderr and len(r.stderr.splitlines()) == 1
    r = _cli("linear", "--controller", "pi", "--agc-period", "2")
    assert r.returncode == 2
    assert "sampled every 2 s" in r.stderr and "agc_period = 0" in r.stderr


def test_linear_reasons_and_verdict_of_a_sampled_loop():
    from agclab.linear import linear_reasons
    from agclab.verdict import is_linear

    assert not linear_reasons(_compiled("pi", 0.0))
    cs = _compiled("pi", 2.0)
    assert linear_reasons(cs) and not is_linear(cs)  # verdicts come from the trajectory


def test_toml_agc_period_and_regulation(tmp_path):
    from agclab.config import load_system
    from agclab.regulation import RegulationSpec

    base = (ROOT / "src/agclab/data/seed-paper.toml").read_text() if (ROOT / "src/agclab/data/seed-paper.toml").exists() \
        else None
    if base is None:
        pytest.skip("the built-in TOML is not at src/agclab/data/seed-paper.toml")
    p = tmp_path / "s.toml"
    p.write_text("agc_period = 4.0\n" + base + "\n[regulation]\nfast_sigma = 0.003\nsample = 1.0\n")
    s = load_system(p)
    assert s.agc_period == 4.0
    assert s.regulation == RegulationSpec(fast_sigma=0.003, sample=1.0)
    p.write_text(base + "\n[regulation]\nfast_sgima = 0.003\n")
    with pytest.raises(ConfigError, match="regulation.*unknown key"):
        load_system(p)
    p.write_text(base + "\n[regulation]\nfast_tau = 0\n")
    with pytest.raises(ConfigError, match="regulation.fast_tau"):
        load_system(p)


def test_tuning_problem_identity_names_the_cycle():
    from agclab.tuning.problem import TuningProblem

    d0 = TuningProblem(_compiled("pi", 0.0), ag.step_load(PL)).describe()
    d2 = TuningProblem(_compiled("pi", 2.0), ag.step_load(PL)).describe()
    assert "agc_period" not in d0 and d2["agc_period"] == 2.0
    assert d0["system_sha256"] != d2["system_sha256"]


# --------------------------------------------------------------------------- the hour-long contract
#: moderate FPID gains and IPFC parameters whose plant is stable (the paper's IPFC makes the
#: plant without AGC unstable, 0.53 +- 4.9j rad/s, which no 2 s AGC can hold)
STABLE_FPID_IPFC = ",".join(["0.5,0.5,0.3,0.3"] * 3 + ["0.5,0.1,0.1"] * 3)


def _simulate_doc(*extra):
    from agclab.cli import build_parser
    from agclab.cli.simulate import simulate_command

    args = build_parser().parse_args(["simulate", "--study", "seed-paper", "--controller", "fpid", "--ipfc",
                                      "--load", "regulation", "--horizon", "660", "--agc-period", "2",
                                      "--standards", "--json", *extra])
    return simulate_command(args)


def test_regulation_hour_contract_shortened():
    """``simulate ... --load regulation --horizon 3600 --agc-period 2 --standards --json``,
    at 660 s: the record is strided (bounded memory) and the standards are printed."""
    from agclab.cli.simulate import auto_stride

    # an hour at 0.01 s records every 5th step (72,001 rows); 660 s every step, as before
    assert auto_stride(360_000) == 5 and 360_000 // 5 + 1 == 72_001 and auto_stride(66_000) == 1
    assert auto_stride(3_600_000) == 50  # ten hours: the same rows
    doc = _simulate_doc("--params", STABLE_FPID_IPFC)
    tr = doc.pop("_trajectory")
    assert doc["stride"] == 1 and tr.data.shape[0] == 66001
    assert doc["agc_period"] == 2.0 and doc["load"].startswith("regulation")
    assert doc["verdict"] != "diverged"
    for area in ("area1", "area2", "area3"):
        e = doc["standards"][area]
        assert e["minutes"] == 11 and 0.0 < e["cps1"] <= 200.0
        assert isinstance(e["baal_minutes"], int) and e["cps2"] is None  # no --epsilon10
    json.dumps(doc, allow_nan=False)
    # the paper's own gains: the sampled loop diverges, and says so (no scores, exit 0)
    doc = _simulate_doc()
    doc.pop("_trajectory")
    assert doc["verdict"] == "diverged" and doc["standards"]["area1"]["cps1"] is None
    assert "diverged" in doc["standards"]["area1"]["notes"]
