"""``-v``/``-q`` on plant-server and autopilot (issue 12 item 6): one logging set-up
(hil.logsetup, shared with ``hil``): the default shows errors and warnings, ``-v`` adds the
start line, ``-q`` keeps the errors; the error line reads as before ("plant-server: ...")."""

from __future__ import annotations

import subprocess
import sys

import pytest

from hil.processes.exitcodes import EXIT_USAGE


@pytest.mark.parametrize("module,name", [("hil.processes.plant", "plant-server"),
                                         ("hil.processes.autopilot", "autopilot")])
def test_verbosity_flags(tmp_path, module, name):
    missing = tmp_path / "nothing.toml"

    def run(*flags):
        p = subprocess.run([sys.executable, "-m", module, *flags, "--scenario", str(missing),
                            "--out", str(tmp_path / "out"), "--mode", "lockstep"],
                           capture_output=True, text=True, timeout=300)
        return p.returncode, p.stderr.splitlines()

    rc, lines = run()
    assert rc == EXIT_USAGE
    assert any(ln.startswith(f"{name}: ") and "nothing.toml" in ln for ln in lines)
    assert not any("over --link" in ln for ln in lines)
    rc, loud = run("-v")
    assert rc == EXIT_USAGE
    assert f"{name}: lockstep over --link can, scenario {missing}, run folder" in "\n".join(loud)
    rc, quiet = run("-q")
    assert rc == EXIT_USAGE and [ln for ln in quiet if "nothing.toml" in ln]
    assert not any("over --link" in ln for ln in quiet)
    assert "Traceback" not in "\n".join(lines + loud + quiet)
