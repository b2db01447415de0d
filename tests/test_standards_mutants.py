"""What the first mutation run of ``agclab.standards`` let through (issue 19, item 5).

``python tools/mutation.py standards`` against ``tests/test_standards.py`` alone left 111
of 599 mutants alive (81.5 %): the refusals' messages were matched by a word or two, so
a field, unit or example replaced in a message went unseen; RoCoF's window arithmetic
(the span check, the last window start, the window end) was only met by series where
every variant gives the same slope; equal limits and boundaries (an ACE exactly on
BAAL, B_s equal to B_i, zero periods, ``max_consecutive_minutes = 0``) were untested;
and the result records' echo fields (``l10_mw``, ``epsilon1_hz``, ``baal_low_mw``) were
not read.  Each test below says which of these it pins.  Every expectation is written
out here (a message in full, a number by hand); the numbers are exact in binary or
compared to 1e-12 relative where a division rounds.
"""

from __future__ import annotations

import numpy as np
import pytest

from agclab.errors import ParameterError
from agclab.standards import (Interconnection, baal, baal_limits, bias_mw_per_01hz, clock_averages,
                              clock_minute_averages, cps1_details, cps2_details, l10, nadir, rocof)

T120 = np.arange(0.0, 120.5, 1.0)          # two complete clock minutes, 1 s samples
Z120 = np.zeros_like(T120)


def _msg(f):
    with pytest.raises(ParameterError) as e:
        f()
    return str(e.value)


# ------------------------------------------------------------------------- messages in full
MESSAGES = [
    (lambda: bias_mw_per_01hz(0.425, 0.0), "pr_mw = 0 MW: need a positive value (e.g. 2000)"),
    (lambda: bias_mw_per_01hz(0.425, "x"), "pr_mw = 'x': need a real number"),
    (lambda: bias_mw_per_01hz(0.425, float("inf")), "pr_mw = inf: need a finite number"),
    (lambda: clock_averages(T120, Z120, 0.0), "period_s = 0 s: need a positive value (e.g. 60)"),
    (lambda: clock_averages(T120, Z120[:-1]), "x: shape (120,) does not match t's (121,); "
                                              "pass one sample of x per time in t"),
    (lambda: clock_averages(T120, np.full_like(T120, np.nan)),
     "x: has non-finite samples (a diverged run?); the standards need finite series"),
    (lambda: clock_averages(np.zeros((2, 2)), np.zeros((2, 2))),
     "t: need a 1-D time vector (s) of at least 2 samples, got shape (2, 2)"),
    (lambda: clock_averages([0.0], [0.0]), "t: need a 1-D time vector (s) of at least 2 samples, got shape (1,)"),
    (lambda: clock_averages([0.0, np.inf], [0.0, 0.0]), "t: has non-finite times; pass finite times in s"),
    (lambda: clock_averages([0.0, 1.0, 1.0], [0.0, 0.0, 0.0]), "t: times must be strictly increasing (s)"),
    (lambda: clock_averages([-0.5, 1.0, 2.0], [0.0, 0.0, 0.0]),
     "t[0] = -0.5 s: clock periods start at t = 0; pass times >= 0"),
    (lambda: l10(0.0073, -50.0, 0.0), "B_s = 0 MW/0.1 Hz: a frequency bias is negative in MW/0.1 Hz "
                                      "(B = -0.1 * beta * Pr, see bias_mw_per_01hz)"),
    (lambda: l10(0.0073, -50.0, 0.5), "B_s = 0.5 MW/0.1 Hz: a frequency bias is negative in MW/0.1 Hz "
                                      "(B = -0.1 * beta * Pr, see bias_mw_per_01hz); pass -0.5"),
    (lambda: l10(0.0073, -50.0, "y"), "B_s = 'y': need a real number"),
    (lambda: cps2_details(T120, Z120[:-1], 27.86), "ace_mw: shape (120,) does not match t's (121,); "
                                                   "pass one sample of ace_mw per time in t"),
    (lambda: cps1_details(T120, Z120, Z120[:-1], -85.0, 0.018),
     "df_hz: shape (120,) does not match t's (121,); pass one sample of df_hz per time in t"),
    (lambda: cps1_details(T120, Z120, Z120, 85.0, 0.018),
     "B_i = 85 MW/0.1 Hz: a frequency bias is negative in MW/0.1 Hz (B = -0.1 * beta * Pr, "
     "see bias_mw_per_01hz); pass -85"),
    (lambda: baal(T120, Z120, Z120, 85.0, 0.018),
     "B_i = 85 MW/0.1 Hz: a frequency bias is negative in MW/0.1 Hz (B = -0.1 * beta * Pr, "
     "see bias_mw_per_01hz); pass -85"),
    (lambda: baal_limits([0.01], 85.0, 0.018),
     "B_i = 85 MW/0.1 Hz: a frequency bias is negative in MW/0.1 Hz (B = -0.1 * beta * Pr, "
     "see bias_mw_per_01hz); pass -85"),
    (lambda: baal_limits([0.01, np.nan], -85.0, 0.018),
     "df_hz: has non-finite samples; the standards need finite series"),
    (lambda: baal(T120, Z120, Z120, -85.0, 0.018, max_consecutive_minutes=-1),
     "max_consecutive_minutes = -1: need an integer >= 0 (BAL-001-2: 30)"),
    (lambda: baal(T120, Z120, Z120, -85.0, 0.018, max_consecutive_minutes=2.0),
     "max_consecutive_minutes = 2.0: need an integer >= 0 (BAL-001-2: 30)"),
    (lambda: rocof(T120, Z120, 0.0), "window = 0 s: need a positive value (e.g. 0.5)"),
    (lambda: rocof(T120, Z120[:-1]), "df: shape (120,) does not match t's (121,); "
                                     "pass one sample of df per time in t"),
    (lambda: nadir(T120, Z120[:-1]), "df: shape (120,) does not match t's (121,); "
                                     "pass one sample of df per time in t"),
    # the span is 10.29 - 10 = 0.29 s (t[-1] + t[0] would be 20.29 and let it through)
    (lambda: rocof(10.0 + np.arange(30) * 0.01, np.zeros(30)),
     "window = 0.5 s is longer than the series (0.29 s); pass a shorter window or a longer series"),
]


