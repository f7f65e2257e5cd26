"""Coverage-guided fuzzing of the C decoders and ap_step (issue 14): builds the libFuzzer
harnesses of this folder with clang, ASan and UBSan (every UBSan finding fatal) into
build/fuzz/, and runs each on its corpus (tests/fuzz_corpus/<harness>/, the seeds kept in git;
new finds go to build/fuzz/corpus/<harness>/, not into the checkout).

    .venv/bin/python firmware_c/fuzz/run.py --runs 1000000     # make fuzz: >= 10^6 each
    .venv/bin/python firmware_c/fuzz/run.py --seconds 3        # the smoke of make test

Harnesses: fuzz_e2e (E2E receive), fuzz_can_unpack (the generated CAN unpackers),
fuzz_mavlink (the generated MAVLink parser), fuzz_ap_step (the autopilot tick, double build).
Prints one line per harness (executions, time, result); exit 1 when one crashed (its
reproducer is in build/fuzz/crash-*), 2 when clang is missing.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = ROOT / "firmware_c" / "fuzz"
OUT = ROOT / "build" / "fuzz"
CORPUS = ROOT / "tests" / "fuzz_corpus"
SRC = ROOT / "firmware_c" / "src"
GEN = ROOT / "firmware_c" / "generated"
PROTO_C = ROOT / "protocol" / "c"
PROTO_GEN = ROOT / "protocol" / "generated" / "c"
FLAGS = ["-g", "-O1", "-std=c11", "-fsanitize=fuzzer,address,undefined",
         "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"]
HARNESSES: dict[str, tuple[list[str], list[Path]]] = {
    "fuzz_e2e": ([f"-I{PROTO_C}"], [PROTO_C / "tork_e2e.c"]),
    "fuzz_can_unpack": ([f"-I{PROTO_GEN / 'can'}"], [PROTO_GEN / "can" / "tork.c"]),
    "fuzz_mavlink": ([f"-I{PROTO_C}", f"-I{PROTO_GEN / 'mavlink'}"], []),
    "fuzz_ap_step": ([f"-I{SRC}", f"-I{SRC / 'control'}", f"-I{GEN}", "-DAP_SCALAR_DOUBLE"],
                     [*(SRC / f"ap_{n}.c" for n in ("autopilot", "fix", "math", "mixer",
                                                    "reference")),
                      *sorted((SRC / "control").glob("*.c")),
                      GEN / "ap_registry.c", GEN / "ap_defaults_table_7_2.c"]),
}


def build(name: str, cc: str) -> Path:
    """The harness binary, rebuilt when a source is newer."""
    incs, srcs = HARNESSES[name]
    srcs = [HERE / f"{name}.c", *srcs]
    exe = OUT / name
    if exe.exists() and all(s.stat().st_mtime < exe.stat().st_mtime for s in srcs):
        return exe
    OUT.mkdir(parents=True, exist_ok=True)
    subprocess.run([cc, *FLAGS, *incs, *map(str, srcs), "-lm", "-o", str(exe)], check=True)
    return exe


def run(name: str, exe: Path, runs: int | None, seconds: float | None) -> tuple[bool, str]:
    """Run one harness; (ok, one line)."""
    work = OUT / "corpus" / name
    work.mkdir(parents=True, exist_ok=True)
    args = [str(exe), str(work), str(CORPUS / name), f"-artifact_prefix={OUT}/crash-{name}-",
            "-print_final_stats=1", "-max_len=1024"]
    if runs is not None:
        args.append(f"-runs={runs}")
    if seconds is not None:
        args.append(f"-max_total_time={max(1, round(seconds))}")
    p = subprocess.run(args, capture_output=True, text=True)
    execs = re.search(r"stat::number_of_executed_units:\s*(\d+)", p.stderr)
    secs = re.search(r"Done (\d+) runs in (\d+) second", p.stderr)
    n = int(execs.group(1)) if execs else 0
    t = f"{secs.group(2)} s" if secs else "?"
    ok = p.returncode == 0
    tail = "" if ok else " CRASH: " + " | ".join(p.stderr.strip().splitlines()[-3:])
    return ok, f"{name:18s} {n:>10d} executions  {t:>6s}  {'ok' if ok else 'FAILED'}{tail}"


#: fuzz_can_unpack's selector (input byte 0) -> frame, in the harness's switch order
CAN_ORDER = ("SIM_Tick", "AP_FinCmd", "AP_ThrusterCmd", "NAV_Attitude", "NAV_Rates",
             "NAV_Velocity", "NAV_Depth", "NAV_Position", "FIN_Feedback", "THR_Feedback",
             "AP_Status", "FIN_Status", "THR_Status", "NAV_Status", "SIM_Status")


def seed_corpus() -> int:
    """Write the seed corpus (tests/fuzz_corpus/): frames of Table 7.2's first ticks as the
    link sends them (the golden vectors' inputs through the Python codecs); returns how many."""
    import struct

    import numpy as np

    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    from protocol import mavlink_codec as mc
    from protocol.can_codec import default_codec
    from protocol.messages import Attitude, BodyVelocity, Depth, PlantSample, Position, Rates, Tick

    vec = np.fromfile(ROOT / "tests" / "vectors" / "table_7_2.f64").reshape(-1, 28)
    codec, seeds = default_codec(), {h: [] for h in HARNESSES}
    plant, ap = mc.MavlinkEncoder(*mc.PLANT_ID), mc.MavlinkEncoder(*mc.AUTOPILOT_ID)
    for k in (0, 1, 500, 1500, 6000, 12000):
        r = vec[k]
        s = PlantSample(Tick(k, float(r[0]), 0), Attitude(*r[4:7]), Rates(*r[10:13]),
                        BodyVelocity(*r[7:10]), Depth(float(r[3])), Position(*r[1:3]))
        msgs = [s.tick, s.attitude, s.rates, s.velocity, s.depth, s.position]
        for m in msgs:
            info = codec.info(type(m))
            f0, f1 = codec.encode(m, k % 16)[1], codec.encode(m, (k + 1) % 16)[1]
            seeds["fuzz_e2e"].append(struct.pack("<H", info.data_id) + bytes([8]) + f0
                                     + bytes([8]) + f1)
            seeds["fuzz_can_unpack"].append(bytes([CAN_ORDER.index(info.name)]) + f0)
        seeds["fuzz_mavlink"].append(plant.sample(s) + ap.command(
            mc.HilCommand(float(r[0]), float(r[17]), float(r[18]), float(r[19]), float(r[20]))))
        ticks = b"".join(struct.pack("<17d", *vec[j, :17]) + b"\x01" for j in range(k, k + 8))
        seeds["fuzz_ap_step"].append(ticks)
    n = 0
    for name, items in seeds.items():
        d = CORPUS / name
        d.mkdir(parents=True, exist_ok=True)
        for i, data in enumerate(items):
            (d / f"seed-{i:02d}").write_bytes(data)
            n += 1
    return n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=None, help="executions per harness")
    ap.add_argument("--seconds", type=float, default=None, help="time per harness")
    ap.add_argument("--only", action="append", choices=sorted(HARNESSES))
    ap.add_argument("--seed", action="store_true", help="write the seed corpus and exit")
    args = ap.parse_args(argv)
    if args.seed:
        print(f"fuzz: {seed_corpus()} seeds in {CORPUS}")
        return 0
    cc = shutil.which("clang")
    if cc is None:
        print("fuzz: clang missing (apt-get install clang libclang-rt-14-dev)", file=sys.stderr)
        return 2
    ok = True
    for name in args.only or HARNESSES:
        good, line = run(name, build(name, cc), args.runs, args.seconds)
        print(line, flush=True)
        ok &= good
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
