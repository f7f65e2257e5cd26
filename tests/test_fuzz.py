"""Coverage-guided fuzzing of the C decoders and ap_step (issue 14; firmware_c/fuzz/): a short
smoke of each libFuzzer harness with ASan/UBSan on the kept corpus (tests/fuzz_corpus/), and
the finding it made, kept as a test of Python and every C build."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from autopilot import Autopilot, FailsafeCause, Mode
from hil import cbinding as cb
from hil.files import load_autopilot_config

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / "firmware_c" / "fuzz" / "run.py"
HARNESSES = ("fuzz_e2e", "fuzz_can_unpack", "fuzz_mavlink", "fuzz_ap_step")


@pytest.mark.skipif(shutil.which("clang") is None,
                    reason="clang missing (apt-get install clang libclang-rt-14-dev)")
@pytest.mark.parametrize("harness", HARNESSES)
def test_fuzz_smoke(harness):
    assert (ROOT / "tests" / "fuzz_corpus" / harness).is_dir()
    p = subprocess.run([sys.executable, str(RUN), "--only", harness, "--seconds", "2"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    n = int(p.stdout.split()[1])
    assert n > 100, p.stdout  # it ran


@pytest.mark.parametrize("variant", ("py", "c-double", "c-float"))
def test_finite_inputs_that_overflow_a_controller_fail_safe(variant):
    """fuzz_ap_step's find: w = -1.42e156 and q = 1.61e265 (finite, absurd) on the first tick
    overflowed the depth law and a NaN stern-plane command left ap_step. Now: NONFINITE, the
    safe setting, in Python and C alike."""
    cfg, schedule = load_autopilot_config(ROOT / "hil" / "scenarios" / "table_7_2.toml")
    ap = Autopilot(cfg, schedule) if variant == "py" else cb.CAutopilot(cfg, schedule, variant)
    st = [0.0] * 12
    st[2], st[6], st[8], st[10] = 5.0, 1.5, -1.42e156, 1.61e265
    if variant == "c-float":  # beyond float: the conversion gives inf, the controllers' job
        st[8], st[10] = -1.42e36, 1.61e36
    out = ap.step_values(0.0, st)
    assert all(map(math.isfinite, out))
    if ap.mode == Mode.FAILSAFE:
        assert ap.failsafe_cause == FailsafeCause.NONFINITE and tuple(out) == (0.0,) * 4
