"""The ground-station messages of the MAVLink link (HEARTBEAT, ATTITUDE, LOCAL_POSITION_NED,
SCALED_PRESSURE, SERVO_OUTPUT_RAW, STATUSTEXT), packed by pymavlink, with their mappings: the
hydrostatic pressure and the PWM scaling of fins and thruster (protocol/README.md section 2)."""

from __future__ import annotations

import math

from protocol.errors import ProtocolError
from protocol.generated import mavlink_tork as mavlink
from protocol.geometry import body_to_ned
from protocol.mavlink.values import f32, finite, i16, int_in, usec
from protocol.messages import ApMode, FinCommand, FinFeedback, PlantSample
from protocol.numbers import round_half_away

__all__ = ["FIN_PWM_FULL_SCALE_RAD", "G_M_S2", "PWM_HALF_RANGE_US", "PWM_NEUTRAL_US",
           "P_ATM_PA", "RHO_WATER_KG_M3", "THRUSTER_PWM_FULL_SCALE_N", "fin_pwm_us",
           "heartbeat", "pressure_pa", "statustext", "telemetry", "thruster_pwm_us"]

# SCALED_PRESSURE: p = P_ATM + rho * G * depth (hydrostatic, incompressible sea water)
RHO_WATER_KG_M3 = 1030.0  # Table 3.1 rho_f: the default when the caller passes no density
G_M_S2 = 9.80665          # standard gravity
P_ATM_PA = 101_325.0      # standard atmosphere at the surface

# SERVO_OUTPUT_RAW: 1500 us neutral, +-500 us at the CAN wire's full scale (a GCS can show
# any value the bus can carry): fins +-40 deg, thrust +-64 N
FIN_PWM_FULL_SCALE_RAD = math.radians(40.0)
THRUSTER_PWM_FULL_SCALE_N = 64.0
PWM_NEUTRAL_US = 1500
PWM_HALF_RANGE_US = 500


def pressure_pa(depth_m: float, rho_kg_m3: float = RHO_WATER_KG_M3) -> float:
    """Absolute pressure at ``depth_m``: P_ATM + rho * G * depth (Pa)."""
    return P_ATM_PA + rho_kg_m3 * G_M_S2 * depth_m


def _pwm(value: float, full_scale: float, what: str) -> int:
    v = finite(what, value)
    if abs(v) > full_scale * (1 + 1e-12):
        raise ProtocolError(f"{what}: {value!r} beyond the PWM full scale +-{full_scale:g}")
    return PWM_NEUTRAL_US + round_half_away(PWM_HALF_RANGE_US * v / full_scale)


def fin_pwm_us(angle_rad: float) -> int:
    """SERVO_OUTPUT_RAW of a fin: 1500 + 500 * angle / 40 deg (us); beyond +-40 deg raises."""
    return _pwm(angle_rad, FIN_PWM_FULL_SCALE_RAD, "fin angle")


def thruster_pwm_us(x_prop_n: float) -> int:
    """SERVO_OUTPUT_RAW of the thruster: 1500 + 500 * X_prop / 64 N (us); beyond raises."""
    return _pwm(x_prop_n, THRUSTER_PWM_FULL_SCALE_N, "X_prop")


def heartbeat(mav: mavlink.MAVLink, mode: ApMode, hil: bool = True) -> mavlink.MAVLink_message:
    """HEARTBEAT: MAV_TYPE_SUBMARINE, MAV_AUTOPILOT_GENERIC, custom_mode = ApMode."""
    mode = ApMode(mode)
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if mode is ApMode.RUNNING:
        base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    if hil:
        base |= mavlink.MAV_MODE_FLAG_HIL_ENABLED
    state = {ApMode.INIT: mavlink.MAV_STATE_BOOT, ApMode.RUNNING: mavlink.MAV_STATE_ACTIVE,
             ApMode.FAILSAFE: mavlink.MAV_STATE_CRITICAL,
             ApMode.STOPPED: mavlink.MAV_STATE_STANDBY}[mode]
    return mav.heartbeat_encode(mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_GENERIC, base,
                                int(mode), state)


def telemetry(mav: mavlink.MAVLink, s: PlantSample, fins: FinCommand | FinFeedback,
              x_prop_n: float, temperature_c: float = 15.0,
              rho_kg_m3: float = RHO_WATER_KG_M3) -> list[mavlink.MAVLink_message]:
    """ATTITUDE, LOCAL_POSITION_NED, SCALED_PRESSURE and SERVO_OUTPUT_RAW of one sample.

    time_boot_ms / time_usec are the sample's sim time (SERVO_OUTPUT_RAW's time_usec is a
    uint32 of microseconds: it wraps every 2^32 us, 71.6 min; time_boot_ms carries 49.7 days).
    Servo 1..4 = upper rudder, lower rudder, port stern, starboard stern; servo 5 = thruster;
    6..8 = 0 (unused)."""
    t_us = usec("tick.sim_time_s", s.tick.sim_time_s)
    t_ms = int_in("time_boot_ms", t_us // 1000, 0, 2**32 - 1)
    a, r = s.attitude, s.rates
    n, e, d = body_to_ned(a, s.velocity)
    depth = f32("depth_m", s.depth.depth_m)
    p = pressure_pa(depth, rho_kg_m3)
    att = mav.attitude_encode(t_ms, f32("phi", a.phi_rad), f32("theta", a.theta_rad),
                              f32("psi", a.psi_rad), f32("p", r.p_rad_s),
                              f32("q", r.q_rad_s), f32("r", r.r_rad_s))
    pos = mav.local_position_ned_encode(t_ms, f32("x_m", s.position.x_m),
                                        f32("y_m", s.position.y_m), depth,
                                        f32("vn", n), f32("ve", e), f32("vd", d))
    pres = mav.scaled_pressure_encode(
        t_ms, f32("press_abs", p / 100.0), f32("press_diff", (p - P_ATM_PA) / 100.0),
        i16("temperature", temperature_c, 100.0))
    servo = mav.servo_output_raw_encode(
        t_us % 2**32, 0,  # uint32 us: wraps every 71.6 min, as MAVLink's 32-bit stamps do
        fin_pwm_us(fins.upper_rudder_rad), fin_pwm_us(fins.lower_rudder_rad),
        fin_pwm_us(fins.port_stern_rad), fin_pwm_us(fins.stbd_stern_rad),
        thruster_pwm_us(x_prop_n), 0, 0, 0)
    return [att, pos, pres, servo]


def statustext(mav: mavlink.MAVLink, text: str,
               severity: int = mavlink.MAV_SEVERITY_INFO) -> mavlink.MAVLink_message:
    """STATUSTEXT: ASCII text of at most 50 characters (longer raises, it is not split)."""
    if not isinstance(text, str) or not text.isascii() or len(text) > 50:
        raise ProtocolError(f"STATUSTEXT takes ASCII text of <= 50 chars, got {text!r}")
    sev = int_in("severity", severity, mavlink.MAV_SEVERITY_EMERGENCY, mavlink.MAV_SEVERITY_DEBUG)
    return mav.statustext_encode(sev, text.encode("ascii"))
