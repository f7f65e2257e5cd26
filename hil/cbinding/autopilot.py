"""`CAutopilot`: the C autopilot of firmware_c/ behind the Python Autopilot's interface.

    ap = CAutopilot(config, schedule, variant="c-fixed")   # or "c-double", "c-float"
    gamma = ap.step_values(t_s, state12, measured=None)     # as autopilot.Autopilot

The gains are designed in Python, once: :func:`autopilot.registry.design_all` designs every
controller, selected or not (the C struct carries them all; the selected ones are also kept as
``.units`` with ``.model``, for reference); their params fill the C ``ap_params_t`` field by
field under the same names (PitchModel.const is ``const_`` in C), each controller into its
registry ``c_field``, the selectors with its ``c_value``. ``ap_params_check`` then checks the
struct against the parameter table's ranges (generated, firmware_c/generated/ap_registry.h)
and the C side runs ``ap_step`` (firmware_c/src/ap_autopilot.c).

Conversion (firmware_c/src/host/ap_host.c ``ap_host_from_double``): c-double passes doubles
unchanged; c-float rounds to the nearest float; c-fixed rounds to Q16.16 (ties away from zero,
saturated at +-32768) and maps a non-finite value to AP_FIX_NAN (INT32_MIN), which every C
controller counts in its nan_count exactly as the Python one counts a NaN. A parameter that
does not fit the format (or a schedule longer than AP_MAX_SEGMENTS) raises ValueError.

The schedule is the C struct's, fixed when built. Assigning ``ap.schedule`` a one-segment
schedule (the waypoint guidance's heading and depth per tick, ALT_HOLD's hold: a segment for
all time) sets that segment's speed, depth and heading as the reference of the next ticks
(``ap_set_reference``, firmware_c/src/ap_autopilot.h); assigning the built schedule back
clears it (``ap_clear_reference``); any other schedule raises ValueError (a new CAutopilot
flies it).

The build (cdef, sources, cffi cache): :mod:`hil.cbinding.build`.
"""

from __future__ import annotations

import math
from dataclasses import fields, is_dataclass

import numpy as np

from autopilot import registry
from autopilot.config import AutopilotConfig, parameters
from autopilot.core import STATE_NAMES, FailsafeCause, Mode, Telemetry, build_units, step_array
from autopilot.reference import Schedule
from autopilot.vehicle_model import DesignModel, load_design_model
from hil.cbinding.build import VARIANTS, load

__all__ = ["TELEMETRY_FIELDS", "CAutopilot", "Converter", "c_field_name", "design_all",
           "fill_params", "fill_struct"]

TELEMETRY_FIELDS = ("t_s", "u_ref", "u_ref_dot", "depth_ref", "psi_ref", "segment", "theta_d",
                    "depth_mode", "sigma", "sat_surge", "sat_roll", "sat_depth", "sat_heading",
                    "x_prop", "k_prop", "delta_s", "delta_r", "lim_x_prop_up",
                    "lim_x_prop_down", "lim_delta_s_up", "lim_delta_s_down")
_FIXED_LIMIT = 32767.0


# --- params ---------------------------------------------------------------------------------


def design_all(config: AutopilotConfig, model: DesignModel) -> dict[str, object]:
    """The params of every controller, selected and alternative (autopilot.registry)."""
    return registry.design_all(config, model)


def c_field_name(name: str) -> str:
    return "const_" if name == "const" else name


class Converter:
    """double -> ap_scalar_t of one variant, with the range check params need."""

    def __init__(self, variant: str, lib) -> None:
        self.variant, self.lib = variant, lib

    def __call__(self, value: float, what: str = "value") -> float | int:
        v = float(value)
        if self.variant == "c-fixed" and not abs(v) < _FIXED_LIMIT:
            raise ValueError(f"{what} = {v} does not fit Q16.16 (|x| < 32768)")
        return self.lib.ap_host_from_double(v)


def fill_struct(cstruct, params, conv: Converter, where: str) -> None:
    """Copy a Params dataclass into its C twin, field by field under the same names."""
    for f in fields(params):
        value = getattr(params, f.name)
        cname = c_field_name(f.name)
        if is_dataclass(value):
            fill_struct(getattr(cstruct, cname), value, conv, f"{where}.{f.name}")
        elif isinstance(value, bool):
            setattr(cstruct, cname, value)
        else:
            setattr(cstruct, cname, conv(value, f"{where}.{f.name}"))


