"""Loading ``tork.dbc`` for the CAN codec, with every load-time check: what the DBC says about
each frame (:class:`FrameInfo`) and each bound signal (:class:`Signal`: raw limits, bit
position, and the strict SI <-> raw conversion of one field).

At load: the protocol version; every DBC frame bound to a message type (via the kind table)
and every signal bound exactly once (via the binding table); the E2E signals, profile and
polynomial where :mod:`protocol.can.e2e` expects them; every min/max a whole number of LSBs
that fits its bits; enum value tables equal to the enums. A violation is a DefinitionError.

The one file read here is the package's own data, ``tork.dbc`` beside this module
(cantools.database.load_file): protocol/ otherwise does no I/O (tests/test_layering.py).
cantools (with python-can, which it imports: about 0.3 s of CPU) is imported by :func:`load`
only; a process that runs the generated fast path builds its frames from the generator's
tables instead (:mod:`protocol.can.tables`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from protocol.can import e2e
from protocol.can.binding import BINDINGS, Bind, Conversion
from protocol.errors import DefinitionError, ProtocolError
from protocol.kinds import KINDS
from protocol.messages import PROTOCOL_VERSION
from protocol.numbers import round_half_away

__all__ = ["DBC_PATH", "E2E_PROFILE", "FRAME_LENGTH", "MAX_STANDARD_ID", "Frame", "FrameInfo",
           "Signal", "load"]

DBC_PATH = Path(__file__).resolve().with_name("tork.dbc")
FRAME_LENGTH = 8
MAX_STANDARD_ID = 0x7FF
E2E_PROFILE = "P01_CRC8H2F"  # the DBC's E2E_Profile: P01 layout, CRC8H2F (see protocol.can.e2e)
_DEGREES = (Conversion.DEG, Conversion.DEG_WRAP)  # python rad, DBC deg


@dataclass(frozen=True)
class Signal:
    """One bound signal with its raw limits, derived from the DBC at load."""
    bind: Bind
    name: str
    scale: float
    offset: float
    raw_min: int
    raw_max: int
    unit: str
    start: int = 0        # bit position of the LSB in the little-endian 64-bit frame
    length: int = 0
    is_signed: bool = False

    def to_raw(self, frame: str, value: Any) -> int:
        conv = self.bind.conversion
        where = f"{frame}.{self.name} ({self.bind.field})"
        if conv is Conversion.BOOL:
            if not isinstance(value, bool):
                raise ProtocolError(f"{where}: expected bool, got {value!r}")
            raw = int(value)
        elif conv is Conversion.ENUM:
            assert self.bind.enum_type is not None
            try:
                raw = int(self.bind.enum_type(value))
            except (ValueError, TypeError):
                raise ProtocolError(f"{where}: {value!r} is not a "
                                    f"{self.bind.enum_type.__name__}") from None
        elif conv is Conversion.INT:
            if not isinstance(value, int) or isinstance(value, bool):
                raise ProtocolError(f"{where}: expected int, got {value!r}")
            raw = int(value)
        else:
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ProtocolError(f"{where}: expected a number, got {value!r}")
            v = float(value)
            if not math.isfinite(v):
                raise ProtocolError(f"{where}: non-finite value {value!r}")
            phys = math.degrees(v) if conv in _DEGREES else v
            raw = round_half_away((phys - self.offset) / self.scale)
            if conv is Conversion.DEG_WRAP or (conv is Conversion.SI_WRAP
                                               and raw >= self.raw_min):  # from min upwards
                raw = (raw - self.raw_min) % (self.raw_max - self.raw_min + 1) + self.raw_min
        if not self.raw_min <= raw <= self.raw_max:
            lo = self.raw_min * self.scale + self.offset
            hi = self.raw_max * self.scale + self.offset
            raise ProtocolError(f"{where}: {value!r} outside the wire range "
                                f"[{lo:g}, {hi:g}] {self.unit}".rstrip())
        return raw

    def from_raw(self, raw: int) -> Any:
        conv = self.bind.conversion
        if conv is Conversion.INT:
            return raw
        if conv is Conversion.BOOL:
            return bool(raw)
        if conv is Conversion.ENUM:
            assert self.bind.enum_type is not None
            return self.bind.enum_type(raw)
        phys = raw * self.scale + self.offset
        return math.radians(phys) if conv in _DEGREES else phys

    def raw_valid(self, raw: int) -> bool:
        if not self.raw_min <= raw <= self.raw_max:
            return False
        if self.bind.conversion is Conversion.ENUM:
            assert self.bind.enum_type is not None
            return raw in self.bind.enum_type._value2member_map_
        return True


@dataclass(frozen=True)
class FrameInfo:
    """What the DBC says about one frame (for tools, docs and tests)."""
    name: str
    frame_id: int
    data_id: int
    cycle_time_ms: int
    sender: str
    receivers: tuple[str, ...]
    message_type: type
    defined_mask: int  # bits (of the little-endian 64-bit frame) some signal defines


class Frame:
    """One frame as the codec uses it: its info, cantools' message (None for a frame built
    from the generated tables until the codec loads the DBC) and the bound signals."""

    def __init__(self, info: FrameInfo, db_message: Any, signals: tuple[Signal, ...]) -> None:
        self.info = info
        self.db_message = db_message
        self.signals = signals


def load(dbc_path: Path | str = DBC_PATH) -> tuple[Any, tuple[Frame, ...]]:
    """The cantools database of ``dbc_path`` (strict) and every frame, checked, in the kind
    table's order."""
    import cantools  # here, not at module level: see the module doc

    db = cantools.database.load_file(str(dbc_path), strict=True)
    attrs = db.dbc.attributes if db.dbc is not None else {}
    if "ProtocolVersion" not in attrs:
        raise DefinitionError(
            f"{dbc_path}: database attribute ProtocolVersion missing: not the TORK DBC, or a "
            "conversion dropped its custom attributes (ProtocolVersion, E2E_*); use "
            "protocol/can/tork.dbc (AUTOSAR tools: python -m hil.protocol_tools.arxml)")
    version = attrs["ProtocolVersion"].value
    if version != PROTOCOL_VERSION:
        raise DefinitionError(f"DBC ProtocolVersion {version} != {PROTOCOL_VERSION}")
    frames = tuple(_build_frame(db, k.frame, k.message_type, BINDINGS[k.message_type])
                   for k in KINDS)
    unbound = {m.name for m in db.messages} - {k.frame for k in KINDS}
    if unbound:
        raise DefinitionError(f"DBC frames with no dataclass: {sorted(unbound)}")
    return db, frames