@pytest.mark.parametrize("i", range(len(MESSAGES)))
def test_refusals_say_what_and_how_in_full(i):
    f, want = MESSAGES[i]
    assert _msg(f) == want


# ------------------------------------------------------------------------- the time vector
def test_two_samples_are_a_series_and_time_may_start_after_zero():
    """At least 2 samples (``size < 2``: 2 is accepted); only t[0] must be >= 0."""
    assert nadir([0.0, 1.0], [0.0, -0.2]) == (-0.2, 1.0)
    assert nadir([0.5, 1.0, 2.0], [0.3, -0.1, 0.2]) == (0.3, 0.5)
    assert clock_minute_averages(np.array([0, 30, 60]), np.array([1, 3, 5])).tolist() == [2.0]


def test_no_complete_period_and_the_default_period():
    """A series that ends before the first boundary has no period (``m <= 0``); the
    minute averages use 60 s (a 30 s period would give four here)."""
    assert clock_averages([0.0, 30.0], [1.0, 2.0]).size == 0
    assert clock_minute_averages([0.0, 30.0], [1.0, 2.0]).size == 0
    t = np.arange(0.0, 120.5, 30.0)
    np.testing.assert_array_equal(clock_minute_averages(t, t), [15.0, 75.0])


def test_the_last_period_with_its_own_samples_only():
    """Period 1 holds the samples at 60 and 90 s (the one at 120 s opens period 2, which
    is incomplete and dropped); period 0's average is 0 from its own two samples."""
    t = np.array([0.0, 30.0, 60.0, 90.0, 120.0])
    np.testing.assert_array_equal(clock_averages(t, [0.0, 0.0, 2.0, 4.0, 100.0], 60.0), [0.0, 3.0])


# ------------------------------------------------------------------------- RoCoF's windows
def test_a_window_as_long_as_the_series_is_accepted():
    """Span = W exactly (and W (1 - 5e-10): within the boundary tolerance): one window."""
    t = np.arange(51) * 0.01                         # 0 .. 0.5 s, t[50] = 0.5 exactly
    df = -0.2 * t
    assert rocof(t, df, 0.5) == pytest.approx(0.2, rel=1e-12)
    assert rocof(t, df, 0.5 * (1.0 + 5e-10)) == pytest.approx(0.2, rel=1e-9)


