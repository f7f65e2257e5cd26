"""Lockstep assembly on the MAVLink link: :class:`SampleAssembler` joins HilState + HilNav +
Tick of one tick into a :class:`PlantSample`; and the link's quantisation (a message exactly as
the other end receives it: encode, then decode)."""

from __future__ import annotations

from protocol.errors import ProtocolError
from protocol.mavlink.decoder import MavlinkDecoder
from protocol.mavlink.encoder import MavlinkEncoder
from protocol.mavlink.framing import AUTOPILOT_ID, PLANT_ID
from protocol.messages import (
    USABLE,
    ApStatus,
    Decoded,
    HilActuatorFeedback,
    HilCommand,
    HilNav,
    HilState,
    PlantSample,
    Tick,
)

__all__ = ["SampleAssembler", "quantize", "quantize_command", "quantize_sample"]


class SampleAssembler:
    """Joins HilState + HilNav + Tick of one tick into a :class:`PlantSample`.

    ``push(decoded)`` returns the sample when a Tick arrives whose time matches the latest
    HilState and HilNav (and whose tick matches HilNav's), else None. Parts that do not match
    are dropped and counted in ``mismatches``. Only usable messages (OK, COUNTER_JUMP) are
    used."""

    def __init__(self) -> None:
        self._state: HilState | None = None
        self._nav: HilNav | None = None
        self.mismatches = 0

    def push(self, d: Decoded) -> PlantSample | None:
        if d.status not in USABLE:
            return None
        m = d.message
        if isinstance(m, HilState):
            self._state = m
        elif isinstance(m, HilNav):
            self._nav = m
        elif isinstance(m, Tick):
            st, nav = self._state, self._nav
            if not self.join(st, nav, m):
                return None
            return PlantSample(m, st.attitude, st.rates, nav.velocity, nav.depth, nav.position)
        return None

    def join(self, st: HilState | None, nav: HilNav | None, tick: Tick) -> bool:
        """Whether ``st`` and ``nav`` belong to ``tick`` (same time, and HilNav's tick); a
        mismatch is counted. The parts held are let go either way (a Tick closes them); a
        datagram holding all three usable is joined with this directly (MavlinkLink)."""
        self._state = self._nav = None
        if (st is None or nav is None or st.sim_time_s != tick.sim_time_s
                or nav.sim_time_s != tick.sim_time_s or nav.tick != tick.tick):
            self.mismatches += 1
            return False
        return True


def quantize_sample(s: PlantSample) -> PlantSample:
    """``s`` exactly as the autopilot receives it over MAVLink (float32, quaternion, 1 us)."""
    decoder, assembler = MavlinkDecoder(), SampleAssembler()
    result = None
    for d in decoder.feed(MavlinkEncoder(*PLANT_ID).sample(s)):
        result = assembler.push(d) or result
    assert result is not None
    return result


def quantize_command(c: HilCommand) -> HilCommand:
    """``c`` exactly as the plant receives it over MAVLink."""
    (d,) = MavlinkDecoder().feed(MavlinkEncoder(*AUTOPILOT_ID).command(c))
    assert isinstance(d.message, HilCommand), d
    return d.message


def quantize(msg: PlantSample | HilCommand | HilActuatorFeedback | ApStatus):
    """``msg`` exactly as the other end of the MAVLink link receives it (encode, then decode)."""
    if isinstance(msg, PlantSample):
        return quantize_sample(msg)
    if isinstance(msg, HilCommand):
        return quantize_command(msg)
    enc = MavlinkEncoder(*PLANT_ID)
    if isinstance(msg, HilActuatorFeedback):
        data = enc.actuator_feedback(msg)
    elif isinstance(msg, ApStatus):
        data = enc.ap_status(msg)
    else:
        raise ProtocolError(f"not a message of the MAVLink link: {msg!r}")
    (d,) = MavlinkDecoder().feed(data)
    assert d.message is not None, d
    return d.message
