"""`PilAutopilot`: the firmware's PIL image on QEMU (hil/pil/target.py) behind the interface of
:class:`hil.cbinding.CAutopilot`.

    ap = PilAutopilot(config, schedule, variant="pil-fixed")   # or "pil-float"
    gamma = ap.step_values(t_s, state12, measured=None)         # one lockstep tick on QEMU
    ap.telemetry, ap.fins, ap.mode, ap.instructions             # from that tick's record
    ap.close()                                                  # also at GC and at exit
    ap.schedule = Schedule((Segment(-1e9, 1e9, u, z, psi),))    # a set point: SET_REFERENCE

The params are the ones CAutopilot designs and fills (hil.cbinding.fill_params, the host
build of the same variant: its ``ap_params_t`` bytes are the target's, the layout checked equal
by tests/test_pil.py); the inputs are converted with the host build's ``ap_host_from_double``
(float: round to nearest; fixed: Q16.16, non-finite -> AP_FIX_NAN), so the target sees exactly
what the host build sees. The instructions of every ``ap_step`` go to a :class:`StepLog`
(the run summary's ``target``).

The schedule is the one in the params (fixed when built); as on :class:`CAutopilot`, a
one-segment schedule assigned to ``ap.schedule`` is the set point of the next ticks (a
SET_REFERENCE frame: the ground station's waypoint guidance and ALT_HOLD), the built schedule
assigned back clears it (CLEAR_REFERENCE), any other raises ValueError.
"""

from __future__ import annotations

import math

from autopilot import registry
from autopilot.config import AutopilotConfig
from autopilot.core import FailsafeCause, Mode, Telemetry, build_units, step_array
from autopilot.reference import Schedule
from autopilot.vehicle_model import DesignModel, load_design_model
from hil.cbinding import TELEMETRY_FIELDS, fill_params, load
from hil.pil import frame
from hil.pil.stats import StepLog
from hil.pil.target import CLOCK_HZ, CPI_RANGE, ICOUNT_SHIFT, MACHINE, PilTarget

VARIANTS = ("pil-float", "pil-fixed")
_LIMIT_KEYS = ("x_prop_up", "x_prop_down", "delta_s_up", "delta_s_down")
_SAT_KEYS = ("surge", "roll", "depth", "heading")


