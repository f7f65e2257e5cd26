"""`hil run SCENARIO --transport ... --mode ... --out DIR`: fly a scenario and write the run folder.

The run folder holds ``summary.json`` and ``summary.md`` (segment table, acceptance),
``trajectory.npz``, the plots of Figs 7.2-7.6 plus fins and thrust (PNG) and, for runs across
processes, the rerun recordings and bus captures. The exit code is 0 when the acceptance passes,
1 when it fails, 2 on a usage or configuration error, 3 when a child process crashed, 8 when
the run timed out (no progress for ``--stall-timeout-s``).
"""

from __future__ import annotations

import contextlib
import json
import signal
import sys
import threading
from pathlib import Path
from typing import Any

import hil.cbinding  # noqa: F401  (registers --controllers c-double, c-float, c-fixed)
from autopilot.factory import IMPLEMENTATIONS
from hil.inproc import Progress, run_inproc
from hil.scenario import Scenario, load_scenario
from hil.summary import build_summary, format_console, summary_markdown
from hil.trajectory import Trajectory

TRANSPORTS = ("inproc", "can-server", "socketcan", "udp-multicast", "mavlink", "auto")


def best_transport() -> str:
    """The vehicle's own bus where the kernel has it (socketcan on vcan0), else the CAN bus
    server on 127.0.0.1."""
    from hil.orchestrate import vcan_reason

    return "socketcan" if vcan_reason() is None else "can-server"


MODES = ("lockstep", "realtime")
CONTROLLERS = IMPLEMENTATIONS


def write_outputs(out: Path, tr: Trajectory, scenario: Scenario, summary: dict[str, Any],
                  plots: bool = True) -> None:
    out.mkdir(parents=True, exist_ok=True)
    tr.save(out / "trajectory.npz")
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    (out / "summary.md").write_text(summary_markdown(summary), encoding="utf-8")
    if plots:  # matplotlib only then (~50 MB resident: a --no-plots run does without)
        from hil.plots import write_plots

        write_plots(tr, out, scenario.name, scenario=scenario)


def make_link(quantize: str | None, scenario: Scenario):
    if quantize in (None, "none"):
        return None
    from hil.links import make_quantizing_link

    return make_quantizing_link(quantize, scenario)


