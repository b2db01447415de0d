"""Objective functions (spec section 3).

The simulator integrates all of them at once, as extra quadrature states advanced by
the same Runge-Kutta stages as the plant, so every objective of a candidate costs
one simulation:

* ITAE = int_0^T t * sum_i |ACE_i(t)| dt   (default)
* IAE  = int_0^T     sum_i |ACE_i(t)| dt
* ITSE = int_0^T t * sum_i ACE_i(t)^2 dt
* ISE  = int_0^T     sum_i ACE_i(t)^2 dt
* ITAE_FT = int_0^T t * (sum_i |df_i| + sum_lines |P_ij|) dt  (frequency-and-tie form)
* EFFORT  = int_0^T sum_i (u_i(t) - u_ss,i(t))^2 dt   (control effort about the steady
  state; u_i the applied AGC signal, u_ss,i = PL_i - P_ren,i the control that the net
  disturbance of area i demands once frequency and ACE are restored: its load minus the
  injection of its renewable sources; a storage device's steady output is zero).  Every
  working controller must give u_ss; counting it (int sum u^2, as before 2026-12-23)
  made the low-effort end of a Pareto front the controllers that barely act.
* MAX_DF  = max over areas and the time grid of |df_i|  (Hz; a running maximum, updated
  after every step, not an integral)

All seven only grow with time, so a simulation may stop once the running value passes a
threshold (early termination stays exact).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from .checks import parse_choice

__all__ = ["Objective", "Integrand", "Quadrature"]


class Integrand(Enum):
    """What the kernels integrate for the integral objectives (built from the signals by
    :func:`agclab.kernel.emit_rhs`); the value is its local in the generated code."""

    ABS_ACE = "ia"  #: sum_i |ACE_i|
    SQ_ACE = "iq"  #: sum_i ACE_i^2
    FREQ_TIE = "if_"  #: sum_i |df_i| + sum_lines |P_ij|
    EFFORT = "iu"  #: sum_i (u_i - u_ss,i)^2


@dataclass(frozen=True)
class Quadrature:
    """An integral objective: int_0^T (t if ``time_weighted``) * ``integrand`` dt."""

    integrand: Integrand
    time_weighted: bool


class Objective(Enum):
    """Integral performance index; the value is the column in the kernel's output."""

    ITAE = "itae"
    IAE = "iae"
    ITSE = "itse"
    ISE = "ise"
    ITAE_FT = "itae_ft"
    EFFORT = "effort"
    MAX_DF = "max_df"

    @property
    def index(self) -> int:
        return _ORDER.index(self)

    @property
    def quadrature(self) -> Quadrature | None:
        """What the kernels integrate for this objective; None for MAX_DF (a running maximum)."""
        return _QUADRATURE.get(self)

    @classmethod
    def parse(cls, text: str) -> "Objective":
        return parse_choice(cls, text, "objective")


_ORDER = [Objective.ITAE, Objective.IAE, Objective.ITSE, Objective.ISE, Objective.ITAE_FT,
          Objective.EFFORT, Objective.MAX_DF]
#: the column names of an objectives array, in order
NAMES = tuple(o.value for o in _ORDER)
N_OBJECTIVES = len(_ORDER)
#: the integral objectives' declarations (the kernels accumulate them in column order)
_QUADRATURE = {
    Objective.ITAE: Quadrature(Integrand.ABS_ACE, True),
    Objective.IAE: Quadrature(Integrand.ABS_ACE, False),
    Objective.ITSE: Quadrature(Integrand.SQ_ACE, True),
    Objective.ISE: Quadrature(Integrand.SQ_ACE, False),
    Objective.ITAE_FT: Quadrature(Integrand.FREQ_TIE, True),
    Objective.EFFORT: Quadrature(Integrand.EFFORT, False),
}
