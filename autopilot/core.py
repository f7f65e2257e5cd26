"""`autopilot.Autopilot`: one autopilot tick, no I/O (the process owns time and the bus).

It ties the reference schedule, the four selected controllers (Table 7.1 by default: surge
feedback linearization, roll backstepping, depth nonlinear switched, heading SIMS), the
actuator limits and the control rate together:

    gamma = Autopilot.step(t_s, state, measured=None)

``state`` is what the sensors give, in the order of plant_server.model
([x y z phi theta psi u v w p q r], SI, radians); ``gamma`` is [X_prop K_prop delta_s delta_r],
the thesis's actuator vector Gamma (eq. 3.73): the one name for it in Python and C.
The autopilot never sees the plant: only these numbers.

Actuator feedback (anti-windup from the measured actuators, as PX4's saturation status and
ArduPilot's limit flags): ``measured`` is None or [X_prop K_prop delta_s delta_r] as the
actuators delivered them (FIN_Feedback unmixed, THR_Feedback; NaN where unknown). From it and
the previous tick's command the autopilot computes, once per tick, whether the thrust and the
stern plane can follow up and down (:func:`autopilot.controllers.common.actuator_limited`,
thresholds ``thrust_lag_max_n`` and ``fin_lag_max_deg``, limits those of the selected units)
and hands the flags to the units with integrators (surge feedback linearization, the cascaded
depth loop), which then hold them. K_prop and delta_r feed no integrator and are not used.
None or NaN: no feedback, every output exactly as without it. The previous command is
forgotten on reset (the first tick after it compares only against the limits).

Timing: call it at ``rate_hz``; every controller integrates with dt = 1/rate_hz (time is an
argument; the sim time ``t_s`` selects the reference). A ``t_s`` that goes backwards means the
plant restarted: every controller is reset.

Surge reference: the schedule's u_d is approached at most at ``surge_accel_max_m_s2`` from the
speed measured at the first tick, and the ramp's slope is the feedforward u_d_dot of (4.8).

Mode and FailsafeCause are the protocol's (``protocol.messages.ApMode`` and ``FailsafeCause``,
the value tables of AP_Status in protocol/can/tork.dbc): one definition.

Failsafe: ``enter_failsafe(cause)`` (called by the process on stale or invalid sensors) makes
``step`` return the safe setting, thrust and roll moment zero and fins neutral (the vehicle,
positively buoyant, surfaces; a ground station shows SURFACE), until ``clear_failsafe()``; the
controllers are reset on clearing. A non-finite sensor value is handled inside each
controller (last good output held, counted in ``nan_count``).

Envelope failsafe (issue 14), checked every tick before the controllers, on the sensed state:
a depth z > FS_DEPTH_MAX (DEPTH_LIMIT), a pitch |theta| > FS_PITCH_MAX (PITCH_LIMIT), or, from
FS_GRACE after the first tick (since the last reset), a surge speed u < FS_SPEED_MIN while
deeper than :data:`SUBMERGED_M` (SPEED_LOW; FS_SPEED_MIN = 0: off) enters the failsafe with
that cause; that tick already returns the safe setting (ticks does not count it). A
non-finite value never trips it (the comparisons are false; the controllers count it).

A command that comes out non-finite (finite but absurd inputs overflowing inside a
controller, e.g. w = -1e156) enters the failsafe with NONFINITE and returns the safe setting:
no non-finite command leaves ``step``.

Plausibility (issue 14), checked next: a sensed state that moved further since the previous
tick than the vehicle can (:data:`PLAUSIBLE_RATE` times the time between them plus
:data:`PLAUSIBLE_TOL`; heading by the shorter way round; finite values only) enters the
failsafe with SENSOR_IMPLAUSIBLE (counted in ``implausible_count``, the state's name in
``implausible``); that tick returns the safe setting. The previous tick is forgotten on
reset (a restart).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from autopilot import registry
from autopilot.config import AutopilotConfig, autopilot_config, parse_scenario_text
from autopilot.controllers.common import actuator_limited, finite
from autopilot.controllers.depth_cascaded import DepthInput
from autopilot.controllers.heading_cascaded import HeadingInput
from autopilot.controllers.roll import RollInput
from autopilot.controllers.surge import SurgeInput
from autopilot.reference import Schedule
from autopilot.vehicle_model import DesignModel, load_design_model
from protocol.messages import ApMode as Mode
from protocol.messages import FailsafeCause

__all__ = ["SAFE_GAMMA", "Autopilot", "FailsafeCause", "Mode", "Telemetry", "Unit",
           "build_units", "step_array"]

SAFE_GAMMA = (0.0, 0.0, 0.0, 0.0)
#: the envelope's minimum-speed check holds deeper than this (m): "submerged"
SUBMERGED_M = 1.0
#: plausibility (issue 14): between two ticks dt apart a sensed state may move at most
#: RATE * dt + TOL, per state [x y z phi theta psi u v w p q r] (SI). From the vehicle's
#: physics with a wide margin: speed 5 m/s (a REMUS-100 tops out at 2.6 m/s), angular rate
#: 3 rad/s, acceleration 5 m/s^2, angular acceleration 20 rad/s^2 (20 N of thrust moves 30 kg
#: at 0.7 m/s^2); the jump tolerances (5 m, 0.5 rad, 2 m/s, 2 rad/s) stay far above sensor
#: noise and the CAN grid, and far below a forged 1000 m
PLAUSIBLE_RATE = (5.0, 5.0, 5.0, 3.0, 3.0, 3.0, 5.0, 5.0, 5.0, 20.0, 20.0, 20.0)
PLAUSIBLE_TOL = (5.0, 5.0, 5.0, 0.5, 0.5, 0.5, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0)
PSI_INDEX = 5
STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")


#: Telemetry.limited without feedback (read-only: shared by every tick)
NO_LIMITS = MappingProxyType({"x_prop_up": False, "x_prop_down": False, "delta_s_up": False,
                              "delta_s_down": False})


def step_array(step_values, t_s: float, state, measured=None) -> np.ndarray:
    """``step`` on numpy in and out, for any autopilot's ``step_values`` (Python or C)."""
    s = np.asarray(state, dtype=float)
    if s.shape != (12,):
        raise ValueError(f"state must have shape (12,), got {s.shape}")
    if measured is not None:
        m = np.asarray(measured, dtype=float)
        if m.shape != (4,):
            raise ValueError(f"measured must have shape (4,), got {m.shape}")
        measured = m.tolist()
    return np.array(step_values(float(t_s), s.tolist(), measured))


