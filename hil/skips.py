"""The last line of ``make test``: every check that was skipped, and why, in one line.

Reads the tool list that ``make tools`` writes (``build/skips.txt``: a missing command and the
command that installs it) and the pytest skips that ``tests/conftest.py`` writes
(one reason per line, a file per pytest pass: ``build/pytest-skips*.txt``), and prints them
de-duplicated.
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path


def _lines(path: Path) -> list[str]:
    try:
        return [ln.strip() for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip()]
    except OSError:
        return []


def summary_line(tool_file: Path, *pytest_files: Path) -> str:
    tools = _lines(tool_file)
    tests = Counter(ln for f in pytest_files for ln in _lines(f))
    parts = [f"tool {t}" for t in tools]
    parts += [f"{n} test{'s' if n > 1 else ''}: {why}" for why, n in sorted(tests.items())]
    if not parts:
        return "make test: nothing skipped"
    return "make test: skipped: " + "; ".join(parts)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) < 2:
        print("usage: python -m hil.skips TOOL_SKIPS PYTEST_SKIPS...", file=sys.stderr)
        return 2
    print(summary_line(*(Path(a) for a in args)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