def _build_frame(db: Any, name: str, msg_type: type, binds: tuple[Bind, ...]) -> Frame:
    try:
        m = db.get_message_by_name(name)
    except KeyError:
        raise DefinitionError(f"DBC has no frame {name}") from None
    attrs = m.dbc.attributes if m.dbc is not None else {}

    def attr(key: str) -> Any:
        if key not in attrs:
            raise DefinitionError(f"{name}: DBC attribute {key} missing (the frame's E2E "
                                  "description: E2E_Profile, E2E_DataID, E2E_DataIDMode, "
                                  "E2E_CrcSignal, E2E_CounterSignal, E2E_CrcPolynomial)")
        return attrs[key].value

    if m.is_extended_frame or m.frame_id > MAX_STANDARD_ID or m.length != FRAME_LENGTH:
        raise DefinitionError(f"{name}: must be a standard-id 8-byte frame")
    if attr("E2E_Profile") != E2E_PROFILE or attr("E2E_DataIDMode") != "BOTH_LOW_FIRST":
        raise DefinitionError(f"{name}: E2E must be {E2E_PROFILE} with the data ID fed low "
                              "byte first")
    if attr("E2E_CrcPolynomial") != e2e.CRC_POLY:
        raise DefinitionError(f"{name}: E2E_CrcPolynomial {attr('E2E_CrcPolynomial'):#04x} is "
                              f"not the CRC of protocol.can.e2e ({e2e.CRC_POLY:#04x})")
    by_name = {s.name: s for s in m.signals}
    for sig_name, start, length in ((attr("E2E_CrcSignal"), 0, 8),
                                    (attr("E2E_CounterSignal"), 8, 4)):
        s = by_name.get(sig_name)
        if s is None or (s.start, s.length, s.byte_order, s.is_signed) != (
                start, length, "little_endian", False):
            raise DefinitionError(f"{name}: E2E signal {sig_name} must be bits "
                                  f"{start}..{start + length - 1}, unsigned, little-endian")
    if [f.name for f in fields(msg_type)] != [b.field for b in binds]:
        raise DefinitionError(f"{name}: binding does not list the fields of {msg_type.__name__}")
    expected = {attr("E2E_CrcSignal"), attr("E2E_CounterSignal")} | {b.signal for b in binds}
    if expected != set(by_name):
        raise DefinitionError(f"{name}: signals {sorted(by_name)} != bound {sorted(expected)}")
    mask = 0
    for s in m.signals:
        if s.byte_order != "little_endian" or s.is_float:
            raise DefinitionError(f"{name}.{s.name}: only little-endian integer signals")
        mask |= ((1 << s.length) - 1) << s.start
    signals = tuple(_make_signal(name, b, by_name[b.signal]) for b in binds)
    info = FrameInfo(
        name=name, frame_id=m.frame_id, data_id=int(attr("E2E_DataID")),
        cycle_time_ms=int(m.cycle_time or 0), sender=m.senders[0],
        receivers=tuple(sorted({r for s in m.signals for r in s.receivers})),
        message_type=msg_type, defined_mask=mask,
    )
    return Frame(info, m, signals)


