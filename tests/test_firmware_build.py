"""The firmware builds and its C tests pass: every numeric variant for the host with
-Wall -Wextra -Werror -pedantic (and more), ctest, the same under AddressSanitizer and
UndefinedBehaviorSanitizer, and cppcheck with the MISRA C 2012 addon clean but for the
deviations listed with their reasons in firmware_c/cppcheck/suppressions.txt.

The trees are build/firmware/{host,sanitize} (`make firmware` builds them first, so here the
build is a no-op and ctest runs again); from a clean tree these tests build them."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "firmware_c" / "tools"))

import fwbuild  # noqa: E402

VARIANTS = ("double", "float", "fixed")
TESTS = ("common", "fix", "reference", "mixer", "surge", "roll", "depth_switched",
         "depth_cascaded", "heading_sims", "heading_cascaded", "autopilot")
#: ap_math.h's test: the double and float builds only (fixed point has ap_fix, test_fix.c)
MATH_TESTS = {"double.math", "float.math"}
#: ap_guidance.h's test (LOS waypoint guidance): the double and float builds only
MATH_TESTS |= {"double.guidance", "float.guidance"}
pytestmark = pytest.mark.skipif(not (fwbuild.have("cmake") and fwbuild.have("ctest")),
                                reason="cmake/ctest not installed")


def _ctest_names(out: str) -> set[str]:
    return set(re.findall(r"Test\s+#\d+: (\S+) \.+\s+Passed", out))


@pytest.mark.slow
@pytest.mark.parametrize("tree", ["host", "sanitize"])
def test_every_variant_builds_and_passes_ctest(tree):
    path, build = fwbuild.build_tree(tree)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    assert "warning" not in (build.stdout + build.stderr).lower()
    run = fwbuild.ctest(path)
    assert run.returncode == 0, run.stdout[-4000:]
    names = _ctest_names(run.stdout)
    assert names == {f"{v}.{t}" for v in VARIANTS for t in TESTS} | MATH_TESTS, sorted(names)
    assert "100% tests passed" in run.stdout
    for v in VARIANTS:
        assert (path / f"libap_{v}.a").exists() and (path / f"libap_{v}.so").exists()


@pytest.mark.slow
def test_the_sanitizers_are_in_the_sanitize_build():
    """Negative control for the test above: that tree really is instrumented."""
    path, build = fwbuild.build_tree("sanitize", "test_autopilot_fixed")
    assert build.returncode == 0
    nm = fwbuild.run(["nm", str(path / "test_autopilot_fixed")]).stdout
    assert "__asan_" in nm and "__ubsan_" in nm
    host = fwbuild.run(["nm", str(fwbuild.BUILD / "host" / "test_autopilot_fixed")]).stdout
    assert "__asan_" not in host


@pytest.mark.slow
@pytest.mark.skipif(not fwbuild.have("cppcheck"),
                    reason="cppcheck missing (apt-get install cppcheck)")
def test_cppcheck_with_misra_is_clean():
    path, _ = fwbuild.build_tree("host", "ap_fixed")
    with fwbuild.locked():
        # the three variants side by side (cppcheck_double/_float/_fixed)
        proc = fwbuild.run(["cmake", "--build", str(path), "--target", "cppcheck", "-j", "3"])
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    for v in ("DOUBLE", "FLOAT", "FIXED"):
        assert f"cppcheck {v}: clean" in proc.stdout


@pytest.mark.skipif(not fwbuild.have("cppcheck"),
                    reason="cppcheck missing (apt-get install cppcheck)")
def test_cppcheck_misra_addon_runs_and_reports(tmp_path):
    """Negative control: without the suppressions the addon reports the listed deviations,
    and a seeded violation is found."""
    src = fwbuild.FIRMWARE / "src"
    cmd = ["cppcheck", "--std=c11", "--quiet", f"--addon={fwbuild.FIRMWARE}/cppcheck/misra.json",
           "-DAP_SCALAR_FIXED", f"-I{src}", f"-I{src}/control", str(src / "ap_reference.c")]
    out = fwbuild.run(cmd).stderr
    assert "misra-c2012-2.5" in out and "misra-c2012-8.7" in out
    bad = tmp_path / "bad.c"
    bad.write_text("int f(int x);\nint f(int x) { if (x) return 1; return x = 2; }\n")
    out = fwbuild.run(["cppcheck", "--quiet", f"--addon={fwbuild.FIRMWARE}/cppcheck/misra.json",
                       str(bad)]).stderr
    assert "misra-c2012-15.5" in out or "misra-c2012-13.4" in out, out


def test_every_suppression_has_its_reason():
    lines = (fwbuild.FIRMWARE / "cppcheck" / "suppressions.txt").read_text().splitlines()
    for i, line in enumerate(lines):
        if line and not line.startswith("#"):
            assert re.fullmatch(r"misra-c2012-\d+\.\d+(:\S+)?", line), line
            rule = line.split(":")[0].removeprefix("misra-c2012-")
            assert any(f"Rule {rule} " in c for c in lines[:i] if c.startswith("#")), line


@pytest.mark.slow
def test_the_library_has_no_globals_heap_or_recursion():
    """No object with static storage but const data (nm: nothing in .data or .bss of any
    library object), no heap, I/O or libm call, no function that calls itself."""
    path, build = fwbuild.build_tree("host")
    assert build.returncode == 0
    for v in VARIANTS:
        nm = fwbuild.run(["nm", str(path / f"libap_{v}.a")]).stdout
        storage = [line for line in nm.splitlines() if re.match(r"^\S+ [DdBbCG] ", line)]
        assert storage == [], (v, storage)
        assert re.search(r" [Rr] ap_defaults_table_7_2$", nm, flags=re.M)  # const: read-only
        undefined = set(re.findall(r"^\s+U (\w+)$", nm, flags=re.M))
        assert not undefined & {"malloc", "calloc", "realloc", "free", "printf", "fopen",
                                "time", "clock", "clock_gettime"}, v
        outside = {s for s in undefined if not s.startswith("ap_")}
        assert outside == set(), (v, outside)  # no libm: ap_math.c (double, float), ap_fix.c
        if v != "fixed":
            assert re.search(r" T ap_math_sin$", nm, flags=re.M), v
    # control: nm does show libm where it is used (test_math compares with libm)
    nm = fwbuild.run(["nm", str(path / "test_math_double")]).stdout
    assert {"tanh", "fmod"} <= set(re.findall(r"^\s+U (\w+?)(?:@\S*)?$", nm, flags=re.M))
    src = fwbuild.FIRMWARE / "src"
    for p in [*src.glob("*.c"), *(src / "control").glob("*.c")]:
        text = re.sub(r"/\*.*?\*/", "", p.read_text(), flags=re.S)
        for name, body in re.findall(r"^\w[\w \*]*?\b(\w+)\([^;{]*\)\s*\{(.*?)^\}", text,
                                     flags=re.S | re.M):
            assert not re.search(rf"\b{name}\s*\(", body), f"{p.name}: {name} recurses"
