"""MAVLink framing per datagram (issue 14): bounded work for a hostile datagram, no byte stream
kept across datagrams, a spoofed sequence number that cannot make the genuine packet a
repeat, and a mutation fuzz in which every accepted packet is an intact packet of the input."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from protocol import mavlink_codec as mc
from protocol.mavlink.framing import MAX_PACKETS, tile
from protocol.messages import (
    USABLE,
    ApMode,
    ApStatus,
    Attitude,
    BodyVelocity,
    DecodeStatus,
    Depth,
    FailsafeCause,
    PlantSample,
    Position,
    Rates,
    Tick,
)


def _sample(k: int, depth_m: float = 5.0) -> PlantSample:
    return PlantSample(Tick(k, k * 0.01, 0), Attitude(0.01, 0.1, 0.2), Rates(0.01, 0.02, 0.03),
                       BodyVelocity(1.5, 0.01, 0.02), Depth(depth_m), Position(k * 0.015, 0.3))


def test_a_64k_datagram_of_start_markers_costs_one_step():
    dec = mc.MavlinkDecoder()
    assert dec.feed(b"\xfd" * 65507) == [(DecodeStatus.WRONG_LENGTH, None, None)]
    assert dec.steps == 1 and dec.garbage_bytes == 65507
    # unsigned false starts back to back: still one header read per claimed packet, at most
    # MAX_PACKETS of them
    dec = mc.MavlinkDecoder()
    dec.feed(bytes([0xFD, 0, 0]) * 21835)
    assert dec.steps == 1


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=4000))
def test_work_per_datagram_is_bounded(data):
    dec = mc.MavlinkDecoder()
    dec.feed(data)
    assert dec.steps <= 2 * MAX_PACKETS


def test_a_truncated_datagram_does_not_swallow_the_next():
    enc, dec, asm = mc.MavlinkEncoder(*mc.PLANT_ID), mc.MavlinkDecoder(), mc.SampleAssembler()
    delivered = 0
    for k in range(200):
        genuine = enc.sample(_sample(k))
        # 20 bytes of a packet whose missing tail the genuine datagram would supply
        dec.feed(genuine[:20])
        delivered += sum(asm.push(d) is not None for d in dec.feed(genuine))
    assert delivered == 200


def test_a_spoofed_next_sequence_number_does_not_make_the_genuine_packet_a_repeat():
    plant, dec, asm = mc.MavlinkEncoder(*mc.PLANT_ID), mc.MavlinkDecoder(), mc.SampleAssembler()
    assert [asm.push(d) for d in dec.feed(plant.sample(_sample(0)))][-1] is not None
    spoofer = mc.MavlinkEncoder(*mc.PLANT_ID)
    spoofer._mav.seq = plant.seq  # the plant's next sequence number
    (d,) = dec.feed(spoofer.ap_status(ApStatus(ApMode.FAILSAFE, FailsafeCause.NONE, 0, 0)))
    assert d.status is DecodeStatus.OK  # it cannot be told apart from the genuine one yet
    genuine = dec.feed(plant.sample(_sample(1)))
    assert [x.status for x in genuine] == [DecodeStatus.COUNTER_JUMP, DecodeStatus.OK,
                                           DecodeStatus.OK]
    assert asm.push(genuine[0]) is None and asm.push(genuine[1]) is None
    assert asm.push(genuine[2]) is not None  # the sample is delivered
    assert dec.seq_clashes == 1
    # a true duplicate (same number, same packet) is still a repeat
    again = plant.ap_status(ApStatus(ApMode.RUNNING, FailsafeCause.NONE, 0, 0))
    assert [x.status for x in dec.feed(again) + dec.feed(again)] == [
        DecodeStatus.OK, DecodeStatus.REPEATED_COUNTER]


def _mutate(rng: random.Random, d: bytes) -> bytes:
    b = bytearray(d)
    for _ in range(rng.randint(1, 3)):
        op = rng.randrange(5)
        if op == 0 and b:
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        elif op == 1 and b:
            b[rng.randrange(len(b))] = rng.randrange(256)
        elif op == 2:
            b.insert(rng.randrange(len(b) + 1), rng.randrange(256))
        elif op == 3 and b:
            del b[rng.randrange(len(b))]
        elif op == 4 and b:
            b = b[:rng.randrange(len(b))]
    return bytes(b)


def test_mutated_datagrams_give_only_intact_packets():
    """One decoder over a long run of mutated link datagrams (the red team's setting, in which
    the stream decoder of old accepted packets made of the bytes of two datagrams): every
    packet of an accepted datagram is byte-identical to an intact packet of that datagram."""
    rng = random.Random(14)
    plant, ap = mc.MavlinkEncoder(*mc.PLANT_ID), mc.MavlinkEncoder(*mc.AUTOPILOT_ID)
    dec = mc.MavlinkDecoder()
    accepted = refused = 0
    for k in range(6000):
        src = (plant.sample(_sample(k, rng.uniform(0, 30))) if k % 2 else
               ap.command(mc.HilCommand(k * 0.01, 1.0, 0.1, 0.02, -0.03)))
        intact = {src[i:i + n] for i, n in tile(src)}
        m = _mutate(rng, src)
        out = dec.feed(m)
        if any(d.status in USABLE for d in out):
            accepted += 1
            assert all(m[i:i + n] in intact for i, n in tile(m)), (m.hex(), src.hex())
        else:
            refused += 1
    assert refused > 5000 and accepted > 0  # some mutations leave a datagram whole (a cut)
