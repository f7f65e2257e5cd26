"""Transports: the same small interface over python-can's virtual bus, the CAN hub and UDP."""

from __future__ import annotations

import contextlib
import logging
import socket
import struct
import threading
import time

import can
import pytest

from hil.transports.can_link import CanTransport, TransportError
from hil.transports.canhub import CanHubBus, HubServer, pack, unpack
from hil.transports.mavlink_udp import UdpTransport, free_udp_ports
from protocol.mavlink import MavlinkLink
from protocol.packet import Packet


def _exchange(a, b, frames):
    a.send(frames)
    got = [b.recv(1.0) for _ in frames]
    assert got == frames
    assert b.recv(0.05) is None


FRAMES = [Packet.can(0x100, bytes(range(8))), Packet.can(0x020, b"\x01" * 8),
          Packet.can(0x7FF, b"\xff" * 8)]
PAIRS = [(p.id, p.data) for p in FRAMES]  # what the fast paths read: (id, data)


def _dgrams(*data: bytes) -> list[Packet]:
    return [MavlinkLink.packet(d) for d in data]


def test_virtual_bus_inside_one_process():
    a = CanTransport("virtual", "tork-test-1")
    b = CanTransport("virtual", "tork-test-1")
    try:
        _exchange(a, b, FRAMES)
        assert a.stats()["frames_sent"] == 3 and b.stats()["frames_received"] == 3
    finally:
        a.close()
        b.close()


def test_own_frames_are_not_delivered_when_the_bus_echoes():
    a = CanTransport("virtual", "tork-test-2", receive_own_messages=True)
    try:
        a.ignore_ids = {0x100}
        a.send([FRAMES[0]])
        assert a.recv(0.05) is None and a.echoes == 1
    finally:
        a.close()


def test_hub_forwards_in_order_between_clients():
    srv = HubServer(0)
    t = threading.Thread(target=srv.serve, kwargs={"stop_after_idle_s": 2.0}, daemon=True)
    t.start()
    a = CanTransport("torkhub", f"127.0.0.1:{srv.port}")
    b = CanTransport("torkhub", f"127.0.0.1:{srv.port}")
    c = CanTransport("torkhub", f"127.0.0.1:{srv.port}")
    try:
        _exchange(a, b, FRAMES * 50)
        assert [c.recv(1.0) for _ in range(150)] == FRAMES * 50  # every other client gets all
        assert a.recv(0.05) is None  # not the sender
    finally:
        for x in (a, b, c):
            x.close()


def test_hub_record_round_trip():
    m = can.Message(arbitration_id=0x1ABCDEF, is_extended_id=True, data=b"\x01\x02", dlc=2,
                    timestamp=1.5)
    back = unpack(pack(m))
    assert (back.arbitration_id, back.is_extended_id, bytes(back.data), back.timestamp) == (
        0x1ABCDEF, True, b"\x01\x02", 1.5)


def test_hub_refuses_anything_but_loopback():
    with pytest.raises(ValueError):
        HubServer(0, host="0.0.0.0")  # refused: the point of the test
    with pytest.raises(can.CanInitializationError):
        CanHubBus(channel="10.0.0.1:5000")


def test_multicast_is_refused_outside_a_private_netns(monkeypatch):
    monkeypatch.delenv("TORK_PRIVATE_NETNS", raising=False)
    with pytest.raises(TransportError, match="netns"):
        CanTransport("udp_multicast", "239.74.163.2")  # outside the netns: refused


def test_udp_pair_on_loopback():
    pa, pb = free_udp_ports(2)
    a, b = UdpTransport(pa, pb), UdpTransport(pb, pa)
    try:
        a.send(_dgrams(b"hello", b"world"))
        assert b.recv(1.0).data == b"hello" and b.recv(1.0).data == b"world"
        assert b.recv(0.05) is None
        assert a.sock.getsockname()[0] == "127.0.0.1"
    finally:
        a.close()
        b.close()


