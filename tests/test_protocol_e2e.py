"""E2E CRC8H2F and counters (protocol/can/e2e.py): reference values and exhaustive bit flips.

The requirement: the CRC-8 detects every 1-, 2- and 3-bit flip of every protected frame.
Checked exhaustively here on the golden frame of every frame type through the codec (every
flipped frame must decode as ``BAD_CRC``), and by the C unit test with the C code. CRC8H2F
(poly 0x2F) has Hamming distance 4 on our 64-bit frames; the syndrome tests below derive that
independently (0 undetectable 3-bit patterns, 5,066 undetectable 4-bit ones). They also keep
the measurement that made the bus drop E2E Profile 1's SAE J1850 (poly 0x1D), with a local
J1850 implementation: it would miss exactly 198 of the 41,664 3-bit flips.
"""

from __future__ import annotations

from functools import reduce
from itertools import combinations
from math import comb

import pytest

from protocol.can import e2e
from protocol.can.golden import golden_frames
from protocol.can_codec import DecodeStatus, default_codec
from protocol.errors import ProtocolError

CODEC = default_codec()
GOLDEN = golden_frames(CODEC)


def _crc_bitwise(data: bytes, poly: int = 0x2F, init: int = 0xFF, xor_out: int = 0xFF) -> int:
    """Textbook MSB-first CRC-8, independent of the table in protocol.can.e2e."""
    crc = init
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ poly) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ xor_out


def _crc8_j1850(data: bytes) -> int:
    """CRC-8 SAE J1850 (E2E Profile 1's CRC): poly 0x1D, init 0xFF, xor-out 0xFF."""
    return _crc_bitwise(data, poly=0x1D)


def _e2e_crc_with(crc8, data_id: int, frame: bytes) -> int:
    """The E2E CRC of the bus computed with another CRC-8 (data ID low, high, bytes 1..7)."""
    return crc8(bytes([data_id & 0xFF, data_id >> 8]) + bytes(frame[1:]))


def test_parameters_are_crc8h2f():
    assert (e2e.CRC_POLY, e2e.CRC_INIT, e2e.CRC_XOR_OUT) == (0x2F, 0xFF, 0xFF)


@pytest.mark.parametrize("data,crc", [
    (b"123456789", 0xDF),  # the catalogued check value of CRC-8/AUTOSAR (CRC8H2F)
    (b"", 0x00),
    # AUTOSAR SWS CRC Library, Crc_CalculateCRC8H2F examples
    (b"\x00\x00\x00\x00", 0x12),
    (b"\xf2\x01\x83", 0xC2),
    (b"\x0f\xaa\x00\x55", 0xC6),
    (b"\x00\xff\x55\x11", 0x77),
    (b"\x33\x22\x55\xaa\xbb\xcc\xdd\xee\xff", 0x11),
    (b"\x92\x6b\x55", 0x33),
    (b"\xff\xff\xff\xff", 0x6C),
])
def test_crc8h2f_reference_values(data, crc):
    assert e2e.crc8_h2f(data) == crc
    assert _crc_bitwise(data) == crc


def test_the_local_j1850_is_j1850():
    """The reference for the J1850 finding below: catalogued check value and SWS examples."""
    assert _crc8_j1850(b"123456789") == 0x4B
    assert _crc8_j1850(b"\x00\x00\x00\x00") == 0x59
    assert _crc8_j1850(b"\xff\xff\xff\xff") == 0x74


def test_e2e_crc_feeds_data_id_low_byte_then_high_byte_then_bytes_1_to_7():
    frame = bytes([0xAA, 1, 2, 3, 4, 5, 6, 7])
    assert e2e.e2e_crc(0x5410, frame) == e2e.crc8_h2f(bytes([0x10, 0x54]) + frame[1:])
    assert e2e.e2e_crc(0x5410, frame) != e2e.crc8_h2f(bytes([0x54, 0x10]) + frame[1:])


def test_golden_frames_carry_the_crc8h2f_crc():
    for frame_id, data in GOLDEN:
        data_id = CODEC.info(frame_id).data_id
        assert data[0] == _e2e_crc_with(_crc_bitwise, data_id, data)


def test_protect_and_read_counter():
    frame = bytearray(8)
    frame[1] = 0xA0
    e2e.protect(0x1234, frame, 9)
    assert e2e.read_counter(frame) == 9 and frame[1] == 0xA9
    assert e2e.check_crc(0x1234, frame) and not e2e.check_crc(0x1235, frame)
    for bad in (-1, 16, 1.0):
        with pytest.raises(ProtocolError):
            e2e.protect(0x1234, frame, bad)  # type: ignore[arg-type]


