"""The plant's sections of a scenario file: ``[scenario] duration_s``, ``[initial_state]``
(named states, angles in degrees), ``[plant]`` (integration substeps, rudder disturbance,
sensor noise, actuator dynamics) and the control rate (``[autopilot] rate_hz``: the plant
ticks at the autopilot's rate). The plant reads nothing else of the file (the autopilot's
sections are :mod:`autopilot.config`'s; the whole file: ``hil.scenario``). ``[plant.current]``
is the ocean current (:mod:`plant_server.current`; :data:`CURRENT_KEYS`, all optional):
``speed_m_s`` (0), ``direction_deg`` (the direction the water flows toward, from north,
clockwise; 0), ``gm_tau_s`` (Gauss-Markov time constant, 0: constant), ``gm_sigma_speed_m_s``,
``gm_sigma_direction_deg`` (stationary standard deviations, need gm_tau_s > 0), ``seed`` (int).
Strict: errors raise
:class:`ScenarioError` naming the key and the file; angles become radians here (an edge).
Text and mappings in, values and TOML lines out: the file is read in hil
(:func:`hil.files.load_plant_scenario`).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass

from plant_server.current import CurrentOptions
from plant_server.plant import PlantOptions, SensorNoise
from protocol.kinds import kind

__all__ = ["CURRENT_KEYS", "DEG_KEYS", "PLANT_KEYS", "STATE_KEYS", "PlantScenario",
           "ScenarioError",
           "parse_plant_scenario", "parse_plant_sections", "plant_sections_toml"]

STATE_KEYS = ("x_m", "y_m", "z_m", "phi_deg", "theta_deg", "psi_deg", "u_m_s", "v_m_s", "w_m_s",
              "p_deg_s", "q_deg_s", "r_deg_s")
DEG_KEYS = frozenset({"phi_deg", "theta_deg", "psi_deg", "p_deg_s", "q_deg_s", "r_deg_s"})
PLANT_KEYS = ("substeps", "rudder_disturbance_amp_rad", "rudder_disturbance_freq_hz",
              "noise_std", "noise_bias", "noise_seed", "actuator_dynamics", "fin_bias_deg",
              "vehicle", "current")
CURRENT_KEYS = ("speed_m_s", "direction_deg", "gm_tau_s", "gm_sigma_speed_m_s",
                "gm_sigma_direction_deg", "seed")


class ScenarioError(ValueError):
    """A scenario the plant cannot fly; the message names the key and the file."""


@dataclass(frozen=True)
class PlantScenario:
    """What the plant needs of a scenario: SI units and radians."""
    duration_s: float
    rate_hz: float
    initial_state: tuple[float, ...]
    plant: PlantOptions

    @property
    def dt_s(self) -> float:
        return 1.0 / self.rate_hz

    @property
    def n_ticks(self) -> int:
        """The mission's tick count (the end marker is tick ``n_ticks``)."""
        return int(round(self.duration_s / self.dt_s))


