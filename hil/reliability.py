"""`make reliability`: the reliability campaign of issue 14 (item 8), one table.

Owns the list of probes (:data:`PROBES`) and the table they fill: probe, inputs tried,
crashes, wrong accepts, failsafe latency, memory growth, verdict. Three kinds of probe:

* decoders driven here (inputs counted here): the Python CAN decoder on random frames and on
  valid frames with 1-3 flipped bits (a flipped frame decoded OK is a wrong accept), the Python
  MAVLink decoder on random and mutated datagrams (a packet that is not byte-identical to an
  intact packet of the source is a wrong accept); a crash is any exception;
* the libFuzzer harnesses (``firmware_c/fuzz/run.py``: executions and crashes as it reports);
* the test files that probe hostile input, faults and limits, run by pytest (inputs: tests;
  crashes: tests failed or in error), among them the hub's flood tests, the bad-input and
  envelope tests, the process-kill and run-folder tests, and the loss and forged-frame tests
  where they exist (:data:`TEST_PROBES`, globbed: a file not there yet is not a row);
* failsafe latency: a short mission over can-server with every sensor kind, or every command,
  silenced (``--fault``): the failsafe must take over within 3 control periods;
* the soak (:mod:`hil.soak`): a lockstep mission over MAVLink with every process's resident
  memory sampled; its growth from the 10 % mark to the peak after it (target <= 10 %).

``--quick`` makes every probe small (what ``make test`` can afford); the full campaign is
bounded by each probe's size and a wall-time bound per probe (about 20 minutes in all on the
project's two-core machine). Exit 1 when a row fails.

    .venv/bin/python -m hil.reliability            # make reliability
    .venv/bin/python -m hil.reliability --quick
"""

from __future__ import annotations

import argparse
import json
import platform
import random
import re
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass
class Row:
    probe: str
    inputs: int | None = None  # inputs tried (frames, datagrams, executions, tests)
    unit: str = ""
    crashes: int | None = None
    wrong_accepts: int | None = None
    failsafe_latency: str = "-"
    memory_growth: str = "-"
    verdict: str = "?"
    note: str = ""
    wall_s: float = 0.0


# --- decoders driven here --------------------------------------------------------------------

