"""The Cortex-M4 builds (arm-none-eabi-gcc, -Werror): float with the FPU
(-mfloat-abi=hard -mfpu=fpv4-sp-d16), fixed point with -mfloat-abi=soft. Budgets: text of the
linked image <= 32 KiB, worst-case stack of ap_step <= 1 KiB (firmware_c/tools/
target_report.py: the call graph of the linked image, frames from the disassembly, checked
against -fstack-usage). The fixed build references no libm, no soft-float routine and no FPU
instruction: only libgcc's 64-bit integer division; the float image no libm either."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "firmware_c" / "tools"))

import fwbuild  # noqa: E402
import target_report  # noqa: E402

TEXT_BUDGET = 32 * 1024
STACK_BUDGET = 1024
pytestmark = pytest.mark.skipif(
    not (fwbuild.have("arm-none-eabi-gcc") and fwbuild.have("cmake")),
    reason="arm-none-eabi-gcc missing (apt-get install gcc-arm-none-eabi "
           "libnewlib-arm-none-eabi)")


@pytest.fixture(scope="module")
def report():
    path, build = fwbuild.build_tree("arm")
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    assert "warning" not in (build.stdout + build.stderr).lower()
    return target_report.report(path)


@pytest.mark.parametrize("variant", target_report.VARIANTS)
def test_size_and_stack_in_budget(report, variant):
    r = report[variant]
    print(variant, r["image"], r["stack_bytes"], r["stack_path"])
    assert 0 < r["image"]["text"] <= TEXT_BUDGET
    assert 0 < r["library"]["text"] <= TEXT_BUDGET
    assert r["library"]["data"] == 0 and r["library"]["bss"] == 0  # no state in globals
    assert 0 < r["stack_bytes"] <= STACK_BUDGET
    assert r["stack_path"][0] == "ap_step" and len(r["stack_path"]) >= 3
    assert r["su_problems"] == []  # every frame static and no larger than the disassembly's
    assert r["stack_frames"]["ap_step"] >= r["su_ap_step"] > 0


def test_fixed_build_needs_no_libm_no_soft_float_no_fpu(report):
    r = report["fixed"]
    assert set(r["library_external_symbols"]) <= target_report.FIXED_ALLOWED_UNDEFINED
    assert r["image_libm_symbols"] == [] and r["image_soft_float_symbols"] == []
    assert r["image_vfp_instructions"] == 0 and not r["image_fp_arch"]


def test_float_build_uses_the_fpu_and_no_libm(report):
    """Negative control for the checks above: the float build does show FPU use; and its sin,
    cos, tanh and fmod are src/ap_math.c, so the image has no libm (it had newlib's sinf,
    cosf, tanhf, fmodf), and single precision runs in hardware (no __aeabi_d*, no double)."""
    r = report["float"]
    assert r["image_vfp_instructions"] > 100 and r["image_fp_arch"]
    assert r["image_libm_symbols"] == []
    assert r["image_soft_float_symbols"] == []


def test_the_stack_analysis_refuses_what_it_cannot_bound():
    funcs = {"ap_step": [("push", "{r4, lr}"), ("blx", "r3")]}
    with pytest.raises(ValueError, match="indirect"):
        target_report.stack_depth(funcs, "ap_step")
    funcs = {"ap_step": [("push", "{r4, lr}"), ("bl", "8000 <f>")],
             "f": [("sub", "sp, #16"), ("bl", "8000 <ap_step>")]}
    with pytest.raises(ValueError, match="recursion"):
        target_report.stack_depth(funcs, "ap_step")
    funcs = {"ap_step": [("push", "{r4-r7, lr}"), ("vpush", "{d8-d9}"), ("sub", "sp, #24"),
                         ("bl", "8000 <f>")], "f": [("push", "{r3, lr}")]}
    assert target_report.stack_depth(funcs, "ap_step")[0] == 20 + 16 + 24 + 8
