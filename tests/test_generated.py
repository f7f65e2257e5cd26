"""`make check-generated` (hil/generated.py): every committed generated file is what its
generator makes now, under every OpenBLAS kernel (docs/numerics.md).

* ``python -m hil.generated --check`` passes in subprocesses under OPENBLAS_CORETYPE=Prescott,
  Haswell and the default kernel, and the control shows that those values do change LAPACK and
  BLAS results here (else the check under them would prove nothing);
* the whole check, golden vectors included, also passes under glibc's libm built without FMA
  (what a CPU without FMA gets), with its own control (sin, cos, tanh, expm1 differ) and a
  second one (the plant's trajectory differs: the vectors are the same because the autopilot
  sees its inputs on the CAN grid and computes with detmath, not because libm is);
* the autopilot's outputs (Python and C double) on the golden inputs are bit-identical under
  both libm builds and equal the stored ones;
* the check itself: a changed file is named with its generator and a diff, a missing file is
  named, ``--write`` repairs, bad options are refused.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hil import generated

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
#: OpenBLAS kernels and the CPU flags (/proc/cpuinfo) each needs: forcing a kernel the CPU
#: cannot run is an illegal instruction, not a test result
CORETYPES = {"Prescott": ("sse3",), "Haswell": ("avx2", "fma")}
#: glibc's libm without its FMA variants (glibc >= 2.33 names)
NO_FMA_LIBM = "glibc.cpu.hwcaps=-AVX2,-FMA"

BLAS_PROBE = """
import hashlib, numpy as np
rng = np.random.default_rng(1)
a, b = rng.standard_normal((6, 6)), rng.standard_normal((6, 3))
out = [a @ b, np.linalg.solve(a, b), np.linalg.lstsq(a, b, rcond=None)[0], np.linalg.inv(a)]
print(hashlib.sha256(b"".join(x.tobytes() for x in out)).hexdigest())
"""
LIBM_PROBE = """
import hashlib, math, random, struct
rng = random.Random(5)
xs = [rng.uniform(-4.0, 4.0) for _ in range(200000)]
v = [f(x) for x in xs for f in (math.sin, math.cos, math.tanh, math.expm1)]
print(hashlib.sha256(struct.pack(f"{len(v)}d", *v)).hexdigest())
"""


def _cpu_flags() -> set[str]:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    for line in text.splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    return set()


def _pni(flags: set[str]) -> set[str]:
    return flags | ({"sse3"} if "pni" in flags else set())  # Linux names SSE3 "pni"


def _openblas_dynamic() -> bool:
    cfg = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
    return "openblas" in cfg.get("name", "") and "DYNAMIC_ARCH" in str(cfg)


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_CORETYPE", "GLIBC_TUNABLES")}
    env.update(extra)
    return env


def _coretype_envs() -> dict[str, dict[str, str]]:
    if not _openblas_dynamic():
        pytest.skip("numpy is not built on OpenBLAS with DYNAMIC_ARCH: OPENBLAS_CORETYPE "
                    "selects nothing")
    flags = _pni(_cpu_flags())
    missing = {c: [f for f in need if f not in flags] for c, need in CORETYPES.items()}
    if any(missing.values()):
        pytest.skip(f"this CPU cannot run the forced kernels: {missing}")
    return {"default": _env(), **{c: _env(OPENBLAS_CORETYPE=c) for c in CORETYPES}}


def _run_all(envs: dict[str, dict[str, str]], argv: list[str]) -> dict[str, tuple[int, str]]:
    """The same command under each environment, concurrently."""
    procs = {name: subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True)
             for name, env in envs.items()}
    out = {}
    for name, p in procs.items():
        text, _ = p.communicate(timeout=600)
        out[name] = (p.returncode, text)
    return out


def test_the_kernels_change_lapack_and_blas_results_here():
    """Control: the forced kernels really give other last bits on this machine."""
    results = _run_all(_coretype_envs(), [PY, "-c", BLAS_PROBE])
    assert all(rc == 0 for rc, _ in results.values()), results
    hashes = {name: text.strip() for name, (_, text) in results.items()}
    print(hashes)
    assert len(set(hashes.values())) > 1, f"every kernel gave the same bits: {hashes}"


def test_check_generated_passes_under_every_kernel():
    """The forced kernels. The default environment is make's own check-generated step (before
    pytest), and per file test_design_model_file_is_current, test_generated_defaults_are_current
    and test_vectors_are_current."""
    envs = {k: v for k, v in _coretype_envs().items() if k != "default"}
    results = _run_all(envs, [PY, "-m", "hil.generated", "--check"])
    for name, (rc, text) in results.items():
        assert rc == 0, f"OPENBLAS_CORETYPE={name}:\n{text}"
        assert "every generated file is up to date" in text


KERNEL_PROBE = """
import hashlib
from plant_server import kernel
from plant_server.params import default_params
from hil import cbinding as c_binding
from hil.files import load_autopilot_config
from autopilot.vehicle_model import load_design_model
cfg, _ = load_autopilot_config("hil/scenarios/table_7_2.toml")
designed = c_binding.design_all(cfg, load_design_model(cfg.design_model, cfg.design_speed_m_s))
print(hashlib.sha256(kernel.generate_source(default_params()).encode()).hexdigest(),
      hashlib.sha256(repr(designed).encode()).hexdigest())
