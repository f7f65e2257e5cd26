"""The parameter table (autopilot.config.parameters(): autopilot/specs.py, autopilot/config.py):
complete metadata, names a ground station accepts, one validation with errors naming key and
file, designed once, carried to C unchanged where it says so, and documents that are current."""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import fields, replace
from pathlib import Path

import pytest

from autopilot import design, registry
from autopilot.config import AutopilotConfig, ConfigError, parameters
from autopilot.specs import DepthCascadedSpec, DepthSwitchedSpec
from autopilot.vehicle_model import load_design_model
from hil import cbinding as cb
from hil import generated, param_docs
from hil.files import load_autopilot_config
from hil.scenario import dump_scenario, load_scenario

ROOT = Path(__file__).resolve().parents[1]
TABLE_7_2 = ROOT / "hil" / "scenarios" / "table_7_2.toml"
SCENARIOS = sorted((ROOT / "hil" / "scenarios").glob("*.toml"))
PARAMS = parameters()
FLOATS = [p for p in PARAMS if p.type == "float"]
#: a key's unit suffix -> the unit it promises (STYLE.md habit 5)
SUFFIX_UNITS = {"_deg_s": "deg/s", "_deg": "deg", "_m_s2": "m/s^2", "_m_s": "m/s", "_m": "m",
                "_s": "s", "_hz": "Hz", "_rad": "rad", "_percent": "%"}


def test_every_parameter_carries_all_its_metadata():
    assert len(PARAMS) == 43  # with the four envelope failsafe parameters (FS_*)
    for p in PARAMS:
        assert p.key and p.name and p.source and p.description, p
        assert isinstance(p.unit, str) and isinstance(p.in_flight, bool), p
        assert p.type in ("float", "bool", "choice"), p
        if p.type == "float":
            assert math.isfinite(p.min) and math.isfinite(p.max) and p.min < p.max, p.key
            assert p.min <= p.default <= p.max, p.key
            assert isinstance(p.default, float), p.key
        elif p.type == "choice":
            assert p.default in p.choices and p.min is None and p.max is None, p.key
        else:
            assert isinstance(p.default, bool), p.key


def test_ground_station_names_are_unique_and_fit_param_id():
    names = [p.name for p in PARAMS]
    assert len(set(names)) == len(names)
    for n in names:
        assert re.fullmatch(r"[A-Z][A-Z0-9_]{0,15}", n), n  # MAVLink param_id: 16 chars
    assert len({p.key for p in PARAMS}) == len(PARAMS)


def test_the_table_is_every_field_of_the_configuration():
    """No field without metadata, no metadata without a field: the dataclasses are the table."""
    keys = {p.key for p in PARAMS}
    top = {f.name for f in fields(AutopilotConfig) if "param" in f.metadata}
    assert {k for k in keys if "." not in k} == top
    for c in registry.CONTROLLERS:
        assert {f"{c.unit}.{f.name}" for f in fields(c.spec)} == {
            k for k in keys if k.startswith(f"{c.unit}.")}
    assert len(top) + sum(len(fields(c.spec)) for c in registry.CONTROLLERS) == len(PARAMS)


@pytest.mark.parametrize("p", FLOATS, ids=lambda p: p.key)
def test_a_key_s_unit_suffix_is_its_unit(p):
    leaf = p.key.rpartition(".")[2]
    for suffix, unit in SUFFIX_UNITS.items():
        if leaf.lower().endswith(suffix):
            assert p.unit == unit, p.key
            break
    assert (p.si == "deg") == (p.unit in ("deg", "deg/s")), p.key


def test_every_scenario_s_value_is_inside_the_table_and_the_defaults_are_what_is_flown():
    """Every shipped scenario loads; peak_time_s's default is now the 1.2 s every scenario sets
    (the thesis's 0.7 s limit-cycles against the fin servo, docs/reproduction.md)."""
    for path in SCENARIOS:
        doc = tomllib.loads(path.read_text())
        load_autopilot_config(path)
        assert doc["autopilot"]["depth_cascaded"]["peak_time_s"] == 1.2, path
    assert DepthCascadedSpec().peak_time_s == 1.2
    default = AutopilotConfig()
    assert default == load_autopilot_config(TABLE_7_2)[0]  # table_7_2 states the defaults


