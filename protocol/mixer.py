"""The fin mixer of both links and both sides: thesis deflections (delta_r, delta_s) <-> the
four fin angles (:func:`mix`, :func:`unmix`), and the fins' mechanical limit (:func:`within_limit`).

Convention (written down once, here and in protocol/README.md): every fin angle is positive in
the same sense as the thesis's paired deflection it belongs to, so

    delta_r = (upper_rudder + lower_rudder) / 2        delta_s = (port_stern + stbd_stern) / 2

and the autopilot commands upper = lower = delta_r and port = stbd = delta_s (:func:`mix`).
:func:`unmix` is the exact left inverse of :func:`mix`, and the projection used on measured fin
angles (a fin stuck away from its partner shows as half its error in the paired deflection).

Saturation is not done here: the wire carries +-40 deg and the fin node rejects commands beyond
its mechanical limit :data:`FIN_LIMIT_RAD` (see :func:`within_limit`). Non-finite input raises
:class:`protocol.errors.ProtocolError`. Pure functions, no state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from protocol.errors import ProtocolError
from protocol.messages import FinCommand, FinFeedback

__all__ = ["FIN_LIMIT_RAD", "Deflection", "mix", "mix_angles", "unmix", "unmix_angles",
           "within_limit"]

FIN_LIMIT_RAD = math.radians(15.0)  # mechanical limit of every fin


@dataclass(frozen=True, slots=True)
class Deflection:
    """The thesis's paired deflections: rudder delta_r and stern plane delta_s, rad."""
    delta_r_rad: float
    delta_s_rad: float


_INF = math.inf


def _finite(name: str, value: float) -> float:
    if type(value) is float and -_INF < value < _INF:  # the common case, checked first
        return value
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ProtocolError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def mix_angles(delta_r_rad: float, delta_s_rad: float) -> tuple[float, float, float, float]:
    """The mixer's arithmetic on plain numbers, unchecked: (upper, lower, port, stbd) =
    (delta_r, delta_r, delta_s, delta_s). For values already checked; :func:`mix` checks."""
    return delta_r_rad, delta_r_rad, delta_s_rad, delta_s_rad


def unmix_angles(upper: float, lower: float, port: float,
                 stbd: float) -> tuple[float, float]:
    """The unmixer's arithmetic on plain numbers, unchecked: (delta_r, delta_s) =
    ((upper + lower) / 2, (port + stbd) / 2). For values known finite (the plant's actuator
    outputs, a record's columns); :func:`unmix` checks."""
    return 0.5 * (upper + lower), 0.5 * (port + stbd)


def mix(delta_r_rad: float, delta_s_rad: float) -> FinCommand:
    """The fin command for deflections ``(delta_r, delta_s)``: upper = lower = delta_r,
    port = stbd = delta_s. No saturation; non-finite input raises ProtocolError."""
    up, lo, po, st = mix_angles(_finite("delta_r_rad", delta_r_rad),
                                _finite("delta_s_rad", delta_s_rad))
    return FinCommand(upper_rudder_rad=up, lower_rudder_rad=lo, port_stern_rad=po,
                      stbd_stern_rad=st)


def unmix(fins: FinCommand | FinFeedback) -> Deflection:
    """``delta_r = (upper + lower) / 2``, ``delta_s = (port + stbd) / 2`` of four fin angles."""
    up = _finite("upper_rudder_rad", fins.upper_rudder_rad)
    lo = _finite("lower_rudder_rad", fins.lower_rudder_rad)
    po = _finite("port_stern_rad", fins.port_stern_rad)
    st = _finite("stbd_stern_rad", fins.stbd_stern_rad)
    dr, ds = unmix_angles(up, lo, po, st)
    return Deflection(delta_r_rad=dr, delta_s_rad=ds)


def within_limit(fins: FinCommand | FinFeedback, limit_rad: float = FIN_LIMIT_RAD) -> bool:
    """True when every fin angle is finite and |angle| <= ``limit_rad`` (the node's check)."""
    angles = (fins.upper_rudder_rad, fins.lower_rudder_rad, fins.port_stern_rad,
              fins.stbd_stern_rad)
    return all(math.isfinite(a) and abs(a) <= limit_rad for a in angles)
