"""Waypoint following: lookahead-based line-of-sight (LOS) guidance for heading, the depth of
the target waypoint for depth (Fossen 2011, *Handbook of Marine Craft Hydrodynamics and Motion
Control*, Ch. 10: the lookahead-based LOS steering law and the circle of acceptance), mirrored
by firmware_c/src/ap_guidance.c (bit for bit in the double build).

A leg runs from p0 = (x0, y0) (the waypoint reached last, or the position at the first step)
to the target p1 = (x_k, y_k) of ``wp_*[leg]``, all in the plant's NED frame (m). With the
leg's direction alpha = atan2(y1 - y0, x1 - x0) and the cross-track error

    e = -(x - x0) sin(alpha) + (y - y0) cos(alpha)

the desired heading is the path angle plus the lookahead steering law

    psi_d = alpha + atan(-e / Delta)

wrapped to [-pi, pi), Delta = ``lookahead_m``: a short lookahead turns hard onto the line, a
long one slowly. The target is reached inside the circle of acceptance

    (x_k - x)^2 + (y_k - y)^2 <= R^2

R = ``wp_radius_m[k]`` (0: the mission's ``radius_m``). A waypoint with a hold time
``wp_hold_s[k]`` > 0 is loitered at once reached (MAV_CMD_NAV_LOITER_TIME, NAV_WAYPOINT's
param1): the depth stays the waypoint's, the heading the last one inside its circle of
acceptance and straight at the waypoint outside it, while ``held_s`` (the sum of the steps'
``dt`` since the arrival) is below the hold time; the step it reaches it, the next leg
starts. Otherwise the next leg starts at the step of arrival, at the waypoint. A leg of zero
length (the first step on top of p0) steers straight at the target. After the last waypoint
the unit holds the heading and depth it gave last (``done``). The depth reference is the
target's z (down positive). Speed is not the unit's (the mission's DO_CHANGE_SPEED).

Unit conventions as :mod:`autopilot.controllers.common` (Params, State, Input, Output; ``dt``
an argument, checked finite, the hold's clock; non-finite input counted, the last output
kept, nothing held). atan, atan2 and sqrt are this module's, from + - * / and comparisons
(fdlibm's atan; Newton's square root from above), so that Python and C give the same bits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.controllers.common import finite

__all__ = ["GuidanceInput", "GuidanceOutput", "GuidanceParams", "GuidanceState", "WP_MAX",
           "atan", "atan2", "init", "params_for", "radius_of", "reset", "sqrt", "step"]

WP_MAX = 64  #: waypoints a mission may hold (AP_GUIDANCE_WP_MAX)
PI = 3.14159265358979311600e+00
HALF_PI = 1.57079632679489655800e+00
TWO_PI = 6.28318530717958623200e+00

_ATANHI = (4.63647609000806093515e-01, 7.85398163397448278999e-01,
           9.82793723247329054082e-01, 1.57079632679489655800e+00)
_ATANLO = (2.26987774529616870924e-17, 3.06161699786838301793e-17,
           1.39033110312309984516e-17, 6.12323399573676603587e-17)
_AT = (3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01,
       -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02,
       6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02,
       -3.65315727442169155270e-02, 1.62858201153657823623e-02)


def atan(x: float) -> float:
    """atan(x) for finite x (fdlibm s_atan.c without its bit tests: the same ranges by
    comparison), within an ulp or two of the true value."""
    neg = x < 0.0
    ax = -x if neg else x
    if ax >= 7.378697629483821e19:  # 2^66
        z = _ATANHI[3] + _ATANLO[3]
        return -z if neg else z
    k = -1
    if ax < 0.4375:
        if ax < 1.862645149230957e-09:  # 2^-29
            return x
    elif ax < 1.1875:
        if ax < 0.6875:
            k, ax = 0, (2.0 * ax - 1.0) / (2.0 + ax)
        else:
            k, ax = 1, (ax - 1.0) / (ax + 1.0)
    elif ax < 2.4375:
        k, ax = 2, (ax - 1.5) / (1.0 + 1.5 * ax)
    else:
        k, ax = 3, -1.0 / ax
    z = ax * ax
    w = z * z
    s1 = z * (_AT[0] + w * (_AT[2] + w * (_AT[4] + w * (_AT[6] + w * (_AT[8] + w * _AT[10])))))
    s2 = w * (_AT[1] + w * (_AT[3] + w * (_AT[5] + w * (_AT[7] + w * _AT[9]))))
    if k < 0:
        z = ax - ax * (s1 + s2)
    else:
        z = _ATANHI[k] - ((ax * (s1 + s2) - _ATANLO[k]) - ax)
    return -z if neg else z


def atan2(y: float, x: float) -> float:
    """The angle of (x, y) in [-pi, pi] for finite x, y (0 for the origin)."""
    if x == 0.0 and y == 0.0:
        return 0.0
    if abs(y) <= abs(x):
        a = atan(y / x)
        if x < 0.0:
            a = a + PI if y >= 0.0 else a - PI
        return a
    a = HALF_PI - atan(x / y)
    return a if y > 0.0 else a - PI


def sqrt(v: float) -> float:
    """sqrt(v) for finite v >= 0: Newton's iteration from above until it stops decreasing."""
    if v <= 0.0:
        return 0.0
    y = v if v > 1.0 else 1.0
    for _ in range(200):
        n = 0.5 * (y + v / y)
        if n >= y:
            break
        y = n
    return y


