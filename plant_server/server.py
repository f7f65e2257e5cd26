"""`plant-server`: the simulated vehicle as a process on the vehicle bus.

It integrates the hull and its actuators (:class:`plant_server.plant.Plant`), acts as the fin,
thruster and navigation nodes on the TORK CAN bus or as the simulator end of the MAVLink HIL
link (:mod:`plant_server.bus_nodes`), and obeys the actuator commands it receives.

Lockstep (default): the plant is the time master. For tick k it publishes the sensor frames
and the tick marker, waits for the autopilot's answer to tick k, and only then integrates
[t_k, t_k+1]. An answer that does not come within ``--lockstep-timeout-s`` is asked for again
by publishing tick k once more (the autopilot answers a repeated tick from its cache); after
``--lockstep-retries`` the run stops with an error.

Real time: the plant runs on its own clock (``--speed`` times wall time), publishes on the DBC
cycle times and applies the latest valid commands; an actuator whose commands stop for
``--command-timeout-s`` goes to neutral and reports TIMEOUT_NEUTRAL.

System calls per lockstep tick: the tick's frames in one write, the answer in one wait and one
read (:meth:`CanTransport.recv_batch`), and no clock read (the retransmit timer is the wait's
timeout; the answer's wait is timed on every tenth tick, progress every 32nd). The timeline is
sent at the end only.

Outputs in ``--out``: ``plant.npz`` (true state per tick, delivered and received commands),
``plant.json`` (bus and node statistics), ``plant.rrd`` (rerun), ``bus.log`` (candump) or
``link.tlog`` (MAVLink). Progress lines ``progress SIM_S`` go to stdout.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from hil.faults import FaultError, FaultInjector
from hil.realtime import (
    LOCKSTEP_PRIORITY,
    quick_gil_handoff,
    realtime_setup,
    set_fifo,
    set_ordinary,
)
from hil.recording import CandumpWriter, Timeline, TlogWriter
from hil.stopping import Stop, ignore_stop_signals, install_stop_handlers
from hil.transports.can_link import CanTransport, TransportError, parse_can_options
from hil.transports.mavlink_udp import UdpTransport, udp_port
from plant_server.lockstep import PlantLockstep
from plant_server.node import PlantNode
from plant_server.params import ParamsError, default_params, load_params
from plant_server.plant import Plant, PlantOptions, SensorNoise
from plant_server.scenario import load_plant_scenario
from protocol import kinds
from protocol.can import CanLink
from protocol.errors import ProtocolError
from protocol.geometry import euler_to_quaternion
from protocol.mavlink import PLANT_ID, MavlinkLink

EXIT_OK, EXIT_USAGE, EXIT_LOCKSTEP_LOST, EXIT_TRANSPORT, EXIT_SIM_ERROR = 0, 2, 4, 5, 6


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="plant-server", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--scenario", required=True, help="scenario TOML (initial state, duration, "
                    "plant options, control rate)")
    ap.add_argument("--link", choices=("can", "mavlink"), default="can")
    ap.add_argument("--can-interface", help="python-can interface (default: python-can config)")
    ap.add_argument("--can-channel", help="python-can channel")
    ap.add_argument("--can-option", action="append", default=[], metavar="KEY=VALUE",
                    help="extra python-can bus argument (repeatable)")
    ap.add_argument("--mavlink-port", type=udp_port, help="local UDP port on 127.0.0.1")
    ap.add_argument("--mavlink-peer-port", type=udp_port, help="the autopilot's UDP port")
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--spin-us", type=float, default=0.0,
                    help="poll this long for a frame before sleeping (lockstep speed)")
    ap.add_argument("--rt-priority", type=int, default=LOCKSTEP_PRIORITY,
                    help="lockstep: loop in SCHED_FIFO at this priority where allowed (0: the "
                         "ordinary class; never with --spin-us; see hil/realtime.py)")
    ap.add_argument("--speed", type=float, default=1.0, help="real time: sim s per wall s")
    ap.add_argument("--lockstep-timeout-s", type=float, default=0.5)
    ap.add_argument("--lockstep-retries", type=int, default=20)
    ap.add_argument("--command-timeout-s", type=float, default=0.25,
                    help="actuators to neutral when commands stop for this long")
    ap.add_argument("--start-timeout-s", type=float, default=20.0,
                    help="how long to wait for the autopilot's first answer")
    ap.add_argument("--params", help="vehicle parameter file (default: the tables)")
    ap.add_argument("--fault", action="append", default=[], metavar="SPEC")
    ap.add_argument("--out", required=True, help="run folder")
    ap.add_argument("--run-id", default="run", help="rerun recording id shared by the run")
    ap.add_argument("--no-rerun", action="store_true")
    ap.add_argument("--no-capture", action="store_true")
    ap.add_argument("--start-after", help=argparse.SUPPRESS)  # a file the autopilot writes
    return ap


class PlantServer:
    def __init__(self, args: argparse.Namespace) -> None:
        for name in ("speed", "lockstep_timeout_s", "command_timeout_s", "start_timeout_s"):
            v = getattr(args, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"--{name.replace('_', '-')} must be > 0, got {v}")
        if args.lockstep_retries < 0 or args.spin_us < 0:
            raise ValueError("--lockstep-retries and --spin-us must be >= 0")
        if not 0 <= args.rt_priority <= 99:
            raise ValueError(f"--rt-priority must be in 0..99, got {args.rt_priority}")
        self.scenario = sc = load_plant_scenario(args.scenario)  # a ValueError
        self.args = args
        self.params = load_params(args.params) if args.params else default_params()
        self.rate = sc.rate_hz
        self.dt = sc.dt_s
        self.n = sc.n_ticks
        self.plant = Plant(sc.initial_state, self.params, sc.plant)
        self.out = Path(args.out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.faults = FaultInjector.from_specs(args.fault, "plant")
        if args.link == "can":
            self.link = CanLink()
            opts = parse_can_options(args.can_option)
            self.transport = CanTransport(args.can_interface, args.can_channel,
                                          spin_s=args.spin_us * 1e-6, **opts)
            self.transport.ignore_ids = {k.frame_id for k in kinds.KINDS if k.side == "plant"}
            self.capture = None if args.no_capture else CandumpWriter(self.out / "bus.log")
        else:
            if not args.mavlink_port or not args.mavlink_peer_port:
                raise ValueError("--link mavlink needs --mavlink-port and --mavlink-peer-port")
            self.link = MavlinkLink(PLANT_ID)
            self.transport = UdpTransport(args.mavlink_port, args.mavlink_peer_port,
                                          args.spin_us * 1e-6)
            self.capture = None if args.no_capture else TlogWriter(self.out / "link.tlog")
        self.node = PlantNode(self.link, self.params, self.rate, args.command_timeout_s)
        self.lockstep = PlantLockstep(self.n, self.dt, args.lockstep_timeout_s,
                                      args.lockstep_retries, args.start_timeout_s)
        self.timeline = Timeline(args.run_id, self.out / "plant.rrd", not args.no_rerun)
        # per-tick records
        n = self.n
        self.state = np.zeros((n + 1, 12))
        self.gamma = np.zeros((n, 4))
        self.cmd_rx = np.zeros((n, 6))
        self.wait_s = np.full(n, math.nan)  # timed on every WAIT_TIMED_EVERY-th tick
        self.rx_total = np.zeros(n)  # frames received so far, per tick
        self.rejected_total = np.zeros(n)  # commands rejected (E2E or range) so far
        self.k_done = 0
        self._row = None  # tick k's rows not yet written (lockstep)
        self._sensed_k: list[float] = []  # what tick k published (a retransmission's values)
        self.error: str | None = None
        self.sched = "other"  # the loop's scheduling class
        self.events: list[dict] = []

    # --- the bus: faults and capture ---------------------------------------------------------
    def _send(self, pkts: list, k: int, t_s: float) -> None:
        if self.faults:
            pkts = self.faults.apply_packets(t_s, k, pkts, self.link.components)
        self.transport.send(pkts, t_s)
        if self.capture is not None:
            self.capture.packets(t_s, pkts)

    def _take(self, pkts: list, t_s: float, now_s: float) -> None:
        """Hand received packets to the node (``now_s``: the wall clock for the real-time
        command timeout; lockstep passes 0)."""
        receive = self.node.receive
        for p in pkts:
            receive(p, now_s)
        if self.capture is not None:
            self.capture.packets(t_s, pkts)

    def _sensed(self, t_s: float) -> list[float]:
        s = self.plant.sensors()
        if self.faults:
            s = self.faults.apply_values(t_s, s, sensors=True)
        return s

    # --- lockstep: plant_server.lockstep.PlantIO ------------------------------------------------
    clock = staticmethod(time.monotonic)

    def publish(self, k: int) -> None:
        t_k = k * self.dt
        self._sensed_k = sensed = self._sensed(t_k)
        self._send(self.node.publish(k, t_k, sensed, self.plant.actuators), k, t_k)
        self._record()  # tick k-1's rows, while the autopilot works on tick k

    def republish(self, k: int) -> None:
        if k > 0:
            self.events.append({"tick": k, "event": "lockstep retransmit"})
        t_k = k * self.dt
        self._send(self.node.publish(k, t_k, self._sensed_k, self.plant.actuators), k, t_k)

    def receive(self, timeout_s: float) -> bool:
        pkts = self.transport.recv_batch(timeout_s)
        if not pkts:
            return False
        self._take(pkts, self._row_t, 0.0)
        return True

    def ready(self, k: int) -> bool:
        return self.node.command_ready(k)

    def advance(self, k: int, wait_s: float) -> None:
        self.wait_s[k] = wait_s
        self._apply_and_advance(k, self.node.command_now(), record=False)

    def timed_out(self, k: int) -> None:
        self.node.lockstep_timeouts += 1

    def progress(self, t_s: float) -> None:
        print(f"progress {t_s:.3f}", flush=True)

    @property
    def _row_t(self) -> float:
        return self.node.tick * self.dt

    # --- the loops -----------------------------------------------------------------------------
    def run_lockstep(self) -> int:
        if not self.args.spin_us and set_fifo(self.args.rt_priority):
            self.sched = "fifo"
        self.state[0] = self.plant.state
        if not self.lockstep.run(self):
            self.error = self.lockstep.error
            return EXIT_LOCKSTEP_LOST
        return EXIT_OK

    def run_realtime(self) -> int:
        """Timeline columns are sent at the end only: nothing in the loop may stall it. Waits
        until the next tick is due (one ``ppoll`` per batch of frames, one read each; a wait
        that ran out needs no read after it); the clock is read once per batch."""
        a = self.args
        self.timeline.wait_loaded()  # no loading thread beside the real-time loop
        if realtime_setup()["sched"] == "fifo":
            self.sched = "fifo"
        clock = time.monotonic
        self.state[0] = self.plant.state
        period = self.dt / a.speed
        t0 = clock()
        last_progress = t0
        tr = self.transport
        now = t0
        for k in range(self.n):
            t_k = k * self.dt
            deadline = t0 + k * period
            timed_out = False
            while (remaining := deadline - now) > 0.0:
                pkts = tr.recv_batch(remaining)
                now = clock()
                timed_out = not pkts
                if pkts:
                    self._take(pkts, t_k, now)
            if not timed_out:  # late, or frames came at the end: what came since
                pkts = tr.recv_batch(0.0)
                if pkts:
                    now = clock()
                    self._take(pkts, t_k, now)
            cmd = self.node.command_at(now)
            sensed = self._sensed(t_k)
            self._send(self.node.publish(k, t_k, sensed, self.plant.actuators), k, t_k)
            self._apply_and_advance(k, cmd)
            now = clock()
            if now - last_progress > 0.5:
                print(f"progress {t_k + self.dt:.3f}", flush=True)
                last_progress = now
        return EXIT_OK

    def _apply_and_advance(self, k: int, cmd, record: bool = True) -> None:
        """Command, integrate [t_k, t_k+1]; the rows of tick k are written now or, with
        ``record=False`` (lockstep), by :meth:`_record` once tick k+1 is out (the plant
        waits for the answer then; nothing in between changes what the rows hold)."""
        plant = self.plant
        plant.command(cmd)
        self._row = (k, plant.actuators, plant.t_s, cmd)  # gamma from them, in _record
        plant.advance(self.dt)
        self.k_done = k + 1
        if not all(map(math.isfinite, self.plant.state)):
            self._record()
            raise ArithmeticError(f"non-finite plant state after tick {k}")
        if record:
            self._record()

    def _record(self) -> None:
        """The rows of the last tick advanced (see :meth:`_apply_and_advance`)."""
        if self._row is None:
            return
        k, actuators, t_s, cmd = self._row
        self._row = None
        self.gamma[k] = self.plant.gamma_of(actuators, t_s)
        self.cmd_rx[k] = (cmd.upper_rudder_rad, cmd.lower_rudder_rad, cmd.port_stern_rad,
                          cmd.stbd_stern_rad, cmd.x_prop_n, cmd.k_prop_nm)
        self.state[k + 1] = self.plant.state
        self.rx_total[k] = self.transport.received
        c = self.node.cmd
        self.rejected_total[k] = sum(c.rejected_e2e.values()) + sum(c.rejected_range.values())

    # --- outputs -------------------------------------------------------------------------------
    def _flush_timeline(self) -> None:
        tl = self.timeline
        if not tl.enabled:
            return
        n = self.k_done
        ticks = np.arange(n + 1)
        t = ticks * self.dt
        names = ("x", "y", "z", "phi_deg", "theta_deg", "psi_deg", "u", "v", "w", "p_deg_s",
                 "q_deg_s", "r_deg_s")
        for i, name in enumerate(names):
            v = self.state[: n + 1, i]
            if name.endswith("_deg") or name.endswith("_deg_s"):
                v = np.degrees(np.unwrap(v) if name == "psi_deg" else v)
            tl.scalars(f"/plant/state/{name}", ticks, t, v)
        tk, tt = ticks[:n], t[:n]
        for i, name in enumerate(("x_prop", "k_prop", "delta_s_deg", "delta_r_deg")):
            v = self.gamma[:n, i]
            tl.scalars(f"/plant/actuators/{name}", tk, tt, np.degrees(v) if i >= 2 else v)
        timed = np.isfinite(self.wait_s[:n])
        tl.scalars("/plant/bus/lockstep_wait_ms", tk[timed], tt[timed],
                   self.wait_s[:n][timed] * 1e3)
        tl.scalars("/plant/bus/frames_received", tk, tt, self.rx_total[:n])
        tl.scalars("/plant/bus/commands_rejected", tk, tt, self.rejected_total[:n])
        tl.points("/world/vehicle", ticks, t, self.state[: n + 1, :3])

    def finish(self, rc: int) -> None:
        self._record()  # a run stopped between a tick's advance and its rows
        self.transport.close()  # first: the hub writes its capture while we write ours
        n = self.k_done
        self._flush_timeline()
        if self.timeline.enabled:
            self.timeline.static_path("/world/path", self.state[: n + 1, :3])
            s = self.state[n]
            q = euler_to_quaternion(s[3], s[4], s[5])  # (w, x, y, z)
            self.timeline.pose("/world/vehicle_pose", n, n * self.dt, s[:3],
                               (q[1], q[2], q[3], q[0]))
            for ev in self.events:
                self.timeline.event("/plant/events", ev["tick"], ev["tick"] * self.dt,
                                    ev["event"], "WARN")
            self.timeline.blueprint()
        self.timeline.close()
        np.savez(self.out / "plant.npz", state=self.state[: n + 1],
                            gamma=self.gamma[:n], cmd_rx=self.cmd_rx[:n],
                            lockstep_wait_s=self.wait_s[:n], dt=self.dt)
        info = {
            "ticks": n, "ticks_planned": self.n, "exit_code": rc, "error": self.error,
            "mode": self.args.mode, "link": self.args.link, "sched": self.sched,
            "transport": self.transport.stats(), "node": self.node.stats(),
            "faults": dict(self.faults.counts), "events": self.events[:1000],
            "lockstep_wait_ms_p50": (float(np.nanmedian(self.wait_s[:n]) * 1e3)
                                     if n and self.args.mode == "lockstep" else None),
            "loop_wall_s": getattr(self, "t_loop1", 0.0) - getattr(self, "t_loop0", 0.0),
            "epoch_loop_start": getattr(self, "epoch_loop0", None),
            "epoch_finish_start": time.time() - (time.monotonic() - getattr(self, "t_loop1",
                                                                           time.monotonic())),
            "first_answer_wait_s": (float(self.wait_s[0]) if n and math.isfinite(self.wait_s[0])
                                    else None),
            "actuator_state": {"fin": int(self.node.cmd.fin_state),
                               "thr": int(self.node.cmd.thr_state)},
        }
        if self.capture is not None:
            self.capture.close()
        info["epoch_done"] = time.time()
        (self.out / "plant.json").write_text(json.dumps(info, indent=2) + "\n")


def _wait_for(path: Path, timeout_s: float) -> None:
    """Until ``path`` exists or ``timeout_s`` passed (then the run starts anyway, and tick 0
    is published again until the autopilot answers). Both processes start at once; the
    plant's first tick then finds the autopilot listening (nothing lost before it, no wait
    for a retransmission) and a real-time plant flies no uncommanded ticks."""
    deadline = time.monotonic() + timeout_s
    while not path.exists() and time.monotonic() < deadline:
        time.sleep(0.005)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.mode == "lockstep" and (args.rt_priority == 0 or args.spin_us):
        set_ordinary()  # started in SCHED_FIFO by the orchestrator: not for this run
    quick_gil_handoff()  # rerun loads in a thread beside the loop's first ticks
    install_stop_handlers()
    try:
        server = PlantServer(args)
    except (ValueError, ParamsError, FaultError, TransportError, OSError) as exc:
        print(f"plant-server: {exc}", file=sys.stderr)
        return EXIT_TRANSPORT if isinstance(exc, TransportError | OSError) else EXIT_USAGE
    rc = EXIT_OK
    if args.start_after:  # the orchestrator's: start once the autopilot is on the bus
        _wait_for(Path(args.start_after), args.start_timeout_s)
    server.t_loop0 = time.monotonic()
    server.epoch_loop0 = time.time()
    try:
        rc = server.run_lockstep() if args.mode == "lockstep" else server.run_realtime()
    except Stop as exc:
        server.error = f"stopped by {exc}"
        rc = 130
    except ArithmeticError as exc:
        server.error = f"{type(exc).__name__}: {exc}"
        rc = EXIT_SIM_ERROR
    except (TransportError, OSError, ProtocolError) as exc:
        server.error = f"{type(exc).__name__}: {exc}"
        rc = EXIT_TRANSPORT
    finally:
        ignore_stop_signals()
        server.t_loop1 = time.monotonic()
        set_ordinary()  # the records (and rerun's threads) in the ordinary class
        server.finish(rc)
    if server.error:
        print(f"plant-server: {server.error}", file=sys.stderr)
    print(f"done {server.k_done * server.dt:.3f}", flush=True)
    return rc


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["PlantOptions", "PlantServer", "SensorNoise", "main"]