def within_tolerance(prev, st) -> bool:
    """The screen of :func:`implausible_state`: no state moved from ``prev`` to ``st`` further
    than its :data:`PLAUSIBLE_TOL` (the heading the shorter way round), the limit of a tick 0 s
    apart and so below the limit of every ``dt_s >= 0``: a normal tick passes on one comparison
    per state (the C twin's cost on the target), only one that does not is checked exactly.
    A non-finite value may fail it; the exact check then skips it."""
    for i, (a, b, tol) in enumerate(zip(prev, st, PLAUSIBLE_TOL)):
        if tol < abs(b - a):
            if i != PSI_INDEX or tol < 2.0 * math.pi - abs(b - a):
                return False
    return True


def implausible_state(prev, st, dt_s: float) -> int:
    """The index of the first state that moved from ``prev`` to ``st`` in ``dt_s`` further
    than :data:`PLAUSIBLE_RATE` * dt_s + :data:`PLAUSIBLE_TOL` allow (the heading the shorter
    way round), or -1; -1 for a ``dt_s`` that is not finite and >= 0, and for non-finite
    values (the controllers' job)."""
    if within_tolerance(prev, st) or not 0.0 <= dt_s < math.inf:
        return -1
    for i, (a, b, rate, tol) in enumerate(zip(prev, st, PLAUSIBLE_RATE, PLAUSIBLE_TOL)):
        d = abs(b - a)
        if i == PSI_INDEX:
            d = min(d, 2.0 * math.pi - d)
        if rate * dt_s + tol < d < math.inf:
            return i
    return -1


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
    #: the measured actuators' limits handed to the units: x_prop_up, x_prop_down,
    #: delta_s_up, delta_s_down (all False without feedback)
    limited: Mapping[str, bool] = field(default_factory=lambda: NO_LIMITS)
    gamma: tuple[float, float, float, float] = SAFE_GAMMA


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
        #: (step, params, state) of surge, roll, depth and heading: the hot path's lookups
        self._calls = tuple((u.step, u.params, u.state)
                            for u in (self.units[a] for a in registry.AXES))
        self._step_max = config.surge_accel_max_m_s2 * self.dt  # the ramp's step per tick
        self.fin_lag_max_rad = math.radians(config.fin_lag_max_deg)
        self.thrust_lag_max_n = config.thrust_lag_max_n
        sp, dp = self.units["surge"].params, self.units["depth"].params
        #: (lo, hi, threshold) of the thrust and the stern plane, for :meth:`measured_limits`
        self._x_limits = (sp.x_prop_min_n, sp.x_prop_max_n, self.thrust_lag_max_n)
        self._ds_limits = (-dp.delta_max, dp.delta_max, self.fin_lag_max_rad)
        self.mode = Mode.INIT
        self.failsafe_cause = FailsafeCause.NONE
        self.ticks = 0
        self.restarts = 0
        self.telemetry = Telemetry()
        self._t_prev: float | None = None
        self._t_start: float | None = None  # the first tick's time since the last reset
        self._prev: tuple[float, tuple[float, ...]] | None = None  # (t, state) last tick
        self.implausible_count = 0
        self.implausible = ""  # the state that last jumped beyond the plausible
        self._u_ref: float | None = None
        self._last_command: tuple[float, float, float, float] | None = None
        #: the envelope (SI): depth max, pitch max, speed min, grace
        self._fs = (config.fs_depth_max_m, math.radians(config.fs_pitch_max_deg),
                    config.fs_speed_min_m_s, config.fs_grace_s)

    @classmethod
    def from_toml(cls, text: str, where: str = "<scenario>") -> Autopilot:
        """The autopilot of a scenario's text (``[autopilot]`` and ``[[references]]``; errors
        name ``where``). From a file: ``Autopilot(*hil.files.load_autopilot_config(path))``."""
        cfg, schedule = autopilot_config(parse_scenario_text(text, where), where)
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
        self._t_start = None
        self._prev = None
        self._u_ref = None
        self._last_command = None
        self.mode = Mode.INIT

    def enter_failsafe(self, cause: FailsafeCause) -> None:
        self.mode = Mode.FAILSAFE
        self.failsafe_cause = FailsafeCause(cause)

    def clear_failsafe(self) -> None:
        if self.mode == Mode.FAILSAFE:
            self.reset()
            self.failsafe_cause = FailsafeCause.NONE

    def step(self, t_s: float, state: np.ndarray, measured=None) -> np.ndarray:
        """One control tick at sim time ``t_s`` with sensed ``state`` and the actuators'
        ``measured`` [X_prop K_prop delta_s delta_r] (None: no feedback); returns gamma."""
        return step_array(self.step_values, t_s, state, measured)

    def envelope_cause(self, t_s: float, z: float, theta: float, u: float) -> FailsafeCause:
        """The envelope cause the sensed depth, pitch and speed at ``t_s`` trip (NONE: none),
        in this order: depth, pitch, speed (module docstring)."""
        depth_max, pitch_max, speed_min, grace = self._fs
        fin = math.isfinite
        if depth_max < z < math.inf:
            return FailsafeCause.DEPTH_LIMIT
        if pitch_max < abs(theta) < math.inf:
            return FailsafeCause.PITCH_LIMIT
        start = t_s if self._t_start is None else self._t_start
        if (fin(u) and u < speed_min and SUBMERGED_M < z < math.inf
                and grace <= t_s - start < math.inf):
            return FailsafeCause.SPEED_LOW
        return FailsafeCause.NONE

    def measured_limits(self, measured) -> tuple[tuple[bool, bool], tuple[bool, bool]]:
        """((thrust up, down), (delta_s up, down)): what the measured actuators cannot do,
        against the previous command and the selected units' limits (module docstring)."""
        x_m, _, ds_m, _ = measured
        last = self._last_command
        x_c, ds_c = (x_m, ds_m) if last is None else (last[0], last[2])
        return (actuator_limited(x_m, x_c, *self._x_limits),
                actuator_limited(ds_m, ds_c, *self._ds_limits))

    def step_values(self, t_s: float, st: list[float],
                    measured=None) -> tuple[float, float, float, float]:
        """:meth:`step` on plain floats (the process and runners' hot path); ``measured`` is
        None or four floats."""
        if self.mode == Mode.FAILSAFE:
            self.telemetry.gamma = SAFE_GAMMA
            return SAFE_GAMMA
        if self._t_prev is not None and t_s < self._t_prev:
            self.restarts += 1
            self.reset()
        self._t_prev = t_s
        if self._t_start is None:
            self._t_start = t_s
        x, y, z, phi, theta, psi, u, v, w, p, q, r = st
        depth_max, pitch_max, speed_min, grace = self._fs
        if (z > depth_max or abs(theta) > pitch_max
                or (u < speed_min and z > SUBMERGED_M
                    and grace <= t_s - self._t_start < math.inf)):
            cause = self.envelope_cause(t_s, z, theta, u)
            if cause:
                self.enter_failsafe(cause)
                self.telemetry.gamma = SAFE_GAMMA
                return SAFE_GAMMA
        prev, self._prev = self._prev, (t_s, tuple(st))
        if prev is not None:
            bad = implausible_state(prev[1], st, t_s - prev[0])
            if bad >= 0:
                self.implausible_count += 1
                self.implausible = STATE_NAMES[bad]
                self.enter_failsafe(FailsafeCause.SENSOR_IMPLAUSIBLE)
                self.telemetry.gamma = SAFE_GAMMA
                return SAFE_GAMMA
        self.mode = Mode.RUNNING
        self.ticks += 1
        dt = self.dt
        ref = self.schedule.at(t_s)

        # surge reference ramp: start from the measured speed, slope <= accel max
        if self._u_ref is None:
            self._u_ref = u if finite(u) else 0.0
        step_max = self._step_max
        du = min(max(ref.u_d - self._u_ref, -step_max), step_max)
        self._u_ref += du
        u_ref_dot = du / dt

        if measured is None:  # no feedback: the units' inputs as they were before it existed
            si = SurgeInput(self._u_ref, u_ref_dot, u)
            di = DepthInput(z, ref.depth_d, theta, q, w, u)
            limited = NO_LIMITS
        else:
            (x_up, x_down), (ds_up, ds_down) = self.measured_limits(measured)
            si = SurgeInput(self._u_ref, u_ref_dot, u, x_up, x_down)
            di = DepthInput(z, ref.depth_d, theta, q, w, u, ds_up, ds_down)
            limited = {"x_prop_up": x_up, "x_prop_down": x_down, "delta_s_up": ds_up,
                       "delta_s_down": ds_down}

        (s_step, s_p, s_s), (r_step, r_p, r_s), (d_step, d_p, d_s), (h_step, h_p, h_s) = \
            self._calls
        so = s_step(s_p, s_s, si, dt)
        ro = r_step(r_p, r_s, RollInput(phi, p), dt)
        do = d_step(d_p, d_s, di, dt)
        ho = h_step(h_p, h_s, HeadingInput(psi, ref.psi_d, 0.0, v, r), dt)
        out = (so.x_prop_n, ro.k_prop_nm, do.delta_s, ho.delta_r)
        fin = math.isfinite
        if not (fin(out[0]) and fin(out[1]) and fin(out[2]) and fin(out[3])):
            # finite but absurd inputs overflowed inside a controller (found by fuzzing):
            # no non-finite command leaves the autopilot
            self.enter_failsafe(FailsafeCause.NONFINITE)
            self.telemetry.gamma = SAFE_GAMMA
            return SAFE_GAMMA
        tm = self.telemetry
        tm.t_s, tm.u_ref, tm.u_ref_dot = t_s, self._u_ref, u_ref_dot
        tm.depth_ref, tm.psi_ref, tm.segment = ref.depth_d, ref.psi_d, ref.segment
        tm.theta_d, tm.depth_mode, tm.sigma = do.theta_d, do.mode, ho.sigma
        tm.saturated = {"surge": so.saturated, "roll": ro.saturated, "depth": do.saturated,
                        "heading": ho.saturated}
        tm.limited = limited
        tm.gamma = out
        self._last_command = out
        return out
