"""rerun timelines and bus captures, written by each process into the run folder.

Each process keeps its own per-tick arrays (it needs them for its npz anyway) and sends them
to its ``.rrd`` as columns (``rr.send_columns``) at the end (and before a plant restart
overwrites the arrays), never from inside the loop, so that logging costs nothing per tick; a
process that is killed outright leaves no recording (its npz neither). Both processes
log to one recording id, so the viewer shows them together (``hil view DIR``): timelines
``sim_time`` and ``tick``; states against references; fin and thruster commands against
feedback; the vehicle pose and path in 3D; bus statistics; failsafe events. Angles are logged
in degrees (the viewer is an edge).

Captures: the CAN bus in candump -L format through python-can's writer (``cantools decode``
reads it with the DBC, can-utils ``log2asc`` converts it), MAVLink as a ``.tlog`` (8-byte
big-endian microsecond timestamp, then the packet bytes; ``mavlogdump.py --dialect tork`` reads
it, see :mod:`hil.dialect`). Their timestamps are the wall-clock epoch of the run start plus the
sim time (:mod:`hil.capture_time`): tools show real dates, and ``timestamp - epoch`` is the
sim time.
"""

from __future__ import annotations

import contextlib
import struct
import threading
from pathlib import Path

import numpy as np

from hil.capture_time import run_epoch

APP_ID = "tork_auv_hil"


class Timeline:
    """A process's rerun recording: columns from arrays, sent in slices."""

    def __init__(self, run_id: str, path: Path, enabled: bool = True) -> None:
        self.enabled = enabled
        self.rec = None
        self.path = path
        self._sent: dict[str, int] = {}
        if not enabled:
            return
        # rerun takes ~0.3 s to import: load it beside the process's own start-up (the
        # recording opens on first use)
        self._run_id = run_id
        self._loader = threading.Thread(target=self._load, daemon=True)
        self._loader.start()

    def wait_loaded(self) -> None:
        """Until rerun is loaded (real time: before the loop, so that the loading thread
        never holds the GIL when the loop wants it)."""
        if self.enabled:
            self._loader.join()

    def reset(self) -> None:
        """The arrays start again from row 0 (a plant restart): send every row again."""
        self._sent.clear()

    def _load(self) -> None:
        import rerun

        self._rr = rerun

    @property
    def rr(self):
        if self.rec is None:
            self._loader.join()
            self.rec = self._rr.RecordingStream(APP_ID, recording_id=self._run_id)
            self.rec.save(str(self.path))
        return self._rr

    def scalars(self, entity: str, ticks: np.ndarray, t_s: np.ndarray,
                values: np.ndarray) -> None:
        """Send the rows of one scalar series not sent yet."""
        if self.enabled:
            self._columns(entity, ticks, t_s,
                          lambda a: self.rr.Scalars.columns(scalars=a), values)

    def points(self, entity: str, ticks: np.ndarray, t_s: np.ndarray, xyz: np.ndarray) -> None:
        """Send the rows of one 3D point series (the vehicle's path) not sent yet."""
        if self.enabled:
            self._columns(entity, ticks, t_s,
                          lambda a: self.rr.Points3D.columns(positions=a), xyz)

    def _columns(self, entity: str, ticks: np.ndarray, t_s: np.ndarray, make, values) -> None:
        start = self._sent.get(entity, 0)
        n = len(ticks)
        if n <= start:
            return
        rr = self.rr  # opens the recording on first use
        rr.send_columns(
            entity,
            indexes=[rr.TimeColumn("tick", sequence=np.asarray(ticks[start:n], dtype=np.int64)),
                     rr.TimeColumn("sim_time", duration=np.asarray(t_s[start:n]))],
            columns=make(np.asarray(values[start:n], dtype=np.float64)),
            recording=self.rec)
        self._sent[entity] = n

    def pose(self, entity: str, tick: int, t_s: float, xyz, quat_xyzw) -> None:
        if not self.enabled:
            return
        rr = self.rr
        rr.set_time("tick", sequence=int(tick), recording=self.rec)
        rr.set_time("sim_time", duration=float(t_s), recording=self.rec)
        rr.log(entity, rr.Transform3D(translation=list(map(float, xyz)),
                                      quaternion=rr.Quaternion(xyzw=list(map(float, quat_xyzw)))),
               recording=self.rec)

    def event(self, entity: str, tick: int, t_s: float, text: str, level: str = "INFO") -> None:
        if not self.enabled:
            return
        rr = self.rr
        rr.set_time("tick", sequence=int(tick), recording=self.rec)
        rr.set_time("sim_time", duration=float(t_s), recording=self.rec)
        rr.log(entity, rr.TextLog(text, level=level), recording=self.rec)

    def static_path(self, entity: str, xyz: np.ndarray) -> None:
        if not self.enabled or len(xyz) < 2:
            return
        rr = self.rr
        rr.log(entity, rr.LineStrips3D([np.asarray(xyz, dtype=np.float64)]), static=True,
               recording=self.rec)

    def blueprint(self) -> None:
        if self.enabled:
            self.rr.send_blueprint(thesis_blueprint(), recording=self.rec)

    def close(self) -> None:
        if self.enabled:
            _ = self.rr  # a recording even when nothing was logged
            with contextlib.suppress(Exception):
                self.rec.flush()
            with contextlib.suppress(Exception):
                self.rec.disconnect()


