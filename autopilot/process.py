"""`autopilot`: the fixed-rate autopilot process on the vehicle bus.

It runs :class:`autopilot.Autopilot` (or a C build, ``--controllers``) on the latest valid
sensor frames and sends the fin and thruster commands and its status (AP_Status /
TORK_AP_STATUS at 10 Hz).

Lockstep (default): every tick marker from the plant is one control step at the tick's sim
time; the answer closes with the thruster command (CAN) or HIL_ACTUATOR_CONTROLS with the
lockstep flag (MAVLink). A repeated tick (the plant asking again) is answered from the cache
without stepping; a tick whose sim time goes backwards means the plant restarted: the
controllers are reset and a latched failsafe is cleared. When a sensor frame due with tick k
did not arrive (the alive counters and cycle times tell), the autopilot does not answer tick
k once, so that the plant publishes it again and a lost frame costs time, not determinism; a
kind still missing after that is flown stale (and, if it stays away, fails safe).

Real time: a fixed-rate loop (``--rate-hz``, default from the scenario, 100 Hz) paced by
absolute deadlines (t_n = t_0 + n dt: no drift), sensor frames taken as they come. The start
of every step is compared with its deadline (jitter, recorded) and a step that ends after the
next deadline is an overrun (counted; the next step starts at once, and the deadlines it ran
past are skipped rather than bunched up). ``--rate-hz`` (real time only) runs the controllers
at another rate than the plant's ticks.

Failsafe: when a sensor kind has not been received valid for ``--sensor-timeout-s`` (sim time
in lockstep, wall time in real time; each kind gets its own cycle time on top), the autopilot
enters FAILSAFE with cause SENSOR_TIMEOUT (nothing arrived) or SENSOR_INVALID (frames arrived
but failed E2E or range checks): thrust and roll moment zero, fins neutral, mode and cause in
its status frames. The failsafe latches until the plant restarts.

System calls per lockstep tick: one wait and one read for the tick's frames
(:meth:`CanTransport.recv_batch`), the answer in one write, and no clock read (the compute time
is timed on every tenth step; the idle timeout is the wait's own). The timeline is sent at the
end only (and before a plant restart overwrites the records).

It imports nothing of the plant: it sees only what the bus carries. Outputs in ``--out``:
``autopilot.npz`` (per tick: what it saw, what it commanded, references, timing),
``autopilot.json`` (statistics, events), ``autopilot.rrd`` (rerun).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from autopilot.config import ConfigError, load_autopilot_config, scenario_duration_s
from autopilot.core import FailsafeCause, Mode
from autopilot.factory import IMPLEMENTATIONS, make_autopilot
from autopilot.node import AutopilotNode
from autopilot.pilot import Action, Pilot
from hil.faults import FaultError, FaultInjector
from hil.realtime import (
    LOCKSTEP_PRIORITY,
    quick_gil_handoff,
    realtime_setup,
    set_fifo,
    set_ordinary,
)
from hil.recording import Timeline
from hil.stopping import Stop, ignore_stop_signals, install_stop_handlers
from hil.transports.can_link import CanTransport, TransportError, parse_can_options
from hil.transports.mavlink_udp import UdpTransport, udp_port
from protocol import kinds
from protocol.can import CanLink
from protocol.mavlink import AUTOPILOT_ID, MavlinkLink

EXIT_OK, EXIT_USAGE, EXIT_PLANT_GONE, EXIT_TRANSPORT = 0, 2, 4, 5
COMPUTE_TIMED_EVERY = 10  # lockstep: steps between compute-time samples (nan between)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="autopilot", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--scenario", required=True, help="scenario TOML ([autopilot], "
                    "[[references]], [scenario] duration_s)")
    ap.add_argument("--link", choices=("can", "mavlink"), default="can")
    ap.add_argument("--can-interface")
    ap.add_argument("--can-channel")
    ap.add_argument("--can-option", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--mavlink-port", type=udp_port)
    ap.add_argument("--mavlink-peer-port", type=udp_port)
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--spin-us", type=float, default=0.0,
                    help="poll this long for a frame before sleeping (lockstep speed)")
    ap.add_argument("--rt-priority", type=int, default=LOCKSTEP_PRIORITY,
                    help="lockstep: loop in SCHED_FIFO at this priority where allowed (0: the "
                         "ordinary class; never with --spin-us; see hil/realtime.py)")
    ap.add_argument("--controllers", choices=IMPLEMENTATIONS, default="py")
    ap.add_argument("--rate-hz", type=float, help="real time: run the controllers at this "
                    "rate instead of the scenario's (1..1000 Hz)")
    ap.add_argument("--sensor-timeout-s", type=float, default=0.25,
                    help="failsafe when a sensor kind is older than this (plus its period)")
    ap.add_argument("--idle-timeout-s", type=float, default=20.0,
                    help="give up when nothing arrives for this long")
    ap.add_argument("--fault", action="append", default=[], metavar="SPEC")
    ap.add_argument("--gcs-port", type=udp_port, help="send MAVLink telemetry for a ground station "
                    "(QGroundControl: 14550) to 127.0.0.1:PORT at 10 Hz")
    ap.add_argument("--out", required=True)
    ap.add_argument("--run-id", default="run")
    ap.add_argument("--crash-after-ticks", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--ready-file", help=argparse.SUPPRESS)  # written once on the bus
    ap.add_argument("--no-rerun", action="store_true")
    return ap


class AutopilotProcess:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        cfg, schedule = load_autopilot_config(args.scenario)
        self.duration_s = scenario_duration_s(args.scenario, schedule)
        #: the plant ticks at the scenario's rate; its last tick is n_plant - 1
        self.n_plant = int(round(self.duration_s * cfg.rate_hz))
        if args.rate_hz is not None:
            if args.mode == "lockstep":
                raise ConfigError("--rate-hz: in lockstep every plant tick is a control step "
                                  "(set autopilot.rate_hz in the scenario instead)")
            if not (math.isfinite(args.rate_hz) and 1.0 <= args.rate_hz <= 1000.0):
                raise ConfigError(f"--rate-hz must be in [1, 1000], got {args.rate_hz}")
            from dataclasses import replace

            cfg = replace(cfg, rate_hz=args.rate_hz)
        for name in ("sensor_timeout_s", "idle_timeout_s"):
            v = getattr(args, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ConfigError(f"--{name.replace('_', '-')} must be > 0, got {v}")
        if not (math.isfinite(args.spin_us) and args.spin_us >= 0.0):
            raise ConfigError(f"--spin-us must be >= 0, got {args.spin_us}")
        if not 0 <= args.rt_priority <= 99:
            raise ConfigError(f"--rt-priority must be in 0..99, got {args.rt_priority}")
        self.ap = make_autopilot(cfg, schedule, args.controllers)
        self.rate = cfg.rate_hz
        self.dt = 1.0 / self.rate
        self.n = int(round(self.duration_s / self.dt))
        self.out = Path(args.out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.faults = FaultInjector.from_specs(args.fault, "autopilot")
        self.link = CanLink() if args.link == "can" else MavlinkLink(AUTOPILOT_ID)
        self.node = AutopilotNode(self.link, self.rate)
        self.pilot = Pilot(self.ap, self.node, self.n, args.sensor_timeout_s)
        self.transport = self._open_transport()
        if isinstance(self.transport, CanTransport):
            self.transport.ignore_ids = {k.frame_id for k in kinds.KINDS
                                         if k.side == "autopilot"}
        self.timeline = Timeline(args.run_id, self.out / "autopilot.rrd", not args.no_rerun)
        n = self.n + 1
        self.rec_tick = np.full(n, -1, dtype=np.int64)
        self.rec_t = np.zeros(n)
        self.rec_state = np.zeros((n, 12))
        self.rec_cmd = np.zeros((n, 4))
        self.rec_ref = np.zeros((n, 3))
        self.rec_mode = np.zeros(n, dtype=np.int8)
        self.rec_sigma = np.zeros(n)
        self.rec_jitter = np.zeros(n)
        self.rec_compute = np.full(n, math.nan)
        self.rec_rx = np.zeros(n)  # frames received so far
        self.rec_invalid = np.zeros(n)  # sensor frames rejected so far
        self.count = 0
        self.gcs = GcsLink(args.gcs_port) if args.gcs_port else None

    def _open_transport(self):
        a = self.args
        if a.link == "can":
            opts = parse_can_options(a.can_option)
            return CanTransport(a.can_interface, a.can_channel, spin_s=a.spin_us * 1e-6,
                                **opts)
        if not a.mavlink_port or not a.mavlink_peer_port:
            raise ValueError("--link mavlink needs --mavlink-port and --mavlink-peer-port")
        return UdpTransport(a.mavlink_port, a.mavlink_peer_port, a.spin_us * 1e-6)

    # --- bus -----------------------------------------------------------------------------------
    def _send(self, pkts: list, k: int, t_s: float) -> None:
        if self.faults:
            pkts = self.faults.apply_packets(t_s, k, pkts, self.link.components)
        self.transport.send(pkts, t_s)

    def _events(self, pkts: list, now_s: float):
        """The node's tick events of received packets, in order (each handled before the
        packets after it are looked at); ``now_s``: the wall clock (real time; lockstep 0)."""
        receive = self.node.receive
        for p in pkts:
            ev = receive(p, now_s)
            if ev is not None:
                yield ev

    # --- one control step ----------------------------------------------------------------------
    def _step(self, k: int, t_s: float, lockstep: bool, jitter: float = 0.0) -> None:
        if self.args.crash_after_ticks is not None and self.count >= self.args.crash_after_ticks:
            import os

            os._exit(17)  # a test aid: die like a crashed process, without cleaning up
        timed = not lockstep or self.count % COMPUTE_TIMED_EVERY == 0
        c0 = time.perf_counter() if timed else 0.0
        pilot = self.pilot
        state, gamma = pilot.compute(t_s)
        if self.faults:
            gamma = tuple(self.faults.apply_values(t_s, list(gamma), sensors=False))
        pkts, status = pilot.answer(k, t_s, gamma, lockstep)
        if status and self.gcs is not None:
            self.gcs.send(k, t_s, state, gamma, int(self.ap.mode), int(self.ap.failsafe_cause))
        self._send(pkts, k, t_s)
        i = self.count
        if i < len(self.rec_tick):
            tm = self.ap.telemetry
            self.rec_tick[i], self.rec_t[i] = k, t_s
            self.rec_state[i] = state
            self.rec_cmd[i] = gamma
            self.rec_ref[i] = (tm.u_ref, tm.depth_ref, tm.psi_ref)
            self.rec_mode[i] = tm.depth_mode
            self.rec_sigma[i] = tm.sigma
            self.rec_jitter[i] = jitter
            if timed:
                self.rec_compute[i] = time.perf_counter() - c0
            self.rec_rx[i] = self.transport.received
            self.rec_invalid[i] = sum(self.node.invalid.values())
            self.count += 1

    def _restart(self, ev) -> None:
        """The plant started again: the old run's records go out before they are overwritten
        (the pilot forgets the rest, :meth:`autopilot.pilot.Pilot.restart`)."""
        self._flush_timeline()
        self.timeline.reset()
        self.count = 0
        if self.faults:
            self.faults.reset()

    # --- loops ---------------------------------------------------------------------------------
    def run_lockstep(self) -> int:
        """The clock is read only when a wait times out: frames since the previous timeout
        mean the plant was heard at most one wait ago."""
        idle = self.args.idle_timeout_s
        if not self.args.spin_us and set_fifo(self.args.rt_priority):
            self.rt_info = {"sched": "fifo"}
        clock = time.monotonic
        last_rx = clock()
        heard = False
        while True:
            cached = self.pilot.cached
            finished = cached is not None and cached.tick >= self.n - 1
            wait = 0.5 if finished else min(1.0, idle)
            pkts = self.transport.recv_batch(wait)
            if not pkts:
                now = clock()
                if heard:
                    last_rx, heard = now - wait, False
                if finished and now - last_rx >= 0.5:
                    return EXIT_OK
                if now - last_rx > idle:
                    self.pilot.events.append({"event": "plant gone", "idle_s": now - last_rx})
                    return EXIT_PLANT_GONE
                continue
            heard = True
            receive = self.node.receive
            for p in pkts:  # each tick handled before the packets after it are looked at
                ev = receive(p)
                if ev is not None and self._on_tick(ev):
                    return EXIT_OK

    def _on_tick(self, ev) -> bool:
        """One lockstep tick marker (:meth:`autopilot.pilot.Pilot.on_tick`); True at the
        plant's end marker."""
        if ev.restarted:
            self._restart(ev)
        act = self.pilot.on_tick(ev)
        if act is Action.STEP:
            self._step(ev.tick, ev.sim_time_s, True)
        elif act is Action.REPEAT:
            a = self.pilot.cached
            self._send(self.pilot.repeat(), a.tick, a.t_s)
        return act is Action.END

    def run_realtime(self) -> int:
        """Deadlines at t0 + n dt with t0 half a period after the plant's first tick (its
        frames then arrive mid-period, not at the deadline). Packets are taken while waiting;
        the last ``spin_s`` before a deadline is spent polling, which keeps the start of each
        step within microseconds of its deadline when the machine lets it."""
        a = self.args
        self.rt_info = realtime_setup()
        start_deadline = time.monotonic() + a.idle_timeout_s
        t_sim = None
        tick = 0
        while t_sim is None:  # the loop starts with the plant's first tick
            if time.monotonic() > start_deadline:
                return EXIT_PLANT_GONE
            pkts = self.transport.recv_batch(0.5)
            for ev in self._events(pkts, time.monotonic() if pkts else 0.0):
                t_sim, tick = ev.sim_time_s, ev.tick
        t0 = time.monotonic() + 0.5 * self.dt
        last_rx = t0
        n_step = 0
        spin_s = 0.0005
        while tick < self.n_plant - 1:  # until the plant's last tick (ticks are exact)
            deadline = t0 + n_step * self.dt
            while True:  # wait on the socket, then spin to the deadline
                rem = deadline - time.monotonic()
                if rem <= 0.0:
                    break
                if rem <= spin_s:
                    continue  # spin: no packet handling this close to the deadline
                pkts = self.transport.recv_batch(rem - spin_s)
                if pkts:
                    last_rx = time.monotonic()
                    for ev in self._events(pkts, last_rx):
                        if ev.restarted:
                            self._restart(ev)
                            self.pilot.restart(ev.tick, ev.sim_time_s)
                        t_sim, tick = ev.sim_time_s, ev.tick
            now = time.monotonic()
            if now - last_rx > a.idle_timeout_s:
                return EXIT_PLANT_GONE
            self.pilot.check_sensors(tick, t_sim, now)
            self._step(tick, t_sim, False, jitter=now - deadline)
            end = time.monotonic()
            n_step += 1
            if end > t0 + n_step * self.dt:  # ran into the next period: skip what it passed
                n_next = int((end - t0) / self.dt)
                self.pilot.overruns += n_next - n_step + 1
                n_step = n_next
        return EXIT_OK

    # --- outputs -------------------------------------------------------------------------------
    def _flush_timeline(self) -> None:
        tl = self.timeline
        if not tl.enabled:
            return
        n = self.count
        ticks, t = self.rec_tick[:n], self.rec_t[:n]
        tl.scalars("/autopilot/ref/u", ticks, t, self.rec_ref[:n, 0])
        tl.scalars("/autopilot/ref/depth", ticks, t, self.rec_ref[:n, 1])
        tl.scalars("/autopilot/ref/psi_deg", ticks, t, np.degrees(self.rec_ref[:n, 2]))
        for i, name in enumerate(("x_prop", "k_prop", "delta_s_deg", "delta_r_deg")):
            v = self.rec_cmd[:n, i]
            tl.scalars(f"/autopilot/cmd/{name}", ticks, t, np.degrees(v) if i >= 2 else v)
        tl.scalars("/autopilot/depth_mode", ticks, t, self.rec_mode[:n].astype(float))
        tl.scalars("/autopilot/sigma", ticks, t, self.rec_sigma[:n])
        timed = np.isfinite(self.rec_compute[:n])
        tl.scalars("/autopilot/loop/compute_us", ticks[timed], t[timed],
                   self.rec_compute[:n][timed] * 1e6)
        if self.args.mode == "realtime":
            tl.scalars("/autopilot/loop/jitter_us", ticks, t, self.rec_jitter[:n] * 1e6)
        tl.scalars("/autopilot/bus/frames_received", ticks, t, self.rec_rx[:n])
        tl.scalars("/autopilot/bus/sensor_frames_rejected", ticks, t, self.rec_invalid[:n])

    def finish(self, rc: int, error: str | None) -> None:
        self.transport.close()  # first: the hub writes its capture while we write ours
        n = self.count
        self._flush_timeline()
        for ev in self.pilot.events:
            self.timeline.event("/autopilot/events", int(ev.get("tick", 0)),
                                float(ev.get("t_s", 0.0)), json.dumps(ev), "WARN")
        self.timeline.close()
        np.savez(self.out / "autopilot.npz", tick=self.rec_tick[:n],
                            t=self.rec_t[:n], state=self.rec_state[:n], cmd=self.rec_cmd[:n],
                            ref=self.rec_ref[:n], depth_mode=self.rec_mode[:n],
                            sigma=self.rec_sigma[:n], jitter_s=self.rec_jitter[:n],
                            compute_s=self.rec_compute[:n], dt=self.dt)
        jit = np.abs(self.rec_jitter[:n]) * 1e6 if self.args.mode == "realtime" else None
        info = {
            "ticks": n, "exit_code": rc, "error": error, "mode": self.args.mode,
            "controllers": self.args.controllers, "link": self.args.link,
            "repeated_ticks_answered": self.pilot.repeats, "restarts": self.pilot.restarts,
            "ticks_declined_for_lost_frames": self.pilot.declined,
            "overruns": self.pilot.overruns,
            "jitter_us": ({"p50": float(np.percentile(jit, 50)), "p99": float(
                np.percentile(jit, 99)), "max": float(np.max(jit))} if jit is not None and n
                else None),
            "compute_us": _stats_us(self.rec_compute[:n]),
            "realtime_setup": getattr(self, "rt_info", None),
            "mode_final": Mode(self.ap.mode).name,
            "failsafe_cause": FailsafeCause(self.ap.failsafe_cause).name,
            "nan_count": int(self.ap.nan_count),
            "transport": self.transport.stats(), "node": self.node.stats(),
            "faults": dict(self.faults.counts), "events": self.pilot.events[:1000],
        }
        (self.out / "autopilot.json").write_text(json.dumps(info, indent=2) + "\n")


