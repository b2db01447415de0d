"""Compile a :class:`~agclab.model.System` plus controllers into kernel tables.

:func:`compile_system` assigns every state, signal and coefficient a row, builds the
integer tables that :mod:`agclab.kernels` walks, and fixes the decision-vector layout.
:meth:`CompiledSystem.coefficients` then turns a population (P, D), and optionally
per-candidate plant parameters (for robustness studies), into the coefficient matrix
(n_coef, P) that the kernels read.

State order: per area ``df_i``, the controller's states, the units' states; then one
synchronizing state per line; then one state per FACTS device.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from .controllers import MF_PARAMS, ControllerKind, ControllerSpec, DerivativeMode, controller_parameters
from .errors import ConfigError, ParameterError
from .layout import DecisionLayout
from .model import FactsKind, System, UnitKind

__all__ = ["CompiledSystem", "compile_system", "DEFAULT_RULES", "FACTS_PARAMS"]

#: The spec's 25-rule base (rows e1 = ACE, columns e2 = dACE; 0..4 = NB, NS, Z, PS, PB).
DEFAULT_RULES = np.array(
    [[0, 0, 1, 1, 2],
     [0, 1, 1, 2, 3],
     [1, 1, 2, 3, 3],
     [1, 2, 3, 3, 4],
     [2, 3, 3, 4, 4]], dtype=np.int64)

_CTRL_CODE = {ControllerKind.NONE: 0, ControllerKind.I: 1, ControllerKind.PI: 2,
              ControllerKind.PID: 3, ControllerKind.FPID: 4}
_UNIT_CODE = {UnitKind.REHEAT: 0, UnitKind.NONREHEAT: 1, UnitKind.HYDRO: 2, UnitKind.GAS: 3}
_UNIT_STATES = {UnitKind.REHEAT: 3, UnitKind.NONREHEAT: 2, UnitKind.HYDRO: 3, UnitKind.GAS: 4}
_UNIT_STATE_NAMES = {UnitKind.REHEAT: ("xg", "Pt", "z"), UnitKind.NONREHEAT: ("xg", "Pt"),
                     UnitKind.HYDRO: ("g", "gate", "p"), UnitKind.GAS: ("vp", "xg", "xf", "Pc")}

AC, UC, LC, DC, CC = 3, 10, 2, 4, 14  # coefficient slots per area/unit/line/device/controller

#: Tunable parameters of each FACTS kind: (name, lower, upper); spec section 4 for IPFC.
FACTS_PARAMS: dict[FactsKind, tuple[tuple[str, float, float], ...]] = {
    FactsKind.IPFC: (("T", 0.02, 2.0), ("ka", 0.0, 2.0), ("kb", 0.0, 2.0)),
    FactsKind.TCSC: (("T", 0.02, 2.0), ("ka", 0.0, 2.0)),
    FactsKind.SSSC: (("T", 0.02, 2.0), ("ka", 0.0, 2.0)),
    FactsKind.TCPS: (("T", 0.02, 2.0), ("ka", 0.0, 2.0)),
    FactsKind.UPFC: (("T", 0.02, 2.0), ("ka", 0.0, 2.0)),
}


def facts_gain(system: System, dev) -> float:
    """Output gain of a FACTS device: its ``gain``, else T_line for a TCPS, else 1."""
    if dev.gain is not None:
        return float(dev.gain)
    if dev.kind is FactsKind.TCPS:
        return float(system.lines[dev.line].T)
    return 1.0


def governor_coefficients(deadband: float | None) -> tuple[float, float]:
    """Describing-function gains (N1, N2/w0) of the governor dead band.

    The governor becomes G(s) = (N1 + s N2/w0)/(1 + s Tg), realised as
    G(s) = c_direct + c_lag/(1 + s Tg) with c_direct = (N2/w0)/Tg, c_lag = N1 - c_direct.
    Without dead band N1 = 1, N2 = 0.  The coefficients come from
    :func:`agclab.nonlinear.deadband_df` (describing function of backlash).
    """
    if deadband is None:
        return 1.0, 0.0
    from .nonlinear import deadband_df  # local: optional model extension

    n1, n2, w0 = deadband_df(deadband)
    return n1, n2 / w0


@dataclass(frozen=True)
class CompiledSystem:
    """A system, its controllers and FACTS devices, laid out for the kernels.

    Attributes
    ----------
    system : System
    controllers : tuple of ControllerSpec, one per area
    devices : tuple of int
        Indices into ``system.facts`` of the devices in the loop.
    layout : DecisionLayout
        The decision vector (controller gains, then device parameters, then MF shapes).
    state_names, signal_names : tuple of str
    plant_defaults : dict
        Plant parameters by name (``area1.Kp``, ``area1.unit1.Tg``, ``line12.T``) that
        :meth:`coefficients` accepts per candidate.
    """

    system: System
    controllers: tuple[ControllerSpec, ...]
    devices: tuple[int, ...]
    layout: DecisionLayout
    state_names: tuple[str, ...]
    signal_names: tuple[str, ...]
    ainfo: np.ndarray
    uinfo: np.ndarray
    linfo: np.ndarray
    dinfo: np.ndarray
    sinfo: np.ndarray
    rules: np.ndarray
    n_coef: int
    n_work: int
    plant_defaults: dict = field(default_factory=dict)
    _dec_slots: tuple = ()
    #: generated kernel modules by time step (filled by agclab.codegen.get_kernels)
    _kernels: dict = field(default_factory=dict, compare=False, repr=False)

    def __getstate__(self):
        # the kernel cache holds imported modules: rebuilt on demand after unpickling
        state = {f: getattr(self, f) for f in self.__dataclass_fields__}
        state["_kernels"] = {}
        return state

    def __setstate__(self, state):
        for k, v in state.items():
            object.__setattr__(self, k, v)

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_signals(self) -> int:
        return len(self.signal_names)

    @property
    def n_areas(self) -> int:
        return self.system.n_areas

    def signal_index(self, name: str) -> int:
        try:
            return self.signal_names.index(name)
        except ValueError:
            raise ParameterError(f"unknown signal {name!r}; have {', '.join(self.signal_names)}") from None

    def delay_steps(self, dt: float) -> np.ndarray:
        """Communication delay of each area in whole steps of ``dt``."""
        return np.array([int(round(a.delay / dt)) for a in self.system.areas], dtype=np.int64)

    # ------------------------------------------------------------------ coefficients
    def coefficients(self, X, plant: Mapping[str, float | np.ndarray] | None = None) -> np.ndarray:
        """Coefficient matrix (n_coef, P) for a population and optional plant variations.

        Parameters
        ----------
        X : array (P, D) or (D,)
            Decision vectors in :attr:`layout` order.
        plant : mapping name -> float or array (P,), optional
            Overrides of :attr:`plant_defaults` (e.g. ``{"area1.unit1.Tg": Tg_samples}``).
        """
        X = self.layout.population(X)
        P = X.shape[0]
        vals = dict(self.plant_defaults)
        if plant:
            for k, v in plant.items():
                if k not in vals:
                    raise ParameterError(
                        f"unknown plant parameter {k!r}; known: {', '.join(sorted(vals))}")
                a = np.asarray(v, dtype=float)
                if a.ndim > 1 or (a.ndim == 1 and a.size not in (1, P)):
                    raise ParameterError(f"plant parameter {k!r} must be a scalar or have {P} values")
                vals[k] = a
        def pv(name):
            return np.broadcast_to(np.asarray(vals[name], dtype=float), (P,))

        c = np.zeros((self.n_coef, P))
        sys_ = self.system
        for i, area in enumerate(sys_.areas):
            ao = self.ainfo[i, 8]
            pre = f"area{i + 1}"
            c[ao] = pv(f"{pre}.Kp")
            c[ao + 1] = 1.0 / pv(f"{pre}.Tp")
            c[ao + 2] = pv(f"{pre}.B")
            for k, unit in enumerate(area.units):
                u = self.ainfo[i, 3] + k
                uo = self.uinfo[u, 3]
                up = f"{pre}.unit{k + 1}."
                g = lambda n: pv(up + n)  # noqa: E731
                c[uo] = unit.participation
                c[uo + 1] = 1.0 / g("R")
                grc = np.inf if unit.grc is None else unit.grc
                if unit.kind in (UnitKind.REHEAT, UnitKind.NONREHEAT):
                    Tg = g("Tg")
                    n1, n2w = governor_coefficients(unit.deadband)
                    c[uo + 2] = 1.0 / Tg
                    c[uo + 3] = n2w / Tg          # direct part of the DF governor
                    c[uo + 4] = n1 - n2w / Tg     # lag part
                    c[uo + 5] = 1.0 / g("Tt")
                    if unit.kind is UnitKind.REHEAT:
                        c[uo + 6] = g("Kr")
                        c[uo + 7] = 1.0 / g("Tr")
                    c[uo + 8] = grc
                elif unit.kind is UnitKind.HYDRO:
                    T2 = g("T2")
                    c[uo + 2] = 1.0 / g("T1")
                    c[uo + 3] = 1.0 / T2
                    c[uo + 4] = 1.0 - g("TR") / T2
                    c[uo + 5] = 2.0 / g("Tw")
                    c[uo + 6] = grc
                    c[uo + 7] = g("TR") / T2          # gate: T2 dh/dt = g + TR dg/dt - h
                else:
                    Y, Tf = g("Y"), g("Tf")
                    c[uo + 2] = 1.0 / g("b")
                    c[uo + 3] = g("c")
                    c[uo + 4] = g("X") / Y
                    c[uo + 5] = 1.0 / Y
                    c[uo + 6] = 1.0 / Tf
                    c[uo + 7] = g("Tcr") / Tf
                    c[uo + 8] = 1.0 / g("Tcd")
                    c[uo + 9] = grc
        for l, ln in enumerate(sys_.lines):
            lo = self.linfo[l, 3]
            c[lo] = 2.0 * math.pi * pv(f"line{ln.a + 1}{ln.b + 1}.T")
            c[lo + 1] = -sys_.areas[ln.a].Pr / sys_.areas[ln.b].Pr
        for d, di in enumerate(self.devices):
            dev = sys_.facts[di]
            do = self.dinfo[d, 4]
            c[do] = 1.0 / dev.T
            c[do + 1] = dev.ka
            c[do + 2] = dev.kb
            c[do + 3] = facts_gain(sys_, dev)
        for i, spec in enumerate(self.controllers):
            co = self.ainfo[i, 9]
            if spec.kind is ControllerKind.PID:
                c[co + 3] = spec.N
            elif spec.kind is ControllerKind.FPID:
                c[co + 4] = spec.N
                for v in range(3):
                    c[co + 5 + 3 * v] = 0.5
        # decision variables: (column, row, transform); transform 0 = value, 1 = 1/value,
        # 2 = MF peak a -> (a, 1/(1-a), 1/a) in three rows
        for col, row, tr in self._dec_slots:
            xv = X[:, col]
            if tr == 0:
                c[row] = xv
            elif tr == 1:
                c[row] = 1.0 / xv
            else:
                c[row] = xv
                c[row + 1] = 1.0 / (1.0 - xv)
                c[row + 2] = 1.0 / xv
        # MF peaks left at their defaults still need their reciprocal rows
        for i, spec in enumerate(self.controllers):
            if spec.kind is ControllerKind.FPID and not spec.tune_mf:
                co = self.ainfo[i, 9]
                for v in range(3):
                    r = co + 5 + 3 * v
                    c[r + 1] = 1.0 / (1.0 - c[r])
                    c[r + 2] = 1.0 / c[r]
        return np.ascontiguousarray(c)


def _as_specs(controllers, n_areas) -> tuple[ControllerSpec, ...]:
    if isinstance(controllers, ControllerKind):
        controllers = ControllerSpec(controllers)
    if isinstance(controllers, ControllerSpec):
        return (controllers,) * n_areas
    specs = tuple(ControllerSpec(c) if isinstance(c, ControllerKind) else c for c in controllers)
    if len(specs) != n_areas:
        raise ConfigError(f"{len(specs)} controllers given for {n_areas} areas")
    return specs


def compile_system(system: System, controller: ControllerSpec | ControllerKind | Sequence = ControllerKind.FPID,
                   facts: bool | Sequence[str] = True, rules: np.ndarray | None = None) -> CompiledSystem:
    """Lay out a system with its controllers and FACTS devices for the kernels.

    Parameters
    ----------
    system : System
    controller : ControllerSpec or ControllerKind, or one per area
    facts : bool or sequence of device names
        ``True``: every device of the system is in the loop; ``False``: none.
    rules : int array (5, 5), optional
        FLC rule base; the kernels have the spec's table built in, so only
        :data:`DEFAULT_RULES` is accepted.
    """
    specs = _as_specs(controller, system.n_areas)
    if facts is True:
        dev_idx = tuple(range(len(system.facts)))
    elif facts is False or facts is None:
        dev_idx = ()
    else:
        names = [d.name for d in system.facts]
        dev_idx = []
        for n in facts:
            if n not in names:
                raise ConfigError(f"unknown FACTS device {n!r}; the system has: {', '.join(names) or 'none'}")
            dev_idx.append(names.index(n))
        dev_idx = tuple(dev_idx)
    rules = DEFAULT_RULES if rules is None else np.asarray(rules, dtype=np.int64)
    if not np.array_equal(rules, DEFAULT_RULES):
        raise ConfigError("the kernels implement the spec's 25-rule table only "
                          "(agclab.compiled.DEFAULT_RULES); omit `rules`")

    n_a = system.n_areas
    states: list[str] = []
    ainfo = np.zeros((n_a, 10), dtype=np.int64)
    uinfo_rows = []
    coef = 0
    area_coef = []
    for i, area in enumerate(system.areas):
        pre = f"area{i + 1}"
        spec = specs[i]
        ainfo[i, 2] = len(states)
        states.append(f"df{i + 1}")
        ainfo[i, 1] = len(states)
        if spec.kind is not ControllerKind.NONE:
            states.append(f"{pre}.int")
            if spec.n_states == 2:
                states.append(f"{pre}.dfilt")
        ainfo[i, 0] = _CTRL_CODE[spec.kind]
        ainfo[i, 5] = 0 if spec.derivative is DerivativeMode.FILTERED else 1
        ainfo[i, 6] = 1 if spec.saturate else 0
        ainfo[i, 8] = coef
        coef += AC
        area_coef.append(ainfo[i, 8])
        ainfo[i, 3] = len(uinfo_rows)
        for k, unit in enumerate(area.units):
            xs = len(states)
            states.extend(f"{pre}.unit{k + 1}.{s}" for s in _UNIT_STATE_NAMES[unit.kind])
            uinfo_rows.append((_UNIT_CODE[unit.kind], i, xs, coef))
            coef += UC
        ainfo[i, 4] = len(uinfo_rows)
    linfo = np.zeros((len(system.lines), 4), dtype=np.int64)
    for l, ln in enumerate(system.lines):
        linfo[l] = (ln.a, ln.b, len(states), coef)
        states.append(ln.label)
        coef += LC
    dinfo = np.zeros((len(dev_idx), 5), dtype=np.int64)
    for d, di in enumerate(dev_idx):
        dev = system.facts[di]
        ln = system.lines[dev.line]
        sign = 1 if dev.src == ln.a else -1
        dinfo[d] = (dev.line, sign, dev.src, len(states), coef)
        states.append(f"{dev.name}.x")
        coef += DC
    for i in range(n_a):
        ainfo[i, 9] = coef
        coef += CC

    # decision layout: controller gains area by area, then devices, then MF shapes
    names, lo, hi, de, slots = [], [], [], [], []
    for i, spec in enumerate(specs):
        co = ainfo[i, 9]
        for j, (pn, l_, h_, d_) in enumerate(controller_parameters(spec)):
            slots.append((len(names), co + j, 0))
            names.append(f"area{i + 1}.{pn}")
            lo.append(l_); hi.append(h_); de.append(d_)
    for d, di in enumerate(dev_idx):
        dev = system.facts[di]
        do = dinfo[d, 4]
        for pn, l_, h_ in FACTS_PARAMS[dev.kind]:
            row = {"T": do, "ka": do + 1, "kb": do + 2}[pn]
            slots.append((len(names), row, 1 if pn == "T" else 0))
            names.append(f"{dev.name}.{pn}")
            lo.append(l_); hi.append(h_); de.append(float(getattr(dev, pn)))
    for i, spec in enumerate(specs):
        if spec.tune_mf:
            co = ainfo[i, 9]
            for v, (pn, l_, h_, d_) in enumerate(MF_PARAMS):
                slots.append((len(names), co + 5 + 3 * v, 2))
                names.append(f"area{i + 1}.{pn}")
                lo.append(l_); hi.append(h_); de.append(d_)
    layout = DecisionLayout(tuple(names), np.array(lo), np.array(hi), np.array(de))

    # signals
    sig: list[str] = []
    s_df = len(sig); sig += [f"df{i + 1}" for i in range(n_a)]
    s_pl = len(sig); sig += [ln.label for ln in system.lines]
    s_pt = len(sig); sig += [f"Ptie{i + 1}" for i in range(n_a)]
    s_ace = len(sig); sig += [f"ace{i + 1}" for i in range(n_a)]
    s_dace = len(sig); sig += [f"dace{i + 1}" for i in range(n_a)]
    s_u = len(sig); sig += [f"u{i + 1}" for i in range(n_a)]
    s_pm = len(sig); sig += [f"Pm{uinfo_rows[u][1] + 1}.{u - ainfo[uinfo_rows[u][1], 3] + 1}"
                             for u in range(len(uinfo_rows))]
    s_dev = len(sig); sig += [system.facts[di].name for di in dev_idx]
    s_uc = len(sig); sig += [f"uc{i + 1}" for i in range(n_a)]
    # the rate-limited turbine quantity of each unit (thermal Pt, hydro gate, gas output)
    s_grc = len(sig); sig += [f"Pt{uinfo_rows[u][1] + 1}.{u - ainfo[uinfo_rows[u][1], 3] + 1}"
                              for u in range(len(uinfo_rows))]
    sinfo = np.array([len(states), len(sig), s_df, s_pl, s_pt, s_ace, s_dace, s_u, s_pm, s_dev, s_uc, s_grc],
                     dtype=np.int64)

    plant = {}
    for i, area in enumerate(system.areas):
        pre = f"area{i + 1}"
        plant[f"{pre}.Kp"] = area.Kp
        plant[f"{pre}.Tp"] = area.Tp
        plant[f"{pre}.B"] = area.B
        for k, unit in enumerate(area.units):
            for pn, v in unit.params.items():
                plant[f"{pre}.unit{k + 1}.{pn}"] = v
    for ln in system.lines:
        plant[f"line{ln.a + 1}{ln.b + 1}.T"] = ln.T

    uinfo = np.array(uinfo_rows, dtype=np.int64).reshape(-1, 4)
    return CompiledSystem(
        system=system, controllers=specs, devices=dev_idx, layout=layout,
        state_names=tuple(states), signal_names=tuple(sig), ainfo=ainfo, uinfo=uinfo,
        linfo=linfo, dinfo=dinfo, sinfo=sinfo, rules=rules, n_coef=coef,
        n_work=len(system.lines) + 1, plant_defaults=plant, _dec_slots=tuple(slots),
    )
