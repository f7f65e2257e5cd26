"""The one Packet type and the two link adapters (protocol/packet.py, protocol/can/link.py,
protocol/mavlink/link.py): messages -> packets -> the same messages on both links, the bytes
the nodes send today, all-or-none encoding, fault components, and the command's tick."""

from __future__ import annotations

import hashlib
import math

import pytest

from autopilot.node import AutopilotNode
from plant_server.actuators import ActuatorOutputs
from plant_server.node import PlantNode
from plant_server.params import default_params
from protocol import kinds
from protocol.can import CanLink
from protocol.can_codec import default_codec
from protocol.errors import ProtocolError
from protocol.mavlink import (
    AUTOPILOT_ID,
    PLANT_ID,
    MavlinkEncoder,
    MavlinkLink,
    quantize_command,
    quantize_sample,
)
from protocol.messages import (
    ApMode,
    ApStatus,
    DecodeStatus,
    FailsafeCause,
    FinFeedback,
    FinStatus,
    HilActuatorFeedback,
    HilCommand,
    PlantSample,
    ThrusterCommand,
    ThrusterFeedback,
    Tick,
    tick_echo_of,
)
from protocol.mixer import mix
from protocol.packet import Link, Packet

SENSED = [1.0, 2.0, 3.0, 0.1, -0.05, 3.5, 1.5, 0.01, -0.02, 0.001, 0.002, -0.003]  # psi wraps


NAN_DEPTH = SENSED[:2] + [math.nan] + SENSED[3:]


def _sensors_and_tick(k: int, t: float, x=SENSED) -> list[object]:
    return [*kinds.sensor_messages(x).values(), Tick(k, t)]


def test_packet_is_a_small_named_tuple():
    p = Packet.can(0x103, bytearray(8))
    assert p == (Link.CAN, 0x103, bytes(8)) and p.link is Link.CAN and type(p.data) is bytes
    assert p._fields == ("link", "id", "data")
    with pytest.raises(AttributeError):
        p.id = 1  # type: ignore[misc]
    d = MavlinkLink.packet(MavlinkEncoder(*PLANT_ID).ap_status(
        ApStatus(ApMode.INIT, FailsafeCause.NONE, 0, 0)))
    assert d.link is Link.MAVLINK and d.id == kinds.kind("ap_status").mavlink_ids[0]
    assert MavlinkLink.packet(b"garbage").id == -1


def test_both_adapters_offer_the_same_interface():
    for adapter in (CanLink(), MavlinkLink(PLANT_ID)):
        for name in ("link", "counts", "carries", "encode", "decode", "components"):
            assert hasattr(adapter, name), (adapter, name)


# --- CAN -----------------------------------------------------------------------------------------

#: sha256 of what the plant's and the autopilot's nodes sent for 25 ticks (below) before they
#: were one link-agnostic node per side (CanPlantNode / MavlinkPlantNode and the autopilot's):
#: the rewrite on the link adapters sends the same bytes (MAVLink: since HIL_ACTUATOR_CONTROLS
#: carries its controls normalized to -1..1, issue 9 item 8; it was 92c17992be36...).
#: Protocol version 2 (SIM_Tick's 32-bit TickCounter, issue 14) changed only the 25 SIM_Tick
#: frames (CAN; was 9b53dba3c3be...) and the 25 sample datagrams, whose TORK_HIL_TICK carries
#: the version (MAVLink; was ad83906b2184...): every other frame and datagram is the same
NODE_BYTES_SHA256 = {
    "can": "a64e7f51cd56084bcec53f408ffeb88d32a0dd3744bed966d92da18f473e840c",
    "mavlink": "192312af2471c955bb6065ff9d11254dc15752775f5366bc5c9d51b472af7d3d",
}