@pytest.mark.parametrize("last,new,delta", [(0, 1, 1), (15, 0, 1), (3, 3, 0), (14, 1, 3),
                                            (1, 0, 15)])
def test_counter_delta(last, new, delta):
    assert e2e.counter_delta(last, new) == delta


def _flip(data: bytes, bits: tuple[int, ...]) -> bytes:
    word = int.from_bytes(data, "little")
    for b in bits:
        word ^= 1 << b
    return word.to_bytes(8, "little")


def _syndromes(crc8) -> list[int]:
    """Change of the check caused by flipping each of the 64 frame bits (the CRC is affine, so
    a set of flips goes undetected iff the XOR of its syndromes is 0, whatever the frame and
    data ID)."""
    zero = bytes(8)
    base = _e2e_crc_with(crc8, 0, zero)
    out = []
    for bit in range(64):
        if bit < 8:
            out.append(1 << bit)  # a flip in the CRC byte itself
        else:
            out.append(_e2e_crc_with(crc8, 0, _flip(zero, (bit,))) ^ base)
    return out


def _undetectable(syndromes: list[int], weight: int) -> set[tuple[int, ...]]:
    return {c for c in combinations(range(64), weight)
            if reduce(lambda a, b: a ^ b, (syndromes[i] for i in c)) == 0}


def test_crc8h2f_has_hamming_distance_4_on_64_bit_frames():
    syn = _syndromes(_crc_bitwise)
    assert syn == _syndromes(e2e.crc8_h2f)
    assert all(s != 0 for s in syn)  # every 1-bit flip changes the check
    assert len(set(syn)) == 64  # no two flips cancel: every 2-bit flip detected
    assert _undetectable(syn, 3) == set()  # every one of C(64,3) = 41664 3-bit flips detected
    pair = {}
    for a, b in combinations(range(64), 2):
        pair.setdefault(syn[a] ^ syn[b], []).append((a, b))
    # 4-bit patterns {a,b,c,d} with syn[a]^syn[b] == syn[c]^syn[d]; each is counted by 3 pairings
    four = sum(comb(len(p), 2) for p in pair.values()) // 3
    assert four == 5066  # of C(64,4) = 635376: HD exactly 4


def test_j1850_would_miss_198_three_bit_flips():
    """Why the bus does not use E2E Profile 1's CRC: on these frames SAE J1850 (0x1D) has
    Hamming distance 3. Measured twice: from its syndromes, and by flipping every 3 bits of a
    J1850-protected frame and checking with J1850."""
    syn = _syndromes(_crc8_j1850)
    assert all(s != 0 for s in syn) and len(set(syn)) == 64  # 1- and 2-bit flips all detected
    missed_by_syndrome = _undetectable(syn, 3)
    assert len(missed_by_syndrome) == 198  # of 41664
    frame_id, data = GOLDEN[6]  # NAV_Depth
    data_id = CODEC.info(frame_id).data_id
    protected = bytes([_e2e_crc_with(_crc8_j1850, data_id, data)]) + data[1:]
    missed = set()
    for bits in combinations(range(64), 3):
        f = _flip(protected, bits)
        if f[0] == _e2e_crc_with(_crc8_j1850, data_id, f):
            missed.add(bits)
    assert missed == missed_by_syndrome


def test_golden_frames_cover_every_frame_type():
    assert sorted(fid for fid, _ in GOLDEN) == sorted(f.frame_id for f in CODEC.frames)
    assert len(GOLDEN) == 15


@pytest.mark.parametrize("index", range(len(GOLDEN)), ids=lambda i: f"{GOLDEN[i][0]:#05x}")
def test_every_1_2_3_bit_flip_of_every_frame_type_decodes_as_bad_crc(index):
    frame_id, data = GOLDEN[index]
    assert CODEC.decode(frame_id, data).status is DecodeStatus.OK
    decode = CODEC.decode
    counts = {1: 0, 2: 0, 3: 0}
    not_bad_crc = []
    for weight in (1, 2, 3):
        for bits in combinations(range(64), weight):
            counts[weight] += 1
            if decode(frame_id, _flip(data, bits)).status is not DecodeStatus.BAD_CRC:
                not_bad_crc.append(bits)
    assert counts == {1: 64, 2: 2016, 3: 41664}
    assert not_bad_crc == []
