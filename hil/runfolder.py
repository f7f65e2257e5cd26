"""The run folder as one run's own: a lock for the length of a run, stale results removed first.

Owns :func:`claim`: ``hil run`` takes an exclusive ``flock`` on ``DIR/.hil-run.lock`` before
anything is written (a second run into the same folder is refused with one line,
:class:`RunFolderBusy`, instead of mixing its records with the first's), then removes what a
previous run left there under the names a run writes (:data:`RESULT_FILES`: the summary, the
trajectory, the plots, the records, recordings and captures). So a re-run that is interrupted
cannot leave the previous run's passing ``summary.json`` beside its own partial records. Files
of other names are never touched. The lock goes with the process (the kernel drops a
``flock`` when its holder dies), so a killed run never leaves the folder locked.

It also owns the records' default by mission length (:func:`record_plan`, issue 14 item 2):
a mission of more than :data:`COMPACT_FROM_S` gets compact records (deflated ``.npz`` parts,
the bus capture through gzip: :mod:`hil.recordstream`) and its ``.rrd`` timelines at
:data:`COMPACT_RECORD_RATE_HZ` unless ``--record-rate`` says otherwise;
``$TORK_RECORD_COMPACT`` = 1 / 0 forces compact / full records at any length. And the estimate
of what a run writes there (:func:`disk_note`, printed before a run of more than
:data:`ESTIMATE_FROM_S`), from measured bytes per tick.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from hil.records import HUB_FILES, RECORD_FILES

LOCK_NAME = ".hil-run.lock"

#: what a run writes into its folder (hil.run.write_outputs, the process shells, the hub)
RESULT_FILES = (
    "summary.json", "summary.md", "trajectory.npz", "scenario.toml",
    "fig_7_2_speed.png", "fig_7_3_roll.png", "fig_7_4_heading.png", "fig_7_5_depth.png",
    "fig_7_6_path3d.png", "fins.png", "thrust.png",
    "plant.rrd", "autopilot.rrd", "supervisor.rrd", "link.tlog", "link.tlog.gz", "bus.log.gz",
    "autopilot.ready", "netns.pids",
    *RECORD_FILES, *HUB_FILES.values(),
)


#: bytes a process run writes per control tick (Table 7.2's rate, 100 Hz), measured on
#: 300 s of smoke_10s's mission (issue 14): the records (plant.npz 184, autopilot.npz 193,
#: trajectory.npz ~120), the rerun recordings (plant.rrd ~555, autopilot.rrd ~240; divided by
#: m with ``--record-rate``) and the capture (can-server's bus.log 413, MAVLink's link.tlog 292)
BYTES_PER_TICK = {"records": 497, "recordings": 795, "capture": {"mavlink": 292}}
CAPTURE_DEFAULT = 413  # a CAN capture (bus.log)
#: the same with compact records (see :func:`record_plan`; the rerun recordings at
#: ``--record-rate`` 5, so their fixed overhead counts), measured on the soak's mission
#: (hil.soak: smoke_10s's held to the end) at 100 Hz: over MAVLink in 1 h (records:
#: trajectory.npz 142, plant.npz 134, autopilot.npz 87; link.tlog.gz 125), over can-server in
#: 600 s (the CAN-quantized values deflate better: records 197; bus.log.gz 71)
COMPACT_BYTES_PER_TICK = {"records": {"mavlink": 363}, "recordings": 900,
                          "capture": {"mavlink": 126}}
COMPACT_DEFAULT = {"records": 200, "capture": 72}  # a CAN link's
#: missions longer than this (simulated seconds) get compact records and thinned timelines
COMPACT_FROM_S = 1800.0
#: the rows per simulated second of a compact run's ``.rrd`` timelines (``--record-rate``)
COMPACT_RECORD_RATE_HZ = 2.0
#: runs longer than this get the estimate printed before they start (simulated seconds)
ESTIMATE_FROM_S = COMPACT_FROM_S


def compact_records(duration_s: float) -> bool:
    """Compact records for a mission of ``duration_s``: past :data:`COMPACT_FROM_S`, or as
    ``$TORK_RECORD_COMPACT`` (1 / 0) says."""
    from hil.recordstream import COMPACT_ENV

    forced = os.environ.get(COMPACT_ENV, "").strip()
    if forced in ("0", "1"):
        return forced == "1"
    return duration_s > COMPACT_FROM_S


def record_plan(duration_s: float, rate_hz: float,
                record_rate_hz: float | None) -> tuple[int, bool]:
    """(ticks per timeline row, compact records) of a run: ``record_rate_hz``
    (``--record-rate``) if given, else every tick, or :data:`COMPACT_RECORD_RATE_HZ` with
    compact records; a ValueError for a rate not in (0, ``rate_hz``]."""
    from hil.recordstream import decimation

    compact = compact_records(duration_s)
    if record_rate_hz is None and compact:
        record_rate_hz = min(COMPACT_RECORD_RATE_HZ, rate_hz)
    return decimation(rate_hz, record_rate_hz), compact


def disk_estimate_bytes(transport: str, duration_s: float, rate_hz: float,
                        every: int = 1, compact: bool = False) -> dict[str, float]:
    """What a process run of ``duration_s`` at ``rate_hz`` writes into its folder, by part
    (bytes; from :data:`BYTES_PER_TICK`, or :data:`COMPACT_BYTES_PER_TICK` with ``compact``
    records) and in total; ``every``: the rerun recordings keep every ``every``-th tick
    (``hil run --record-rate``)."""
    ticks = duration_s * rate_hz
    if compact:
        per = COMPACT_BYTES_PER_TICK
        rec = per["records"].get(transport, COMPACT_DEFAULT["records"])
        cap = per["capture"].get(transport, COMPACT_DEFAULT["capture"])
    else:
        per, rec = BYTES_PER_TICK, BYTES_PER_TICK["records"]
        cap = per["capture"].get(transport, CAPTURE_DEFAULT)
    parts = {"records": rec * ticks,
             "recordings": per["recordings"] * ticks / max(1, every),
             "capture": cap * ticks}
    parts["total"] = sum(parts.values())
    return parts


def disk_note(out_dir: Path, transport: str, duration_s: float, rate_hz: float,
              every: int = 1, compact: bool = False) -> str | None:
    """The line printed before a long run (over :data:`ESTIMATE_FROM_S`): the estimate, and a
    warning when the folder's file system has less room than that. None for a short run."""
    if duration_s <= ESTIMATE_FROM_S:
        return None
    est = disk_estimate_bytes(transport, duration_s, rate_hz, every, compact)
    gb = lambda b: f"{b / 1e9:.1f} GB" if b >= 1e9 else f"{b / 1e6:.0f} MB"  # noqa: E731
    kind = "compact records" if compact else "full records"
    line = (f"hil run: a {duration_s / 3600:.3g} h mission writes about {gb(est['total'])} into "
            f"{out_dir} ({kind} {gb(est['records'])}, rerun recordings at "
            f"{rate_hz / max(1, every):g} rows/s {gb(est['recordings'])}, capture "
            f"{gb(est['capture'])})")
    with contextlib.suppress(OSError):
        free = shutil.disk_usage(out_dir).free
        if free < est["total"]:
            line += f"; only {gb(free)} free there"
    return line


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