@pytest.mark.parametrize("name", ["can", "mavlink"])
def test_the_nodes_send_the_bytes_of_the_nodes_before_them(name):
    links = (CanLink(), CanLink()) if name == "can" else (MavlinkLink(PLANT_ID),
                                                           MavlinkLink(AUTOPILOT_ID))
    plant, ap = PlantNode(links[0], default_params(), 100.0), AutopilotNode(links[1], 100.0)
    h = hashlib.sha256()
    enc = (lambda x: repr((x.id, x.data))) if name == "can" else (lambda x: repr(x.data))
    for k in range(25):
        sensed = [1.0 + k, 2.0 - k, 3.0 + 0.01 * k, 0.1, -0.05, 3.5 + 0.1 * k, 1.5, 0.01,
                  -0.02, 0.001, 0.002, -0.003]
        a = ActuatorOutputs(0.01 * k, 0.012 * k, -0.02 * k, -0.021 * k, 3.0 * k, -0.1 * k)
        for x in plant.publish(k, k * 0.01, sensed, a):
            h.update(enc(x).encode())
        for x in ap.commands((5.0 + k, 0.1, 0.05 - 0.001 * k, -0.02), k, k * 0.01):
            h.update(enc(x).encode())
        if k % 10 == 0:
            for x in ap.status(1, 0, 0, k):
                h.update(enc(x).encode())
    assert h.hexdigest() == NODE_BYTES_SHA256[name]


def test_can_link_sends_the_plant_nodes_bytes():
    """The frames of the sensor kinds and the tick, built from the kind table, are byte for
    byte the plant node's (tick 1: no position, feedback or heartbeats are due)."""
    node = PlantNode(CanLink(), default_params(), 100.0)
    link = CanLink()
    node.publish(0, 0.0, SENSED, ActuatorOutputs())
    link.encode(_sensors_and_tick(0, 0.0))  # same counters as the node's after tick 0
    sent = node.publish(1, 0.01, SENSED, ActuatorOutputs())
    msgs = [m for m in _sensors_and_tick(1, 0.01) if kinds.kind(type(m)).name != "position"]
    assert link.encode(msgs) == sent


def test_the_links_schedules_and_units():
    """cycle_ms: the DBC's cycle on CAN; on MAVLink the sample and the answer with every tick,
    the feedback and the AP status on their frames' cycle, the other nodes' status not at all.
    units: what one packet carries."""
    can, mav = CanLink(), MavlinkLink(PLANT_ID)
    for k in kinds.KINDS:
        assert can.cycle_ms(k) == k.info.cycle_time_ms
    assert [mav.cycle_ms(kinds.kind(n)) for n in (
        "depth", "position", "tick", "fin_command", "fin_feedback", "ap_status",
        "fin_status")] == [0.0, 0.0, 0.0, 0.0, 20.0, 100.0, None]
    msgs = [FinFeedback(0.0, 0.0, 0.0, 0.0), *_sensors_and_tick(0, 0.0),
            ThrusterFeedback(0.0, 0.0), FinStatus(0, 0, 0)]
    assert can.units(msgs) == [[m] for m in msgs]
    assert mav.units(msgs) == [[msgs[0], msgs[-2]], msgs[1:-2], [msgs[-1]]]


def test_can_link_round_trip_and_components():
    tx, rx = CanLink(), CanLink()
    msgs = _sensors_and_tick(7, 0.07)
    packets = tx.encode(msgs)
    assert [p.id for p in packets] == [kinds.kind(type(m)).frame_id for m in msgs]
    got = [d for p in packets for d in rx.decode(p)]
    assert [d.message for d in got] == [default_codec().quantize(m) for m in msgs]
    assert all(d.status is DecodeStatus.OK for d in got) and rx.counts[DecodeStatus.OK] == 6
    assert [rx.components(p) for p in packets] == [
        ("nav_attitude",), ("nav_rates",), ("nav_velocity",), ("nav_depth",), ("nav_position",),
        ("sim_tick",)]
    assert rx.components(Packet.can(0x7FF, bytes(8))) == ()
    assert tx.carries(FinStatus) and not tx.carries(HilCommand)


def test_can_link_encodes_all_or_none():
    link = CanLink()
    good = kinds.kind("depth").message_type(5.0)
    with pytest.raises(ProtocolError):
        link.encode([good, kinds.kind("depth").message_type(5000.0)])  # beyond the wire
    assert link.sender.next_counter(type(good)) == 0
    assert link.encode([good])[0].data[1] & 0x0F == 0


# --- MAVLink -------------------------------------------------------------------------------------

def test_mavlink_link_sends_the_plant_nodes_datagrams():
    node = PlantNode(MavlinkLink(PLANT_ID), default_params(), 100.0)
    link = MavlinkLink(PLANT_ID)
    a = ActuatorOutputs(0.1, 0.12, -0.2, -0.21, 30.0, -1.5)
    sent = node.publish(0, 0.0, SENSED, a)
    fb = [FinFeedback(a.upper_rudder_rad, a.lower_rudder_rad, a.port_stern_rad,
                      a.stbd_stern_rad), ThrusterFeedback(a.x_prop_n, a.k_prop_nm)]
    packets = link.encode([*fb, *_sensors_and_tick(0, 0.0)])
    assert packets == sent
    assert [link.components(p) for p in packets] == [
        ("fin_feedback", "thr_feedback"),
        ("nav_attitude", "nav_rates", "nav_velocity", "nav_depth", "nav_position", "sim_tick")]


