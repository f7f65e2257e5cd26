"""The autopilot's lockstep and failsafe policy (autopilot/pilot.py) without sockets: real
packets from the plant node (some dropped or corrupted on the way), times passed in, and a
stand-in autopilot that counts its steps: answer cache, decline once, staleness -> failsafe
cause, restart, end marker, status period; declines bounded per tick (a silent kind declared
lost), re-asks bounded, the start-up grace."""

from __future__ import annotations

import pytest

from autopilot.node import AutopilotNode
from autopilot.pilot import DECLINE_LIMIT, REASK_LIMIT, Action, Pilot
from hil.links import link_adapters
from plant_server.actuators import ActuatorOutputs
from plant_server.node import PlantNode
from plant_server.params import default_params
from protocol import kinds
from protocol.messages import ApMode, FailsafeCause

SENSED = [0.0, 0.0, 1.0, 0.0, 0.0, 0.1, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]
DT = 0.01


class CountingAutopilot:
    """The autopilot interface the pilot uses; gamma = (t, steps so far, 0, 0)."""

    def __init__(self) -> None:
        self.mode, self.failsafe_cause = ApMode.INIT, FailsafeCause.NONE
        self.steps = self.resets = 0

    def step_values(self, t_s, state, measured=None):
        self.steps += 1
        self.mode = ApMode.RUNNING if self.mode != ApMode.FAILSAFE else self.mode
        return (t_s, float(self.steps), 0.0, 0.0)

    def reset(self) -> None:
        self.resets += 1
        self.mode = ApMode.INIT

    def enter_failsafe(self, cause) -> None:
        self.mode, self.failsafe_cause = ApMode.FAILSAFE, FailsafeCause(cause)

    def clear_failsafe(self) -> None:
        if self.mode == ApMode.FAILSAFE:
            self.reset()
            self.failsafe_cause = FailsafeCause.NONE


class Bench:
    """A plant node feeding the pilot's node, with per-frame drop or corrupt."""

    def __init__(self, link: str = "can", n_ticks: int = 1000) -> None:
        plant_link, ap_link = link_adapters(link)
        self.plant = PlantNode(plant_link, default_params(), 1 / DT)
        self.ap = CountingAutopilot()
        self.pilot = Pilot(self.ap, AutopilotNode(ap_link, 1 / DT), n_ticks)

    def tick(self, k: int, t_s: float | None = None, drop=(), corrupt=()):
        """Publish tick k; the frames of the components in ``drop`` are lost, those in
        ``corrupt`` arrive with a bit flipped. Returns the tick event."""
        ev = None
        t = k * DT if t_s is None else t_s
        for p in self.plant.publish(k, t, SENSED, ActuatorOutputs()):
            comps = set(self.plant.link.components(p))
            if comps & set(drop):
                continue
            if comps & set(corrupt):
                b = bytearray(p.data)
                b[-1] ^= 0x80
                p = p._replace(data=bytes(b))
            ev = self.pilot.node.receive(p) or ev
        return ev

    def ask(self, k: int, **kw) -> Action:
        """Tick ``k`` as the plant serves it: published again while it is declined."""
        for _ in range(100):
            act = self.step(k, **kw)
            if act is not Action.DECLINE:
                return act
        raise AssertionError(f"tick {k} declined 100 times")

    def step(self, k: int, **kw) -> Action:
        ev = self.tick(k, **kw)
        act = self.pilot.on_tick(ev)
        if act is Action.STEP:
            _, gamma = self.pilot.compute(ev.sim_time_s)
            self.pilot.answer(ev.tick, ev.sim_time_s, gamma)
        return act


def test_a_new_tick_is_stepped_and_answered_and_a_repeat_comes_from_the_cache():
    b = Bench()
    assert b.step(0) is Action.STEP and b.ap.steps == 1
    assert b.pilot.cached.tick == 0 and b.pilot.cached.gamma == (0.0, 1.0, 0.0, 0.0)
    assert b.step(0) is Action.REPEAT and b.ap.steps == 1 and b.pilot.repeats == 1
    fins, thr = b.pilot.repeat()
    for p in (fins, thr):
        b.plant.receive(p)
    assert b.plant.command_ready(0) and b.plant.command_now().k_prop_nm == pytest.approx(1.0)
    assert b.step(1) is Action.STEP and b.ap.steps == 2


