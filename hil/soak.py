"""Soak: a long lockstep mission across processes with the resident memory of every process
sampled as it flies (issue 14 items 2 and 8).

Owns :func:`soak`: writes a scenario of ``duration_s`` (smoke_10s's controllers and references,
held to the end), runs ``hil run`` on it over ``transport`` in lockstep, and every
``every_s`` reads VmRSS from ``/proc/PID/status`` of ``hil`` and of each of its children (the
plant, the autopilot, a bus server), until the run ends. The figures
(:class:`SoakResult`): per process the RSS at the 10 % mark of the run's wall time, the peak
after it, the growth between them in percent (the target is <= 10 %), the run folder's size on
disk (by file, and per simulated hour) and the run's exit code; :func:`write_curve` draws the
samples (PNG) and writes them as CSV.

    .venv/bin/python -m hil.soak --duration-s 3600 --out runs/soak    # a 1 h simulated mission
    .venv/bin/python -m hil.soak --duration-s 3600 --record-rate 10   # .rrd at 10 rows/s
    make soak                                                          # 10 h (hours of wall time)

Only processes this run started are read; nothing is signalled except by the bounded wait
(``timeout_s``), which stops ``hil run`` (it stops its children) with SIGTERM.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the process names of the curve, from the command lines of hil's children
ROLES = {"hil.processes.plant": "plant-server", "hil.processes.autopilot": "autopilot",
         "hil.transports.canhub": "canhub", "hil.transports.netns": "netns"}


@dataclass
class SoakResult:
    duration_s: float
    transport: str
    rc: int | None
    wall_s: float
    disk_mb: float
    files_mb: dict[str, float] = field(default_factory=dict)  # the run folder's, by file
    record_rate_hz: float | None = None
    samples: list[tuple[float, dict[str, float]]] = field(default_factory=list)  # (t, MB)
    growth: dict[str, dict[str, float]] = field(default_factory=dict)  # role -> figures
    estimate_mb: float | None = None  # what hil run's estimate said (hil.runfolder)

    @property
    def disk_mb_per_hour(self) -> float:
        """The run folder per simulated hour."""
        return self.disk_mb / (self.duration_s / 3600.0) if self.duration_s > 0 else 0.0

    @property
    def max_growth_percent(self) -> float | None:
        g = [v["growth_percent"] for v in self.growth.values()]
        return max(g) if g else None


def estimate_mb(duration_s: float, transport: str, record_rate_hz: float | None) -> float:
    """The run folder's size by :func:`hil.runfolder.disk_estimate_bytes` (MB), with the
    default :func:`hil.runfolder.record_plan` gives this mission (the soak's rate: 100 Hz)."""
    from hil.runfolder import disk_estimate_bytes, record_plan

    every, compact = record_plan(duration_s, 100.0, record_rate_hz)
    return disk_estimate_bytes(transport, duration_s, 100.0, every, compact)["total"] / 1e6


def rss_mb(pid: int) -> float | None:
    """VmRSS of ``pid`` in MB (None: gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        return None
    return None


def children(pid: int) -> dict[str, int]:
    """role -> pid of ``pid``'s children (:data:`ROLES`)."""
    out = {}
    for e in os.listdir("/proc"):
        if not e.isdigit():
            continue
        try:
            stat = Path(f"/proc/{e}/stat").read_bytes()
            cmd = Path(f"/proc/{e}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if int(stat[stat.rfind(b")") + 2:].split()[1]) != pid:
            continue
        for needle, role in ROLES.items():
            if needle in cmd:
                out[role] = int(e)
    return out


def scenario_text(duration_s: float) -> str:
    """smoke_10s's scenario flown for ``duration_s`` (its references hold to the end)."""
    text = (ROOT / "hil" / "scenarios" / "smoke_10s.toml").read_text()
    return text.replace("duration_s = 10.0", f"duration_s = {float(duration_s)!r}").replace(
        'name = "smoke_10s"', f'name = "soak_{int(duration_s)}s"')


def folder_mb(path: Path) -> float:
    return sum(files_mb(path).values())


def files_mb(path: Path) -> dict[str, float]:
    """Size of each file of the run folder (MB), largest first."""
    sizes = {str(p.relative_to(path)): p.stat().st_size / 1e6
             for p in Path(path).rglob("*") if p.is_file()}
    return dict(sorted(sizes.items(), key=lambda kv: -kv[1]))


def soak(duration_s: float, out: Path, transport: str = "mavlink", every_s: float = 2.0,
         timeout_s: float | None = None, extra: list[str] | None = None,
         record_rate_hz: float | None = None) -> SoakResult:
    """Fly ``duration_s`` of simulated time and sample memory (see the module);
    ``record_rate_hz``: ``hil run --record-rate``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sc = out / "soak.toml"
    sc.write_text(scenario_text(duration_s))
    run_dir = out / "run"
    cmd = [sys.executable, "-m", "hil.cli", "run", str(sc), "--transport", transport,
           "--mode", "lockstep", "--out", str(run_dir), "--no-plots", "--no-progress",
           *(["--record-rate", repr(record_rate_hz)] if record_rate_hz else []), *(extra or [])]
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL,
                         stderr=open(out / "hil.stderr.log", "wb"))
    res = SoakResult(duration_s, transport, None, 0.0, 0.0, record_rate_hz=record_rate_hz)
    limit = timeout_s if timeout_s is not None else 120.0 + duration_s
    kids: dict[str, int] = {}
    try:
        while p.poll() is None:
            now = time.monotonic() - t0
            if now > limit:
                p.send_signal(signal.SIGTERM)
                p.wait(60)
                break
            kids.update(children(p.pid))
            mb = {"hil": rss_mb(p.pid), **{r: rss_mb(k) for r, k in kids.items()}}
            res.samples.append((now, {r: v for r, v in mb.items() if v is not None}))
            time.sleep(every_s)
    finally:
        if p.poll() is None:
            p.kill()
        p.wait()
    res.rc, res.wall_s = p.returncode, time.monotonic() - t0
    res.files_mb = files_mb(run_dir)
    res.disk_mb = sum(res.files_mb.values())
    res.estimate_mb = estimate_mb(duration_s, transport, record_rate_hz)
    res.growth = growth(res.samples)
    return res


def growth(samples: list[tuple[float, dict[str, float]]]) -> dict[str, dict[str, float]]:
    """Per process: RSS at the first sample at or after 10 % of the sampled time, the peak
    from there to the end, and the growth between them (percent)."""
    if len(samples) < 3:
        return {}
    t_end = samples[-1][0]
    out = {}
    roles = {r for _, mb in samples for r in mb}
    for r in sorted(roles):
        series = [(t, mb[r]) for t, mb in samples if r in mb]
        after = [(t, v) for t, v in series if t >= 0.1 * t_end]
        if len(after) < 2:
            continue
        at10, peak = after[0][1], max(v for _, v in after)
        out[r] = {"rss_10pct_mb": at10, "rss_peak_mb": peak, "rss_end_mb": after[-1][1],
                  "growth_percent": 100.0 * (peak - at10) / at10 if at10 > 0 else 0.0}
    return out


def write_curve(res: SoakResult, out: Path) -> list[Path]:
    """``memory.csv`` (t, one column per process) and ``memory.png`` in ``out``."""
    out = Path(out)
    roles = sorted({r for _, mb in res.samples for r in mb})
    with open(out / "memory.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_wall_s", *(f"{r}_rss_mb" for r in roles)])
        for t, mb in res.samples:
            w.writerow([f"{t:.2f}", *(f"{mb[r]:.1f}" if r in mb else "" for r in roles)])
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 5), dpi=110)
    for r in roles:
        pts = [(t, mb[r]) for t, mb in res.samples if r in mb]
        ax.plot([t for t, _ in pts], [v for _, v in pts], label=r)
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("resident memory VmRSS (MB)")
    ax.set_title(f"soak: {res.duration_s / 3600:.3g} h simulated over {res.transport} in lockstep "
                 f"(rc {res.rc}, {res.wall_s:.0f} s wall, run folder {res.disk_mb:.0f} MB)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(out / "memory.png")
    plt.close(fig)
    return [out / "memory.csv", out / "memory.png"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.soak", description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration-s", type=float, default=3600.0, help="simulated time, s")
    ap.add_argument("--transport", default="mavlink")
    ap.add_argument("--every-s", type=float, default=2.0, help="sampling period, s")
    ap.add_argument("--timeout-s", type=float, help="wall-time bound (default 120 + duration)")
    ap.add_argument("--out", default="runs/soak")
    ap.add_argument("--record-rate", type=float, metavar="HZ",
                    help="hil run --record-rate: the .rrd timelines at HZ rows per sim second")
    args = ap.parse_args(argv)
    if not (args.duration_s > 0 and args.every_s > 0):
        print("hil.soak: --duration-s and --every-s must be > 0", file=sys.stderr)
        return 2
    res = soak(args.duration_s, Path(args.out), args.transport, args.every_s, args.timeout_s,
               record_rate_hz=args.record_rate)
    files = write_curve(res, Path(args.out))
    summary = {"duration_s": res.duration_s, "transport": res.transport, "rc": res.rc,
               "record_rate_hz": res.record_rate_hz, "wall_s": res.wall_s,
               "disk_mb": res.disk_mb, "disk_mb_per_sim_hour": res.disk_mb_per_hour,
               "disk_estimate_mb": res.estimate_mb,
               "files_mb": {k: round(v, 2) for k, v in res.files_mb.items()},
               "growth": res.growth}
    (Path(args.out) / "soak.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary, indent=2))
    print("curve: " + ", ".join(map(str, files)))
    with contextlib.suppress(TypeError):
        return 0 if res.rc == 0 and res.max_growth_percent <= 10.0 else 1
    return 1


if __name__ == "__main__":
    sys.exit(main())
