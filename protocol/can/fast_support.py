"""What the generated CAN fast path (``protocol/generated/tork_can_fast.py``) calls at run time:
the type checks that decide whether a value is taken as is, and the shared error results."""

from __future__ import annotations

import enum
from typing import Any

from protocol.messages import Decoded, DecodeStatus

__all__ = ["BAD_CRC", "OUT_OF_RANGE", "UNDEFINED", "fast_enum", "fast_int", "fast_number"]


def fast_number(value: Any) -> float | None:
    """A non-float physical value as the reference path takes it; None where it would raise."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return None
    try:
        return float(value)
    except OverflowError:  # an int beyond double: the reference path raises it
        return None


def fast_int(value: Any) -> int | None:
    if not isinstance(value, int) or isinstance(value, bool):
        return None
    return int(value)


def fast_enum(enum_type: type[enum.IntEnum], value: Any) -> int | None:
    try:
        return int(enum_type(value))
    except (ValueError, TypeError):
        return None


BAD_CRC = Decoded(DecodeStatus.BAD_CRC, None, None)
UNDEFINED = tuple(Decoded(DecodeStatus.UNDEFINED_BITS, None, c) for c in range(16))
OUT_OF_RANGE = tuple(Decoded(DecodeStatus.OUT_OF_RANGE, None, c) for c in range(16))
