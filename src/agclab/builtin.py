"""Built-in studies shipped with agclab (package data, loaded with the TOML schema)."""

from __future__ import annotations

from importlib import resources

from .config import system_from_dict
from .errors import OptionError
from .model import System

__all__ = ["BUILTIN_STUDIES", "load_builtin", "paper_reported"]

#: Names of the built-in studies and their TOML files in ``agclab/data``.
BUILTIN_STUDIES = {"seed-paper": "seed-paper.toml"}


def load_builtin(name: str = "seed-paper") -> System:
    """Load a built-in system by name (``seed-paper``: spec sections 1-4)."""
    import tomllib

    if name not in BUILTIN_STUDIES:
        raise OptionError(f"unknown study {name!r}; built-in: {', '.join(BUILTIN_STUDIES)}")
    text = resources.files("agclab").joinpath("data", BUILTIN_STUDIES[name]).read_text()
    return system_from_dict(tomllib.loads(text), source=f"<builtin {name}>", default_name=name)


def paper_reported() -> dict:
    """The numbers the paper printed (a copy of shared/paper/reported.json)."""
    import json

    return json.loads(resources.files("agclab").joinpath("data", "paper_reported.json").read_text())
