"""`hil bench` (`make bench`): speed and memory targets, measured here, never asserted in tests.

Each section measures one thing and prints a line per figure with its target. Timings are the
median of repeated runs (``time.perf_counter``), on whatever else the machine is doing; the C
instruction counts come from valgrind's callgrind, which is repeatable.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

Row = tuple[str, float, str, str]  # (name, value, unit, target)


def _median_time(fn: Callable[[], object], repeat: int, number: int) -> float:
    """Median over ``repeat`` runs of the time per call of ``fn`` called ``number`` times."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return statistics.median(times)


def bench_model(quick: bool = False) -> list[Row]:
    """One RK4 step of the 6-DOF model, and solve_ivp on the same model over the same span."""
    from scipy.integrate import solve_ivp

    from plant_server import model

    s0 = np.zeros(12)
    s0[6] = 1.54
    s0[[7, 11]] = [0.05, 0.02]
    g = np.array([3.84, 0.01, 0.02, -0.03])
    dt = 0.01
    number = 2000 if quick else 20000
    t_step = _median_time(lambda: model.step(s0, g, dt), 5, number)
    f = model.rhs_for()
    sl, gl = s0.tolist(), g.tolist()
    t_raw = _median_time(lambda: model.rk4_step(f, sl, gl, dt), 5, number)

    span = 10.0
    n = int(span / dt)

    def fixed() -> np.ndarray:
        s = s0
        for _ in range(n):
            s = model.step(s, g, dt)
        return s

    def ivp() -> np.ndarray:
        sol = solve_ivp(lambda t, y: model.derivatives(y, g), (0.0, span), s0, method="RK45",
                        rtol=1e-9, atol=1e-12)
        return sol.y[:, -1]

    reps = 1 if quick else 3
    t_fixed = _median_time(fixed, reps, 1)
    t_ivp = _median_time(ivp, reps, 1)
    err = float(np.max(np.abs(fixed() - ivp())))
    return [
        ("model.step (RK4, numpy in/out)", t_step * 1e6, "us", "<= 20 us"),
        ("rk4_step on float lists (the plant's inner loop)", t_raw * 1e6, "us", ""),
        (f"fixed RK4, {span:.0f} s at dt = {dt} s", t_fixed * 1e3, "ms", ""),
        (f"solve_ivp RK45 rtol 1e-9, same {span:.0f} s", t_ivp * 1e3, "ms", ""),
        ("solve_ivp / fixed RK4 (wall time ratio)", t_ivp / t_fixed, "x", ""),
        ("max |RK4 - solve_ivp| at the end", err, "", ""),
    ]


def bench_mission(quick: bool = False) -> list[Row]:
    """The Table 7.2 mission in process, and one Autopilot.step."""
    from pathlib import Path

    import numpy as np

    from autopilot import Autopilot
    from hil.inproc import run_inproc
    from hil.scenario import load_scenario

    path = Path(__file__).with_name("scenarios") / "table_7_2.toml"
    sc = load_scenario(path)
    walls = []
    for _ in range(1 if quick else 3):
        tr = run_inproc(sc)
        walls.append(tr.meta["wall_time_s"])
    wall = statistics.median(walls)
    ap = Autopilot(sc.autopilot, sc.schedule)
    states = tr.state[:-1]
    n = len(states)
    i = [0]

    def one() -> None:
        k = i[0] % n
        ap.step_values(k * 0.01, states[k].tolist())
        i[0] += 1

    t_step = _median_time(one, 5, 2000 if quick else 10000)
    st = np.asarray(states[100])
    t_np = _median_time(lambda: ap.step(1.0, st), 5, 2000 if quick else 10000)
    return [
        ("Table 7.2 in process: wall time for 180 s", wall, "s", "<= 0.9 s"),
        ("Table 7.2 in process: real-time factor", sc.duration_s / wall, "x", ">= 200x"),
        ("Autopilot.step_values (floats in/out)", t_step * 1e6, "us", ""),
        ("Autopilot.step (numpy in/out)", t_np * 1e6, "us", ""),
    ]


