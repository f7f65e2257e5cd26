"""Collection of a long run chunk by chunk: the trajectory and summary in bounded memory.

Owns :func:`collect_streamed`: the same merge as :func:`hil.orchestration.collection.collect`
(the plant's state and accepted commands, the autopilot's commands, references, depth mode
and sigma by tick in lockstep, its latest row at each plant time in real time), read from
``plant.npz`` and ``autopilot.npz`` :data:`READ_ROWS` rows at a time
(:func:`hil.npzstream.iter_rows`) and written as it goes to ``trajectory.npz``
(:class:`hil.npzstream.NpzStream`, deflated as ``np.savez_compressed`` writes it). What the
summary needs of the whole run (:mod:`hil.summary`: the state at the segments' ends, the depth
overshoot of each segment, the largest fin and roll, whether every value is finite, the
``trajectory_sha256``) is gathered on the way into a :class:`StreamedTrajectory`; its arrays
(for the plots) are read back from ``trajectory.npz`` on first use, every m-th tick, at most
:data:`PLOT_TICKS` ticks. Memory: a few chunks of rows, whatever the mission's length.
"""

from __future__ import annotations

import hashlib
import math
import shutil
from pathlib import Path

import numpy as np

from hil import records
from hil.npzstream import COPY_BYTES, NpzStream, iter_rows, member_shape
from hil.scenario import Scenario
from protocol.mixer import unmix_angles

READ_ROWS = 1024  # about 0.2 MB of rows per member read at once
#: ticks of the arrays a StreamedTrajectory gives for plots (every m-th tick)
PLOT_TICKS = 100_000
TRAJECTORY_NPZ = "trajectory.npz"
_FIELDS = {"t": ("f8", ()), "state": ("f8", (12,)), "cmd": ("f8", (4,)), "gamma": ("f8", (4,)),
           "ref": ("f8", (3,)), "depth_mode": ("i1", ()), "sigma": ("f8", ())}
_NAMES = {"state_names": np.array(["x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q",
                                   "r"]),
          "input_names": np.array(["X_prop", "K_prop", "delta_s", "delta_r"])}


def _segments(scenario: Scenario, dt: float, z0: float) -> list[tuple[int, int, float, float]]:
    """(k0, k1, depth, step) of each segment, as :func:`hil.summary.segment_table` takes
    them (without its stop at the record's end)."""
    out, segs = [], scenario.schedule.segments
    for i, s in enumerate(segs):
        k0 = int(round(s.t0_s / dt))
        k1 = int(round(min(s.t1_s, scenario.duration_s) / dt))
        prev = segs[i - 1].depth_m if i > 0 else z0
        out.append((k0, k1, s.depth_m, s.depth_m - prev))
    return out


