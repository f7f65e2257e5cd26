"""rerun timelines and bus captures, written by each process into the run folder.

Each process keeps its per-tick rows in a buffer of bounded size (it needs them for its npz
anyway) and sends them to its ``.rrd`` as columns (``rr.send_columns``) when the buffer is full,
at the end and before a plant restart (:mod:`hil.recordstream`), flushed to the file each time,
never one row at a time, so that logging costs nothing per tick and memory stays flat; a
process that is killed outright leaves the chunks it had sent. ``--record-rate``
(:data:`EVERY_ENV`) keeps every m-th tick's rows only. Both processes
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
import os
import struct
import threading
from pathlib import Path

import numpy as np

from hil.capture_time import run_epoch

APP_ID = "tork_auv_hil"

#: entity paths the processes log under a bare name, sent with the unit in the path
UNIT_PATHS = {
    "/plant/state/x": "/plant/state/x_m", "/plant/state/y": "/plant/state/y_m",
    "/plant/state/z": "/plant/state/z_m", "/plant/state/u": "/plant/state/u_m_s",
    "/plant/state/v": "/plant/state/v_m_s", "/plant/state/w": "/plant/state/w_m_s",
    "/plant/actuators/x_prop": "/plant/actuators/x_prop_n",
    "/plant/actuators/k_prop": "/plant/actuators/k_prop_nm",
    "/autopilot/cmd/x_prop": "/autopilot/cmd/x_prop_n",
    "/autopilot/cmd/k_prop": "/autopilot/cmd/k_prop_nm",
    "/autopilot/ref/u": "/autopilot/ref/u_m_s", "/autopilot/ref/depth": "/autopilot/ref/depth_m",
}
#: depth also sent negated (up = -z), so that deeper plots lower (Fig 7.5 as the thesis draws)
UP_PATHS = {"/plant/state/z_m": "/plant/state/minus_z_m",
            "/autopilot/ref/depth_m": "/autopilot/ref/minus_depth_m"}
#: the attitude series the vehicle pose is made from (degrees, as the processes log them)
_ATTITUDE = ("/plant/state/phi_deg", "/plant/state/theta_deg", "/plant/state/psi_deg")
#: the REMUS 100 hull as a box: length 1.33 m, diameter 0.19 m (body x forward)
HULL_HALF_SIZES_M = (1.33 / 2, 0.19 / 2, 0.19 / 2)
#: command vs delivered: one hue per quantity, command solid and bright, delivered dark
COLOURS = {
    "/autopilot/cmd/delta_s_deg": (31, 119, 180), "/plant/actuators/delta_s_deg": (255, 127, 14),
    "/autopilot/cmd/delta_r_deg": (44, 160, 44), "/plant/actuators/delta_r_deg": (214, 39, 40),
    "/autopilot/cmd/x_prop_n": (31, 119, 180), "/plant/actuators/x_prop_n": (255, 127, 14),
    "/autopilot/cmd/k_prop_nm": (148, 103, 189), "/plant/actuators/k_prop_nm": (140, 86, 75),
    "/plant/state/u_m_s": (31, 119, 180), "/autopilot/ref/u_m_s": (127, 127, 127),
    "/plant/state/minus_z_m": (31, 119, 180), "/autopilot/ref/minus_depth_m": (127, 127, 127),
    "/plant/state/psi_deg": (31, 119, 180), "/autopilot/ref/psi_deg": (127, 127, 127),
}


#: the environment variable naming a viewer's gRPC URL to stream to (``hil run --view``)
LIVE_ENV = "TORK_RERUN_URL"
#: the environment variable with the ticks per timeline row (``hil run --record-rate``)
EVERY_ENV = "TORK_RECORD_EVERY"

#: rows per send_columns call of a long series (then flushed to the file)
SLICE_ROWS = 20_000
#: bytes of CAN capture records a process holds before they are formatted to its bus.log
CAPTURE_HOLD_BYTES = 4 << 20


def _every_from_env() -> int:
    try:
        return max(1, int(os.environ.get(EVERY_ENV, "").strip() or 1))
    except ValueError:
        return 1


def quaternions_zyx(rpy: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of rows (phi, theta, psi), rad: yaw, pitch, roll about z,
    y', x'' (intrinsic ZYX), as scipy's ``Rotation.from_euler("ZYX", rpy[:, ::-1]).as_quat()``
    to within 1 ulp, without importing scipy.spatial (about 1 s at the end of each run)."""
    h = 0.5 * np.asarray(rpy, dtype=np.float64)
    c, s = np.cos(h), np.sin(h)
    cr, cp, cy = c[:, 0], c[:, 1], c[:, 2]
    sr, sp, sy = s[:, 0], s[:, 1], s[:, 2]
    return np.column_stack((sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy))


