"""The autopilot process's per-step records, pure: what it saw, what it commanded, the
references, timing and bus counters, one row per control step (``autopilot.npz``), and the
timeline's series of them. The process shell (arguments, transport, faults, clocks, files,
signals, exit codes) is :mod:`hil.processes.autopilot`; the policy it runs is
:mod:`autopilot.pilot`.

It imports nothing of the plant and nothing of ``hil``: it sees only what the bus carries.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["StepRecords", "stats_us"]


class StepRecords:
    """Room for ``n`` control steps (more are not recorded); ``count`` rows written so far."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.tick = np.full(n, -1, dtype=np.int64)
        self.t = np.zeros(n)
        self.state = np.zeros((n, 12))
        self.cmd = np.zeros((n, 4))
        self.ref = np.zeros((n, 3))
        self.mode = np.zeros(n, dtype=np.int8)
        self.sigma = np.zeros(n)
        self.jitter = np.zeros(n)
        self.compute = np.full(n, math.nan)
        self.rx = np.zeros(n)  # frames received so far
        self.invalid = np.zeros(n)  # sensor frames rejected so far
        self.count = 0

    def add(self, k: int, t_s: float, state, gamma, telemetry, jitter_s: float,
            compute_s: float, received: int, invalid: int) -> None:
        """One control step's row (``compute_s`` nan: not timed); ignored when full."""
        i = self.count
        if i >= self.n:
            return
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
        self.count = i + 1

    def arrays(self, dt: float) -> dict[str, np.ndarray | float]:
        """``autopilot.npz``'s arrays of the rows written."""
        n = self.count
        return {"tick": self.tick[:n], "t": self.t[:n], "state": self.state[:n],
                "cmd": self.cmd[:n], "ref": self.ref[:n], "depth_mode": self.mode[:n],
                "sigma": self.sigma[:n], "jitter_s": self.jitter[:n],
                "compute_s": self.compute[:n], "dt": dt}

    def series(self, realtime: bool) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The timeline's scalar series, path -> (ticks, times, values); degrees for a person
        (the edge); jitter only in real time."""
        n = self.count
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
        """p50, p99 and max of |jitter| in microseconds, or None without rows."""
        n = self.count
        if not n:
            return None
        jit = np.abs(self.jitter[:n]) * 1e6
        return {"p50": float(np.percentile(jit, 50)), "p99": float(np.percentile(jit, 99)),
                "max": float(np.max(jit))}


def stats_us(seconds: np.ndarray) -> dict | None:
    """p50, p99 and max in microseconds of the timed (finite) entries, or None."""
    v = seconds[np.isfinite(seconds)]
    if not len(v):
        return None
    return {"p50": float(np.percentile(v, 50) * 1e6), "p99": float(np.percentile(v, 99) * 1e6),
            "max": float(np.max(v) * 1e6)}
