"""The socketcan transport on a kernel vcan0: frames, filters, error frames, can-utils.

Every test here carries the ``socketcan`` marker: it runs on the host when its kernel has CAN,
else inside the user-mode Linux guest (tests/socketcan_guest.py), never skipped for want of
vcan0. What the transport promises (hil/transports/can_link.py): python-can opens vcan0 with
error frames enabled and hands them over flagged; the project's :class:`CanTransport` drops
error and remote frames and passes python-can's acceptance filters to the kernel. The run's
``bus.log`` (candump -L format, sim-time stamps) is what can-utils read: ``candump`` records a
live lockstep run over vcan0 with every frame the plant logged (each id's frames in the same
order), and ``canplayer`` replays the log onto vcan0 frame for frame, in order.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import subprocess
import threading
import time
from dataclasses import replace
from pathlib import Path

import can
import pytest

from hil.inproc import run_inproc
from hil.links import make_quantizing_link
from hil.orchestrate import run_processes
from hil.scenario import load_scenario
from hil.summary import build_summary
from hil.transports.can_link import CanTransport
from protocol.packet import Packet

pytestmark = pytest.mark.socketcan
SCEN = Path(__file__).resolve().parents[1] / "hil" / "scenarios"
CH = "vcan0"
#: a data frame in candump -L format; python-can's writer (bus.log) adds the direction (R/T)
FRAME = re.compile(r"^\((\d+\.\d+)\) (\S+) ([0-9A-F]{3})#([0-9A-F]*)( [RT])?$")
MARK_ID = 0x7FF  # not a TORK id: brackets what candump recorded
RCVBUF = 16 << 20  # bytes: every frame of a 1 s run (about 900 frames, ~1 kB each queued)


def _bus(**kw) -> can.BusABC:
    return can.Bus(interface="socketcan", channel=CH, **kw)


def _drain(bus, timeout=0.3) -> list[can.Message]:
    out = []
    while (m := bus.recv(timeout)) is not None:
        out.append(m)
    return out


def _frames(lines) -> list[str]:
    """``ID#DATA`` of each data frame of candump -L lines (timestamps and channel dropped;
    remote frames, ``ID#R``, and the markers left out)."""
    out = []
    for ln in lines:
        m = FRAME.match(ln.strip())
        if m and int(m.group(3), 16) != MARK_ID:
            out.append(f"{m.group(3)}#{m.group(4)}")
    return out


def _by_id(frames: list[str]) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for f in frames:
        fid, data = f.split("#")
        out.setdefault(fid, []).append(data)
    return out


