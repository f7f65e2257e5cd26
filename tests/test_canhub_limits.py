"""The CAN bus server under hostile clients (issue 14), over real sockets on 127.0.0.1: total
memory bounded whatever the clients (a connection flood plus a frame flood), idle and silent
clients dropped after a time-out, and fair queuing (a flooding sender is throttled and dropped,
never the well-behaved reader)."""

from __future__ import annotations

import contextlib
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

from hil.transports.canhub import RECORD, HubServer

ROOT = Path(__file__).resolve().parents[1]


def _record(i: int, aid: int = 0x100) -> bytes:
    return RECORD.pack(0.0, aid, 8, struct.pack("<Q", i))


def _serve(srv: HubServer) -> threading.Thread:
    t = threading.Thread(target=srv.serve, kwargs={"stop_after_idle_s": 3.0}, daemon=True)
    t.start()
    return t


def _wait(cond, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not cond():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise AssertionError("no VmRSS")


def test_hub_memory_is_bounded_under_a_connection_and_frame_flood(tmp_path):
    """200 idle clients (never read, never send) and a sender of 12 MB of frames: the hub's
    resident memory stays under 64 MB (it was 174 MB with a 1 MiB queue per client)."""
    port_file = tmp_path / "port"
    hub = subprocess.Popen([sys.executable, "-m", "hil.transports.canhub", "--port", "0",
                            "--port-file", str(port_file)], cwd=ROOT,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    idle: list[socket.socket] = []
    try:
        _wait(port_file.exists)
        port = int(port_file.read_text())
        for _ in range(200):
            s = socket.socket()
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            with contextlib.suppress(OSError):
                s.connect(("127.0.0.1", port))
            idle.append(s)
        sender = socket.create_connection(("127.0.0.1", port), timeout=2.0)
        block = b"".join(_record(i) for i in range(4096))  # 96 KiB
        peak = 0.0
        with contextlib.suppress(OSError):  # the hub may drop or pause the sender
            for k in range(128):
                sender.sendall(block)
                if k % 16 == 0:
                    peak = max(peak, _rss_mb(hub.pid))
        time.sleep(0.5)
        peak = max(peak, _rss_mb(hub.pid))
        assert hub.poll() is None, "the hub died"
        assert peak <= 64.0, f"hub resident memory {peak:.1f} MB"
        sender.close()
    finally:
        for s in idle:
            s.close()
        hub.terminate()
        hub.wait(10)


def test_connections_beyond_the_limit_are_refused():
    srv = HubServer(0, max_clients=4, silent_timeout_s=None)
    _serve(srv)
    socks = [socket.create_connection(("127.0.0.1", srv.port)) for _ in range(10)]
    try:
        _wait(lambda: srv.refused_clients == 6)
        assert len(srv.clients) == 4
    finally:
        for s in socks:
            s.close()


def test_silent_and_stalled_clients_are_dropped_after_a_time_out():
    srv = HubServer(0, silent_timeout_s=0.6)
    _serve(srv)
    silent = socket.create_connection(("127.0.0.1", srv.port))
    talker = socket.create_connection(("127.0.0.1", srv.port))
    stop = threading.Event()

    def talk():
        i = 0
        while not stop.is_set():
            talker.sendall(_record(i))
            with contextlib.suppress(BlockingIOError):
                talker.recv(1 << 16, socket.MSG_DONTWAIT)
            i += 1
            time.sleep(0.02)

    t = threading.Thread(target=talk, daemon=True)
    try:
        _wait(lambda: len(srv.clients) == 2, 5.0)
        t.start()
        _wait(lambda: srv.dropped_silent == 1, 5.0)
        time.sleep(0.8)
        assert len(srv.clients) == 1 and srv.dropped_silent == 1  # the talker stays
    finally:
        stop.set()
        t.join(2.0)
        silent.close()
        talker.close()


def test_a_flooder_is_throttled_and_dropped_never_the_reader():
    """The probe that dropped the autopilot: a second node floods valid frames while the
    plant sends at its pace and the autopilot reads (slower than the flood). The flooder is
    paused and then dropped; the autopilot keeps every plant frame, in order."""
    srv = HubServer(0, silent_timeout_s=None)
    _serve(srv)
    plant = socket.create_connection(("127.0.0.1", srv.port))
    autopilot = socket.create_connection(("127.0.0.1", srv.port))
    flooder = socket.create_connection(("127.0.0.1", srv.port))
    flooder.settimeout(5.0)
    _wait(lambda: len(srv.clients) == 3, 5.0)
    n_plant = 300
    got = bytearray()
    done = threading.Event()

    def read():  # the autopilot: reads in small bites with some work between them
        autopilot.settimeout(5.0)
        seen = 0
        with contextlib.suppress(OSError):
            while seen < n_plant:
                chunk = autopilot.recv(8192)
                if not chunk:
                    break
                whole = len(got) - len(got) % RECORD.size
                got.extend(chunk)
                end = len(got) - len(got) % RECORD.size
                seen += sum(1 for (_, aid, *_r) in RECORD.iter_unpack(bytes(got[whole:end]))
                            if aid == 0x200)
                time.sleep(0.0005)
        done.set()

    def plant_reads():  # the plant reads what comes to it (the flood too)
        with contextlib.suppress(OSError):
            while plant.recv(1 << 16):
                pass

    def flood():
        block = b"".join(_record(i, 0x300) for i in range(2048))
        with contextlib.suppress(OSError):
            for _ in range(2000):
                flooder.sendall(block)

    threads = [threading.Thread(target=f, daemon=True) for f in (read, plant_reads, flood)]
    try:
        for t in threads:
            t.start()
        for i in range(n_plant):
            plant.sendall(_record(i, 0x200))
            time.sleep(0.002)
        assert done.wait(30.0)
        whole = bytes(got[:len(got) - len(got) % RECORD.size])
        plant_frames = [data for (_, aid, _, data) in RECORD.iter_unpack(whole) if aid == 0x200]
        assert plant_frames == [struct.pack("<Q", i) for i in range(n_plant)]
        assert srv.dropped_flooders == 1 and srv.dropped_clients == 0
        assert len(srv.clients) == 2
    finally:
        for s in (plant, autopilot, flooder):
            s.close()


def test_dropping_a_sender_keeps_a_half_sent_record_whole():
    """A dropped sender's frames leave the others' queues, except the piece at the head,
    which may be half on the wire: cutting it would shift every later record."""
    from hil.transports.canhub import _Client

    srv = HubServer(0, silent_timeout_s=None)
    pairs = [socket.socketpair() for _ in range(2)]
    try:
        clients = []
        for hub_side, _peer in pairs:
            hub_side.setblocking(False)
            c = _Client(f"pair:{hub_side.fileno()}", time.monotonic())
            srv.clients[hub_side] = c
            srv._conn_of[c] = hub_side
            srv._by_fd[hub_side.fileno()] = hub_side
            srv.poller.register(hub_side.fileno(), 0)
            clients.append(c)
        reader, sender = clients
        recs = b"".join(_record(i) for i in range(5))
        srv._add(reader, sender, memoryview(recs[:72])[5:])  # 5 bytes already sent
        srv._add(reader, sender, recs[72:])
        srv._drop(pairs[1][0])
        assert reader.tx_len == 72 - 5 and reader.tx_by_src == {sender: 67}
        srv._flush(pairs[0][0])
        pairs[0][1].settimeout(2.0)
        assert pairs[0][1].recv(4096) == recs[5:72]  # the record completed, nothing after
        assert not reader.tx and not reader.tx_by_src
    finally:
        srv.close()
        for a, b in pairs:
            a.close()
            b.close()
