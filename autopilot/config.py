"""Autopilot configuration from a scenario file: controller choices, design specs, rate.

The ``[autopilot]`` table of a scenario (TOML) selects the controllers (names from
:mod:`autopilot.registry`) and holds their design specifications (``[autopilot.<table>]``,
:mod:`autopilot.specs`); ``[[references]]`` is the schedule. Gains are never typed in: the
specs go through ``autopilot.design`` on the selected design model. Every key is a parameter
of the one table (:func:`parameters`: GCS name, unit, range, default, source), and is checked
once, when the dataclass holding it is made (:mod:`autopilot.params`); parsing adds only the
strictness about unknown keys and tables. Angles in the file are degrees (an edge); the design
converts them. Errors raise :class:`ConfigError` naming the key and the file.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, replace
from functools import cache
from typing import Any

from autopilot import registry, specs
from autopilot.params import (
    ConfigError,
    Param,
    check_fields,
    param,
    spec_field,
    spec_fields,
    walk,
)
from autopilot.reference import Schedule, ScheduleError, Segment
from autopilot.vehicle_model import SOURCES

__all__ = ["AutopilotConfig", "ConfigError", "autopilot_config", "parameters",
           "parse_scenario_text",
           "parse_autopilot", "parse_references", "scenario_duration"]


def _choice(axis: str, name: str, source: str, description: str) -> Any:
    cs = registry.on_axis(axis)
    return param(cs[0].name, name, "", None, None, source, description, in_flight=False,
                 choices=tuple(c.name for c in cs), codes=tuple(c.c_value for c in cs))


@dataclass(frozen=True)
class AutopilotConfig:
    rate_hz: float = param(100.0, "AP_RATE_HZ", "Hz", 1.0, 1000.0,
                           "implementation choice: a 10 ms period, the one every scenario "
                           "and the golden vectors use",
                           "control rate; every controller integrates with dt = 1/rate",
                           in_flight=False, si="per", c_field="dt")
    design_model: str = param("tables", "AP_DESIGN_MODEL", "", None, None,
                              "implementation choice: 'tables' decouples the tables' vehicle; "
                              "'thesis' is the printed models, valid at 1.54 m/s only",
                              "design model the gains are designed on", in_flight=False,
                              choices=SOURCES)
    design_speed_m_s: float = param(1.54, "AP_DESIGN_SPD", "m/s", 0.5, 2.5,
                                    "Sec 7, Table 7.2: the thesis's design point u0",
                                    "speed u0 the design model is evaluated at",
                                    in_flight=False, c_field="depth_switched.u0")
    surge: str = _choice("surge", "SURGE_CTRL", "Table 7.1: feedback linearization (4.8)",
                         "surge controller")
    roll: str = _choice("roll", "ROLL_CTRL", "Table 7.1: backstepping (4.20)",
                        "roll controller")
    depth: str = _choice("depth", "DEPTH_CTRL", "Table 7.1: nonlinear switched (5.18), (5.24)",
                         "depth controller")
    heading: str = _choice("heading", "HDG_CTRL", "Table 7.1: SIMS sliding mode (6.16)",
                           "heading controller")
    surge_accel_max_m_s2: float = param(
        0.25, "SURGE_ACC_MAX", "m/s^2", 0.01, 2.0,
        "implementation choice: the mission starts at rest; the ramp's slope is the u_d_dot "
        "of (4.8) (docs/reproduction.md)", "slope limit of the surge reference ramp",
        c_field="surge_accel_max_m_s2")
    fin_lag_max_deg: float = param(
        1.0, "AP_FB_FIN_LAG", "deg", 0.1, 15.0,
        "implementation choice: 25 ms of the 40 deg/s fin servo's slew (a rate-limited fin); "
        "a fin that follows trails its command by < 0.01 deg in Table 7.2, the feedback's "
        "resolution", "actuator feedback: a stern plane this far behind its command, or this "
        "near its limit, holds the depth integrator", si="deg", c_field="fin_lag_max_rad")
    thrust_lag_max_n: float = param(
        1.0, "AP_FB_THR_LAG", "N", 0.01, 20.0,
        "implementation choice: 5 % of the 20 N thrust limit; the 0.4 s thruster lag trails "
        "Table 7.2's thrust by more only while the surge ramp starts and stops",
        "actuator feedback: a thrust this far behind its command, or this near its limit, "
        "holds the surge integrator", c_field="thrust_lag_max_n")
    fs_depth_max_m: float = param(
        100.0, "FS_DEPTH_MAX", "m", 1.0, 6000.0,
        "implementation choice: the REMUS-100's rated depth (100 m); Table 7.2 dives to 30 m",
        "envelope failsafe: a sensed depth beyond this surfaces the vehicle (DEPTH_LIMIT)",
        c_field="fs_depth_max_m")
    fs_pitch_max_deg: float = param(
        45.0, "FS_PITCH_MAX", "deg", 5.0, 89.0,
        "implementation choice: Table 7.2 pitches to 20.0 deg (36.6 deg with DEPTH_FQ_W off); "
        "45 deg is where the fins stall and the AHRS's Euler angles near their singularity",
        "envelope failsafe: a sensed |pitch| beyond this surfaces the vehicle (PITCH_LIMIT)",
        si="deg", c_field="fs_pitch_max_rad")
    fs_speed_min_m_s: float = param(
        0.3, "FS_SPEED_MIN", "m/s", 0.0, 2.0,
        "implementation choice: DEPTH_U_MIN, below which the fins lose their authority (0: "
        "off)", "envelope failsafe: a surge speed below this while submerged (deeper than "
        "1 m) after FS_GRACE surfaces the vehicle (SPEED_LOW)", c_field="fs_speed_min_m_s")
    fs_grace_s: float = param(
        30.0, "FS_GRACE", "s", 0.0, 600.0,
        "implementation choice: Table 7.2 reaches 1.54 m/s from rest in 6.2 s; five times "
        "that", "envelope failsafe: the minimum-speed check starts this long after the first "
        "tick (the start from rest)", c_field="fs_grace_s")
    surge_fl: specs.SurgeFLSpec = spec_field(specs.SurgeFLSpec)
    surge_p: specs.SurgePSpec = spec_field(specs.SurgePSpec)
    roll_bs: specs.RollSpec = spec_field(specs.RollSpec)
    depth_switched: specs.DepthSwitchedSpec = spec_field(specs.DepthSwitchedSpec)
    depth_cascaded: specs.DepthCascadedSpec = spec_field(specs.DepthCascadedSpec)
    heading_cascaded: specs.HeadingCascadedSpec = spec_field(specs.HeadingCascadedSpec)
    heading_sims: specs.HeadingSIMSSpec = spec_field(specs.HeadingSIMSSpec)

    def __post_init__(self) -> None:
        check_fields(self, "autopilot")
        for name, spec_cls in _SPECS.items():
            if not isinstance(getattr(self, name), spec_cls):
                raise ConfigError(f"autopilot.{name}: must be a {spec_cls.__name__}")

    def with_choices(self, **kw: str) -> AutopilotConfig:
        return replace(self, **kw)

    def spec_for(self, spec_cls: type) -> Any:
        """The spec of class ``spec_cls`` this configuration holds."""
        return getattr(self, _FIELD_OF[spec_cls])


#: AutopilotConfig field -> spec class, and back; one field per registered controller
_SPECS: dict[str, type] = dict(spec_fields(AutopilotConfig))
_FIELD_OF: dict[type, str] = {cls: name for name, cls in _SPECS.items()}
if sorted(_FIELD_OF, key=id) != sorted((c.spec for c in registry.CONTROLLERS), key=id):
    raise AssertionError("AutopilotConfig must hold one spec per registered controller")
_TABLES: dict[str, tuple[str, type]] = {cls.TABLE: (name, cls) for name, cls in _SPECS.items()}


@cache
def parameters() -> tuple[Param, ...]:
    """The parameter table: every key of ``[autopilot]`` and its subtables, in file order,
    with key, GCS name, type, unit, range, default, source and description."""
    c_units = {c.spec: c.c_field for c in registry.CONTROLLERS}
    return tuple(walk(AutopilotConfig, c_units))


def parse_autopilot(table: dict, where: str = "<scenario>") -> AutopilotConfig:
    """The ``[autopilot]`` table of a scenario into an :class:`AutopilotConfig`: unknown keys
    and tables refused here, every value checked by the table (errors name key and file)."""
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: [autopilot] must be a table, got {table!r}")
    top = {f.key for f in parameters() if "." not in f.key}
    kw: dict[str, Any] = {}
    try:
        for key, value in table.items():
            if key in _TABLES:
                name, spec_cls = _TABLES[key]
                if not isinstance(value, dict):
                    raise ConfigError(f"[autopilot.{key}] must be a table")
                known = {p.key.partition(".")[2] for p in parameters()
                         if p.key.startswith(f"{key}.")}
                for k in value:
                    if k not in known:
                        raise ConfigError(f"[autopilot.{key}] unknown key {k!r}")
                kw[name] = spec_cls(**value)
            elif key in top:
                kw[key] = value
            else:
                raise ConfigError(f"[autopilot] unknown key {key!r}")
        return AutopilotConfig(**kw)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _number(value: Any, key: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where}: {key}: must be a number, got {value!r}")
    if not math.isfinite(float(value)):
        raise ConfigError(f"{where}: {key}: must be finite")
    return float(value)


def parse_references(items: Any, where: str = "<scenario>") -> Schedule:
    """``[[references]]`` entries {t0_s, t1_s, u_m_s, depth_m, heading_deg} into a Schedule."""
    if not isinstance(items, list) or not items:
        raise ConfigError(f"{where}: [[references]] must list at least one segment")
    keys = ("t0_s", "t1_s", "u_m_s", "depth_m", "heading_deg")
    segs = []
    for i, item in enumerate(items):
        if not isinstance(item, dict):
            raise ConfigError(f"{where}: references[{i}] must be a table")
        for k in item:
            if k not in keys:
                raise ConfigError(f"{where}: references[{i}] unknown key {k!r}")
        for k in keys:
            if k not in item:
                raise ConfigError(f"{where}: references[{i}].{k}: missing")
        v = {k: _number(item[k], f"references[{i}].{k}", where) for k in keys}
        segs.append(Segment(v["t0_s"], v["t1_s"], v["u_m_s"], v["depth_m"],
                            math.radians(v["heading_deg"])))
    try:
        return Schedule(tuple(segs))
    except ScheduleError as exc:
        raise ConfigError(f"{where}: {exc}") from exc


def parse_scenario_text(text: str, where: str = "<scenario>") -> dict:
    """The TOML document of a scenario's text (``where`` names the file in errors). Reading
    the file (a regular file, at most 1 MiB, UTF-8): :func:`hil.files.read_scenario_text`."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: not valid TOML: {exc}") from None


def autopilot_config(doc: dict, where: str = "<scenario>") -> tuple[AutopilotConfig, Schedule]:
    """The ``[autopilot]`` configuration and the ``[[references]]`` schedule of a scenario
    document (:func:`hil.files.load_autopilot_config` reads a file into this)."""
    return parse_autopilot(doc.get("autopilot", {}), where), parse_references(
        doc.get("references"), where)


def scenario_duration(doc: dict, schedule: Schedule, where: str = "<scenario>") -> float:
    """``[scenario] duration_s`` (default: the end of the schedule), checked finite and > 0."""
    sc = doc.get("scenario", {})
    if not isinstance(sc, dict):
        raise ConfigError(f"{where}: [scenario] must be a table, got {sc!r}")
    duration = _number(sc.get("duration_s", schedule.t_end_s), "scenario.duration_s", where)
    if duration <= 0.0:
        raise ConfigError(f"{where}: scenario.duration_s must be > 0, got {duration}")
    return duration
