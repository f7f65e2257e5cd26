"""What the generators of firmware_c/tools share: the ``--check`` command line and writing
each output file only where its text changed (``stale:`` / ``wrote:`` lines on stdout)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def check_or_write(doc: str, stem: Path, render: Callable[[], tuple[str, str]],
                   argv: list[str] | None = None) -> int:
    """A generator's main (``doc``: its docstring): parse ``--check``; compare ``stem``.h and
    ``stem``.c with the ``(header, source)`` of ``render()``; write the stale ones (not with
    ``--check``). 1 when ``--check`` found a stale file, else 0."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the files are stale")
    args = ap.parse_args(argv)
    stale = []
    outputs = zip((stem.with_name(stem.name + ".h"), stem.with_name(stem.name + ".c")),
                  render())
    for path, text in outputs:
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            stale.append(path)
            if not args.check:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text, encoding="utf-8")
    for path in stale:
        print(f"{'stale' if args.check else 'wrote'}: {path.relative_to(ROOT)}")
    return 1 if (args.check and stale) else 0
