"""Golden bytes on both sides: the Python CAN codec against the C generated from the same DBC.

For >= 10,000 random messages spread over all 15 frames (seeded, reproducible):

* Python ``encode`` == C: the cantools-generated ``tork_<frame>_pack`` of the same raw
  integers, then ``tork_e2e_protect_with_counter`` -- byte for byte, CRC and counter included;
* the generated C physical encoder ``tork_<frame>_<signal>_encode(double)`` (built with
  ``--use-round``) gives the raw integer Python computed: the rounding rules are the same;
* C ``unpack`` of the Python bytes gives Python's raw integers, C ``_decode`` gives Python's
  physical value exactly, C ``_is_in_range`` agrees, and C ``tork_e2e_check`` says OK.

Then random CRC-valid garbage: C and Python agree on every raw value and on in-range-ness.
The C is bound with cffi in API mode (hil/protocol_tools/cbuild.py), built once per content hash.
"""

from __future__ import annotations

import json
import math
import random

import pytest
from cantools.database.can.c_source import camel_to_snake_case

from hil.protocol_tools import cbuild
from protocol.can.binding import Conversion
from protocol.can.e2e import e2e_crc
from protocol.can_codec import DecodeStatus, default_codec

CODEC = default_codec()
MESSAGES_PER_FRAME = 700  # x 15 frames = 10,500
GARBAGE_PER_FRAME = 200


@pytest.fixture(scope="session")
def c():
    return cbuild.load_binding()


class _CFrame:
    """Names of the generated C for one frame."""

    def __init__(self, c, info):
        self.info = info
        self.snake = f"tork_{camel_to_snake_case(info.name)}"
        self.struct = f"struct {self.snake}_t *"
        self.pack = getattr(c.lib, f"{self.snake}_pack")
        self.unpack = getattr(c.lib, f"{self.snake}_unpack")
        frame = CODEC._frame(info.name)
        self.signals = []
        for s in (*_e2e_signals(info.name), *frame.signals):
            field = camel_to_snake_case(s.name)
            self.signals.append((s, field,
                                 getattr(c.lib, f"{self.snake}_{field}_encode"),
                                 getattr(c.lib, f"{self.snake}_{field}_decode"),
                                 getattr(c.lib, f"{self.snake}_{field}_is_in_range")))


class _E2ESig:
    def __init__(self, name, length):
        self.name, self.scale, self.offset = name, 1.0, 0.0
        self.raw_min, self.raw_max = 0, (1 << length) - 1
        self.bind = None


def _e2e_signals(_name):
    return (_E2ESig("Crc", 8), _E2ESig("Counter", 4))


_SI = (Conversion.SI, Conversion.SI_WRAP)  # SI units as is (SI_WRAP: SIM_Tick's SimTime)


def _random_message(rng: random.Random, info):
    """A random message of frame ``info`` with sub-LSB jitter, plus its expected raw values."""
    frame = CODEC._frame(info.name)
    values = {}
    for s in frame.signals:
        raw = rng.randint(s.raw_min, s.raw_max)
        kind = s.bind.conversion
        if kind is Conversion.INT:
            values[s.bind.field] = raw
        elif kind is Conversion.BOOL:
            values[s.bind.field] = bool(raw)
        elif kind is Conversion.ENUM:  # a defined value (a reserved one is not a message)
            valid = sorted(m.value for m in s.bind.enum_type)
            values[s.bind.field] = s.bind.enum_type(raw if raw in valid else rng.choice(valid))
        else:
            tie = _tie(s, raw) if rng.random() < 0.2 and raw < s.raw_max else None
            if tie is not None:
                values[s.bind.field] = tie
                continue
            jitter = rng.uniform(-0.499, 0.499) if s.raw_min < raw < s.raw_max else 0.0
            phys = (raw + jitter) * s.scale + s.offset
            values[s.bind.field] = math.radians(phys) if kind not in _SI else phys
    return info.message_type(**values)


def _tie(s, raw):
    """A value whose (phys - offset) / scale is exactly raw + 0.5 in double, if one is near:
    the case where C round() and Python's round() part ways."""
    is_angle = s.bind.conversion not in _SI
    target = raw + 0.5
    value = (target * s.scale + s.offset)
    value = math.radians(value) if is_angle else value
    for _ in range(64):
        phys = math.degrees(value) if is_angle else value
        x = (phys - s.offset) / s.scale
        if x == target:
            return value
        value = math.nextafter(value, math.inf if x < target else -math.inf)
    return None


def _phys_for_c(s, value) -> float:
    """The double the C encoder is given: the DBC-unit value Python rounds."""
    angle = s.bind.conversion in (Conversion.DEG, Conversion.DEG_WRAP)
    return math.degrees(value) if angle else float(value)


