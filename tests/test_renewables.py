"""Renewable sources: wind and PV plants, their driving series, penetration as plant data.

What is checked:

* **the Ornstein-Uhlenbeck series** (agclab.renewables.OUSeries) against the recursion
  its docstring states, written again here: the same samples to 1e-15 (the same draws
  and arithmetic); the statistics of a 40,000 s path against the OU process's: mean,
  variance and lag-1 autocorrelation each within 4 standard errors of the estimator
  (their AR(1) formulas; measured 0.09, 0.48 and 0.28 standard errors for the seed used);
  the first 50 s do not depend on the horizon; the clip to [low, high];
* **the disturbance the kernels read** (with_sources): the loads and every source's
  deviation at 2,000 random times, to 1e-15 absolute (it only resamples piecewise-linear
  functions on the union of their breakpoints);
* **each source block** (wind in area 1, PV in area 2 of the seed plant) against
  python-control: the transfer from ``wind1.w`` to the power ``wind1`` (and ``pv1.w`` to
  ``pv1``) in agclab's linearised loop is K pen / (1 + s T) to 2e-15 relative (measured
  2.6e-16 wind, 3.2e-16 PV) at 30 frequencies; the recorded power against ``forced_response`` of that
  transfer function driven by the series (exact for a piecewise-linear input): 1e-10
  relative to its peak (measured 1.3e-11 for the wind's 1.5 s lag, 5.2e-12 for the
  PV's 1.8 s, RK4's error; 8x);
* **the power balance**: without secondary control, a source whose available power
  drops by 0.2 of its rating at 25 % penetration acts as a 0.05 pu load, so the two-area
  benchmark settles at df = -(0.1 + 0.05) / (beta1 + beta2) with the 0.1 pu step
  (closed form, 1e-14 absolute at t = 300 s: measured 1.3e-15, rounding; 8x);
* **penetration is plant data**: ``wind1.penetration`` is a plant parameter; at zero
  penetration the loop's objectives are those without the sources (1e-14 relative;
  measured 2.4e-15: another kernel, the same arithmetic but for the zero terms; 4x); ``agclab robustness --vary penetration`` changes it one at a time and
  in Monte Carlo; ``agclab tune --robust penetration`` tunes over it;
* the TOML schema of ``[[sources]]`` (penetration or MW, the series table, CSV files)
  and its errors.
"""

from __future__ import annotations

import json
import math

import control as ct
import numpy as np
import pytest

import agclab as ag
from agclab.cli import main
from agclab.config import load_system, system_from_dict
from agclab.errors import ConfigError, LoadError
from agclab.renewables import OUSeries, Samples, TableSeries, series_csv, with_sources

# ----------------------------------------------------------------------------- OU series


def ou_reference(mean, sigma, tau, step, seed, n, low, high):
    """The recursion of agclab.renewables' docstring, written again."""
    r = math.exp(-step / tau)
    eps = np.random.default_rng(seed).standard_normal(n)
    a = np.empty(n + 1)
    z = 0.0
    a[0] = mean
    for k in range(n):
        z = r * z + sigma * math.sqrt(1.0 - r * r) * eps[k]
        a[k + 1] = mean + z
    return np.arange(n + 1) * step, np.clip(a, low, high)


