"""The wire keeps its promises (issue 13 step 6): every mode, failsafe cause, state and error
flag the DBC and the dialect define is produced by a code path (the envelope's causes: its own
tests; the values nothing could send are gone from DBC and enums), reached here without sockets
(the pilot's and the plant node's own code, real packets through the CAN link), and the
autopilot flies on the actuator feedback the plant's nodes send."""

from __future__ import annotations

import math

import pytest

from autopilot.node import AutopilotNode
from autopilot.pilot import FIN_MISMATCH_RAD, Action, Pilot
from hil.inproc import DirectLink
from hil.links import link_adapters
from plant_server.actuators import ActuatorOutputs as Actuators
from plant_server.node import PlantNode
from plant_server.params import default_params
from plant_server.plant import Plant
from protocol.can import CanLink
from protocol.messages import (
    ActuatorState,
    ApErrorFlags,
    ApMode,
    ApStatus,
    FailsafeCause,
    FinStatus,
    NavState,
    NavStatus,
    PlantState,
    SimStatus,
    ThrusterStatus,
)

DT = 0.01
SENSED = [0.0, 0.0, 1.0, 0.0, 0.0, 0.1, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]


class StandIn:
    """The autopilot interface; returns ``gamma`` and remembers what it was given."""

    def __init__(self, gamma=(10.0, 0.0, 0.0, 0.0)) -> None:
        self.gamma = gamma
        self.mode, self.failsafe_cause = ApMode.INIT, FailsafeCause.NONE
        self.measured: list = []
        self.telemetry = type("T", (), {"saturated": {"surge": False}})()

    def step_values(self, t_s, state, measured=None):
        self.measured.append(measured)
        if self.mode != ApMode.FAILSAFE:
            self.mode = ApMode.RUNNING
        return self.gamma

    def reset(self):
        self.mode = ApMode.INIT

    def enter_failsafe(self, cause):
        self.mode, self.failsafe_cause = ApMode.FAILSAFE, FailsafeCause(cause)

    def clear_failsafe(self):
        if self.mode == ApMode.FAILSAFE:
            self.mode, self.failsafe_cause = ApMode.INIT, FailsafeCause.NONE


def _messages(pkts, of_type):
    rx = CanLink()
    return [d.message for p in pkts for d in rx.decode(p) if type(d.message) is of_type]


class Bench:
    def __init__(self, gamma=(10.0, 0.0, 0.0, 0.0), n_ticks: int = 100) -> None:
        plant_link, ap_link = link_adapters("can")
        self.plant = PlantNode(plant_link, default_params(), 1 / DT)
        self.ap = StandIn(gamma)
        self.pilot = Pilot(self.ap, AutopilotNode(ap_link, 1 / DT), n_ticks)

    def step(self, k, actuators=None, drop=(), corrupt=()):
        """Tick k from the plant (its actuators ``actuators``), stepped and answered: the
        answer's packets (None when not stepped)."""
        ev = None
        for p in self.plant.publish(k, k * DT, SENSED, actuators or Actuators()):
            comps = set(self.plant.link.components(p))
            if comps & set(drop):
                continue
            if comps & set(corrupt):
                p = p._replace(data=bytes([p.data[0] ^ 0xFF]) + p.data[1:])
            ev = self.pilot.node.receive(p) or ev
        act = self.pilot.on_tick(ev)
        if act is not Action.STEP:
            return act
        _, gamma = self.pilot.compute(ev.sim_time_s, ev.tick)
        pkts, _ = self.pilot.answer(ev.tick, ev.sim_time_s, gamma)
        return pkts


def _status(pilot) -> ApStatus:
    (st,) = _messages(pilot.status(), ApStatus)
    return st


# --- the autopilot's modes and causes ---------------------------------------------------------

def test_the_last_answer_stops_the_autopilot_and_its_status_says_so_first():
    b = Bench(n_ticks=30)
    for k in range(29):
        b.step(k)
    assert _status(b.pilot).mode is ApMode.RUNNING
    last = b.step(29)  # tick 29 is no status tick: the last answer brings one anyway
    (st,) = _messages(last[:1], ApStatus)
    assert st.mode is ApMode.STOPPED and len(last) == 3
    assert b.step(30) is Action.END


