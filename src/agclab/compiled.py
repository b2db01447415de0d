"""Compile a :class:`~agclab.model.System` plus controllers into placed components.

:func:`compile_system` turns the system description into a list of **blocks**: one
component each (the power-system dynamics and the controller of every area, each unit,
tie-line and FACTS device in the loop, and the modifiers GRC, dead band and delay), each
with its place in the system:

* its states get global names and rows (per area ``df_i``, the controller's states, the
  units' states; then one per line; then one per FACTS device; then the storage devices
  and the renewable sources);
* each parameter is a literal (an option), a plant entry (``area1.unit1.Tg``, varied per
  candidate by robustness studies) or a decision variable (``area1.KP``, ``ipfc1.T``),
  and each per-candidate parameter or derived coefficient gets a coefficient row, by
  name; constants are folded into the generated code;
* its inputs and outputs are wired by signal name, as its role's row of the wiring table
  (:data:`agclab.components.wiring.WIRING`) says at its :class:`~agclab.components.wiring.Site`
  (``u.ace`` of area 1's controller is the signal ``ace1``; a unit's ``y.Pm`` is the
  signal ``Pm1.1`` and a term of area 1's power balance, and so is a storage device's or a
  source's ``y.P``, the signal of its name, injection positive).

:meth:`CompiledSystem.coefficients` then turns a population (P, D), and optionally
per-candidate plant parameters, into the coefficient matrix (n_coef, P) the kernels read;
:mod:`agclab.kernel` traces the blocks' equations and emits the kernels.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from .components import signals as S
from .components.base import Component, ParamKind, Role, Section
from .components.wiring import WIRING, Site, area_defaults
from .components.fuzzy import PAPER_RULES
from .controllers import ControllerSpec, area_controllers
from .errors import ComponentError, ConfigError, ParameterError
from .layout import DecisionLayout
from .model import System

__all__ = ["CompiledSystem", "Block", "compile_system", "DEFAULT_RULES", "facts_gain"]

#: The spec's 25-rule base (rows e1 = ACE, columns e2 = dACE; 0..4 = NB, NS, Z, PS, PB).
DEFAULT_RULES = np.array(PAPER_RULES, dtype=np.int64)


def facts_gain(system: System, dev) -> float:
    """Output gain of a FACTS device, the one it runs with: its ``gain`` given, else T_line
    for a TCPS, else its kind's declared one (1 for a kind without a gain)."""
    comp = dev.component(line_T=float(system.lines[dev.line].T))
    return float(comp.values().get("gain", 1.0))


