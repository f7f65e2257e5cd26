"""The controller registry: every controller the autopilot can fly, listed once.

One :class:`Controller` per choice: its axis (surge, roll, depth, heading) and scenario name
(``[autopilot] depth = "switched"``), its unit (init / reset / step, Params and State), its
spec (the design inputs, :mod:`autopilot.specs`, read from ``[autopilot.<spec.TABLE>]``), the
design that turns the spec into the unit's Params on a design model (:mod:`autopilot.design`),
and its C twin: the ``ap_params_t`` / ``ap_state_t`` field (functions ``ap_<c_field>_*``) and
the selector value ``AP_<AXIS>_<NAME>``.

Every list of choices reads this table: the scenario parser and its acceptance overrides,
``hil run --surge/--depth/--heading``, :func:`autopilot.core.build_units`, the C binding and
the generated ``firmware_c/generated/ap_registry.h``. A selector value, once given, is never
reused for another controller (ArduPilot's rule for retired parameter ids).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from autopilot import design
from autopilot.controllers import (
    depth_cascaded,
    depth_switched,
    heading_cascaded,
    heading_sims,
    roll,
    surge,
)
from autopilot.specs import (
    DepthCascadedSpec,
    DepthSwitchedSpec,
    HeadingCascadedSpec,
    HeadingSIMSSpec,
    RollSpec,
    SurgeFLSpec,
    SurgePSpec,
)

AXES = ("surge", "roll", "depth", "heading")


@dataclass(frozen=True)
class Controller:
    axis: str
    name: str  # the scenario's choice for the axis
    c_value: int  # AP_<AXIS>_<NAME>: the value of ap_params_t.<axis>
    c_field: str  # the field of ap_params_t and ap_state_t; C functions ap_<c_field>_*
    spec: type  # the design inputs, a spec dataclass of autopilot.specs
    params: type  # the unit's Params and State dataclasses
    state: type
    init: Callable[[Any], Any]
    reset: Callable[[Any], None]
    step: Callable[..., Any]
    design: Callable[[Any, Any], Any]  # (design model, spec) -> params

    @property
    def unit(self) -> str:
        """The unit's name (``Autopilot.units[axis].name``) and its spec's scenario table."""
        return self.spec.TABLE

    @property
    def module(self) -> str:
        """The unit's module in autopilot/controllers/ (its C twin: control/ap_<module>.[ch])."""
        return self.step.__module__.rsplit(".", 1)[1]

    @property
    def c_name(self) -> str:
        return f"AP_{self.axis.upper()}_{self.name.upper()}"


def _surge_fl(model, s: SurgeFLSpec):
    return design.surge_fl_params(model, s.zeta, s.omega_n)


def _surge_p(model, s: SurgePSpec):
    return design.surge_p_params(model, s.K_P_u)


def _roll(model, s: RollSpec):
    return design.roll_params(model, s.lam, s.alpha)


def _depth_switched(model, s: DepthSwitchedSpec):
    return design.depth_switched_params(model, (s.mu1, s.mu2, s.mu3), (s.mu1_t, s.mu2_t),
                                        math.radians(s.theta_bar_deg), s.z_hyst_m, s.u_min_m_s,
                                        s.schedule, s.fq_w_terms)


def _depth_cascaded(model, s: DepthCascadedSpec):
    return design.depth_cascaded_params(model, s.overshoot_percent, s.peak_time_s,
                                        math.radians(s.theta_max_deg), s.pole_ratio, s.K_iz)


def _heading_sims(model, s: HeadingSIMSSpec):
    return design.heading_sims_params(model, (s.pole1, s.pole2), s.eta, s.phi,
                                      s.disturbance_bound_rad, s.max_speed_m_s or None)


def _heading_cascaded(model, s: HeadingCascadedSpec):
    return design.heading_cascaded_params(model, s.K_psi, s.K_r, math.radians(s.r_max_deg_s))


