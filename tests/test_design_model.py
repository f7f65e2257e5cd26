"""The autopilot's design model file is what the plant's tables give, and is consistent."""

from __future__ import annotations

import math

import pytest

from autopilot.controllers.models import PITCH_SPEED_POWERS, pitch_model_at
from autopilot.vehicle_model import DESIGN_PATH, DesignModelError, load_design_model
from hil import generated
from hil.design_model import build_design_toml
from plant_server import decoupled as dc


def test_design_model_file_is_current():
    """The committed file is what hil/design_model.py writes now (hil.generated compares)."""
    stale = generated.stale_files(["design-model"])
    assert not stale, "\n".join(line for s in stale for line in s.report())
    assert DESIGN_PATH.read_text() == build_design_toml()


@pytest.mark.parametrize("u0", [0.8, 1.54, 2.2])
def test_tables_model_equals_the_decoupling_at_any_speed(u0):
    m = load_design_model("tables", u0)
    lon = dc.lon_coefficients(u0, trim_thrust=True)
    lat = dc.lat_coefficients(u0)
    assert m.pitch.b_q == pytest.approx(lon["b_q"], rel=1e-9)
    assert m.pitch.q == pytest.approx(lon["f_q"]["q"], rel=1e-9)
    assert m.pitch.w == pytest.approx(lon["f_q"]["w"], rel=1e-9)
    assert m.lateral.fr_v == pytest.approx(lat["f_r"]["v"], rel=1e-9)
    assert m.lateral.b_r == pytest.approx(lat["b_r"], rel=1e-9)
    assert m.pitch.const == 0.0  # the trim thrust balances the surge row


def test_speed_powers_match_the_file():
    """Scheduling scales each term by (u/u0)^k; the file's polynomials must have that power."""
    a, b = load_design_model("tables", 1.0), load_design_model("tables", 2.0)
    scaled = pitch_model_at(a.pitch, 2.0)
    for name, k in PITCH_SPEED_POWERS.items():
        assert getattr(scaled, name) == pytest.approx(getattr(b.pitch, name), rel=1e-12,
                                                      abs=1e-15), (name, k)


def test_thesis_model_is_as_printed_and_only_at_its_speed():
    m = load_design_model("thesis", 1.54)
    assert m.pitch_linear.B3 == -4.1537 and m.pitch.const == -0.033384
    with pytest.raises(DesignModelError):
        load_design_model("thesis", 2.0)
    with pytest.raises(DesignModelError):
        load_design_model("nope", 1.54)
    with pytest.raises(DesignModelError):
        load_design_model("tables", math.nan)
