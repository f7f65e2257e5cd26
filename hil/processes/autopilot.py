"""`autopilot`: the fixed-rate autopilot process on the vehicle bus.

It runs :class:`autopilot.Autopilot` (or a C build, ``--controllers``) on the latest valid
sensor frames and sends the fin and thruster commands and its status (AP_Status /
TORK_AP_STATUS at 10 Hz).

Lockstep (default): every tick marker from the plant is one control step at the tick's sim
time (protocol/README.md, "Lockstep protocol"; the policy: :mod:`autopilot.pilot`).

Real time: a fixed-rate loop (``--rate-hz``, default from the scenario, 100 Hz) paced by
absolute deadlines (t_n = t_0 + n dt: no drift), sensor frames taken as they come. The start
of every step is compared with its deadline (jitter, recorded) and a step that ends after the
next deadline is an overrun (counted; the next step starts at once, and the deadlines it ran
past are skipped rather than bunched up). ``--rate-hz`` (real time only) runs the controllers
at another rate than the plant's ticks.

Failsafe: when a sensor kind has not been received valid for ``--sensor-timeout-s`` (sim time
in lockstep, wall time in real time; each kind gets its own cycle time on top), the autopilot
enters FAILSAFE with cause SENSOR_TIMEOUT or SENSOR_INVALID; it latches until the plant
restarts.

It imports nothing of the plant: it sees only what the bus carries. Outputs in ``--out``:
``autopilot.npz`` (per tick: what it saw, what it commanded, references, timing),
``autopilot.json`` (statistics, events), ``autopilot.rrd`` (rerun). Exit codes:
:mod:`hil.processes.exitcodes`.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

from autopilot.config import ConfigError
from autopilot.core import FailsafeCause, Mode
from autopilot.factory import IMPLEMENTATIONS, make_autopilot
from autopilot.node import AutopilotNode
from autopilot.pilot import Action, Pilot
from autopilot.process import StepRecords
from hil import records
from hil.faults import FaultError, FaultInjector, FaultyTransport
from hil.files import load_autopilot_config, load_scenario_doc, scenario_duration_s
from hil.gcs.args import add_gcs_arguments
from hil.live import LiveFeed
from hil.live import start as live_start
from hil.processes.common import (
    add_link_args,
    add_loop_args,
    check_loop_args,
    exit_now,
    open_link,
    start_process,
)
from hil.processes.exitcodes import (
    EXIT_OK,
    EXIT_PLANT_GONE,
    EXIT_STOPPED,
    EXIT_TRANSPORT,
    EXIT_USAGE,
)
from hil.realtime import realtime_setup, set_fifo, set_ordinary
from hil.recording import Timeline
from hil.recordstream import AutopilotRecorder, chunk_rows
from hil.stopping import Stop, ignore_stop_signals
from hil.transports.base import TransportError

log = logging.getLogger("autopilot")

__all__ = ["AutopilotProcess", "build_parser", "main"]

COMPUTE_TIMED_EVERY = 10  # lockstep: steps between compute-time samples (nan between)
#: lockstep, before the plant's first frame: how much longer than ``--idle-timeout-s`` the
#: autopilot waits for the plant's start-up (both start at once, in SCHED_FIFO; on one CPU,
#: the user-mode Linux guest, the plant starts only once the autopilot waits, and under load
#: its start-up took 34 s there, after which the autopilot had given the plant up)
START_GRACE_S = 120.0


def load_implementations() -> None:
    """Import the packages that register ``--controllers`` implementations into
    :data:`autopilot.factory.IMPLEMENTATIONS`: ``hil.cbinding`` (c-double, c-float, c-fixed)
    and ``hil.pil``, where it exists. One optional package that fails to load is named on
    stderr; the others stay usable."""
    import hil.cbinding

    try:
        import hil.pil  # noqa: F401
    except ImportError:
        pass
    except Exception as exc:  # a broken optional package must not take the autopilot down
        print(f"autopilot: hil.pil not loaded ({type(exc).__name__}: {exc})", file=sys.stderr)


def build_parser() -> argparse.ArgumentParser:
    load_implementations()  # the choices are the table's at parse time
    ap = argparse.ArgumentParser(prog="autopilot", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--scenario", required=True, help="scenario TOML ([autopilot], "
                    "[[references]], [scenario] duration_s)")
    add_link_args(ap, "plant")
    add_loop_args(ap)
    ap.add_argument("--controllers", choices=tuple(IMPLEMENTATIONS), default="py",
                    help="the autopilot implementation (autopilot.factory.IMPLEMENTATIONS)")
    ap.add_argument("--rate-hz", type=float, help="real time: run the controllers at this "
                    "rate instead of the scenario's (1..1000 Hz)")
    ap.add_argument("--sensor-timeout-s", type=float, default=0.25,
                    help="failsafe when a sensor kind is older than this (plus its period)")
    ap.add_argument("--idle-timeout-s", type=float, default=20.0,
                    help="give up when nothing arrives for this long (lockstep, before the "
                    f"plant's first frame: {START_GRACE_S:g} s longer)")
    ap.add_argument("--fault", action="append", default=[], metavar="SPEC")
    add_gcs_arguments(ap)  # --gcs URL, --gcs-port, --gcs-params (hil/gcs/)
    ap.add_argument("--out", required=True)
    ap.add_argument("--run-id", default="run")
    ap.add_argument("--ready-file", help=argparse.SUPPRESS)  # written once on the bus
    ap.add_argument("--no-rerun", action="store_true")
    return ap


class AutopilotProcess:
    """The ``autopilot`` process: an autopilot implementation and its
    :class:`autopilot.pilot.Pilot` on an :class:`autopilot.node.AutopilotNode`, on the
    transport ``args`` choose, with faults, records, timeline and the lockstep or real-time
    loop. Bad arguments or scenarios raise ConfigError (or ValueError, FaultError) before
    anything runs; :meth:`finish` writes the records whatever ended the run."""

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
            cfg = replace(cfg, rate_hz=args.rate_hz)
        for name in ("sensor_timeout_s", "idle_timeout_s"):
            v = getattr(args, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ConfigError(f"--{name.replace('_', '-')} must be > 0, got {v}")
        check_loop_args(args, ConfigError)
        if args.gcs or args.gcs_port:  # the endpoint (pymavlink, the dialect) only then
            from hil.gcs import open_gcs

            cfg, self.ap, self.gcs = open_gcs(
                args, cfg, schedule, load_scenario_doc(args.scenario),
                lambda c, s: make_autopilot(c, s, args.controllers), args.out)
        else:  # what open_gcs gives without a URL
            self.ap, self.gcs = make_autopilot(cfg, schedule, args.controllers), None
        self.rate = cfg.rate_hz
        self.dt = 1.0 / self.rate
        self.n = int(round(self.duration_s / self.dt))
        self.out = Path(args.out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.faults = FaultInjector.from_specs(args.fault, "autopilot")
        self.link, self.transport = open_link(args, "autopilot")
        if self.faults:
            self.transport = FaultyTransport(self.transport, self.faults, self.link.components)
        self.node = AutopilotNode(self.link, self.rate)
        self.pilot = Pilot(self.ap, self.node, self.n, args.sensor_timeout_s)
        self.timeline = Timeline(args.run_id, self.out / "autopilot.rrd", not args.no_rerun)
        self.rec = StepRecords(self.n + 1, chunk_rows(args.mode))  # a buffer; npz in chunks:
        self.recorder = AutopilotRecorder(self.out, self.rec, args.mode == "realtime",
                                          self._timeline_chunk)
        self.rt_info: dict | None = None
        #: hil run --view: the timeline streamed while the run goes (hil.live), else None
        self.live = LiveFeed(self.timeline, self._flush_timeline, self.pilot.events)
        self._live_step = self.live.step if self.live.enabled else None
        # rerun loaded before the loop in lockstep too: its loading thread beside the loop's
        # first ticks made each wait for the GIL (see hil.processes.plant.PlantServer)
        self.timeline.wait_loaded()

    @property
    def count(self) -> int:
        """Control steps recorded (since the last plant restart)."""
        return self.rec.count

    # --- bus -----------------------------------------------------------------------------------
    def _send(self, pkts: list, k: int, t_s: float) -> None:
        self.transport.send(pkts, t_s, k)  # faults: the transport's decorator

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
        if self.gcs is not None:  # commands and parameter sets take effect at this step
            fresh = not self.node.stale(t_s, self.args.sensor_timeout_s)
            self.gcs.at_tick(k, t_s)  # what the link does now is on the timeline at tick k
            if lockstep and self.rec.count == 0:  # GCS_ARM_WAIT (hil/gcs/endpoint.py)
                self.gcs.hold_for_arm(fresh)
            self.gcs.poll(time.monotonic(), fresh)
        timed = not lockstep or self.rec.count % COMPUTE_TIMED_EVERY == 0
        c0 = time.perf_counter() if timed else 0.0
        pilot = self.pilot
        state, gamma = pilot.compute(t_s, k)
        if self.faults:
            gamma = tuple(self.faults.apply_values(t_s, list(gamma), sensors=False))
        pkts, _ = pilot.answer(k, t_s, gamma, lockstep)
        self._send(pkts, k, t_s)
        self.rec.add(k, t_s, state, gamma, self.ap.telemetry, jitter,
                     time.perf_counter() - c0 if timed else math.nan, self.transport.received,
                     sum(self.node.invalid.values()))
        if self._live_step is not None:  # hil run --view: every 0.5 s the new rows (hil.live)
            self._live_step()

    def _restart(self) -> None:
        """The plant started again: the old run's records go out before they are overwritten
        (the pilot forgets the rest, :meth:`autopilot.pilot.Pilot.restart`)."""
        self._flush_timeline()
        self.timeline.reset()
        self.rec.count = 0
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
        limit = idle + START_GRACE_S  # until the plant's first frame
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
                if now - last_rx > limit:
                    self.pilot.events.append({"event": "plant gone", "idle_s": now - last_rx})
                    if not finished:  # mid-run: the last word says why it stops
                        last = self.node.last_tick
                        k, t_s = (last.tick, last.sim_time_s) if last else (0, 0.0)
                        self._last_word(self.pilot.lockstep_lost(k, t_s, now - last_rx), k, t_s)
                    return EXIT_PLANT_GONE
                continue
            heard, limit = True, idle
            receive = self.node.receive
            for p in pkts:  # each tick handled before the packets after it are looked at
                ev = receive(p)
                if ev is not None and self._on_tick(ev):
                    return EXIT_OK

    def _on_tick(self, ev) -> bool:
        """One lockstep tick marker (:meth:`autopilot.pilot.Pilot.on_tick`); True at the
        plant's end marker."""
        if ev.restarted:
            self._restart()
        act = self.pilot.on_tick(ev)
        if act is Action.STEP:
            self._step(ev.tick, ev.sim_time_s, True)
        elif act is Action.REPEAT:
            a = self.pilot.cached
            self._send(self.pilot.repeat(), a.tick, a.t_s)
        return act is Action.END

    def _last_word(self, pkts: list, k: int, t_s: float) -> None:
        """The status the autopilot ends a failed run with (the plant may be gone)."""
        with contextlib.suppress(TransportError, OSError):
            self._send(pkts, k, t_s)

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
                            self._restart()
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
                self.pilot.overran(tick, t_sim, n_next - n_step + 1, self.dt)
                n_step = n_next
        return EXIT_OK

    # --- outputs -------------------------------------------------------------------------------
    def _flush_timeline(self) -> None:
        tl = self.timeline
        if tl.enabled:
            for path, (ticks, t, v) in self.rec.series(self.args.mode == "realtime").items():
                tl.scalars(path, ticks, t, v)

    def _timeline_chunk(self) -> None:
        """The records' buffer is full: its rows to the timeline (and the file), which then
        counts the buffer's rows from 0 again (as after a restart)."""
        self._flush_timeline()
        self.timeline.flush()
        self.timeline.reset()

    def finish(self, rc: int, error: str | None) -> None:
        """Close the transport, then write ``autopilot.rrd``, ``.npz`` and ``.json``."""
        self.transport.close()  # first: the hub writes its capture while we write ours
        if self.gcs is not None:  # the final heartbeat; arming, modes, sets into the events
            self.gcs.close(self.pilot.events)
        rec = self.rec
        self._flush_timeline()
        self.live.send_events()  # those not streamed yet (all, without --view)
        self.timeline.styles()  # command vs delivered in their colours (the plant: its own)
        self.timeline.close()
        figures = self.recorder.finish(self.dt)  # the rows left to autopilot.npz, packed
        pilot = self.pilot
        info = {
            "ticks": rec.count, "exit_code": rc, "error": error, "mode": self.args.mode,
            "controllers": self.args.controllers, "link": self.args.link,
            "repeated_ticks_answered": pilot.repeats, "restarts": pilot.restarts,
            "ticks_declined_for_lost_frames": pilot.declined,
            "overruns": pilot.overruns,
            "jitter_us": figures["jitter_us"],
            "compute_us": figures["compute_us"],
            "realtime_setup": self.rt_info,
            "mode_final": Mode(self.ap.mode).name,
            "failsafe_cause": FailsafeCause(self.ap.failsafe_cause).name,
            "nan_count": int(self.ap.nan_count),
            "transport": self.transport.stats(), "node": self.node.stats(),
            "faults": dict(self.faults.counts), "events": pilot.events[:1000],
            "gcs": self.gcs.stats() if self.gcs is not None else None,
        }
        records.write_info(self.out, records.AutopilotInfo(**info))


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    start_process(args, log)
    try:
        proc = AutopilotProcess(args)
    except (ConfigError, ValueError, FaultError) as exc:
        log.error("%s", exc)
        return EXIT_USAGE
    except (TransportError, OSError) as exc:
        log.error("%s", exc)
        return EXIT_TRANSPORT
    if args.mode == "realtime":
        proc.timeline.wait_loaded()  # no loading thread beside the real-time loop
    live_start(proc.timeline)  # hil run --view: layout and colours now, not in the loop
    if args.ready_file:  # on the bus: the plant (--start-after) publishes its first tick
        with contextlib.suppress(OSError):
            Path(args.ready_file).write_text("ready\n")
    rc, error = EXIT_OK, None
    try:
        rc = proc.run_lockstep() if args.mode == "lockstep" else proc.run_realtime()
    except Stop as exc:
        rc, error = EXIT_STOPPED, f"stopped by {exc}"
    except (TransportError, OSError) as exc:
        rc, error = EXIT_TRANSPORT, f"{type(exc).__name__}: {exc}"
    finally:
        ignore_stop_signals()
        set_ordinary()  # the records (and rerun's threads) in the ordinary class
        proc.finish(rc, error)
    if error or rc:
        log.error("exit %d %s", rc, error or "")
    return rc


if __name__ == "__main__":
    exit_now(main())  # no interpreter teardown (0.5-1 s): see exit_now
