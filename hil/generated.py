"""Every committed generated file, regenerated and compared: ``make check-generated``.

    python -m hil.generated --check          # regenerate into a temporary folder; exit 1 if stale
    python -m hil.generated --write          # bring the committed files up to date
    python -m hil.generated --check --only vectors,docs --out DIR   # some of them; keep the copies

The generators, in dependency order (each reads the committed files before it, so ``--write``
runs them in this order and ``--check`` compares each against its committed inputs):

    design-model  autopilot/data/remus100_design.toml        hil/design_model.py
    c-registry    firmware_c/generated/ap_registry.[ch]      firmware_c/tools/gen_registry.py
    parameters    autopilot/data/parameters.json, docs/parameters.md   hil/param_docs.py
    c-defaults    firmware_c/generated/ap_defaults_*.[ch]    firmware_c/tools/gen_defaults.py
    vectors       tests/vectors/*.txt, *.f64                 firmware_c/tools/gen_vectors.py
    docs          docs/reproduction.md, the sections between the GENERATED markers
                                                             hil/reports/reproduce.py, compare.py
    protocol      protocol/generated/ (the whole folder)     the protocol code generator

A stale file is named with its generator and the command that rewrites it, with the first
lines of a text diff, or for the float64 vectors the count of values that differ and the
largest difference. Everything these generators compute is meant to be the same to the bit on
every CPU (docs/numerics.md); ``tests/test_generated.py`` runs the check under several OpenBLAS
kernels.
"""

from __future__ import annotations

import argparse
import contextlib
import difflib
import importlib
import importlib.util
import io
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TOOLS = ROOT / "firmware_c" / "tools"


def _tool(name: str):
    """A script of firmware_c/tools/ as a module."""
    if str(TOOLS) not in sys.path:
        sys.path.insert(0, str(TOOLS))
    return importlib.import_module(name)


def _rel(path: Path) -> str:
    return str(Path(path).resolve().relative_to(ROOT))


# --- the generators: each returns {path relative to ROOT: content} --------------------------

def _design_model() -> dict[str, bytes]:
    from hil.design_model import DESIGN_PATH, build_design_toml

    return {_rel(DESIGN_PATH): build_design_toml().encode()}


def _c_registry() -> dict[str, bytes]:
    gr = _tool("gen_registry")
    header, source = gr.render()
    return {_rel(gr.OUT_DIR / f"{gr.NAME}.h"): header.encode(),
            _rel(gr.OUT_DIR / f"{gr.NAME}.c"): source.encode()}


def _parameters() -> dict[str, bytes]:
    from hil import param_docs

    return {_rel(path): text.encode() for path, text in param_docs.render().items()}


def _c_defaults() -> dict[str, bytes]:
    gd = _tool("gen_defaults")
    header, source = gd.render()
    return {_rel(gd.OUT_DIR / f"{gd.NAME}.h"): header.encode(),
            _rel(gd.OUT_DIR / f"{gd.NAME}.c"): source.encode()}


def _vectors() -> dict[str, bytes]:
    gv = _tool("gen_vectors")
    out = {}
    for name in gv.SETS:
        header, data = gv.render(name)
        out[_rel(gv.VECTORS_DIR / f"{name}.txt")] = header.encode()
        out[_rel(gv.VECTORS_DIR / f"{name}.f64")] = data
    return out


def _docs() -> dict[str, bytes]:
    from hil.reports import compare, docsplice
    from hil.reports import reproduce as rp

    text = rp.DOC_PATH.read_text(encoding="utf-8")
    section = rp.render_markdown(rp.build_records())
    text = docsplice.splice(text, rp.BEGIN, rp.END,
                            section.removeprefix(rp.BEGIN).removesuffix(rp.END))
    tables = compare.render(compare.fig_5_7(), compare.fig_6_6())
    text = docsplice.splice(text, compare.BEGIN, compare.END, "\n" + tables)
    return {_rel(rp.DOC_PATH): text.encode()}


