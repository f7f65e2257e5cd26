"""The MAVLink parameter protocol over the parameter table (PARAM_REQUEST_LIST / READ / SET,
PARAM_VALUE), and the TOML text a set is saved as (the file itself is written and read in hil:
:mod:`hil.files`).

Parameters: the controllers' table (:func:`autopilot.config.parameters`) in its order, then
the ground station's (:func:`autopilot.gcs.settings.gcs_parameters`); the index is the
position. A value is the scenario key's, in its unit (degrees where the key says ``_deg``).
Types: a number is MAV_PARAM_TYPE_REAL32; a flag or a choice is MAV_PARAM_TYPE_INT32 (the
choice's code, as in ``parameters.json``), carried C-cast in the float field as ArduPilot does
(AUTOPILOT_VERSION says MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST).

A number arrives as a float32; it is taken as the shortest decimal that float32 rounds to
(1.2, not 1.2000000476837158), so a value typed into a GCS is the value flown and saved.
A set is checked by the table (range, type, the cross-parameter constraints of the design) on
the whole configuration it makes; a refused set (unknown name, out of range, not a code,
refused while armed) is answered with a STATUSTEXT saying why and, for a known name, the
PARAM_VALUE of the value still in force. An accepted set is answered with its PARAM_VALUE at
once, saved (:meth:`ParamServer.flush`: at most once a second, and at the end), and handed to
the vehicle, which applies it at the next tick boundary
(re-designing the derived gains). Refused while armed: every parameter whose ``in_flight`` is
false in the table (the controller choices, the design model and speed, the control rate,
DEPTH_SCHED, DEPTH_FQ_W, GCS_ARM_START, the home position): they change what the controllers
are, not a gain. AP_RATE_HZ is refused always (the plant ticks at the scenario's rate: set it
there) and never loaded from a saved file. With a C build every controller parameter is
refused while armed (its state cannot be carried over a re-design).
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cache
from typing import Any

import numpy as np

from autopilot.config import AutopilotConfig, parameters, parse_autopilot
from autopilot.gcs.settings import GcsConfig, gcs_parameters, parse_gcs
from autopilot.params import ConfigError, Param, spec_fields
from protocol.generated import mavlink_tork as mavlink

__all__ = ["SCENARIO_KEYS", "ParamServer", "SetResult", "apply_saved", "decimal32", "saved_text"]

SCENARIO_KEYS = frozenset({"rate_hz"})  # the plant's too: set in the scenario only

_TYPE = {"float": mavlink.MAV_PARAM_TYPE_REAL32, "bool": mavlink.MAV_PARAM_TYPE_INT32,
         "choice": mavlink.MAV_PARAM_TYPE_INT32}


@dataclass(frozen=True)
class SetResult:
    """What a PARAM_SET did: replies, and the new configurations (None: refused)."""
    replies: list
    config: AutopilotConfig | None = None
    gcs: GcsConfig | None = None
    text: str = ""


def decimal32(value: float) -> float:
    """The shortest decimal that float32 rounds to ``value`` (a GCS's float field)."""
    return float(str(np.float32(value)))


def _nest(flat: dict[str, Any]) -> tuple[dict, dict]:
    """{key: value} (``table.field`` for a subtable, ``gcs.`` for the GCS) into the
    ``[autopilot]`` table and the ``[gcs]`` table."""
    ap: dict[str, Any] = {}
    gcs: dict[str, Any] = {}
    for key, v in flat.items():
        head, _, tail = key.partition(".")
        if head == "gcs":
            gcs[tail] = v
        elif tail:
            ap.setdefault(head, {})[tail] = v
        else:
            ap[key] = v
    return ap, gcs


@cache
def _paths() -> tuple[tuple[str, str | None, str], ...]:
    """(key, holder, field) of every parameter: holder None = the config itself, "gcs" =
    the GcsConfig, else the config's spec field (walked once: reading is then getattr)."""
    tables = {cls.TABLE: name for name, cls in spec_fields(AutopilotConfig)}
    out = []
    for p in parameters():
        head, _, tail = p.key.partition(".")
        out.append((p.key, tables[head], tail) if tail else (p.key, None, head))
    out += [(p.key, "gcs", p.key.partition(".")[2]) for p in gcs_parameters()]
    return tuple(out)


def _flat(cfg: AutopilotConfig, gcs: GcsConfig) -> dict[str, Any]:
    """{key: value} of every parameter (``gcs.`` keys for the GCS's)."""
    out = {}
    for key, holder, name in _paths():
        obj = cfg if holder is None else gcs if holder == "gcs" else getattr(cfg, holder)
        out[key] = getattr(obj, name)
    return out


def _with(cfg: AutopilotConfig, gcs: GcsConfig, key: str, value: Any
          ) -> tuple[AutopilotConfig, GcsConfig]:
    """The configurations with ``key`` = ``value``, checked by the table (dataclass
    ``replace`` runs the checks of the spec and of the configuration)."""
    found = {k: (h, n) for k, h, n in _paths()}.get(key)
    if found is None:
        raise ConfigError(f"unknown key {key}")
    holder, name = found
    if holder == "gcs":
        return cfg, replace(gcs, **{name: value})
    if holder is None:
        return replace(cfg, **{name: value}), gcs
    return replace(cfg, **{holder: replace(getattr(cfg, holder), **{name: value})}), gcs


class ParamServer:
    """The parameter protocol of one vehicle (module docstring); ``store``: called with the
    TOML text (:func:`saved_text`) of the accepted sets to keep them (None: not saved; a file:
    :func:`hil.files.file_store`)."""

    def __init__(self, cfg: AutopilotConfig, gcs: GcsConfig,
                 store: Callable[[str], None] | None = None, live: bool = True) -> None:
        self.live = live  # sets while armed (the Python controllers; a C build: disarmed)
        self.params: tuple[Param, ...] = parameters() + gcs_parameters()
        self.by_name = {p.name: i for i, p in enumerate(self.params)}
        self.cfg, self.gcs = cfg, gcs
        self.store = store
        self.accepted = 0
        self.refused = 0
        self._values = _flat(cfg, gcs)
        self.dirty = False
        self._saved_s = -math.inf

    def flush(self, now_s: float | None = None, every_s: float = 1.0) -> bool:
        """Hand the accepted sets to ``store``: at once without ``now_s``, else at most every
        ``every_s`` (a burst of sets is one write). True when written."""
        if not self.dirty or now_s is not None and now_s - self._saved_s < every_s:
            return False
        self.store(saved_text(self.cfg, self.gcs))
        self.dirty = False
        if now_s is not None:
            self._saved_s = now_s
        return True

    def __len__(self) -> int:
        return len(self.params)

    def value(self, i: int) -> float:
        """The number a ground station holds for parameter ``i`` (a choice's code)."""
        p = self.params[i]
        return float(p.code(self._values[p.key]))

    def message(self, i: int) -> mavlink.MAVLink_param_value_message:
        p = self.params[i]
        return mavlink.MAVLink_param_value_message(p.name.encode("ascii"), self.value(i),
                                                   _TYPE[p.type], len(self.params), i)

    def all(self) -> list:
        return [self.message(i) for i in range(len(self.params))]

    def read(self, param_id: str, index: int) -> list:
        """PARAM_REQUEST_READ: by index (>= 0) or, with index -1, by name; unknown: nothing."""
        if 0 <= index < len(self.params):
            return [self.message(index)]
        i = self.by_name.get(param_id)
        return [] if i is None or index != -1 else [self.message(i)]

    def _decode(self, p: Param, value: float) -> Any:
        if not math.isfinite(value):
            raise ConfigError(f"{p.name}: not finite")
        if p.type == "float":  # the shortest decimal of the wire's float32 (as a GCS shows it)
            return decimal32(value)
        code = int(round(value))
        if abs(value - code) > 1e-6:
            raise ConfigError(f"{p.name}: an integer, got {value:g}")
        if p.type == "bool":
            if code not in (0, 1):
                raise ConfigError(f"{p.name}: 0 or 1, got {code}")
            return bool(code)
        codes = p.codes or tuple(range(len(p.choices)))
        if code not in codes:
            raise ConfigError(f"{p.name}: one of {list(codes)}, got {code}")
        return p.choices[codes.index(code)]

    def set(self, param_id: str, value: float, armed: bool) -> SetResult:
        """PARAM_SET of ``param_id`` to ``value`` (module docstring)."""
        i = self.by_name.get(param_id)
        if i is None:
            self.refused += 1
            return SetResult([], text=f"PARAM_SET: unknown {param_id[:30]}")
        p = self.params[i]
        try:
            if p.key in SCENARIO_KEYS:
                raise ConfigError(f"{p.name}: set it in the scenario")
            if armed and not (p.in_flight and (self.live or p.key.startswith("gcs."))):
                raise ConfigError(f"{p.name}: only disarmed")
            new = self._decode(p, float(value))
            if new == self._values[p.key] and type(new) is type(self._values[p.key]):
                cfg, gcs = self.cfg, self.gcs  # unchanged: accepted, nothing re-designed
            else:
                cfg, gcs = _with(self.cfg, self.gcs, p.key, new)
        except (ConfigError, TypeError, ValueError) as exc:
            self.refused += 1
            return SetResult([self.message(i)], text=f"refused {exc}"[:50])
        self.accepted += 1
        self.cfg, self.gcs = cfg, gcs
        self._values = _flat(cfg, gcs)
        self.dirty = self.store is not None
        return SetResult([self.message(i)], cfg, gcs)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return json.dumps(v)


def saved_text(cfg: AutopilotConfig, gcs: GcsConfig) -> str:
    """``[autopilot]`` (with its subtables) and ``[gcs]`` as TOML text (floats by repr: read
    back bit for bit); :func:`hil.files.save_gcs_params` writes it atomically."""
    ap_table, gcs_table = _nest(_flat(cfg, gcs))
    lines = ["# parameters set by a ground station (autopilot --gcs-params loads them)",
             "[autopilot]"]
    subs = []
    for k, v in ap_table.items():
        if isinstance(v, dict):
            subs.append((k, v))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    for name, table in subs + [("gcs", gcs_table)]:
        lines.append("")
        lines.append(f"[{'autopilot.' if name != 'gcs' else ''}{name}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def apply_saved(text: str, cfg: AutopilotConfig, gcs: GcsConfig, where: str = "<saved>"
                ) -> tuple[AutopilotConfig, GcsConfig]:
    """``cfg`` and ``gcs`` with the values of a saved TOML text over them (every value checked
    again by the table; ``where`` names the file in errors). Reading the file (a missing one:
    as they are): :func:`hil.files.load_gcs_params`."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: cannot read saved parameters: {exc}") from None
    flat = _flat(cfg, gcs)
    saved_ap = doc.get("autopilot", {})
    for k, v in saved_ap.items():
        if isinstance(v, dict):
            flat.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        elif k not in SCENARIO_KEYS:
            flat[k] = v
    flat.update({f"gcs.{k}": v for k, v in doc.get("gcs", {}).items()})
    ap_table, gcs_table = _nest(flat)
    return parse_autopilot(ap_table, where), parse_gcs(gcs_table, where)
