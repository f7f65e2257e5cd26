"""Vehicle parameters: the REMUS-100 coefficients of Yalman (2017) Tables 3.1-3.5.

One TOML file (``plant_server/data/remus100.toml``) is the vehicle's parameter table: every
value (the default) with its unit, physical-plausibility range [min, max] and source; this
module parses it into a frozen, typed :class:`VehicleParams` (``info`` keeps the metadata).
Text in, values out (:func:`parse_params`); the one file read here is the package's own data,
the shipped table (:func:`default_params`, through importlib.resources); a user's file is read
by :func:`hil.files.load_params`.
Loading is strict: a missing key, an unknown key, a wrong type, a non-finite value, a range
with min > max or a value outside its range raises :class:`ParamsError` naming the key and the
file, and nothing is returned. ``replace`` checks against the same ranges.

SNAME names throughout (``X_uu`` is X_{u|u|}, ``M_uuds`` is M_{uu delta_s}, ``Y_rdot`` is
Y_{r-dot}); SI units, radians.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

DATA_NAME = "data/remus100.toml"  # package data (read with importlib.resources)
DEFAULT_PATH = Path(__file__).with_name("data") / "remus100.toml"

#: The TOML tables and the parameters each must hold, in file order.
GROUPS: dict[str, tuple[str, ...]] = {
    "rigid_body": (
        "m", "W", "B", "I_x", "I_y", "I_z", "I_xy", "I_xz", "I_yz", "rho",
        "x_G", "y_G", "z_G", "x_B", "y_B", "z_B",
    ),
    "added_mass": (
        "X_udot", "Y_vdot", "Y_rdot", "Z_wdot", "Z_qdot", "K_pdot", "M_wdot", "M_qdot",
        "N_vdot", "N_rdot",
    ),
    "damping_quadratic": (
        "X_uu", "Y_vv", "Y_rr", "Z_ww", "Z_qq", "K_pp", "M_ww", "M_qq", "N_vv", "N_rr",
    ),
    "damping_linear": ("X_u", "Y_v", "Y_r", "Z_w", "Z_q", "K_p", "M_w", "M_q", "N_v", "N_r"),
    "lift": ("Y_uv", "Y_ur", "Z_uw", "Z_uq", "M_uw", "M_uq", "N_uv", "N_ur"),
    "fins": ("Y_uudr", "Z_uuds", "M_uuds", "N_uudr", "x_fin"),
    "actuators": (
        "fin_max_rad", "fin_rate_max_rad_s", "x_prop_min_n", "x_prop_max_n", "thrust_tau_s",
        "k_prop_max_nm", "k_prop_tau_s",
    ),
}

ENTRY_KEYS_REQUIRED = ("value", "unit", "min", "max", "source")
ENTRY_KEYS_OPTIONAL = ("note",)


class ParamsError(ValueError):
    """A parameter file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True, slots=True)
class ParamInfo:
    unit: str
    source: str
    note: str = ""
    min: float = -math.inf  # physical plausibility, inclusive
    max: float = math.inf
    default: float = math.nan  # the file's value


@dataclass(frozen=True, slots=True)
class VehicleParams:
    """The REMUS coefficients, SI units. Field names are the SNAME names of the thesis."""

    # Table 3.1
    m: float
    W: float
    B: float
    I_x: float
    I_y: float
    I_z: float
    I_xy: float
    I_xz: float
    I_yz: float
    rho: float
    x_G: float
    y_G: float
    z_G: float
    x_B: float
    y_B: float
    z_B: float
    # Table 3.2
    X_udot: float
    Y_vdot: float
    Y_rdot: float
    Z_wdot: float
    Z_qdot: float
    K_pdot: float
    M_wdot: float
    M_qdot: float
    N_vdot: float
    N_rdot: float
    # Table 3.3
    X_uu: float
    Y_vv: float
    Y_rr: float
    Z_ww: float
    Z_qq: float
    K_pp: float
    M_ww: float
    M_qq: float
    N_vv: float
    N_rr: float
    # linear damping (not in the tables)
    X_u: float
    Y_v: float
    Y_r: float
    Z_w: float
    Z_q: float
    K_p: float
    M_w: float
    M_q: float
    N_v: float
    N_r: float
    # Table 3.5
    Y_uv: float
    Y_ur: float
    Z_uw: float
    Z_uq: float
    M_uw: float
    M_uq: float
    N_uv: float
    N_ur: float
    # Table 3.4 and (3.74)
    Y_uudr: float
    Z_uuds: float
    M_uuds: float
    N_uudr: float
    x_fin: float
    # actuators (assumed, see the TOML notes)
    fin_max_rad: float
    fin_rate_max_rad_s: float
    x_prop_min_n: float
    x_prop_max_n: float
    thrust_tau_s: float
    k_prop_max_nm: float
    k_prop_tau_s: float
    # unit, source and note of every value, for docs and reports
    info: dict[str, ParamInfo] = field(default_factory=dict, compare=False, repr=False)
    path: str = field(default="", compare=False, repr=False)

    def replace(self, **changes: float) -> VehicleParams:
        """A copy with some values changed (checked like a file: finite floats, known names,
        within the file's ranges)."""
        for key, value in changes.items():
            if key not in _FIELD_NAMES:
                raise ParamsError(f"unknown parameter {key!r}")
            _check_value(key, value, "<replace>", info=self.info.get(key))
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in _FIELD_NAMES}


