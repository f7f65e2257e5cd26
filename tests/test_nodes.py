"""The plant's and the autopilot's nodes (pure, one per side whatever the link): schedules,
checks, staleness, restarts; each test on the CAN link, the MAVLink ones where the link
differs (one datagram per tick)."""

from __future__ import annotations

import math

import pytest

from autopilot.node import AutopilotNode
from hil.links import link_adapters
from plant_server.actuators import ActuatorOutputs
from plant_server.node import PlantNode
from plant_server.params import default_params
from protocol import can_codec as cc
from protocol import kinds
from protocol.mixer import mix
from protocol.packet import Packet

SENSED = [1.0, 2.0, 3.0, 0.1, -0.05, 0.2, 1.5, 0.01, -0.02, 0.001, 0.002, -0.003]


def _pair(link: str):
    plant_link, ap_link = link_adapters(link)
    return PlantNode(plant_link, default_params(), 100.0), AutopilotNode(ap_link, 100.0)


@pytest.fixture
def can_pair():
    return _pair("can")


def _names(node, frames):
    ids = {k.frame_id: k.frame for k in kinds.KINDS}
    return [ids[p.id] for p in frames]


def _bad(p: Packet, byte: int = 0) -> Packet:
    b = bytearray(p.data)
    b[byte] ^= 0x01
    return p._replace(data=bytes(b))


def test_can_publish_follows_the_dbc_cycle_times(can_pair):
    plant, _ = can_pair
    k0 = _names(plant, plant.publish(0, 0.0, SENSED, ActuatorOutputs()))
    k1 = _names(plant, plant.publish(1, 0.01, SENSED, ActuatorOutputs()))
    assert k0[-1] == k1[-1] == "SIM_Tick"  # the tick closes every tick
    assert "NAV_Position" in k0 and "NAV_Position" not in k1  # 100 ms
    assert "FIN_Feedback" in k0 and "FIN_Feedback" not in k1  # 20 ms
    assert "NAV_Depth" in k0 and "NAV_Depth" in k1  # 10 ms
    counts = {}
    for k in range(100):  # one second
        for n in _names(plant, plant.publish(k, k * 0.01, SENSED, ActuatorOutputs())):
            counts[n] = counts.get(n, 0) + 1
    assert counts["NAV_Attitude"] == 100 and counts["NAV_Position"] == 10
    assert counts["FIN_Feedback"] == 50 and counts["SIM_Status"] == 10


def test_can_round_trip_state_and_tick(can_pair):
    plant, ap = can_pair
    ev = None
    for p in plant.publish(0, 0.0, SENSED, ActuatorOutputs()):
        ev = ap.receive(p) or ev
    assert ev.tick == 0 and not ev.restarted
    got = ap.state()
    for a, b in zip(got, SENSED):
        assert a == pytest.approx(b, abs=1e-3)


def test_autopilot_state_is_nan_until_received():
    _, ap = _pair("can")
    assert all(math.isnan(x) for x in ap.state())


def test_can_commands_answer_the_tick(can_pair):
    plant, ap = can_pair
    plant.publish(7, 0.07, SENSED, ActuatorOutputs())
    assert not plant.command_ready(7)
    for p in ap.commands((5.0, 0.1, 0.05, -0.02), 7, 0.07):
        plant.receive(p)
    assert plant.command_ready(7)
    cmd = plant.command_now()
    fin_lsb = math.radians(0.01)  # the wire's resolution
    assert cmd.x_prop_n == pytest.approx(5.0)
    assert cmd.port_stern_rad == pytest.approx(0.05, abs=fin_lsb / 2)
    assert cmd.upper_rudder_rad == pytest.approx(-0.02, abs=fin_lsb / 2)
    plant.publish(8, 0.08, SENSED, ActuatorOutputs())
    assert not plant.command_ready(8)  # stale answer for the previous tick


def test_fin_node_rejects_commands_beyond_its_limit(can_pair):
    plant, ap = can_pair
    plant.publish(0, 0.0, SENSED, ActuatorOutputs())
    (p,) = ap.link.encode([mix(math.radians(20.0), 0.0)])  # 20 deg: wire ok, fin not
    plant.receive(p)
    assert plant.cmd.rejected_range["fin"] == 1 and plant.cmd.fins is None


