"""The readable versions of Figs 7.2-7.6 (speed, roll, heading, depth, 3D path), plus the fin
angles and the thrust, as PNG. Degrees on the axes (an edge); the data stay SI."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hil.trajectory import Trajectory

DEG = 180.0 / np.pi


def _fig(title: str, ylabel: str):
    fig, ax = plt.subplots(figsize=(8, 3.6), dpi=110)
    ax.set_title(title)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return fig, ax


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def write_plots(tr: Trajectory, out_dir: Path, title: str = "") -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    t, x = tr.t, tr.state
    tc = tr.t[:-1]
    files = []
    pre = f"{title}: " if title else ""

    fig, ax = _fig(pre + "forward speed (Fig 7.2)", "u (m/s)")
    ax.plot(t, x[:, 6], label="u")
    ax.plot(tc, tr.ref[:, 0], "--", label="u reference (ramped)")
    ax.legend()
    files.append(_save(fig, out_dir / "fig_7_2_speed.png"))

    fig, ax = _fig(pre + "roll (Fig 7.3)", "deg, deg/s")
    ax.plot(t, x[:, 3] * DEG, label="phi (deg)")
    ax.plot(t, x[:, 9] * DEG, alpha=0.6, label="p (deg/s)")
    ax.legend()
    files.append(_save(fig, out_dir / "fig_7_3_roll.png"))

    fig, ax = _fig(pre + "heading (Fig 7.4)", "psi (deg)")
    ax.plot(t, np.degrees(np.unwrap(x[:, 5])), label="psi")
    ax.plot(tc, np.degrees(tr.ref[:, 2]), "--", label="psi reference")
    ax.legend()
    files.append(_save(fig, out_dir / "fig_7_4_heading.png"))

    fig, ax = _fig(pre + "depth (Fig 7.5)", "z (m, down)")
    ax.plot(t, x[:, 2], label="z")
    ax.plot(tc, tr.ref[:, 1], "--", label="depth reference")
    ax2 = ax.twinx()
    ax2.plot(t, x[:, 4] * DEG, color="tab:green", alpha=0.4, label="theta (deg)")
    ax2.set_ylabel("theta (deg)")
    ax.invert_yaxis()
    ax.legend(loc="upper right")
    files.append(_save(fig, out_dir / "fig_7_5_depth.png"))

    fig = plt.figure(figsize=(7, 5.5), dpi=110)
    ax3 = fig.add_subplot(projection="3d")
    ax3.plot(x[:, 1], x[:, 0], -x[:, 2])
    ax3.set_xlabel("east y (m)")
    ax3.set_ylabel("north x (m)")
    ax3.set_zlabel("-z (m, up)")
    ax3.set_title(pre + "6-DOF path (Fig 7.6)")
    files.append(_save(fig, out_dir / "fig_7_6_path3d.png"))

    fig, ax = _fig(pre + "fin angles", "deg")
    ax.plot(tc, tr.cmd[:, 2] * DEG, label="delta_s command")
    ax.plot(tc, tr.gamma[:, 2] * DEG, "--", label="delta_s delivered")
    ax.plot(tc, tr.cmd[:, 3] * DEG, label="delta_r command")
    ax.plot(tc, tr.gamma[:, 3] * DEG, "--", label="delta_r delivered")
    ax.legend(ncol=2, fontsize=8)
    files.append(_save(fig, out_dir / "fins.png"))

    fig, ax = _fig(pre + "propulsion", "X_prop (N)")
    ax.plot(tc, tr.cmd[:, 0], label="X_prop command")
    ax.plot(tc, tr.gamma[:, 0], "--", label="X_prop delivered")
    ax2 = ax.twinx()
    ax2.plot(tc, tr.gamma[:, 1], color="tab:red", alpha=0.6, label="K_prop (N m)")
    ax2.set_ylabel("K_prop (N m)")
    ax.legend(loc="upper right")
    files.append(_save(fig, out_dir / "thrust.png"))
    if tr.current is not None and len(tr.current):  # the ocean current the plant held
        c = tr.current
        fig, ax = _fig(pre + "ocean current (NED)", "speed (m/s)")
        ax.plot(tc[: len(c)], np.hypot(c[:, 0], c[:, 1]), label="speed (m/s)")
        ax2 = ax.twinx()
        ax2.plot(tc[: len(c)], np.degrees(np.arctan2(c[:, 1], c[:, 0])), color="tab:orange",
                 label="flowing toward (deg from north)")
        ax2.set_ylabel("direction (deg)")
        ax.legend(loc="upper left")
        ax2.legend(loc="upper right")
        files.append(_save(fig, out_dir / "current.png"))
    return files
