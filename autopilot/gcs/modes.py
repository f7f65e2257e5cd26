"""Flight modes as ground stations name them: ArduSub's numbering, and the HEARTBEAT.

The vehicle announces itself as ArduSub does (MAV_TYPE_SUBMARINE, MAV_AUTOPILOT_ARDUPILOTMEGA,
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode = the ArduSub mode number), so that MAVProxy,
QGroundControl and pymavlink's ``mavutil.mode_mapping_sub`` name its modes. The mapping of this
autopilot's modes onto ArduSub's (documented in README.md, "Ground station"):

=====================================  ============  ============================================
this autopilot                         ArduSub mode  notes
=====================================  ============  ============================================
the mission (``[[references]]``)       AUTO 3        the scenario's schedule, or an uploaded one
depth and heading hold                 ALT_HOLD 2    holds the depth and heading of mode entry
manual (MANUAL_CONTROL)                MANUAL 19     x thrust, r rudder, z stern plane
failsafe, abort, GCS or pilot loss     SURFACE 9     fins neutral (or FS_SURF_PITCH), FS_SURF_THR
=====================================  ============  ============================================

STABILIZE 0, ACRO 1, GUIDED 4, CIRCLE 7, POSHOLD 16 are not flown (a set is DENIED).
"""

from __future__ import annotations

import enum

from protocol.generated import mavlink_tork as mavlink

__all__ = ["FlightMode", "NAMES", "heartbeat", "system_status"]


class FlightMode(enum.IntEnum):
    """The ArduSub custom_mode numbers this autopilot flies."""
    ALT_HOLD = 2
    AUTO = 3
    SURFACE = 9
    MANUAL = 19


#: every ArduSub mode name by number (as pymavlink's mode_mapping_sub), flown or not
NAMES = {0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED", 7: "CIRCLE",
         9: "SURFACE", 16: "POSHOLD", 19: "MANUAL"}


def system_status(armed: bool, failsafe: bool, finished: bool = False) -> int:
    """MAV_STATE: CRITICAL in a failsafe, ACTIVE armed, STANDBY disarmed, POWEROFF at the end."""
    if finished:
        return mavlink.MAV_STATE_POWEROFF
    if failsafe:
        return mavlink.MAV_STATE_CRITICAL
    return mavlink.MAV_STATE_ACTIVE if armed else mavlink.MAV_STATE_STANDBY


def heartbeat(mode: FlightMode, armed: bool, failsafe: bool = False, finished: bool = False,
              hil: bool = True) -> mavlink.MAVLink_heartbeat_message:
    """The vehicle's HEARTBEAT (ArduSub numbering; HIL flag: the plant is simulated)."""
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
    if armed:
        base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    if mode is FlightMode.AUTO:
        base |= mavlink.MAV_MODE_FLAG_AUTO_ENABLED | mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
    if mode is FlightMode.MANUAL:
        base |= mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    if hil:
        base |= mavlink.MAV_MODE_FLAG_HIL_ENABLED
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base, int(mode),
        system_status(armed, failsafe, finished), 3)
