"""Actuator models, pure functions beside the model: fin servos and the thruster.

The thesis gives no actuator limits or dynamics (NOTES.md); the values live in the parameter
file's ``[actuators]`` table with their reasons. Each function takes the actuator's present
output, its command and ``dt`` and returns the next output; none holds state.

* Fin servo: the output follows the command at most at ``fin_rate_max_rad_s`` and never leaves
  +-``fin_max_rad`` (a command beyond the limit drives the fin to the limit and holds it there).
* Thruster and roll actuator: first-order lag ``tau`` toward the command clipped to the limits,
  discretized exactly for a command held over ``dt`` (y += (1 - exp(-dt/tau)) (u - y)).

Non-finite commands are not the actuators' business: the bus layer rejects them before they get
here. As a last line, a non-finite command holds the present output.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from plant_server.params import VehicleParams
from protocol.mixer import mix_angles, unmix_angles


def clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def fin_servo_step(delta_rad: float, cmd_rad: float, dt: float, fin_max_rad: float,
                   rate_max_rad_s: float) -> float:
    """Next fin angle: saturate the command, then move toward it at most ``rate * dt``."""
    if not math.isfinite(cmd_rad):
        return delta_rad
    target = clip(cmd_rad, -fin_max_rad, fin_max_rad)
    max_move = rate_max_rad_s * dt
    return clip(delta_rad + clip(target - delta_rad, -max_move, max_move),
                -fin_max_rad, fin_max_rad)


def lag_step(y: float, cmd: float, dt: float, tau_s: float, lo: float, hi: float) -> float:
    """Next output of a first-order lag with time constant ``tau_s`` and output limits."""
    if not math.isfinite(cmd):
        return y
    alpha = -math.expm1(-dt / tau_s)
    return clip(y + alpha * (clip(cmd, lo, hi) - y), lo, hi)


@dataclass(frozen=True, slots=True)
class _Channels:
    """The six actuator channels: four fins (rad) and propulsion (N, N m)."""

    upper_rudder_rad: float = 0.0
    lower_rudder_rad: float = 0.0
    port_stern_rad: float = 0.0
    stbd_stern_rad: float = 0.0
    x_prop_n: float = 0.0
    k_prop_nm: float = 0.0


@dataclass(frozen=True, slots=True)
class ActuatorOutputs(_Channels):
    """What the actuators deliver now: four fins (rad) and propulsion (N, N m). (The state a
    node reports, OK / TIMEOUT_NEUTRAL / FAULT, is :class:`protocol.messages.ActuatorState`.)"""

    def gamma(self) -> tuple[float, float, float, float]:
        """Gamma of (3.72) seen by the hull: [X_prop, K_prop, delta_s, delta_r], the paired
        deflections unmixed from the four fins (:func:`protocol.mixer.unmix_angles`)."""
        dr, ds = unmix_angles(self.upper_rudder_rad, self.lower_rudder_rad,
                              self.port_stern_rad, self.stbd_stern_rad)
        return (self.x_prop_n, self.k_prop_nm, ds, dr)


@dataclass(frozen=True, slots=True)
class ActuatorCommand(_Channels):
    """What the actuators are told: the same six channels as :class:`ActuatorOutputs`."""

    @staticmethod
    def from_gamma(x_prop_n: float, k_prop_nm: float, delta_s_rad: float,
                   delta_r_rad: float) -> ActuatorCommand:
        """Both fins of a pair get the paired deflection (:func:`protocol.mixer.mix_angles`;
        a non-finite one the servos hold against)."""
        return ActuatorCommand(*mix_angles(delta_r_rad, delta_s_rad), x_prop_n, k_prop_nm)


NEUTRAL = ActuatorCommand()


def actuators_step(state: ActuatorOutputs, cmd: ActuatorCommand, dt: float,
                   p: VehicleParams) -> ActuatorOutputs:
    """Advance all actuators by ``dt`` toward ``cmd``."""
    fmax, rate = p.fin_max_rad, p.fin_rate_max_rad_s
    return ActuatorOutputs(
        fin_servo_step(state.upper_rudder_rad, cmd.upper_rudder_rad, dt, fmax, rate),
        fin_servo_step(state.lower_rudder_rad, cmd.lower_rudder_rad, dt, fmax, rate),
        fin_servo_step(state.port_stern_rad, cmd.port_stern_rad, dt, fmax, rate),
        fin_servo_step(state.stbd_stern_rad, cmd.stbd_stern_rad, dt, fmax, rate),
        lag_step(state.x_prop_n, cmd.x_prop_n, dt, p.thrust_tau_s, p.x_prop_min_n,
                 p.x_prop_max_n),
        lag_step(state.k_prop_nm, cmd.k_prop_nm, dt, p.k_prop_tau_s, -p.k_prop_max_nm,
                 p.k_prop_max_nm),
    )


def actuators_follow(state: ActuatorOutputs, cmd: ActuatorCommand) -> ActuatorOutputs:
    """Ideal actuators (no dynamics): every output is its command, a non-finite command holds
    the present output."""
    fin = math.isfinite
    return ActuatorOutputs(*(c if fin(c) else y for c, y in zip(
        (cmd.upper_rudder_rad, cmd.lower_rudder_rad, cmd.port_stern_rad, cmd.stbd_stern_rad,
         cmd.x_prop_n, cmd.k_prop_nm),
        (state.upper_rudder_rad, state.lower_rudder_rad, state.port_stern_rad,
         state.stbd_stern_rad, state.x_prop_n, state.k_prop_nm), strict=True)))
