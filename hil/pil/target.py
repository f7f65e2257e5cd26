"""The processor-in-the-loop target: the firmware's PIL image (firmware_c/pil/) on QEMU, stepped
in lockstep over two semihosting pipes, and :class:`PilAutopilot`, which puts it behind the
interface of :class:`hil.cbinding.CAutopilot` (``step_values(t_s, state, measured)``,
``telemetry``, ``fins``, ``mode`` ...).

    tgt = PilTarget("fixed")           # builds the image (firmware_c/tools/fwbuild.py, locked)
    tgt.start(params_bytes)            # QEMU up, SETUP + params in, HELLO checked
    rec = tgt.command("STEP", t_s=..., state=..., measured=...)   # one OUTPUT record
    tgt.close()                        # STOP, wait, kill if needed; always safe to call

QEMU: ``qemu-system-arm -M netduinoplus2 -icount shift=5`` (SysTick then counts instructions:
168 MHz x 32 ns = 5.376 ticks each; the image calibrates it with a loop of known length) and
``-semihosting-config enable=on,target=native,arg=ap_pil,arg=IN,arg=OUT`` with IN and OUT two
FIFOs in a private temporary directory. The image opens IN, then OUT; the host opens them in
the same order (non-blocking, polling QEMU, so a QEMU that dies first is an error, not a hang).

Teardown on every exit path: :meth:`PilTarget.close` (also from a ``weakref.finalize``, so at
garbage collection and at interpreter exit), and QEMU is started with ``PR_SET_PDEATHSIG`` =
SIGKILL, so it dies with its parent even after a SIGKILL or a crash. Each read and write has a
deadline; a target that stops answering raises :class:`PilTargetLost`.
"""

from __future__ import annotations

import ctypes
import errno
import hashlib
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import weakref
from pathlib import Path

from hil.pil import frame

ROOT = Path(__file__).resolve().parents[2]
MACHINE = "netduinoplus2"
ICOUNT_SHIFT = 5
CLOCK_HZ = 168e6
#: cycles per instruction assumed for the time estimate on an STM32F405 at 168 MHz: 1.0 (every
#: instruction single-cycle) to 1.5 (loads, taken branches, flash wait states behind the ART
#: accelerator); QEMU counts instructions, not cycles
CPI_RANGE = (1.0, 1.5)
APT_HINT = "sudo apt-get install qemu-system-arm gcc-arm-none-eabi libnewlib-arm-none-eabi"
STEP_TIMEOUT_S = 30.0
START_TIMEOUT_S = 30.0


class PilUnavailable(FileNotFoundError):
    """QEMU, the cross compiler or the image is missing (the message says how to get it);
    ``hil`` reports it as a configuration error (exit 2), without a traceback."""


class PilTargetLost(ConnectionError):
    """The target stopped answering (QEMU exited, a pipe broke, a deadline passed): the link
    to the flight computer failed, so a process shell reports it as a failed link (OSError;
    the autopilot process exits with EXIT_TRANSPORT)."""


def tool_reason() -> str | None:
    """None when qemu-system-arm, arm-none-eabi-gcc and cmake are installed, else why not."""
    missing = [t for t in ("qemu-system-arm", "arm-none-eabi-gcc", "cmake")
               if shutil.which(t) is None]
    if missing:
        return f"{', '.join(missing)} not installed ({APT_HINT})"
    return None


def build_image(variant: str) -> Path:
    """firmware_c's ap_pil_<variant>.elf, built (or found up to date) in build/firmware/arm."""
    if variant not in frame.VARIANTS:
        raise ValueError(f"PIL variant must be one of {tuple(frame.VARIANTS)}, got {variant!r}")
    reason = tool_reason()
    if reason:
        raise PilUnavailable(f"PIL needs {reason}")
    sys.path.insert(0, str(ROOT / "firmware_c" / "tools"))
    try:
        import fwbuild
    finally:
        sys.path.pop(0)
    tree, proc = fwbuild.build_tree("arm", f"ap_pil_{variant}")
    image = tree / f"ap_pil_{variant}.elf"
    if proc.returncode != 0 or not image.exists():
        raise PilUnavailable(f"building {image} failed:\n{proc.stdout[-2000:]}"
                             f"{proc.stderr[-2000:]}")
    return image


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _die_with_parent() -> None:  # in the child, before exec
    PR_SET_PDEATHSIG = 1
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)


def _close_quietly(fd: int | None) -> None:
    if fd is not None:
        try:
            os.close(fd)
        except OSError:
            pass


def _teardown(proc: subprocess.Popen | None, fds: list[int | None], tmp: str | None) -> None:
    """Kill QEMU (if still up), close the pipes, remove the FIFOs: idempotent."""
    for fd in fds:
        _close_quietly(fd)
    fds[:] = [None] * len(fds)
    if proc is not None and proc.poll() is None:
        proc.kill()
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            pass
    if tmp:
        shutil.rmtree(tmp, ignore_errors=True)


