"""``python -m hil.gcs.flood``: the control loop's timing with a hostile ground station.

Flies ``hil run SCENARIO --transport mavlink --mode realtime`` three times: without a GCS, with
a GCS endpoint (udpin) flooded with PARAM_SETs that are refused (out of range) plus random
datagrams, and flooded with PARAM_SETs that are accepted (gains changing all the time: the
mission's acceptance may then fail, which is not what is measured). Prints, per run, the
autopilot's jitter (p50, p99, max, us), overruns and what the endpoint counted. A measurement,
not a test: the numbers depend on the machine's load.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from autopilot.config import parameters
from hil.transports.mavlink_udp import free_udp_ports


def _flood(port: int, accepted: bool, stop: threading.Event, sent: list[int]) -> None:
    from pymavlink import mavutil

    c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=200,
                                   dialect="common")
    c.port.bind(("127.0.0.1", 0))
    names = [p.name.encode() for p in parameters() if p.type == "float"]
    i = 0
    while not stop.is_set():
        c.mav.heartbeat_send(6, 8, 0, 0, 0)
        for _ in range(50):
            value = (i % 7) * 0.3 + 0.3 if accepted else 1e6
            c.mav.param_set_send(1, 1, names[i % len(names)], value, 9)
            c.write(os.urandom(64))
            i += 1
        sent[0] += 100
        time.sleep(0.005)


def run(scenario: str, out: Path, flood: str | None) -> dict:
    cmd = [sys.executable, "-m", "hil.cli", "run", scenario, "--transport", "mavlink",
           "--mode", "realtime", "--out", str(out), "--no-plots", "--no-progress"]
    stop, sent = threading.Event(), [0]
    if flood:
        (port,) = free_udp_ports(1)
        cmd += ["--gcs", f"udpin:127.0.0.1:{port}"]
        threading.Thread(target=_flood, args=(port, flood == "accepted", stop, sent),
                         daemon=True).start()
    try:
        subprocess.run(cmd, capture_output=True, text=True, check=False)
    finally:
        stop.set()
    d = json.loads((out / "autopilot.json").read_text())
    g = d.get("gcs") or {}
    return {"flood": flood or "none", "jitter_us": d["jitter_us"], "overruns": d["overruns"],
            "sent": sent[0], **{k: g.get(k) for k in ("datagrams", "bad_data",
                                                      "deferred_polls", "params_accepted",
                                                      "params_refused")}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.gcs.flood", description=__doc__)
    ap.add_argument("--scenario", default="hil/scenarios/smoke_10s.toml")
    ap.add_argument("--out", default="runs/gcs-flood")
    a = ap.parse_args(argv)
    for flood in (None, "refused", "accepted"):
        print(json.dumps(run(a.scenario, Path(a.out) / (flood or "none"), flood)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
