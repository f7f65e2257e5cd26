"""`make check-generated` (hil/generated.py): every committed generated file is what its
generator makes now, under every OpenBLAS kernel and glibc's two libm builds (docs/numerics.md).

* the whole check (``hil.generated.main(["--check"])``, what ``python -m hil.generated
  --check`` runs) passes in two subprocesses side by side: OPENBLAS_CORETYPE=Prescott with
  glibc's libm built without FMA (what a CPU without FMA gets: an SSE3 kernel and the non-FMA
  libm), and OPENBLAS_CORETYPE=Haswell with the default libm (an FMA CPU's); the default
  environment is make's own check-generated step (before pytest). So each forced kernel and the
  non-FMA libm is under one full check, with controls: the kernels give other LAPACK and BLAS
  bits here, the two libms other sin, cos, tanh and expm1 (else a check under them would prove
  nothing), and the plant's trajectory in those two checks differs (their digests of the
  vectors' flight) while the CAN-quantized inputs the autopilot saw do not: the vectors are the
  same because the autopilot sees its inputs on the CAN grid and computes with detmath, not
  because nothing changed;
* the autopilot's outputs on the golden inputs: the Python mirror's are the stored outputs,
  telemetry and flags in both checks (the vectors generator replays the inputs through a fresh
  Python Autopilot and the check compares every byte), the C double build's are the stored
  ones under both libm builds;
* the check itself: a changed file is named with its generator and a diff, a missing file is
  named, ``--write`` repairs, bad options are refused.
"""

from __future__ import annotations

import functools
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


def _coretypes_or_reason() -> dict[str, dict[str, str]] | str:
    """The environments of the default and the forced kernels, or why they cannot be forced."""
    if not _openblas_dynamic():
        return ("numpy is not built on OpenBLAS with DYNAMIC_ARCH: OPENBLAS_CORETYPE selects "
                "nothing")
    flags = _pni(_cpu_flags())
    missing = {c: [f for f in need if f not in flags] for c, need in CORETYPES.items()}
    if any(missing.values()):
        return f"this CPU cannot run the forced kernels: {missing}"
    return {"default": _env(), **{c: _env(OPENBLAS_CORETYPE=c) for c in CORETYPES}}


def _coretype_envs() -> dict[str, dict[str, str]]:
    envs = _coretypes_or_reason()
    if isinstance(envs, str):
        pytest.skip(envs)
    return envs


def _run_all(envs: dict[str, dict[str, str]], argv: list[str],
             timeout_s: float = 600.0) -> dict[str, tuple[int, str]]:
    """The same command under each environment, concurrently."""
    procs = {name: subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                                    stderr=subprocess.STDOUT, text=True)
             for name, env in envs.items()}
    out = {}
    try:
        for name, p in procs.items():
            text, _ = p.communicate(timeout=timeout_s)
            out[name] = (p.returncode, text)
    finally:  # a timeout (or any error) leaves no child running
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
    return out


def test_the_kernels_change_lapack_and_blas_results_here():
    """Control: the forced kernels really give other last bits on this machine."""
    results = _run_all(_coretype_envs(), [PY, "-c", BLAS_PROBE])
    assert all(rc == 0 for rc, _ in results.values()), results
    hashes = {name: text.strip() for name, (_, text) in results.items()}
    print(hashes)
    assert len(set(hashes.values())) > 1, f"every kernel gave the same bits: {hashes}"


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


@functools.cache
def _libm_selectable() -> str | None:
    """None if GLIBC_TUNABLES selects glibc's non-FMA libm here (its sin, cos, tanh and expm1
    give other bits than the default's), else why not."""
    if not sys.platform.startswith("linux"):
        return "GLIBC_TUNABLES is glibc's"
    got = _run_all({"default": _env(), "no-fma": _env(GLIBC_TUNABLES=NO_FMA_LIBM)},
                   [PY, "-c", LIBM_PROBE])
    assert all(rc == 0 for rc, _ in got.values()), got
    if len({text for _, text in got.values()}) == 1:
        return (f"{NO_FMA_LIBM} selects no other libm here (no FMA variant, or not glibc >= "
                "2.33): the libm-independence of the generated files is not exercised")
    return None


