"""``hil run --gcs URL``: a ground station on a run, in process or across processes.

Across processes the URLs go to the autopilot process (``--gcs``), with ``--gcs-params`` the
run folder's ``gcs_params.toml``, seeded from the scenario (its ``[autopilot]`` as flown and
its ``[gcs]`` table: the effective scenario the processes read has no ``[gcs]``); a set lands
there. In process the same endpoint polls before every step of the in-process loop; with
``--mode realtime`` the loop is paced to the wall clock (a ground station then sees the
mission at its own speed), else it runs as fast as it computes. ``--gcs-key FILE`` signs the
link (the autopilot process's ``--gcs-key``; in process the same endpoint option). The
GCS events (modes, arming, missions, sets, items reached, failsafe texts; each with its tick)
are in the autopilot process's ``autopilot.json`` and ``autopilot.rrd``; in process, in the
run folder's ``gcs_events.json``.
"""

from __future__ import annotations

import time
from pathlib import Path

from hil.files import load_scenario_doc
from hil.gcs.endpoint import attach_saved, parse_url, seed

__all__ = ["Polled", "inproc_autopilot", "process_args"]


class Polled:
    """An autopilot whose every step first polls its GCS endpoint; ``paced``: each step waits
    until its sim time on the wall clock (from the first step)."""

    def __init__(self, vehicle, endpoint, paced: bool = False) -> None:
        self.vehicle, self.endpoint, self.paced = vehicle, endpoint, paced
        self._t0: float | None = None
        self._first = True

    def __getattr__(self, name: str):  # telemetry, nan_count, mode, ...
        return getattr(self.__dict__["vehicle"], name)

    def step_values(self, t_s: float, st, measured=None):
        if self._first:  # GCS_ARM_WAIT: the first step waits for an arm (GcsEndpoint)
            self._first = False
            self.endpoint.hold_for_arm()
        now = time.monotonic()
        if self.paced:
            if self._t0 is None:
                self._t0 = now - t_s
            wait = self._t0 + t_s - now
            if wait > 0:
                time.sleep(wait)
                now = time.monotonic()
        self.endpoint.poll(now)
        return self.vehicle.step_values(t_s, st, measured)


def _seed(urls: list[str], scenario, scenario_path: str, out_dir: Path) -> Path:
    for u in urls:
        parse_url(u)  # a bad address before anything starts
    return seed(Path(out_dir) / "gcs_params.toml", scenario.autopilot,
                load_scenario_doc(scenario_path).get("gcs"))


def process_args(urls: list[str], scenario, scenario_path: str, out_dir: Path,
                 key_file: str | Path | None = None) -> list[str]:
    """The autopilot process's arguments for ``urls`` (module docstring)."""
    path = _seed(urls, scenario, scenario_path, out_dir)
    key = ["--gcs-key", str(Path(key_file).resolve())] if key_file else []
    return [x for u in urls for x in ("--gcs", u)] + ["--gcs-params", str(path)] + key


def inproc_autopilot(urls: list[str], scenario, scenario_path: str, controllers: str,
                     out_dir: Path, paced: bool = False,
                     key_file: str | Path | None = None) -> Polled:
    """The in-process runner's autopilot with the GCS endpoint on ``urls`` (close it with
    ``.endpoint.close()``)."""
    import hil.cbinding  # noqa: F401  (registers the C variants)
    from autopilot.factory import make_autopilot

    path = _seed(urls, scenario, scenario_path, out_dir)
    vehicle, endpoint = attach_saved(urls, scenario.autopilot, scenario.schedule, path,
                                     lambda c, s: make_autopilot(c, s, controllers), key_file)
    endpoint.events_path = Path(out_dir) / "gcs_events.json"  # written by endpoint.close()
    return Polled(vehicle, endpoint, paced)