def _codegen():
    for name in ("hil.protocol_tools.codegen", "protocol.codegen"):  # where it lives now
        if importlib.util.find_spec(name.rsplit(".", 1)[0]) is None:
            continue
        if importlib.util.find_spec(name) is not None:
            return importlib.import_module(name)
    raise ImportError("no protocol code generator (hil/protocol_tools/codegen.py)")


def _protocol() -> dict[str, bytes]:
    cg = _codegen()
    with tempfile.TemporaryDirectory() as tmp:
        fresh = Path(tmp) / "generated"
        cg.generate_all(fresh)
        base = _rel(cg.GENERATED_DIR)
        return {f"{base}/{p.relative_to(fresh)}": p.read_bytes()
                for p in sorted(fresh.rglob("*")) if p.is_file() and "__pycache__" not in p.parts}


@dataclass(frozen=True)
class Generator:
    name: str
    make: Callable[[], dict[str, bytes]]
    command: str  # what rewrites these files on its own
    owns: str | None = None  # a folder it owns whole (files there it does not make are stale)


GENERATORS: tuple[Generator, ...] = (
    Generator("design-model", _design_model, ".venv/bin/hil design-model"),
    Generator("c-registry", _c_registry, ".venv/bin/python firmware_c/tools/gen_registry.py"),
    Generator("parameters", _parameters,
              ".venv/bin/python -m hil.generated --write --only parameters"),
    Generator("c-defaults", _c_defaults, ".venv/bin/python firmware_c/tools/gen_defaults.py"),
    Generator("vectors", _vectors, ".venv/bin/python firmware_c/tools/gen_vectors.py"),
    Generator("docs", _docs, ".venv/bin/hil reproduce && .venv/bin/hil compare"),
    Generator("protocol", _protocol, ".venv/bin/python -m hil.generated --write --only protocol",
              owns="protocol/generated"),
)


# --- comparing -------------------------------------------------------------------------------

def _committed_tree(root: Path, folder: str) -> set[str]:
    base = root / folder
    if not base.exists():
        return set()
    return {str(p.relative_to(root)) for p in base.rglob("*")
            if p.is_file() and "__pycache__" not in p.parts}