def test_mavlink_link_decodes_to_the_can_vocabulary():
    plant, ap = MavlinkLink(PLANT_ID), MavlinkLink(AUTOPILOT_ID)
    msgs = _sensors_and_tick(4, 0.04)
    (packet,) = plant.encode(msgs)
    got = ap.decode(packet)
    assert [type(d.message) for d in got] == [type(m) for m in msgs]  # as CanLink gives them
    q = quantize_sample(PlantSample(msgs[-1], *msgs[:-1]))
    assert [d.message for d in got] == [q.attitude, q.rates, q.velocity, q.depth, q.position,
                                        q.tick]
    assert all(d.status is DecodeStatus.OK for d in got)
    fb = plant.encode([FinFeedback(0.1, 0.1, 0.2, 0.2), ThrusterFeedback(3.0, 0.5)],
                      tick=Tick(4, 0.04))
    assert [type(d.message) for d in ap.decode(fb[0])] == [FinFeedback, ThrusterFeedback]
    (st,) = ap.encode([ApStatus(ApMode.RUNNING, FailsafeCause.NONE, 0, 3)])
    assert plant.decode(st)[0].message == ApStatus(ApMode.RUNNING, FailsafeCause.NONE, 0, 3)


def test_mavlink_command_answers_the_tick_by_its_time():
    plant, ap = MavlinkLink(PLANT_ID), MavlinkLink(AUTOPILOT_ID)
    tick = Tick(70_000, 700.0)
    plant.encode(_sensors_and_tick(tick.tick, tick.sim_time_s))
    fins, thr = mix(-0.05, 0.1), ThrusterCommand(30.0, -1.0, tick_echo_of(tick.tick))
    (cmd,) = ap.encode([fins, thr], tick=tick)
    # the bytes the autopilot node sends for the same answer
    node = AutopilotNode(MavlinkLink(AUTOPILOT_ID), 100.0)
    assert [cmd] == node.commands((30.0, -1.0, 0.1, -0.05), tick.tick, tick.sim_time_s)
    q = quantize_command(HilCommand(tick.sim_time_s, 30.0, -1.0, 0.1, -0.05))  # float32
    assert [d.message for d in plant.decode(cmd)] == [
        mix(q.delta_r_rad, q.delta_s_rad), ThrusterCommand(q.x_prop_n, q.k_prop_nm, 4464)]
    assert tick_echo_of(tick.tick) == 4464
    rt = ap.encode([fins, ThrusterCommand(30.0, -1.0, 0)], tick=tick, lockstep=False)
    assert plant.decode(rt[0])[1].message.tick_echo == 0  # real time: no tick answered
    stale = ap.encode([fins, thr], tick=Tick(9, 0.09))  # a time the plant never published
    (d,) = plant.decode(stale[0])
    assert d.status is DecodeStatus.OUT_OF_RANGE and d.message is None


def test_mavlink_link_refuses_what_it_cannot_carry_and_spends_no_sequence_number():
    link = MavlinkLink(PLANT_ID)
    for bad, kw in [([FinStatus(0, 0, 0)], {}),  # CAN only
                    (_sensors_and_tick(0, 0.0)[1:], {}),  # a sample without attitude
                    ([FinFeedback(0.0, 0.0, 0.0, 0.0), ThrusterFeedback(0.0, 0.0)], {}),  # tick?
                    ([*_sensors_and_tick(0, 0.0), Tick(1, 0.01)], {}),  # two ticks
                    ([FinFeedback(0.0, 0.0, 0.0, 0.0), ThrusterFeedback(0.0, 0.0),
                      *_sensors_and_tick(0, 0.0, NAN_DEPTH)], {})]:  # after the feedback
        with pytest.raises(ProtocolError):
            link.encode(bad, **kw)
        assert link.encoder.seq == 0
    assert not link.carries(FinStatus) and link.carries(ApStatus)
    assert not link.carries(HilActuatorFeedback)  # the link's own types are not the vocabulary
