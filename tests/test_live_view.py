"""``hil run ... --view`` streams live (issue 12 item 4): the processes' timelines reach a
viewer's gRPC proxy while the run goes, real time included. The viewer here is rerun's own
CLI (``rerun --port P --save FILE``: an SDK server that writes what arrives), and the test
watches that file grow while the plant's loop still runs."""

from __future__ import annotations

import json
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
    stop = threading.Event()

    def sample():
        while not stop.is_set():
            samples.append((time.time(), live.stat().st_size if live.exists() else 0))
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
