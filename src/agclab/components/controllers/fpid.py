"""Fuzzy PID controller (spec section 2; the paper's four gains per area).

.. math::

    e_1 = \\operatorname{sat}(K_1\\,ACE), \\quad e_2 = \\operatorname{sat}(K_2\\, D[ACE]), \\quad
    y = \\mathrm{FLC}(e_1, e_2), \\quad u = -(K_3\\, y + K_4 \\textstyle\\int y\\, dt)

``sat`` clips to [-1, 1] (option ``saturate``); ``D`` is exact by default (option
``derivative``).  The FLC is data (:class:`~agclab.components.fuzzy.FLC`, default the
paper's 5 x 5 Mamdani system) evaluated with its exact centroid.  With ``tune_mf`` the
symmetric sets' peaks (-1, -a, 0, a, 1) of e1, e2 and y are decision variables
(``a_e1``, ``a_e2``, ``a_y``, after the devices in the decision vector).
"""

from __future__ import annotations

from .derivative import DerivativeMode
from ...errors import ConfigError
from .. import expr as E
from ..base import Controller, Option, Param, ParamKind, Section, State, with_param_kind
from ..fuzzy import FLC, mamdani
from .derivative import FILTER_STATE, derivative

__all__ = ["FPID"]

_MF = {"kind": ParamKind.OPTION, "bounds": (0.05, 0.95), "low": 0.0, "high": 1.0, "low_open": True,
       "high_open": True, "section": Section.SHAPE}

# The FLC's membership-function peaks and options, declared once for the fuzzy
# controllers (FPID, FPID3; :class:`FuzzyInputs` reads them).
A_E1 = Param(0.5, "", "peak of NS/PS of e1 (sets at -1, -a, 0, a, 1)", **_MF)
A_E2 = Param(0.5, "", "peak of NS/PS of e2", **_MF)
A_Y = Param(0.5, "", "peak of NS/PS of the output y", **_MF)
SATURATE = Option(True, "clip the FLC inputs to [-1, 1]", kind=bool)
TUNE_MF = Option(False, "make the membership functions' peaks decision variables", kind=bool)
FLC_OPTION = Option(FLC.paper(), "the fuzzy rule base and membership functions", kind=FLC)


class FuzzyInputs:
    """The FLC wiring of the fuzzy controllers (FPID, FPID3), a mixin before
    :class:`~agclab.components.Controller`: the FLC inputs ``e1``, ``e2`` from ACE, its
    output ``y``, and the membership-function peaks as options or (``tune_mf``) decision
    variables.  A controller using it declares K1, K2, N, ``a_e1 = A_E1``, ``a_e2 = A_E2``,
    ``a_y = A_Y`` and the options ``derivative``, ``saturate``, ``tune_mf``, ``flc``.
    """

    def validate(self):
        if self.tune_mf and not self.flc.is_symmetric5:
            raise ConfigError("tune_mf needs the symmetric five-set membership functions "
                              "(-1, -a, 0, a, 1); this FLC has other sets")

    def parameters(self):
        ps = super().parameters()
        if self.tune_mf:
            ps = with_param_kind(ps, ("a_e1", "a_e2", "a_y"), ParamKind.TUNABLE)
        return ps

    def derived(self, p):
        out = {}
        for v in ("e1", "e2", "y"):
            a = getattr(p, f"a_{v}")
            out[f"iw0_{v}"] = 1.0 / (1.0 - a)
            out[f"iw1_{v}"] = 1.0 / a
        return out

    def _flc_output(self, p, x, u, dx):
        """The FLC output ``y = FLC(sat(K1 ACE), sat(K2 D[ACE]))`` (an expression, pu);
        in filtered mode it also sets the derivative filter's state equation in ``dx``."""
        de = derivative(self.derivative, p, x, u, dx)
        if self.saturate:
            e1 = E.clip(p.K1 * u.ace, -1.0, 1.0)
            e2 = E.clip(p.K2 * de, -1.0, 1.0)
        else:
            e1 = p.K1 * u.ace
            e2 = p.K2 * de
        peaks = tuple((getattr(p, f"a_{v}"), getattr(p, f"iw0_{v}"), getattr(p, f"iw1_{v}"))
                      for v in ("e1", "e2", "y"))
        return mamdani(e1, e2, self.flc, peaks, inside=self.saturate)


class FPID(FuzzyInputs, Controller):
    """PID-type fuzzy controller: an FLC on scaled ACE and dACE, PI on its output."""

    kind_name = "fpid"
    K1 = Param(1.0, "1/pu", "input scaling of ACE", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    K2 = Param(1.0, "s/pu", "input scaling of dACE/dt", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    K3 = Param(1.0, "pu", "proportional gain on the FLC output", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    K4 = Param(1.0, "pu/s", "integral gain on the FLC output", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    N = Param(100.0, "rad/s", "derivative filter bandwidth (filtered mode)", ParamKind.OPTION,
              low=0.0, low_open=True)
    a_e1, a_e2, a_y = A_E1, A_E2, A_Y
    derivative = Option(DerivativeMode.EXACT, "exact dACE/dt or filtered N s/(s + N)", choices=DerivativeMode)
    saturate, tune_mf, flc = SATURATE, TUNE_MF, FLC_OPTION

    def state_list(self):
        s = (State("int", "integral of the FLC output", "pu s"),)
        return s + ((FILTER_STATE,) if self.derivative is DerivativeMode.FILTERED else ())

    def equations(self, p, x, u, dx, y):
        out = self._flc_output(p, x, u, dx)
        dx.int = out
        y.uc = -(p.K3 * out + p.K4 * x.int)
