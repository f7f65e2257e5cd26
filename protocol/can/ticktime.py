"""SIM_Tick's time on the CAN bus (protocol version 2): the frame carries the tick counter k
whole (32 bits, 497 days at 100 Hz) and only the low 16 bits of its sim time in ms; a receiver
restores the absolute time from k and its tick period (the DBC's SimTime comment says how).

Why this and not two wider fields: the 8-byte frame has 48 bits after the CRC, counter and
version, and a tick count and a 1 ms time that both reach 48 h at 100 Hz need at least
25 + 28 = 53. The tick identifies the step (echo, end marker, replay) and stays exact; the
time is exact too as long as the plant's clock is within 32.7 s of ``k * period`` (the plant
advances by exactly one period per tick), and a receiver that joins late needs no history (no
epoch to learn, unlike a wrapped counter). The MAVLink link carries ``tick`` (uint32) and
``time_usec`` (uint64) whole and needs none of this.

:func:`tick_time_ms` is the rule; C twin ``tork_tick_time_ms`` in ``protocol/c/tork_e2e.c``
(integer arithmetic only, so both give the same value bit for bit).
"""

from __future__ import annotations

from protocol.messages import Tick

__all__ = ["DEFAULT_PERIOD_NS", "LOW_MODULO", "TICK_MAX", "period_ns_of", "restore",
           "tick_time_ms"]

LOW_MODULO = 1 << 16  # SimTime carries t_ms mod 2^16 (wraps every 65.536 s)
_HALF = LOW_MODULO // 2
TICK_MAX = (1 << 32) - 1  # TickCounter
DEFAULT_PERIOD_NS = 10_000_000  # the DBC's GenMsgCycleTime of SIM_Tick: 10 ms
_PERIOD_NS_MAX = (1 << 32) - 1  # the C takes a uint32_t (4.29 s: rates down to 0.24 Hz)


def period_ns_of(rate_hz: float) -> int:
    """The tick period in whole ns of a tick rate (ValueError outside 0.24 Hz .. 1 GHz)."""
    p = round(1e9 / rate_hz) if rate_hz > 0.0 else 0
    if not 1 <= p <= _PERIOD_NS_MAX:
        raise ValueError(f"tick rate {rate_hz!r} Hz: its period must be 1 ns .. 4.29 s")
    return p


def tick_time_ms(tick: int, low_ms: int, period_ns: int = DEFAULT_PERIOD_NS) -> int:
    """The absolute time of tick ``tick`` in ms whose low 16 bits are ``low_ms``: the candidate
    nearest to ``est = (tick * period_ns + 500000) // 1000000`` in [est - 32768, est + 32767],
    plus 2^16 if that is negative (a tick time is never below 0)."""
    est = (tick * period_ns + 500_000) // 1_000_000
    d = (low_ms - est) % LOW_MODULO
    if d >= _HALF:
        d -= LOW_MODULO
    t = est + d
    return t + LOW_MODULO if t < 0 else t


def restore(m: Tick, period_ns: int = DEFAULT_PERIOD_NS) -> Tick:
    """The Tick as the plant sent it, from the codec's (whose time is the wire's low part):
    the same float a 1 ms field of the full width would decode to (``raw * 0.001``)."""
    low = round(m.sim_time_s * 1000.0)  # exact: the codec gave raw * 0.001, raw < 2^16
    return Tick(m.tick, tick_time_ms(m.tick, low, period_ns) * 0.001, m.version)