def _scenario_with(tmp_path: Path, key: str, value) -> Path:
    """table_7_2.toml with ``[autopilot] key`` (dotted: its subtable) set to ``value``."""
    head, _, leaf = key.rpartition(".")
    text = TABLE_7_2.read_text()
    section = f"[autopilot.{head}]" if head else "[autopilot]"
    assert section in text
    literal = json.dumps(value) if isinstance(value, str | bool) else repr(value)
    lines, out, inside = text.splitlines(), [], False
    for line in lines:
        if line.startswith("["):
            inside = line.split("#")[0].strip() == section
        if inside and re.match(rf"{leaf}\s*=", line):
            continue  # drop the file's own line for this key
        out.append(line)
        if line.split("#")[0].strip() == section:
            out.append(f"{leaf} = {literal}")
    path = tmp_path / "bad.toml"
    path.write_text("\n".join(out) + "\n")
    return path


@pytest.mark.parametrize("p", FLOATS, ids=lambda p: p.key)
def test_out_of_range_values_are_refused_naming_key_and_file(p, tmp_path):
    for bad in (p.min - 1.0 - abs(p.min), p.max + 1.0 + abs(p.max)):
        path = _scenario_with(tmp_path, p.key, bad)
        with pytest.raises(ConfigError, match=rf"autopilot\.{re.escape(p.key)}: must be in") as e:
            load_autopilot_config(path)
        assert str(path) in str(e.value)
    for bound in (p.min, p.max):  # the range is inclusive (a cross constraint may still bite)
        try:
            load_autopilot_config(_scenario_with(tmp_path, p.key, bound))
        except ConfigError as exc:
            assert "must be in" not in str(exc) and ("(5.21)" in str(exc) or "mu~" in str(exc))


@pytest.mark.parametrize(("key", "value", "message"), [
    ("rate_hz", "fast", r"autopilot.rate_hz: must be a number"),
    ("rate_hz", True, r"autopilot.rate_hz: must be a number"),
    ("depth_switched.mu1", math.nan, r"autopilot.depth_switched.mu1: must be finite"),
    ("depth_switched.schedule", 1, r"autopilot.depth_switched.schedule: must be true or false"),
    ("depth", "pid", r"autopilot.depth: must be one of \('switched', 'cascaded_pid'\)"),
    ("design_model", "fig", r"autopilot.design_model: must be one of"),
    ("depth_switched.mu2", 0.5, r"autopilot.depth_switched: mu = \(0.4, 0.5, 2.0\) violates "
                                r"\(5.21\)"),
    ("depth_switched.mu1_t", 0.1, r"autopilot.depth_switched: mu~ = \(0.1, 2.0\)"),
    ("heading_sims.bogus", 1.0, r"\[autopilot.heading_sims\] unknown key 'bogus'"),
    ("bogus", 1.0, r"\[autopilot\] unknown key 'bogus'"),
])
def test_wrong_types_unknown_keys_and_cross_constraints_name_key_and_file(key, value, message,
                                                                           tmp_path):
    path = _scenario_with(tmp_path, key, value)
    with pytest.raises(ConfigError, match=message) as e:
        load_autopilot_config(path)
    assert str(e.value).startswith(f"{path}: ")


def test_replace_is_checked_like_a_file():
    cfg = AutopilotConfig()
    with pytest.raises(ConfigError, match=r"autopilot.depth_switched: .*\(5.21\)"):
        replace(cfg.depth_switched, mu1=0.3, mu2=0.5, mu3=1.0)
    with pytest.raises(ConfigError, match=r"autopilot.rate_hz: must be in \[1, 1000\] Hz"):
        replace(cfg, rate_hz=5000.0)
    with pytest.raises(ConfigError, match="autopilot.heading: must be one of"):
        cfg.with_choices(heading="pid")
    assert replace(cfg, rate_hz=150).rate_hz == 150.0  # ints become floats
    with pytest.raises(ConfigError, match="autopilot.depth_switched: must be a "
                                          "DepthSwitchedSpec"):
        replace(cfg, depth_switched=DepthCascadedSpec())


