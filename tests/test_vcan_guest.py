"""The user-mode Linux guest (hil/vcan_guest.py, ``hil vcan-shell``) seen from the host.

Each test boots its own guest (about 2.5 s): exit status and output come back unchanged, the
host's root is read-only inside and the checkout read-write, /tmp is private, a guest without
vcan0 fails loudly, and no guest process is left after a normal end, a timeout, or Ctrl-C.
Where the host kernel has no CAN, ``hil run --transport socketcan`` says in one line how to
run it in the guest. (The socketcan tests themselves run inside the guest: socketcan_guest.py.)
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

import pytest

from hil.orchestrate import vcan_reason
from hil.vcan_guest import (
    GuestError,
    GuestTimeout,
    guest_pids,
    guest_reason,
    run_in_guest,
)

ROOT = Path(__file__).resolve().parents[1]
pytestmark = [
    pytest.mark.skipif(guest_reason() is not None,
                       reason=f"no user-mode Linux guest: {guest_reason()}"),
    pytest.mark.skipif(os.environ.get("TORK_VCAN_GUEST") == "1",
                       reason="inside the vcan guest already (no guest in the guest)"),
    # under pytest-xdist: on the worker that runs the socketcan tests' guest, one guest at a time
    pytest.mark.xdist_group("vcan-guest"),
]


def _mine(pid: int | None = None) -> list[int]:
    return guest_pids(f"vcan-{pid or os.getpid()}-")


def test_status_output_and_mounts_pass_through():
    """Through ``hil vcan-shell``: the command's exit status, stdout and stderr unchanged."""
    probe = ROOT / "build" / f"vcan-probe-{uuid.uuid4().hex}"
    probe.parent.mkdir(exist_ok=True)  # a fresh clone has no build/ yet
    host_tmp = Path("/tmp") / f"vcan-probe-{uuid.uuid4().hex}"
    host_tmp.write_text("host")
    script = (f"printf 'out\\r\\n\\001'; echo err >&2; ip -o link show vcan0; "
              f"touch /usr/vcan-probe 2>&1 || echo root-read-only; "
              f"test -e {host_tmp} || echo tmp-private; echo guest > /tmp/x; "
              f"echo written > {probe}; echo cwd=$(pwd) python=$(command -v python); "
              f"chrt -p $$; exit 3")
    try:
        p = _hil("vcan-shell", "--", "sh", "-c", script)
        out_b, err = p.communicate(timeout=120)
        out = out_b.decode(errors="replace")
        seen = f"stdout {out_b!r}, stderr {err!r}"
        assert p.returncode == 3, seen
        assert out_b.startswith(b"out\r\n\x01"), seen  # bytes unchanged (raw serial line)
        assert err == b"err\n", seen
        assert "vcan0:" in out and "UP" in out.split("vcan0:")[1].split("\n")[0], seen
        assert "root-read-only" in out and "Read-only file system" in out, seen
        assert "tmp-private" in out, seen
        assert f"cwd={ROOT} python={sys.prefix}/bin/python" in out, seen  # the venv first
        assert probe.read_text() == "written\n"  # the checkout is shared read-write
        assert "policy: SCHED_BATCH" in out, seen  # one context switch per hand-over
    finally:
        probe.unlink(missing_ok=True)
        host_tmp.unlink()
    assert _mine(p.pid) == []


def test_a_guest_without_vcan0_fails_loudly():
    with pytest.raises(GuestError, match="vcan0 is missing inside the guest") as e:
        run_in_guest(["true"], timeout_s=120, setup_vcan=False)
    assert b"vcan0 is missing" in e.value.stderr
    assert _mine() == []


def test_a_timeout_kills_every_guest_process():
    t0 = time.monotonic()
    with pytest.raises(GuestTimeout):
        run_in_guest(["sleep", "60"], timeout_s=5.0)
    assert time.monotonic() - t0 < 20.0
    assert _mine() == [] and _folders(os.getpid()) == []


def _hil(*args, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "hil.cli", *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)


def _as_a_background_job() -> None:
    """In the child before exec: SIGINT and SIGQUIT ignored, as a non-interactive shell starts
    a command with ``&`` (a ``make test &``): Python then installs no KeyboardInterrupt."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGQUIT, signal.SIG_IGN)


def test_ctrl_c_to_vcan_shell_kills_the_guest():
    """Even when vcan-shell inherits SIGINT ignored (it failed so in a background ``make
    test``: 30 s, then the guest ran on): it handles SIGINT itself, like ``hil run``."""
    p = _hil("vcan-shell", "--", "sh", "-c", "echo ready; exec sleep 60",
             start_new_session=True, preexec_fn=_as_a_background_job)
    try:
        assert p.stdout.readline() == b"ready\n"
        assert _mine(p.pid)  # the guest runs
        os.killpg(p.pid, signal.SIGINT)  # what Ctrl-C sends to the terminal's group
        _, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    assert b"interrupted" in err
    assert _mine(p.pid) == []


def _folders(pid: int) -> list[Path]:
    """The temporary folders of process ``pid``'s guests (each holds linux.uml's umid dir)."""
    return [d.parent for d in Path(tempfile.gettempdir()).glob(f"vcan-guest-*/vcan-{pid}-*")]


def test_the_guest_goes_when_its_parent_is_killed_outright():
    p = _hil("vcan-shell", "--", "sh", "-c", "echo ready; exec sleep 60")
    assert p.stdout.readline() == b"ready\n"
    assert _mine(p.pid) and _folders(p.pid)
    p.kill()
    p.wait()
    deadline = time.monotonic() + 10.0
    while (_mine(p.pid) or _folders(p.pid)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _mine(p.pid) == []
    assert _folders(p.pid) == []  # the watchdog removed the call's temporary folder


@pytest.mark.skipif(vcan_reason() is None, reason="this host's kernel has vcan0")
def test_hil_run_socketcan_without_kernel_can_says_how_in_one_line(tmp_path):
    p = _hil("run", "hil/scenarios/smoke_10s.toml", "--transport", "socketcan", "--out",
             str(tmp_path / "run"))
    _, err = p.communicate(timeout=60)
    lines = err.decode().strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1, lines
    assert "Traceback" not in lines[0]
    assert "vcan-shell --" in lines[0]
    assert "run hil/scenarios/smoke_10s.toml --transport socketcan" in lines[0]
