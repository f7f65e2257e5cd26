"""The run summary's ``link_loss`` block: what the frames lost on the link (the ``--fault``
drops, or whatever the bus lost) cost and what they changed, stated in one place.

A hook of :data:`hil.summary.SUMMARY_HOOKS`: from the summary's ``fault_counts``, ``bus`` and
``autopilot_final`` it gathers the frames each fault hit, the plant's re-asks (lockstep
retransmissions), the ticks the autopilot declined for a missing sensor frame, the answers it
repeated, the sensor kinds it declared lost and the failsafe, and writes one sentence of the
effect (``effect``). Runs without faults and without any re-ask get no block.
"""

from __future__ import annotations

from typing import Any

__all__ = ["loss_summary"]


def loss_summary(out: dict[str, Any], tr: object = None) -> None:
    """Add ``out["link_loss"]`` (see the module docstring); ``tr`` is not used."""
    bus = out.get("bus") or {}
    plant, ap = bus.get("plant") or {}, bus.get("autopilot") or {}
    counts = out.get("fault_counts") or {}
    hit: dict[str, int] = {}
    for side in ("plant", "autopilot"):
        for spec, n in (counts.get(side) or {}).items():
            hit[spec] = hit.get(spec, 0) + int(n)
    reasks = int(plant.get("lockstep_timeouts") or 0)
    declined = int(ap.get("ticks_declined_for_lost_frames") or 0)
    repeated = int(ap.get("repeated_ticks_answered") or 0)
    if not hit and not reasks and not declined and not repeated:
        return
    final = out.get("autopilot_final") or {}
    events = final.get("events") or []
    lost = sorted({k for e in events if e.get("event") == "sensor lost" for k in e["kinds"]})
    fs = next((e for e in events if e.get("event") == "failsafe"), None)
    lossy = sum(n for spec, n in hit.items() if spec.split(":")[0] in ("drop", "off"))
    acc = out.get("acceptance") or {}
    failsafe = (f"failsafe {fs['cause']} at {fs['t_s']:.2f} s" if fs
                else "no failsafe")
    effect = (f"{lossy} frames lost; the plant asked again {reasks} times, the autopilot "
              f"declined {declined} ticks and repeated {repeated} answers"
              + (f"; sensor kinds declared lost: {', '.join(lost)}" if lost else "")
              + f"; {failsafe}; acceptance {'passed' if acc.get('passed') else 'failed'}")
    out["link_loss"] = {"faults": out.get("faults") or [], "frames_hit": hit,
                        "frames_lost": lossy, "lockstep_reasks": reasks,
                        "ticks_declined": declined, "answers_repeated": repeated,
                        "sensor_kinds_lost": lost,
                        "failsafe": ({"cause": fs["cause"], "t_s": fs["t_s"]} if fs else None),
                        "effect": effect}
