"""Collection: a process run's records read back and merged into one trajectory and summary.

Owns the merge of what the plant and the autopilot wrote (:mod:`hil.records`: the schema both
sides share) into one :class:`hil.trajectory.Trajectory` on the plant's tick grid: the true
state and the accepted command from the plant, references, depth mode and sigma from the
autopilot (lockstep: by tick; real time: the autopilot's latest row at each plant time), and
the run's extras: bus counters of both sides, loop timing, final modes, events and fault
counts. A process that wrote nothing leaves its part empty and the run marked with an error.
A long record is merged in chunks instead (:mod:`hil.orchestration.streamed`), with the same
results in bounded memory.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hil import records
from hil.records import count
from hil.scenario import Scenario
from hil.trajectory import Trajectory
from protocol.mixer import unmix_angles

#: a plant record longer than this (ticks) is collected in chunks (hil.orchestration.streamed)
STREAM_FROM_TICKS = records.CHUNK_ROWS


def collect(out_dir: Path, scenario: Scenario, mode: str) -> tuple[Trajectory, dict]:
    """Merge plant.npz and autopilot.npz (and their json) into one trajectory and extras; a
    plant record of more than :data:`STREAM_FROM_TICKS` ticks is merged chunk by chunk
    (:mod:`hil.orchestration.streamed`: bounded memory, the same results)."""
    from hil.orchestration import streamed

    got = streamed.collect_streamed(out_dir, scenario, mode, STREAM_FROM_TICKS)
    if got is not None:
        tr, pj, aj = got
        return tr, run_extra(tr, scenario, mode, pj, aj)
    plant = records.read_plant(out_dir)
    pilot = records.read_autopilot(out_dir)
    pn, an, pj, aj = plant.arrays, pilot.arrays, plant.info, pilot.info
    dt = 1.0 / scenario.autopilot.rate_hz
    n = int(pn.gamma.shape[0]) if pn is not None else 0
    tr = Trajectory.allocate(n, dt)
    if pn is not None:
        tr.state[:] = pn.state[: n + 1]
        tr.gamma[:] = pn.gamma
        rx = pn.cmd_rx  # the four fins, thrust, roll moment the plant accepted
        dr, ds = unmix_angles(rx[:, 0], rx[:, 1], rx[:, 2], rx[:, 3])
        tr.cmd[:] = np.column_stack([rx[:, 4], rx[:, 5], ds, dr])
    if an is not None and n:
        ticks = an.tick
        if mode == "lockstep":
            ok = (ticks >= 0) & (ticks < n)
            # the last answer to each tick (a restart would repeat ticks)
            tr.cmd[ticks[ok]] = an.cmd[ok]
            tr.ref[ticks[ok]] = an.ref[ok]
            tr.depth_mode[ticks[ok]] = an.depth_mode[ok]
            tr.sigma[ticks[ok]] = an.sigma[ok]
        elif len(ticks):
            idx = np.clip(np.searchsorted(an.t, tr.t[:n], side="right") - 1, 0,
                          len(ticks) - 1)
            tr.ref[:] = an.ref[idx]
            tr.depth_mode[:] = an.depth_mode[idx]
            tr.sigma[:] = an.sigma[idx]
    return tr, run_extra(tr, scenario, mode, pj, aj, pn is not None)


def run_extra(tr, scenario: Scenario, mode: str, pj: records.PlantInfo,
              aj: records.AutopilotInfo, plant_arrays: bool = True) -> dict:
    """The trajectory's error and NaN count (into ``tr.meta``) and the run's extras from
    the two summaries: bus counters, loop timing, final modes, events, fault counts."""
    n, dt = tr.n, 1.0 / scenario.autopilot.rate_hz
    errors = [e for e in (pj.error, aj.error) if e]
    if errors or (plant_arrays and n < int(round(scenario.duration_s / dt))):
        tr.meta["error"] = "; ".join(errors) or f"the plant stopped after {n} ticks"
    tr.meta["nan_count"] = aj.nan_count
    rx_p, rx_a = pj.node.get("rx", {}), aj.node.get("rx", {})
    bus = {
        "plant": {"transport": pj.transport if pj.present else None, "rx_status": rx_p,
                  "rejected_e2e": pj.node.get("rejected_e2e"),
                  "rejected_range": pj.node.get("rejected_range"),
                  "tx_errors": pj.node.get("tx_errors"),
                  "lockstep_timeouts": pj.node.get("lockstep_timeouts", 0)},
        "autopilot": {"transport": aj.transport if aj.present else None, "rx_status": rx_a,
                      "invalid_sensor_frames": aj.node.get("invalid_sensor_frames"),
                      "repeated_ticks_answered": aj.repeated_ticks_answered,
                      "ticks_declined_for_lost_frames": aj.ticks_declined_for_lost_frames},
        "crc_faults": count(rx_p, "bad_crc") + count(rx_a, "bad_crc"),
        "counter_faults": (count(rx_p, "repeated_counter") + count(rx_a, "repeated_counter")
                           + count(rx_p, "counter_jump") + count(rx_a, "counter_jump")),
        "lost": count(rx_p, "counter_jump") + count(rx_a, "counter_jump"),
        "frames_sent": records.frames_sent(pj.transport) + records.frames_sent(aj.transport),
        "frames_received": (records.frames_received(pj.transport)
                            + records.frames_received(aj.transport)),
    }
    loop_s = pj.loop_wall_s or 0.0
    loop_s -= pj.first_answer_wait_s or 0.0  # the autopilot's start-up
    loop = {"mode": mode, "jitter_us": aj.jitter_us, "overruns": aj.overruns,
            "loop_wall_s": loop_s,
            "loop_real_time_factor": (n * dt / loop_s) if loop_s > 0 else None,
            "compute_us": aj.compute_us,
            "lockstep_wait_ms_p50": pj.lockstep_wait_ms_p50}
    extra = {"bus": bus, "loop": loop,
             "autopilot_final": {"mode": aj.mode_final,
                                 "failsafe_cause": aj.failsafe_cause,
                                 "events": aj.events[:50]},
             "plant_final": {"actuator_state": pj.actuator_state,
                             "events": pj.events[:50]},
             "fault_counts": {"plant": pj.faults, "autopilot": aj.faults}}
    return extra