@dataclass(frozen=True, eq=False)
class Block:
    """One placed component.

    Attributes
    ----------
    label : str
        For messages (``"area1 controller pi"``).
    prefix : str
        Prefix of its states' and parameters' names (``"area1.unit1"``).
    component : Component
    states : tuple of int
        Global state indices, in the component's state order.
    params : dict
        Parameter name -> ``("const", value)`` or ``("row", row)``.
    derived : dict
        Derived coefficient name -> ``("const", value)`` or ``("row", row)``.
    inputs : dict
        Input name -> binding (:mod:`agclab.components.wiring`): ``Signal(name, gain)``,
        ``Port(name)`` (an open sum to continue), ``Load(column)`` or ``StateRef(index, sign)``.
    outputs : dict
        Output name -> tuple of targets: ``Signal(name)`` or ``Port(name, gain)``.
    modifiers : tuple of Block
        GRC and dead band of a unit (blocks without states of their own).
    sources : dict
        Per parameter, where a per-candidate value comes from: ``("plant", name)`` or
        ``("decision", column)``; constants are absent.
    traced_first : bool
        Traced before the other blocks (the wiring table's ``traced_first``).
    held : bool
        Its inputs and outputs are held over a sampled AGC's period.
    """

    label: str
    prefix: str
    component: Component
    states: tuple[int, ...] = ()
    params: dict = field(default_factory=dict)
    derived: dict = field(default_factory=dict)
    inputs: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)
    modifiers: tuple = ()
    sources: dict = field(default_factory=dict)
    traced_first: bool = False
    held: bool = False

    @property
    def role(self) -> Role:
        return self.component.role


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
        The decision vector (controller gains area by area, then the FACTS devices'
        parameters, then the storage devices', then shape parameters such as tuned
        membership functions).
    state_names, signal_names : tuple of str
    blocks : tuple of Block
        The placed components (see the module docstring).
    coef_names : tuple of str
        Name of each coefficient row (``area1.unit1.iTg``).
    plant_defaults : dict
        Plant parameters by name (``area1.Kp``, ``area1.unit1.Tg``, ``line12.T``) that
        :meth:`coefficients` accepts per candidate.
    frequency_states : tuple of int
        States that are frequency deviations (the ``df_limit`` divergence test).
    storage : tuple of int
        Indices into ``system.storage`` of the storage devices in the loop.
    sources : tuple of int
        Indices into ``system.sources`` of the renewable sources in the loop; source ``j``
        of this tuple reads column ``n_areas + j`` of the disturbance
        (:meth:`disturbance`).
    signal_defaults : tuple of (name, Signal or float)
        What a signal no block produces is: another signal, or a constant
        (:func:`agclab.components.wiring.area_defaults`).
    """

    system: System
    controllers: tuple[ControllerSpec, ...]
    devices: tuple[int, ...]
    layout: DecisionLayout
    state_names: tuple[str, ...]
    signal_names: tuple[str, ...]
    blocks: tuple[Block, ...]
    coef_names: tuple[str, ...]
    plant_defaults: dict = field(default_factory=dict)
    frequency_states: tuple[int, ...] = ()
    storage: tuple[int, ...] = ()
    sources: tuple[int, ...] = ()
    signal_defaults: tuple = ()
    #: generated kernel modules by time step (filled by agclab.kernel.get_kernels)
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
    def n_coef(self) -> int:
        return len(self.coef_names)

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_signals(self) -> int:
        return len(self.signal_names)

    @property
    def n_areas(self) -> int:
        return self.system.n_areas

    @property
    def n_load_columns(self) -> int:
        """Columns of the disturbance the kernels read: the area loads, then the sources."""
        return self.system.n_areas + len(self.sources)

    def disturbance(self, load, horizon: float):
        """The scenario the kernels read: ``load`` (one column per area), then the driving
        series ``w`` of every source in the loop (:func:`agclab.renewables.with_sources`).

        Without sources this is ``load`` itself.  The sources' series are sampled over
        ``horizon`` seconds; the result is kept for the last (load, horizon) asked for.
        """
        if not self.sources:
            return load
        hit = self._kernels.get("disturbance")
        if hit is not None and hit[0] is load and hit[1] == float(horizon):
            return hit[2]
        from .renewables import with_sources

        series = [self.system.sources[j].series.sample(horizon).deviation() for j in self.sources]
        names = ", ".join(self.system.sources[j].name for j in self.sources)
        out = with_sources(load, series, label=f"{load.label} + {names}")
        self._kernels["disturbance"] = (load, float(horizon), out)
        return out

    @property
    def rules(self) -> np.ndarray:
        """The rule table of the first controller that has one (the paper's when none has)."""
        for spec in self.controllers:
            flc = spec.component().option_values().get("flc")
            if flc is not None:
                return np.array(flc.rules, dtype=np.int64)
        return DEFAULT_RULES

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
                try:
                    if v is None or isinstance(v, (str, bytes)):  # np.asarray would make NaN / parse it
                        raise TypeError(type(v).__name__)
                    a = np.asarray(v, dtype=float)
                except (TypeError, ValueError):
                    raise ParameterError(f"plant parameter {k!r} is {v!r}; give a number or an array of "
                                         f"{P} numbers") from None
                if a.ndim > 1 or (a.ndim == 1 and a.size not in (1, P)):
                    raise ParameterError(f"plant parameter {k!r} must be a scalar or have {P} values")
                vals[k] = a

        def source(src):
            kind, ref = src
            if kind == "plant":
                return np.broadcast_to(np.asarray(vals[ref], dtype=float), (P,))
            return X[:, ref]

        if plant:
            c = np.zeros((self.n_coef, P))
            blocks = self.blocks
        else:
            # the nominal plant's rows are the same for every candidate: computed once
            # (the same functions on the same values, so the same numbers), and only the
            # blocks that read the decision vector are filled per call
            static, blocks = self._static_coefficients()
            c = np.repeat(static[:, None], P, axis=1)
        with np.errstate(all="ignore"):  # 1/T of a zero T is inf: the kernel flags such a loop unstable
            self._fill_coefficients(c, source, P, blocks)
        return c

    def _static_coefficients(self) -> tuple[np.ndarray, tuple[Block, ...]]:
        """The coefficient column of the blocks that read no decision variable, on the
        nominal plant, and the blocks that do (cached with the kernels)."""
        hit = self._kernels.get("static_coefficients")
        if hit is not None:
            return hit

        def decides(blk):
            return any(src[0] == "decision" for src in blk.sources.values()) or any(
                decides(m) for m in blk.modifiers)

        dynamic = tuple(b for b in self.blocks if decides(b))
        static = tuple(b for b in self.blocks if not decides(b))
        vals = self.plant_defaults
        col = np.zeros((self.n_coef, 1))
        with np.errstate(all="ignore"):
            self._fill_coefficients(col, lambda src: np.broadcast_to(np.asarray(vals[src[1]], dtype=float), (1,)),
                                    1, static)
        hit = (col[:, 0].copy(), dynamic)
        self._kernels["static_coefficients"] = hit
        return hit

    def _fill_coefficients(self, c, source, P, blocks) -> None:
        for blk in blocks:
            pv = _param_values(blk, source)
            _fill(c, blk.params, pv)
            dv = _derived_values(blk.component, pv, P)
            _fill(c, blk.derived, dv)
            for mod in blk.modifiers:
                mp = _param_values(mod, source)
                md = dict(_derived_values(mod.component, mp, P))
                hd = mod.component.host_derived(_NS({**mp, **md}), _NS({**pv, **dv}))
                md.update(hd)
                _fill(c, mod.derived, {k: _as_array(v, P) for k, v in md.items()})


class _NS:
    """Attribute access to a dict of values (what ``derived(p)`` receives)."""

    __slots__ = ("_d",)

    def __init__(self, d):
        object.__setattr__(self, "_d", d)

    def __getattr__(self, name):
        try:
            return self._d[name]
        except KeyError:
            raise ConfigError(f"no parameter {name!r}; have {', '.join(self._d)}") from None

    def __getitem__(self, name):
        return self.__getattr__(name)


def _param_values(blk: Block, source) -> dict:
    vals = blk.component.values()
    out = {}
    for n in vals:
        src = blk.sources.get(n)
        out[n] = vals[n] if src is None else source(src)
    return out


def _as_array(v, P):
    return np.broadcast_to(np.asarray(v, dtype=float), (P,))


def _derived_values(comp: Component, pv: dict, P: int) -> dict:
    d = comp.derived(_NS(pv))
    return {k: v for k, v in d.items()}


def _fill(c, table: dict, values: dict) -> None:
    for n, (kind, ref) in table.items():
        if kind == "row":
            c[ref] = values[n]


# ----------------------------------------------------------------------------- compile
#: decision-vector sections, in order: controller gains, FACTS devices, storage, shapes
_GAINS, _FACTS_SEC, _STORAGE_SEC, _SHAPES = 0, 1, 2, 3


class _Layout:
    """Collects the decision vector in sections (gains, FACTS devices, storage, shapes)."""

    def __init__(self):
        self.sections: dict[int, list] = {_GAINS: [], _FACTS_SEC: [], _STORAGE_SEC: [], _SHAPES: []}

    def add(self, section: int, name: str, lo: float, hi: float, default: float, blk_params: dict,
            pname: str, sources: dict):
        entry = [name, lo, hi, default, sources, pname]
        self.sections[section].append(entry)

    def finish(self) -> DecisionLayout:
        names, lo, hi, de = [], [], [], []
        col = 0
        for sec in (_GAINS, _FACTS_SEC, _STORAGE_SEC, _SHAPES):
            for name, l_, h_, d_, sources, pname in self.sections[sec]:
                sources[pname] = ("decision", col)
                names.append(name)
                lo.append(l_)
                hi.append(h_)
                de.append(d_)
                col += 1
        return DecisionLayout(tuple(names), np.array(lo, dtype=float), np.array(hi, dtype=float),
                              np.array(de, dtype=float))


class _Rows:
    def __init__(self):
        self.names: list[str] = []

    def row(self, name: str) -> int:
        self.names.append(name)
        return len(self.names) - 1


def _place_params(blk_kw: dict, comp: Component, prefix: str, layout_prefix: str, section_of_main: int,
                  rows: _Rows, layout: _Layout, plant: dict, sources: dict, variable: set) -> dict:
    """Parameter table of one block: constants, plant rows, decision rows."""
    table = {}
    vals = comp.values()
    for n, prm in comp.parameters().items():
        if prm.kind is ParamKind.PLANT:
            pname = f"{prefix}.{n}"
            plant[pname] = vals[n]
            sources[n] = ("plant", pname)
            table[n] = ("row", rows.row(pname))
            variable.add(n)
        elif prm.kind is ParamKind.TUNABLE:
            sec = section_of_main if prm.section is Section.MAIN else _SHAPES
            if prm.bounds is None:
                raise ConfigError(f"{prefix}: tunable parameter {n} of {type(comp).__qualname__} "
                                  "has no default bounds")
            layout.add(sec, f"{layout_prefix}.{n}", float(prm.bounds[0]), float(prm.bounds[1]),
                       vals[n], table, n, sources)
            table[n] = ("row", rows.row(f"{layout_prefix}.{n}"))
            variable.add(n)
        else:
            table[n] = ("const", vals[n])
    return table


def _derived_array(v, what: str) -> np.ndarray:
    """``v`` as a float array, or a :class:`ComponentError` naming ``what``: ``derived()``
    must return numbers (or arrays of them), and ``None`` or a string would otherwise
    become a NaN or a silently parsed number in the kernel."""
    if v is None or isinstance(v, (str, bytes)):
        raise ComponentError(f"{what} is {v!r}; derived() must return a number or a numpy expression "
                             "of p's values for every name it lists")
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError) as e:
        raise ComponentError(f"{what} is {v!r}, not a real number ({e}); derived() must return a number "
                             "or a numpy expression of p's values") from None
    if a.ndim > 1 or (a.ndim == 1 and a.size != 1):
        raise ComponentError(f"{what} has shape {a.shape}; a derived coefficient is one value per "
                             "candidate: a number, or an expression of p's values")
    return a


