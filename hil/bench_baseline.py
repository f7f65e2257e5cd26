"""`hil bench --baseline REV`: the lockstep transport figures of a git revision beside the
working tree's, measured in one run.

The revision is checked out with ``git worktree add --detach`` into a temporary folder and
removed again afterwards (also on Ctrl-C). Both sides run the same harness in a fresh Python
of the same venv (``PYTHONPATH`` and the working directory pick the tree; the processes a run
starts inherit both), alternating baseline and working tree run by run, so that whatever else
the machine does falls on both alike; each figure is the median of ``repeat`` runs. The
harness calls only ``hil.orchestrate.run_processes`` and ``hil.scenario.load_scenario``, which
the older revisions have too.
"""

from __future__ import annotations

import contextlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TRANSPORTS = ("can-server", "udp-multicast", "mavlink")

_HARNESS = """
import json, sys, tempfile
from pathlib import Path
from hil.orchestrate import run_processes, transport_reason
from hil.scenario import load_scenario
transport = sys.argv[1]
reason = transport_reason(transport)
if reason:
    print(json.dumps({"skipped": reason}))
    sys.exit(0)
table = load_scenario(Path("hil/scenarios/table_7_2.toml"))
with tempfile.TemporaryDirectory() as tmp:
    _, s, crashed = run_processes(table, transport, "lockstep", Path(tmp), progress=False)
print(json.dumps({"rtf": s["real_time_factor"], "loop": s["loop"]["loop_real_time_factor"],
                  "wall": s["wall_time_s"], "crashed": bool(crashed),
                  "sha": s["trajectory_sha256"]}))
"""


def _git(*args: str) -> str:
    return subprocess.run(["git", "-C", str(ROOT), *args], check=True, capture_output=True,
                          text=True).stdout.strip()


def _run(tree: Path, transport: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    env.pop("PYTHONHOME", None)
    p = subprocess.run([sys.executable, "-c", _HARNESS, transport], cwd=tree, env=env,
                       capture_output=True, text=True, timeout=900)
    lines = p.stdout.strip().splitlines()
    if p.returncode != 0 or not lines:
        tail = (p.stderr or p.stdout).strip().splitlines()[-3:]
        return {"error": f"exit {p.returncode}: {' | '.join(tail)}"}
    return json.loads(lines[-1])


@contextlib.contextmanager
def worktree(rev: str):
    """The revision ``rev`` checked out (detached) in a temporary folder, removed after."""
    commit = _git("rev-parse", "--verify", f"{rev}^{{commit}}")
    tmp = Path(tempfile.mkdtemp(prefix="tork-baseline-"))
    path = tmp / "tree"
    _git("worktree", "add", "--detach", str(path), commit)
    try:
        yield path, commit
    finally:
        with contextlib.suppress(subprocess.CalledProcessError):
            _git("worktree", "remove", "--force", str(path))
        with contextlib.suppress(subprocess.CalledProcessError):
            _git("worktree", "prune")
        import shutil

        shutil.rmtree(tmp, ignore_errors=True)


def compare(rev: str, repeat: int = 3,
            transports: tuple[str, ...] = TRANSPORTS) -> list[tuple[str, float, str, str]]:
    """Rows for ``hil bench``: per transport the baseline's and the working tree's lockstep
    real-time factor (Table 7.2, 180 s) and their ratio; the median of ``repeat`` runs each."""
    rows = []
    with worktree(rev) as (base, commit):
        short = commit[:10]
        for transport in transports:
            got: dict[str, list[dict]] = {"base": [], "work": []}
            for _ in range(max(1, repeat)):
                got["base"].append(_run(base, transport))
                got["work"].append(_run(ROOT, transport))
            label = f"lockstep {transport}"
            if any("skipped" in r for r in got["work"]):
                rows.append((f"{label}: skipped ({got['work'][0]['skipped']})", float("nan"),
                             "", ""))
                continue
            bad = [r["error"] for side in got.values() for r in side if "error" in r]
            bad += ["crashed" for side in got.values() for r in side if r.get("crashed")]
            if bad:
                rows.append((f"{label}: FAILED ({bad[0][:60]})", float("nan"), "", ""))
                continue
            med = {k: statistics.median(r["rtf"] for r in v) for k, v in got.items()}
            loop = {k: statistics.median(r["loop"] for r in v) for k, v in got.items()}
            runs = {k: " ".join(f"{r['rtf']:.1f}" for r in v) for k, v in got.items()}
            rows += [
                (f"{label}: real-time factor at {short}", med["base"], "x",
                 f"median of {runs['base']}"),
                (f"{label}: real-time factor, working tree", med["work"], "x",
                 f"median of {runs['work']}"),
                (f"{label}: working tree / {short}", med["work"] / med["base"], "x", ">= 2x"),
                (f"{label}: loop only at {short}", loop["base"], "x",
                 f"working tree {loop['work']:.1f}x"),
            ]
    return rows
