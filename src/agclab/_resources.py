"""What a request needs against what the machine has: refuse before any work starts.

The machine's cores: :func:`usable_cores`, the one count the simulator's threads, a study's
worker processes and a report's figure processes start from.

Memory is estimated from the shapes of the arrays a request allocates (trajectories
``N x n_signals x P`` doubles, coefficient matrices, Monte Carlo samples, a study's run
histories) and compared with the memory this process may still use: the machine's
available memory (``MemAvailable``), lowered by a cgroup limit where one applies, or the
``AGCLAB_MEMORY_LIMIT`` environment variable (bytes, or a number with ``K``, ``M``,
``G`` or ``T``; ``KiB``/``MiB``/``GiB``/``TiB`` work too).  A request whose estimate
exceeds :data:`FRACTION` of that is refused with a :class:`~agclab.errors.ResourceError`
saying what it would need, what there is, and what to change: the CLI prints it as one
line and exits with status 2, before anything is simulated or written.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

from .errors import ResourceError

__all__ = ["FRACTION", "available_memory", "memory_budget", "require_memory", "fmt_bytes",
           "parse_bytes", "DOUBLE", "usable_cores"]

def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity on Linux, else the machine's count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


#: Bytes of one float64.
DOUBLE = 8
#: A request may use at most this fraction of the available memory (the rest is left to
#: Python, numba, temporaries and the other processes on the machine).
FRACTION = 0.75
#: Requests below this many bytes are not checked unless ``AGCLAB_MEMORY_LIMIT`` is set:
#: reading /proc and the cgroup files costs about 250 us, a tenth of a small population's
#: simulation (a DE generation of I + IPFC), and no machine that runs Python lacks 8 MiB.
SMALL_REQUEST = 8 << 20

_UNITS = {"": 1, "B": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def parse_bytes(text: str) -> int:
    """``"2G"``, ``"512MiB"``, ``"1.5e9"`` -> bytes (binary multiples)."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([KMGT]?)(?:i?B)?\s*", str(text), re.I)
    if not m:
        raise ResourceError(f"AGCLAB_MEMORY_LIMIT: {text!r}; use a number of bytes such as 2G, 512MiB "
                            "or 1500000000")
    v = float(m.group(1)) * _UNITS[m.group(2).upper()]
    if not (math.isfinite(v) and v > 0):
        raise ResourceError(f"AGCLAB_MEMORY_LIMIT: {text!r}; must be a positive size")
    return int(v)


def fmt_bytes(n: float) -> str:
    """A size for people: ``201 GiB``, ``3.2 MiB``."""
    n = float(n)
    for unit, f in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= f:
            v = n / f
            return f"{v:.3g} {unit}" if v < 1000 else f"{v:,.0f} {unit}"
    return f"{n:.0f} B"


def _meminfo_available() -> int | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _cgroup_room() -> int | None:
    """memory.max - memory.current of this process's cgroup (v2), if limited."""
    try:
        rel = Path("/proc/self/cgroup").read_text().strip().splitlines()[0].split(":", 2)[2]
        base = Path("/sys/fs/cgroup") / rel.lstrip("/")
        lim = (base / "memory.max").read_text().strip()
        if lim == "max":
            return None
        return max(0, int(lim) - int((base / "memory.current").read_text().strip()))
    except (OSError, ValueError, IndexError):
        return None


def available_memory() -> int | None:
    """Bytes this process may still allocate (None if the platform does not say)."""
    avail = None
    try:
        import psutil

        avail = int(psutil.virtual_memory().available)
    except Exception:  # psutil is optional (a test dependency)
        avail = _meminfo_available()
    if avail is None:
        try:
            avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            avail = None
    room = _cgroup_room()
    if room is not None:
        avail = room if avail is None else min(avail, room)
    return avail


def memory_budget() -> int | None:
    """The memory a request may use: ``AGCLAB_MEMORY_LIMIT`` if set, else
    :data:`FRACTION` of :func:`available_memory` (None: unknown, nothing is refused)."""
    env = os.environ.get("AGCLAB_MEMORY_LIMIT", "").strip()
    if env:
        return parse_bytes(env)
    avail = available_memory()
    return None if avail is None else int(FRACTION * avail)


def require_memory(nbytes: float, what: str, fix: str) -> None:
    """Refuse (:class:`ResourceError`) a request needing ``nbytes`` beyond the budget.

    Parameters
    ----------
    nbytes : float
        The estimate, bytes (from the shapes of the arrays the request allocates).
    what : str
        The request, for the message (``"the trajectories (5,000,001 steps x 30
        signals x 16 lanes)"``).
    fix : str
        What to change (``"record every k-th step with --stride K, or shorten
        --horizon"``).
    """
    if nbytes < SMALL_REQUEST and not os.environ.get("AGCLAB_MEMORY_LIMIT", "").strip():
        return
    budget = memory_budget()
    if budget is None or not (nbytes > budget):
        return
    src = ("AGCLAB_MEMORY_LIMIT" if os.environ.get("AGCLAB_MEMORY_LIMIT", "").strip()
           else f"{FRACTION:.0%} of the {fmt_bytes(budget / FRACTION)} available")
    raise ResourceError(f"{what} would need about {fmt_bytes(nbytes)} of memory; this machine allows "
                        f"{fmt_bytes(budget)} ({src}); {fix}")


#: Bytes a study keeps per generation of each run: three histories (best, median,
#: evaluations) held as Python floats in the record, again in its RunResult and once
#: more as JSON text when runs.jsonl is written (about 3 x 3 x 24 B, rounded up).
HISTORY_BYTES_PER_GENERATION = 256
#: Bytes per run beyond its histories: the record's other fields, its seed's SeedSequence.
RUN_BYTES = 4096


def study_bytes(runs: int, pop: int, generations: int, dim: int, n_coef: int, group: int,
                plants: int = 1) -> float:
    """Memory of a multi-run study: the run records and, for each of ``group`` runs
    advancing together (a lockstep group, times the worker processes), the optimiser's
    population arrays (about eight copies of ``pop x dim`` doubles) and the simulator's
    coefficients (``2 n_coef`` doubles per candidate and plant)."""
    records = runs * ((generations + 1) * HISTORY_BYTES_PER_GENERATION + RUN_BYTES + 16 * dim)
    population = group * pop * 8.0 * (8 * dim + plants * (2 * n_coef + 8))
    return float(records + population)


def require_study_memory(problem, settings, runs, lockstep=None, workers=None) -> None:
    """Refuse (:class:`ResourceError`) a study whose runs and populations the machine
    cannot hold (from :func:`study_bytes`); arguments that are not numbers are left to
    the study's own validation."""
    pop = getattr(settings, "pop_size", None) or getattr(settings, "swarm_size", None)
    gens = getattr(settings, "generations", None)
    if not all(isinstance(v, int) and not isinstance(v, bool) for v in (pop, gens, runs)):
        return
    try:
        dim = len(problem.lower)
        n_coef = int(problem.compiled.n_coef)
        plants = max(1, len(getattr(problem, "plants", ()) or ()))
    except (AttributeError, TypeError):
        return
    size = lockstep if isinstance(lockstep, int) and lockstep >= 1 else 10
    w = workers if isinstance(workers, int) and workers >= 1 else 1
    group = min(runs, size * w)
    need = study_bytes(runs, pop, gens, dim, n_coef, group, plants)
    require_memory(need, f"a study of {runs:,} runs x population {pop:,} x {gens:,} generations",
                   "ask for fewer --runs, a smaller --pop or fewer --generations (or a smaller --lockstep)")
