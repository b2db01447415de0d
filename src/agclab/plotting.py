"""Figures of agclab (matplotlib, imported lazily, Agg backend).

Every function returns a :class:`matplotlib.figure.Figure` (built without pyplot's
global state, so it is safe in worker processes and tests) and, given ``path``, also
saves it.  :func:`save_figure` writes PNG and SVG side by side; :func:`save_figures` (and a
report's :class:`FigureSet`) saves many, on two cores where there are two.

Colours: one colour per controller throughout a report (:data:`CONTROLLER_COLORS`,
keyed by the reproduce study's configuration keys); signals of one controller are told
apart by line style (area 1 solid, area 2 dashed, area 3 dotted).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .report.doc import FigureRef
from .units import Units

__all__ = [
    "minute_series_plot",
    "baal_plot",
    "l10_plot",
    "CONTROLLER_COLORS",
    "OBJECTIVE_COLORS",
    "SIGNAL_UNITS",
    "color_for",
    "signal_label",
    "save_figure",
    "save_figures",
    "FigureSet",
    "response_plot",
    "overlay_plot",
    "convergence_plot",
    "metric_bars",
    "load_patterns_plot",
    "scenario_plot",
    "runs_boxplot",
]

#: One colour per controller configuration (reproduce study keys), used by every figure.
CONTROLLER_COLORS = {
    "de-i": "#1f77b4",       # blue
    "de-pi": "#ff7f0e",      # orange
    "pso-pid": "#2ca02c",    # green
    "de-fpid": "#d62728",    # red
    "de-pid": "#9467bd",     # purple
    "de-fpid-iae": "#8c564b",
    "de-fpid-itse": "#e377c2",
    "de-fpid-ise": "#17becf",
    "none": "#7f7f7f",       # grey
}
#: Colours of the FPID tuned under each objective (figures that compare objectives).
OBJECTIVE_COLORS = {"itae": "#d62728", "iae": "#8c564b", "itse": "#e377c2", "ise": "#17becf"}

_FALLBACK = ["#bcbd22", "#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173"]
_AREA_STYLES = ["-", "--", ":", "-."]

#: Unit of each signal family (by name prefix).
SIGNAL_UNITS = {"df": "Hz", "ace": "pu", "P": "pu", "Ptie": "pu", "u": "pu", "ipfc": "pu", "PL": "pu"}


def _mpl():
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    return Figure


def color_for(key: str, index: int = 0) -> str:
    """The colour of a controller configuration (a fallback palette for unknown keys)."""
    return CONTROLLER_COLORS.get(key) or _FALLBACK[index % len(_FALLBACK)]


def _unit(name: str) -> str:
    for pre in ("Ptie", "ipfc", "ace", "df", "PL", "P", "u"):
        if name.startswith(pre):
            return SIGNAL_UNITS[pre]
    return ""


def signal_label(name: str) -> str:
    """Axis label of a signal, with its unit: ``df1`` -> ``Δf1 (Hz)``."""
    if name.startswith("df"):
        base = f"Δf{name[2:]}"
    elif name.startswith("ace"):
        base = f"ACE{name[3:]}"
    elif name.startswith("Ptie"):
        base = f"ΔPtie{name[4:]}"
    elif name.startswith("P") and name[1:].isdigit():
        base = f"ΔP{name[1:]} (tie {name[1]}-{name[2]})" if len(name) == 3 else f"ΔP{name[1:]}"
    elif name.startswith("PL"):
        base = f"ΔPL{name[2:]}"
    else:
        base = name
    u = _unit(name)
    return f"{base} ({u})" if u else base


def save_figure(fig, base: str | Path, formats: Sequence[str] = ("png", "svg"), dpi: int = 110) -> list[Path]:
    """Save ``fig`` as ``base.png``, ``base.svg`` ...; returns the paths written.

    The files carry no date or software version, and the SVG's element ids are hashed
    with a fixed salt (matplotlib's ``svg.hashsalt``, else a random one per element), so
    the same figure gives the same bytes in any process.
    """
    import matplotlib

    from ._io import atomic_path, make_out_dir

    base = Path(base)
    make_out_dir(base.parent, "figure folder")
    out = []
    for fmt in formats:
        p = base.with_suffix("." + fmt)
        kw = {"metadata": {"Date": None}} if fmt == "svg" else {"metadata": {"Software": None}} if fmt == "png" else {}
        with atomic_path(p) as tmp, matplotlib.rc_context({"svg.hashsalt": "agclab"}):  # never a half-written figure
            fig.savefig(tmp, format=fmt, dpi=dpi, bbox_inches="tight", **kw)
        out.append(p)
    return out


def _figure_processes(n: int) -> int:
    """Processes :func:`save_figures` uses by default for ``n`` figures: 2 on Linux with two
    cores or more and at least 4 figures, else 1."""
    from ._resources import usable_cores

    if n < 4 or not sys.platform.startswith("linux"):
        return 1
    return 2 if usable_cores() >= 2 else 1


def _save_in_child(items, formats, dpi) -> None:
    """A forked child's share of :func:`save_figures`; exits 0 when every file is written."""
    import signal

    try:  # the parent's stop signals and their wake-up pipe are the parent's, not this child's
        signal.set_wakeup_fd(-1)
        for s_ in (signal.SIGTERM, signal.SIGINT):
            signal.signal(s_, signal.SIG_DFL)
    except (ValueError, OSError):  # pragma: no cover - not the main thread
        pass
    try:
        for fig, base in items:
            save_figure(fig, base, formats=formats, dpi=dpi)
    except BaseException:  # the parent saves this share again (atomic files: none half-written)
        os._exit(1)
    os._exit(0)


def save_figures(items: Sequence[tuple], formats: Sequence[str] = ("png", "svg"), dpi: int = 110,
                 processes: int | None = None) -> None:
    """Save many figures, ``items`` a sequence of ``(fig, base)`` as :func:`save_figure` takes.

    Saving is most of a report's figure time (drawing each figure for its tight bounding box
    and again for each format), and it is independent per figure: with ``processes = 2``
    (the default on Linux with two cores or more and at least 4 figures) a forked child
    saves every second figure while this process saves the others.  The child inherits the
    built figures (nothing is pickled), exits with its parent (:func:`agclab._procs.run_child`)
    and writes the same bytes this process would; if it fails, this process saves its share
    too, so every figure is written either way.

    Parameters
    ----------
    items : sequence of (Figure, path)
    formats : sequence of str
    dpi : int
    processes : int, optional
        1 saves everything here; 2 splits the figures with one forked child.
    """
    items = list(items)
    n = _figure_processes(len(items)) if processes is None else max(1, int(processes))
    if n < 2 or len(items) < 2:
        for fig, base in items:
            save_figure(fig, base, formats=formats, dpi=dpi)
        return
    import multiprocessing as mp

    from ._procs import run_child

    mine, theirs = items[0::2], items[1::2]
    child = mp.get_context("fork").Process(
        target=run_child, args=(os.getpid(), _save_in_child, theirs, tuple(formats), dpi), daemon=True)
    child.start()
    try:
        for fig, base in mine:
            save_figure(fig, base, formats=formats, dpi=dpi)
    except BaseException:
        child.kill()
        child.join()
        raise
    child.join()
    if child.exitcode != 0:
        for fig, base in theirs:
            save_figure(fig, base, formats=formats, dpi=dpi)


class FigureSet:
    """The figures of a report, added as they are built and saved together.

    ``add(fid, title, caption, fig)`` keeps the figure for ``<root>/figures/<fid>.<format>``;
    :meth:`save` writes them all (:func:`save_figures`) and returns the report's
    :class:`~agclab.report.doc.FigureRef` by id, in the order they were added.
    """

    def __init__(self, root: str | Path, formats: Sequence[str] = ("png", "svg")):
        self.root = Path(root)
        self.formats = tuple(formats)
        self.items: list[tuple] = []
        self.refs: dict = {}

    def add(self, fid: str, title: str, caption: str, fig) -> None:
        self.items.append((fig, self.root / "figures" / fid))
        self.refs[fid] = FigureRef(fid, title, caption)

    def save(self, processes: int | None = None) -> dict:
        save_figures(self.items, self.formats, processes=processes)
        return dict(self.refs)


def _finish(fig, path):
    if path is not None:
        p = Path(path)
        if p.suffix:
            from ._io import atomic_path

            with atomic_path(p) as tmp:
                fig.savefig(tmp, format=p.suffix.lstrip(".").lower(), dpi=110, bbox_inches="tight")
        else:
            save_figure(fig, p)
    return fig


def _thin(t: np.ndarray, max_points: int = 2600) -> slice:
    step = max(1, int(np.ceil(t.size / max_points)))
    return slice(None, None, step)


# --------------------------------------------------------------------------- trajectories


def response_plot(result, candidates: Sequence[int] | None = None, *, labels: Sequence[str] | None = None,
                  colors: Sequence[str] | None = None, groups: Sequence[str] = ("df", "tie", "ace"),
                  title: str | None = None, show_load: bool = False, path: str | Path | None = None,
                  units: Units | str = Units.PU):
    """Frequency deviations, tie-line flows and ACE of a :class:`~agclab.TrajectoryResult`.

    One panel per group (``"df"``: Δf_i in Hz, ``"tie"``: line flows ΔP_ij in pu,
    ``"ace"``: ACE_i in pu, ``"u"``: AGC signals, ``"load"``: the load disturbance,
    ``"storage"`` / ``"sources"``: the power each storage device / renewable source injects);
    within a panel the colour tells the candidate and the line style the area or line.

    Parameters
    ----------
    result : TrajectoryResult
    candidates : sequence of int, optional
        Which candidates (columns) to draw (default: all).
    labels, colors : sequence of str, optional
        Legend label and colour per drawn candidate.
    groups : sequence of str
        Panels, top to bottom.
    title : str, optional
    show_load : bool
        Add a panel with the load disturbance at the bottom.
    path : path, optional
        Save there (with a suffix: that format; without: PNG and SVG).
    units : Units or {"pu", "mw"}
        Power signals in pu of their rating (default) or in MW from each area's rating
        (:mod:`agclab.units`); frequencies are in Hz either way.

    Returns
    -------
    matplotlib.figure.Figure
    """
    units = Units.parse(units)
    Figure = _mpl()
    names = list(result.signal_names)
    if units is Units.PU:
        scale = {n: 1.0 for n in names}
        pl_scale = np.ones(result.load.n_areas)
    else:
        su = result._units_table()
        scale = {n: su[n].scale(units) for n in names}
        pl_scale = np.array([su[f"PL{i + 1}"].scale(units) for i in range(result.load.n_areas)])
    P = result.data.shape[2]
    cand = list(range(P)) if candidates is None else list(candidates)
    labels = list(labels) if labels is not None else [f"candidate {k}" if P > 1 else "" for k in cand]
    colors = list(colors) if colors is not None else [_FALLBACK[0] if P == 1 else f"C{j}" for j in range(len(cand))]
    if P == 1 and candidates is None and colors == [_FALLBACK[0]]:
        colors = ["C0"]
    groups = list(groups) + (["load"] if show_load and "load" not in groups else [])
    fam = {
        "df": [n for n in names if n.startswith("df")],
        "tie": [n for n in names if n.startswith("P") and n[1:].isdigit()],
        "ace": [n for n in names if n.startswith("ace")],
        "u": [n for n in names if n.startswith("u") and n[1:].isdigit()],
        "ptie": [n for n in names if n.startswith("Ptie")],
        "storage": [n for n in getattr(result, "meta", {}).get("storage", []) if n in names],
        "sources": [n for n in getattr(result, "meta", {}).get("sources", []) if n in names],
    }
    ylab = {"df": "Δf (Hz)", "tie": "ΔP tie (pu)", "ace": "ACE (pu)", "u": "AGC signal u (pu)",
            "ptie": "ΔPtie (pu)", "load": "ΔPL (pu)", "storage": "storage P (pu)",
            "sources": "renewables ΔP (pu)"}
    if units is Units.MW:
        ylab = {k: v.replace("(pu)", "(MW)") for k, v in ylab.items()}
    fig = Figure(figsize=(8.0, 2.3 * len(groups) + 0.6))
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    t = np.asarray(result.t)
    sl = _thin(t)
    for ax, g in zip(axes, groups):
        if g == "load":
            pl = result.load_signal() * pl_scale
            for i in range(pl.shape[1]):
                ax.step(t[sl], pl[sl, i], where="post", color="0.3", ls=_AREA_STYLES[i % 4], lw=1.2,
                        label=f"ΔPL{i + 1}")
        else:
            for j, c in enumerate(cand):
                for s, sig in enumerate(fam.get(g, [])):
                    y = result[sig][:, c] * scale[sig]
                    lab = sig if not labels[j] else f"{labels[j]}: {sig}"
                    ax.plot(t[sl], y[sl], color=colors[j], ls=_AREA_STYLES[s % 4], lw=1.2, label=lab)
        ax.set_ylabel(ylab.get(g, g))
        ax.grid(True, alpha=0.3)
        ax.axhline(0.0, color="0.6", lw=0.6)
        h, _ = ax.get_legend_handles_labels()
        if h:
            ax.legend(fontsize=7, ncol=3 if len(h) > 3 else 1, loc="best")
    axes[-1].set_xlabel("time (s)")
    if title:
        axes[0].set_title(title)
    fig.tight_layout()
    return _finish(fig, path)


def overlay_plot(t: np.ndarray, curves: Sequence[Mapping], *, ylabel: str, title: str | None = None,
                 inset: bool = True, tail_from: float = 10.0, path: str | Path | None = None):
    """One signal of several controllers overlaid (the paper's Figures 5-10).

    ``curves``: mappings with ``y`` (N,), ``label``, ``color`` and optionally ``ls``.
    With ``inset`` (default) a second panel below zooms on the tail (t >= ``tail_from``),
    where the settling happens at a much smaller scale than the first swing.
    """
    Figure = _mpl()
    t = np.asarray(t)
    sl = _thin(t)
    finite = [c for c in curves if np.all(np.isfinite(np.asarray(c["y"])))]
    two = inset and bool(finite)
    fig = Figure(figsize=(7.5, 5.6 if two else 4.0))
    axes = fig.subplots(2, 1, gridspec_kw={"height_ratios": [3, 2]}) if two else [fig.subplots()]
    ax = axes[0]
    for c in curves:
        ax.plot(t[sl], np.asarray(c["y"])[sl], color=c["color"], ls=c.get("ls", "-"), lw=1.4, label=c["label"])
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    if title:
        ax.set_title(title, fontsize=10)
    if two:
        ax2 = axes[1]
        k = t >= tail_from
        for c in finite:
            ax2.plot(t[k][::2], np.asarray(c["y"])[k][::2], color=c["color"], ls=c.get("ls", "-"), lw=1.2)
        ax2.axhline(0.0, color="0.6", lw=0.6)
        ax2.set_xlabel("time (s)")
        ax2.set_ylabel(ylabel)
        ax2.set_title(f"zoom: t >= {tail_from:g} s", fontsize=8)
        ax2.grid(True, alpha=0.3)
        ax2.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    fig.tight_layout()
    return _finish(fig, path)


# --------------------------------------------------------------------------- runs


def convergence_plot(series: Sequence[Mapping], *, ylabel: str = "best ITAE so far",
                     title: str | None = None, log: bool = True, path: str | Path | None = None,
                     xlabel: str = "generation"):
    """Best-so-far objective against generation: median over runs with the spread (Figure 11).

    ``series``: mappings with ``label``, ``color``, ``generations`` (G+1,), ``median``,
    ``lo`` and ``hi`` (the band, e.g. min and max over runs), and optionally ``q25``/``q75``
    (a darker inner band).  ``generations`` may hold any x values (e.g. evaluations, with
    ``xlabel="evaluations"``); ``lo``/``hi`` may be None for no light band.
    """
    Figure = _mpl()
    fig = Figure(figsize=(7.5, 4.5))
    ax = fig.subplots()
    for s in series:
        g = np.asarray(s["generations"], dtype=float)
        med = np.asarray(s["median"], dtype=float)
        ok = np.isfinite(med)
        if not ok.any():
            continue
        ax.plot(g[ok], med[ok], color=s["color"], lw=1.8, label=f"{s['label']} (median)")
        if s.get("lo") is not None and s.get("hi") is not None:
            lo = np.asarray(s["lo"], dtype=float)
            hi = np.asarray(s["hi"], dtype=float)
            okb = ok & np.isfinite(lo) & np.isfinite(hi)
            ax.fill_between(g[okb], lo[okb], hi[okb], color=s["color"], alpha=0.15, lw=0)
        if "q25" in s and "q75" in s:
            q25 = np.asarray(s["q25"], dtype=float)
            q75 = np.asarray(s["q75"], dtype=float)
            okq = ok & np.isfinite(q25) & np.isfinite(q75)
            ax.fill_between(g[okq], q25[okq], q75[okq], color=s["color"], alpha=0.3, lw=0)
    drawn = bool(ax.lines)
    if log and drawn:
        ax.set_yscale("log")
    if not drawn:
        ax.text(0.5, 0.5, "no stable run", transform=ax.transAxes, ha="center", va="center")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    if drawn:
        ax.legend(fontsize=8)
    ax.set_title(title or "Convergence: median of the best-so-far over runs; light band min-max, dark band IQR",
                 fontsize=9)
    fig.tight_layout()
    return _finish(fig, path)


def runs_boxplot(samples: Sequence[Mapping], *, ylabel: str = "final ITAE of each run",
                 title: str | None = None, log: bool = True, path: str | Path | None = None):
    """Final objectives of every run per configuration (box plot and the points)."""
    Figure = _mpl()
    fig = Figure(figsize=(7.5, 4.0))
    ax = fig.subplots()
    data, labels, cols, pos = [], [], [], []
    for k, s in enumerate(samples, start=1):
        v = np.asarray(s["values"], dtype=float)
        n_bad = int((~np.isfinite(v)).sum())
        v = v[np.isfinite(v)]
        # every configuration keeps its place; unstable runs are counted in its label
        labels.append(s["label"] if not n_bad else
                      f"{s['label']}\n({'all' if v.size == 0 else n_bad} unstable)")
        if v.size == 0:
            continue
        data.append(v)
        cols.append(s["color"])
        pos.append(k)
    if labels:
        ax.set_xticks(range(1, len(labels) + 1), labels)
        ax.set_xlim(0.4, len(labels) + 0.6)
    if data:
        bp = ax.boxplot(data, positions=pos, patch_artist=True, widths=0.5, showfliers=False,
                        medianprops={"color": "black", "lw": 1.5})
        ax.set_xticks(range(1, len(labels) + 1), labels)
        for patch, c in zip(bp["boxes"], cols):
            patch.set_facecolor(c)
            patch.set_alpha(0.35)
        for k, v, c in zip(pos, data, cols):
            jitter = np.linspace(-0.12, 0.12, v.size) if v.size > 1 else np.zeros(1)
            ax.plot(k + jitter, v, "o", color=c, ms=3)
    if log and data and all(np.all(v > 0) for v in data):  # a log axis needs positive values
        ax.set_yscale("log")
    if not data:
        ax.text(0.5, 0.5, "no stable run", transform=ax.transAxes, ha="center", va="center")
    ax.set_ylabel(ylabel)
    ax.tick_params(axis="x", labelsize=8)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.set_title(title or "Spread of the independent runs", fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)


def metric_bars(signals: Sequence[str], bars: Sequence[Mapping], *, ylabel: str, title: str | None = None,
                path: str | Path | None = None):
    """Grouped bars of one metric per signal and controller (the paper's Figures 12-14).

    ``bars``: mappings with ``label``, ``color``, ``values`` (one per signal, NaN for
    missing) and optionally ``paper`` (the paper's values, drawn as black markers).
    """
    Figure = _mpl()
    fig = Figure(figsize=(8.5, 4.2))
    ax = fig.subplots()
    n = max(1, len(bars))
    w = 0.8 / n
    x = np.arange(len(signals), dtype=float)
    paper_drawn = False
    for j, b in enumerate(bars):
        xs = x - 0.4 + w * (j + 0.5)
        v = np.asarray(b["values"], dtype=float)
        ax.bar(xs, np.where(np.isfinite(v), v, 0.0), width=w * 0.95, color=b["color"], label=b["label"])
        if b.get("paper") is not None:
            pv = np.asarray([np.nan if p is None else p for p in b["paper"]], dtype=float)
            ok = np.isfinite(pv)
            if ok.any():
                ax.plot(xs[ok], pv[ok], marker="_", ls="none", color="black", ms=max(6, 40 * w), mew=2,
                        label=None if paper_drawn else "paper's value")
                paper_drawn = True
    ax.set_xticks(x, [signal_label(s).split(" (")[0] for s in signals], fontsize=9)
    ax.axhline(0.0, color="0.4", lw=0.7)
    ax.set_ylabel(ylabel)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8, ncol=min(5, n + 1), loc="upper center", bbox_to_anchor=(0.5, -0.08), frameon=False)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)


