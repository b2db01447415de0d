"""Linear analysis: the state matrix is the simulator's loop, its eigenvalues, the export.

The state matrix is checked against the independent one of ``test_reference_control.py``
(assembled there from the spec's equations, in its own state order) for every linear
controller with and without IPFC: after mapping the state names, A agrees to 1.4e-16
relative to max |A| and E exactly (measured; checked to 1e-15, 7x: the rounding of a few
products), and agclab's eigenvalues are that matrix's to 1.4e-12 relative (measured;
numpy's eigvals on two orderings of the same matrix; checked to 1e-11, 7x).
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from scipy.linalg import expm

import agclab as ag
from agclab import FPID, I, PID, controller_class
from agclab.controllers import ControllerSpec
from agclab.linear import NonlinearConfigError, linearize, modal_analysis, state_matrix, to_statespace
from tests.test_reference_control import GAINS, build


#: a well-damped PID + IPFC candidate of tests/test_reference_solve_ivp.py
PID_IPFC = np.array((1.583, 1.5908, 1.7667, 0.3071, 1.8768, 1.858, 1.7045, 0.5775, 1.4266, 0.6345,
                     1.8365, 0.3816, 1.9376, 0.8409, 0.0202, 1.0044, 0.0552, 0.4992))


@pytest.fixture(scope="module")
def pid():
    return ag.compile_system(ag.load_builtin("seed-paper"), ControllerSpec(PID), facts=True)


@pytest.fixture(scope="module")
def i_plain():
    return ag.compile_system(ag.load_builtin("seed-paper"), ControllerSpec(I), facts=False)


def test_state_matrix_reproduces_the_simulator(pid):
    """exp(A t) of the exported loop gives the simulator's signals (RK4 at dt = 0.001)."""
    lm = linearize(pid, PID_IPFC)
    A, E, C, D = lm.A[0], lm.E[0], lm.C[0], lm.D[0]
    pl = np.array(ag.loads.PAPER_STEP)
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = E @ pl
    tr = ag.simulate_trajectories(pid, PID_IPFC, ag.paper_load(ag.LoadKind.STEP), horizon=10.0, dt=0.001, stride=500)
    for k, t in enumerate(tr.t):
        x = expm(M * t)[:n, n]
        y = C @ x + D @ pl
        for name in ("df1", "df2", "df3", "P12", "Ptie3", "ace2", "u1", "ipfc2", "Pm1.1"):
            j = lm.output_names.index(name)
            # measured 1.5e-10 at most (u1, through the N = 100 filter; 2.2e-11 in the plant
            # signals): RK4 at dt = 0.001, so 5e-10 (3.2x)
            assert abs(y[j] - tr.signal(name)[k]) < 5e-10, (name, t)


def test_seed_plant_without_control_steady_state(i_plain):
    """Primary control only: A x + E PL = 0 gives df = -sum PL / sum beta = -0.2431 Hz."""
    lm = linearize(i_plain, np.zeros(3))
    A, E = lm.A[0], lm.E[0]
    names = lm.state_names
    # KI = 0 leaves the integrators' rows non-zero but their columns zero: drop them
    keep = [i for i, s in enumerate(names) if not s.endswith(".int")]
    # the line ring makes A singular (P12 + P23 - P13 is conserved): least squares
    x = np.linalg.lstsq(A[np.ix_(keep, keep)], -E[keep] @ np.array([0.1, 0.01, 0.2]), rcond=None)[0]
    for i in range(3):
        assert x[keep.index(names.index(f"df{i + 1}"))] == pytest.approx(-0.31 / 1.275, rel=1e-9)


def _reference_order(kind: str, ipfc: bool) -> list[str]:
    """agclab's names of the states of test_reference_control.build, in its order."""
    names = [f.format(i + 1) for f in ("df{}", "area{}.unit1.xg", "area{}.unit1.Pt", "area{}.unit1.z")
             for i in range(3)]
    names += ["P12", "P23", "P13"]
    names += [f"ipfc{k + 1}.x" for k in range(3)] if ipfc else []
    names += [f"area{i + 1}.int" for i in range(3)] if kind != "none" else []
    names += [f"area{i + 1}.dfilt" for i in range(3)] if kind == "pid" else []
    return names


