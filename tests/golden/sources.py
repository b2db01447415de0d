"""The generated kernel source of every golden case, as sha256 digests.

A refactor of the code generator or of the layout (issue 23: the kernel package, a kind
is a class) must leave the Python source that :func:`agclab.kernel.generate_source`
writes for each structure byte for byte the same: the same source is the same numba
kernel, so every golden number and every cached kernel stays (a cache folder is named by
the source's hash).  ``python -m tests.golden.sources`` rewrites ``sources.json``; a
digest that moves does so on purpose, in a commit that says why (a change of the
generated code, e.g. a faster stage form, which the value goldens then check).

Cases: every case of :mod:`tests.golden.cases` at the study time step (0.01 s), and the
seed study's PID and FPID + IPFC with a sampled AGC (T_s = 2 s), whose kernels differ.

The same command also writes ``continuous_sources.json``: the digests of the continuous
structures of :func:`continuous_structures` (the three built-in studies' I, PI, PID and FPID,
with and without their FACTS, and the seed study's PI + IPFC with a communication delay),
which tests/test_sampled_agc.py holds as ``MAIN_BEFORE``: the sampled AGC must leave every
continuous kernel as it was.  One command writes both tables, so that a deliberate change
of the generated code re-pins them together.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import agclab as ag
from agclab.kernel import generate_source

from .cases import CASES

PATH = Path(__file__).with_name("sources.json")
CONTINUOUS_PATH = Path(__file__).with_name("continuous_sources.json")
DT = 0.01


def _structures():
    for c in CASES:
        yield c.name, c.compile()
    for k in ("pid", "fpid"):
        system = ag.load_builtin("seed-paper").replace(agc_period=2.0)
        yield f"seed-{k}-ipfc-sampled2", ag.compile_system(system, ag.controller_class(k), facts=True)


def _digest(cs) -> str:
    return hashlib.sha256(generate_source(cs, DT).encode()).hexdigest()


def source_hashes() -> dict[str, str]:
    """sha256 of the generated source per case name."""
    return {name: _digest(cs) for name, cs in _structures()}


def continuous_structures(agc_period: float = 0.0):
    """``((study, kind, facts), compiled system)`` of every structure of
    ``continuous_sources.json`` (with ``agc_period``: the same structures sampled)."""
    from dataclasses import replace

    for study in ("seed-paper", "seed-paper-res", "two-area-nonreheat"):
        system = ag.load_builtin(study)
        if agc_period:
            system = system.replace(agc_period=agc_period)
        for k in ("i", "pi", "pid", "fpid"):
            for facts in ((False, True) if system.facts else (False,)):
                yield (study, k, facts), ag.compile_system(system, ag.controller_class(k), facts=facts)
    system = ag.load_builtin("seed-paper")
    system = system.replace(areas=tuple(replace(a, delay=0.05) for a in system.areas), agc_period=agc_period)
    yield ("seed-paper+delay", "pi", True), ag.compile_system(system, ag.controller_class("pi"), facts=True)


def _key(key: tuple) -> str:
    study, kind, facts = key
    return f"{study}|{kind}|{'facts' if facts else 'no-facts'}"


def continuous_hashes() -> dict[tuple, str]:
    """sha256 of the generated source per ``(study, kind, facts)`` of :func:`continuous_structures`."""
    return {key: _digest(cs) for key, cs in continuous_structures()}


def recorded_continuous_hashes() -> dict[tuple, str]:
    """``continuous_sources.json`` as written, keyed ``(study, kind, facts)``."""
    out = {}
    for k, v in json.loads(CONTINUOUS_PATH.read_text()).items():
        study, kind, facts = k.split("|")
        out[(study, kind, facts == "facts")] = v
    return out


def main(argv: list[str]) -> int:
    PATH.write_text(json.dumps(source_hashes(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {PATH}")
    cont = {_key(k): v for k, v in continuous_hashes().items()}
    CONTINUOUS_PATH.write_text(json.dumps(cont, indent=1, sort_keys=True) + "\n")
    print(f"wrote {CONTINUOUS_PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
