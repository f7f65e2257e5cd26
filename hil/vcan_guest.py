"""One command in a user-mode Linux guest whose kernel has CAN (vcan0), for hosts without it.

Where the host kernel has no CAN (``socket.AF_CAN`` unsupported), the socketcan transport and
its tests run in a Linux kernel that runs as a process: Debian's ``user-mode-linux`` (the
kernel ``/usr/bin/linux.uml`` and its modules under ``/usr/lib/uml/modules/VERSION``, with
``can``, ``can-raw``, ``can-dev`` and ``vcan``; ``insmod`` from ``kmod`` loads them).
:func:`run_in_guest` boots it, runs ONE command and passes back its exit status and output:

    linux.uml mem=1536M root=/dev/root rootfstype=hostfs rootflags=/ ro
              init=TMP/init quiet pty.legacy_count=0 con=null con0=null,fd:2 ssl=null
              ssl0=null,fd:OUT ssl1=null,fd:ERR uml_dir=TMP umid=vcan-PID-TAG

The guest's command line, init script and environment: :mod:`hil.vcan_guest_boot` (its
docstring says what each part of ``linux.uml ...`` does). This module starts the guest, pumps
its output and ends it:

No guest process outlives the call. linux.uml makes itself a session (and process group)
leader and keeps its helper processes (one host process per guest address space, and its I/O
helpers) in that group; every one of them carries the call's unique ``umid=`` in its command
line. Every exit path (the guest powered off, a timeout, Ctrl-C, an error) ends in SIGKILL to
the group and to each process with that ``umid=``, repeated until none runs. linux.uml runs
under a small shell (:data:`WATCHDOG`): if this process dies outright, the kernel sends the
shell SIGTERM (PR_SET_PDEATHSIG) and the shell SIGKILLs linux.uml's group (its I/O helpers
would otherwise stay, polling, after their kernel process is gone) and removes TMP. The call
is time-limited (``timeout_s``, boot included: :class:`GuestTimeout`). The guest kernel's
clock is the host's.

``hil vcan-shell -- COMMAND...`` (:func:`main`) is the same for a user, e.g.
``hil vcan-shell -- .venv/bin/hil run hil/scenarios/table_7_2.toml --transport socketcan``.
"""
from __future__ import annotations

import contextlib
import os
import selectors
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import BinaryIO

from hil.orchestrate import _group_running, _killpg
from hil.transports.netns import pdeathsig
from hil.vcan_guest_boot import (  # noqa: F401  (re-exported: the names callers use here)
    INSTALL_HINT,
    KERNEL,
    MEM,
    MODULE_DIR,
    MODULES,
    ROOT,
    GuestError,
    GuestResult,
    GuestTimeout,
    _mem_bytes,
    guest_env,
    guest_reason,
    init_script,
    rw_dirs,
    umid_of,
    uml_command,
    venv_dir,
)

EXIT_TIMEOUT = 124  # as timeout(1)
EXIT_GUEST = 125  # the guest itself failed (no vcan0, no boot): not the command's status
#: linux.uml runs under this shell: when this process dies (PR_SET_PDEATHSIG sends the shell
#: SIGTERM) it SIGKILLs linux.uml's process group (linux.uml calls setsid), removes the call's
#: temporary folder, then SIGKILLs its own group
WATCHDOG = ("trap 'kill -KILL -$p $p; sleep 0.2; rm -rf \"$VCAN_GUEST_TMP\"; kill -KILL 0' "
            "TERM HUP; \"$@\" & p=$!; wait $p")