def bench_transports(quick: bool = False) -> list[Row]:
    """Table 7.2 in lockstep across processes per transport; a real-time run's loop timing."""
    import tempfile
    from dataclasses import replace
    from pathlib import Path

    from hil.orchestrate import run_processes, transport_reason
    from hil.scenario import load_scenario

    scen = Path(__file__).with_name("scenarios")
    table = load_scenario(scen / "table_7_2.toml")
    targets = {"can-server": ">= 50x", "socketcan": "", "udp-multicast": "",
               "mavlink": ">= 100x"}
    rows: list[Row] = []
    for transport, target in targets.items():
        reason = transport_reason(transport)
        if reason:
            rows.append((f"lockstep {transport}: skipped ({reason})", float("nan"), "", target))
            continue
        with tempfile.TemporaryDirectory() as tmp:
            _, s, crashed = run_processes(table, transport, "lockstep", Path(tmp),
                                          progress=False)
        label = f"lockstep {transport}: real-time factor" + (" (CRASHED)" if crashed else "")
        rows.append((label, s["real_time_factor"] or 0.0, "x", target))
        rows.append((f"lockstep {transport}: wall time for 180 s", s["wall_time_s"], "s", ""))
        rows.append((f"lockstep {transport}: loop only (start-up and outputs aside)",
                     s["loop"]["loop_real_time_factor"] or 0.0, "x", ""))
    for transport in ("can-server", "mavlink"):
        with tempfile.TemporaryDirectory() as tmp:
            _, s, crashed = run_processes(table, transport, "lockstep", Path(tmp), "c-double",
                                          progress=False)
        rows.append((f"lockstep {transport}, c-double autopilot: real-time factor",
                     s["real_time_factor"] or 0.0, "x", ""))
    smoke = load_scenario(scen / "smoke_10s.toml")
    dur = 5.0 if quick else 10.0
    seg = replace(smoke.schedule.segments[0], t1_s=dur)
    smoke = replace(smoke, duration_s=dur, schedule=replace(smoke.schedule, segments=(seg,)))
    for transport in ("can-server", "mavlink"):
        with tempfile.TemporaryDirectory() as tmp:
            _, s, _ = run_processes(smoke, transport, "realtime", Path(tmp), progress=False)
        j = s["loop"]["jitter_us"] or {}
        rows += [
            (f"real time 100 Hz {transport}: loop jitter p50", j.get("p50", float("nan")), "us",
             ""),
            (f"real time 100 Hz {transport}: loop jitter p99", j.get("p99", float("nan")), "us",
             "<= 200 us"),
            (f"real time 100 Hz {transport}: loop jitter max", j.get("max", float("nan")), "us",
             ""),
            (f"real time 100 Hz {transport}: overruns in {dur:.0f} s",
             float(s["loop"]["overruns"] or 0), "", ""),
        ]
    rows.append(("machine: a bare 100 Hz sleep loop, p99 lateness", _bare_loop_p99_us(dur),
                 "us", "(what the VM allows)"))
    return rows


def bench_vcan_guest(quick: bool = False) -> list[Row]:
    """Table 7.2 in lockstep over socketcan inside the user-mode Linux guest (hil/vcan_guest.py),
    for hosts whose kernel has no CAN: ``hil run ... --transport socketcan`` in the guest,
    its summary read back from the checkout."""
    import json
    import shutil
    import sys
    import tempfile
    from pathlib import Path

    from hil.orchestrate import vcan_reason
    from hil.vcan_guest import ROOT, GuestError, guest_reason, run_in_guest

    if vcan_reason() is None:
        return [("lockstep socketcan in the vcan guest: not needed (the host has vcan0)",
                 float("nan"), "", "")]
    missing = guest_reason()
    if missing:
        return [(f"lockstep socketcan in the vcan guest: skipped ({missing})", float("nan"),
                 "", ">= 10x")]
    (ROOT / "build").mkdir(exist_ok=True)
    out = Path(tempfile.mkdtemp(prefix="bench-vcan-guest-", dir=ROOT / "build"))
    try:
        r = run_in_guest([sys.executable, "-m", "hil.cli", "run",
                          "hil/scenarios/table_7_2.toml", "--transport", "socketcan",
                          "--mode", "lockstep", "--out", str(out), "--no-plots",
                          "--no-progress"], ROOT, timeout_s=1200)
        s = json.loads((out / "summary.json").read_text())
    except (GuestError, OSError, ValueError) as exc:
        return [(f"lockstep socketcan in the vcan guest: FAILED ({exc})"[:200], float("nan"),
                 "", ">= 10x")]
    finally:
        shutil.rmtree(out, ignore_errors=True)
    ok = "" if r.returncode == 0 else f" (hil run exit {r.returncode})"
    return [
        (f"lockstep socketcan in the vcan guest: real-time factor{ok}",
         s["real_time_factor"] or 0.0, "x", ""),
        ("lockstep socketcan in the vcan guest: loop only", s["loop"]["loop_real_time_factor"]
         or 0.0, "x", ">= 10x"),
        ("lockstep socketcan in the vcan guest: wall time for 180 s", s["wall_time_s"], "s",
         ""),
        ("vcan guest: boot to vcan0 up", r.boot_s or float("nan"), "s", ""),
    ]