def test_the_cross_constraint_lives_with_the_design_and_is_the_same_check():
    with pytest.raises(ValueError, match="5.21"):
        design.check_switched_mu(0.3, 0.5, 1.0)
    with pytest.raises(ConfigError, match="5.21"):
        DepthSwitchedSpec(mu1=0.3, mu2=0.5, mu3=1.0)
    DepthSwitchedSpec(mu1=0.5, mu2=1.0, mu3=1.0)  # 0.5 - 0.25 > 0, 0.5 - 0.125 - 0.25 > 0


def test_gains_are_designed_once(monkeypatch):
    """Autopilot designs its four selected units once each; CAutopilot every unit once (the
    C struct carries them all): no second design for the reference units."""
    from autopilot import Autopilot

    calls: dict[str, int] = {}
    for name in ("surge_fl_params", "surge_p_params", "roll_params", "depth_switched_params",
                 "depth_cascaded_params", "heading_sims_params", "heading_cascaded_params"):
        real = getattr(design, name)

        def counted(*a, _real=real, _name=name, **k):
            calls[_name] = calls.get(_name, 0) + 1
            return _real(*a, **k)

        monkeypatch.setattr(design, name, counted)
    cfg, schedule = load_autopilot_config(TABLE_7_2)
    Autopilot(cfg, schedule)
    assert calls == {"surge_fl_params": 1, "roll_params": 1, "depth_switched_params": 1,
                     "heading_sims_params": 1}
    calls.clear()
    cap = cb.CAutopilot(cfg, schedule, "c-double")
    assert set(calls) == {c.design.__name__.lstrip("_") + "_params"
                          for c in registry.CONTROLLERS}
    assert set(calls.values()) == {1}
    assert {k: u.name for k, u in cap.units.items()} == {
        "surge": "surge_fl", "roll": "roll_backstepping", "depth": "depth_switched",
        "heading": "heading_sims"}


@pytest.mark.parametrize("p", [p for p in FLOATS if p.c_field], ids=lambda p: p.key)
def test_c_field_carries_the_value_unchanged_and_c_checks_its_range(p):
    """What the table says the C struct carries unchanged is there, as si(value), after the
    design; ap_params_check refuses it just outside the generated range and names it."""
    cfg, schedule = load_autopilot_config(TABLE_7_2)
    mid = 0.5 * (p.min + p.max) if p.key != "design_speed_m_s" else 1.54
    head, _, leaf = p.key.rpartition(".")
    if head:
        spec = next(c.spec for c in registry.CONTROLLERS if c.unit == head)
        try:
            cfg = replace(cfg, **{f: replace(getattr(cfg, f), **{leaf: mid})
                                  for f in (cfg_field(cfg, spec),)})
        except ConfigError:
            pytest.skip(f"{p.key} = {mid} breaks a cross constraint")
    else:
        cfg = replace(cfg, **{leaf: mid})
    cap = cb.CAutopilot(cfg, schedule, "c-double")
    obj = cap.params
    for part in p.c_field.split("."):
        obj = getattr(obj, part)
    assert obj == p.to_si(mid), p.c_field
    lib = cap.lib
    assert lib.ap_params_out_of_range(cap.params) == -1
    lo, hi = p.si_range()
    setattr_path(cap.params, p.c_field, hi + 0.5 * (hi - lo) + 1.0)
    assert lib.ap_params_check(cap.params) == lib.AP_ERR_RANGE
    assert PARAMS[lib.ap_params_out_of_range(cap.params)] == p
    setattr_path(cap.params, p.c_field, math.nan)
    assert PARAMS[lib.ap_params_out_of_range(cap.params)] == p


def cfg_field(cfg: AutopilotConfig, spec: type) -> str:
    return next(f.name for f in fields(cfg) if f.metadata.get("spec") is spec)


def setattr_path(obj, path: str, value: float) -> None:
    *parents, leaf = path.split(".")
    for part in parents:
        obj = getattr(obj, part)
    setattr(obj, leaf, value)


def test_every_si_range_fits_q16_16():
    for p in FLOATS:
        lo, hi = p.si_range()
        assert abs(lo) < 32768 and abs(hi) < 32768, p.key
        if p.c_field and lo != 0.0:
            assert abs(lo) * 65536 >= 64, p.key  # a min that Q16.16 resolves to 1.5 %


