"""``python -m hil.gcs.pdef FILE``: write the ground stations' parameter metadata file
(:func:`autopilot.gcs.pdef.pdef_xml`, ArduPilot's ``apm.pdef.xml`` form) to FILE."""

from __future__ import annotations

import sys
from pathlib import Path

from autopilot.gcs.pdef import pdef_xml


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m hil.gcs.pdef FILE", file=sys.stderr)
        return 2
    Path(argv[0]).write_text(pdef_xml(), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