class Timeline:
    """A process's rerun recording: columns from arrays, sent in slices."""

    def __init__(self, run_id: str, path: Path, enabled: bool = True) -> None:
        self.enabled = enabled
        self.rec = None
        #: a viewer's gRPC URL (``$TORK_RERUN_URL``, set by ``hil run --view``): the rows are
        #: streamed to it while the run goes, beside the file
        self.live_url = (os.environ.get(LIVE_ENV, "").strip() or None) if enabled else None
        self.path = path
        #: ``hil run --record-rate``: only the rows of every ``every``-th tick are sent
        self.every = _every_from_env()
        self._sent: dict[str, int] = {}
        self._attitude: dict[str, np.ndarray] = {}  # degrees, for the pose of every tick
        self._hull = False  # the hull box is logged once (static)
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
            if self.live_url:  # hil run --view: to the file and, live, to the viewer
                self.rec.set_sinks(self._rr.FileSink(str(self.path)),
                                   self._rr.GrpcSink(self.live_url))
            else:
                self.rec.save(str(self.path))
        return self._rr

    def scalars(self, entity: str, ticks: np.ndarray, t_s: np.ndarray,
                values: np.ndarray, append: bool = False) -> None:
        """Send the rows of one scalar series not sent yet (under its path with the unit,
        :data:`UNIT_PATHS`; depth also negated, :data:`UP_PATHS`). ``append``: the rows given
        are all new (a chunk of a series streamed in parts, :mod:`hil.recordstream`)."""
        if not self.enabled:
            return
        if self.every > 1:
            ticks, t_s, values = self._thin(ticks, t_s, values)
        entity = UNIT_PATHS.get(entity, entity)
        if entity in _ATTITUDE:
            self._attitude[entity] = np.asarray(values, dtype=np.float64)
        make = lambda a: self.rr.Scalars.columns(scalars=a)  # noqa: E731
        self._columns(entity, ticks, t_s, make, values, append)
        if entity in UP_PATHS:
            self._columns(UP_PATHS[entity], ticks, t_s, make, -np.asarray(values), append)

    def points(self, entity: str, ticks: np.ndarray, t_s: np.ndarray, xyz: np.ndarray,
               append: bool = False) -> None:
        """Send the rows of one 3D point series (the vehicle's path) not sent yet; with the
        attitude sent before (phi, theta, psi of the same ticks), the vehicle's pose of every
        tick too (``/world/vehicle_pose``, the hull box under it). ``append``: as
        :meth:`scalars`."""
        if not self.enabled:
            return
        if self.every > 1:
            ticks, t_s, xyz = self._thin(ticks, t_s, xyz)
        start = 0 if append else self._sent.get(entity, 0)
        self._columns(entity, ticks, t_s, lambda a: self.rr.Points3D.columns(positions=a), xyz,
                      append)
        att = [self._attitude.get(k) for k in _ATTITUDE]
        if all(a is not None and len(a) == len(ticks) for a in att):
            self._poses("/world/vehicle_pose", ticks, t_s, xyz, np.radians(np.column_stack(att)),
                        start)

    def _thin(self, ticks, t_s, values):
        keep = np.asarray(ticks) % self.every == 0
        return np.asarray(ticks)[keep], np.asarray(t_s)[keep], np.asarray(values)[keep]

    def flush(self) -> None:
        """What was sent, to the file (rerun holds it in memory until then)."""
        if self.enabled and self.rec is not None:
            self.rec.flush()

    def _poses(self, entity: str, ticks, t_s, xyz, rpy, start: int) -> None:
        n = len(ticks)
        if n <= start:
            return
        rr = self.rr
        for a in range(start, n, SLICE_ROWS):  # in slices, as _columns
            b = min(n, a + SLICE_ROWS)
            # NED body attitude: yaw, pitch, roll about z, y', x'' (intrinsic ZYX)
            quat = quaternions_zyx(rpy[a:b])  # x, y, z, w
            rr.send_columns(
                entity,
                indexes=[rr.TimeColumn("tick", sequence=np.asarray(ticks[a:b], dtype=np.int64)),
                         rr.TimeColumn("sim_time", duration=np.asarray(t_s[a:b]))],
                columns=rr.Transform3D.columns(translation=np.asarray(xyz[a:b], dtype=float),
                                               quaternion=quat),
                recording=self.rec)
            if n - start > SLICE_ROWS:
                self.rec.flush()
        if not self._hull:
            rr.log(f"{entity}/hull", rr.Boxes3D(half_sizes=[HULL_HALF_SIZES_M],
                                                colors=[(255, 200, 0)]),
                   static=True, recording=self.rec)
            self._hull = True

    def _columns(self, entity: str, ticks: np.ndarray, t_s: np.ndarray, make, values,
                 append: bool = False) -> None:
        """Send rows [sent, n) (``append``: [0, n)) in slices of :data:`SLICE_ROWS`, each
        flushed to the file before the next (rerun would otherwise hold the whole series in
        memory until the end: a peak of about 1 kB per tick and series, issue 14 item 2)."""
        start = 0 if append else self._sent.get(entity, 0)
        n = len(ticks)
        if append:
            self._sent[entity] = self._sent.get(entity, 0) + n
        if n <= start:
            return
        rr = self.rr  # opens the recording on first use
        for a in range(start, n, SLICE_ROWS):
            b = min(n, a + SLICE_ROWS)
            rr.send_columns(
                entity,
                indexes=[rr.TimeColumn("tick", sequence=np.asarray(ticks[a:b], dtype=np.int64)),
                         rr.TimeColumn("sim_time", duration=np.asarray(t_s[a:b]))],
                columns=make(np.asarray(values[a:b], dtype=np.float64)),
                recording=self.rec)
            if n - start > SLICE_ROWS:
                self.rec.flush()
        if not append:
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
        """The layout (:func:`thesis_blueprint`) and the colours and names of the series this
        process sent."""
        self.styles()
        self.send_blueprint()

    def styles(self, paths=None) -> None:
        """Colours and names (:data:`COLOURS`) of ``paths`` (default: the series sent; each
        process styles its own; a live run styles them all before its loop, hil.live)."""
        if not self.enabled:
            return
        rr = self.rr
        for path, rgb in COLOURS.items():
            if path not in (self._sent if paths is None else paths):
                continue
            name = path.rsplit("/", 1)[1]
            kind = "command" if "/cmd/" in path else "reference" if "/ref/" in path else \
                "delivered" if "/actuators/" in path else "state"
            rr.log(path, rr.SeriesLines(colors=[rgb], names=[f"{name} ({kind})"]), static=True,
                   recording=self.rec)

    def send_blueprint(self) -> None:
        """The layout, :func:`thesis_blueprint`."""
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
    """The viewer layout of the thesis's figures: one panel each for Figs 7.2-7.5 (time series,
    units in the panel names and the paths, depth drawn as -z so deeper is lower), Fig 7.6 in
    3D (path and the hull box posed every tick), the depth law's mode and sigma, then fins and
    thrust (command vs delivered), bus counters, compute and wait times, and events. The time
    panel opens on ``sim_time`` and every series shows the whole mission (not the last
    seconds)."""
    import rerun.blueprint as rrb

    whole = rrb.VisibleTimeRange("sim_time", start=rrb.TimeRangeBoundary.infinite(),
                                 end=rrb.TimeRangeBoundary.infinite())

    def ts(name: str, *paths: str):
        return rrb.TimeSeriesView(name=name, origin="/", contents=list(paths),
                                  time_ranges=[whole])

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                ts("Fig 7.2 speed u (m/s)", "/plant/state/u_m_s", "/autopilot/ref/u_m_s"),
                ts("Fig 7.3 roll phi (deg)", "/plant/state/phi_deg"),
                ts("Fig 7.3 roll rate p (deg/s)", "/plant/state/p_deg_s"),
                ts("Fig 7.4 heading psi (deg)", "/plant/state/psi_deg",
                   "/autopilot/ref/psi_deg"),
                ts("Fig 7.5 depth: -z (m, up; deeper is lower)", "/plant/state/minus_z_m",
                   "/autopilot/ref/minus_depth_m"),
                ts("Fig 7.5 pitch theta (deg)", "/plant/state/theta_deg"),
                ts("depth law: mode and sigma", "/autopilot/depth_mode", "/autopilot/sigma"),
            ),
            rrb.Vertical(
                rrb.Spatial3DView(name="Fig 7.6 path and vehicle (m, NED)", origin="/world",
                                  time_ranges=[whole]),
                ts("fins (deg): command vs delivered", "/autopilot/cmd/delta_s_deg",
                   "/plant/actuators/delta_s_deg", "/autopilot/cmd/delta_r_deg",
                   "/plant/actuators/delta_r_deg"),
                ts("thrust X_prop (N): command vs delivered", "/autopilot/cmd/x_prop_n",
                   "/plant/actuators/x_prop_n"),
                ts("bus counters (frames)", "/plant/bus/frames_received",
                   "/plant/bus/commands_rejected", "/autopilot/bus/**"),
                ts("autopilot compute time (us)", "/autopilot/loop/**"),
                ts("plant lockstep wait (ms)", "/plant/bus/lockstep_wait_ms"),
                rrb.TextLogView(name="events", origin="/", contents=["/autopilot/events",
                                                                     "/plant/events"]),
            ),
        ),
        rrb.TimePanel(timeline="sim_time", state="expanded"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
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


def _open_capture(path: Path, mode: str):
    """A binary capture file; through gzip (level 1, written as it goes) when its name ends
    in .gz (compact records, :func:`hil.recordstream.capture_name`)."""
    if str(path).endswith(".gz"):
        import gzip
        import io

        return io.BufferedWriter(gzip.GzipFile(path, mode, compresslevel=1), 1 << 16)
    return open(path, mode)


class TlogWriter:
    """MAVLink telemetry log: [uint64 big-endian microseconds][one packet]..., one entry per
    packet (a datagram of several packets is split), as mavlogdump.py reads it."""

    def __init__(self, path: Path, epoch_s: float | None = None) -> None:
        """``epoch_s``: added to the sim time of every entry (default
        :func:`hil.capture_time.run_epoch`)."""
        self.fh = _open_capture(path, "wb")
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
    Frames are held in memory up to :data:`CAPTURE_HOLD_BYTES` of records, then formatted in
    bulk by :class:`hil.transports.canhub.CandumpLog` and handed to the file (no file I/O per
    tick; memory bounded whatever the mission's length)."""

    def __init__(self, path: Path, channel: str = "can0", epoch_s: float | None = None,
                 hold_bytes: int | None = None) -> None:
        from hil.transports.canhub import RECORD, CandumpLog

        self.path, self.channel = path, channel
        self.epoch_s = float(run_epoch() if epoch_s is None else epoch_s)
        self._rec = RECORD.pack
        self._log = CandumpLog(str(path), channel=channel, epoch_s=self.epoch_s,
                               hold_bytes=CAPTURE_HOLD_BYTES if hold_bytes is None
                               else hold_bytes)

    def write(self, t_s: float, frame_id: int, data: bytes) -> None:
        self._log.write(self._rec(t_s, frame_id, len(data), data))

    def packets(self, t_s: float, packets) -> None:
        """Log CAN :class:`protocol.packet.Packet` s at sim time ``t_s``."""
        rec = self._rec
        self._log.write(b"".join(rec(t_s, fid, len(data), data) for _, fid, data in packets))

    def close(self) -> None:
        self._log.close()