# --------------------------------------------------------------------------- loads


def load_patterns_plot(t: np.ndarray, scenarios: Sequence[Mapping], *, path: str | Path | None = None):
    """The random load patterns (the paper's Figure 15): one panel per scenario.

    ``scenarios``: mappings with ``label`` and ``load`` (N, n_areas) sampled at ``t``.
    """
    Figure = _mpl()
    fig = Figure(figsize=(8.0, 2.0 * len(scenarios) + 0.6))
    axes = fig.subplots(len(scenarios), 1, sharex=True, squeeze=False)[:, 0]
    for ax, sc in zip(axes, scenarios):
        L = np.asarray(sc["load"])
        for i in range(L.shape[1]):
            ax.step(t, L[:, i], where="post", color=("black", "0.35", "0.55")[i % 3], ls=_AREA_STYLES[i % 4],
                    lw=1.3, label=f"area {i + 1}")
        ax.set_ylabel("ΔPL (pu)")
        ax.set_title(sc["label"], fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=3, loc="best")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    return _finish(fig, path)


def scenario_plot(t: np.ndarray, signals: Mapping[str, np.ndarray], *, color: str, label: str,
                  settling: Mapping[str, float] | None = None, paper_settling: Mapping[str, float] | None = None,
                  title: str | None = None, ylabel: str | None = None,
                  load: Mapping[str, np.ndarray] | None = None, path: str | Path | None = None):
    """Several signals of one controller under one scenario (the paper's Figures 16-25).

    ``load``: optional load series (label -> (N,) pu) drawn in light grey on a right axis.

    Area (or line) k is drawn with line style k; measured settling times are marked with
    a vertical tick of the same style, and listed with the paper's in the legend.
    """
    Figure = _mpl()
    fig = Figure(figsize=(7.5, 4.0))
    ax = fig.subplots()
    t = np.asarray(t)
    sl = _thin(t)
    for k, (name, y) in enumerate(signals.items()):
        lab = f"{label}: {signal_label(name).split(' (')[0]}"
        if settling and name in settling and settling[name] is not None:
            lab += f", Ts {settling[name]:.1f} s"
            if paper_settling and paper_settling.get(name) is not None:
                lab += f" (paper {paper_settling[name]:.1f} s)"
        ax.plot(t[sl], np.asarray(y)[sl], color=color, ls=_AREA_STYLES[k % 4], lw=1.3, label=lab)
        if settling and settling.get(name) is not None:
            ax.axvline(settling[name], color=color, ls=_AREA_STYLES[k % 4], lw=0.7, alpha=0.6)
    ax.axhline(0.0, color="0.6", lw=0.6)
    if load:
        axl = ax.twinx()
        for k, (lab, y) in enumerate(load.items()):
            axl.step(t, np.asarray(y), where="post", color=("0.55", "0.7", "0.8")[k % 3], lw=1.0,
                     ls=_AREA_STYLES[k % 4], label=lab, zorder=0)
        axl.set_ylabel("load ΔPL (pu, grey)", color="0.45")
        axl.tick_params(axis="y", colors="0.45", labelsize=8)
        ax.set_zorder(axl.get_zorder() + 1)
        ax.patch.set_visible(False)
    ax.set_xlabel("time (s)")
    first = next(iter(signals), "")
    ax.set_ylabel(ylabel or signal_label(first).split(" ")[0].rstrip("0123456789") + f" ({_unit(first)})")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)


