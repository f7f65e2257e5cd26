"""The records a process run leaves in its run folder: one typed schema for writer and reader.

Owns what the plant, the autopilot and the CAN hub write, field by field (the arrays streamed
in chunks of :data:`CHUNK_ROWS` rows while the run goes and packed at its end,
:mod:`hil.recordstream`; the summaries at the end):

* ``plant.npz`` (:class:`PlantArrays`) and ``plant.json`` (:class:`PlantInfo`),
* ``autopilot.npz`` (:class:`AutopilotArrays`) and ``autopilot.json`` (:class:`AutopilotInfo`),
* the hub's files (:data:`HUB_FILES`: the bus capture and the port file; it writes no summary).

The writers (the process shells) build the dataclasses and call :func:`write_arrays` and
:func:`write_info` (or :func:`write`, both); the collector
(:mod:`hil.orchestration.collection`) calls :func:`read_plant` / :func:`read_autopilot`. A
writer cannot leave a field out or add one the reader does not know (a dataclass), and
:func:`write` rejects arrays whose lengths disagree. A reader takes what is there: a process
that died writes nothing (``arrays`` None, ``info`` all defaults, ``present`` False), and a key
this schema does not know (a record from another revision) is kept in ``extra``.

The counters the nodes and transports report (``node``, ``transport``) are their own
``stats()`` dicts; :func:`count`, :func:`frames_sent` and :func:`frames_received` read them
with the names every transport uses. Pure data and files: no sockets, no clocks, nothing of
the orchestrator (a process shell imports this module).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

PLANT_NPZ, PLANT_JSON = "plant.npz", "plant.json"
AUTOPILOT_NPZ, AUTOPILOT_JSON = "autopilot.npz", "autopilot.json"
#: the hub's outputs: its bus capture (candump -L) and the file that says its port
HUB_FILES = {"capture": "bus.log", "port_file": "canhub.port"}
#: every record file of a run (removed before a run starts, so a stale one is never read)
RECORD_FILES = (PLANT_NPZ, PLANT_JSON, AUTOPILOT_NPZ, AUTOPILOT_JSON)
#: rows a process holds before they go to its npz and rrd (:mod:`hil.recordstream`): 200 s
#: at 100 Hz (Table 7.2, 180 s, in one), about 4 MB per process
CHUNK_ROWS = 20_000


@dataclass
class PlantArrays:
    """``plant.npz``: n ticks of the plant's side (SI units, radians)."""

    state: np.ndarray  # (n + 1, 12) true state [x y z phi theta psi u v w p q r] per tick
    gamma: np.ndarray  # (n, 4) actuator outputs the plant applied (fins, after the servo)
    cmd_rx: np.ndarray  # (n, 6) accepted command: four fins (rad), thrust (N), roll moment
    lockstep_wait_s: np.ndarray  # (n,) wait for each tick's answer (nan in real time)
    dt: float  # tick period, s


@dataclass
class AutopilotArrays:
    """``autopilot.npz``: one row per step the autopilot ran (a restart may repeat ticks)."""

    tick: np.ndarray  # (m,) tick number of the sensor frame the step answered
    t: np.ndarray  # (m,) plant time of that tick, s
    state: np.ndarray  # (m, 12) the state the autopilot saw
    cmd: np.ndarray  # (m, 4) thrust (N), roll moment, delta_s, delta_r (rad)
    ref: np.ndarray  # (m, 3) references: surge (m/s), depth (m), heading (rad)
    depth_mode: np.ndarray  # (m,) the switched depth law's mode
    sigma: np.ndarray  # (m,) the sliding surface value
    jitter_s: np.ndarray  # (m,) start of the step against its deadline (real time)
    compute_s: np.ndarray  # (m,) time the step computed (nan: not timed)
    dt: float  # control period, s


