"""Fault injection: one injector, a closed vocabulary, addressed by component (STYLE.md habit 9).

A fault is a string ``KIND:COMPONENT[:key=value...]``, the same in scenarios, on the command
line (``hil run ... --fault drop:nav_depth:p=0.2``) and in tests:

==========  ==========================================================================
drop        the component's frames are lost with probability ``p`` (default 1)
duplicate   each frame is sent twice with probability ``p``
corrupt     one random bit of the frame is flipped with probability ``p``
delay       frames are held back ``ticks`` control ticks (default 1) and sent late
off         the component falls silent (every frame dropped)
stuck       the component keeps reporting the value it had when the fault began
noise       Gaussian noise of standard deviation ``std`` (SI units) on its values
==========  ==========================================================================

Every fault may carry ``from_s`` and ``to_s`` (sim time window, default the whole run) and is
seeded (``seed``, default 0) so a run repeats. Components are the bus's frames, named as in the
DBC but lower case: ``nav_attitude``, ``nav_rates``, ``nav_velocity``, ``nav_depth``,
``nav_position``, ``sim_tick``, ``fin_feedback``, ``thr_feedback``, ``ap_fincmd``,
``ap_thrustercmd``, ``ap_status``, ``fin_status``, ``thr_status``, ``nav_status``, ``sim_status``,
or ``*``. On the MAVLink link a tick's sensor messages travel in one datagram: a frame-level
fault on any ``nav_*`` or ``sim_tick`` acts on that datagram (and, since the tick travels with
the sensors, losing it in lockstep is a lockstep loss, not a sensor timeout); one on
``ap_fincmd`` or ``ap_thrustercmd`` on the command (HIL_ACTUATOR_CONTROLS carries both), one on
``ap_status`` on the status datagram, one on ``fin_feedback`` or ``thr_feedback`` on the
actuator feedback datagram.
``stuck`` and ``noise`` act on values before they are encoded (a stuck sensor still sends
valid frames); the others act on the encoded frames (what the bus does to them).

Options must be finite numbers (no NaN; only ``to_s`` may be ``inf``), ``from_s`` and ``std``
non-negative, with ``from_s < to_s``, ``0 <= p <= 1`` and ``ticks >= 1``: anything else is a
:class:`FaultError` (a ValueError) that names the option.

The plant applies the faults of the frames it sends, the autopilot those of the frames it sends
(:func:`side_of`): the frame faults through :class:`FaultyTransport`, a decorator around the
process's transport, the value faults (:meth:`FaultInjector.apply_values`) in the process
before it encodes.
"""

from __future__ import annotations

import math
import random
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

from hil.transports.base import Transport, TransportDecorator
from protocol import kinds
from protocol.packet import Packet

KINDS = ("drop", "duplicate", "corrupt", "delay", "off", "stuck", "noise")
VALUE_KINDS = ("stuck", "noise")
#: the components: the kind table's (protocol.kinds.COMPONENTS), and ``*`` for all
COMPONENTS = (*kinds.COMPONENTS, "*")
#: indices into the 12-state (sensors) or into gamma [X_prop K_prop delta_s delta_r]
#: (commands) of the components whose values a value fault acts on (the kind table's)
VALUE_INDEX = {k.component: k.state or k.inputs for k in kinds.KINDS
               if k.role in (kinds.Role.SENSOR, kinds.Role.COMMAND)}
_SIDE = {k.component: k.side for k in kinds.KINDS}


class FaultError(ValueError):
    pass


@dataclass
class Fault:
    kind: str
    component: str
    p: float = 1.0
    from_s: float = 0.0
    to_s: float = float("inf")
    ticks: int = 1
    std: float = 0.0
    seed: int = 0
    text: str = ""
    rng: random.Random = field(default_factory=random.Random, repr=False)
    held: list[float] | None = None  # stuck values

    def active(self, t_s: float) -> bool:
        return self.from_s <= t_s < self.to_s

    def matches(self, component: str | tuple[str, ...]) -> bool:
        if self.component == "*":
            return True
        return self.component in component if isinstance(component, tuple) else \
            self.component == component


def parse_fault(text: str) -> Fault:
    parts = text.strip().split(":")
    if len(parts) < 2:
        raise FaultError(f"fault {text!r}: expected KIND:COMPONENT[:key=value...]")
    kind, comp = parts[0].lower(), parts[1].lower()
    if kind not in KINDS:
        raise FaultError(f"fault {text!r}: kind must be one of {KINDS}")
    if comp not in COMPONENTS:
        raise FaultError(f"fault {text!r}: component must be one of {COMPONENTS}")
    f = Fault(kind, comp, text=text)
    for kv in parts[2:]:
        key, sep, val = kv.partition("=")
        if not sep:
            raise FaultError(f"fault {text!r}: option {kv!r} is not key=value")
        try:
            if key in ("p", "from_s", "to_s", "std"):
                setattr(f, key, float(val))
            elif key in ("ticks", "seed"):
                setattr(f, key, int(val))
            else:
                raise FaultError(f"fault {text!r}: unknown option {key!r}")
        except ValueError as exc:
            raise FaultError(f"fault {text!r}: {key} = {val!r} is not a number") from exc
    _check_options(f, text)
    if kind in VALUE_KINDS and comp not in VALUE_INDEX:
        raise FaultError(f"fault {text!r}: {kind} needs a component with values "
                         f"({sorted(VALUE_INDEX)})")
    if kind == "noise" and f.std == 0.0:
        raise FaultError(f"fault {text!r}: noise needs std > 0")
    f.rng.seed(f.seed * 7919 + KINDS.index(kind) * 31 + COMPONENTS.index(comp))
    return f


