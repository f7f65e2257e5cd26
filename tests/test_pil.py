"""Processor in the loop (issue 10): the firmware's Cortex-M4 images (firmware_c/pil/) on QEMU's
netduinoplus2, stepped in lockstep by hil/pil/.

* the frames and ap_params_t: the header is current, and every offset and size is the same on
  x86-64 (gcc, cffi) and on the Cortex-M4 (arm-none-eabi-gcc, both ABIs), with a negative
  control (a wrong offset fails the ARM compile);
* fixed: every tick of both golden vector sets equal to the host fixed build (outputs, fins,
  telemetry, counters); Table 7.2 closed loop with c-fixed's trajectory_sha256;
* float: within ap_tolerances.h of Python on the vectors; Table 7.2 passes;
* instructions per ap_step within the target budgets over the Table 7.2 mission flown closed
  loop (fixed <= 3000, float <= 1200 max);
* the summary's ``target`` block in summary.md and on the console;
* QEMU killed mid-run across processes: the autopilot reports a failed link (exit 5) and
  stops commanding, the plant's actuators go neutral on its command timeout (its records say
  so) before the supervisor stops it mid-run, ``hil run`` exits 3, no hang, no QEMU left; in
  process PilTargetLost at once, and ``hil run`` says so in one line and exits 3; Ctrl-C or
  SIGKILL of ``hil run``: no QEMU left;
* a clear error when QEMU or the image is missing.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "firmware_c" / "tools"))

import fwbuild  # noqa: E402
import gen_vectors  # noqa: E402

from hil.cbinding import TELEMETRY_FIELDS, CAutopilot  # noqa: E402
from hil.files import load_autopilot_config  # noqa: E402
from hil.pil import frame  # noqa: E402
from hil.pil import target as pt  # noqa: E402

REASON = pt.tool_reason()
pytestmark = pytest.mark.skipif(REASON is not None, reason=f"PIL: {REASON}")
SCENARIO = ROOT / "hil" / "scenarios" / "table_7_2.toml"
OUTPUTS = {"x_prop": "X_PROP", "k_prop": "K_PROP", "delta_s": "DELTA_S", "delta_r": "DELTA_R"}
TELEMETRY = {"u_ref": "U_REF", "u_ref_dot": "U_REF_DOT", "depth_ref": "DEPTH_REF",
             "psi_ref": "PSI_REF", "theta_d": "THETA_D", "sigma": "SIGMA"}
BUDGET = {"fixed": 3000, "float": 1200}
ARM_FLAGS = {"float": ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"],
             "fixed": ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=soft"]}
INCLUDES = [f"-I{ROOT / 'firmware_c' / d}" for d in ("src", "src/control", "generated", "pil")]


@pytest.fixture(scope="module")
def images():
    return {v: pt.build_image(v) for v in frame.VARIANTS}


# --- layout ---------------------------------------------------------------------------------


def _asserts(ffi, ctype, path: str, out: list[str]) -> None:
    """_Static_asserts of the offset of every member under ``path`` (arrays: first and last
    element) as cffi (the host compiler) lays them out."""
    for name, f in ctype.fields:
        member = f"{path}.{name}" if path else name
        out.append(f"_Static_assert(offsetof(ap_params_t, {member}) == {base(ffi, member)}U, "
                   f"\"{member}\");")
        t = f.type
        while t.kind == "array":
            out.append(f"_Static_assert(sizeof(((ap_params_t *)0)->{member}) == "
                       f"{ffi.sizeof(t)}U, \"sizeof {member}\");")
            member, t = f"{member}[{t.length - 1}]", t.item
            out.append(f"_Static_assert(offsetof(ap_params_t, {member}) == "
                       f"{base(ffi, member)}U, \"{member}\");")
        if t.kind == "struct":
            _asserts(ffi, t, member, out)


def base(ffi, member: str) -> int:
    return ffi.offsetof("ap_params_t", *_designator(member))


def _designator(member: str) -> list:
    parts: list = []
    for piece in member.split("."):
        name, *idx = piece.replace("]", "").split("[")
        parts.append(name)
        parts += [int(i) for i in idx]
    return parts


def params_asserts(variant: str) -> str:
    ap = CAutopilot(*load_autopilot_config(str(SCENARIO)), variant=f"c-{variant}")
    lines = ['#include <stddef.h>', '#include "ap_autopilot.h"', '#include "ap_pil_frame.h"',
             f"_Static_assert(sizeof(ap_params_t) == {ap.ffi.sizeof('ap_params_t')}U, \"size\");"]
    _asserts(ap.ffi, ap.ffi.typeof("ap_params_t"), "", lines)
    return "\n".join(lines) + "\n"


def _compile(cc: str, flags: list[str], variant: str, src: Path) -> subprocess.CompletedProcess:
    return subprocess.run([cc, "-std=c11", "-fsyntax-only", "-Werror", *flags,
                           f"-DAP_SCALAR_{variant.upper()}=1", *INCLUDES, str(src)],
                          capture_output=True, text=True, check=False)


@pytest.mark.parametrize("variant", tuple(frame.VARIANTS))
def test_frames_and_params_have_one_layout_on_x86_64_and_arm(variant, tmp_path):
    assert subprocess.run([sys.executable, str(ROOT / "firmware_c/tools/gen_pil_frame.py"),
                           "--check"], check=False).returncode == 0
    src = tmp_path / "layout.c"
    text = params_asserts(variant)
    assert text.count("_Static_assert") > 100  # every member, recursively
    src.write_text(text)
    for cc, flags in (("gcc", []), ("arm-none-eabi-gcc", ARM_FLAGS[variant])):
        proc = _compile(cc, flags, variant, src)
        assert proc.returncode == 0, (cc, proc.stderr[-2000:])
    # the Python layout of the frames is the header's (its asserts ran just above)
    lay = frame.layout("output", variant)
    assert lay.size == 124 and lay.offsets["out"] == (36, 4)
    # negative control: one wrong offset fails the ARM compile
    src.write_text(text.replace("== 0U, \"dt\"", "== 4U, \"dt\""))
    assert "dt" in _compile("arm-none-eabi-gcc", ARM_FLAGS[variant], variant, src).stderr


def test_missing_qemu_or_image_is_a_clear_error(tmp_path, monkeypatch):
    with pytest.raises(pt.PilUnavailable, match="no PIL image"):
        pt.PilTarget("fixed", image=tmp_path / "nothing.elf")
    elf = tmp_path / "x.elf"
    elf.write_bytes(b"\x7fELF")
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(pt.PilUnavailable, match="qemu-system-arm not installed.*apt-get"):
        pt.PilTarget("fixed", image=elf)
    # hil run: one line saying what is missing and how to install it, exit 2, no traceback
    proc = subprocess.run([sys.executable, "-m", "hil.cli", "run", str(SCENARIO),
                           "--controllers", "pil-float", "--out", str(tmp_path / "run")],
                          cwd=ROOT, capture_output=True, text=True, check=False,
                          env={**os.environ, "PATH": str(tmp_path)})
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "qemu-system-arm" in proc.stderr and "apt-get install" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_the_targets_64_by_32_division_is_exact():
    """ap_fix_udiv_cap (the Cortex-M4's ap_fix_div and ap_fix_acc_div; a 64-bit host divides
    in hardware) against Python's integer division: edges and 200,000 random pairs."""
    from hil.cbinding import load

    lib = load("c-fixed").lib
    rng = np.random.default_rng(20261217)
    cap = 1 << 31
    pairs = [(0, 1), (1, 1), ((1 << 64) - 1, 1), ((1 << 64) - 1, (1 << 32) - 1), (cap, 1),
             (cap - 1, 1), ((1 << 63) + 12345, cap), (1 << 32, (1 << 32) - 1)]
    # per pair: a divisor of 1-32 bits, a quotient of 0-33 bits and a remainder below the
    # divisor (drawn as arrays: the same distribution as one pair at a time, a fifth the CPU)
    n_pairs, one = 200_000, np.uint64(1)
    d = rng.integers(1, one << rng.integers(1, 33, n_pairs, dtype=np.uint64), dtype=np.uint64)
    q = rng.integers(0, one << rng.integers(0, 34, n_pairs, dtype=np.uint64), dtype=np.uint64)
    r = rng.integers(0, d, dtype=np.uint64)
    pairs += [(min((1 << 64) - 1, di * qi + ri), di)  # Python ints: no wrap-around
              for di, qi, ri in zip(d.tolist(), q.tolist(), r.tolist(), strict=True)]
    bad = [(n, d) for n, d in pairs if lib.ap_fix_udiv_cap(n, d) != min(n // d, cap)]
    assert bad == []


# --- open loop: the golden vectors ----------------------------------------------------------


def replay(ap, data: np.ndarray):
    cols = gen_vectors.COLUMNS
    c_t, c_x, c_fb = cols.index("t_s"), cols.index("x"), cols.index("fb_x_prop")
    n = len(data)
    out, fins, tm = np.empty((n, 4)), np.empty((n, 4)), np.empty((n, 9))
    sat, inputs, instr = np.empty((n, 8), bool), np.empty((n, 4)), []
    rows = [(float(data[k, c_t]), data[k, c_x:c_x + 12].tolist(),
             data[k, c_fb:c_fb + 4].tolist()) for k in range(n)]
    if hasattr(ap, "replay"):  # the target: inputs sent ahead of the answers
        ticks = ap.replay(rows)
    else:
        ticks = [(ap.step_values(*row), ap.fins, ap.telemetry, 0) for row in rows]
    for k, (gamma, fin, t, count) in enumerate(ticks):
        out[k], fins[k] = gamma, fin
        tm[k] = (t.t_s, t.u_ref, t.u_ref_dot, t.depth_ref, t.psi_ref, t.segment, t.theta_d,
                 t.depth_mode, t.sigma)
        sat[k] = [*t.saturated.values(), *t.limited.values()]
        inputs[k] = t.gamma
        instr.append(count)
    counters = (ap.ticks, ap.restarts, ap.nan_count, int(ap.mode))
    return {"out": out, "fins": fins, "tm": tm, "sat": sat, "inputs": inputs,
            "counters": counters, "instr": np.array(instr)}


@pytest.fixture(scope="module")
def vector_runs(images):
    from hil.pil.autopilot import PilAutopilot

    runs = {}
    for name in gen_vectors.SETS:
        head, data = gen_vectors.load(name)
        sc = gen_vectors.scenario_for(name)
        for v in frame.VARIANTS:
            with PilAutopilot(sc.autopilot, sc.schedule, f"pil-{v}") as pil:
                runs[(v, name, "pil")] = replay(pil, data)
            runs[(v, name, "host")] = replay(CAutopilot(sc.autopilot, sc.schedule, f"c-{v}"),
                                             data)
        runs[name] = (head, data)
    return runs


@pytest.mark.parametrize("name", tuple(gen_vectors.SETS))
def test_fixed_target_equals_the_host_fixed_build_on_every_tick(name, vector_runs):
    pil, host = vector_runs[("fixed", name, "pil")], vector_runs[("fixed", name, "host")]
    for key in ("out", "fins", "tm", "sat", "inputs"):
        differ = np.flatnonzero(np.any(pil[key] != host[key], axis=1))
        assert differ.size == 0, (key, differ[:5])
    assert pil["counters"] == host["counters"]
    assert pil["counters"][0] == len(vector_runs[name][1])  # every tick counted
    # the budget is the mission's (closed loop, below); here the actuator feedback is on at
    # every tick, which costs about 5 % more
    print(name, "fixed instructions mean/max", pil["instr"].mean(), pil["instr"].max())
    assert 0 < pil["instr"].min() <= pil["instr"].max() < 2 * BUDGET["fixed"]


@pytest.mark.parametrize("name", tuple(gen_vectors.SETS))
def test_float_target_within_the_tolerances_of_python(name, vector_runs):
    head, data = vector_runs[name]
    pil, host = vector_runs[("float", name, "pil")], vector_runs[("float", name, "host")]
    cols = head["cols"]
    for j, (col, key) in enumerate(OUTPUTS.items()):
        err = np.abs(pil["out"][:, j] - data[:, cols.index(col)])
        assert err.max() <= fwbuild.tolerance("c-float", key), (col, int(err.argmax()))
    names = ("t_s", "u_ref", "u_ref_dot", "depth_ref", "psi_ref", "segment", "theta_d",
             "depth_mode", "sigma")
    for col, key in TELEMETRY.items():
        err = np.abs(pil["tm"][:, names.index(col)] - data[:, cols.index(col)])
        assert err.max() <= fwbuild.tolerance("c-float", key), (col, int(err.argmax()))
    flags = gen_vectors.unpack_flags(data[:, cols.index("flags")])
    assert np.array_equal(pil["tm"][:, 5], flags["segment"])
    assert np.array_equal(pil["tm"][:, 7], flags["depth_mode"])
    # against the host float build: the same algorithm in IEEE single precision (src/ap_math.c,
    # no libm), so the differences, if any, are last-bit ones
    as_f32 = pil["out"].astype(np.float32).view(np.int32).astype(np.int64)
    host_f32 = host["out"].astype(np.float32).view(np.int32).astype(np.int64)
    ulps = np.abs(as_f32 - host_f32)
    print(name, "ticks differing from the host float build:",
          int(np.any(ulps > 0, axis=1).sum()), "max ULP", int(ulps.max()))
    assert ulps.max() <= 64
    print(name, "float instructions mean/max", pil["instr"].mean(), pil["instr"].max())
    assert 0 < pil["instr"].min() <= pil["instr"].max() < 2 * BUDGET["float"]
    assert TELEMETRY_FIELDS  # the binding's telemetry order is what PilAutopilot mirrors


# --- closed loop ----------------------------------------------------------------------------


def _fly(controllers: str) -> dict:
    from hil.inproc import run_inproc
    from hil.scenario import load_scenario
    from hil.summary import build_summary

    sc = load_scenario(str(SCENARIO))
    tr = run_inproc(sc, controllers=controllers)
    return build_summary(tr, sc, "inproc")


@pytest.fixture(scope="module")
def flown(images):
    """Table 7.2 in process on pil-fixed, c-fixed and pil-float: their summaries."""
    return {c: _fly(c) for c in ("pil-fixed", "c-fixed", "pil-float")}


def test_table_7_2_closed_loop_fixed_has_the_c_fixed_trajectory(images, flown):
    pil, host = flown["pil-fixed"], flown["c-fixed"]
    assert pil["acceptance"]["passed"]
    assert pil["trajectory_sha256"] == host["trajectory_sha256"]
    t = pil["target"]
    assert t["machine"] == "netduinoplus2" and t["variant"] == "fixed" and t["steps"] == 18000
    assert t["image_sha256"] == pt.sha256(images["fixed"])
    per = t["instructions_per_step"]
    assert 0 < per["mean"] <= per["p99"] <= per["max"]
    assert t["cpi_range"] == [1.0, 1.5]
    assert t["within_budget"] == (per["max"] <= BUDGET["fixed"])
    assert "target" not in host


def test_table_7_2_closed_loop_float_passes(images, flown):
    s = flown["pil-float"]
    assert s["acceptance"]["passed"], s["acceptance"]
    t = s["target"]
    assert t["variant"] == "float" and t["image_sha256"] == pt.sha256(images["float"])
    assert 0 < t["instructions_per_step"]["mean"] <= t["instructions_per_step"]["max"]


def test_the_target_block_is_in_summary_md_and_on_the_console(flown):
    from hil.summary import format_console, summary_markdown

    s = flown["pil-fixed"]
    t, per = s["target"], s["target"]["instructions_per_step"]
    md, console = summary_markdown(s), format_console(s)
    for text, head in ((md, "Target"), (console, "target")):
        line = next(ln for ln in text.splitlines() if ln.strip().startswith(head + " "))
        assert f"{head} netduinoplus2 ({t['cpu']}), fixed image sha256 " in line
        assert t["image_sha256"][:16] in line
        assert f"mean {per['mean']:.0f} / p99 {per['p99']:.0f} / max {per['max']}" in line
        assert "budget 3000" in line and "at 168 MHz, CPI 1-1.5" in line
        lo, hi = t["time_per_step_us"]["max"]
        assert f"max {lo:.1f}-{hi:.1f} us" in line
    assert "target" not in format_console(flown["c-fixed"])


@pytest.mark.parametrize("variant", ["fixed", "float"])
def test_instructions_per_step_within_the_target_budget(variant, flown):
    """The budget of issue 10, max over the Table 7.2 mission on the target: fixed <= 3000,
    float <= 1200 instructions per ap_step."""
    t = flown[f"pil-{variant}"]["target"]
    print(variant, t["instructions_per_step"], t["time_per_step_us"])
    assert t["instructions_per_step"]["max"] <= BUDGET[variant], t["instructions_per_step"]


# --- the target stops answering -------------------------------------------------------------


def _qemus(marker: str) -> list[int]:
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                cmd = (d / "cmdline").read_bytes().decode(errors="replace")
            except OSError:
                continue
            if cmd.startswith("qemu-system-arm") and marker in cmd:
                pids.append(int(d.name))
    return pids


def _wait_for(pred, timeout_s: float):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        got = pred()
        if got:
            return got
        time.sleep(0.05)
    return None


def test_killed_target_in_process_raises_at_once_and_leaves_no_qemu(images, tmp_path,
                                                                    monkeypatch):
    from hil.pil.autopilot import PilAutopilot

    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    ap = PilAutopilot(*load_autopilot_config(str(SCENARIO)), variant="pil-fixed")
    st = [0.0] * 12
    ap.step_values(0.0, st)
    (pid,) = _qemus(str(tmp_path))
    os.kill(pid, 9)
    t0 = time.monotonic()
    with pytest.raises(pt.PilTargetLost, match="QEMU exited with -9"):
        for k in range(1, 100):
            ap.step_values(k * 0.01, st)
    assert time.monotonic() - t0 < 5.0
    ap.close()
    assert _qemus(str(tmp_path)) == []
    # and one that is simply dropped is stopped by its finalizer
    ap = PilAutopilot(*load_autopilot_config(str(SCENARIO)), variant="pil-fixed")
    assert len(_qemus(str(tmp_path))) == 1
    del ap
    assert _wait_for(lambda: _qemus(str(tmp_path)) == [], 5.0)


def test_killed_target_across_processes_is_a_failed_link_and_exit_3(images, tmp_path):
    out = tmp_path / "run"
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    cmd = [sys.executable, "-m", "hil.cli", "run", "hil/scenarios/smoke_10s.toml",
           "--controllers", "pil-fixed", "--transport", "can-server", "--mode", "realtime",
           "--out", str(out), "--no-plots", "--no-rerun"]  # the records are the claim
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        assert _wait_for(lambda: (out / "autopilot.ready").exists(), 60.0), "never ready"
        time.sleep(1.5)  # mid-run: the loop has been flying for a while
        pids = _qemus(str(tmp_path))
        assert len(pids) == 1
        os.kill(pids[0], 9)
        t_kill = time.monotonic()
        text, _ = proc.communicate(timeout=90)
        waited = time.monotonic() - t_kill
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 3, text[-2000:]  # EXIT_RUN_FAILED: a child failed
    assert waited < 60.0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["exit_codes"]["autopilot"] == 5  # EXIT_TRANSPORT: its link failed mid-run
    assert "PIL target lost" in (out / "autopilot.stderr.log").read_text()
    plant = json.loads((out / "plant.json").read_text())
    assert 0 < plant["ticks"] < plant["ticks_planned"]  # stopped mid-run, not at the end
    # the plant saw the commands stop: both actuator nodes neutral (TIMEOUT_NEUTRAL = 1), the
    # event with the cause, and no command in force from then on (the supervisor waited)
    assert plant["actuator_state"] == {"fin": 1, "thr": 1}, plant["actuator_state"]
    # the last such event is the kill's (on a busy machine the real-time target can also lapse
    # for a moment before, e.g. at start-up under QEMU: an earlier episode, commands resumed)
    stops = [e for e in plant["events"] if e["event"] == "commands stopped: neutral"]
    assert stops, plant["events"]
    ev = stops[-1]
    assert ev["fin"] == ev["thr"] == "TIMEOUT_NEUTRAL" and 0 < ev["tick"] < plant["ticks"]
    arrays = np.load(out / "plant.npz")
    cmd = arrays["cmd_rx"]  # the commands in force per tick: neutral from the event on
    assert np.all(cmd[ev["tick"]:plant["ticks"]] == 0.0) and np.any(cmd[ev["tick"] - 1] != 0.0)
    assert summary["target"]["steps"] < plant["ticks_planned"]
    assert _qemus(str(tmp_path)) == []


def test_killed_target_in_hil_run_in_process_is_one_line_and_exit_3(images, tmp_path):
    out = tmp_path / "run"
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    cmd = [sys.executable, "-m", "hil.cli", "run", str(SCENARIO), "--controllers", "pil-fixed",
           "--out", str(out), "--no-plots"]  # the summary and the console are the claim
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        pids = _wait_for(lambda: _qemus(str(tmp_path)), 60.0)
        assert pids, "QEMU never started"
        time.sleep(1.0)  # mid-run
        os.kill(pids[0], 9)
        text, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 3, err[-2000:]  # EXIT_RUN_FAILED: the run did not finish
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if "PIL target lost" in ln]
    assert len(lines) == 1 and lines[0].startswith("hil run: at t = "), err[-2000:]
    assert "QEMU exited with -9" in lines[0]
    summary = json.loads((out / "summary.json").read_text())
    assert "PIL target lost" in summary["error"]
    assert 0 < summary["target"]["steps"] < 18000
    assert "target netduinoplus2" in text and "Target netduinoplus2" in (
        out / "summary.md").read_text()
    assert _wait_for(lambda: _qemus(str(tmp_path)) == [], 5.0)


@pytest.mark.parametrize("sig", ["SIGINT", "SIGKILL"])
def test_no_qemu_left_after_ctrl_c_or_a_killed_hil_run(images, tmp_path, sig):
    """Ctrl-C (SIGINT to ``hil run``, in process) and a crash (SIGKILL, no clean-up code
    runs): QEMU goes with it (the finalizer; PR_SET_PDEATHSIG)."""
    import signal

    env = {**os.environ, "TMPDIR": str(tmp_path)}
    cmd = [sys.executable, "-m", "hil.cli", "run", str(SCENARIO), "--controllers", "pil-fixed",
           "--out", str(tmp_path / "run"), "--no-plots"]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert _wait_for(lambda: _qemus(str(tmp_path)), 60.0), "QEMU never started"
        time.sleep(0.2)  # mid-run (the whole in-process run takes about 4 s on an idle machine)
        proc.send_signal(getattr(signal, sig))
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode != 0
    if sig == "SIGINT":
        assert "KeyboardInterrupt" in err or proc.returncode in (130, -2)
    assert _wait_for(lambda: _qemus(str(tmp_path)) == [], 5.0), _qemus(str(tmp_path))