@dataclass
class PlantInfo:
    """``plant.json``: the plant's counters and summary at the end of a run."""

    ticks: int = 0
    ticks_planned: int = 0
    exit_code: int | None = None
    error: str | None = None
    mode: str | None = None  # lockstep | realtime
    link: str | None = None  # can | mavlink
    sched: str | None = None  # the loop's scheduling class (fifo | other)
    transport: dict[str, Any] = field(default_factory=dict)  # the transport's stats()
    node: dict[str, Any] = field(default_factory=dict)  # the plant node's stats()
    faults: dict[str, int] = field(default_factory=dict)  # injected faults, by kind
    events: list[dict[str, Any]] = field(default_factory=list)  # at most 1000
    lockstep_wait_ms_p50: float | None = None
    loop_wall_s: float = 0.0
    epoch_loop_start: float | None = None
    epoch_finish_start: float | None = None
    first_answer_wait_s: float | None = None  # the autopilot's start-up, inside loop_wall_s
    actuator_state: dict[str, int] | None = None  # {"fin": ..., "thr": ...} at the end
    epoch_done: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)  # keys this schema does not know
    present: bool = True  # False: no plant.json (the process did not get to write it)


@dataclass
class AutopilotInfo:
    """``autopilot.json``: the autopilot's counters and summary at the end of a run."""

    ticks: int = 0
    exit_code: int | None = None
    error: str | None = None
    mode: str | None = None
    controllers: str | None = None  # py | c-double | ...
    link: str | None = None
    repeated_ticks_answered: int = 0
    restarts: int = 0
    ticks_declined_for_lost_frames: int = 0
    overruns: int | None = None
    jitter_us: dict[str, float] | None = None  # p50, p99, max (real time)
    compute_us: dict[str, float] | None = None  # p50, p99, max
    realtime_setup: dict[str, Any] | None = None
    mode_final: str | None = None  # protocol Mode name
    failsafe_cause: str | None = None  # protocol FailsafeCause name
    nan_count: int = 0
    transport: dict[str, Any] = field(default_factory=dict)
    node: dict[str, Any] = field(default_factory=dict)
    faults: dict[str, int] = field(default_factory=dict)
    events: list[dict[str, Any]] = field(default_factory=list)
    gcs: dict[str, Any] | None = None  # the ground-station link's stats() (--gcs-port)
    extra: dict[str, Any] = field(default_factory=dict)
    present: bool = True


@dataclass
class PlantRecord:
    arrays: PlantArrays | None
    info: PlantInfo


@dataclass
class AutopilotRecord:
    arrays: AutopilotArrays | None
    info: AutopilotInfo


_NOT_WRITTEN = ("extra", "present")  # bookkeeping of the reader, not keys of the file
_I = TypeVar("_I", PlantInfo, AutopilotInfo)
_A = TypeVar("_A", PlantArrays, AutopilotArrays)


def info_dict(info: PlantInfo | AutopilotInfo) -> dict[str, Any]:
    """The JSON object of ``info``: every schema field (in schema order), then ``extra``."""
    d = {f.name: getattr(info, f.name) for f in dataclasses.fields(info)
         if f.name not in _NOT_WRITTEN}
    d.update(info.extra)
    return d


def _check_arrays(arrays: PlantArrays | AutopilotArrays) -> None:
    if isinstance(arrays, PlantArrays):
        n = len(arrays.gamma)
        want = {"state": n + 1, "cmd_rx": n, "lockstep_wait_s": n}
    else:
        n = len(arrays.tick)
        want = {k: n for k in ("t", "state", "cmd", "ref", "depth_mode", "sigma", "jitter_s",
                               "compute_s")}
    bad = {k: len(getattr(arrays, k)) for k, v in want.items() if len(getattr(arrays, k)) != v}
    if bad:
        raise ValueError(f"{type(arrays).__name__}: rows {bad}, expected {want} "
                         f"(from {n} ticks)")


def write_arrays(out_dir: Path, arrays: PlantArrays | AutopilotArrays) -> None:
    """Write one process's arrays (``plant.npz`` or ``autopilot.npz``) into ``out_dir``."""
    _check_arrays(arrays)
    npz = PLANT_NPZ if isinstance(arrays, PlantArrays) else AUTOPILOT_NPZ
    np.savez(Path(out_dir) / npz, **{f.name: getattr(arrays, f.name)
                                     for f in dataclasses.fields(arrays)})