class StreamedTrajectory:
    """What :mod:`hil.summary` and :mod:`hil.plots` ask of a trajectory, for a run collected
    in chunks: the figures of every tick gathered on the way, the arrays (thinned) on demand.
    ``save`` copies ``trajectory.npz`` (already written)."""

    def __init__(self, dt: float, n: int, path: Path) -> None:
        self.dt, self.n, self.path = dt, n, Path(path)
        self.meta: dict = {}
        self.current = None
        self._rows: dict[int, np.ndarray] = {}
        self._excursion: dict[tuple[int, int, float, float], float] = {}
        self._max = {"cmd_fins": -math.inf, "gamma_fins": -math.inf, "roll": -math.inf}
        self._finite = True
        self._sha = ""
        self._arrays: dict[str, np.ndarray] | None = None

    # --- hil.summary's questions (hil.trajectory.Trajectory answers them from its arrays) ---
    def state_row(self, k: int) -> np.ndarray:
        return self._rows[k]

    def depth_excursion(self, k0: int, k1: int, depth_m: float, step_m: float) -> float:
        return self._excursion[(k0, k1, depth_m, step_m)]

    def abs_max(self, what: str) -> float:
        return self._max[what]

    def all_finite(self) -> bool:
        return self._finite

    def sha256(self) -> str:
        return self._sha

    def save(self, path: Path) -> None:
        if Path(path).resolve() != self.path.resolve():
            shutil.copyfile(self.path, path)

    # --- arrays, every m-th tick, for the plots --------------------------------------------
    def _load(self) -> dict[str, np.ndarray]:
        if self._arrays is None:
            m = max(1, -(-(self.n + 1) // PLOT_TICKS))
            parts: dict[str, list] = {k: [] for k in _FIELDS}
            k = 0
            for chunk in iter_rows(self.path, list(_FIELDS), READ_ROWS):
                for name, a in chunk.items():
                    if len(a):
                        parts[name].append(np.array(a[(-k) % m::m]))
                k += len(chunk["t"])
            self._arrays = {name: np.concatenate(v) if v else np.zeros((0, *_FIELDS[name][1]))
                            for name, v in parts.items()}
            self.plot_every = m
        return self._arrays

    t = property(lambda self: self._load()["t"])
    state = property(lambda self: self._load()["state"])
    cmd = property(lambda self: self._load()["cmd"])
    gamma = property(lambda self: self._load()["gamma"])
    ref = property(lambda self: self._load()["ref"])
    depth_mode = property(lambda self: self._load()["depth_mode"])
    sigma = property(lambda self: self._load()["sigma"])


class _Rows:
    """Rows of an .npz's members read ahead and consumed in order (a merge's other side)."""

    def __init__(self, path: Path | None, names: list[str]) -> None:
        self.it = iter_rows(path, names, READ_ROWS) if path is not None else iter(())
        self.names = names
        self.buf: dict[str, np.ndarray] | None = None
        self.done = False
        self.g0 = 0  # global index of buf's first row

    def pull(self) -> bool:
        try:
            chunk = next(self.it)
        except StopIteration:
            self.done = True
            return False
        self.buf = chunk if self.buf is None else {
            k: np.concatenate([self.buf[k], chunk[k]]) for k in self.names}
        return True

    def drop(self, i: int) -> None:
        if self.buf is not None and i > 0:
            self.buf = {k: v[i:] for k, v in self.buf.items()}
            self.g0 += i


def _sorted(path: Path, name: str) -> bool:
    last = -math.inf
    for chunk in iter_rows(path, [name], 4 * READ_ROWS):
        v = chunk[name]
        if len(v) and (v[0] < last or np.any(np.diff(v) < 0)):
            return False
        if len(v):
            last = v[-1]
    return True


def collect_streamed(out_dir: Path, scenario: Scenario, mode: str, from_ticks: int):
    """(trajectory, plant info, autopilot info) of the run in ``out_dir`` merged in chunks, or
    None when its plant record has at most ``from_ticks`` ticks (or none) or the autopilot's
    rows are out of order (the in-memory merge then)."""
    out_dir = Path(out_dir)
    pnpz, anpz = out_dir / records.PLANT_NPZ, out_dir / records.AUTOPILOT_NPZ
    if not pnpz.exists():
        return None
    n = member_shape(pnpz, "gamma")[0]
    if n <= from_ticks:
        return None
    key = "tick" if mode == "lockstep" else "t"
    if not anpz.exists() or member_shape(anpz, "tick")[0] == 0:
        anpz = None
    elif not _sorted(anpz, key):
        return None
    pj, aj = records.read_plant_info(out_dir), records.read_autopilot_info(out_dir)
    dt = 1.0 / scenario.autopilot.rate_hz
    tr = StreamedTrajectory(dt, n, out_dir / TRAJECTORY_NPZ)
    _merge(tr, pnpz, anpz, scenario, mode, n, dt)
    return tr, pj, aj


def _merge(tr: StreamedTrajectory, pnpz: Path, anpz: Path | None, scenario: Scenario,
           mode: str, n: int, dt: float) -> None:
    out = NpzStream(tr.path, _FIELDS, compress=True)
    ap = _Rows(anpz, ["tick", "t", "cmd", "ref", "depth_mode", "sigma"])
    segs: list | None = None
    wanted: set[int] = set()
    exc: dict[tuple, float] = {}
    a = 0  # first tick of the chunk
    for chunk in iter_rows(pnpz, ["state", "gamma", "cmd_rx"], READ_ROWS):
        st, gamma, rx = chunk["state"], chunk["gamma"], chunk["cmd_rx"]
        if segs is None:
            segs = _segments(scenario, dt, float(st[0, 2]))
            wanted = {0, *(k1 for _, k1, _, _ in segs)}
        m = len(gamma)
        ks = a + np.arange(len(st))  # the state rows' ticks (one more in the last chunk)
        for k in wanted.intersection(range(a, a + len(st))):
            tr._rows[k] = np.array(st[k - a])
        for k0, k1, depth, step in segs:  # the depth excursion of each segment, as it goes
            sel = (ks >= k0) & (ks <= k1)
            if not np.any(sel):
                continue
            z = st[sel, 2]
            v = (float(np.max(np.sign(step) * (z - depth))) if abs(step) > 1e-9
                 else float(np.max(np.abs(z - depth))))
            key = (k0, k1, depth, step)
            exc[key] = float(np.max([exc[key], v])) if key in exc else v
        dr, ds = unmix_angles(rx[:, 0], rx[:, 1], rx[:, 2], rx[:, 3])
        cmd = np.column_stack([rx[:, 4], rx[:, 5], ds, dr])
        ref, dmode, sigma = np.zeros((m, 3)), np.zeros(m, dtype=np.int8), np.zeros(m)
        if m:
            _take_autopilot(ap, mode, a, a + m, n, dt, cmd, ref, dmode, sigma)
        out.append(t=ks * dt, state=st, cmd=cmd, gamma=gamma, ref=ref, depth_mode=dmode,
                   sigma=sigma)
        _fold(tr, st, cmd, gamma)
        a += m
    for (k0, k1, depth, step), v in exc.items():
        tr._excursion[(k0, k1, depth, step)] = max(0.0, v) if abs(step) > 1e-9 else v
    out.finish({"dt": dt, **_NAMES}, keep_parts=True)
    h = hashlib.sha256()  # as Trajectory.sha256: the states, then the commands, '<f8'
    for name in ("state", "cmd"):
        with open(out.part_file(name), "rb") as fh:
            while b := fh.read(COPY_BYTES):
                h.update(b)
    out.close()
    tr._sha = h.hexdigest()


def _fold(tr: StreamedTrajectory, st, cmd, gamma) -> None:
    """The figures of every tick, one chunk more (np.max: a NaN stays a NaN)."""
    mx = tr._max
    for key, v in (("cmd_fins", cmd[:, 2:]), ("gamma_fins", gamma[:, 2:]), ("roll", st[:, 3])):
        if v.size:
            mx[key] = float(np.max([mx[key], float(np.max(np.abs(v)))]))
    tr._finite = tr._finite and bool(np.all(np.isfinite(st)) and np.all(np.isfinite(cmd)))


def _take_autopilot(ap: _Rows, mode: str, a: int, b: int, n: int, dt: float, cmd, ref, dmode,
                    sigma) -> None:
    """The autopilot's part of ticks [a, b) (``collect``'s rules), from its sorted rows."""
    if mode == "lockstep":
        while not ap.done and (ap.buf is None or not len(ap.buf["tick"])
                               or ap.buf["tick"][-1] < b):
            ap.pull()
        if ap.buf is None:
            return
        ticks = ap.buf["tick"]
        sel = (ticks >= max(a, 0)) & (ticks < min(b, n))
        idx = ticks[sel] - a
        cmd[idx] = ap.buf["cmd"][sel]
        ref[idx] = ap.buf["ref"][sel]
        dmode[idx] = ap.buf["depth_mode"][sel]
        sigma[idx] = ap.buf["sigma"][sel]
        ap.drop(int(np.searchsorted(ticks, b, side="left")))
        return
    times = np.arange(a, b) * dt
    while not ap.done and (ap.buf is None or not len(ap.buf["t"])
                           or ap.buf["t"][-1] <= times[-1]):
        ap.pull()
    if ap.buf is None or not len(ap.buf["t"]):
        return
    local = np.searchsorted(ap.buf["t"], times, side="right") - 1
    if ap.g0 == 0:
        local = np.maximum(local, 0)
    ref[:] = ap.buf["ref"][local]
    dmode[:] = ap.buf["depth_mode"][local]
    sigma[:] = ap.buf["sigma"][local]
    ap.drop(int(local.max()))
