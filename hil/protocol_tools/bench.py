"""Hot-path benchmark of the protocol codecs: ``python -m hil.protocol_tools.bench``.

Prints, per CAN frame, ``E2ESender.encode`` and ``E2EReceiver.receive`` (decode with E2E) and
their sum, for every frame type and averaged over one lockstep tick's traffic; and per MAVLink
lockstep tick the four steps of the round trip (``MavlinkEncoder.sample``, ``MavlinkDecoder.feed``
of that datagram with ``SampleAssembler.push`` of each message, ``MavlinkEncoder.command``,
``feed`` of it) and their sum. Each figure is the best of several repeats over a batch of varied
messages (times in microseconds per call). Targets (protocol/README.md): CAN encode + receive
<= 5 us per frame, MAVLink <= 40 us per tick.

``--reference`` also times the reference paths the fast paths are tested against (cantools for
CAN, pymavlink for MAVLink: the codecs built with ``fast=False``), i.e. the codecs as they were
before the fast paths.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Sequence

from protocol import can_codec as cc
from protocol import mavlink_codec as mc

CAN_TARGET_US = 5.0
MAVLINK_TARGET_US = 40.0
N_TICKS = 200  # varied messages per batch


def _best_us(fn: Callable[[], None], calls: int, repeats: int) -> float:
    """Best time per call (us) of ``fn``, which makes ``calls`` calls, over ``repeats`` runs."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        fn()
        best = min(best, (time.perf_counter_ns() - t0) / calls / 1000.0)
    return best


# --- CAN -------------------------------------------------------------------------------------

def _can_messages(k: int) -> dict[type, object]:
    """Plausible, varied messages of every frame type at tick ``k``."""
    s = math.sin(0.01 * k)
    c = math.cos(0.013 * k)
    return {
        cc.Tick: cc.Tick(k, 0.01 * k),
        cc.FinCommand: cc.FinCommand(0.1 * s, 0.1 * s, -0.2 * c, -0.2 * c),
        cc.ThrusterCommand: cc.ThrusterCommand(30.0 + 5 * s, -2.0 * c, cc.tick_echo_of(k)),
        cc.Attitude: cc.Attitude(0.05 * s, -0.1 * c, 3.0 * s),
        cc.Rates: cc.Rates(0.01 * c, -0.02 * s, 0.03 * c),
        cc.BodyVelocity: cc.BodyVelocity(1.5 + 0.1 * s, 0.02 * c, -0.01 * s),
        cc.Depth: cc.Depth(12.5 + s),
        cc.Position: cc.Position(310.25 + k * 0.015, -42.0 + c),
        cc.FinFeedback: cc.FinFeedback(0.1 * c, 0.1 * c, -0.2 * s, -0.2 * s),
        cc.ThrusterFeedback: cc.ThrusterFeedback(29.0 + 5 * c, -1.9 * s),
        cc.ApStatus: cc.ApStatus(cc.ApMode.RUNNING, cc.FailsafeCause.NONE,
                                 cc.ApErrorFlags(k % 4), k % 65536),
        cc.FinStatus: cc.FinStatus(cc.ActuatorState.OK, k % 7, k % 3),
        cc.ThrusterStatus: cc.ThrusterStatus(cc.ActuatorState.OK, k % 5, 0),
        cc.NavStatus: cc.NavStatus(cc.NavState.OK, True, True, True, True, k % 2 == 0),
        cc.SimStatus: cc.SimStatus(cc.PlantState.RUNNING, k % 11),
    }


# frames per lockstep tick (10 ms): sensors, tick and commands every tick, feedback every
# 2nd tick (20 ms), position and the five heartbeats every 10th (100 ms): 8.6 frames per tick
TICK_RATE = {cc.Attitude: 1.0, cc.Rates: 1.0, cc.BodyVelocity: 1.0, cc.Depth: 1.0,
             cc.Tick: 1.0, cc.FinCommand: 1.0, cc.ThrusterCommand: 1.0,
             cc.FinFeedback: 0.5, cc.ThrusterFeedback: 0.5, cc.Position: 0.1,
             cc.ApStatus: 0.1, cc.FinStatus: 0.1, cc.ThrusterStatus: 0.1, cc.NavStatus: 0.1,
             cc.SimStatus: 0.1}


def _time_can(codec: cc.TorkCanCodec, repeats: int) -> dict[type, tuple[float, float]]:
    """Per frame type: (encode us, receive us) per frame."""
    batches = [_can_messages(k) for k in range(N_TICKS)]
    out = {}
    for msg_type in TICK_RATE:
        msgs = [b[msg_type] for b in batches]
        frames = [cc.E2ESender(codec).encode(m) for m in msgs]

        def run_encode(msgs: Sequence[object] = msgs) -> None:
            enc = cc.E2ESender(codec).encode
            for m in msgs:
                enc(m)

        def run_receive(frames: Sequence[tuple[int, bytes]] = frames) -> None:
            receive = cc.E2EReceiver(codec).receive
            for f in frames:
                receive(*f)

        out[msg_type] = (_best_us(run_encode, len(msgs), repeats),
                         _best_us(run_receive, len(frames), repeats))
    return out


