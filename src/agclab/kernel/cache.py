"""The cache of generated kernel modules: written by the hash of their source, imported once.

A generated module (:func:`agclab.kernel.template.generate_source`) is written to
:func:`cache_dir` under a name made of the hash of its source and imported from there, so
numba's on-disk cache (``cache=True``, next to the module) works across processes: a
structure compiled once on a machine loads in a fraction of a second afterwards.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import tempfile
from pathlib import Path

from ..errors import OutputError
from .template import generate_source

__all__ = ["cache_dir", "import_source", "get_kernels"]

_CACHE: dict[str, object] = {}


def cache_dir() -> Path:
    """Folder for generated kernel modules (``$AGCLAB_CACHE`` or ``~/.cache/agclab``)."""
    root = os.environ.get("AGCLAB_CACHE")
    if root:
        p = Path(root)
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        p = Path(base) / "agclab"
    p = p / "kernels"
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError:
        p = Path(tempfile.gettempdir()) / "agclab-kernels"
        p.mkdir(parents=True, exist_ok=True)
    return p


def import_source(src: str):
    """Write ``src`` to the cache folder (named by its hash) and import it once."""
    key = hashlib.sha256(src.encode()).hexdigest()[:20]
    mod = _CACHE.get(key)
    if mod is not None:
        return mod
    path = cache_dir() / f"agk_{key}.py"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        try:
            tmp.write_text(src)
            os.replace(tmp, path)  # atomic: concurrent processes never see a torn module
        except OSError as e:  # a full disk: one line, not a traceback
            tmp.unlink(missing_ok=True)
            raise OutputError(f"{path.parent}: cannot write the kernel cache ({e.strerror}); free some "
                              "space or set XDG_CACHE_HOME to a writable folder") from None
    name = f"agclab_generated_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    _CACHE[key] = mod
    return mod


def get_kernels(cs, dt: float):
    """The generated kernel module of ``cs`` at step ``dt`` (built, cached and imported once).

    The module has ``sim``, ``sim_o0`` ... ``sim_o4``, ``sim_rec`` and ``sim_rec_sparse``
    (see :func:`generate_source`); numba compiles
    each on its first call and caches the machine code next to the module, so later
    processes load it.
    """
    key = float(dt)
    mod = cs._kernels.get(key)
    if mod is None:  # generating the source costs ~1 ms: once per system and step
        mod = cs._kernels[key] = import_source(generate_source(cs, dt))
    return mod
