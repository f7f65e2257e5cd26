"""The autopilot: controllers (pure units), their design code, the reference schedule and
:class:`Autopilot` (one tick, no I/O). The fixed-rate process is
:mod:`hil.processes.autopilot`."""

from autopilot.core import Autopilot, FailsafeCause, Mode

__all__ = ["Autopilot", "FailsafeCause", "Mode"]