def _place_derived(comp: Component, prefix: str, rows: _Rows, params_const: dict, variable: set,
                   host: tuple | None = None) -> dict:
    """Derived coefficients: a row where a per-candidate parameter enters, else a literal.

    ``derived(p)`` runs once with every per-candidate parameter as a one-element array
    and the constants as floats; a result that is an array depends on a per-candidate
    quantity.  ``host``: (host params, host derived) for a modifier's ``host_derived``.
    """
    probe = {n: (np.array([v]) if n in variable else v) for n, v in params_const.items()}
    d = dict(comp.derived(_NS(probe)))
    if host is not None:
        d.update(comp.host_derived(_NS({**probe, **d}), _NS(host)))
    table = {}
    for n, v in d.items():
        if n in params_const:
            raise ConfigError(f"{prefix}: derived coefficient {n!r} of {type(comp).__qualname__} "
                              "has the name of a parameter; rename it")
        a = _derived_array(v, f"{prefix}: derived coefficient {n!r} of {type(comp).__qualname__}")
        if a.ndim >= 1:
            table[n] = ("row", rows.row(f"{prefix}.{n}"))
        else:
            f = float(a)
            table[n] = ("const", f)
    return table, probe, d


def _chosen(what: str, devices, choice) -> tuple[int, ...]:
    """Indices of the devices ``choice`` puts in the loop (True: all, False/None: none, names)."""
    if choice is True:
        return tuple(range(len(devices)))
    if choice is False or choice is None:
        return ()
    if isinstance(choice, str):
        choice = (choice,)
    names = [d.name for d in devices]
    idx = []
    for n in choice:
        if n not in names:
            raise ConfigError(f"unknown {what} {n!r}; the system has: {', '.join(names) or 'none'}")
        idx.append(names.index(n))
    return tuple(idx)


