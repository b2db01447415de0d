"""The configurations and rank tests of ``agclab catalogue-study``.

Declarations only (no study machinery), so that the study runner, its findings and its report
all read them from here and none of them imports another to get them.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from agclab.components.controllers.fopid import FOPID
from agclab.components.controllers.fpid import FPID
from agclab.components.controllers.pid import PID
from agclab.components.controllers.tid import TID

__all__ = ["Scenario", "Config", "CONFIGS", "CONFIG_BY_KEY", "CONTROLLER_KEYS", "STORAGE_KEYS", "Comparison",
           "COMPARISONS"]


class Scenario(Enum):
    """The disturbance a configuration is tuned and evaluated under."""

    STEP = "step"    #: the paper's step load 0.1/0.01/0.2 pu
    RES = "res"      #: wind (area 1) and PV (area 2) of seed-paper-res, with the step on top

    @property
    def label(self) -> str:
        return {"step": "step load", "res": "wind and solar"}[self.value]


@dataclass(frozen=True)
class Config:
    """One tuned configuration: a controller with IPFC on a plant under a scenario."""

    key: str
    label: str
    controller: type      # the controller's component class
    study: str            # the built-in system
    storage: bool         # the system's storage devices in the loop (and tuned)
    sources: bool         # the system's renewable sources in the loop
    scenario: Scenario
    short: str            # the label on box plots and legends


CONFIGS: tuple[Config, ...] = (
    Config("pid", "PID + IPFC", PID, "seed-paper", False, False, Scenario.STEP, "PID"),
    Config("fpid", "FPID + IPFC", FPID, "seed-paper", False, False, Scenario.STEP, "FPID"),
    Config("fopid", "FOPID + IPFC", FOPID, "seed-paper", False, False, Scenario.STEP, "FOPID"),
    Config("tid", "TID + IPFC", TID, "seed-paper", False, False, Scenario.STEP, "TID"),
    Config("fpid-rfb", "FPID + IPFC + RFB", FPID, "seed-paper-res", True, False, Scenario.STEP,
           "FPID + RFB\nstep"),
    Config("fpid-res", "FPID + IPFC, wind and solar", FPID, "seed-paper-res", False, True,
           Scenario.RES, "FPID\nwind + PV"),
    Config("fpid-rfb-res", "FPID + IPFC + RFB, wind and solar", FPID, "seed-paper-res", True, True,
           Scenario.RES, "FPID + RFB\nwind + PV"),
)
CONFIG_BY_KEY = {c.key: c for c in CONFIGS}
#: The four controllers on the seed plant under the step (the box plot of the controllers).
CONTROLLER_KEYS = ("pid", "fpid", "fopid", "tid")
#: FPID + IPFC with and without RFB, under the step and under wind and solar.
STORAGE_KEYS = ("fpid", "fpid-rfb", "fpid-res", "fpid-rfb-res")


@dataclass(frozen=True)
class Comparison:
    """A rank test of configuration ``a`` against ``b`` (the claim: ``a`` ends lower)."""

    id: str
    a: str
    b: str


#: The rank tests (one Holm family): the claims of the report, in its order.
COMPARISONS: tuple[Comparison, ...] = (
    Comparison("fopid_vs_fpid", "fopid", "fpid"),
    Comparison("tid_vs_fpid", "tid", "fpid"),
    Comparison("fopid_vs_pid", "fopid", "pid"),
    Comparison("tid_vs_pid", "tid", "pid"),
    Comparison("fpid_vs_pid", "fpid", "pid"),
    Comparison("rfb_step", "fpid-rfb", "fpid"),
    Comparison("rfb_res", "fpid-rfb-res", "fpid-res"),
)