class Candump:
    """``candump -L vcan0`` in the background, bracketed by marker frames so that what it
    recorded in between is exactly what the bus carried."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.fh = open(path, "w")
        # a receive buffer for a whole short run: plant and autopilot may run in SCHED_FIFO
        # (hil.orchestrate), and on one CPU candump then reads only once they are done
        self.proc = subprocess.Popen(["candump", "-L", "-r", str(RCVBUF), CH],
                                     stdout=self.fh, text=True)
        self.tx = _bus()
        self._mark(b"\x01")

    def _mark(self, tag: bytes) -> None:
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:  # resend until candump shows it (it is listening)
            self.tx.send(can.Message(arbitration_id=MARK_ID, data=tag, is_extended_id=False))
            time.sleep(0.1)
            self.fh.flush()
            if f"{MARK_ID:03X}#{tag.hex().upper()}" in self.path.read_text():
                return
        raise AssertionError(f"candump never showed the marker; it wrote {self.text()!r}")

    def text(self) -> str:
        return self.path.read_text()

    def stop(self) -> list[str]:
        self._mark(b"\x02")
        self.proc.terminate()
        self.proc.wait(timeout=10)
        self.fh.close()
        self.tx.shutdown()
        lines = self.text().splitlines()
        first = max(i for i, ln in enumerate(lines) if ln.endswith(f"{MARK_ID:03X}#01"))
        last = min(i for i, ln in enumerate(lines) if ln.endswith(f"{MARK_ID:03X}#02"))
        return lines[first + 1:last]


def _short(seconds: float):
    sc = load_scenario(SCEN / "smoke_10s.toml")
    seg = replace(sc.schedule.segments[0], t1_s=seconds)
    return replace(sc, duration_s=seconds, schedule=replace(sc.schedule, segments=(seg,)))


class Jammer:
    """Answers every data frame on vcan0 with a remote frame of the same id and an error frame
    (what a faulty node and a bus error would put on the bus)."""

    def __init__(self) -> None:
        self.remote = self.error = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        # beside plant and autopilot in SCHED_FIFO (where the orchestrator may use it) this
        # thread would get the CPU only at the real-time throttle's 5 %
        with contextlib.suppress(OSError, AttributeError):
            os.sched_setscheduler(threading.get_native_id(), os.SCHED_FIFO,
                                  os.sched_param(1))
        bus = _bus(ignore_rx_error_frames=True)
        try:
            while not self._stop.is_set():
                m = bus.recv(0.05)
                if m is None or m.is_remote_frame or m.arbitration_id == MARK_ID:
                    continue
                bus.send(can.Message(arbitration_id=m.arbitration_id, is_remote_frame=True,
                                     dlc=m.dlc, is_extended_id=False))
                self.remote += 1
                bus.send(can.Message(arbitration_id=0x020, is_error_frame=True,  # BUSERROR
                                     data=bytes(8), is_extended_id=False))
                self.error += 1
        finally:
            bus.shutdown()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5)


@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory):
    """A 1 s lockstep run over vcan0 (no rerun recordings: seconds each to import in the
    guest) while a jammer adds remote and error frames and candump records the bus."""
    out = tmp_path_factory.mktemp("socketcan-run")
    sc = _short(1.0)
    dump = Candump(out / "candump.log")
    jam = Jammer()
    try:
        _, s, crashed = run_processes(sc, "socketcan", "lockstep", out / "run", progress=False,
                                      extra_plant=["--no-rerun"],
                                      extra_autopilot=["--no-rerun"])
    finally:
        jam.stop()
        recorded = dump.stop()
    assert not crashed, (out / "run" / "plant-server.stderr.log").read_text()
    return sc, out / "run", s, recorded, jam


def test_python_can_hands_over_error_and_remote_frames_and_the_transport_drops_them():
    raw, quiet, tx = _bus(), _bus(ignore_rx_error_frames=True), _bus()
    tp = CanTransport("socketcan", CH)
    try:
        tx.send(can.Message(arbitration_id=0x004, is_error_frame=True,  # CAN_ERR_CRTL
                            data=bytes([0, 0x10, 0, 0, 0, 0, 0, 0]), is_extended_id=False))
        tx.send(can.Message(arbitration_id=0x123, is_remote_frame=True, dlc=2,
                            is_extended_id=False))
        tx.send(can.Message(arbitration_id=0x124, data=b"\x01\x02", is_extended_id=False))
        got = _drain(raw)
        assert [(m.is_error_frame, m.is_remote_frame, m.arbitration_id) for m in got] == [
            (True, False, 0x004), (False, True, 0x123), (False, False, 0x124)]
        assert got[0].data[1] == 0x10  # the error class bits arrive as sent
        assert [m.arbitration_id for m in _drain(quiet)] == [0x123, 0x124]  # no error frame
        assert tp.recv(1.0) == Packet.can(0x124, b"\x01\x02")
        assert tp.recv(0.2) is None  # the error and remote frames were dropped, not queued
        assert tp.stats()["frames_received"] == 1
    finally:
        for b in (raw, quiet, tx):
            b.shutdown()
        tp.close()


def test_acceptance_filters_are_set_in_the_kernel():
    filters = [{"can_id": 0x100, "can_mask": 0x7F0, "extended": False}]
    flt, tx = _bus(can_filters=filters), _bus()
    tp = CanTransport("socketcan", CH, can_filters=[{"can_id": 0x7F0, "can_mask": 0x7FF,
                                                     "extended": False}])
    try:
        assert flt._is_filtered  # the kernel filters (CAN_RAW_FILTER), not python-can
        for fid in (0x0FF, 0x100, 0x10F, 0x110, 0x7F0, 0x7FE):
            tx.send(can.Message(arbitration_id=fid, data=bytes([fid & 0xFF]),
                                is_extended_id=False))
        assert [m.arbitration_id for m in _drain(flt)] == [0x100, 0x10F]
        assert tp.recv(1.0) == Packet.can(0x7F0, b"\xf0") and tp.recv(0.2) is None
    finally:
        flt.shutdown()
        tx.shutdown()
        tp.close()


def test_candump_records_the_run_as_its_bus_log(recorded_run):
    _, run, _, recorded, _ = recorded_run
    log = (run / "bus.log").read_text().splitlines()
    frames = _frames(log)
    assert len(frames) > 500  # 100 ticks of sensors, tick and commands
    assert all(FRAME.match(ln) for ln in log), [ln for ln in log if not FRAME.match(ln)][:3]
    # every frame that was on vcan0, each id's frames in the same order (across ids the plant
    # logs what it received when it reads it, which may come after its own next frame)
    assert len(_frames(recorded)) == len(frames)
    assert _by_id(_frames(recorded)) == _by_id(frames)


@pytest.mark.skipif(shutil.which("canplayer") is None, reason="can-utils missing")
def test_canplayer_replays_the_bus_log_onto_vcan0(recorded_run, tmp_path):
    log = recorded_run[1] / "bus.log"
    channel = FRAME.match(log.read_text().splitlines()[0]).group(2)
    dump = Candump(tmp_path / "replay.log")
    try:
        r = subprocess.run(["canplayer", "-I", str(log), f"{CH}={channel}"],
                           capture_output=True, text=True, timeout=60)
    finally:
        replayed = dump.stop()
    assert r.returncode == 0, r.stderr
    assert _frames(replayed) == _frames(log.read_text().splitlines())


def test_a_run_ignores_error_and_remote_frames_on_the_bus(recorded_run):
    """Every frame of the run was followed on vcan0 by a remote frame of its id and an error
    frame; the lockstep run still gives the in-process trajectory bit for bit."""
    sc, _, s, _, jam = recorded_run
    ref = build_summary(run_inproc(sc, make_quantizing_link("can", sc)), sc, "inproc")
    # it answered a good part of the run's ~600 frames (all of them on an idle machine; fewer
    # when the lockstep loops in SCHED_FIFO outrun its thread on a loaded one)
    assert jam.remote > 100 and jam.error == jam.remote
    assert s["trajectory_sha256"] == ref["trajectory_sha256"]
    assert s["bus"]["lost"] == 0 and s["bus"]["crc_faults"] == 0
    assert s["bus"]["frames_sent"] == s["bus"]["frames_received"]  # none of the jam counted
