"""Transport arguments: what each transport needs on the plant's and the autopilot's command
line, and the servers some transports need first.

Owns the transport names' requirements (:func:`transport_reason`: can it run here?), the CAN
server choices (the project's hub, python-can-remote), and :func:`link_args`, which starts the
bus server a transport needs (in the caller's :class:`~hil.orchestration.supervision.ChildGroup`)
and returns the ``--link ...`` arguments of both processes. The multicast group and port, the
MAVLink port pair and the hub's capture options are decided here and nowhere else.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from hil.orchestration.supervision import ChildGroup
from hil.realtime import LOCKSTEP_PRIORITY, REALTIME_PRIORITY
from hil.transports.mavlink_udp import free_ports, free_udp_ports
from hil.transports.netns import unshare_available

MULTICAST_GROUP = "239.74.163.2"


class TransportUnavailable(RuntimeError):
    """The transport cannot run on this machine; the message says why."""


def vcan_reason() -> str | None:
    """None when socketcan on vcan0 works here, else why not."""
    import socket

    if not hasattr(socket, "AF_CAN"):
        return "this Python has no AF_CAN"
    try:
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    except OSError as exc:
        return f"the kernel has no CAN (AF_CAN: {exc.strerror})"
    try:
        s.bind(("vcan0",))
    except OSError as exc:
        return f"no vcan0 ({exc.strerror}); run hil/vcan_setup.sh as root"
    finally:
        s.close()
    return None


def transport_reason(transport: str) -> str | None:
    """None when ``transport`` can run here, else the reason it cannot."""
    if transport == "socketcan":
        return vcan_reason()
    if transport == "udp-multicast":
        return unshare_available()
    return None


CAN_SERVERS = ("hub", "python-can-remote")


def link_args(transport: str, out: Path, group: ChildGroup, can_server: str = "hub",
              mode: str = "lockstep", py: str = sys.executable
              ) -> tuple[list[str], list[str], dict[str, Any]]:
    """Command-line arguments that put plant and autopilot on ``transport`` (the caller adds
    ``--spin-us``: the same for every transport); ``py``: the interpreter that runs a bus
    server this transport needs."""
    info: dict[str, Any] = {}
    if transport == "can-server" and can_server == "python-can-remote":
        (port,) = free_ports(1)
        group.start("can-remote", [py, "-m", "can_remote", "--interface", "virtual",
                                   "--channel", f"tork{port}", "--host", "127.0.0.1",
                                   "--port", str(port)])
        wait_tcp(port, group.procs["can-remote"])
        info["can_server"] = f"python-can-remote (virtual bus) 127.0.0.1:{port}"
        a = ["--link", "can", "--can-interface", "remote", "--can-channel",
             f"ws://127.0.0.1:{port}/"]
        return a, list(a), info
    if transport == "can-server":
        from hil.recordstream import capture_name

        port_file = out / "canhub.port"
        with contextlib.suppress(FileNotFoundError):
            port_file.unlink()
        # the hub writes the bus capture, off the plant's critical path. It starts beside the
        # plant and the autopilot (their clients retry the connection while it comes up)
        (port,) = free_ports(1)
        # lockstep: the capture formatted at the end; the hub in SCHED_FIFO like the plant and
        # the autopilot where allowed (hil/realtime.py), real time a step above
        extra = (["--capture-hold-mb", "64", "--rt-priority", str(LOCKSTEP_PRIORITY)]
                 if mode == "lockstep" else ["--rt-priority", str(REALTIME_PRIORITY)])
        group.start("canhub", [py, "-m", "hil.transports.canhub", "--port", str(port),
                               "--port-file", str(port_file), "--capture",
                               str(out / capture_name("bus.log")),
                               *extra])
        info["can_server"] = f"torkhub 127.0.0.1:{port}"
        a = ["--link", "can", "--can-interface", "torkhub", "--can-channel", f"127.0.0.1:{port}"]
        return [*a, "--no-capture"], list(a), info
    if transport == "socketcan":
        a = ["--link", "can", "--can-interface", "socketcan", "--can-channel", "vcan0"]
        return a, list(a), info
    if transport == "udp-multicast":
        port = 43113 + (os.getpid() % 1000)  # a private namespace: the port is ours alone
        info["multicast"] = f"{MULTICAST_GROUP}:{port} (private network namespace)"
        a = ["--link", "can", "--can-interface", "udp_multicast", "--can-channel",  # in netns
             MULTICAST_GROUP, "--can-option", f"port={port}"]
        return a, list(a), info
    if transport == "mavlink":
        pp, ap = free_udp_ports(2)
        info["mavlink_udp"] = f"plant 127.0.0.1:{pp}, autopilot 127.0.0.1:{ap}"
        return (["--link", "mavlink", "--mavlink-port", str(pp), "--mavlink-peer-port", str(ap)],
                ["--link", "mavlink", "--mavlink-port", str(ap), "--mavlink-peer-port", str(pp)],
                info)
    raise TransportUnavailable(f"unknown transport {transport!r}")


def wait_tcp(port: int, proc: subprocess.Popen, timeout_s: float = 10.0) -> None:
    import socket

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            break
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.05)
    raise TransportUnavailable(f"the CAN server on 127.0.0.1:{port} did not start")
