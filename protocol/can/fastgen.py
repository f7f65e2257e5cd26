"""The generator of the CAN fast path: from each frame's signal table, the Python source of one
pack and one unpack function (text only; the codegen writes it to
``protocol/generated/tork_can_fast.py``, and the codec checks at load that it matches the DBC).

The frame is one little-endian 64-bit integer. ``encode(msg, counter)`` quantises each field
exactly as :meth:`protocol.can.dbc.Signal.to_raw` (round half away from zero in IEEE double,
range on the rounded raw, wrap for DEG_WRAP and SI_WRAP), ORs the raws in at their DBC start
bits with the counter at bit 8, and writes the E2E CRC resumed from the CRC of the frame's
data-ID bytes; it returns ``(frame_id, bytes)``, or None for anything it does not take as is
(a value the reference path rejects or converts: the codec then runs the reference path,
which raises the reference error). ``decode(data)`` takes bytes or a bytearray of length 8 and
checks, in the reference order, CRC, undefined bits, then each signal's range (and enum table).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from protocol.can import e2e, tables
from protocol.can.binding import Conversion
from protocol.can.dbc import DBC_PATH, FRAME_LENGTH, Frame

__all__ = ["GENERATED_NAME", "factory_name", "module_source", "signature"]

GENERATED_NAME = "tork_can_fast.py"  # in protocol/generated/

_FLOAT = (Conversion.SI, Conversion.DEG, Conversion.DEG_WRAP, Conversion.SI_WRAP)
_SI = (Conversion.SI, Conversion.SI_WRAP)


def factory_name(frame: Frame) -> str:
    return frame.info.name.lower()


def _crc0(frame: Frame) -> int:
    return e2e.crc8_h2f(frame.info.data_id.to_bytes(2, "little"))


def signature(frame: Frame) -> str:
    """Everything the generated functions of ``frame`` depend on, as one line: the codec
    compares it with the generated module's at load."""
    info = frame.info
    sigs = tuple((s.name, s.bind.field, s.bind.conversion.value,
                  s.bind.enum_type.__name__ if s.bind.enum_type else None, s.start, s.length,
                  s.is_signed, s.scale, s.offset, s.raw_min, s.raw_max) for s in frame.signals)
    return repr((info.name, info.frame_id, info.data_id, _crc0(frame), info.defined_mask,
                 info.message_type.__name__, sigs))


def _frame_source(frame: Frame) -> list[str]:
    info = frame.info
    crc0 = _crc0(frame)
    undefined = ~info.defined_mask & ((1 << (8 * FRAME_LENGTH)) - 1)
    enc = ["    def encode(msg, counter):",
           "        if type(counter) is not int or not 0 <= counter <= 15:",
           "            return None",
           "        w = counter << 8"]
    dec = ["    def decode(data):",
           f"        if _crc(data[1:], {crc0}) != data[0]:",
           "            return _BAD_CRC",
           "        w = _from_bytes(data, 'little')",
           "        c = (w >> 8) & 15",
           f"        if w & {undefined:#x}:",
           "            return _UNDEFINED[c]"]
    values = []
    for i, s in enumerate(frame.signals):
        conv = s.bind.conversion
        mask = (1 << s.length) - 1
        lo, hi = s.raw_min, s.raw_max
        # -- encode: the raw integer r of field i, as Signal.to_raw computes it
        enc.append(f"        v = msg.{s.bind.field}")
        if conv in _FLOAT:
            phys = "v" if conv in _SI else "_degrees(v)"
            if s.offset != 0.0:
                phys = f"({phys} - {s.offset!r})"
            enc += ["        if type(v) is not float:",
                    "            v = _num(v)",
                    "            if v is None:",
                    "                return None",
                    f"        x = {phys} / {s.scale!r}",
                    "        if x - x != 0.0:  # non-finite (or overflowed): the reference decides",
                    "            return None",
                    "        r = int(x)  # trunc; then halves away from zero",
                    "        d = x - r",
                    "        if d >= 0.5:",
                    "            r += 1",
                    "        elif d <= -0.5:",
                    "            r -= 1"]
            if conv is Conversion.DEG_WRAP:
                enc.append(f"        r = (r - {lo}) % {hi - lo + 1} + {lo}")
            elif conv is Conversion.SI_WRAP:  # from min upwards: below min stays an error
                enc += [f"        if r >= {lo}:",
                        f"            r = (r - {lo}) % {hi - lo + 1} + {lo}"]
        elif conv is Conversion.INT:
            enc += ["        if type(v) is int:",
                    "            r = v",
                    "        else:",
                    "            r = _int(v)",
                    "            if r is None:",
                    "                return None"]
        elif conv is Conversion.BOOL:
            enc += ["        if v is True:",
                    "            r = 1",
                    "        elif v is False:",
                    "            r = 0",
                    "        else:",
                    "            return None"]
        else:
            assert conv is Conversion.ENUM and s.bind.enum_type is not None
            name = s.bind.enum_type.__name__
            enc += [f"        if type(v) is {name}:",
                    "            r = v._value_",
                    "        else:",
                    f"            r = _enum({name}, v)",
                    "            if r is None:",
                    "                return None"]
        enc += [f"        if not {lo} <= r <= {hi}:",
                "            return None",
                f"        w |= (r & {mask:#x}) << {s.start}"]
        # -- decode: field i from its raw integer, as Signal.raw_valid / from_raw
        dec.append(f"        r = (w >> {s.start}) & {mask:#x}")
        if s.is_signed:
            half = 1 << (s.length - 1)
            dec.append(f"        r = (r ^ {half:#x}) - {half:#x}")
        dec += [f"        if not {lo} <= r <= {hi}:",
                "            return _OUT_OF_RANGE[c]"]
        if conv is Conversion.INT:
            dec.append(f"        v{i} = r")
        elif conv is Conversion.BOOL:
            dec.append(f"        v{i} = r == 1")
        elif conv is Conversion.ENUM:
            assert s.bind.enum_type is not None
            dec += [f"        v{i} = _M_{s.bind.enum_type.__name__}.get(r)",
                    f"        if v{i} is None:",
                    "            return _OUT_OF_RANGE[c]"]
        else:
            # raw * scale + offset; "+ 0.0" changes only -0.0, which r * scale gives for r == 0
            # only when the scale is negative
            phys = f"r * {s.scale!r}"
            if s.offset != 0.0 or math.copysign(1.0, s.scale) < 0:
                phys += f" + {s.offset!r}"
            dec.append(f"        v{i} = {phys}" if conv in _SI
                       else f"        v{i} = _radians({phys})")
        values.append(f"v{i}")
    enc += [f"        return {info.frame_id}, (w | _crc((w >> 8).to_bytes(7, 'little'), {crc0}))"
            f".to_bytes(8, 'little')"]
    dec.append(f"        return _new(_Decoded, (_OK, {info.message_type.__name__}("
               f"{', '.join(values)}), c))")
    head = [f"def {factory_name(frame)}(_crc):",
            f'    """{info.name} (0x{info.frame_id:03X}, data ID 0x{info.data_id:04X}): '
            "encode and decode with the CRC function _crc.\"\"\""]
    return head + enc + [""] + dec + ["", "    return encode, decode"]


