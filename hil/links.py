"""The in-process wire: the plant's and the autopilot's nodes (the ones the processes use) on
one protocol link, joined without a transport, so that the in-process runner applies exactly
the link's quantization and sample-and-hold (``hil run --transport inproc --quantize
{can,mavlink}``).

A lockstep run over any transport and the in-process run with that transport's link give the
same trajectory bit for bit: both call ``plant.sensors()`` once per tick, both put every value
through the same nodes' encode and decode (the actuator feedback too: :meth:`Wire.measured`),
and the autopilot sees the sim time of the decoded tick.
"""

from __future__ import annotations

from autopilot.node import AutopilotNode
from hil.scenario import Scenario
from plant_server.actuators import ActuatorCommand
from plant_server.node import PlantNode
from plant_server.params import VehicleParams, default_params
from protocol.can import CanLink
from protocol.mavlink import AUTOPILOT_ID, PLANT_ID, MavlinkLink

__all__ = ["LINKS", "LinkError", "Wire", "link_adapters", "make_quantizing_link"]

LINKS = ("can", "mavlink")


class LinkError(RuntimeError):
    """A tick or its answer did not cross the wire whole."""


def link_adapters(name: str):
    """The plant's and the autopilot's adapters of protocol link ``name`` (each end its own)."""
    if name == "can":
        return CanLink(), CanLink()
    if name == "mavlink":
        return MavlinkLink(PLANT_ID), MavlinkLink(AUTOPILOT_ID)
    raise ValueError(f"unknown link {name!r} (can, mavlink)")


class Wire:
    """A plant node and an autopilot node on link ``name``, joined without a transport."""

    def __init__(self, name: str, rate_hz: float, params: VehicleParams | None = None) -> None:
        plant_link, ap_link = link_adapters(name)
        self.name = name
        self.plant_node = PlantNode(plant_link, params or default_params(), rate_hz)
        self.ap_node = AutopilotNode(ap_link, rate_hz)
        self._k = 0
        self._t = 0.0

    def to_autopilot(self, k: int, t_s: float, plant) -> tuple[float, list[float]]:
        """Tick ``k`` of ``plant`` across the wire: the sim time and state the autopilot sees."""
        receive, event = self.ap_node.receive, None
        for p in self.plant_node.publish(k, t_s, plant.sensors(), plant.actuators):
            event = receive(p) or event
        if event is None or event.tick != k:
            raise LinkError(f"tick {k} did not arrive ({event})")
        self._k, self._t = k, event.sim_time_s
        return event.sim_time_s, self.ap_node.state()

    def measured(self) -> list[float]:
        """The actuator feedback the autopilot's node holds after the last
        :meth:`to_autopilot` ([X_prop K_prop delta_s delta_r], NaN: none came yet)."""
        return self.ap_node.measured()

    def to_plant(self, gamma: tuple[float, float, float, float]) -> ActuatorCommand:
        """The answer ``gamma`` across the wire: the command the actuator nodes accept."""
        receive = self.plant_node.receive
        for p in self.ap_node.commands(gamma, self._k, self._t):
            receive(p)
        if not self.plant_node.command_ready(self._k):
            raise LinkError(f"the answer to tick {self._k} is incomplete")
        return self.plant_node.command_now()


def make_quantizing_link(kind: str, scenario: Scenario, params: VehicleParams | None = None):
    """The :class:`Wire` that puts every tick through link ``kind``'s codecs (``params``: the
    plant's vehicle, for its actuator limits; default the tables)."""
    if kind not in LINKS:
        raise ValueError(f"unknown link {kind!r} (can, mavlink)")
    return Wire(kind, scenario.autopilot.rate_hz, params)
