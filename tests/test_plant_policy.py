"""The plant's lockstep policy (plant_server/lockstep.py) without sockets: a scripted process
(fake packets: what each wait brings) and a fake clock drive the loop of publish, wait,
retransmit, retries, the start-up and the end marker; and the plant node's answer check on
real packets from the autopilot node."""

from __future__ import annotations

import math

import pytest

from autopilot.node import AutopilotNode
from hil.links import link_adapters
from plant_server.actuators import ActuatorOutputs
from plant_server.lockstep import WAIT_TIMED_EVERY, AnswerWait, PlantLockstep
from plant_server.node import PlantNode
from plant_server.params import default_params

SENSED = [0.0, 0.0, 1.0, 0.0, 0.0, 0.1, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]


class ScriptedIO:
    """What each wait for an answer brings, per tick: "ok" (the answer), "lost" (nothing within
    the timeout), "part" (packets, not the whole answer) or "late" (nothing, after the
    autopilot took ``late_s``). A tick without a script is answered at once. Time passes only
    in the waits (by the timeout on "lost", ``part_s`` on "part")."""

    def __init__(self, script: dict[int, list[str]] | None = None, part_s: float = 0.1):
        self.script = {k: list(v) for k, v in (script or {}).items()}
        self.part_s = part_s
        self.now = 100.0
        self.log: list[tuple] = []
        self._ready: set[int] = set()
        self._k = -1

    def clock(self) -> float:
        return self.now

    def publish(self, k: int) -> None:
        self._k = k
        self.log.append(("publish", k))

    def republish(self, k: int) -> None:
        self.log.append(("republish", k, round(self.now, 6)))

    def receive(self, timeout_s: float) -> bool:
        k = self._k
        self.log.append(("wait", k, round(timeout_s, 6)))
        steps = self.script.get(k)
        what = steps.pop(0) if steps else "ok"
        if what == "lost":
            self.now += timeout_s
            return False
        if what == "part":
            self.now += self.part_s
            return True
        self._ready.add(k)
        return True

    def ready(self, k: int) -> bool:
        return k in self._ready

    def advance(self, k: int, wait_s: float) -> None:
        self.log.append(("advance", k, wait_s))

    def timed_out(self, k: int) -> None:
        self.log.append(("timed out", k))

    def progress(self, t_s: float) -> None:
        self.log.append(("progress", t_s))

    def kinds(self, what: str) -> list[tuple]:
        return [e for e in self.log if e[0] == what]


def test_every_tick_answered_publishes_advances_and_ends_with_the_marker():
    io = ScriptedIO()
    lock = PlantLockstep(5, 0.01)
    assert lock.run(io) and lock.error is None
    assert [e[1] for e in io.kinds("publish")] == [0, 1, 2, 3, 4, 5]  # 5: the end marker
    assert [e[1] for e in io.kinds("advance")] == [0, 1, 2, 3, 4]
    assert not io.kinds("republish") and not io.kinds("timed out")
    assert io.log[-1] == ("publish", 5)  # nothing waits for an answer to the end marker


def test_a_lost_answer_is_asked_for_again_after_the_timeout():
    io = ScriptedIO({3: ["lost", "ok"]})
    assert PlantLockstep(6, 0.01, timeout_s=0.5, retry_s=0.5).run(io)
    assert io.kinds("republish") == [("republish", 3, 100.5)]
    assert io.kinds("timed out") == [("timed out", 3)]
    waits = [e for e in io.kinds("wait") if e[1] == 3]
    assert waits == [("wait", 3, 0.5), ("wait", 3, 0.5)]
    assert [e[1] for e in io.kinds("advance")] == [0, 1, 2, 3, 4, 5]


def test_a_lost_answer_is_asked_for_again_within_a_control_period_then_less_often():
    """The first re-ask 3 ms after the tick went out (the old wait was 0.5 s), then after
    twice as long each time, never more than the timeout apart."""
    io = ScriptedIO({3: ["lost"] * 8 + ["ok"]})
    assert PlantLockstep(6, 0.01, timeout_s=0.5).run(io)
    waits = [e[2] for e in io.kinds("wait") if e[1] == 3]
    assert waits == [0.003, 0.006, 0.012, 0.024, 0.048, 0.096, 0.192, 0.384, 0.5]
    assert io.kinds("republish")[0] == ("republish", 3, 100.003)
    assert len(io.kinds("republish")) == 8


def test_an_answer_closed_without_the_rest_is_asked_again_at_once():
    """The thruster command (which closes the answer) came, the fin command did not: lost."""
    io = ScriptedIO({2: ["part", "ok"]}, part_s=0.0)
    io.closed = lambda k: k == 2
    assert PlantLockstep(4, 0.01).run(io)
    assert io.kinds("republish") == [("republish", 2, 100.0)]
    assert [e[2] for e in io.kinds("wait") if e[1] == 2] == [0.003, 0.006]