def probe_can_decode(n: int, seed: int = 14) -> Row:
    """Random frames (any known id, random bytes, 1 in 16 a wrong length) and valid frames with
    1-3 bits flipped, through the Python CAN decoder."""
    from protocol.can import e2e
    from protocol.can_codec import default_codec
    from protocol.messages import DecodeStatus

    rng = random.Random(seed)
    codec = default_codec()
    infos = list(codec.frames)
    crashes = wrong = flips = 0
    for i in range(n):
        info = rng.choice(infos)
        if i % 5 < 3:  # random
            size = 8 if rng.randrange(16) else rng.randrange(0, 16)
            data = bytes(rng.getrandbits(8) for _ in range(size))
            try:
                codec.decode(info.frame_id, data)
            except Exception:  # any exception is what this probe counts
                crashes += 1
            continue
        frame = bytearray(rng.getrandbits(8) for _ in range(8))  # a CRC-valid frame
        e2e.protect(info.data_id, frame, rng.randrange(16))
        flipped = bytearray(frame)
        for b in rng.sample(range(64), rng.randint(1, 3)):
            flipped[b // 8] ^= 1 << (b % 8)
        flips += 1
        try:
            d = codec.decode(info.frame_id, bytes(flipped))
        except Exception:
            crashes += 1
            continue
        if d.status is DecodeStatus.OK:
            wrong += 1
    return Row("Python CAN decode (random; 1-3 bit flips)", n, "frames", crashes, wrong,
               verdict="pass" if crashes == 0 and wrong == 0 else "FAIL",
               note=f"{flips} flipped frames, every flip must be refused")


def _mutate(rng: random.Random, src: bytes) -> bytes:
    b = bytearray(src)
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(5)
        if op == 0 and b:
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        elif op == 1 and b:
            b[rng.randrange(len(b))] = rng.getrandbits(8)
        elif op == 2:
            b.insert(rng.randrange(len(b) + 1), rng.getrandbits(8))
        elif op == 3 and b:
            del b[rng.randrange(len(b))]
        elif op == 4 and b:
            b = b[:rng.randrange(len(b))]
    return bytes(b)


def probe_mavlink_decode(n: int, seed: int = 14) -> Row:
    """Random datagrams (up to 300 bytes; 1 in 50 a 64 KB one) and mutated link datagrams
    through one Python MAVLink decoder; every usable packet of an accepted mutated datagram
    must be byte-identical to an intact packet of its source."""
    from protocol import mavlink_codec as mc
    from protocol.mavlink.framing import tile
    from protocol.messages import (
        USABLE,
        Attitude,
        BodyVelocity,
        Depth,
        PlantSample,
        Position,
        Rates,
        Tick,
    )

    rng = random.Random(seed)
    plant, ap = mc.MavlinkEncoder(*mc.PLANT_ID), mc.MavlinkEncoder(*mc.AUTOPILOT_ID)
    dec = mc.MavlinkDecoder()
    crashes = wrong = 0
    worst_s = 0.0
    for k in range(n):
        if k % 2:
            size = 65507 if rng.randrange(50) == 0 else rng.randrange(1, 300)
            data = bytes(rng.getrandbits(8) for _ in range(size)) if size < 1000 else \
                rng.randbytes(size)
            t = time.perf_counter()
            try:
                dec.feed(data)
            except Exception:
                crashes += 1
            worst_s = max(worst_s, time.perf_counter() - t)
            continue
        s = PlantSample(Tick(k, k * 0.01, 0), Attitude(0.01, 0.1, 0.2),
                        Rates(0.01, 0.02, 0.03), BodyVelocity(1.5, 0.01, 0.02),
                        Depth(rng.uniform(0, 30)), Position(k * 0.015, 0.3))
        src = plant.sample(s) if k % 4 else ap.command(mc.HilCommand(k * 0.01, 1.0, 0.1, 0.02,
                                                                     -0.03))
        intact = {src[i:i + m] for i, m in tile(src)}
        m = _mutate(rng, src)
        try:
            out = dec.feed(m)
        except Exception:
            crashes += 1
            continue
        if any(d.status in USABLE for d in out):
            spans = tile(m) or []
            wrong += sum(m[i:i + c] not in intact for i, c in spans)
    return Row("Python MAVLink decode (random; mutated)", n, "datagrams", crashes, wrong,
               verdict="pass" if crashes == 0 and wrong == 0 else "FAIL",
               note=f"slowest datagram {worst_s * 1e3:.2f} ms")


# --- the libFuzzer harnesses -------------------------------------------------------------------

def probe_fuzz(runs: int | None, seconds: float | None, timeout_s: float) -> list[Row]:
    args = [sys.executable, str(ROOT / "firmware_c" / "fuzz" / "run.py")]
    args += ["--runs", str(runs)] if runs else ["--seconds", str(seconds or 2)]
    try:
        p = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return [Row("libFuzzer (C decoders, ap_step)", verdict="FAIL",
                    note=f"not done in {timeout_s:.0f} s")]
    if p.returncode == 2:
        return [Row("libFuzzer (C decoders, ap_step)", verdict="skipped",
                    note=p.stderr.strip()[:120])]
    rows = []
    for line in p.stdout.splitlines():
        m = re.match(r"(fuzz_\w+)\s+(\d+) executions\s+(\S+ s|\?)\s+(ok|FAILED)", line)
        if m:
            ok = m.group(4) == "ok"
            rows.append(Row(f"libFuzzer {m.group(1)} (ASan+UBSan)", int(m.group(2)), "execs",
                            0 if ok else 1, None, verdict="pass" if ok else "FAIL",
                            note=m.group(3)))
    return rows or [Row("libFuzzer (C decoders, ap_step)", verdict="FAIL",
                        note=(p.stdout + p.stderr).strip()[-160:])]


# --- test files --------------------------------------------------------------------------------

#: probe name -> test files (globs; a file not there is not run) and the failsafe-latency note
TEST_PROBES: dict[str, tuple[str, ...]] = {
    "MAVLink framing (64 KB datagram, truncation, spoofed seq)": ("test_mavlink_framing.py",),
    "CAN hub floods and connections": ("test_canhub_limits.py",),
    "bad input: files, values, arguments": ("test_bad_input.py", "test_process_input.py"),
    "envelope and plausibility failsafes": ("test_envelope.py", "test_plausibility.py"),
    "injected faults (drop, corrupt, delay)": ("test_faults.py",),
    "lockstep loss, second talker, forged frames": ("test_*loss*.py", "test_*forged*.py",
                                                    "test_*second*.py", "test_*talker*.py"),
    "process kills (autopilot, hil, hub)": ("test_process_kill.py",),
    "run folders (lock, stale results)": ("test_runfolder.py",),
}


def probe_tests(name: str, globs: tuple[str, ...], quick: bool, timeout_s: float) -> Row | None:
    files = sorted({str(p) for g in globs for p in (ROOT / "tests").glob(g)})
    if not files:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        xml = Path(tmp) / "junit.xml"
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
               f"--junitxml={xml}", *files]
        if quick:
            cmd += ["-m", "not slow"]
        try:
            p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return Row(name, verdict="FAIL", note=f"not done in {timeout_s:.0f} s")
        if not xml.exists():
            return Row(name, verdict="FAIL", note=(p.stdout + p.stderr).strip()[-160:])
        suite = ET.parse(xml).getroot()
        suite = suite if suite.tag == "testsuite" else suite.find("testsuite")
        tests, fail, err, skip = (int(suite.get(k, 0)) for k in ("tests", "failures",
                                                                   "errors", "skipped"))
    bad = fail + err
    note = ", ".join(Path(f).name for f in files) + (f"; {skip} skipped" if skip else "")
    return Row(name, tests - skip, "tests", bad, None,
               verdict="pass" if bad == 0 and tests > skip else "FAIL", note=note)