def test_a_bus_error_during_a_run_is_a_transport_error():
    """python-can's CanError is not an OSError: the transport says TransportError, which the
    processes turn into their transport exit code instead of a traceback."""
    a = CanTransport("virtual", "tork-test-err")
    try:
        def broken(*args, **kw):
            raise can.CanOperationError("hub lost")

        a.bus.send = broken
        a.bus.recv = broken
        with pytest.raises(TransportError, match="hub lost"):
            a.send(FRAMES)
        with pytest.raises(TransportError, match="hub lost"):
            a.recv(0.01)
    finally:
        a.close()


def test_can_options_are_parsed_once_for_both_processes():
    from hil.transports.can_link import parse_can_options

    assert parse_can_options(["bitrate=500000", "fd=no"]) == {"bitrate": 500000, "fd": "no"}
    for bad in (["bitrate"], ["=5"]):
        with pytest.raises(ValueError, match="KEY=VALUE"):
            parse_can_options(bad)


def _serve(srv):
    t = threading.Thread(target=srv.serve, kwargs={"stop_after_idle_s": 2.0}, daemon=True)
    t.start()
    return t


def _wait_clients(srv, n, timeout_s=5.0):
    deadline = time.monotonic() + timeout_s
    while len(srv.clients) < n:
        assert time.monotonic() < deadline, "the hub did not accept every client"
        time.sleep(0.01)


def test_hub_accepts_waiting_clients_before_it_forwards():
    """A client whose connect() returned before a frame was sent gets that frame: the hub
    accepts every waiting connection before it forwards what arrived in the same round."""
    srv = HubServer(0)
    sender = socket.create_connection(("127.0.0.1", srv.port))
    srv._accept()
    late = [socket.create_connection(("127.0.0.1", srv.port)) for _ in range(3)]
    records = b"".join(pack(can.Message(arbitration_id=0x100 + i, is_extended_id=False,
                                        data=bytes(8))) for i in range(10))
    sender.sendall(records)
    time.sleep(0.1)  # the connections and the frames wait in the kernel together
    _serve(srv)
    try:
        for s in late:
            s.settimeout(2.0)
            got = b""
            with contextlib.suppress(TimeoutError):
                while len(got) < len(records):
                    got += s.recv(4096)
            assert got == records
    finally:
        for s in (sender, *late):
            s.close()


def test_hub_drops_a_client_that_stops_reading_and_serves_the_others(caplog):
    """A client that never reads must not freeze the single-threaded hub: once more than
    the bound waits for it, the hub drops it and keeps forwarding to the others."""
    caplog.set_level(logging.WARNING, logger="hil.transports.canhub")
    srv = HubServer(0)  # drops a client with more than 1 MiB waiting for it
    _serve(srv)
    stalled = socket.socket()
    stalled.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    stalled.connect(("127.0.0.1", srv.port))  # never reads
    reader = socket.create_connection(("127.0.0.1", srv.port))
    sender = socket.create_connection(("127.0.0.1", srv.port))
    sender.settimeout(10.0)  # a hub blocked on the stalled client stops reading the sender
    _wait_clients(srv, 3)
    (hub_side,) = [c for c in list(srv.clients) if c.getpeername() == stalled.getsockname()]
    hub_side.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 4096)  # no kernel autotuning
    records = b"".join(pack(can.Message(arbitration_id=i % 0x7FF, is_extended_id=False,
                                        data=i.to_bytes(8, "little")))
                       for i in range(100_000))  # 2.4 MB, far past the stalled buffers
    got = bytearray()

    def read():
        reader.settimeout(10.0)
        while len(got) < len(records):
            chunk = reader.recv(1 << 16)
            if not chunk:
                return
            got.extend(chunk)

    t = threading.Thread(target=read, daemon=True)
    t.start()
    try:
        for i in range(0, len(records), 24 * 1000):
            sender.sendall(records[i:i + 24 * 1000])
        t.join(15.0)
        assert bytes(got) == records  # every frame, in order, to the client that reads
        assert srv.dropped_clients == 1
        assert "stopped reading" in caplog.text
        assert len(srv.clients) == 2
    finally:
        for s in (stalled, reader, sender):
            s.close()