def _check_options(f: Fault, text: str) -> None:
    """Each option in its range, NaN nowhere (a NaN window never opens, a NaN std poisons
    every value): a FaultError that names the option."""

    def need(ok: bool, key: str, rule: str) -> None:
        if not ok:
            raise FaultError(f"fault {text!r}: {key} must be {rule}, got {getattr(f, key)!r}")

    need(math.isfinite(f.p) and 0.0 <= f.p <= 1.0, "p", "a probability, 0 <= p <= 1")
    need(math.isfinite(f.from_s) and f.from_s >= 0.0, "from_s",
         "a finite sim time >= 0 (seconds)")
    need(not math.isnan(f.to_s) and f.to_s > f.from_s, "to_s",
         "a sim time after from_s (seconds; inf: to the end of the run)")
    need(f.ticks >= 1, "ticks", "a whole number of control ticks >= 1")
    need(math.isfinite(f.std) and f.std >= 0.0, "std",
         "a finite standard deviation >= 0 (SI units)")


def side_of(fault: Fault) -> tuple[str, ...]:
    """Which process applies it: the one that sends the component's frames."""
    if fault.component == "*":
        return ("plant", "autopilot")
    return (_SIDE[fault.component],)


class FaultInjector:
    """Applies a list of faults on one side. ``counts`` says what it did, per fault."""

    def __init__(self, faults: list[Fault]) -> None:
        self.faults = faults
        self.counts: Counter[str] = Counter()
        self._delayed: list[tuple[int, object]] = []

    @classmethod
    def from_specs(cls, specs: list[str], side: str) -> FaultInjector:
        faults = [parse_fault(s) for s in specs]
        return cls([f for f in faults if side in side_of(f)])

    def __bool__(self) -> bool:
        return bool(self.faults)

    def reset(self) -> None:
        """A new run (the plant restarted): frames held back and stuck values are dropped."""
        self._delayed.clear()
        for f in self.faults:
            f.held = None

    def apply_values(self, t_s: float, values: list[float], sensors: bool) -> list[float]:
        """stuck and noise on the sensed state (sensors=True) or on the command gamma."""
        out = list(values)
        for f in self.faults:
            if f.kind not in VALUE_KINDS or f.component not in VALUE_INDEX:
                continue
            if (_SIDE[f.component] == "autopilot") == sensors:
                continue
            idx = VALUE_INDEX[f.component]
            if not f.active(t_s):
                f.held = None
                continue
            if f.kind == "stuck":
                if f.held is None:
                    f.held = [out[i] for i in idx]
                for i, v in zip(idx, f.held):
                    out[i] = v
            else:
                for i in idx:
                    out[i] += f.rng.gauss(0.0, f.std)
            self.counts[f.text] += 1
        return out

    def apply_packets(self, t_s: float, tick: int, packets: list[Packet], component_of: Callable[
            [Packet], str | tuple[str, ...]]) -> list[Packet]:
        """drop, duplicate, corrupt, delay and off on one tick's packets (in order)."""
        out: list = [p for due, p in self._delayed if due <= tick]
        self._delayed = [(due, p) for due, p in self._delayed if due > tick]
        for pkt in packets:
            comp = component_of(pkt)
            keep, copies = True, 1
            for f in self.faults:
                if f.kind in VALUE_KINDS or not f.matches(comp) or not f.active(t_s):
                    continue
                if f.kind == "off" or (f.kind == "drop" and f.rng.random() < f.p):
                    keep = False
                elif f.kind == "duplicate" and f.rng.random() < f.p:
                    copies = 2
                elif f.kind == "corrupt" and f.rng.random() < f.p:
                    pkt = _flip_bit(pkt, f.rng)
                elif f.kind == "delay":
                    self._delayed.append((tick + f.ticks, pkt))
                    keep = False
                else:
                    continue
                self.counts[f.text] += 1
            if keep:
                out.extend([pkt] * copies)
        return out


def _flip_bit(pkt: Packet, rng: random.Random) -> Packet:
    """``pkt`` with one random bit of its data flipped (a CAN frame or a MAVLink datagram)."""
    b = bytearray(pkt.data)
    if b:
        bit = rng.randrange(len(b) * 8)
        b[bit // 8] ^= 1 << (bit % 8)
    return pkt._replace(data=bytes(b))


class FaultyTransport(TransportDecorator):
    """``inner`` with the frame faults of ``injector`` applied to every send, per tick (the
    ``tick`` each send names: ``delay`` holds frames back that many ticks); ``components``:
    the link adapter's packet -> component(s) of the kind table
    (:meth:`protocol.packet.LinkAdapter.components`). Receiving is the inner transport's."""

    def __init__(self, inner: Transport, injector: FaultInjector,
                 components: Callable[[Packet], str | tuple[str, ...]]) -> None:
        super().__init__(inner)
        self.injector = injector
        self.components = components

    def send(self, packets: list[Packet], timestamp: float = 0.0, tick: int = 0) -> None:
        self.inner.send(self.injector.apply_packets(timestamp, tick, packets, self.components),
                        timestamp, tick)