def write_info(out_dir: Path, info: PlantInfo | AutopilotInfo) -> None:
    """Write one process's summary (``plant.json`` or ``autopilot.json``) into ``out_dir``."""
    js = PLANT_JSON if isinstance(info, PlantInfo) else AUTOPILOT_JSON
    (Path(out_dir) / js).write_text(json.dumps(info_dict(info), indent=2) + "\n")


def write(out_dir: Path, arrays: PlantArrays | AutopilotArrays,
          info: PlantInfo | AutopilotInfo) -> None:
    """Write one process's record (its .npz, then its .json) into ``out_dir``."""
    if isinstance(info, PlantInfo) != isinstance(arrays, PlantArrays):
        raise TypeError(f"{type(arrays).__name__} written with {type(info).__name__}")
    write_arrays(out_dir, arrays)
    write_info(out_dir, info)


def _read_info(path: Path, cls: type[_I]) -> _I:
    if not path.exists():
        return cls(present=False)
    try:
        raw = json.loads(path.read_text())
    except (OSError, ValueError) as exc:  # a half-written file: say so, do not crash
        return cls(error=f"{path.name} unreadable: {exc}", present=False)
    if not isinstance(raw, dict):
        return cls(error=f"{path.name} is not a JSON object", present=False)
    names = {f.name for f in dataclasses.fields(cls)} - set(_NOT_WRITTEN)
    known = {k: v for k, v in raw.items() if k in names}
    defaults = cls()
    for k, v in list(known.items()):  # null where the schema has a container: the default
        if v is None and getattr(defaults, k) is not None:
            known[k] = getattr(defaults, k)
    return cls(**known, extra={k: v for k, v in raw.items() if k not in names})


def _read_arrays(path: Path, cls: type[_A]) -> _A | None:
    if not path.exists():
        return None
    with np.load(path) as z:
        names = [f.name for f in dataclasses.fields(cls)]
        missing = [k for k in names if k not in z.files]
        if missing:
            raise ValueError(f"{path}: no {missing} (a record of another schema)")
        return cls(**{k: (float(z[k]) if k == "dt" else z[k]) for k in names})


def read_plant(out_dir: Path) -> PlantRecord:
    """The plant's record in ``out_dir`` (arrays None when it wrote none)."""
    out_dir = Path(out_dir)
    return PlantRecord(_read_arrays(out_dir / PLANT_NPZ, PlantArrays),
                       _read_info(out_dir / PLANT_JSON, PlantInfo))


def read_plant_info(out_dir: Path) -> PlantInfo:
    """``plant.json`` alone (the arrays read in chunks elsewhere: :mod:`hil.npzstream`)."""
    return _read_info(Path(out_dir) / PLANT_JSON, PlantInfo)


def read_autopilot_info(out_dir: Path) -> AutopilotInfo:
    """``autopilot.json`` alone."""
    return _read_info(Path(out_dir) / AUTOPILOT_JSON, AutopilotInfo)


def read_autopilot(out_dir: Path) -> AutopilotRecord:
    """The autopilot's record in ``out_dir`` (arrays None when it wrote none)."""
    out_dir = Path(out_dir)
    return AutopilotRecord(_read_arrays(out_dir / AUTOPILOT_NPZ, AutopilotArrays),
                           _read_info(out_dir / AUTOPILOT_JSON, AutopilotInfo))


def count(stats: dict[str, Any] | None, key: str) -> int:
    """An integer counter of a stats() dict (0 when absent or null)."""
    return int((stats or {}).get(key) or 0)


def frames_sent(transport: dict[str, Any] | None) -> int:
    """Frames (CAN) or datagrams (MAVLink) a transport's stats() says it sent."""
    t = transport or {}
    return int(t.get("frames_sent", t.get("datagrams_sent", 0)) or 0)


def frames_received(transport: dict[str, Any] | None) -> int:
    """Frames (CAN) or datagrams (MAVLink) a transport's stats() says it received."""
    t = transport or {}
    return int(t.get("frames_received", t.get("datagrams_received", 0)) or 0)