def _libm_envs() -> dict[str, dict[str, str]]:
    why = _libm_selectable()
    if why:
        pytest.skip(why)
    return {"default": _env(), "no-fma": _env(GLIBC_TUNABLES=NO_FMA_LIBM)}


#: make's check-generated (``python -m hil.generated --check`` is this ``main``), then the
#: digests of the vectors' Table 7.2 flight it made (gen_vectors.FLIGHT_DIGESTS): the plant's
#: states and what the autopilot was given, for the libm control without a second flight
CHECK_PROBE = """
import sys
from hil import generated
rc = generated.main(["--check"])
gv = generated._tool("gen_vectors")
print("flight", *gv.FLIGHT_DIGESTS["table_7_2"])
sys.exit(rc)
"""


@pytest.fixture(scope="module")
def checks() -> dict[str, dict]:
    """The full check in each environment, side by side, once for the tests below (one xdist
    group: one worker runs them). Each value: ``rc``, ``text``, ``flight`` (the digests), and
    what the environment forces (``kernel``, ``libm``).

    Two runs instead of one per kernel plus one per libm: a forced kernel changes only what
    passes through BLAS and LAPACK and the tunable only what passes through libm, and every
    generated file has to be the same under each of them; a run under both at once shows a
    file either of them changed (unless the other changed it back, to the same bytes: the
    two act on different calls), so Prescott + non-FMA (a CPU without FMA, both together)
    and Haswell + the default libm (an FMA CPU) put each forced kernel and the non-FMA libm
    under one full check. Where a kernel cannot be forced, or the tunable selects nothing,
    the other runs alone and the tests that need the missing one skip, naming why."""
    kernels = _coretypes_or_reason()
    libm_why = _libm_selectable()
    runs: dict[str, dict] = {}
    if isinstance(kernels, dict):
        runs["Prescott"] = {"kernel": "Prescott", "libm": "default" if libm_why else "no-fma"}
        runs["Haswell"] = {"kernel": "Haswell", "libm": "default"}
    elif not libm_why:
        runs["no-fma"] = {"kernel": "default", "libm": "no-fma"}
    envs = {}
    for name, r in runs.items():
        extra = {}
        if r["kernel"] != "default":
            extra["OPENBLAS_CORETYPE"] = r["kernel"]
        if r["libm"] == "no-fma":
            extra["GLIBC_TUNABLES"] = NO_FMA_LIBM
        envs[name] = _env(**extra)
    # two full checks at once (about 35 s of CPU each) on a shared 2-core machine: at a load
    # average of 33 they got 1.5 % of a core each, so the bound is generous, not a timing claim
    for name, (rc, text) in _run_all(envs, [PY, "-c", CHECK_PROBE], 3600.0).items():
        digests = [line.split()[1:] for line in text.splitlines() if line.startswith("flight ")]
        runs[name].update(rc=rc, text=text, flight=digests[-1] if digests else None)
    return {"runs": runs, "kernels": kernels, "libm": libm_why}


def _passed(name: str, r: dict) -> None:
    assert r["rc"] == 0, f"{name} (OPENBLAS_CORETYPE={r['kernel']}, libm {r['libm']}):\n" \
                         f"{r['text']}"
    assert "every generated file is up to date" in r["text"]


@pytest.mark.xdist_group("generated-checks")
def test_check_generated_passes_under_every_kernel(checks):
    """The forced kernels, each under one full check (the fixture: Prescott together with the
    non-FMA libm, Haswell with the default libm). The default kernel is make's own
    check-generated step (before pytest), and per file test_design_model_file_is_current,
    test_generated_defaults_are_current and test_vectors_are_current."""
    if not isinstance(checks["kernels"], dict):
        pytest.skip(checks["kernels"])
    for name in CORETYPES:
        _passed(name, checks["runs"][name])


