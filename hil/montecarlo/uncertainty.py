"""Uncertainty files (docs/montecarlo.md): what varies in a campaign, how, and the seed.

    u = load_uncertainty("hil/uncertainty/remus_default.toml")
    draw = u.draw(i, scenario)                 # run i: {name: value}, the same on any machine
    text = scenario_with_draw(scenario, draw)  # a scenario TOML that `hil run` flies

A file holds ``seed`` and tables of distributions (``dist`` = uniform, normal or fixed) under
``[vehicle.<group or parameter>]`` (plant_server/params.py; two derived names:
``fin_effectiveness``, one factor on the four fin coefficients, and ``W_minus_B_n``),
``[actuators.<stern|rudder>_bias_deg]``, ``[sensors.noise_std.<state>]``,
``[sensors.bias.<state>]``, ``[current.<key>]`` and ``[initial_state.<state>]`` (state keys
as in a scenario's ``[initial_state]``, angles in degrees). A distribution is relative
(``pct``, ``sigma_pct``: of the nominal value) or absolute (``half_width``, ``low``/``high``,
``sigma``: in the quantity's unit). Draws are clipped to the parameter's physical range.

Reproducibility: the value of name ``n`` in run ``i`` comes from its own stream, the words
of ``SeedSequence(seed, spawn_key=(i, crc32(n)))`` (a uniform from 53 bits; a normal by the
inverse CDF of one uniform); it depends on nothing else (no worker count,
no order, no other entry of the file). Loading is strict: an unknown key, a negative width, a
missing field raise :class:`UncertaintyError` naming the file and the entry.
"""

from __future__ import annotations

import math
import tomllib
import zlib
from dataclasses import dataclass, replace
from pathlib import Path
from statistics import NormalDist
from typing import Any

import numpy as np

from plant_server.params import GROUPS, default_params
from plant_server.scenario import DEG_KEYS, STATE_KEYS

FIN_COEFFS = ("Y_uudr", "Z_uuds", "M_uuds", "N_uudr")
DERIVED = ("fin_effectiveness", "W_minus_B_n")
ACTUATOR_KEYS = ("stern_bias_deg", "rudder_bias_deg")
CURRENT_KEYS = ("speed_m_s", "direction_deg")
DISTS = {"uniform": {"pct", "half_width", "low", "high"},
         "normal": {"sigma", "sigma_pct", "truncate_sigma"},
         "fixed": {"value"}}
SEED_KEY = "sensors.noise_seed"
CURRENT_SEED_KEY = "current.seed"


class UncertaintyError(ValueError):
    """An uncertainty file that cannot be used; the message names the file and the entry."""


@dataclass(frozen=True)
class Dist:
    kind: str
    relative: bool = False
    width: float = 0.0  # half width (uniform) or sigma (normal), a fraction when relative
    low: float | None = None
    high: float | None = None
    truncate_sigma: float = 3.0
    value: float | None = None  # fixed

    def sample(self, stream: Stream, nominal: float) -> float:
        if self.kind == "fixed":
            return nominal if self.value is None else self.value
        if self.low is not None:
            return self.low + (self.high - self.low) * stream.uniform()
        if self.kind == "uniform":
            x = self.width * (2.0 * stream.uniform() - 1.0)
        else:
            t = self.truncate_sigma
            x = min(max(_NORMAL.inv_cdf(stream.uniform()), -t), t) * self.width
        return nominal * (1.0 + x) if self.relative else nominal + x


_NORMAL = NormalDist()


class Stream:
    """The random numbers of one (seed, run, name): the words of
    ``SeedSequence(seed, spawn_key=(run, crc32(name)))``; uniforms in (0, 1) from 53 bits."""

    def __init__(self, seed: int, run: int, name: str) -> None:
        ss = np.random.SeedSequence(seed, spawn_key=(run, zlib.crc32(name.encode())))
        self._words = [int(w) for w in ss.generate_state(4, np.uint64)]

    def uniform(self) -> float:
        return ((self._words.pop(0) >> 11) + 0.5) * 2.0**-53

    def integer(self, n: int) -> int:
        return self._words.pop(0) % n


