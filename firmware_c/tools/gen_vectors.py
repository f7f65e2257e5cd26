"""Golden vectors of the C/Python mirror: the Table 7.2 mission flown in process with the
Python autopilot over the CAN link's codecs, with the actuator feedback a real node sends,
recorded tick by tick (STYLE.md habit 8).

    .venv/bin/python firmware_c/tools/gen_vectors.py          # write tests/vectors/
    .venv/bin/python firmware_c/tools/gen_vectors.py --check  # exit 1 if stale

Each vector set is two files in tests/vectors/: ``<name>.txt``, a text header of ``key value``
lines (format, scenario, controllers, rate, rows, cols, the data file's sha256, then one
``col <name>`` line per column), and ``<name>.f64``, rows x cols little-endian float64, row
major. Both pytest (tests/test_firmware_parity.py) and the C tests (firmware_c/tests/ap_test.c)
read them. Columns per tick k:

    t_s                     the time the autopilot was given (the decoded tick time)
    x .. r                  the 12 states the autopilot saw: the plant's sensors put through
                            the TORK CAN codecs (hil/links.py make_quantizing_link("can"):
                            1 mm, 1 mm/s, 0.01 deg, 0.01 deg/s), as over any CAN transport
    fb_x_prop fb_k_prop fb_delta_s fb_delta_r    the actuator feedback it was given
                            (``measured`` of Autopilot.step_values): the plant's actuators as
                            its node sends them on the same wire, THR_Feedback and FIN_Feedback
                            on their DBC cycle (20 ms: every second tick, held between), through
                            the CAN codec (0.001 N, 0.0001 N m, 0.01 deg), the fins unmixed
                            (protocol.mixer.unmix_angles): what the autopilot's node holds
                            (Wire.measured)
    x_prop k_prop delta_s delta_r        its outputs
    u_ref u_ref_dot depth_ref psi_ref theta_d sigma      its telemetry
    flags                   segment + 16 depth_mode + 64 sat_surge + 128 sat_roll
                            + 256 sat_depth + 512 sat_heading + 1024 lim_x_prop_up
                            + 2048 lim_x_prop_down + 4096 lim_delta_s_up
                            + 8192 lim_delta_s_down (an exact integer; lim_*: Telemetry.limited)

Sets: ``table_7_2`` (the Table 7.1 controllers, 180 s) and ``table_7_2_alternatives`` (surge p,
depth cascaded_pid, heading cascaded together, the first 60 s: the ramp, the 5 m depth step and
the 60 deg turn). The recording is checked on the spot: a fresh Python Autopilot fed the
recorded inputs (states and feedback) must give the run's commands bit for bit. The loop is
hil/inproc.py's (plant sensors and actuators at t_k, the autopilot, the command through the
link, the plant advanced), with the feedback the autopilot's node decoded from the plant
node's frames (``Wire.measured``), as ``hil run --transport inproc --quantize can`` feeds it.

Why the CAN link (docs/numerics.md, "The golden vectors and the plant's libm"): the plant calls
libm at run time (sin, cos, expm1), whose builds differ in the last bit, but the autopilot
sees its inputs on the CAN grid, and its sin, cos and tanh are deterministic
(autopilot/controllers/detmath.py). A last-bit difference in the plant changes a vector only
where it moves a sensed value across a quantization boundary: measured against glibc's
non-FMA build, the expected number of such flips per regeneration is 2.7e-13, and below 5e-7
even if every sensed value differed in its last bit at every tick (the derivation is there).
"""

from __future__ import annotations

import argparse
import hashlib
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from autopilot import Autopilot  # noqa: E402
from hil.links import make_quantizing_link  # noqa: E402
from hil.scenario import Scenario, load_scenario  # noqa: E402
from plant_server.plant import Plant  # noqa: E402

VECTORS_DIR = ROOT / "tests" / "vectors"
SCENARIO = ROOT / "hil" / "scenarios" / "table_7_2.toml"
FORMAT = "ap-vectors 2"
STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
MEASURED = ("fb_x_prop", "fb_k_prop", "fb_delta_s", "fb_delta_r")
OUTPUTS = ("x_prop", "k_prop", "delta_s", "delta_r")
TELEMETRY = ("u_ref", "u_ref_dot", "depth_ref", "psi_ref", "theta_d", "sigma")
COLUMNS = ("t_s", *STATES, *MEASURED, *OUTPUTS, *TELEMETRY, "flags")
#: flag -> (its bit's shift, its value count); Telemetry.limited's keys with "lim_"
FLAG_BITS = {"segment": (0, 16), "depth_mode": (4, 4), "sat_surge": (6, 2),
             "sat_roll": (7, 2), "sat_depth": (8, 2), "sat_heading": (9, 2),
             "lim_x_prop_up": (10, 2), "lim_x_prop_down": (11, 2), "lim_delta_s_up": (12, 2),
             "lim_delta_s_down": (13, 2)}
