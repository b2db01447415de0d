"""User-defined components, used from outside the package the way a user would.

What is checked:

* ``examples/my_pi.py:MyPI`` (a PI written with the public component API) gives the
  objectives of the built-in ``pi`` from the command line; the tolerance is 1e-12
  relative (issue 9), and the two are in fact equal to the bit, because they are the same
  arithmetic;
* ``agclab tune`` accepts it, and its ``best.json`` re-simulates to the reported objective;
* ``examples/antiwindup_pi.py:AntiWindupPI`` (not built in): with a limit no signal
  reaches it is the PI (to 1e-12; the same arithmetic up to the sign of the integral),
  and with a small limit every control signal stays within it;
* a plugin registered through the ``agclab.components`` entry-point group (a
  ``*.dist-info`` with ``entry_points.txt`` on ``sys.path``, as pip installs one) is found
  by its name;
* a component with a mistake gives exit status 2 and one line naming the component and
  the problem, never a traceback.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import agclab as ag
from agclab.cli import main

ROOT = Path(__file__).resolve().parents[1]
MY_PI = "examples/my_pi.py:MyPI"
AW_PI = "examples/antiwindup_pi.py:AntiWindupPI"
#: a stable PI + IPFC vector of the seed study (found by a random search, ITAE 1.63)
PARAMS = "1.55,1.5,0.0284,0.586,1.24,1.82,0.979,0.0397,0.375,0.145,1.73,1.91,0.0261,0.726,1.95"


def _cli(*args, cwd=ROOT):
    p = subprocess.run([sys.executable, "-m", "agclab", *args], capture_output=True, text=True, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


def test_my_pi_equals_pi_from_the_cli():
    rc1, out1, err1 = _cli("simulate", "--controller", MY_PI, "--ipfc", "--params", PARAMS, "--json")
    rc2, out2, err2 = _cli("simulate", "--controller", "pi", "--ipfc", "--params", PARAMS, "--json")
    assert rc1 == 0 and rc2 == 0, (err1, err2)
    a, b = json.loads(out1), json.loads(out2)
    assert a["stable"] and b["stable"]
    assert a["controller"] == MY_PI and b["controller"] == "pi"
    assert list(a["params"]) == list(b["params"])  # the same names: area1.KP, ..., ipfc3.kb
    for k in b["objectives"]:
        assert a["objectives"][k] == pytest.approx(b["objectives"][k], rel=1e-12, abs=0.0)
    for sig in b["signals"]:
        for m in ("settling_time", "undershoot", "overshoot"):
            assert a["signals"][sig][m] == pytest.approx(b["signals"][sig][m], rel=1e-12, abs=1e-15)


def test_tune_runs_a_user_controller(tmp_path, capsys):
    out = tmp_path / "study"
    rc = main(["tune", "--study", "seed-paper", "--controller", str(ROOT / MY_PI), "--ipfc", "--runs", "2",
               "--pop", "8", "--generations", "3", "--horizon", "10", "--workers", "1", "--out", str(out),
               "--json"])
    o, err = capsys.readouterr()
    assert rc == 0, err
    doc = json.loads(o)
    best = doc["best"]["objective"]
    assert np.isfinite(best)
    assert (out / "best.json").exists()
    rc = main(["simulate", "--controller", str(ROOT / MY_PI), "--ipfc", "--horizon", "10",
               "--params-file", str(out / "best.json"), "--json"])
    sim = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert sim["objectives"]["itae"] == pytest.approx(best, rel=1e-12)


def test_antiwindup_pi_is_the_pi_without_a_limit_and_keeps_its_limit():
    import importlib.util

    spec = importlib.util.spec_from_file_location("aw_example", ROOT / "examples" / "antiwindup_pi.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    sysm = ag.load_builtin("seed-paper")
    load = ag.paper_load(ag.LoadKind.STEP)
    pi = ag.compile_system(sysm, ag.PI, facts=True)
    x = pi.layout.vector([float(v) for v in PARAMS.split(",")])
    wide = ag.compile_system(sysm, ag.ControllerSpec(mod.AntiWindupPI, options={"umax": 1e9}), facts=True)
    assert wide.layout.names == pi.layout.names
    r_pi = ag.simulate_population(pi, x, load)
    r_w = ag.simulate_population(wide, x, load)
    np.testing.assert_allclose(r_w.objectives, r_pi.objectives, rtol=1e-12, atol=0.0)
    tight = ag.compile_system(sysm, ag.ControllerSpec(mod.AntiWindupPI, options={"umax": 0.1}), facts=True)
    tr = ag.simulate_trajectories(tight, x, load)
    assert tr.stable[0]
    for i in (1, 2, 3):
        assert np.max(np.abs(tr[f"uc{i}"])) <= 0.1 + 1e-15
    assert np.max(np.abs(tr["uc3"])) == pytest.approx(0.1)  # area 3 (0.2 pu step) hits the limit
    r_t = ag.simulate_population(tight, x, load)
    assert r_t.objectives[0, 0] > r_pi.objectives[0, 0] * 1.01  # the limit costs ITAE


def test_a_plugin_registered_by_entry_point(tmp_path, monkeypatch, capsys):
    pkg = tmp_path / "lfc_plugin_demo"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(textwrap.dedent("""
        from agclab.components import Controller, Param, ParamKind, State

        class DoubleI(Controller):
            KI = Param(0.3, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
            states = (State("int"),)

            def equations(self, p, x, u, dx, y):
                dx.int = u.ace
                y.uc = -p.KI * x.int
    """))
    dist = tmp_path / "lfc_plugin_demo-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: lfc-plugin-demo\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[agclab.components]\ndouble-i = lfc_plugin_demo:DoubleI\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    from agclab.components import Role, names

    assert "double-i" in names(Role.CONTROLLER)
    rc = main(["simulate", "--controller", "double-i", "--params", "0.3,0.3,0.3", "--json"])
    a = json.loads(capsys.readouterr().out)
    rc2 = main(["simulate", "--controller", "i", "--params", "0.3,0.3,0.3", "--json"])
    b = json.loads(capsys.readouterr().out)
    assert rc == rc2 == 0
    assert a["objectives"] == b["objectives"]


_BAD = {
    "undeclared-state": ("""
        class C(Controller):
            states = (State("int"),)
            def equations(self, p, x, u, dx, y):
                dx.int = u.ace
                dx.other = u.ace
                y.uc = -x.int
    """, "an equation for an undeclared state 'other'"),
    "no-derivative": ("""
        class C(Controller):
            states = (State("int"), State("spare"))
            def equations(self, p, x, u, dx, y):
                dx.int = u.ace
                y.uc = -x.int
    """, "state(s) 'spare' have no derivative"),
    "unknown-parameter": ("""
        class C(Controller):
            KP = Param(0.2, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
            def equations(self, p, x, u, dx, y):
                y.uc = -p.KX * u.ace
    """, "no parameter or derived coefficient 'KX'; it has: KP"),
    "non-finite-default": ("""
        class C(Controller):
            KP = Param(float("nan"), kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
            def equations(self, p, x, u, dx, y):
                y.uc = -p.KP * u.ace
    """, "parameter KP has a non-finite default"),
    "name-clash": ("""
        class C(Controller):
            KP = Param(0.2, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
            states = (State("KP"),)
            def equations(self, p, x, u, dx, y):
                dx.KP = u.ace
                y.uc = -x.KP
    """, "'KP' is both a parameter and a state"),
    "missing-output": ("""
        class C(Controller):
            def equations(self, p, x, u, dx, y):
                pass
    """, "output(s) 'uc' are not set"),
    "python-branch": ("""
        class C(Controller):
            def equations(self, p, x, u, dx, y):
                y.uc = -u.ace if u.ace > 0 else 0.0
    """, "branch-free"),
    "unknown-input": ("""
        class C(Controller):
            def equations(self, p, x, u, dx, y):
                y.uc = -u.speed
    """, "no input 'speed'; it has: ace, dace, df, Ptie"),
    "wrong-role": ("""
        from agclab.components import GeneratingUnit
        class C(GeneratingUnit):
            def equations(self, p, x, u, dx, y):
                y.Pm = u.u
    """, "is a unit component, not a controller"),
    "syntax-error": ("""
        class C(Controller)
            pass
    """, "SyntaxError"),
}


@pytest.mark.parametrize("case", sorted(_BAD))
def test_a_mistake_in_a_user_component_is_one_clear_line(tmp_path, case):
    body, fragment = _BAD[case]
    f = tmp_path / "bad.py"
    f.write_text("from agclab.components import Controller, Param, ParamKind, State\n"
                 + textwrap.dedent(body))
    rc, out, err = _cli("simulate", "--controller", f"{f}:C", "--json")
    assert rc == 2, (out, err)
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert fragment in err, err
    if case not in ("syntax-error", "wrong-role", "non-finite-default", "name-clash"):
        assert "component C" in err, err  # names the component


def test_a_missing_class_or_file_is_one_clear_line(tmp_path):
    rc, _, err = _cli("simulate", "--controller", "examples/my_pi.py:NoSuch")
    assert rc == 2 and "has no class 'NoSuch'; its components: MyPI" in err
    rc, _, err = _cli("simulate", "--controller", "no/such/file.py:MyPI")
    assert rc == 2 and "does not exist" in err


def _pi_with_derived(value):
    from agclab.components import Controller, Param, ParamKind, State

    class BadDerivedPI(Controller):
        KP = Param(0.2, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
        KI = Param(0.3, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))
        states = (State("int", "integral of ACE", "pu s"),)

        def derived(self, p):
            return {"g": value(p)}

        def equations(self, p, x, u, dx, y):
            dx.int = u.ace
            y.uc = -(p.KP * u.ace + p.KI * x.int * p.g)

    return BadDerivedPI


@pytest.mark.parametrize("value,message", [
    (lambda p: None, r"is None; derived\(\) must return a number"),
    (lambda p: "0.5", r"is '0\.5'; derived\(\) must return a number"),
    (lambda p: 1 + 2j, r"is \(1\+2j\), not a real number"),
    (lambda p: np.ones(3) * p.KP, r"has shape \(3,\); a derived coefficient is one value per candidate"),
], ids=["none", "string", "complex", "vector"])
def test_a_derived_coefficient_that_is_not_a_number_is_refused(value, message):
    """A user's ``derived()`` returning None used to become a NaN coefficient (a NaN loop)
    without a word; now the compiler names the block, the coefficient and what it got."""
    cls = _pi_with_derived(value)
    with pytest.raises(ag.errors.ComponentError, match=r"^area1: derived coefficient 'g' of .*BadDerivedPI " + message):
        ag.compile_system(ag.load_builtin("seed-paper"), ag.ControllerSpec(cls), facts=False)


def test_a_derived_coefficient_that_is_a_number_or_an_expression_compiles():
    for value in (lambda p: 2.0, lambda p: 2 * p.KP, lambda p: np.float64(0.5), lambda p: True):
        cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.ControllerSpec(_pi_with_derived(value)),
                               facts=False)
        assert np.all(np.isfinite(cs.coefficients(cs.layout.default)))


@pytest.mark.parametrize("bad", [None, "0.08", b"0.08", 1 + 1j, {"a": 1}])
def test_a_plant_override_that_is_not_a_number_is_refused(bad):
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.I, facts=False)
    name = next(k for k in cs.plant_defaults if k.endswith(".Tg"))
    with pytest.raises(ag.errors.ParameterError, match=rf"plant parameter '{name}' is .*; give a number or an array of 1 numbers"):
        cs.coefficients(cs.layout.default, plant={name: bad})


def test_an_input_the_role_does_not_give_is_refused():
    """``inputs`` lists what a component reads; a name its role does not provide (a typo,
    or a storage device's ``P`` input) is refused at compile time, naming what the role
    gives.  A subset of the role's inputs is fine."""
    from agclab.components import Controller, Param, ParamKind, Storage

    class Reads(Controller):
        inputs = ("ace", "power")
        K = Param(0.2, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))

        def equations(self, p, x, u, dx, y):
            y.uc = -p.K * u.ace

    with pytest.raises(ag.errors.ComponentError,
                       match=r"^component .*Reads \(area1 .*\) declares input\(s\) 'power'; a controller block is "
                             r"given 'ace', 'dace', 'df', 'Ptie': declare only those"):
        ag.compile_system(ag.load_builtin("seed-paper"), ag.ControllerSpec(Reads), facts=False)

    class OnlyAce(Controller):
        inputs = ("ace",)
        K = Param(0.2, kind=ParamKind.TUNABLE, bounds=(0.0, 2.0))

        def equations(self, p, x, u, dx, y):
            y.uc = -p.K * u.ace

    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.ControllerSpec(OnlyAce), facts=False)
    assert cs.layout.size == 3

    # the built-in roles declare exactly what the compiler gives them
    assert Storage.inputs == ("df", "ace") and ag.components.Source.inputs == ("w", "df")
    system = ag.model.storage_in_every_area(ag.load_builtin("seed-paper-res"), ag.BESS)
    cs = ag.compile_system(system, ag.I, facts=False)
    roles = {b.component.role.value: set(b.inputs) for b in cs.blocks}
    assert roles["storage"] == {"df", "ace"} and roles["source"] == {"w", "df"}