_FIELD_NAMES: tuple[str, ...] = tuple(n for names in GROUPS.values() for n in names)
assert set(_FIELD_NAMES) == {
    f.name for f in dataclasses.fields(VehicleParams) if f.name not in ("info", "path")
}, "GROUPS and VehicleParams disagree"


def _number(value: Any, what: str, where: str, label: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParamsError(f"{where}: {label}: {what} must be a number, got {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value):
        raise ParamsError(f"{where}: {label}: {what} must be finite, got {value}")
    return value


def _check_value(key: str, value: Any, where: str, label: str | None = None,
                 info: ParamInfo | None = None) -> float:
    """``key`` is the parameter name; ``label`` how the message names it (default: key);
    ``info`` its range."""
    label = label or key
    value = _number(value, "value", where, label)
    if info is not None and not info.min <= value <= info.max:
        raise ParamsError(f"{where}: {label}: value {value:g} is outside [{info.min:g}, "
                          f"{info.max:g}] {info.unit}")
    return value


def parse_params(text: str, where: str = "<vehicle parameters>") -> VehicleParams:
    """Parse and check the text of a vehicle parameter file (``where`` names it in errors);
    raise :class:`ParamsError` on any defect. Reading a file: :func:`hil.files.load_params`."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParamsError(f"{where}: not valid TOML: {exc}") from exc

    allowed_top = set(GROUPS) | {"meta"}
    for top in doc:
        if top not in allowed_top:
            raise ParamsError(f"{where}: unknown table [{top}]")
    values: dict[str, float] = {}
    info: dict[str, ParamInfo] = {}
    for group, names in GROUPS.items():
        table = doc.get(group)
        if not isinstance(table, dict):
            raise ParamsError(f"{where}: missing table [{group}]")
        for key in table:
            if key not in names:
                raise ParamsError(f"{where}: [{group}] unknown key {key!r}")
        for key in names:
            qkey = f"[{group}] {key}"
            if key not in table:
                raise ParamsError(f"{where}: {qkey}: missing")
            entry = table[key]
            if not isinstance(entry, dict):
                raise ParamsError(f"{where}: {qkey}: must be a table "
                                  "{value, unit, min, max, source}")
            for ek in entry:
                if ek not in ENTRY_KEYS_REQUIRED + ENTRY_KEYS_OPTIONAL:
                    raise ParamsError(f"{where}: {qkey}: unknown field {ek!r}")
            for ek in ENTRY_KEYS_REQUIRED:
                if ek not in entry:
                    raise ParamsError(f"{where}: {qkey}: missing field {ek!r}")
            for ek in ("unit", "source", "note"):
                if ek in entry and not isinstance(entry[ek], str):
                    raise ParamsError(f"{where}: {qkey}: {ek} must be a string")
            lo = _number(entry["min"], "min", where, qkey)
            hi = _number(entry["max"], "max", where, qkey)
            if lo > hi:
                raise ParamsError(f"{where}: {qkey}: min {lo:g} > max {hi:g}")
            meta = ParamInfo(entry["unit"], entry["source"], entry.get("note", ""), lo, hi)
            values[key] = _check_value(key, entry["value"], where, qkey, meta)
            info[key] = dataclasses.replace(meta, default=values[key])
    if values["x_prop_min_n"] >= values["x_prop_max_n"]:
        raise ParamsError(f"{where}: [actuators] x_prop_min_n must be < x_prop_max_n")
    return VehicleParams(**values, info=info, path=where)


_DEFAULT: VehicleParams | None = None


def default_params() -> VehicleParams:
    """The REMUS parameters of the thesis's tables (loaded once, then shared: it is frozen)."""
    global _DEFAULT
    if _DEFAULT is None:
        text = resources.files("plant_server").joinpath(DATA_NAME).read_text(encoding="utf-8")
        _DEFAULT = parse_params(text, str(DEFAULT_PATH))
    return _DEFAULT