@pytest.mark.parametrize("link", ["can", "mavlink"])
def test_a_tick_with_a_lost_sensor_frame_is_declined_until_it_comes(link):
    b = Bench(link)
    assert b.step(0) is Action.STEP
    lost = "nav_depth" if link == "can" else "sim_tick"  # MAVLink: the sample is one datagram
    if link == "mavlink":
        assert b.tick(1, drop=[lost]) is None  # no tick event: the plant asks again by itself
        return
    assert b.step(1, drop=[lost]) is Action.DECLINE and b.pilot.declined == 1
    assert b.step(1, drop=[lost]) is Action.DECLINE and b.pilot.declined == 2  # lost again
    assert b.step(1) is Action.STEP  # it came: flown on the fresh value
    assert b.step(2, drop=[lost]) is Action.DECLINE  # a new tick: waited for again
    assert b.step(2) is Action.STEP
    assert b.pilot.declined == 3 and b.ap.steps == 3 and b.ap.mode == ApMode.RUNNING


def test_declines_are_bounded_per_tick_then_the_kind_is_lost_and_not_waited_for():
    """--fault off:nav_position:from_s=5 declined again every 10 ticks forever: now a tick is
    declined DECLINE_LIMIT times, then the kind is declared lost (SENSOR_TIMEOUT at that tick)
    and no tick waits for it any more."""
    b = Bench()
    for k in range(10):
        assert b.ask(k) is Action.STEP
    for k in range(10, 60):  # NAV_Position due at 10, 20, ..., 50: silent
        assert b.ask(k, drop=["nav_position"]) is Action.STEP
    assert b.pilot.declined == DECLINE_LIMIT
    (ev,) = [e for e in b.pilot.events if e["event"] == "failsafe"]
    assert ev["cause"] == "SENSOR_TIMEOUT" and ev["kinds"] == ["position"] and ev["tick"] == 10
    assert b.pilot.lost == {"position"} and b.ap.mode == ApMode.FAILSAFE
    assert b.ask(60) is Action.STEP and b.pilot.lost == set()  # it came back
    assert b.step(70, drop=["nav_position"]) is Action.DECLINE  # so it is waited for again


def test_the_same_tick_asked_again_and_again_fails_safe_with_lockstep_lost():
    """Every answer lost: the plant keeps asking for the answered tick; after REASK_LIMIT
    re-asks the autopilot fails safe at that tick (sim time: no period passed)."""
    b = Bench()
    for k in range(3):
        assert b.ask(k) is Action.STEP
    for i in range(REASK_LIMIT):
        assert b.step(2) is Action.REPEAT
        assert (b.ap.mode == ApMode.FAILSAFE) == (i == REASK_LIMIT - 1)
    assert b.ap.failsafe_cause == FailsafeCause.LOCKSTEP_LOST
    (ev,) = [e for e in b.pilot.events if e["event"] == "failsafe"]
    assert ev["tick"] == 2 and ev["reasked"] == REASK_LIMIT
    ok = Bench()  # re-asks spread over ticks (lost answers now and then) are no failsafe
    for k in range(3 * REASK_LIMIT):
        assert ok.ask(k) is Action.STEP and ok.step(k) is Action.REPEAT
    assert ok.ap.mode == ApMode.RUNNING


def test_the_staleness_failsafe_arms_once_every_kind_was_seen():
    """Real time, the autopilot started late: its first step comes before the first
    NAV_Position (every 10 ticks). That latched SENSOR_TIMEOUT for the whole run; now the
    failsafe waits until every kind came (or the start time-out)."""
    b = Bench()
    for k in range(57, 60):  # joined at tick 57: position comes with tick 60
        for p in b.plant.publish(k, k * DT, SENSED, ActuatorOutputs()):
            b.pilot.node.receive(p, now_s=50.0 + (k - 57) * DT)
        assert b.pilot.check_sensors(k, k * DT, now_s=50.0 + (k - 57) * DT) is None
    for p in b.plant.publish(60, 0.6, SENSED, ActuatorOutputs()):
        b.pilot.node.receive(p, now_s=50.03)
    assert b.pilot.check_sensors(60, 0.6, now_s=50.03) is None and b.pilot.node.all_seen()
    ev = b.pilot.check_sensors(61, 0.61, now_s=50.4)  # then silence: the failsafe is armed
    assert ev["cause"] == "SENSOR_TIMEOUT" and b.ap.mode == ApMode.FAILSAFE
    never = Bench()  # a kind that never comes: armed after the start time-out
    never.pilot.start_timeout_s = 1.0
    for p in never.plant.publish(57, 0.57, SENSED, ActuatorOutputs()):
        never.pilot.node.receive(p, now_s=10.0)
    assert never.pilot.check_sensors(57, 0.57, now_s=10.0) is None
    assert never.pilot.check_sensors(57, 0.57, now_s=10.9) is None
    ev = never.pilot.check_sensors(57, 0.57, now_s=11.0)
    assert ev["cause"] == "SENSOR_TIMEOUT" and "position" in ev["kinds"]


