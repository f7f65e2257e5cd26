"""The C side builds cleanly and its own unit test passes.

* every hand-written and generated C file compiles with ``-std=c11 -Wall -Wextra -Werror`` for
  the host (gcc) and for Cortex-M4 (arm-none-eabi-gcc, skipped with the reason where absent);
* tork_e2e.[ch] use only freestanding headers and define no data objects (no globals);
* protocol/c/test_tork_e2e.c (golden frames, counters, exhaustive bit flips) passes.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from hil.protocol_tools import cbuild

C_DIR = cbuild.C_DIR
SOURCES = {
    "tork_e2e.c": C_DIR / "tork_e2e.c",
    "generated tork.c": cbuild.CAN_GEN_DIR / "tork.c",
    "harness": cbuild.HARNESS_DIR / "tork_harness.c",
    "C unit test": C_DIR / "test_tork_e2e.c",
}
ARM = shutil.which("arm-none-eabi-gcc")


def _mavlink_user(tmp_path: Path) -> Path:
    src = tmp_path / "uses_mavlink.c"
    src.write_text(
        '#include "tork_mavlink.h"\n'
        "int tork_pack_tick(uint8_t *buf);\n"
        "int tork_pack_tick(uint8_t *buf) {\n"
        "    mavlink_message_t msg;\n"
        "    float c[16] = {0};\n"
        "    (void)mavlink_msg_hil_actuator_controls_pack(1, 1, &msg, 1u, c, 0, 1u);\n"
        "    (void)mavlink_msg_tork_hil_tick_pack(1, 25, &msg, 10000u, 1u, 1u);\n"
        "    return (int)mavlink_msg_to_send_buffer(buf, &msg);\n"
        "}\n")
    return src


@pytest.mark.parametrize("name", list(SOURCES))
def test_host_build_is_warning_free(name, tmp_path):
    proc = cbuild.compile_object(SOURCES[name], tmp_path / "out.o")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""


def test_mavlink_headers_build_through_the_wrapper(tmp_path):
    proc = cbuild.compile_object(_mavlink_user(tmp_path), tmp_path / "m.o")
    assert proc.returncode == 0, proc.stderr


def test_mavlink_headers_warn_without_the_wrapper(tmp_path):
    """Why tork_mavlink.h exists: the raw generated headers fail -Werror on this gcc."""
    src = _mavlink_user(tmp_path)
    src.write_text(src.read_text().replace('"tork_mavlink.h"', '"tork/mavlink.h"'))
    proc = cbuild.compile_object(src, tmp_path / "m.o")
    assert proc.returncode != 0 and "address-of-packed-member" in proc.stderr


@pytest.mark.skipif(ARM is None, reason="arm-none-eabi-gcc missing (apt-get install "
                    "gcc-arm-none-eabi libnewlib-arm-none-eabi)")
@pytest.mark.parametrize("name", ["tork_e2e.c", "generated tork.c", "mavlink"])
def test_cortex_m4_build_is_warning_free(name, tmp_path):
    src = _mavlink_user(tmp_path) if name == "mavlink" else SOURCES[name]
    flags = cbuild.ARM_FLAGS + (("-ffreestanding",) if name == "tork_e2e.c" else ())
    proc = cbuild.compile_object(src, tmp_path / "arm.o", compiler="arm-none-eabi-gcc",
                                 extra_flags=flags)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""


def test_e2e_c_uses_only_freestanding_headers():
    allowed = {"stdbool.h", "stddef.h", "stdint.h", "tork_e2e.h"}
    for path in (C_DIR / "tork_e2e.h", C_DIR / "tork_e2e.c"):
        includes = set(re.findall(r'#include\s+[<"]([^>"]+)[>"]', path.read_text()))
        assert includes <= allowed, (path.name, includes - allowed)
        assert "malloc" not in path.read_text()


def test_e2e_c_defines_no_data_objects(tmp_path):
    obj = tmp_path / "e2e.o"
    assert cbuild.compile_object(C_DIR / "tork_e2e.c", obj).returncode == 0
    symbols = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True).stdout
    kinds = {line.split()[-2] for line in symbols.splitlines() if len(line.split()) == 3}
    assert kinds <= {"T", "t"}, symbols  # text only: no .data, .bss, .rodata, common


def test_c_unit_test_passes():
    exe = cbuild.build_c_unit_test()
    proc = subprocess.run([str(exe)], capture_output=True, text=True, check=False, timeout=60)
    assert proc.returncode == 0, proc.stdout
    groups = dict(re.findall(r"^(\w+): (\d+) passed, 0 failed$", proc.stdout, flags=re.M))
    assert set(groups) == {"crc_reference", "golden_frames", "counters", "bit_flips"}
    total = re.search(r"^(\d+) passed, (\d+) failed$", proc.stdout, flags=re.M)
    assert total is not None and total.group(2) == "0"
    assert int(total.group(1)) == sum(int(n) for n in groups.values()) >= 250
