"""`hil`: the command line of the project (reproduce, run, compare, view, export, bench,
vcan-shell).

Exit codes of ``hil run``: 0 the mission passed its acceptance; 1 it failed it; 2 bad input
(a scenario, parameter or option that cannot be flown: one line on stderr naming the file and
the key, no traceback); 3 a process crashed or the run was cut short; 8 it timed out (no
progress for ``--stall-timeout-s``); 130 interrupted."""

from __future__ import annotations

import argparse
import sys

from hil.logsetup import add_common, setup_logging, version  # noqa: F401  (re-exported)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from hil.reports.reproduce import main_reproduce

    return main_reproduce(args.json, doc=args.write_doc)


def check_out_dir(out: str | None) -> str | None:
    """Why ``--out`` cannot be a run folder (it, or a folder above it, is a file), or None."""
    if not out:
        return None
    from pathlib import Path

    p = Path(out)
    for q in (p, *p.parents):
        if q.exists():
            return None if q.is_dir() else f"--out {out}: {q} is a file, not a folder"
    return None


def _cmd_run(args: argparse.Namespace) -> int:
    from hil.run import run_command

    why = check_out_dir(args.out)
    if why:
        print(f"hil run: {why}", file=sys.stderr)
        return 2
    return run_command(args.scenario, args.transport, args.mode, args.out, args.controllers,
                       args.quantize, {"surge": args.surge, "depth": args.depth,
                                       "heading": args.heading}, not args.no_plots,
                       args.fault, None if not args.no_progress else False, args.can_server,
                       gcs=args.gcs, gcs_key=args.gcs_key,
                       restart_on_crash=args.restart_on_crash,
                       hil_signing_key=args.hil_signing_key,
                       overwrite=args.overwrite, stall_timeout_s=args.stall_timeout_s,
                       view=args.view, record_rate_hz=args.record_rate,
                       rerun=not args.no_rerun)


def _cmd_compare(args: argparse.Namespace) -> int:
    from hil.reports.compare import main_compare

    return main_compare(args.out, args.which)


def _cmd_view(args: argparse.Namespace) -> int:
    from pathlib import Path

    from hil.view import serve_web, view_command, web_command

    if args.web and not args.dry_run:
        return serve_web(Path(args.dir), args.web_port, args.grpc_port)
    cmd = (web_command(Path(args.dir), args.web_port, args.grpc_port) if args.web
           else view_command(Path(args.dir)))
    if args.dry_run:
        print(" ".join(cmd))
        return 0
    from hil.view import open_native

    return open_native(cmd)


def _cmd_export(args: argparse.Namespace) -> int:
    from pathlib import Path

    from hil.export import export_run

    for p in export_run(Path(args.dir), args.format, Path(args.out) if args.out else None):
        print(p)
    return 0