def test_position_is_not_missing_between_its_frames():
    b = Bench()
    for k in range(12):  # NAV_Position every 10 ticks: ticks 1..9 do not expect it
        assert b.step(k) is Action.STEP
    assert b.pilot.declined == 0


def test_a_silent_sensor_fails_safe_with_sensor_timeout_and_latches():
    b = Bench()
    for k in range(40):
        b.ask(k, drop=["nav_depth"] if k >= 10 else ())
    ev = [e for e in b.pilot.events if e["event"] == "failsafe"]
    assert len(ev) == 1 and ev[0]["cause"] == "SENSOR_TIMEOUT" and ev[0]["kinds"] == ["depth"]
    # depth due with tick 10 and still missing after DECLINE_LIMIT re-asks: lost at tick 10
    assert ev[0]["tick"] == 10 and b.ap.mode == ApMode.FAILSAFE
    assert b.pilot.declined == DECLINE_LIMIT


def test_a_silent_sensor_is_stale_after_the_sensor_timeout_when_not_waited_for():
    """The staleness check alone (a plant that does not ask again: every tick new)."""
    b = Bench()
    for k in range(10):
        b.ask(k)
    b.pilot.lost = {"depth"}  # not waited for
    for k in range(10, 40):
        b.step(k, drop=["nav_depth"])
    (ev,) = [e for e in b.pilot.events if e["event"] == "failsafe"]
    # depth last came with tick 9 (t = 0.09): stale after 0.25 s plus its 0.01 s period
    assert ev["tick"] == 36 and ev["cause"] == "SENSOR_TIMEOUT"


def test_frames_that_fail_their_checks_fail_safe_with_sensor_invalid():
    b = Bench()
    for k in range(40):
        b.ask(k, corrupt=["nav_attitude"] if k >= 10 else ())
    (ev,) = [e for e in b.pilot.events if e["event"] == "failsafe"]
    assert ev["cause"] == "SENSOR_INVALID" and ev["kinds"] == ["attitude"]
    assert b.ap.failsafe_cause == FailsafeCause.SENSOR_INVALID


def test_staleness_on_the_callers_clock_in_real_time():
    b = Bench()
    for k in (0, 1):
        for p in b.plant.publish(k, k * DT, SENSED, ActuatorOutputs()):
            b.pilot.node.receive(p, now_s=50.0)  # every kind heard at wall time 50 s
    assert b.pilot.check_sensors(1, 0.01, now_s=50.2) is None
    ev = b.pilot.check_sensors(2, 0.02, now_s=50.3)
    assert ev["cause"] == "SENSOR_TIMEOUT" and ev["kinds"] == ["attitude", "rates", "velocity",
                                                              "depth"]
    # position's period is 0.1 s: it has 0.1 s more


@pytest.mark.parametrize("link", ["can", "mavlink"])
def test_a_plant_restart_mid_run_forgets_the_old_run_and_fails_safe_with_the_cause(link):
    """Issue 14: a plant process that starts again mid-run (tick 0 at 0 s after tick 39) is not
    followed silently: the old run is forgotten and the autopilot fails safe, LOCKSTEP_LOST,
    the restart on its events with the tick it came after."""
    b = Bench(link)
    for k in range(40):
        assert b.ask(k) is Action.STEP
    assert b.ap.mode == ApMode.RUNNING
    resets = b.ap.resets
    assert b.step(0) is Action.STEP  # tick 0 again, time 0 < 0.39: the plant restarted
    assert b.pilot.restarts == 1 and b.ap.resets > resets
    assert b.ap.mode == ApMode.FAILSAFE and b.ap.failsafe_cause == FailsafeCause.LOCKSTEP_LOST
    restarted, failed = b.pilot.events[-2:]
    assert restarted == {"tick": 0, "t_s": 0.0, "event": "plant restarted", "from_tick": 39,
                         "from_t_s": pytest.approx(0.39)}
    assert failed["cause"] == "LOCKSTEP_LOST" and failed["plant_restarted"] is True
    assert b.pilot.cached.tick == 0  # answered anew, not from the old run's cache
    for k in range(1, 30):  # the new run's ticks are answered, the failsafe holds
        assert b.ask(k) is Action.STEP
    assert b.ap.mode == ApMode.FAILSAFE and b.ap.failsafe_cause == FailsafeCause.LOCKSTEP_LOST
    assert b.pilot.node.forged_ticks == 0


