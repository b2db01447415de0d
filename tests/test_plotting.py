"""Figures: response_plot (what TrajectoryResult.plot forwards to) and the report's figures
are built, labelled with units, saved as PNG and SVG, and keep one colour per controller."""

from __future__ import annotations

import numpy as np
import pytest

import agclab
from agclab import plotting as pl


@pytest.fixture(scope="module")
def traj():
    from agclab.reproduce.study import Structures

    st = Structures(agclab.load_builtin("seed-paper"), "shared")
    cs, x = st.vector("pi", True, {"area1.KP": 0.1, "area1.KI": 0.3, "area2.KP": 0.1, "area2.KI": 0.3,
                                   "area3.KP": 0.1, "area3.KI": 0.3})
    cs, x0 = st.vector("none", False, {})
    return agclab.simulate_trajectories(cs, np.vstack([x, x0]), agclab.paper_load(agclab.LoadKind.STEP),
                                        horizon=20.0)


def _labels(fig):
    return [(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes]


def test_response_plot_panels_units_and_files(traj, tmp_path):
    fig = traj.plot(labels=["PI", "none"], colors=["C1", "0.5"], show_load=True)
    labs = _labels(fig)
    assert [y for _, y in labs] == ["Δf (Hz)", "ΔP tie (pu)", "ACE (pu)", "ΔPL (pu)"]
    assert labs[-1][0] == "time (s)"
    # two candidates x three signals per panel, colour per candidate
    lines = fig.axes[0].get_lines()
    cols = {ln.get_color() for ln in lines if ln.get_label().startswith(("PI", "none"))}
    assert len(cols) == 2
    paths = pl.save_figure(fig, tmp_path / "resp")
    assert [p.suffix for p in paths] == [".png", ".svg"]
    assert all(p.stat().st_size > 10000 for p in paths)
    assert b"<dc:date>" not in paths[1].read_bytes()  # SVG without a date: same figure, same file
    single = pl.response_plot(traj, candidates=[0], path=tmp_path / "one.png")
    assert (tmp_path / "one.png").exists() and len(single.axes) == 3


def test_controller_colours_are_distinct():
    main = ["de-fpid", "de-pi", "de-i", "pso-pid", "de-pid", "none"]
    cols = [pl.color_for(k) for k in main]
    assert len(set(cols)) == len(cols)
    assert pl.color_for("de-fpid") == pl.CONTROLLER_COLORS["de-fpid"]


def test_signal_labels_carry_units():
    assert pl.signal_label("df2") == "Δf2 (Hz)"
    assert pl.signal_label("ace3") == "ACE3 (pu)"
    assert pl.signal_label("P13").endswith("(pu)")


def test_report_figures_from_synthetic_data(tmp_path):
    t = np.linspace(0, 50, 501)
    curves = [{"y": np.exp(-t / k) * np.sin(t), "label": lab, "color": pl.color_for(key)}
              for k, lab, key in ((2, "FPID", "de-fpid"), (5, "PI", "de-pi"))]
    f1 = pl.overlay_plot(t, curves, ylabel="Δf1 (Hz)")
    assert len(f1.axes) == 2 and f1.axes[0].get_ylabel() == "Δf1 (Hz)"
    g = list(range(11))
    f2 = pl.convergence_plot([{"label": "DE", "color": "r", "generations": g, "median": np.linspace(3, 1, 11),
                               "lo": np.linspace(2, 0.5, 11), "hi": np.linspace(4, 2, 11)}])
    assert f2.axes[0].get_xlabel() == "generation"
    f3 = pl.metric_bars(["df1", "ace1"], [{"label": "FPID", "color": "r", "values": [1.0, np.nan],
                                           "paper": [2.0, None]}], ylabel="settling time (s)")
    assert f3.axes[0].get_ylabel() == "settling time (s)"
    f4 = pl.runs_boxplot([{"label": "DE", "color": "r", "values": [1.0, 2.0, np.inf]}])
    f5 = pl.load_patterns_plot(t, [{"label": "random", "load": np.ones((501, 3))}])
    f6 = pl.scenario_plot(t, {"df1": np.sin(t), "df2": np.cos(t)}, color="r", label="FPID",
                          settling={"df1": 40.0, "df2": None}, paper_settling={"df1": 30.0})
    assert f6.axes[0].get_ylabel() == "Δf (Hz)"
    for k, f in enumerate((f1, f2, f3, f4, f5, f6)):
        pl.save_figure(f, tmp_path / f"f{k}", formats=("png",))
        assert (tmp_path / f"f{k}.png").stat().st_size > 5000


def _figure_set(n):
    """``n`` small, different figures (a line of slope k each)."""
    t = np.linspace(0.0, 10.0, 400)
    return [pl.overlay_plot(t, [{"y": k * np.sin(t), "label": f"k = {k}", "color": "C0"}], ylabel="Δf (Hz)",
                            title=f"figure {k}") for k in range(1, n + 1)]


def _files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_save_figures_on_two_processes_writes_the_bytes_one_process_writes(tmp_path):
    """save_figures with a forked child (every second figure) gives the same files, byte for
    byte, as saving them all here; and an SVG is the same bytes in another process (the
    element ids are hashed with a fixed salt, not a random one)."""
    figs = _figure_set(5)
    one, two = tmp_path / "one", tmp_path / "two"
    pl.save_figures([(f, one / f"fig{i}") for i, f in enumerate(figs)], processes=1)
    pl.save_figures([(f, two / f"fig{i}") for i, f in enumerate(figs)], processes=2)
    a, b = _files(one), _files(two)
    assert sorted(a) == [f"fig{i}.{x}" for i in range(5) for x in ("png", "svg")]
    assert a == b


def test_save_figures_saves_a_failed_childs_share_itself(tmp_path, monkeypatch):
    """If the child cannot save its figures (here it exits 1 at once), this process saves
    them: every figure is written, and the same as saved here."""
    import os

    monkeypatch.setattr(pl, "_save_in_child", lambda *a: os._exit(1))
    figs = _figure_set(4)
    pl.save_figures([(f, tmp_path / "two" / f"fig{i}") for i, f in enumerate(figs)], processes=2)
    pl.save_figures([(f, tmp_path / "one" / f"fig{i}") for i, f in enumerate(figs)], processes=1)
    assert _files(tmp_path / "two") == _files(tmp_path / "one")
    assert len(_files(tmp_path / "two")) == 8


def test_figure_set_keeps_the_order_and_the_references(tmp_path):
    """FigureSet.add keeps each figure's id, title and caption in the order added; save
    writes figures/<id>.png and .svg under the root and returns the references."""
    fs = pl.FigureSet(tmp_path, ("png", "svg"))
    for i, f in enumerate(_figure_set(4)):
        fs.add(f"f{i}", f"Figure {i}", f"caption {i}", f)
    refs = fs.save()
    assert list(refs) == ["f0", "f1", "f2", "f3"]
    assert [(r.title, r.caption, r.png, r.svg) for r in refs.values()] == [
        (f"Figure {i}", f"caption {i}", f"figures/f{i}.png", f"figures/f{i}.svg") for i in range(4)]
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == sorted(
        f"f{i}.{x}" for i in range(4) for x in ("png", "svg"))