def module_source(frames: Iterable[Frame], dbc_sha256: str | None = None) -> str:
    """The whole generated module for ``frames`` (in the codec's order), with the frame
    tables (:mod:`protocol.can.tables`) and ``dbc_sha256``, the sha256 of the DBC they come
    from (default: ``protocol/can/tork.dbc``'s)."""
    if dbc_sha256 is None:
        dbc_sha256 = tables.sha256_of(DBC_PATH)
    frames = sorted(frames, key=lambda f: f.info.frame_id)
    types = sorted({f.info.message_type.__name__ for f in frames})
    enums = sorted({s.bind.enum_type.__name__ for f in frames for s in f.signals
                    if s.bind.enum_type is not None})
    lines = [
        '"""The CAN fast path of protocol.can.codec.TorkCanCodec, one factory per frame of',
        "protocol/can/tork.dbc: ``factory(crc8_h2f_resume) -> (encode, decode)``.",
        "",
        "Generated by hil/protocol_tools/codegen.py with protocol/can/fastgen.py. DO NOT EDIT:",
        "python -m hil.protocol_tools.codegen rewrites it; the codec refuses a stale copy.",
        '"""',
        "",
        "from math import degrees as _degrees",
        "from math import radians as _radians",
        "",
        "from protocol.can.fast_support import BAD_CRC as _BAD_CRC",
        "from protocol.can.fast_support import OUT_OF_RANGE as _OUT_OF_RANGE",
        "from protocol.can.fast_support import UNDEFINED as _UNDEFINED",
        "from protocol.can.fast_support import fast_enum as _enum",
        "from protocol.can.fast_support import fast_int as _int",
        "from protocol.can.fast_support import fast_number as _num",
        "from protocol.messages import Decoded as _Decoded",
        "from protocol.messages import DecodeStatus",
    ]
    lines += [f"from protocol.messages import {name}" for name in sorted(set(types) | set(enums))]
    lines += ["", "_OK = DecodeStatus.OK", "_from_bytes = int.from_bytes",
              "_new = tuple.__new__  # a Decoded made without its __new__'s Python call"]
    lines += [f"_M_{name} = dict({name}._value2member_map_)" for name in enums]
    for f in frames:
        lines += ["", ""] + _frame_source(f)
    lines += ["", "", "FACTORIES = {"]
    lines += [f"    {f.info.name!r}: {factory_name(f)}," for f in frames]
    lines += ["}", "", "SIGNATURES = {"]
    lines += [f"    {f.info.name!r}:\n        {signature(f)!r}," for f in frames]
    lines += ["}", "", "#: the sha256 of the DBC the tables below were generated from",
              f"DBC_SHA256 = {dbc_sha256!r}", "",
              "#: each frame as protocol.can.dbc reads it from the DBC (protocol.can.tables):",
              "#: (frame_id, data_id, cycle_time_ms, sender, receivers, defined_mask, type,",
              "#:  ((signal, field, scale, offset, raw_min, raw_max, unit, start, length,",
              "#:    is_signed), ...))",
              "FRAMES = {"]
    for f in frames:
        row = tables.frame_row(f)
        lines.append(f"    {f.info.name!r}: (")
        lines.append(f"        {repr(row[:-1])[1:-1]}, (")
        lines += [f"            {s!r}," for s in row[-1]]
        lines.append("        )),")
    lines += ["}", ""]
    return "\n".join(lines)