def test_client_send_gives_up_on_a_hub_that_does_not_read():
    """write_queued waits at most tx_timeout_s, then raises CanOperationError, and the
    bus stays failed (a write cut off mid-record leaves the stream unusable)."""
    lsock = socket.create_server(("127.0.0.1", 0))
    lsock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    bus = CanHubBus(channel=f"127.0.0.1:{lsock.getsockname()[1]}", tx_timeout_s=0.2)
    bus._sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 4096)
    conn, _ = lsock.accept()  # a hub that never reads
    outcome = []

    def flood():
        try:
            for _ in range(100_000):
                bus.send_raw([(0x100, bytes(8))] * 1000)
        except Exception as exc:  # the outcome under test
            outcome.append(exc)

    t = threading.Thread(target=flood, daemon=True)
    try:
        t0 = time.monotonic()
        t.start()
        t.join(10.0)
        assert not t.is_alive(), "send kept retrying against a hub that does not read"
        assert len(outcome) == 1 and isinstance(outcome[0], can.CanOperationError)
        assert "did not take the frames within 0.2 s" in str(outcome[0])
        assert time.monotonic() - t0 < 5.0
        with pytest.raises(can.CanOperationError):
            bus.send(can.Message(arbitration_id=1, is_extended_id=False, data=b"\0"))
        with pytest.raises(can.CanOperationError):
            bus.recv(0.01)
    finally:
        bus.shutdown()  # no exception from a failed bus
        conn.close()
        lsock.close()


def test_a_lost_hub_is_a_can_operation_error():
    """The contract the nodes rely on: the hub closing or resetting the connection surfaces
    as python-can's CanOperationError, from recv and from send, never as a bare OSError."""
    lsock = socket.create_server(("127.0.0.1", 0))
    port = lsock.getsockname()[1]
    try:
        bus = CanHubBus(channel=f"127.0.0.1:{port}")
        conn, _ = lsock.accept()
        conn.close()
        with pytest.raises(can.CanOperationError, match="closed"):
            bus.recv(1.0)
        bus.shutdown()

        bus = CanHubBus(channel=f"127.0.0.1:{port}")
        conn, _ = lsock.accept()
        conn.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        conn.close()  # a reset, as when the hub process is killed
        with pytest.raises(can.CanOperationError):
            for _ in range(100):
                bus.send(can.Message(arbitration_id=1, is_extended_id=False, data=b"\0"))
                time.sleep(0.01)
        bus.shutdown()
    finally:
        lsock.close()


# --- batched paths: one read for everything pending, one write per tick ---------------------


def test_hub_hands_a_ticks_frames_over_in_one_batch():
    srv = HubServer(0)
    _serve(srv)
    a = CanTransport("torkhub", f"127.0.0.1:{srv.port}")
    b = CanTransport("torkhub", f"127.0.0.1:{srv.port}")
    try:
        _wait_clients(srv, 2)
        frames = FRAMES * 4
        a.send(frames, 1.25)
        got = []
        while len(got) < len(frames):
            batch = b.recv_batch(1.0)
            assert batch, "nothing arrived"
            got += batch
        assert got == frames and b.recv_batch(0.05) == []
        assert b.stats()["frames_received"] == len(frames)
    finally:
        a.close()
        b.close()


def test_hub_clients_take_the_local_socket_and_fall_back_to_tcp():
    srv = HubServer(0)
    _serve(srv)
    local = CanHubBus(channel=f"127.0.0.1:{srv.port}")
    tcp = CanHubBus(channel=f"127.0.0.1:{srv.port}", local=False)
    try:
        assert local._sock.family == socket.AF_UNIX
        assert tcp._sock.family == socket.AF_INET
        _wait_clients(srv, 2)
        local.send_raw(FRAMES, 0.5)
        got = []
        deadline = time.monotonic() + 2.0
        while len(got) < 3 and time.monotonic() < deadline:
            frames, _ = tcp.drain_raw()
            got += frames
        assert got == PAIRS
    finally:
        local.shutdown()
        tcp.shutdown()


