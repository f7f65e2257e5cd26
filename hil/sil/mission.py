"""`run_mission`: a whole scenario flown in one C call (hil/sil/sil_mission.c), returning what
the in-process runner returns: a :class:`hil.trajectory.Trajectory` (same arrays, same meta
keys) and, with :func:`hil.summary.build_summary`, the same summary and acceptance.

Python does the set-up only: the autopilot's gains are designed once per (config, schedule)
and filled into the C ``ap_params_t`` by :mod:`hil.cbinding`; the hull coefficients
(:func:`plant_server.kernel.coefficients`) once per parameter set; the sensor noise and the
current's Gauss-Markov draws are drawn in one block from the same seeded generators the
Python plant uses (the same streams). Without a link: the autopilot sees the sensed state as
is (run_inproc's DirectLink).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from autopilot import registry
from autopilot.vehicle_model import load_design_model
from hil import cbinding as cb
from hil.scenario import Scenario
from hil.sil import build
from hil.trajectory import Trajectory
from plant_server import kernel
from plant_server.params import VehicleParams, default_params

_DESIGNED: dict[Any, tuple[object, dict]] = {}
_COEFS: dict[int, tuple[VehicleParams, Any]] = {}
#: the last few hulls by their [plant.vehicle] overrides, and the last sensor-noise and
#: current draws by (seed, shape, scale): a Monte Carlo run flies the same draws once per
#: variant (read-only inputs of sil_run, so sharing them changes nothing)
_HULLS: dict[Any, tuple[VehicleParams, Any]] = {}
_FILLED: dict[Any, Any] = {}  # the C ap_params_t per (variant, config, schedule): const in C
_DRAWS: dict[Any, np.ndarray] = {}


@dataclass
class MissionResult:
    trajectory: Trajectory
    summary: dict[str, Any]


def _designed(config, schedule):
    """The designed params of every controller (autopilot.registry.design_all), cached."""
    key = (config, schedule)
    try:
        hit = _DESIGNED.get(key)
    except TypeError:  # unhashable: design anew
        key, hit = None, None
    if hit is None:
        model = load_design_model(config.design_model, config.design_speed_m_s)
        hit = (model, registry.design_all(config, model))
        if key is not None:
            if len(_DESIGNED) > 32:
                _DESIGNED.clear()
            _DESIGNED[key] = hit
    return hit


def _ap_params(ffi, lib, controllers: str, config, schedule):
    """The filled C ``ap_params_t *`` (hil.cbinding.fill_params), cached per (variant,
    config, schedule): ap_init, ap_step and sil_run take it const."""
    key = (id(ffi), controllers, config, schedule)
    try:
        hit = _FILLED.get(key)
    except TypeError:  # unhashable: fill anew
        key, hit = None, None
    if hit is None:
        model, designed = _designed(config, schedule)
        hit = cb.fill_params(ffi, lib, controllers, config, schedule, model, designed)
        if key is not None:
            if len(_FILLED) > 32:
                _FILLED.clear()
            _FILLED[key] = hit
    return hit


def coefficient_array(ffi, params: VehicleParams):
    """The C hull coefficients of ``params`` (cached per parameter object)."""
    hit = _COEFS.get(id(params))
    if hit is not None and hit[0] is params:
        return hit[1]
    arr = ffi.new("double[]", kernel.coefficients(params))
    if len(_COEFS) > 64:
        _COEFS.clear()
    _COEFS[id(params)] = (params, arr)
    return arr


def _hull(ffi, scenario: Scenario, params: VehicleParams | None):
    """(params, C coefficients) of the scenario's hull, cached by its overrides when
    ``params`` is not given (the tables are fixed for the process)."""
    if params is not None:
        p = plant_params(scenario, params)
        return p, coefficient_array(ffi, p)
    key = (id(ffi), scenario.plant.vehicle)
    hit = _HULLS.get(key)
    if hit is None:
        p = plant_params(scenario)
        hit = (p, coefficient_array(ffi, p))
        if len(_HULLS) > 8:
            _HULLS.clear()
        _HULLS[key] = hit
    return hit


def _draws(kind: str, seed: int, n: int, scale: tuple[float, ...] | None) -> np.ndarray:
    """The block of normals of one generator (the sensor noise: (n, 12) times its std; the
    current: (n, 2) standard), drawn as the Python plant draws them, cached (last few)."""
    key = (kind, seed, n, scale)
    hit = _DRAWS.get(key)
    if hit is None:
        rng = np.random.default_rng(seed)
        if scale is None:
            hit = rng.standard_normal((n, 2))
        else:
            hit = np.ascontiguousarray(rng.normal(size=(n, 12)) * np.asarray(scale))
        hit.flags.writeable = False
        if seed is not None:  # an unseeded generator draws anew each time
            if len(_DRAWS) > 4:
                _DRAWS.clear()
            _DRAWS[key] = hit
    return hit


def plant_params(scenario: Scenario, params: VehicleParams | None = None) -> VehicleParams:
    """The hull's parameters as Plant forms them: ``params`` (or the tables) with the
    scenario's ``[plant.vehicle]`` overrides."""
    p = params or default_params()
    if scenario.plant.vehicle:
        p = p.replace(**dict(scenario.plant.vehicle))
    return p


