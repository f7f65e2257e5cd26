"""Prints the tables protocol/README.md carries, rendered from the DBC: the frames, the
signals and the bus load (a test keeps the README equal to them).

    python -m hil.protocol_tools.tables
"""

from __future__ import annotations

from protocol.can import busload, frametable


def main() -> int:
    print(frametable.markdown_frames())
    print()
    print(frametable.markdown_signals())
    print()
    print(busload.markdown_table())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