@dataclass(frozen=True, slots=True)
class GuidanceParams:
    lookahead_m: float  # Delta, the lookahead distance
    radius_m: float  # R, the circle of acceptance
    wp_x: tuple[float, ...]  # north, m
    wp_y: tuple[float, ...]  # east, m
    wp_z: tuple[float, ...]  # depth (down), m
    wp_hold_s: tuple[float, ...] = ()  # loiter this long once reached, s (0: none)
    wp_radius_m: tuple[float, ...] = ()  # the circle of acceptance, m (0: radius_m)

    @property
    def n_wp(self) -> int:
        return len(self.wp_x)


def params_for(lookahead_m: float, radius_m: float,
               waypoints: list[tuple[float, float, float]],
               hold_s: list[float] | None = None,
               radii_m: list[float] | None = None) -> GuidanceParams:
    """Params of ``waypoints`` (x north, y east, z depth), checked: 1..WP_MAX finite points,
    lookahead and radius > 0; per waypoint a hold time (``hold_s``, default 0) and an
    acceptance radius (``radii_m``, default 0 = ``radius_m``), finite and >= 0."""
    n = len(waypoints)
    if not 0 < n <= WP_MAX:
        raise ValueError(f"1 to {WP_MAX} waypoints, got {n}")
    if not (finite(lookahead_m, radius_m) and lookahead_m > 0.0 and radius_m > 0.0):
        raise ValueError("lookahead and acceptance radius must be finite and > 0")
    if not all(finite(*p) for p in waypoints):
        raise ValueError("a waypoint is not finite")
    holds = [0.0] * n if hold_s is None else [float(h) for h in hold_s]
    radii = [0.0] * n if radii_m is None else [float(r) for r in radii_m]
    if len(holds) != n or len(radii) != n:
        raise ValueError("one hold time and one acceptance radius per waypoint")
    if not all(finite(v) and v >= 0.0 for v in (*holds, *radii)):
        raise ValueError("hold times and acceptance radii must be finite and >= 0")
    return GuidanceParams(float(lookahead_m), float(radius_m),
                          tuple(float(p[0]) for p in waypoints),
                          tuple(float(p[1]) for p in waypoints),
                          tuple(float(p[2]) for p in waypoints), tuple(holds), tuple(radii))


@dataclass(frozen=True, slots=True)
class GuidanceInput:
    x: float  # north, m
    y: float  # east, m


