"""agclab's fuzzy logic controller against scikit-fuzzy.

What is compared: :func:`agclab.kernel.flc_eval` (the exact-centroid Mamdani FLC of spec
section 2, the same code the simulator runs) against the same FLC built from
scikit-fuzzy's primitives: ``trimf`` for the five sets of each variable, min for AND and
for the implication (clipping), ``fmax`` for the aggregation and ``defuzz(...,
"centroid")`` for the defuzzification, with the spec's 25 rules, on >= 1000 random input
pairs with the uniform sets and on further pairs with non-default NS/PS peaks.

Tolerances.  scikit-fuzzy's centroid integrates the straight-line interpolant of the
sampled aggregate exactly, so it is exact when the universe contains every kink of the
aggregate.  The main test therefore samples [-1, 1] at 401 points *plus* the kinks (the
output peaks, the midpoints between neighbouring peaks, and every point where an output
set equals one of the five clip levels): agreement to 1e-12 is then rounding only.  A
second test uses a plain uniform universe of 20001 points (h = 1e-4) without the kinks:
each kink inside a sample interval costs O(h^2 * slope jump) of area, which bounds the
centroid error by ~1e-8 (measured: 4.5e-9 at worst; 5e-15 with the kinks), hence 2e-8 there.
"""

from __future__ import annotations

import numpy as np
import pytest
import skfuzzy as fuzz

import agclab as ag
from agclab.compiled import DEFAULT_RULES
from agclab.kernel import flc_eval

NB, NS, ZE, PS, PB = range(5)
#: spec section 2 (rows e1 = ACE, columns e2 = dACE), written out independently
SPEC_RULES = np.array([[NB, NB, NS, NS, ZE],
                       [NB, NS, NS, ZE, PS],
                       [NS, NS, ZE, PS, PS],
                       [NS, ZE, PS, PS, PB],
                       [ZE, PS, PS, PB, PB]])


def sets(a: float) -> list[list[float]]:
    """NB, NS, Z, PS, PB as skfuzzy trimf [left, peak, right], NS/PS peaks at -a, a."""
    return [[-1.0, -1.0, -a], [-1.0, -a, 0.0], [-a, 0.0, a], [0.0, a, 1.0], [a, 1.0, 1.0]]


def clip_levels(e1, e2, a1, a2, rules=SPEC_RULES):
    """Firing strength of each output set (min AND, max over the rules that fire it)."""
    m1 = [fuzz.trimf(np.array([e1]), abc)[0] for abc in sets(a1)]
    m2 = [fuzz.trimf(np.array([e2]), abc)[0] for abc in sets(a2)]
    clip = np.zeros(5)
    for i in range(5):
        for j in range(5):
            k = rules[i, j]
            clip[k] = max(clip[k], min(m1[i], m2[j]))
    return clip


def kinks(clip, ay):
    """A superset of the kinks of y -> max_k min(clip_k, mu_k(y))."""
    out = []
    for l, p, r in sets(ay):
        out.append(p)
        for c in clip:
            out += [l + c * (p - l), r - c * (r - p)]
    peaks = [-1.0, -ay, 0.0, ay, 1.0]
    out += [0.5 * (peaks[k] + peaks[k + 1]) for k in range(4)]
    return np.clip(out, -1.0, 1.0)


def skfuzzy_flc(e1, e2, a1=0.5, a2=0.5, ay=0.5, universe=None, rules=SPEC_RULES):
    """The FLC built from scikit-fuzzy: min implication, max aggregation, centroid."""
    clip = clip_levels(e1, e2, a1, a2, rules)
    if universe is None:  # 401 points plus the kinks: the centroid is then exact
        universe = np.unique(np.concatenate([np.linspace(-1.0, 1.0, 401), kinks(clip, ay)]))
    agg = np.zeros_like(universe)
    for k, abc in enumerate(sets(ay)):
        agg = np.fmax(agg, np.fmin(clip[k], fuzz.trimf(universe, abc)))
    return fuzz.defuzz(universe, agg, "centroid")


def agclab_flc(e1, e2, a1=0.5, a2=0.5, ay=0.5):
    return flc_eval(np.ascontiguousarray(e1, dtype=float), np.ascontiguousarray(e2, dtype=float),
                    a1, a2, ay, DEFAULT_RULES)


def test_rule_table_is_the_specs():
    np.testing.assert_array_equal(DEFAULT_RULES, SPEC_RULES)


def test_uniform_sets_1000_random_pairs():
    rng = np.random.default_rng(2023)
    e = rng.uniform(-1.0, 1.0, size=(1000, 2))
    got = agclab_flc(e[:, 0], e[:, 1])
    want = np.array([skfuzzy_flc(x1, x2) for x1, x2 in e])
    assert np.max(np.abs(got - want)) <= 1e-12


