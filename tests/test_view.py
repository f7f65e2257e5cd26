"""`hil view`: the rerun viewer it starts listens on loopback only."""

from __future__ import annotations

import os
import re
import socket
import subprocess
from pathlib import Path

import pytest

from hil.view import view_command

ANSI = re.compile(r"\x1b\[[0-9;]*m")


def test_view_command_binds_loopback(tmp_path):
    (tmp_path / "plant.rrd").write_bytes(b"x")
    cmd = view_command(tmp_path)
    assert cmd[1:3] == ["--bind", "127.0.0.1"] and cmd[-1].endswith("plant.rrd")


def test_view_without_a_display_points_at_web(tmp_path, monkeypatch, capsys):
    """`hil view DIR` with no X11/Wayland display: one line naming --web, exit 2 (not rerun's
    winit error and exit 1)."""
    from hil.cli import main
    from hil.view import has_display

    (tmp_path / "plant.rrd").write_bytes(b"x")
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(k, raising=False)
    assert not has_display() and has_display({"DISPLAY": ":0"})
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "hil view DIR --web" in err[0]


def _port_free(port: int) -> bool:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))  # refused too while anyone listens on 0.0.0.0:port
        except OSError:
            return False
    return True


@pytest.mark.serial  # rerun's default port 9876, and its listen line races the window error
def test_the_viewer_listens_on_127_0_0_1(tmp_path):
    """Started as `hil view` starts it, the viewer's gRPC server binds 127.0.0.1 (rerun's own
    default is 0.0.0.0). Without a display the viewer exits right after it starts listening."""
    rr = pytest.importorskip("rerun")
    rec = rr.RecordingStream("hil-view-test")
    rec.save(str(tmp_path / "plant.rrd"))
    rec.log("x", rr.Scalars(1.0))
    rec.flush()
    rec.disconnect()
    cmd = view_command(tmp_path)
    if not Path(cmd[0]).exists():
        pytest.skip(f"no rerun executable at {cmd[0]}")
    if not _port_free(9876):
        pytest.skip("the viewer's port 9876 is taken (a viewer is running)")
    home = tmp_path / "home"  # rerun's config and analytics state: a first run, none sent
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")}
    env.update(HOME=str(home), XDG_CONFIG_HOME=str(home / ".config"),
               XDG_DATA_HOME=str(home / ".local" / "share"))
    for _ in range(3):  # the viewer may fail on the missing display before it logs the line
        r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60)
        out = ANSI.sub("", r.stdout + r.stderr)
        m = re.search(r"Listening for gRPC connections on (\S+):\d+", out)
        if m:
            break
    assert m, out[-2000:]
    assert m.group(1) == "127.0.0.1"


# --- the recording's layout and entities (hil/recording.py), the web viewer (hil/view.py) ------

CHUNK = re.compile(r"with (\d+) rows .*? - (/\S*) - data columns: \[([^\]]*)\]")


def _timeline_run(tmp_path, n=200):
    """A plant recording written the way the plant process writes it."""
    import numpy as np

    from hil.recording import Timeline

    tl = Timeline("rec-test", tmp_path / "plant.rrd")
    ticks = np.arange(n + 1)
    t = ticks * 0.01
    for name, v in (("u", 1.54 + 0 * t), ("z", 0.01 * ticks), ("phi_deg", 0 * t),
                    ("theta_deg", np.sin(t)), ("psi_deg", 20 * t)):
        tl.scalars(f"/plant/state/{name}", ticks, t, v)
    tl.scalars("/plant/actuators/x_prop", ticks[:-1], t[:-1], 5 + 0 * t[:-1])
    tl.points("/world/vehicle", ticks, t, np.column_stack([1.54 * t, 0 * t, 0.01 * ticks]))
    tl.blueprint()
    tl.close()
    return n


