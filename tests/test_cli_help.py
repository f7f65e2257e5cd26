"""The command line a new user meets: --version, help text for every option, exit codes and
examples in the help, -v/-q logging; the summary's units and |x| magnitudes."""

from __future__ import annotations

import argparse
import logging

import numpy as np
import pytest

from hil.cli import build_parser, main, setup_logging


def _parsers(ap: argparse.ArgumentParser):
    yield "hil", ap
    for act in ap._actions:
        if isinstance(act, argparse._SubParsersAction):
            yield from act.choices.items()


ELSEWHERE: set[str] = set()  # subcommands whose help is checked elsewhere


def test_every_option_has_help():
    missing = [(name, a.option_strings or a.dest)
               for name, p in _parsers(build_parser()) if name not in ELSEWHERE
               for a in p._actions
               if not a.help and not isinstance(a, argparse._SubParsersAction)]
    assert missing == []


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("hil (tork-auv) ") and out.strip().split()[-1][0].isdigit()


def test_run_help_has_examples_and_exit_codes():
    text = dict(_parsers(build_parser()))["run"].format_help()
    assert "examples:" in text and "--transport can-server" in text
    for code in ("0 ", "1 ", "2 ", "3 ", "130 "):
        assert f"\n  {code}" in text, code
    assert "default" in text  # defaults named in the option help


def test_verbosity_sets_one_logging_level():
    try:
        assert setup_logging(0, 0) == logging.WARNING
        assert setup_logging(1, 0) == logging.INFO
        assert setup_logging(2, 0) == logging.DEBUG
        assert setup_logging(0, 1) == logging.ERROR
        assert logging.getLogger().level == logging.ERROR
    finally:
        setup_logging(0, 0)


def test_summary_magnitudes_and_units():
    from hil.scenario import load_scenario
    from hil.summary import acceptance, format_console, segment_table
    from hil.trajectory import Trajectory

    sc = load_scenario("hil/scenarios/smoke_10s.toml")
    n = int(round(sc.duration_s / 0.01))
    tr = Trajectory.allocate(n, 0.01)
    seg = sc.schedule.segments[0]
    tr.state[:, 2] = seg.depth_m - 0.05  # 5 cm short: a signed error of -0.05 m
    tr.state[:, 5] = seg.heading_rad
    tr.state[:, 6] = seg.u_m_s
    rows = segment_table(tr, sc)
    assert rows[0]["depth_error_end_m"] == pytest.approx(-0.05)
    acc = acceptance(tr, sc, rows)
    (c,) = [c for c in acc["checks"] if "|depth error|" in c["name"]]
    assert c["value"] == pytest.approx(0.05)  # the magnitude under |x|
    summary = {"scenario": "s", "transport": "inproc", "implementation": "py",
               "sim_time_s": 10.0, "wall_time_s": 1.0, "real_time_factor": 10.0,
               "acceptance": acc, "segments": rows}
    head = format_console(summary).splitlines()[1]
    for unit in ("z_ref m", "psi_ref deg", "dz_end m", "|roll| deg", "du_end m/s"):
        assert unit in head, unit
    assert np.isfinite(c["limit"])


def test_reproduce_writes_the_doc_only_when_asked(monkeypatch):
    import hil.reports.reproduce as rp

    got = []
    monkeypatch.setattr(rp, "main_reproduce", lambda json, doc: got.append(doc) or 0)
    assert main(["reproduce"]) == 0 and main(["reproduce", "--no-doc"]) == 0
    assert main(["reproduce", "--write-doc"]) == 0
    assert got == [False, False, True]


@pytest.mark.parametrize("prog", ["plant-server", "autopilot"])
def test_processes_version_and_no_can_config(prog, tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path

    exe = Path(sys.executable).with_name(prog)
    r = subprocess.run([str(exe), "--version"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.startswith(f"{prog} (tork-auv) ")
    env = {k: v for k, v in os.environ.items() if not k.startswith("CAN_")}
    env["HOME"] = str(tmp_path)  # no ~/.canrc
    r = subprocess.run([str(exe), "--scenario", "hil/scenarios/smoke_10s.toml", "--out",
                        str(tmp_path / "out"), "--link", "can"], capture_output=True,
                       text=True, timeout=300, env=env, cwd=Path(__file__).resolve().parents[1])
    assert r.returncode == 2, r.stderr[-2000:]
    assert "Traceback" not in r.stderr and "no CAN interface: pass --can-interface" in r.stderr


def test_progress_prints_lines_in_a_non_terminal(capsys, monkeypatch):
    from hil.inproc import Progress

    p = Progress(180.0, "table_7_2 lockstep")  # pytest's stderr is not a terminal
    assert not p.tty
    p(10.0)  # within EVERY_S of the start: nothing yet
    monkeypatch.setattr(Progress, "EVERY_S", 0.0)
    p(90.0)
    p.done()
    err = capsys.readouterr().err
    assert err == "table_7_2 lockstep: 90.0/180 s sim (50%)\n"
    q = Progress(180.0, "quiet", enabled=False)
    q(90.0)
    q.done()
    assert capsys.readouterr().err == ""