@pytest.mark.parametrize("hold_bytes", [0, 30, 1 << 20])
def test_hub_capture_is_what_python_cans_writer_writes(tmp_path, hold_bytes):
    """The hub formats its candump -L capture itself (in bulk); line for line it is python-can's
    CanutilsLogWriter's output, extended and remote frames and a timestamp below the first
    one included."""
    from hil.transports.canhub import CandumpLog

    msgs = [can.Message(timestamp=2.5, arbitration_id=0x123, is_extended_id=False,
                        data=b"\x01\xab"),
            can.Message(timestamp=1.0, arbitration_id=0x1ABCDEF, is_extended_id=True,
                        data=bytes(range(8))),
            can.Message(timestamp=3.000001, arbitration_id=0x7FF, is_extended_id=False,
                        is_remote_frame=True, dlc=4),
            can.Message(timestamp=4.0, arbitration_id=0x10, is_extended_id=False, data=b"")]
    ours = CandumpLog(str(tmp_path / "ours.log"), hold_bytes=hold_bytes)
    ours.write(b"".join(pack(m) for m in msgs[:2]))
    ours.write(b"".join(pack(m) for m in msgs[2:]))
    ours.close()
    ref = can.CanutilsLogWriter(str(tmp_path / "ref.log"), channel="can0")
    for m in msgs:
        ref.on_message_received(unpack(pack(m)))
    ref.stop()
    assert (tmp_path / "ours.log").read_text() == (tmp_path / "ref.log").read_text()


def test_plant_capture_is_what_python_cans_writer_writes(tmp_path):
    from hil.recording import CandumpWriter

    frames = [(0.01 * i, 0x100 + i % 3, bytes([i % 256]) * (i % 9)) for i in range(50)]
    ours = CandumpWriter(tmp_path / "ours.log", epoch_s=0.0)  # sim time only, as ref
    for f in frames:
        ours.write(*f)
    ours.close()
    ref = can.CanutilsLogWriter(str(tmp_path / "ref.log"), channel="can0")
    for t, fid, data in frames:
        ref.on_message_received(can.Message(timestamp=t, arbitration_id=fid, data=data,
                                            is_extended_id=False))
    ref.stop()
    assert (tmp_path / "ours.log").read_text() == (tmp_path / "ref.log").read_text()


@pytest.mark.parametrize("use_mmsg", [True, False])
def test_multisocket_moves_many_datagrams_per_call(use_mmsg):
    from hil.transports.mmsg import MultiSocket

    a, b = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2))
    try:
        for s in (a, b):
            s.bind(("127.0.0.1", 0))
        ma = MultiSocket(a, 64, 8, b.getsockname(), use_mmsg=use_mmsg)
        mb = MultiSocket(b, 64, 8, use_mmsg=use_mmsg)
        sent = [bytes([i]) * (i + 1) for i in range(20)]
        assert ma.send_all(sent) == 20
        got, more = [], True
        while more:
            batch, more = mb.recv_all()
            assert len(batch) <= 8
            got += batch
        assert got == sent
        assert mb.recv_all() == ([], False)  # nothing queued: no wait, nothing
    finally:
        a.close()
        b.close()


def test_multisocket_counts_a_datagram_too_long_for_its_slot():
    from hil.transports.mmsg import MultiSocket

    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_DGRAM)
    try:
        ms = MultiSocket(b, 8, 4)
        a.send(b"0123456789")
        a.send(b"ok")
        assert ms.recv_all()[0] == [b"ok"] and ms.truncated == 1
    finally:
        a.close()
        b.close()


class _FakeCanBus:
    """What the socketcan path uses of python-can's bus: the raw socket (a datagram socket
    pair stands in for CAN_RAW) and the protocol."""

    protocol = can.CanProtocol.CAN_20

    def __init__(self, sock):
        self.socket = sock


def test_socketcan_path_reads_can_frames_and_passes_over_error_remote_and_extended():
    from hil.transports.fastpath import (
        CAN_EFF_FLAG,
        CAN_ERR_FLAG,
        CAN_FRAME,
        CAN_RTR_FLAG,
        _SocketcanPath,
    )

    kernel, ours = socket.socketpair(socket.AF_UNIX, socket.SOCK_DGRAM)
    try:
        path = _SocketcanPath(_FakeCanBus(ours))
        for fid, data in [(0x100, b"\x01\x02\x03"), (0x7FF, bytes(8))]:
            kernel.send(CAN_FRAME.pack(fid, len(data), data))
        kernel.send(CAN_FRAME.pack(CAN_ERR_FLAG | 0x4, 8, bytes(8)))
        kernel.send(CAN_FRAME.pack(CAN_RTR_FLAG | 0x123, 0, b""))
        kernel.send(CAN_FRAME.pack(CAN_EFF_FLAG | 0x100, 2, b"\x05\x06"))
        frames, more = path.drain()
        assert frames == [(0x100, b"\x01\x02\x03"), (0x7FF, bytes(8))] and not more
        assert path.stats()["error_frames"] == 1 and path.stats()["other_frames"] == 2
        path.send([Packet.can(0x020, b"\xaa" * 8), Packet.can(0x021, b"\xbb")], 0.0)  # one call
        assert kernel.recv(64) == CAN_FRAME.pack(0x020, 8, b"\xaa" * 8)
        assert kernel.recv(64) == CAN_FRAME.pack(0x021, 1, b"\xbb")
        with pytest.raises(can.CanOperationError):
            path.send([Packet.can(0x800, b"")], 0.0)  # not a standard id
    finally:
        kernel.close()
        ours.close()


