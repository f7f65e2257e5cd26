"""The simulated vehicle as one object: hull (eq. 3.75), actuators and sensors. Pure: no I/O,
no clock; the server and the in-process runner own time.

    plant.command(cmd)          latest actuator command (held until the next)
    plant.advance(dt)           integrate hull and actuators over dt (``substeps`` RK4 steps)
    plant.sensors()             what the navigation sensors report now (noise, bias optional)

Per substep, the actuators move first (servo rate and saturation, thruster lag) and the hull
is then integrated with the actuators' outputs held: Gamma of (3.72) is what the fins and the
propeller actually deliver, never the raw command. A disturbance added at the rudder input
(Fig 6.6: 0.2 sin(0.2 pi t)) and a forced surge speed (Fig 5.7) are plant options, and so is
an ocean current (:mod:`plant_server.current`: sampled once per ``advance``, held over its
substeps, the hull then integrated in the relative-velocity form ``rhs_current``; without a
current the plant runs the plain ``rhs`` exactly as before).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from plant_server.actuators import (
    ActuatorCommand,
    ActuatorOutputs,
    actuators_follow,
    actuators_step,
)
from plant_server.current import CurrentOptions, CurrentProcess
from plant_server.model import rhs_current_for, rhs_for, rk4_step
from plant_server.params import VehicleParams, default_params


def current_sway(state, c_ned) -> float:
    """The current's sway component in the body frame (the y row of J1(eta)^T v_c^n) at the
    attitude of ``state``; hil/sil/sil_mission.c computes it in the same order."""
    cf, sf = math.cos(state[3]), math.sin(state[3])
    st = math.sin(state[4])
    cp, sp = math.cos(state[5]), math.sin(state[5])
    return (sf * st * cp - cf * sp) * c_ned[0] + (sf * st * sp + cf * cp) * c_ned[1]


@dataclass(frozen=True)
class SensorNoise:
    """Gaussian noise standard deviations and constant biases, per state, SI (seeded)."""

    std: tuple[float, ...] = (0.0,) * 12
    bias: tuple[float, ...] = (0.0,) * 12
    seed: int = 0

    @property
    def active(self) -> bool:
        return any(self.std) or any(self.bias)


@dataclass(frozen=True)
class PlantOptions:
    substeps: int = 1
    rudder_disturbance_amp_rad: float = 0.0  # added to delta_r at the hull
    rudder_disturbance_freq_hz: float = 0.1  # 0.2 sin(0.2 pi t): 0.1 Hz
    noise: SensorNoise = field(default_factory=SensorNoise)
    actuator_dynamics: bool = True
    current: CurrentOptions = field(default_factory=CurrentOptions)
    # vehicle parameters changed from the plant's table (name, value), SI (a campaign's draw)
    vehicle: tuple[tuple[str, float], ...] = ()
    fin_bias_rad: tuple[float, float] = (0.0, 0.0)  # (delta_s, delta_r) servo zero offsets


class Plant:
    """The vehicle: hull state ``state`` (12 values, NED and body frame, SI, radians), the
    actuators' outputs ``actuators`` and the latest command ``cmd``, at sim time ``t_s``.
    ``initial_state`` (default at rest at the origin), ``params`` (default the tables),
    ``options`` (substeps, disturbance, sensor noise, actuator dynamics). No I/O, no clock:
    the caller advances it (the module docstring says how)."""

    def __init__(self, initial_state: np.ndarray | None = None,
                 params: VehicleParams | None = None,
                 options: PlantOptions | None = None) -> None:
        self.options = options or PlantOptions()
        self.params = params or default_params()
        if self.options.vehicle:
            self.params = self.params.replace(**dict(self.options.vehicle))
        self._rhs = rhs_for(self.params)
        self.state = [0.0] * 12 if initial_state is None else [float(x) for x in initial_state]
        if len(self.state) != 12 or not all(map(math.isfinite, self.state)):
            raise ValueError("initial state must be 12 finite values")
        self.actuators = ActuatorOutputs()
        self.cmd = ActuatorCommand()
        self.t_s = 0.0
        self._rng = np.random.default_rng(self.options.noise.seed)
        cur = self.options.current
        self.current = CurrentProcess(cur) if cur.active else None
        self._rhs_current = rhs_current_for(self.params) if cur.active else None
        self._current_log: list[tuple[float, float, float]] = []

    def command(self, cmd: ActuatorCommand) -> None:
        bs, br = self.options.fin_bias_rad
        if bs or br:  # servo zero offsets: the servo aims at command + bias, within its limit
            cmd = dataclasses.replace(
                cmd, upper_rudder_rad=cmd.upper_rudder_rad + br,
                lower_rudder_rad=cmd.lower_rudder_rad + br,
                port_stern_rad=cmd.port_stern_rad + bs, stbd_stern_rad=cmd.stbd_stern_rad + bs)
        self.cmd = cmd

    def gamma(self) -> tuple[float, float, float, float]:
        """Gamma of (3.72) the hull feels now (actuator outputs plus the rudder disturbance)."""
        return self.gamma_of(self.actuators, self.t_s)

    def gamma_of(self, actuators: ActuatorOutputs, t_s: float) -> tuple[float, float, float, float]:
        """Gamma of (3.72) of actuator outputs ``actuators`` at sim time ``t_s`` (the rudder
        disturbance added): :meth:`gamma` of an earlier moment, from what it was then."""
        x_prop, k_prop, ds, dr = actuators.gamma()
        o = self.options
        if o.rudder_disturbance_amp_rad:
            dr += o.rudder_disturbance_amp_rad * math.sin(
                2.0 * math.pi * o.rudder_disturbance_freq_hz * t_s)
        return (x_prop, k_prop, ds, dr)

    def advance(self, dt: float) -> None:
        n = self.options.substeps
        h = dt / n
        rhs = self._rhs
        if self.current is not None:
            c = self.current.ned()
            self._current_log.append(c)
            f = self._rhs_current

            def rhs(s, g, f=f, c=c):
                return f(s, g, c)
        for _ in range(n):
            if self.options.actuator_dynamics:
                self.actuators = actuators_step(self.actuators, self.cmd, h, self.params)
            else:
                self.actuators = actuators_follow(self.actuators, self.cmd)
            self.state = rk4_step(rhs, self.state, list(self.gamma()), h)
            self.t_s += h
        if self.current is not None:
            self.current.step(dt)

    def current_ned(self) -> tuple[float, float, float]:
        """The ocean current (NED, m/s) the next ``advance`` holds; zero without one."""
        return self.current.ned() if self.current is not None else (0.0, 0.0, 0.0)

    def current_history(self, n: int | None = None) -> np.ndarray | None:
        """(ticks, 3) the NED current each ``advance`` held (the first ``n``); None without a
        current."""
        if self.current is None:
            return None
        return np.array(self._current_log[:n], dtype=float).reshape(-1, 3)

    def sensors(self) -> list[float]:
        """The sensed state: true state plus bias plus seeded Gaussian noise; psi wrapped. In
        a current the sway v is sensed through the water (v_r = v - v_c, a DVL's water track:
        the hydrodynamic sway the heading laws' model (6.8) is written in; docs/montecarlo.md);
        the other states as before."""
        s = list(self.state)
        nz = self.options.noise
        if nz.active:
            noise = self._rng.normal(size=12) * np.asarray(nz.std)
            s = [a + b + c for a, b, c in zip(s, nz.bias, noise.tolist())]
        s[5] = (s[5] + math.pi) % (2.0 * math.pi) - math.pi
        if self.current is not None:
            s[7] = s[7] - current_sway(self.state, self.current.ned())
        return s