def fill_params(ffi, lib, variant: str, config: AutopilotConfig, schedule: Schedule,
                model: DesignModel, designed: dict[str, object] | None = None):
    """A new ``ap_params_t *`` for ``config`` and ``schedule`` (gains designed in Python, or
    ``designed``: :func:`autopilot.registry.design_all` of them)."""
    if designed is None:
        designed = registry.design_all(config, model)
    conv = Converter(variant, lib)
    p = ffi.new("ap_params_t *")
    p.dt = conv(1.0 / config.rate_hz, "dt")
    p.surge_accel_max_m_s2 = conv(config.surge_accel_max_m_s2, "surge_accel_max_m_s2")
    # Autopilot.step_values forms the ramp step as config.surge_accel_max_m_s2 * self.dt
    p.u_ref_step_max = lib.ap_host_integ_from_double(
        config.surge_accel_max_m_s2 * (1.0 / config.rate_hz))
    # as Autopilot.__init__ forms them
    p.fin_lag_max_rad = conv(math.radians(config.fin_lag_max_deg), "fin_lag_max_rad")
    p.thrust_lag_max_n = conv(config.thrust_lag_max_n, "thrust_lag_max_n")
    p.fs_depth_max_m = conv(config.fs_depth_max_m, "fs_depth_max_m")
    p.fs_pitch_max_rad = conv(math.radians(config.fs_pitch_max_deg), "fs_pitch_max_rad")
    p.fs_speed_min_m_s = conv(config.fs_speed_min_m_s, "fs_speed_min_m_s")
    p.fs_grace_s = conv(config.fs_grace_s, "fs_grace_s")
    for axis, c in registry.selected(config).items():
        if axis in registry.selector_axes():
            setattr(p, axis, c.c_value)
    for c in registry.CONTROLLERS:
        fill_struct(getattr(p, c.c_field), designed[c.unit], conv, c.unit)
    segs = schedule.segments
    if len(segs) > lib.AP_MAX_SEGMENTS:
        raise ValueError(f"{len(segs)} segments: the C schedule holds {lib.AP_MAX_SEGMENTS}")
    p.schedule.count = len(segs)
    for i, s in enumerate(segs):
        fill_struct(p.schedule.segments[i], s, conv, f"schedule[{i}]")
    status = lib.ap_params_check(p)
    if status == lib.AP_ERR_RANGE:
        bad = parameters()[lib.ap_params_out_of_range(p)]
        raise ValueError(f"ap_params_check: {bad.name} ({bad.c_field}, autopilot.{bad.key}) "
                         "is out of its range in C")
    if status != lib.AP_OK:
        raise ValueError(f"ap_params_check failed with code {status}")
    return p


# --- the autopilot --------------------------------------------------------------------------


