"""``hil bench``'s ``loss`` section: Table 7.2 in lockstep with lost frames, per transport
(issue 14 item 1). For each transport the loss-free run, then 5 % of NAV_Depth lost
(``drop:nav_depth:p=0.05``; MAVLink: the tick's sensor datagram) and 5 % of each command
frame lost, apart: the loop's real-time factor, its share of the loss-free speed (target
>= 50 %), whether the trajectory stayed the loss-free one, and the acceptance."""

from __future__ import annotations

import tempfile
from pathlib import Path

__all__ = ["CASES", "bench_loss"]

Row = tuple[str, float, str, str]

CASES = {"5 % sensor loss": ["drop:nav_depth:p=0.05"],
         "5 % command loss": ["drop:ap_fincmd:p=0.05:seed=1",
                              "drop:ap_thrustercmd:p=0.05:seed=2"]}


def bench_loss(quick: bool = False) -> list[Row]:
    from hil.orchestrate import run_processes, transport_reason
    from hil.scenario import load_scenario

    table = load_scenario(Path(__file__).with_name("scenarios") / "table_7_2.toml")
    rows: list[Row] = []
    for transport in ("can-server", "udp-multicast", "mavlink"):
        reason = transport_reason(transport)
        if reason:
            rows.append((f"loss {transport}: skipped ({reason})", float("nan"), "", ""))
            continue
        with tempfile.TemporaryDirectory() as tmp:
            _, ref, _ = run_processes(table, transport, "lockstep", Path(tmp), progress=False)
        base = ref["loop"]["loop_real_time_factor"] or float("nan")
        rows.append((f"loss {transport}: loss-free loop real-time factor", base, "x", ""))
        for name, faults in CASES.items():
            if quick and name != "5 % sensor loss":
                continue
            with tempfile.TemporaryDirectory() as tmp:
                _, s, crashed = run_processes(table, transport, "lockstep", Path(tmp),
                                              faults=faults, progress=False)
            rtf = s["loop"]["loop_real_time_factor"] or 0.0
            same = s["trajectory_sha256"] == ref["trajectory_sha256"]
            verdict = ("CRASHED" if crashed else
                       f"acceptance {'passed' if s['acceptance']['passed'] else 'FAILED'}, "
                       f"trajectory {'= loss-free' if same else 'CHANGED'}, "
                       f"{(s.get('link_loss') or {}).get('lockstep_reasks', 0)} re-asks")
            rows.append((f"loss {transport}, {name}: loop real-time factor ({verdict})",
                         rtf, "x", ""))
            rows.append((f"loss {transport}, {name}: share of the loss-free speed",
                         100.0 * rtf / base, "%", ">= 50 %"))
    return rows
