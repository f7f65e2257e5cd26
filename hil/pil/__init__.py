"""Processor in the loop: the firmware's Cortex-M4 image run on QEMU, stepped in lockstep.

    frame.py      the link's frames, one table (the C header firmware_c/pil/ap_pil_frame.h is
                  generated from it: firmware_c/tools/gen_pil_frame.py)
    target.py     PilTarget: starts QEMU, hands it the params, steps it, stops it
    autopilot.py  PilAutopilot: the target behind CAutopilot's interface
    stats.py      the instructions per step, the run summary's ``target`` block

Importing this package registers ``pil-float`` and ``pil-fixed`` into
:data:`autopilot.factory.IMPLEMENTATIONS` (autopilot does not import hil; hil registers into
autopilot's table) and the ``target`` block into :data:`hil.summary.SUMMARY_HOOKS`. QEMU and
the image are needed only when such an autopilot is made.
"""

from __future__ import annotations

import hil.cbinding  # noqa: F401  (the C variants first: PIL builds on their params)
from autopilot import factory


def _maker(variant: str):
    def make(config, schedule):
        from hil.pil.autopilot import PilAutopilot

        return PilAutopilot(config, schedule, variant=variant)

    make.__name__ = f"make_{variant.replace('-', '_')}"
    return make


_MAKERS = {v: _maker(v) for v in ("pil-float", "pil-fixed")}


def register() -> None:
    """Register pil-float and pil-fixed (idempotent) and the summary's target block."""
    for name, maker in _MAKERS.items():
        factory.register(name, maker)
    from hil import summary
    from hil.pil.stats import stats_dir, summary_hook

    stats_dir()  # exported before any child starts: the children write their counts there
    if summary_hook not in summary.SUMMARY_HOOKS:
        summary.SUMMARY_HOOKS.append(summary_hook)


register()