# --------------------------------------------------------------------------- NERC standards


def minute_series_plot(panels: Sequence[Mapping], *, ylabel: str, title: str | None = None,
                       hline: float | None = None, path: str | Path | None = None):
    """Clock-minute series of several configurations, one panel per group.

    ``panels``: mappings with ``title`` and ``curves`` (mappings with ``y``, one value per
    clock minute, ``None``/NaN where missing, ``label``, ``color`` and optionally ``ls``).
    Minute k is drawn at k + 1 (the end of the minute).  ``hline``: a reference level
    (e.g. CF = 1, the level at which CPS1 is 100 %).
    """
    Figure = _mpl()
    fig = Figure(figsize=(7.5, 2.8 * max(1, len(panels)) + 0.6))
    axes = fig.subplots(max(1, len(panels)), 1, sharex=True, squeeze=False)[:, 0]
    for ax, pan in zip(axes, panels):
        for c in pan["curves"]:
            y = np.array([np.nan if v is None else v for v in c["y"]], dtype=float)
            ax.plot(np.arange(1, y.size + 1), y, color=c["color"], ls=c.get("ls", "-"), lw=1.2, marker=".",
                    ms=3, label=c["label"])
        if hline is not None:
            ax.axhline(hline, color="0.3", lw=0.8, ls=":")
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if pan["curves"]:
            ax.legend(fontsize=7, loc="best", ncol=2)
        else:
            ax.text(0.5, 0.5, "no configuration with a score", transform=ax.transAxes, ha="center", va="center")
        ax.set_title(pan.get("title", ""), fontsize=9)
    return _finish_minutes(fig, axes, title, path)


