"""The SIL fast path (issue 11 part 3): a whole mission in one C call.

    from hil.sil import run_mission
    result = run_mission(scenario, controllers="c-double")   # .trajectory, .summary

The hull kernel is generated C (:func:`plant_server.kernel.c_source`, the same term program
as the Python kernel), the autopilot is the firmware's ``ap_step``, and the loop
(hil/sil/sil_mission.c) mirrors hil/inproc.py's run_inproc with the Python plant; the result
carries the same trajectory arrays and summary (docs/sil.md: the equality checks, the speed).
"""

from hil.sil.mission import MissionResult, fly, run_mission

__all__ = ["MissionResult", "fly", "run_mission"]