def run_command(scenario_path: str, transport: str = "inproc", mode: str = "lockstep",
                out: str | None = None, controllers: str = "py", quantize: str | None = None,
                choices: dict[str, str | None] | None = None, plots: bool = True,
                faults: list[str] | None = None, progress: bool | None = None,
                can_server: str = "hub", gcs: list[str] | None = None,
                gcs_key: str | None = None, restart_on_crash: int = 0,
                hil_signing_key: str | None = None, overwrite: bool = False,
                stall_timeout_s: float = 60.0, view: str | None = None,
                record_rate_hz: float | None = None, rerun: bool = True) -> int:
    """``out``: the run folder as given; None: a new ``runs/SCENARIO-TRANSPORT-CONTROLLERS-
    STAMP`` (refused when it exists unless ``overwrite``) and ``runs/latest`` linked to it.
    ``view``: stream live to a viewer (``"web"``: rerun's web viewer started here and served
    on after the run until Ctrl-C; else a rerun gRPC proxy URL). ``record_rate_hz``: the
    processes' rerun timelines keep that many rows per simulated second (``--record-rate``).
    ``rerun=False`` (``--no-rerun``): the processes write no ``.rrd``."""
    import time

    from hil.runfolder import RunFolderExists, default_folder, point_latest, refuse_existing

    scenario = load_scenario(scenario_path).with_controllers(**(choices or {}))
    if transport == "auto":
        transport = best_transport()
        print(f"transport: {transport}", file=sys.stderr)
    if view and transport == "inproc":
        print("hil run: --view streams from the plant and autopilot processes: use "
              "--transport can-server, mavlink, ...", file=sys.stderr)
        return 2
    if view and not rerun:
        print("hil run: --view streams the processes' rerun timelines: not with --no-rerun",
              file=sys.stderr)
        return 2
    if view and view != "web" and not view.startswith(("rerun://", "rerun+http://",
                                                       "rerun+https://")):
        print(f"hil run: --view {view}: want rerun+http://HOST:PORT/proxy (or --view alone)",
              file=sys.stderr)
        return 2
    if record_rate_hz is not None:
        from hil.recordstream import decimation

        try:
            if transport == "inproc":
                raise ValueError("--record-rate thins the processes' .rrd timelines: use "
                                 "--transport can-server, mavlink, ...")
            decimation(scenario.autopilot.rate_hz, record_rate_hz)
        except ValueError as exc:
            print(f"hil run: {exc}", file=sys.stderr)
            return 2
    if not stall_timeout_s > 0:
        print(f"hil run: --stall-timeout-s {stall_timeout_s}: give S > 0", file=sys.stderr)
        return 2
    out_dir = Path(out) if out else default_folder(Path("runs"), scenario.name, transport,
                                                   controllers, time.time())
    if not out:
        try:
            refuse_existing(out_dir, overwrite)
        except RunFolderExists as exc:
            print(f"hil run: {exc}", file=sys.stderr)
            return 2
    if gcs:
        from hil.gcs import parse_url

        try:
            for u in gcs:
                parse_url(u)
        except ValueError as exc:
            print(f"hil run: {exc}", file=sys.stderr)
            return 2
    if gcs_key and not gcs:
        print("hil run: --gcs-key signs a --gcs link: give --gcs too", file=sys.stderr)
        return 2
    if hil_signing_key:
        from hil.processes.common import hil_signing

        try:
            if transport != "mavlink":
                raise ValueError("--hil-signing-key signs the MAVLink HIL link: use "
                                 "--transport mavlink")
            hil_signing(hil_signing_key)
        except ValueError as exc:
            print(f"hil run: {exc}", file=sys.stderr)
            return 2
    from hil.runfolder import RunFolderBusy, claim

    try:  # the folder is this run's alone, and an earlier run's results are gone first
        with claim(out_dir):
            if not out:
                try:
                    point_latest(out_dir)
                except OSError as exc:
                    print(f"hil run: runs/latest not updated: {exc}", file=sys.stderr)
            with _live_viewer(view) as view_url:
                return _fly(scenario, scenario_path, transport, mode, out_dir, controllers,
                            quantize, plots, faults, progress, can_server, gcs, gcs_key,
                            restart_on_crash, hil_signing_key, stall_timeout_s, view_url,
                            record_rate_hz, rerun)
    except RunFolderBusy as exc:
        print(f"hil run: {exc}", file=sys.stderr)
        return 2


@contextlib.contextmanager
def _live_viewer(view: str | None):
    """``hil run --view``: the gRPC URL to stream to (None: no live view). ``"web"``: rerun's
    web viewer started on 127.0.0.1 (hil.view.start_web), its URL printed; after the run it
    serves on until Ctrl-C, then stops."""
    if view != "web":
        yield view
        return
    from hil.view import grpc_url_of, start_web, stop_web

    proc, url = start_web(None, timeout_s=240.0)
    print(f"live viewer: {url}", file=sys.stderr, flush=True)
    try:
        yield grpc_url_of(url)
        print(f"live viewer: {url} serves the run on (Ctrl-C to stop)", file=sys.stderr,
              flush=True)
        def stop(signum, frame):
            raise KeyboardInterrupt(f"signal {signum}")

        old = signal.signal(signal.SIGTERM, stop)  # SIGTERM too stops the viewer with us
        try:
            with contextlib.suppress(KeyboardInterrupt):
                assert proc.stdout is not None
                for _ in proc.stdout:  # keep reading so rerun never blocks on its log
                    pass
        finally:
            signal.signal(signal.SIGTERM, old)
    finally:
        stop_web(proc)