def test_the_retries_run_out_and_say_where():
    io = ScriptedIO({2: ["lost"] * 10})
    lock = PlantLockstep(6, 0.01, timeout_s=0.2, retries=3)
    assert not lock.run(io)
    assert lock.error == "lockstep lost at tick 2: no answer after 3 retransmissions"
    assert len([e for e in io.kinds("republish") if e[1] == 2]) == 3
    assert len(io.kinds("timed out")) == 4  # every timeout counts, the last one too
    assert [e[1] for e in io.kinds("advance")] == [0, 1]
    assert ("publish", 6) not in io.log  # no end marker after a lost lockstep


def test_tick_0_is_repeated_while_the_autopilot_starts_and_is_not_a_timeout():
    io = ScriptedIO({0: ["lost"] * 7 + ["ok"]})
    lock = PlantLockstep(2, 0.01, timeout_s=0.5, start_timeout_s=2.0, start_retry_s=0.25)
    assert lock.run(io)
    starts = [e for e in io.kinds("republish") if e[1] == 0]
    assert [e[2] for e in starts] == [100.25, 100.5, 100.75, 101.0, 101.25, 101.5, 101.75]
    assert not io.kinds("timed out")  # the start-up costs no lockstep timeout
    slow = ScriptedIO({0: ["lost"] * 100})
    lock = PlantLockstep(2, 0.01, start_timeout_s=2.0, start_retry_s=0.25)
    assert not lock.run(slow) and "tick 0" in lock.error
    assert len(slow.kinds("republish")) == 8  # start_timeout_s / start_retry_s


def test_packets_without_the_whole_answer_wait_out_the_rest_of_the_interval():
    """The interval runs from the first packets that did not complete the answer; when it has
    passed the tick goes out again."""
    io = ScriptedIO({1: ["part", "part", "lost", "ok"]}, part_s=0.2)
    assert PlantLockstep(3, 0.01, timeout_s=0.5, retry_s=0.5).run(io)
    waits = [e[2] for e in io.kinds("wait") if e[1] == 1]
    # 0.5, then the rest after the first part (0.2 s later the interval starts: 0.5 - 0.2 =
    # 0.3 left after the second part), then the whole interval again after the retransmission
    assert waits == [0.5, 0.5, 0.3, 0.5]
    assert io.kinds("republish") == [("republish", 1, 100.7)]  # the deadline: 100.2 + 0.5


def test_the_answer_wait_timer_alone():
    w = AnswerWait(1.0, 2)
    assert w.timeout == 1.0
    assert w.heard(10.0) and w.timeout == 1.0
    assert w.heard(10.75) and w.timeout == pytest.approx(0.25)
    assert not w.heard(11.0)
    assert w.expired() and w.timeout == 1.0 and w.retries == 1
    assert w.expired() and not w.expired() and w.retries == 3


def test_the_wait_is_timed_on_every_tenth_tick():
    io = ScriptedIO()
    assert PlantLockstep(25, 0.01).run(io)
    waits = {e[1]: e[2] for e in io.kinds("advance")}
    assert [k for k, w in waits.items() if not math.isnan(w)] == list(
        range(0, 25, WAIT_TIMED_EVERY))


@pytest.mark.parametrize("kw", [{"timeout_s": 0.0}, {"timeout_s": math.nan},
                                {"retries": -1}, {"start_timeout_s": -1.0},
                                {"retry_s": 0.0}])
def test_bad_settings_are_refused(kw):
    with pytest.raises(ValueError):
        PlantLockstep(10, 0.01, **kw)


# --- the node's answer check, on real packets (no sockets) -----------------------------------

@pytest.mark.parametrize("link", ["can", "mavlink"])
def test_only_the_complete_answer_to_the_tick_just_published_is_ready(link):
    plant_link, ap_link = link_adapters(link)
    plant = PlantNode(plant_link, default_params(), 100.0)
    ap = AutopilotNode(ap_link, 100.0)
    for p in plant.publish(4, 0.04, SENSED, ActuatorOutputs()):
        ap.receive(p)
    late = ap.commands((1.0, 0.0, 0.0, 0.0), 3, 0.03)  # an answer to the tick before
    fins, *rest = ap.commands((2.0, 0.0, 0.01, 0.0), 4, 0.04)
    for p in late:
        plant.receive(p)
    assert not plant.command_ready(4)
    if link == "can":  # on CAN the fin command alone is not the answer
        plant.receive(fins)
        assert not plant.command_ready(4)
    for p in ([fins] if link == "mavlink" else []) + rest:
        plant.receive(p)
    assert plant.command_ready(4) and plant.command_now().x_prop_n == pytest.approx(2.0)
    plant.publish(5, 0.05, SENSED, ActuatorOutputs())
    assert not plant.command_ready(5)  # the next tick needs its own answer