def test_bad_crc_is_counted_and_ignored(can_pair):
    plant, ap = can_pair
    plant.publish(0, 0.0, SENSED, ActuatorOutputs())
    fins, _ = ap.commands((1.0, 0.0, 0.0, 0.0), 0, 0.0)
    plant.receive(_bad(fins))
    assert plant.cmd.rejected_e2e["fin"] == 1 and plant.cmd.fins is None


def test_actuator_timeout_goes_neutral(can_pair):
    plant, ap = can_pair
    for p in ap.commands((5.0, 0.1, 0.05, -0.02), 0, 0.0):
        plant.receive(p, now_s=10.0)
    assert plant.command_at(10.1).x_prop_n == pytest.approx(5.0)
    late = plant.command_at(10.0 + plant.timeout_s + 0.01)
    assert late.x_prop_n == 0.0 and late.port_stern_rad == 0.0
    assert plant.cmd.fin_state == cc.ActuatorState.TIMEOUT_NEUTRAL


def test_staleness_in_ticks(can_pair):
    plant, ap = can_pair
    for k in range(3):
        for p in plant.publish(k, k * 0.01, SENSED, ActuatorOutputs()):
            if _names(plant, [p])[0] == "NAV_Depth" and k > 0:
                continue  # depth stops after tick 0
            ap.receive(p)
    # at t = 0.02 depth is 0.02 s old: more than its 0.01 s cycle (position's is 0.1 s)
    assert ap.stale(0.02, 0.0) == ["depth"]
    assert ap.stale(0.02, 0.05) == []
    assert ap.missing(2) == {"depth"} and ap.missing(1) == {"depth"}


def test_restart_is_seen(can_pair):
    plant, ap = can_pair
    evs = []
    for k, t in ((0, 0.0), (1, 0.01), (0, 0.0)):
        for p in plant.publish(k, t, SENSED, ActuatorOutputs()):
            e = ap.receive(p)
            if e:
                evs.append(e)
    assert [e.restarted for e in evs] == [False, False, True]


def test_repeated_counter_is_ignored(can_pair):
    plant, ap = can_pair
    frames = plant.publish(0, 0.0, SENSED, ActuatorOutputs())
    for p in frames:
        ap.receive(p)
    before = ap.state()
    ap.cache.x[2] = -1.0  # a repeated frame must not write the cache again
    for p in frames:
        assert ap.receive(p) is None  # not even the tick
    assert ap.link.counts[cc.DecodeStatus.REPEATED_COUNTER] == len(frames)
    assert ap.state()[2] == -1.0 and ap.cache.ticks_seen == 1
    assert before[2] == pytest.approx(SENSED[2], abs=1e-3)
    # the other nodes' status frames are decoded, of no use to it; the feedback is used
    assert ap.not_used == 4 and ap.measured()[0] == pytest.approx(0.0, abs=1e-3)


def test_mavlink_pair_round_trip():
    plant, ap = _pair("mavlink")
    ev = None
    for d in plant.publish(3, 0.03, SENSED, ActuatorOutputs()):
        ev = ap.receive(d) or ev
    assert ev.tick == 3 and ev.sim_time_s == pytest.approx(0.03)
    for a, b in zip(ap.state(), SENSED):
        assert a == pytest.approx(b, abs=1e-5)
    for d in ap.commands((2.0, 0.0, 0.01, 0.02), 3, ev.sim_time_s):
        plant.receive(d)
    assert plant.command_ready(3)
    assert plant.command_now().x_prop_n == pytest.approx(2.0)


def test_a_tick_of_another_protocol_version_is_ignored(can_pair):
    plant, ap = can_pair
    (p,) = plant.link.encode([cc.Tick(5, 0.05, version=1)])
    assert ap.receive(p) is None and ap.wrong_version == 1
    (p,) = plant.link.encode([cc.Tick(6, 0.06)])
    assert ap.receive(p).tick == 6


def test_a_failed_thruster_frame_does_not_cost_the_fin_frame_a_counter(can_pair):
    """The answer is encoded both-or-neither: an unencodable thrust goes out as the neutral
    answer and every frame's alive counter advances exactly once (no false COUNTER_JUMP)."""
    plant, ap = can_pair
    fin_t, thr_t = cc.FinCommand, cc.ThrusterCommand
    plant.publish(0, 0.0, SENSED, ActuatorOutputs())
    for p in ap.commands((math.nan, 0.0, 0.0, 0.0), 0, 0.0):
        plant.receive(p)
    assert ap.tx_errors == 1
    sender = ap.link.sender
    assert sender.next_counter(fin_t) == 1 and sender.next_counter(thr_t) == 1
    plant.publish(1, 0.01, SENSED, ActuatorOutputs())
    for p in ap.commands((1.0, 0.0, 0.0, 0.0), 1, 0.01):
        plant.receive(p)
    assert plant.link.counts[cc.DecodeStatus.COUNTER_JUMP] == 0
    assert plant.command_ready(1) and plant.command_now().x_prop_n == pytest.approx(1.0)