def _bare_loop_p99_us(seconds: float) -> float:
    """The same pacing with no work at all: what this machine's scheduler gives."""
    dt, n = 0.01, int(seconds * 100)
    t0 = time.monotonic()
    late = []
    for k in range(n):
        d = t0 + k * dt
        while True:
            r = d - time.monotonic()
            if r <= 0:
                break
            if r > 0.0005:
                time.sleep(r - 0.0005)
        late.append(time.monotonic() - d)
    late.sort()
    return late[int(0.99 * (n - 1))] * 1e6


#: the budgets are the target's (issue 10: counted on the Cortex-M4 under QEMU, the rows of
#: hil/pil/bench.py); the host counts are printed beside them for comparison
FIRMWARE_INSTR_TARGETS = {"double": "", "float": "(target: <= 1200 on the M4)",
                          "fixed": "(target: <= 3000 on the M4)"}


def firmware_instructions(variant: str, ticks: int) -> float:
    """Instructions per ap_step of the host build ``variant`` (build/firmware/host, -O2):
    callgrind's total for firmware_c/bench/ap_bench stepping the recorded Table 7.2 mission
    ``ticks`` times, minus the same run with 0 ticks (loading and converting the vectors),
    over ``ticks``. Builds the bench with CMake if it is missing."""
    import re
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    build = root / "build" / "firmware" / "host"
    exe = build / f"ap_bench_{variant}"
    if not exe.exists():
        subprocess.run(["cmake", "-S", str(root / "firmware_c"), "-B", str(build),
                        "-DCMAKE_BUILD_TYPE=Release"], check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(build), "--target", f"ap_bench_{variant}"],
                   check=True, capture_output=True)

    def collected(n: int) -> int:
        proc = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null",
                               str(exe), str(root / "tests" / "vectors"), "table_7_2", str(n)],
                              capture_output=True, text=True, check=True)
        return int(re.search(r"Collected : (\d+)", proc.stderr)[1])

    return (collected(ticks) - collected(0)) / ticks


def bench_firmware(quick: bool = False) -> list[Row]:
    """The C autopilot: instructions per ap_step per host variant (callgrind, repeatable), and
    the cost of calling it from Python (CAutopilot.step_values) next to the Python mirror."""
    import shutil
    from pathlib import Path

    from autopilot import Autopilot
    from hil.cbinding import CAutopilot
    from hil.scenario import load_scenario

    rows: list[Row] = []
    ticks = 2000 if quick else 18000
    for v, target in FIRMWARE_INSTR_TARGETS.items():
        if shutil.which("valgrind") is None:
            rows.append((f"ap_step instructions, {v} (valgrind missing)", float("nan"), "instr",
                         target))
            continue
        rows.append((f"ap_step instructions per tick, {v} (host -O2, Table 7.2)",
                     firmware_instructions(v, ticks), "instr", target))
    from hil.pil.bench import target_rows

    rows += target_rows(quick)  # the same ap_step on the Cortex-M4 (QEMU), the budgets
    sc = load_scenario(Path(__file__).with_name("scenarios") / "table_7_2.toml")
    states = [[0.0, 0.0, 0.5, 0.01, -0.02, 0.3, 1.5, 0.01, 0.02, 0.001, -0.002, 0.003]]
    number = 2000 if quick else 20000
    py = Autopilot(sc.autopilot, sc.schedule)
    t_py = _median_time(lambda: py.step_values(1.0, states[0]), 5, number)
    rows.append(("Autopilot.step_values (the Python mirror)", t_py * 1e6, "us", ""))
    for v in ("c-double", "c-float", "c-fixed"):
        ap = CAutopilot(sc.autopilot, sc.schedule, v)
        t_c = _median_time(lambda ap=ap: ap.step_values(1.0, states[0]), 5, number)
        rows.append((f"CAutopilot.step_values, {v} (cffi call + ap_step)", t_c * 1e6, "us", ""))
    return rows


