"""The package rule (ARCHITECTURE.md): protocol <- {plant_server, autopilot} <- hil.

Read from the source with ast (every import, at module level or inside a function, absolute
or relative), not from ``sys.modules``:

* ``protocol`` imports nothing of ours and no socket, subprocess, threading, select or signal
  (tests/test_protocol_layering.py checks its I/O more closely);
* ``plant_server`` and ``autopilot`` import, of ours, ``protocol`` and themselves only: never
  each other, never ``hil``;
* nothing but ``hil`` itself, ``tests`` and the build tools run as scripts (firmware_c/tools:
  they stand on top, as ``hil`` does) imports ``hil``.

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


SOURCES = _sources()


@pytest.mark.parametrize("rel", [p for p in SOURCES if p.parts[0] in ALLOWED or
                                 p.parts[0] == "firmware_c"], ids=str)
def test_no_import_points_against_the_rule(rel):
    assert violations(rel, (ROOT / rel).read_text(encoding="utf-8")) == []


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