def _make_signal(frame: str, b: Bind, s: Any) -> Signal:
    scale, offset = float(s.conversion.scale), float(s.conversion.offset)
    where = f"{frame}.{s.name}"
    if s.minimum is None or s.maximum is None:
        raise DefinitionError(f"{where}: min and max must be declared")
    integer = (Conversion.INT, Conversion.ENUM, Conversion.BOOL)
    if b.conversion in integer and (scale, offset) != (1.0, 0.0):
        raise DefinitionError(f"{where}: integer signals must have scale 1, offset 0")
    lo_f, hi_f = (s.minimum - offset) / scale, (s.maximum - offset) / scale
    raw_min, raw_max = round_half_away(lo_f), round_half_away(hi_f)
    if abs(lo_f - raw_min) > 1e-6 or abs(hi_f - raw_max) > 1e-6:
        raise DefinitionError(f"{where}: min/max must be whole multiples of the scale")
    cap_lo, cap_hi = ((-(1 << (s.length - 1)), (1 << (s.length - 1)) - 1) if s.is_signed
                      else (0, (1 << s.length) - 1))
    if not cap_lo <= raw_min <= raw_max <= cap_hi:
        raise DefinitionError(f"{where}: min/max do not fit in {s.length} bits")
    if b.conversion is Conversion.ENUM:
        assert b.enum_type is not None
        table = {int(k): str(v) for k, v in (s.choices or {}).items()}
        mine = {int(e): e.name for e in b.enum_type}
        if table != mine:
            raise DefinitionError(f"{where}: VAL_ table {table} != {b.enum_type.__name__} {mine}")
    if b.conversion is Conversion.BOOL and (raw_min, raw_max) != (0, 1):
        raise DefinitionError(f"{where}: a bool signal is 0..1")
    if b.conversion is Conversion.DEG_WRAP and abs((raw_max - raw_min + 1) * scale - 360.0) > 1e-9:
        raise DefinitionError(f"{where}: a wrapped angle must span exactly 360 deg")
    return Signal(b, s.name, scale, offset, raw_min, raw_max, s.unit or "", s.start, s.length,
                  bool(s.is_signed))
