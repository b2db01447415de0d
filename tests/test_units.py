"""Units of trajectories, metrics and files (issue 24 item 2).

What is checked: ``agclab simulate --units mw --out DIR`` writes every power column in MW
with its unit in the header, and each value is the pu run's value times the rating of the
signal's area (a tie-line flow: of its from area), on a two-area system of unequal ratings
(2000 and 500 MW) whose only line runs from the small area to the large one, so a wrong
base cannot pass; the MW flow leaving one area is the MW flow arriving in the other; the
under- and overshoots of metrics.json scale with the same ratings and settling times do
not; ``[output] units`` in TOML and ``--units`` overriding it; the full text of the
errors; ``TrajectoryResult.to_csv`` / ``to_dataframe`` (skipped without pandas; the
missing-pandas message checked by hiding it) and ``plot``'s signature.

The system is small (two areas, I controller, 2 s) so the one kernel it needs compiles in
seconds; the base table is checked on the built-in studies without simulating them.
"""

from __future__ import annotations

import csv
import inspect
import json
import re
import sys

import numpy as np
import pytest

import agclab as ag
from agclab.cli import main
from agclab.errors import ConfigError, OptionError, ParameterError
from agclab.units import Quantity, Units, signal_units

PR = {1: 2000.0, 2: 500.0}

TOML = """
name = "unequal"
step_load = [0.1, 0.05]
{output}
[[areas]]
name = "big"
Pr = 2000.0
unit = "nonreheat"

[[areas]]
name = "small"
Pr = 500.0
unit = "nonreheat"

[[lines]]
from = "small"
to = "big"
T = 0.0866
"""

ARGS = ["--controller", "i", "--params", "0.3,0.4", "--horizon", "2"]

#: the header of the pu file, written out (the mw file: each [pu] a [MW], [pu/s] [MW/s])
HEADER_PU = ["t [s]", "df1 [Hz]", "df2 [Hz]", "P21 [pu]", "Ptie1 [pu]", "Ptie2 [pu]", "ace1 [pu]", "ace2 [pu]",
             "dace1 [pu/s]", "dace2 [pu/s]", "u1 [pu]", "u2 [pu]", "Pm1.1 [pu]", "Pm2.1 [pu]", "uc1 [pu]",
             "uc2 [pu]", "Pt1.1 [pu]", "Pt2.1 [pu]", "PL1 [pu]", "PL2 [pu]"]


def _base(name: str) -> float:
    """The MW of one pu of a column, from the column's name alone (written independently of
    agclab.units): frequencies 1, the line P21 area 2's rating (its from area), every other
    power its area's (the first digit after the name's letters)."""
    if name.startswith("df") or name == "t":
        return 1.0
    if name == "P21":
        return PR[2]
    return PR[int(re.search(r"\d", name).group())]


