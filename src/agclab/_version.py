"""agclab's version, from the installed distribution's metadata (one place: the package's
``__version__`` and every record's ``"version"`` read it here)."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("agclab")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+unknown"