def test_ou_samples_follow_the_documented_recursion():
    s = OUSeries(mean=0.6, sigma=0.1, tau=5.0, step=0.1, seed=7)
    smp = s.sample(50.0)
    t, a = ou_reference(0.6, 0.1, 5.0, 0.1, 7, 500, 0.0, 1.0)
    np.testing.assert_allclose(smp.times, t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(smp.values, a, rtol=0, atol=1e-15)
    assert smp.values[0] == 0.6 and smp.deviation().values[0] == 0.0
    # a longer horizon extends the same path; another seed gives another one
    longer = s.sample(120.0)
    np.testing.assert_array_equal(longer.values[:501], smp.values)
    assert not np.array_equal(OUSeries(seed=8).sample(50.0).values, smp.values)
    # the clip
    wild = OUSeries(mean=0.5, sigma=2.0, tau=1.0, seed=1).sample(50.0)
    assert wild.values.min() == 0.0 and wild.values.max() == 1.0


def test_ou_statistics_match_the_process():
    mu, sigma, tau, step, n = 0.5, 0.1, 5.0, 0.1, 400_000
    a = OUSeries(mean=mu, sigma=sigma, tau=tau, step=step, seed=11, low=-10.0, high=10.0).sample(n * step).values
    a = a[1000:]  # leave the start at the mean (a transient of a few tau)
    m = a.size
    r = math.exp(-step / tau)
    se_mean = sigma * math.sqrt((1 + r) / ((1 - r) * m))
    se_var = sigma ** 2 * math.sqrt(2 * (1 + r * r) / ((1 - r * r) * m))
    se_rho = math.sqrt((1 - r * r) / m)
    d = a - a.mean()
    rho = float(np.dot(d[1:], d[:-1]) / np.dot(d, d))
    assert abs(a.mean() - mu) < 4 * se_mean
    assert abs(a.var() - sigma ** 2) < 4 * se_var
    assert abs(rho - r) < 4 * se_rho


def test_with_sources_resamples_exactly():
    load = ag.random_load(2, seed=3, low=-0.1, high=0.1, horizon=50.0, hold=5.0)
    s1 = OUSeries(seed=1).sample(50.0).deviation()
    s2 = TableSeries((0.0, 3.3, 17.05, 40.0), (0.7, 0.2, 0.9, 0.1)).sample(50.0).deviation()
    d = with_sources(load, [s1, s2])
    assert d.n_areas == 4 and np.all(np.diff(d.times) > 0)
    assert set(np.round(load.times, 9)) <= set(np.round(d.times, 9))
    t = np.random.default_rng(0).uniform(0.0, 55.0, 2000)
    got = d(t)
    np.testing.assert_allclose(got[:, :2], load(t), rtol=0, atol=1e-15)
    np.testing.assert_allclose(got[:, 2], s1(t), rtol=0, atol=1e-15)
    np.testing.assert_allclose(got[:, 3], s2(t), rtol=0, atol=1e-15)
    assert with_sources(load, []) is load


# ----------------------------------------------------------------------------- the source block
PEN, KW, TW = 0.1, 1.0, 1.5


def _seed_with_sources():
    base = ag.load_builtin("seed-paper")
    return base.replace(sources=(ag.model.RenewableSource("wind1", "wind", 0, {"penetration": PEN}),
                                 ag.model.RenewableSource("pv1", "pv", 1, {"penetration": 0.2})))


#: PI per area and IPFC gains of a well-damped loop (tests/test_storage.py)
GAINS = [0.35, 0.5, 0.3, 0.45, 0.4, 0.55, 0.02856, 0.09608, 1.885, 0.1401, 1.742, 0.1071, 1.983,
         0.04792, 0.9286]


@pytest.fixture(scope="module")
def seed_sources():
    cs = ag.compile_system(_seed_with_sources(), ag.PI, facts=True)
    return cs, np.array(GAINS)


#: (source, its index, K, penetration, T, the area's frequency): the literature's defaults
SOURCES = [("wind1", 0, KW, PEN, TW, "df1"), ("pv1", 1, 1.0, 0.2, 1.8, "df2")]


@pytest.mark.parametrize("name, j, K, pen, T, df", SOURCES)
def test_source_transfer_function_matches_python_control(seed_sources, name, j, K, pen, T, df):
    cs, x = seed_sources
    from agclab.linear import to_statespace

    assert cs.signal_names[-2:] == ("wind1", "pv1")
    G = to_statespace(cs, x, inputs=[f"{name}.w"], outputs=[name])
    w = np.logspace(-3, 2, 30)
    got = np.array([complex(G(1j * wk)) for wk in w])
    want = K * pen / (1 + 1j * w * T)
    assert np.max(np.abs(got - want) / np.abs(want)) < 2e-15
    # the closed loop reacts to the source as to a negative load of its power in its area
    # (closed form, issue 19 item 7: the source is a term of the power balance):
    # G_{w -> y}(s) = -K pen/(1 + s T) G_{PL_i -> y}(s) for every frequency and tie-line output.
    # Both sides are C (sI - A)^-1 B of the same A with another B column, so they agree to
    # the rounding of that solve (measured 8.7e-14 (wind1) and 8.4e-16 (pv1) relative to the
    # largest |want| at each frequency over [1e-3, 1e2] rad/s; bound 1e-12, a margin of 11)
    outs = ["df1", "df2", "df3", "Ptie1", "Ptie2", "Ptie3"]
    G2 = to_statespace(cs, x, inputs=[f"{name}.w"], outputs=outs)
    L = to_statespace(cs, x, inputs=[f"PL{df[-1]}"], outputs=outs)
    for wk in w:
        g, ld = np.asarray(G2(1j * wk)).ravel(), np.asarray(L(1j * wk)).ravel()
        want = -K * pen / (1 + 1j * wk * T) * ld
        assert np.max(np.abs(g - want)) <= 1e-12 * np.max(np.abs(want)), (name, wk)


@pytest.mark.parametrize("name, j, K, pen, T, df", SOURCES)
def test_recorded_power_matches_the_exact_response(seed_sources, name, j, K, pen, T, df):
    cs, x = seed_sources
    tr = ag.simulate_trajectories(cs, x[None, :], ag.paper_load(ag.LoadKind.STEP))
    wsrc = cs.system.sources[j].series.sample(50.0).deviation()
    sys = ct.tf([K * pen], [T, 1.0])
    resp = ct.forced_response(sys, T=tr.t, U=wsrc(tr.t))
    got = tr.signal(name)
    err = float(np.max(np.abs(got - resp.outputs)) / np.max(np.abs(resp.outputs)))
    assert err < 1e-10, err
    assert np.max(np.abs(got)) > 1e-3  # a fluctuation the test can see


def test_a_source_is_a_term_of_the_power_balance():
    """Primary control only: the steady state of a drop in available power is that of a load."""
    base = ag.load_builtin("two-area-nonreheat")
    drop = TableSeries((0.0, 1.0, 1.1), (0.6, 0.6, 0.4))           # -0.2 of the rating after 1.1 s
    system = base.replace(sources=(ag.model.RenewableSource("wind1", "wind", 0, {"penetration": 0.25},
                                                            series=drop),))
    cs = ag.compile_system(system, ag.NoControl, facts=False)
    tr = ag.simulate_trajectories(cs, np.zeros((1, 0)), ag.step_load([0.1, 0.0]), horizon=300.0, stride=100)
    beta = 1 / 2.4 + 1 / 120.0
    df_ss = -(0.1 + 0.25 * 0.2) / (2 * beta)
    assert tr.signal("df1")[-1] == pytest.approx(df_ss, abs=1e-14)
    assert tr.signal("df2")[-1] == pytest.approx(df_ss, abs=1e-14)
    assert tr.signal("wind1")[-1] == pytest.approx(-0.05, abs=1e-14)


# ----------------------------------------------------------------------------- penetration
def test_penetration_is_plant_data(seed_sources):
    cs, x = seed_sources
    assert cs.plant_defaults["wind1.penetration"] == PEN and cs.plant_defaults["pv1.penetration"] == 0.2
    assert "wind1.penetration" not in cs.layout.names
    load = ag.paper_load(ag.LoadKind.STEP)
    zero = ag.simulate_population(cs, x, load, plant={"wind1.penetration": 0.0, "pv1.penetration": 0.0})
    off = ag.compile_system(cs.system, ag.PI, facts=True, sources=False)
    ref = ag.simulate_population(off, x, load)
    np.testing.assert_allclose(zero.objectives, ref.objectives, rtol=1e-14)
    # the penetration's effect is linear in it (superposition: the source enters the power
    # balance as pen times a fixed input, and RK4 of a linear loop is linear in its inputs):
    # y(0.3) - y(0) = 3 (y(0.1) - y(0)) to rounding (measured <= 4.6e-14 of the effect's
    # peak on df1, df2, Ptie1 and 7.5e-16 on the source's power; bound 1e-12, margin 20),
    # and the effect is there (its peak on df1 is 0.033 Hz, a tenth of df1's)
    pens = np.array([0.0, 0.1, 0.3])
    more = ag.simulate_trajectories(cs, np.tile(x, (3, 1)), load, plant={"wind1.penetration": pens})
    for nm in ("df1", "df2", "Ptie1", "wind1"):
        y0, y1, y3 = (more.signal(nm, k) for k in range(3))
        eff = y3 - y0
        assert np.max(np.abs(eff - 3.0 * (y1 - y0))) <= 1e-12 * np.max(np.abs(eff)), nm
    assert np.max(np.abs(more.signal("df1", 2) - more.signal("df1", 0))) >= 0.02
    assert np.all(more.signal("wind1", 0) == 0.0)
    from agclab.robustness import parameter_groups

    assert parameter_groups(cs, ["penetration"]) == {"penetration": ["wind1.penetration", "pv1.penetration"]}


@pytest.fixture(scope="module")
def res_params(tmp_path_factory):
    d = tmp_path_factory.mktemp("res")
    cs = ag.compile_system(ag.load_builtin("seed-paper-res"), ag.PI, facts=True)
    x = cs.layout.vector(dict(zip(cs.layout.names, GAINS)))
    p = d / "x.json"
    p.write_text(json.dumps(cs.layout.as_dict(x)))
    return p


def test_robustness_varies_the_penetration(res_params, capsys):
    rc = main(["robustness", "--study", "seed-paper-res", "--controller", "pi", "--ipfc", "--params-file",
               str(res_params), "--vary", "penetration,wind1.T", "--changes=-50,50", "--samples", "6",
               "--no-metrics", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0
    oat = d["one_at_a_time"]
    pen = [c for c in oat if c["param"] == "penetration"]
    assert [c["change"] for c in pen] == [-0.5, 0.5]
    nominal = oat[0]["objective"]
    assert all(c["stable"] and c["objective"] != nominal for c in pen)
    assert any(c["param"] == "wind1.T" for c in oat)
    rc = main(["robustness", "--study", "seed-paper", "--controller", "pi", "--ipfc", "--vary", "penetration",
               "--samples", "0", "--no-metrics", "--json"])
    assert rc == 2 and "penetration" in capsys.readouterr().err


def test_robust_tuning_over_the_penetration(res_params, tmp_path, capsys):
    out = tmp_path / "rob"
    rc = main(["tune", "--study", "seed-paper-res", "--controller", "pi", "--ipfc", "--robust", "penetration",
               "--robust-change", "50", "--runs", "1", "--pop", "6", "--generations", "1", "--horizon", "10",
               "--workers", "1", "--out", str(out), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["problem"]["sources"] == ["wind1", "pv1"]
    plants = d["problem"]["plants"]
    assert plants[0] == {} and len(plants) == 3
    assert plants[1] == pytest.approx({"wind1.penetration": 0.05, "pv1.penetration": 0.05})
    assert plants[2] == pytest.approx({"wind1.penetration": 0.15, "pv1.penetration": 0.15})
    assert "rfb1.K" in json.loads((out / "best.json").read_text())
    rc = main(["tune", "--study", "seed-paper", "--controller", "pi", "--robust", "penetration", "--runs", "1",
               "--json"])
    assert rc == 2 and "--robust" in capsys.readouterr().err


# ----------------------------------------------------------------------------- schema
BASE = {"areas": [{"name": "north", "Pr": 2000.0}, {"name": "south", "Pr": 1000.0}],
        "lines": [{"from": "north", "to": "south"}]}


def test_toml_sources_schema(tmp_path):
    (tmp_path / "w.csv").write_text("t,a\n0,0.5\n10,0.7\n20,0.4\n")
    (tmp_path / "sys.toml").write_text("""
[[areas]]
name = "north"
[[areas]]
name = "south"
Pr = 1000.0
[[lines]]
from = "north"
to = "south"
[[sources]]
kind = "wind"
area = "north"
MW = 200
  [sources.series]
  model = "csv"
  file = "w.csv"
[[sources]]
kind = "pv"
area = "south"
penetration = 0.3
T = 2.0
[[sources]]
kind = "wind"
area = 2
name = "offshore"
  [sources.series]
  sigma = 0.2
  seed = 42
""")
    s = load_system(tmp_path / "sys.toml")
    a, b, c = s.sources
    assert (a.name, b.name, c.name) == ("wind1", "pv1", "offshore")
    assert a.component().values()["penetration"] == pytest.approx(0.1)      # 200 MW of 2000 MW
    assert a.series == series_csv(tmp_path / "w.csv") and a.series.values == (0.5, 0.7, 0.4)
    assert b.component().values() == {"penetration": 0.3, "K": 1.0, "T": 2.0}
    assert b.series == OUSeries(mean=0.7, sigma=0.05, tau=10.0, seed=2)      # the PV default, seed = number
    assert c.series == OUSeries(mean=0.6, sigma=0.2, tau=5.0, seed=42)
    cs = ag.compile_system(s, ag.I, facts=False)
    assert cs.n_load_columns == 5 and cs.signal_names[-3:] == ("wind1", "pv1", "offshore")
    assert [n for n in cs.plant_defaults if n.startswith("offshore")] == ["offshore.penetration", "offshore.K",
                                                                         "offshore.T"]


@pytest.mark.parametrize("sources, message", [
    ([{"kind": "tidal", "area": 1}], "sources[1].kind: unknown source 'tidal'; allowed: wind, pv, or a class of your "
                                     "own as path/to/file.py:ClassName or package.module:ClassName"),
    ([{"kind": "wind", "area": 1, "MW": 100, "penetration": 0.1}],
     "sources[1] (wind1).MW: give the source's size as penetration (a fraction of the area's capacity) or as MW, "
     "not both"),
    ([{"kind": "wind", "area": 1, "MW": -5}], "sources[1] (wind1).MW: must be >= 0, got -5"),
    ([{"kind": "wind", "area": 1, "T": -1.0}], "sources[1] (wind1).T: must be > 0, got -1.0"),
    ([{"kind": "wind", "area": 1, "series": {"model": "arma"}}],
     "sources[1] (wind1).series.model: unknown series model 'arma'; allowed: 'ou', 'csv'"),
    ([{"kind": "wind", "area": 1, "series": {"sigma": -0.1}}], "sources[1] (wind1).series.sigma: must be >= 0, got -0.1"),
    ([{"kind": "wind", "area": 1, "series": {"tau": 0}}], "sources[1] (wind1).series.tau: must be > 0, got 0.0"),
    ([{"kind": "wind", "area": 1, "series": {"seed": -1}}],
     "sources[1] (wind1).series.seed: expected an integer >= 0, got -1"),
    ([{"kind": "wind", "area": 1, "series": {"mean": 1.5}}],
     "sources[1] (wind1).series.mean: mean 1.5 must lie within [low, high] = [0, 1]"),
    ([{"kind": "wind", "area": 1, "series": {"file": "x.csv"}}],
     "sources[1] (wind1).series: unknown key 'file'; allowed for an ou series: high, low, mean, model, seed, sigma, "
     "step, tau"),
    ([{"kind": "wind", "area": 1, "series": {"model": "csv"}}],
     'sources[1] (wind1).series.file: a csv series needs file = "path.csv" (header, then time, value rows)'),
    ([{"kind": "wind", "area": 1, "series": {"model": "csv", "file": "/nonexistent/w.csv"}}],
     "sources[1] (wind1).series.file: /nonexistent/w.csv: cannot read the series CSV (No such file or directory)"),
    ([{"kind": "wind", "area": 1}, {"kind": "pv", "area": 1, "name": "wind1"}],
     "sources[2] (wind1).name: duplicate device name 'wind1' (FACTS devices, storage and sources share one name space)"),
    ([{"kind": "pv", "area": 2, "penetraton": 0.2, "series": {"mean": 0.5, "tua": 2.0}}],
     "2 errors:\n  sources[1] (pv1): unknown key 'penetraton'; did you mean 'penetration'? allowed for kind 'pv': K, MW, "
     "T, area, kind, name, penetration, series\n  sources[1] (pv1).series: unknown key 'tua'; did you mean 'tau'? "
     "allowed for an ou series: high, low, mean, model, seed, sigma, step, tau"),
])
def test_source_config_errors_name_the_field(sources, message):
    """Each entry named 1-based with its name, every error of the tables at once."""
    with pytest.raises(ConfigError) as e:
        system_from_dict({**BASE, "sources": sources})
    assert str(e.value) == message


def test_series_csv_errors(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("t,a\n0,0.5\n0,0.6\n")
    with pytest.raises(LoadError, match="strictly increasing"):
        series_csv(p)
    p.write_text("t,a,b\n0,0.5,1\n")
    with pytest.raises(LoadError, match="expected 2"):
        series_csv(p)
    p.write_text("t,a\n0,x\n")
    with pytest.raises(LoadError, match="not a number"):
        series_csv(p)
    assert Samples(np.array([0.0, 1.0]), np.array([1.0, 3.0]))(np.array([-1.0, 0.5, 2.0])).tolist() == [1.0, 2.0, 3.0]


# ----------------------------------------------------------------- issue 19, item 5: mutation run
def test_with_sources_keeps_a_ramping_load_and_a_one_sample_series():
    """The first mutation run of ``renewables.py`` let through a load ramp resampled with
    ``values - slopes (t - t_k)`` or ``(t + t_k)``, a two-sample series given no slopes
    (``size > 2``), and the label dropped: the resampling test had a load of steps only.
    (A one-sample series gets no slope either way: ``size >= 1`` is equivalent.)  Here the load ramps from 1 s (0 -> 0.2 pu
    over 2 s, slope 0.1 pu/s) and the scenario must equal it at every new breakpoint (to
    1e-16: 0.1 x 1.5 rounds once; the series' columns are binary-exact and compared
    exactly)."""
    from agclab.loads import LoadScenario

    load = LoadScenario(np.array([1.0, 3.0]), np.array([[0.0], [0.2]]), np.array([[0.1], [0.0]]), label="ramp")
    two = Samples(np.array([1.5, 2.5]), np.array([0.5, 0.75]))
    one = Samples(np.array([2.0]), np.array([0.3]))
    sc = with_sources(load, [two, one])
    np.testing.assert_array_equal(sc.times, [1.0, 1.5, 2.0, 2.5, 3.0])
    np.testing.assert_allclose(sc.values[:, 0], [0.0, 0.05, 0.1, 0.15, 0.2], rtol=0, atol=1e-16)
    np.testing.assert_array_equal(sc.slopes[:, 0], [0.1, 0.1, 0.1, 0.1, 0.0])
    np.testing.assert_array_equal(sc.values[:, 1], [0.5, 0.5, 0.625, 0.75, 0.75])
    np.testing.assert_array_equal(sc.slopes[:, 1], [0.0, 0.25, 0.25, 0.0, 0.0])
    np.testing.assert_array_equal(sc.values[:, 2], [0.3] * 5)
    np.testing.assert_array_equal(sc.slopes[:, 2], [0.0] * 5)
    assert sc.label == "ramp" and with_sources(load, [one], label="own").label == "own"


@pytest.mark.parametrize("kw,field,msg", [
    ({"mean": "a"}, "mean", "expected a number, got 'a'"),
    ({"low": float("nan")}, "low", "must be finite, got nan"),
    ({"sigma": -0.1}, "sigma", "must be >= 0, got -0.1"),
    ({"tau": 0.0}, "tau", "must be > 0, got 0.0"),
    ({"step": 0.0}, "step", "must be > 0, got 0.0"),
    ({"step": True}, "step", "expected a number, got True"),
])
def test_ou_refusals_name_the_field(kw, field, msg):
    """Every OU field's refusal with its ``field`` and message (before: matched loosely)."""
    with pytest.raises(ConfigError) as e:
        OUSeries(**kw)
    assert e.value.field == field and e.value.detail == msg


def test_ou_fields_are_stored_as_floats_and_sigma_zero_is_allowed():
    """Integers given are stored as floats (the checked value is what is kept); sigma = 0
    (a constant series) is allowed (``>= 0``)."""
    ou = OUSeries(mean=1, sigma=0, tau=5, step=1, low=0, high=2)
    assert all(type(getattr(ou, f)) is float for f in ("mean", "sigma", "tau", "step", "low", "high"))
    np.testing.assert_array_equal(ou.sample(3.0).values, [1.0] * 4)


def test_series_csv_label_and_line_numbers(tmp_path):
    """The table's label names the file; blank lines and rows of blank fields are skipped;
    a bad row is named by its line in the file (the header being line 1), blank lines
    counted, as an editor shows it; a file with only a header is refused in full."""
    p = tmp_path / "w.csv"
    p.write_text("t,w\n0,0.5\n\n , \n1,0.7\n")      # a blank line and a row of blank fields
    ts = series_csv(p)
    assert ts.label == "CSV w.csv" and ts.times == (0.0, 1.0) and ts.values == (0.5, 0.7)
    p.write_text("t,w\n0,0.5\n1,x\n")
    with pytest.raises(LoadError) as e:
        series_csv(p)
    assert str(e.value) == f"{p}: line 3: not a number in ['1', 'x']"
    p.write_text("t,w\n\n0,0.5\n , \n1,x\n")     # the bad row is line 5 of the file
    with pytest.raises(LoadError) as e:
        series_csv(p)
    assert str(e.value) == f"{p}: line 5: not a number in ['1', 'x']"
    p.write_text("t,w\n\n0,0.5,9\n")
    with pytest.raises(LoadError) as e:
        series_csv(p)
    assert str(e.value) == f"{p}: line 3 has 3 columns, expected 2 (time, value)"
    p.write_text("t,w\n")
    with pytest.raises(LoadError) as e:
        series_csv(p)
    assert str(e.value) == f"{p}: a series CSV needs a header row and at least one data row"


@pytest.mark.parametrize("kw,field,msg", [
    ({"times": (0, 1), "values": (1,)}, "series",
     "a series needs as many times as values (at least one), got 2 and 1"),
    ({"times": (), "values": ()}, "series", "a series needs as many times as values (at least one), got 0 and 0"),
    ({"times": (0, float("inf")), "values": (1, 2)}, "series", "series times and values must be finite"),
    ({"times": (1, 1), "values": (1, 2)}, "series", "series times must be >= 0 and strictly increasing"),
    ({"times": (-1, 1), "values": (1, 2)}, "series", "series times must be >= 0 and strictly increasing"),
])
def test_table_series_refusals(kw, field, msg):
    """Each refusal of a table series in full with its field; a negative *first* time is
    refused even when the rest increase."""
    with pytest.raises(ConfigError) as e:
        TableSeries(**kw)
    assert e.value.field == field and e.value.detail == msg


@pytest.mark.parametrize("kw,field,msg", [
    ({"seed": -1}, "seed", "expected an integer >= 0, got -1"),
    ({"seed": 1.0}, "seed", "expected an integer >= 0, got 1.0"),
    ({"seed": True}, "seed", "expected an integer >= 0, got True"),
    ({"mean": 1.5}, "mean", "mean 1.5 must lie within [low, high] = [0, 1]"),
])
def test_ou_seed_and_mean_refusals(kw, field, msg):
    with pytest.raises(ConfigError) as e:
        OUSeries(**kw)
    assert e.value.field == field and e.value.detail == msg


def test_stored_values_and_edges():
    """A table's times and values are kept as floats; the OU mean may sit on either clip
    bound; a seed of NumPy's integer type is kept as an int; a zero horizon still gives
    one step (the grid's first point >= the horizon, at least one interval)."""
    ts = TableSeries((0, 1), (1, 2))
    assert ts.times == (0.0, 1.0) and all(type(x) is float for x in ts.times + ts.values)
    assert OUSeries(mean=0.0).mean == 0.0 and OUSeries(mean=1.0).mean == 1.0
    ou = OUSeries(seed=np.int64(3))
    assert ou.seed == 3 and type(ou.seed) is int
    np.testing.assert_array_equal(OUSeries().sample(0.0).times, [0.0, 0.1])