def _num(v: object, key: str, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(float(v)):
        raise ScenarioError(f"{where}: {key}: must be a finite number, got {v!r}")
    return float(v)


def _table(doc: dict, name: str, where: str) -> dict:
    t = doc.get(name, {})
    if not isinstance(t, dict):
        raise ScenarioError(f"{where}: [{name}] must be a table, got {t!r}")
    return t


def _check_keys(table: dict, allowed: set[str] | tuple[str, ...], name: str, where: str) -> None:
    for k in table:
        if k not in allowed:
            raise ScenarioError(f"{where}: [{name}] unknown key {k!r}")


def _default_duration(doc: dict, where: str) -> float:
    """The end of the last ``[[references]]`` segment (what the schedule flies)."""
    refs = doc.get("references")
    if isinstance(refs, list) and refs and isinstance(refs[-1], dict) and "t1_s" in refs[-1]:
        return _num(refs[-1]["t1_s"], "references[-1].t1_s", where)
    raise ScenarioError(f"{where}: scenario.duration_s: missing (and no [[references]] end)")


def default_rate_hz() -> float:
    """The control rate when the file names none: the DBC's SIM_Tick cycle (10 ms)."""
    return 1000.0 / kind("tick").info.cycle_time_ms


def parse_plant_sections(doc: dict, where: str = "<scenario>") -> PlantScenario:
    """The plant's sections of a scenario document (see the module docstring)."""
    sc = _table(doc, "scenario", where)
    _check_keys(sc, {"name", "duration_s"}, "scenario", where)
    duration = _num(sc["duration_s"], "scenario.duration_s", where) if "duration_s" in sc \
        else _default_duration(doc, where)
    if duration <= 0:
        raise ScenarioError(f"{where}: scenario.duration_s must be > 0, got {duration}")
    ap = _table(doc, "autopilot", where)
    rate = _num(ap.get("rate_hz", default_rate_hz()), "autopilot.rate_hz", where)
    if rate <= 0.0:
        raise ScenarioError(f"{where}: autopilot.rate_hz must be > 0, got {rate}")

    init = _table(doc, "initial_state", where)
    _check_keys(init, STATE_KEYS, "initial_state", where)
    state = []
    for k in STATE_KEYS:
        v = _num(init.get(k, 0.0), f"initial_state.{k}", where)
        state.append(math.radians(v) if k in DEG_KEYS else v)

    pl = _table(doc, "plant", where)
    _check_keys(pl, PLANT_KEYS, "plant", where)
    substeps = int(_num(pl.get("substeps", 1), "plant.substeps", where))
    if not 1 <= substeps <= 100:
        raise ScenarioError(f"{where}: plant.substeps must be in [1, 100]")

    def vec(key: str) -> tuple[float, ...]:
        v = pl.get(key, [0.0] * 12)
        if not isinstance(v, list) or len(v) != 12:
            raise ScenarioError(f"{where}: plant.{key} must list 12 numbers (SI, radians)")
        return tuple(_num(x, f"plant.{key}", where) for x in v)

    noise = SensorNoise(vec("noise_std"), vec("noise_bias"),
                        int(_num(pl.get("noise_seed", 0), "plant.noise_seed", where)))
    if any(x < 0 for x in noise.std):
        raise ScenarioError(f"{where}: plant.noise_std must be >= 0")
    actuator_dynamics = pl.get("actuator_dynamics", True)
    if not isinstance(actuator_dynamics, bool):
        raise ScenarioError(f"{where}: plant.actuator_dynamics must be true or false")
    bias = pl.get("fin_bias_deg", [0.0, 0.0])
    if not isinstance(bias, list) or len(bias) != 2:
        raise ScenarioError(f"{where}: plant.fin_bias_deg must list 2 numbers (delta_s, "
                            "delta_r, degrees)")
    fin_bias = tuple(math.radians(_num(x, "plant.fin_bias_deg", where)) for x in bias)
    options = PlantOptions(
        current=parse_current(pl, where),
        substeps=substeps, vehicle=_vehicle(pl.get("vehicle", {}), where),
        fin_bias_rad=fin_bias,
        rudder_disturbance_amp_rad=_num(pl.get("rudder_disturbance_amp_rad", 0.0),
                                        "plant.rudder_disturbance_amp_rad", where),
        rudder_disturbance_freq_hz=_num(pl.get("rudder_disturbance_freq_hz", 0.1),
                                        "plant.rudder_disturbance_freq_hz", where),
        noise=noise, actuator_dynamics=actuator_dynamics)
    return PlantScenario(duration, rate, tuple(state), options)


def _vehicle(table: object, where: str) -> tuple[tuple[str, float], ...]:
    """``[plant.vehicle]``: parameters of plant_server/params.py changed for this scenario
    (SNAME name = value, SI units), checked against the parameter table's ranges."""
    from plant_server.params import ParamsError, default_params

    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: [plant.vehicle] must be a table, got {table!r}")
    out = tuple((str(k), _num(v, f"plant.vehicle.{k}", where)) for k, v in table.items())
    try:
        default_params().replace(**dict(out))
    except ParamsError as exc:
        raise ScenarioError(f"{where}: [plant.vehicle] {exc}") from None
    return out


def parse_current(pl: dict, where: str) -> CurrentOptions:
    """``[plant.current]`` of the ``[plant]`` table ``pl`` (see the module docstring)."""
    cu = _table(pl, "current", where)
    _check_keys(cu, CURRENT_KEYS, "plant.current", where)

    def num(key: str) -> float:
        return _num(cu.get(key, 0.0), f"plant.current.{key}", where)

    seed = cu.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ScenarioError(f"{where}: plant.current.seed must be an integer >= 0, got {seed!r}")
    out = CurrentOptions(num("speed_m_s"), math.radians(num("direction_deg")), num("gm_tau_s"),
                         num("gm_sigma_speed_m_s"), math.radians(num("gm_sigma_direction_deg")),
                         seed)
    for key, v in (("gm_tau_s", out.gm_tau_s), ("gm_sigma_speed_m_s", out.gm_sigma_speed_m_s),
                   ("gm_sigma_direction_deg", out.gm_sigma_direction_rad)):
        if v < 0.0:
            raise ScenarioError(f"{where}: plant.current.{key} must be >= 0, got {v}")
    if out.gm_tau_s == 0.0 and (out.gm_sigma_speed_m_s or out.gm_sigma_direction_rad):
        raise ScenarioError(f"{where}: plant.current.gm_sigma_*: a varying current needs "
                            "gm_tau_s > 0 (0 is a constant current)")
    return out


def parse_plant_scenario(text: str, where: str = "<scenario>") -> PlantScenario:
    """:func:`parse_plant_sections` of the text of a scenario file (``where`` names it in
    errors). Reading the file: :func:`hil.files.load_plant_scenario`."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}: not valid TOML: {exc}") from exc
    return parse_plant_sections(doc, where)


def _toml(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(v)


def _degrees_exact(rad: float) -> float:
    """Degrees that :func:`math.radians` maps back to ``rad`` bit for bit (degrees(rad) can be
    an ulp off: the dumped scenario must fly the same current)."""
    d = math.degrees(rad)
    for _ in range(16):
        back = math.radians(d)
        if back == rad:
            break
        d = math.nextafter(d, math.inf if back < rad else -math.inf)
    return d


def plant_sections_toml(initial_state: tuple[float, ...], p: PlantOptions) -> list[str]:
    """The ``[initial_state]`` and ``[plant]`` tables as TOML lines that
    :func:`parse_plant_sections` reads back to equal values (angles in degrees)."""
    out = ["[initial_state]"]
    for key, v in zip(STATE_KEYS, initial_state, strict=True):
        out.append(f"{key} = {_toml(math.degrees(v) if key in DEG_KEYS else v)}")
    out += ["", "[plant]", f"substeps = {p.substeps}",
            f"rudder_disturbance_amp_rad = {_toml(p.rudder_disturbance_amp_rad)}",
            f"rudder_disturbance_freq_hz = {_toml(p.rudder_disturbance_freq_hz)}",
            f"noise_std = {_toml(list(p.noise.std))}",
            f"noise_bias = {_toml(list(p.noise.bias))}",
            f"noise_seed = {p.noise.seed}",
            f"actuator_dynamics = {_toml(p.actuator_dynamics)}"]
    if p.fin_bias_rad != (0.0, 0.0):
        out.append(f"fin_bias_deg = {_toml([math.degrees(x) for x in p.fin_bias_rad])}")
    c = p.current
    if c != CurrentOptions():
        out += ["", "[plant.current]", f"speed_m_s = {_toml(c.speed_m_s)}",
                f"direction_deg = {_toml(_degrees_exact(c.direction_rad))}",
                f"gm_tau_s = {_toml(c.gm_tau_s)}",
                f"gm_sigma_speed_m_s = {_toml(c.gm_sigma_speed_m_s)}",
                f"gm_sigma_direction_deg = {_toml(_degrees_exact(c.gm_sigma_direction_rad))}",
                f"seed = {c.seed}"]
    if p.vehicle:
        out += ["", "[plant.vehicle]"] + [f"{k} = {_toml(v)}" for k, v in p.vehicle]
    return out