LIMITED = ("x_prop_up", "x_prop_down", "delta_s_up", "delta_s_down")
ALTERNATIVES = {"surge": "p", "depth": "cascaded_pid", "heading": "cascaded"}
SETS = {"table_7_2": ({}, None), "table_7_2_alternatives": (ALTERNATIVES, 60.0)}
#: the codecs every tick goes through, both ways (make_quantizing_link)
LINK = "can"


def flags_of(tm) -> int:
    sat, lim = tm.saturated, tm.limited
    return (tm.segment + 16 * tm.depth_mode + 64 * sat["surge"] + 128 * sat["roll"]
            + 256 * sat["depth"] + 512 * sat["heading"] + 1024 * lim["x_prop_up"]
            + 2048 * lim["x_prop_down"] + 4096 * lim["delta_s_up"]
            + 8192 * lim["delta_s_down"])


def unpack_flags(flags: np.ndarray) -> dict[str, np.ndarray]:
    f = flags.astype(np.int64)
    return {name: (f >> shift) % count for name, (shift, count) in FLAG_BITS.items()}


def scenario_for(name: str) -> Scenario:
    choices, duration = SETS[name]
    sc = load_scenario(SCENARIO).with_controllers(**choices)
    return replace(sc, duration_s=duration) if duration else sc


Seen = tuple[float, list[float], list[float]]  # t_k, the 12 states, measured


def replay(sc: Scenario, seen: list[Seen]) -> np.ndarray:
    """rows x len(COLUMNS): the inputs (t_k, the 12 states, the feedback) through a fresh
    Python Autopilot, with its outputs and telemetry."""
    ap = Autopilot(sc.autopilot, sc.schedule)
    rows = np.empty((len(seen), len(COLUMNS)))
    for k, (t_k, state, measured) in enumerate(seen):
        out = ap.step_values(t_k, state, measured)
        tm = ap.telemetry
        rows[k] = (t_k, *state, *measured, *out, tm.u_ref, tm.u_ref_dot, tm.depth_ref,
                   tm.psi_ref, tm.theta_d, tm.sigma, flags_of(tm))
    return rows


def fly(sc: Scenario, feedback: bool = True) -> tuple[list[Seen], np.ndarray, np.ndarray]:
    """Fly ``sc`` in process over the CAN link: (what the autopilot was given, its commands,
    the plant's states t_0 .. t_n); ``feedback`` False: ``measured`` None (recorded as NaN).
    The feedback is the wire's own (:meth:`hil.links.Wire.measured`: the plant node's
    THR_Feedback and FIN_Feedback frames as the autopilot's node decoded them)."""
    link = make_quantizing_link(LINK, sc)
    ap = Autopilot(sc.autopilot, sc.schedule)
    plant = Plant(sc.initial_state, options=sc.plant)
    dt = 1.0 / sc.autopilot.rate_hz
    n = int(round(sc.duration_s / dt))
    seen: list[Seen] = []
    cmds: list[tuple[float, float, float, float]] = []
    states = [plant.state]
    to_autopilot, to_plant, measured_of = link.to_autopilot, link.to_plant, link.measured
    step, command, advance, isfinite = ap.step_values, plant.command, plant.advance, math.isfinite
    no_feedback = [math.nan] * 4
    for k in range(n):
        t_seen, state = to_autopilot(k, k * dt, plant)  # a fresh list (AutopilotNode.state)
        measured = measured_of() if feedback else None  # a fresh list too
        gamma = step(t_seen, state, measured)
        command(to_plant(gamma))
        advance(dt)
        seen.append((t_seen, state, measured if feedback else list(no_feedback)))
        cmds.append(gamma)
        states.append(plant.state)
        if not all(map(isfinite, plant.state)):
            raise RuntimeError(f"the mission did not complete: non-finite state at tick {k}")
    return seen, np.array(cmds, dtype=float).reshape(n, 4), np.array(states, dtype=float)