class _FakeMulticast:
    def __init__(self, sock, port):
        self._socket, self.group, self.port, self.max_buffer = sock, "127.0.0.1", port, 4096
        self.ip_version = 4


def test_multicast_path_is_python_cans_wire_format_and_survives_garbage():
    """udp_multicast datagrams are python-can's (a msgpack map per frame, byte for byte what
    pack_message makes); a datagram that is not a frame is counted, never raised."""
    from can.interfaces.udp_multicast.utils import pack_message

    from hil.transports.fastpath import _MulticastPath

    a, b = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2))
    try:
        for s in (a, b):
            s.bind(("127.0.0.1", 0))
        bus = type("Bus", (), {"protocol": can.CanProtocol.CAN_20})()
        bus._multicast = _FakeMulticast(a, b.getsockname()[1])
        tx = _MulticastPath(bus)
        for ts, fid, data in [(0.01, 0x100, bytes(8)), (12.5, 0x7FF, b"\x01\x02")]:
            ref = pack_message(can.Message(arbitration_id=fid, data=data, is_extended_id=False,
                                           timestamp=ts))
            assert tx.datagram(fid, data, ts) == ref
        tx.send(FRAMES, 1.0)
        a.sendto(b"\xc1 not msgpack", b.getsockname())
        a.sendto(pack_message(can.Message(arbitration_id=0x1234, is_extended_id=True)),
                 b.getsockname())
        bus_b = type("Bus", (), {"protocol": can.CanProtocol.CAN_20})()
        bus_b._multicast = _FakeMulticast(b, a.getsockname()[1])
        rx = _MulticastPath(bus_b)
        time.sleep(0.05)
        frames, _ = rx.drain()
        assert frames == PAIRS
        assert rx.stats()["bad_datagrams"] == 1 and rx.stats()["other_frames"] == 1
    finally:
        a.close()
        b.close()


def test_udp_transport_takes_every_queued_datagram_in_one_batch():
    pa, pb = free_udp_ports(2)
    a, b = UdpTransport(pa, pb), UdpTransport(pb, pa)
    try:
        a.send(_dgrams(b"one", b"", b"two", b"three"))
        got = []
        deadline = time.monotonic() + 2.0
        while len(got) < 3 and time.monotonic() < deadline:
            got += b.recv_batch(1.0)
        assert got == _dgrams(b"one", b"two", b"three") and b.recv_batch(0.05) == []
        assert a.stats()["datagrams_sent"] == 3 and b.stats()["datagrams_received"] == 3
    finally:
        a.close()
        b.close()


def test_waiter_waits_for_readable_or_the_timeout_and_returns_on_a_signal():
    import signal

    from hil.transports.mmsg import Waiter

    a, b = socket.socketpair()
    old = signal.signal(signal.SIGALRM, lambda *args: None)
    try:
        w = Waiter(b.fileno())
        t0 = time.monotonic()
        assert not w.wait(0.05) and time.monotonic() - t0 >= 0.045
        a.send(b"x")
        assert w.wait(5.0) and w.wait(None) and w.wait(0.0)
        b.recv(1)
        signal.setitimer(signal.ITIMER_REAL, 0.05)
        t0 = time.monotonic()
        assert not w.wait(30.0)  # the signal ends the wait (the caller looks again)
        assert time.monotonic() - t0 < 10.0
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
        a.close()
        b.close()
