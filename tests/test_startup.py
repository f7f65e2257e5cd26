"""What each process of a run imports at start-up (issue 15: the suite starts hundreds of them).

Read from ``sys.modules`` of a fresh interpreter, not timed: the plant-server and autopilot
shells, the CAN hub and ``hil``'s parser load no cantools, no python-can, no rerun and no
pymavlink's own dialects (each 0.1-0.7 s of CPU), and no MAVLink dialect unless the link or
a ground station speaks it; the CAN codec builds its frames from the
generated tables (cantools only for the reference path, then checked against them); a CAN link
loads no MAVLink dialect. The tables' agreement with cantools' reading of the DBC is tested
here too (the codec's behaviour itself: tests/test_protocol_*.py).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from protocol.can import dbc, tables
from protocol.can.codec import TorkCanCodec
from protocol.errors import DefinitionError
from protocol.generated import tork_can_fast

ROOT = Path(__file__).resolve().parents[1]
#: loaded at start-up by no process that does not use them
HEAVY = ("cantools", "can", "rerun", "pymavlink.mavutil", "pymavlink.dialects", "asyncio", "ssl")
MAVLINK = ("protocol.generated.mavlink_tork", "protocol.mavlink")


def _loaded_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys\n"
                          "print('\\n'.join(sorted(sys.modules)))"], capture_output=True,
                         text=True, check=True, cwd=ROOT, timeout=120)
    return set(out.stdout.split())


def _of(mods: set[str], roots: tuple[str, ...]) -> list[str]:
    return sorted(m for m in mods if any(m == r or m.startswith(r + ".") for r in roots))


def test_the_process_shells_load_no_cantools_can_rerun_or_pymavlink():
    mods = _loaded_after("import hil.processes.plant, hil.processes.autopilot\n"
                         "hil.processes.plant.build_parser()\n"
                         "hil.processes.autopilot.build_parser()")
    assert "hil.processes.plant" in mods and "plant_server.server" in mods
    assert "hil.gcs.args" in mods  # the flags, not the endpoint
    # the dialect only on --link mavlink or with a ground station
    assert _of(mods, HEAVY + MAVLINK + ("hil.gcs.endpoint", "autopilot.gcs.session")) == []


def test_the_hub_and_the_hil_parser_load_none_of_them():
    hub = _loaded_after("import hil.transports.canhub")
    assert "hil.transports.canhub_server" in hub
    assert _of(hub, HEAVY + MAVLINK + ("numpy",)) == []
    cli = _loaded_after("import hil.cli\nhil.cli.build_parser()")
    assert "hil.run" in cli
    assert _of(cli, HEAVY + MAVLINK) == []


def test_a_can_link_loads_python_can_and_no_mavlink_dialect():
    mods = _loaded_after(
        "import argparse\nfrom hil.processes.common import add_link_args, add_loop_args, "
        "open_link\nap = argparse.ArgumentParser(prog='x')\nadd_link_args(ap, 'peer')\n"
        "add_loop_args(ap)\nargs = ap.parse_args(['--can-interface', 'virtual', "
        "'--can-channel', 'startup-test'])\nlink, tr = open_link(args, 'plant')\n"
        "from protocol.messages import Depth\n"
        "assert link.codec.decode(*link.codec.encode(Depth(1.0), 0)).message == Depth(1.0)\n"
        "tr.close()")
    assert "can" in mods and "hil.transports.can_link" in mods  # what the CAN link runs on
    assert _of(mods, ("cantools", "rerun") + MAVLINK) == []


def test_the_codec_loads_cantools_for_the_reference_path_only():
    mods = _loaded_after("from protocol.can import default_codec\n"
                         "from protocol.messages import Depth\nc = default_codec()\n"
                         "assert c.decode(*c.encode(Depth(2.0), 3)).message == Depth(2.0)")
    assert _of(mods, ("cantools", "can")) == []
    mods = _loaded_after("from protocol.can import default_codec\n"
                         "from protocol.messages import Depth\nc = default_codec()\n"
                         "c.reference_encode(Depth(2.0), 3)")
    assert "cantools" in mods


def test_the_generated_tables_are_what_cantools_reads_from_the_dbc():
    _, frames = dbc.load()
    assert tork_can_fast.DBC_SHA256 == tables.sha256_of(dbc.DBC_PATH)
    mine = tables.current_frames(tork_can_fast, dbc.DBC_PATH)
    assert mine is not None
    assert [(f.info, f.signals) for f in mine] == [(f.info, f.signals) for f in frames]
    fast, ref = TorkCanCodec(), TorkCanCodec(fast=False)
    assert fast.frames == ref.frames
    assert fast.db.messages[0].name == ref.db.messages[0].name  # cantools on first use


def test_another_dbc_is_read_by_cantools(tmp_path):
    other = tmp_path / "tork.dbc"
    other.write_bytes(dbc.DBC_PATH.read_bytes() + b"\n")  # the same frames, other bytes
    assert tables.current_frames(tork_can_fast, other) is None
    codec = TorkCanCodec(other)
    assert codec._db is not None  # loaded at once
    assert codec.frames == TorkCanCodec().frames


def test_a_table_that_differs_from_the_dbc_is_refused_when_cantools_reads_it(monkeypatch):
    rows = dict(tork_can_fast.FRAMES)
    row = list(rows["NAV_Depth"])
    row[2] += 1  # the cycle time: not in the fast path's signature, only in the table
    rows["NAV_Depth"] = tuple(row)
    monkeypatch.setattr(tork_can_fast, "FRAMES", rows)
    codec = TorkCanCodec()
    assert codec.info("NAV_Depth").cycle_time_ms == row[2]
    with pytest.raises(DefinitionError, match="NAV_Depth.*tork_can_fast.py"):
        _ = codec.db
    bad = dict(rows, NAV_Depth=tuple(row[:6]) + ("Attitude",) + tuple(row[7:]))
    monkeypatch.setattr(tork_can_fast, "FRAMES", bad)
    with pytest.raises(DefinitionError, match="NAV_Depth"):
        TorkCanCodec()
