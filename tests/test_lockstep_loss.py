"""Loss that lockstep survives (issue 14 item 1), across processes: a lost frame is asked for
again within about a control period (plant_server.lockstep: 10 ms, doubling), not 0.5 s, so
5 % sensor or command loss costs little time and changes nothing; 20 % completes and the
summary says what it cost; 100 % fails safe within 3 periods of sim time with a documented
exit code. A permanently silent kind is declined a bounded number of times (item 2)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from autopilot.pilot import DECLINE_LIMIT
from hil.orchestrate import run_processes, transport_reason
from hil.processes.exitcodes import EXIT_LOCKSTEP_LOST
from hil.scenario import load_scenario
from protocol.messages import ActuatorState

SCEN = Path(__file__).resolve().parents[1] / "hil" / "scenarios"
DT = 0.01
#: no .rrd timelines: nothing here reads them, and loading rerun is about half of a short
#: run's CPU (the npz and json records, the summary and the trajectory are all written)
NO_RERUN = ["--no-rerun"]


@pytest.fixture(scope="module")
def short():
    sc = load_scenario(SCEN / "smoke_10s.toml")
    seg = replace(sc.schedule.segments[0], t1_s=4.0)
    return replace(sc, duration_s=4.0, schedule=replace(sc.schedule, segments=(seg,)))


@pytest.fixture(scope="module")
def clean(short, tmp_path_factory):
    """The loss-free run of each transport (computed on first use)."""
    cache = {}

    def get(transport):
        if transport not in cache:
            out = tmp_path_factory.mktemp(f"clean-{transport}")
            _, s, crashed = run_processes(short, transport, "lockstep", out, progress=False,
                                          extra_plant=NO_RERUN, extra_autopilot=NO_RERUN)
            assert not crashed and s["acceptance"]["checks"]
            cache[transport] = s
        return cache[transport]
    return get


def _need(transport):
    reason = transport_reason(transport)
    if reason:
        pytest.skip(f"{transport} unavailable here: {reason}")


def _json(path: Path, name: str) -> dict:
    return json.loads((path / name).read_text())


SENSOR_LOSS = {"can-server": "drop:nav_depth:p=0.05", "udp-multicast": "drop:nav_depth:p=0.05",
               "mavlink": "drop:nav_depth:p=0.05"}  # MAVLink: the tick's sensor datagram


@pytest.mark.serial  # a wall-time ratio: run after the parallel pass (make pytest)
@pytest.mark.parametrize("transport", ["can-server", "udp-multicast", "mavlink"])
def test_5_percent_sensor_and_command_loss_change_nothing_and_cost_little(transport, short,
                                                                         clean, tmp_path):
    _need(transport)
    ref = clean(transport)
    faults = [SENSOR_LOSS[transport], "drop:ap_fincmd:p=0.05:seed=1",
              "drop:ap_thrustercmd:p=0.05:seed=2"]
    _, s, crashed = run_processes(short, transport, "lockstep", tmp_path, progress=False,
                                  faults=faults, extra_plant=NO_RERUN, extra_autopilot=NO_RERUN)
    assert not crashed and s["acceptance"]["passed"] == ref["acceptance"]["passed"]
    assert s["trajectory_sha256"] == ref["trajectory_sha256"]  # lost frames cost only time
    loss = s["link_loss"]
    assert loss["frames_lost"] > 20 and loss["lockstep_reasks"] > 20
    assert loss["failsafe"] is None and loss["sensor_kinds_lost"] == []
    # >= 50 % of the loss-free speed (the old 0.5 s re-ask: 28 s for 10 s of sim, x0.1);
    # generous here for a loaded machine, the exact figure is hil bench's
    assert s["loop"]["loop_wall_s"] <= 2.0 * ref["loop"]["loop_wall_s"] + 1.5


def test_20_percent_sensor_loss_completes_and_the_summary_says_what_it_cost(short, clean,
                                                                         tmp_path):
    _, s, crashed = run_processes(short, "can-server", "lockstep", tmp_path, progress=False,
                                  faults=["drop:nav_depth:p=0.2"], extra_plant=NO_RERUN,
                                  extra_autopilot=NO_RERUN)
    assert not crashed
    loss = s["link_loss"]
    assert loss["frames_hit"] == {"drop:nav_depth:p=0.2": loss["frames_lost"]}
    assert 0.1 * 400 < loss["frames_lost"] < 0.3 * 500
    assert loss["lockstep_reasks"] >= loss["frames_lost"] - 2  # every loss asked again
    assert "frames lost" in loss["effect"] and "acceptance" in loss["effect"]
    assert s["acceptance"]["passed"] == clean("can-server")["acceptance"]["passed"]


def test_every_sensor_frame_lost_fails_safe_within_3_periods(short, tmp_path):
    tr, s, crashed = run_processes(short, "can-server", "lockstep", tmp_path, progress=False,
                                   faults=["drop:nav_depth:from_s=2"], extra_plant=NO_RERUN,
                                   extra_autopilot=NO_RERUN)
    assert not crashed  # the mission runs on, in failsafe: acceptance fails (exit 1)
    aj = _json(tmp_path, "autopilot.json")
    (fs,) = [e for e in aj["events"] if e["event"] == "failsafe"]
    assert fs["cause"] == "SENSOR_TIMEOUT" and fs["kinds"] == ["depth"]
    assert 2.0 - 1e-9 <= fs["t_s"] <= 2.0 + 3 * DT
    assert aj["ticks_declined_for_lost_frames"] == DECLINE_LIMIT  # bounded, then not waited
    after = tr.cmd[int(round(fs["t_s"] / DT)) + 1:]
    assert np.all(after == 0.0)  # the actuator nodes at the safe setting: neutral, no thrust
    assert s["link_loss"]["sensor_kinds_lost"] == ["depth"]
    assert s["link_loss"]["failsafe"]["cause"] == "SENSOR_TIMEOUT"


def test_every_answer_lost_fails_safe_and_ends_with_lockstep_lost(short, tmp_path):
    """The autopilot sees the same tick asked again and again: LOCKSTEP_LOST at that tick;
    the plant gives up after its retries, puts the actuator nodes to neutral and exits with
    EXIT_LOCKSTEP_LOST (not a harness time-out)."""
    faults = ["drop:ap_fincmd:from_s=2", "drop:ap_thrustercmd:from_s=2"]
    _, s, crashed = run_processes(short, "can-server", "lockstep", tmp_path, progress=False,
                                  faults=faults, timeout_s=40.0,
                                  extra_plant=["--lockstep-timeout-s", "0.1",
                                               "--lockstep-retries", "16", *NO_RERUN],
                                  extra_autopilot=NO_RERUN)
    assert crashed and s["exit_codes"]["plant-server"] == EXIT_LOCKSTEP_LOST
    assert "lockstep lost at tick 200" in s["error"] and "time limit" not in s["error"]
    aj, pj = _json(tmp_path, "autopilot.json"), _json(tmp_path, "plant.json")
    (fs,) = [e for e in aj["events"] if e["event"] == "failsafe"]
    assert fs["cause"] == "LOCKSTEP_LOST" and 2.0 - 1e-9 <= fs["t_s"] <= 2.0 + 3 * DT
    assert pj["actuator_state"] == {"fin": int(ActuatorState.TIMEOUT_NEUTRAL),
                                    "thr": int(ActuatorState.TIMEOUT_NEUTRAL)}
    assert "lockstep lost at tick 200" in pj["error"]


def test_a_permanently_silent_position_is_declined_a_bounded_number_of_times(short, tmp_path):
    """--fault off:nav_position:from_s=2: 50 declines and 30 s of wall time for 10 s before;
    now DECLINE_LIMIT declines at its first due tick, then the kind is lost (SENSOR_TIMEOUT)."""
    _, s, crashed = run_processes(short, "can-server", "lockstep", tmp_path, progress=False,
                                  faults=["off:nav_position:from_s=2"], extra_plant=NO_RERUN,
                                  extra_autopilot=NO_RERUN)
    assert not crashed
    aj = _json(tmp_path, "autopilot.json")
    assert aj["ticks_declined_for_lost_frames"] == DECLINE_LIMIT
    (fs,) = [e for e in aj["events"] if e["event"] == "failsafe"]
    assert fs["cause"] == "SENSOR_TIMEOUT" and fs["kinds"] == ["position"]
    assert 2.0 - 1e-9 <= fs["t_s"] <= 2.0 + 3 * DT
    assert s["loop"]["loop_wall_s"] < 10.0
