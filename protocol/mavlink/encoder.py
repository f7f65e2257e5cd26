"""The MAVLink encoder of one endpoint: the HIL link's messages packed from the layout table
(byte for byte as pymavlink packs them), pymavlink as the reference and fallback path, and the
ground-station messages (:mod:`protocol.mavlink.gcs`). Owns the endpoint's sequence number."""

from __future__ import annotations

import io
import struct

from protocol.errors import ProtocolError
from protocol.generated import mavlink_tork as mavlink
from protocol.geometry import body_to_ned, euler_to_quaternion, ned_velocity
from protocol.mavlink import gcs
from protocol.mavlink.framing import pack_packet
from protocol.mavlink.layout import (
    CONTROL_SCALE,
    HIL_MODE,
    LOCKSTEP,
    W_AP_STATUS,
    W_CONTROLS,
    W_FEEDBACK,
    W_NAV,
    W_STATE,
    W_TICK,
    Wire,
)
from protocol.mavlink.values import f32, f32_ok, finite, i16, int_in, round_finite, u32_ok, usec
from protocol.mavlink.values import usec_fast as _usec_fast
from protocol.messages import (
    ApMode,
    ApStatus,
    Attitude,
    BodyVelocity,
    Depth,
    FailsafeCause,
    FinCommand,
    FinFeedback,
    HilActuatorFeedback,
    HilCommand,
    PlantSample,
    Position,
    Rates,
    Tick,
)
from protocol.numbers import round_half_away

__all__ = ["MavlinkEncoder"]

_ZEROS_12 = (0.0,) * 12
_SX, _SK, _SS, _SR = CONTROL_SCALE
_CONTROL_NAMES = ("x_prop_n", "k_prop_nm", "delta_s_rad", "delta_r_rad")


def _normalized(name: str, value: float, scale: float) -> float:
    """``value`` over its full scale, in -1..1 (HIL_ACTUATOR_CONTROLS); beyond raises."""
    n = f32(name, value) / scale
    if not -1.0 <= n <= 1.0:
        raise ProtocolError(f"{name} = {value} beyond the full scale +-{scale:g}")
    return n


