"""Numba code-generation settings, applied before agclab compiles its first kernel.

On x86 CPUs with AVX-512, LLVM's default tuning ("prefer-256-bit") keeps vector code
at 256 bits.  The simulator's inner loops are long runs of independent arithmetic over
a block of candidates, where 512-bit vectors measured about 1.45x faster on this
project's reference machine (benchmarks/bench_simulator.py).  Unless the user chose
CPU features themselves (``NUMBA_CPU_FEATURES``) or set ``AGCLAB_NATIVE_VECTOR_WIDTH=0``,
agclab asks numba for the host's features minus ``prefer-256-bit``.  If numba already
built its code generator before agclab was imported, the setting cannot take effect and
the kernels are simply compiled with numba's defaults.
"""

from __future__ import annotations

import os


def configure() -> None:
    if os.environ.get("NUMBA_CPU_FEATURES") or os.environ.get("AGCLAB_NATIVE_VECTOR_WIDTH", "1") == "0":
        return
    try:
        import llvmlite.binding as ll
        from numba.core import config

        if config.CPU_FEATURES is not None or config.CPU_NAME not in (None, "host"):
            return
        feats = ll.get_host_cpu_features().flatten()
    except Exception:  # pragma: no cover - exotic platforms: keep numba's defaults
        return
    if "+avx512f" not in feats.split(","):
        return
    config.CPU_NAME = ll.get_host_cpu_name()
    config.CPU_FEATURES = feats + ",-prefer-256-bit"


configure()
