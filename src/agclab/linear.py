"""Linear analysis of a closed loop: state matrix, eigenvalues, damping, state-space export.

For a *linear* configuration -- no GRC, no FPID (its saturation and fuzzy inference are
nonlinear), no communication delay (an exact delay is infinite-dimensional), a
continuous AGC (``agc_period = 0``: a sampled loop is a discrete-time system, which this
module does not model; it refuses one) -- the
closed loop that the simulator integrates is

    dx/dt = A x + E w,        y = C x + D w

with x the simulator's states (``cs.state_names``), w the area loads ``PL1..`` and then
the driving series of the renewable sources in the loop (``<source>.w``), and y its
signals (``cs.signal_names``).  A storage device is linear without its power limit
(``Pmax = 0``, the default).  The governor dead band's describing-function model is linear and
allowed.

The matrices are not written down a second time: the right-hand side is emitted by the
same :func:`agclab.kernel.emit_rhs` that builds the simulator kernels, as plain Python
evaluated on numpy vectors, and applied to the unit vectors (exact for a linear loop:
columns of A, E, C, D are f(e_i) - f(0)).  Whether the emitted equations are linear is
checked on the emitted code itself: no ``min``/``max``/conditional may appear in it.

A whole population (and per-candidate plants, as in :meth:`CompiledSystem.coefficients`)
is analysed in one call.

Eigenvalues at zero
-------------------
A ring of tie-lines (e.g. 1-2, 2-3, 1-3) makes a weighted sum of the line states a
conserved quantity: an exact zero eigenvalue that no load excites.  Eigenvalues with
``|lambda| <= zero_tol`` are reported as ``zero`` and left out of the stability verdict and
of the damping figures.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from .errors import AgclabError, OptionError, ParameterError
from .components import signals

__all__ = ["NonlinearConfigError", "LinearModel", "ModalAnalysis", "linearize", "state_matrix",
           "modal_analysis", "to_statespace", "rhs_source", "linear_reasons"]


class NonlinearConfigError(AgclabError):
    """The configuration is not linear (GRC, FPID, communication delay)."""


_RHS_CACHE: dict[int, tuple] = {}


def linear_reasons(cs) -> list[str]:
    """Why the loop of ``cs`` is not linear (one text per block); empty for a linear loop."""
    why = []
    ts = float(getattr(cs.system, "agc_period", 0.0) or 0.0)
    if ts > 0:
        why.append(f"the AGC is sampled every {ts:g} s (agc_period; a sampled loop is not the continuous "
                   "linear model: set agc_period = 0 for the continuous loop's eigenvalues)")
    for i, area in enumerate(cs.system.areas):
        for k, u in enumerate(area.units):
            if u.grc is not None:
                why.append(f"area{i + 1}.unit{k + 1} has a GRC")
        if area.delay > 0:
            why.append(f"area{i + 1} has a communication delay")
    from .kernel.graph import system_graph

    seen = set(why)
    for label in system_graph(cs).nonlinear_blocks():
        msg = f"{label} is nonlinear (saturation, fuzzy sets or a limiter)"
        if "fpid" in label.split():
            msg = f"{label.split()[0]} uses the FPID (fuzzy) controller"
        if not any(label.startswith(w.split(" has")[0]) for w in seen):
            why.append(msg)
    return why


def rhs_source(cs, open_loop: bool = False) -> tuple[str, list[str]]:
    """Python source of ``f(C, X, LD, UIN) -> (dX list, signal list)`` and the used coefficient rows.

    The body is :func:`agclab.kernel.emit_rhs`'s output for ``cs`` (the simulator's own
    equations, traced from its components) with every variable a numpy vector over
    evaluation points.  With ``open_loop`` the applied AGC signals are the inputs ``UIN``
    (the loop is cut there).  A configuration is linear when the emitted equations hold no
    ``min``, ``max`` or conditional (the FPID's saturation and fuzzy sets do).
    """
    from .kernel.emit import Emitter, emit_rhs
    from .components import expr as E

    why = linear_reasons(cs)
    if why:
        raise NonlinearConfigError("linear analysis needs a linear configuration: " + "; ".join(why))
    overrides = ({signals.u(a): E.Expr("input", (), f"uin{a}") for a in range(cs.n_areas)}
                 if open_loop else None)
    em = Emitter(cs, None, overrides)
    n = cs.n_states
    S = [f"s{i}" for i in range(n)]
    K = [f"k{i}" for i in range(n)]
    body: list[str] = []
    sg = emit_rhs(em, S, K, body, "    ", delay_write=False)
    code = "\n".join(body)
    for token in ("min(", "max(", " if ", "_sel(", "BUF["):
        if token in code:  # pragma: no cover - linear_reasons names the block first
            raise NonlinearConfigError(f"the emitted equations are not linear (they contain {token.strip()!r})")
    head = ["def f(C, X, LD, UIN):"]
    head += [f"    c{r} = C[{r}]" for r in sorted(em.used)]
    head += [f"    s{i} = X[{i}]" for i in range(n)]
    head += [f"    ld{a} = LD[{a}]" for a in range(cs.n_load_columns)]
    if open_loop:
        head += [f"    uin{a} = UIN[{a}]" for a in range(cs.n_areas)]
    tail = ["    return [" + ", ".join(K) + "], [" + ", ".join(sg[s] for s in cs.signal_names) + "]"]
    return "\n".join(head) + "\n" + code + "\n" + "\n".join(tail) + "\n", sorted(em.used)


def _rhs(cs, open_loop: bool = False):
    key = (id(cs), open_loop)
    hit = _RHS_CACHE.get(key)
    if hit is not None and hit[0] is cs:
        return hit[1]
    src, _ = rhs_source(cs, open_loop)
    ns: dict = {"np": np}
    exec(compile(src, f"<agclab.linear rhs of {cs.system.name}>", "exec"), ns)
    _RHS_CACHE[key] = (cs, ns["f"])
    return ns["f"]


@dataclass(frozen=True)
class LinearModel:
    """``dx/dt = A x + E w``, ``y = C x + D w`` for P candidates.

    ``w`` is the area loads ``PL1..``, then the driving series ``<source>.w`` of the
    renewable sources in the loop (closed loop), followed by the applied AGC signals
    ``u1..`` for an open-loop model (``linearize(..., open_loop=True)``).

    Attributes
    ----------
    A : (P, n, n);  E : (P, n, n_inputs);  C : (P, m, n);  D : (P, m, n_inputs)
    state_names, input_names, output_names : tuple of str
    """

    A: np.ndarray
    E: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]


def linearize(cs, X=None, plant: Mapping[str, float | np.ndarray] | None = None,
              open_loop: bool = False) -> LinearModel:
    """State-space matrices of the loop for a population (default: the layout's defaults).

    Parameters
    ----------
    cs : CompiledSystem
        A linear configuration (see the module docstring).
    X : array (P, D) or (D,), optional
    plant : mapping, optional
        Per-candidate plant parameters, as for :meth:`CompiledSystem.coefficients`.
    open_loop : bool
        Cut the loop at the applied AGC signals: they become inputs ``u1..`` after the loads,
        and the controller outputs ``uc1..`` remain outputs, so ``u = uc`` closes the loop
        (``A_closed = A + E_u C_uc``).  For root loci and loop transfer functions.
    """
    f = _rhs(cs, open_loop)
    if X is None:
        X = cs.layout.default
    coef = cs.coefficients(X, plant)
    P = coef.shape[1]
    n, na, m = cs.n_states, cs.n_areas, cs.n_signals
    nl = cs.n_load_columns
    ni = nl + (na if open_loop else 0)
    npt = 1 + n + ni
    Cm = np.repeat(coef, npt, axis=1)                      # (n_coef, P * npt)
    Xe = np.zeros((n, P, npt))
    Le = np.zeros((ni, P, npt))
    for i in range(n):
        Xe[i, :, 1 + i] = 1.0
    for a in range(ni):
        Le[a, :, 1 + n + a] = 1.0
    Le = Le.reshape(ni, -1)
    with np.errstate(all="ignore"):  # a zero time constant gives inf/NaN entries: checked by the callers
        dx, y = f(Cm, Xe.reshape(n, -1), Le[:nl], Le[nl:])
    full = P * npt
    dX = np.stack([np.broadcast_to(np.asarray(v, dtype=float), (full,)) for v in dx]).reshape(n, P, npt)
    Y = np.stack([np.broadcast_to(np.asarray(v, dtype=float), (full,)) for v in y]).reshape(m, P, npt)
    with np.errstate(all="ignore"):
        dX = dX - dX[:, :, :1]
        Y = Y - Y[:, :, :1]
    A = np.ascontiguousarray(dX[:, :, 1:1 + n].transpose(1, 0, 2))
    E = np.ascontiguousarray(dX[:, :, 1 + n:].transpose(1, 0, 2))
    C = np.ascontiguousarray(Y[:, :, 1:1 + n].transpose(1, 0, 2))
    D = np.ascontiguousarray(Y[:, :, 1 + n:].transpose(1, 0, 2))
    inputs = (tuple(f"PL{a + 1}" for a in range(na))
              + tuple(f"{cs.system.sources[j].name}.w" for j in cs.sources)
              + (tuple(signals.u(a) for a in range(na)) if open_loop else ()))
    return LinearModel(A, E, C, D, tuple(cs.state_names), inputs, tuple(cs.signal_names))


def state_matrix(cs, x=None, plant: Mapping[str, float] | None = None) -> np.ndarray:
    """The closed-loop state matrix A (n, n) of one candidate."""
    if x is not None and np.asarray(x).ndim > 1 and np.asarray(x).shape[0] != 1:
        raise OptionError("state_matrix takes one decision vector; use linearize() for a population")
    return linearize(cs, x, plant).A[0]


@dataclass(frozen=True)
class ModalAnalysis:
    """Eigenvalues of one closed loop and their damping.

    Attributes
    ----------
    eigenvalues : complex (n,)
        Sorted by damping ratio (least damped first), zeros last.
    damping : (n,)
        zeta = -Re(lambda)/|lambda| (NaN for the zero eigenvalues).
    frequency_hz : (n,)
        |Im(lambda)| / (2 pi).
    zero : bool (n,)
        |lambda| <= zero_tol (conserved quantities, left out of the verdict).
    stable : bool
        Every non-zero eigenvalue has a negative real part.
    least_damped : int
        Index (into the sorted arrays) of the least damped non-zero mode.
    participation : dict state name -> float
        Normalised participation of each state in the least damped mode.
    """

    eigenvalues: np.ndarray
    damping: np.ndarray
    frequency_hz: np.ndarray
    zero: np.ndarray
    stable: bool
    least_damped: int
    participation: dict

    @property
    def spectral_abscissa(self) -> float:
        """The largest real part of a non-zero eigenvalue."""
        ev = self.eigenvalues[~self.zero]
        return float(ev.real.max()) if ev.size else float("-inf")

    def to_dict(self) -> dict:
        lam = self.eigenvalues[self.least_damped]
        return {
            "stable": bool(self.stable),
            "spectral_abscissa": self.spectral_abscissa,
            "least_damped": {"real": float(lam.real), "imag": float(lam.imag),
                             "damping": float(self.damping[self.least_damped]),
                             "frequency_hz": float(self.frequency_hz[self.least_damped]),
                             "participation": {k: float(v) for k, v in self.participation.items()}},
            "eigenvalues": [[float(z.real), float(z.imag)] for z in self.eigenvalues],
            "damping": [None if not np.isfinite(d) else float(d) for d in self.damping],
        }


def modal_analysis(cs, x=None, plant: Mapping[str, float] | None = None, A: np.ndarray | None = None,
                   zero_tol: float = 1e-9) -> ModalAnalysis:
    """Eigenvalues, damping ratios and the least damped mode of one closed loop."""
    if A is None:
        A = state_matrix(cs, x, plant)
    A = np.asarray(A, dtype=float)
    if not np.all(np.isfinite(A)):
        rows = np.flatnonzero(~np.all(np.isfinite(A), axis=1))
        names = getattr(cs, "state_names", None) or [f"x{i}" for i in range(A.shape[0])]
        bad = ", ".join(str(names[i]) for i in rows[:6]) + (" ..." if rows.size > 6 else "")
        raise ParameterError(f"the closed-loop state matrix is not finite in the equations of {bad}: a "
                             "time constant of 0 (1/T) or a value that overflows; give finite, non-zero "
                             "time constants (an IPFC's T is in [0.02, 2] s when tuned)")
    with np.errstate(all="ignore"):
        w, V = np.linalg.eig(A)
    if not np.all(np.isfinite(w)):
        raise ParameterError("the closed loop's eigenvalues overflow (entries of the state matrix up to "
                             f"{float(np.abs(A).max()):.3g}); give parameters of a physical size")
    scale = max(1.0, float(np.abs(A).max()))
    zero = np.abs(w) <= zero_tol * scale
    mag = np.abs(w)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(zero, np.nan, -w.real / np.where(zero, 1.0, mag))
    key = np.where(zero, np.inf, zeta)
    order = np.lexsort((-np.abs(w.imag), key))
    w, V, zeta, zero = w[order], V[:, order], zeta[order], zero[order]
    nz = np.flatnonzero(~zero)
    least = int(nz[0]) if nz.size else 0
    stable = bool(np.all(w.real[~zero] < 0.0))
    # participation factors p_k = |v_k w_k| of the least damped mode (left x right eigenvector)
    try:
        Wl = np.linalg.inv(V)
        p = np.abs(V[:, least] * Wl[least, :])
        p = p / p.sum() if p.sum() > 0 else p
    except np.linalg.LinAlgError:
        p = np.abs(V[:, least]) / np.abs(V[:, least]).sum()
    names = cs.state_names
    part = {names[i]: float(p[i]) for i in np.argsort(-p)[:5]}
    return ModalAnalysis(w, zeta, np.abs(w.imag) / (2 * np.pi), zero, stable, least, part)


def to_statespace(cs, x=None, plant: Mapping[str, float] | None = None,
                  outputs: Sequence[str] | None = None, inputs: Sequence[str] | None = None,
                  open_loop: bool = False):
    """The loop as a python-control ``StateSpace`` (load inputs -> signals).

    Parameters
    ----------
    outputs : list of str, optional
        Signal names (default: every signal, ``cs.signal_names``).
    inputs : list of str, optional
        Load names ``PL1..`` and source series ``<source>.w`` (default: all of them; with
        ``open_loop`` also the applied AGC signals ``u1..``).
    open_loop : bool
        Cut the loop at the applied AGC signals (see :func:`linearize`): e.g. the loop
        transfer of a one-area system is ``-G`` with ``G = ss(..., inputs=["u1"],
        outputs=["uc1"])`` and ``control.root_locus(-G)`` sweeps a gain in the loop.

    Notes
    -----
    Needs the optional extra ``control`` (``pip install agclab[control]``).  Names keep
    agclab's spelling with ``.`` replaced by ``_`` (``area1.int`` becomes ``area1_int``,
    ``Pm1.1`` becomes ``Pm1_1``, ``wind1.w`` becomes ``wind1_w``): python-control allows
    no dots in names.
    """
    try:
        import control
    except ImportError:  # pragma: no cover - depends on the environment
        raise OptionError("to_statespace needs python-control: pip install 'agclab[control]'") from None
    lm = linearize(cs, x, plant, open_loop=open_loop)
    outs = list(lm.output_names if outputs is None else outputs)
    ins = list(lm.input_names if inputs is None else inputs)
    for o in outs:
        if o not in lm.output_names:
            raise OptionError(f"unknown output {o!r}; have {', '.join(lm.output_names)}")
    for i in ins:
        if i not in lm.input_names:
            raise OptionError(f"unknown input {i!r}; have {', '.join(lm.input_names)}")
    oi = [lm.output_names.index(o) for o in outs]
    ii = [lm.input_names.index(i) for i in ins]
    def safe(names):  # python-control does not allow '.' in signal names
        return [s.replace(".", "_") for s in names]

    return control.ss(lm.A[0], lm.E[0][:, ii], lm.C[0][oi, :], lm.D[0][np.ix_(oi, ii)],
                      states=safe(lm.state_names), inputs=safe(ins), outputs=safe(outs),
                      name=f"{cs.system.name} closed loop")
