"""hil.live: the autopilot's timeline streamed every half second while the run goes (the
end-to-end check over a real rerun gRPC server is tests/test_live_view.py), and the colours and
layout it sends before the loop."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from hil.live import LiveFeed


class FakeTimeline:
    enabled, live_url = True, "rerun+http://127.0.0.1:1/proxy"

    def __init__(self):
        self.events: list[tuple[str, int, float, str]] = []

    def event(self, entity, tick, t_s, text, level="INFO"):
        self.events.append((entity, tick, t_s, text))


class Clock:
    def __init__(self):
        self.t = 0.0
        self.reads = 0

    def __call__(self):
        self.reads += 1
        return self.t


def test_off_without_a_live_url():
    tl = FakeTimeline()
    tl.live_url = None
    assert not LiveFeed(tl, lambda: None, []).enabled
    assert LiveFeed(FakeTimeline(), lambda: None, []).enabled


def test_sends_every_period_and_reads_the_clock_every_check_steps():
    tl, clock, events, sends = FakeTimeline(), Clock(), [], []
    feed = LiveFeed(tl, lambda: sends.append(clock.t), events, every_s=0.5, check_every=4,
                    clock=clock)
    reads0 = clock.reads
    for _ in range(40):  # the clock does not move: no send, one read every 4th step
        feed.step()
    assert sends == [] and clock.reads - reads0 == 10
    clock.t = 0.6
    events.append({"tick": 55, "t_s": 0.55, "event": "failsafe", "cause": "SENSOR_TIMEOUT"})
    for _ in range(3):
        feed.step()
    assert sends == []  # not a step that looks at the clock
    feed.step()
    assert sends == [0.6] and feed.rounds == 1
    # the events since the last send follow the rows, at their own tick, once
    assert len(tl.events) == 1 and tl.events[0][:3] == ("/autopilot/events", 55, 0.55)
    assert '"SENSOR_TIMEOUT"' in tl.events[0][3]
    clock.t = 0.9
    for _ in range(40):
        feed.step()
    assert sends == [0.6]  # not due before 0.5 s after the last send
    clock.t = 1.2
    for _ in range(4):
        feed.step()
    assert sends == [0.6, 1.2]
    feed.send_events()  # at the end: nothing sent twice
    assert len(tl.events) == 1 and feed.events_sent == 1
    events.append({"tick": 90, "event": "plant gone"})
    feed.send_events()
    assert tl.events[-1][:3] == ("/autopilot/events", 90, 0.0)


def test_start_sends_every_colour_and_the_layout(tmp_path, monkeypatch):
    """What a live run sends before its loop: the thesis blueprint and the colours of the
    autopilot's and the plant's series (the rows come later)."""
    from hil.live import start
    from hil.recording import COLOURS, LIVE_ENV, Timeline
    from hil.view import rerun_exe

    exe = rerun_exe()
    if not Path(exe).exists():
        pytest.skip(f"no rerun executable at {exe}")
    monkeypatch.delenv(LIVE_ENV, raising=False)
    tl = Timeline("live-start", tmp_path / "autopilot.rrd")
    tl.live_url = "rerun+http://127.0.0.1:9/proxy"  # as with --view; the file sink only here
    tl.wait_loaded()
    tl.rec = tl._rr.RecordingStream("tork_auv_hil", recording_id="live-start")
    tl.rec.save(str(tmp_path / "autopilot.rrd"))
    start(tl)
    tl.close()
    r = subprocess.run([exe, "rrd", "print", str(tmp_path / "autopilot.rrd")],
                       capture_output=True, text=True, timeout=300)
    out = re.sub(r"\x1b\[[0-9;]*m", "", r.stdout + r.stderr)
    styled = set(re.findall(r" - (/\S+) - data columns: \[[^\]]*SeriesLines:colors", out))
    assert styled == set(COLOURS), set(COLOURS) ^ styled
    assert "Blueprint" in out