def _finish_minutes(fig, axes, title: str | None, path):
    """The clock-minute figures' x label and title, then :func:`_finish`."""
    axes[-1].set_xlabel("clock minute")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)


def baal_plot(panels: Sequence[Mapping], *, title: str | None = None, path: str | Path | None = None):
    """Clock-minute ACE (MW) against BAAL_low and BAAL_high, one panel per configuration.

    ``panels``: mappings with ``title``, ``color``, ``ace`` (MW per minute), ``low`` and
    ``high`` (MW per minute, ``None`` where the limit does not exist: BAAL_low only while
    frequency is low, BAAL_high only while it is high).  The y axis is linear within the
    ACE's range and logarithmic beyond it (the limits grow without bound as frequency nears
    its schedule).
    """
    Figure = _mpl()
    fig = Figure(figsize=(7.5, 2.8 * max(1, len(panels)) + 0.6))
    axes = fig.subplots(max(1, len(panels)), 1, sharex=True, squeeze=False)[:, 0]
    for ax, pan in zip(axes, panels):
        ace = np.array([np.nan if v is None else v for v in pan["ace"]], dtype=float)
        k = np.arange(1, ace.size + 1)
        ax.plot(k, ace, color=pan["color"], lw=1.3, marker=".", ms=3, label="clock-minute ACE")
        for key, lab, ls in (("low", "BAAL_low", "--"), ("high", "BAAL_high", "-.")):
            lim = np.array([np.nan if v is None else v for v in pan[key]], dtype=float)
            ax.plot(k, lim, color="0.25", ls=ls, lw=1.0, marker="_", label=lab)
        span = float(np.nanmax(np.abs(ace))) if np.isfinite(ace).any() else 1.0
        # linear within the ACE's range, logarithmic beyond: the limits (far larger while
        # frequency is near its schedule) stay on the axis without flattening the ACE
        ax.set_yscale("symlog", linthresh=max(span, 1e-9))
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_ylabel("ACE (MW)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
        ax.set_title(pan.get("title", ""), fontsize=9)
    return _finish_minutes(fig, axes, title, path)


def l10_plot(groups: Sequence[Mapping], *, l10: float, title: str | None = None, path: str | Path | None = None):
    """|clock-ten-minute average ACE| (MW) of several configurations against L10 (MW).

    ``groups``: mappings with ``label``, ``color``, ``marker`` and ``values`` (one
    |average ACE| per ten-minute period); a dashed line at ``l10``.
    """
    Figure = _mpl()
    fig = Figure(figsize=(7.5, 4.0))
    ax = fig.subplots()
    n = max((len(g["values"]) for g in groups), default=0)
    w = 0.8 / max(1, len(groups))
    for j, g in enumerate(groups):
        v = np.array([np.nan if x is None else x for x in g["values"]], dtype=float)
        ax.plot(np.arange(1, v.size + 1) - 0.4 + w * (j + 0.5), v, ls="none", marker=g.get("marker", "o"),
                color=g["color"], label=g["label"])
    ax.axhline(l10, color="0.2", ls="--", lw=1.0, label=f"L10 = {l10:.3g} MW")
    ax.set_xticks(np.arange(1, n + 1))
    ax.set_xlabel("clock-ten-minute period")
    ax.set_ylabel("|10-minute average ACE| (MW)")
    ax.set_yscale("symlog", linthresh=max(l10 / 100.0, 1e-9))
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best", ncol=2)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)
