"""The target's figures of a PIL run, from the process that steps QEMU to the summary: the
instructions of every ``ap_step`` and the image they ran on, and the run summary's ``target``
block made of them.

The autopilot may run in this process (``hil run --transport inproc``) or in a child
(``--transport can-server`` ...), so the figures go through files: a directory named by the
environment variable :data:`ENV` (set by the first process that imports ``hil.pil`` and
inherited by its children; removed when that process exits). Each :class:`StepLog` writes a
header (``<id>.json``) at start and appends one little-endian uint32 per step to ``<id>.u32``
unbuffered, so a child killed mid-run still leaves its counts. :func:`summary_hook` (registered
into :data:`hil.summary.SUMMARY_HOOKS`) takes the newest log of the run's variant, adds
``target`` and removes the log.
"""

from __future__ import annotations

import atexit
import json
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ENV = "TORK_PIL_STATS_DIR"
#: the instruction budgets per ap_step on the target (max over the mission), issue 10
BUDGETS = {"fixed": 3000, "float": 1200}


def stats_dir() -> Path:
    """The run's figures directory (named and exported here, made by the first log)."""
    name = os.environ.get(ENV)
    if not name:
        name = os.path.join(tempfile.gettempdir(), f"tork-pil-{os.getpid()}")
        os.environ[ENV] = name
        owner = os.getpid()
        atexit.register(lambda: shutil.rmtree(name, ignore_errors=True)
                        if os.getpid() == owner else None)
    return Path(name)


class StepLog:
    """The instruction counts of one PilAutopilot, appended as they come."""

    def __init__(self, header: dict[str, Any]) -> None:
        folder = stats_dir()
        folder.mkdir(parents=True, exist_ok=True)
        base = folder / f"{time.time_ns()}-{os.getpid()}-{id(self):x}"
        self.header_path, self.counts_path = base.with_suffix(".json"), base.with_suffix(".u32")
        self.counts_path.touch()
        self.header_path.write_text(json.dumps(header) + "\n", encoding="utf-8")
        self._fd: int | None = os.open(self.counts_path, os.O_WRONLY | os.O_APPEND)

    def add(self, instructions: int) -> None:
        if self._fd is not None:
            os.write(self._fd, int(instructions).to_bytes(4, "little"))

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def target_block(header: dict[str, Any], counts: np.ndarray) -> dict[str, Any]:
    """The summary's ``target``: machine, variant, image sha256, instructions per step
    (mean, p99, max) and the time per step at the clock for the CPI range."""
    n = int(counts.size)
    per = {"mean": float(np.mean(counts)) if n else float("nan"),
           "p99": float(np.percentile(counts, 99)) if n else float("nan"),
           "max": int(np.max(counts)) if n else 0}
    clock, (cpi_lo, cpi_hi) = float(header["clock_hz"]), header["cpi_range"]
    budget = BUDGETS.get(header["variant"])
    return {
        "machine": header["machine"], "cpu": header.get("cpu", "Cortex-M4"),
        "variant": header["variant"], "image": header["image"],
        "image_sha256": header["image_sha256"], "steps": n,
        "instructions_per_step": per,
        "instruction_budget_max": budget,
        "within_budget": bool(n and budget is not None and per["max"] <= budget),
        "counted_by": header["counted_by"],
        "clock_hz": clock, "cpi_range": [cpi_lo, cpi_hi],
        "time_per_step_us": {k: [per[k] * cpi_lo / clock * 1e6, per[k] * cpi_hi / clock * 1e6]
                             for k in ("mean", "p99", "max")},
    }


def take(variant: str, remove: bool = True) -> dict[str, Any] | None:
    """The ``target`` block of the newest log of ``variant`` (float, fixed), or None."""
    name = os.environ.get(ENV)
    if not name or not Path(name).is_dir():
        return None
    logs = sorted(Path(name).glob("*.json"), key=lambda p: int(p.name.split("-")[0]))
    for head in reversed(logs):
        try:
            header = json.loads(head.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if header.get("variant") != variant:
            continue
        counts_path = head.with_suffix(".u32")
        raw = counts_path.read_bytes() if counts_path.exists() else b""
        counts = np.frombuffer(raw[:len(raw) // 4 * 4], dtype="<u4")
        block = target_block(header, counts)
        if remove:
            head.unlink(missing_ok=True)
            counts_path.unlink(missing_ok=True)
        return block
    return None


def summary_hook(summary: dict[str, Any], tr) -> None:
    """hil.summary's hook: ``target`` for a run of pil-float or pil-fixed."""
    impl = str(summary.get("implementation") or tr.meta.get("controllers", ""))
    if impl.startswith("pil-"):
        block = take(impl.removeprefix("pil-"))
        if block is not None:
            summary["target"] = block
