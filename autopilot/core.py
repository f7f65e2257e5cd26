"""`autopilot.Autopilot`: one autopilot tick, no I/O (the process owns time and the bus).

It ties the reference schedule, the four selected controllers (Table 7.1 by default: surge
feedback linearization, roll backstepping, depth nonlinear switched, heading SIMS), the
actuator limits and the control rate together:

    inputs = Autopilot.step(t_s, state)

``state`` is what the sensors give, in the order of plant_server.model
([x y z phi theta psi u v w p q r], SI, radians); ``inputs`` is [X_prop K_prop delta_s delta_r].
The autopilot never sees the plant: only these numbers.

Timing: call it at ``rate_hz``; every controller integrates with dt = 1/rate_hz (time is an
argument; the sim time ``t_s`` selects the reference). A ``t_s`` that goes backwards means the
plant restarted: every controller is reset.

Surge reference: the schedule's u_d is approached at most at ``surge_accel_max_m_s2`` from the
speed measured at the first tick, and the ramp's slope is the feedforward u_d_dot of (4.8).

Mode and FailsafeCause are the protocol's (``protocol.messages.ApMode`` and ``FailsafeCause``,
the value tables of AP_Status in protocol/can/tork.dbc): one definition.

Failsafe: ``enter_failsafe(cause)`` (called by the process on stale or invalid sensors) makes
``step`` return the safe setting, thrust and roll moment zero and fins neutral, until
``clear_failsafe()``; the controllers are reset on clearing. A non-finite sensor value is
handled inside each controller (last good output held, counted in ``nan_count``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from autopilot import registry
from autopilot.config import AutopilotConfig, load_autopilot_config
from autopilot.controllers.common import finite
from autopilot.controllers.depth_cascaded import DepthInput
from autopilot.controllers.heading_cascaded import HeadingInput
from autopilot.controllers.roll import RollInput
from autopilot.controllers.surge import SurgeInput
from autopilot.reference import Schedule
from autopilot.vehicle_model import DesignModel, load_design_model
from protocol.messages import ApMode as Mode
from protocol.messages import FailsafeCause

__all__ = ["SAFE_INPUTS", "Autopilot", "FailsafeCause", "Mode", "Telemetry", "Unit",
           "build_units", "step_array"]

SAFE_INPUTS = (0.0, 0.0, 0.0, 0.0)


def step_array(step_values, t_s: float, state) -> np.ndarray:
    """``step`` on numpy in and out, for any autopilot's ``step_values`` (Python or C)."""
    s = np.asarray(state, dtype=float)
    if s.shape != (12,):
        raise ValueError(f"state must have shape (12,), got {s.shape}")
    return np.array(step_values(float(t_s), s.tolist()))


@dataclass(frozen=True)
class Unit:
    """One selected controller: its module's step function, its params and its state."""

    name: str
    step: object
    params: object
    state: object
    reset: object


def build_units(cfg: AutopilotConfig, model: DesignModel,
                designed: dict[str, object] | None = None) -> dict[str, Unit]:
    """The selected controller of every axis (autopilot.registry), designed on ``model`` from
    ``cfg``'s specs (gains from specs, never typed in), or taken from ``designed`` (unit name
    -> Params, as :func:`autopilot.registry.design_all` gives) when it is already done."""
    units: dict[str, Unit] = {}
    for axis, c in registry.selected(cfg).items():
        p = designed[c.unit] if designed is not None else c.design(model, cfg.spec_for(c.spec))
        units[axis] = Unit(c.unit, c.step, p, c.init(p), c.reset)
    return units


@dataclass
class Telemetry:
    """What the last tick computed, for logs and timelines."""

    t_s: float = 0.0
    u_ref: float = 0.0
    u_ref_dot: float = 0.0
    depth_ref: float = 0.0
    psi_ref: float = 0.0
    segment: int = 0
    theta_d: float = 0.0
    depth_mode: int = 0
    sigma: float = 0.0
    saturated: dict[str, bool] = field(default_factory=dict)
    inputs: tuple[float, float, float, float] = SAFE_INPUTS


