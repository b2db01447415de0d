r"""Particle swarm optimisation (global-best topology) on a batched objective.

Two variants (spec section 5; the paper gives no PSO settings):

``PSOVariant.INERTIA`` (Shi and Eberhart 1998)
    inertia falling linearly, :math:`w_g = w_0 - (w_0 - w_1)\,(g - 1)/(G - 1)` from
    :math:`w_0 = 0.9` at the first iteration to :math:`w_1 = 0.4` at the last,
    :math:`c_1 = c_2 = 2`, velocity clamp :math:`|v_j| \le 0.2\,(u_j - l_j)`.
``PSOVariant.CONSTRICTION`` (Clerc and Kennedy 2002)
    :math:`\chi = 0.7298`, :math:`\chi\varphi_{1,2} = 1.49618`, written as a constant
    inertia :math:`w = 0.7298` with :math:`c_1 = c_2 = 1.49618`; clamp
    :math:`|v_j| \le u_j - l_j`.

Update (one iteration, all particles at once)
---------------------------------------------

.. math::

    v &\leftarrow \operatorname{clamp}_{[-v_{max}, v_{max}]}\big(w\,v + c_1 r_1 \odot (p - x)
          + c_2 r_2 \odot (g - x)\big), \qquad r_{1,2} \sim U(0,1)^{S \times D} \\
    x &\leftarrow x + v,

where :math:`p` are the personal bests and :math:`g` the swarm's best.  Positions that
leave the bounds are handled by ``bounds``: ``CLIP`` (default, absorbing wall: the
component is clipped and its velocity set to 0), ``REFLECT`` (mirrored as in DE and the
velocity component negated) or ``RANDOM`` (re-drawn uniformly, velocity 0).  Then
:math:`p_i \leftarrow x_i` where :math:`f(x_i) < f(p_i)` or :math:`f(p_i) = +\infty`
(a particle that has never been feasible follows its own position instead of being
anchored to a meaningless point), with :math:`f(p_i)` as the early-termination
threshold of particle i.

Initialisation: positions uniform in the bounds, velocities zero (Engelbrecht 2012).

Random stream per iteration: ``random((S, D))`` for :math:`r_1`, then for :math:`r_2`,
then ``random((S, D))`` for ``RANDOM`` bound handling only.

Evaluation count: exactly :math:`S + S \cdot G` (5050 with S = 50, G = 100); with an
evaluation budget E the last iteration evaluates only its first ``E - evaluations``
particles, giving :math:`\min(E, S\,(G + 1))`.  The history median is that of the
personal bests (always exact values).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Generator, Sequence

import numpy as np

from agclab.tuning.base import (
    BoundHandling,
    ProgressCallback,
    TuningError,
    apply_bounds,
)
from agclab.tuning.de import _finite
from agclab.tuning.driver import PopulationSearch, run_steps, population_steps
from agclab.tuning.optimizer import GenerationSettings, _is_int
from agclab.tuning.result import Optimizer, RunResult

__all__ = [
    "PSOVariant",
    "PSOSettings",
    "particle_swarm",
    "pso_steps",
    "inertia_weight",
    "pso_velocity",
    "pso_position",
    "pso_equation",
]


class PSOVariant(enum.Enum):
    """Inertia-weight or constriction PSO."""

    INERTIA = "inertia"
    CONSTRICTION = "constriction"


_DEFAULTS = {
    PSOVariant.INERTIA: dict(w_start=0.9, w_end=0.4, c1=2.0, c2=2.0, vmax_fraction=0.2),
    PSOVariant.CONSTRICTION: dict(w_start=0.7298, w_end=0.7298, c1=1.49618, c2=1.49618, vmax_fraction=1.0),
}


@dataclass(frozen=True)
class PSOSettings(GenerationSettings):
    """Settings of a PSO run (family ``"pso"``).  Coefficients left at None take the
    variant's defaults.

    Parameters
    ----------
    swarm_size : int
        S, the number of particles (>= 2).
    generations : int
        G, the iteration budget (>= 0).
    variant : PSOVariant
        Inertia (0.9 -> 0.4, c = 2) or constriction (0.7298, c = 1.49618).
    w_start, w_end : float, optional
        Inertia at the first and last iteration (equal for constriction).
    c1, c2 : float, optional
        Cognitive and social coefficients.
    vmax_fraction : float, optional
        Velocity clamp as a fraction of each variable's range.
    bounds : BoundHandling
        CLIP (absorbing), REFLECT or RANDOM.
    max_evaluations : int or None
        Evaluation budget (>= swarm_size).
    target : float or None
        Stop once the best objective is at or below this value.
    """

    graded_infeasibility: ClassVar[bool] = False  # +inf for a diverged candidate (see OptimizerSettings)

    swarm_size: int = 50
    generations: int = 100
    variant: PSOVariant = PSOVariant.INERTIA
    w_start: float | None = None
    w_end: float | None = None
    c1: float | None = None
    c2: float | None = None
    vmax_fraction: float | None = None
    bounds: BoundHandling = BoundHandling.CLIP
    max_evaluations: int | None = None
    target: float | None = None

    family: ClassVar[str] = Optimizer.PSO.value
    population_field: ClassVar[str] = "swarm_size"

    def __post_init__(self) -> None:
        if not isinstance(self.variant, PSOVariant):
            raise TuningError(f"variant: {self.variant!r} is not a PSOVariant")
        if not isinstance(self.bounds, BoundHandling) or self.bounds is BoundHandling.BOUNCE_BACK:
            raise TuningError(f"bounds: {self.bounds!r}; PSO allows clip, reflect or random")
        for k, v in _DEFAULTS[self.variant].items():
            if getattr(self, k) is None:
                object.__setattr__(self, k, v)
            elif not _finite(getattr(self, k)):
                raise TuningError(f"{k}: {getattr(self, k)!r}; need a finite number")
            else:
                object.__setattr__(self, k, float(getattr(self, k)))
        if not _is_int(self.swarm_size) or self.swarm_size < 2:
            raise TuningError(f"swarm_size: {self.swarm_size!r}; need an integer >= 2")
        if not _is_int(self.generations) or self.generations < 0:
            raise TuningError(f"generations: {self.generations!r}; need an integer >= 0")
        if self.c1 < 0 or self.c2 < 0:
            raise TuningError(f"c1, c2: {self.c1}, {self.c2}; need numbers >= 0")
        if not self.vmax_fraction > 0:
            raise TuningError(f"vmax_fraction: {self.vmax_fraction}; need a number > 0")
        self.check_budget()

    @property
    def pop_size(self) -> int:
        """Alias of ``swarm_size`` (the population of one iteration)."""
        return self.swarm_size

    def steps(self, lower: Any, upper: Any, *, seed: int | np.random.Generator | None = None,
              names: Sequence[str] | None = None, callback: ProgressCallback | None = None):
        """:func:`pso_steps` with these settings (the :class:`OptimizerSettings` protocol)."""
        return pso_steps(lower, upper, self, seed=seed, names=names, callback=callback)


# --------------------------------------------------------------------------- pure rules


def inertia_weight(g: int, G: int, w_start: float = 0.9, w_end: float = 0.4) -> float:
    r"""Linearly decreasing inertia :math:`w_g = w_0 - (w_0 - w_1)(g - 1)/(G - 1)`,
    g = 1 .. G (``w_start`` when G = 1)."""
    if G <= 1:
        return float(w_start)
    t = min(max((g - 1) / (G - 1), 0.0), 1.0)
    return float(w_start - (w_start - w_end) * t)


def pso_velocity(
    V: np.ndarray,
    X: np.ndarray,
    pbest: np.ndarray,
    gbest: np.ndarray,
    w: float,
    c1: float,
    c2: float,
    r1: np.ndarray,
    r2: np.ndarray,
    vmax: np.ndarray | None = None,
) -> np.ndarray:
    r"""New velocities (pure):
    :math:`\operatorname{clamp}(w v + c_1 r_1 (p - x) + c_2 r_2 (g - x), \pm v_{max})`.

    Parameters
    ----------
    V, X, pbest : ndarray, shape (S, D)
    gbest : ndarray, shape (D,)
    w, c1, c2 : float
    r1, r2 : ndarray, shape (S, D)
        Uniform numbers in [0, 1).
    vmax : ndarray, shape (D,), optional
        Clamp; none when omitted.
    """
    Vn = w * V + c1 * r1 * (pbest - X) + c2 * r2 * (gbest[None, :] - X)
    if vmax is not None:
        Vn = np.clip(Vn, -vmax, vmax)
    return Vn


def pso_position(
    X: np.ndarray,
    V: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    mode: BoundHandling = BoundHandling.CLIP,
    u: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Move the particles and repair the bounds (pure).

    Returns
    -------
    X_new, V_new : ndarray, shape (S, D)
        New positions (inside the bounds) and velocities after the wall rule:
        CLIP zeroes, REFLECT negates and RANDOM zeroes the velocity of every component
        that hit a bound.
    """
    Xn = X + V
    out = (Xn < lower) | (Xn > upper)
    if not out.any():
        return Xn, V.copy()
    if mode is BoundHandling.CLIP:
        return np.clip(Xn, lower, upper), np.where(out, 0.0, V)
    if mode is BoundHandling.REFLECT:
        return apply_bounds(Xn, lower, upper, mode), np.where(out, -V, V)
    if mode is BoundHandling.RANDOM:
        return apply_bounds(Xn, lower, upper, mode, u=u), np.where(out, 0.0, V)
    raise TuningError(f"PSO cannot use bound handling {mode!r}")