class PilTarget:
    """One QEMU running one PIL image (see the module docstring)."""

    def __init__(self, variant: str, image: Path | None = None, machine: str = MACHINE,
                 step_timeout_s: float = STEP_TIMEOUT_S) -> None:
        if variant not in frame.VARIANTS:
            raise ValueError(f"PIL variant must be one of {tuple(frame.VARIANTS)}, "
                             f"got {variant!r}")
        self.variant, self.machine, self.step_timeout_s = variant, machine, step_timeout_s
        self.image = Path(image) if image is not None else build_image(variant)
        if not self.image.exists():
            raise PilUnavailable(f"no PIL image at {self.image} (build it: "
                                 f"firmware_c/tools/fwbuild.py, tree arm, ap_pil_{variant})")
        if shutil.which("qemu-system-arm") is None:
            raise PilUnavailable(f"qemu-system-arm not installed ({APT_HINT})")
        self.image_sha256 = sha256(self.image)
        self.lay = {name: frame.layout(name, variant) for name in frame.FRAMES}
        self.proc: subprocess.Popen | None = None
        self.hello: dict[str, object] = {}
        self._fds: list[int | None] = [None, None]  # IN (we write), OUT (we read)
        self._tmp: str | None = None
        self._seq = 0
        self._log: Path | None = None
        self._finalizer = weakref.finalize(self, _teardown, None, self._fds, None)

    # --- start ----------------------------------------------------------------------------

    def command_line(self, pipe_in: str, pipe_out: str) -> list[str]:
        return ["qemu-system-arm", "-M", self.machine, "-nodefaults", "-display", "none",
                "-monitor", "none", "-serial", "null", "-icount", f"shift={ICOUNT_SHIFT}",
                "-semihosting-config",
                f"enable=on,target=native,arg=ap_pil,arg={pipe_in},arg={pipe_out}",
                "-kernel", str(self.image)]

    def start(self, params: bytes) -> dict[str, object]:
        """Start QEMU, send SETUP and ``params`` (the ap_params_t bytes), return HELLO."""
        if self.proc is not None:
            raise RuntimeError("PilTarget.start: already started")
        self._tmp = tempfile.mkdtemp(prefix="tork-pil-")
        pipe_in, pipe_out = (os.path.join(self._tmp, n) for n in ("in", "out"))
        os.mkfifo(pipe_in, 0o600)
        os.mkfifo(pipe_out, 0o600)
        self._log = Path(self._tmp) / "qemu.log"
        with open(self._log, "wb") as log:
            self.proc = subprocess.Popen(self.command_line(pipe_in, pipe_out),
                                         stdin=subprocess.DEVNULL, stdout=log,
                                         stderr=subprocess.STDOUT, start_new_session=True,
                                         preexec_fn=_die_with_parent)
        self._finalizer.detach()
        self._finalizer = weakref.finalize(self, _teardown, self.proc, self._fds, self._tmp)
        try:
            deadline = time.monotonic() + START_TIMEOUT_S
            self._fds[0] = self._open_writer(pipe_in, deadline)  # the image's order: IN ...
            self._fds[1] = os.open(pipe_out, os.O_RDONLY | os.O_NONBLOCK)  # ... then OUT
            code = frame.VARIANTS[self.variant][0]
            self._write(self.lay["setup"].pack({"magic": frame.MAGIC, "version": frame.VERSION,
                                                "variant": code,
                                                "sizeof_params": len(params)}) + params,
                        deadline)
            hello = self.lay["hello"].unpack(self._read(self.lay["hello"].size, deadline))
        except BaseException:
            self.close()
            raise
        self.hello = hello
        problems = []
        if hello["magic"] != frame.MAGIC or hello["version"] != frame.VERSION:
            problems.append(f"magic/version {hello['magic']:#x}/{hello['version']}")
        if hello["variant"] != code:
            problems.append(f"the image is variant {hello['variant']}, the host {code}")
        for name in ("input", "output"):
            if hello[f"sizeof_{name}"] != self.lay[name].size:
                problems.append(f"sizeof {name}: image {hello[f'sizeof_{name}']}, "
                                f"host {self.lay[name].size}")
        if hello["sizeof_params"] != len(params):
            problems.append(f"sizeof(ap_params_t): image {hello['sizeof_params']}, "
                            f"host {len(params)}")
        if hello["status"] != 0:
            problems.append(f"HELLO.status {hello['status']} (ap_params_check or SETUP)")
        if not hello["cal_ticks"]:
            problems.append("SysTick calibration gave 0 ticks")
        if problems:
            self.close()
            raise PilTargetLost("PIL image refused the setup: " + "; ".join(problems))
        return hello

    def _open_writer(self, path: str, deadline: float) -> int:
        while True:
            try:
                fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)
            except OSError as exc:
                if exc.errno != errno.ENXIO:
                    raise
                self._check_alive("opening the input pipe", deadline)
                time.sleep(0.002)
                continue
            os.set_blocking(fd, True)
            return fd

    # --- I/O ------------------------------------------------------------------------------

    def _why(self, what: str) -> str:
        code = self.proc.poll() if self.proc is not None else None
        tail = ""
        if self._log is not None and self._log.exists():
            tail = self._log.read_text(errors="replace").strip()[-800:]
        state = f"QEMU exited with {code}" if code is not None else "QEMU still running"
        return f"PIL target lost while {what}: {state}" + (f"; its output: {tail}" if tail
                                                            else "")

    def _check_alive(self, what: str, deadline: float) -> None:
        if self.proc is None or self.proc.poll() is not None:
            raise PilTargetLost(self._why(what))
        if time.monotonic() > deadline:
            raise PilTargetLost(self._why(f"{what} (no answer within the deadline)"))

    def _write(self, data: bytes, deadline: float) -> None:
        fd = self._fds[0]
        if fd is None:
            raise PilTargetLost(self._why("writing (closed)"))
        view = memoryview(data)
        while view:
            try:
                n = os.write(fd, view)
            except (BrokenPipeError, OSError) as exc:
                raise PilTargetLost(self._why(f"writing ({exc})")) from None
            view = view[n:]
            if view:
                self._check_alive("writing", deadline)

    def _read(self, size: int, deadline: float) -> bytes:
        fd = self._fds[1]
        if fd is None:
            raise PilTargetLost(self._why("reading (closed)"))
        buf = bytearray()
        while len(buf) < size:
            left = deadline - time.monotonic()
            ready, _, _ = select.select([fd], [], [], max(0.0, min(left, 0.5)))
            chunk = os.read(fd, size - len(buf)) if ready else b""
            if chunk:
                buf += chunk
                continue
            # nothing: no writer yet (start), QEMU gone (EOF), or still computing
            self._check_alive("reading", deadline)
            if ready:
                time.sleep(0.001)
        return bytes(buf)

    def command(self, cmd: str, t_s=0, state=(0,) * 12, measured=None, arg: int = 0
                ) -> dict[str, object]:
        """Send one INPUT (scalars already in the variant's representation) and return its
        OUTPUT record."""
        inp = {"seq": self._seq, "cmd": frame.COMMANDS[cmd], "arg": arg,
               "has_measured": 0 if measured is None else 1, "t_s": t_s, "state": state,
               "measured": (0,) * 4 if measured is None else measured}
        deadline = time.monotonic() + self.step_timeout_s
        self._write(self.lay["input"].pack(inp), deadline)
        out = self.lay["output"].unpack(self._read(self.lay["output"].size, deadline))
        if out["seq"] != self._seq or out["status"] != 0:
            raise PilTargetLost(self._why(f"answering seq {self._seq}: got seq {out['seq']}, "
                                          f"status {out['status']}"))
        self._seq += 1
        return out

    def commands(self, inputs: list[dict[str, object]], chunk: int = 200
                 ) -> list[dict[str, object]]:
        """Several STEP inputs (``t_s``, ``state``, ``measured``: as :meth:`command`) sent
        ahead of their answers, ``chunk`` at a time (both pipes' buffers hold a chunk), for
        open-loop replays: one wake-up of each side per chunk instead of per tick."""
        lay_in, lay_out = self.lay["input"], self.lay["output"]
        records: list[dict[str, object]] = []
        for i in range(0, len(inputs), chunk):
            part = inputs[i:i + chunk]
            data = b"".join(lay_in.pack({
                "seq": self._seq + j, "cmd": frame.COMMANDS["STEP"], "arg": 0,
                "has_measured": 0 if x.get("measured") is None else 1, "t_s": x["t_s"],
                "state": x["state"], "measured": x.get("measured") or (0,) * 4})
                for j, x in enumerate(part))
            deadline = time.monotonic() + self.step_timeout_s * max(1.0, len(part) / 100)
            self._write(data, deadline)
            raw = self._read(lay_out.size * len(part), deadline)
            for j in range(len(part)):
                out = lay_out.unpack(raw[j * lay_out.size:(j + 1) * lay_out.size])
                if out["seq"] != self._seq or out["status"] != 0:
                    raise PilTargetLost(self._why(f"answering seq {self._seq}: got seq "
                                                  f"{out['seq']}, status {out['status']}"))
                self._seq += 1
                records.append(out)
        return records

    @property
    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None and self._fds[0] is not None

    def close(self, timeout_s: float = 2.0) -> int | None:
        """STOP (when still up), wait for QEMU's exit, kill it otherwise; remove the FIFOs.
        Returns QEMU's exit code (None if never started)."""
        proc = self.proc
        if proc is not None and proc.poll() is None and self._fds[0] is not None \
                and self._fds[1] is not None:
            try:
                self.command("STOP") if self.hello else None
                proc.wait(timeout=timeout_s)
            except (PilTargetLost, subprocess.TimeoutExpired, OSError):
                pass
        self._finalizer()  # _teardown: kill if needed, close, remove
        return proc.returncode if proc is not None else None

    def __enter__(self) -> PilTarget:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