def test_python_and_c_agree_on_10000_random_messages(c):
    rng = random.Random(20240611)
    ffi, lib = c.ffi, c.lib
    buf = ffi.new("uint8_t[8]")
    counts = {}
    ties = 0
    receiver = ffi.new("tork_e2e_receiver_t *")
    for info in CODEC.frames:
        cf = _CFrame(c, info)
        checks = 0
        for k in range(MESSAGES_PER_FRAME):
            msg = _random_message(rng, info)
            counter = k % 16
            frame_id, data = CODEC.encode(msg, counter)
            raw = CODEC.to_raw(msg)
            # C pack of the same raw integers, then the C E2E
            st = ffi.new(cf.struct)
            for s, field, *_ in cf.signals[2:]:
                setattr(st, field, raw[s.name])
            assert cf.pack(buf, st, 8) == 8
            assert lib.tork_e2e_protect_with_counter(info.data_id, counter, buf, 8) == 0
            assert bytes(buf) == data, (info.name, msg)
            # the generated physical encoder rounds exactly as Python does
            for s, _field, enc, _dec, _rng in cf.signals[2:]:
                if s.bind.conversion in (*_SI, Conversion.DEG, Conversion.DEG_WRAP):
                    phys = _phys_for_c(s, getattr(msg, s.bind.field))
                    ties += ((phys - s.offset) / s.scale) % 1.0 == 0.5
                    c_raw = enc(phys)
                    if s.bind.conversion is Conversion.DEG_WRAP:
                        assert (c_raw - raw[s.name]) % (s.raw_max - s.raw_min + 1) == 0
                    else:
                        assert c_raw == raw[s.name], (info.name, s.name)
            # C unpack / decode / range / E2E of the Python bytes
            out = ffi.new(cf.struct)
            assert cf.unpack(out, data, 8) == 0
            assert out.crc == data[0] and out.counter == counter
            for s, field, _enc, dec, in_range in cf.signals[2:]:
                r = getattr(out, field)
                assert r == raw[s.name] and in_range(r)
                assert dec(r) == r * s.scale + s.offset
            lib.tork_e2e_receiver_init(receiver)
            assert lib.tork_e2e_check(receiver, info.data_id, data, 8) == lib.TORK_E2E_OK
            assert lib.tork_e2e_frame_crc(info.data_id, data, 8) == data[0]
            checks += 1
        counts[info.name] = checks
    assert sum(counts.values()) >= 10_000 and min(counts.values()) >= 600
    assert ties >= 1000  # exact halves, where half-away and half-even rounding differ
    cbuild.BUILD_DIR.mkdir(exist_ok=True)
    (cbuild.BUILD_DIR / "golden_counts.json").write_text(json.dumps(counts, indent=1))


def test_python_and_c_agree_on_crc_valid_garbage(c):
    rng = random.Random(7)
    ffi, lib = c.ffi, c.lib
    for info in CODEC.frames:
        cf = _CFrame(c, info)
        for _ in range(GARBAGE_PER_FRAME):
            data = bytearray(rng.randbytes(8))
            data[0] = e2e_crc(info.data_id, data)
            data = bytes(data)
            status, raw = CODEC.decode_raw(info.frame_id, data)
            assert raw is not None
            out = ffi.new(cf.struct)
            assert cf.unpack(out, data, 8) == 0
            c_in_range = True
            for s, field, _enc, _dec, in_range in cf.signals:
                assert getattr(out, field) == raw[s.name], (info.name, s.name)
                c_in_range &= bool(in_range(getattr(out, field)))
            # C has no undefined-bits check: compare range verdicts on the rest
            if status is not DecodeStatus.UNDEFINED_BITS:
                py_in_range = CODEC.decode(info.frame_id, data).status is DecodeStatus.OK
                assert c_in_range == py_in_range, (info.name, data.hex())
            assert lib.tork_e2e_frame_crc(info.data_id, data, 8) == data[0]


def test_python_and_c_crc_agree_on_random_lengths(c):
    rng = random.Random(3)
    from protocol.can.e2e import crc8_h2f

    for n in range(0, 64):
        data = rng.randbytes(n)
        assert c.lib.tork_e2e_crc8(data, n) == crc8_h2f(data)


def test_c_sender_and_receiver_follow_the_python_ones(c):
    from protocol.can_codec import Depth, E2EReceiver, E2ESender

    ffi, lib = c.ffi, c.lib
    tx_py, rx_py = E2ESender(CODEC), E2EReceiver(CODEC)
    tx_c = ffi.new("tork_e2e_sender_t *")
    rx_c = ffi.new("tork_e2e_receiver_t *")
    lib.tork_e2e_sender_init(tx_c)
    lib.tork_e2e_receiver_init(rx_c)
    status_c_to_py = {lib.TORK_E2E_OK: DecodeStatus.OK,
                      lib.TORK_E2E_REPEATED_COUNTER: DecodeStatus.REPEATED_COUNTER,
                      lib.TORK_E2E_COUNTER_JUMP: DecodeStatus.COUNTER_JUMP,
                      lib.TORK_E2E_BAD_CRC: DecodeStatus.BAD_CRC}
    data_id = CODEC.info(Depth).data_id
    rng = random.Random(11)
    sent = []
    for k in range(100):
        frame_id, data = tx_py.encode(Depth(k * 0.5))
        buf = ffi.new("uint8_t[8]", data)
        buf[0] = 0
        assert lib.tork_e2e_protect(tx_c, data_id, buf, 8) == 0
        assert bytes(buf) == data
        sent.append(data)
    # replay with drops, repeats and corruption through both receivers
    for _ in range(300):
        data = rng.choice(sent)
        if rng.random() < 0.2:
            data = bytes([data[0] ^ 0x10]) + data[1:]
        py = rx_py.receive(0x103, data).status
        cs = status_c_to_py[lib.tork_e2e_check(rx_c, data_id, data, 8)]
        assert py == cs