# --------------------------------------------------------------------------- run


def particle_swarm(objective: Callable[..., Any], lower: Any, upper: Any,
                   settings: PSOSettings | None = None, **options: Any) -> RunResult:
    """Minimise a batched objective with particle swarm optimisation.

    :func:`~agclab.tuning.driver.run_steps` of :func:`pso_steps`; the parameters are those
    of :func:`agclab.tuning.de.differential_evolution`, with :class:`PSOSettings`.

    Returns
    -------
    RunResult
    """
    return run_steps(pso_steps, objective, lower, upper, settings, **options)


def pso_steps(lower: Any, upper: Any, settings: PSOSettings | None = None, *, init: Any = None,
              **options: Any) -> Generator[tuple[np.ndarray, np.ndarray | None], np.ndarray, RunResult]:
    """PSO as an ask/tell generator (what :func:`particle_swarm` runs); the protocol of
    :func:`agclab.tuning.de.de_steps` (thresholds: the particles' personal bests)."""
    s = settings if settings is not None else PSOSettings()
    return (yield from population_steps(lambda rng, lo, hi: _PSOSearch(rng, lo, hi, s, init), Optimizer.PSO, s,
                                        lower, upper, **options))


def pso_equation(rng: np.random.Generator, X: np.ndarray, V: np.ndarray, P: np.ndarray,
                 fP: np.ndarray, g: int, lo: np.ndarray, hi: np.ndarray,
                 settings: PSOSettings) -> tuple[np.ndarray, np.ndarray]:
    """One iteration's move of the swarm: the new positions and velocities (iteration ``g``).

    Draws from ``rng`` in the documented order (module docstring): :math:`r_1`, :math:`r_2`,
    then the ``RANDOM`` bound-handling uniforms.
    """
    s = settings
    S, D = X.shape
    w = inertia_weight(g, s.generations, s.w_start, s.w_end)
    r1 = rng.random((S, D))
    r2 = rng.random((S, D))
    gb = P[int(np.argmin(fP))]
    V = pso_velocity(V, X, P, gb, w, s.c1, s.c2, r1, r2, s.vmax_fraction * (hi - lo))
    u = rng.random((S, D)) if s.bounds is BoundHandling.RANDOM else None
    return pso_position(X, V, lo, hi, s.bounds, u)


class _PSOSearch(PopulationSearch):
    """PSO's update maths for the generation driver: moved particles with their personal
    bests as thresholds; a personal best follows its particle where it improves (or has
    never been feasible)."""

    def __init__(self, rng, lo, hi, settings: PSOSettings, init):
        super().__init__(rng, lo, hi, settings.swarm_size, init)
        self.s = settings
        self.V = np.zeros(self.X.shape)

    def start(self, f):
        self.P, self.fP = self.X.copy(), f.copy()

    def trials(self, g):
        self.X, self.V = pso_equation(self.rng, self.X, self.V, self.P, self.fP, g, self.lo, self.hi, self.s)
        return self.X, self.fP

    def accept(self, X, f):
        n = f.shape[0]
        imp = np.flatnonzero((f < self.fP[:n]) | np.isinf(self.fP[:n]))
        self.P[imp] = X[imp]
        self.fP[imp] = f[imp]

    def kept(self):
        return self.P, self.fP