def bench_hostile(quick: bool = False) -> list[Row]:
    """What one hostile MAVLink datagram costs the decoder (issue 14): 65,507 bytes of 0xFD
    (refused at its first header), 64 KB of random bytes, and a genuine sample beside them."""
    import random

    from protocol import mavlink_codec as mc
    from protocol.messages import Attitude, BodyVelocity, Depth, PlantSample, Position, Rates, Tick

    dec = mc.MavlinkDecoder()
    markers = b"\xfd" * 65507
    noise = random.Random(14).randbytes(65507)
    sample = mc.MavlinkEncoder(*mc.PLANT_ID).sample(PlantSample(
        Tick(1, 0.01, 0), Attitude(0.0, 0.1, 0.2), Rates(0.0, 0.0, 0.0),
        BodyVelocity(1.5, 0.0, 0.0), Depth(5.0), Position(0.0, 0.0)))
    number = 200 if quick else 2000
    return [(f"MAVLink decode: {name}", 1e6 * _median_time(lambda d=d: dec.feed(d), 5, number),
             "us", "< 1000 us (issue 14)")
            for name, d in (("65,507 bytes of 0xFD", markers), ("65,507 random bytes", noise),
                            ("one sample datagram (3 packets)", sample))]


def bench_sil(quick: bool = False) -> list[Row]:
    """Table 7.2 in one C call against the Python path (hil/sil/bench.py)."""
    from hil.sil.bench import bench_sil as run

    return run(quick)


def bench_montecarlo(quick: bool = False) -> list[Row]:
    """Campaign throughput per core (hil/montecarlo/bench.py)."""
    from hil.montecarlo.bench import bench_montecarlo as run

    return run(quick)


def bench_signing(quick: bool = False) -> list[Row]:
    """MAVLink 2 signing on the HIL link per tick (hil/bench_signing.py)."""
    from hil.bench_signing import bench_signing as run

    return run(quick)


def bench_loss(quick: bool = False) -> list[Row]:
    """Table 7.2 in lockstep with 5 % sensor or command loss, per transport (hil/bench_loss.py)."""
    from hil.bench_loss import bench_loss as run
    return run(quick)


SECTIONS: dict[str, Callable[[bool], list[Row]]] = {
    "model": bench_model,
    "mission": bench_mission,
    "transports": bench_transports,
    "vcan guest": bench_vcan_guest,
    "firmware": bench_firmware,
    "hostile": bench_hostile,
    "sil": bench_sil,
    "montecarlo": bench_montecarlo,
    "signing": bench_signing,
    "loss": bench_loss,
}


def main_bench(args: argparse.Namespace) -> int:
    """Every section (or those of ``--only``); with ``--baseline REV`` also the lockstep
    transports at REV beside the working tree (:mod:`hil.bench_baseline`)."""
    quick = bool(getattr(args, "quick", False))
    only = getattr(args, "only", None) or []
    baseline = getattr(args, "baseline", None)
    sections = dict(SECTIONS)
    if baseline:
        from hil.bench_baseline import compare

        repeat = getattr(args, "repeat", None) or (1 if quick else 3)
        sections[f"baseline {baseline}"] = lambda q: compare(baseline, repeat)
    if "syscalls" in only:
        from hil.bench_syscalls import bench_syscalls

        sections["syscalls"] = lambda q: bench_syscalls(q, baseline)
    print(f"{'benchmark':56s} {'value':>12s}  unit  target")
    for name, fn in sections.items():
        if only and name.split()[0] not in only:
            continue
        print(f"-- {name}", flush=True)
        for label, value, unit, target in fn(quick):
            print(f"{label:56s} {value:12.4g}  {unit:4s}  {target}", flush=True)
    return 0
