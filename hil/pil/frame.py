"""The processor-in-the-loop link's frames, written down once: this table gives the Python
``struct`` layouts (little-endian, no padding) and the C header of the PIL image
(firmware_c/pil/ap_pil_frame.h, written by firmware_c/tools/gen_pil_frame.py), whose
``_Static_assert``s pin every offset and size on whatever compiler builds it (arm-none-eabi-gcc
for the image; tests/test_pil_frame.py compiles the same header with the host's gcc).

Every field is 4 bytes (``u32``, ``i32``, or ``s``: the variant's ap_scalar_t, IEEE binary32
for float, Q16.16 in an int32 for fixed), in this order, so no compiler pads them. Over the two
semihosting pipes (hil/pil/target.py; the image: firmware_c/pil/pil_main.c):

    host -> target  SETUP, then the ap_params_t bytes (hil.cbinding.fill_params; the
                    layout of ap_params_t is checked equal on both sides by the same test)
    target -> host  HELLO (sizes, FPSCR, the SysTick calibration, ap_params_check's status)
    host -> target  INPUT (one command: STEP, RESET, FAILSAFE, CLEAR_FAILSAFE,
                    SET_REFERENCE, CLEAR_REFERENCE or STOP)
    target -> host  OUTPUT (one record per INPUT; after STOP the image exits)

Pure data: no I/O here.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

MAGIC = 0x4C50544B  # "TKPL" little-endian
VERSION = 1
#: ap_scalar_t per variant: (the variant's code in SETUP/HELLO, the struct code of a scalar)
VARIANTS = {"float": (1, "f"), "fixed": (2, "i")}
#: INPUT.cmd
#: SET_REFERENCE: ap_set_reference(state[0] = u_d, state[1] = depth_d, state[2] = psi_d), a
#: value not finite answered BAD_COMMAND; CLEAR_REFERENCE: ap_clear_reference (the ground
#: station's set point per tick: waypoints, ALT_HOLD; autopilot/gcs/vehicle.py)
COMMANDS = {"STEP": 1, "RESET": 2, "FAILSAFE": 3, "CLEAR_FAILSAFE": 4, "STOP": 5,
            "SET_REFERENCE": 6, "CLEAR_REFERENCE": 7}
#: OUTPUT.status and HELLO.status (0: fine; HELLO also carries ap_params_check's code)
STATUS = {"OK": 0, "BAD_COMMAND": 1, "BAD_SEQUENCE": 2, "BAD_SETUP": 3}
#: OUTPUT.tm_flags: bit -> the telemetry's flag (ap_telemetry_t's bools)
FLAGS = ("saturated_surge", "saturated_roll", "saturated_depth", "saturated_heading",
         "limited_x_prop_up", "limited_x_prop_down", "limited_delta_s_up",
         "limited_delta_s_down")

Field = tuple[str, str, int]  # name, kind (u32 / i32 / s), count

SETUP: tuple[Field, ...] = (
    ("magic", "u32", 1),
    ("version", "u32", 1),
    ("variant", "u32", 1),          # VARIANTS' code of the host's params
    ("sizeof_params", "u32", 1),    # the bytes of ap_params_t that follow
)

HELLO: tuple[Field, ...] = (
    ("magic", "u32", 1),
    ("version", "u32", 1),
    ("variant", "u32", 1),          # the image's
    ("sizeof_params", "u32", 1),    # the image's sizeof(ap_params_t)
    ("sizeof_input", "u32", 1),
    ("sizeof_output", "u32", 1),
    ("status", "i32", 1),           # STATUS, or ap_params_check's code (AP_OK = 0)
    ("fpscr", "u32", 1),            # FPSCR at start (float image; 0 without an FPU)
    ("cal_instructions", "u32", 1),  # the calibration loop's instructions ...
    ("cal_ticks", "u32", 1),        # ... and the SysTick ticks they took
    ("empty_ticks", "u32", 1),      # two SysTick reads around nothing
)

INPUT: tuple[Field, ...] = (
    ("seq", "u32", 1),              # 0, 1, 2 ...: echoed in OUTPUT
    ("cmd", "u32", 1),              # COMMANDS
    ("arg", "i32", 1),              # FAILSAFE: the cause (AP_FAILSAFE_*)
    ("has_measured", "u32", 1),     # ap_input_t.has_measured
    ("t_s", "s", 1),                # ap_input_t.t_s
    ("state", "s", 12),             # ap_input_t.state, x y z phi theta psi u v w p q r
    ("measured", "s", 4),           # ap_input_t.measured, X_prop K_prop delta_s delta_r
)

OUTPUT: tuple[Field, ...] = (
    ("seq", "u32", 1),
    ("status", "u32", 1),           # STATUS
    ("mode", "i32", 1),             # ap_state_t.mode, failsafe_cause, ticks, restarts
    ("failsafe_cause", "i32", 1),
    ("ticks", "u32", 1),
    ("restarts", "u32", 1),
    ("nan_count", "u32", 1),        # ap_nan_count
    ("instructions", "u32", 1),     # of this ap_step (SysTick under -icount, calibrated)
    ("systick_ticks", "u32", 1),    # the raw SysTick ticks of it (empty_ticks not removed)
    ("out", "s", 4),                # X_prop K_prop delta_s delta_r
    ("fins", "s", 4),               # upper lower port stbd (ap_mix)
    ("tm_t_s", "s", 1),             # ap_telemetry_t
    ("tm_u_ref", "s", 1),
    ("tm_u_ref_dot", "s", 1),
    ("tm_depth_ref", "s", 1),
    ("tm_psi_ref", "s", 1),
    ("tm_theta_d", "s", 1),
    ("tm_sigma", "s", 1),
    ("tm_inputs", "s", 4),
    ("tm_segment", "u32", 1),
    ("tm_depth_mode", "i32", 1),
    ("tm_flags", "u32", 1),         # FLAGS, bit i = FLAGS[i]
)

FRAMES = {"setup": SETUP, "hello": HELLO, "input": INPUT, "output": OUTPUT}
_CODES = {"u32": "I", "i32": "i"}


@dataclass(frozen=True)
class Layout:
    """One frame's layout for one variant: ``struct`` plus (name -> (offset, count))."""

    name: str
    fields: tuple[Field, ...]
    st: struct.Struct
    offsets: dict[str, tuple[int, int]]

    @property
    def size(self) -> int:
        return self.st.size

    def pack(self, values: dict[str, object]) -> bytes:
        flat: list[object] = []
        for name, _, count in self.fields:
            v = values[name]
            flat.extend(v if count > 1 else (v,))  # type: ignore[arg-type]
        return self.st.pack(*flat)

    def unpack(self, data: bytes) -> dict[str, object]:
        flat = self.st.unpack(data)
        out: dict[str, object] = {}
        i = 0
        for name, _, count in self.fields:
            out[name] = flat[i] if count == 1 else flat[i:i + count]
            i += count
        return out


