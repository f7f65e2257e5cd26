"""`hil bench --only signing`: what MAVLink 2 signing costs the HIL link per tick (issue 9
item 7): signing and checking a tick's datagrams (the plant's sample, the autopilot's
command) against encoding and decoding them unsigned, and Table 7.2 in lockstep over MAVLink
with and without ``--hil-signing-key`` (the loop's wall time per tick)."""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

Row = tuple[str, float, str, str]

__all__ = ["bench_signing"]


def bench_signing(quick: bool = False) -> list[Row]:
    """Rows: per-tick codec cost unsigned and signed, and the lockstep loop per tick."""
    from hil.bench import _median_time
    from hil.orchestrate import run_processes
    from hil.scenario import load_scenario
    from protocol.mavlink import AUTOPILOT_ID, PLANT_ID, MavlinkLink
    from protocol.mavlink.signing import Signing
    from protocol.messages import (
        Attitude,
        BodyVelocity,
        Depth,
        FinCommand,
        Position,
        Rates,
        ThrusterCommand,
        Tick,
    )

    key = bytes(range(1, 33))
    rows: list[Row] = []
    ticks = {}
    for label, signed in (("unsigned", False), ("signed", True)):
        def sig(signed=signed):
            return Signing(key, time.time) if signed else None

        plant, ap = MavlinkLink(PLANT_ID, signing=sig()), MavlinkLink(AUTOPILOT_ID, signing=sig())

        count = iter(range(1, 1 << 24))

        def tick(plant=plant, ap=ap, count=count) -> None:
            k = next(count)
            t = Tick(k, k * 0.01)
            for p in plant.encode([t, Attitude(0.0, 0.1, 0.2), Rates(0.0, 0.0, 0.0),
                                   BodyVelocity(1.5, 0.0, 0.0), Depth(5.0),
                                   Position(1.0, 2.0)]):
                ap.decode(p)
            for p in ap.encode([FinCommand(0.01, 0.01, -0.02, -0.02),
                                ThrusterCommand(10.0, 0.5, 0)], tick=t):
                plant.decode(p)

        ticks[label] = tick
    number = 200 if quick else 1000
    times: dict[str, list[float]] = {"unsigned": [], "signed": []}
    for _ in range(5 if quick else 9):  # alternated: the machine's load falls on both alike
        for label, tick in ticks.items():
            times[label].append(_median_time(tick, 1, number))
    costs = {label: 1e6 * statistics.median(t) for label, t in times.items()}
    for label, us in costs.items():
        rows.append((f"MAVLink HIL codec per tick, both ends: {label}", us, "us", ""))
    rows.append(("MAVLink signing: added per tick (sign + check, 4 packets)",
                 costs["signed"] - costs["unsigned"], "us", "< 10 % of a 10 ms tick"))
    table = load_scenario(Path(__file__).with_name("scenarios") / "table_7_2.toml")
    with tempfile.TemporaryDirectory() as tmp:
        keyfile = Path(tmp) / "hil.key"
        keyfile.write_text(key.hex() + "\n")
        for label, extra in (("unsigned", None), ("signed", ["--hil-signing-key", str(keyfile)])):
            out = Path(tmp) / label
            out.mkdir()
            _, s, crashed = run_processes(table, "mavlink", "lockstep", out, progress=False,
                                          extra_plant=extra, extra_autopilot=extra)
            loop = s["loop"]
            rows.append((f"lockstep mavlink {label}: loop real-time factor"
                         + (" (CRASHED)" if crashed else ""),
                         loop["loop_real_time_factor"] or 0.0, "x", ""))
    return rows
