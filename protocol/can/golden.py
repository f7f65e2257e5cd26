"""Golden vectors of the TORK CAN bus: one fixed message per frame, encoded by the Python codec.

``hil/protocol_tools/codegen.py`` writes them into ``generated/c/can/tork_golden.h``; the C unit
test (``protocol/c/test_tork_e2e.c``) checks the same bytes with the C E2E code and the
cantools-generated pack/unpack, and pytest checks that the header matches :func:`golden_frames`
(so a change of the DBC or of the codec shows up on both sides).
"""

from __future__ import annotations

import math

from protocol.can.codec import TorkCanCodec, default_codec
from protocol.messages import (
    ActuatorState,
    ApErrorFlags,
    ApMode,
    ApStatus,
    Attitude,
    BodyVelocity,
    CanMessage,
    Depth,
    FailsafeCause,
    FinCommand,
    FinFeedback,
    FinStatus,
    NavState,
    NavStatus,
    PlantState,
    Position,
    Rates,
    SimStatus,
    ThrusterCommand,
    ThrusterFeedback,
    ThrusterStatus,
    Tick,
)

__all__ = ["GOLDEN_MESSAGES", "golden_frames"]

_deg = math.radians

# (message, alive counter): REMUS-like values, plus edges (wrap, negative, limits)
GOLDEN_MESSAGES: tuple[tuple[CanMessage, int], ...] = (
    # the last tick of a 48 h mission at 100 Hz: beyond 2^24, its time beyond 2^16 ms (the
    # frame carries the time's low 16 bits: protocol.can.ticktime)
    (Tick(tick=17_279_999, sim_time_s=172_799.99, version=2), 0),
    (FinCommand(_deg(10.0), _deg(10.0), _deg(-7.25), _deg(-7.25)), 1),
    (ThrusterCommand(x_prop_n=3.86, k_prop_nm=-0.543, tick_echo=17_279_999 & 0xFFFF), 2),
    (Attitude(phi_rad=_deg(-1.5), theta_rad=_deg(12.34), psi_rad=_deg(190.0)), 3),
    (Rates(p_rad_s=_deg(-0.5), q_rad_s=_deg(3.21), r_rad_s=_deg(-299.99)), 4),
    (BodyVelocity(u_m_s=1.54, v_m_s=-0.012, w_m_s=0.003), 5),
    (Depth(depth_m=999.999), 6),
    (Position(x_m=-7999.999, y_m=1234.567), 7),
    (FinFeedback(_deg(9.98), _deg(10.02), _deg(-7.2), _deg(-7.3)), 8),
    (ThrusterFeedback(x_prop_n=-64.0, k_prop_nm=6.5), 9),
    (ApStatus(ApMode.FAILSAFE, FailsafeCause.LOCKSTEP_LOST,
              int(ApErrorFlags.NAV_STALE | ApErrorFlags.E2E_REJECT), 65535), 10),
    (FinStatus(ActuatorState.TIMEOUT_NEUTRAL, 3, 4), 11),
    (ThrusterStatus(ActuatorState.FAULT, 65535, 0), 12),
    (NavStatus(NavState.DEGRADED, True, True, False, True, False), 13),
    (SimStatus(PlantState.WAITING_LOCKSTEP, 42), 15),
)


def golden_frames(codec: TorkCanCodec | None = None) -> list[tuple[int, bytes]]:
    """``(arbitration_id, 8 bytes)`` of every golden message, in table order."""
    codec = codec if codec is not None else default_codec()
    return [codec.encode(msg, counter) for msg, counter in GOLDEN_MESSAGES]
