"""The telemetry a ground station shows, built from one view of the vehicle.

GLOBAL_POSITION_INT (the home position of :mod:`autopilot.gcs.settings` plus the NED
position), SYS_STATUS (sensor health from the freshness of the sensor frames), VFR_HUD,
AUTOPILOT_VERSION, MISSION_CURRENT (the schedule's segment), NAMED_VALUE_FLOAT (the controller
errors), and the HIL link's ground-station set (ATTITUDE, LOCAL_POSITION_NED, SCALED_PRESSURE,
SERVO_OUTPUT_RAW: :func:`protocol.mavlink.gcs.telemetry`). Time: ``time_boot_ms`` is the sim
time. Units at this edge are MAVLink's (degE7, mm, cm/s, cdeg).
"""

from __future__ import annotations

import math

from autopilot import guidance
from autopilot.controllers import detmath
from autopilot.gcs.settings import GcsConfig
from autopilot.gcs.vehicle import Vehicle
from protocol.errors import ProtocolError
from protocol.generated import mavlink_tork as mavlink
from protocol.geometry import body_to_ned
from protocol.mavlink import gcs as hil_gcs
from protocol.messages import (
    Attitude,
    BodyVelocity,
    Depth,
    PlantSample,
    Position,
    Rates,
    Tick,
)
from protocol.mixer import mix

__all__ = ["EARTH_RADIUS_M", "SENSORS", "VERSION", "autopilot_version", "global_position",
           "messages", "named_values", "sys_status", "vfr_hud"]

EARTH_RADIUS_M = 6_378_137.0  # WGS-84 equatorial radius
VERSION = (0 << 24) | (9 << 16) | (0 << 8) | 255  # 0.9.0, FIRMWARE_VERSION_TYPE_OFFICIAL
SENSORS = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
           | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
           | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS)
CAPABILITIES = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT)


def _ms(t_s: float) -> int:
    return max(0, min(2**32 - 1, int(t_s * 1000.0)))


def _clamp(v: float, lo: int, hi: int) -> int:
    return max(lo, min(hi, int(round(v)))) if math.isfinite(v) else 0


def _ned_velocity(st: list[float]) -> tuple[float, float, float]:
    return body_to_ned(Attitude(st[3], st[4], st[5]), BodyVelocity(st[6], st[7], st[8]))


def global_position(t_s: float, st: list[float], home: GcsConfig
                    ) -> mavlink.MAVLink_global_position_int_message:
    """Home + NED position on the sphere (module docstring of :mod:`autopilot.gcs.settings`)."""
    x, y, z = st[0], st[1], st[2]
    lat0 = math.radians(home.home_lat_deg)
    lat = home.home_lat_deg + math.degrees(x / EARTH_RADIUS_M)
    lon = home.home_lon_deg + math.degrees(y / (EARTH_RADIUS_M * max(detmath.cos(lat0), 1e-6)))
    vn, ve, vd = _ned_velocity(st)
    hdg = math.degrees(st[5]) % 360.0
    return mavlink.MAVLink_global_position_int_message(
        _ms(t_s), _clamp(lat * 1e7, -900000000, 900000000),
        _clamp(lon * 1e7, -1800000000, 1800000000),
        _clamp((home.home_alt_m - z) * 1000.0, -2**31, 2**31 - 1),
        _clamp(-z * 1000.0, -2**31, 2**31 - 1), _clamp(vn * 100, -32768, 32767),
        _clamp(ve * 100, -32768, 32767), _clamp(vd * 100, -32768, 32767),
        _clamp(hdg * 100, 0, 35999))


def sys_status(sensors_fresh: bool, load: float = 0.0) -> mavlink.MAVLink_sys_status_message:
    """SYS_STATUS: sensors present and enabled; healthy while their frames are fresh."""
    health = SENSORS if sensors_fresh else mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    return mavlink.MAVLink_sys_status_message(SENSORS, SENSORS, health, _clamp(load * 1000, 0,
                                              1000), 65535, -1, -1, 0, 0, 0, 0, 0, 0, 0, 0, 0)


