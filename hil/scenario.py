"""Scenario files: one mission per TOML file, headed by what it verifies (STYLE.md habit 10).

This module owns the whole file: it composes the plant's parser (:mod:`plant_server.scenario`:
``[scenario] duration_s``, ``[initial_state]``, ``[plant]``, the rate) and the autopilot's
(:mod:`autopilot.config`: ``[autopilot]``, ``[[references]]``), and adds ``[scenario] name``
and ``[acceptance]`` with ``[acceptance.when.<controller>]`` overrides that apply when that
alternative controller is selected. Parsing is strict; errors (:class:`ConfigError`) name the
key and the file. :func:`dump_scenario` writes the effective scenario a run's processes fly.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, fields, replace
from functools import cache
from pathlib import Path

import numpy as np

from autopilot import registry
from autopilot.config import (
    AutopilotConfig,
    ConfigError,
    parameters,
    parse_autopilot,
    parse_references,
)
from autopilot.gcs.settings import parse_gcs
from autopilot.params import values
from autopilot.reference import Schedule
from autopilot.vehicle_model import load_design_model
from hil.files import load_scenario_doc
from plant_server.plant import PlantOptions
from plant_server.scenario import ScenarioError, parse_plant_sections, plant_sections_toml


@dataclass(frozen=True)
class Acceptance:
    depth_error_end_m: float = 0.05
    heading_error_end_deg: float = 0.5
    roll_end_deg: float = 0.5
    surge_error_end_m_s: float = 0.02
    surge_from_segment: int = 1
    roll_max_deg: float = 10.0


@dataclass(frozen=True)
class Scenario:
    name: str
    path: str
    duration_s: float
    autopilot: AutopilotConfig
    schedule: Schedule
    initial_state: tuple[float, ...]
    plant: PlantOptions
    acceptance_base: Acceptance
    acceptance_when: dict[str, dict[str, float]]

    def controller_names(self) -> dict[str, str]:
        a = self.autopilot
        return {"surge": a.surge, "roll": a.roll, "depth": a.depth, "heading": a.heading}

    @property
    def acceptance(self) -> Acceptance:
        """The base criteria with the overrides of every selected alternative applied."""
        acc = self.acceptance_base
        for axis, choice in self.controller_names().items():
            over = self.acceptance_when.get(f"{axis}_{choice}")
            if over:
                acc = replace(acc, **over)
        return acc

    def with_controllers(self, **choices: str | None) -> Scenario:
        kw = {k: v for k, v in choices.items() if v is not None}
        return replace(self, autopilot=replace(self.autopilot, **kw)) if kw else self


def _num(v: object, key: str, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(float(v)):
        raise ConfigError(f"{where}: {key}: must be a finite number, got {v!r}")
    return float(v)


def _check_keys(table: object, allowed: set[str], name: str, where: str) -> None:
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: [{name}] must be a table, got {table!r}")
    for k in table:
        if k not in allowed:
            raise ConfigError(f"{where}: [{name}] unknown key {k!r}")


def _acceptance_fields(table: dict, name: str, where: str) -> dict[str, float]:
    allowed = {f.name for f in fields(Acceptance)}
    _check_keys(table, allowed, name, where)
    out: dict[str, float] = {}
    for k, v in table.items():
        out[k] = int(_num(v, f"{name}.{k}", where)) if k == "surge_from_segment" else _num(
            v, f"{name}.{k}", where)
    return out


#: what a scenario name may be: it names the run folder (runs/NAME-TRANSPORT)
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}")


def check_name(name: str, where: str) -> None:
    """A scenario name is one safe file-name component (it becomes the run folder's name):
    letters, digits, ``_ . + -``, not starting with a dot, no ``..``; else a ConfigError (a
    name like ``/etc`` or ``../../x`` wrote and unlinked files outside ``runs/``)."""
    if not _NAME.fullmatch(name) or ".." in name:
        raise ConfigError(f"{where}: scenario.name {name!r}: must be a plain name (letters, "
                          "digits, _ . + -; no path, no '..'): it names the run folder")


def _check_whole_numbers(doc: dict, where: str) -> None:
    """Counts must be TOML integers (``substeps = 2.5`` was flown as 2)."""
    plant = doc.get("plant", {})
    if isinstance(plant, dict) and "substeps" in plant:
        v = plant["substeps"]
        if isinstance(v, bool) or not isinstance(v, int):
            raise ConfigError(f"{where}: plant.substeps: must be a whole number, got {v!r}")


def wire_time_max_s(rate_hz: float = 100.0) -> float:
    """The longest mission the wire carries at ``rate_hz``: SIM_Tick's TickCounter (32 bits,
    read from the DBC's signal line) must hold the end marker, tick n = duration * rate
    (42,949,672.95 s, 497 days, at 100 Hz; the frame's time restores from the tick:
    protocol.can.ticktime). MAVLink carries the tick as a uint32 too and the time as a uint64
    of us. A scenario longer than that is refused at load."""
    return _tick_max() / rate_hz


@cache
def _tick_max() -> int:
    import protocol

    dbc = (Path(protocol.__file__).parent / "can" / "tork.dbc").read_text(encoding="utf-8")
    frame = dbc[dbc.index("SIM_Tick:"):]
    m = re.search(r"SG_ TickCounter : \d+\|\d+@\d[+-] \(1,0\) \[0\|(\d+)\]", frame)
    if m is None:
        raise AssertionError("tork.dbc: SIM_Tick has no TickCounter signal")
    return int(m.group(1))


def check_design(ap: AutopilotConfig, where: str) -> None:
    """Design every controller once on the configuration's design model, so that a design
    that cannot be made (e.g. no K_pz reaches the asked depth-loop speed) is a ConfigError at
    load, not a traceback when the run starts."""
    try:
        model = load_design_model(ap.design_model, ap.design_speed_m_s)
        designed = registry.design_all(ap, model)
    except (ValueError, ArithmeticError) as exc:
        raise ConfigError(f"{where}: controller design: {exc}") from None
    for unit, params in designed.items():
        bad = [f.name for f in fields(params) if not _finite(getattr(params, f.name))]
        if bad:
            raise ConfigError(f"{where}: controller design: {unit}: non-finite {bad}")


def _finite(v: object) -> bool:
    if isinstance(v, float):
        return math.isfinite(v)
    if isinstance(v, tuple | list):
        return all(_finite(x) for x in v)
    if hasattr(v, "dtype"):  # numpy arrays
        return bool(np.all(np.isfinite(v)))
    return True


def load_scenario(path: str | Path) -> Scenario:
    path = Path(path)
    where = str(path)
    doc = load_scenario_doc(path)
    _check_keys(doc, {"scenario", "autopilot", "references", "initial_state", "plant",
                      "acceptance", "gcs"}, "top level", where)
    parse_gcs(doc.get("gcs"), where)  # the ground station's own (autopilot/gcs/settings.py)
    sc = doc.get("scenario", {})
    _check_keys(sc, {"name", "duration_s"}, "scenario", where)
    name = sc.get("name", path.stem)
    if not isinstance(name, str):
        raise ConfigError(f"{where}: scenario.name must be a string")
    check_name(name, where)
    _check_whole_numbers(doc, where)
    schedule = parse_references(doc.get("references"), where)
    try:
        ps = parse_plant_sections(doc, where)
    except ScenarioError as exc:
        raise ConfigError(str(exc)) from None
    limit = wire_time_max_s(ps.rate_hz)
    if not ps.duration_s <= limit:
        raise ConfigError(f"{where}: scenario.duration_s = {ps.duration_s:g} s is longer than "
                          f"the wire carries at {ps.rate_hz:g} Hz (SIM_Tick.TickCounter ends at "
                          f"tick {_tick_max():,}: {limit:,.2f} s)")
    ap = parse_autopilot(doc.get("autopilot", {}), where)
    check_design(ap, where)

    acc_doc = doc.get("acceptance", {})
    _check_keys(acc_doc, {f.name for f in fields(Acceptance)} | {"when"}, "acceptance", where)
    acc_doc = dict(acc_doc)
    when_doc = acc_doc.pop("when", {})
    if not isinstance(when_doc, dict):
        raise ConfigError(f"{where}: [acceptance.when] must be a table, got {when_doc!r}")
    base = Acceptance(**_acceptance_fields(acc_doc, "acceptance", where))
    when: dict[str, dict[str, float]] = {}
    valid = set(registry.acceptance_keys())
    for key, table in when_doc.items():
        if key not in valid:
            raise ConfigError(f"{where}: [acceptance.when.{key}]: unknown controller "
                              f"(one of {sorted(valid)})")
        when[key] = _acceptance_fields(table, f"acceptance.when.{key}", where)
    return Scenario(name, where, ps.duration_s, ap, schedule, ps.initial_state, ps.plant,
                    base, when)


# --- writing a scenario back (the orchestrator hands its effective scenario to the processes) --

def _toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dump_scenario(s: Scenario) -> str:
    """TOML that :func:`load_scenario` reads back to an equal scenario. The ``[autopilot]``
    part is every parameter of the table (autopilot.config.parameters()) under its scenario
    key, each with its ground-station name and unit: the specs, never derived gains, so the
    child processes design from the same specs through the same validation."""
    out = [f"# effective scenario of a run (from {s.path})", "", "[scenario]",
           f"name = {_toml_value(s.name)}", f"duration_s = {_toml_value(s.duration_s)}"]
    given = values(s.autopilot)
    table = None
    for p in parameters():
        head, _, key = p.key.rpartition(".")
        if head != table:
            table = head
            out += ["", f"[autopilot.{head}]" if head else "[autopilot]"]
        unit = f", {p.unit}" if p.unit else ""
        out.append(f"{key} = {_toml_value(given[p.key])}  # {p.name}{unit}")
    for seg in s.schedule.segments:
        out += ["", "[[references]]", f"t0_s = {_toml_value(seg.t0_s)}",
                f"t1_s = {_toml_value(seg.t1_s)}", f"u_m_s = {_toml_value(seg.u_m_s)}",
                f"depth_m = {_toml_value(seg.depth_m)}",
                f"heading_deg = {_toml_value(math.degrees(seg.heading_rad))}"]
    out += ["", *plant_sections_toml(s.initial_state, s.plant), "", "[acceptance]"]
    out += [f"{f.name} = {_toml_value(getattr(s.acceptance_base, f.name))}"
            for f in fields(s.acceptance_base)]
    for key, over in s.acceptance_when.items():
        out += ["", f"[acceptance.when.{key}]"] + [f"{k} = {_toml_value(v)}"
                                                   for k, v in over.items()]
    return "\n".join(out) + "\n"
