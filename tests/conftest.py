"""Shared fixtures, the skip record for the last line of ``make test`` (hil/skips.py), and the
hooks that run the socketcan tests on a kernel vcan0 (tests/socketcan_guest.py)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from socketcan_guest import pytest_collection_modifyitems as _socketcan_items
from socketcan_guest import (  # noqa: F401  (hooks: socketcan tests on a kernel vcan0)
    pytest_configure,
    pytest_runtest_logreport,
    pytest_runtest_setup,
)

from plant_server.model import default_params

ROOT = Path(__file__).resolve().parents[1]
# one file per pytest pass of `make pytest` (TORK_PYTEST_SKIPS names it; hil/skips.py reads all)
SKIP_RECORD = Path(os.environ.get("TORK_PYTEST_SKIPS") or ROOT / "build" / "pytest-skips.txt")


@pytest.fixture(scope="session")
def params():
    return default_params()


@pytest.fixture
def rng():
    return np.random.default_rng(20170614)


@pytest.hookimpl(trylast=True)  # after -m / -k deselection
def pytest_collection_modifyitems(session, config, items):
    """The socketcan stand-ins (tests/socketcan_guest.py), then: every test without an
    xdist group of its own goes to its module's group, so that under ``pytest -n N --dist
    loadgroup`` (``make pytest``) a file's tests share one worker and its module-scoped
    fixtures (a flown mission, a C build, golden vectors) are made once, not once per worker."""
    _socketcan_items(session, config, items)
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::", 1)[0]))
    # the longest groups first (xdist hands groups out in collection order under
    # --no-loadscope-reorder, which `make pytest` passes), so that the pass does not end with
    # one worker busy on a long group the other could have shared
    items.sort(key=lambda it: -LONG_GROUPS.get(_group(it), 0.0))  # stable: order kept within


def _group(item) -> str:
    mark = item.get_closest_marker("xdist_group")
    return str(mark.args[0] if mark.args else mark.kwargs.get("name", "")) if mark else ""


#: seconds a group took in a clean-clone make test (2 workers; pytest --durations, summed per
#: group); only the order of the parallel pass depends on these
LONG_GROUPS = {"vcan-guest": 170.0, "tests/test_e2e.py": 110.0, "generated-checks": 90.0,
               "tests/test_pil.py": 72.0, "tests/test_process_kill.py": 59.0,
               "tests/test_gcs_mavproxy.py": 52.0, "tests/test_firmware_build.py": 50.0,
               "tests/test_mission.py": 48.0, "firmware-parity": 37.0,
               "tests/test_view.py": 37.0, "tests/test_feedback.py": 35.0,
               "tests/test_gcs_endpoint.py": 32.0, "tests/test_disk_default.py": 32.0,
               "e2e-table-7-2": 30.0}


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    """Write one line per skipped test (its reason) for ``make summary``."""
    reasons = []
    for rep in terminalreporter.stats.get("skipped", []):
        longrepr = rep.longrepr
        if isinstance(longrepr, tuple) and len(longrepr) == 3:
            reasons.append(str(longrepr[2]).removeprefix("Skipped: "))
        else:
            reasons.append(str(longrepr))
    try:
        SKIP_RECORD.parent.mkdir(parents=True, exist_ok=True)
        SKIP_RECORD.write_text("".join(r.replace("\n", " ") + "\n" for r in reasons),
                               encoding="utf-8")
    except OSError:
        pass