# --- failsafe latency ---------------------------------------------------------------------------

NAV_KINDS = ("nav_attitude", "nav_rates", "nav_velocity", "nav_depth", "nav_position")
#: probe name -> (faults, onset s): every sensor kind, or every command, silenced from 2 s
FAILSAFE_PROBES = {
    "failsafe: 100 % sensor loss from 2 s (lockstep, can-server)":
        ([f"off:{k}:from_s=2" for k in NAV_KINDS], 2.0),
    "failsafe: 100 % command loss from 2 s (lockstep, can-server)":
        (["drop:ap_fincmd:from_s=2", "drop:ap_thrustercmd:from_s=2"], 2.0),
}


def probe_failsafe(name: str, faults: list[str], onset_s: float, out: Path,
                   timeout_s: float) -> Row:
    """A 4 s mission (smoke_10s's) with ``faults`` from ``onset_s``: the autopilot's failsafe
    must take over within 3 control periods of the onset (summary.json's ``failsafe``)."""
    from hil import soak as sk

    out.mkdir(parents=True, exist_ok=True)
    sc = out / "mission.toml"
    sc.write_text(sk.scenario_text(4.0))
    cmd = [sys.executable, "-m", "hil.cli", "run", str(sc), "--transport", "can-server",
           "--out", str(out / "run"), "--no-plots", "--no-progress",
           *(x for f in faults for x in ("--fault", f))]
    try:
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return Row(name, verdict="FAIL", note=f"not done in {timeout_s:.0f} s")
    try:
        summary = json.loads((out / "run" / "summary.json").read_text())
    except (OSError, ValueError):
        return Row(name, 1, "missions", 1, verdict="FAIL", note=p.stderr.strip()[-160:])
    crashed = int("Traceback" in p.stderr)
    fs = summary.get("failsafe") or {}
    dt = 1.0 / float(summary.get("control_rate_hz") or 100.0)
    if fs.get("t_s") is None:
        return Row(name, 1, "missions", crashed, verdict="FAIL", note="no failsafe")
    periods = (fs["t_s"] - onset_s) / dt
    ok = -1e-9 <= periods <= 3 + 1e-9 and not crashed
    return Row(name, 1, "missions", crashed, None,
               failsafe_latency=f"{max(0.0, periods):.0f} periods ({fs['cause']})",
               verdict="pass" if ok else "FAIL", note=fs.get("text", ""))


# --- the soak ----------------------------------------------------------------------------------

