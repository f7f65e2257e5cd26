"""The lockstep answer probe (hil/transports/probe.py): when it spins, how its target moves,
its bounds, and a UDP transport pair that uses it delivering what was sent."""

from __future__ import annotations

import math
import threading
import time

import pytest

from hil.transports.mavlink_udp import UdpTransport, free_udp_ports
from hil.transports.probe import DOWN_S, UP_S, AnswerProbe, fast_clock
from protocol.packet import Link, Packet


class FakeClock:
    def __init__(self, step: float = 1e-6) -> None:
        self.t, self.step, self.reads = 0.0, step, 0

    def __call__(self) -> float:
        self.reads += 1
        self.t += self.step
        return self.t


def probe(cap_s: float = 300e-6) -> tuple[AnswerProbe, FakeClock]:
    p = AnswerProbe(cap_s)
    p._clock = clock = FakeClock()
    return p, clock


def test_no_spin_before_an_answer_was_seen_then_the_first_answer_sets_the_target():
    p, clock = probe()
    p.sent()
    assert not p.spin(0.5)  # target unknown: sleep
    assert p.skipped == 1
    clock.t += 150e-6  # the answer came while it slept
    p.woken()
    assert 150e-6 <= p.target < 160e-6
    p.sent()
    t_sent = clock.t
    assert p.spin(0.5)  # due within the cap: spins on the clock to the due time
    assert clock.t >= t_sent + p.target


def test_only_the_first_wait_after_a_send_spins():
    p, _ = probe()
    p.target = 50e-6
    p.sent()
    assert p.spin(None)
    p.result(False)
    assert not p.spin(None)  # the second wait (the answer incomplete, a miss) sleeps
    p.sent()
    assert p.spin(None)


def test_hits_pull_the_target_in_and_misses_push_it_out():
    p, _ = probe()
    p.target = 100e-6
    p.sent()
    p.spin(None)
    p.result(True)
    assert p.target == pytest.approx(100e-6 - DOWN_S)
    p.sent()
    p.spin(None)
    p.result(False)
    assert p.target == pytest.approx(100e-6 - DOWN_S + UP_S)
    assert (p.hits, p.misses) == (1, 1)
    assert p.stats()["probe_target_us"] == pytest.approx(106.0)


def test_the_spin_is_bounded_by_the_cap_and_the_timeout():
    p, clock = probe(cap_s=100e-6)
    p.target = 250e-6  # due later than the cap: sleep (a loaded machine)
    p.sent()
    assert not p.spin(None)
    p.target = 80e-6
    p.sent()
    assert not p.spin(50e-6)  # due after the caller's timeout
    p.sent()
    reads = clock.reads
    assert p.spin(1.0)
    assert clock.reads - reads <= 100  # spun about 80 us of 1 us reads, no more


def test_an_answer_later_than_the_cap_does_not_turn_it_on():
    p, clock = probe(cap_s=100e-6)
    p.sent()
    assert not p.spin(None)
    clock.t += 5e-3
    p.woken()
    assert math.isinf(p.target)
    assert p.stats()["probe_target_us"] is None


def test_the_clock_is_a_vdso_call_here():
    assert fast_clock()


def test_udp_pair_with_the_probe_delivers_every_answer_in_order():
    a_port, b_port = free_udp_ports(2)
    a, b = UdpTransport(a_port, b_port), UdpTransport(b_port, a_port)
    a.probe = AnswerProbe(300e-6)
    n = 300
    done = threading.Event()

    def echo() -> None:  # the peer: answers each datagram after ~50 us of work
        got = 0
        while got < n:
            for p in b.recv_batch(1.0):
                t_end = time.perf_counter() + 50e-6
                while time.perf_counter() < t_end:
                    pass
                b.send([Packet(Link.MAVLINK, 0, p.data + b"!")])
                got += 1
        done.set()

    th = threading.Thread(target=echo, daemon=True)
    th.start()
    try:
        for i in range(n):
            a.send([Packet(Link.MAVLINK, 0, i.to_bytes(4, "little"))])
            got = []
            while not got:
                got = a.recv_batch(1.0)
            assert [p.data for p in got] == [i.to_bytes(4, "little") + b"!"]
        assert done.wait(5.0)
        st = a.stats()
        assert st["probe_hits"] + st["probe_misses"] + st["probe_skipped"] == n
        assert st["probe_hits"] + st["probe_misses"] > 0  # it learned the answer's time
    finally:
        th.join(5.0)
        a.close()
        b.close()


def test_can_hub_pair_with_the_probe_delivers_every_answer_in_order():
    from hil.transports.can_link import CanTransport
    from hil.transports.canhub import HubServer

    srv = HubServer(0)
    th = threading.Thread(target=srv.serve, kwargs={"stop_after_idle_s": 2.0}, daemon=True)
    th.start()
    a = CanTransport("torkhub", f"127.0.0.1:{srv.port}")
    b = CanTransport("torkhub", f"127.0.0.1:{srv.port}")
    a.probe = AnswerProbe(300e-6)
    try:
        for i in range(200):
            a.send([Packet(Link.CAN, 0x100, i.to_bytes(8, "little"))])
            got = []
            while not got:
                got = b.recv_batch(1.0)
            b.send([Packet(Link.CAN, 0x180, p.data) for p in got])
            back = []
            while not back:
                back = a.recv_batch(1.0)
            assert [(p.id, p.data) for p in back] == [(0x180, i.to_bytes(8, "little"))]
        st = a.stats()
        assert st["probe_hits"] + st["probe_misses"] + st["probe_skipped"] == 200
    finally:
        a.close()
        b.close()
