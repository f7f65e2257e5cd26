"""A recorded run: time series of the plant, the autopilot and the references.

One record per control tick k (t_k = k dt): ``state`` is the true state at t_k (n+1 rows,
the last at the end of the run), ``cmd`` the autopilot's output for tick k, ``gamma`` what the
actuators delivered to the hull over [t_k, t_k+1] (at its start), ``ref`` the references
[u_ref, depth_ref, psi_ref] the autopilot used; ``current`` (optional, None without one) the
ocean current (NED, m/s) the plant held over each tick.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class Trajectory:
    dt: float
    t: np.ndarray  # (n+1,)
    state: np.ndarray  # (n+1, 12)
    cmd: np.ndarray  # (n, 4) X_prop K_prop delta_s delta_r
    gamma: np.ndarray  # (n, 4)
    ref: np.ndarray  # (n, 3) u_ref depth_ref psi_ref
    depth_mode: np.ndarray  # (n,)
    sigma: np.ndarray  # (n,)
    meta: dict = field(default_factory=dict)
    current: np.ndarray | None = None  # (n, 3) NED current per tick, m/s

    @classmethod
    def allocate(cls, n: int, dt: float) -> Trajectory:
        return cls(dt, np.arange(n + 1) * dt, np.zeros((n + 1, 12)), np.zeros((n, 4)),
                   np.zeros((n, 4)), np.zeros((n, 3)), np.zeros(n, dtype=np.int8), np.zeros(n))

    def truncate(self, n: int) -> None:
        """Keep the first n ticks (a run that stopped early)."""
        self.t, self.state = self.t[: n + 1], self.state[: n + 1]
        self.cmd, self.gamma, self.ref = self.cmd[:n], self.gamma[:n], self.ref[:n]
        self.depth_mode, self.sigma = self.depth_mode[:n], self.sigma[:n]
        if self.current is not None:
            self.current = self.current[:n]

    @property
    def n(self) -> int:
        return len(self.cmd)

    # --- what hil.summary asks (a run collected in chunks answers from its figures instead:
    # hil.orchestration.streamed.StreamedTrajectory) ---------------------------------------
    def state_row(self, k: int) -> np.ndarray:
        """The true state at tick ``k``."""
        return self.state[k]

    def depth_excursion(self, k0: int, k1: int, depth_m: float, step_m: float) -> float:
        """Over ticks k0..k1: after a depth step ``step_m`` (to ``depth_m``), how far the
        depth went past it in the step's direction (>= 0); without a step, max |z - depth|."""
        z = self.state[k0:k1 + 1, 2]
        if abs(step_m) > 1e-9:
            return max(0.0, float(np.max(np.sign(step_m) * (z - depth_m))))
        return float(np.max(np.abs(z - depth_m)))

    def abs_max(self, what: str) -> float:
        """max |.| of ``cmd_fins`` (the commanded fins), ``gamma_fins`` (delivered) or
        ``roll`` (phi over every state)."""
        v = {"cmd_fins": lambda: self.cmd[:, 2:], "gamma_fins": lambda: self.gamma[:, 2:],
             "roll": lambda: self.state[:, 3]}[what]()
        return float(np.max(np.abs(v)))

    def all_finite(self) -> bool:
        """Every state and command finite."""
        return bool(np.all(np.isfinite(self.state)) and np.all(np.isfinite(self.cmd)))

    def sha256(self) -> str:
        """Hash of the trajectory: the true states and the commands, float64 little endian."""
        h = hashlib.sha256()
        for a in (self.state, self.cmd):
            h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
        return h.hexdigest()

    def save(self, path: Path) -> None:
        extra = {} if self.current is None else {"current_ned": self.current}
        np.savez_compressed(
            path, **extra, t=self.t, state=self.state, cmd=self.cmd, gamma=self.gamma,
            ref=self.ref,
            depth_mode=self.depth_mode, sigma=self.sigma, dt=self.dt,
            state_names=np.array(["x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p",
                                  "q", "r"]),
            input_names=np.array(["X_prop", "K_prop", "delta_s", "delta_r"]))

    @classmethod
    def load(cls, path: Path) -> Trajectory:
        d = np.load(path)
        return cls(float(d["dt"]), d["t"], d["state"], d["cmd"], d["gamma"], d["ref"],
                   d["depth_mode"], d["sigma"],
                   current=d["current_ned"] if "current_ned" in d else None)
