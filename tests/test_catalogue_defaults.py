"""Defaults and default tuning bounds of the catalogue's blocks, pinned from the literal
values of docs/catalogue.md (issue 19, item 7).

The expected numbers are written out here from the doc's tables and text (section cited
at each), not read back from the components' declarations and not parsed from the doc:
a change of a default in the package, or of the doc alone, fails here until the other
follows.  What is compared is what a user gets: ``compile_system``'s decision layout
(names, defaults, bounds) and its plant defaults, and the TOML-built devices' values.
Equality is exact: these are decimal literals stored as the same doubles.
"""

from __future__ import annotations

import numpy as np
import pytest

import agclab as ag
from agclab.config import system_from_dict
from agclab.renewables import OUSeries

SEED = ag.load_builtin("seed-paper")

#: docs/catalogue.md, "Controllers": the tables "parameter | unit | default | default bounds"
#: of ### FOPID, ### TID, ### PIDN, ### FPID3 (per area, in this order)
CONTROLLERS = {
    "fopid": [("KP", 0.5, 0.0, 2.0), ("KI", 0.5, 0.0, 2.0), ("KD", 0.1, 0.0, 2.0), ("lam", 1.0, 0.0, 1.0),
              ("mu", 1.0, 0.0, 1.0)],
    "tid": [("KT", 0.5, 0.0, 2.0), ("KI", 0.5, 0.0, 2.0), ("KD", 0.1, 0.0, 2.0), ("n", 3.0, 2.0, 10.0)],
    "pidn": [("KP", 0.2, 0.0, 2.0), ("KI", 0.3, 0.0, 2.0), ("KD", 0.1, 0.0, 2.0), ("N", 100.0, 1.0, 200.0)],
    "fpid3": [("K1", 1.0, 0.0, 2.0), ("K2", 1.0, 0.0, 2.0), ("KP", 1.0, 0.0, 2.0), ("KI", 1.0, 0.0, 2.0),
              ("KD", 0.1, 0.0, 2.0)],
}


def _layout(cs):
    L = cs.layout
    return {n: (float(L.default[i]), float(L.lower[i]), float(L.upper[i])) for i, n in enumerate(L.names)}


@pytest.mark.parametrize("kind", list(CONTROLLERS))
def test_controller_defaults_and_bounds_are_the_docs(kind):
    cs = ag.compile_system(SEED, ag.controller_class(kind), facts=False)
    want = {f"area{a}.{n}": (d, lo, hi) for a in (1, 2, 3) for n, d, lo, hi in CONTROLLERS[kind]}
    assert _layout(cs) == want


#: docs/catalogue.md, "Energy storage" / "The model": K default 0.3, bounds [0, 1]; T bounds
#: [0.01, 1]; T per kind from "### BESS" (0.1 s), "### SMES" (0.03 s), "### RFB" (0.1 s),
#: "### CES" (0.05 s); "### Selecting and tuning storage": Pmax default 0 (no limit), input "df"
STORAGE_T = {"bess": 0.1, "smes": 0.03, "rfb": 0.1, "ces": 0.05}


@pytest.mark.parametrize("kind", list(STORAGE_T))
def test_storage_defaults_and_bounds_are_the_docs(kind):
    system = ag.model.storage_in_every_area(SEED, kind)
    cs = ag.compile_system(system, ag.I, facts=False)
    got = {n: v for n, v in _layout(cs).items() if not n.startswith("area")}
    assert got == {n: v for i in (1, 2, 3)
                   for n, v in ((f"{kind}{i}.K", (0.3, 0.0, 1.0)), (f"{kind}{i}.T", (STORAGE_T[kind], 0.01, 1.0)))}
    s = system_from_dict({"areas": [{"name": "a"}, {"name": "b"}], "lines": [{"from": "a", "to": "b"}],
                          "storage": [{"kind": kind, "area": "a"}]})
    comp = s.storage[0].component()
    assert comp.values() == {"K": 0.3, "T": STORAGE_T[kind], "Pmax": 0.0}
    assert comp.option_values()["input"].value == "df"


def test_source_defaults_are_the_docs():
    """docs/catalogue.md, "Renewable sources": "The model" (penetration 0.1, K 1; T wind 1.5,
    PV 1.8 s, also "### Wind turbine generator", "### Photovoltaic plant") and "The driving
    series" (OU: wind mean 0.6, sigma 0.1, tau 5 s; PV mean 0.7, sigma 0.05, tau 10 s; step
    0.1 s; clip [0, 1]; seed the source's number in [[sources]])."""
    s = system_from_dict({"areas": [{"name": "a"}, {"name": "b"}], "lines": [{"from": "a", "to": "b"}],
                          "sources": [{"kind": "wind", "area": "a"}, {"kind": "pv", "area": "b"}]})
    w, p = s.sources
    assert (w.name, p.name) == ("wind1", "pv1")
    assert w.series == OUSeries(mean=0.6, sigma=0.1, tau=5.0, step=0.1, seed=1, low=0.0, high=1.0)
    assert p.series == OUSeries(mean=0.7, sigma=0.05, tau=10.0, step=0.1, seed=2, low=0.0, high=1.0)
    cs = ag.compile_system(s, ag.I, facts=False)
    got = {n: v for n, v in cs.plant_defaults.items() if n.startswith(("wind1.", "pv1."))}
    assert got == {"wind1.penetration": 0.1, "wind1.K": 1.0, "wind1.T": 1.5,
                   "pv1.penetration": 0.1, "pv1.K": 1.0, "pv1.T": 1.8}
    assert not any(n.startswith(("wind1", "pv1")) for n in cs.layout.names)    # plant data, not tuned


def test_oustaloup_default_order_is_the_docs():
    """docs/catalogue.md, "### Oustaloup's recursive approximation": default N = 5, 11 poles
    per fractional factor; "### FOPID": 24 states per area at the default order (int,
    i0..i10, dflt, d0..d10); "### TID": 13 (int, t0..t10, dflt)."""
    for kind, n in (("fopid", 24), ("tid", 13)):
        cs = ag.compile_system(SEED, ag.controller_class(kind), facts=False)
        assert sum(s.startswith("area1.") and s.count(".") == 1 for s in cs.state_names) == n, kind
