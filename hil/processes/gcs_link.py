"""The autopilot's ``--gcs-port`` telemetry: MAVLink to a ground station on 127.0.0.1."""

from __future__ import annotations

import math

from hil.transports.mavlink_udp import UdpTransport, free_udp_ports
from protocol import can_codec as cc
from protocol import mavlink_codec as mc
from protocol.mavlink import AUTOPILOT_ID, MavlinkLink
from protocol.mixer import mix

__all__ = ["GcsLink"]


class GcsLink:
    """MAVLink to a ground station on 127.0.0.1: HEARTBEAT at 1 Hz (MAV_TYPE_SUBMARINE),
    ATTITUDE, LOCAL_POSITION_NED, SCALED_PRESSURE and SERVO_OUTPUT_RAW at 10 Hz, STATUSTEXT when
    the mode changes (protocol/README.md, the GCS mapping)."""

    def __init__(self, port: int) -> None:
        self.enc = mc.MavlinkEncoder(*AUTOPILOT_ID)
        (local,) = free_udp_ports(1)
        self.udp = UdpTransport(local, port)
        self.n = 0
        self.last_mode: tuple[int, int] | None = None
        self.errors = 0

    def send(self, k: int, t_s: float, st: list[float], gamma: tuple, mode: int,
             cause: int) -> None:
        """One status period's messages for tick ``k`` (``st``: the sensed state, ``gamma``
        [X_prop K_prop delta_s delta_r]); a value the messages cannot carry is counted."""
        out = b""
        try:
            if self.n % 10 == 0:
                out += self.enc.heartbeat(cc.ApMode(mode))
            if (mode, cause) != self.last_mode:
                self.last_mode = (mode, cause)
                text = f"mode {cc.ApMode(mode).name} {cc.FailsafeCause(cause).name}"[:50]
                out += self.enc.statustext(text, mc.mavlink.MAV_SEVERITY_WARNING
                                           if mode == 2 else mc.mavlink.MAV_SEVERITY_INFO)
            if all(map(math.isfinite, st)):
                x, y, z, phi, theta, psi, u, v, w, p, q, r = st
                s = mc.PlantSample(cc.Tick(k, t_s), cc.Attitude(phi, theta, psi),
                                   cc.Rates(p, q, r), cc.BodyVelocity(u, v, w), cc.Depth(z),
                                   cc.Position(x, y))
                out += self.enc.gcs_telemetry(s, mix(gamma[3], gamma[2]), gamma[0])
        except mc.ProtocolError:
            self.errors += 1
        self.n += 1
        self.udp.send([MavlinkLink.packet(out)])

    def close(self) -> None:
        self.udp.close()
