"""The package rule (ARCHITECTURE.md): protocol <- {plant_server, autopilot} <- hil.

Read from the source with ast (every import, at module level or inside a function, absolute
or relative), not from ``sys.modules``:

* ``protocol`` imports nothing of ours and no socket, subprocess, threading, select or signal
  (tests/test_protocol_layering.py checks its I/O more closely);
* ``plant_server`` and ``autopilot`` import, of ours, ``protocol`` and themselves only: never
  each other, never ``hil``;
* nothing but ``hil`` itself, ``tests`` and the build tools run as scripts (firmware_c/tools:
  they stand on top, as ``hil`` does) imports ``hil``.

And the I/O rule, read the same way: ``protocol``, ``plant_server`` and ``autopilot`` call no
``open()``, ``Path.read_text/read_bytes/write_text/write_bytes``, ``tomllib.load``, ``os.open``
or ``cantools``' ``load_file`` and import no ``time``, ``socket``, ``subprocess``,
``threading``, ``select``, ``signal`` or ``cffi``: they take text and mappings and return values
and text; files, clocks, sockets, processes and builds are ``hil``'s (``hil.files``,
``hil.cbinding``). The one exception, :data:`PACKAGE_DATA_READERS`: reading a package's own
shipped data, each reader saying so in its module docstring.

And, in a fresh interpreter: the plant's core loads no autopilot module and no ``hil``, the
process shells load no ``hil.orchestrate``.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
OURS = ("protocol", "plant_server", "autopilot", "hil", "firmware_c", "tests")
ALLOWED = {  # package -> the packages of ours it may import
    "protocol": {"protocol"},
    "plant_server": {"plant_server", "protocol"},
    "autopilot": {"autopilot", "protocol"},
}
PROTOCOL_NO_IO = {"socket", "subprocess", "threading", "select", "signal"}
PURE = ("protocol", "plant_server", "autopilot")
IO_IMPORTS = {"time", "socket", "subprocess", "threading", "select", "signal", "cffi"}
IO_METHODS = {"read_text", "read_bytes", "write_text", "write_bytes", "load_file"}
IO_FUNCTIONS = {("tomllib", "load"), ("os", "open"), ("io", "open")}
#: module -> the package data it reads (its docstring says so): the only file reads allowed
PACKAGE_DATA_READERS = {
    Path("protocol/can/dbc.py"): "tork.dbc",
    Path("protocol/can/tables.py"): "tork.dbc",  # its bytes, for the sha256 check
    Path("plant_server/params.py"): "data/remus100.toml",
    Path("autopilot/vehicle_model.py"): "data/remus100_design.toml",
}
#: vendored mavgen output (its file and log helpers import time): tests/test_protocol_layering
VENDORED = {Path("protocol/generated/mavlink_tork.py")}
HIL_IMPORTERS = {"hil", "tests", "firmware_c"}  # firmware_c: only its tools/ scripts


def _sources() -> list[Path]:
    out = []
    for top in OURS:
        for p in sorted((ROOT / top).rglob("*.py")):
            rel = p.relative_to(ROOT)
            if "__pycache__" in rel.parts or ".venv" in rel.parts:
                continue
            out.append(rel)
    return out


def _module_of(rel: Path) -> str:
    parts = list(rel.with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(source: str, module: str, is_package: bool = False) -> set[str]:
    """Every module ``source`` (the text of ``module``) imports, relative ones resolved."""
    out: set[str] = set()
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join([*base, node.module] if node.module else base)
            else:
                mod = node.module or ""
            if mod:
                out.add(mod)
            out |= {f"{mod}.{a.name}".lstrip(".") for a in node.names if a.name != "*"}
    return out


def violations(rel: Path, source: str) -> list[str]:
    """The arrows against the rule in file ``rel`` (relative to the repository)."""
    top = rel.parts[0]
    found = imports_of(source, _module_of(rel), rel.name == "__init__.py")
    roots = {m.split(".")[0] for m in found}
    bad = []
    if top in ALLOWED:
        bad += [f"imports {r}" for r in sorted(roots & set(OURS) - ALLOWED[top])]
    elif "hil" in roots and top not in HIL_IMPORTERS:
        bad.append("imports hil")
    if top == "protocol":
        bad += [f"imports {r} (I/O)" for r in sorted(roots & PROTOCOL_NO_IO)]
    if top == "firmware_c" and "hil" in roots and rel.parts[:2] != ("firmware_c", "tools"):
        bad.append("imports hil (only firmware_c/tools scripts may)")
    return bad


def io_uses(source: str) -> list[str]:
    """Each file, clock, socket, process or build use of ``source`` the I/O rule forbids."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [f"imports {a.name}" for a in node.names
                    if a.name.split(".")[0] in IO_IMPORTS]
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            if node.module.split(".")[0] in IO_IMPORTS:
                out.append(f"imports {node.module}")
        elif isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Name) and f.id == "open":
                out.append(f"line {node.lineno}: open()")
            elif isinstance(f, ast.Attribute) and f.attr in IO_METHODS:
                out.append(f"line {node.lineno}: .{f.attr}()")
            elif (isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name)
                  and (f.value.id, f.attr) in IO_FUNCTIONS):
                out.append(f"line {node.lineno}: {f.value.id}.{f.attr}()")
    return out


