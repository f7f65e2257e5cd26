"""Missions of 48 h on the wire (issue 14): SIM_Tick's 32-bit TickCounter and the time restored
from the wire's low 16 bits of ms (protocol.can.ticktime, C tork_tick_time_ms), through the
Python and C codecs, the MAVLink link, the lockstep policies of both ends (their forged-tick
and end-marker checks at those ticks), and the scenario limit at load."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from autopilot.node import AutopilotNode
from autopilot.pilot import Action, Pilot
from hil.protocol_tools import cbuild
from hil.scenario import load_scenario, wire_time_max_s
from plant_server.actuators import ActuatorOutputs
from plant_server.node import PlantNode
from plant_server.params import default_params
from protocol.can import CanLink, default_codec
from protocol.can import ticktime as tt
from protocol.mavlink import AUTOPILOT_ID, PLANT_ID, MavlinkLink
from protocol.messages import PROTOCOL_VERSION, ApMode, DecodeStatus, FailsafeCause, Tick

HOURS_48_TICKS = 48 * 3600 * 100  # 17,280,000 ticks at 100 Hz: the end marker of a 48 h mission
SCENARIO = Path(__file__).resolve().parents[1] / "hil" / "scenarios" / "table_7_2.toml"
SENSED = [0.0, 0.0, 1.0, 0.0, 0.0, 0.1, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]

# (tick, sim time): beyond 2^24 ticks, beyond 2^24 ms (v1's end), the last ticks of 48 h
LONG_TICKS = [(2**24 + 5, (2**24 + 5) / 100), (1_677_722, 16_777.22),
              (HOURS_48_TICKS - 1, 172_799.99), (HOURS_48_TICKS, 172_800.0)]


def _ms(t_s: float) -> float:
    """What a receiver must see: the time rounded to its ms, as ``raw * 0.001`` (the decode of
    version 1's full-width field)."""
    return round(t_s * 1000) * 0.001


def test_the_dbc_and_the_restore_agree_on_the_widths():
    codec = default_codec()
    sig = {s.name: s for s in codec._frame("SIM_Tick").signals}
    assert sig["TickCounter"].raw_max == tt.TICK_MAX == 2**32 - 1
    assert sig["SimTime"].raw_max + 1 == tt.LOW_MODULO == 2**16
    assert codec.info("SIM_Tick").cycle_time_ms * 1_000_000 == tt.DEFAULT_PERIOD_NS
    assert HOURS_48_TICKS <= tt.TICK_MAX


@pytest.mark.parametrize("k,t", LONG_TICKS)
def test_a_long_tick_round_trips_through_the_python_can_link(k, t):
    tx, rx = CanLink(), CanLink()  # rx joins at this tick: no history needed
    (p,) = tx.encode([Tick(k, t)])
    raw = default_codec().decode(p.id, p.data).message  # the wire: low 16 bits of ms
    assert raw.tick == k and raw.sim_time_s == (round(t * 1000) % 65536) * 0.001
    (d,) = rx.decode(p)
    assert d.status is DecodeStatus.OK
    assert d.message == Tick(k, _ms(t), PROTOCOL_VERSION)


def test_the_restore_is_exact_within_32_s_of_k_times_the_period_at_other_rates():
    rng = random.Random(14)
    for rate in (100.0, 150.0, 5000.0, 1.0):
        rx = CanLink()
        rx.set_tick_rate(rate)
        for _ in range(300):
            k = rng.choice([rng.randrange(0, 2**32), rng.randrange(0, int(48 * 3600 * rate)),
                            rng.randrange(0, 70_000)])
            drift = rng.choice([0.0, rng.uniform(-32.0, 32.0)])
            t = max(0.0, k / rate + drift)
            t = round(t * 1000) / 1000  # the plant's clock, to the ms
            (p,) = CanLink().encode([Tick(k, t)])
            (d,) = rx.decode(p)
            assert d.message.tick == k and d.message.sim_time_s == _ms(t), (rate, k, t)


def test_the_restore_rule_at_its_edges():
    assert tt.tick_time_ms(0, 0) == 0  # the restart handshake stays tick 0 at 0 s
    assert tt.tick_time_ms(0, 65_000) == 65_000  # below 0 is never a tick time
    assert tt.tick_time_ms(1, 65_535) == 65_535
    est = (2**32 - 1) * 10  # the last tick at 100 Hz, ms
    assert tt.tick_time_ms(2**32 - 1, est % 65536) == est
    assert tt.tick_time_ms(2**32 - 1, (est + 32_767) % 65536) == est + 32_767
    assert tt.tick_time_ms(2**32 - 1, (est - 32_768) % 65536) == est - 32_768
    with pytest.raises(ValueError):
        CanLink().set_tick_rate(0.0)


@pytest.fixture(scope="module")
def c():
    return cbuild.load_binding()


def test_the_c_codec_carries_a_long_tick_and_restores_its_time_as_python_does(c):
    ffi, lib = c.ffi, c.lib
    codec = default_codec()
    buf = ffi.new("uint8_t[8]")
    for k, t in LONG_TICKS:
        frame_id, data = codec.encode(Tick(k, t), 3)
        out = ffi.new("struct tork_sim_tick_t *")
        assert lib.tork_sim_tick_unpack(out, data, 8) == 0
        assert out.tick_counter == k and lib.tork_sim_tick_tick_counter_is_in_range(k)
        assert lib.tork_tick_time_ms(out.tick_counter, out.sim_time, tt.DEFAULT_PERIOD_NS) \
            == round(t * 1000)
        assert lib.tork_sim_tick_pack(buf, out, 8) == 8  # C pack: the same bytes
        assert lib.tork_e2e_protect_with_counter(0x5410, 3, buf, 8) == 0
        assert bytes(buf) == data
    rng = random.Random(48)
    for _ in range(20_000):
        k = rng.choice([rng.randrange(0, 2**32), 2**32 - 1, 0, rng.randrange(0, 70_000)])
        low = rng.randrange(0, 65536)
        period = rng.choice([10_000_000, 6_666_667, 200_000, 2**32 - 1, 1, rng.randrange(1, 2**32)])
        assert lib.tork_tick_time_ms(k, low, period) == tt.tick_time_ms(k, low, period)


def test_mavlink_carries_a_long_tick_whole():
    plant, ap = MavlinkLink(PLANT_ID), MavlinkLink(AUTOPILOT_ID)
    pn = PlantNode(plant, default_params(), 100.0)
    node = AutopilotNode(ap, 100.0)
    for k, t in LONG_TICKS[2:]:
        ev = None
        for p in pn.publish(k, t, SENSED, ActuatorOutputs()):
            ev = node.receive(p) or ev
        assert ev is not None and (ev.tick, ev.sim_time_s) == (k, t)


class _Autopilot:
    """The autopilot interface the pilot uses (see tests/test_pilot_policy.py)."""

    def __init__(self) -> None:
        self.mode, self.failsafe_cause, self.steps = ApMode.INIT, FailsafeCause.NONE, 0

    def step_values(self, t_s, state, measured=None):
        self.steps += 1
        if self.mode != ApMode.FAILSAFE:
            self.mode = ApMode.RUNNING
        return (t_s, 1.0, 0.0, 0.0)

    def reset(self) -> None:
        self.mode = ApMode.INIT

    def enter_failsafe(self, cause) -> None:
        self.mode, self.failsafe_cause = ApMode.FAILSAFE, FailsafeCause(cause)

    def clear_failsafe(self) -> None:
        self.mode, self.failsafe_cause = ApMode.INIT, FailsafeCause.NONE


@pytest.mark.parametrize("link", ["can", "mavlink"])
def test_the_lockstep_policies_fly_the_end_of_a_48_h_mission(link):
    """The last ticks of a 48 h mission at 100 Hz: stepped, answered with the right TickEcho
    (the plant accepts the answer), the end marker accepted; a forged tick back in time there
    is still caught (DUPLICATE_SOURCE)."""
    def ap_link():
        return CanLink() if link == "can" else MavlinkLink(AUTOPILOT_ID)

    plant = PlantNode(CanLink() if link == "can" else MavlinkLink(PLANT_ID), default_params(),
                      100.0)
    ap = _Autopilot()
    pilot = Pilot(ap, AutopilotNode(ap_link(), 100.0), HOURS_48_TICKS)
    same_time = _ms if link == "can" else (lambda t: round(t * 1e6) / 1e6)

    def publish(k, t):
        ev = None
        for p in plant.publish(k, t, SENSED, ActuatorOutputs()):
            ev = pilot.node.receive(p) or ev
        return ev

    k0 = HOURS_48_TICKS - 30
    for k in range(k0, HOURS_48_TICKS):
        ev = publish(k, k / 100)
        assert ev is not None and ev.tick == k and ev.sim_time_s == same_time(k / 100)
        assert not ev.restarted
        act = pilot.on_tick(ev)
        assert act is Action.STEP, (k, act)
        _, gamma = pilot.compute(ev.sim_time_s, k)
        pkts, _ = pilot.answer(k, ev.sim_time_s, gamma)
        for p in pkts:
            plant.receive(p)
        assert plant.command_ready(k), k  # the echo (k mod 2^16, or the time) matches
    assert ap.mode == ApMode.RUNNING and pilot.node.forged_ticks == 0
    ev = publish(HOURS_48_TICKS, 172_800.0)
    assert pilot.on_tick(ev) is Action.END and pilot.node.forged_ends == 0

    # a second talker replays an older tick of the same run: dropped, counted, failsafe
    ap = _Autopilot()
    pilot = Pilot(ap, AutopilotNode(ap_link(), 100.0), HOURS_48_TICKS)
    for k in (k0, k0 + 1):
        ev = publish(k, k / 100)
        assert pilot.on_tick(ev) is Action.STEP
    assert publish(k0 - 6000, (k0 - 6000) / 100) is None  # 60 s back
    assert pilot.node.forged_ticks == 1
    ev = publish(k0 + 2, (k0 + 2) / 100)
    pilot.on_tick(ev)
    assert ap.mode == ApMode.FAILSAFE and ap.failsafe_cause == FailsafeCause.DUPLICATE_SOURCE


def _scenario(tmp_path: Path, duration_s: float) -> Path:
    text = SCENARIO.read_text(encoding="utf-8")
    assert "duration_s = 180.0" in text
    p = tmp_path / "long.toml"
    p.write_text(text.replace("duration_s = 180.0", f"duration_s = {duration_s!r}"),
                 encoding="utf-8")
    return p


def test_the_scenario_loader_takes_48_h_and_refuses_what_the_wire_cannot_carry(tmp_path):
    from autopilot.config import ConfigError

    assert load_scenario(_scenario(tmp_path, 48 * 3600.0)).duration_s == 172_800.0
    limit = wire_time_max_s(100.0)
    assert limit == pytest.approx(42_949_672.95)
    assert load_scenario(_scenario(tmp_path, 42_949_672.0)).duration_s == 42_949_672.0
    for too_long in (42_949_673.0, 1e9, 1e308):
        with pytest.raises(ConfigError) as exc:
            load_scenario(_scenario(tmp_path, too_long))
        msg = str(exc.value)
        assert "\n" not in msg and "longer than the wire carries at 100 Hz" in msg, msg
        assert "SIM_Tick.TickCounter ends at tick 4,294,967,295" in msg, msg
