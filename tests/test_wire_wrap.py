"""Time fields of a long mission at their wrap (issue 14 item 5). The GCS telemetry carried sim
time in SERVO_OUTPUT_RAW.time_usec, a uint32 of microseconds, and raised once the mission passed
4,294.967 s, so the ground station lost its telemetry silently after 71.6 min: the field wraps
now, as MAVLink's 32-bit timestamps do; time_boot_ms (uint32 ms) carries 49.7 days, so a 48 h
mission keeps exact milliseconds."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as stock_common

from protocol import mavlink_codec as mc
from protocol.messages import (
    Attitude,
    BodyVelocity,
    Depth,
    FinCommand,
    PlantSample,
    Position,
    Rates,
    Tick,
)

WRAP_US = 2 ** 32


def _telemetry(t_s: float):
    s = PlantSample(Tick(0, t_s, 0), Attitude(0.01, 0.1, 0.2), Rates(0.01, 0.02, 0.03),
                    BodyVelocity(1.5, 0.01, 0.02), Depth(5.0), Position(1.0, 2.0))
    data = mc.MavlinkEncoder(*mc.AUTOPILOT_ID).gcs_telemetry(s, FinCommand(0, 0, 0, 0),
                                                             x_prop_n=10.0)
    mav = stock_common.MAVLink(None)
    out = {}
    for b in data if isinstance(data, list) else [data]:
        for m in mav.parse_buffer(bytes(b)) or []:
            out[m.get_type()] = m
    return out


@pytest.mark.parametrize("t_us", [WRAP_US - 1, WRAP_US, WRAP_US + 1, 2 * WRAP_US + 12_345,
                                  48 * 3600 * 10**6])
def test_gcs_telemetry_goes_on_past_the_32_bit_microsecond_wrap(t_us):
    got = _telemetry(t_us / 1e6)
    assert set(got) == {"ATTITUDE", "LOCAL_POSITION_NED", "SCALED_PRESSURE",
                        "SERVO_OUTPUT_RAW"}, got
    assert got["SERVO_OUTPUT_RAW"].time_usec == t_us % WRAP_US
    assert got["ATTITUDE"].time_boot_ms == t_us // 1000  # 48 h = 172,800,000 ms: no wrap
    assert got["LOCAL_POSITION_NED"].time_boot_ms == t_us // 1000
