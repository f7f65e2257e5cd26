"""The last line of ``make test`` (hil/skips.py) reads the tool file and every pytest pass."""

from hil.skips import main, summary_line


def test_summary_line_merges_every_pytest_pass(tmp_path):
    tools, par, ser = tmp_path / "tools", tmp_path / "par", tmp_path / "ser"
    tools.write_text("qemu-system-arm (apt-get install qemu-system-arm)\n")
    par.write_text("no chromium\nno chromium\n")
    ser.write_text("no chromium\nno vcan\n")
    line = summary_line(tools, par, ser)
    assert line == ("make test: skipped: tool qemu-system-arm (apt-get install qemu-system-arm); "
                    "3 tests: no chromium; 1 test: no vcan")
    assert summary_line(tmp_path / "absent", tmp_path / "absent2") == "make test: nothing skipped"


def test_usage_needs_a_pytest_file(capsys):
    assert main(["only-tools"]) == 2
    assert "usage" in capsys.readouterr().err
