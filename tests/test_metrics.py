"""agclab.metrics against hand-worked signals.

What is compared: settling time, undershoot and overshoot (spec section 6) of signals
whose answers are worked out by hand in each test (steps, ramps, exponentials, sign
changes between samples, absolute and relative bands, diverged signals), plus a property
test against a brute-force reference (the last time a densely resampled linear
interpolant of the signal is outside the band).

Tolerances: the settling time is defined on the straight-line interpolant of the samples,
so for piecewise-linear signals the hand-worked value is exact and is compared to 1e-12.
For exp(-t) sampled at h = 0.01 the interpolant's crossing differs from the true crossing
by at most h^2/8 * |y''|/|y'| = 1.25e-5 s, hence 2e-5.  The brute-force property test
resamples the interpolant on a grid 200 times finer than the samples, so it agrees to
one fine-grid spacing.  Undershoot/overshoot are the samples' min/max: exact.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings as hsettings, strategies as st
from hypothesis.extra import numpy as hnp

import agclab as ag
from agclab.errors import AgclabError, OptionError, ParameterError
from agclab.metrics import (
    BandKind,
    SettlingBand,
    SignalMetrics,
    default_signals,
    metrics_array,
    signal_metrics,
    trajectory_metrics,
)


def test_default_band_is_two_percent_relative():
    b = SettlingBand()
    assert b.kind is BandKind.RELATIVE and b.value == 0.02
    assert SettlingBand.relative(0.05) == SettlingBand(BandKind.RELATIVE, 0.05)
    assert SettlingBand.absolute(5e-4) == SettlingBand(BandKind.ABSOLUTE, 5e-4)


def test_step_down_between_samples():
    # y = 1 for t < 3, then 0: y_final = 0, band = 0.02 * 1; the last sample outside is
    # t = 2 (d = 1), the interpolant reaches 0.02 at 2 + (1 - 0.02)/(1 - 0) = 2.98.
    t = np.arange(11.0)
    m = signal_metrics(t, np.where(t < 3, 1.0, 0.0))
    assert m.settling_time == pytest.approx(2.98, abs=1e-12)
    assert (m.undershoot, m.overshoot) == (0.0, 1.0)


def test_linear_ramp_to_zero_relative_and_absolute():
    # y = 1 - t on [0, 1], then 0; y_final = 0, max|y| = 1.  The interpolant is the signal.
    t = np.linspace(0.0, 3.0, 31)
    y = np.clip(1.0 - t, 0.0, None)
    assert signal_metrics(t, y).settling_time == pytest.approx(0.98, abs=1e-12)
    assert signal_metrics(t, y, SettlingBand.relative(0.05)).settling_time == pytest.approx(0.95, abs=1e-12)
    assert signal_metrics(t, y, SettlingBand.absolute(5e-4)).settling_time == pytest.approx(0.9995, abs=1e-12)


def test_y_final_is_the_last_sample_not_zero():
    # A ramp still moving at T: y = t on [0, 10]; y_final = 10, band = 0.2;
    # |t - 10| > 0.2 until t = 9.8.
    # That is lsiminfo's number (hold = 0); by default a settling time needs the signal to
    # stay in its band for the last 10 % of the span (t_s <= 9), so the ramp is not settled.
    t = np.linspace(0.0, 10.0, 101)
    m = signal_metrics(t, t.copy(), SettlingBand(hold=0.0))
    assert m.settling_time == pytest.approx(9.8, abs=1e-12)
    assert (m.undershoot, m.overshoot) == (0.0, 10.0)
    m = signal_metrics(t, t.copy())
    assert math.isnan(m.settling_time) and not m.settled and m.defined and m.overshoot == 10.0


def test_sign_change_between_samples():
    # samples 0, 1, -0.01, 0 at t = 0..3: last outside is t = 1 (d = +1); the interpolant
    # crosses +0.02 going down to -0.01: t = 1 + (1 - 0.02)/(1 + 0.01).
    t = np.arange(4.0)
    m = signal_metrics(t, np.array([0.0, 1.0, -0.01, 0.0]))
    assert m.settling_time == pytest.approx(1.0 + 0.98 / 1.01, abs=1e-12)
    assert (m.undershoot, m.overshoot) == (-0.01, 1.0)


def test_negative_excursion_uses_lower_edge():
    # samples 0, -1, 0, 0: the last outside sample is below the band, so the crossing is
    # at d = -0.02: t = 1 + (-1 + 0.02)/(-1 - 0) = 1.98.
    t = np.arange(4.0)
    m = signal_metrics(t, np.array([0.0, -1.0, 0.0, 0.0]))
    assert m.settling_time == pytest.approx(1.98, abs=1e-12)
    assert (m.undershoot, m.overshoot) == (-1.0, 0.0)


def test_exponential_decay():
    # y = exp(-t), t in [0, 10]: y_final = e^-10, max|y| = 1, so the band is left for the
    # last time where exp(-t) - e^-10 = 0.02, t = -ln(0.02 + e^-10).
    t = np.linspace(0.0, 10.0, 1001)
    m = signal_metrics(t, np.exp(-t))
    assert m.settling_time == pytest.approx(-math.log(0.02 + math.exp(-10.0)), abs=2e-5)
    assert m.overshoot == 1.0 and m.undershoot == pytest.approx(math.exp(-10.0), rel=1e-14)


def test_signed_frequency_like_response():
    # df-like: y = -0.2 (1 - exp(-t/2)) + 0.05 exp(-t) sin(3t), negative most of the time;
    # undershoot and overshoot are the signed min and max of the samples.
    t = np.linspace(0.0, 20.0, 2001)
    y = -0.2 * (1.0 - np.exp(-t / 2.0)) + 0.05 * np.exp(-t) * np.sin(3.0 * t)
    m = signal_metrics(t, y)
    assert m.undershoot == y.min() and m.overshoot == y.max()
    assert m.overshoot > 0.0 > m.undershoot
    # after the settling time the samples are within the band of y(T)
    hw = 0.02 * np.abs(y).max()
    assert np.all(np.abs(y[t > m.settling_time + 1e-12] - y[-1]) <= hw)
    assert np.abs(y[t < m.settling_time][-1] - y[-1]) > hw


def test_never_leaves_band_settles_at_first_sample():
    t = np.linspace(2.0, 5.0, 7)
    assert signal_metrics(t, np.full(7, 5.0)).settling_time == 2.0
    assert signal_metrics(t, np.zeros(7)).settling_time == 2.0          # relative band 0
    assert signal_metrics(t, np.zeros(7), SettlingBand.absolute(1e-3)).settling_time == 2.0
    assert signal_metrics(np.array([0.0]), np.array([3.0])) == SignalMetrics(0.0, 3.0, 3.0)


def test_sample_exactly_on_the_edge_counts_as_settled():
    # y_final = 0, max|y| = 1, band = 0.5 (relative 50 %): the sample 0.5 at t = 2 is on
    # the edge, not outside; the last outside sample is t = 1 (y = 1), crossing 0.5 at 2.
    t = np.arange(5.0)
    m = signal_metrics(t, np.array([0.0, 1.0, 0.5, 0.25, 0.0]), SettlingBand.relative(0.5))
    assert m.settling_time == pytest.approx(2.0, abs=1e-12)


def test_nonuniform_time_axis():
    # samples 1 at t = 0, 0.5 and 0 at t = 4: crossing 0.02 at 0.5 + 0.98 * 3.5
    t = np.array([0.0, 0.5, 4.0, 5.0])
    m = signal_metrics(t, np.array([1.0, 1.0, 0.0, 0.0]))
    assert m.settling_time == pytest.approx(0.5 + 0.98 * 3.5, abs=1e-12)


def test_diverged_signal_has_undefined_metrics_and_strict_json():
    t = np.arange(5.0)
    for bad in (np.nan, np.inf, -np.inf):
        m = signal_metrics(t, np.array([0.0, 1.0, 2.0, bad, bad]))
        assert not m.defined
        assert all(math.isnan(v) for v in (m.settling_time, m.undershoot, m.overshoot))
        d = m.as_dict()
        assert d == {"settling_time": None, "undershoot": None, "overshoot": None}
        json.dumps(d, allow_nan=False)
    good = signal_metrics(t, np.array([0.0, 1.0, 0.0, 0.0, 0.0]))
    assert good.defined
    assert json.loads(json.dumps(good.as_dict(), allow_nan=False)) == {
        "settling_time": pytest.approx(1.98), "undershoot": 0.0, "overshoot": 1.0}


def test_metrics_array_is_columnwise_and_isolates_nan_columns():
    rng = np.random.default_rng(1)
    t = np.linspace(0.0, 5.0, 51)
    Y = rng.normal(size=(51, 6)) * np.exp(-t)[:, None]
    Y[10:, 3] = np.nan
    ts, un, ov = metrics_array(t, Y, SettlingBand.relative(0.05))
    for j in range(6):
        m = signal_metrics(t, Y[:, j], SettlingBand.relative(0.05))
        if j == 3:
            assert np.isnan(ts[j]) and np.isnan(un[j]) and np.isnan(ov[j]) and not m.defined
        else:
            assert (ts[j], un[j], ov[j]) == (m.settling_time, m.undershoot, m.overshoot)


_REL = r"a relative settling band must be a fraction in \(0, 1\) of max\|y\|, got "
_ABS = "an absolute settling band must be a positive finite number, got "


@pytest.mark.parametrize("kind,value,message", [
    (BandKind.RELATIVE, 0.0, _REL + "0.0"), (BandKind.RELATIVE, 1.0, _REL + "1.0"),
    (BandKind.RELATIVE, -0.02, _REL + "-0.02"), (BandKind.RELATIVE, float("nan"), _REL + "nan"),
    (BandKind.ABSOLUTE, 0.0, _ABS + "0.0"), (BandKind.ABSOLUTE, -1e-3, _ABS + "-0.001"),
    (BandKind.ABSOLUTE, float("inf"), _ABS + "inf"),
    (BandKind.ABSOLUTE, "0.1", "settling band value must be a number, got '0.1'"),
    (BandKind.ABSOLUTE, True, "settling band value must be a number, got True"),
    ("relative", 0.02, "settling band kind must be a BandKind, got 'relative'"),
])
def test_bad_bands_raise_option_error(kind, value, message):
    with pytest.raises(OptionError, match="^" + message + "$"):
        SettlingBand(kind, value)


def test_band_value_is_stored_as_a_python_float():
    """A numpy or integer value is stored as a float (JSON-serialisable, typed field)."""
    for b in (SettlingBand.absolute(np.float32(0.5)), SettlingBand.absolute(1),
              SettlingBand(BandKind.RELATIVE, np.float64(0.05))):
        assert type(b.value) is float
    json.dumps({"band": SettlingBand.absolute(np.float32(0.5)).value})
    assert SettlingBand.relative().value == 0.02 and SettlingBand.relative().kind is BandKind.RELATIVE


def test_band_parse():
    assert SettlingBand.parse("2%") == SettlingBand.relative(0.02)
    assert SettlingBand.parse(" 5 %") == SettlingBand.relative(0.05)
    assert SettlingBand.parse("rel:0.05") == SettlingBand.relative(0.05)
    assert SettlingBand.parse("0.0005") == SettlingBand.absolute(0.0005)
    assert SettlingBand.parse("abs:1e-3") == SettlingBand.absolute(1e-3)
    assert SettlingBand.parse("REL:5e-2") == SettlingBand.relative(0.05)
    assert SettlingBand.parse("abs:5e-4") == SettlingBand.absolute(5e-4)
    assert SettlingBand.parse("50%") == SettlingBand.relative(0.5)
    for bad in ("two percent", "abs:", "rel:x"):
        with pytest.raises(OptionError, match=f"^unknown settling band '{bad}'; allowed: a percentage of "
                                              r"max\|y\| such as '2%' or '5%', or an absolute "
                                              r"half-width such as '0.0005'$"):
            SettlingBand.parse(bad)
    for bad in ("150%", "0", "-1"):   # parsed, then refused by the range check
        with pytest.raises(OptionError, match="settling band must be"):
            SettlingBand.parse(bad)
    assert SettlingBand().describe() == "2 % of max|y|"
    assert SettlingBand.absolute(5e-4).describe() == "+-0.0005"


@pytest.mark.parametrize("t,y,message", [
    (np.arange(3.0), np.zeros(4), "time axis has 3 samples but the signal has 4"),
    (np.array([0.0, 1.0, 1.0]), np.zeros(3), "the time axis must be strictly increasing"),
    (np.array([1.0, 0.0]), np.zeros(2), "the time axis must be strictly increasing"),   # 2 samples
    (np.array([0.0, np.nan, 2.0]), np.zeros(3), "the time axis must be finite"),
    (np.zeros(0), np.zeros(0), "a signal needs at least one sample"),
    (np.arange(3.0), np.zeros((3, 2)), r"signal_metrics takes one signal \(N,\), got shape \(3, 2\)"),
])
def test_bad_inputs_raise_parameter_error(t, y, message):
    with pytest.raises(ParameterError, match="^" + message + "$"):
        signal_metrics(t, y)


def test_metrics_array_errors_and_input_shapes():
    t = np.arange(4.0)
    with pytest.raises(ParameterError, match=r"^signals must have shape \(N,\) or \(N, K\), got \(4, 1, 1\)$"):
        metrics_array(t, np.zeros((4, 1, 1)))
    with pytest.raises(OptionError, match="^band must be a SettlingBand, got 0.02$"):
        metrics_array(t, np.zeros(4), 0.02)
    # a time axis given as a column, and integer samples, give the same numbers
    y = np.array([3, 1, 0, 0])
    want = metrics_array(t, y.astype(float))
    for got in (metrics_array(t[:, None], y), metrics_array(list(t), list(y))):
        for a, b in zip(got, want):
            np.testing.assert_array_equal(a, b)
    assert want[0][0] == pytest.approx(1.0 + (1.0 - 0.06) / 1.0, abs=1e-12)
    with pytest.raises(ParameterError, match="^the time axis must be strictly increasing$"):
        metrics_array(np.array([[0.0], [2.0], [1.0], [3.0]]), y)    # checked as a column too


def _brute_settling(t, y, hw, refine=200):
    """Last time the linear interpolant of (t, y) is outside the band, on a fine grid."""
    tf = np.concatenate([np.linspace(t[i], t[i + 1], refine, endpoint=False) for i in range(t.size - 1)]
                        + [t[-1:]])
    d = np.interp(tf, t, y) - y[-1]
    out = np.nonzero(np.abs(d) > hw)[0]
    return t[0] if out.size == 0 else tf[out[-1]]


@hsettings(max_examples=150, deadline=None)
@given(y=hnp.arrays(np.float64, st.integers(2, 25),
                    elements=st.floats(-10, 10, allow_nan=False, allow_infinity=False,
                                      allow_subnormal=False)),
       frac=st.sampled_from([0.02, 0.05, 0.3]))
def test_property_against_brute_force_interpolant(y, frac):
    t = np.arange(y.size) * 0.1
    m = signal_metrics(t, y, SettlingBand.relative(frac))
    hw = frac * np.abs(y).max()
    ref = _brute_settling(t, y, hw)
    # settled only when inside the band for the last 10 % of the span (the hold rule)
    limit = t[-1] - 0.1 * (t[-1] - t[0])
    if math.isnan(m.settling_time):
        assert ref > limit - 0.1 / 200 - 1e-12
        return
    assert m.settling_time <= limit + 1e-12
    # the brute force finds the last fine-grid point outside: at most one fine spacing
    # before the exact crossing
    assert ref - 1e-12 <= m.settling_time <= ref + 0.1 / 200 + 1e-12 or (
        ref == t[0] and m.settling_time == t[0])
    assert m.undershoot == y.min() and m.overshoot == y.max()


# --------------------------------------------------------------------- on a simulation
@pytest.fixture(scope="module")
def paper_fpid_traj():
    rep = ag.builtin.paper_reported()["gains"]
    x = [v for a in ("area1", "area2", "area3") for v in rep["table6_fpid"][a]]
    x += [v for a in ("area1", "area2", "area3") for v in rep["table7_ipfc_with_fpid"][a]]
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.FPID, facts=True)
    return ag.simulate_trajectories(cs, np.array([x]), ag.paper_load(ag.LoadKind.STEP), horizon=20.0)


def test_trajectory_metrics_defaults_and_values(paper_fpid_traj):
    tr = paper_fpid_traj
    assert default_signals(tr.signal_names) == ["df1", "df2", "df3", "ace1", "ace2", "ace3",
                                                 "P12", "P23", "P13"]
    ms = trajectory_metrics(tr)
    assert list(ms) == default_signals(tr.signal_names)
    for name, m in ms.items():
        assert m == signal_metrics(tr.t, tr.signal(name, 0))
        assert m.defined and tr.t[0] <= m.settling_time <= tr.t[-1]
    sel = trajectory_metrics(tr, signals=["Ptie1", "u2"], band=SettlingBand.absolute(5e-4))
    assert list(sel) == ["Ptie1", "u2"]
    assert sel["u2"] == signal_metrics(tr.t, tr.signal("u2", 0), SettlingBand.absolute(5e-4))
    with pytest.raises(ParameterError, match="^unknown signal 'nope'; have " + ", ".join(tr.signal_names) + "$"):
        trajectory_metrics(tr, signals=["nope"])
    for bad in (1, -2, 0.0):
        with pytest.raises(ParameterError, match=f"^candidate {bad!r} out of range: the result has 1 candidate"):
            trajectory_metrics(tr, candidate=bad)
    assert trajectory_metrics(tr, candidate=-1) == ms          # negative indices count from the end
    assert trajectory_metrics(tr, signals=[]) == {}
    assert issubclass(ParameterError, AgclabError)


def test_trajectory_metrics_of_a_diverged_candidate():
    # The paper's I gains (Table 8) without IPFC make this plant unstable (spec section 8);
    # the growth is slow, so a state passes the divergence bound 1e4 only after ~50 s.
    cs = ag.compile_system(ag.load_builtin("seed-paper"), ag.I, facts=False)
    rep = ag.builtin.paper_reported()["gains"]["table8_i"]
    x = np.array([[rep["area1"][0], rep["area2"][0], rep["area3"][0]]])
    tr = ag.simulate_trajectories(cs, x, ag.paper_load(ag.LoadKind.STEP), horizon=200.0)
    assert not tr.stable[0]
    ms = trajectory_metrics(tr)
    assert all(not m.defined for m in ms.values())
    json.dumps({k: m.as_dict() for k, m in ms.items()}, allow_nan=False)