def describe(path: str, old: bytes | None, new: bytes | None, lines: int = 12) -> list[str]:
    """A few lines saying how the committed ``old`` differs from the fresh ``new``."""
    if old is None:
        return ["  missing: the generator makes it, it is not committed"]
    if new is None:
        return ["  extra: committed, but the generator no longer makes it"]
    if path.endswith(".f64"):
        a = np.frombuffer(old[: len(old) // 8 * 8], dtype="<f8")
        b = np.frombuffer(new[: len(new) // 8 * 8], dtype="<f8")
        if len(a) != len(b):
            return [f"  {len(a)} float64 values committed, {len(b)} generated"]
        diff = a != b
        worst = float(np.max(np.abs(a[diff] - b[diff]))) if diff.any() else 0.0
        first = int(np.flatnonzero(diff)[0]) if diff.any() else -1
        return [f"  {int(diff.sum())} of {len(a)} float64 values differ (first at index {first},"
                f" largest difference {worst:.3g})"]
    try:
        a_t, b_t = old.decode().splitlines(), new.decode().splitlines()
    except UnicodeDecodeError:
        return [f"  binary content differs ({len(old)} bytes committed, {len(new)} generated)"]
    out = [f"  {line}" for line in difflib.unified_diff(a_t, b_t, "committed", "generated",
                                                          n=0, lineterm="")]
    return out[:lines] + ([f"  ... ({len(out) - lines} more diff lines)"]
                          if len(out) > lines else [])


@dataclass(frozen=True)
class Stale:
    """A committed file that differs from what its generator makes now."""

    path: str  # relative to the repository root
    generator: Generator
    committed: bytes | None  # None: not committed
    fresh: bytes | None  # None: no longer generated

    def report(self) -> list[str]:
        return [f"stale: {self.path} (generator {self.generator.name}; rewrite with "
                f"`{self.generator.command}` or `.venv/bin/python -m hil.generated --write`)",
                *describe(self.path, self.committed, self.fresh)]


def _select(names: list[str] | tuple[str, ...]) -> list[Generator]:
    unknown = set(names) - {g.name for g in GENERATORS}
    if unknown:
        raise ValueError(f"unknown generator(s) {sorted(unknown)}; "
                         f"known: {[g.name for g in GENERATORS]}")
    return [g for g in GENERATORS if not names or g.name in names]


def _make(g: Generator, printer: Callable[[str], None]) -> dict[str, bytes]:
    chatter = io.StringIO()  # the tools' own output, shown only if one fails
    try:
        with contextlib.redirect_stdout(chatter), contextlib.redirect_stderr(chatter):
            return g.make()
    except Exception:
        printer(chatter.getvalue().rstrip())
        printer(f"generator {g.name} failed:")
        raise


def stale_files(names: list[str] | tuple[str, ...] = (), out_dir: Path | None = None,
                printer: Callable[[str], None] = print, root: Path = ROOT) -> list[Stale]:
    """Regenerate ``names`` (all when empty) into ``out_dir`` (default: a temporary folder)
    and compare each file with the committed one under ``root`` (default: this checkout;
    the generators read their inputs from this checkout); nothing is written there."""
    found: list[Stale] = []
    with tempfile.TemporaryDirectory(prefix="generated-") as tmp:
        scratch = Path(out_dir) if out_dir else Path(tmp)
        for g in _select(names):
            fresh = _make(g, printer)
            for rel, content in fresh.items():
                dest = scratch / rel
                dest.parent.mkdir(parents=True, exist_ok=True)
                dest.write_bytes(content)
            owned = _committed_tree(root, g.owns) if g.owns else set()
            for rel in sorted(set(fresh) | owned):
                target = root / rel
                old = target.read_bytes() if target.exists() else None
                new = (scratch / rel).read_bytes() if rel in fresh else None
                if old != new:
                    found.append(Stale(rel, g, old, new))
    return found


def write(names: list[str] | tuple[str, ...] = (),
          printer: Callable[[str], None] = print, root: Path = ROOT) -> int:
    """Bring the committed files of ``names`` (all when empty) under ``root`` up to date,
    generator by generator in order (a later one reads what an earlier one wrote). Returns
    the number of files written or removed."""
    n = 0
    for g in _select(names):
        for s in stale_files([g.name], printer=printer, root=root):
            target = root / s.path
            if s.fresh is None:
                target.unlink()
            else:
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(s.fresh)
            printer(f"wrote: {s.path} ({g.name})" if s.fresh is not None
                    else f"removed: {s.path} ({g.name})")
            n += 1
    return n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="exit 1 if a file is stale")
    mode.add_argument("--write", action="store_true", help="rewrite the stale files")
    mode.add_argument("--list", action="store_true", help="name the generators")
    ap.add_argument("--only", default="", help="comma-separated generator names")
    ap.add_argument("--out", metavar="DIR", help="keep the regenerated copies in DIR")
    args = ap.parse_args(argv)
    if args.list:
        for g in GENERATORS:
            print(f"{g.name:13s} {g.command}")
        return 0
    names = [n for n in args.only.split(",") if n]
    try:
        if args.write:
            n = write(names)
            print(f"{n} file(s) rewritten" if n else "every generated file is up to date")
            return 0
        found = stale_files(names, Path(args.out) if args.out else None)
    except ValueError as exc:
        print(f"hil.generated: {exc}", file=sys.stderr)
        return 2
    for s in found:
        print("\n".join(s.report()))
    print(f"{len(found)} stale file(s)" if found else "every generated file is up to date")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
