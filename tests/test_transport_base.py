"""The transport interface (hil/transports/base.py) and its decorators: capture
(TappedTransport) and faults (hil.faults.FaultyTransport), on a fake transport and on the
real ones (no bus needed: a virtual python-can bus and two UDP sockets on 127.0.0.1)."""

from __future__ import annotations

import pytest

from hil.faults import FaultInjector, FaultyTransport
from hil.transports.base import TappedTransport, Transport, TransportError
from hil.transports.can_link import CanTransport
from hil.transports.mavlink_udp import UdpTransport, free_udp_ports
from protocol.can import CanLink
from protocol.kinds import kind
from protocol.packet import Link, Packet


class Fake(Transport):
    kind = "can"

    def __init__(self) -> None:
        super().__init__()
        self.out: list[tuple[list[Packet], float, int]] = []
        self.inbox: list[Packet] = []
        self.closed = False

    def send(self, packets, timestamp=0.0, tick=0):
        self.out.append((list(packets), timestamp, tick))
        self.sent += len(packets)

    def recv_batch(self, timeout):
        out, self.inbox = self.inbox, []
        self.received += len(out)
        return out

    def close(self):
        self.closed = True

    def stats(self):
        return {"frames_sent": self.sent}


class Writer:
    def __init__(self) -> None:
        self.rows: list[tuple[float, list[Packet]]] = []

    def packets(self, t_s, packets):
        self.rows.append((t_s, list(packets)))


def _frame(name: str, byte: int = 0) -> Packet:
    return Packet(Link.CAN, kind(name).frame_id, bytes([byte]) * 8)


def test_every_transport_is_one_and_an_incomplete_one_is_refused():
    assert issubclass(CanTransport, Transport) and issubclass(UdpTransport, Transport)

    class Half(Transport):
        def send(self, packets, timestamp=0.0, tick=0): ...

    with pytest.raises(TypeError, match="abstract"):
        Half()
    assert issubclass(TransportError, RuntimeError)


def test_faults_act_on_what_is_sent_by_component_and_tick():
    inner = Fake()
    t = FaultyTransport(inner, FaultInjector.from_specs(
        ["drop:nav_depth", "delay:nav_rates:ticks=2"], "plant"), CanLink().components)
    depth, rates, att = _frame("depth"), _frame("rates"), _frame("attitude")
    for k in range(4):
        t.send([att, rates, depth], k * 0.01, k)
    sent = [(p, tick) for p, _, tick in inner.out]
    assert sent[0] == ([att], 0)  # depth gone, rates held back
    assert sent[2][0] == [rates, att]  # tick 0's rates come out with tick 2
    assert all(depth not in p for p, _ in sent)
    assert t.sent == inner.sent == 1 + 1 + 2 + 2 and t.stats() == inner.stats()
    assert dict(t.injector.counts) == {"drop:nav_depth": 4, "delay:nav_rates:ticks=2": 4}


def test_the_tap_sees_what_went_out_after_the_faults_and_what_came_in():
    inner, w = Fake(), Writer()
    tap = TappedTransport(inner, w)
    t = FaultyTransport(tap, FaultInjector.from_specs(["off:nav_depth"], "plant"),
                        CanLink().components)
    t.send([_frame("depth"), _frame("attitude")], 0.5, 50)
    inner.inbox = [_frame("attitude", 7)]
    got = t.recv_batch(0.0)
    assert got == [_frame("attitude", 7)] and t.received == 1
    assert w.rows == [(0.5, [_frame("attitude")]), (0.5, got)]  # received: at the last send's
    tap.rx_time = 0.7
    inner.inbox = [_frame("rates")]
    assert t.recv(0.0) == _frame("rates") and w.rows[-1] == (0.7, [_frame("rates")])
    t.close()
    assert inner.closed


def test_udp_and_virtual_can_take_the_tick_and_hand_out_packets():
    a_port, b_port = free_udp_ports(2)
    with UdpTransport(a_port, b_port) as a, UdpTransport(b_port, a_port) as b:
        a.send([Packet(Link.MAVLINK, 0, b"\xfd" + b"x" * 20)], 0.1, 10)
        (p,) = b.recv_batch(2.0)
        assert p.data.startswith(b"\xfd") and b.received == 1 and a.sent == 1
    chan = f"tb-{a_port}"
    with CanTransport("virtual", chan) as x, CanTransport("virtual", chan) as y:
        x.send([_frame("depth", 3)], 0.0, 0)
        assert y.recv(2.0) == _frame("depth", 3)


def test_the_hub_clients_flush_tx_buffer_discards_as_python_can_says():
    import socket

    from hil.transports.canhub_client import CanHubBus

    lsock = socket.create_server(("127.0.0.1", 0))
    try:
        bus = CanHubBus(channel=f"127.0.0.1:{lsock.getsockname()[1]}", local=False)
        conn, _ = lsock.accept()
        conn.settimeout(0.3)
        with bus.batch():
            bus.send_raw([(0x100, bytes(8))])
            bus.flush_tx_buffer()  # discarded: nothing goes out
            bus.send_raw([(0x101, bytes(8))])
        data = conn.recv(1 << 16)
        from hil.transports.canhub import RECORD, RECORD_SIZE

        assert len(data) == RECORD_SIZE and RECORD.unpack(data)[1] == 0x101
        bus.shutdown()
        conn.close()
    finally:
        lsock.close()
