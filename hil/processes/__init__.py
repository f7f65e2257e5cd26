"""The process shells: ``plant-server`` (:mod:`hil.processes.plant`) and ``autopilot``
(:mod:`hil.processes.autopilot`), everything of the two processes that touches the operating
system: arguments, the transport, faults, records on disk, clocks, scheduling, signals and exit
codes (:mod:`hil.processes.exitcodes`). What they fly is pure code below them
(:mod:`plant_server.server`, :mod:`autopilot.pilot`); the lockstep protocol:
protocol/README.md ("Lockstep protocol")."""
