"""Helpers every controller shares (mirrored by firmware_c/src/control/ap_common.h).

Conventions of every controller unit in this package (STYLE.md habit 2):

* ``Params`` (frozen), ``State`` (mutable, explicit: integrators, last output, counters),
  ``Input`` and ``Output`` (frozen) dataclasses;
* ``init(params) -> State``, ``reset(state)``, ``step(params, state, inp, dt) -> Output``;
* ``dt`` is an argument, never stored; nothing reads a clock;
* every output is saturated at the actuator limit in ``Params`` and says so (``saturated``);
  integrators do not wind up while the output is saturated in the direction of the error,
  nor while the *measured* actuator cannot follow in that direction (``limited_up`` /
  ``limited_down`` of the Input, from :func:`actuator_limited`: PX4's saturation status,
  ArduPilot's limit flags, here from the actuator feedback);
* a non-finite input (or ``dt``) changes no state but ``nan_count`` and returns the last good
  output (zero before the first good step);
* sin, cos and tanh are :mod:`autopilot.controllers.detmath`'s, never libm's, so that the
  outputs for given inputs are the same bits on every CPU (docs/numerics.md).
"""

from __future__ import annotations

import math

TWO_PI = 2.0 * math.pi


def sat(x: float, lo: float, hi: float) -> float:
    """Clamp ``x`` to [lo, hi]."""
    return lo if x < lo else hi if x > hi else x


def sat_sym(x: float, limit: float) -> float:
    return sat(x, -limit, limit)


def wrap_pi(angle: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (angle + math.pi) % TWO_PI - math.pi


def finite(*values: float) -> bool:
    """True when every value is a finite float."""
    for v in values:
        if not math.isfinite(v):
            return False
    return True


def actuator_limited(measured: float, commanded: float, lo: float, hi: float,
                     lag_max: float) -> tuple[bool, bool]:
    """(up, down): the measured actuator cannot move its output further up (down) by
    ``lag_max``: it is within ``lag_max`` of its limit ``hi`` (``lo``), or it trails the
    ``commanded`` value it follows by more than ``lag_max`` from below (above), as a rate-limited
    fin, a lagging thruster or one weaker than its limit does. Non-finite ``measured`` (no
    feedback): (False, False). Comparisons: ``measured >= hi - lag_max``,
    ``commanded - measured > lag_max`` and their mirror images."""
    if not math.isfinite(measured):
        return False, False
    lag = commanded - measured
    return (measured >= hi - lag_max or lag > lag_max,
            measured <= lo + lag_max or lag < -lag_max)


def integrate_clamped(integ: float, err: float, dt: float, saturated_high: bool,
                      saturated_low: bool, gain_sign: float) -> float:
    """Conditional integration (anti-windup): add ``err * dt`` unless the output is saturated
    and the integrator would push it further into saturation. ``gain_sign`` is the sign of
    d(output)/d(integrator)."""
    push = gain_sign * err
    if (saturated_high and push > 0.0) or (saturated_low and push < 0.0):
        return integ
    return integ + err * dt