def test_a_plant_gone_silent_in_lockstep_fails_safe_with_lockstep_lost():
    b = Bench()
    b.step(0)
    (st,) = _messages(b.pilot.lockstep_lost(0, 0.0, 20.0), ApStatus)
    assert (st.mode, st.failsafe_cause) == (ApMode.FAILSAFE, FailsafeCause.LOCKSTEP_LOST)
    assert b.pilot.events[-1]["cause"] == "LOCKSTEP_LOST"


def test_commands_that_are_not_finite_fail_safe_with_nonfinite():
    b = Bench(gamma=(math.nan, 0.0, 0.0, 0.0))
    b.step(0)
    assert (b.ap.mode, b.ap.failsafe_cause) == (ApMode.FAILSAFE, FailsafeCause.NONFINITE)


def test_an_overrun_longer_than_the_sensor_timeout_fails_safe_with_overrun():
    b = Bench()
    b.step(0)
    b.pilot.overran(1, DT, 3, DT)  # 30 ms skipped: counted, flown on
    assert b.pilot.overruns == 3 and b.ap.mode is ApMode.RUNNING
    b.pilot.overran(5, 5 * DT, 26, DT)  # 0.26 s > 0.25 s
    assert b.ap.failsafe_cause is FailsafeCause.OVERRUN and b.pilot.overruns == 29


# --- AP_Status.ErrorFlags ---------------------------------------------------------------------

def test_error_flags_say_what_went_wrong_since_the_last_status():
    b = Bench(gamma=(0.0, 0.0, 0.0, 0.0))  # what the (neutral) actuators report
    b.step(0)
    assert _status(b.pilot).error_flags == ApErrorFlags.NONE
    b.step(1, corrupt=["nav_depth"])
    assert _status(b.pilot).error_flags & ApErrorFlags.E2E_REJECT
    assert not _status(b.pilot).error_flags & ApErrorFlags.E2E_REJECT  # reported once
    for k in range(2, 40):  # depth silent: lost (the autopilot fails safe), then stale
        while b.step(k, drop=["nav_depth"]) is Action.DECLINE:  # the plant asks again
            pass
    assert _status(b.pilot).error_flags & ApErrorFlags.NAV_STALE
    b.ap.telemetry.saturated = {"surge": True}
    assert _status(b.pilot).error_flags & ApErrorFlags.CMD_SATURATED
    b.ap.implausible_count = 1  # the autopilot refused a sensed state
    assert _status(b.pilot).error_flags & ApErrorFlags.SENSOR_IMPLAUSIBLE
    assert not _status(b.pilot).error_flags & ApErrorFlags.SENSOR_IMPLAUSIBLE  # once


def test_feedback_far_from_the_command_sets_the_mismatch_flags():
    b = Bench(gamma=(10.0, 0.0, 0.0, 0.0))
    b.step(0, Actuators(x_prop_n=10.0))
    b.step(2, Actuators(x_prop_n=10.0))  # feedback every 20 ms
    assert _status(b.pilot).error_flags == ApErrorFlags.NONE
    fin = FIN_MISMATCH_RAD + 0.01
    b.step(4, Actuators(port_stern_rad=fin, stbd_stern_rad=fin, x_prop_n=2.0))
    flags = _status(b.pilot).error_flags
    assert flags & ApErrorFlags.FIN_MISMATCH and flags & ApErrorFlags.THR_MISMATCH


# --- the plant's nodes ------------------------------------------------------------------------

def test_an_actuator_whose_latest_command_failed_its_checks_reports_fault():
    plant_link, ap_link = link_adapters("can")
    plant = PlantNode(plant_link, default_params(), 1 / DT)
    ap = AutopilotNode(ap_link, 1 / DT)
    fins, thr = ap.commands((0.0, 0.0, 0.1, 0.0), 0, 0.0)
    plant.receive(fins._replace(data=bytes([fins.data[0] ^ 1]) + fins.data[1:]))
    plant.receive(thr)
    (fs,) = _messages(plant.publish(0, 0.0, SENSED, Actuators()), FinStatus)
    (ts,) = _messages(plant.publish(0, 0.0, SENSED, Actuators()), ThrusterStatus)
    assert fs.state is ActuatorState.FAULT and ts.state is ActuatorState.OK
    plant.receive(ap.commands((0.0, 0.0, 0.1, 0.0), 0, 0.0)[0])  # a valid one: OK again
    (fs,) = _messages(plant.publish(10, 0.1, SENSED, Actuators()), FinStatus)
    assert fs.state is ActuatorState.OK
    plant.command_at(10.0)  # and commands that stopped say more than a fault
    (fs,) = _messages(plant.publish(20, 0.2, SENSED, Actuators()), FinStatus)
    assert fs.state is ActuatorState.TIMEOUT_NEUTRAL


