"""`plant-server`: the simulated vehicle as a process on the vehicle bus.

It integrates the hull and its actuators (:class:`plant_server.plant.Plant`), acts as the fin,
thruster and navigation nodes on the TORK CAN bus or as the simulator end of the MAVLink HIL
link (:class:`plant_server.node.PlantNode`), and obeys the actuator commands it receives.

Lockstep (default): the plant is the time master (protocol/README.md, "Lockstep protocol"). An
answer that does not come within ``--lockstep-retry-s`` is asked for again by publishing the
tick once more, then after twice as long each time up to ``--lockstep-timeout-s``; after
``--lockstep-retries`` the actuator nodes go neutral and the run stops with
EXIT_LOCKSTEP_LOST.

Real time: the plant runs on its own clock (``--speed`` times wall time), publishes on the DBC
cycle times and applies the latest valid commands; an actuator whose commands stop for
``--command-timeout-s`` goes to neutral and reports TIMEOUT_NEUTRAL (an event, and the line
``neutral SIM_S`` on stdout, ``commands SIM_S`` when they come again: the supervisor waits
for the plant to be neutral before it stops it after the autopilot failed).

Outputs in ``--out``: ``plant.npz`` (true state per tick, delivered and received commands;
written in chunks as the run goes, :mod:`hil.recordstream`),
``plant.json`` (bus and node statistics), ``plant.rrd`` (rerun), ``bus.log`` (candump) or
``link.tlog`` (MAVLink). Progress lines ``progress SIM_S`` go to stdout. Exit codes:
:mod:`hil.processes.exitcodes`.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import time
from pathlib import Path

from hil import records
from hil.faults import FaultError, FaultInjector, FaultyTransport
from hil.files import load_params, load_plant_scenario
from hil.processes.common import (
    add_link_args,
    add_loop_args,
    check_loop_args,
    exit_now,
    open_link,
    say,
    start_process,
    wait_for,
)
from hil.processes.exitcodes import (
    EXIT_LOCKSTEP_LOST,
    EXIT_OK,
    EXIT_SIM_ERROR,
    EXIT_STOPPED,
    EXIT_TRANSPORT,
    EXIT_USAGE,
)
from hil.realtime import realtime_setup, set_fifo, set_ordinary
from hil.recording import CandumpWriter, Timeline, TlogWriter
from hil.recordstream import PlantRecorder, capture_name, chunk_rows
from hil.stopping import Stop, ignore_stop_signals
from hil.transports.base import TappedTransport, TransportError
from plant_server.lockstep import RETRY_S, PlantLockstep
from plant_server.params import ParamsError, default_params
from plant_server.server import PlantCore
from protocol.errors import ProtocolError
from protocol.geometry import euler_to_quaternion
from protocol.messages import ActuatorState

log = logging.getLogger("plant-server")

__all__ = ["PlantServer", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="plant-server", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--scenario", required=True, help="scenario TOML (initial state, duration, "
                    "plant options, control rate)")
    add_link_args(ap, "autopilot")
    add_loop_args(ap)
    ap.add_argument("--speed", type=float, default=1.0, help="real time: sim s per wall s")
    ap.add_argument("--lockstep-timeout-s", type=float, default=0.5)
    ap.add_argument("--lockstep-retries", type=int, default=20)
    ap.add_argument("--lockstep-retry-s", type=float, default=RETRY_S,
                    help="the first re-ask of an unanswered tick after this long (doubling; at "
                    "once when the closing command came alone)")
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
    """The ``plant-server`` process: a :class:`plant_server.server.PlantCore` (plant, node,
    records) on the transport ``args`` choose, with faults, capture, timeline and the lockstep
    or real-time loop. Bad arguments raise ValueError (or ParamsError, FaultError) before
    anything runs; :meth:`finish` writes the records whatever ended the run."""

    def __init__(self, args: argparse.Namespace) -> None:
        for name in ("speed", "lockstep_timeout_s", "command_timeout_s", "start_timeout_s",
                     "lockstep_retry_s"):
            v = getattr(args, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"--{name.replace('_', '-')} must be > 0, got {v}")
        if args.lockstep_retries < 0:
            raise ValueError("--lockstep-retries must be >= 0")
        check_loop_args(args)
        sc = load_plant_scenario(args.scenario)  # a ValueError
        self.args = args
        params = load_params(args.params) if args.params else default_params()
        self.faults = FaultInjector.from_specs(args.fault, "plant")
        self.out = Path(args.out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.link, transport = open_link(args, "plant")
        lockstep = PlantLockstep(sc.n_ticks, sc.dt_s, args.lockstep_timeout_s,
                                 args.lockstep_retries, args.start_timeout_s,
                                 retry_s=args.lockstep_retry_s)
        self.core = core = PlantCore(sc, params, self.link, args.command_timeout_s, lockstep,
                                     chunk_rows=chunk_rows(args.mode))
        self.plant, self.node = core.plant, core.node
        self.capture = self.tap = None
        if not args.no_capture:  # what the bus carries: after the faults
            self.capture = (CandumpWriter(self.out / capture_name("bus.log"))
                            if args.link == "can"
                            else TlogWriter(self.out / capture_name("link.tlog")))
            transport = self.tap = TappedTransport(transport, self.capture)
        if self.faults:
            transport = FaultyTransport(transport, self.faults, self.link.components)
        self.transport = transport
        core.received = lambda: transport.received
        self.timeline = Timeline(args.run_id, self.out / "plant.rrd", not args.no_rerun)
        self.recorder = PlantRecorder(self.out, core, self.timeline)  # npz, rrd in chunks
        self._sensed_k: list[float] = []  # what tick k published (a retransmission's values)
        self.error: str | None = None
        self.sched = "other"  # the loop's scheduling class
        self.events: list[dict] = []
        self.t_loop0 = self.t_loop1 = time.monotonic()
        self.epoch_loop0: float | None = None
        # rerun loaded before the loop in lockstep too (real time: run_realtime): its loading
        # thread beside the loop's first ticks made each wait for the GIL, loop 0.82x -> 0.95x
        # of 48a06b2's over MAVLink (60 s runs); meanwhile the autopilot starts (--start-after)
        self.timeline.wait_loaded()

    n = property(lambda self: self.core.n, doc="the mission's tick count")
    rate = property(lambda self: self.core.rate, doc="the tick rate, Hz")
    dt = property(lambda self: self.core.dt, doc="the tick, s")
    k_done = property(lambda self: self.core.k_done, doc="ticks integrated so far")

    # --- the bus (faults and capture are the transport's decorators) -------------------------
    def _send(self, pkts: list, k: int, t_s: float) -> None:
        self.transport.send(pkts, t_s, k)

    def _take(self, pkts: list, now_s: float) -> None:
        """Hand received packets to the node (``now_s``: the wall clock for the real-time
        command timeout; lockstep passes 0)."""
        receive = self.node.receive
        for p in pkts:
            receive(p, now_s)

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
        self._send(self.core.packets(k, sensed), k, t_k)
        self.core.record()  # tick k-1's rows, while the autopilot works on tick k

    def republish(self, k: int) -> None:
        if k > 0:
            self.events.append({"tick": k, "event": "lockstep retransmit"})
        self._send(self.core.packets(k, self._sensed_k), k, k * self.dt)

    def receive(self, timeout_s: float) -> bool:
        pkts = self.transport.recv_batch(timeout_s)
        if not pkts:
            return False
        self._take(pkts, 0.0)
        return True

    def ready(self, k: int) -> bool:
        return self.node.command_ready(k)

    def closed(self, k: int) -> bool:
        return self.node.command_closed(k)

    def advance(self, k: int, wait_s: float) -> None:
        self.node.lockstep_answered()
        self.core.set_wait(k, wait_s)
        self.core.apply_and_advance(k, self.node.command_now(), record=False)

    def timed_out(self, k: int) -> None:
        self.node.lockstep_timed_out()

    def progress(self, t_s: float) -> None:
        say(f"progress {t_s:.3f}")
        self.stream_live()

    def stream_live(self) -> None:
        """``hil run --view``: the state rows since the last progress line to the viewer."""
        if self.timeline.live_url:
            self.core.record()  # the last tick's rows, written now rather than at the next
            self.recorder.live()

    # --- the loops -----------------------------------------------------------------------------
    def run_lockstep(self) -> int:
        if not self.args.spin_us and set_fifo(self.args.rt_priority):
            self.sched = "fifo"
        lockstep = self.core.lockstep
        if not lockstep.run(self):
            self.error = lockstep.error
            self.node.go_neutral()  # the FIN and THR nodes' safe state, in plant.json
            self.events.append({"tick": self.k_done, "event": "lockstep lost: neutral"})
            return EXIT_LOCKSTEP_LOST
        return EXIT_OK

    def run_realtime(self) -> int:
        """Timeline columns are sent at the end only: nothing in the loop may stall it. Waits
        until the next tick is due (one ``ppoll`` per batch of frames, one read each; a wait
        that ran out needs no read after it); the clock is read once per batch."""
        self.timeline.wait_loaded()  # no loading thread beside the real-time loop
        if realtime_setup()["sched"] == "fifo":
            self.sched = "fifo"
        clock, core, tr = time.monotonic, self.core, self.transport
        dt = self.dt
        period = dt / self.args.speed
        t0 = now = last_progress = clock()
        c = self.node.cmd
        neutral = True  # before the first command; what counts is going neutral after them
        for k in range(self.n):
            t_k = k * dt
            deadline = t0 + k * period
            if self.tap is not None:
                self.tap.rx_time = t_k  # what comes now is captured at this tick's time
            timed_out = False
            while (remaining := deadline - now) > 0.0:
                pkts = tr.recv_batch(remaining)
                now = clock()
                timed_out = not pkts
                if pkts:
                    self._take(pkts, now)
            if not timed_out:  # late, or frames came at the end: what came since
                pkts = tr.recv_batch(0.0)
                if pkts:
                    now = clock()
                    self._take(pkts, now)
            cmd = self.node.command_at(now)
            went = ActuatorState.TIMEOUT_NEUTRAL in (c.fin_state, c.thr_state)
            if went != neutral:
                neutral = went
                if went:  # the commands stopped
                    self.events.append({"tick": k, "event": "commands stopped: neutral",
                                        "fin": c.fin_state.name, "thr": c.thr_state.name})
                say(f"{'neutral' if went else 'commands'} {t_k:.3f}")  # for the supervisor
            self._send(core.packets(k, self._sensed(t_k)), k, t_k)
            core.apply_and_advance(k, cmd)
            now = clock()
            if now - last_progress > 0.5:
                say(f"progress {t_k + dt:.3f}")
                self.stream_live()
                last_progress = now
        return EXIT_OK

    # --- outputs -------------------------------------------------------------------------------
    def finish(self, rc: int) -> None:
        """Close the transport, then write ``plant.rrd``, ``plant.npz`` and ``plant.json``."""
        core = self.core
        core.record()  # a run stopped between a tick's advance and its rows
        if self.node.duplicate_tick is not None:  # a second commanding node: neutral since
            k = self.node.duplicate_tick
            self.events.append({"tick": k, "event": "duplicate source: actuators neutral"})
        self.transport.close()  # first: the hub writes its capture while we write ours
        n, tl = core.k_done, self.timeline
        figures = self.recorder.finish()  # the rows left to plant.rrd, plant.npz packed
        if tl.enabled:
            tl.static_path("/world/path", figures["path"])
            s = core.state[n - core.base]
            q = euler_to_quaternion(s[3], s[4], s[5])  # (w, x, y, z)
            tl.pose("/world/vehicle_pose", n, n * self.dt, s[:3], (q[1], q[2], q[3], q[0]))
            for ev in self.events:
                tl.event("/plant/events", ev["tick"], ev["tick"] * self.dt, ev["event"], "WARN")
            tl.blueprint()
        tl.close()
        info = {
            "ticks": n, "ticks_planned": self.n, "exit_code": rc, "error": self.error,
            "mode": self.args.mode, "link": self.args.link, "sched": self.sched,
            "transport": self.transport.stats(), "node": self.node.stats(),
            "faults": dict(self.faults.counts), "events": self.events[:1000],
            "lockstep_wait_ms_p50": (figures["lockstep_wait_ms_p50"]
                                     if n and self.args.mode == "lockstep" else None),
            "loop_wall_s": self.t_loop1 - self.t_loop0,
            "epoch_loop_start": self.epoch_loop0,
            "epoch_finish_start": time.time() - (time.monotonic() - self.t_loop1),
            "first_answer_wait_s": figures["first_answer_wait_s"] if n else None,
            "actuator_state": {"fin": int(self.node.cmd.fin_state),
                               "thr": int(self.node.cmd.thr_state)},
        }
        if self.capture is not None:
            self.capture.close()
        info["epoch_done"] = time.time()
        records.write_info(self.out, records.PlantInfo(**info))


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    start_process(args, log)
    try:
        server = PlantServer(args)
    except (ValueError, ParamsError, FaultError, TransportError, OSError) as exc:
        log.error("%s", exc)
        return EXIT_TRANSPORT if isinstance(exc, TransportError | OSError) else EXIT_USAGE
    rc = EXIT_OK
    if args.start_after:  # the orchestrator's: start once the autopilot is on the bus
        wait_for(Path(args.start_after), args.start_timeout_s)
    server.t_loop0 = time.monotonic()
    server.epoch_loop0 = time.time()
    try:
        rc = server.run_lockstep() if args.mode == "lockstep" else server.run_realtime()
    except Stop as exc:
        server.error = f"stopped by {exc}"
        rc = EXIT_STOPPED
    except ArithmeticError as exc:
        server.error = f"{type(exc).__name__}: {exc}"
        rc = EXIT_SIM_ERROR
        with contextlib.suppress(TransportError, OSError):  # SIM_Status FAULT, the last word
            server.transport.send(server.node.fault_status(), server.k_done * server.dt,
                                  server.k_done)
    except (TransportError, OSError, ProtocolError) as exc:
        server.error = f"{type(exc).__name__}: {exc}"
        rc = EXIT_TRANSPORT
    finally:
        ignore_stop_signals()
        server.t_loop1 = time.monotonic()
        set_ordinary()  # the records (and rerun's threads) in the ordinary class
        say(f"finishing {server.k_done * server.dt:.3f}")  # the records' packing: no stall
        server.finish(rc)
    if server.error:
        log.error("%s", server.error)
    say(f"done {server.k_done * server.dt:.3f}")
    return rc


if __name__ == "__main__":
    exit_now(main())  # no interpreter teardown (0.5-1 s): see exit_now