def layout(frame: str, variant: str) -> Layout:
    """The layout of ``frame`` (setup, hello, input, output) in ``variant`` (float, fixed)."""
    scalar = VARIANTS[variant][1]
    fields = FRAMES[frame]
    fmt, offsets, offset = "<", {}, 0
    for name, kind, count in fields:
        fmt += (f"{count}" if count > 1 else "") + (scalar if kind == "s" else _CODES[kind])
        offsets[name] = (offset, count)
        offset += 4 * count
    st = struct.Struct(fmt)
    assert st.size == offset  # 4-byte fields only: no padding
    return Layout(frame, fields, st, offsets)


# --- the C header ---------------------------------------------------------------------------

_CTYPES = {"u32": "uint32_t", "i32": "int32_t", "s": "ap_scalar_t"}
BANNER = ("/* GENERATED by firmware_c/tools/gen_pil_frame.py from hil/pil/frame.py: do not "
          "edit. */")


def c_header() -> str:
    """firmware_c/pil/ap_pil_frame.h: the frames as C structs, with a static assertion of
    every offset and size (the same numbers as :func:`layout`)."""
    lines = [BANNER, "/*", " * ap_pil_frame.h - the processor-in-the-loop link's frames "
             "(hil/pil/frame.py has the", " * protocol). Every field is 4 bytes; the "
             "assertions fail the build of any compiler", " * that would lay them out "
             "otherwise.", " */", "#ifndef AP_PIL_FRAME_H", "#define AP_PIL_FRAME_H", "",
             "#include <stddef.h>", "#include <stdint.h>", "", '#include "ap_scalar.h"', "",
             f"#define AP_PIL_MAGIC 0x{MAGIC:08X}U", f"#define AP_PIL_VERSION {VERSION}U"]
    for name, (code, _) in VARIANTS.items():
        lines.append(f"#define AP_PIL_VARIANT_{name.upper()} {code}U")
    for name, code in COMMANDS.items():
        lines.append(f"#define AP_PIL_CMD_{name} {code}U")
    for name, code in STATUS.items():
        lines.append(f"#define AP_PIL_STATUS_{name} {code}")
    for bit, name in enumerate(FLAGS):
        lines.append(f"#define AP_PIL_FLAG_{name.upper()} (1UL << {bit}U)")
    lines += ["", "_Static_assert(sizeof(ap_scalar_t) == 4U, "
              "\"the PIL frames carry 4-byte scalars (float, fixed)\");"]
    for frame, fields in FRAMES.items():
        lay = layout(frame, "fixed")
        tname = f"ap_pil_{frame}_t"
        lines += ["", "typedef struct {"]
        for name, kind, count in fields:
            dim = f"[{count}]" if count > 1 else ""
            lines.append(f"    {_CTYPES[kind]} {name}{dim};")
        lines.append(f"}} {tname};")
        lines.append(f"_Static_assert(sizeof({tname}) == {lay.size}U, \"{tname} size\");")
        for name, (offset, _) in lay.offsets.items():
            lines.append(f"_Static_assert(offsetof({tname}, {name}) == {offset}U, "
                         f"\"{tname}.{name}\");")
    lines += ["", "#endif /* AP_PIL_FRAME_H */", ""]
    return "\n".join(lines)
