"""firmware_c/generated/ap_defaults_table_7_2.[ch]: the target's params, designed in Python.

They are current (regenerated from hil/scenarios/table_7_2.toml they are the same text), and
compiled in each variant they are byte for byte the ap_params_t the binding fills from the
Python design for the same scenario."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "firmware_c" / "tools"))

import gen_defaults  # noqa: E402

from hil import cbinding as cb  # noqa: E402
from hil import generated  # noqa: E402
from hil.files import load_autopilot_config  # noqa: E402


def test_generated_defaults_are_current():
    """Run `.venv/bin/python firmware_c/tools/gen_defaults.py` after a design change (the
    comparison is hil.generated's, as in `make check-generated`)."""
    stale = generated.stale_files(["c-defaults"])
    assert not stale, "\n".join(line for s in stale for line in s.report())
    assert gen_defaults.main(["--check"]) == 0


@pytest.mark.parametrize("variant", list(cb.VARIANTS))
def test_defaults_are_what_the_binding_fills(variant):
    cfg, schedule = load_autopilot_config(gen_defaults.SCENARIO)
    ap = cb.CAutopilot(cfg, schedule, variant)
    generated = ap.ffi.new("ap_params_t *", getattr(ap.lib, cb.DEFAULTS))
    assert bytes(ap.ffi.buffer(generated)) == bytes(ap.ffi.buffer(ap.params))
    assert ap.lib.ap_params_check(generated) == ap.lib.AP_OK


def test_a_changed_design_shows_as_stale(tmp_path):
    """Negative control: another spec gives another file."""
    text = gen_defaults.SCENARIO.read_text().replace("omega_n = 0.5", "omega_n = 0.6")
    other = tmp_path / "table_7_2.toml"
    other.write_text(text)
    gen_defaults.ROOT = tmp_path  # relative path in the banner
    try:
        _, source = gen_defaults.render(other)
    finally:
        gen_defaults.ROOT = ROOT
    assert source != gen_defaults.render()[1]
    assert "K_i_u = AP_C(0.36)" in source