def test_encode_all_advances_counters_only_when_every_frame_encodes():
    s = cc.E2ESender()
    s.encode_all([mix(0.0, 0.0), cc.ThrusterCommand(1.0, 0.0, 0)])
    with pytest.raises(cc.ProtocolError):
        s.encode_all([mix(0.0, 0.0), cc.ThrusterCommand(1e9, 0.0, 0)])
    assert s.next_counter(cc.FinCommand) == 1 and s.next_counter(cc.ThrusterCommand) == 1


def test_a_restart_forgets_what_the_old_run_left(can_pair):
    """After a restart a kind that did not come with the new run's first tick is as if never
    received (NaN, stale), so a sensor dead after the restart fails safe at once."""
    plant, ap = can_pair
    for k in range(50):
        for p in plant.publish(k, k * 0.01, SENSED, ActuatorOutputs()):
            ap.receive(p)
    for p in plant.publish(0, 0.0, SENSED, ActuatorOutputs()):
        if _names(plant, [p])[0] != "NAV_Depth":  # depth dead in the new run
            ev = ap.receive(p) or None
    assert ev.restarted
    ap.cache.restart()
    assert math.isnan(ap.state()[2]) and ap.state()[0] == pytest.approx(SENSED[0], abs=1e-3)
    assert ap.stale(0.0, 0.25) == ["depth"]


def test_a_bad_mavlink_datagram_counts_against_every_sensor_kind():
    """One datagram carries every kind: a corrupt one makes each kind's data invalid (the
    failsafe then says SENSOR_INVALID, not SENSOR_TIMEOUT)."""
    plant, ap = _pair("mavlink")
    (d,) = plant.publish(1, 0.01, SENSED, ActuatorOutputs())  # no feedback on odd ticks
    ap.receive(_bad(d, 12))  # a payload bit of the first packet: its CRC fails
    assert set(ap.invalid) == {"attitude", "rates", "velocity", "depth", "position"}


def test_mavlink_feedback_travels_in_its_own_datagram():
    """So a fault on fin_feedback or thr_feedback does not take the sensors and the tick."""
    from protocol import mavlink_codec as mc

    plant, ap = _pair("mavlink")
    fb, sample = plant.publish(0, 0.0, SENSED, ActuatorOutputs())
    assert mc.message_ids(fb.data) == [mc.mavlink.MAVLINK_MSG_ID_TORK_HIL_ACTUATOR_FEEDBACK]
    assert mc.message_ids(sample.data)[-1] == mc.mavlink.MAVLINK_MSG_ID_TORK_HIL_TICK
    assert ap.receive(sample).tick == 0  # the sample alone is a whole tick


def test_mavlink_data_after_a_lost_datagram_is_used():
    """A sequence jump means packets were lost before this one, not that it is bad: the sample
    and the command after a loss are used (and the jump counted)."""
    plant, ap = _pair("mavlink")
    for d in plant.publish(0, 0.0, SENSED, ActuatorOutputs()):
        ap.receive(d)
    for c in ap.commands((1.0, 0.0, 0.0, 0.0), 0, 0.0):
        plant.receive(c)
    plant.publish(1, 0.01, SENSED, ActuatorOutputs())  # lost
    ev = [ap.receive(d) for d in plant.publish(2, 0.02, SENSED, ActuatorOutputs())][-1]
    jump = cc.DecodeStatus.COUNTER_JUMP
    assert ev is not None and ev.tick == 2 and ap.link.counts[jump] == 1
    ap.commands((1.0, 0.0, 0.0, 0.0), 2, 0.02)  # lost
    for c in ap.commands((2.0, 0.0, 0.0, 0.0), 2, 0.02):
        plant.receive(c)
    assert plant.link.counts[jump] == 1
    assert plant.command_ready(2) and plant.command_now().x_prop_n == pytest.approx(2.0)