def test_a_span_exactly_at_the_tolerance_is_accepted():
    """The check refuses a span *below* W (1 - 1e-9); at exactly that span (t = [0, W (1 -
    1e-9)], the same product the check computes) it passes and the one window, cut at
    t[-1], gives |1 - 0| / W."""
    for w in (0.5, 0.3, 1.1):
        t = np.array([0.0, w * (1.0 - 1e-9)])
        assert rocof(t, [0.0, 1.0], w) == pytest.approx(1.0 / w, rel=1e-12)


def test_windows_end_at_the_window_not_at_the_series_end():
    """A sine whose period is the window: every full window's difference is 0, so RoCoF
    is 0 (to rounding); windows cut at the series' end (starts later than t_end - W) or
    reaching before t[0] would see up to the amplitude, 1/W = 2 Hz/s."""
    t = np.arange(301) * 0.01                        # 3 s
    df = np.sin(2.0 * np.pi * t / 0.5)
    assert rocof(t, df, 0.5) < 1e-12


def test_the_last_window_start_needs_the_boundary_tolerance():
    """t = k 0.1 s to 1 s and W = 0.8: t_end - W = 0.19999999999999996 lies below
    t[2] = 0.2, and the window from 0.2 s to 1 s is the only one that sees the jump at
    the last sample: 1/0.8 = 1.25 Hz/s.  (Without the tolerance, or ending at t[-2], the
    result is 0.)"""
    t = np.arange(11) * 0.1
    df = np.zeros(11)
    df[-1] = 1.0
    assert 1.0 - 0.8 < t[2]
    assert rocof(t, df, 0.8) == pytest.approx(1.25, rel=1e-12)


# ------------------------------------------------------------------------- equal limits
def test_equal_biases_are_allowed_in_l10():
    """B_s = B_i (a single-area interconnection): L10 = 1.65 e10 10 |B|."""
    assert l10(0.0073, -50.0, -50.0) == pytest.approx(1.65 * 0.0073 * 500.0, rel=1e-12)


def test_ace_exactly_on_baal_is_not_beyond():
    """BAAL_low = -10 B_i 9 e1^2 / df; an ACE minute equal to it (or to BAAL_high) is
    within the limit ("strictly below/above").  B_i = -10, e1 = 0.5: 9 e1^2 = 2.25,
    -10 B_i = 100, so at df = -0.5 Hz BAAL_low = -450 MW and at +0.5 Hz BAAL_high = 450:
    binary-exact numbers, compared exactly."""
    lo, hi = baal_limits([-0.5, 0.5], -10.0, 0.5)
    assert lo[0] == -450.0 and hi[1] == 450.0
    t = np.arange(0.0, 120.5, 1.0)
    df = np.where(t < 60.0, -0.5, 0.5)
    ace = np.where(t < 60.0, -450.0, 450.0)
    r = baal(t, ace, df, -10.0, 0.5)
    assert r.minutes_beyond == 0 and r.longest_run_minutes == 0 and r.compliant
    np.testing.assert_array_equal(r.baal_low_mw, [-450.0, -np.inf])
    np.testing.assert_array_equal(r.baal_high_mw, [np.inf, 450.0])
    beyond = baal(t, ace * 1.5, df, -10.0, 0.5, max_consecutive_minutes=0)
    assert beyond.minutes_beyond == 2 and beyond.longest_run_minutes == 2 and not beyond.compliant
    assert baal(t, ace, df, -10.0, 0.5, max_consecutive_minutes=0).compliant    # 0 minutes allowed, 0 run


def test_result_records_echo_their_inputs():
    t = np.arange(0.0, 600.5, 1.0)
    r2 = cps2_details(t, np.zeros_like(t), 27.86)
    assert r2.l10_mw == 27.86 and r2.periods == 1 and r2.cps2_percent == 100.0
    r1 = cps1_details(T120, Z120, Z120, -85.0, Interconnection.WESTERN)
    assert r1.epsilon1_hz == 0.0228