class PilAutopilot:
    """The PIL target, duck-typing :class:`autopilot.Autopilot` as the runners use it."""

    takes_set_points = True  # a one-segment schedule per tick (SET_REFERENCE): waypoints

    def __init__(self, config: AutopilotConfig, schedule: Schedule,
                 variant: str = "pil-fixed", model: DesignModel | None = None,
                 image=None, machine: str = MACHINE) -> None:
        if variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
        self.config, self.variant = config, variant
        self._schedule = self._built = schedule
        self.target_variant = variant.removeprefix("pil-")
        self.model = model or load_design_model(config.design_model, config.design_speed_m_s)
        self.dt = 1.0 / config.rate_hz
        designed = registry.design_all(config, self.model)
        self.units = build_units(config, self.model, designed)
        mod = load(f"c-{self.target_variant}")
        self.ffi, self.lib = mod.ffi, mod.lib
        self.params = fill_params(self.ffi, self.lib, f"c-{self.target_variant}", config,
                                  schedule, self.model, designed)
        self._conv = self.lib.ap_host_from_double
        self._scale = 65536.0 if self.target_variant == "fixed" else 1.0
        init = self.ffi.new("ap_state_t *")  # before the first record: the state of ap_init
        self.lib.ap_init(self.params, init)
        tm = self.ffi.new(f"double[{len(TELEMETRY_FIELDS)}]")
        self.lib.ap_host_telemetry(init, tm)
        self._init = {"mode": int(init.mode), "failsafe_cause": int(init.failsafe_cause),
                      "ticks": int(init.ticks), "restarts": int(init.restarts),
                      "nan_count": int(self.lib.ap_nan_count(self.params, init)),
                      "tm": list(tm)}
        self._rec: dict[str, object] | None = None
        self.instructions: int | None = None  # of the last ap_step
        self.target = PilTarget(self.target_variant, image=image, machine=machine)
        self.target.start(bytes(self.ffi.buffer(self.params)))
        self.log = StepLog({"machine": machine, "cpu": "Cortex-M4F (STM32F405)",
                            "variant": self.target_variant, "image": str(self.target.image),
                            "image_sha256": self.target.image_sha256, "clock_hz": CLOCK_HZ,
                            "cpi_range": list(CPI_RANGE),
                            "counted_by": f"QEMU -icount shift={ICOUNT_SHIFT}: SysTick around "
                                          "ap_step, calibrated with a 2-instruction loop"})

    # --- the Autopilot interface ----------------------------------------------------------

    @property
    def rate_hz(self) -> float:
        return self.config.rate_hz

    @property
    def schedule(self) -> Schedule:
        return self._schedule

    @schedule.setter
    def schedule(self, schedule: Schedule) -> None:
        """The built schedule (CLEAR_REFERENCE) or a one-segment set point (SET_REFERENCE);
        ValueError for another schedule or a set point not finite (module docstring)."""
        if schedule == self._schedule:  # the target has it (a set point unchanged)
            return
        if schedule is self._built or schedule == self._built:
            self._rec = self.target.command("CLEAR_REFERENCE")
        elif len(schedule.segments) == 1:
            seg, conv = schedule.segments[0], self._conv
            sp = (seg.u_m_s, seg.depth_m, seg.heading_rad)
            if not all(map(math.isfinite, sp)):
                raise ValueError(f"set point not finite: {seg}")
            self._rec = self.target.command("SET_REFERENCE",
                                            state=[conv(float(v)) for v in sp] + [0] * 9)
        else:
            raise ValueError(f"the {self.variant} target flies the schedule it was built with "
                             "or a one-segment set point, not another schedule of "
                             f"{len(schedule.segments)} segments")
        self._schedule = schedule

    def _field(self, name: str) -> int:
        return int(self._rec[name]) if self._rec is not None else int(self._init[name])

    @property
    def mode(self) -> Mode:
        return Mode(self._field("mode"))

    @property
    def failsafe_cause(self) -> FailsafeCause:
        return FailsafeCause(self._field("failsafe_cause"))

    @property
    def ticks(self) -> int:
        return self._field("ticks")

    @property
    def restarts(self) -> int:
        return self._field("restarts")

    @property
    def nan_count(self) -> int:
        return self._field("nan_count")

    def reset(self) -> None:
        self._rec = self.target.command("RESET")

    def enter_failsafe(self, cause: FailsafeCause) -> None:
        self._rec = self.target.command("FAILSAFE", arg=int(FailsafeCause(cause)))

    def clear_failsafe(self) -> None:
        self._rec = self.target.command("CLEAR_FAILSAFE")

    def step(self, t_s: float, state, measured=None):
        return step_array(self.step_values, t_s, state, measured)

    def _to_double(self, x) -> float:
        return x / self._scale if self._scale != 1.0 else float(x)

    def step_values(self, t_s: float, st: list[float],
                    measured=None) -> tuple[float, float, float, float]:
        """As :meth:`autopilot.Autopilot.step_values`, one ``ap_step`` on the target."""
        if len(st) != 12:
            raise ValueError(f"state must have 12 values, got {len(st)}")
        conv = self._conv
        meas = None
        if measured is not None:
            if len(measured) != 4:
                raise ValueError(f"measured must have 4 values, got {len(measured)}")
            meas = [conv(float(v)) for v in measured]
        rec = self.target.command("STEP", t_s=conv(float(t_s)),
                                  state=[conv(float(v)) for v in st], measured=meas)
        return self._took(rec)

    def _took(self, rec: dict[str, object]) -> tuple[float, float, float, float]:
        self._rec = rec
        self.instructions = int(rec["instructions"])  # type: ignore[call-overload]
        self.log.add(self.instructions)
        out = rec["out"]
        return (self._to_double(out[0]), self._to_double(out[1]), self._to_double(out[2]),
                self._to_double(out[3]))

    def replay(self, rows) -> list[tuple[tuple[float, ...], tuple[float, ...], Telemetry, int]]:
        """Open loop: ``rows`` of (t_s, state12, measured or None), sent ahead of their answers
        (:meth:`PilTarget.commands`); per row (outputs, fins, telemetry, instructions), as
        step_values, fins, telemetry and instructions after each tick."""
        conv = self._conv
        inputs = [{"t_s": conv(float(t)), "state": [conv(float(v)) for v in st],
                   "measured": None if m is None else [conv(float(v)) for v in m]}
                  for t, st, m in rows]
        result = []
        for rec in self.target.commands(inputs):
            gamma = self._took(rec)
            result.append((gamma, self.fins, self.telemetry, self.instructions))
        return result

    @property
    def fins(self) -> tuple[float, float, float, float]:
        """The last tick's four fin commands (upper, lower, port, stbd) from the target."""
        if self._rec is None:
            return (0.0, 0.0, 0.0, 0.0)
        return tuple(self._to_double(v) for v in self._rec["fins"])  # type: ignore[return-value]

    @property
    def telemetry(self) -> Telemetry:
        if self._rec is None:
            tm = self._init["tm"]
            return Telemetry(t_s=tm[0], u_ref=tm[1], u_ref_dot=tm[2], depth_ref=tm[3],
                             psi_ref=tm[4], segment=int(tm[5]), theta_d=tm[6],
                             depth_mode=int(tm[7]), sigma=tm[8],
                             saturated=dict(zip(_SAT_KEYS, map(bool, tm[9:13]))),
                             limited=dict(zip(_LIMIT_KEYS, map(bool, tm[17:21]))),
                             gamma=tuple(tm[13:17]))
        r, d = self._rec, self._to_double
        flags = int(r["tm_flags"])
        bits = {name: bool(flags >> i & 1) for i, name in enumerate(frame.FLAGS)}
        return Telemetry(t_s=d(r["tm_t_s"]), u_ref=d(r["tm_u_ref"]),
                         u_ref_dot=d(r["tm_u_ref_dot"]), depth_ref=d(r["tm_depth_ref"]),
                         psi_ref=d(r["tm_psi_ref"]), segment=int(r["tm_segment"]),
                         theta_d=d(r["tm_theta_d"]), depth_mode=int(r["tm_depth_mode"]),
                         sigma=d(r["tm_sigma"]),
                         saturated={k: bits[f"saturated_{k}"] for k in _SAT_KEYS},
                         limited={k: bits[f"limited_{k}"] for k in _LIMIT_KEYS},
                         gamma=tuple(d(v) for v in r["tm_inputs"]))  # type: ignore[arg-type]

    # --- teardown -------------------------------------------------------------------------

    def close(self) -> int | None:
        """Stop QEMU (STOP, then kill if needed); QEMU's exit code."""
        self.log.close()
        return self.target.close()

    def __enter__(self) -> PilAutopilot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