def probe_soak(duration_s: float, out: Path, timeout_s: float) -> Row:
    from hil import soak as sk

    res = sk.soak(duration_s, out, "mavlink", every_s=2.0, timeout_s=timeout_s)
    sk.write_curve(res, out)
    g = res.max_growth_percent
    per = ", ".join(f"{r} {v['rss_10pct_mb']:.0f}->{v['rss_peak_mb']:.0f} MB"
                    for r, v in res.growth.items())
    ok = res.rc == 0 and g is not None and g <= 10.0
    return Row(f"soak {duration_s / 3600:.3g} h simulated, MAVLink lockstep", len(res.samples),
               "samples", 0 if res.rc == 0 else 1, None,
               memory_growth=f"{g:+.0f} %" if g is not None else "-",
               verdict="pass" if ok else "FAIL",
               note=f"rc {res.rc}, {res.wall_s:.0f} s wall, {res.disk_mb:.0f} MB on disk "
                    f"({res.disk_mb_per_hour:.0f} MB per simulated hour); {per}; "
                    f"curve {out / 'memory.png'}")


# --- the campaign ------------------------------------------------------------------------------

def campaign(quick: bool, out: Path, only: list[str] | None = None) -> list[Row]:
    """Every probe in order (``only``: the probes whose name contains one of these words)."""
    steps: list[tuple[str, Callable[[], list[Row | None]]]] = [
        ("can", lambda: [probe_can_decode(20_000 if quick else 600_000)]),
        ("mavlink", lambda: [probe_mavlink_decode(4_000 if quick else 200_000)]),
        ("fuzz", lambda: probe_fuzz(None if quick else 1_000_000, 2 if quick else None,
                                    240 if quick else 600)),
        *((f"tests:{n}", lambda n=n, g=g: [probe_tests(n, g, quick, 300 if quick else 600)])
          for n, g in TEST_PROBES.items()),
        *((f"failsafe:{n}", lambda n=n, f=f, t=t, i=i: [probe_failsafe(
            n, f, t, out / f"failsafe{i}", 120)])
          for i, (n, (f, t)) in enumerate(FAILSAFE_PROBES.items())),
        ("soak", lambda: [probe_soak(300.0 if quick else 3600.0, out / "soak",
                                     240 if quick else 900)]),
    ]
    rows: list[Row] = []
    for key, run in steps:
        if only and not any(w in key for w in only):
            continue
        t = time.monotonic()
        got = [r for r in run() if r is not None]
        for r in got:
            r.wall_s = (time.monotonic() - t) / len(got)
        rows += got
        for r in got:
            print(f"  {r.verdict:7s} {r.probe} ({r.wall_s:.0f} s)", file=sys.stderr, flush=True)
    return rows


def table(rows: list[Row]) -> str:
    head = ("probe", "inputs tried", "crashes", "wrong accepts", "failsafe latency",
            "memory growth", "verdict")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    fmt = lambda v: "-" if v is None else f"{v:,}" if isinstance(v, int) else str(v)  # noqa: E731
    for r in rows:
        inputs = f"{r.inputs:,} {r.unit}" if r.inputs is not None else "-"
        lines.append("| " + " | ".join([r.probe, inputs, fmt(r.crashes), fmt(r.wrong_accepts),
                                        r.failsafe_latency, r.memory_growth, r.verdict]) + " |")
    return "\n".join(lines)


def machine() -> str:
    import os

    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.reliability",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="every probe small (make test)")
    ap.add_argument("--only", action="append", metavar="WORD",
                    help="only the probes whose key has WORD (can, mavlink, fuzz, tests, "
                         "failsafe, soak)")
    ap.add_argument("--out", default="runs/reliability", help="folder for the table and soak")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    rows = campaign(args.quick, out, args.only)
    text = table(rows)
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    print(f"\nreliability campaign ({'quick' if args.quick else 'full'}), {stamp}, {machine()}, "
          f"{time.monotonic() - t0:.0f} s\n")
    print(text)
    for r in rows:
        if r.note:
            print(f"  {r.probe}: {r.note}")
    (out / "reliability.md").write_text(text + "\n")
    (out / "reliability.json").write_text(json.dumps(
        {"date": stamp, "machine": machine(), "quick": args.quick,
         "rows": [asdict(r) for r in rows]}, indent=2) + "\n")
    return 0 if rows and all(r.verdict in ("pass", "skipped") for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