#: the link ``runs/latest`` (to the newest run folder of a default name)
LATEST = "latest"


class RunFolderExists(RuntimeError):
    """A default-named run folder exists already (the message is the one line to print)."""


def default_folder(root: Path, scenario: str, transport: str, controllers: str,
                   when_s: float) -> Path:
    """``ROOT/<scenario>-<transport>-<controllers>-<UTC timestamp>``: a new folder per run
    (``when_s``: the run's start, seconds since 1970), so no run overwrites another."""
    import time as _time

    stamp = _time.strftime("%Y%m%dT%H%M%SZ", _time.gmtime(when_s))
    return Path(root) / f"{scenario}-{transport}-{controllers}-{stamp}"


def refuse_existing(out_dir: Path, overwrite: bool) -> None:
    """Raise :class:`RunFolderExists` when ``out_dir`` already exists (``--overwrite``: go on,
    :func:`claim` removes the earlier results)."""
    if Path(out_dir).exists() and not overwrite:
        raise RunFolderExists(f"{out_dir} exists already (another run started in the same "
                              f"second?): give --overwrite to write over it, or --out DIR")


def point_latest(out_dir: Path) -> Path:
    """Make ``<parent of out_dir>/latest`` a symlink to ``out_dir`` (relative, replaced
    atomically); the link's path."""
    out_dir = Path(out_dir)
    link = out_dir.parent / LATEST
    tmp = out_dir.parent / f".{LATEST}.{os.getpid()}"
    with contextlib.suppress(FileNotFoundError):
        tmp.unlink()
    os.symlink(out_dir.name, tmp)
    os.replace(tmp, link)
    return link
