"""The in-process runner: plant and autopilot in one process, the lockstep loop without a bus.

    for tick k:  t, seen = link.to_autopilot(k, t_k, plant)
                     (plant.sensors() at t_k, through the link: what the autopilot decodes)
                 measured = link.measured()          the actuator feedback it holds
                 gamma  = autopilot.step(t, seen, measured)
                 cmd    = link.to_plant(gamma)          what the actuator nodes decode
                 plant.command(cmd); plant.advance(dt)

It is the same loop the plant server runs in lockstep (ARCHITECTURE.md), so a lockstep run over
any transport gives the same trajectory as this one with that transport's codec quantization
(``link``), bit for bit. Without a link the autopilot sees the sensed state as is.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable

from hil.scenario import Scenario
from hil.trajectory import Trajectory
from plant_server.actuators import ActuatorCommand
from plant_server.plant import Plant


class DirectLink:
    """No bus: floats pass unchanged; both fins of a pair get the paired command. No bus also
    means no fin and thruster nodes to report back: the autopilot flies without actuator
    feedback (``measured`` None, the autopilot as the thesis prints it: what
    docs/reproduction.md's figures are). A link with nodes (:class:`hil.links.Wire`) feeds
    what they send, as the processes do."""

    name = "none"

    def to_autopilot(self, k: int, t_s: float, plant) -> tuple[float, list[float]]:
        return t_s, plant.sensors()

    def to_plant(self, gamma: tuple[float, float, float, float]) -> ActuatorCommand:
        return ActuatorCommand.from_gamma(*gamma)


def make_autopilot(scenario: Scenario, controllers: str = "py"):
    """The autopilot implementation ``controllers`` (py, or a C variant) for ``scenario``."""
    import hil.cbinding  # noqa: F401  (registers the C variants)
    from autopilot.factory import make_autopilot as make

    return make(scenario.autopilot, scenario.schedule, controllers)


class Progress:
    """Progress on stderr for long runs: a one-line bar on a terminal; elsewhere (a pipe, a CI
    log) a plain line every ``EVERY_S`` seconds of wall time. ``enabled=False``: silent."""

    EVERY_S = 5.0

    def __init__(self, total_s: float, label: str, enabled: bool | None = None) -> None:
        self.total_s, self.label = total_s, label
        self.tty = sys.stderr.isatty()
        self.enabled = True if enabled is None else enabled
        self._last = -1.0
        self._wall = time.monotonic()
        self._lines = 0

    def __call__(self, sim_s: float) -> None:
        if not self.enabled:
            return
        frac = min(1.0, sim_s / self.total_s) if self.total_s > 0 else 1.0
        if not self.tty:
            now = time.monotonic()
            if now - self._wall < self.EVERY_S:
                return
            self._wall = now
            self._lines += 1
            sys.stderr.write(f"{self.label}: {sim_s:.1f}/{self.total_s:.0f} s sim "
                             f"({100 * frac:.0f}%)\n")
            sys.stderr.flush()
            return
        if sim_s - self._last < self.total_s / 50:
            return
        self._last = sim_s
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r{self.label} [{bar:30s}] {sim_s:6.1f}/{self.total_s:.0f} s sim")
        sys.stderr.flush()

    def done(self) -> None:
        if self.enabled and self.tty:
            sys.stderr.write("\n")


def run_inproc(scenario: Scenario, link=None, controllers: str = "py",
               progress: Callable[[float], None] | None = None,
               params=None, autopilot=None) -> Trajectory:
    """Fly ``scenario`` in this process; return the trajectory (meta has wall time).
    ``params``: the plant's vehicle parameters (default: the tables); ``autopilot``: one built
    by the caller (e.g. with gains set by hand) instead of ``controllers``' for the scenario."""
    link = link or DirectLink()
    ap = autopilot if autopilot is not None else make_autopilot(scenario, controllers)
    plant = Plant(scenario.initial_state, params=params, options=scenario.plant)
    dt = 1.0 / scenario.autopilot.rate_hz
    n = int(round(scenario.duration_s / dt))
    tr = Trajectory.allocate(n, dt)
    tr.state[0] = plant.state
    measured_of = getattr(link, "measured", None)  # a link without nodes: no feedback
    t_wall = time.perf_counter()
    k = 0
    try:
        for k in range(n):
            t_k = k * dt
            t_seen, seen = link.to_autopilot(k, t_k, plant)
            gamma = ap.step_values(t_seen, seen, measured_of() if measured_of else None)
            plant.command(link.to_plant(gamma))
            tr.gamma[k] = plant.gamma()
            plant.advance(dt)
            tr.state[k + 1] = plant.state
            tr.cmd[k] = gamma
            tm = ap.telemetry
            tr.ref[k] = (tm.u_ref, tm.depth_ref, tm.psi_ref)
            tr.depth_mode[k] = tm.depth_mode
            tr.sigma[k] = tm.sigma
            if progress is not None and k % 100 == 0:
                progress(t_k)
            if not all(map(math.isfinite, plant.state)):
                tr.truncate(k + 1)
                tr.meta["error"] = f"non-finite plant state at t = {t_k + dt:.2f} s"
                break
    except ArithmeticError as exc:  # SingularAttitudeError and the like: the run ends here
        tr.truncate(k)
        tr.meta["error"] = f"{type(exc).__name__} at t = {k * dt:.2f} s: {exc}"
    except ConnectionError as exc:  # the PIL target (QEMU) stopped answering: the run failed
        tr.truncate(k)
        tr.meta["error"] = f"at t = {k * dt:.2f} s: {exc}"
        tr.meta["crashed"] = True  # hil run: EXIT_RUN_FAILED
    tr.current = plant.current_history(tr.n)  # None without an ocean current
    tr.meta["wall_time_s"] = time.perf_counter() - t_wall
    tr.meta["nan_count"] = ap.nan_count
    close = getattr(ap, "close", None) if autopilot is None else None
    if close is not None:  # the PIL target stopped here, not in a finalizer at garbage
        close()  # collection, where a Ctrl-C meanwhile would be "ignored" and the run go on
    tr.meta["controllers"] = controllers
    tr.meta["link"] = link.name
    return tr