def compile_system(system: System, controller: "ControllerSpec | Sequence | None" = None,
                   facts: bool | Sequence[str] = True, rules: np.ndarray | None = None, *,
                   storage: bool | Sequence[str] = True,
                   sources: bool | Sequence[str] = True) -> CompiledSystem:
    """Lay out a system with its controllers and FACTS devices as placed components.

    Parameters
    ----------
    system : System
    controller : ControllerSpec or Controller class, or one per area, optional
        Default: each area's own controller from the configuration (``[areas.controller]``),
        FPID where it names none.
    facts : bool or sequence of device names
        ``True``: every device of the system is in the loop; ``False``: none.
    rules : int array, optional
        The FPID's rule table (a shortcut for ``ControllerSpec(FPID, flc=...)`` with the
        paper's membership functions); default the paper's 5 x 5 table.
    storage : bool or sequence of device names
        Which of the system's storage devices are in the loop (default ``True``: all of
        them, as they are part of the plant the configuration describes; ``False`` for the
        comparison without them).  Their tunable parameters follow the FACTS devices' in
        the decision vector (``rfb1.K``, ``rfb1.T``, ...).
    sources : bool or sequence of source names
        Which renewable sources are in the loop (default all).
    """
    specs = area_controllers(system, controller, rules)
    dev_idx = _chosen("FACTS device", system.facts, facts)
    sto_idx = _chosen("storage device", system.storage, storage)
    src_idx = _chosen("renewable source", system.sources, sources)

    rows = _Rows()
    layout = _Layout()
    plant: dict[str, float] = {}
    states: list[str] = []
    freq: list[int] = []
    blocks: list[Block] = []
    n_a = system.n_areas

    def add_states(comp: Component, name_of) -> tuple[int, ...]:
        idx = []
        for st in comp.state_list():
            idx.append(len(states))
            if st.frequency:
                freq.append(len(states))
            states.append(name_of(st))
        return tuple(idx)

    sampled = float(getattr(system, "agc_period", 0.0) or 0.0) > 0.0

    def block(label, prefix, comp, site, layout_prefix=None, section=0, name_of=None, modifiers=()):
        """Place ``comp`` at ``site``: its parameters, states, modifiers, and its role's wiring."""
        sources: dict = {}
        variable: set = set()
        ptable = _place_params({}, comp, prefix, layout_prefix or prefix, section, rows, layout, plant,
                               sources, variable)
        dtable, probe, dvals = _place_derived(comp, prefix, rows, comp.values(), variable)
        st = add_states(comp, name_of or (lambda s: f"{prefix}.{s.name}"))
        mods = []
        for mlabel, mcomp in modifiers:
            msources: dict = {}
            mvar: set = set()
            mp = _place_params({}, mcomp, f"{prefix}.{mlabel}", f"{prefix}.{mlabel}", section, rows, layout,
                               plant, msources, mvar)
            mprobe = {n: (np.array([v]) if n in variable else v) for n, v in comp.values().items()}
            md, _, _ = _place_derived(mcomp, f"{prefix}.{mlabel}", rows, mcomp.values(), mvar,
                                      host={**mprobe, **dvals})
            mods.append(Block(f"{label} {mlabel}", f"{prefix}.{mlabel}", mcomp, (), mp, md, {}, {}, (),
                              msources))
        wiring = WIRING[comp.role]
        inputs, outputs = wiring.at(site)
        unbound = [n for n in type(comp).inputs if n not in inputs]
        if unbound:
            raise ComponentError(
                f"component {type(comp).__qualname__} ({label}) declares input(s) {', '.join(map(repr, unbound))}; "
                f"a {comp.role.value} block is given {', '.join(map(repr, inputs)) or 'no inputs'}: "
                "declare only those in its `inputs`")
        b = Block(label, prefix, comp, st, ptable, dtable, inputs, outputs, tuple(mods), sources,
                  traced_first=wiring.traced_first, held=wiring.held and sampled)
        blocks.append(b)
        return b

    # areas: power system, controller, units (their states in this order, area by area)
    for i, area in enumerate(system.areas):
        pre = f"area{i + 1}"
        a1 = i + 1
        block(f"{pre} power system", pre, area.dynamics_component(), Site(area=i),
              name_of=lambda s, a1=a1: f"{s.name}{a1}")
        spec = specs[i]
        ctrl = spec.component()
        block(f"{pre} controller {spec.name}", pre, ctrl, Site(area=i), section=0)
        for k, unit in enumerate(area.units):
            comp = unit.component()
            mods = unit.modifiers()
            block(f"{pre} unit{k + 1} {comp.kind_name}", f"{pre}.unit{k + 1}", comp,
                  Site(area=i, unit=k, gain=float(unit.participation)), modifiers=mods)
        delay = area.delay_component()
        if delay is not None:
            block(f"{pre} delay", f"{pre}.delay", delay, Site(area=i))
    # tie-lines
    line_state = {}
    for l, ln in enumerate(system.lines):
        lab = ln.label
        aab = -system.areas[ln.a].Pr / system.areas[ln.b].Pr
        b = block(f"line {lab}", f"line{ln.a + 1}{ln.b + 1}", ln.component(aab),
                  Site(area=ln.a, area_to=ln.b, line=lab, gain=aab), name_of=lambda s, lab=lab: lab)
        line_state[l] = b.states[0]
    # FACTS devices in the loop
    for d in dev_idx:
        dev = system.facts[d]
        ln = system.lines[dev.line]
        sign = 1.0 if dev.src == ln.a else -1.0
        comp = dev.component(line_T=float(ln.T))
        block(f"{dev.name} {comp.kind_name}", dev.name, comp,
              Site(area=dev.src, line=ln.label, name=dev.name, gain=sign, state=line_state[dev.line]),
              layout_prefix=dev.name, section=_FACTS_SEC)
    # storage devices and renewable sources: their y.P is a term of the area's balance
    for s in sto_idx:
        dev = system.storage[s]
        comp = dev.component()
        block(f"{dev.name} {comp.kind_name}", dev.name, comp, Site(area=dev.area, name=dev.name),
              layout_prefix=dev.name, section=_STORAGE_SEC)
    for j, s in enumerate(src_idx):
        dev = system.sources[s]
        comp = dev.component()
        block(f"{dev.name} {comp.kind_name}", dev.name, comp, Site(area=dev.area, name=dev.name, column=n_a + j),
              layout_prefix=dev.name, section=_STORAGE_SEC)
    lay = layout.finish()

    # the recorded signals, in the order of the trajectory files
    areas = range(n_a)
    units = [(i, k) for i, a in enumerate(system.areas) for k in range(len(a.units))]
    sig: list[str] = []
    sig += [S.df(i) for i in areas]
    sig += [ln.label for ln in system.lines]
    sig += [S.ptie(i) for i in areas]
    sig += [S.ace(i) for i in areas]
    sig += [S.dace(i) for i in areas]
    sig += [S.u(i) for i in areas]
    sig += [S.pm(i, k) for i, k in units]
    sig += [system.facts[d].name for d in dev_idx]
    sig += [S.uc(i) for i in areas]
    sig += [S.pt(i, k) for i, k in units]
    sig += [system.storage[s].name for s in sto_idx]
    sig += [system.sources[s].name for s in src_idx]

    cs = CompiledSystem(
        system=system, controllers=specs, devices=dev_idx, layout=lay, state_names=tuple(states),
        signal_names=tuple(sig), blocks=tuple(blocks), coef_names=tuple(rows.names),
        plant_defaults=plant, frequency_states=tuple(freq), storage=sto_idx, sources=src_idx,
        signal_defaults=tuple(d for i in range(n_a) for d in area_defaults(i)),
    )
    from .kernel.graph import system_graph

    system_graph(cs)  # trace every block now: a mistake in a component is reported here
    return cs
