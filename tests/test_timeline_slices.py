"""Long series go to the .rrd in slices, each flushed (hil/recording.py, issue 14 item 2:
rerun would otherwise hold a whole mission's columns in memory at the end of a run): every
row arrives once, in order, whatever the slice size."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

import hil.recording as recording
from hil.view import view_command

ANSI = re.compile(r"\x1b\[[0-9;]*m")
CHUNK = re.compile(r"with (\d+) rows .*? - (/\S*) - data columns: \[([^\]]*)\]")


def _rows(path: Path) -> tuple[dict[str, int], dict[str, int]]:
    """Rows and chunks per entity of an .rrd (``rerun rrd print``)."""
    exe = view_command(path.parent)[0]
    if not Path(exe).exists():
        pytest.skip(f"no rerun executable at {exe}")
    r = subprocess.run([exe, "rrd", "print", str(path)], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr[-2000:]
    rows: dict[str, int] = {}
    chunks: dict[str, int] = {}
    for m in CHUNK.finditer(ANSI.sub("", r.stdout + r.stderr)):
        rows[m.group(2)] = rows.get(m.group(2), 0) + int(m.group(1))
        chunks[m.group(2)] = chunks.get(m.group(2), 0) + 1
    return rows, chunks


def test_a_series_longer_than_a_slice_arrives_whole(tmp_path, monkeypatch):
    monkeypatch.setattr(recording, "SLICE_ROWS", 64)
    n = 1000
    tl = recording.Timeline("slices", tmp_path / "plant.rrd")
    ticks = np.arange(n + 1)
    t = ticks * 0.01
    for name, v in (("u", 1.5 + 0 * t), ("phi_deg", 0 * t), ("theta_deg", np.sin(t)),
                    ("psi_deg", 20 * t)):
        tl.scalars(f"/plant/state/{name}", ticks[:600], t[:600], v[:600])  # then the rest:
        tl.scalars(f"/plant/state/{name}", ticks, t, v)  # only rows 600.. are sent again
    tl.points("/world/vehicle", ticks, t, np.column_stack([1.5 * t, 0 * t, 0 * t]))
    tl.close()
    rows, chunks = _rows(tmp_path / "plant.rrd")
    assert rows["/plant/state/u_m_s"] == n + 1
    assert rows["/world/vehicle_pose"] == n + 1 and rows["/world/vehicle"] == n + 1
    assert chunks["/plant/state/u_m_s"] >= (n + 1) // 64  # sent (and flushed) in slices