#: in the order of ap_params_t's unit fields; the first of each axis is its default
CONTROLLERS: tuple[Controller, ...] = (
    Controller("surge", "feedback_linearization", 0, "surge_fl", SurgeFLSpec,
               surge.SurgeFLParams, surge.SurgeFLState, surge.fl_init, surge.fl_reset,
               surge.fl_step, _surge_fl),
    Controller("surge", "p", 1, "surge_p", SurgePSpec, surge.SurgePParams, surge.SurgePState,
               surge.p_init, surge.p_reset, surge.p_step, _surge_p),
    Controller("roll", "backstepping", 0, "roll", RollSpec, roll.RollParams, roll.RollState,
               roll.init, roll.reset, roll.step, _roll),
    Controller("depth", "switched", 0, "depth_switched", DepthSwitchedSpec,
               depth_switched.DepthSwitchedParams, depth_switched.DepthSwitchedState,
               depth_switched.init, depth_switched.reset, depth_switched.step, _depth_switched),
    Controller("depth", "cascaded_pid", 1, "depth_cascaded", DepthCascadedSpec,
               depth_cascaded.DepthCascadedParams, depth_cascaded.DepthCascadedState,
               depth_cascaded.init, depth_cascaded.reset, depth_cascaded.step, _depth_cascaded),
    Controller("heading", "sims", 0, "heading_sims", HeadingSIMSSpec,
               heading_sims.HeadingSIMSParams, heading_sims.HeadingSIMSState,
               heading_sims.init, heading_sims.reset, heading_sims.step, _heading_sims),
    Controller("heading", "cascaded", 1, "heading_cascaded", HeadingCascadedSpec,
               heading_cascaded.HeadingCascadedParams, heading_cascaded.HeadingCascadedState,
               heading_cascaded.init, heading_cascaded.reset, heading_cascaded.step,
               _heading_cascaded),
)


def on_axis(axis: str) -> tuple[Controller, ...]:
    """The controllers of ``axis``, in the order of their selector values."""
    if axis not in AXES:
        raise ValueError(f"axis must be one of {AXES}, got {axis!r}")
    return tuple(sorted((c for c in CONTROLLERS if c.axis == axis), key=lambda c: c.c_value))


def choices(axis: str) -> tuple[str, ...]:
    """The scenario names of the controllers of ``axis`` (the first is the default)."""
    return tuple(c.name for c in on_axis(axis))


def get(axis: str, name: str) -> Controller:
    for c in on_axis(axis):
        if c.name == name:
            return c
    raise ValueError(f"{axis} controller must be one of {choices(axis)}, got {name!r}")


def selector_axes() -> tuple[str, ...]:
    """The axes with more than one controller: each has a selector field in ap_params_t."""
    return tuple(a for a in AXES if len(on_axis(a)) > 1)


def by_spec(spec: type) -> Controller:
    for c in CONTROLLERS:
        if c.spec is spec:
            return c
    raise KeyError(spec)


def acceptance_keys() -> tuple[str, ...]:
    """``[acceptance.when.<axis>_<name>]``: the scenario's per-controller overrides."""
    return tuple(f"{c.axis}_{c.name}" for c in CONTROLLERS)


def selected(config) -> dict[str, Controller]:
    """{axis: the controller ``config`` selects}, axes in :data:`AXES` order."""
    return {axis: get(axis, getattr(config, axis)) for axis in AXES}


def spec_of(config, c: Controller):
    """The spec of ``c`` in ``config`` (the AutopilotConfig field holding a ``c.spec``)."""
    return config.spec_for(c.spec)


def design_all(config, model) -> dict[str, Any]:
    """{unit name: Params} of every controller, selected or not, each designed once on
    ``model`` from ``config``'s specs (the C twin carries them all)."""
    return {c.unit: c.design(model, spec_of(config, c)) for c in CONTROLLERS}


def _check() -> None:
    for axis in AXES:
        values = [c.c_value for c in on_axis(axis)]
        if not values or len(set(values)) != len(values) or min(values) < 0:
            raise AssertionError(f"{axis}: selector values {values} are not distinct and >= 0")
    for key in ("unit", "c_field", "spec"):
        seen = [getattr(c, key) for c in CONTROLLERS]
        if len(set(seen)) != len(seen):
            raise AssertionError(f"two controllers share a {key}")


_check()