def _cmd_design_model(args: argparse.Namespace) -> int:
    from hil.design_model import DESIGN_PATH, write_design_model

    changed = write_design_model()
    print(f"{'wrote' if changed else 'up to date:'} {DESIGN_PATH}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from hil.bench import main_bench

    return main_bench(args)


def _cmd_montecarlo(args: argparse.Namespace) -> int:
    from hil.montecarlo import main_montecarlo

    return main_montecarlo(args)


def _cmd_vcan_shell(args: argparse.Namespace) -> int:
    from hil.vcan_guest import main as vcan_shell

    return vcan_shell(args.argv, args.timeout)


EXIT_CODES = """exit codes (hil run; the processes: hil/processes/exitcodes.py):
  0    the run went to its end and the acceptance passed (other commands: done)
  1    the run ended but its acceptance failed
  2    bad input: scenario, parameters, option or fault spec (one line on stderr)
  3    a process crashed or the run did not finish
  8    timed out: the sim time did not advance for --stall-timeout-s (default 60 s)
  130  interrupted (SIGINT or SIGTERM)"""

RUN_EXAMPLES = """examples:
  hil run hil/scenarios/table_7_2.toml                    in process (a few s)
  hil run hil/scenarios/table_7_2.toml --transport can-server --mode lockstep
  hil run hil/scenarios/table_7_2.toml --transport mavlink --mode realtime   (180 s)
  hil run hil/scenarios/table_7_2.toml --transport can-server --depth cascaded_pid \\
      --fault drop:nav_depth:p=0.1                        an alternative law, a lossy bus
  hil run hil/scenarios/table_7_2.toml --controllers c-fixed   the C build, Q16.16

"""


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="hil", description=__doc__, epilog=EXIT_CODES,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common(ap, "hil")
    sub = ap.add_subparsers(dest="command", required=True)

    rp = sub.add_parser("reproduce", help="recompute the thesis's numbers and compare")
    rp.add_argument("--json", metavar="FILE", help="also write the records as JSON")
    rp.add_argument("--write-doc", action="store_true",
                    help="also rewrite the tracked docs/reproduction.md (default: print only)")
    rp.add_argument("--no-doc", action="store_true",
                    help="print only, do not rewrite docs/reproduction.md (the default now; "
                         "kept for old scripts)")
    rp.set_defaults(fn=_cmd_reproduce)

    import hil.pil  # noqa: F401  (registers --controllers pil-float, pil-fixed)
    from hil.run import CONTROLLERS, MODES, TRANSPORTS

    rn = sub.add_parser("run", help="fly a scenario and write the run folder",
                        description="Fly a scenario (in process, or plant-server and autopilot "
                        "as processes over a bus) and write the run folder: summary.json/.md, "
                        "plots, trajectory.npz, .rrd recordings, bus capture, logs.",
                        epilog=RUN_EXAMPLES + EXIT_CODES,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    rn.add_argument("scenario", help="scenario file, e.g. hil/scenarios/table_7_2.toml")
    rn.add_argument("--transport", choices=TRANSPORTS, default="inproc",
                    help="inproc: one process, no bus (default); can-server: the CAN hub on "
                         "127.0.0.1; socketcan: a vcan0; udp-multicast: CAN over UDP in a "
                         "private network namespace; mavlink: MAVLink 2 over UDP on 127.0.0.1; "
                         "auto: socketcan where vcan0 exists, else can-server")
    rn.add_argument("--mode", choices=MODES, default="lockstep",
                    help="lockstep: the plant waits for each tick's command, as fast as the "
                         "machine goes (default); realtime: ticks on the wall clock (a 180 s "
                         "mission takes 180 s)")
    rn.add_argument("--out", metavar="DIR", help="run folder, used as given (default: a new "
                    "runs/SCENARIO-TRANSPORT-CONTROLLERS-UTCSTAMP, with runs/latest linked to "
                    "it)")
    rn.add_argument("--view", nargs="?", const="web", default=None, metavar="URL",
                    help="stream the processes' timelines live while the run goes: alone, "
                         "to rerun's web viewer started on 127.0.0.1 (its URL printed; it "
                         "serves on after the run until Ctrl-C); with a URL, to a running "
                         "viewer's gRPC proxy, e.g. rerun+http://127.0.0.1:9876/proxy (a "
                         "native `rerun` viewer). Not with --transport inproc")
    rn.add_argument("--overwrite", action="store_true",
                    help="write into a default-named run folder that exists already")
    rn.add_argument("--stall-timeout-s", type=float, default=60.0, metavar="S",
                    help="stop a process run whose sim time has not advanced for S wall "
                         "seconds (3 S for the first tick), exit 8 (default 60)")
    rn.add_argument("--controllers", choices=CONTROLLERS, default="py",
                    help="controller implementation: the Python mirror, a C build, or "
                    "the target binary on QEMU (pil-float, pil-fixed)")
    rn.add_argument("--quantize", choices=("none", "can", "mavlink"), default=None,
                    help="in-process only: pass every value through that link's codecs")
    from autopilot import registry

    for axis in registry.selector_axes():  # --surge, --depth, --heading
        rn.add_argument(f"--{axis}", choices=registry.choices(axis),
                        help=f"the {axis} controller (default: the scenario's [autopilot] "
                             f"{axis})")
    rn.add_argument("--fault", action="append", metavar="SPEC",
                    help="inject a fault, e.g. drop:nav_attitude:p=0.1 (repeatable)")
    rn.add_argument("--can-server", choices=("hub", "python-can-remote"), default="hub",
                    help="can-server: the CAN hub (default) or python-can-remote serving a "
                         "virtual bus (slower)")
    rn.add_argument("--gcs", action="append", metavar="URL",
                    help="a ground station (MAVLink 2, ArduSub modes; MAVProxy/QGC: "
                         "udpout:127.0.0.1:14550), repeatable; the host is the one place to "
                         "widen it beyond 127.0.0.1 (hil/gcs/endpoint.py)")
    rn.add_argument("--gcs-key", metavar="FILE",
                    help="MAVLink 2 signing on the --gcs link: the key (64 hex digits) is read "
                         "from FILE when it exists, and SETUP_SIGNING writes it there")
    rn.add_argument("--hil-signing-key", metavar="FILE",
                    help="--transport mavlink: MAVLink 2 signing on the HIL link with the key "
                         "in FILE (64 hex digits); unsigned or replayed packets are refused "
                         "and counted on both sides (plant.json, autopilot.json)")
    rn.add_argument("--no-plots", action="store_true",
                    help="write no PNG plots (saves a few seconds)")
    rn.add_argument("--no-progress", action="store_true",
                    help="print no progress lines while the run goes")
    rn.add_argument("--no-rerun", action="store_true",
                    help="write no rerun recordings (.rrd): plant-server and autopilot start "
                         "without loading rerun (about a second of CPU each); the npz "
                         "records, summary, plots and bus capture as always")
    rn.add_argument("--record-rate", type=float, metavar="HZ",
                    help="long missions: the processes' rerun timelines (.rrd) keep HZ rows "
                         "per simulated second (every m-th tick; default every tick); the "
                         "npz records, summary and trajectory keep every tick")
    rn.add_argument("--restart-on-crash", type=int, nargs="?", const=1, default=0, metavar="N",
                    help="start an autopilot that dies mid-mission again, up to N times "
                         "(default 1); it resumes from the current mission segment with its "
                         "integrators reset; the restarts are in the summary and on the "
                         "timeline (not with --transport inproc or udp-multicast)")
    rn.set_defaults(fn=_cmd_run)

    cp = sub.add_parser("compare", help="the thesis's comparisons, Fig 5.7 and Fig 6.6")
    cp.add_argument("--out", metavar="DIR", help="output folder (default runs/compare)")
    cp.add_argument("--which", choices=("all", "fig5.7", "fig6.6"), default="all",
                    help="which comparison to fly and plot (default all)")
    cp.set_defaults(fn=_cmd_compare)

    vw = sub.add_parser("view", help="open the rerun viewer on a run folder (--web: in a "
                        "browser)")
    vw.add_argument("dir", help="run folder (holds plant.rrd, autopilot.rrd)")
    vw.add_argument("--dry-run", action="store_true", help="print the viewer command only")
    vw.add_argument("--web", action="store_true",
                    help="serve rerun's web viewer on 127.0.0.1 (no display needed) and print "
                         "the URL to open; Ctrl-C stops it")
    vw.add_argument("--web-port", type=int, default=0, metavar="PORT",
                    help="--web: HTTP port of the web viewer (default 0: a free port)")
    vw.add_argument("--grpc-port", type=int, default=0, metavar="PORT",
                    help="--web: port of the gRPC server the page reads the recordings from "
                         "(default 0: a free port)")
    vw.set_defaults(fn=_cmd_view)

    ex = sub.add_parser("export", help="a run folder's records as MATLAB .mat, CSV or MCAP",
                        description="Writes trajectory.npz's channels (SI units and radians, "
                        "each column named with its unit) as run.mat (scipy.io.savemat), "
                        "csv/CHANNEL.csv or run.mcap (JSON messages, a JSON schema per "
                        "channel: Foxglove).")
    ex.add_argument("dir", help="run folder (holds trajectory.npz)")
    ex.add_argument("--format", choices=("mat", "csv", "mcap"), required=True,
                    help="mat: MATLAB 5 structs; csv: one file per channel; mcap: Foxglove")
    ex.add_argument("--out", metavar="DIR", help="output folder (default: the run folder)")
    ex.set_defaults(fn=_cmd_export)

    dm = sub.add_parser("design-model", help="write autopilot/data/remus100_design.toml")
    dm.set_defaults(fn=_cmd_design_model)

    bp = sub.add_parser("bench", help="speed targets (model step, mission, transports)")
    bp.add_argument("--quick", action="store_true", help="fewer repetitions")
    bp.add_argument("--only", action="append", metavar="SECTION",
                    help="run only this section (model, mission, transports, firmware, "
                         "baseline, syscalls; repeatable)")
    bp.add_argument("--baseline", metavar="REV", help="also time the lockstep transports at "
                    "git revision REV (a temporary worktree) beside the working tree")
    bp.add_argument("--repeat", type=int, metavar="N", help="--baseline: runs per side and "
                    "transport (default 3, 1 with --quick)")
    bp.set_defaults(fn=_cmd_bench)

    mc = sub.add_parser("montecarlo", help="fly a scenario N times under uncertainty on Dask "
                        "and write the table, report and plots (docs/montecarlo.md)")
    mc.add_argument("scenario", help="scenario file, e.g. hil/scenarios/table_7_2.toml")
    mc.add_argument("--uncertainty", required=True, metavar="FILE",
                    help="uncertainty file, e.g. hil/uncertainty/remus_default.toml")
    mc.add_argument("--runs", type=int, default=100, metavar="N",
                    help="missions to fly (default 100)")
    mc.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler "
                    "(tcp://HOST:PORT); default: a LocalCluster of one worker per core")
    mc.add_argument("--workers", type=int, metavar="N", help="LocalCluster workers "
                    "(default: one per core)")
    mc.add_argument("--controllers", choices=CONTROLLERS, default="c-double",
                    help="controller implementation (default c-double)")
    mc.add_argument("--engine", choices=("auto", "sil", "python"), default="auto",
                    help="sil: the whole mission in C (hil/sil); python: the in-process "
                    "loop (hil/inproc.py); auto: sil for C controllers")
    for axis in registry.selector_axes():
        mc.add_argument(f"--{axis}", choices=registry.choices(axis),
                        help=f"the base {axis} controller (default: the scenario's)")
    mc.add_argument("--pair", action="append", metavar="AXIS=CHOICE", help="an alternative "
                    "flown on the same draws (repeatable; default depth=cascaded_pid and "
                    "heading=cascaded)")
    mc.add_argument("--no-pairs", action="store_true", help="fly the base controllers only")
    mc.add_argument("--batch-size", type=int, metavar="N", help="runs per Dask task "
                    "(default 10; a resumed campaign keeps its own)")
    mc.add_argument("--out", metavar="DIR", help="output folder (default runs/mc-NAME); "
                    "the same folder resumes")
    mc.add_argument("--no-progress", action="store_true",
                    help="print no progress lines")
    mc.set_defaults(fn=_cmd_montecarlo)

    vs = sub.add_parser("vcan-shell", help="run a command in a user-mode Linux guest whose "
                        "kernel has vcan0 (for socketcan where the host has no CAN)",
                        description="Boots linux.uml (hil/vcan_guest.py) with the host's root "
                        "read-only, the checkout and the venv read-write and a private /tmp, "
                        "runs COMMAND in the checkout with the venv on PATH, and exits with "
                        "its status (124: timeout, 125: the guest failed, e.g. no vcan0).")
    vs.add_argument("--timeout", type=float, default=3600.0, metavar="S",
                    help="kill the guest after S seconds, boot included (default 3600)")
    vs.add_argument("argv", nargs=argparse.REMAINDER, metavar="-- COMMAND...",
                    help="the command to run in the guest, after --")
    vs.set_defaults(fn=_cmd_vcan_shell)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    setup_logging(args.verbose, args.quiet)
    from autopilot.config import ConfigError

    try:
        return int(args.fn(args) or 0)
    except (ConfigError, FileNotFoundError) as exc:
        print(f"hil {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