@pytest.mark.parametrize("kind,ipfc", list(GAINS), ids=[f"{k}{'+ipfc' if i else ''}" for k, i in GAINS])
def test_state_matrix_against_the_independent_one(kind, ipfc):
    """agclab's A, E (and eigenvalues) equal the A, B built from the spec in
    test_reference_control.py, on that file's well-damped gains and on a random draw."""
    cs = ag.compile_system(ag.load_builtin("seed-paper"), controller_class(kind), facts=ipfc)
    draws = [np.asarray(GAINS[(kind, ipfc)], dtype=float),
             np.random.default_rng(3).uniform(cs.layout.lower, cs.layout.upper)]
    for x in draws:
        ref, A_ref = build(kind, x, ipfc)
        lm = linearize(cs, x)
        p = [lm.state_names.index(n) for n in _reference_order(kind, ipfc)]
        assert sorted(p) == list(range(cs.n_states))        # the same states, no more
        assert lm.input_names == ("PL1", "PL2", "PL3")
        scale = np.max(np.abs(A_ref))
        assert np.max(np.abs(lm.A[0][np.ix_(p, p)] - A_ref)) <= 1e-15 * scale
        assert np.max(np.abs(lm.E[0][p] - ref.B)) <= 1e-15 * np.max(np.abs(ref.B))
        ev_ref = np.linalg.eigvals(A_ref)
        ev = modal_analysis(cs, x).eigenvalues
        assert len(ev) == len(ev_ref)
        for z in ev_ref:   # matched one by one: nearest agclab eigenvalue
            assert np.min(np.abs(ev - z)) <= 1e-11 * max(1.0, abs(z)), (z, ev)


def test_eigenvalues_numpy_and_python_control(pid):
    m = modal_analysis(pid, PID_IPFC)
    A = state_matrix(pid, PID_IPFC)
    ev_np = np.linalg.eigvals(A)
    key = lambda z: (round(z.real, 6), round(z.imag, 6))  # noqa: E731
    assert np.allclose(sorted(m.eigenvalues, key=key), sorted(ev_np, key=key), atol=1e-9)
    ss = to_statespace(pid, PID_IPFC)
    assert isinstance(ss, control.StateSpace)
    poles = ss.poles()
    for z in m.eigenvalues:
        assert np.min(np.abs(poles - z)) < 1e-6 * max(1.0, abs(z))
    assert ss.ninputs == 3 and ss.noutputs == pid.n_signals and ss.nstates == pid.n_states
    # the ring's conserved quantity is the one zero eigenvalue
    assert m.zero.sum() == 1 and m.stable
    z = m.eigenvalues[m.least_damped]
    assert m.damping[m.least_damped] == pytest.approx(-z.real / abs(z))
    assert np.nanmin(m.damping) == pytest.approx(m.damping[m.least_damped])
    d = m.to_dict()
    assert d["stable"] is True and 0 < d["least_damped"]["damping"] < 1
    # a smaller export: DC gain from PL1 to df1 of the closed loop with integral action is 0
    sub = to_statespace(pid, PID_IPFC, outputs=["df1"], inputs=["PL1"])
    assert abs(control.dcgain(sub)) < 1e-9


