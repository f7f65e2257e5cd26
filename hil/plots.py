"""The readable versions of Figs 7.2-7.6 (speed, roll, heading, depth, 3D path), plus the fin
angles and the thrust, as PNG. Degrees on the axes (an edge); the data stay SI.

Every figure is 12 x 6 in at 120 dpi (1440 x 720 px: a laptop screen at full width); one
quantity per axis (roll angle and rate, depth and pitch, thrust and torque on their own axes,
sharing time); every trace in a legend placed outside the axes, so none covers a peak. With the
scenario (passed, or read from the run folder's ``scenario.toml``): segment boundaries as
vertical lines, the acceptance tolerance at each segment's end as a band around the reference,
the fin limit of the vehicle as horizontal lines. The 3D path is drawn to scale (equal metres
on every axis) with start and end markers.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hil.trajectory import Trajectory

DEG = 180.0 / np.pi
FIGSIZE = (12.0, 6.0)  # inches
DPI = 120
LEGEND = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0,
          "fontsize": 9}


def _axes(title: str, ylabels: list[str]):
    fig, axs = plt.subplots(len(ylabels), 1, figsize=FIGSIZE, dpi=DPI, sharex=True,
                            squeeze=False)
    axs = list(axs[:, 0])
    axs[0].set_title(title)
    for ax, yl in zip(axs, ylabels):
        ax.set_ylabel(yl)
        ax.grid(True, alpha=0.3)
    axs[-1].set_xlabel("time (s)")
    return fig, axs


def _save(fig, axs, path: Path) -> Path:
    for ax in axs:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(**LEGEND)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _scenario_of(out_dir: Path):
    p = out_dir / "scenario.toml"
    if not p.exists():
        return None
    from hil.scenario import load_scenario

    with contextlib.suppress(Exception):  # a folder's copy that no longer parses: no bounds
        return load_scenario(p)
    return None


def _segments(axs, scenario, t_end: float) -> None:
    """Vertical lines at the segment boundaries (one legend entry)."""
    if scenario is None:
        return
    ts = sorted({s.t0_s for s in scenario.schedule.segments if 0.0 < s.t0_s < t_end})
    for ax in axs:
        for i, t in enumerate(ts):
            ax.axvline(t, color="0.5", lw=0.8, ls=":",
                       label="segment boundary" if i == 0 and ax is axs[0] else None)


def _bands(ax, scenario, t_end: float, value_of, tol: float, scale: float = 1.0,
           first: int = 0) -> None:
    """The acceptance band ``ref +- tol`` over each segment (tolerance checked at its end)."""
    if scenario is None:
        return
    for i, s in enumerate(scenario.schedule.segments):
        if i < first or s.t0_s >= t_end:
            continue
        c = value_of(s) * scale
        ax.fill_between([s.t0_s, min(s.t1_s, t_end)], c - tol, c + tol, color="tab:green",
                        alpha=0.12, lw=0,
                        label="tolerance at segment end" if i == first else None)


def _path3d(x, title: str, path: Path) -> Path:
    fig = plt.figure(figsize=(9.0, 7.5), dpi=DPI)
    ax3 = fig.add_subplot(projection="3d")
    east, north, up = x[:, 1], x[:, 0], -x[:, 2]
    ax3.plot(east, north, up, label="path")
    ax3.scatter([east[0]], [north[0]], [up[0]], color="tab:green", s=50, marker="o",
                label="start (t = 0 s)", depthshade=False)
    ax3.scatter([east[-1]], [north[-1]], [up[-1]], color="tab:red", s=60, marker="X",
                label="end", depthshade=False)
    ranges = np.array([np.ptp(east), np.ptp(north), np.ptp(up)])
    ax3.set_box_aspect(np.maximum(ranges, 1e-3 * max(ranges.max(), 1.0)))  # to scale
    ax3.set_xlabel("east y (m)")
    ax3.set_ylabel("north x (m)")
    ax3.set_zlabel("up -z (m)")
    ax3.set_title(title + " (to scale)")
    ax3.legend(loc="upper left", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def write_plots(tr: Trajectory, out_dir: Path, title: str = "", scenario=None) -> list[Path]:
    """The PNGs of a run into ``out_dir``; ``scenario`` (hil.scenario.Scenario) for the segment
    boundaries and tolerance bands (default: the folder's ``scenario.toml``, if any)."""
    from plant_server.model import default_params

    out_dir.mkdir(parents=True, exist_ok=True)
    sc = scenario if scenario is not None else _scenario_of(out_dir)
    acc = sc.acceptance if sc is not None else None
    fin_max_deg = default_params().fin_max_rad * DEG
    t, x = tr.t, tr.state
    tc = tr.t[:-1]
    t_end = float(t[-1]) if len(t) else 0.0
    files = []
    pre = f"{title}: " if title else ""

    fig, axs = _axes(pre + "forward speed (Fig 7.2)", ["u (m/s)"])
    axs[0].plot(t, x[:, 6], label="u (m/s)")
    axs[0].plot(tc, tr.ref[:, 0], "--", label="u reference, ramped (m/s)")
    if acc is not None:
        _bands(axs[0], sc, t_end, lambda s: s.u_m_s, acc.surge_error_end_m_s,
               first=acc.surge_from_segment)
    _segments(axs, sc, t_end)
    files.append(_save(fig, axs, out_dir / "fig_7_2_speed.png"))

    fig, axs = _axes(pre + "roll (Fig 7.3)", ["phi (deg)", "p (deg/s)"])
    axs[0].plot(t, x[:, 3] * DEG, label="phi (deg)")
    axs[1].plot(t, x[:, 9] * DEG, color="tab:orange", label="p (deg/s)")
    if acc is not None:
        _bands(axs[0], sc, t_end, lambda s: 0.0, acc.roll_end_deg)
        for sign in (1, -1):
            axs[0].axhline(sign * acc.roll_max_deg, color="tab:red", lw=0.8, ls="--",
                           label=f"|phi| limit {acc.roll_max_deg:g} deg" if sign > 0 else None)
    _segments(axs, sc, t_end)
    files.append(_save(fig, axs, out_dir / "fig_7_3_roll.png"))

    fig, axs = _axes(pre + "heading (Fig 7.4)", ["psi (deg)"])
    axs[0].plot(t, np.degrees(np.unwrap(x[:, 5])), label="psi (deg)")
    axs[0].plot(tc, np.degrees(tr.ref[:, 2]), "--", label="psi reference (deg)")
    if acc is not None:
        _bands(axs[0], sc, t_end, lambda s: s.heading_rad, acc.heading_error_end_deg,
               scale=DEG)
    _segments(axs, sc, t_end)
    files.append(_save(fig, axs, out_dir / "fig_7_4_heading.png"))

    fig, axs = _axes(pre + "depth (Fig 7.5)", ["z (m, down)", "theta (deg)"])
    axs[0].plot(t, x[:, 2], label="z (m)")
    axs[0].plot(tc, tr.ref[:, 1], "--", label="depth reference (m)")
    if acc is not None:
        _bands(axs[0], sc, t_end, lambda s: s.depth_m, acc.depth_error_end_m)
    axs[0].invert_yaxis()
    axs[1].plot(t, x[:, 4] * DEG, color="tab:green", label="theta (deg)")
    _segments(axs, sc, t_end)
    files.append(_save(fig, axs, out_dir / "fig_7_5_depth.png"))

    files.append(_path3d(x, pre + "6-DOF path (Fig 7.6)", out_dir / "fig_7_6_path3d.png"))

    fig, axs = _axes(pre + "fin angles", ["delta_s (deg)", "delta_r (deg)"])
    for ax, i, name in ((axs[0], 2, "delta_s"), (axs[1], 3, "delta_r")):
        ax.plot(tc, tr.cmd[:, i] * DEG, label=f"{name} command (deg)")
        ax.plot(tc, tr.gamma[:, i] * DEG, "--", label=f"{name} delivered (deg)")
        for sign in (1, -1):
            ax.axhline(sign * fin_max_deg, color="tab:red", lw=0.8, ls="--",
                       label=f"fin limit +-{fin_max_deg:g} deg" if sign > 0 else None)
    _segments(axs, sc, t_end)
    files.append(_save(fig, axs, out_dir / "fins.png"))

    fig, axs = _axes(pre + "propulsion", ["X_prop (N)", "K_prop (N m)"])
    axs[0].plot(tc, tr.cmd[:, 0], label="X_prop command (N)")
    axs[0].plot(tc, tr.gamma[:, 0], "--", label="X_prop delivered (N)")
    axs[1].plot(tc, tr.cmd[:, 1], label="K_prop command (N m)")
    axs[1].plot(tc, tr.gamma[:, 1], "--", color="tab:red", label="K_prop delivered (N m)")
    _segments(axs, sc, t_end)
    files.append(_save(fig, axs, out_dir / "thrust.png"))
    if tr.current is not None and len(tr.current):  # the ocean current the plant held
        c = tr.current
        fig, axs = _axes(pre + "ocean current (NED)", ["speed (m/s)", "direction (deg)"])
        axs[0].plot(tc[: len(c)], np.hypot(c[:, 0], c[:, 1]), label="current speed (m/s)")
        axs[1].plot(tc[: len(c)], np.degrees(np.arctan2(c[:, 1], c[:, 0])),
                    label="flowing toward (deg from north)")
        _segments(axs, sc, t_end)
        files.append(_save(fig, axs, out_dir / "current.png"))
    return files