def run_in_guest(argv: list[str], cwd: Path | None = None, timeout_s: float = 600.0,
                 echo: bool = False, env: dict[str, str] | None = None, mem: str = MEM,
                 setup_vcan: bool = True, batch: bool = True) -> GuestResult:
    """Run ``argv`` in a fresh guest with vcan0 up; its exit status and output.

    ``echo`` copies the command's output to this process's stdout/stderr as it comes.
    ``batch``: the command (and all it starts) runs under SCHED_BATCH (``chrt -b 0``).
    ``setup_vcan=False`` leaves the CAN modules out (to test that a missing vcan0 fails).
    Raises :class:`GuestError` when the guest fails, :class:`GuestTimeout` after
    ``timeout_s``; the guest is gone when this returns or raises."""
    reason = guest_reason()
    if reason:
        raise GuestError(f"no user-mode Linux guest: {reason}")
    cwd = Path(cwd or ROOT).resolve()
    tmp = Path(tempfile.mkdtemp(prefix="vcan-guest-"))
    out_r, out_w = os.pipe()
    err_r, err_w = os.pipe()
    t0 = time.time()
    proc = None
    chunks: dict[int, list[bytes]] = {out_r: [], err_r: []}
    try:
        (tmp / "init").write_text(init_script(argv, cwd, guest_env(env), tmp, setup_vcan,
                                              batch))
        (tmp / "init").chmod(0o755)
        uenv = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "VCAN_GUEST_TMP": str(tmp),
                "TMPDIR": "/dev/shm" if _shm_room(mem) else str(tmp)}
        with open(tmp / "kernel.log", "wb") as klog:
            proc = subprocess.Popen(["/bin/sh", "-c", WATCHDOG, "vcan-guest",
                                     *uml_command(tmp, out_w, err_w, mem)],
                                    stdin=subprocess.DEVNULL, stdout=klog, stderr=klog,
                                    pass_fds=(out_w, err_w), start_new_session=True, env=uenv,
                                    preexec_fn=pdeathsig(signal.SIGTERM))
        os.close(out_w)
        os.close(err_w)
        out_w = err_w = -1
        _pump(chunks, {out_r: sys.stdout.buffer, err_r: sys.stderr.buffer} if echo else {},
              t0 + timeout_s, proc)
        proc.wait(timeout=max(1.0, t0 + timeout_s - time.time()))
    except (subprocess.TimeoutExpired, _Deadline) as exc:
        raise GuestTimeout(f"the guest ran out of its {timeout_s:.0f} s (killed)",
                           b"".join(chunks[out_r]), b"".join(chunks[err_r])) from exc
    finally:
        if proc is not None:
            _kill_guest(proc, umid_of(tmp))
        for fd in (out_r, err_r, out_w, err_w):
            if fd >= 0:
                with contextlib.suppress(OSError):
                    os.close(fd)
        status, ready, klog_tail = _read_ctl(tmp)
        shutil.rmtree(tmp, ignore_errors=True)
    wall = time.time() - t0
    out, err = b"".join(chunks[out_r]), b"".join(chunks[err_r])
    if status is None:
        raise GuestError(f"the guest stopped without running the command (exit code "
                         f"{proc.returncode}); kernel log:\n{klog_tail}", out, err)
    if status.startswith("guest-error"):
        raise GuestError(f"the guest failed: {status.removeprefix('guest-error ')}", out, err)
    return GuestResult(int(status), out, err, (ready - t0) if ready else None, wall)


class _Deadline(Exception):
    pass


def _pump(chunks: dict[int, list[bytes]], copy: dict[int, BinaryIO], deadline: float,
          proc: subprocess.Popen) -> None:
    """Read both pipes until the guest closes them (it exits), keeping (and echoing) all."""
    sel = selectors.DefaultSelector()
    for fd in chunks:
        sel.register(fd, selectors.EVENT_READ)
    open_fds = set(chunks)
    while open_fds:
        left = deadline - time.time()
        if left <= 0:
            raise _Deadline()
        for key, _ in sel.select(timeout=min(left, 0.5)):
            data = os.read(key.fd, 65536)
            if not data:
                sel.unregister(key.fd)
                open_fds.discard(key.fd)
                continue
            chunks[key.fd].append(data)
            if key.fd in copy:
                copy[key.fd].write(data)
                copy[key.fd].flush()
    sel.close()