@dataclass(frozen=True, slots=True)
class GuidanceOutput:
    psi_d: float  # rad, [-pi, pi)
    depth_d: float  # m
    leg: int  # the target's index (n_wp when done)
    reached: int  # the index of the waypoint reached at this step, else -1
    e_m: float  # cross-track error e
    done: bool
    holding: bool = False  # loitering at the target (its hold time not over)


@dataclass(slots=True)
class GuidanceState:
    leg: int = 0
    x0: float = 0.0
    y0: float = 0.0
    started: bool = False
    psi_d: float = 0.0
    depth_d: float = 0.0
    nan_count: int = 0
    holding: bool = False  # reached wp[leg], its hold time running
    held_s: float = 0.0  # the time held so far, s


def init(params: GuidanceParams) -> GuidanceState:
    return GuidanceState(depth_d=params.wp_z[0])


def reset(state: GuidanceState) -> None:
    """Back to the first waypoint; the next step starts the first leg where the vehicle is."""
    state.leg, state.x0, state.y0, state.started = 0, 0.0, 0.0, False
    state.holding, state.held_s = False, 0.0


def radius_of(params: GuidanceParams, k: int) -> float:
    """Waypoint ``k``'s circle of acceptance, m (its own, or the mission's for 0)."""
    r = params.wp_radius_m[k] if params.wp_radius_m else 0.0
    return r if r > 0.0 else params.radius_m


def step(params: GuidanceParams, state: GuidanceState, inp: GuidanceInput,
         dt: float) -> GuidanceOutput:
    n = params.n_wp
    if not finite(inp.x, inp.y, dt):
        state.nan_count += 1
        return GuidanceOutput(state.psi_d, state.depth_d, state.leg, -1, 0.0, state.leg >= n,
                              state.holding)
    x, y = inp.x, inp.y
    if not state.started:
        state.x0, state.y0, state.started = x, y, True
    reached = -1
    advance = False
    if state.leg < n:
        k = state.leg
        dx, dy = params.wp_x[k] - x, params.wp_y[k] - y
        r = radius_of(params, k)
        inside = dx * dx + dy * dy <= r * r
        hold = params.wp_hold_s[k] if params.wp_hold_s else 0.0
        if state.holding:
            state.held_s += dt
            advance = state.held_s >= hold
        elif inside:
            reached = k
            if hold > 0.0:
                state.holding, state.held_s = True, 0.0
            else:
                advance = True
        if advance:
            state.holding, state.held_s = False, 0.0
            state.x0, state.y0 = params.wp_x[k], params.wp_y[k]
            state.leg += 1
        elif state.holding:  # loiter: the last heading inside the circle, at it outside
            if not inside:
                state.psi_d = atan2(dy, dx)
            state.depth_d = params.wp_z[k]
            return GuidanceOutput(state.psi_d, state.depth_d, k, reached, 0.0, False, True)
    if state.leg >= n:
        state.depth_d = params.wp_z[n - 1]
        return GuidanceOutput(state.psi_d, state.depth_d, state.leg, reached, 0.0, True)
    tx, ty = params.wp_x[state.leg], params.wp_y[state.leg]
    lx, ly = tx - state.x0, ty - state.y0
    l2 = lx * lx + ly * ly
    if l2 <= 1e-12:  # a leg of no length: straight at the target
        alpha, e = atan2(ty - y, tx - x), 0.0
    else:
        alpha = atan2(ly, lx)
        e = (-(x - state.x0) * ly + (y - state.y0) * lx) / sqrt(l2)
    psi = alpha + atan(-e / params.lookahead_m)
    if psi >= PI:
        psi -= TWO_PI
    elif psi < -PI:
        psi += TWO_PI
    state.psi_d, state.depth_d = psi, params.wp_z[state.leg]
    return GuidanceOutput(psi, state.depth_d, state.leg, reached, e, False)


def _check_pi() -> None:  # the constants are the doubles nearest pi, pi/2, 2 pi
    assert (PI, HALF_PI, TWO_PI) == (math.pi, math.pi / 2, 2 * math.pi)


_check_pi()
