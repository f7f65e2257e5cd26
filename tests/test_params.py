"""The parameter file: complete, typed, strict."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import pytest

from hil.files import load_params
from plant_server.params import DEFAULT_PATH, GROUPS, ParamsError, VehicleParams

# (name, value, table): every entry of Tables 3.1-3.5, to guard the file against edits.
TABLES = [
    ("m", 30.5, "3.1"), ("W", 299.0, "3.1"), ("B", 299.0, "3.1"), ("I_x", 0.177, "3.1"),
    ("I_y", 3.45, "3.1"), ("I_z", 3.45, "3.1"), ("rho", 1030.0, "3.1"), ("x_G", 0.0, "3.1"),
    ("y_G", 0.0, "3.1"), ("z_G", 0.0196, "3.1"),
    ("X_udot", -0.930, "3.2"), ("Y_vdot", -35.5, "3.2"), ("Y_rdot", 1.93, "3.2"),
    ("Z_wdot", -35.5, "3.2"), ("Z_qdot", -1.93, "3.2"), ("K_pdot", -0.0704, "3.2"),
    ("M_wdot", -1.93, "3.2"), ("M_qdot", -4.88, "3.2"), ("N_vdot", 1.93, "3.2"),
    ("N_rdot", -4.88, "3.2"),
    ("X_uu", -1.62, "3.3"), ("Y_vv", -1310.0, "3.3"), ("Y_rr", 0.632, "3.3"),
    ("Z_ww", -131.0, "3.3"), ("Z_qq", -0.632, "3.3"), ("K_pp", -0.130, "3.3"),
    ("M_ww", 3.18, "3.3"), ("M_qq", -188.0, "3.3"), ("N_vv", -3.18, "3.3"), ("N_rr", -94.0, "3.3"),
    ("Y_uudr", 9.64, "3.4"), ("Z_uuds", -9.64, "3.4"), ("M_uuds", -6.15, "3.4"),
    ("N_uudr", -6.15, "3.4"),
    ("Y_uv", -28.6, "3.5"), ("Y_ur", 6.15, "3.5"), ("Z_uw", -28.6, "3.5"), ("Z_uq", -6.15, "3.5"),
    ("M_uw", -10.6, "3.5"), ("M_uq", -3.93, "3.5"), ("N_uv", 10.6, "3.5"), ("N_ur", -3.93, "3.5"),
]


def test_every_table_value_is_present_with_its_source(params):
    for name, value, table in TABLES:
        assert getattr(params, name) == pytest.approx(value, rel=1e-12), name
        assert params.info[name].source == f"Table {table}", name
        assert params.info[name].unit, name


def test_every_parameter_has_unit_range_default_and_source(params):
    """The vehicle's parameter table: every entry carries unit, min, max, default and source,
    and its default lies inside its range."""
    assert set(params.info) == set(params.as_dict())
    for name, info in params.info.items():
        assert info.unit and info.source, name
        assert math.isfinite(info.min) and math.isfinite(info.max), name
        assert info.min <= info.default <= info.max, name
        assert info.default == getattr(params, name), name


def test_the_ranges_hold_the_physics_signs(params):
    """Added mass and the damping of a coefficient's own motion cannot be positive, the fins
    sit aft: the ranges say so (a sign slip in an edit is refused at load)."""
    for name in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot", "X_uu", "Y_vv",
                 "Z_ww", "K_pp", "M_qq", "N_rr", "x_fin"):
        assert params.info[name].max == 0.0, name
    for name in ("m", "W", "B", "I_x", "I_y", "I_z", "rho", "fin_max_rad", "thrust_tau_s"):
        assert params.info[name].min > 0.0, name
    with pytest.raises(ParamsError, match=r"M_qq: value 188 is outside \[-1000, 0\]"):
        params.replace(M_qq=188.0)


def test_values_absent_from_the_tables_are_explicit_and_explained(params):
    table_names = {n for n, _, _ in TABLES}
    for name in params.info:
        if name in table_names:
            continue
        info = params.info[name]
        assert info.source in ("assumed", "derived"), name
        assert len(info.note) > 10, f"{name} needs a note saying why"


def test_fin_relations_3_74_hold_to_table_rounding(params):
    p = params
    assert p.Y_uudr == -p.Z_uuds
    assert p.M_uuds == p.N_uudr
    assert p.M_uuds == pytest.approx(-p.x_fin * p.Z_uuds, abs=0.005 + 0.0005 * 9.64)
    assert p.N_uudr == pytest.approx(p.x_fin * p.Y_uudr, abs=0.005 + 0.0005 * 9.64)


def test_params_are_frozen(params):
    with pytest.raises(AttributeError):
        params.m = 1.0  # type: ignore[misc]


def test_replace_checks_its_arguments(params):
    assert params.replace(m=31.0).m == 31.0
    assert params.m == 30.5
    with pytest.raises(ParamsError, match="unknown"):
        params.replace(mass=31.0)
    with pytest.raises(ParamsError, match="finite"):
        params.replace(m=math.nan)


def _write_broken(tmp_path: Path, edit) -> Path:
    text = DEFAULT_PATH.read_text()
    out = tmp_path / "broken.toml"
    out.write_text(edit(text))
    return out


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: re.sub(r"^I_x  = \{[^}]*\}\n", "", t, flags=re.M),
         r"\[rigid_body\] I_x: missing"),
        (lambda t: t.replace("value = 0.177,", 'value = "0.177",'), r"I_x: value must be a number"),
        (lambda t: t.replace("value = 0.177,", "value = nan,"), r"I_x: value must be finite"),
        (lambda t: t.replace("value = 0.177,", "value = inf,"), r"I_x: value must be finite"),
        (lambda t: t.replace("[added_mass]\n", "[added_mass]\nX_vdot = { value = 0.0, "
                             "unit = \"kg\", source = \"x\" }\n"),
         r"\[added_mass\] unknown key 'X_vdot'"),
        (lambda t: t.replace("[lift]", "[lifts]"), r"unknown table \[lifts\]"),
        (lambda t: re.sub(r"X_uu = \{[^}]*\}", "X_uu = { value = -1.62 }", t),
         r"X_uu: missing field 'unit'"),
        (lambda t: t.replace("value = 30.5,", "value = -30.5,"),
         r"\] m: value -30.5 is outside \[1, 1000\] kg"),
        (lambda t: t.replace("value = 0.177,", "value = 2000.0,"), r"I_x: value 2000 is outside"),
        (lambda t: re.sub(r"(I_x .*?)min = 0.001,", r"\1min = 5000.0,", t),
         r"I_x: min 5000 > max 1000"),
        (lambda t: re.sub(r"(I_x .*?)max = 1000.0,", r'\1max = "big",', t),
         r"I_x: max must be a number"),
        (lambda t: re.sub(r"(X_uu .*?)min = -100.0, ", r"\1", t), r"X_uu: missing field 'min'"),
        (lambda t: t + "\n[[[", r"not valid TOML"),
    ],
)
def test_broken_files_fail_naming_the_key_and_the_file(tmp_path, edit, message):
    path = _write_broken(tmp_path, edit)
    with pytest.raises(ParamsError, match=message) as err:
        load_params(path)
    assert str(path) in str(err.value)


def test_missing_file_is_a_params_error(tmp_path):
    with pytest.raises(ParamsError, match="cannot read"):
        load_params(tmp_path / "nope.toml")


def test_groups_cover_the_file_exactly():
    doc = tomllib.loads(DEFAULT_PATH.read_text())
    for group, names in GROUPS.items():
        assert tuple(doc[group]) == names, group
    assert isinstance(load_params(), VehicleParams)