def guest_pids(umid: str) -> list[int]:
    """Running processes (zombies aside) with an argument ``umid=UMID...`` (the whole umid,
    or its start: ``vcan-PID-`` for every guest of process PID)."""
    needle = f"umid={umid}".encode()
    out = []
    for e in os.listdir("/proc"):
        if not e.isdigit():
            continue
        try:
            with open(f"/proc/{e}/cmdline", "rb") as fh:
                if not any(a.startswith(needle) for a in fh.read().split(b"\0")):
                    continue
            with open(f"/proc/{e}/stat", "rb") as fh:
                stat = fh.read()
        except OSError:
            continue
        if stat[stat.rfind(b")") + 2:][:1] not in (b"Z", b"X"):
            out.append(int(e))
    return out


def _kill_guest(proc: subprocess.Popen, umid: str) -> None:
    """SIGKILL to the watchdog's group, linux.uml's group and every process of the guest,
    until none of them runs."""
    deadline = time.monotonic() + 10.0
    while True:
        pids = guest_pids(umid)
        for pid in pids:
            with contextlib.suppress(OSError):
                _killpg(os.getpgid(pid), signal.SIGKILL)
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        _killpg(proc.pid, signal.SIGKILL)
        if (not pids and not _group_running(proc.pid)) or time.monotonic() > deadline:
            break
        time.sleep(0.01)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=10)


def _shm_room(mem: str) -> bool:
    try:
        return shutil.disk_usage("/dev/shm").free > _mem_bytes(mem) + (256 << 20)
    except OSError:
        return False


def _read_ctl(tmp: Path) -> tuple[str | None, float | None, str]:
    def read(name: str) -> str | None:
        try:
            return (tmp / name).read_text(errors="replace").strip()
        except OSError:
            return None

    ready = read("ready")
    klog = read("kernel.log") or ""
    with contextlib.suppress(ValueError, TypeError):
        return read("status"), float(ready), "\n".join(klog.splitlines()[-30:])
    return read("status"), None, "\n".join(klog.splitlines()[-30:])


def run_hint(transport: str) -> str:
    """For ``hil run``: how to run a socketcan run in the guest where the host cannot (appended
    to the reason, one line)."""
    if transport != "socketcan" or os.environ.get("TORK_VCAN_GUEST") == "1":
        return ""
    v = venv_dir()
    hil = Path(v, "bin", "hil") if v else Path("hil")
    with contextlib.suppress(ValueError):
        hil = hil.relative_to(Path.cwd())
    args = sys.argv[1:] if sys.argv[1:2] == ["run"] else ["run", "SCENARIO", "--transport",
                                                           "socketcan"]
    cmd = shlex.join([str(hil), "vcan-shell", "--", str(hil), *args])
    missing = guest_reason()
    if missing:
        return f"; or in a user-mode Linux guest ({INSTALL_HINT}): {cmd}"
    return f"; run it in a user-mode Linux guest with kernel CAN: {cmd}"


def main(argv: list[str], timeout_s: float = 3600.0) -> int:
    """``hil vcan-shell -- COMMAND...``: the command's exit status (124 timeout, 125 guest)."""
    if argv[:1] == ["--"]:
        argv = argv[1:]
    if not argv:
        print("usage: hil vcan-shell [--timeout S] -- COMMAND...", file=sys.stderr)
        return 2

    def on_term(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    # SIGINT too, explicitly: Python raises KeyboardInterrupt only where SIGINT was SIG_DFL at
    # start-up, and a command started in the background by a non-interactive shell (``make
    # test &``, nohup) inherits SIGINT ignored; Ctrl-C to the group then left the guest running
    old = {s: signal.signal(s, on_term) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        r = run_in_guest(argv, Path.cwd() if Path.cwd().resolve().is_relative_to(ROOT)
                         else ROOT, timeout_s, echo=True)
    except GuestTimeout as exc:
        print(f"hil vcan-shell: {exc}", file=sys.stderr)
        return EXIT_TIMEOUT
    except GuestError as exc:
        print(f"hil vcan-shell: {exc}", file=sys.stderr)
        return EXIT_GUEST
    except KeyboardInterrupt:
        print("hil vcan-shell: interrupted; the guest was killed", file=sys.stderr)
        return 130
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    return r.returncode
