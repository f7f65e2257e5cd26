"""The parameter table's machinery: how a controller parameter is declared, found and checked.

A parameter is declared once, as a field of a spec dataclass (:mod:`autopilot.specs`) or of
:class:`autopilot.config.AutopilotConfig`, with :func:`param`: its ground-station name
(<= 16 characters, ``DEPTH_MU1``), unit, range, default, source, a one-line description and
whether it may change in flight (as PX4's parameter YAML and ArduPilot's ``@Param`` blocks
do). Everything else follows from these declarations: the scenario key it is read under
(``[autopilot.<table>] <field>``), the one validation (:func:`check_fields`, run by each
dataclass's ``__post_init__``, so a ``dataclasses.replace`` is checked too), the generated C
range constants, ``autopilot/data/parameters.json`` and ``docs/parameters.md``.

Units: a parameter keeps the unit of its scenario key (degrees at that edge, ``theta_bar_deg``);
``si`` says how the value reaches the SI quantity the design and the C twin use ("deg":
radians, "per": its reciprocal, for rate_hz -> dt).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import MISSING, dataclass, field, fields, replace
from typing import Any


class ConfigError(ValueError):
    """A configuration that cannot be flown; the message names the key (and the file)."""


#: the MAVLink / parameters.json type of each Python type a parameter may have
TYPES = {"float": "Float", "bool": "Int32", "choice": "Int32"}
GCS_NAME_MAX = 16  # MAVLink PARAM_VALUE.param_id


@dataclass(frozen=True, slots=True)
class Param:
    """One parameter's metadata. ``key``, ``type`` and ``default`` are filled in when the table
    is walked (:func:`walk`): they follow from where and how the field is declared."""

    name: str  # as a ground station shows it, <= 16 characters
    unit: str  # of the scenario value ("" for a pure number, a choice or a flag)
    min: float | None
    max: float | None
    source: str  # thesis table / equation, or "implementation choice: why"
    description: str  # one line
    in_flight: bool = True  # may be set while armed (else only on the ground)
    choices: tuple[str, ...] = ()  # a choice's values
    codes: tuple[int, ...] = ()  # their numbers (ground station, C); default 0, 1, ...
    si: str = ""  # "" the value itself, "deg" radians, "per" 1 / value
    c_field: str = ""  # the ap_params_t field that carries si(value) unchanged
    key: str = ""  # the scenario key under [autopilot]: "depth_switched.mu1"
    type: str = ""  # "float", "bool" or "choice"
    default: Any = None

    def to_si(self, value: float) -> float:
        """The SI quantity the design and the C twin see for ``value``."""
        if self.si == "deg":
            return math.radians(value)
        if self.si == "per":
            return 1.0 / value
        return value

    def si_range(self) -> tuple[float, float]:
        """(min, max) of :meth:`to_si` over the declared range (a reciprocal swaps them)."""
        lo, hi = self.to_si(self.min), self.to_si(self.max)
        return (hi, lo) if self.si == "per" else (lo, hi)

    def code(self, value: Any) -> int | float:
        """The number a ground station (and the C struct) holds for ``value``."""
        if self.type == "choice":
            i = self.choices.index(value)
            return self.codes[i] if self.codes else i
        if self.type == "bool":
            return int(value)
        return float(value)


def param(default: Any, name: str, unit: str, lo: float | None, hi: float | None, source: str,
          description: str, **kw: Any) -> Any:
    """A dataclass field declaring one parameter (see :class:`Param` for ``kw``)."""
    return field(default=default, metadata={"param": Param(name, unit, lo, hi, source,
                                                           description, **kw)})


def spec(table: str) -> Callable[[type], type]:
    """Class decorator: a frozen dataclass of parameters read from ``[autopilot.<table>]``,
    checked by :func:`check_fields` when made (and by ``dataclasses.replace``)."""
    def wrap(cls: type) -> type:
        def __post_init__(self: Any) -> None:
            check_fields(self, f"autopilot.{table}")

        cls.TABLE = table
        cls.__post_init__ = __post_init__
        return dataclass(frozen=True)(cls)

    return wrap


def spec_field(spec_cls: type) -> Any:
    """A dataclass field holding a spec: its parameters are declared inside ``spec_cls``."""
    return field(default_factory=spec_cls, metadata={"spec": spec_cls})


def _kind(f: Any, meta: Param) -> str:
    if meta.choices:
        return "choice"
    return "bool" if f.type in (bool, "bool") else "float"


def declared(cls: type) -> list[Param]:
    """The parameters declared directly on ``cls`` (key = the field name), with type and
    default filled in."""
    out = []
    for f in fields(cls):
        meta = f.metadata.get("param")
        if meta is not None:
            default = f.default if f.default is not MISSING else None
            out.append(replace(meta, key=f.name, type=_kind(f, meta), default=default))
    return out


def _check(p: Param, value: Any, label: str) -> Any:
    if p.type == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{label}: must be true or false, got {value!r}")
        return value
    if p.type == "choice":
        if value not in p.choices:
            raise ConfigError(f"{label}: must be one of {p.choices}, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{label}: must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{label}: must be finite, got {value}")
    if not p.min <= value <= p.max:
        unit = f" {p.unit}" if p.unit else ""
        raise ConfigError(f"{label}: must be in [{p.min:g}, {p.max:g}]{unit}, got {value:g}")
    return value


def check_fields(obj: Any, prefix: str) -> None:
    """Check every declared parameter of the dataclass ``obj`` (type, finiteness, range,
    choices; ints become floats), then its cross-parameter constraints (``obj.check()``,
    which raises ValueError); every error names ``prefix.key``."""
    for p in declared(type(obj)):
        value = _check(p, getattr(obj, p.key), f"{prefix}.{p.key}")
        if value is not getattr(obj, p.key):
            object.__setattr__(obj, p.key, value)
    check = getattr(obj, "check", None)
    if check is not None:
        try:
            check()
        except ConfigError:
            raise
        except ValueError as exc:
            raise ConfigError(f"{prefix}: {exc}") from None


def spec_fields(cls: type) -> list[tuple[str, type]]:
    """(field name, spec class) of every spec field of the config class ``cls``."""
    return [(f.name, f.metadata["spec"]) for f in fields(cls) if "spec" in f.metadata]


def walk(cls: type, c_units: dict[type, str]) -> list[Param]:
    """Every parameter of the config class ``cls``: its own, then those of each spec field
    (keys ``<table>.<field>``; a C field is prefixed by the unit's ap_params_t field,
    ``c_units[spec]``)."""
    out = declared(cls)
    for _, spec_cls in spec_fields(cls):
        for p in declared(spec_cls):
            c_field = f"{c_units[spec_cls]}.{p.c_field}" if p.c_field else ""
            out.append(replace(p, key=f"{spec_cls.TABLE}.{p.key}", c_field=c_field))
    return out


def values(obj: Any) -> dict[str, Any]:
    """{scenario key: value} of a config object, in table order (the inverse of parsing)."""
    out = {p.key: getattr(obj, p.key) for p in declared(type(obj))}
    for name, spec_cls in spec_fields(type(obj)):
        s = getattr(obj, name)
        out.update({f"{spec_cls.TABLE}.{p.key}": getattr(s, p.key) for p in declared(spec_cls)})
    return out