@pytest.mark.parametrize("which", ["pid", "i_plain"])
def test_stability_flag_agrees_with_eigenvalues(which, request):
    """On random candidates in the bounds: eigenvalues say stable <=> the simulator never diverges.

    Simulated over 200 s; candidates whose spectral abscissa lies in (-1e-3, 0.1) are left
    out: a mode growing at less than 0.1/s may not reach the divergence bound (1e4) in time.
    """
    cs = request.getfixturevalue(which)
    rng = np.random.default_rng(11)
    lay = cs.layout
    X = rng.uniform(lay.lower, lay.upper, size=(256, lay.size))
    lm = linearize(cs, X)
    absc = np.array([modal_analysis(cs, A=A).spectral_abscissa for A in lm.A])
    res = ag.simulate_population(cs, X, ag.paper_load(ag.LoadKind.STEP), horizon=200.0)
    sure_stable, sure_unstable = absc < -1e-3, absc > 0.1
    assert sure_stable.sum() >= 10 and sure_unstable.sum() >= 10
    assert np.all(res.stable[sure_stable])
    assert not np.any(res.stable[sure_unstable])


def test_nonlinear_configurations_are_refused():
    s = ag.load_builtin("seed-paper")
    with pytest.raises(NonlinearConfigError, match="FPID"):
        linearize(ag.compile_system(s, FPID, facts=False))
    a0 = s.areas[0]
    grc = s.replace(areas=(a0.__class__(**{**a0.__dict__, "units": (ag.Unit(grc=0.0005),)}),) + s.areas[1:])
    with pytest.raises(NonlinearConfigError, match="GRC"):
        linearize(ag.compile_system(grc, I, facts=False))
    dl = s.replace(areas=(a0.__class__(**{**a0.__dict__, "delay": 0.1}),) + s.areas[1:])
    with pytest.raises(NonlinearConfigError, match="delay"):
        modal_analysis(ag.compile_system(dl, I, facts=False))


def test_linear_and_robustness_cli_through_main(capsys):
    """The lead's ``agclab`` entry point wires ``linear`` and ``robustness``."""
    import json

    from agclab.cli import main

    assert main(["linear", "--controller", "pid", "--ipfc", "--params",
                 ",".join(str(v) for v in PID_IPFC), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ControllerSpec(PID), facts=True)
    m = modal_analysis(cs, PID_IPFC)
    assert doc["stable"] is True
    assert doc["spectral_abscissa"] == pytest.approx(m.spectral_abscissa, rel=1e-12)
    assert main(["linear", "--controller", "i", "--params", "1.94,1.02,2.0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["stable"] is False   # the paper's I gains, no IPFC
    assert main(["robustness", "--controller", "i", "--params", "0.3,0.3,0.3", "--samples", "16",
                 "--no-metrics", "--vary", "R", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["monte_carlo"]["samples"] == 16 and len(doc["one_at_a_time"]) == 5
    assert main(["robustness", "--controller", "i", "--vary", "Zz", "--samples", "4"]) == 2
    assert "Zz" in capsys.readouterr().err


def test_open_loop_closes_to_the_closed_loop(pid):
    """Cut at the applied AGC signals: u = uc gives back the closed-loop A exactly."""
    cl = linearize(pid, PID_IPFC)
    ol = linearize(pid, PID_IPFC, open_loop=True)
    assert ol.input_names == ("PL1", "PL2", "PL3", "u1", "u2", "u3")
    iu = [ol.input_names.index(f"u{a}") for a in (1, 2, 3)]
    iuc = [ol.output_names.index(f"uc{a}") for a in (1, 2, 3)]
    Eu, Cuc = ol.E[0][:, iu], ol.C[0][iuc, :]
    assert np.all(ol.D[0][np.ix_(iuc, iu)] == 0.0)
    assert np.allclose(ol.A[0] + Eu @ Cuc, cl.A[0], rtol=0, atol=1e-12)
    assert np.allclose(ol.E[0][:, :3], cl.E[0], rtol=0, atol=1e-15)
    G = to_statespace(pid, PID_IPFC, inputs=["u1", "u2", "u3"], outputs=["uc1", "uc2", "uc3"], open_loop=True)
    closed = control.feedback(G, np.eye(3), sign=1)
    assert np.allclose(np.sort_complex(closed.poles()), np.sort_complex(modal_analysis(pid, PID_IPFC).eigenvalues),
                       atol=1e-6)
