"""The plant server's pure core: the vehicle, its node and the per-tick records, without I/O.

:class:`PlantCore` owns what the ``plant-server`` process flies whatever carries the bytes and
whatever clock runs it: the :class:`plant_server.plant.Plant` (hull, actuators, sensors), its
:class:`plant_server.node.PlantNode` on one link adapter, the lockstep policy
(:class:`plant_server.lockstep.PlantLockstep`) and the per-tick records (true state, the gamma
the hull felt, the commands received). Time is passed in. The process shell (arguments,
transport, faults, records on disk, clocks, signals, exit codes) is
:mod:`hil.processes.plant`; the lockstep protocol: protocol/README.md ("Lockstep protocol").

Importing this module loads no autopilot module and nothing of ``hil``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from plant_server.lockstep import PlantLockstep
from plant_server.node import PlantNode
from plant_server.params import VehicleParams
from plant_server.plant import Plant, PlantOptions, SensorNoise
from plant_server.scenario import PlantScenario
from protocol.packet import LinkAdapter

__all__ = ["PlantCore", "PlantOptions", "SensorNoise"]


class PlantCore:
    """One plant on one link: ``scenario`` (the plant's sections), ``params`` (the vehicle),
    ``link`` (the plant's adapter), ``command_timeout_s`` (real time: actuators to neutral when
    commands stop this long), ``lockstep`` (the lockstep policy's timeouts, or None).

    ``received`` is asked for the transport's frame count when a tick's rows are written (the
    shell sets it; 0 without one)."""

    def __init__(self, scenario: PlantScenario, params: VehicleParams, link: LinkAdapter,
                 command_timeout_s: float = 0.25,
                 lockstep: PlantLockstep | None = None) -> None:
        self.scenario = sc = scenario
        self.params = params
        self.rate = sc.rate_hz
        self.dt = sc.dt_s
        self.n = sc.n_ticks
        self.plant = Plant(sc.initial_state, params, sc.plant)
        self.link = link
        self.node = PlantNode(link, params, self.rate, command_timeout_s)
        self.lockstep = lockstep
        self.received: Callable[[], int] = lambda: 0
        n = self.n
        self.state = np.zeros((n + 1, 12))
        self.state[0] = self.plant.state
        self.gamma = np.zeros((n, 4))
        self.cmd_rx = np.zeros((n, 6))
        self.wait_s = np.full(n, math.nan)  # timed on every WAIT_TIMED_EVERY-th tick
        self.rx_total = np.zeros(n)  # frames received so far, per tick
        self.rejected_total = np.zeros(n)  # commands rejected (E2E or range) so far
        self.k_done = 0
        self._row: tuple | None = None  # tick k's rows not yet written (lockstep)

    def packets(self, k: int, sensed: list[float]) -> list:
        """The packets of tick ``k`` at ``k dt`` with the sensed state ``sensed`` (the end
        marker for ``k = n``)."""
        return self.node.publish(k, k * self.dt, sensed, self.plant.actuators)

    def apply_and_advance(self, k: int, cmd, record: bool = True) -> None:
        """Command, integrate [t_k, t_k+1]; the rows of tick k are written now or, with
        ``record=False`` (lockstep), by :meth:`record` once tick k+1 is out (the plant waits
        for the answer then; nothing in between changes what the rows hold). A non-finite
        state raises ArithmeticError (the rows written first)."""
        plant = self.plant
        plant.command(cmd)
        self._row = (k, plant.actuators, plant.t_s, cmd)  # gamma from them, in record
        plant.advance(self.dt)
        self.k_done = k + 1
        if not all(map(math.isfinite, plant.state)):
            self.record()
            raise ArithmeticError(f"non-finite plant state after tick {k}")
        if record:
            self.record()

    def record(self) -> None:
        """The rows of the last tick advanced (see :meth:`apply_and_advance`)."""
        if self._row is None:
            return
        k, actuators, t_s, cmd = self._row
        self._row = None
        self.gamma[k] = self.plant.gamma_of(actuators, t_s)
        self.cmd_rx[k] = (cmd.upper_rudder_rad, cmd.lower_rudder_rad, cmd.port_stern_rad,
                          cmd.stbd_stern_rad, cmd.x_prop_n, cmd.k_prop_nm)
        self.state[k + 1] = self.plant.state
        self.rx_total[k] = self.received()
        c = self.node.cmd
        self.rejected_total[k] = sum(c.rejected_e2e.values()) + sum(c.rejected_range.values())

    def arrays(self) -> dict[str, np.ndarray | float]:
        """The records of the ticks flown (``plant.npz``'s arrays)."""
        n = self.k_done
        return {"state": self.state[: n + 1], "gamma": self.gamma[:n], "cmd_rx": self.cmd_rx[:n],
                "lockstep_wait_s": self.wait_s[:n], "dt": self.dt}

    def series(self) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The timeline's scalar series, path -> (ticks, times, values) (degrees for a
        person: the edge)."""
        n = self.k_done
        ticks = np.arange(n + 1)
        t = ticks * self.dt
        out = {}
        names = ("x", "y", "z", "phi_deg", "theta_deg", "psi_deg", "u", "v", "w", "p_deg_s",
                 "q_deg_s", "r_deg_s")
        for i, name in enumerate(names):
            v = self.state[: n + 1, i]
            if name.endswith("_deg") or name.endswith("_deg_s"):
                v = np.degrees(np.unwrap(v) if name == "psi_deg" else v)
            out[f"/plant/state/{name}"] = (ticks, t, v)
        tk, tt = ticks[:n], t[:n]
        for i, name in enumerate(("x_prop", "k_prop", "delta_s_deg", "delta_r_deg")):
            v = self.gamma[:n, i]
            out[f"/plant/actuators/{name}"] = (tk, tt, np.degrees(v) if i >= 2 else v)
        timed = np.isfinite(self.wait_s[:n])
        out["/plant/bus/lockstep_wait_ms"] = (tk[timed], tt[timed], self.wait_s[:n][timed] * 1e3)
        out["/plant/bus/frames_received"] = (tk, tt, self.rx_total[:n])
        out["/plant/bus/commands_rejected"] = (tk, tt, self.rejected_total[:n])
        return out
