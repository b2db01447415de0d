"""The configurations of ``agclab standards-study``: what is tuned, and how it is scored.

Declarations only (no study machinery), so that the study runner, its findings and its
report all read them from here and none of them imports another to get them.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Config", "CONFIGS", "CONFIG_BY_KEY", "CONTROLLERS", "TUNED", "phase_key", "ts_key"]

#: The paper's controllers, in the order of its tables (I, PI, PID, FPID).
CONTROLLERS = ("i", "pi", "pid", "fpid")
#: The gains each controller tunes, by the suffix of its parameter names (None: all of them).
TUNED = {"i": ("KI",), "pi": ("KP", "KI"), "pid": ("KP", "KI", "KD"), "fpid": None}


@dataclass(frozen=True)
class Config:
    """One controller on the seed plant, with or without the IPFC on its lines.

    Attributes
    ----------
    key : str
        ``i``, ``i-ipfc``, ..., ``fpid-ipfc``.
    label : str
        ``I``, ``I + IPFC``, ...
    controller : str
        ``i``, ``pi``, ``pid`` or ``fpid``.
    ipfc : bool
        The IPFC in the loop (tuned with the controller); without it its gains are 0.
    """

    key: str
    label: str
    controller: str
    ipfc: bool


CONFIGS: tuple[Config, ...] = tuple(
    Config(f"{c}{'-ipfc' if f else ''}", f"{c.upper()}{' + IPFC' if f else ''}", c, f)
    for c in CONTROLLERS for f in (False, True))
CONFIG_BY_KEY = {c.key: c for c in CONFIGS}


def ts_key(agc_period: float) -> str:
    """The key of an AGC cycle in ``results.json``: ``ts2`` for 2 s, ``ts0.5`` for 0.5 s."""
    return f"ts{agc_period:g}"


def phase_key(phase: str, key: str, agc_period: float | None = None) -> str:
    """The study folder name of a tuning: ``itae-pid-ipfc`` or ``cps1-ts2-pid-ipfc``."""
    return f"{phase}-{key}" if agc_period is None else f"{phase}-{ts_key(agc_period)}-{key}"
