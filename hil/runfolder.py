"""The run folder as one run's own: a lock for the length of a run, stale results removed first.

Owns :func:`claim`: ``hil run`` takes an exclusive ``flock`` on ``DIR/.hil-run.lock`` before
anything is written (a second run into the same folder is refused with one line,
:class:`RunFolderBusy`, instead of mixing its records with the first's), then removes what a
previous run left there under the names a run writes (:data:`RESULT_FILES`: the summary, the
trajectory, the plots, the records, recordings and captures). So a re-run that is interrupted
cannot leave the previous run's passing ``summary.json`` beside its own partial records. Files
of other names are never touched. The lock goes with the process (the kernel drops a
``flock`` when its holder dies), so a killed run never leaves the folder locked.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from hil.records import HUB_FILES, RECORD_FILES

LOCK_NAME = ".hil-run.lock"

#: what a run writes into its folder (hil.run.write_outputs, the process shells, the hub)
RESULT_FILES = (
    "summary.json", "summary.md", "trajectory.npz", "scenario.toml",
    "fig_7_2_speed.png", "fig_7_3_roll.png", "fig_7_4_heading.png", "fig_7_5_depth.png",
    "fig_7_6_path3d.png", "fins.png", "thrust.png",
    "plant.rrd", "autopilot.rrd", "supervisor.rrd", "link.tlog", "autopilot.ready", "netns.pids",
    *RECORD_FILES, *HUB_FILES.values(),
)


class RunFolderBusy(RuntimeError):
    """Another run holds the folder's lock (the message is the one line to print)."""


def _holder(fh) -> str:
    with contextlib.suppress(OSError, ValueError):
        fh.seek(0)
        pid = fh.read().strip()
        if pid:
            return f" (pid {int(pid)})"
    return ""


@contextlib.contextmanager
def claim(out_dir: Path) -> Iterator[Path]:
    """Hold ``out_dir`` for one run: create it, lock it (or raise :class:`RunFolderBusy`),
    remove the previous run's results; the lock is released on leaving."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fh = open(out_dir / LOCK_NAME, "a+")
    try:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RunFolderBusy(f"{out_dir}: another hil run is writing into this folder"
                                f"{_holder(fh)}; wait for it or give another --out") from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"{os.getpid()}\n")
        fh.flush()
        remove_stale(out_dir)
        yield out_dir
    finally:
        fh.close()  # closing releases the lock; the file stays (unlinking it would race)


def remove_stale(out_dir: Path) -> list[str]:
    """Remove the results of an earlier run from ``out_dir``; the names removed."""
    gone = []
    for name in RESULT_FILES:
        with contextlib.suppress(FileNotFoundError, IsADirectoryError):
            (Path(out_dir) / name).unlink()
            gone.append(name)
    return gone
