"""Plots of a multi-objective study's Pareto front (matplotlib imported lazily, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np

__all__ = ["pareto_plot", "save_pareto_plot"]


def _pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps"):
        try:
            matplotlib.use("Agg")
        except Exception:  # pragma: no cover - backend already fixed by the user
            pass
    import matplotlib.pyplot as plt

    return plt


def pareto_plot(front: np.ndarray, names: Sequence[str], knee: int | None = None,
                runs: Sequence[np.ndarray] = (), title: str | None = None):
    """The front of a study, with its knee point marked.

    Parameters
    ----------
    front : array (k, m)
        The combined non-dominated set (m = 2 or 3; more objectives get the pairwise
        panels only).
    names : sequence of str
        The m objective names (axis labels).
    knee : int, optional
        Row of ``front`` to mark as the knee.
    runs : sequence of arrays (k_r, m), optional
        Each run's own front, drawn faintly behind the combined one.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        Two objectives: one scatter of the front (joined in the order of the first
        objective).  Three or more: a 3-D view of the first three (m = 3) and the
        scatter of every pair of objectives (projections of the front, whose points need
        not be mutually non-dominated in a projection).
    """
    plt = _pyplot()
    F = np.asarray(front, dtype=float).reshape(-1, len(names))
    m = F.shape[1]
    labels = [n.upper() + (" (%)" if n == "cps1" else "") for n in names]
    pairs = [(i, j) for i in range(m) for j in range(i + 1, m)]

    def scatter(ax, i, j, line=False):
        for r, Fr in enumerate(runs):
            Fr = np.asarray(Fr, dtype=float).reshape(-1, m)
            ax.scatter(Fr[:, i], Fr[:, j], s=9, color="0.75", alpha=0.7, linewidths=0,
                       label="fronts of the runs" if r == 0 else None)
        if line:
            o = np.argsort(F[:, i], kind="stable")
            ax.plot(F[o, i], F[o, j], color="C0", lw=0.8, alpha=0.6)
        ax.scatter(F[:, i], F[:, j], s=18, color="C0", label=f"Pareto front ({F.shape[0]} points)")
        if knee is not None:
            ax.scatter([F[knee, i]], [F[knee, j]], s=160, marker="*", color="C3", edgecolors="k",
                       linewidths=0.6, zorder=5, label="knee")
        ax.set_xlabel(labels[i])
        ax.set_ylabel(labels[j])
        ax.grid(True, alpha=0.3)

    if m == 2:
        fig, ax = plt.subplots(figsize=(6.4, 4.8))
        scatter(ax, 0, 1, line=True)
        ax.legend(loc="best", fontsize=8)
    else:
        n_panels = len(pairs) + (1 if m == 3 else 0)
        cols = 2 if n_panels <= 4 else 3
        rows = int(np.ceil(n_panels / cols))
        fig = plt.figure(figsize=(5.2 * cols, 4.3 * rows))
        k = 1
        if m == 3:
            ax = fig.add_subplot(rows, cols, k, projection="3d")
            k += 1
            for Fr in runs:
                Fr = np.asarray(Fr, dtype=float).reshape(-1, m)
                ax.scatter(Fr[:, 0], Fr[:, 1], Fr[:, 2], s=6, color="0.75", alpha=0.5)
            ax.scatter(F[:, 0], F[:, 1], F[:, 2], s=14, color="C0")
            if knee is not None:
                ax.scatter([F[knee, 0]], [F[knee, 1]], [F[knee, 2]], s=160, marker="*", color="C3",
                           edgecolors="k", linewidths=0.6)
            ax.set_xlabel(labels[0])
            ax.set_ylabel(labels[1])
            ax.set_zlabel(labels[2])
            ax.set_title("front (3-D)", fontsize=9)
        for n, (i, j) in enumerate(pairs):
            ax = fig.add_subplot(rows, cols, k)
            k += 1
            scatter(ax, i, j)
            ax.set_title(f"{labels[i]} vs {labels[j]} (projection)", fontsize=9)
            if n == 0:
                ax.legend(loc="best", fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def save_pareto_plot(result: Any, out: str | Path, formats: Sequence[str] = ("png", "svg")) -> list[Path]:
    """Write ``OUT/pareto.png`` and ``OUT/pareto.svg`` of a
    :class:`~agclab.tuning.study_result.ParetoStudyResult` (nothing for an empty front).

    Returns
    -------
    list of Path
        The files written.
    """
    names = list(result.objective_names)
    front = result.front
    if not front:
        return []
    F = np.array([[p["objectives"][n] for n in names] for p in front], dtype=float)
    k = result.knee_position
    pr = result.problem
    where = (f"knee from run {front[k]['run']}" if k is not None
             else "no point settles: no knee")
    title = (f"{result.optimizer} on {pr.get('system', '')}: {'+'.join(pr.get('controllers', []))}"
             f"{' + ' + ', '.join(pr['devices']) if pr.get('devices') else ''}\n"
             f"{len(result.runs)} run(s), {result.evaluations:,} evaluations; {where}")
    # each run's own front, in the reported sense (a standards score, cps1, in %: the runs
    # minimised its negative)
    sign = np.array([-1.0 if pr.get("standards") and n == "cps1" else 1.0 for n in names])
    runs = [np.asarray(r.F, dtype=float).reshape(-1, len(names)) * sign for r in result.runs]
    fig = pareto_plot(F, names, k, runs=runs if len(result.runs) > 1 else (), title=title)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt in formats:
        p = out / f"pareto.{fmt}"
        fig.savefig(p, dpi=130)
        paths.append(p)
    _pyplot().close(fig)
    return paths
