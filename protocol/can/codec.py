"""The CAN codec: SI dataclasses <-> 8-byte TORK frames, strict, stateless (the E2E counter is
passed in and returned). The fast path is the generated ``protocol/generated/tork_can_fast.py``;
cantools packs and unpacks the reference path, which the fast path hands whatever it does not
take as is, so both give the same bytes, messages, statuses and errors (tested).

Quantisation is done in raw integers with the generated C's rule (``cantools generate_c_source
--use-round``): ``raw = round_half_away((phys - offset) / scale)`` in IEEE double; cantools'
Python encoder rounds half to even, so it is only ever given raw integers. ``encode`` raises
:class:`ProtocolError` for a value outside the DBC's min/max (checked on the rounded raw), a
non-finite float, a wrong type or a counter outside 0..15, and never clips (phi and psi wrap:
a change of representation). ``decode`` never raises for wire content: it returns a
:class:`Decoded` whose status says what the frame was.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

from protocol.can import dbc, e2e, fastgen, tables
from protocol.can.dbc import DBC_PATH, FRAME_LENGTH, Frame, FrameInfo
from protocol.errors import DefinitionError, ProtocolError
from protocol.messages import CanMessage, Decoded, DecodeStatus

__all__ = ["TorkCanCodec", "default_codec", "quantize"]


class TorkCanCodec:
    """Stateless encode/decode of TORK frames (the E2E counter is passed in and returned).

    Keep one instance and share it: loading the DBC takes tens of milliseconds. The stateful
    parts (alive counters) are :class:`protocol.can.counters.E2ESender` and ``E2EReceiver``.

    With ``fast`` (the default) and the DBC the generated module was generated from (same
    sha256), the frames come from the module's tables and cantools is not imported until the
    reference path or :attr:`db` is first used (:mod:`protocol.can.tables`); else the DBC is
    loaded with cantools at once.

    ``encode`` and ``decode`` run the generated fast path (one pack and one unpack function
    per frame; its signal tables must equal this DBC's, else :class:`DefinitionError`: run
    ``python -m hil.protocol_tools.codegen`` or pass ``fast=False``); anything it does not
    handle (an error to raise, an odd type, a memoryview) goes to the reference path, which
    packs with cantools: :meth:`reference_encode` / :meth:`reference_decode`. ``fast=False``
    makes ``encode`` and ``decode`` the reference path only."""

    def __init__(self, dbc_path: Path | str = DBC_PATH, *, fast: bool = True) -> None:
        self._dbc_path = dbc_path
        self._db: Any = None
        self.fast = bool(fast)
        frames = None
        if self.fast:
            from protocol.generated import tork_can_fast as generated

            # the generator's tables, when dbc_path is the DBC they come from: no cantools
            frames = tables.current_frames(generated, dbc_path)
        if frames is None:
            self._db, frames = dbc.load(dbc_path)
        self._by_id: dict[int, Frame] = {f.info.frame_id: f for f in frames}
        self._by_type: dict[type, Frame] = {f.info.message_type: f for f in frames}
        self._by_name: dict[str, Frame] = {f.info.name: f for f in frames}
        self._fast_encode: dict[type, Any] = {}
        self._fast_decode: dict[int, Any] = {}
        if self.fast:
            for frame in frames:
                name = frame.info.name
                if generated.SIGNATURES.get(name) != fastgen.signature(frame):
                    raise DefinitionError(
                        f"{name}: protocol/generated/{fastgen.GENERATED_NAME} was not generated "
                        f"from {dbc_path}: run python -m hil.protocol_tools.codegen, or use "
                        "fast=False")
                enc, dec = generated.FACTORIES[name](e2e.crc8_h2f_resume)
                self._fast_encode[frame.info.message_type] = enc
                self._fast_decode[frame.info.frame_id] = dec

    # -- introspection
    @property
    def db(self) -> Any:
        """cantools' database of the DBC (loaded on first use when the frames came from the
        generated tables, and then checked to give the same frames: else DefinitionError)."""
        if self._db is None:
            db, frames = dbc.load(self._dbc_path)
            for f in frames:
                mine = self._by_name[f.info.name]
                if (f.info, f.signals) != (mine.info, mine.signals):
                    raise DefinitionError(
                        f"{f.info.name}: the frame table of protocol/generated/"
                        f"{fastgen.GENERATED_NAME} differs from {self._dbc_path} read by "
                        "cantools: run python -m hil.protocol_tools.codegen")
                mine.db_message = f.db_message
            self._db = db
        return self._db

    def _message(self, frame: Frame) -> Any:
        """cantools' message of ``frame`` (the reference packer)."""
        if frame.db_message is None:
            _ = self.db
        return frame.db_message

    @property
    def frames(self) -> tuple[FrameInfo, ...]:
        """Every frame, in id (priority) order."""
        return tuple(self._by_id[i].info for i in sorted(self._by_id))

    def info(self, key: type | str | int) -> FrameInfo:
        """The :class:`FrameInfo` of a dataclass type, a frame name or a CAN id."""
        return self._frame(key).info

    def _frame(self, key: type | str | int) -> Frame:
        if isinstance(key, type):
            frame = self._by_type.get(key)
        elif isinstance(key, str):
            frame = self._by_name.get(key)
        else:
            frame = self._by_id.get(key)
        if frame is None:
            raise ProtocolError(f"not a TORK frame: {key!r}")
        return frame

    def signal_names(self, key: type | str | int) -> tuple[str, ...]:
        """The DBC signal names of a frame, E2E signals first, as in :meth:`to_raw`."""
        return ("Crc", "Counter") + tuple(s.name for s in self._frame(key).signals)

    # -- encode
    def to_raw(self, msg: CanMessage) -> dict[str, int]:
        """The raw integer of every non-E2E signal of ``msg`` (strict; see module doc)."""
        frame = self._by_type.get(type(msg))
        if frame is None:
            raise ProtocolError(f"not a TORK message: {msg!r}")
        name = frame.info.name
        return {s.name: s.to_raw(name, getattr(msg, s.bind.field)) for s in frame.signals}

    def encode_raw(self, key: type | str | int, raw: Mapping[str, int], counter: int) -> bytes:
        """Pack raw signal integers (no E2E signals) with ``counter``, then write the CRC."""
        frame = self._frame(key)
        if not isinstance(counter, int) or isinstance(counter, bool) or not 0 <= counter <= 15:
            raise ProtocolError(f"E2E counter {counter!r} not an int in 0..15")
        if set(raw) != {s.name for s in frame.signals}:
            raise ProtocolError(f"{frame.info.name}: raw signals {sorted(raw)} != "
                                f"{sorted(s.name for s in frame.signals)}")
        for s in frame.signals:
            value = raw[s.name]
            if not isinstance(value, int) or not s.raw_min <= value <= s.raw_max:
                raise ProtocolError(f"{frame.info.name}.{s.name}: raw {value} outside "
                                    f"[{s.raw_min}, {s.raw_max}]")
        data = dict(raw)
        data["Crc"] = 0
        data["Counter"] = counter
        out = bytearray(self._message(frame).encode(data, scaling=False, strict=False))
        out[0] = e2e.e2e_crc(frame.info.data_id, out)
        return bytes(out)

    def encode(self, msg: CanMessage, counter: int) -> tuple[int, bytes]:
        """``(arbitration_id, 8 bytes)`` of ``msg`` with alive counter ``counter`` (0..15).

        Raises :class:`ProtocolError` for anything the wire cannot carry exactly as given."""
        fast = self._fast_encode.get(type(msg))
        if fast is not None:
            out = fast(msg, counter)
            if out is not None:
                return out
        return self.reference_encode(msg, counter)  # raises, or a type the fast path skips

    def reference_encode(self, msg: CanMessage, counter: int) -> tuple[int, bytes]:
        """:meth:`encode` by the reference path: :meth:`to_raw`, then cantools' packer."""
        frame = self._by_type.get(type(msg))
        if frame is None:
            raise ProtocolError(f"not a TORK message: {msg!r}")
        return frame.info.frame_id, self.encode_raw(type(msg), self.to_raw(msg), counter)

    # -- decode
    def decode_raw(self, arbitration_id: int, data: bytes | bytearray | memoryview,
                   is_extended_id: bool = False) -> tuple[DecodeStatus, dict[str, int] | None]:
        """Check length, id, CRC and undefined bits; return every signal's raw integer.

        Range is *not* checked here (see :meth:`decode`); the E2E signals are included."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise ProtocolError(f"frame data must be bytes, got {type(data).__name__}")
        if not isinstance(arbitration_id, int):
            raise ProtocolError(f"arbitration id must be an int, got {arbitration_id!r}")
        frame = None if is_extended_id else self._by_id.get(arbitration_id)
        if frame is None:
            return DecodeStatus.UNKNOWN_ID, None
        data = bytes(data)
        if len(data) != FRAME_LENGTH:
            return DecodeStatus.WRONG_LENGTH, None
        if not e2e.check_crc(frame.info.data_id, data):
            return DecodeStatus.BAD_CRC, None
        raw = self._message(frame).decode(data, decode_choices=False, scaling=False)
        if int.from_bytes(data, "little") & ~frame.info.defined_mask:
            return DecodeStatus.UNDEFINED_BITS, dict(raw)
        return DecodeStatus.OK, dict(raw)

    def decode(self, arbitration_id: int, data: bytes | bytearray | memoryview,
               is_extended_id: bool = False) -> Decoded:
        """Decode one frame without counter bookkeeping (that is ``E2EReceiver``)."""
        if (not is_extended_id and type(arbitration_id) is int
                and (type(data) is bytes or type(data) is bytearray) and len(data) == FRAME_LENGTH):
            fast = self._fast_decode.get(arbitration_id)
            if fast is not None:
                return fast(data)
        return self.reference_decode(arbitration_id, data, is_extended_id)

    def reference_decode(self, arbitration_id: int, data: bytes | bytearray | memoryview,
                         is_extended_id: bool = False) -> Decoded:
        """:meth:`decode` by the reference path: :meth:`decode_raw` (cantools), then ranges."""
        status, raw = self.decode_raw(arbitration_id, data, is_extended_id)
        if status is not DecodeStatus.OK or raw is None:
            counter = None if raw is None else int(raw["Counter"])
            return Decoded(status, None, counter)
        frame = self._by_id[arbitration_id]
        counter = int(raw["Counter"])
        values = {}
        for s in frame.signals:
            r = int(raw[s.name])
            if not s.raw_valid(r):
                return Decoded(DecodeStatus.OUT_OF_RANGE, None, counter)
            values[s.bind.field] = s.from_raw(r)
        return Decoded(DecodeStatus.OK, frame.info.message_type(**values), counter)

    def quantize(self, msg: CanMessage) -> CanMessage:
        """``decode(encode(msg))``: ``msg`` exactly as a receiver would see it.

        Raises :class:`ProtocolError` where :meth:`encode` would."""
        decoded = self.decode(*self.encode(msg, 0))
        assert decoded.message is not None, decoded  # encode() admits only decodable values
        return decoded.message


@lru_cache(maxsize=1)
def default_codec() -> TorkCanCodec:
    """The shared codec over ``protocol/can/tork.dbc`` (immutable, loaded once)."""
    return TorkCanCodec()


def quantize(msg: CanMessage) -> CanMessage:
    """``msg`` with exactly the wire's quantisation applied (see :meth:`TorkCanCodec.quantize`)."""
    return default_codec().quantize(msg)
