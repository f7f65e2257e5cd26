"""The run plots (hil/plots.py): size, one quantity per axis, every trace in a legend outside
the axes, fin limits, segment boundaries and tolerance bands, the 3D path to scale."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from PIL import Image

import hil.plots as plots
from hil.scenario import load_scenario
from hil.trajectory import Trajectory
from plant_server.model import default_params

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def figures(tmp_path_factory):
    """The seven figures drawn once (kept open for inspection)."""
    rng = np.random.default_rng(20170614)
    tmp_path = tmp_path_factory.mktemp("plots")
    sc = load_scenario(ROOT / "hil" / "scenarios" / "table_7_2.toml")
    dt = 0.5
    n = int(round(sc.duration_s / dt))
    tr = Trajectory.allocate(n, dt)
    t = tr.t
    tr.state[:, 0] = 1.5 * t
    tr.state[:, 1] = 0.2 * t
    tr.state[:, 2] = 5 * np.sin(t / 30.0) ** 2
    tr.state[:, 3:6] = 0.1 * np.sin(t[:, None] / np.array([3.0, 7.0, 11.0]))
    tr.state[:, 6:] = 0.01 * rng.normal(size=(n + 1, 6))
    tr.cmd[:] = 0.1 * rng.normal(size=tr.cmd.shape)
    tr.gamma[:] = tr.cmd
    tr.ref[:] = tr.state[:-1, [6, 2, 5]]
    kept = []
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(plots.plt, "close", lambda fig: kept.append(fig))
        files = plots.write_plots(tr, tmp_path, "test", scenario=sc)
    yield sc, files, {f.name: fig for f, fig in zip(files, kept)}
    for fig in kept:
        plt.close(fig)


def test_size_reads_on_a_laptop(figures):
    _, files, _ = figures
    assert len(files) == 7
    for f in files:
        w, h = Image.open(f).size
        assert w >= 1080 and h >= 700, (f.name, w, h)
    assert Image.open(files[0]).size == (1440, 720)


def _data_lines(ax):
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]


def test_every_trace_in_a_legend_outside_the_axes(figures):
    _, _, figs = figures
    for name, fig in figs.items():
        if name == "fig_7_6_path3d.png":
            continue
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        for ax in fig.axes:
            leg = ax.get_legend()
            assert leg is not None, name
            texts = {t.get_text() for t in leg.get_texts()}
            for ln in _data_lines(ax):
                assert ln.get_label() in texts, (name, ln.get_label())
            # outside: the legend starts right of the axes (it covers no trace)
            assert leg.get_window_extent(r).x0 >= ax.get_window_extent(r).x1, name


def test_roll_angle_and_rate_on_separate_axes(figures):
    _, _, figs = figures
    axs = figs["fig_7_3_roll.png"].axes
    assert [a.get_ylabel() for a in axs] == ["phi (deg)", "p (deg/s)"]
    assert [ln.get_label() for ln in _data_lines(axs[1])] == ["p (deg/s)"]


def test_depth_inverted_and_pitch_on_its_own_axis(figures):
    _, _, figs = figures
    ax_z, ax_theta = figs["fig_7_5_depth.png"].axes
    lo, hi = ax_z.get_ylim()
    assert lo > hi  # down is down
    assert ax_theta.get_ylabel() == "theta (deg)"


def test_fin_limits_segments_and_bands(figures):
    sc, _, figs = figures
    fin = np.degrees(default_params().fin_max_rad)
    ax = figs["fins.png"].axes[0]
    levels = sorted(ln.get_ydata()[0] for ln in ax.get_lines()
                    if len(set(ln.get_ydata())) == 1 and len(ln.get_xdata()) == 2
                    and ln.get_linestyle() == "--")
    assert levels == pytest.approx([-fin, fin])
    starts = sorted({s.t0_s for s in sc.schedule.segments if s.t0_s > 0})
    ax_z = figs["fig_7_5_depth.png"].axes[0]
    vlines = sorted(ln.get_xdata()[0] for ln in ax_z.get_lines() if ln.get_linestyle() == ":")
    assert vlines == pytest.approx(starts) and len(starts) >= 1
    bands = ax_z.collections
    assert len(bands) == len(sc.schedule.segments)
    # each band is the segment's depth +- the tolerance
    tol = sc.acceptance.depth_error_end_m
    for s, b in zip(sc.schedule.segments, bands):
        ys = b.get_paths()[0].vertices[:, 1]
        assert min(ys) == pytest.approx(s.depth_m - tol) and max(ys) == pytest.approx(
            s.depth_m + tol)


def test_path_3d_to_scale_with_start_and_end(figures):
    _, _, figs = figures
    ax = figs["fig_7_6_path3d.png"].axes[0]
    labels = ax.get_legend_handles_labels()[1]
    assert "end" in labels and any(lab.startswith("start") for lab in labels)
    aspect = np.asarray(ax.get_box_aspect(), dtype=float)
    line = ax.get_lines()[0]
    xs, ys, zs = line.get_data_3d()
    ranges = np.array([np.ptp(xs), np.ptp(ys), np.ptp(zs)])
    np.testing.assert_allclose(aspect / aspect.max(), ranges / ranges.max(), rtol=1e-6)


def test_compare_legend_names_the_speed_unit_outside_the_axes(tmp_path, monkeypatch):
    from hil.reports import compare

    tr = Trajectory.allocate(100, 0.1)
    tr.state[:, 2] = np.linspace(0, 1, 101)
    rows = [{"trajectory": tr, "metrics": {"label": "switched, u0 = 1.54"}},
            {"trajectory": tr, "metrics": {"label": "cascaded PD/P, u0 = 2.5"}}]
    kept = []
    monkeypatch.setattr(plt, "close", lambda fig: kept.append(fig))
    compare._plot(rows, "depth", 1.0, tmp_path / "c.png", "t")
    (fig,) = kept
    ax = fig.axes[0]
    fig.canvas.draw()
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "switched, u0 = 1.54 m/s" in texts and "cascaded PD/P, u0 = 2.5 m/s" in texts
    r = fig.canvas.get_renderer()
    assert ax.get_legend().get_window_extent(r).x0 >= ax.get_window_extent(r).x1
    assert Image.open(tmp_path / "c.png").size == (1440, 720)
    plt.close(fig)
