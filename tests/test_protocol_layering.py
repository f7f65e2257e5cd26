"""protocol/ is the lowest layer: its modules (read as source, with ast) import nothing of the
project's other packages and do no I/O of their own (no files, sockets, clocks, processes,
printing or exec); reading its own DBC and XML at load goes through cantools and the
generated dialect, and protocol.can.tables reads the DBC's bytes for their sha256 (the check
that the generated frame tables come from it)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import protocol

ROOT = Path(protocol.__file__).resolve().parent
OURS = {"autopilot", "plant_server", "hil", "firmware_c", "tests"}
IO_MODULES = {"os", "socket", "subprocess", "time", "threading", "multiprocessing",
              "shutil", "tempfile", "select", "selectors", "signal", "asyncio", "sys"}
# (io is allowed: the encoder hands pymavlink an in-memory io.BytesIO)
IO_CALLS = {"open", "print", "exec", "eval", "compile", "input", "__import__"}
IO_METHODS = {"read_text", "write_text", "read_bytes", "write_bytes", "open", "mkdir", "unlink"}
#: the one read allowed outside cantools: the DBC's bytes, hashed (protocol.can.tables)
ALLOWED_METHODS = {"can/tables.py": {"read_bytes"}}
# the mavgen output is vendored code (it imports os, sys, time for its file and log helpers)
MODULES = sorted(p for p in ROOT.rglob("*.py") if p.name != "mavlink_tork.py")


def _imports(tree: ast.AST) -> set[str]:
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module)
    return out


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_point_down_and_nothing_does_io(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    roots = {m.split(".")[0] for m in _imports(tree)}
    assert not roots & OURS, roots & OURS
    assert not roots & IO_MODULES, roots & IO_MODULES
    calls = {n.func.id for n in ast.walk(tree)
             if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
    methods = {n.func.attr for n in ast.walk(tree)
               if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute)}
    assert not calls & IO_CALLS, calls & IO_CALLS
    allowed = ALLOWED_METHODS.get(str(path.relative_to(ROOT)), set())
    assert not methods & (IO_METHODS - allowed), methods & IO_METHODS


def test_the_scan_sees_the_package_and_would_catch_an_arrow():
    names = {str(p.relative_to(ROOT)) for p in MODULES}
    assert {"kinds.py", "can/codec.py", "mavlink/link.py", "generated/tork_can_fast.py"} <= names
    assert _imports(ast.parse("from hil.protocol_tools import cbuild\nimport os.path")) == {
        "hil.protocol_tools", "os.path"}
