"""The user's files, read and written for the pure packages (ARCHITECTURE.md: files live in hil).

``protocol``, ``plant_server`` and ``autopilot`` take text and mappings and return values and
text; this module is where a path becomes that text, with the errors naming the file:

* scenario files: :func:`read_scenario_text` (a regular file of at most
  :data:`MAX_SCENARIO_BYTES`, UTF-8: a FIFO or /dev/zero is refused, not read),
  :func:`load_scenario_doc`, :func:`load_autopilot_config`, :func:`scenario_duration_s`,
  :func:`load_plant_scenario` (the plant's sections only);
* vehicle parameter files: :func:`load_params` (``plant-server --params``);
* a ground station's saved parameters: :func:`load_gcs_params`, :func:`save_gcs_params`
  (atomic) and :func:`file_store` (the ``store`` a :class:`autopilot.gcs.ParamServer` hands
  its text to).
"""

from __future__ import annotations

import os
import stat
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from autopilot.config import AutopilotConfig
    from autopilot.gcs.settings import GcsConfig
    from autopilot.reference import Schedule
    from plant_server.params import VehicleParams
    from plant_server.scenario import PlantScenario

# autopilot and plant_server are imported inside the functions that need them: the plant
# process reads its files here and loads no autopilot module, the autopilot process no plant

__all__ = ["MAX_SCENARIO_BYTES", "file_store", "load_autopilot_config", "load_gcs_params",
           "load_params", "load_plant_scenario", "load_scenario_doc", "read_scenario_text",
           "save_gcs_params", "scenario_duration_s"]

#: a scenario file larger than this (bytes) is refused: scenarios are a few kB
MAX_SCENARIO_BYTES = 1 << 20


def read_scenario_text(path: str | Path) -> str:
    """The text of a scenario file, refused with a :class:`ConfigError` (one line naming the
    file) when it is not a regular file (a FIFO would block, a device like /dev/zero never
    ends), is larger than :data:`MAX_SCENARIO_BYTES`, or is not UTF-8 text."""
    from autopilot.params import ConfigError

    return _read_scenario(path, ConfigError)


def _read_scenario(path: str | Path, error: type[ValueError]) -> str:
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise error(f"{path}: not a regular file (a scenario is a TOML file)")
        data = os.read(fd, MAX_SCENARIO_BYTES + 1)
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if len(data) > MAX_SCENARIO_BYTES:
        raise error(f"{path}: larger than {MAX_SCENARIO_BYTES} bytes: not a scenario")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text (byte {exc.start}): not a scenario "
                          "file") from None


def load_scenario_doc(path: str | Path) -> dict:
    """The TOML document of scenario file ``path`` (:func:`read_scenario_text`'s checks)."""
    from autopilot.config import parse_scenario_text

    return parse_scenario_text(read_scenario_text(path), str(path))


def load_autopilot_config(path: str | Path) -> tuple[AutopilotConfig, Schedule]:
    """The ``[autopilot]`` configuration and the schedule of scenario file ``path``."""
    from autopilot.config import autopilot_config

    return autopilot_config(load_scenario_doc(path), str(path))


def scenario_duration_s(path: str | Path, schedule: Schedule) -> float:
    """``[scenario] duration_s`` of scenario file ``path`` (default: the schedule's end)."""
    from autopilot.config import scenario_duration

    return scenario_duration(load_scenario_doc(path), schedule, str(path))


def load_plant_scenario(path: str | Path) -> PlantScenario:
    """The plant's sections of scenario file ``path`` (:class:`ScenarioError` on a defect)."""
    from plant_server.scenario import ScenarioError, parse_plant_scenario

    return parse_plant_scenario(_read_scenario(path, ScenarioError), str(path))


def load_params(path: str | Path | None = None) -> VehicleParams:
    """Load and check a vehicle parameter file (default: the shipped one); raise
    :class:`plant_server.params.ParamsError` on any defect."""
    from plant_server.params import DEFAULT_PATH, ParamsError, parse_params

    path = Path(DEFAULT_PATH if path is None else path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ParamsError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise ParamsError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    return parse_params(text, str(path))


def save_gcs_params(path: str | Path, cfg: AutopilotConfig, gcs: GcsConfig) -> None:
    """Write ``cfg`` and ``gcs`` as a saved-parameter TOML to ``path``, atomically."""
    from autopilot.gcs.paramproto import saved_text

    _write_atomic(Path(path), saved_text(cfg, gcs))


def load_gcs_params(path: str | Path, cfg: AutopilotConfig, gcs: GcsConfig
                    ) -> tuple[AutopilotConfig, GcsConfig]:
    """``cfg`` and ``gcs`` with the values saved in ``path`` over them (a missing file: as
    they are); every value checked again by the table."""
    from autopilot.gcs.paramproto import apply_saved
    from autopilot.params import ConfigError

    path = Path(path)
    if not path.exists():
        return cfg, gcs
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read saved parameters: {exc}") from None
    return apply_saved(text, cfg, gcs, str(path))


def file_store(path: str | Path) -> Callable[[str], None]:
    """A ``store`` for :class:`autopilot.gcs.ParamServer`: each text written to ``path``
    atomically (a temporary file beside it, then renamed)."""
    path = Path(path)
    return lambda text: _write_atomic(path, text)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