def vfr_hud(st: list[float], gamma, thrust_max_n: float) -> mavlink.MAVLink_vfr_hud_message:
    """VFR_HUD: speed through the water u, ground speed, heading, thrust %, -depth, climb."""
    vn, ve, vd = _ned_velocity(st)
    thr = 100.0 * gamma[0] / thrust_max_n if thrust_max_n > 0 else 0.0
    return mavlink.MAVLink_vfr_hud_message(
        float(st[6]), float(guidance.sqrt(vn * vn + ve * ve)),
        _clamp(math.degrees(st[5]) % 360.0, 0, 359),
        _clamp(thr, 0, 100), float(-st[2]), float(-vd))


def autopilot_version(sysid: int) -> mavlink.MAVLink_autopilot_version_message:
    return mavlink.MAVLink_autopilot_version_message(
        CAPABILITIES, VERSION, 0, 0, 0, b"tork\0\0\0\0", b"\0" * 8, b"\0" * 8, 0, 0,
        0x746F726B00000000 | sysid, b"\0" * 18)


def named_values(t_s: float, v: Vehicle) -> list:
    """NAMED_VALUE_FLOAT: the depth (m), heading (deg) and speed (m/s) errors, sigma."""
    st, tm = v.last_state, v.ap.telemetry
    ms = _ms(t_s)
    e_psi = math.degrees(math.remainder(tm.psi_ref - st[5], 2 * math.pi))
    out = [("DEPTH_ERR", tm.depth_ref - st[2]), ("HDG_ERR", e_psi), ("U_ERR", tm.u_ref - st[6]),
           ("SIGMA", tm.sigma)]
    return [mavlink.MAVLink_named_value_float_message(ms, n.encode(), float(x)) for n, x in out]


def mission_current(v: Vehicle) -> mavlink.MAVLink_mission_current_message:
    n = len(v.mission_items)
    seg = v.segment()
    seq = v.segment_seq[seg] if seg < len(v.segment_seq) else 0
    state = mavlink.MISSION_STATE_ACTIVE if v.armed else mavlink.MISSION_STATE_NOT_STARTED
    if not v.has_mission:
        state = mavlink.MISSION_STATE_NO_MISSION
    if v.mission_started and v.mission_time() >= v._mission.t_end_s:
        state = mavlink.MISSION_STATE_COMPLETE
    return mavlink.MAVLink_mission_current_message(seq, n, state, 0)


def hil_set(mav: mavlink.MAVLink, t_s: float, st: list[float], gamma) -> list:
    """ATTITUDE, LOCAL_POSITION_NED, SCALED_PRESSURE, SERVO_OUTPUT_RAW (empty on a bad value)."""
    x, y, z, phi, theta, psi, u, v, w, p, q, r = st
    s = PlantSample(Tick(0, t_s), Attitude(phi, theta, psi), Rates(p, q, r),
                    BodyVelocity(u, v, w), Depth(z), Position(x, y))
    try:
        return hil_gcs.telemetry(mav, s, mix(gamma[3], gamma[2]), gamma[0])
    except ProtocolError:
        return []


def messages(name: str, mav: mavlink.MAVLink, v: Vehicle, sensors_fresh: bool) -> list:
    """The stream ``name``'s messages now (empty without a finite state)."""
    st, t = v.last_state, v.last_t or 0.0
    if name == "SYS_STATUS":
        return [sys_status(sensors_fresh)]
    if st is None or not all(map(math.isfinite, st)):
        return []
    if name == "GLOBAL_POSITION_INT":
        return [global_position(t, st, v.gcs)]
    if name == "VFR_HUD":
        return [vfr_hud(st, v.last_gamma, v.gcs.manual_thrust_max_n)]
    if name == "MISSION_CURRENT":
        return [mission_current(v)]
    if name == "NAMED_VALUE_FLOAT":
        return named_values(t, v)
    if name == "HIL_SET":
        return hil_set(mav, t, st, v.last_gamma)
    raise KeyError(name)
