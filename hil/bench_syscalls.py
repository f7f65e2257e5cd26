"""`hil bench --only syscalls`: system calls per lockstep tick of each process, by strace.

Each child of a run (plant-server, autopilot, the CAN hub) is started under ``strace -f -c``
(the netns supervisor itself is not traced: its commands are); two runs of Table 7.2 cut to
4 s and 14 s differ by 1,000 ticks, so start-up and the end cancel and the difference per
tick is the loop's own. Reported per process: the calls made at least once per 20 ticks, and
their sum (a background thread's futex calls, rerun's, count too). With
``--baseline REV`` the same is counted at REV (a temporary worktree, :mod:`hil.bench_baseline`).
strace slows every call, so these runs say how many calls, not how fast.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from hil.bench_baseline import ROOT, TRANSPORTS, worktree

SHORT_S, LONG_S = 4.0, 14.0
PROCESSES = {"hil.processes.plant": "plant", "hil.processes.autopilot": "autopilot",
             "hil.transports.canhub": "hub",
             # the module names of revisions before the process shells moved (1337e44)
             "plant_server.server": "plant", "autopilot.process": "autopilot"}

_HARNESS = """
import json, sys, tempfile
from dataclasses import replace
from pathlib import Path
from hil import orchestrate
from hil.scenario import load_scenario
transport, duration, wrapper = sys.argv[1], float(sys.argv[2]), sys.argv[3]
orchestrate.PY = wrapper
table = replace(load_scenario(Path("hil/scenarios/table_7_2.toml")), duration_s=duration)
with tempfile.TemporaryDirectory() as tmp:
    _, s, crashed = orchestrate.run_processes(table, transport, "lockstep", Path(tmp),
                                              progress=False)
print(json.dumps({"crashed": bool(crashed)}))
"""

_LINE = re.compile(r"\s*[\d.]+\s+[\d.]+\s+\d+\s+(\d+)\s+(?:\d+\s+)?(\w+)\s*$")


def _wrapper(folder: Path) -> Path:
    names = "|".join(PROCESSES)
    w = folder / "py"
    w.write_text(f"""#!/bin/sh
case "$*" in *hil.transports.netns*) exec {sys.executable} "$@";; esac
name=$(printf '%s' "$*" | grep -o -E '{names}' | head -1)
exec strace -f -c -o "{folder}/${{name:-other}}.$$.txt" {sys.executable} "$@"
""")
    w.chmod(0o755)
    return w


def _counts(tree: Path, transport: str, duration: float) -> dict[str, dict[str, int]]:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        env = dict(os.environ, PYTHONPATH=str(tree))
        p = subprocess.run([sys.executable, "-c", _HARNESS, transport, str(duration),
                            str(_wrapper(folder))], cwd=tree, env=env, capture_output=True,
                           text=True, timeout=600)
        if p.returncode != 0 or json.loads(p.stdout.strip().splitlines()[-1])["crashed"]:
            raise RuntimeError(f"{transport} under strace failed: {p.stderr[-300:]}")
        out: dict[str, dict[str, int]] = {}
        for f in folder.glob("*.txt"):
            name = PROCESSES.get(f.name.rsplit(".", 2)[0])
            if name is None:
                continue
            calls = out.setdefault(name, {})
            for line in f.read_text().splitlines():
                m = _LINE.match(line)
                if m and m.group(2) != "total":
                    calls[m.group(2)] = calls.get(m.group(2), 0) + int(m.group(1))
        return out


def per_tick(tree: Path, transport: str) -> dict[str, dict[str, float]]:
    """{process: {system call: calls per tick}} of the lockstep loop."""
    a = _counts(tree, transport, SHORT_S)
    b = _counts(tree, transport, LONG_S)
    ticks = (LONG_S - SHORT_S) * 100.0
    return {p: {k: (v - a.get(p, {}).get(k, 0)) / ticks for k, v in b[p].items()}
            for p in b}


def _rows(tag: str, transport: str, counts: dict[str, dict[str, float]]) -> list:
    rows = []
    for proc in ("plant", "autopilot", "hub"):
        if proc not in counts:
            continue
        # calls that come with the ticks; what start-up and the end leave (a few futex, mmap
        # or read calls more or fewer between two runs) is noise below 0.05 a tick
        loop = sorted(((v, k) for k, v in counts[proc].items() if v >= 0.05), reverse=True)
        rows.append((f"syscalls/tick {transport} {proc}{tag}", sum(v for v, _ in loop), "",
                     ", ".join(f"{k} {v:.2f}" for v, k in loop[:6])))
    return rows


def bench_syscalls(quick: bool = False, baseline: str | None = None) -> list:
    if shutil.which("strace") is None:
        return [("syscalls per tick: skipped (strace missing: apt-get install strace)",
                 float("nan"), "", "")]
    from hil.orchestrate import transport_reason

    rows = []
    transports = [t for t in TRANSPORTS if transport_reason(t) is None]
    if baseline:
        with worktree(baseline) as (base, commit):
            for t in transports:
                rows += _rows(f" at {commit[:10]}", t, per_tick(base, t))
    for t in transports:
        rows += _rows("", t, per_tick(ROOT, t))
    return rows
