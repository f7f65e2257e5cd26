"""The UDP endpoint of the ground-station link: pymavlink's ``mavutil`` sockets, MAVLink 2
(dialect ``tork.xml``, which includes ``common.xml``), bidirectional, any number of ground
stations, driven by one small call per control tick.

Addresses (``--gcs URL``, repeatable): ``udpout:HOST:PORT`` sends to a ground station that
listens there (MAVProxy's ``--master udpin:...``, QGroundControl's default 14550) and hears its
answers on the socket's own port; ``udpin:HOST:PORT`` listens, and answers every client that
sent to it (several scripts on one port). HOST is 127.0.0.1 by default (``--gcs-port PORT`` is
``--gcs udpout:127.0.0.1:PORT``), and a udpout socket is bound to 127.0.0.1 before it sends.
**The HOST of ``--gcs`` is the one place a user may widen the link** (a ground station on
another machine: ``udpout:192.168.2.1:14550``, or ``udpin:192.168.2.2:14550`` on one named
interface address): the vehicle then takes commands from that network (sign the link:
``--gcs-key``). The wildcard address (0.0.0.0, ::, an empty host) is refused: a socket of this
project never listens on every interface, and a udpout socket binds the one local address its
route to HOST leaves from before it sends.

Per tick: :meth:`GcsEndpoint.poll` reads what arrived (at most ``max_datagrams`` per socket and
``budget_s`` of reading per call, so that a flood costs bounded time per tick: the rest waits
in the socket, and what the kernel's buffer cannot hold is dropped), hands every message to
the session, sends the answers, then what the session's clock says is due (streams,
failsafes). Bad input (random
bytes, broken frames, CRC errors) is counted by the parser and never raises; a send that fails
is counted.

Signing (``--gcs-key FILE``, or SETUP_SIGNING from a GCS; MAVLink 2 signing as pymavlink
implements the spec: SHA-256 over the key and the frame, a 48-bit timestamp in 10 us units
since 2015-01-01 that must grow per (link, system, component) stream, a new stream at most a
minute behind): once on, every outgoing frame is signed, and unsigned, badly signed or replayed
frames are refused before the session sees them, and counted (``refused_unsigned``,
``refused_bad_signature`` in the stats). A SETUP_SIGNING is taken only while signing is off,
or signed with the key in force; all zero turns it off.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import struct
import time
from collections import Counter
from pathlib import Path

from autopilot.config import AutopilotConfig
from autopilot.gcs import GcsConfig, GcsSession, ParamServer, Vehicle, parse_gcs
from hil.files import file_store, load_gcs_params, save_gcs_params
from hil.gcs.args import DEFAULT_URL, add_gcs_arguments  # re-exported
from protocol.generated import mavlink_tork as mavlink

__all__ = ["DEFAULT_URL", "GcsEndpoint", "add_gcs_arguments", "attach", "attach_saved",
           "gcs_urls", "open_gcs", "parse_url", "seed"]

LOOPBACK = ("127.0.0.1", "localhost")
WILDCARD = ("0.0.0.0", "::", "*", "[::]")


def parse_url(url: str) -> tuple[str, str, int]:
    """(``udpout`` | ``udpin``, host, port) of a ``--gcs`` address (``udp:`` = ``udpin:``)."""
    kind, _, rest = str(url).partition(":")
    host, _, port = rest.rpartition(":")
    kind = {"udp": "udpin"}.get(kind, kind)
    if kind not in ("udpout", "udpin") or not host or not port.isdigit() \
            or not 0 < int(port) < 65536:
        raise ValueError(f"--gcs {url!r}: expected udpout:HOST:PORT or udpin:HOST:PORT")
    if host in WILDCARD:
        raise ValueError(f"--gcs {url!r}: the wildcard address listens on every interface; "
                         "name one local address (127.0.0.1 by default)")
    return kind, host, int(port)


def _source_address(host: str, port: int) -> str:
    """The local address a datagram to (host, port) leaves from (a connected UDP socket sends
    nothing; the kernel only picks the route)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.connect((host, port))
        return probe.getsockname()[0]