def _num(v: object, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(float(v)):
        raise UncertaintyError(f"{what}: must be a finite number, got {v!r}")
    return float(v)


def parse_dist(table: object, what: str) -> Dist:
    if not isinstance(table, dict):
        raise UncertaintyError(f"{what}: must be a table {{dist = ..., ...}}, got {table!r}")
    kind = table.get("dist")
    if kind not in DISTS:
        raise UncertaintyError(f"{what}: dist must be one of {sorted(DISTS)}, got {kind!r}")
    for k in table:
        if k != "dist" and k not in DISTS[kind]:
            raise UncertaintyError(f"{what}: unknown key {k!r} for dist = {kind!r} "
                                   f"(allowed: {sorted(DISTS[kind])})")
    v = {k: _num(x, f"{what}.{k}") for k, x in table.items() if k != "dist"}
    for k in ("pct", "half_width", "sigma", "sigma_pct"):
        if v.get(k, 0.0) < 0.0:
            raise UncertaintyError(f"{what}: {k} must be >= 0, got {v[k]:g}")
    if kind == "fixed":
        return Dist("fixed", value=v.get("value"))
    if kind == "uniform":
        given = [k for k in ("pct", "half_width") if k in v]
        bounds = "low" in v or "high" in v
        if len(given) + bounds != 1:
            raise UncertaintyError(f"{what}: uniform needs exactly one of pct, half_width or "
                                   "low and high")
        if bounds:
            if "low" not in v or "high" not in v or v["low"] > v["high"]:
                raise UncertaintyError(f"{what}: uniform needs low <= high")
            return Dist("uniform", low=v["low"], high=v["high"])
        if "pct" in v:
            return Dist("uniform", True, v["pct"] / 100.0)
        return Dist("uniform", False, v["half_width"])
    given = [k for k in ("sigma", "sigma_pct") if k in v]
    if len(given) != 1:
        raise UncertaintyError(f"{what}: normal needs exactly one of sigma or sigma_pct")
    t = v.get("truncate_sigma", 3.0)
    if t <= 0.0:
        raise UncertaintyError(f"{what}: truncate_sigma must be > 0, got {t:g}")
    if "sigma_pct" in v:
        return Dist("normal", True, v["sigma_pct"] / 100.0, truncate_sigma=t)
    return Dist("normal", False, v["sigma"], truncate_sigma=t)


@dataclass(frozen=True)
class Uncertainty:
    """The parsed file: ``entries`` maps a draw name (``vehicle.Z_ww``, ``current.speed_m_s``,
    ...) to its distribution, groups already expanded to their parameters."""

    seed: int
    entries: tuple[tuple[str, Dist], ...]
    path: str = ""
    text: str = ""

    def names(self) -> list[str]:
        return [n for n, _ in self.entries]

    def draw(self, run: int, scenario: Any) -> dict[str, float]:
        """Run ``run``'s values (SI, angles in degrees as the file's keys say), plus the
        sensor noise seed (an int drawn from its own stream)."""
        if run < 0:
            raise ValueError(f"run index must be >= 0, got {run}")
        nom = nominals(scenario)
        out = {n: d.sample(Stream(self.seed, run, n), nom[n]) for n, d in self.entries}
        for key in (SEED_KEY, CURRENT_SEED_KEY):
            out[key] = Stream(self.seed, run, key).integer(2**31 - 1)
        return out


def nominals(scenario: Any) -> dict[str, float]:
    """The nominal value of every drawable name, for ``scenario`` (params: the tables with the
    scenario's ``[plant.vehicle]``)."""
    p = default_params().replace(**dict(scenario.plant.vehicle))
    out = {f"vehicle.{k}": v for k, v in p.as_dict().items()}
    out["vehicle.fin_effectiveness"] = 1.0
    out["vehicle.W_minus_B_n"] = p.W - p.B
    bias = getattr(scenario.plant, "fin_bias_rad", (0.0, 0.0))
    out["actuators.stern_bias_deg"] = math.degrees(bias[0])
    out["actuators.rudder_bias_deg"] = math.degrees(bias[1])
    for i, k in enumerate(STATE_KEYS):
        deg = k in DEG_KEYS
        for head, vec in (("sensors.noise_std", scenario.plant.noise.std),
                          ("sensors.bias", scenario.plant.noise.bias),
                          ("initial_state", scenario.initial_state)):
            out[f"{head}.{k}"] = math.degrees(vec[i]) if deg else vec[i]
    cur = getattr(scenario.plant, "current", None)
    out["current.speed_m_s"] = float(getattr(cur, "speed_m_s", 0.0))
    out["current.direction_deg"] = math.degrees(getattr(cur, "direction_rad", 0.0))
    return out


def load_uncertainty(path: str | Path) -> Uncertainty:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise UncertaintyError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    return parse_uncertainty(text, str(path))


def parse_uncertainty(text: str, where: str = "<uncertainty>") -> Uncertainty:
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UncertaintyError(f"{where}: not valid TOML: {exc}") from exc
    for k in doc:
        if k not in ("seed", "vehicle", "actuators", "sensors", "current", "initial_state"):
            raise UncertaintyError(f"{where}: unknown top-level key {k!r}")
    seed = doc.get("seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise UncertaintyError(f"{where}: seed must be an integer >= 0, got {seed!r}")

    def table(t: object, name: str) -> dict:
        if not isinstance(t, dict):
            raise UncertaintyError(f"{where}: [{name}] must be a table")
        return t

    entries: dict[str, Dist] = {}
    params = default_params().as_dict()
    vehicle = table(doc.get("vehicle", {}), "vehicle")
    # groups first, then single parameters override their group's entry
    for key in sorted(vehicle, key=lambda k: (k not in GROUPS, k)):
        what = f"{where}: [vehicle.{key}]"
        dist = parse_dist(vehicle[key], what)
        if key in GROUPS:
            for name in GROUPS[key]:
                entries[f"vehicle.{name}"] = dist
        elif key in params or key in DERIVED:
            entries[f"vehicle.{key}"] = dist
        else:
            raise UncertaintyError(f"{what}: unknown parameter or group (groups: "
                                   f"{sorted(GROUPS)}; derived: {list(DERIVED)})")
    if "vehicle.W_minus_B_n" in entries and "vehicle.W" in entries:
        raise UncertaintyError(f"{where}: [vehicle] W and W_minus_B_n both set W: keep one")
    for key, t in table(doc.get("actuators", {}), "actuators").items():
        if key not in ACTUATOR_KEYS:
            raise UncertaintyError(f"{where}: [actuators.{key}]: unknown key (one of "
                                   f"{list(ACTUATOR_KEYS)}; rates and lags are [vehicle] "
                                   "parameters)")
        entries[f"actuators.{key}"] = parse_dist(t, f"{where}: [actuators.{key}]")
    sensors = table(doc.get("sensors", {}), "sensors")
    for head, t in sensors.items():
        if head not in ("noise_std", "bias"):
            raise UncertaintyError(f"{where}: [sensors.{head}]: unknown (noise_std or bias)")
        for key, d in table(t, f"sensors.{head}").items():
            if key not in STATE_KEYS:
                raise UncertaintyError(f"{where}: [sensors.{head}.{key}]: unknown state key "
                                       f"(one of {list(STATE_KEYS)})")
            entries[f"sensors.{head}.{key}"] = parse_dist(d, f"{where}: [sensors.{head}.{key}]")
    for key, t in table(doc.get("current", {}), "current").items():
        if key not in CURRENT_KEYS:
            raise UncertaintyError(f"{where}: [current.{key}]: unknown key (one of "
                                   f"{list(CURRENT_KEYS)})")
        entries[f"current.{key}"] = parse_dist(t, f"{where}: [current.{key}]")
    for key, t in table(doc.get("initial_state", {}), "initial_state").items():
        if key not in STATE_KEYS:
            raise UncertaintyError(f"{where}: [initial_state.{key}]: unknown state key")
        entries[f"initial_state.{key}"] = parse_dist(t, f"{where}: [initial_state.{key}]")
    return Uncertainty(seed, tuple(sorted(entries.items())), where, text)


def apply_draw(scenario: Any, draw: dict[str, float]) -> Any:
    """A new Scenario with ``draw`` applied (the scenario and the shared tables untouched):
    vehicle parameters into ``plant.vehicle`` (clipped to their ranges), fin bias, sensor noise
    and bias, current, initial state."""
    p = default_params()
    vals = p.replace(**dict(scenario.plant.vehicle)).as_dict()
    vehicle: dict[str, float] = {}
    for name, v in draw.items():
        head, _, key = name.partition(".")
        if head == "vehicle" and key in vals:
            vehicle[key] = v
    fe = draw.get("vehicle.fin_effectiveness")
    if fe is not None:
        for k in FIN_COEFFS:
            vehicle[k] = vehicle.get(k, vals[k]) * fe
    if "vehicle.W_minus_B_n" in draw:
        vehicle["W"] = vehicle.get("B", vals["B"]) + draw["vehicle.W_minus_B_n"]
    for k, v in list(vehicle.items()):
        info = p.info[k]
        vehicle[k] = min(max(v, info.min), info.max)
    pl = scenario.plant
    bias = list(pl.fin_bias_rad)
    for i, k in enumerate(ACTUATOR_KEYS):
        if f"actuators.{k}" in draw:
            bias[i] = math.radians(draw[f"actuators.{k}"])
    std, nbias, init = list(pl.noise.std), list(pl.noise.bias), list(scenario.initial_state)
    for i, k in enumerate(STATE_KEYS):
        conv = math.radians if k in DEG_KEYS else float
        for head, vec in (("sensors.noise_std", std), ("sensors.bias", nbias),
                          ("initial_state", init)):
            if f"{head}.{k}" in draw:
                vec[i] = conv(draw[f"{head}.{k}"])
    std = [max(0.0, x) for x in std]
    noise = replace(pl.noise, std=tuple(std), bias=tuple(nbias),
                    seed=int(draw.get(SEED_KEY, pl.noise.seed)))
    changes: dict[str, Any] = {"vehicle": tuple(sorted({**dict(pl.vehicle),
                                                         **vehicle}.items())),
                               "fin_bias_rad": tuple(bias), "noise": noise}
    cur = _current_with(pl, draw)
    if cur is not None:
        changes["current"] = cur
    return replace(scenario, plant=replace(pl, **changes), initial_state=tuple(init))


def _current_with(pl: Any, draw: dict[str, float]) -> Any:
    """The plant's current (issue 11 part 1, ``plant_server.current``) with the drawn speed,
    direction and Gauss-Markov seed; None when the plant has no current and none is drawn."""
    cur = getattr(pl, "current", None)
    values: dict[str, Any] = {}
    if "current.speed_m_s" in draw:
        values["speed_m_s"] = max(0.0, draw["current.speed_m_s"])
    if "current.direction_deg" in draw:
        values["direction_rad"] = math.radians(draw["current.direction_deg"])
    if cur is None:
        if any(values.values()):
            raise UncertaintyError("the uncertainty file draws an ocean current but this "
                                   "plant has none ([plant.current], issue 11 part 1)")
        return None
    if CURRENT_SEED_KEY in draw:
        values["seed"] = int(draw[CURRENT_SEED_KEY])
    return replace(cur, **values)