def test_a_plant_restart_keeps_a_failsafe_already_latched_with_its_own_cause():
    b = Bench()
    for k in range(40):
        b.ask(k, drop=["nav_depth"] if k >= 10 else ())
    assert b.ap.mode == ApMode.FAILSAFE
    cause = b.ap.failsafe_cause
    assert cause == FailsafeCause.SENSOR_TIMEOUT
    assert b.step(0) is Action.STEP and b.pilot.restarts == 1
    assert b.ap.mode == ApMode.FAILSAFE and b.ap.failsafe_cause == cause  # not cleared
    assert [e["event"] for e in b.pilot.events][-1] == "plant restarted"


def test_the_real_autopilot_fails_safe_on_a_plant_restart():
    from pathlib import Path

    from autopilot import Autopilot

    toml = Path(__file__).resolve().parents[1] / "hil" / "scenarios" / "table_7_2.toml"
    b = Bench()
    b.ap = Autopilot.from_toml(toml.read_text(encoding="utf-8"), str(toml))
    b.pilot.ap = b.ap
    for k in range(20):
        b.ask(k)
    assert b.ap.mode == ApMode.RUNNING
    b.step(0)
    assert b.ap.mode == ApMode.FAILSAFE and b.ap.failsafe_cause == FailsafeCause.LOCKSTEP_LOST
    gamma = b.pilot.cached.gamma
    b.step(1)
    assert b.pilot.cached.gamma == gamma  # the safe setting, held


def test_the_end_marker_ends_the_run_and_a_restart_does_not():
    b = Bench(n_ticks=5)
    for k in range(5):
        assert b.step(k) is Action.STEP
    assert b.step(5) is Action.END
    b2 = Bench(n_ticks=5)
    for k in range(3):
        b2.step(k)
    assert b2.step(0) is Action.STEP and b2.pilot.restarts == 1  # tick 0 at 0 s: a restart


def test_forged_ticks_and_end_markers_are_dropped_and_fail_safe_as_a_duplicate_source():
    """Time going back is a restart only as tick 0 at 0 s (the plant's start); an end marker
    only right after tick n - 1: others are a second talker's (DUPLICATE_SOURCE)."""
    b = Bench(n_ticks=50)
    for k in range(20):
        b.ask(k)
    assert b.tick(5, t_s=0.05) is None and b.pilot.node.forged_ticks == 1  # back in time
    assert b.tick(50) is None and b.pilot.node.forged_ends == 1  # not after tick 49
    assert b.ask(20) is Action.STEP  # the genuine plant goes on; nothing restarted
    assert b.pilot.restarts == 0 and b.ap.failsafe_cause == FailsafeCause.DUPLICATE_SOURCE
    (ev,) = [e for e in b.pilot.events if e["event"] == "failsafe"]
    assert ev["tick"] == 20 and ev["forged_ticks"] == 1 and ev["forged_ends"] == 1
    ok = Bench(n_ticks=3)
    for k in range(3):
        ok.ask(k)
    assert ok.step(3) is Action.END and ok.pilot.node.forged_ends == 0


def test_the_status_goes_with_the_answer_every_100_ms_of_sim_time():
    b = Bench()
    sent = []
    for k in range(25):
        ev = b.tick(k)
        assert b.pilot.on_tick(ev) is Action.STEP
        pkts, status = b.pilot.answer(k, ev.sim_time_s, (0.0, 0.0, 0.0, 0.0))
        ids = [p.id for p in pkts]
        assert (kinds.kind("ap_status").frame_id in ids) == status
        sent.append(status)
    assert [k for k, s in enumerate(sent) if s] == [0, 10, 20]