class GcsEndpoint:
    """The sockets of one vehicle's GCS link around a :class:`autopilot.gcs.GcsSession`."""

    def __init__(self, urls: list[str], session: GcsSession, max_datagrams: int = 64,
                 budget_s: float = 0.002, key_file: str | Path | None = None) -> None:
        self.session = session
        self.max_datagrams = max_datagrams
        self.budget_s = budget_s
        self.counts: Counter = Counter()
        self.urls = list(urls)
        self.conns = []
        try:
            for url in urls:
                self.conns.append(self._open(url))
        except OSError:
            self.close(final=False)
            raise
        self._signing = [c.mav.signing for c in self.conns]  # its counters outlive close()
        self.key_file = Path(key_file) if key_file else None
        #: where :meth:`close` writes the vehicle's events when no run record takes them (the
        #: in-process runner: ``gcs_events.json`` of the run folder; hil/gcs/runs.py)
        self.events_path: Path | None = None
        if self.key_file is not None and self.key_file.exists():
            self._sign(load_key(self.key_file), None)

    def _sign(self, key: bytes | None, initial_timestamp: int | None) -> None:
        """MAVLink 2 signing on every connection with ``key`` (None: off): outgoing signed,
        incoming unsigned or badly signed (a replayed timestamp included) refused, counted."""
        for i, c in enumerate(self.conns):
            if key is None:
                c.mav.signing.secret_key = None
                c.mav.signing.sign_outgoing = False
            else:
                c.setup_signing(key, True, lambda mav, msg_id: False, initial_timestamp or None,
                                link_id=i)
        self.signed = key is not None

    def _signing_changed(self) -> None:
        s = self.session
        s.signing_changed = False
        key, ts = s.signing
        self._sign(key, ts)
        if self.key_file is not None:
            save_key(self.key_file, key)

    def _open(self, url: str):
        from pymavlink import mavutil  # here: its v1.0 dialect costs every autopilot 0.1 s

        kind, host, port = parse_url(url)
        s = self.session
        conn = mavutil.mavlink_connection(f"{kind}:{host}:{port}", source_system=s.sysid,
                                          source_component=1, input=kind == "udpin")
        if kind == "udpout":  # bind before the first send (an unbound send binds the wildcard)
            conn.port.bind(("127.0.0.1" if host in LOOPBACK else _source_address(host, port), 0))
        mav = mavlink.MAVLink(conn, s.sysid, 1)
        mav.robust_parsing = True
        conn.mav = mav
        conn.url = url
        return conn

    @property
    def local_ports(self) -> list[int]:
        return [c.port.getsockname()[1] for c in self.conns]

    def _send(self, conns, msg) -> None:
        for c in conns:
            try:
                c.mav.send(msg)
                self.counts["sent"] += 1
            except (OSError, struct.error, ValueError, TypeError) as exc:
                self.counts[f"send_error {type(exc).__name__}"] += 1

    def poll(self, now_s: float, sensors_fresh: bool = True) -> None:
        """Take what arrived, answer it, then send what is due (module docstring)."""
        handle = self.session.handle
        clock = time.perf_counter
        t_end = clock() + self.budget_s
        for c in self.conns:
            for _ in range(self.max_datagrams):
                if clock() > t_end:  # a flood: the rest waits in the socket for the next tick
                    self.counts["deferred_polls"] += 1
                    break
                try:
                    data = c.recv()
                except OSError:
                    self.counts["recv_error"] += 1
                    break
                if not data:
                    break
                self.counts["datagrams"] += 1
                try:
                    msgs = c.mav.parse_buffer(data) or []
                except (mavlink.MAVError, struct.error, ValueError, IndexError) as exc:
                    self.counts[f"parse_error {type(exc).__name__}"] += 1
                    continue
                for m in msgs:
                    if m.get_type() == "BAD_DATA":
                        self.counts["bad_data"] += 1
                        continue
                    answers = handle(m, now_s)
                    if self.session.signing_changed:  # the answer goes out signed already
                        self._signing_changed()
                    for to_sender, out in answers:
                        self._send((c,) if to_sender else self.conns, out)
        for out in self.session.poll(now_s, sensors_fresh):
            self._send(self.conns, out)

    def hold_for_arm(self, sensors_fresh: bool = True, poll_s: float = 0.005) -> bool:
        """Before a lockstep run's first step, with GCS_ARM_START false and GCS_ARM_WAIT > 0:
        poll the link until the vehicle is armed (a GCS uploads a mission, arms it, sets AUTO)
        or GCS_ARM_WAIT passes; the plant waits for that first answer (its start timeout
        must be longer), so a mission started by commands flies from t = 0 as the scenario's
        would. True when it waited and the vehicle was armed."""
        v = self.session.vehicle
        wait_s = v.gcs.arm_wait_s
        if v.armed or v.gcs.arm_at_start or wait_s <= 0.0:
            return False
        t_end = time.monotonic() + wait_s
        while not v.armed and (now := time.monotonic()) < t_end:
            self.poll(now, sensors_fresh)
            time.sleep(poll_s)
        self.counts["arm_waits"] += 1
        return v.armed

    def at_tick(self, tick: int, t_s: float) -> None:
        """The next control step is the run's ``tick`` at sim time ``t_s``: what the link
        does before it is on the timeline at that tick (:class:`autopilot.gcs.Vehicle`)."""
        self.session.vehicle.at_tick(tick, t_s)

    def close(self, events: list | None = None, final: bool = True) -> None:
        """The final heartbeat and text to every GCS, then the sockets; the vehicle's events
        (arming, modes, missions, parameter sets, items reached, failsafe texts, each with
        its tick) appended to ``events`` (the run's timeline puts each at its tick), else
        written to ``events_path`` when set."""
        if final:
            for out in self.session.final():
                self._send(self.conns, out)
        if events is not None:
            events.extend(self.session.vehicle.close_events())
        elif self.events_path is not None:
            text = json.dumps(self.session.vehicle.close_events(), indent=1) + "\n"
            file_store(self.events_path)(text)
        for c in self.conns:
            c.close()
        self.conns = []

    def stats(self) -> dict:
        s = self.session
        sig = self._signing
        return {"urls": self.urls, **dict(self.counts), "signed": getattr(self, "signed", False),
                "refused_unsigned": sum(g.reject_count for g in sig),
                "refused_bad_signature": sum(g.badsig_count for g in sig),
                "received": dict(s.counts), "params_accepted": s.params.accepted,
                "params_refused": s.params.refused}