def test_nav_status_is_ok_degraded_or_fault_by_what_could_be_sent():
    def nav(sensed) -> NavStatus:  # what tick 0 could not send, tick 10's status says
        node = PlantNode(CanLink(), default_params(), 1 / DT)
        node.publish(0, 0.0, sensed, Actuators())
        (st,) = _messages(node.publish(10, 0.1, SENSED, Actuators()), NavStatus)
        return st.state

    assert nav(SENSED) is NavState.OK
    assert nav([*SENSED[:2], math.inf, *SENSED[3:]]) is NavState.DEGRADED  # depth only
    assert nav([math.inf] * 12) is NavState.FAULT


def test_sim_status_says_waiting_while_an_answer_is_late_and_fault_at_the_end():
    node = PlantNode(CanLink(), default_params(), 1 / DT)
    node.lockstep_timed_out()
    (st,) = _messages(node.publish(10, 0.1, SENSED, Actuators()), SimStatus)
    assert st.state is PlantState.WAITING_LOCKSTEP and st.lockstep_timeouts == 1
    node.lockstep_answered()
    (st,) = _messages(node.publish(20, 0.2, SENSED, Actuators()), SimStatus)
    assert st.state is PlantState.RUNNING
    (st,) = _messages(node.fault_status(), SimStatus)
    assert st.state is PlantState.FAULT


# --- the actuator feedback --------------------------------------------------------------------

@pytest.mark.parametrize("link", ["can", "mavlink"])
def test_the_autopilot_flies_on_the_feedback_its_node_received(link):
    plant_link, ap_link = link_adapters(link)
    plant = PlantNode(plant_link, default_params(), 1 / DT)
    ap = StandIn()
    pilot = Pilot(ap, AutopilotNode(ap_link, 1 / DT), 100)
    a = Actuators(upper_rudder_rad=0.02, lower_rudder_rad=0.04, port_stern_rad=-0.1,
                  stbd_stern_rad=-0.12, x_prop_n=7.5, k_prop_nm=0.25)
    assert pilot.node.measured() == [math.nan] * 4 or all(map(math.isnan, pilot.node.measured()))
    for p in plant.publish(0, 0.0, SENSED, a):
        pilot.node.receive(p)
    pilot.compute(0.0, 0)
    x, k, ds, dr = ap.measured[-1]
    assert (x, k, ds, dr) == pytest.approx((7.5, 0.25, -0.11, 0.03), abs=1e-3)
    pilot.node.cache.ticks_seen += 1  # a restart at a tick that brought no feedback
    pilot.restart(5, 0.0)
    assert all(map(math.isnan, pilot.node.measured()))


def test_the_in_process_run_feeds_what_the_links_nodes_send_and_without_a_bus_nothing():
    from hil.links import Wire

    plant = Plant()
    plant.actuators = Actuators(port_stern_rad=0.1, stbd_stern_rad=0.2, x_prop_n=3.0)
    assert not hasattr(DirectLink(), "measured")  # run_inproc then passes None
    wire = Wire("can", 1 / DT)
    wire.to_autopilot(0, 0.0, plant)
    assert wire.measured() == pytest.approx([3.0, 0.0, 0.15, 0.0], abs=1e-4)


def test_the_values_nothing_sends_are_gone_from_the_enums_and_the_dbc():
    from protocol.can import dbc

    assert [s.name for s in NavState] == ["OK", "DEGRADED", "FAULT"]
    assert [s.name for s in PlantState] == ["RUNNING", "WAITING_LOCKSTEP", "FAULT"]
    assert 1 << 5 not in [f.value for f in ApErrorFlags]  # reserved
    body = dbc.DBC_PATH.read_text()
    assert "INITIALIZING" not in body and "PAUSED" not in body and "PARAM_ERROR" not in body