@pytest.mark.xdist_group("generated-checks")
def test_check_generated_passes_under_the_non_fma_libm(checks):
    """Every committed generated file, the golden vectors included, is what its generator
    makes with glibc's non-FMA libm, whose sin, cos, tanh and expm1 differ here (the control
    in _libm_selectable): the design uses no libm, the autopilot's sin, cos and tanh are
    autopilot/controllers/detmath.py, and the vectors see the plant only through the CAN
    codecs (docs/numerics.md). The run is the fixture's Prescott one where a kernel can be
    forced (a CPU without FMA: the SSE3 kernel and the non-FMA libm together)."""
    if checks["libm"]:
        pytest.skip(checks["libm"])
    (name, r), = [(n, r) for n, r in checks["runs"].items() if r["libm"] == "no-fma"]
    _passed(name, r)


@pytest.mark.xdist_group("generated-checks")
def test_the_plant_trajectory_does_depend_on_libm_but_not_what_the_autopilot_sees(checks):
    """Control for the test above: in the check under the non-FMA libm and the one under the
    default libm, the plant's own trajectory of the vectors' Table 7.2 flight (libm's sin, cos,
    expm1 at run time) differs, and the CAN-quantized inputs it handed the autopilot (the
    sensors and the actuator feedback) do not. (The two checks also force different kernels;
    the plant computes no BLAS or LAPACK at run time, and its generated right-hand side is the
    same under every kernel: the test above the libm ones. A difference here is libm's.)
    Without a forced kernel the pair is make's default check against the fixture's non-FMA
    one, flown here again only for the default."""
    if checks["libm"]:
        pytest.skip(checks["libm"])
    runs = checks["runs"]
    (fma,) = [r for r in runs.values() if r["libm"] == "no-fma"]
    default = [r for r in runs.values() if r["libm"] == "default"]
    if default:
        other = default[0]["flight"]
    else:
        got = _run_all({"default": _env()}, [PY, "-c", PLANT_PROBE])["default"]
        assert got[0] == 0, got
        other = got[1].split()
    assert fma["flight"] and other, runs
    (state_a, seen_a), (state_b, seen_b) = fma["flight"], other
    assert state_a != state_b, "the plant's trajectory is the same under both libms here"
    assert seen_a == seen_b


PLANT_PROBE = """
import hashlib, sys
sys.path.insert(0, "firmware_c/tools")
import gen_vectors as gv
seen, _, states = gv.fly(gv.scenario_for("table_7_2"))
print(hashlib.sha256(states.tobytes()).hexdigest(),
      hashlib.sha256(repr(seen).encode()).hexdigest())
"""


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
    ap = CAutopilot(sc.autopilot, sc.schedule, "c-double")
    c = np.array([ap.step_values(t, s, m) for t, s, m in seen])
    c_out = head["cols"].index("x_prop")
    out += [hashlib.sha256(c.tobytes()).hexdigest(),
            str(np.array_equal(c, data[:, c_out:c_out + 4]))]
print(" ".join(out))
"""


def test_the_autopilots_outputs_on_the_golden_inputs_do_not_depend_on_libm():
    """The stored inputs through the C double build under both libm builds: the same bits, and
    the stored outputs. The Python mirror's half is in the checks above: the vectors generator
    replays the flight's inputs (the stored ones, byte for byte, when the check passes) through
    a fresh Python Autopilot for the outputs, telemetry and flags, and the check compares them
    with the stored file under the non-FMA and the default libm (make's step, and the Haswell
    run); so Python and C give the same bits under both."""
    got = _run_all(_libm_envs(), [PY, "-c", REPLAY_PROBE])
    assert all(rc == 0 for rc, _ in got.values()), got
    texts = {text.strip() for _, text in got.values()}
    assert len(texts) == 1, got
    words = texts.pop().split()
    assert len(words) == 2 * 2 and all(w == "True" for w in words[1::2]), words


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
