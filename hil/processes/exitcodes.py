"""The exit codes of ``plant-server``, ``autopilot`` and ``hil run``, one table.

=====  =====================  ====================================================================
code   name                   meaning
=====  =====================  ====================================================================
0      EXIT_OK                the run went to its end (``hil run``: and the acceptance passed)
1      EXIT_REJECTED          ``hil run``: the run ended but its acceptance failed
2      EXIT_USAGE             bad arguments, scenario, parameters or fault specs (nothing ran)
3      EXIT_RUN_FAILED        ``hil run``: a process crashed or the run did not finish
4      EXIT_LOCKSTEP_LOST     plant: a tick went unanswered after every retransmission
5      EXIT_TRANSPORT         the bus or link could not be opened or failed mid-run
6      EXIT_SIM_ERROR         plant: the state went non-finite (or the attitude singular)
7      EXIT_PLANT_GONE        autopilot: nothing came from the plant for ``--idle-timeout-s``
8      EXIT_TIMED_OUT         ``hil run``: the sim time did not advance for ``--stall-timeout-s``
130    EXIT_STOPPED           stopped by SIGINT or SIGTERM (128 + SIGINT, as a shell reports it)
=====  =====================  ====================================================================
"""

from __future__ import annotations

EXIT_OK = 0
EXIT_REJECTED = 1
EXIT_USAGE = 2
EXIT_RUN_FAILED = 3
EXIT_LOCKSTEP_LOST = 4
EXIT_TRANSPORT = 5
EXIT_SIM_ERROR = 6
EXIT_PLANT_GONE = 7
EXIT_TIMED_OUT = 8
EXIT_STOPPED = 130

#: code -> name, for messages and the run summary
NAMES = {v: k for k, v in sorted(globals().items()) if k.startswith("EXIT_")}
