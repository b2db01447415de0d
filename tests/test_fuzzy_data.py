"""Fuzzy controllers as data (issue 9): any rule table, 3/5/7 sets, triangles or trapezoids.

What is compared: :func:`agclab.kernel.flc_eval` with an :class:`agclab.components.FLC`
(the same expressions and fast-math flags as the simulator kernels) against the same
Mamdani system built from scikit-fuzzy's primitives: ``trapmf`` for every set (a triangle
is a trapezoid with a point top), min for AND and for the implication, ``fmax`` for the
aggregation and ``defuzz(..., "centroid")``.

Tolerance: scikit-fuzzy's centroid integrates the straight-line interpolant of the
sampled aggregate exactly, so with every kink of the aggregate in its universe (each
set's breakpoints, where a set meets a clip level, and the midpoints where two
complementary ramps cross) it is exact, and the two agree to rounding.  Measured: at most
9.7e-15 over the cases below; the bound 1e-12 leaves room for other platforms' rounding
and is still ~1e7 times tighter than the effect of any wrong rule or set.
"""

from __future__ import annotations

import numpy as np
import pytest
import skfuzzy as fuzz

import agclab as ag
from agclab.components import FLC, MembershipSet
from agclab.components.fuzzy import PAPER_RULES, uniform_rules
from agclab.errors import ConfigError
from agclab.kernel import flc_eval


def sk_flc(e1, e2, flc: FLC):
    """scikit-fuzzy's Mamdani FLC (min, min, max, centroid) on a kink-complete universe."""
    m1 = [fuzz.trapmf(np.array([e1]), list(m))[0] if -1.0 <= e1 <= 1.0 else 0.0 for m in flc.e1.mfs]
    m2 = [fuzz.trapmf(np.array([e2]), list(m))[0] if -1.0 <= e2 <= 1.0 else 0.0 for m in flc.e2.mfs]
    clip = np.zeros(flc.y.n)
    for i, row in enumerate(flc.rules):
        for j, k in enumerate(row):
            if k >= 0:
                clip[k] = max(clip[k], min(m1[i], m2[j]))
    if not clip.any():
        return 0.0
    pts = [np.linspace(-1.0, 1.0, 401)]
    for (a, b, c, d) in flc.y.mfs:
        pts.append([a, b, c, d, 0.5 * (c + d)])
        for lv in clip:
            pts.append([a + lv * (b - a), d - lv * (d - c)])
    u = np.unique(np.clip(np.concatenate([np.ravel(p) for p in pts]), -1.0, 1.0))
    agg = np.zeros_like(u)
    for k, m in enumerate(flc.y.mfs):
        agg = np.fmax(agg, np.fmin(clip[k], fuzz.trapmf(u, list(m))))
    return fuzz.defuzz(u, agg, "centroid")


def _random_rules(rng, n1, n2, n_out, holes=0.0):
    r = rng.integers(0, n_out, size=(n1, n2))
    r[rng.random((n1, n2)) < holes] = -1
    return tuple(map(tuple, r.tolist()))


_RNG = np.random.default_rng(99)
CASES = {
    "3-triangles": FLC.uniform(3),
    "7-triangles": FLC.uniform(7),
    "5-trapezoids": FLC.uniform(5, "trapezoidal"),
    "7-trapezoids-random-rules": FLC(MembershipSet.uniform(7, "trapezoidal", 0.3),
                                     MembershipSet.uniform(7, "trapezoidal", 0.3),
                                     MembershipSet.uniform(7, "trapezoidal", 0.3),
                                     _random_rules(_RNG, 7, 7, 7)),
    "3x5-to-7-with-missing-rules": FLC(MembershipSet.uniform(3), MembershipSet.uniform(5),
                                       MembershipSet.uniform(7), _random_rules(_RNG, 3, 5, 7, 0.3)),
    "paper-sets-mirrored-rules": FLC(MembershipSet.symmetric5(0.5), MembershipSet.symmetric5(0.5),
                                     MembershipSet.symmetric5(0.5), tuple(r[::-1] for r in PAPER_RULES)),
    "uneven-input-sets": FLC(MembershipSet(((-1, -1, -0.6), (-0.9, -0.2, 0.3), (-0.1, 0.0, 0.0, 0.4),
                                            (0.2, 0.8, 1.0), (0.7, 1.0, 1.0))),
                             MembershipSet.uniform(3, "trapezoidal", 0.6), MembershipSet.uniform(5),
                             _random_rules(_RNG, 5, 3, 5)),
}


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("saturate", [False, True])
def test_flc_matches_scikit_fuzzy(name, saturate):
    flc = CASES[name]
    rng = np.random.default_rng(len(name) + 10 * saturate)
    e = rng.uniform(-1.2, 1.2, size=(300, 2))  # some inputs outside the universe
    got = flc_eval(e[:, 0], e[:, 1], flc=flc, saturate=saturate)
    x = np.clip(e, -1.0, 1.0) if saturate else e
    want = np.array([sk_flc(a, b, flc) for a, b in x])
    assert np.max(np.abs(got - want)) <= 1e-12


