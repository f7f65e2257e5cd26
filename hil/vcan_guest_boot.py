"""What the user-mode Linux guest of :mod:`hil.vcan_guest` is booted with: the kernel and
its CAN modules, linux.uml's command line, the guest's init script and environment, and
whether a guest can boot here at all (:func:`guest_reason`). Pure text and paths; starting,
watching and killing the guest is :mod:`hil.vcan_guest`'s.

    linux.uml mem=1536M root=/dev/root rootfstype=hostfs rootflags=/ ro
              init=TMP/init quiet pty.legacy_count=0 con=null con0=null,fd:2 ssl=null
              ssl0=null,fd:OUT ssl1=null,fd:ERR uml_dir=TMP umid=vcan-PID-TAG

- ``root=/dev/root rootfstype=hostfs rootflags=/ ro``: the guest's root is the host's ``/``
  through hostfs, mounted read-only. ``init=TMP/init`` is a shell script written for this call
  in a host temporary folder TMP (no systemd): it mounts proc, sysfs, a tmpfs on ``/tmp``
  (the guest's private temporary directory, gone with the guest), ``/run`` and ``/dev/shm``,
  mounts the checkout and the venv read-write over themselves (``mount -t hostfs -o PATH none
  PATH``) and TMP on ``/run/ctl`` (where it writes the status), sets ``lo`` up, loads the CAN
  modules with ``insmod`` and brings vcan0 up (``ip link add dev vcan0 type vcan``, ``ip link
  set vcan0 up``). A vcan0 that is not up is an error of the call (:class:`GuestError`, with
  the guest's message), never a skip. Then it runs the command in the checkout (or ``cwd``)
  with a clean environment (the venv's ``bin`` first on PATH, ``HOME=/tmp``,
  ``TORK_VCAN_GUEST=1``), stdin ``/dev/null``, under SCHED_BATCH (``chrt -b 0``, inherited
  by all it starts), writes its exit status to ``/run/ctl/status``, syncs and powers off
  (``echo o > /proc/sysrq-trigger``). SCHED_BATCH: the guest has one CPU, and without wakeup
  preemption a hand-over between two processes (one sends, the other wakes) costs one
  context switch instead of three (lockstep over vcan0 in the ordinary class: 7.9 -> 2.1 per
  tick, loop real-time factor 5.3x -> 9.0x). The orchestrator now runs plant and autopilot in
  SCHED_FIFO where it may (root in the guest), which does the same for them; SCHED_BATCH
  still serves everything else the command starts (pytest, candump, a python-can script).
- ``ssl0``/``ssl1``: the guest's serial lines ``/dev/ttyS0`` and ``ttyS1`` (set raw, so bytes
  pass unchanged) are the command's stdout and stderr; on the host they are the write ends of
  two pipes (``fd:N``) that this module reads while the guest runs (echoed live and kept).
- ``con=null con0=null,fd:2``: the kernel's console (its messages, and init's before the serial
  lines are set) goes to ``TMP/kernel.log``, with linux.uml's own stdout and stderr; its tail
  is shown when the guest fails. ``quiet`` keeps it short.
- ``pty.legacy_count=0``: no BSD ptys (the kernel's default registers 256 pairs, 512 tty
  devices, at boot; nothing here uses them, Unix98 ptys stay): a boot to power-off measured
  0.51-0.55 s of host CPU with it, 1.43-1.50 s without (``initcall_debug``: ``pty_init`` was
  the longest initcall; under load 12-17 s wall against 56-66 s).
- ``mem=``: the guest's RAM, a sparse file that linux.uml maps from ``$TMPDIR`` (set to
  ``/dev/shm`` when it has room, else TMP); untouched pages cost nothing.
- ``uml_dir=TMP umid=vcan-PID-TAG``: linux.uml's pid file and mconsole socket go to TMP, not
  ``~/.uml``.
"""

from __future__ import annotations

import os
import shlex
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = ["INSTALL_HINT", "KERNEL", "MEM", "MODULES", "MODULE_DIR", "ROOT", "GuestError",
           "GuestResult", "GuestTimeout", "guest_env", "guest_reason", "init_script",
           "rw_dirs", "uml_command", "umid_of", "venv_dir"]

ROOT = Path(__file__).resolve().parents[1]
KERNEL = Path("/usr/bin/linux.uml")
MODULE_DIR = Path("/usr/lib/uml/modules")
#: in load order (vcan needs can-dev; can-raw needs can)
MODULES = ("net/can/can.ko", "net/can/can-raw.ko", "drivers/net/can/dev/can-dev.ko",
           "drivers/net/can/vcan.ko")
MEM = "1536M"
INSTALL_HINT = "apt-get install user-mode-linux kmod (or `make tools` as root)"


class GuestError(RuntimeError):
    """The guest failed (did not boot, no vcan0 in it, ...); the message says why."""

    def __init__(self, message: str, stdout: bytes = b"", stderr: bytes = b"") -> None:
        super().__init__(message)
        self.stdout, self.stderr = stdout, stderr


class GuestTimeout(GuestError):
    """The call ran out of time; the guest was killed."""


@dataclass
class GuestResult:
    returncode: int
    stdout: bytes
    stderr: bytes
    boot_s: float | None  # from starting linux.uml to vcan0 up, just before the command
    wall_s: float


def guest_reason() -> str | None:
    """None when the guest can boot here, else what is missing."""
    if not KERNEL.exists():
        return f"{KERNEL} is missing ({INSTALL_HINT})"
    if shutil.which("insmod", path=f"{os.environ.get('PATH', '')}:/usr/sbin:/sbin") is None:
        return f"insmod is missing ({INSTALL_HINT})"
    if not any((d / "kernel" / MODULES[-1]).exists() for d in _module_dirs()):
        return f"no vcan module under {MODULE_DIR} ({INSTALL_HINT})"
    return None


