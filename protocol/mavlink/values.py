"""The strict value checks of the MAVLink encoders (finite, float32, integer ranges, times in
microseconds; ProtocolError otherwise) and their fast forms, which answer "taken as is?"."""

from __future__ import annotations

import math

from protocol.errors import ProtocolError
from protocol.numbers import round_half_away

F32_MAX = 3.4028234663852886e38


def finite(what: str, value: float) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise ProtocolError(f"{what}: expected a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ProtocolError(f"{what}: non-finite value {value!r}")
    return v


def f32(what: str, value: float) -> float:
    v = finite(what, value)
    if abs(v) > F32_MAX:
        raise ProtocolError(f"{what}: {value!r} does not fit a float32")
    return v


def int_in(what: str, value: int, lo: int, hi: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not lo <= value <= hi:
        raise ProtocolError(f"{what}: {value!r} is not an int in [{lo}, {hi}]")
    return value


def usec(what: str, sim_time_s: float) -> int:
    t = finite(what, sim_time_s)
    if t < 0:
        raise ProtocolError(f"{what}: negative time {sim_time_s!r}")
    return int_in(what, round_half_away(t * 1e6), 0, 2**64 - 1)


def i16(what: str, value: float, scale: float) -> int:
    return int_in(what, round_half_away(finite(what, value) * scale), -32768, 32767)


# --- fast forms: no exception, None / False where the strict form would raise ----------------

def round_finite(x: float) -> int:
    """:func:`round_half_away` of a finite float (the caller has checked it is finite)."""
    r = int(x)
    d = x - r
    if d >= 0.5:
        return r + 1
    if d <= -0.5:
        return r - 1
    return r


def usec_fast(t: object) -> int | None:
    """:func:`usec` of ``t``, or None where it raises or ``t`` is not a float."""
    if type(t) is not float or not 0.0 <= t < math.inf:
        return None
    x = t * 1e6
    if x == math.inf:
        return None
    r = round_finite(x)
    return r if r <= 0xFFFF_FFFF_FFFF_FFFF else None


def f32_ok(*values: object) -> bool:
    """Every value a float that :func:`f32` takes as is."""
    for v in values:
        if type(v) is not float or not -F32_MAX <= v <= F32_MAX:
            return False
    return True


def u32_ok(v: object) -> bool:
    return type(v) is int and 0 <= v <= 0xFFFF_FFFF