def fly(scenario: Scenario, controllers: str = "c-double",
        params: VehicleParams | None = None) -> Trajectory:
    """Fly ``scenario`` in C; the trajectory as :func:`hil.inproc.run_inproc` returns it."""
    mod = build.load(controllers)
    ffi, lib = mod.ffi, mod.lib
    x0_values = [float(v) for v in scenario.initial_state]
    if len(x0_values) != 12 or not all(map(math.isfinite, x0_values)):
        raise ValueError("initial state must be 12 finite values")  # as Plant's
    t_wall = time.perf_counter()
    config = scenario.autopilot
    ap = _ap_params(ffi, lib, controllers, config, scenario.schedule)
    st = ffi.new("ap_state_t *")
    lib.ap_init(ap, st)
    p, k = _hull(ffi, scenario, params)

    po = scenario.plant
    dt = 1.0 / config.rate_hz
    n = int(round(scenario.duration_s / dt))
    o = ffi.new("sil_options_t *")
    o.dt, o.substeps, o.n_ticks = dt, po.substeps, n
    o.actuator_dynamics = bool(po.actuator_dynamics)
    o.fin_max_rad, o.fin_rate_max_rad_s = p.fin_max_rad, p.fin_rate_max_rad_s
    o.thrust_tau_s, o.x_prop_min_n, o.x_prop_max_n = p.thrust_tau_s, p.x_prop_min_n, p.x_prop_max_n
    o.k_prop_tau_s, o.k_prop_max_nm = p.k_prop_tau_s, p.k_prop_max_nm
    o.dist_amp_rad, o.dist_freq_hz = po.rudder_disturbance_amp_rad, po.rudder_disturbance_freq_hz
    o.has_fin_bias = bool(po.fin_bias_rad[0] or po.fin_bias_rad[1])
    o.fin_bias_s_rad, o.fin_bias_r_rad = po.fin_bias_rad
    noise = ffi.NULL
    if po.noise.active:
        o.has_noise = 1
        o.noise_bias = list(po.noise.bias)
        draws = _draws("noise", po.noise.seed, n, tuple(po.noise.std))
        noise = ffi.from_buffer("double[]", draws)
    cur = po.current
    gm = ffi.NULL
    tr = Trajectory.allocate(n, dt)
    current = None
    if cur.active:
        o.has_current, o.current_varying = 1, cur.varying
        o.current_speed_m_s, o.current_direction_rad = cur.speed_m_s, cur.direction_rad
        o.gm_a, o.gm_b_speed, o.gm_b_direction = cur.gm_coefficients(dt)
        current = np.zeros((n, 3))
        if cur.varying:
            z = _draws("current", cur.seed, n, None)
            gm = ffi.from_buffer("double[]", z)
    rec = ffi.new("sil_record_t *")
    keep = [tr.state, tr.cmd, tr.gamma, tr.ref, tr.depth_mode, tr.sigma]
    rec.state = ffi.from_buffer("double[]", tr.state)
    rec.cmd = ffi.from_buffer("double[]", tr.cmd)
    rec.gamma = ffi.from_buffer("double[]", tr.gamma)
    rec.ref = ffi.from_buffer("double[]", tr.ref)
    rec.depth_mode = ffi.from_buffer("int8_t[]", tr.depth_mode)
    rec.sigma = ffi.from_buffer("double[]", tr.sigma)
    rec.current = ffi.from_buffer("double[]", current) if current is not None else ffi.NULL
    x0 = ffi.new("double[12]", x0_values)
    n_done = ffi.new("int32_t *")
    err = ffi.new("double *")
    status = lib.sil_run(k, o, ap, st, x0, noise, gm, rec, n_done, err)
    del keep
    if status == lib.SIL_NONFINITE:
        kk = n_done[0]
        tr.truncate(kk)
        tr.meta["error"] = f"non-finite plant state at t = {(kk - 1) * dt + dt:.2f} s"
    elif status == lib.SIL_SINGULAR:
        kk = n_done[0]
        tr.truncate(kk)
        msg = f"theta = {err[0]!r} rad: Euler kinematics (2.8) singular near +-90 deg"
        tr.meta["error"] = f"SingularAttitudeError at t = {kk * dt:.2f} s: {msg}"
    if current is not None:
        tr.current = current[: tr.n]
    tr.meta["wall_time_s"] = time.perf_counter() - t_wall
    tr.meta["nan_count"] = int(lib.ap_nan_count(ap, st))
    tr.meta["controllers"] = controllers
    tr.meta["link"] = "none"
    return tr


def run_mission(scenario: Scenario, controllers: str = "c-double",
                params: VehicleParams | None = None, transport: str = "sil") -> MissionResult:
    """Fly ``scenario`` in C and summarize it as ``hil run`` does (hil.summary.build_summary:
    the same segment table and acceptance checks)."""
    from hil.summary import build_summary

    tr = fly(scenario, controllers, params)
    return MissionResult(tr, build_summary(tr, scenario, transport, {"mode": "lockstep"}))