def _read(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def _simulate(capsys, cfg, out, *extra):
    code = main(["simulate", "--config", str(cfg), *ARGS, "--out", str(out), "--json", *extra])
    o, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(o)


@pytest.fixture
def cfg(tmp_path):
    f = tmp_path / "unequal.toml"
    f.write_text(TOML.format(output=""))
    return f


def test_mw_columns_are_pu_times_each_areas_rating(capsys, tmp_path, cfg):
    pu = _simulate(capsys, cfg, tmp_path / "pu")
    mw = _simulate(capsys, cfg, tmp_path / "mw", "--units", "mw")
    h_pu, v_pu = _read(tmp_path / "pu" / "trajectories.csv")
    h_mw, v_mw = _read(tmp_path / "mw" / "trajectories.csv")
    assert h_pu == HEADER_PU
    assert h_mw == [h.replace("[pu]", "[MW]").replace("[pu/s]", "[MW/s]") for h in HEADER_PU]
    assert v_pu.shape == v_mw.shape == (201, len(HEADER_PU))
    names = [h.split(" [")[0] for h in h_pu]
    bases = np.array([_base(n) for n in names])
    assert sorted(set(bases)) == [1.0, 500.0, 2000.0]
    # both files round to 10 significant digits (each value within 5e-10 relative of the
    # exact one), so the MW value and the pu value times the rating agree to 1e-9 relative
    # (exactly, before rounding: test_to_dataframe)
    np.testing.assert_allclose(v_mw, v_pu * bases, rtol=1.0001e-9, atol=1e-300)
    assert np.abs(v_pu[:, names.index("P21")]).max() > 1e-3        # the flow is not trivially zero
    # one flow, one number of MW: what leaves area 2 arrives in area 1
    col = {n: v_mw[:, i] for i, n in enumerate(names)}
    np.testing.assert_allclose(col["Ptie2"], col["P21"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(col["Ptie1"], -col["P21"], rtol=1e-9, atol=1e-9)
    # the step load of the file in MW: 0.1 pu of 2000 MW, 0.05 pu of 500 MW
    assert col["PL1"][-1] == 200.0 and col["PL2"][-1] == 25.0

    assert pu["units"] == "pu" and mw["units"] == "mw"
    assert mw["signal_units"] == dict(zip(names, [h.split(" [")[1][:-1] for h in h_mw]))
    assert pu["signal_units"]["P21"] == "pu" and pu["signal_units"]["df1"] == "Hz"
    assert mw["objectives"] == pu["objectives"]                    # the objectives are never converted
    for s, m in pu["signals"].items():
        n = mw["signals"][s]
        assert set(n) == set(m)
        assert n["settling_time"] == m["settling_time"]
        for k in ("undershoot", "overshoot"):
            assert n[k] == pytest.approx(m[k] * _base(s), rel=1e-14), (s, k)
    assert mw["signals"]["df1"] == pu["signals"]["df1"]            # Hz either way, RoCoF and nadir too
    saved = json.loads((tmp_path / "mw" / "metrics.json").read_text())
    assert saved["units"] == "mw" and saved["signal_units"] == mw["signal_units"]


def test_toml_output_units_and_the_command_line_overrides_it(capsys, tmp_path):
    f = tmp_path / "mw.toml"
    f.write_text(TOML.format(output='[output]\nunits = "mw"\n'))
    doc = _simulate(capsys, f, tmp_path / "a")
    assert doc["units"] == "mw"
    assert _read(tmp_path / "a" / "trajectories.csv")[0][3] == "P21 [MW]"
    doc = _simulate(capsys, f, tmp_path / "b", "--units", "pu")
    assert doc["units"] == "pu"
    assert _read(tmp_path / "b" / "trajectories.csv")[0][3] == "P21 [pu]"


@pytest.mark.parametrize("output, message", [
    ('[output]\nunits = "kW"\n',
     "output.units: expected \"pu\" (per unit of each area's rating) or \"mw\" (MW from each area's Pr), got 'kW'"),
    ('[output]\nunits = 1\n',
     "output.units: expected \"pu\" (per unit of each area's rating) or \"mw\" (MW from each area's Pr), got 1"),
    ('[output]\nunit = "mw"\n', "output: unknown key 'unit'; did you mean 'units'? allowed: units"),
])
def test_toml_output_errors(tmp_path, output, message):
    f = tmp_path / "bad.toml"
    f.write_text(TOML.format(output=output))
    with pytest.raises(ConfigError) as e:
        ag.load_system(f)
    assert str(e.value) == f"{f}: {message}"


def test_units_parse():
    assert Units.parse("MW") is Units.MW and Units.parse(Units.PU) is Units.PU
    with pytest.raises(OptionError) as e:
        Units.parse("kw", "units")
    assert str(e.value) == ("units: 'kw' is not a system of units; use \"pu\" (per unit of each area's rating, "
                            "the default) or \"mw\" (MW from each area's rating Pr)")


def test_bad_units_on_the_command_line(capsys):
    with pytest.raises(SystemExit) as e:
        main(["simulate", "--controller", "i", "--units", "kw"])
    assert e.value.code == 2
    assert "argument --units: invalid choice: 'kw' (choose from 'pu', 'mw')" in capsys.readouterr().err


def test_bases_of_every_signal_of_the_built_in_studies():
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.I, facts=True)
    su = signal_units(cs)
    assert list(su) == list(cs.signal_names) + ["PL1", "PL2", "PL3"]
    assert su["df2"].quantity is Quantity.FREQUENCY and su["df2"].scale(Units.MW) == 1.0
    assert su["dace1"].quantity is Quantity.POWER_RATE and su["dace1"].label(Units.MW) == "MW/s"
    assert {su[n].base_mw for n in su if not n.startswith("df")} == {2000.0}
    assert su["ipfc3"].label(Units.PU) == "pu" and su["ipfc3"].label(Units.MW) == "MW"
    res = ag.load_builtin("seed-paper-res")
    cs = ag.compile_system(res, ag.I, facts=True)
    su = signal_units(cs)
    names = [s.name for s in res.storage] + [s.name for s in res.sources]
    assert names and all(su[n].quantity is Quantity.POWER for n in names)
    assert all(su[n].base_mw == res.areas[d.area].Pr for n, d in zip(names, [*res.storage, *res.sources]))


@pytest.fixture(scope="module")
def tr(tmp_path_factory):
    f = tmp_path_factory.mktemp("u") / "unequal.toml"
    f.write_text(TOML.format(output=""))
    system = ag.load_system(f)
    cs = ag.compile_system(system, ag.I)
    return ag.simulate_trajectories(cs, np.array([[0.3, 0.4], [0.2, 0.2]]), ag.step_load([0.1, 0.05]),
                                    horizon=2.0)


def test_to_csv_is_what_simulate_writes(capsys, tmp_path, cfg, tr):
    _simulate(capsys, cfg, tmp_path / "cli", "--units", "mw")
    p = tr.to_csv(tmp_path / "api.csv", units=Units.MW)
    assert p.read_text() == (tmp_path / "cli" / "trajectories.csv").read_text()
    h, v = _read(tr.to_csv(tmp_path / "c1.csv", candidate=1, units="mw"))
    np.testing.assert_allclose(v[:, h.index("P21 [MW]")], tr.signal("P21", 1) * 500.0, rtol=1e-9)
    assert tr.unit_labels("mw")["P21"] == "MW" and tr.unit_labels()["t"] == "s"
    with pytest.raises(ParameterError) as e:
        tr.to_csv(tmp_path / "x.csv", candidate=2)
    assert str(e.value) == "candidate 2: this result holds candidates 0..1; give one of those"
    assert not (tmp_path / "x.csv").exists()


def test_to_dataframe(tr):
    pytest.importorskip("pandas")
    df = tr.to_dataframe(candidate=1, units="mw")
    assert df.index.name == "t [s]" and list(df.columns) == [h.replace("[pu]", "[MW]").replace("[pu/s]", "[MW/s]")
                                                             for h in HEADER_PU[1:]]
    np.testing.assert_array_equal(df.index.to_numpy(), tr.t)
    np.testing.assert_array_equal(df["P21 [MW]"].to_numpy(), tr.signal("P21", 1) * 500.0)
    np.testing.assert_array_equal(df["ace1 [MW]"].to_numpy(), tr.signal("ace1", 1) * 2000.0)
    np.testing.assert_array_equal(df["df2 [Hz]"].to_numpy(), tr.signal("df2", 1))
    assert df.attrs["units"]["PL2"] == "MW"
    pu = tr.to_dataframe()
    np.testing.assert_array_equal(pu["P21 [pu]"].to_numpy(), tr.signal("P21", 0))


def test_to_dataframe_without_pandas(tr, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)   # import pandas now raises ImportError
    with pytest.raises(ImportError) as e:
        tr.to_dataframe()
    assert str(e.value) == ("TrajectoryResult.to_dataframe needs pandas, an optional dependency of agclab: "
                            "pip install pandas (or use to_csv, which does not)")


def test_plot_documents_its_arguments(tr):
    from agclab.plotting import response_plot

    sig = inspect.signature(ag.TrajectoryResult.plot)
    assert list(sig.parameters) == ["self", "candidates", "labels", "colors", "groups", "title", "show_load",
                                    "path", "units"]
    real = list(inspect.signature(response_plot).parameters.values())[1:]
    assert list(sig.parameters.values())[1:] == real                 # the same names, kinds and defaults
    for p in sig.parameters:
        if p != "self":
            assert p in ag.TrajectoryResult.plot.__doc__, p
    pytest.importorskip("matplotlib")
    fig = tr.plot(units="mw", show_load=True)
    assert [ax.get_ylabel() for ax in fig.axes] == ["Δf (Hz)", "ΔP tie (MW)", "ACE (MW)", "ΔPL (MW)"]
    line = fig.axes[1].get_lines()[0]
    np.testing.assert_allclose(line.get_ydata(), tr.signal("P21", 0)[: line.get_ydata().size] * 500.0)


def test_robustness_metrics_in_mw(capsys, cfg):
    argv = ["robustness", "--config", str(cfg), *ARGS, "--samples", "6", "--vary", "B,Tg", "--changes=-25,25",
            "--json"]
    docs = {}
    for u in ("pu", "mw"):
        assert main([*argv, "--units", u]) == 0
        docs[u] = json.loads(capsys.readouterr().out)
    pu, mw = docs["pu"], docs["mw"]
    assert pu["units"] == "pu" and mw["units"] == "mw"
    assert pu["metric_units"] == {"df1": "Hz", "df2": "Hz", "ace1": "pu", "ace2": "pu", "P21": "pu"}
    assert mw["metric_units"] == {"df1": "Hz", "df2": "Hz", "ace1": "MW", "ace2": "MW", "P21": "MW"}
    assert mw["nominal"] == pu["nominal"] and mw["monte_carlo"]["objectives"] == pu["monte_carlo"]["objectives"]
    for a, b in zip(pu["one_at_a_time"], mw["one_at_a_time"]):
        for s, m in a["metrics"].items():
            assert b["metrics"][s]["settling_time"] == m["settling_time"]
            for k in ("undershoot", "overshoot"):
                assert b["metrics"][s][k] == pytest.approx(m[k] * _base(s), rel=1e-14), (s, k)
    for k in ("undershoot", "overshoot"):
        for s, m in pu["monte_carlo"]["metrics"][k].items():
            assert m["finite"] == 6
            for q in ("min", "median", "max"):
                assert mw["monte_carlo"]["metrics"][k][s][q] == pytest.approx(m[q] * _base(s), rel=1e-13)
    assert mw["monte_carlo"]["metrics"]["settling_time"] == pu["monte_carlo"]["metrics"]["settling_time"]