SOURCES = _sources()


@pytest.mark.parametrize("rel", [p for p in SOURCES if p.parts[0] in ALLOWED or
                                 p.parts[0] == "firmware_c"], ids=str)
def test_no_import_points_against_the_rule(rel):
    assert violations(rel, (ROOT / rel).read_text(encoding="utf-8")) == []


@pytest.mark.parametrize("rel", [p for p in SOURCES if p.parts[0] in PURE
                                 and p not in VENDORED], ids=str)
def test_the_pure_packages_do_no_io(rel):
    uses = io_uses((ROOT / rel).read_text(encoding="utf-8"))
    if rel in PACKAGE_DATA_READERS:  # file reads only, of its own data
        uses = [u for u in uses
                if not u.endswith((".read_text()", ".read_bytes()", ".load_file()"))]
    assert uses == []


@pytest.mark.parametrize("rel", sorted(PACKAGE_DATA_READERS), ids=str)
def test_each_package_data_reader_reads_its_data_and_says_so(rel):
    source = (ROOT / rel).read_text(encoding="utf-8")
    assert io_uses(source), "reads nothing: take it off PACKAGE_DATA_READERS"
    assert (ROOT / rel).parent.joinpath(PACKAGE_DATA_READERS[rel]).is_file()
    doc = ast.get_docstring(ast.parse(source)) or ""
    assert "package's own data" in doc and PACKAGE_DATA_READERS[rel].split("/")[-1] in doc


def test_the_io_scan_catches_each_kind_of_use():
    assert io_uses("import time\nfrom socket import socket\nimport cffi\n") == [
        "imports time", "imports socket", "imports cffi"]
    assert io_uses("def f(p):\n    return open(p)\n") == ["line 2: open()"]
    assert io_uses("x = p.read_text()\np.write_bytes(b'')\n") == [
        "line 1: .read_text()", "line 2: .write_bytes()"]
    assert io_uses("import tomllib\ntomllib.load(f)\ntomllib.loads(s)\n") == [
        "line 2: tomllib.load()"]
    assert io_uses("import math, tomllib\nmath.sin(1.0)\n") == []


def test_the_scan_sees_every_package_and_catches_each_kind_of_arrow():
    tops = {p.parts[0] for p in SOURCES}
    assert {"protocol", "plant_server", "autopilot", "hil", "tests"} <= tops
    assert Path("plant_server/server.py") in SOURCES and Path("protocol/kinds.py") in SOURCES
    p, a, k = Path("plant_server/x.py"), Path("autopilot/sub/y.py"), Path("protocol/z.py")
    assert violations(p, "def f():\n    from autopilot.core import Autopilot\n") == [
        "imports autopilot"]
    assert violations(a, "import hil.faults\n") == ["imports hil"]
    assert violations(a, "from ... import hil\n") == ["imports hil"]
    assert violations(a, "import plant_server.model as m\n") == ["imports plant_server"]
    assert violations(a, "from .. import node\nfrom protocol import kinds\n") == []
    assert violations(k, "import socket\nfrom protocol.kinds import KINDS\n") == [
        "imports socket (I/O)"]
    assert violations(Path("hil/x.py"), "import socket, autopilot, plant_server\n") == []
    assert violations(Path("firmware_c/tools/t.py"), "from hil.pil import frame\n") == []
    assert imports_of("from . import a\nfrom .b import c", "hil.pkg", True) == {
        "hil.pkg", "hil.pkg.a", "hil.pkg.b", "hil.pkg.b.c"}


def _loaded_after(code: str) -> list[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys\n"
                          "print('\\n'.join(sorted(sys.modules)))"], capture_output=True,
                         text=True, check=True, cwd=ROOT, timeout=120)
    return out.stdout.split()


def test_the_plant_core_loads_no_autopilot_and_no_hil():
    mods = _loaded_after("import plant_server.server")
    assert "plant_server.server" in mods
    assert [m for m in mods if m.split(".")[0] in ("autopilot", "hil")] == []


def test_the_process_shells_load_no_orchestration():
    mods = _loaded_after("import hil.processes.plant, hil.processes.autopilot\n"
                         "hil.processes.plant.build_parser()\n"
                         "hil.processes.autopilot.build_parser()")
    assert "hil.processes.autopilot" in mods and "hil.processes.plant" in mods
    assert [m for m in mods if m.startswith(("hil.orchestrat", "hil.run", "hil.cli"))] == []
    ap = _loaded_after("import hil.processes.autopilot")  # the plant: not even through hil
    assert [m for m in ap if m.split(".")[0] == "plant_server"] == []
