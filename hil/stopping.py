"""How the two processes stop on SIGTERM / SIGINT: the first signal raises :class:`Stop` in the
main loop (which then writes its records); the handler first ignores both signals, so a second
one (the orchestrator's group signal and a netns supervisor's forwarded one may both arrive)
cannot cut the writing short.

Inside the private network namespace of udp_multicast (``TORK_PRIVATE_NETNS=1``) the parent is
the namespace's holder (:mod:`hil.transports.netns`); a signal that comes after it died (its
PR_SET_PDEATHSIG) says so in the Stop's message, so that both sides name the cause (issue 14)
rather than "stopped by signal 15" alone."""

from __future__ import annotations

import os
import signal

_parent: int | None = None  # the parent when the handlers were installed


class Stop(Exception):
    pass


def _on_signal(signum, frame):
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise Stop(f"signal {signum}{_netns_gone()}")


def _netns_gone() -> str:
    if os.environ.get("TORK_PRIVATE_NETNS") != "1" or _parent is None or os.getppid() == _parent:
        return ""
    return (f" (the private network namespace's holder, pid {_parent}, died: the udp_multicast "
            "bus is gone)")


def install_stop_handlers() -> None:
    global _parent
    _parent = os.getppid()
    signal.signal(signal.SIGTERM, _on_signal)
    signal.signal(signal.SIGINT, _on_signal)


def ignore_stop_signals() -> None:
    """From here on the process finishes what it writes, whatever arrives."""
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
