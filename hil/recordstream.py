"""The process shells' records streamed to the run folder in bounded chunks (issue 14 item 2).

Owns :class:`PlantRecorder` and :class:`AutopilotRecorder`: each takes the full buffer of its
core (:class:`plant_server.server.PlantCore`, :class:`autopilot.process.StepRecords`, at most
:data:`hil.records.CHUNK_ROWS` rows) when it fills, appends the rows to its ``.npz``
(:class:`hil.npzstream.NpzStream`) and sends them to its ``.rrd`` (:class:`hil.recording.Timeline`,
flushed to the file), then the buffer is reused: resident memory stays flat whatever the
mission's length. At the end the rest goes out and the ``.npz`` is packed (the same arrays as
``np.savez`` of the whole run). The figures that need every sample (p50 of the lockstep wait,
compute and jitter percentiles) come from :class:`Samples`, exact up to
:data:`SAMPLES_EXACT` samples; the static 3D path from :class:`Thinned` points.

``hil run --record-rate HZ`` (``$TORK_RECORD_EVERY``, :func:`decimation`): the timelines keep
every ``every``-th tick only (:class:`hil.recording.Timeline` drops the rest); the ``.npz``
records keep every tick, so the summary and ``trajectory_sha256`` are the same. The plant's
series are those the viewer's blueprint shows (degrees for a person: the edge), heading
unwrapped across chunks; the autopilot's are its shell's (:mod:`hil.live`).

Compact records (:func:`compact`, ``$TORK_RECORD_COMPACT``, which ``hil run`` sets for a mission
of more than :data:`hil.runfolder.COMPACT_FROM_S`): the ``.npz`` members deflated (level
:data:`COMPACT_LEVEL`; ``np.load`` reads them the same) and the bus capture written through
gzip as it goes (:func:`capture_name`: ``link.tlog.gz``, ``bus.log.gz``).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from hil import records
from hil.npzstream import NpzStream

#: the environment variable ``hil run`` sets for its processes' rows per chunk (tests; the
#: timeline's ticks per row: :data:`hil.recording.EVERY_ENV`)
CHUNK_ENV = "TORK_RECORD_CHUNK_ROWS"
#: real time: a chunk's timeline goes out from inside the loop (0.5-2 s for 20,000 rows on this
#: machine: the loop would overrun), so a real-time run holds up to 2 h at 100 Hz (~150 MB per
#: process) and streams only beyond that
REALTIME_CHUNK_ROWS = 720_000
#: samples kept exactly by :class:`Samples` (0.8 MB; Table 7.2 has 1,800 lockstep waits and
#: compute times); past that every other one is dropped (a 5 h soak's plant crept +1.3 MB/h
#: with 1,000,000)
SAMPLES_EXACT = 100_000
#: points of the static 3D path (/world/path) kept by :class:`Thinned` (Table 7.2: 18,001)
PATH_POINTS = 20_000
#: ``hil run`` sets it to "1" for compact records (a long mission), "0" for full ones
COMPACT_ENV = "TORK_RECORD_COMPACT"
#: zlib level of compact records: level 1 keeps ~95 % of level 6's gain at a third of its CPU
COMPACT_LEVEL = 1
STATE_NAMES = ("x", "y", "z", "phi_deg", "theta_deg", "psi_deg", "u", "v", "w", "p_deg_s",
               "q_deg_s", "r_deg_s")


def decimation(rate_hz: float, record_rate_hz: float | None) -> int:
    """Ticks per timeline row for ``--record-rate`` (1: every tick); a rate that is not > 0
    (or above the tick rate) is a ValueError."""
    if record_rate_hz is None:
        return 1
    if not (math.isfinite(record_rate_hz) and 0 < record_rate_hz <= rate_hz):
        raise ValueError(f"--record-rate must be in (0, {rate_hz:g}] Hz (the control rate), "
                         f"got {record_rate_hz:g}")
    return max(1, int(round(rate_hz / record_rate_hz)))


def compact() -> bool:
    """Compact records for this process (``$TORK_RECORD_COMPACT`` is "1")."""
    return os.environ.get(COMPACT_ENV, "").strip() == "1"


def capture_name(name: str) -> str:
    """The bus capture's file name: ``name`` + ``.gz`` with compact records (gzip, written as
    it goes: ``zcat bus.log.gz | canplayer``, ``gunzip link.tlog.gz`` for mavlogdump)."""
    return name + ".gz" if compact() else name


def chunk_rows(mode: str = "lockstep") -> int:
    """The rows a process holds before they go to its files: ``$TORK_RECORD_CHUNK_ROWS`` (a
    test's short chunks), else :data:`hil.records.CHUNK_ROWS` in lockstep and
    :data:`REALTIME_CHUNK_ROWS` in real time."""
    default = records.CHUNK_ROWS if mode == "lockstep" else REALTIME_CHUNK_ROWS
    v = os.environ.get(CHUNK_ENV, "").strip()
    try:
        return max(1, int(v)) if v else default
    except ValueError:
        return default


class Samples:
    """Samples of a figure, all of them up to ``exact``; past that every other one is dropped
    and from then on only every ``stride``-th kept (bounded memory; percentiles then of the
    thinned samples)."""

    def __init__(self, exact: int = SAMPLES_EXACT) -> None:
        self.exact = exact
        self.parts: list[np.ndarray] = []
        self.count = 0  # kept
        self.seen = 0
        self.stride = 1

    def add(self, v: np.ndarray) -> None:
        v = np.asarray(v, dtype=np.float64)
        if not len(v):
            return
        n = len(v)
        if self.stride > 1:  # the samples kept are those whose index is a multiple of it
            v = v[np.arange(self.seen, self.seen + n) % self.stride == 0]
        self.seen += n
        self.parts.append(np.array(v))
        self.count += len(v)
        while self.count > self.exact:
            whole = np.concatenate(self.parts)[::2]
            self.parts, self.count, self.stride = [whole], len(whole), self.stride * 2

    def values(self) -> np.ndarray:
        return np.concatenate(self.parts) if self.parts else np.zeros(0)


class Thinned:
    """Points of a path, all of them up to ``most``; past that every other one is dropped
    (the last point is always kept)."""

    def __init__(self, most: int = PATH_POINTS) -> None:
        self.most, self.stride, self.k = most, 1, 0
        self.kept: list[np.ndarray] = []
        self.count = 0

    def add(self, xyz: np.ndarray) -> None:
        idx = np.arange(self.k, self.k + len(xyz))
        keep = np.asarray(xyz)[idx % self.stride == 0]
        self.k += len(xyz)
        self.kept.append(np.array(keep))
        self.count += len(keep)
        if self.count > self.most:
            whole = np.concatenate(self.kept)[::2]
            self.kept, self.count, self.stride = [whole], len(whole), self.stride * 2

    def points(self, last: np.ndarray | None = None) -> np.ndarray:
        """The points kept, then ``last`` (the end of the path)."""
        pts = np.concatenate(self.kept) if self.kept else np.zeros((0, 3))
        return pts if last is None else np.vstack([pts, last])


class _Unwrap:
    """np.unwrap across chunks (each chunk continues from the last angle of the one before)."""

    def __init__(self) -> None:
        self.last_raw = self.last_out = None

    def __call__(self, v: np.ndarray) -> np.ndarray:
        if not len(v):
            return v
        if self.last_raw is None:
            out = np.unwrap(v)
        else:
            out = np.unwrap(np.r_[self.last_raw, v])[1:] + (self.last_out - self.last_raw)
        self.last_raw, self.last_out = v[-1], out[-1]
        return out


class PlantRecorder:
    """``plant.npz`` and ``plant.rrd`` of a :class:`plant_server.server.PlantCore`, streamed."""

    def __init__(self, out: Path, core, timeline) -> None:
        self.core, self.tl = core, timeline
        self.npz = NpzStream(Path(out) / records.PLANT_NPZ, {
            "state": ("f8", (12,)), "gamma": ("f8", (4,)), "cmd_rx": ("f8", (6,)),
            "lockstep_wait_s": ("f8", ())}, compress=compact(), level=COMPACT_LEVEL)
        self.waits = Samples()
        self.first_wait: float | None = None
        self.path = Thinned()
        self.sent_tick = self.sent_state = 0  # rows sent to the timeline so far
        self._psi = _Unwrap()
        core.on_chunk = self._chunk

    def _chunk(self, a: int, b: int) -> None:
        r = self.core.rows_of(a, b)
        self.npz.append(state=r["state"], gamma=r["gamma"], cmd_rx=r["cmd_rx"],
                        lockstep_wait_s=r["lockstep_wait_s"])
        w = r["lockstep_wait_s"]
        if a == 0 and len(w):
            self.first_wait = float(w[0])
        self.waits.add(w[np.isfinite(w)])
        self.path.add(r["state"][:, :3])
        self._send(b, b)
        self.tl.flush()

    def _send(self, tick_to: int, state_to: int) -> None:
        """Timeline rows of ticks [sent, tick_to) and states [sent, state_to) (in the buffer)."""
        if not self.tl.enabled:
            return
        core, dt, tl = self.core, self.core.dt, self.tl
        a, b = self.sent_state, state_to
        if b > a:
            st = core.state[a - core.base: b - core.base]
            tk = np.arange(a, b)
            tt = tk * dt
            for i, name in enumerate(STATE_NAMES):
                v = st[:, i]
                if name == "psi_deg":
                    v = self._psi(v)
                if name.endswith("_deg") or name.endswith("_deg_s"):
                    v = np.degrees(v)
                tl.scalars(f"/plant/state/{name}", tk, tt, v, append=True)
            tl.points("/world/vehicle", tk, tt, st[:, :3], append=True)
            self.sent_state = b
        a, b = self.sent_tick, tick_to
        if b > a:
            r = core.rows_of(a, b)
            tk = np.arange(a, b)
            tt = tk * dt
            for i, name in enumerate(("x_prop", "k_prop", "delta_s_deg", "delta_r_deg")):
                v = r["gamma"][:, i]
                tl.scalars(f"/plant/actuators/{name}", tk, tt, np.degrees(v) if i >= 2 else v,
                           append=True)
            w = r["lockstep_wait_s"]
            timed = np.isfinite(w)
            tl.scalars("/plant/bus/lockstep_wait_ms", tk[timed], tt[timed], w[timed] * 1e3,
                       append=True)
            tl.scalars("/plant/bus/frames_received", tk, tt, r["rx_total"], append=True)
            tl.scalars("/plant/bus/commands_rejected", tk, tt, r["rejected_total"], append=True)
            self.sent_tick = b

    def live(self) -> None:
        """``hil run --view``: the rows since the last call to the viewer (not to the npz)."""
        if self.tl.live_url:
            n = self.core.k_done
            self._send(n, n)  # the state of tick n is not final until tick n's rows

    def finish(self) -> dict:
        """The rest to the timeline and the npz, the npz packed; the figures of every sample:
        ``lockstep_wait_ms_p50`` (None without a timed tick), ``first_answer_wait_s``."""
        core = self.core
        n = core.k_done
        r = core.rows_of(core.base, n, last_state=True)
        self.npz.append(state=r["state"], gamma=r["gamma"], cmd_rx=r["cmd_rx"],
                        lockstep_wait_s=r["lockstep_wait_s"])
        w = r["lockstep_wait_s"]
        if core.base == 0 and len(w):
            self.first_wait = float(w[0])
        self.waits.add(w[np.isfinite(w)])
        self.path.add(r["state"][:-1, :3])
        self._send(n, n + 1)
        self.npz.finish({"dt": core.dt})
        waits = self.waits.values()
        return {"lockstep_wait_ms_p50": float(np.median(waits) * 1e3) if len(waits) else None,
                "first_answer_wait_s": (self.first_wait if self.first_wait is not None
                                        and math.isfinite(self.first_wait) else None),
                "path": self.path.points(last=r["state"][-1, :3])}


class AutopilotRecorder:
    """``autopilot.npz`` of a :class:`autopilot.process.StepRecords`, streamed, and its
    figures; ``realtime``: jitter too. The timeline is the shell's (its series, the live
    feed): ``timeline_chunk`` is called when the buffer is full, before it is reused; it sends
    the buffer's rows not sent yet and starts the timeline's count again (as a restart)."""

    FIELDS = {"tick": ("i8", ()), "t": ("f8", ()), "state": ("f8", (12,)), "cmd": ("f8", (4,)),
              "ref": ("f8", (3,)), "depth_mode": ("i1", ()), "sigma": ("f8", ()),
              "jitter_s": ("f8", ()), "compute_s": ("f8", ())}

    def __init__(self, out: Path, rec, realtime: bool, timeline_chunk=None) -> None:
        self.rec, self.realtime, self.timeline_chunk = rec, realtime, timeline_chunk
        self.npz = NpzStream(Path(out) / records.AUTOPILOT_NPZ, self.FIELDS, compress=compact(),
                             level=COMPACT_LEVEL)
        self._new_figures()
        rec.on_chunk = self._chunk
        rec.on_restart = self._restarted

    def _new_figures(self) -> None:
        self.compute, self.jitter = Samples(), Samples()

    def _chunk(self, a: int, b: int) -> None:
        self._out(a, b)
        if self.timeline_chunk is not None:
            self.timeline_chunk()

    def _out(self, a: int, b: int) -> None:
        r = self.rec.rows_of(a, b)
        self.npz.append(**{k: r[k] for k in self.FIELDS})
        c = r["compute_s"]
        self.compute.add(c[np.isfinite(c)])
        if self.realtime:
            self.jitter.add(r["jitter_s"])

    def _restarted(self) -> None:
        """The plant started again: the npz holds the rows since (as before), so do the
        figures."""
        self.npz.discard()
        self._new_figures()

    def finish(self, dt: float) -> dict:
        """The rest to the npz, the npz packed; ``compute_us`` and ``jitter_us`` (as
        :func:`autopilot.process.stats_us` and ``jitter_stats_us``, over every step)."""
        from autopilot.process import jitter_stats_us, stats_us

        rec = self.rec
        self._out(rec.base, rec.count)
        self.npz.finish({"dt": dt})
        return {"compute_us": stats_us(self.compute.values()),
                "jitter_us": jitter_stats_us(self.jitter.values()) if self.realtime else None}
