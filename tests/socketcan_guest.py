"""The socketcan tests (marker ``socketcan``) on a real kernel vcan0, wherever pytest runs.

- Inside the user-mode Linux guest (``TORK_VCAN_GUEST=1``, see :mod:`hil.vcan_guest`) and on a
  host whose kernel has vcan0 (``hil/vcan_setup.sh``) they run directly; inside the guest a
  vcan0 that does not work fails them (never a skip).
- On a host without kernel CAN where the guest can boot, each selected socketcan test is
  replaced by a stand-in with the same node id. The first stand-in boots the guest ONCE for
  the session and runs every selected socketcan test in it (``python -m pytest NODEIDS``);
  each stand-in then passes or fails with its test's outcome in the guest, with the guest's
  report of it (a skip in the guest is a failure). When the guest, or its pytest as a whole,
  fails, every stand-in fails and shows the guest's output.
- Where neither exists they skip, naming what is missing.

``tests/conftest.py`` imports these hooks.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

from hil.orchestrate import vcan_reason

ROOT = Path(__file__).resolve().parents[1]
MARK = "socketcan"
IN_GUEST = os.environ.get("TORK_VCAN_GUEST") == "1"
REPORT_ENV = "TORK_VCAN_GUEST_REPORT"  # inside the guest: where to write the test outcomes
GUEST_TIMEOUT_S = 900.0
_RUN = pytest.StashKey[dict]()


def pytest_configure(config):
    config.addinivalue_line("markers", f"{MARK}: needs a kernel vcan0 (on the host when its "
                            "kernel has CAN, else run inside the user-mode Linux guest)")


def _delegate() -> bool:
    from hil.vcan_guest import guest_reason

    return not IN_GUEST and vcan_reason() is not None and guest_reason() is None


@pytest.hookimpl(trylast=True)  # after -m / -k deselection
def pytest_collection_modifyitems(session, config, items):
    if not _delegate():
        return
    for i, item in enumerate(items):
        if item.get_closest_marker(MARK) is not None and not isinstance(item, GuestTest):
            stand_in = GuestTest.from_parent(item.parent, name=item.name)
            stand_in.own_markers = list(item.own_markers)
            stand_in.keywords.update(item.keywords)
            # under pytest-xdist --dist loadgroup: every stand-in on one worker (one guest boot)
            stand_in.add_marker(pytest.mark.xdist_group("vcan-guest"))
            items[i] = stand_in
    config.stash[_RUN] = {"nodeids": [it.nodeid for it in items if isinstance(it, GuestTest)]}


def pytest_runtest_setup(item):
    if item.get_closest_marker(MARK) is None or isinstance(item, GuestTest):
        return
    reason = vcan_reason()
    if reason is None:
        return
    if IN_GUEST:
        pytest.fail(f"vcan0 does not work inside the vcan guest: {reason}", pytrace=False)
    from hil.vcan_guest import guest_reason

    pytest.skip(f"socketcan: {reason}; and no vcan guest: {guest_reason()}")


def pytest_runtest_logreport(report):
    """Inside the guest: one JSON line per test phase, read back by the host's stand-ins."""
    path = os.environ.get(REPORT_ENV)
    if not (IN_GUEST and path):
        return
    text = str(report.longrepr) if report.longrepr is not None else ""
    if report.outcome != "passed":
        text += "".join(f"\n----- {name} -----\n{body}" for name, body in report.sections)
    rec = {"nodeid": report.nodeid, "when": report.when, "outcome": report.outcome,
           "duration_s": report.duration, "longrepr": text}
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(json.dumps(rec) + "\n")


class GuestFailure(Exception):
    pass


class GuestTest(pytest.Item):
    """A socketcan test run inside the vcan guest; its outcome is the guest's."""

    def runtest(self) -> None:
        run = _guest_run(self.config)
        head = run["head"]
        self.add_report_section("call", "vcan guest", head)
        if run.get("error"):
            raise GuestFailure(f"{head}\nthe guest failed: {run['error']}\n{run['output']}")
        phases = run["outcomes"].get(self.nodeid)
        if not phases:
            raise GuestFailure(f"{head}\n{self.nodeid} did not run in the guest (pytest exit "
                               f"status {run['returncode']}):\n{run['output']}")
        bad = [p for p in phases if p["outcome"] != "passed"]
        if bad:
            raise GuestFailure(f"{head}\n" + "\n".join(
                f"{self.nodeid} {p['when']} {p['outcome']} in the guest:\n{p['longrepr']}"
                for p in bad))
        if run["returncode"] != 0 and run["failed"] == 0:
            raise GuestFailure(f"{head}\nthe guest's pytest exited with {run['returncode']} "
                               f"while every test passed:\n{run['output']}")

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, GuestFailure):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self):
        return self.path, None, f"{self.name} [in the vcan guest]"


def _guest_run(config) -> dict:
    """Boot the guest once, run every stand-in's test in it, and keep what came back."""
    run = config.stash[_RUN]
    if "head" in run:
        return run
    from hil.vcan_guest import GuestError, run_in_guest

    report = ROOT / "build" / "vcan-guest" / f"report-{os.getpid()}.jsonl"
    report.parent.mkdir(parents=True, exist_ok=True)
    report.unlink(missing_ok=True)
    argv = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q", "-rA",
            *run["nodeids"]]
    run.update(error=None, output="", returncode=None, outcomes={}, failed=0)
    try:
        r = run_in_guest(argv, ROOT, GUEST_TIMEOUT_S, env={REPORT_ENV: str(report)})
        run["returncode"] = r.returncode
        run["output"] = _tail(r.stdout + r.stderr)
        run["head"] = (f"{len(run['nodeids'])} socketcan tests in the vcan guest: pytest exit "
                       f"status {r.returncode}, boot {r.boot_s or float('nan'):.1f} s, "
                       f"wall {r.wall_s:.1f} s")
    except GuestError as exc:
        run["error"] = str(exc)
        run["output"] = _tail(exc.stdout + exc.stderr)
        run["head"] = f"{len(run['nodeids'])} socketcan tests in the vcan guest: {exc}"
    from hil.vcan_guest import guest_pids

    left = guest_pids(f"vcan-{os.getpid()}-")
    if left and not run["error"]:
        run["error"] = f"guest processes outlived the guest: {left}"
    try:
        lines = report.read_text(encoding="utf-8").splitlines()
    except OSError:
        lines = []
    finally:
        report.unlink(missing_ok=True)
    for ln in lines:
        rec = json.loads(ln)
        run["outcomes"].setdefault(rec["nodeid"], []).append(rec)
        run["failed"] += rec["outcome"] == "failed"
    return run


def _tail(data: bytes, lines: int = 200) -> str:
    return "\n".join(data.decode(errors="replace").splitlines()[-lines:])