def _chunks(path):
    exe = view_command(path.parent)[0]
    if not Path(exe).exists():
        pytest.skip(f"no rerun executable at {exe}")
    r = subprocess.run([exe, "rrd", "print", str(path)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    out = ANSI.sub("", r.stdout + r.stderr)
    rows: dict[str, int] = {}
    cols: dict[str, set] = {}
    for m in CHUNK.finditer(out):
        rows[m.group(2)] = rows.get(m.group(2), 0) + int(m.group(1))
        cols.setdefault(m.group(2), set()).update(c.strip() for c in m.group(3).split())
    return out, rows, cols


def test_recording_units_depth_up_pose_every_tick_and_colours(tmp_path):
    n = _timeline_run(tmp_path)
    out, rows, cols = _chunks(tmp_path / "plant.rrd")
    # units in the paths; bare names gone
    for p in ("/plant/state/u_m_s", "/plant/state/z_m", "/plant/actuators/x_prop_n"):
        assert "Scalars:scalars" in cols[p], p
    assert "/plant/state/u" not in rows and "/plant/state/z" not in rows
    assert rows["/plant/state/minus_z_m"] >= n + 1  # depth drawn up = -z
    # the pose on every tick, the hull a box of the REMUS's size
    assert rows["/world/vehicle_pose"] == n + 1
    assert "Transform3D:quaternion" in cols["/world/vehicle_pose"]
    assert "Boxes3D:half_sizes" in cols["/world/vehicle_pose/hull"]
    # command vs delivered styled apart; the blueprint stored beside the data
    assert "SeriesLines:colors" in cols["/plant/actuators/x_prop_n"]
    assert "Blueprint" in out


def test_blueprint_panels_whole_mission_on_sim_time():
    from hil.recording import COLOURS, HULL_HALF_SIZES_M, thesis_blueprint

    bp = thesis_blueprint()
    views = []

    def walk(c):
        for x in getattr(c, "contents", None) or []:
            if hasattr(x, "class_identifier"):
                views.append(x)
            else:
                walk(x)

    walk(bp.root_container)
    names = [str(v.name) for v in views]
    for name in ("Fig 7.2 speed u (m/s)", "Fig 7.3 roll phi (deg)", "Fig 7.3 roll rate p (deg/s)",
                 "Fig 7.4 heading psi (deg)", "Fig 7.5 depth: -z (m, up; deeper is lower)",
                 "Fig 7.6 path and vehicle (m, NED)", "bus counters (frames)",
                 "autopilot compute time (us)", "plant lockstep wait (ms)"):
        assert name in names, name
    # every plot and the 3D view show the whole mission on sim_time
    for v in views:
        if str(v.class_identifier) in ("TimeSeries", "3D"):
            assert "VisibleTimeRanges" in v.properties, v.name
    assert str(bp.time_panel.timeline) == "sim_time"
    assert HULL_HALF_SIZES_M == pytest.approx((0.665, 0.095, 0.095))
    for q in ("delta_s_deg", "delta_r_deg", "x_prop_n"):
        assert COLOURS[f"/autopilot/cmd/{q}"] != COLOURS[f"/plant/actuators/{q}"]


def _listeners(ports: set[int]) -> set[tuple[str, int]]:
    """Every (address, port) listening on one of ``ports``."""
    r = subprocess.run(["ss", "-ltnH"], capture_output=True, text=True, timeout=10)
    got = set()
    for line in r.stdout.splitlines():
        host, _, port = line.split()[3].rpartition(":")
        if int(port) in ports:
            got.add((host, int(port)))
    return got


@pytest.fixture(scope="module")
def web(tmp_path_factory):
    """One web viewer on a recording, shared by the tests that load its page (each start of
    the viewer costs its own CPU; tests/conftest.py keeps a file's tests on one worker)."""
    from hil.view import start_web

    tmp_path = tmp_path_factory.mktemp("web")
    _timeline_run(tmp_path)
    home = tmp_path / "home"
    env = {**os.environ, "HOME": str(home), "XDG_CONFIG_HOME": str(home / ".config"),
           "XDG_DATA_HOME": str(home / ".local" / "share")}
    exe = view_command(tmp_path)[0]
    if not Path(exe).exists():
        pytest.skip(f"no rerun executable at {exe}")
    proc, url = start_web(tmp_path, timeout_s=240.0, env=env)
    import threading

    threading.Thread(target=lambda: proc.stdout.read(), daemon=True).start()  # drain its log
    yield proc, url
    from hil.view import stop_web

    stop_web(proc, 10.0)  # the wrapper and the viewer binary under it


def test_web_viewer_serves_on_loopback_and_prints_the_url(web):
    import shutil
    import urllib.request

    proc, url = web
    assert url.startswith("http://127.0.0.1:") and "rerun%2Bhttp%3A%2F%2F127.0.0.1" in url
    with urllib.request.urlopen(url, timeout=120) as r:
        page = r.read().decode("utf-8", "replace")
    assert r.status == 200 and "<html" in page.lower()
    if shutil.which("ss"):  # the web server and the gRPC server: loopback only
        from urllib.parse import unquote

        ports = {int(p) for p in re.findall(r"127\.0\.0\.1:(\d+)", unquote(url))}
        assert len(ports) == 2, url
        seen = _listeners(ports)
        assert {p for _, p in seen} == ports and all(h == "127.0.0.1" for h, _ in seen), seen


class Chromium:
    """Headless Chromium driven over the DevTools protocol on a pipe (``--remote-debugging-pipe``:
    JSON messages ended by NUL on fds 3 and 4; no port, nothing to race with other tests)."""

    def __init__(self, browser: str, profile: Path, width: int = 1280, height: int = 800):
        r_in, w_in = os.pipe()  # to the browser (its fd 3)
        r_out, w_out = os.pipe()  # from the browser (its fd 4)

        def fds():  # in the child: the pipes on 3 and 4 (high copies first: no clobbering)
            a, b = os.dup(r_in) + 100, os.dup(w_out) + 100
            os.dup2(r_in, a)
            os.dup2(w_out, b)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen(
            [browser, "--headless", "--no-sandbox", "--use-angle=swiftshader",
             "--enable-unsafe-swiftshader", "--remote-debugging-pipe", "--no-first-run",
             f"--window-size={width},{height}", f"--user-data-dir={profile}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            pass_fds=(3, 4), preexec_fn=fds, start_new_session=True)
        os.close(r_in)
        os.close(w_out)
        self.w, self.r = os.fdopen(w_in, "wb", buffering=0), os.fdopen(r_out, "rb", buffering=0)
        self.buf, self.next_id, self.session = b"", 0, None
        self.size = (width, height)

    def call(self, method: str, timeout_s: float = 120.0, **params):
        """One command; its result (a RuntimeError on an error answer)."""
        import json
        import select
        import time

        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params}
        if self.session:
            msg["sessionId"] = self.session
        self.w.write(json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout_s
        while True:
            while b"\0" in self.buf:
                line, self.buf = self.buf.split(b"\0", 1)
                ans = json.loads(line)
                if ans.get("id") == self.next_id:
                    if "error" in ans:
                        raise RuntimeError(f"{method}: {ans['error']}")
                    return ans.get("result", {})
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self.r], [], [], left)[0]:
                raise TimeoutError(f"{method}: no answer within {timeout_s:g} s")
            chunk = self.r.read(1 << 16)
            if not chunk:
                raise RuntimeError(f"{method}: chromium closed the pipe")
            self.buf += chunk

    def open(self, url: str) -> None:
        w, h = self.size
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target,
                                 flatten=True)["sessionId"]
        self.call("Emulation.setDeviceMetricsOverride", width=w, height=h,
                  deviceScaleFactor=1, mobile=False)
        self.call("Page.navigate", url=url)

    def evaluate(self, expression: str):
        return self.call("Runtime.evaluate", expression=expression,
                         returnByValue=True)["result"].get("value")

    def screenshot(self, path: Path) -> Path:
        import base64

        path.write_bytes(base64.b64decode(self.call("Page.captureScreenshot",
                                                    format="png")["data"]))
        return path

    def close(self) -> None:
        from hil.view import stop_web

        for f in (self.w, self.r):
            f.close()
        stop_web(self.proc, 10.0)  # the browser and its helper processes: one group


#: the viewer page's own state: "failed" on its error or panic page; once rerun's web app runs
#: on its canvas (index.html: window._handle, set by on_app_started) the app's viewer state
#: (WebHandle.viewer_state(), protobuf bytes, as latin-1 text: it names the recording shown and
#: its active timeline); else "loading"
VIEWER_STATE = """(() => {
  const c = document.getElementById("the_canvas_id");
  const t = document.getElementById("center_text");
  const text = t ? t.innerText : "";
  if (/error occurred|has crashed/i.test(text)) return "failed: " + text.slice(0, 300);
  if (c && window._handle !== undefined && !c.classList.contains("hidden")) {
    try { return "started " + new TextDecoder("latin1").decode(window._handle.viewer_state()); }
    catch (e) { return "started"; }
  }
  return "loading";
})()"""


@pytest.mark.slow
def test_web_viewer_renders_in_headless_chromium(web, tmp_path):
    """The page under headless Chromium, driven over the DevTools protocol, polled once a
    second: loaded when the viewer app runs, shows the run's recording (``rec-test``) on the
    blueprint's ``sim_time`` timeline, and a screenshot shows panels (not the blank or loading
    page); at most ``limit_s``; a page that reports its error or panic fails at once."""
    import shutil
    import time

    import numpy as np
    from PIL import Image

    limit_s = 400.0  # measured: 211 s at load 20-23 (the app alone started in 39-121 s)
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("chromium absent (apt-get install chromium)")
    _, url = web
    chrome = Chromium(browser, tmp_path / "chrome")
    t0 = time.monotonic()
    states: list[tuple[float, str, float]] = []
    img = None
    try:
        chrome.open(url)
        while True:
            state = chrome.evaluate(VIEWER_STATE) or "loading"
            assert not state.startswith("failed"), state
            shown = "recording_id=rec-test" in state and "sim_time" in state
            std = 0.0
            if shown:
                shot = chrome.screenshot(tmp_path / "shot.png")
                img = np.asarray(Image.open(shot).convert("L"), dtype=float)
                std = float(img.std())
            states.append((round(time.monotonic() - t0, 1), state[:7], shown, round(std, 1)))
            if std > 12.0:  # measured: blank 1.1, loading 6.1, loaded 20.8
                break
            assert time.monotonic() - t0 < limit_s, states[-5:]
            time.sleep(1.0)
    finally:
        chrome.close()
    # the loaded viewer: panels and text, not the blank or "Loading" page
    assert len(np.unique(img)) > 16, states[-3:]
    assert img.shape[:2] == (800, 1280)


def test_hil_view_web_stops_its_viewer_on_sigterm(tmp_path):
    """`hil view DIR --web` stopped by SIGTERM (a service manager, `timeout`, a CI step) stops
    the viewer it started (which runs in a session of its own): exit 0, its port closed."""
    import signal
    import sys
    import time

    _timeline_run(tmp_path)
    if not Path(view_command(tmp_path)[0]).exists():
        pytest.skip("no rerun executable")
    home = tmp_path / "home"
    env = {**os.environ, "HOME": str(home), "XDG_CONFIG_HOME": str(home / ".config"),
           "XDG_DATA_HOME": str(home / ".local" / "share")}
    proc = subprocess.Popen([sys.executable, "-c", "import sys; from hil.cli import main; "
                             "sys.exit(main(sys.argv[1:]))", "view", str(tmp_path), "--web"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    try:
        line = ""
        deadline = time.monotonic() + 240
        while "web viewer:" not in line and time.monotonic() < deadline:
            line = proc.stdout.readline()
            assert line or proc.poll() is None, "hil view exited before printing the URL"
        port = int(re.search(r"http://127\.0\.0\.1:(\d+)", line).group(1))
        with socket.create_connection(("127.0.0.1", port), timeout=30):
            pass  # served
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(60)
        assert rc == 0, (rc, proc.stdout.read()[-2000:])
    finally:
        if proc.poll() is None:
            proc.kill()
    time.sleep(0.5)
    with pytest.raises(OSError), socket.create_connection(("127.0.0.1", port), timeout=5):
        pass  # nothing serves it any more
