"""What the autopilot knows of the vehicle: the design model file, evaluated at a design speed.

``autopilot/data/remus100_design.toml`` is written by ``hil design-model`` from the plant's
parameter file (the autopilot imports nothing of the plant). Two sources:

* ``tables`` (default): the thesis's pseudo-inverse decoupling of the full model built from
  Tables 3.1-3.5, evaluated at any design speed u0. It is the vehicle the plant simulates, and
  its numbers match the thesis's own Sec 5.3 and (6.5) models to the tables' rounding.
* ``thesis``: the numbers the thesis printed, valid at u0 = 1.54 m/s only. Its pitch model (5.7)
  cannot be derived from the tables (docs/reproduction.md), so designs on it are for
  reproducing the thesis, not for flying the tables' vehicle.

Text and documents in, models out; the one file read here is the package's own data, the
shipped design model (importlib.resources, parsed once).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path

from autopilot.controllers.models import LateralModel, PitchModel

DATA_NAME = "data/remus100_design.toml"  # package data (read with importlib.resources)
DESIGN_PATH = Path(__file__).with_name("data") / "remus100_design.toml"
THESIS_U0 = 1.54
SOURCES = ("tables", "thesis")


class DesignModelError(ValueError):
    """A design model that cannot be built: the message names the file and the key."""


@dataclass(frozen=True, slots=True)
class Limits:
    fin_max_rad: float
    x_prop_min_n: float
    x_prop_max_n: float
    k_prop_max_nm: float


@dataclass(frozen=True, slots=True)
class SurgeModel:
    f_uu: float
    f_u0: float
    b_u: float


@dataclass(frozen=True, slots=True)
class RollModel:
    f_sin_phi: float
    f_pp: float
    b_p: float


@dataclass(frozen=True, slots=True)
class PitchLinear:
    """(5.7): q_dot = A32 theta + A33 q + B3 delta_s (and z_dot = -u0 theta)."""

    A32: float
    A33: float
    B3: float


@dataclass(frozen=True, slots=True)
class DesignModel:
    source: str
    u0: float
    limits: Limits
    surge: SurgeModel
    roll: RollModel
    pitch: PitchModel
    pitch_linear: PitchLinear
    lateral: LateralModel

    def lateral_AB(self) -> tuple[list[list[float]], list[float]]:
        """(6.8): A, B on x = [v, r, psi]."""
        m = self.lateral
        A = [[m.fv_v, m.fv_r, 0.0], [m.fr_v, m.fr_r, 0.0], [0.0, 1.0, 0.0]]
        return A, [m.b_v, m.b_r, 0.0]


def _num(table: dict, key: str, where: str) -> float:
    if key not in table:
        raise DesignModelError(f"{where}: missing {key!r}")
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise DesignModelError(f"{where}: {key!r} must be a finite number")
    return float(v)


def _poly(table: dict, key: str, u0: float, where: str) -> float:
    if key not in table:
        raise DesignModelError(f"{where}: missing {key!r}")
    a = table[key]
    if not (isinstance(a, list) and len(a) == 3
            and all(isinstance(x, int | float) and math.isfinite(x) for x in a)):
        raise DesignModelError(f"{where}: {key!r} must be [a0, a1, a2]")
    return float(a[0] + a[1] * u0 + a[2] * u0 * u0)


@cache
def _shipped_doc() -> dict:
    """The package's own design model file (package data, through importlib.resources)."""
    text = resources.files("autopilot").joinpath(DATA_NAME).read_text(encoding="utf-8")
    return parse_design_text(text, str(DESIGN_PATH))


def parse_design_text(text: str, where: str = "<design model>") -> dict:
    """The TOML document of a design model file's text."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignModelError(f"{where}: {exc}") from exc


def load_design_model(source: str = "tables", u0: float = THESIS_U0,
                      doc: dict | None = None, where: str = str(DESIGN_PATH)) -> DesignModel:
    """The design model ``source`` at design speed ``u0`` (m/s), from ``doc`` (a parsed design
    model file, :func:`parse_design_text`; default: the shipped one)."""
    if source not in SOURCES:
        raise DesignModelError(f"design model source must be one of {SOURCES}, got {source!r}")
    if not (math.isfinite(u0) and u0 > 0.0):
        raise DesignModelError(f"design speed must be > 0, got {u0}")
    if doc is None:
        doc = _shipped_doc()
    lim = doc["limits"]
    limits = Limits(*(_num(lim, k, where) for k in
                      ("fin_max_rad", "x_prop_min_n", "x_prop_max_n", "k_prop_max_nm")))
    t = doc["tables"]
    surge = SurgeModel(_num(t["surge"], "f_uu", where), _num(t["surge"], "f_u0", where),
                       _num(t["surge"], "b_u", where))
    roll = RollModel(_num(t["roll"], "f_sin_phi", where), _num(t["roll"], "f_pp", where),
                     _num(t["roll"], "b_p", where))
    if source == "tables":
        lon, lat = t["lon"], t["lat"]

        def q(k: str) -> float:
            return _poly(lon, "f_q." + k, u0, where + " [tables.lon]")

        def L(k: str) -> float:
            return _poly(lat, k, u0, where + " [tables.lat]")

        pitch = PitchModel(q("sin_theta"), q("cos_theta"), q("w"), q("q"), q("w|w|"), q("q|q|"),
                           q("w^2"), q("q^2"), q("wq"), q("const"),
                           _poly(lon, "b_q", u0, where + " [tables.lon]"))
        lateral = LateralModel(L("f_v.v"), L("f_v.r"), L("f_v.v|v|"), L("f_v.r|r|"),
                               L("f_r.v"), L("f_r.r"), L("f_r.v|v|"), L("f_r.r|r|"),
                               L("b_v"), L("b_r"))
        pitch_linear = PitchLinear(pitch.sin_theta, pitch.q, pitch.b_q)
    else:
        if abs(u0 - THESIS_U0) > 1e-9:
            raise DesignModelError(f"the thesis's printed models hold at u0 = {THESIS_U0} m/s "
                                   f"only, not {u0}")
        lon, lat, pl = doc["thesis"]["lon"], doc["thesis"]["lat"], doc["thesis"]["pitch"]
        w = where + " [thesis]"
        pitch = PitchModel(_num(lon, "f_q.sin_theta", w), 0.0, 0.0, _num(lon, "f_q.q", w), 0.0,
                           _num(lon, "f_q.q|q|", w), 0.0, _num(lon, "f_q.q^2", w), 0.0,
                           _num(lon, "f_q.const", w), _num(lon, "b_q", w))
        lateral = LateralModel(*(_num(lat, k, w) for k in (
            "f_v.v", "f_v.r", "f_v.v|v|", "f_v.r|r|", "f_r.v", "f_r.r", "f_r.v|v|", "f_r.r|r|",
            "b_v", "b_r")))
        pitch_linear = PitchLinear(_num(pl, "A32", w), _num(pl, "A33", w), _num(pl, "B3", w))
    return DesignModel(source, u0, limits, surge, roll, pitch, pitch_linear, lateral)
