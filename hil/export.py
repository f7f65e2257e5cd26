"""`hil export DIR --format {mat,csv,mcap}`: a run folder's records for MATLAB, spreadsheets
and Foxglove.

What is exported is the run's ``trajectory.npz`` (hil/trajectory.py), as channels of named
columns in SI units and radians, each column's name carrying its unit (``z_m``, ``phi_rad``,
``X_prop_N``):

- ``plant/state``: the true state at t_k (n+1 rows),
- ``autopilot/cmd``: the autopilot's output for tick k (n rows),
- ``plant/actuators``: what the actuators delivered over [t_k, t_k+1],
- ``autopilot/ref``: the references, ``autopilot/depth``: the switched law's mode and sigma.

Formats: ``run.mat`` (scipy.io.savemat, MATLAB 5; one struct per channel, fields ``t_s`` and
the columns; ``load('run.mat')`` gives ``plant_state.z_m``), ``csv/<channel>.csv`` (a header
line of column names), ``run.mcap`` (the ``mcap`` package: one JSON-encoded channel per group
with a JSON schema whose properties carry the units; message log times are the run's epoch
(from its bus capture, see hil/capture_time.py, else the folder's time) plus the sim time).
"""

from __future__ import annotations

import csv
import json
import struct
from pathlib import Path

import numpy as np

from hil.trajectory import Trajectory

FORMATS = ("mat", "csv", "mcap")

STATE = (("x_m", "north position"), ("y_m", "east position"), ("z_m", "depth (down)"),
         ("phi_rad", "roll"), ("theta_rad", "pitch"), ("psi_rad", "yaw"),
         ("u_m_s", "surge speed"), ("v_m_s", "sway speed"), ("w_m_s", "heave speed"),
         ("p_rad_s", "roll rate"), ("q_rad_s", "pitch rate"), ("r_rad_s", "yaw rate"))
INPUTS = (("X_prop_N", "propeller thrust"), ("K_prop_Nm", "propeller torque"),
          ("delta_s_rad", "stern plane angle"), ("delta_r_rad", "rudder angle"))
REF = (("u_ref_m_s", "speed reference (ramped)"), ("depth_ref_m", "depth reference"),
       ("psi_ref_rad", "heading reference"))
DEPTH = (("depth_mode", "switched depth law: mode index"),
         ("sigma", "switched depth law: sliding variable"))


def channels(tr: Trajectory) -> dict[str, tuple[np.ndarray, tuple, np.ndarray]]:
    """``{name: (t_s, ((column, description), ...), values (rows, columns))}``."""
    tc = tr.t[: tr.n]
    return {
        "plant/state": (tr.t, STATE, tr.state),
        "autopilot/cmd": (tc, INPUTS, tr.cmd),
        "plant/actuators": (tc, INPUTS, tr.gamma),
        "autopilot/ref": (tc, REF, tr.ref),
        "autopilot/depth": (tc, DEPTH, np.column_stack([tr.depth_mode.astype(np.float64),
                                                        tr.sigma])),
    }


def run_epoch_of(run_dir: Path) -> int:
    """The run's epoch (whole seconds): the first timestamp of its bus capture, else the time
    the summary was written minus the run's wall time, else 0."""
    import gzip

    bus, tlog = run_dir / "bus.log", run_dir / "link.tlog"
    gz = lambda p: p.with_name(p.name + ".gz")  # noqa: E731  (a long run's compact capture)
    try:
        if bus.exists() or gz(bus).exists():
            with (open(bus) if bus.exists() else gzip.open(gz(bus), "rt")) as fh:
                line = fh.readline()
            if line.startswith("("):
                return int(float(line[1:line.index(")")]))
        if tlog.exists() or gz(tlog).exists():
            with (open(tlog, "rb") if tlog.exists() else gzip.open(gz(tlog), "rb")) as fh:
                head = fh.read(8)
            if len(head) == 8:
                return struct.unpack(">Q", head)[0] // 1_000_000
        summ = run_dir / "summary.json"
        if summ.exists():
            wall = float(json.loads(summ.read_text()).get("wall_time_s") or 0.0)
            return int(summ.stat().st_mtime - wall)
    except (OSError, ValueError):
        pass
    return 0


def _key(name: str) -> str:
    return name.replace("/", "_")


def export_mat(tr: Trajectory, path: Path) -> Path:
    from scipy.io import savemat

    out: dict = {"dt_s": tr.dt}
    for name, (t, cols, vals) in channels(tr).items():
        s = {"t_s": np.asarray(t, dtype=np.float64)}
        for i, (c, _) in enumerate(cols):
            s[c] = np.asarray(vals[:, i], dtype=np.float64)
        s["units"] = np.array([c for c, _ in cols], dtype=object)
        out[_key(name)] = s
    savemat(path, out, do_compression=True, oned_as="column")
    return path


def export_csv(tr: Trajectory, out_dir: Path) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    for name, (t, cols, vals) in channels(tr).items():
        p = out_dir / f"{_key(name)}.csv"
        with open(p, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t_s", *(c for c, _ in cols)])
            w.writerows(np.column_stack([t, vals]).tolist())
        files.append(p)
    return files


def _schema(name: str, cols) -> dict:
    props = {"t_s": {"type": "number", "description": "sim time (s)"}}
    for c, desc in cols:
        props[c] = {"type": "number", "description": desc}
    return {"title": name, "type": "object", "properties": props,
            "required": list(props)}


def export_mcap(tr: Trajectory, path: Path, epoch_s: int = 0) -> Path:
    from mcap.writer import Writer

    chans = channels(tr)
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start(profile="", library="tork-auv hil export")
        ids = {}
        for name, (_, cols, _) in chans.items():
            sid = w.register_schema(name=name, encoding="jsonschema",
                                    data=json.dumps(_schema(name, cols)).encode())
            ids[name] = w.register_channel(topic=f"/{name}", message_encoding="json",
                                           schema_id=sid)
        base = int(epoch_s) * 1_000_000_000
        # messages in time order across channels (readers expect it)
        rows = []
        for name, (t, cols, vals) in chans.items():
            names = ["t_s", *(c for c, _ in cols)]
            for k in range(len(t)):
                rows.append((float(t[k]), name, k, names, vals[k]))
        rows.sort(key=lambda r: (r[0], r[1]))
        for seq, (t_s, name, _k, names, v) in enumerate(rows):
            ns = base + int(round(t_s * 1e9))
            msg = dict(zip(names, [t_s, *map(float, v)], strict=True))
            w.add_message(channel_id=ids[name], log_time=ns, publish_time=ns,
                          data=json.dumps(msg).encode(), sequence=seq & 0xFFFFFFFF)
        w.finish()
    return path


def export_run(run_dir: Path, fmt: str, out: Path | None = None) -> list[Path]:
    """Export ``run_dir``'s trajectory in format ``fmt`` into ``out`` (default: the run
    folder); the files written."""
    if fmt not in FORMATS:
        raise ValueError(f"--format {fmt!r}: want one of {', '.join(FORMATS)}")
    src = run_dir / "trajectory.npz"
    if not src.exists():
        raise FileNotFoundError(f"{run_dir}: no trajectory.npz (not a run folder?)")
    tr = Trajectory.load(src)
    out = run_dir if out is None else out
    out.mkdir(parents=True, exist_ok=True)
    if fmt == "mat":
        return [export_mat(tr, out / "run.mat")]
    if fmt == "csv":
        return export_csv(tr, out / "csv")
    return [export_mcap(tr, out / "run.mcap", run_epoch_of(run_dir))]
