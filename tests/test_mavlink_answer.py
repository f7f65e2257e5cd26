"""MavlinkLink's shortcuts on the lockstep path: ``encode_answer`` gives the datagram (and the
error) that ``encode`` gives for the mixed answer, and ``decode`` of a sample datagram joins it
as the SampleAssembler does (speed, issue 13: no fin command made to be unmixed again, no
PlantSample made to be split again)."""

from __future__ import annotations

import math

import pytest

from protocol.errors import ProtocolError
from protocol.mavlink import MavlinkLink
from protocol.mavlink.framing import AUTOPILOT_ID, PLANT_ID, tile
from protocol.mavlink.signing import Signing
from protocol.messages import (
    Attitude,
    BodyVelocity,
    DecodeStatus,
    Depth,
    Position,
    Rates,
    ThrusterCommand,
    Tick,
    tick_echo_of,
)
from protocol.mixer import mix

VALUES = [0.0, -0.0, 0.1, -0.26, 5e-324, 0.698, 0.7, 1e30, 4e38, 1e308, math.inf, -math.inf,
          math.nan, 1, True]


TICK = Tick(7, 0.07)


def _both(ds, dr, x=20.0, k=-1.0, lockstep=True, tick=TICK, signing=None):
    """(packets or the error) of the general path and of the shortcut, on twin links."""
    out = []
    for shortcut in (False, True):
        link = MavlinkLink(AUTOPILOT_ID, signing=signing() if signing else None)
        link.encoder._mav.seq = 250
        echo = tick_echo_of(tick.tick) if isinstance(tick, Tick) else 0
        try:
            if shortcut:
                got = link.encode_answer(x, k, ds, dr, echo, tick=tick, lockstep=lockstep)
            else:
                got = link.encode([mix(dr, ds), ThrusterCommand(x, k, echo)], tick=tick,
                                  lockstep=lockstep)
        except ProtocolError as exc:
            got = ("ProtocolError", str(exc))
        out.append((got, link.encoder.seq))
    return out


@pytest.mark.parametrize("ds", VALUES)
@pytest.mark.parametrize("dr", [0.05, math.nan, 1e308, -0.0, 2])
def test_encode_answer_is_encode_of_the_mixed_answer(ds, dr):
    general, shortcut = _both(ds, dr)
    assert shortcut == general


def test_encode_answer_other_arguments_as_encode():
    for kwargs in ({"x": math.nan}, {"x": 100.0}, {"k": 7.0}, {"lockstep": False},
                   {"lockstep": 1}, {"tick": None}, {"tick": Tick(2**32, 1e7)}):
        general, shortcut = _both(0.1, -0.2, **kwargs)
        assert shortcut == general, kwargs
    assert _both(0.1, -0.2)[1][1] == 251  # one sequence number spent; none on an error
    assert _both(math.nan, 0.0)[1] == (("ProtocolError", _both(math.nan, 0.0)[0][0][1]), 250)


def test_encode_answer_signed():
    key = bytes(range(32))
    general, shortcut = _both(0.1, -0.2, signing=lambda: Signing(key, lambda: 1.7e9))
    assert shortcut == general and general[0][0].data[2] == 1  # signed


def _sample(k: int, t: float):
    return [Attitude(0.1, -0.05, 3.0), Rates(0.01, 0.02, -0.03), BodyVelocity(1.5, 0.1, -0.2),
            Depth(12.0), Position(30.0, -4.0), Tick(k, t)]


def test_sample_datagram_joined_as_the_assembler_joins_it():
    plant, ap, ref = MavlinkLink(PLANT_ID), MavlinkLink(AUTOPILOT_ID), MavlinkLink(AUTOPILOT_ID)
    for k in range(3):
        (p,) = plant.encode(_sample(k, k * 0.01))
        got = ap.decode(p)
        # the general path: the decoder's packets one by one through the assembler
        want = []
        for d in ref.decoder.feed(p.data):
            s = ref.assembler.push(d)
            if s is not None:
                want = [(d.status, m, d.counter) for m in (
                    s.attitude, s.rates, s.velocity, s.depth, s.position, s.tick)]
        assert [tuple(d) for d in got] == want and len(got) == 6
        assert all(d.status is DecodeStatus.OK for d in got)
    # parts of two ticks in one datagram (HilState of tick 5, HilNav and Tick of tick 6: a
    # counter jump, usable): nothing, a mismatch counted, as the assembler counts it
    (p5,), (p6,) = plant.encode(_sample(5, 0.05)), plant.encode(_sample(6, 0.06))
    spans5, spans6 = tile(p5.data), tile(p6.data)
    (i, n), = spans5[:1]
    mixed = p5.data[i:i + n] + b"".join(p6.data[j:j + m] for j, m in spans6[1:])
    for link in (ap, ref):
        link.decoder._last_seq.clear()  # both start the sequence afresh
    assert ap.decode(MavlinkLink.packet(mixed)) == []
    for d in ref.decoder.feed(mixed):
        assert ref.assembler.push(d) is None
    assert ap.assembler.mismatches == ref.assembler.mismatches == 1
