"""autopilot/registry.py is the one list of controllers, and Mode / FailsafeCause have one
definition: no other module (Python, read with ast; C, outside firmware_c/generated) lists
the choices, their codes, or the modes and causes again. The readers of the registry (the
scenario parser, hil run, acceptance overrides, the units, the binding) follow it."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from autopilot import registry
from autopilot.config import parameters

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("autopilot", "plant_server", "protocol", "hil", "firmware_c")
PY_FILES = sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")
                  if "generated" not in p.parts and p.name != "mavlink_tork.py")
C_FILES = sorted(p for p in (ROOT / "firmware_c").rglob("*.[ch]") if "generated" not in p.parts)
OWNER = ROOT / "autopilot" / "registry.py"


def _choice_lists(tree: ast.AST) -> list[tuple[int, tuple[str, ...]]]:
    """(line, strings) of every tuple, list or set literal, and dict literal's keys, holding
    two or more controller names of one axis."""
    axes = [set(registry.choices(a)) for a in registry.AXES]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Tuple | ast.List | ast.Set):
            elts = node.elts
        elif isinstance(node, ast.Dict):
            elts = [k for k in node.keys if k is not None]
        else:
            continue
        names = tuple(e.value for e in elts if isinstance(e, ast.Constant)
                      and isinstance(e.value, str))
        if any(len(set(names) & axis) >= 2 for axis in axes):
            found.append((node.lineno, names))
    return found


def _enum_copies(tree: ast.AST) -> list[tuple[int, str]]:
    """Classes with the members of the protocol's ApMode or FailsafeCause."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef):
            members = {t.id for s in node.body if isinstance(s, ast.Assign)
                       for t in s.targets if isinstance(t, ast.Name)}
            if {"INIT", "RUNNING", "FAILSAFE"} <= members or {
                    "SENSOR_TIMEOUT", "SENSOR_INVALID"} <= members:
                out.append((node.lineno, node.name))
    return out


@pytest.mark.parametrize("path", PY_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_but_the_registry_lists_the_controller_choices(path):
    if path == OWNER:
        return
    tree = ast.parse(path.read_text(encoding="utf-8"))
    assert not _choice_lists(tree), _choice_lists(tree)


@pytest.mark.parametrize("path", PY_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_mode_and_failsafe_cause_are_defined_once(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    copies = _enum_copies(tree)
    if path == ROOT / "protocol" / "messages.py":
        assert [name for _, name in copies] == ["ApMode", "FailsafeCause"]
    else:
        assert not copies, copies


@pytest.mark.parametrize("path", C_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_hand_written_c_defines_selectors_modes_or_causes(path):
    assert not _c_copies(path.read_text(encoding="utf-8")), path


def _c_copies(text: str) -> set[str]:
    """Selector, mode and cause defines, and an ap_params_t typedef, in C text."""
    defines = set(re.findall(r"^#define (AP_\w+)", text, flags=re.M))
    out = defines & {c.c_name for c in registry.CONTROLLERS}
    out |= {d for d in defines if d.startswith(("AP_MODE_", "AP_FAILSAFE_"))}
    return out | ({"ap_params_t"} if "} ap_params_t;" in text else set())


def test_the_scan_would_catch_the_old_copies():
    """Negative control: the lines this step removed are found."""
    old = ('SURGE = ("feedback_linearization", "p")\nDEPTH = ("switched", "cascaded_pid")\n'
           'CHOICE_CODES = {"heading": {"sims": 0, "cascaded": 1}}\n'
           'class Mode(IntEnum):\n    INIT = 0\n    RUNNING = 1\n    FAILSAFE = 2\n')
    tree = ast.parse(old)
    assert [line for line, _ in _choice_lists(tree)] == [1, 2, 3]
    assert _enum_copies(tree) == [(4, "Mode")]
    assert _c_copies("#define AP_SURGE_P 1\n#define AP_MODE_INIT 0\n#define AP_SURGE_H\n"
                     "typedef struct {\n    int32_t surge;\n} ap_params_t;\n") == {
        "AP_SURGE_P", "AP_MODE_INIT", "ap_params_t"}
    assert len(PY_FILES) > 100 and OWNER in PY_FILES


def test_each_axis_has_a_default_and_distinct_codes_units_and_fields():
    for axis in registry.AXES:
        cs = registry.on_axis(axis)
        assert cs and len({c.c_value for c in cs}) == len(cs)
        assert registry.choices(axis)[0] == next(p.default for p in parameters() if p.key == axis)
    assert len({c.unit for c in registry.CONTROLLERS}) == len(registry.CONTROLLERS)
    assert registry.selector_axes() == ("surge", "depth", "heading")
    with pytest.raises(ValueError, match="one of \\('switched', 'cascaded_pid'\\)"):
        registry.get("depth", "pid")


@pytest.mark.parametrize("c", registry.CONTROLLERS, ids=lambda c: c.unit)
def test_each_entry_is_a_unit_with_its_spec_design_and_c_twin(c):
    from autopilot.config import AutopilotConfig
    from autopilot.vehicle_model import load_design_model

    model = load_design_model("tables", 1.54)
    params = c.design(model, AutopilotConfig().spec_for(c.spec))
    assert isinstance(params, c.params)
    state = c.init(params)
    assert isinstance(state, c.state)
    assert c.step.__module__ == c.init.__module__ == c.reset.__module__
    assert (ROOT / "firmware_c" / "src" / "control" / f"ap_{c.module}.h").exists()
    header = (ROOT / "firmware_c" / "src" / "control" / f"ap_{c.module}.h").read_text()
    assert f"}} ap_{c.c_field}_params_t;" in header and f"ap_{c.c_field}_step(" in header


def test_the_readers_follow_the_registry():
    from hil.cli import build_parser
    from hil.scenario import load_scenario

    run = next(a for a in build_parser()._subparsers._group_actions[0].choices["run"]._actions
               if a.dest == "depth")
    assert tuple(run.choices) == registry.choices("depth")
    sc = load_scenario(ROOT / "hil" / "scenarios" / "table_7_2.toml")
    for c in registry.CONTROLLERS:
        picked = sc.with_controllers(**{c.axis: c.name})
        assert picked.controller_names()[c.axis] == c.name
    assert {"surge_p", "depth_cascaded_pid", "heading_cascaded"} <= set(sc.acceptance_when)
    assert set(sc.acceptance_when) <= set(registry.acceptance_keys())


def test_an_unknown_acceptance_override_names_the_registry_s_keys(tmp_path):
    from autopilot.config import ConfigError
    from hil.scenario import load_scenario

    text = (ROOT / "hil" / "scenarios" / "table_7_2.toml").read_text().replace(
        "[acceptance.when.depth_cascaded_pid]", "[acceptance.when.depth_pid]")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=r"acceptance.when.depth_pid\]: unknown controller "
                                          r"\(one of .*'depth_cascaded_pid'"):
        load_scenario(path)