#: set name -> (sha256 of the plant's states t_0 .. t_n, sha256 of repr(what the autopilot was
#: given)) of each set :func:`render` flew in this process: tests/test_generated.py reads them
#: after ``hil.generated --check`` to compare the flights of two environments without flying
#: them again
FLIGHT_DIGESTS: dict[str, tuple[str, str]] = {}


def record(sc: Scenario, key: str | None = None) -> np.ndarray:
    """rows x len(COLUMNS): fly ``sc`` in process with feedback, then replay the inputs through
    a fresh Python Autopilot for the telemetry (checked against the run's commands);
    ``key``: keep the flight's digests in :data:`FLIGHT_DIGESTS` under it."""
    seen, cmds, states = fly(sc)
    if key is not None:
        FLIGHT_DIGESTS[key] = (hashlib.sha256(states.tobytes()).hexdigest(),
                               hashlib.sha256(repr(seen).encode()).hexdigest())
    rows = replay(sc, seen)
    c_out = COLUMNS.index("x_prop")
    for k in range(len(rows)):
        out = tuple(rows[k, c_out:c_out + 4])
        if out != tuple(cmds[k]):
            raise RuntimeError(f"replay differs from the run at tick {k}: {out} vs {cmds[k]}")
    if not np.all(np.isfinite(rows)):
        raise RuntimeError("non-finite value in the recording")
    return rows


def codes(sc: Scenario) -> dict[str, int]:
    from autopilot import registry

    return {axis: c.c_value for axis, c in registry.selected(sc.autopilot).items()
            if axis in registry.selector_axes()}


def render(name: str) -> tuple[str, bytes]:
    """The (header text, data bytes) of vector set ``name``."""
    sc = scenario_for(name)
    data = np.ascontiguousarray(record(sc, name), dtype="<f8").tobytes()
    rows = len(data) // (8 * len(COLUMNS))
    lines = [f"format {FORMAT}",
             "# recorded from the Python mirror by firmware_c/tools/gen_vectors.py: do not edit",
             f"scenario {SCENARIO.relative_to(ROOT)}",
             f"duration_s {sc.duration_s!r}",
             f"rate_hz {sc.autopilot.rate_hz!r}",
             f"link {LINK}"]
    for axis, code in codes(sc).items():
        lines.append(f"{axis} {getattr(sc.autopilot, axis)} {code}")
    lines += [f"rows {rows}", f"cols {len(COLUMNS)}", f"data {name}.f64",
              f"sha256 {hashlib.sha256(data).hexdigest()}"]
    lines += [f"col {c}" for c in COLUMNS]
    return "\n".join(lines) + "\n", data


def read_header(path: Path) -> dict[str, object]:
    head: dict[str, object] = {"cols": []}
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line or line.startswith("#"):
            continue
        key, _, value = line.partition(" ")
        if key == "col":
            head["cols"].append(value)
        elif key in ("rows", "cols"):
            head["n" + key] = int(value)
        elif key in ("surge", "depth", "heading"):
            choice, code = value.split()
            head[key] = (choice, int(code))
        else:
            head[key] = value
    return head


def load(name: str, directory: Path = VECTORS_DIR) -> tuple[dict[str, object], np.ndarray]:
    """(header, rows x cols array) of vector set ``name``; checks the sha256."""
    head = read_header(directory / f"{name}.txt")
    raw = (directory / str(head["data"])).read_bytes()
    if hashlib.sha256(raw).hexdigest() != head["sha256"]:
        raise ValueError(f"{name}: data does not match its header's sha256")
    if len(head["cols"]) != head["ncols"]:
        raise ValueError(f"{name}: {head['ncols']} columns announced, {len(head['cols'])} named")
    return head, np.frombuffer(raw, dtype="<f8").reshape(head["nrows"], head["ncols"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the vectors are stale")
    args = ap.parse_args(argv)
    stale = []
    for name in SETS:
        header, data = render(name)
        for path, content in ((VECTORS_DIR / f"{name}.txt", header.encode()),
                              (VECTORS_DIR / f"{name}.f64", data)):
            if not path.exists() or path.read_bytes() != content:
                stale.append(path)
                if not args.check:
                    path.parent.mkdir(parents=True, exist_ok=True)
                    path.write_bytes(content)
    for path in stale:
        print(f"{'stale' if args.check else 'wrote'}: {path.relative_to(ROOT)}")
    return 1 if (args.check and stale) else 0


if __name__ == "__main__":
    sys.exit(main())
