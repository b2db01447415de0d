"""An ANDES case and agclab's reduced model of it (one agclab area per ANDES ``Area``).

Bases and units
---------------
ANDES keeps every parameter and variable in per unit of the **system base**
``Sb`` (100 MVA) after loading (``NumParam.v``; ``power=True`` parameters such as ``M``,
``D``, ``Dt`` are multiplied by ``Sn/Sb``, ``ipower=True`` ones such as a governor's ``R``
by ``Sb/Sn``), speeds in pu of ``f0`` and angles in rad.  agclab works per area in pu of
the area's rating ``Pr`` (MW) and in Hz.  With ``Pr`` the sum of the ratings ``Sn`` of the
area's machines:

* inertia: ``2 H = sum(M.v) Sb / Pr`` (s; ``M = 2 H`` on the machine base), so
  ``Tp = 2 H / (f0 D)`` and ``Kp = 1 / D``;
* damping: ``D = sum(D.v + Dt.v) Sb / (Pr f0)`` pu/Hz (machine damping and turbine damping;
  the case's loads have no frequency dependence), floored at :data:`D_FLOOR` because agclab's
  area needs a finite ``Kp``;
* droop: ``R = R.v f0 Pr / Sb`` Hz/pu for each governor (``R.v`` in pu speed per pu of
  ``Sb``);
* TGOV1/TGOV1N: the valve lag ``T1`` and the lead-lag ``(1 + s T2)/(1 + s T3)`` map to agclab's
  reheat unit ``Tg = 0.9 T1``, ``Tt = 0.1 T1`` (TGOV1 has no separate turbine lag; the sum of
  the two lags is ``T1``), ``Kr = T2/T3``, ``Tr = T3``;
* tie-line: for every line whose ends lie in areas a and b, the linearised P-delta of the
  power-flow point ``T_sys = dP_ab/d(theta_a - theta_b)`` (pu of ``Sb`` per rad;
  ``v_i v_j (b cos + g sin)`` with the line's series admittance, tap and phase shift) is
  summed over the corridor and converted to agclab's ``T`` (the line state obeys
  ``dP_ab/dt = 2 pi T (df_a - df_b)`` with P in pu of ``Pr_a`` and df in Hz, and
  ``d theta/dt = 2 pi df``): ``T = T_sys Sb / Pr_a``;
  (``--tie-model corridor``); by default (``--tie-model machines``) ``T_sys`` is instead the
  machine-to-machine synchronising coefficient between the areas' centres of inertia: the
  network (loads as constant admittances at the power flow) Kron-reduced to the machines'
  EMFs behind ``x'd``, ``P_ij = E_i E_j (B_ij cos d_ij - G_ij sin d_ij)``,
  ``T_sys = sum_{i in a, j in b} P_ij`` (:func:`machine_sync_matrix`, docs/network.md);
* bias: ``B = sum(1/R) + D`` pu/Hz (the area's frequency response characteristic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np

from ..errors import NetworkError

__all__ = ["GovernorKind", "Machine", "Governor", "Corridor", "ReducedModel", "open_case", "reduce_case",
           "line_flows", "BUILTIN_CASES", "D_FLOOR", "export_toml", "TIE_MODELS", "DEFAULT_TIE_MODEL",
           "kron_reduce", "sync_coefficients", "area_sync_coefficient", "bus_admittance", "machine_emfs",
           "machine_sync_matrix"]

#: built-in case names -> ANDES's case files
BUILTIN_CASES = {"kundur": "kundur/kundur_full.xlsx", "ieee39": "ieee39/ieee39_full.xlsx"}

#: smallest area damping, pu/Hz: agclab's area model needs Kp = 1/D finite; the shipped
#: Kundur and IEEE 39-bus cases have D = Dt = 0 and constant-power / impedance loads
D_FLOOR = 1e-4

#: how the tie-line's synchronising coefficient is derived (``--tie-model``): ``machines``, the
#: machine-to-machine coefficient of the Kron-reduced network aggregated between the areas'
#: centres of inertia; ``corridor``, the corridor's own P-delta at the boundary buses
TIE_MODELS = ("machines", "corridor")
DEFAULT_TIE_MODEL = "machines"


class GovernorKind(Enum):
    """The ANDES governor models agclab maps, with where their ``paux`` enters."""

    TGOV1 = "TGOV1"      #: paux is added before the gain 1/R: paux0 = R dP (pu speed)
    TGOV1N = "TGOV1N"    #: paux is added after the gain: paux0 = dP (pu of Sb)
    IEEEG1 = "IEEEG1"    #: paux is added to the valve's power reference: paux0 = dP (pu of Sb)

    @property
    def paux_before_droop(self) -> bool:
        """Whether the governor multiplies ``paux`` by ``1/R`` (so agclab scales it by ``R``)."""
        return self is GovernorKind.TGOV1


@dataclass(frozen=True)
class Machine:
    """A synchronous machine: ANDES idx, its area (0-based), rating (MVA), ``M`` and ``D``
    in pu of the system base (``M.v``, s; ``D.v``, pu torque / pu speed)."""

    idx: object
    model: str
    area: int
    Sn: float
    M: float
    D: float


@dataclass(frozen=True)
class Governor:
    """A turbine governor: ANDES idx and model, its machine and area, droop ``R`` (pu speed per
    pu of Sb), time constants (s), turbine damping ``Dt`` (pu of Sb), and its rating (MVA)."""

    idx: object
    kind: GovernorKind
    syn: object
    area: int
    Sn: float
    R: float
    T1: float
    T2: float
    T3: float
    Dt: float


@dataclass(frozen=True)
class Corridor:
    """The lines between two areas a < b (0-based) at the power-flow point.

    ``lines`` are ANDES Line uids; ``from_a[k]`` says whether line k's bus1 lies in area a;
    ``T_sys`` is the corridor's own linearised P-delta at the boundary buses (pu of Sb per rad),
    ``P0`` the power-flow flow out of area a (pu of Sb) and ``T_sys_machines`` the
    machine-to-machine synchronising coefficient between the two areas' centres of inertia
    (pu of Sb per rad; :func:`area_sync_coefficient`; NaN when not computed)."""

    a: int
    b: int
    lines: tuple[int, ...]
    from_a: tuple[bool, ...]
    T_sys: float
    P0: float
    T_sys_machines: float = float("nan")


@dataclass(frozen=True)
class ReducedModel:
    """agclab's reduced model of an ANDES case, with what it was derived from.

    Attributes
    ----------
    case : str
        The case name or path.
    system : agclab.model.System
        The reduced model (one area per ANDES ``Area``, one reheat unit per governor).
    f0 : float
        Nominal frequency, Hz.
    Sb : float
        System base, MVA.
    area_names : tuple of str
        ANDES's area names.
    area_idx : tuple
        ANDES's area idx values, in agclab's area order.
    Pr : tuple of float
        Area ratings, MW (sum of the machines' Sn).
    H : tuple of float
        Area inertia constants on Pr, s.
    D : tuple of float
        Area damping on Pr, pu/Hz (after the floor).
    D_case : tuple of float
        Area damping from the case, pu/Hz (before the floor).
    machines, governors, corridors : tuple
    notes : tuple of str
        What was approximated.
    tie_model : str
        Which coefficient the tie-lines' ``T`` was derived from (:data:`TIE_MODELS`).
    """

    case: str
    system: object
    f0: float
    Sb: float
    area_names: tuple[str, ...]
    area_idx: tuple
    Pr: tuple[float, ...]
    H: tuple[float, ...]
    D: tuple[float, ...]
    D_case: tuple[float, ...]
    machines: tuple[Machine, ...]
    governors: tuple[Governor, ...]
    corridors: tuple[Corridor, ...]
    notes: tuple[str, ...] = field(default=())
    tie_model: str = DEFAULT_TIE_MODEL

    @property
    def beta(self) -> tuple[float, ...]:
        """Each area's frequency response characteristic sum(1/R) + D, pu/Hz on Pr."""
        return tuple(a.B for a in self.system.areas)

    def closed_form_df(self, dP_sys: float) -> float:
        """Steady-state df (Hz) of the interconnection after a load step ``dP_sys`` (pu of Sb)
        without AGC: ``-dP / sum_i(1/R_i + D_i)`` with every term in MW/Hz."""
        mw_per_hz = sum(b * pr for b, pr in zip(self.beta, self.Pr))
        return -dP_sys * self.Sb / mw_per_hz


def _require():
    from . import require_andes

    return require_andes()


def case_path(case: str) -> str:
    """The file of a built-in case name, or ``case`` itself when it is a file."""
    andes = _require()
    if case in BUILTIN_CASES:
        return andes.get_case(BUILTIN_CASES[case])
    p = Path(case)
    if not p.is_file():
        raise NetworkError(f"--case {case!r}: neither a built-in case ({', '.join(BUILTIN_CASES)}) nor a file")
    return str(p)


def open_case(case: str, constant_power: bool = True):
    """Load an ANDES case, set it up for the network check and solve its power flow.

    The case's scheduled events (``Toggle``: the Kundur case trips a line at 2 s) are
    disabled; the loads' active power is made constant power in the time-domain simulation
    (``PQ.config.p2p = 1``, ANDES's documented way to alter a load's P during TDS: a step of
    ``Ppf``), their reactive power stays constant impedance.
    """
    andes = _require()
    import logging

    logging.getLogger("andes").setLevel(logging.ERROR)
    path = case_path(case)
    try:
        ss = andes.load(path, setup=False, no_output=True, default_config=True)
    except Exception as e:  # ANDES's parser: report it as one line
        raise NetworkError(f"--case {case!r}: ANDES could not read it ({type(e).__name__}: {e})") from None
    if ss is None:
        raise NetworkError(f"--case {case!r}: ANDES could not read it")
    ss.setup()
    notes = []
    if case == "ieee39" and getattr(ss, "IEEEST", None) is not None and ss.IEEEST.n:
        # ANDES 2.0.0's ieee39_full with its IEEEST stabilisers stops ("time step reduced to
        # zero") at 1-3 s even without any change; without them it runs
        ss.IEEEST.u.v[:] = 0.0
        notes.append("ieee39: the case's IEEEST power-system stabilisers are switched off (with them ANDES "
                     "2.0.0's time-domain simulation of the shipped case stops within 3 s)")
    ss._agclab_notes = notes
    if ss.Toggle.n:
        ss.Toggle.u.v[:] = 0.0
    if getattr(ss, "Alter", None) is not None and ss.Alter.n:
        ss.Alter.u.v[:] = 0.0
    if getattr(ss, "Fault", None) is not None and ss.Fault.n:
        ss.Fault.u.v[:] = 0.0
    if constant_power:
        ss.PQ.config.p2p = 1.0
        ss.PQ.config.p2i = 0.0
        ss.PQ.config.p2z = 0.0
    ss.TDS.config.no_tqdm = 1
    ss.PFlow.run()
    if not ss.PFlow.converged:
        raise NetworkError(f"--case {case!r}: the power flow did not converge")
    if ss.Area.n < 2:
        raise NetworkError(f"--case {case!r}: the network check needs at least two areas in ANDES's Area model, "
                           f"the case has {ss.Area.n}")
    return ss


def line_flows(ss, v: np.ndarray, a: np.ndarray, uids=None) -> tuple[np.ndarray, np.ndarray]:
    """Active power into each line at its bus1 (``Pij``) and bus2 (``Pji``), pu of Sb.

    ``v``, ``a``: bus voltage magnitudes (pu) and angles (rad), by bus uid, shape (n_bus,)
    or (n_t, n_bus).  ANDES's own line equations (``Line.a1.e_str``, ``a2.e_str``).
    """
    L = ss.Line
    uids = np.arange(L.n) if uids is None else np.asarray(uids)
    b1 = np.asarray(ss.Bus.idx2uid(list(np.asarray(L.bus1.v, dtype=object)[uids])))
    b2 = np.asarray(ss.Bus.idx2uid(list(np.asarray(L.bus2.v, dtype=object)[uids])))
    g = {k: np.asarray(getattr(L, k).v, dtype=float)[uids] for k in ("gh", "gk", "ghk", "bhk", "itap", "itap2",
                                                                      "phi", "u")}
    v1, v2 = v[..., b1], v[..., b2]
    d = a[..., b1] - a[..., b2] - g["phi"]
    pij = g["u"] * (v1 ** 2 * (g["gh"] + g["ghk"]) * g["itap2"]
                    - v1 * v2 * (g["ghk"] * np.cos(d) + g["bhk"] * np.sin(d)) * g["itap"])
    pji = g["u"] * (v2 ** 2 * (g["gk"] + g["ghk"])
                    - v1 * v2 * (g["ghk"] * np.cos(d) - g["bhk"] * np.sin(d)) * g["itap"])
    return pij, pji


def bus_areas(ss) -> np.ndarray:
    """Each bus's agclab area (0-based), by bus uid."""
    order = list(ss.Area.idx.v)
    return np.array([order.index(x) for x in ss.Bus.area.v])


def corridor_outflow(ss, cor: Corridor, v, a) -> np.ndarray:
    """Active power out of area ``cor.a`` on the corridor (pu of Sb), from bus states."""
    pij, pji = line_flows(ss, v, a, cor.lines)
    fa = np.asarray(cor.from_a)
    return np.sum(np.where(fa, pij, pji), axis=-1)


def corridor_inflow_b(ss, cor: Corridor, v, a) -> np.ndarray:
    """Active power out of area ``cor.b`` on the corridor (pu of Sb; minus the flow into b)."""
    pij, pji = line_flows(ss, v, a, cor.lines)
    fa = np.asarray(cor.from_a)
    return np.sum(np.where(fa, pji, pij), axis=-1)


def _machines(ss, barea) -> list[Machine]:
    out = []
    for name in ("GENROU", "GENCLS"):
        m = getattr(ss, name, None)
        if m is None or not m.n:
            continue
        buses = ss.Bus.idx2uid(list(m.bus.v))
        for k in range(m.n):
            if m.u.v[k] == 0:
                continue
            out.append(Machine(m.idx.v[k], name, int(barea[buses[k]]), float(m.Sn.v[k]), float(m.M.v[k]),
                               float(m.D.v[k])))
    return out


def _governors(ss, machines) -> list[Governor]:
    by_idx = {m.idx: m for m in machines}
    out = []
    for kind in GovernorKind:
        g = getattr(ss, kind.value, None)
        if g is None or not g.n:
            continue
        if kind is GovernorKind.IEEEG1:
            raise NetworkError("the case has IEEEG1 governors: agclab's reduced model maps TGOV1 and TGOV1N only "
                               "(IEEEG1's AGC input is supported, its reduction is not yet)")
        for k in range(g.n):
            if g.u.v[k] == 0:
                continue
            syn = g.syn.v[k]
            mach = by_idx.get(syn)
            if mach is None:
                continue
            out.append(Governor(g.idx.v[k], kind, syn, mach.area, float(g.Sn.v[k]), float(g.R.v[k]),
                                float(g.T1.v[k]), float(g.T2.v[k]), float(g.T3.v[k]), float(g.Dt.v[k])))
    for name in ("TGOV1DB", "TGOV1NDB", "TG2", "GAST", "HYGOV", "IEESGO", "HYGOV4"):
        m = getattr(ss, name, None)
        if m is not None and m.n:
            raise NetworkError(f"the case has {name} governors; agclab maps TGOV1 and TGOV1N only")
    return out


def _corridors(ss, barea, n_areas) -> list[Corridor]:
    L = ss.Line
    b1 = barea[ss.Bus.idx2uid(list(L.bus1.v))]
    b2 = barea[ss.Bus.idx2uid(list(L.bus2.v))]
    v, a = np.asarray(ss.Bus.v.v, dtype=float), np.asarray(ss.Bus.a.v, dtype=float)
    out = []
    for i in range(n_areas):
        for j in range(i + 1, n_areas):
            sel = [k for k in range(L.n) if L.u.v[k] != 0 and {b1[k], b2[k]} == {i, j}]
            if not sel:
                continue
            fa = tuple(bool(b1[k] == i) for k in sel)
            cor = Corridor(i, j, tuple(sel), fa, 0.0, 0.0)
            p0 = float(corridor_outflow(ss, cor, v, a))
            # dP_ab / d(theta_a - theta_b): shift every bus of area a by +-eps
            eps = 1e-6
            da = np.where(barea == i, eps, 0.0)
            T = float((corridor_outflow(ss, cor, v, a + da) - corridor_outflow(ss, cor, v, a - da)) / (2 * eps))
            out.append(Corridor(i, j, tuple(sel), fa, T, p0))
    return out


# --------------------------------------------------------------------------- machine-to-machine coupling


def kron_reduce(Y: np.ndarray, keep) -> np.ndarray:
    """The Kron reduction of the nodal admittance matrix ``Y`` to the nodes ``keep``:
    ``Y_kk - Y_ke Y_ee^-1 Y_ek`` (the other nodes eliminated; no current is injected there)."""
    Y = np.asarray(Y, dtype=complex)
    keep = np.asarray(keep, dtype=int)
    elim = np.setdiff1d(np.arange(Y.shape[0]), keep)
    if elim.size == 0:
        return Y[np.ix_(keep, keep)].copy()
    import scipy.linalg

    Yke = Y[np.ix_(keep, elim)]
    X = scipy.linalg.solve(Y[np.ix_(elim, elim)], Y[np.ix_(elim, keep)])
    return Y[np.ix_(keep, keep)] - Yke @ X


def sync_coefficients(Yred: np.ndarray, E: np.ndarray) -> np.ndarray:
    """The synchronising power coefficients of the machines behind the reduced admittance ``Yred``
    with internal EMFs ``E`` (complex, pu): ``P_ij = E_i E_j (B_ij cos d_ij - G_ij sin d_ij)``
    for i != j (pu power per rad, ``= -dP_i/d d_j``), zero diagonal.  With
    ``P_i = sum_j E_i E_j (G_ij cos d_ij + B_ij sin d_ij)`` the linearised electrical powers are
    ``dP_i = sum_j P_ij (d delta_i - d delta_j)``."""
    E = np.asarray(E, dtype=complex)
    mag, ang = np.abs(E), np.angle(E)
    dij = ang[:, None] - ang[None, :]
    P = np.outer(mag, mag) * (Yred.imag * np.cos(dij) - Yred.real * np.sin(dij))
    np.fill_diagonal(P, 0.0)
    return P


def area_sync_coefficient(P: np.ndarray, area_of: np.ndarray, a: int, b: int) -> float:
    """The synchronising coefficient between the centres of inertia of areas ``a`` and ``b``:
    ``T_ab = sum_{i in a, j in b} P_ij`` (the linearised power from a's machines to b's per rad
    of ``delta_a - delta_b`` when each area swings coherently; docs/network.md)."""
    area_of = np.asarray(area_of)
    return float(P[np.ix_(area_of == a, area_of == b)].sum())


def bus_admittance(ss) -> np.ndarray:
    """The bus admittance matrix (pu of Sb) of a solved ANDES case: the in-service lines and
    transformers (series admittance, both shunt halves, tap and phase shift as in ANDES's line
    equations), the shunts, and every in-service PQ load as the constant admittance that draws
    its power-flow power at its power-flow voltage, ``(P - jQ)/V^2``."""
    nb = ss.Bus.n
    Y = np.zeros((nb, nb), dtype=complex)
    L = ss.Line
    b1 = ss.Bus.idx2uid(list(L.bus1.v))
    b2 = ss.Bus.idx2uid(list(L.bus2.v))
    val = {k: np.asarray(getattr(L, k).v, dtype=float) for k in ("gh", "gk", "bh", "bk", "ghk", "bhk", "tap",
                                                               "phi", "u")}
    for k in range(L.n):
        if val["u"][k] == 0:
            continue
        y = val["ghk"][k] + 1j * val["bhk"][k]
        yh = val["gh"][k] + 1j * val["bh"][k]
        yk = val["gk"][k] + 1j * val["bk"][k]
        t = val["tap"][k] * np.exp(1j * val["phi"][k])
        i, j = b1[k], b2[k]
        Y[i, i] += (y + yh) / abs(t) ** 2
        Y[j, j] += y + yk
        Y[i, j] += -y / np.conj(t)
        Y[j, i] += -y / t
    v = np.asarray(ss.Bus.v.v, dtype=float)
    sh = getattr(ss, "Shunt", None)
    if sh is not None and sh.n:
        for k, bus in enumerate(ss.Bus.idx2uid(list(sh.bus.v))):
            if sh.u.v[k]:
                Y[bus, bus] += sh.g.v[k] + 1j * sh.b.v[k]
    pq = ss.PQ
    for k, bus in enumerate(ss.Bus.idx2uid(list(pq.bus.v))):
        if pq.u.v[k]:
            Y[bus, bus] += (pq.p0.v[k] - 1j * pq.q0.v[k]) / v[bus] ** 2
    return Y


def _machine_power(ss, m) -> complex:
    """A machine's power-flow output P + jQ (pu of Sb): its static generator's times its shares."""
    mdl = getattr(ss, m.model)
    k = mdl.idx2uid(m.idx)
    gen = mdl.gen.v[k]
    for sg in ("PV", "Slack"):
        g = getattr(ss, sg)
        if gen in list(g.idx.v):
            j = g.idx2uid(gen)
            gp = float(mdl.gammap.v[k]) if hasattr(mdl, "gammap") else 1.0
            gq = float(mdl.gammaq.v[k]) if hasattr(mdl, "gammaq") else 1.0
            return gp * float(g.p.v[j]) + 1j * gq * float(g.q.v[j])
    raise NetworkError(f"{m.model} {m.idx}: its static generator {gen!r} is neither a PV nor a Slack")


def machine_emfs(ss, machines) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each machine's internal EMF behind its transient reactance at the power-flow point, its
    terminal bus (uid) and the admittance ``1/(ra + j x'd)`` between them (pu of Sb; ANDES keeps
    ``xd1`` and ``ra`` in pu of Sb after loading): ``E = V + (ra + j x'd) conj(S / V)``."""
    v = np.asarray(ss.Bus.v.v, dtype=float) * np.exp(1j * np.asarray(ss.Bus.a.v, dtype=float))
    E, bus, y = [], [], []
    for m in machines:
        mdl = getattr(ss, m.model)
        k = mdl.idx2uid(m.idx)
        bu = ss.Bus.idx2uid(mdl.bus.v[k])
        z = float(mdl.ra.v[k]) + 1j * float(mdl.xd1.v[k])
        i = np.conj(_machine_power(ss, m) / v[bu])
        E.append(v[bu] + z * i)
        bus.append(bu)
        y.append(1.0 / z)
    return np.asarray(E), np.asarray(bus, dtype=int), np.asarray(y)


def machine_sync_matrix(ss, machines) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The machines' synchronising power coefficients ``P_ij`` (pu of Sb per rad), from the bus
    admittance (loads as constant admittances) augmented with each machine's internal node behind
    ``x'd`` and Kron-reduced to those nodes; returns (P, the reduced admittance, E)."""
    Ybus = bus_admittance(ss)
    E, bus, y = machine_emfs(ss, machines)
    nb, nm = Ybus.shape[0], len(machines)
    Y = np.zeros((nb + nm, nb + nm), dtype=complex)
    Y[:nb, :nb] = Ybus
    for k in range(nm):
        g, b = nb + k, bus[k]
        Y[g, g] += y[k]
        Y[b, b] += y[k]
        Y[g, b] -= y[k]
        Y[b, g] -= y[k]
    Yred = kron_reduce(Y, np.arange(nb, nb + nm))
    return sync_coefficients(Yred, E), Yred, E


def reduce_case(ss, case: str = "case", tie_model: str = DEFAULT_TIE_MODEL) -> ReducedModel:
    """agclab's reduced model of a solved ANDES case (see the module docstring for the
    conversions); the result's ``system`` is an ordinary :class:`agclab.model.System`.
    ``tie_model`` (:data:`TIE_MODELS`) says which synchronising coefficient the tie-lines' ``T``
    comes from; both are computed and kept in :attr:`ReducedModel.corridors`."""
    from dataclasses import replace

    from ..components.units.reheat import Reheat
    from ..model import Area, System, TieLine, Unit

    if tie_model not in TIE_MODELS:
        raise NetworkError(f"--tie-model {tie_model!r}: expected one of {', '.join(TIE_MODELS)}")

    f0 = float(ss.config.freq)
    Sb = float(ss.config.mva)
    barea = bus_areas(ss)
    n = ss.Area.n
    names = tuple(str(x) for x in ss.Area.name.v)
    machines = _machines(ss, barea)
    governors = _governors(ss, machines)
    corridors = _corridors(ss, barea, n)
    P, _, _ = machine_sync_matrix(ss, machines)
    m_area = np.array([m.area for m in machines])
    corridors = [replace(c, T_sys_machines=area_sync_coefficient(P, m_area, c.a, c.b)) for c in corridors]
    notes = list(getattr(ss, "_agclab_notes", []))
    areas, Pr, H, D, Dc = [], [], [], [], []
    for i in range(n):
        ms = [m for m in machines if m.area == i]
        gs = [g for g in governors if g.area == i]
        if not ms:
            raise NetworkError(f"area {names[i]!r} has no synchronous machine")
        if not gs:
            raise NetworkError(f"area {names[i]!r} has no governor agclab maps (TGOV1, TGOV1N): nothing would "
                               "take its AGC signal")
        pr = sum(m.Sn for m in ms)
        two_h = sum(m.M for m in ms) * Sb / pr
        d_case = (sum(m.D for m in ms) + sum(g.Dt for g in gs)) * Sb / (pr * f0)
        d = max(d_case, D_FLOOR)
        if d_case < D_FLOOR:
            notes.append(f"{names[i]}: damping {d_case:.3g} pu/Hz in the case, {D_FLOOR:g} pu/Hz in the reduced "
                         "model (Kp = 1/D must be finite)")
        s_gov = sum(g.Sn for g in gs)
        units = []
        for g in gs:
            R = g.R * f0 * pr / Sb
            kr, tr = (g.T2 / g.T3, g.T3) if g.T3 > 0 else (1.0, 1.0)
            if kr > 1.0:
                notes.append(f"{g.kind.value} {g.idx}: T2/T3 = {kr:.3g} > 1 (a lead), clipped to Kr = 1")
                kr = 1.0
            units.append(Unit(Reheat, {"Tg": 0.9 * g.T1, "Tt": 0.1 * g.T1, "Kr": kr, "Tr": tr, "R": R},
                              participation=g.Sn / s_gov))
        # participation factors must sum to 1 exactly (within 1e-9)
        beta = sum(1.0 / u.params["R"] for u in units) + d
        areas.append(Area(name=f"area{i + 1}", Kp=1.0 / d, Tp=two_h / (f0 * d), B=beta, Pr=pr, units=tuple(units)))
        Pr.append(pr)
        H.append(two_h / 2)
        D.append(d)
        Dc.append(d_case)
    lines = tuple(TieLine(c.a, c.b, T=(c.T_sys_machines if tie_model == "machines" else c.T_sys) * Sb / Pr[c.a])
                  for c in corridors)
    if not lines:
        raise NetworkError("no line joins two areas: the reduced model would have no tie-line")
    notes.append("TGOV1's single valve lag T1 is split into agclab's governor and turbine lags, Tg = 0.9 T1 and "
                 "Tt = 0.1 T1")
    if tie_model == "machines":
        notes.append("the tie-line's T is the machine-to-machine synchronising coefficient between the areas' "
                     "centres of inertia (--tie-model machines): the network Kron-reduced to the machines' EMFs "
                     "behind x'd, loads as constant admittances at the power-flow point, each area coherent")
        pairs = {(c.a, c.b) for c in corridors}
        left = [(i, j) for i in range(n) for j in range(i + 1, n) if (i, j) not in pairs
                and abs(area_sync_coefficient(P, m_area, i, j)) > 0.0]
        if left:
            notes.append("the machine coupling of area pairs without a corridor is left out: "
                         + ", ".join(f"{names[i]}-{names[j]} {area_sync_coefficient(P, m_area, i, j):.3g} pu/rad"
                                     for i, j in left))
    else:
        notes.append("the tie-line's T is the corridor's own P-delta at the power-flow point (the boundary buses' "
                     "angles), not the machine-to-machine synchronising coefficient (--tie-model corridor)")
    system = System(name=f"andes-{Path(case).stem}", areas=tuple(areas), lines=lines)
    return ReducedModel(case=case, system=system, f0=f0, Sb=Sb, area_names=names, area_idx=tuple(ss.Area.idx.v),
                        Pr=tuple(Pr), H=tuple(H), D=tuple(D), D_case=tuple(Dc), machines=tuple(machines),
                        governors=tuple(governors), corridors=tuple(corridors), notes=tuple(notes),
                        tie_model=tie_model)


def _num(v: float) -> str:
    r = repr(float(v))
    return r if math.isfinite(v) else "0.0"


def export_toml(rm: ReducedModel, step_area: int | None = None, step_pu: float | None = None,
                agc_period: float = 0.0) -> str:
    """The reduced model as agclab TOML (``agclab simulate --config FILE``), with the derivation
    in comments; ``step_load`` is the network's load step in pu of the area's rating (at t = 0);
    ``agc_period`` (s, > 0) the sampled AGC cycle the network check runs, so that a tune on
    the file sees the loop the network will (0: continuous, the key left out)."""
    s = rm.system
    out = [f"# agclab's reduced model of the ANDES case {rm.case!r} (agclab network --export-toml)",
           f"# f0 = {rm.f0:g} Hz, ANDES system base Sb = {rm.Sb:g} MVA; per area Pr = sum of the machines' Sn (MW),",
           "# 2H = sum(M) Sn / Pr, Kp = 1/D, Tp = 2H/(f0 D), R = R_sys f0 Pr / Sb, T = T_sys Sb / Pr_from",
           "# (docs/network.md).",
           f"# tie model: {rm.tie_model} (T_sys = "
           + ("the machine-to-machine coefficient between the areas' centres of inertia, Kron reduction to the "
              "EMFs behind x'd" if rm.tie_model == "machines" else "the corridor's own P-delta at the boundary buses")
           + ")"]
    for n in rm.notes:
        out.append(f"# note: {n}")
    out.append(f'name = "{s.name}"')
    if agc_period > 0:
        out.append(f"agc_period = {_num(agc_period)}   # s: the network check's AGC cycle (--agc-period)")
    if step_area is not None and step_pu is not None:
        sl = [0.0] * s.n_areas
        sl[step_area] = step_pu
        out.append("step_load = [" + ", ".join(_num(v) for v in sl) + "]   # pu of each area's Pr, at t = 0")
    out.append("")
    for i, a in enumerate(s.areas):
        out.append("[[areas]]")
        out.append(f'name = "{a.name}"   # ANDES area {rm.area_names[i]!r}: H = {rm.H[i]:.6g} s, D = {rm.D[i]:.6g} '
                   f"pu/Hz (case {rm.D_case[i]:.3g})")
        out += [f"Kp = {_num(a.Kp)}", f"Tp = {_num(a.Tp)}", f"B = {_num(a.B)}", f"Pr = {_num(a.Pr)}"]
        gov = [g for g in rm.governors if g.area == i]
        for g, u in zip(gov, a.units):
            out.append("  [[areas.units]]")
            out.append(f'  kind = "reheat"   # {g.kind.value} {g.idx} on {g.syn}: T1 = {g.T1:g}, T2 = {g.T2:g}, '
                       f"T3 = {g.T3:g} s")
            out.append(f"  participation = {_num(u.participation)}")
            for k in ("Tg", "Tt", "Kr", "Tr", "R"):
                out.append(f"  {k} = {_num(u.params[k])}")
        out.append("")
    for ln, c in zip(s.lines, rm.corridors):
        out.append("[[lines]]")
        out.append(f'from = "{s.areas[ln.a].name}"')
        out.append(f'to = "{s.areas[ln.b].name}"')
        used = c.T_sys_machines if rm.tie_model == "machines" else c.T_sys
        out.append(f"T = {_num(ln.T)}   # {len(c.lines)} line(s), T_sys = {used:.6g} pu/rad on Sb ({rm.tie_model}; "
                   f"corridor {c.T_sys:.6g}, machines {c.T_sys_machines:.6g}), P0 = {c.P0 * rm.Sb:.6g} MW")
        out.append("")
    return "\n".join(out)