class CAutopilot:
    """The C autopilot, duck-typing :class:`autopilot.Autopilot` as the runners use it."""

    takes_set_points = True  # a one-segment schedule per tick (ap_set_reference): waypoints

    def __init__(self, config: AutopilotConfig, schedule: Schedule, variant: str = "c-double",
                 model: DesignModel | None = None) -> None:
        if variant not in VARIANTS:
            raise ValueError(f"variant must be one of {tuple(VARIANTS)}, got {variant!r}")
        self.config, self.variant = config, variant
        self._schedule = self._built = schedule
        self.model = model or load_design_model(config.design_model, config.design_speed_m_s)
        self.dt = 1.0 / config.rate_hz  # as Autopilot's
        designed = registry.design_all(config, self.model)  # every unit, once
        self.units = build_units(config, self.model, designed)  # the selected, for reference
        mod = load(variant)
        self.ffi, self.lib = mod.ffi, mod.lib
        self.params = fill_params(self.ffi, self.lib, variant, config, schedule, self.model,
                                  designed)
        self.state = self.ffi.new("ap_state_t *")
        self.lib.ap_init(self.params, self.state)
        self._conv = Converter(variant, self.lib)
        self._st = self.ffi.new("double[12]")
        self._meas = self.ffi.new("double[4]")
        self._out = self.ffi.new("double[8]")
        self._tm = self.ffi.new(f"double[{len(TELEMETRY_FIELDS)}]")

    @property
    def rate_hz(self) -> float:
        return self.config.rate_hz

    @property
    def schedule(self) -> Schedule:
        return self._schedule

    @schedule.setter
    def schedule(self, schedule: Schedule) -> None:
        """The built schedule (the reference cleared) or a one-segment set point (module
        docstring); ValueError for another schedule or a set point the format cannot hold."""
        if schedule is self._built or schedule == self._built:
            self.lib.ap_clear_reference(self.state)
        elif len(schedule.segments) == 1:
            seg, conv = schedule.segments[0], self._conv
            if not self.lib.ap_set_reference(self.state, conv(seg.u_m_s, "u_m_s"),
                                             conv(seg.depth_m, "depth_m"),
                                             conv(seg.heading_rad, "heading_rad")):
                raise ValueError(f"set point not finite: {seg}")
        else:
            raise ValueError(f"the {self.variant} autopilot flies the schedule it was built "
                             "with or a one-segment set point, not another schedule of "
                             f"{len(schedule.segments)} segments")
        self._schedule = schedule

    @property
    def mode(self) -> Mode:
        return Mode(self.state.mode)

    @property
    def failsafe_cause(self) -> FailsafeCause:
        return FailsafeCause(self.state.failsafe_cause)

    @property
    def ticks(self) -> int:
        return int(self.state.ticks)

    @property
    def restarts(self) -> int:
        return int(self.state.restarts)

    @property
    def nan_count(self) -> int:
        return int(self.lib.ap_nan_count(self.params, self.state))

    @property
    def implausible_count(self) -> int:
        return int(self.state.implausible_count)

    @property
    def implausible(self) -> str:
        """The state that last jumped beyond the plausible (as Autopilot.implausible)."""
        i = int(self.state.implausible_index)
        return STATE_NAMES[i] if i >= 0 else ""

    def reset(self) -> None:
        self.lib.ap_reset(self.state)

    def enter_failsafe(self, cause: FailsafeCause) -> None:
        self.lib.ap_enter_failsafe(self.state, int(FailsafeCause(cause)))

    def clear_failsafe(self) -> None:
        self.lib.ap_clear_failsafe(self.state)

    def step(self, t_s: float, state: np.ndarray, measured=None) -> np.ndarray:
        return step_array(self.step_values, t_s, state, measured)

    def step_values(self, t_s: float, st: list[float],
                    measured=None) -> tuple[float, float, float, float]:
        """As :meth:`autopilot.Autopilot.step_values`: ``measured`` None (no feedback) or the
        four values the actuators delivered (NaN where unknown)."""
        if len(st) != 12:
            raise ValueError(f"state must have 12 values, got {len(st)}")
        self._st[0:12] = st
        meas = self.ffi.NULL
        if measured is not None:
            if len(measured) != 4:
                raise ValueError(f"measured must have 4 values, got {len(measured)}")
            self._meas[0:4] = measured
            meas = self._meas
        self.lib.ap_host_step(self.params, self.state, t_s, self._st, meas, self._out)
        out = self._out
        return (out[0], out[1], out[2], out[3])

    @property
    def fins(self) -> tuple[float, float, float, float]:
        """The last tick's four fin commands (upper, lower, port, stbd) from the C mixer."""
        return tuple(self._out[4:8])

    @property
    def telemetry(self) -> Telemetry:
        tm = self._tm
        self.lib.ap_host_telemetry(self.state, tm)
        return Telemetry(t_s=tm[0], u_ref=tm[1], u_ref_dot=tm[2], depth_ref=tm[3],
                         psi_ref=tm[4], segment=int(tm[5]), theta_d=tm[6],
                         depth_mode=int(tm[7]), sigma=tm[8],
                         saturated={"surge": bool(tm[9]), "roll": bool(tm[10]),
                                    "depth": bool(tm[11]), "heading": bool(tm[12])},
                         limited={"x_prop_up": bool(tm[17]), "x_prop_down": bool(tm[18]),
                                  "delta_s_up": bool(tm[19]), "delta_s_down": bool(tm[20])},
                         gamma=(tm[13], tm[14], tm[15], tm[16]))
