"""The autopilot process's per-step records, pure: what it saw, what it commanded, the
references, timing and bus counters, one row per control step (``autopilot.npz``), held in a
buffer of bounded rows that goes to the shell when full (the timeline's series of them:
:mod:`hil.recordstream`). The process shell (arguments, transport, faults, clocks, files,
signals, exit codes) is :mod:`hil.processes.autopilot`; the policy it runs is
:mod:`autopilot.pilot`.

It imports nothing of the plant and nothing of ``hil``: it sees only what the bus carries.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["StepRecords", "jitter_stats_us", "stats_us"]


class StepRecords:
    """Control steps of a mission of ``n`` (more are not recorded); ``count`` rows written
    so far. ``chunk_rows``: the rows held (None: all ``n``); when they are full,
    :attr:`on_chunk` is called with (a, b), the rows [a, b), and they are reused (buffer row
    j is step :attr:`base` + j)."""

    def __init__(self, n: int, chunk_rows: int | None = None) -> None:
        self.n = n
        self.rows = c = max(1, min(n, int(chunk_rows))) if chunk_rows else max(1, n)
        self.on_chunk = None
        self.base = 0
        self.tick = np.full(c, -1, dtype=np.int64)
        self.t = np.zeros(c)
        self.state = np.zeros((c, 12))
        self.cmd = np.zeros((c, 4))
        self.ref = np.zeros((c, 3))
        self.mode = np.zeros(c, dtype=np.int8)
        self.sigma = np.zeros(c)
        self.jitter = np.zeros(c)
        self.compute = np.full(c, math.nan)
        self.rx = np.zeros(c)  # frames received so far
        self.invalid = np.zeros(c)  # sensor frames rejected so far
        for a in (self.t, self.state, self.cmd, self.ref, self.mode, self.sigma, self.jitter,
                  self.rx, self.invalid):  # touched now: resident memory stays flat
            a.fill(0)
        self._count = 0
        #: called after the records started again (``count = 0``; the shell's npz too)
        self.on_restart = None

    @property
    def count(self) -> int:
        """Rows written since the start (or the last plant restart); setting it to 0 starts
        the records again (:meth:`restart`)."""
        return self._count

    @count.setter
    def count(self, value: int) -> None:
        if value != 0:
            raise ValueError("StepRecords.count can only be set to 0 (a restart)")
        self.restart()

    def add(self, k: int, t_s: float, state, gamma, telemetry, jitter_s: float,
            compute_s: float, received: int, invalid: int) -> None:
        """One control step's row (``compute_s`` nan: not timed); ignored when full."""
        if self._count >= self.n:
            return
        i = self._count - self.base
        self.tick[i], self.t[i] = k, t_s
        self.state[i] = state
        self.cmd[i] = gamma
        self.ref[i] = (telemetry.u_ref, telemetry.depth_ref, telemetry.psi_ref)
        self.mode[i] = telemetry.depth_mode
        self.sigma[i] = telemetry.sigma
        self.jitter[i] = jitter_s
        self.compute[i] = compute_s
        self.rx[i] = received
        self.invalid[i] = invalid
        self._count += 1
        if i + 1 == self.rows and self.on_chunk is not None:
            self.on_chunk(self.base, self._count)
            self.compute.fill(math.nan)
            self.base = self._count

    def restart(self) -> None:
        """The records start again from row 0 (a plant restart)."""
        self._count = self.base = 0
        self.compute.fill(math.nan)
        if self.on_restart is not None:
            self.on_restart()

    def rows_of(self, a: int, b: int) -> dict[str, np.ndarray]:
        """Views of the buffer's rows [a, b) (within the buffer), by ``autopilot.npz``'s names
        and ``rx``, ``invalid``."""
        i, j = a - self.base, b - self.base
        if not (0 <= i <= j <= self.rows):
            raise IndexError(f"rows [{a}, {b}) are not in the buffer (from {self.base})")
        return {"tick": self.tick[i:j], "t": self.t[i:j], "state": self.state[i:j],
                "cmd": self.cmd[i:j], "ref": self.ref[i:j], "depth_mode": self.mode[i:j],
                "sigma": self.sigma[i:j], "jitter_s": self.jitter[i:j],
                "compute_s": self.compute[i:j], "rx": self.rx[i:j], "invalid": self.invalid[i:j]}

    def arrays(self, dt: float) -> dict[str, np.ndarray | float]:
        """``autopilot.npz``'s arrays of the rows written, while the buffer holds them all."""
        if self.base:
            raise RuntimeError("the records went out in chunks: read them from the file")
        r = self.rows_of(0, self.count)
        del r["rx"], r["invalid"]
        return {**r, "dt": dt}

    @property
    def held(self) -> int:
        """Rows in the buffer (``count`` while no chunk went out)."""
        return self.count - self.base

    def series(self, realtime: bool) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The timeline's scalar series of the rows held, path -> (ticks, times, values);
        degrees for a person (the edge); jitter only in real time."""
        n = self.held
        ticks, t = self.tick[:n], self.t[:n]
        out = {"/autopilot/ref/u": (ticks, t, self.ref[:n, 0]),
               "/autopilot/ref/depth": (ticks, t, self.ref[:n, 1]),
               "/autopilot/ref/psi_deg": (ticks, t, np.degrees(self.ref[:n, 2]))}
        for i, name in enumerate(("x_prop", "k_prop", "delta_s_deg", "delta_r_deg")):
            v = self.cmd[:n, i]
            out[f"/autopilot/cmd/{name}"] = (ticks, t, np.degrees(v) if i >= 2 else v)
        out["/autopilot/depth_mode"] = (ticks, t, self.mode[:n].astype(float))
        out["/autopilot/sigma"] = (ticks, t, self.sigma[:n])
        timed = np.isfinite(self.compute[:n])
        out["/autopilot/loop/compute_us"] = (ticks[timed], t[timed],
                                             self.compute[:n][timed] * 1e6)
        if realtime:
            out["/autopilot/loop/jitter_us"] = (ticks, t, self.jitter[:n] * 1e6)
        out["/autopilot/bus/frames_received"] = (ticks, t, self.rx[:n])
        out["/autopilot/bus/sensor_frames_rejected"] = (ticks, t, self.invalid[:n])
        return out

    def jitter_us(self) -> dict | None:
        """p50, p99 and max of |jitter| in microseconds of the rows held, or None."""
        return jitter_stats_us(self.jitter[: self.held])


def jitter_stats_us(jitter_s: np.ndarray) -> dict | None:
    """p50, p99 and max of |jitter| in microseconds, or None without rows."""
    if not len(jitter_s):
        return None
    jit = np.abs(jitter_s) * 1e6
    return {"p50": float(np.percentile(jit, 50)), "p99": float(np.percentile(jit, 99)),
            "max": float(np.max(jit))}


def stats_us(seconds: np.ndarray) -> dict | None:
    """p50, p99 and max in microseconds of the timed (finite) entries, or None."""
    v = seconds[np.isfinite(seconds)]
    if not len(v):
        return None
    return {"p50": float(np.percentile(v, 50) * 1e6), "p99": float(np.percentile(v, 99) * 1e6),
            "max": float(np.max(v) * 1e6)}
