"""``agclab simulate``: the command-line contract of issue 2, and its error handling.

What is checked: the JSON shape the issue spells out (strict JSON, named objectives and
per-signal metrics), that an unstable loop is a result (``stable: false``, null
objectives, exit 0), that the default seed-paper gains are the paper's Table 6 + 7 and
give its known ITAE on agclab's model (0.670279, the value the solve_ivp reference test
pins to 1e-4), that ``--params-file`` accepts what ``--params`` accepts, ``--out``
files, and a battery of user errors that must each print one line on stderr and exit 2
without a traceback.  Most calls run in-process through ``agclab.cli.main`` (fast); two run
as real subprocesses to check exit codes and stderr as a user sees them.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import agclab as ag
from agclab.cli import main
from agclab.metrics import SettlingBand, trajectory_metrics

SIGNALS = ["df1", "df2", "df3", "ace1", "ace2", "ace3", "P12", "P23", "P13"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_json_contract_paper_gains(capsys):
    code, out, err = run(capsys, "simulate", "--study", "seed-paper", "--controller", "fpid", "--ipfc", "--json")
    assert code == 0, err
    doc = json.loads(out)  # strict: json.loads would accept NaN, so check the text too
    assert "NaN" not in out and "Infinity" not in out
    assert doc["stable"] is True
    assert set(doc["objectives"]) >= {"itae", "iae", "itse", "ise"}
    assert doc["objectives"]["itae"] == pytest.approx(0.670279, rel=1e-5)
    for s in SIGNALS:
        # each area's frequency also carries its RoCoF and nadir (issue 20)
        extra = {"rocof_hz_per_s", "nadir_hz", "t_nadir_s"} if s.startswith("df") else set()
        assert set(doc["signals"][s]) == {"settling_time", "undershoot", "overshoot"} | extra
        m = doc["signals"][s]
        assert m["undershoot"] <= m["overshoot"]
        assert 0.0 <= m["settling_time"] <= 50.0
    assert doc["params"]["area1.K1"] == 1.9657 and doc["params"]["ipfc3.kb"] == 1.0381


def test_unstable_is_a_result(capsys):
    # the paper's I gains without the IPFC are unstable on this plant (spec section 8)
    code, out, err = run(capsys, "simulate", "--controller", "i", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["stable"] is False
    assert all(v is None for v in doc["objectives"].values())
    assert all(v is None for m in doc["signals"].values() for v in m.values())


def test_params_file_equals_params(capsys, tmp_path):
    vec = "0.3,0.4,0.5"
    code, out, _ = run(capsys, "simulate", "--controller", "i", "--params", vec, "--json")
    a = json.loads(out)
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"area1.KI": 0.3, "area2.KI": 0.4, "area3.KI": 0.5}))
    code2, out2, _ = run(capsys, "simulate", "--controller", "i", "--params-file", str(f), "--json")
    assert code == code2 == 0
    assert json.loads(out2)["objectives"] == a["objectives"]
    assert a["stable"] is True


def _api(controller, x, load, **kw):
    """The same simulation through the Python API (the CLI must match it exactly)."""
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.controller_class(controller), facts=False)
    return ag.simulate_trajectories(cs, np.array([x]), load, **kw)


def test_random_load_and_options(capsys):
    gains = [0.3, 0.3, 0.1] * 3
    code, out, err = run(capsys, "simulate", "--controller", "pid", "--params", ",".join(map(str, gains)),
                         "--load", "random", "--seed", "3", "--horizon", "20", "--dt", "0.005",
                         "--band", "5%", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["horizon"] == 20.0 and doc["dt"] == 0.005 and "seed 3" in doc["load"]
    # the options are used, not only echoed: the objectives are those of seed 3's random
    # load over 20 s at dt = 0.005, the settling times those of a 5 % band
    # (the CLI draws the pattern for its horizon: areas 2 and 3 take later draws of the
    # seed's stream when the horizon holds fewer levels)
    tr = _api("pid", gains, ag.paper_load(ag.LoadKind.RANDOM, seed=3, horizon=20.0), horizon=20.0, dt=0.005)
    assert tr.t[-1] == 20.0 and tr.t[1] == 0.005
    assert list(doc["objectives"].values()) == [float(v) for v in tr.objectives[0]]
    seed0 = _api("pid", gains, ag.paper_load(ag.LoadKind.RANDOM, seed=0, horizon=20.0), horizon=20.0, dt=0.005)
    assert seed0.objectives[0, 0] != tr.objectives[0, 0]
    five = trajectory_metrics(tr, band=SettlingBand.relative(0.05))
    two = trajectory_metrics(tr)
    # a signal that did not settle (NaN in the metrics) is null in the JSON
    assert {k: v["settling_time"] for k, v in doc["signals"].items()} == \
        {k: (m.settling_time if m.settled else None) for k, m in five.items()}
    assert any(five[k].settling_time != two[k].settling_time for k in five)   # the band matters


def test_table_output(capsys):
    code, out, err = run(capsys, "simulate", "--controller", "fpid", "--ipfc")
    assert code == 0, err
    assert "ITAE" in out and "df1" in out


def test_load_csv(capsys, tmp_path):
    f = tmp_path / "load.csv"
    f.write_text("t,a1,a2,a3\n0,0,0,0\n1,0.1,0,0\n50,0.1,0,0\n")
    code, out, err = run(capsys, "simulate", "--controller", "i", "--params", "0.3,0.4,0.5",
                         "--load-csv", str(f), "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["stable"] is True and doc["load"] == "CSV load.csv"
    # the CSV is the load simulated: a ramp to 0.1 pu in area 1 over the first second
    csv_run = _api("i", [0.3, 0.4, 0.5], ag.load_csv(f, 3))
    assert list(doc["objectives"].values()) == [float(v) for v in csv_run.objectives[0]]
    step = _api("i", [0.3, 0.4, 0.5], ag.paper_load(ag.LoadKind.STEP))
    assert abs(doc["objectives"]["itae"] - step.objectives[0, 0]) > 0.1 * step.objectives[0, 0]
    np.testing.assert_allclose(csv_run.load_signal()[[0, 50, 100, -1], 0], [0.0, 0.05, 0.1, 0.1],
                               rtol=0, atol=1e-15)


def test_out_writes_files(capsys, tmp_path):
    d = tmp_path / "o"
    code, out, err = run(capsys, "simulate", "--controller", "fpid", "--ipfc", "--out", str(d))
    assert code == 0, err
    assert (d / "trajectories.csv").stat().st_size > 1000
    m = json.loads((d / "metrics.json").read_text())
    assert m["stable"] is True
    assert (d / "response.png").exists()
    header = (d / "trajectories.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "t [s]" and "df1 [Hz]" in header and "ace3 [pu]" in header   # units: tests/test_units.py
    assert m["units"] == "pu" and m["signal_units"]["P12"] == "pu" and m["signal_units"]["df1"] == "Hz"


BAD = [
    (["simulate", "--controller", "fuzzy"], "unknown controller 'fuzzy'; allowed: none, i, pi, pid, fpid"),
    (["simulate", "--controller", "nofile.py:X"], "does not exist"),
    (["simulate"], "--controller is required"),
    (["simulate", "--controller", "i", "--params", "1,2"], "expected 3 values"),
    (["simulate", "--controller", "i", "--params", "1,x,2"], "comma-separated numbers"),
    (["simulate", "--controller", "i", "--study", "nope"], "unknown study"),
    (["simulate", "--controller", "i", "--config", "/nonexistent.toml"], "cannot read"),
    (["simulate", "--controller", "i", "--dt", "0"], "dt must be a positive"),
    (["simulate", "--controller", "i", "--horizon", "1.005", "--dt", "0.01"], "whole number of steps"),
    (["simulate", "--controller", "i", "--band", "abc"], "--band"),
    (["simulate", "--controller", "i", "--load-csv", "/nonexistent.csv"], "cannot read"),
]


@pytest.mark.parametrize("argv, fragment", BAD, ids=[" ".join(a[2:4]) for a, _ in BAD])
def test_user_errors_exit_2(capsys, argv, fragment):
    with pytest.raises(SystemExit) if "invalid choice" in fragment else _nullcontext() as ex:
        code = main(argv)
    out, err = capsys.readouterr()
    code = ex.value.code if "invalid choice" in fragment else code
    assert code == 2
    assert fragment in err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) <= 2  # argparse adds its usage line


def test_bad_params_file(capsys, tmp_path):
    f = tmp_path / "p.json"
    f.write_text("{not json")
    assert main(["simulate", "--controller", "i", "--params-file", str(f)]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    f.write_text(json.dumps({"area9.KI": 1.0}))
    assert main(["simulate", "--controller", "i", "--params-file", str(f)]) == 2
    assert "unknown parameter" in capsys.readouterr().err


def test_bad_config_names_file_and_field(capsys, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('[[areas]]\nTg = -1.0\n')
    assert main(["simulate", "--controller", "i", "--config", str(f)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "Tg" in err and "-1.0" in err


def test_subprocess_exit_codes(tmp_path):
    ok = subprocess.run([sys.executable, "-m", "agclab", "simulate", "--controller", "fpid", "--ipfc", "--json"],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    json.loads(ok.stdout)
    bad = subprocess.run([sys.executable, "-m", "agclab", "simulate", "--controller", "i", "--params", "1"],
                         capture_output=True, text=True)
    assert bad.returncode == 2
    assert "Traceback" not in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    h = subprocess.run([sys.executable, "-m", "agclab", "simulate", "--help"], capture_output=True, text=True)
    assert h.returncode == 0 and "--params-file" in h.stdout and "--load-csv" in h.stdout


class _nullcontext:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False
