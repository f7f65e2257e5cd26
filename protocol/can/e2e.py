"""End-to-end protection of TORK CAN frames, AUTOSAR E2E Profile 1 layout with CRC8H2F: the
CRC and the alive-counter arithmetic (pure functions; the counter state is ``counters.py``).

    byte 0       CRC8H2F: poly 0x2F, init 0xFF, xor-out 0xFF, not reflected
    byte 1 b0-3  alive counter, +1 per frame sent, wraps 15 -> 0 (all 16 values valid)
    crc = CRC8H2F(DataID & 0xFF, DataID >> 8, byte 1, ..., byte 7)

Declared per frame in the DBC (checked at codec load). Why CRC8H2F rather than Profile 1's
J1850, and what is tested: protocol/README.md. The C twin is ``protocol/c/tork_e2e.[ch]``.
"""

from __future__ import annotations

from protocol.errors import ProtocolError

__all__ = [
    "COUNTER_MODULO",
    "CRC_INIT",
    "CRC_POLY",
    "CRC_XOR_OUT",
    "check_crc",
    "counter_delta",
    "crc8_h2f",
    "crc8_h2f_resume",
    "e2e_crc",
    "protect",
    "read_counter",
]

CRC_POLY = 0x2F  # CRC8H2F; see the module docstring for why not 0x1D
CRC_INIT = 0xFF
CRC_XOR_OUT = 0xFF
COUNTER_MODULO = 16
CRC_BYTE = 0
COUNTER_BYTE = 1
COUNTER_MASK = 0x0F


def _make_table(poly: int) -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ poly) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_TABLE = _make_table(CRC_POLY)

try:  # CRC-8/AUTOSAR of fastcrc (a C extension pymavlink depends on) is CRC8H2F
    from fastcrc.crc8 import autosar as _fast_crc8_h2f
except ImportError:  # fastcrc ships with pymavlink; without it, the table below
    _fast_crc8_h2f = None


def crc8_h2f(data: bytes | bytearray | memoryview) -> int:
    """AUTOSAR CRC8H2F (poly 0x2F, init 0xFF, xor-out 0xFF, not reflected) of ``data``."""
    crc = CRC_INIT
    table = _TABLE
    for byte in data:
        crc = table[crc ^ byte]
    return crc ^ CRC_XOR_OUT


def _crc8_h2f_resume_py(data: bytes | bytearray | memoryview, crc: int) -> int:
    """Table-driven :func:`crc8_h2f_resume` in pure Python (the fallback without fastcrc)."""
    state = crc ^ CRC_XOR_OUT
    table = _TABLE
    for byte in data:
        state = table[state ^ byte]
    return state ^ CRC_XOR_OUT


# crc8_h2f_resume(data, crc): the CRC8H2F of ``prefix + data`` given ``crc = crc8_h2f(prefix)``;
# fastcrc's crc8.autosar(data, initial) (C) when available, else the table in Python. The codec's
# fast path keeps the CRC of each frame's two data-ID bytes and resumes it over bytes 1..7.
crc8_h2f_resume = _fast_crc8_h2f if _fast_crc8_h2f is not None else _crc8_h2f_resume_py


def e2e_crc(data_id: int, frame: bytes | bytearray | memoryview) -> int:
    """The E2E CRC of ``frame`` (its byte 0 is ignored) under the 16-bit ``data_id``.

    AUTOSAR chains three ``Crc_CalculateCRC8H2F`` calls (data ID low byte, high byte, payload)
    with the xor-out undone between them: that is one CRC over the concatenation, as here."""
    table = _TABLE
    crc = table[CRC_INIT ^ (data_id & 0xFF)]
    crc = table[crc ^ ((data_id >> 8) & 0xFF)]
    for byte in frame[1:]:
        crc = table[crc ^ byte]
    return crc ^ CRC_XOR_OUT


def check_crc(data_id: int, frame: bytes | bytearray | memoryview) -> bool:
    """True when byte 0 of ``frame`` is the E2E CRC of the rest under ``data_id``."""
    return len(frame) > 1 and frame[CRC_BYTE] == e2e_crc(data_id, frame)


def read_counter(frame: bytes | bytearray | memoryview) -> int:
    """The alive counter (low nibble of byte 1) of ``frame``."""
    return frame[COUNTER_BYTE] & COUNTER_MASK


def protect(data_id: int, frame: bytearray, counter: int) -> None:
    """Write ``counter`` into the low nibble of byte 1, then the CRC into byte 0, in place.

    ``counter`` must be an int 0..15 (:class:`ProtocolError` otherwise); bits 4..7 of byte 1
    are left as they are."""
    if not isinstance(counter, int) or not 0 <= counter < COUNTER_MODULO:
        raise ProtocolError(f"E2E counter {counter!r} not in 0..15")
    frame[COUNTER_BYTE] = (frame[COUNTER_BYTE] & ~COUNTER_MASK & 0xFF) | counter
    frame[CRC_BYTE] = e2e_crc(data_id, frame)


def counter_delta(last: int, new: int) -> int:
    """(new - last) mod 16: 1 is the next frame, 0 a repetition, anything else frames lost."""
    return (new - last) % COUNTER_MODULO