def _report_can(title: str, times: dict[type, tuple[float, float]]) -> float:
    print(f"CAN, {title}: us per frame")
    print(f"  {'frame':<18}{'encode':>9}{'receive':>9}{'sum':>9}{'per tick':>10}")
    rate_sum = sum(TICK_RATE.values())
    tick_enc = tick_dec = 0.0
    for t, (e, d) in times.items():
        tick_enc += TICK_RATE[t] * e
        tick_dec += TICK_RATE[t] * d
        print(f"  {t.__name__:<18}{e:9.2f}{d:9.2f}{e + d:9.2f}{TICK_RATE[t]:10.1f}")
    mean = (tick_enc + tick_dec) / rate_sum
    print(f"  {'tick mix (mean)':<18}{tick_enc / rate_sum:9.2f}{tick_dec / rate_sum:9.2f}"
          f"{mean:9.2f}{rate_sum:10.1f}")
    print(f"  per tick ({rate_sum:.1f} frames): {tick_enc + tick_dec:.1f} us; target per frame "
          f"<= {CAN_TARGET_US:g} us: {'met' if mean <= CAN_TARGET_US else 'NOT met'}")
    return mean


# --- MAVLink ---------------------------------------------------------------------------------

def _mavlink_inputs(n: int) -> tuple[list[mc.PlantSample], list[mc.HilCommand]]:
    samples, commands = [], []
    for k in range(n):
        s, c = math.sin(0.01 * k), math.cos(0.013 * k)
        t = 0.01 * k
        samples.append(mc.PlantSample(
            tick=cc.Tick(k, t), attitude=cc.Attitude(0.05 * s, -0.1 * c, 3.0 * s),
            rates=cc.Rates(0.01 * c, -0.02 * s, 0.03 * c),
            velocity=cc.BodyVelocity(1.5 + 0.1 * s, 0.02 * c, -0.01 * s),
            depth=cc.Depth(12.5 + s), position=cc.Position(310.25 + 0.015 * k, -42.0 + c)))
        commands.append(mc.HilCommand(t, 30.0 + 5 * s, -2.0 * c, 0.1 * s, -0.05 * c))
    return samples, commands


def _time_mavlink(repeats: int, **fast: bool) -> dict[str, float]:
    """``fast``: ``fast=False`` times the reference (pymavlink) path."""
    samples, commands = _mavlink_inputs(N_TICKS)
    n = len(samples)
    plant = mc.MavlinkEncoder(*mc.PLANT_ID, **fast)
    autopilot = mc.MavlinkEncoder(*mc.AUTOPILOT_ID, **fast)
    datagrams = [plant.sample(s) for s in samples]
    answers = [autopilot.command(c) for c in commands]

    def run_sample() -> None:
        enc = mc.MavlinkEncoder(*mc.PLANT_ID, **fast)
        for s in samples:
            enc.sample(s)

    def run_feed_sample() -> None:
        dec, asm = mc.MavlinkDecoder(**fast), mc.SampleAssembler()
        got = 0
        for dg in datagrams:
            for d in dec.feed(dg):
                if asm.push(d) is not None:
                    got += 1
        assert got == n, got

    def run_command() -> None:
        enc = mc.MavlinkEncoder(*mc.AUTOPILOT_ID, **fast)
        for c in commands:
            enc.command(c)

    def run_feed_command() -> None:
        dec = mc.MavlinkDecoder(**fast)
        for a in answers:
            (d,) = dec.feed(a)
            assert d.message is not None

    return {
        "sample (encode 3 msgs)": _best_us(run_sample, n, repeats),
        "feed + push (3 msgs)": _best_us(run_feed_sample, n, repeats),
        "command (encode)": _best_us(run_command, n, repeats),
        "feed (command)": _best_us(run_feed_command, n, repeats),
    }


def _report_mavlink(title: str, times: dict[str, float]) -> float:
    print(f"MAVLink lockstep tick, {title}: us per tick")
    for name, us in times.items():
        print(f"  {name:<26}{us:9.2f}")
    total = sum(times.values())
    print(f"  {'total':<26}{total:9.2f}   target <= {MAVLINK_TARGET_US:g} us: "
          f"{'met' if total <= MAVLINK_TARGET_US else 'NOT met'}")
    return total


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hil.protocol_tools.bench",
                                description=__doc__.split("\n")[0])
    p.add_argument("--repeats", type=int, default=7, help="repeats per figure (best is kept)")
    p.add_argument("--reference", action="store_true",
                   help="also time the reference (cantools / pymavlink) paths")
    args = p.parse_args(argv)
    print(f"Python {sys.version.split()[0]}, {N_TICKS} varied messages per batch, best of "
          f"{args.repeats}")
    _report_can("E2ESender.encode / E2EReceiver.receive",
                _time_can(cc.default_codec(), args.repeats))
    if args.reference:
        print()
        _report_can("reference path (cantools), TorkCanCodec(fast=False)",
                    _time_can(cc.TorkCanCodec(fast=False), args.repeats))
    print()
    _report_mavlink("MavlinkEncoder / MavlinkDecoder", _time_mavlink(args.repeats))
    if args.reference:
        print()
        _report_mavlink("reference path (pymavlink), fast=False",
                        _time_mavlink(args.repeats, fast=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
