"""The generated kernel source of every golden structure is byte for byte what it was.

Compares :func:`agclab.kernel.generate_source` of each case of
:mod:`tests.golden.cases` (and two sampled-AGC structures) with the sha256 digests in
``tests/golden/sources.json``.  Why an exact digest: a refactor of the generator, the
layout or the components (issue 23) must not change the code numba compiles; identical
source is identical arithmetic (the value goldens then hold to the bit, and the kernel
cache stays valid).  A change of the generated code on purpose regenerates the file
(``python -m tests.golden.sources``) in a commit that says why; the value goldens
(``test_golden.py``, 1e-12) then check what it changed.  Costs no compile: it only
generates source (about 3 s for 46 structures).
"""

from __future__ import annotations

import json

import pytest

from tests.golden.sources import PATH, source_hashes


@pytest.fixture(scope="module")
def hashes():
    return source_hashes()


def test_every_structure_generates_the_recorded_source(hashes):
    recorded = json.loads(PATH.read_text())
    assert sorted(hashes) == sorted(recorded), "the cases changed: regenerate tests/golden/sources.json"
    moved = [n for n in recorded if hashes[n] != recorded[n]]
    assert not moved, (f"generated source changed for {len(moved)} structure(s): {moved[:6]}; if on "
                       "purpose, run `python -m tests.golden.sources` and say why in the commit")


def test_the_digest_sees_a_one_character_change(hashes, monkeypatch):
    # the guard is not vacuous: a changed literal in the emitted code changes a digest
    import agclab.kernel as cg

    real = cg.generate_source
    monkeypatch.setattr(cg, "generate_source", lambda cs, dt: real(cs, dt).replace("0.5", "0.50", 1))
    import tests.golden.sources as src

    monkeypatch.setattr(src, "generate_source", cg.generate_source)
    changed = src.source_hashes()
    assert any(changed[n] != hashes[n] for n in hashes)
