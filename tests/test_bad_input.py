"""Bad input to `hil run` (issue 14): one clear line on stderr, exit code 2 (hil/cli.py's
docstring), no traceback, nothing run; and the design functions' own refusals."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from autopilot import design
from hil import cli

ROOT = Path(__file__).resolve().parents[1]
SMOKE = (ROOT / "hil" / "scenarios" / "smoke_10s.toml").read_text()


def _run(capsys, *argv: str) -> tuple[int, str]:
    rc = cli.main(["run", *argv, "--no-plots", "--no-progress"])
    err = capsys.readouterr().err
    return rc, err


def _scenario(tmp_path: Path, old: str, new: str) -> Path:
    assert old in SMOKE
    p = tmp_path / "s.toml"
    p.write_text(SMOKE.replace(old, new))
    return p


def _refused(rc: int, err: str, *words: str) -> None:
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hil run: "), err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], (w, lines[0])


@pytest.mark.parametrize("old,new,words", [
    ("duration_s = 10.0", "duration_s = 1e9", ("tick 4,294,967,295", "42,949,672.95 s")),
    ("duration_s = 10.0", "duration_s = 1e308", ("tick 4,294,967,295",)),
    ("duration_s = 10.0", "duration_s = 42949673.0", ("longer than the wire carries",)),
    ("substeps = 1", "substeps = 2.5", ("plant.substeps", "whole number")),
    ("zeta = 1.0", "zeta = 1e308", ("surge_fl.zeta",)),
    ("pole1 = -1.0", "pole1 = 0", ("pole1",)),
    ("peak_time_s = 1.2", "peak_time_s = 0", ("peak_time_s",)),
    ("overshoot_percent = 5.0", "overshoot_percent = 100", ("overshoot_percent",)),
    ('name = "smoke_10s"', 'name = "/etc/evil"', ("scenario.name",)),
    ('name = "smoke_10s"', 'name = "../../.."', ("scenario.name",)),
    ('name = "smoke_10s"', 'name = ".hidden"', ("scenario.name",)),
])
def test_bad_scenario_values_are_one_line(tmp_path, capsys, old, new, words):
    rc, err = _run(capsys, str(_scenario(tmp_path, old, new)), "--out", str(tmp_path / "o"))
    _refused(rc, err, *words)
    assert not (tmp_path / "o").exists()


def test_a_design_that_cannot_be_made_is_refused_at_load(tmp_path, capsys):
    s = _scenario(tmp_path, "pole_ratio = 5.0", "pole_ratio = 20.0")
    s.write_text(s.read_text().replace("peak_time_s = 1.2", "peak_time_s = 30"))
    rc, err = _run(capsys, str(s))
    _refused(rc, err, "controller design", "K_pz")


def test_a_binary_file_is_not_a_scenario(tmp_path, capsys):
    p = tmp_path / "bin.toml"
    p.write_bytes(b"[scenario]\nname = \"\xff\xfe\"\n")
    _refused(*_run(capsys, str(p)), "not UTF-8")


def test_devices_and_fifos_are_not_read(tmp_path, capsys):
    _refused(*_run(capsys, "/dev/zero"), "not a regular file")
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)  # no writer: an open() without O_NONBLOCK would wait for ever
    _refused(*_run(capsys, str(fifo)), "not a regular file")
    _refused(*_run(capsys, str(tmp_path)), "not a regular file")  # a folder


def test_a_huge_file_is_refused(tmp_path, capsys):
    p = tmp_path / "big.toml"
    p.write_text("# " + "x" * (1 << 20) + "\n" + SMOKE)
    _refused(*_run(capsys, str(p)), "larger than")


def test_a_missing_file(tmp_path, capsys):
    _refused(*_run(capsys, str(tmp_path / "nope.toml")), "cannot read")


def test_out_onto_or_below_a_file(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("keep me")
    scen = str(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    _refused(*_run(capsys, scen, "--out", str(f)), "is a file")
    _refused(*_run(capsys, scen, "--out", str(f / "sub" / "run")), "is a file")
    assert f.read_text() == "keep me"


def test_design_functions_refuse_what_they_cannot_design():
    with pytest.raises(ValueError, match="overflow"):
        design.surge_pi_gains(1e308, 0.5)
    with pytest.raises(ValueError, match="finite"):
        design.surge_pi_gains(float("nan"), 0.5)
    with pytest.raises(ValueError, match="negative"):
        design.sims_design([[0.0]], [[1.0]], (0.0, -1.5))
    with pytest.raises(ValueError, match="Tp"):
        design.omega_n_from_peak_time(0.0, 0.7)
    with pytest.raises(ValueError, match="overshoot"):
        design.zeta_from_overshoot(100.0)