def test_the_paper_flc_is_the_default():
    assert FLC.uniform(5) == FLC.paper()
    assert FLC.paper().rules == PAPER_RULES
    rng = np.random.default_rng(1)
    e = rng.uniform(-1.0, 1.0, (200, 2))
    np.testing.assert_array_equal(flc_eval(e[:, 0], e[:, 1]), flc_eval(e[:, 0], e[:, 1], flc=FLC.paper()))


def test_uniform_rules_are_the_diagonal_table():
    r = np.array(uniform_rules(3, 3, 3))
    np.testing.assert_array_equal(r, [[0, 0, 1], [0, 1, 2], [1, 2, 2]])   # N N Z / N Z P / Z P P
    assert uniform_rules(5, 5, 5) == PAPER_RULES                            # the spec's table
    r7 = np.array(uniform_rules(7, 7, 7))
    np.testing.assert_array_equal(r7, 6 - r7[::-1, ::-1])                   # odd symmetry


def test_an_output_that_is_not_a_partition_is_refused():
    s = MembershipSet.uniform(5)
    gaps = MembershipSet(((-1, -1, -0.6), (-0.5, 0.0, 0.5), (0.6, 1, 1)))
    with pytest.raises(ConfigError, match="strong fuzzy partition"):
        FLC(s, s, gaps, uniform_rules(5, 5, 3))


def test_bad_sets_and_rules_are_refused():
    s = MembershipSet.uniform(3)
    with pytest.raises(ConfigError, match="3 rows"):
        FLC(s, s, s, ((0, 1), (1, 2)))
    with pytest.raises(ConfigError, match="-1 \\(no rule\\) or 0..2"):
        FLC(s, s, s, ((0, 1, 5), (0, 1, 2), (0, 1, 2)))
    with pytest.raises(ConfigError, match="vertical rising edge"):
        MembershipSet(((-1, -1, 0), (0, 0, 1), (0, 1, 1)))
    with pytest.raises(ConfigError, match="at least 2"):
        MembershipSet(((-1, -1, 1, 1),))


def test_a_fuzzy_pid_with_three_sets_from_toml(tmp_path):
    """``[areas.controller.flc]`` in TOML: the FPID runs the configured rule base."""
    base = ag.load_builtin("seed-paper")
    text = ("name = 'fpid3sets'\n"
            + "".join("[[areas]]\nunit = 'reheat'\n[areas.controller]\nkind = 'fpid'\n"
                      "[areas.controller.flc]\nmf = 3\n" for _ in range(3))
            + "[[lines]]\nfrom = 1\nto = 2\n[[lines]]\nfrom = 2\nto = 3\n[[lines]]\nfrom = 1\nto = 3\n")
    p = tmp_path / "f3.toml"
    p.write_text(text)
    sysm = ag.load_system(p)
    cs = ag.compile_system(sysm, facts=False)
    assert cs.controllers[0].get("flc") == FLC.uniform(3)
    x = np.array([1.2, 0.6, 1.1, 0.9] * 3)
    load = ag.paper_load(ag.LoadKind.STEP)
    r3 = ag.simulate_population(cs, x, load)
    r5 = ag.simulate_population(ag.compile_system(base, ag.FPID, facts=False), x, load)
    assert r3.stable[0] and r5.stable[0]
    assert abs(r3.objectives[0, 0] - r5.objectives[0, 0]) > 1e-3 * r5.objectives[0, 0]
