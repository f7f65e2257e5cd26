"""``hil run ... --view`` streams live (issue 12 item 4): the processes' timelines reach a
viewer's gRPC proxy while the run goes, real time included. The viewer here is rerun's own
CLI (``rerun --port P --save FILE``: an SDK server that writes what arrives), and the test
watches that file grow while the plant's loop still runs, and copies it as it grows: a copy
taken well before the loop's end already holds the autopilot's entities (hil.live), and a
later copy more of them."""

from __future__ import annotations

import json
import re
import shutil
import socket
import subprocess
import threading
import time
from dataclasses import replace
from pathlib import Path

import pytest

from hil.orchestrate import run_processes
from hil.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
CHUNK = re.compile(r"with (\d+) rows .*? - (/\S*) - data columns: \[([^\]]*)\]")
ANSI = re.compile(r"\x1b\[[0-9;]*m")


def _rows(exe: str, path: Path) -> tuple[dict[str, int], str]:
    """Rows of scalars per entity of an .rrd (a copy of one being written: ``rerun rrd print``
    reads the whole frames of a cut file); styles and other static rows not counted."""
    r = subprocess.run([exe, "rrd", "print", str(path)], capture_output=True, text=True,
                       timeout=300)
    out = ANSI.sub("", r.stdout + r.stderr)
    rows: dict[str, int] = {}
    for m in CHUNK.finditer(out):
        if "Scalars:scalars" in m.group(3):
            rows[m.group(2)] = rows.get(m.group(2), 0) + int(m.group(1))
    return rows, out


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _short(seconds: float):
    sc = load_scenario(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    seg = replace(sc.schedule.segments[0], t1_s=seconds)
    return replace(sc, duration_s=seconds, schedule=replace(sc.schedule, segments=(seg,)))


def test_a_realtime_run_streams_to_the_viewer_while_it_goes(tmp_path):
    from hil.view import rerun_exe

    exe = rerun_exe()
    if not Path(exe).exists():
        pytest.skip(f"no rerun executable at {exe} (pip install rerun-sdk)")
    port = _free_port()
    live = tmp_path / "live.rrd"
    log = open(tmp_path / "rerun.log", "w+")
    srv = subprocess.Popen([exe, "--bind", "127.0.0.1", "--port", str(port), "--save",
                            str(live)], stdout=log, stderr=subprocess.STDOUT,
                           start_new_session=True)  # the wrapper and its binary: one group
    samples: list[tuple[float, int]] = []
    copies: list[tuple[float, Path]] = []  # (wall time, a copy of the live file then)
    stop = threading.Event()

    def sample():
        while not stop.is_set():
            samples.append((time.time(), live.stat().st_size if live.exists() else 0))
            if live.exists() and len(samples) % 4 == 0:
                copy = tmp_path / f"copy-{len(copies):03d}.rrd"
                t = time.time()
                shutil.copyfile(live, copy)
                copies.append((t, copy))
            time.sleep(0.1)

    try:
        deadline = time.monotonic() + 240
        while "Listening for gRPC" not in Path(log.name).read_text():
            assert srv.poll() is None and time.monotonic() < deadline, Path(log.name).read_text()
            time.sleep(0.1)
        threading.Thread(target=sample, daemon=True).start()
        out = tmp_path / "run"
        _, s, crashed = run_processes(_short(6.0), "can-server", "realtime", out, progress=False,
                                      view_url=f"rerun+http://127.0.0.1:{port}/proxy")
        assert not crashed, s.get("error")
    finally:
        stop.set()
        from hil.view import stop_web

        stop_web(srv, 30.0)
        log.close()
    plant = json.loads((out / "plant.json").read_text())
    loop_end = plant["epoch_loop_start"] + plant["loop_wall_s"]
    during = [n for t, n in samples if t < loop_end - 1.5]
    assert during and max(during) > 0, (samples[:3], samples[-3:], loop_end)
    # and it kept coming: more by the end of the loop than 2 s before it
    at = lambda t_end: max([n for t, n in samples if t < t_end] or [0])  # noqa: E731
    assert at(loop_end) > at(loop_end - 3.0) > 0
    printed = subprocess.run([exe, "rrd", "print", str(live)], capture_output=True, text=True,
                             timeout=300)
    assert "/plant/state/z" in printed.stdout + printed.stderr
    # the autopilot streams too (hil.live): its references, commands, depth law and loop
    # times are at the viewer well before the loop ends, and more of them later
    early = [c for t, c in copies if t < loop_end - 2.5]
    late = [c for t, c in copies if t < loop_end - 0.5]
    assert early and late[-1] != early[-1], (copies, loop_end)
    rows_early, out = _rows(exe, early[-1])
    rows_late, _ = _rows(exe, late[-1])
    ap = ("/autopilot/cmd/x_prop_n", "/autopilot/cmd/delta_s_deg", "/autopilot/ref/depth_m",
          "/autopilot/ref/psi_deg", "/autopilot/sigma", "/autopilot/depth_mode",
          "/autopilot/loop/jitter_us", "/autopilot/bus/frames_received")
    for p in ap:
        assert rows_early.get(p, 0) > 0, (p, sorted(rows_early))
        assert rows_late.get(p, 0) > rows_early[p], p
    # the layout went before the loop: the live viewer opens on it
    assert "Blueprint" in out


def test_view_refused_in_process_and_for_a_bad_url(tmp_path, capsys):
    import hil.run
    from hil.view import grpc_url_of

    smoke = str(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    assert hil.run.run_command(smoke, "inproc", out=str(tmp_path / "a"), view="web") == 2
    assert "--view streams from the plant and autopilot processes" in capsys.readouterr().err
    assert hil.run.run_command(smoke, "can-server", out=str(tmp_path / "b"),
                               view="http://x") == 2
    assert "rerun+http://HOST:PORT/proxy" in capsys.readouterr().err
    web = "http://127.0.0.1:36863?url=rerun%2Bhttp%3A%2F%2Flocalhost%3A45879%2Fproxy"
    assert grpc_url_of(web) == "rerun+http://127.0.0.1:45879/proxy"
