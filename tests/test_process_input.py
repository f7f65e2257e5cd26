"""Bad input to the two processes: every case is a clear error before anything runs (the
process then exits 2, which test_e2e checks on the command line), never a traceback mid-run."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from autopilot.config import ConfigError
from hil.processes.autopilot import AutopilotProcess
from hil.processes.autopilot import build_parser as ap_parser
from hil.processes.plant import PlantServer
from hil.processes.plant import build_parser as plant_parser
from hil.scenario import load_scenario

SMOKE = Path(__file__).resolve().parents[1] / "hil" / "scenarios" / "smoke_10s.toml"
MAV = ["--link", "mavlink", "--mavlink-port", "1", "--mavlink-peer-port", "2"]


def _scenario(tmp_path: Path, old: str, new: str) -> str:
    text = SMOKE.read_text()
    assert old in text
    p = tmp_path / "bad.toml"
    p.write_text(text.replace(old, new, 1))
    return str(p)


#: what both processes read: [scenario] duration_s
BAD_FOR_BOTH = [
    ("duration_s = 10.0", "duration_s = inf", "duration_s"),
    ("duration_s = 10.0", "duration_s = -1.0", "duration_s"),
    ('[scenario]\nname = "smoke_10s"\nduration_s = 10.0', "scenario = 5", "[scenario]"),
]
#: the autopilot's sections (the plant never reads them)
BAD_FOR_AUTOPILOT = [
    ("u_min_m_s = 0.3", "u_min_m_s = 0.0", "u_min_m_s"),
    ("theta_bar_deg = 20.0", "theta_bar_deg = 95.0", "theta_bar_deg"),
]
#: the plant's sections (plant_server.scenario; the autopilot never reads them)
BAD_FOR_PLANT = [
    ("substeps = 1", "substeps = 0", "substeps"),
    ("[initial_state]\nu_m_s = 1.54", "[initial_state]\nu_m_s = 1.54\nspeed = 2", "speed"),
    ("[initial_state]\nu_m_s = 1.54", "[initial_state]\nu_m_s = nan", "u_m_s"),
    ("rate_hz = 100", "rate_hz = -100", "rate_hz"),
]
BAD_SCENARIOS = BAD_FOR_BOTH + BAD_FOR_AUTOPILOT


@pytest.mark.parametrize("old,new,named", BAD_SCENARIOS)
def test_the_autopilot_rejects_a_bad_scenario(old, new, named, tmp_path):
    path = _scenario(tmp_path, old, new)
    args = ap_parser().parse_args(["--scenario", path, "--out", str(tmp_path / "o"), *MAV])
    with pytest.raises(ConfigError, match=named.replace("[", r"\[").replace("]", r"\]")):
        AutopilotProcess(args)


@pytest.mark.parametrize("old,new,named", BAD_FOR_BOTH + BAD_FOR_PLANT)
def test_the_plant_rejects_a_bad_scenario(old, new, named, tmp_path):
    path = _scenario(tmp_path, old, new)
    args = plant_parser().parse_args(["--scenario", path, "--out", str(tmp_path / "o"), *MAV])
    with pytest.raises(ValueError, match=named.replace("[", r"\[").replace("]", r"\]")):
        PlantServer(args)


def test_a_table_that_is_not_a_table_is_named(tmp_path):
    text = SMOKE.read_text()
    head, _, _ = text.partition("[autopilot]")
    p = tmp_path / "bad.toml"
    p.write_text("autopilot = 3\n" + head + "\n[[references]]\nt0_s = 0.0\nt1_s = 10.0\n"
                 "u_m_s = 1.5\ndepth_m = 1.0\nheading_deg = 0.0\n")
    args = ap_parser().parse_args(["--scenario", str(p), "--out", str(tmp_path / "o"), *MAV])
    with pytest.raises(ConfigError, match=r"\[autopilot\] must be a table"):
        AutopilotProcess(args)
    args = plant_parser().parse_args(["--scenario", str(p), "--out", str(tmp_path / "o"), *MAV])
    with pytest.raises(ValueError, match=r"\[autopilot\] must be a table"):
        PlantServer(args)
    q = tmp_path / "bad2.toml"
    q.write_text(SMOKE.read_text().replace("[acceptance]\n", "[acceptance]\nwhen = 4\n", 1))
    with pytest.raises(ConfigError, match=r"acceptance.when\] must be a table"):
        load_scenario(q)  # the acceptance is the run's (hil), neither process reads it


@pytest.mark.parametrize("old,new,named", BAD_FOR_AUTOPILOT + BAD_FOR_PLANT)
def test_the_whole_scenario_is_checked_once_by_hil(old, new, named, tmp_path):
    """hil.scenario composes both parsers: what either process rejects, the run rejects
    before anything starts, naming the key and the file."""
    with pytest.raises(ConfigError, match=named) as exc:
        load_scenario(_scenario(tmp_path, old, new))
    assert "bad.toml" in str(exc.value)


@pytest.mark.parametrize("old,new,named", BAD_FOR_AUTOPILOT)
def test_the_plant_does_not_read_the_autopilots_sections(old, new, named, tmp_path):
    from hil.transports.mavlink_udp import free_udp_ports

    path = _scenario(tmp_path, old, new)
    mav = ["--link", "mavlink", *(x for pair in zip(("--mavlink-port", "--mavlink-peer-port"),
                                                    map(str, free_udp_ports(2))) for x in pair)]
    args = plant_parser().parse_args(["--scenario", path, "--out", str(tmp_path / "o"), *mav,
                                      "--no-rerun"])
    server = PlantServer(args)
    try:
        assert server.n == 1000 and server.rate == 100.0
    finally:
        server.transport.close()


@pytest.mark.parametrize("parser", [ap_parser, plant_parser])
@pytest.mark.parametrize("port", ["0", "99999", "-5", "http"])
def test_ports_outside_1_to_65535_are_usage_errors(parser, port, capsys):
    with pytest.raises(SystemExit) as exc:
        parser().parse_args(["--scenario", "x", "--out", "o", "--link", "mavlink",
                             "--mavlink-port", port, "--mavlink-peer-port", "2"])
    assert exc.value.code == 2
    assert "--mavlink-port" in capsys.readouterr().err


@pytest.mark.parametrize("extra,named", [
    (["--rate-hz", "50"], "lockstep"),
    (["--mode", "realtime", "--rate-hz", "5000"], "rate-hz"),
    (["--mode", "realtime", "--rate-hz", "nan"], "rate-hz"),
    (["--sensor-timeout-s", "0"], "sensor-timeout-s"),
    (["--idle-timeout-s", "inf"], "idle-timeout-s"),
    (["--spin-us", "-1"], "spin-us"),
])
def test_the_autopilot_rejects_bad_options(extra, named, tmp_path):
    args = ap_parser().parse_args(["--scenario", str(SMOKE), "--out", str(tmp_path / "o"),
                                   *MAV, *extra])
    with pytest.raises(ConfigError, match=named):
        AutopilotProcess(args)


@pytest.mark.parametrize("extra,named", [
    (["--speed", "0"], "speed"),
    (["--lockstep-timeout-s", "nan"], "lockstep-timeout-s"),
    (["--command-timeout-s", "-1"], "command-timeout-s"),
    (["--lockstep-retries", "-1"], "lockstep-retries"),
])
def test_the_plant_rejects_bad_options(extra, named, tmp_path):
    args = plant_parser().parse_args(["--scenario", str(SMOKE), "--out", str(tmp_path / "o"),
                                      *MAV, *extra])
    with pytest.raises(ValueError, match=named):
        PlantServer(args)


def test_the_parsers_are_argparse():  # the checks above go through the real command lines
    assert isinstance(ap_parser(), argparse.ArgumentParser)