@pytest.mark.parametrize("a1,a2,ay", [(0.3, 0.7, 0.45), (0.8, 0.2, 0.6), (0.1, 0.9, 0.05)])
def test_non_default_peaks(a1, a2, ay):
    rng = np.random.default_rng(int(100 * (a1 + 3 * a2 + 7 * ay)))
    e = rng.uniform(-1.0, 1.0, size=(250, 2))
    got = agclab_flc(e[:, 0], e[:, 1], a1, a2, ay)
    want = np.array([skfuzzy_flc(x1, x2, a1, a2, ay) for x1, x2 in e])
    assert np.max(np.abs(got - want)) <= 1e-12


def test_plain_fine_universe():
    """No kinks in the universe: 20001 uniform points, agreement ~1e-8 (see module doc)."""
    rng = np.random.default_rng(7)
    u = np.linspace(-1.0, 1.0, 20001)
    e = rng.uniform(-1.0, 1.0, size=(40, 2))
    for a in ((0.5, 0.5, 0.5), (0.35, 0.65, 0.4)):
        got = agclab_flc(e[:, 0], e[:, 1], *a)
        want = np.array([skfuzzy_flc(x1, x2, *a, universe=u) for x1, x2 in e])
        assert np.max(np.abs(got - want)) <= 2e-8


def test_grid_of_special_points():
    """Peaks, feet, edges and midpoints of the input sets, where the memberships kink."""
    pts = np.array([-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0, 1e-12, -1e-12])
    E1, E2 = np.meshgrid(pts, pts, indexing="ij")
    got = agclab_flc(E1.ravel(), E2.ravel())
    want = np.array([skfuzzy_flc(x1, x2) for x1, x2 in zip(E1.ravel(), E2.ravel())])
    assert np.max(np.abs(got - want)) <= 1e-12
    # one rule at full strength: the centroid of a single output set
    assert agclab_flc([0.0], [0.0])[0] == pytest.approx(0.0, abs=1e-15)
    # PB alone (e1 = e2 = 1): triangle (0.5, 1, 1) has centroid (0.5 + 1 + 1)/3
    assert agclab_flc([1.0], [1.0])[0] == pytest.approx(2.5 / 3.0, abs=1e-14)
    assert agclab_flc([-1.0], [-1.0])[0] == pytest.approx(-2.5 / 3.0, abs=1e-14)


def test_odd_symmetry():
    """The rule table and the sets are symmetric, so FLC(-e1, -e2) = -FLC(e1, e2)."""
    rng = np.random.default_rng(3)
    e = rng.uniform(-1.0, 1.0, size=(500, 2))
    for a in ((0.5, 0.5, 0.5), (0.3, 0.8, 0.6)):
        y = agclab_flc(e[:, 0], e[:, 1], *a)
        ym = agclab_flc(-e[:, 0], -e[:, 1], *a)
        assert np.max(np.abs(y + ym)) <= 1e-13
        assert np.all(np.abs(y) <= 1.0)


def test_no_rule_fires_outside_the_universe():
    """An input outside [-1, 1] belongs to no set (trimf is 0 there): no rule, output 0."""
    e1 = np.array([1.5, -3.0, 0.2, 0.0, 1.0 + 1e-9])
    e2 = np.array([0.1, 0.0, 2.0, -1.2, 0.0])
    assert np.all(agclab_flc(e1, e2) == 0.0)
    for x1, x2 in zip(e1, e2):
        assert np.all(clip_levels(x1, x2, 0.5, 0.5) == 0.0)   # skfuzzy agrees nothing fires


def test_custom_rule_base_is_honoured():
    """A rule base other than the spec's is used, not silently ignored: compile_system takes
    it (``rules=``) and the kernel's objectives move with it."""
    custom = SPEC_RULES[:, ::-1].copy()        # consequents mirrored in e2
    sysm = ag.load_builtin("seed-paper")
    x = np.full((1, 12), 1.0)
    load = ag.paper_load(ag.LoadKind.STEP)
    base = ag.simulate_population(ag.compile_system(sysm, ag.FPID, facts=False), x, load,
                                  horizon=5.0)
    cs = ag.compile_system(sysm, ag.FPID, facts=False, rules=custom)
    assert np.array_equal(cs.rules, custom)
    res = ag.simulate_population(cs, x, load, horizon=5.0)
    assert not np.allclose(res.objectives, base.objectives, rtol=1e-9, atol=0.0), \
        "compile_system accepted a custom rule base that the kernel ignores"
