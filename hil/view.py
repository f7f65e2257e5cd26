"""`hil view DIR`: the rerun viewer on a run folder (every process's .rrd, one recording; it
needs a display: without one, a line pointing at ``--web`` and exit 2);
`hil view DIR --web`: rerun's web viewer served on 127.0.0.1 for a browser (no display needed).

The viewer also serves gRPC for SDKs to connect to; rerun binds that to 0.0.0.0 unless told
otherwise, so it is started with ``--bind 127.0.0.1`` (rerun-cli 0.41, the pinned version, has
the option; a rerun without it refuses to start instead of listening on every interface).
``--web`` runs ``rerun --serve-web`` (an HTTP server with the web viewer and a gRPC server that
serves the recordings), both on loopback, on the ports asked for (0: free ports chosen by
rerun), and prints the URL to open once rerun says it is listening. ``hil run --view`` starts
the same server empty and the processes stream into it while the run goes
(:data:`hil.recording.LIVE_ENV`).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

#: where the viewer's gRPC server listens: loopback only
BIND = "127.0.0.1"
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_URL = re.compile(r"connect at (http://\S+)")


def _files(run_dir: Path) -> list[str]:
    files = sorted(str(p) for p in run_dir.glob("*.rrd"))
    if not files:
        raise FileNotFoundError(f"{run_dir}: no .rrd recordings (was the run made with rerun?)")
    return files


def rerun_exe() -> str:
    return shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))


def view_command(run_dir: Path) -> list[str]:
    return [rerun_exe(), "--bind", BIND, *_files(run_dir)]


def has_display(env=None) -> bool:
    """Whether the native viewer can open a window (X11 or Wayland in the environment)."""
    import os

    env = os.environ if env is None else env
    return any(env.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"))


def open_native(cmd: list[str]) -> int:
    """`hil view DIR`: the native viewer; without a display one line naming ``--web`` and
    exit 2 (rerun itself would stop with exit 1 and a winit error)."""
    if not has_display():
        print("hil view: no display (DISPLAY and WAYLAND_DISPLAY are unset): use "
              "`hil view DIR --web` and open the URL it prints", file=sys.stderr)
        return 2
    return subprocess.call(cmd)


def web_command(run_dir: Path, web_port: int = 0, grpc_port: int = 0) -> list[str]:
    """``rerun --serve-web`` on loopback: the web viewer on ``web_port``, gRPC on
    ``grpc_port`` (0: any free port)."""
    for name, p in (("--web-port", web_port), ("--grpc-port", grpc_port)):
        if not 0 <= int(p) <= 65535:
            raise ValueError(f"{name} must be in 0..65535, got {p}")
    return [rerun_exe(), "--bind", BIND, "--serve-web", "--web-viewer-port", str(int(web_port)),
            "--port", str(int(grpc_port)), *_files(run_dir)]


def web_url(line: str) -> str | None:
    """The URL to open from a line of rerun's log ("... connect at http://...")."""
    m = _URL.search(_ANSI.sub("", line))
    if not m:
        return None
    # rerun names the gRPC server "localhost"; it listens on 127.0.0.1 only
    return m.group(1).replace("localhost", BIND)


def grpc_url_of(web: str) -> str:
    """The gRPC proxy URL an SDK streams to, from the web viewer's URL (its ``url=`` query)."""
    from urllib.parse import parse_qs, urlparse

    (grpc,) = parse_qs(urlparse(web).query)["url"]
    return grpc.replace("localhost", BIND)


def start_web(run_dir: Path | None, web_port: int = 0, grpc_port: int = 0,
              timeout_s: float = 60.0, env: dict | None = None) -> tuple[subprocess.Popen, str]:
    """Start the web viewer; returns the process and the URL once rerun is listening (a
    RuntimeError, the process stopped, when it does not say so within ``timeout_s``).
    ``run_dir`` None: an empty viewer that SDKs stream into (``hil run --view``, the gRPC URL
    from :func:`grpc_url_of`)."""
    cmd = web_command(run_dir, web_port, grpc_port) if run_dir is not None else [
        rerun_exe(), "--bind", BIND, "--serve-web", "--web-viewer-port", str(int(web_port)),
        "--port", str(int(grpc_port))]
    # a session of its own: the `rerun` wrapper script runs the viewer binary as its child,
    # so stopping means signalling the group (stop_web)
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=env, start_new_session=True)
    deadline = time.monotonic() + timeout_s
    seen: list[str] = []
    assert proc.stdout is not None
    try:
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break  # rerun exited
            seen.append(line)
            url = web_url(line)
            if url:
                return proc, url
    except BaseException:  # Ctrl-C or a stop signal while it starts: no viewer left behind
        stop_web(proc)
        raise
    stop_web(proc)
    tail = _ANSI.sub("", "".join(seen[-10:]))
    raise RuntimeError(f"rerun's web viewer did not start within {timeout_s:g} s:\n{tail}")


def stop_web(proc: subprocess.Popen, grace_s: float = 5.0) -> None:
    """Stop a viewer of :func:`start_web` and its child (SIGTERM to its group, then SIGKILL)."""
    import os
    import signal

    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            break
        try:
            proc.wait(grace_s)
            break
        except subprocess.TimeoutExpired:
            continue
    proc.wait()


def serve_web(run_dir: Path, web_port: int = 0, grpc_port: int = 0) -> int:
    """`hil view DIR --web`: print the URL, serve until Ctrl-C or SIGTERM (the viewer stopped,
    exit 0) or rerun exits (its code). The viewer runs in a session of its own, so a signal to
    ``hil`` alone must stop it here (else it would serve on, orphaned)."""
    import signal

    def stop(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    old = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGHUP)}
    proc = None
    try:
        proc, url = start_web(run_dir, web_port, grpc_port)
        print(f"web viewer: {url}  (Ctrl-C to stop)", flush=True)
        assert proc.stdout is not None
        for _ in proc.stdout:  # keep reading so rerun never blocks on its log
            pass
        return proc.wait()
    except KeyboardInterrupt:
        if proc is not None:
            stop_web(proc)
        return 0
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
