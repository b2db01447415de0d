"""Secondary (AGC) controllers: what each one is, its parameters and default bounds.

The control laws themselves are evaluated inside the simulator kernel
(:mod:`agclab.kernels`); this module only *declares* them (spec section 2).
Every controller acts on the area control error ACE_i with negative feedback,
``u_i = -(controller output)``:

========== ==================================================================
NONE       u = 0 (primary control only)
I          u = -KI * int(ACE)
PI         u = -(KP * ACE + KI * int(ACE))
PID        u = -(KP * ACE + KI * int(ACE) + KD * D[ACE]),  D = N s/(s + N) (default) or s
FPID       e1 = sat(K1 ACE), e2 = sat(K2 dACE/dt), y = FLC(e1, e2),
           u = -(K3 y + K4 int(y))
========== ==================================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from .errors import OptionError

__all__ = ["ControllerKind", "DerivativeMode", "ControllerSpec", "controller_parameters"]


class ControllerKind(Enum):
    """Which secondary controller an area uses."""

    NONE = "none"
    I = "i"  # noqa: E741 - the controller's name
    PI = "pi"
    PID = "pid"
    FPID = "fpid"

    @classmethod
    def parse(cls, text: str) -> "ControllerKind":
        """Parse a CLI/config string (case-insensitive)."""
        try:
            return cls(str(text).strip().lower())
        except ValueError:
            allowed = ", ".join(k.value for k in cls)
            raise OptionError(f"unknown controller {text!r}; allowed: {allowed}") from None


class DerivativeMode(Enum):
    """How a derivative of ACE is formed."""

    FILTERED = "filtered"  #: N s / (s + N), one extra state
    EXACT = "exact"        #: taken exactly from the state derivative


@dataclass(frozen=True)
class ControllerSpec:
    """A controller type with its options (the same in every area that uses it).

    Parameters
    ----------
    kind : ControllerKind
    derivative : DerivativeMode, optional
        PID default FILTERED (N = 100 rad/s); FPID default EXACT (spec section 2).
    N : float
        Derivative filter bandwidth, rad/s.
    saturate : bool
        FPID only: clip the FLC inputs to [-1, 1] (default True).
    tune_mf : bool
        FPID only: make the membership-function peaks decision variables
        (symmetric peaks at (-1, -a, 0, a, 1), one ``a`` for each of e1, e2, y).
    """

    kind: ControllerKind = ControllerKind.FPID
    derivative: DerivativeMode | None = None
    N: float = 100.0
    saturate: bool = True
    tune_mf: bool = False

    def __post_init__(self):
        if not isinstance(self.kind, ControllerKind):
            raise OptionError(f"kind must be a ControllerKind, got {self.kind!r}")
        if self.derivative is None:
            object.__setattr__(
                self, "derivative",
                DerivativeMode.EXACT if self.kind is ControllerKind.FPID else DerivativeMode.FILTERED,
            )
        if not (self.N > 0):
            raise OptionError(f"derivative filter N must be > 0 rad/s, got {self.N!r}")
        if self.tune_mf and self.kind is not ControllerKind.FPID:
            raise OptionError("tune_mf applies to the FPID controller only")

    @property
    def n_states(self) -> int:
        """Controller states per area (integrator, derivative filter)."""
        k = self.kind
        if k is ControllerKind.NONE:
            return 0
        if k in (ControllerKind.I, ControllerKind.PI):
            return 1
        filt = self.derivative is DerivativeMode.FILTERED
        return 1 + (1 if filt else 0)


#: Per-area parameter names, default bounds and defaults (spec: gains in [0, 2]).
_PARAMS: dict[ControllerKind, tuple[tuple[str, float, float, float], ...]] = {
    ControllerKind.NONE: (),
    ControllerKind.I: (("KI", 0.0, 2.0, 0.3),),
    ControllerKind.PI: (("KP", 0.0, 2.0, 0.2), ("KI", 0.0, 2.0, 0.3)),
    ControllerKind.PID: (("KP", 0.0, 2.0, 0.2), ("KI", 0.0, 2.0, 0.3), ("KD", 0.0, 2.0, 0.1)),
    ControllerKind.FPID: (("K1", 0.0, 2.0, 1.0), ("K2", 0.0, 2.0, 1.0),
                          ("K3", 0.0, 2.0, 1.0), ("K4", 0.0, 2.0, 1.0)),
}

#: Membership-function shape parameters (when ``tune_mf``): peak ``a`` of NS/PS.
MF_PARAMS: tuple[tuple[str, float, float, float], ...] = (
    ("a_e1", 0.05, 0.95, 0.5), ("a_e2", 0.05, 0.95, 0.5), ("a_y", 0.05, 0.95, 0.5),
)


def controller_parameters(spec: ControllerSpec) -> tuple[tuple[str, float, float, float], ...]:
    """Per-area parameters of a controller as ``(name, lower, upper, default)`` tuples."""
    return _PARAMS[spec.kind]
