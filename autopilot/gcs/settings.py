"""The ground station's own parameters: the ``[gcs]`` table of a scenario.

Declared like the controllers' (:func:`autopilot.params.param`: GCS name <= 16 characters,
unit, range, default, source), checked when made, and served by the parameter protocol after
the controllers' table. They shape only what a ground station drives (arming, the GCS-loss and
pilot-input failsafes, manual control, the surfacing action, waypoint following
(:mod:`autopilot.guidance`), the home position): a run without
a ground station flies exactly as before.

Home position: the vehicle's NED origin (x north, y east, z down, the plant's frame) is placed
at (``home_lat_deg``, ``home_lon_deg``) with the sea surface at ``home_alt_m``;
GLOBAL_POSITION_INT is this origin plus the position on a sphere of radius 6 378 137 m (a flat
earth is exact to millimetres over a mission's few hundred metres). Default: 40.9 N, 29.1 E
(the Sea of Marmara), an implementation choice; set your own in ``[gcs]``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from autopilot.params import ConfigError, Param, check_fields, declared, param

__all__ = ["GcsConfig", "gcs_parameters", "parse_gcs"]

_C = "implementation choice"


@dataclass(frozen=True)
class GcsConfig:
    arm_at_start: bool = param(
        True, "GCS_ARM_START", "", None, None,
        f"{_C}: a scenario flies its mission as it always did; false waits for an arm command",
        "armed in AUTO at the first tick", in_flight=False)
    arm_wait_s: float = param(
        0.0, "GCS_ARM_WAIT", "s", 0.0, 18.0,
        f"{_C}: below the plant's 20 s start timeout (plant-server --start-timeout-s)",
        "lockstep, GCS_ARM_START off: the first tick waits this long for an arm "
        "(a mission uploaded and started by commands then flies from t = 0; 0: no wait)",
        in_flight=False)
    gcs_loss_s: float = param(
        5.0, "FS_GCS_TIMEOUT", "s", 0.0, 120.0,
        "ArduSub FS_GCS_ENABLE / FS_GCS_TIMEOUT (5 s)",
        "no GCS heartbeat this long, armed in MANUAL or ALT_HOLD: failsafe (0: off)")
    gcs_loss_action: str = param(
        "surface", "FS_GCS_ACTION", "", None, None,
        "ArduSub FS_GCS_ENABLE actions: disarm, or surface",
        "what a GCS loss does", choices=("surface", "disarm"))
    pilot_timeout_s: float = param(
        3.0, "FS_PILOT_TMO", "s", 0.1, 60.0, "ArduSub FS_PILOT_TIMEOUT (3 s)",
        "MANUAL without MANUAL_CONTROL this long: failsafe (surface)")
    surface_thrust_n: float = param(
        0.0, "FS_SURF_THR", "N", -20.0, 20.0,
        f"{_C}: zero, as the sensor failsafe (the vehicle is positively buoyant)",
        "thrust while surfacing after an abort, GCS or pilot loss")
    surface_pitch_deg: float = param(
        0.0, "FS_SURF_PITCH", "deg", -20.0, 20.0,
        f"{_C}: fins neutral, as the sensor failsafe",
        "stern plane while surfacing (delta_s; its sign as the depth controller's)", si="deg")
    manual_thrust_max_n: float = param(
        20.0, "MAN_THR_MAX", "N", 0.0, 64.0, f"{_C}: the thruster's 20 N limit",
        "MANUAL: thrust at MANUAL_CONTROL x = 1000")
    manual_fin_max_deg: float = param(
        20.0, "MAN_FIN_MAX", "deg", 0.0, 40.0, f"{_C}: the controllers' 20 deg fin limit",
        "MANUAL: rudder at r = 1000, stern plane at z = 1000", si="deg")
    wp_lookahead_m: float = param(
        8.0, "WP_LOOKAHEAD", "m", 0.5, 200.0,
        "Fossen 2011 Ch. 10, lookahead-based LOS: Delta; value: implementation choice (five "
        "REMUS lengths of 1.6 m: a short one turns hard onto the line, a long one slowly)",
        "waypoints: line-of-sight lookahead distance")
    wp_radius_m: float = param(
        2.0, "WP_RADIUS", "m", 0.1, 100.0,
        "Fossen 2011 Ch. 10, circle of acceptance; ArduSub WPNAV_RADIUS (2 m)",
        "waypoints: circle of acceptance (MISSION_ITEM_REACHED inside it)")
    home_lat_deg: float = param(40.9, "HOME_LAT", "deg", -90.0, 90.0, f"{_C}: module docstring",
                                "latitude of the NED origin", in_flight=False)
    home_lon_deg: float = param(29.1, "HOME_LON", "deg", -180.0, 180.0,
                                f"{_C}: module docstring", "longitude of the NED origin",
                                in_flight=False)
    home_alt_m: float = param(0.0, "HOME_ALT", "m", -500.0, 9000.0, f"{_C}: sea level",
                              "altitude (AMSL) of the sea surface above the origin",
                              in_flight=False)

    def __post_init__(self) -> None:
        check_fields(self, "gcs")


def gcs_parameters() -> tuple[Param, ...]:
    """The ``[gcs]`` parameters, keys prefixed ``gcs.``."""
    return tuple(replace(p, key=f"gcs.{p.key}") for p in declared(GcsConfig))


def parse_gcs(table: Any, where: str = "<scenario>") -> GcsConfig:
    """The ``[gcs]`` table (absent: the defaults); unknown keys refused, values checked."""
    if table is None:
        return GcsConfig()
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: [gcs] must be a table, got {table!r}")
    known = {p.key for p in declared(GcsConfig)}
    for k in table:
        if k not in known:
            raise ConfigError(f"{where}: [gcs] unknown key {k!r}")
    try:
        return GcsConfig(**table)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