def _stats_us(seconds: np.ndarray) -> dict | None:
    """p50, p99 and max in microseconds of the timed (finite) entries, or None."""
    v = seconds[np.isfinite(seconds)]
    if not len(v):
        return None
    return {"p50": float(np.percentile(v, 50) * 1e6), "p99": float(np.percentile(v, 99) * 1e6),
            "max": float(np.max(v) * 1e6)}


class GcsLink:
    """MAVLink to a ground station on 127.0.0.1: HEARTBEAT at 1 Hz (MAV_TYPE_SUBMARINE),
    ATTITUDE, LOCAL_POSITION_NED, SCALED_PRESSURE and SERVO_OUTPUT_RAW at 10 Hz, STATUSTEXT when
    the mode changes (protocol/README.md, the GCS mapping)."""

    def __init__(self, port: int) -> None:
        from hil.transports.mavlink_udp import free_udp_ports
        from protocol import mavlink_codec as mc

        self.mc = mc
        self.enc = mc.MavlinkEncoder(*AUTOPILOT_ID)
        (local,) = free_udp_ports(1)
        self.udp = UdpTransport(local, port)
        self.n = 0
        self.last_mode: tuple[int, int] | None = None
        self.errors = 0

    def send(self, k: int, t_s: float, st: list[float], gamma: tuple, mode: int,
             cause: int) -> None:
        mc = self.mc
        from protocol import can_codec as cc
        from protocol.mixer import mix

        out = b""
        try:
            if self.n % 10 == 0:
                out += self.enc.heartbeat(cc.ApMode(mode))
            if (mode, cause) != self.last_mode:
                self.last_mode = (mode, cause)
                text = f"mode {cc.ApMode(mode).name} {cc.FailsafeCause(cause).name}"[:50]
                out += self.enc.statustext(text, mc.mavlink.MAV_SEVERITY_WARNING
                                           if mode == 2 else mc.mavlink.MAV_SEVERITY_INFO)
            if all(map(math.isfinite, st)):
                x, y, z, phi, theta, psi, u, v, w, p, q, r = st
                s = mc.PlantSample(cc.Tick(k, t_s), cc.Attitude(phi, theta, psi),
                                   cc.Rates(p, q, r), cc.BodyVelocity(u, v, w), cc.Depth(z),
                                   cc.Position(x, y))
                out += self.enc.gcs_telemetry(s, mix(gamma[3], gamma[2]), gamma[0])
        except mc.ProtocolError:
            self.errors += 1
        self.n += 1
        self.udp.send([MavlinkLink.packet(out)])


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.mode == "lockstep" and (args.rt_priority == 0 or args.spin_us):
        set_ordinary()  # started in SCHED_FIFO by the orchestrator: not for this run
    quick_gil_handoff()  # rerun loads in a thread beside the loop's first ticks
    install_stop_handlers()
    try:
        proc = AutopilotProcess(args)
    except (ConfigError, ValueError, FaultError) as exc:
        print(f"autopilot: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (TransportError, OSError) as exc:
        print(f"autopilot: {exc}", file=sys.stderr)
        return EXIT_TRANSPORT
    if args.mode == "realtime":
        proc.timeline.wait_loaded()  # no loading thread beside the real-time loop
    if args.ready_file:  # on the bus: the plant (--start-after) publishes its first tick
        with contextlib.suppress(OSError):
            Path(args.ready_file).write_text("ready\n")
    rc, error = EXIT_OK, None
    try:
        rc = proc.run_lockstep() if args.mode == "lockstep" else proc.run_realtime()
    except Stop as exc:
        rc, error = 130, f"stopped by {exc}"
    except (TransportError, OSError) as exc:
        rc, error = EXIT_TRANSPORT, f"{type(exc).__name__}: {exc}"
    finally:
        ignore_stop_signals()
        set_ordinary()  # the records (and rerun's threads) in the ordinary class
        proc.finish(rc, error)
    if error or rc:
        print(f"autopilot: exit {rc} {error or ''}", file=sys.stderr)
    return rc


if __name__ == "__main__":
    sys.exit(main())