def _module_dirs() -> list[Path]:
    return sorted(MODULE_DIR.glob("*")) if MODULE_DIR.is_dir() else []


def venv_dir() -> Path | None:
    """The project's venv: ``.venv`` of the checkout, else the running one."""
    if (ROOT / ".venv" / "bin" / "python").exists():
        return ROOT / ".venv"
    return Path(sys.prefix) if sys.prefix != sys.base_prefix else None


def rw_dirs() -> list[Path]:
    """What the guest may write: the checkout, and the venv when it lies outside it."""
    out = [ROOT]
    v = venv_dir()
    if v is not None and not v.resolve().is_relative_to(ROOT):
        out.append(v.resolve())
    return out


def _mem_bytes(mem: str) -> int:
    units = {"K": 1 << 10, "M": 1 << 20, "G": 1 << 30}
    return int(mem[:-1]) * units[mem[-1].upper()] if mem[-1].upper() in units else int(mem)


def init_script(argv: list[str], cwd: Path, env: dict[str, str], ctl: Path,
                setup_vcan: bool = True, batch: bool = True) -> str:
    """The guest's init (``init=``): mounts, vcan0, the command, its status, power off."""
    for d in [*rw_dirs(), cwd]:
        if "," in str(d) or not str(d).startswith("/"):
            raise GuestError(f"cannot share {d} with the guest (an absolute path without ',')")
    q = shlex.quote
    # a directory under /tmp (a checkout in mktemp -d) is hidden by the private tmpfs: its
    # mount point is made there first (elsewhere the read-only root already has it)
    mounts = "\n".join(f"mkdir -p {q(str(d))} 2>/dev/null; "
                       f"mount -t hostfs -o {q(str(d))} none {q(str(d))} || "
                       f"fail 'cannot mount {d} read-write'" for d in rw_dirs())
    # no subshell and few programs: in the guest every fork and exec costs a new host process
    # (one line per module, its /sys/module name from here; one ``ip -batch`` for the links)
    mods = "".join(f"[ -d /sys/module/{Path(m).stem.replace('-', '_')} ] || "
                   f"insmod \"$M/{m}\" || fail {q('insmod ' + m + ' failed')}\n"
                   for m in MODULES)
    links = ("link set lo up\nlink add dev vcan0 type vcan\nlink set vcan0 up" if setup_vcan
             else "link set lo up")
    vcan = mods if setup_vcan else ""
    envs = " ".join(f"{k}={q(v)}" for k, v in sorted(env.items()))
    return f"""#!/bin/sh
# the init of one hil.vcan_guest call (written by hil/vcan_guest_boot.py)
PATH=/usr/sbin:/usr/bin:/sbin:/bin; export PATH
off() {{ sync; echo o > /proc/sysrq-trigger; sleep 30; }}
fail() {{ echo "vcan-guest: $*" >&2; echo "guest-error $*" > /run/ctl/status; off; }}
mount -t proc proc /proc; mount -t sysfs sysfs /sys
stty -F /dev/ttyS0 raw -echo && stty -F /dev/ttyS1 raw -echo && exec >/dev/ttyS0 2>/dev/ttyS1
mount -t tmpfs -o mode=1777 tmpfs /tmp && mount -t tmpfs tmpfs /run && mkdir /run/ctl
mount -t hostfs -o {q(str(ctl))} none /run/ctl || {{ echo "vcan-guest: no /run/ctl" >&2; off; }}
mkdir -p /dev/shm && mount -t tmpfs -o mode=1777 tmpfs /dev/shm
{mounts}
read R < /proc/sys/kernel/osrelease; M=/usr/lib/uml/modules/$R/kernel
{vcan}ip -batch - <<'LINKS' || fail "ip -batch ({links.replace(chr(10), '; ')}) failed"
{links}
LINKS
F=0; {{ read F < /sys/class/net/vcan0/flags; }} 2>/dev/null
[ $(( ${{F:-0}} & 1 )) = 1 ] || \\
  fail "vcan0 is missing inside the guest (kernel $R): no socketcan here"
date +%s.%N > /run/ctl/ready
cd {q(str(cwd))} || fail "cannot cd to {cwd}"
B=; {"command -v chrt >/dev/null && B='chrt -b 0'" if batch else ":"}
$B env -i {envs} {" ".join(q(a) for a in argv)} </dev/null
echo $? > /run/ctl/status
off
"""


def guest_env(extra: dict[str, str] | None = None) -> dict[str, str]:
    v = venv_dir()
    path = "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"
    env = {"PATH": f"{v}/bin:{path}" if v else path, "HOME": "/tmp", "TMPDIR": "/tmp",
           "LANG": "C.UTF-8", "TERM": "dumb", "MPLBACKEND": "Agg", "TORK_VCAN_GUEST": "1"}
    if v is not None:
        env["VIRTUAL_ENV"] = str(v)
    env.update(extra or {})
    return env


def umid_of(tmp: Path) -> str:
    """The guest's name (linux.uml's ``umid=``): this process's pid and the call's folder."""
    return f"vcan-{os.getpid()}-{tmp.name.removeprefix('vcan-guest-')}"


def uml_command(tmp: Path, out_fd: int, err_fd: int, mem: str = MEM) -> list[str]:
    return [str(KERNEL), f"mem={mem}", "root=/dev/root", "rootfstype=hostfs", "rootflags=/",
            "ro", f"init={tmp / 'init'}", "quiet", "pty.legacy_count=0", "con=null",
            "con0=null,fd:2", "ssl=null", f"ssl0=null,fd:{out_fd}", f"ssl1=null,fd:{err_fd}",
            f"uml_dir={tmp}", f"umid={umid_of(tmp)}"]
