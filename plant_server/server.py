"""The plant server's pure core: the vehicle, its node and the per-tick records, without I/O.

:class:`PlantCore` owns what the ``plant-server`` process flies whatever carries the bytes and
whatever clock runs it: the :class:`plant_server.plant.Plant` (hull, actuators, sensors), its
:class:`plant_server.node.PlantNode` on one link adapter, the lockstep policy
(:class:`plant_server.lockstep.PlantLockstep`) and the per-tick records (true state, the gamma
the hull felt, the commands received) in a buffer of bounded rows that goes to the shell
when full (its files and timeline series: :mod:`hil.recordstream`). Time is passed in. The
process shell (arguments, transport, faults, records on disk, clocks, signals, exit codes) is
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
    shell sets it; 0 without one). ``chunk_rows``: the rows held (None: the whole mission);
    when they are full, :attr:`on_chunk` is called and they are reused (the arrays below are
    the buffer: row j is tick :attr:`base` + j; ``state`` one row more)."""

    def __init__(self, scenario: PlantScenario, params: VehicleParams, link: LinkAdapter,
                 command_timeout_s: float = 0.25,
                 lockstep: PlantLockstep | None = None,
                 chunk_rows: int | None = None) -> None:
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
        #: called with (a, b) when the rows of ticks [a, b) fill the buffer, before it is
        #: reused (the shell writes them out); None: the buffer holds the whole mission
        self.on_chunk: Callable[[int, int], None] | None = None
        self.rows = c = max(1, min(n, int(chunk_rows))) if chunk_rows else max(1, n)
        # the buffer row j holds tick base + j; touched now, so that resident memory does not
        # grow as it fills
        self.base = 0
        self.state = np.zeros((c + 1, 12))
        self.state.fill(0.0)
        self.state[0] = self.plant.state
        self.gamma = np.zeros((c, 4))
        self.cmd_rx = np.zeros((c, 6))
        self.wait_s = np.full(c, math.nan)  # timed on every WAIT_TIMED_EVERY-th tick
        self.rx_total = np.zeros(c)  # frames received so far, per tick
        self.rejected_total = np.zeros(c)  # commands rejected (E2E or range) so far
        for a in (self.gamma, self.cmd_rx, self.rx_total, self.rejected_total):
            a.fill(0.0)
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

    def set_wait(self, k: int, wait_s: float) -> None:
        """The wait for tick ``k``'s answer (lockstep; before its rows are written)."""
        self.wait_s[k - self.base] = wait_s

    def record(self) -> None:
        """The rows of the last tick advanced (see :meth:`apply_and_advance`); a full buffer
        goes to :attr:`on_chunk`."""
        if self._row is None:
            return
        k, actuators, t_s, cmd = self._row
        self._row = None
        j = k - self.base
        self.gamma[j] = self.plant.gamma_of(actuators, t_s)
        self.cmd_rx[j] = (cmd.upper_rudder_rad, cmd.lower_rudder_rad, cmd.port_stern_rad,
                          cmd.stbd_stern_rad, cmd.x_prop_n, cmd.k_prop_nm)
        self.state[j + 1] = self.plant.state
        self.rx_total[j] = self.received()
        c = self.node.cmd
        self.rejected_total[j] = sum(c.rejected_e2e.values()) + sum(c.rejected_range.values())
        if j + 1 == self.rows and self.on_chunk is not None:
            self.on_chunk(self.base, k + 1)
            self.state[0] = self.state[j + 1]
            self.wait_s.fill(math.nan)
            self.base = k + 1

    def rows_of(self, a: int, b: int, last_state: bool = False) -> dict[str, np.ndarray]:
        """Views of the buffer's rows of ticks [a, b) (within the buffer): the per-tick
        arrays, and ``state`` of ticks [a, b), or [a, b] with ``last_state``."""
        i, j = a - self.base, b - self.base
        if not (0 <= i <= j <= self.rows):
            raise IndexError(f"ticks [{a}, {b}) are not in the buffer (from {self.base})")
        return {"state": self.state[i: j + (1 if last_state else 0)], "gamma": self.gamma[i:j],
                "cmd_rx": self.cmd_rx[i:j], "lockstep_wait_s": self.wait_s[i:j],
                "rx_total": self.rx_total[i:j], "rejected_total": self.rejected_total[i:j]}

    def arrays(self) -> dict[str, np.ndarray | float]:
        """The records of the ticks flown (``plant.npz``'s arrays) while the buffer holds them
        all (no chunk went out)."""
        if self.base:
            raise RuntimeError("the records went out in chunks: read them from the file")
        r = self.rows_of(0, self.k_done, last_state=True)
        return {"state": r["state"], "gamma": r["gamma"], "cmd_rx": r["cmd_rx"],
                "lockstep_wait_s": r["lockstep_wait_s"], "dt": self.dt}