class Autopilot:
    """The autopilot of the thesis's Chapter 7 (see the module docstring)."""

    def __init__(self, config: AutopilotConfig, schedule: Schedule,
                 model: DesignModel | None = None,
                 designed: dict[str, object] | None = None) -> None:
        self.config = config
        self.schedule = schedule
        self.model = model or load_design_model(config.design_model, config.design_speed_m_s)
        self.dt = 1.0 / config.rate_hz
        self.units = build_units(config, self.model, designed)
        self.mode = Mode.INIT
        self.failsafe_cause = FailsafeCause.NONE
        self.ticks = 0
        self.restarts = 0
        self.telemetry = Telemetry()
        self._t_prev: float | None = None
        self._u_ref: float | None = None

    @classmethod
    def from_scenario(cls, path: str | Path) -> Autopilot:
        cfg, schedule = load_autopilot_config(path)
        return cls(cfg, schedule)

    @property
    def rate_hz(self) -> float:
        return self.config.rate_hz

    @property
    def nan_count(self) -> int:
        return sum(u.state.nan_count for u in self.units.values())

    def reset(self) -> None:
        for u in self.units.values():
            u.reset(u.state)
        self._t_prev = None
        self._u_ref = None
        self.mode = Mode.INIT

    def enter_failsafe(self, cause: FailsafeCause) -> None:
        self.mode = Mode.FAILSAFE
        self.failsafe_cause = FailsafeCause(cause)

    def clear_failsafe(self) -> None:
        if self.mode == Mode.FAILSAFE:
            self.reset()
            self.failsafe_cause = FailsafeCause.NONE

    def step(self, t_s: float, state: np.ndarray) -> np.ndarray:
        """One control tick at sim time ``t_s`` with sensed ``state``; returns the inputs."""
        return step_array(self.step_values, t_s, state)

    def step_values(self, t_s: float, st: list[float]) -> tuple[float, float, float, float]:
        """:meth:`step` on plain floats (the process and runners' hot path)."""
        if self.mode == Mode.FAILSAFE:
            self.telemetry.inputs = SAFE_INPUTS
            return SAFE_INPUTS
        if self._t_prev is not None and t_s < self._t_prev:
            self.restarts += 1
            self.reset()
        self._t_prev = t_s
        self.mode = Mode.RUNNING
        self.ticks += 1
        dt = self.dt
        x, y, z, phi, theta, psi, u, v, w, p, q, r = st
        ref = self.schedule.at(t_s)

        # surge reference ramp: start from the measured speed, slope <= accel max
        if self._u_ref is None:
            self._u_ref = u if finite(u) else 0.0
        step_max = self.config.surge_accel_max_m_s2 * dt
        du = min(max(ref.u_d - self._u_ref, -step_max), step_max)
        self._u_ref += du
        u_ref_dot = du / dt

        un = self.units
        so = un["surge"].step(un["surge"].params, un["surge"].state,
                              SurgeInput(self._u_ref, u_ref_dot, u), dt)
        ro = un["roll"].step(un["roll"].params, un["roll"].state, RollInput(phi, p), dt)
        do = un["depth"].step(un["depth"].params, un["depth"].state,
                              DepthInput(z, ref.depth_d, theta, q, w, u), dt)
        ho = un["heading"].step(un["heading"].params, un["heading"].state,
                                HeadingInput(psi, ref.psi_d, 0.0, v, r), dt)
        out = (so.x_prop_n, ro.k_prop_nm, do.delta_s, ho.delta_r)
        tm = self.telemetry
        tm.t_s, tm.u_ref, tm.u_ref_dot = t_s, self._u_ref, u_ref_dot
        tm.depth_ref, tm.psi_ref, tm.segment = ref.depth_d, ref.psi_d, ref.segment
        tm.theta_d, tm.depth_mode, tm.sigma = do.theta_d, do.mode, ho.sigma
        tm.saturated = {"surge": so.saturated, "roll": ro.saturated, "depth": do.saturated,
                        "heading": ho.saturated}
        tm.inputs = out
        return out
