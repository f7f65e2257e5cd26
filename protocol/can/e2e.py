"""End-to-end protection of TORK CAN frames, AUTOSAR E2E Profile 1 style (pure functions).

Layout of every protected 8-byte frame (declared in ``protocol/can/tork.dbc`` by the attributes
``E2E_CrcSignal = "Crc"``, ``E2E_CounterSignal = "Counter"`` and ``E2E_CrcPolynomial = 0x2F``;
checked at codec load):

    byte 0       AUTOSAR CRC8H2F (CRC-8): poly 0x2F, init 0xFF, xor-out 0xFF, not reflected
    byte 1 b0-3  alive counter, +1 per frame sent, wraps 15 -> 0 (all 16 values are valid;
                 AUTOSAR P01 reserves 15, this bus does not)

    crc = CRC8H2F( DataID & 0xFF, DataID >> 8, byte 1, ..., byte 7 )

i.e. the 16-bit data ID of the frame (attribute ``E2E_DataID``) is fed low byte first, then
high byte (P01 "DATAID_BOTH"), then the payload without the CRC byte. AUTOSAR chains three
``Crc_CalculateCRC8H2F`` calls with the xor-out undone between them; that equals one CRC over
the concatenation, which is what is computed here. Check value: CRC8H2F(b"123456789") == 0xDF.

Why CRC8H2F and not Profile 1's CRC-8 SAE J1850 (poly 0x1D): the project requires that the
CRC-8 detect every 1-, 2- and 3-bit flip of every protected frame. Measured exhaustively on our
64-bit frames (56 protected bits + 8 CRC bits; data ID not flipped), J1850 has Hamming distance
3 there: it detects every 1- and 2-bit flip but misses exactly 198 of the 41,664 3-bit flips
(the weight-3 codewords of the shortened code; the same bit positions for every frame and data
ID). CRC8H2F (poly 0x2F, AUTOSAR's second CRC-8, the one of E2E Profile 2) has Hamming distance
4 at this length: it detects all 64 + 2,016 + 41,664 1-, 2- and 3-bit flips (and misses 5,066
of the 635,376 4-bit flips). Everything else is Profile 1 style, so the scheme is "P01 layout
with CRC8H2F", not pure Profile 1 (DBC: ``E2E_Profile = "P01_CRC8H2F"``). The numbers are
recomputed by ``tests/test_protocol_e2e.py`` and, for 0x2F, by the C unit test.

The C twin is ``protocol/c/tork_e2e.[ch]``; both are tested against each other byte for byte.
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
    """The E2E CRC of ``frame`` (its byte 0 is ignored) under the 16-bit ``data_id``."""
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