def test_the_generated_header_holds_the_table_s_ranges_and_the_registry_s_values():
    text = (ROOT / "firmware_c" / "generated" / "ap_registry.h").read_text()
    defines = dict(re.findall(r"^#define (AP_\w+) (\S+)", text, flags=re.M))
    for c in registry.CONTROLLERS:
        assert int(defines[c.c_name]) == c.c_value
    assert int(defines["AP_PARAM_COUNT"]) == len(PARAMS)
    checked = [(i, p) for i, p in enumerate(PARAMS) if p.c_field and p.type == "float"]
    assert defines["AP_PARAM_CHECKED"] == f"{len(checked)}U"
    for i, p in checked:
        lo, hi = p.si_range()
        assert int(defines[f"AP_PARAM_{p.name}"]) == i
        assert defines[f"AP_PARAM_{p.name}_MIN"] == f"AP_C({lo!r})"
        assert defines[f"AP_PARAM_{p.name}_MAX"] == f"AP_C({hi!r})"


def test_the_generated_documents_are_current():
    stale = generated.stale_files(["c-registry", "parameters"])
    assert not stale, "\n".join(line for s in stale for line in s.report())


def test_parameters_json_is_the_table_in_px4_s_shape():
    doc = json.loads(param_docs.JSON_PATH.read_text())
    assert doc["version"] == 1 and doc["scope"] == "Firmware"
    entries = doc["parameters"]
    assert [e["name"] for e in entries] == [p.name for p in PARAMS]
    for e, p in zip(entries, PARAMS):
        assert e["type"] in ("Float", "Int32")
        for k in ("default", "group", "shortDesc", "longDesc", "units", "min", "max",
                  "scenarioKey", "source", "setWhileArmed"):
            assert k in e, (p.name, k)
        assert e["min"] <= e["default"] <= e["max"], p.name
        assert e["scenarioKey"] == p.key and e["setWhileArmed"] == p.in_flight
        if p.type == "choice":
            assert [v["description"] for v in e["values"]] == list(p.choices)
            assert e["default"] == p.choices.index(p.default)
    depth = next(e for e in entries if e["name"] == "DEPTH_CTRL")
    assert depth["values"] == [{"value": c.c_value, "description": c.name}
                               for c in registry.on_axis("depth")]


def test_the_docs_table_lists_every_parameter_with_range_default_and_source():
    text = param_docs.DOC_PATH.read_text()
    for p in PARAMS:
        (row,) = [line for line in text.splitlines() if line.startswith(f"| `{p.name}` |")]
        assert f"`{p.key}`" in row and p.source.replace("|", "\\|") in row
    from plant_server.params import default_params

    for name, info in default_params().info.items():
        assert any(line.startswith(f"| `{name}` |") and info.source in line
                   for line in text.splitlines()), name


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
@pytest.mark.parametrize("depth", registry.choices("depth"))
def test_the_effective_scenario_is_the_specs_and_loads_back_equal(path, depth, tmp_path):
    """What the orchestrator hands the children: every table key (specs, never gains), read
    back through the same single validation to an equal scenario."""
    sc = load_scenario(path).with_controllers(depth=depth, surge="p")
    text = dump_scenario(sc)
    out = tmp_path / "scenario.toml"
    out.write_text(text)
    back = load_scenario(out)
    assert replace(back, path=sc.path) == sc
    doc = tomllib.loads(text)["autopilot"]
    flat = {k for k, v in doc.items() if not isinstance(v, dict)} | {
        f"{t}.{k}" for t, v in doc.items() if isinstance(v, dict) for k in v}
    assert flat == {p.key for p in PARAMS}
    for p in PARAMS:
        assert f"# {p.name}" in text


def test_the_design_model_speed_is_what_the_c_struct_says_it_carries():
    cfg, _ = load_autopilot_config(TABLE_7_2)
    model = load_design_model(cfg.design_model, cfg.design_speed_m_s)
    assert registry.design_all(cfg, model)["depth_switched"].u0 == cfg.design_speed_m_s
