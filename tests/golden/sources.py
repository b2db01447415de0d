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
DT = 0.01


def _structures():
    for c in CASES:
        yield c.name, c.compile()
    for k in ("pid", "fpid"):
        system = ag.load_builtin("seed-paper").replace(agc_period=2.0)
        yield f"seed-{k}-ipfc-sampled2", ag.compile_system(system, ag.controller_class(k), facts=True)


def source_hashes() -> dict[str, str]:
    """sha256 of the generated source per case name."""
    return {name: hashlib.sha256(generate_source(cs, DT).encode()).hexdigest()
            for name, cs in _structures()}


def main(argv: list[str]) -> int:
    PATH.write_text(json.dumps(source_hashes(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