def _fly(scenario: Scenario, scenario_path: str, transport: str, mode: str, out_dir: Path,
         controllers: str, quantize: str | None, plots: bool, faults: list[str] | None,
         progress: bool | None, can_server: str, gcs: list[str] | None,
         gcs_key: str | None, restart_on_crash: int = 0,
         hil_signing_key: str | None = None, stall_timeout_s: float = 60.0,
         view_url: str | None = None, record_rate_hz: float | None = None,
         rerun: bool = True) -> int:
    """The run itself, in a folder :func:`run_command` holds (:mod:`hil.runfolder`)."""
    if restart_on_crash < 0:
        print(f"hil run: --restart-on-crash {restart_on_crash}: give N >= 0", file=sys.stderr)
        return 2
    if transport == "inproc" and restart_on_crash:
        print("hil run: --restart-on-crash restarts an autopilot process: use --transport "
              "can-server, mavlink, ...", file=sys.stderr)
        return 2
    if transport == "inproc":
        if faults:
            print("hil run: faults act on the bus between processes: use --transport "
                  "can-server, mavlink, ...", file=sys.stderr)
            return 2
        if mode != "lockstep":
            print("note: the in-process runner is lockstep by construction", file=sys.stderr)
        prog = Progress(scenario.duration_s, f"{scenario.name} inproc", progress)
        ap = None
        if gcs:  # a ground station on the in-process loop (hil/gcs/runs.py)
            from hil.gcs import inproc_autopilot

            ap = inproc_autopilot(gcs, scenario, scenario_path, controllers, out_dir,
                                  paced=mode == "realtime", key_file=gcs_key)

        def interrupt(signum, frame):
            raise KeyboardInterrupt(f"signal {signum}")

        # SIGINT raises KeyboardInterrupt here whatever the disposition this process started
        # with, as in the process runs (hil.orchestrate): a hil run started with SIGINT
        # ignored (a non-interactive shell's '&', nohup) would else fly on to the end through
        # a Ctrl-C to its group. Only the main thread may set handlers (run_command called
        # from another thread keeps what it has).
        main = threading.current_thread() is threading.main_thread()
        old = signal.signal(signal.SIGINT, interrupt) if main else None
        try:
            tr = run_inproc(scenario, make_link(quantize, scenario), controllers, prog,
                            autopilot=ap)
        finally:
            if main:
                signal.signal(signal.SIGINT, signal.SIG_DFL if old is None else old)
            if ap is not None:
                ap.endpoint.close()
        prog.done()
        summary = build_summary(tr, scenario, "inproc", {"mode": "lockstep",
                                                          "quantize": quantize or "none"})
        crashed = bool(tr.meta.get("crashed"))  # the PIL target lost (hil/inproc.py)
        if crashed:
            print(f"hil run: {tr.meta['error']}", file=sys.stderr)
    else:
        from hil.orchestrate import TransportUnavailable, run_processes

        if quantize not in (None, "none"):
            print("hil run: --quantize is for --transport inproc", file=sys.stderr)
            return 2
        try:
            extra = None
            if gcs:  # to the autopilot process (hil/gcs/runs.py)
                from hil.gcs import process_args

                extra = process_args(gcs, scenario, scenario_path, out_dir, gcs_key)
            shared = ["--hil-signing-key", str(Path(hil_signing_key).resolve())] if (
                hil_signing_key) else []
            if not rerun:  # --no-rerun: no .rrd, and no rerun loaded in either process
                shared.append("--no-rerun")
            tr, summary, crashed = run_processes(scenario, transport, mode, out_dir,
                                                 controllers, faults or [], progress,
                                                 extra_plant=shared or None,
                                                 extra_autopilot=[*(extra or []), *shared] or None,
                                                 can_server=can_server,
                                                 restart_on_crash=restart_on_crash,
                                                 stall_timeout_s=stall_timeout_s,
                                                 view_url=view_url,
                                                 record_rate_hz=record_rate_hz)
        except TransportUnavailable as exc:
            from hil.vcan_guest import run_hint

            print(f"hil run: {exc}{run_hint(transport)}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("hil run: interrupted; every child stopped", file=sys.stderr)
            return 130
    write_outputs(out_dir, tr, scenario, summary, plots)
    print(format_console(summary))
    print(f"run folder: {out_dir}")
    if summary.get("timed_out"):
        from hil.processes.exitcodes import EXIT_TIMED_OUT

        print(f"hil run: {summary['timed_out']}", file=sys.stderr)
        return EXIT_TIMED_OUT
    if crashed:
        return 3
    return 0 if summary["acceptance"]["passed"] else 1
