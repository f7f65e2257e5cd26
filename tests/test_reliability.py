"""The reliability campaign's runner (hil/reliability.py) and soak figures (hil/soak.py): the
probes count what they are meant to count (a decoder that raises is a crash, one that accepts
a flipped frame a wrong accept), the table has its columns, the memory growth is measured from
the 10 % mark to the peak after it. The campaign itself is `make reliability`."""

from __future__ import annotations

import os

import pytest

from hil import reliability as rel
from hil import soak
from protocol.messages import Decoded, DecodeStatus


def test_decoder_probes_pass_on_the_real_decoders():
    can = rel.probe_can_decode(3000)
    mav = rel.probe_mavlink_decode(600)
    assert (can.crashes, can.wrong_accepts, can.verdict) == (0, 0, "pass"), can
    assert (mav.crashes, mav.wrong_accepts, mav.verdict) == (0, 0, "pass"), mav
    assert can.inputs == 3000 and mav.inputs == 600


def test_a_decoder_that_raises_counts_as_crashes(monkeypatch):
    from protocol.can.codec import TorkCanCodec

    def boom(self, *a, **k):
        raise IndexError("decoder bug")

    monkeypatch.setattr(TorkCanCodec, "decode", boom)
    row = rel.probe_can_decode(500)
    assert row.crashes == 500 and row.verdict == "FAIL"


def test_a_decoder_that_accepts_flipped_frames_counts_wrong_accepts(monkeypatch):
    from protocol.can.codec import TorkCanCodec

    monkeypatch.setattr(TorkCanCodec, "decode",
                        lambda self, fid, data, *a, **k: Decoded(DecodeStatus.OK, None, 0))
    row = rel.probe_can_decode(1000)
    assert row.crashes == 0 and row.wrong_accepts == 400 and row.verdict == "FAIL"


def test_the_table_has_the_campaign_columns():
    text = rel.table([rel.Row("p", 10, "frames", 0, 0, verdict="pass"),
                      rel.Row("soak", 3, "samples", 0, None, memory_growth="+4 %",
                              verdict="pass")])
    head, rule, *rows = text.splitlines()
    assert head == ("| probe | inputs tried | crashes | wrong accepts | failsafe latency | "
                    "memory growth | verdict |")
    assert rows[0] == "| p | 10 frames | 0 | 0 | - | - | pass |"
    assert rows[1].endswith("| +4 % | pass |")


def test_test_probes_run_their_files_and_count_failures(tmp_path, monkeypatch):
    tests = tmp_path / "tests"
    tests.mkdir()
    (tests / "test_probe_demo.py").write_text(
        "def test_ok():\n    assert True\n\ndef test_bad():\n    assert False\n")
    monkeypatch.setattr(rel, "ROOT", tmp_path)
    row = rel.probe_tests("demo", ("test_probe_demo.py",), True, 120)
    assert (row.inputs, row.crashes, row.verdict) == (2, 1, "FAIL"), row
    assert rel.probe_tests("none", ("test_absent_*.py",), True, 60) is None


def test_growth_is_from_the_10_percent_mark_to_the_peak_after_it():
    samples = [(float(t), {"plant": 50.0 + t, "hil": 40.0}) for t in range(0, 101, 2)]
    g = soak.growth(samples)
    assert g["plant"]["rss_10pct_mb"] == pytest.approx(60.0)  # the sample at t = 10
    assert g["plant"]["rss_peak_mb"] == pytest.approx(150.0)
    assert g["plant"]["growth_percent"] == pytest.approx(150.0)
    assert g["hil"]["growth_percent"] == 0.0


def test_rss_and_children_read_proc():
    assert soak.rss_mb(os.getpid()) > 10.0
    assert soak.rss_mb(2 ** 22 + 7) is None
    assert soak.children(os.getpid()) == {}
    assert "duration_s = 3600.0" in soak.scenario_text(3600)


@pytest.mark.parametrize("t_s,verdict,latency", [(2.0, "pass", "0 periods"),
                                                  (2.03, "pass", "3 periods"),
                                                  (2.05, "FAIL", "5 periods")])
def test_failsafe_latency_is_counted_in_control_periods_from_the_onset(tmp_path, monkeypatch,
                                                                       t_s, verdict, latency):
    import json
    import subprocess

    def fake_run(cmd, **kw):  # the mission's summary as hil run writes it
        run = tmp_path / "fs" / "run"
        run.mkdir(parents=True, exist_ok=True)
        (run / "summary.json").write_text(json.dumps(
            {"control_rate_hz": 100, "failsafe": {"t_s": t_s, "cause": "SENSOR_TIMEOUT"}}))
        return subprocess.CompletedProcess(cmd, 1, "", "")

    monkeypatch.setattr(rel.subprocess, "run", fake_run)
    row = rel.probe_failsafe("p", ["off:nav_depth:from_s=2"], 2.0, tmp_path / "fs", 10)
    assert row.verdict == verdict and row.failsafe_latency.startswith(latency), row