def thesis_blueprint():
    """The viewer layout of the thesis's figures: Figs 7.2-7.5 as time series, Fig 7.6 in 3D,
    then fins, thrust, bus and events."""
    import rerun.blueprint as rrb

    def ts(name: str, *paths: str):
        return rrb.TimeSeriesView(name=name, origin="/", contents=list(paths))

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                ts("Fig 7.2 speed (m/s)", "/plant/state/u", "/autopilot/ref/u"),
                ts("Fig 7.3 roll (deg)", "/plant/state/phi_deg"),
                ts("Fig 7.4 heading (deg)", "/plant/state/psi_deg", "/autopilot/ref/psi_deg"),
                ts("Fig 7.5 depth (m)", "/plant/state/z", "/autopilot/ref/depth"),
            ),
            rrb.Vertical(
                rrb.Spatial3DView(name="Fig 7.6 path", origin="/world"),
                ts("fins (deg): command vs delivered", "/autopilot/cmd/delta_s_deg",
                   "/autopilot/cmd/delta_r_deg", "/plant/actuators/delta_s_deg",
                   "/plant/actuators/delta_r_deg"),
                ts("thrust (N): command vs delivered", "/autopilot/cmd/x_prop",
                   "/plant/actuators/x_prop"),
                ts("bus", "/plant/bus/**", "/autopilot/bus/**", "/autopilot/loop/**"),
                rrb.TextLogView(name="events", origin="/", contents=["/autopilot/events",
                                                                     "/plant/events"]),
            ),
        ),
        collapse_panels=True,
    )


def split_mavlink(data: bytes) -> list[bytes]:
    """The MAVLink packets of a datagram (v2: 0xFD, len, flags, ..., 12 + len bytes, + 13 if
    signed; v1: 0xFE, 8 + len). Bytes that are not a packet start are skipped."""
    out, i, n = [], 0, len(data)
    while i < n:
        stx = data[i]
        if stx == 0xFD and i + 3 <= n:
            size = 12 + data[i + 1] + (13 if data[i + 2] & 0x01 else 0)
        elif stx == 0xFE and i + 2 <= n:
            size = 8 + data[i + 1]
        else:
            i += 1
            continue
        out.append(bytes(data[i:i + size]))
        i += size
    return out


class TlogWriter:
    """MAVLink telemetry log: [uint64 big-endian microseconds][one packet]..., one entry per
    packet (a datagram of several packets is split), as mavlogdump.py reads it."""

    def __init__(self, path: Path, epoch_s: float | None = None) -> None:
        """``epoch_s``: added to the sim time of every entry (default
        :func:`hil.capture_time.run_epoch`)."""
        self.fh = open(path, "wb")
        self.epoch_us = int(round((run_epoch() if epoch_s is None else epoch_s) * 1e6))

    def write(self, t_us: int, data: bytes) -> None:
        """Log a datagram at sim time ``t_us`` (microseconds)."""
        stamp = struct.pack(">Q", max(0, int(t_us) + self.epoch_us))
        for pkt in split_mavlink(data):
            self.fh.write(stamp + pkt)

    def packets(self, t_s: float, packets) -> None:
        """Log MAVLink :class:`protocol.packet.Packet` s (datagrams) at sim time ``t_s``."""
        t_us = int(round(t_s * 1e6))
        for p in packets:
            self.write(t_us, p.data)

    def close(self) -> None:
        self.fh.close()


class CandumpWriter:
    """candump -L log, line for line as python-can's CanutilsLogWriter writes it (timestamps =
    ``epoch_s`` + sim time; ``epoch_s`` defaults to :func:`hil.capture_time.run_epoch`).
    Frames are kept in memory during the run and written at ``close`` (no file I/O per tick),
    formatted in bulk by :class:`hil.transports.canhub.CandumpLog`."""

    def __init__(self, path: Path, channel: str = "can0", epoch_s: float | None = None) -> None:
        self.path, self.channel = path, channel
        self.epoch_s = float(run_epoch() if epoch_s is None else epoch_s)
        self.frames: list[tuple[float, int, bytes]] = []

    def write(self, t_s: float, frame_id: int, data: bytes) -> None:
        self.frames.append((t_s, frame_id, data))

    def packets(self, t_s: float, packets) -> None:
        """Log CAN :class:`protocol.packet.Packet` s at sim time ``t_s``."""
        self.frames += [(t_s, fid, data) for _, fid, data in packets]

    def close(self) -> None:
        from hil.transports.canhub import RECORD, CandumpLog

        log = CandumpLog(str(self.path), channel=self.channel, epoch_s=self.epoch_s)
        try:
            rec = RECORD.pack
            log.write(b"".join(rec(t_s, fid, len(data), data) for t_s, fid, data in self.frames))
        finally:
            log.close()
