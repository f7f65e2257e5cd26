"""Flights with depth gains set by hand: the thesis's printed gains on the full model.

Owns :func:`autopilot_with_depth_gains` (the Python autopilot of a scenario, every unit
designed from its specs as usual, then the depth unit's Params changed field by field) and
:data:`PRINTED_DEPTH_GAINS` (Sec 5.2.2's cascade gains as the thesis printed them, read from
:mod:`hil.reports.thesis`). ``hil compare`` and the Tp = 0.7 s table fly them through
:func:`hil.inproc.run_inproc` (its ``autopilot`` argument).
"""

from __future__ import annotations

from dataclasses import replace

from hil.reports import thesis

#: Sec 5.2.2: K_theta_p, K_theta_d of the pitch PD and K_pz of the depth loop, as printed
PRINTED_DEPTH_GAINS = {"K_theta_p": thesis.value("pitch.K_theta_p"),
                       "K_theta_d": thesis.value("pitch.K_theta_d"), "K_pz": thesis.K_PZ}


def autopilot_with_depth_gains(sc, **gains):
    """(autopilot, its depth Params) for scenario ``sc``, the depth unit's Params changed by
    ``gains`` (field names of the selected depth controller's Params)."""
    from autopilot import registry
    from autopilot.core import Autopilot
    from autopilot.vehicle_model import load_design_model

    cfg = sc.autopilot
    model = load_design_model(cfg.design_model, cfg.design_speed_m_s)
    designed = registry.design_all(cfg, model)
    unit = registry.selected(cfg)["depth"].unit
    designed[unit] = replace(designed[unit], **gains)
    return Autopilot(cfg, sc.schedule, model=model, designed=designed), designed[unit]