"""


def test_what_the_plant_and_the_autopilot_compute_at_start_is_the_same_under_every_kernel():
    """The plant's generated right-hand side (M^-1 inside) and the autopilot's designed
    params, hashed in each environment."""
    results = _run_all(_coretype_envs(), [PY, "-c", KERNEL_PROBE])
    assert all(rc == 0 for rc, _ in results.values()), results
    assert len({text for _, text in results.values()}) == 1, results


def _libm_envs() -> dict[str, dict[str, str]]:
    if not sys.platform.startswith("linux"):
        pytest.skip("GLIBC_TUNABLES is glibc's")
    envs = {"default": _env(), "no-fma": _env(GLIBC_TUNABLES=NO_FMA_LIBM)}
    got = _run_all(envs, [PY, "-c", LIBM_PROBE])
    if len({text for _, text in got.values()}) == 1:
        pytest.skip(f"{NO_FMA_LIBM} selects no other libm here (no FMA variant, or not "
                    "glibc >= 2.33): the libm-independence of the design is not exercised")
    return envs


def test_check_generated_passes_under_the_non_fma_libm():
    """Every committed generated file, the golden vectors included, is what its generator
    makes with glibc's non-FMA libm, whose sin, cos, tanh and expm1 differ here (the control
    in _libm_envs): the design uses no libm, the autopilot's sin, cos and tanh are
    autopilot/controllers/detmath.py, and the vectors see the plant only through the CAN
    codecs (docs/numerics.md)."""
    envs = {k: v for k, v in _libm_envs().items() if k != "default"}  # default: make's step
    for name, (rc, text) in _run_all(envs, [PY, "-m", "hil.generated", "--check"]).items():
        assert rc == 0, f"{name}:\n{text}"
        assert "every generated file is up to date" in text


PLANT_PROBE = """
import hashlib, sys
sys.path.insert(0, "firmware_c/tools")
import gen_vectors as gv
seen, _, states = gv.fly(gv.scenario_for("table_7_2"))
print(hashlib.sha256(states.tobytes()).hexdigest(),
      hashlib.sha256(repr(seen).encode()).hexdigest())
"""


def test_the_plant_trajectory_does_depend_on_libm_but_not_what_the_autopilot_sees():
    """Control for the test above: the plant's own trajectory (libm's sin, cos, expm1 at run
    time) differs between the two libm builds, the CAN-quantized inputs it hands the autopilot
    (the sensors and the actuator feedback) do not."""
    got = _run_all(_libm_envs(), [PY, "-c", PLANT_PROBE])
    assert all(rc == 0 for rc, _ in got.values()), got
    (state_a, seen_a), (state_b, seen_b) = (text.split() for _, text in got.values())
    assert state_a != state_b, "the plant's trajectory is the same under both libms here"
    assert seen_a == seen_b


REPLAY_PROBE = """
import hashlib, sys
import numpy as np
sys.path.insert(0, "firmware_c/tools")
import gen_vectors as gv
from hil.cbinding import CAutopilot
out = []
for name in gv.SETS:
    head, data = gv.load(name)
    c_x, c_fb = head["cols"].index("x"), head["cols"].index("fb_x_prop")
    seen = [(float(r[0]), r[c_x:c_x + 12].tolist(), r[c_fb:c_fb + 4].tolist()) for r in data]
    sc = gv.scenario_for(name)
    py = gv.replay(sc, seen)
    ap = CAutopilot(sc.autopilot, sc.schedule, "c-double")
    c = np.array([ap.step_values(t, s, m) for t, s, m in seen])
    c_out = head["cols"].index("x_prop")
    out += [hashlib.sha256(py.tobytes()).hexdigest(), hashlib.sha256(c.tobytes()).hexdigest(),
            str(np.array_equal(py, data)), str(np.array_equal(c, data[:, c_out:c_out + 4]))]
