"""A vehicle with a GCS endpoint flying in a thread, for the socket tests of issue 9.

The plant and a Python autopilot close the loop at the scenario's rate, ``tick_s`` of wall time
a tick (faster than real time); every tick the endpoint is polled on the wall clock, as the
autopilot process does. After the mission it keeps polling (the vehicle holds its last state)
until stopped. The trajectory is recorded for comparison with a run without a GCS."""

from __future__ import annotations

import threading
import time

import numpy as np

from autopilot.core import Autopilot
from autopilot.gcs import GcsConfig, GcsSession, ParamServer, Vehicle
from hil.files import file_store
from hil.gcs import GcsEndpoint
from hil.scenario import load_scenario
from plant_server.actuators import ActuatorCommand
from plant_server.plant import Plant

SCENARIO = "hil/scenarios/table_7_2.toml"


def baseline(seconds: float, scenario: str = SCENARIO, cfg=None) -> np.ndarray:
    """The states of ``seconds`` flown without a ground station (``cfg``: another
    configuration than the scenario's)."""
    sc = load_scenario(scenario)
    ap = Autopilot(cfg or sc.autopilot, sc.schedule)
    plant = Plant(sc.initial_state, options=sc.plant)
    dt = 1.0 / sc.autopilot.rate_hz
    out = []
    for _ in range(int(round(seconds / dt))):
        plant.command(ActuatorCommand.from_gamma(*ap.step_values(len(out) * dt,
                                                                 plant.sensors())))
        plant.advance(dt)
        out.append(list(plant.state))
    return np.array(out)


class Sim(threading.Thread):
    def __init__(self, urls: list[str], seconds: float, gcs: GcsConfig | None = None,
                 tick_s: float = 0.002, save=None, hold_s: float = 0.0,
                 start_when_armed: bool = False) -> None:
        super().__init__(daemon=True)
        sc = load_scenario(SCENARIO)
        self.sc = sc
        self.vehicle = Vehicle(Autopilot(sc.autopilot, sc.schedule), gcs or GcsConfig())
        store = file_store(save) if save else None
        self.session = GcsSession(self.vehicle, ParamServer(sc.autopilot, self.vehicle.gcs,
                                                            store))
        self.endpoint = GcsEndpoint(urls, self.session)
        self.n = int(round(seconds * sc.autopilot.rate_hz))
        self.tick_s, self.hold_s = tick_s, hold_s
        self.start_when_armed = start_when_armed
        self.states: list[list[float]] = []
        self.stop_event = threading.Event()
        self.go = threading.Event()  # the flight waits for it (polling meanwhile)
        self.error: BaseException | None = None
        self.max_poll_s = 0.0

    def run(self) -> None:
        try:
            self._run()
        except BaseException as exc:  # reported by the test
            self.error = exc

    def _poll(self) -> None:
        t0 = time.monotonic()
        self.endpoint.poll(t0)
        self.max_poll_s = max(self.max_poll_s, time.monotonic() - t0)

    def _run(self) -> None:
        sc, v = self.sc, self.vehicle
        plant = Plant(sc.initial_state, options=sc.plant)
        dt = 1.0 / sc.autopilot.rate_hz
        t_end = time.monotonic() + self.hold_s
        while not self.go.is_set() and not self.stop_event.is_set():
            self._poll()
            v.last_state = list(plant.sensors())
            time.sleep(self.tick_s)
            if self.hold_s and time.monotonic() > t_end or \
                    self.start_when_armed and v.armed:
                self.go.set()
        for k in range(self.n):
            if self.stop_event.is_set():
                break
            self._poll()
            plant.command(ActuatorCommand.from_gamma(*v.step_values(k * dt, plant.sensors())))
            plant.advance(dt)
            self.states.append(list(plant.state))
            time.sleep(self.tick_s)
        while not self.stop_event.is_set():
            self._poll()
            time.sleep(0.005)

    def stop(self) -> None:
        self.stop_event.set()
        self.join(10.0)
        self.endpoint.close()