class MavlinkEncoder:
    """Packs the messages of one MAVLink endpoint; owns its sequence number (wraps at 256).

    The HIL link's messages (``sample``, ``command``, ``actuator_feedback``, ``ap_status``) are
    packed by the fast path of this module, byte for byte as pymavlink packs them; the ground
    station messages by pymavlink. Where the fast path does not take a value as is (an error
    to raise, an int subclass, ...) the pymavlink path runs and decides. ``fast=False``: pymavlink
    packs everything (the reference the fast path is tested against). Encoding is strict:
    non-finite values, values float32 or the field's integer type cannot hold, and text that
    does not fit raise :class:`ProtocolError`."""

    def __init__(self, system_id: int, component_id: int, *, fast: bool = True) -> None:
        self._buf = io.BytesIO()
        self._mav = mavlink.MAVLink(self._buf, srcSystem=system_id, srcComponent=component_id)
        ids_ok = all(type(i) is int and 0 <= i <= 255 for i in (system_id, component_id))
        self.fast = bool(fast) and ids_ok  # else pymavlink packs, and raises on bad ids
        self._ids = (system_id, component_id)

    def _packet(self, wire: Wire, payload: bytes) -> bytes:
        """One MAVLink 2 packet of ``payload`` with the next sequence number (as pymavlink)."""
        mav = self._mav
        seq = mav.seq
        mav.seq = (seq + 1) % 256
        return pack_packet(seq, self._ids, wire.header_id, wire.crc_extra, payload)

    @property
    def seq(self) -> int:
        """Sequence number of the next packet."""
        return int(self._mav.seq)

    def _send(self, *msgs: mavlink.MAVLink_message) -> bytes:
        for m in msgs:
            try:
                self._mav.send(m)
            except (struct.error, OverflowError) as exc:  # guarded above; belt and braces
                raise ProtocolError(f"{m.get_type()}: {exc}") from None
        out = self._buf.getvalue()
        self._buf.seek(0)
        self._buf.truncate()
        return out

    # -- HIL link
    def sample(self, s: PlantSample) -> bytes:
        """HIL_STATE_QUATERNION, TORK_HIL_NAV, then TORK_HIL_TICK for one tick."""
        out = self._sample_fast(s) if self.fast else None
        return out if out is not None else self._sample_reference(s)

    def sample_of(self, tick: Tick, attitude: Attitude, rates: Rates, velocity: BodyVelocity,
                  depth: Depth, position: Position) -> bytes:
        """:meth:`sample` of the parts of a :class:`PlantSample` (made only if the reference
        path runs)."""
        out = (self._sample_parts_fast(tick, attitude, rates, velocity, depth, position)
               if self.fast else None)
        return out if out is not None else self._sample_reference(
            PlantSample(tick, attitude, rates, velocity, depth, position))

    def command(self, c: HilCommand) -> bytes:
        """HIL_ACTUATOR_CONTROLS answering the tick at ``c.sim_time_s``."""
        out = self._command_fast(c) if self.fast else None
        return out if out is not None else self._command_reference(c)

    def actuator_feedback(self, fb: HilActuatorFeedback) -> bytes:
        """TORK_HIL_ACTUATOR_FEEDBACK."""
        out = self._actuator_feedback_fast(fb) if self.fast else None
        return out if out is not None else self._actuator_feedback_reference(fb)

    def ap_status(self, st: ApStatus) -> bytes:
        """TORK_AP_STATUS."""
        out = self._ap_status_fast(st) if self.fast else None
        return out if out is not None else self._ap_status_reference(st)

    # -- HIL link, the fast path: None (nothing sent) for anything not taken as is
    def _sample_fast(self, s: PlantSample) -> bytes | None:
        return self._sample_parts_fast(s.tick, s.attitude, s.rates, s.velocity, s.depth,
                                       s.position)

    def _sample_parts_fast(self, tk: Tick, a: Attitude, r: Rates, vel: BodyVelocity,
                           dep: Depth, pos: Position) -> bytes | None:
        phi, theta, psi = a.phi_rad, a.theta_rad, a.psi_rad
        u, v, w = vel.u_m_s, vel.v_m_s, vel.w_m_s
        p, q, rr = r.p_rad_s, r.q_rad_s, r.r_rad_s
        depth, x, y = dep.depth_m, pos.x_m, pos.y_m
        tick, version = tk.tick, tk.version
        if not (u32_ok(tick) and type(version) is int and 0 <= version <= 255
                and type(phi) is float and type(theta) is float and type(psi) is float
                and (phi - phi) + (theta - theta) + (psi - psi) == 0.0
                and f32_ok(u, v, w, p, q, rr, depth, x, y)):
            return None
        t_us = _usec_fast(tk.sim_time_s)
        if t_us is None:
            return None
        qw, qx, qy, qz = euler_to_quaternion(phi, theta, psi)
        n, e, d = ned_velocity(phi, theta, psi, u, v, w)
        alt = round_finite(-depth * 1000.0)
        vx, vy, vz = round_finite(n * 100.0), round_finite(e * 100.0), round_finite(d * 100.0)
        if not (-2**31 <= alt < 2**31 and -32768 <= vx <= 32767 and -32768 <= vy <= 32767
                and -32768 <= vz <= 32767):
            return None
        return b"".join((
            self._packet(W_STATE, W_STATE.struct.pack(
                t_us, qw, qx, qy, qz, p, q, rr, 0, 0, alt, vx, vy, vz, 0, 0, 0, 0, 0)),
            self._packet(W_NAV, W_NAV.struct.pack(t_us, tick, u, v, w, depth, x, y)),
            self._packet(W_TICK, W_TICK.struct.pack(t_us, tick, version))))

    def _command_fast(self, c: HilCommand) -> bytes | None:
        x, k, ds, dr, lockstep = c.x_prop_n, c.k_prop_nm, c.delta_s_rad, c.delta_r_rad, c.lockstep
        if not (f32_ok(x, k, ds, dr) and (lockstep is True or lockstep is False)):
            return None
        t_us = _usec_fast(c.sim_time_s)
        if t_us is None:
            return None
        x, k, ds, dr = x / _SX, k / _SK, ds / _SS, dr / _SR  # normalized (layout.CONTROL_SCALE)
        if not (-1.0 <= x <= 1.0 and -1.0 <= k <= 1.0 and -1.0 <= ds <= 1.0
                and -1.0 <= dr <= 1.0):
            return None
        return self._packet(W_CONTROLS, W_CONTROLS.struct.pack(
            t_us, LOCKSTEP if lockstep else 0, x, k, ds, dr, *_ZEROS_12, HIL_MODE))

    def _actuator_feedback_fast(self, fb: HilActuatorFeedback) -> bytes | None:
        f, th = fb.fins, fb.thruster
        angles = (f.upper_rudder_rad, f.lower_rudder_rad, f.port_stern_rad, f.stbd_stern_rad)
        x, k = th.x_prop_n, th.k_prop_nm
        if not (u32_ok(fb.tick) and f32_ok(*angles, x, k)):
            return None
        t_us = _usec_fast(fb.sim_time_s)
        if t_us is None:
            return None
        return self._packet(W_FEEDBACK, W_FEEDBACK.struct.pack(t_us, fb.tick, *angles, x, k))

    def _ap_status_fast(self, st: ApStatus) -> bytes | None:
        mode, cause, flags, overruns = st.mode, st.failsafe_cause, st.error_flags, st.overrun_count
        if not (type(mode) is ApMode and type(cause) is FailsafeCause
                and isinstance(flags, int) and not isinstance(flags, bool) and 0 <= flags <= 0xFFFF
                and isinstance(overruns, int) and not isinstance(overruns, bool)
                and 0 <= overruns <= 0xFFFF):
            return None
        return self._packet(W_AP_STATUS, W_AP_STATUS.struct.pack(
            int(flags), int(overruns), mode.value, cause.value))

    # -- HIL link, the reference path (pymavlink)
    def _sample_reference(self, s: PlantSample) -> bytes:
        mav = self._mav
        t_us = usec("tick.sim_time_s", s.tick.sim_time_s)
        tick = int_in("tick.tick", s.tick.tick, 0, 2**32 - 1)
        version = int_in("tick.version", s.tick.version, 0, 255)
        a = s.attitude
        q = euler_to_quaternion(finite("phi_rad", a.phi_rad), finite("theta_rad", a.theta_rad),
                                finite("psi_rad", a.psi_rad))
        vel = BodyVelocity(f32("u_m_s", s.velocity.u_m_s), f32("v_m_s", s.velocity.v_m_s),
                           f32("w_m_s", s.velocity.w_m_s))
        n, e, d = body_to_ned(a, vel)
        depth = f32("depth_m", s.depth.depth_m)
        state = mav.hil_state_quaternion_encode(
            t_us, list(q),
            f32("p_rad_s", s.rates.p_rad_s), f32("q_rad_s", s.rates.q_rad_s),
            f32("r_rad_s", s.rates.r_rad_s),
            0, 0, int_in("alt (mm)", round_half_away(-depth * 1000.0), -2**31, 2**31 - 1),
            i16("vx", n, 100.0), i16("vy", e, 100.0), i16("vz", d, 100.0),
            0, 0, 0, 0, 0)
        nav = mav.tork_hil_nav_encode(
            t_us, tick, vel.u_m_s, vel.v_m_s, vel.w_m_s, depth,
            f32("x_m", s.position.x_m), f32("y_m", s.position.y_m))
        tick_msg = mav.tork_hil_tick_encode(t_us, tick, version)
        return self._send(state, nav, tick_msg)

    def _command_reference(self, c: HilCommand) -> bytes:
        values = (c.x_prop_n, c.k_prop_nm, c.delta_s_rad, c.delta_r_rad)
        controls = [_normalized(n, v, s) for n, v, s in zip(_CONTROL_NAMES, values,
                                                              CONTROL_SCALE)]
        controls += [0.0] * 12
        if not isinstance(c.lockstep, bool):
            raise ProtocolError(f"lockstep must be a bool, got {c.lockstep!r}")
        msg = self._mav.hil_actuator_controls_encode(
            usec("sim_time_s", c.sim_time_s), controls, HIL_MODE, LOCKSTEP if c.lockstep else 0)
        return self._send(msg)

    def _actuator_feedback_reference(self, fb: HilActuatorFeedback) -> bytes:
        f = fb.fins
        angles = [f32("upper_rudder_rad", f.upper_rudder_rad),
                  f32("lower_rudder_rad", f.lower_rudder_rad),
                  f32("port_stern_rad", f.port_stern_rad),
                  f32("stbd_stern_rad", f.stbd_stern_rad)]
        msg = self._mav.tork_hil_actuator_feedback_encode(
            usec("sim_time_s", fb.sim_time_s), int_in("tick", fb.tick, 0, 2**32 - 1), angles,
            f32("x_prop_n", fb.thruster.x_prop_n), f32("k_prop_nm", fb.thruster.k_prop_nm))
        return self._send(msg)

    def _ap_status_reference(self, st: ApStatus) -> bytes:
        msg = self._mav.tork_ap_status_encode(
            int(ApMode(st.mode)), int(FailsafeCause(st.failsafe_cause)),
            int_in("error_flags", st.error_flags, 0, 0xFFFF),
            int_in("overrun_count", st.overrun_count, 0, 0xFFFF))
        return self._send(msg)

    # -- ground station (protocol.mavlink.gcs)
    def heartbeat(self, mode: ApMode, hil: bool = True) -> bytes:
        """HEARTBEAT: MAV_TYPE_SUBMARINE, MAV_AUTOPILOT_GENERIC, custom_mode = ApMode."""
        return self._send(gcs.heartbeat(self._mav, mode, hil))

    def gcs_telemetry(self, s: PlantSample, fins: FinCommand | FinFeedback, x_prop_n: float,
                      temperature_c: float = 15.0,
                      rho_kg_m3: float = gcs.RHO_WATER_KG_M3) -> bytes:
        """ATTITUDE, LOCAL_POSITION_NED, SCALED_PRESSURE and SERVO_OUTPUT_RAW of one sample
        (:func:`protocol.mavlink.gcs.telemetry`)."""
        return self._send(*gcs.telemetry(self._mav, s, fins, x_prop_n, temperature_c, rho_kg_m3))

    def statustext(self, text: str, severity: int = mavlink.MAV_SEVERITY_INFO) -> bytes:
        """STATUSTEXT: ASCII text of at most 50 characters (longer raises, it is not split)."""
        return self._send(gcs.statustext(self._mav, text, severity))
