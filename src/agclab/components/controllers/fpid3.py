"""Fuzzy PID controller with three output gains (fuzzy PID, "FPID3").

.. math::

    e_1 = \\operatorname{sat}(K_1\\,ACE), \\quad e_2 = \\operatorname{sat}(K_2\\, D[ACE]), \\quad
    y = \\mathrm{FLC}(e_1, e_2), \\quad
    u = -\\left(K_P\\, y + K_I \\textstyle\\int y\\, dt + K_D \\frac{N s}{s + N} y\\right)

The FLC and its inputs are the FPID's (:mod:`agclab.components.controllers.fpid`, spec
section 2: the paper's 5 x 5 Mamdani system with its exact centroid, ``sat`` clipping to
[-1, 1], ``D`` the exact dACE/dt by default); the output stage is a PID on the FLC output
instead of the FPID's PI, as in the fuzzy PID controllers of the load-frequency-control
literature (e.g. Sahu, Panda and Yegireddy, "A novel hybrid DEPS optimized fuzzy PI/PID
controller for load frequency control of multi-area interconnected power systems",
J. Process Control 24(10), 1596-1608, 2014).  y is piecewise smooth with kinks (the FLC's
sets, the clipping), so dy/dt is the filtered derivative ``N (y - f)`` with the lag state
``f' = N (y - f)`` (N = 100 rad/s by default; written as ``decay(N, N y)``, so an N beyond
RK4's stability limit, N h > 2.5, stays stable, but there its accuracy is that of the
difference of a fast state with its input, see :func:`agclab.components.decay`).  With
KD = 0 it is the FPID with K3 = KP, K4 = KI.

Parameters per area, in the decision vector's order: K1 (1/pu), K2 (s/pu), KP (pu), KI
(pu/s), KD (pu s), default bounds [0, 2].  Options: ``N`` (rad/s), ``derivative`` (of ACE
for e2; ``filtered`` uses the same N), ``saturate``, ``flc``, ``tune_mf`` (the symmetric
sets' peaks ``a_e1``, ``a_e2``, ``a_y`` become decision variables, as for the FPID).
"""

from __future__ import annotations

from .derivative import DerivativeMode
from .. import expr as E
from ..base import Controller, Option, Param, ParamKind, State
from .derivative import FILTER_STATE
from .fpid import A_E1, A_E2, A_Y, FLC_OPTION, SATURATE, TUNE_MF, FuzzyInputs

__all__ = ["FPID3"]


class FPID3(FuzzyInputs, Controller):
    """Fuzzy PID: the FPID's FLC on scaled ACE and dACE, a PID on its output.

    ``y = FLC(sat(K1 ACE), sat(K2 dACE/dt))``, ``u = -(KP y + KI int(y) + KD N s/(s + N) y)``.

    Parameters
    ----------
    K1 : float, 1/pu
        Input scaling of ACE; tuned, default bounds [0, 2].
    K2 : float, s/pu
        Input scaling of dACE/dt; tuned, [0, 2].
    KP : float, pu
        Proportional gain on the FLC output y (dimensionless, in [-1, 1]); tuned, [0, 2].
    KI : float, pu/s
        Integral gain on y; tuned, [0, 2].
    KD : float, pu s
        Derivative gain on y; tuned, [0, 2].
    N : float, rad/s
        Bandwidth of the filtered derivatives (option, default 100).
    a_e1, a_e2, a_y : float
        Peaks of the NS/PS sets (option; decision variables in [0.05, 0.95] with
        ``tune_mf``).
    derivative, saturate, flc, tune_mf
        As the FPID's (:class:`~agclab.components.controllers.fpid.FPID`).

    Notes
    -----
    States per area: ``int`` (pu s), ``yf`` (pu, y through N/(s + N)) and, with the
    filtered derivative of ACE, ``dfilt``.  ``KD = 0`` is the FPID with K3 = KP, K4 = KI.
    """

    kind_name = "fpid3"
    K1 = Param(1.0, "1/pu", "input scaling of ACE", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    K2 = Param(1.0, "s/pu", "input scaling of dACE/dt", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KP = Param(1.0, "pu", "proportional gain on the FLC output", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KI = Param(1.0, "pu/s", "integral gain on the FLC output", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    KD = Param(0.1, "pu s", "derivative gain on the FLC output", ParamKind.TUNABLE, bounds=(0.0, 2.0))
    N = Param(100.0, "rad/s", "bandwidth of the filtered derivatives (of y; of ACE in filtered mode)",
              ParamKind.OPTION, low=0.0, low_open=True)
    a_e1, a_e2, a_y = A_E1, A_E2, A_Y
    derivative = Option(DerivativeMode.EXACT, "dACE/dt for e2: exact, or filtered N s/(s + N)",
                        choices=DerivativeMode)
    saturate, tune_mf, flc = SATURATE, TUNE_MF, FLC_OPTION

    def state_list(self):
        s = (State("int", "integral of the FLC output", "pu s"),
             State("yf", "the FLC output through N/(s + N) (its derivative filter)", "pu"))
        return s + ((FILTER_STATE,) if self.derivative is DerivativeMode.FILTERED else ())

    def equations(self, p, x, u, dx, y):
        out = self._flc_output(p, x, u, dx)
        dx.int = out
        dx.yf = E.decay(p.N, p.N * out)
        dy = p.N * (out - x.yf)
        y.uc = -(p.KP * out + p.KI * x.int + p.KD * dy)