print(" ".join(out))
"""


def test_the_autopilots_outputs_on_the_golden_inputs_do_not_depend_on_libm():
    """The stored inputs through a fresh Python Autopilot and the C double build, under both
    libm builds: the same bits everywhere, and the stored outputs, telemetry and flags."""
    got = _run_all(_libm_envs(), [PY, "-c", REPLAY_PROBE])
    assert all(rc == 0 for rc, _ in got.values()), got
    texts = {text.strip() for _, text in got.values()}
    assert len(texts) == 1, got
    words = texts.pop().split()
    assert len(words) == 4 * 2 and all(w == "True" for w in words[2::4] + words[3::4]), words


# --- the check itself -------------------------------------------------------------------------

@pytest.fixture()
def copy_root(tmp_path):
    """A copy of the committed design model under a scratch root."""
    rel = "autopilot/data/remus100_design.toml"
    (tmp_path / rel).parent.mkdir(parents=True)
    shutil.copy(ROOT / rel, tmp_path / rel)
    return tmp_path, rel


def test_a_changed_file_is_named_with_its_generator_and_a_diff(copy_root):
    root, rel = copy_root
    text = (root / rel).read_text()
    bad = text.replace("b_u = ", "b_u = 1.0 + ", 1)
    assert bad != text
    (root / rel).write_text(bad)
    stale = generated.stale_files(["design-model"], root=root)
    assert [s.path for s in stale] == [rel]
    report = "\n".join(stale[0].report())
    assert f"stale: {rel} (generator design-model" in report
    assert "-b_u = 1.0 + " in report and "+b_u = " in report
    assert generated.write(["design-model"], root=root, printer=lambda s: None) == 1
    assert (root / rel).read_text() == text
    assert generated.stale_files(["design-model"], root=root) == []


def test_a_missing_file_is_stale(tmp_path):
    stale = generated.stale_files(["c-defaults"], root=tmp_path)
    assert sorted(Path(s.path).name for s in stale) == ["ap_defaults_table_7_2.c",
                                                         "ap_defaults_table_7_2.h"]
    assert all(s.committed is None for s in stale)
    assert "missing" in stale[0].report()[1]


def test_float_vectors_are_described_by_the_values_that_differ():
    a = np.arange(10, dtype="<f8")
    b = a.copy()
    b[[3, 7]] += 1e-16 * np.array([3.0, 7.0]) + 1e-15
    (line,) = generated.describe("x.f64", a.tobytes(), b.tobytes())
    assert "2 of 10 float64 values differ (first at index 3" in line


def test_the_regenerated_copies_are_kept_with_out(tmp_path):
    assert generated.stale_files(["design-model"], out_dir=tmp_path) == []
    kept = tmp_path / "autopilot/data/remus100_design.toml"
    assert hashlib.sha256(kept.read_bytes()).digest() == hashlib.sha256(
        (ROOT / "autopilot/data/remus100_design.toml").read_bytes()).digest()


def test_the_command_line_refuses_an_unknown_generator():
    p = subprocess.run([PY, "-m", "hil.generated", "--check", "--only", "nope"], cwd=ROOT,
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "unknown generator(s) ['nope']" in p.stderr
    p = subprocess.run([PY, "-m", "hil.generated", "--list"], cwd=ROOT, capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 0
    assert [line.split()[0] for line in p.stdout.splitlines()] == [
        g.name for g in generated.GENERATORS]