def load_key(path: Path) -> bytes | None:
    """A signing key file: 64 hex digits (all zero: signing off)."""
    text = path.read_text(encoding="ascii").strip()
    key = bytes.fromhex(text)
    if len(key) != 32:
        raise ValueError(f"{path}: a signing key is 64 hex digits")
    return key if any(key) else None


def save_key(path: Path, key: bytes | None) -> None:
    """Write the key file (mode 0600; all zero when signing is off)."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text((key or bytes(32)).hex() + "\n", encoding="ascii")
    os.chmod(tmp, 0o600)
    os.replace(tmp, path)


def gcs_urls(args: argparse.Namespace) -> list[str]:
    urls = list(getattr(args, "gcs", []) or [])
    if getattr(args, "gcs_port", None):
        urls.append(f"udpout:127.0.0.1:{args.gcs_port}")
    for u in urls:
        parse_url(u)
    return urls


def attach(urls: list[str], ap, gcs: GcsConfig, save_path: str | Path | None, make=None,
           key_file: str | Path | None = None) -> tuple[Vehicle, GcsEndpoint]:
    """``ap`` wrapped in a :class:`autopilot.gcs.Vehicle` and its endpoint on ``urls``; sets
    are saved to ``save_path``; ``make(cfg, schedule)`` rebuilds (structural sets)."""
    vehicle = Vehicle(ap, gcs, rebuild=make)
    params = ParamServer(ap.config, gcs, file_store(save_path) if save_path else None,
                         live=vehicle.python)
    return vehicle, GcsEndpoint(urls, GcsSession(vehicle, params), key_file=key_file)


def attach_saved(urls: list[str], cfg: AutopilotConfig, schedule, path: str | Path, make,
                 key_file: str | Path | None = None) -> tuple[Vehicle, GcsEndpoint]:
    """:func:`attach` to an autopilot ``make`` builds from ``cfg`` with the parameters saved
    in ``path`` over it (``[gcs]`` from there too); sets are saved back to ``path``;
    ``key_file``: signing as ``--gcs-key``."""
    cfg, gcs = load_gcs_params(path, cfg, GcsConfig())
    return attach(urls, make(cfg, schedule), gcs, path, make, key_file)


def seed(path: str | Path, cfg: AutopilotConfig, gcs_table) -> Path:
    """Write the parameter file a run's GCS starts from: ``cfg`` and the scenario's ``[gcs]``
    (how ``hil run`` hands its scenario's ``[gcs]`` to the autopilot)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_gcs_params(path, cfg, parse_gcs(gcs_table, "scenario"))
    return path


def open_gcs(args: argparse.Namespace, cfg: AutopilotConfig, schedule, scenario_doc: dict,
             make, out_dir: str | Path):
    """The GCS link a process's arguments ask for: ``(cfg, autopilot, endpoint)``. Without
    ``--gcs``: ``cfg``, ``make(cfg, schedule)`` and None (nothing changes). With it: ``cfg``
    with the saved parameters over it (``--gcs-params``), the autopilot wrapped in a
    :class:`autopilot.gcs.Vehicle`, and the endpoint. ``make(cfg, schedule)`` builds an
    autopilot of the run's implementation."""
    urls = gcs_urls(args)
    if not urls:
        return cfg, make(cfg, schedule), None
    gcs = parse_gcs(scenario_doc.get("gcs"), "scenario")
    load_path = Path(args.gcs_params) if args.gcs_params else None
    if load_path is not None:
        cfg, gcs = load_gcs_params(load_path, cfg, gcs)
    save_path = load_path or Path(out_dir) / "gcs_params.toml"
    vehicle, endpoint = attach(urls, make(cfg, schedule), gcs, save_path, make,
                               getattr(args, "gcs_key", None))
    return cfg, vehicle, endpoint
