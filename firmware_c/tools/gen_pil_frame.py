"""Write firmware_c/pil/ap_pil_frame.h, the PIL image's frames, from the one table of
hil/pil/frame.py (the host side builds its ``struct`` layouts from the same table).

    .venv/bin/python firmware_c/tools/gen_pil_frame.py          # write
    .venv/bin/python firmware_c/tools/gen_pil_frame.py --check  # exit 1 if stale

tests/test_pil_frame.py checks the file is current and compiles it (its static assertions of
every offset and size) for x86-64 and for the Cortex-M4.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from hil.pil.frame import c_header  # noqa: E402

OUT = ROOT / "firmware_c" / "pil" / "ap_pil_frame.h"


def render() -> str:
    return c_header()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the header is stale")
    args = ap.parse_args(argv)
    text = render()
    current = OUT.read_text(encoding="utf-8") if OUT.exists() else None
    if current == text:
        return 0
    if args.check:
        print(f"stale: {OUT.relative_to(ROOT)} (run firmware_c/tools/gen_pil_frame.py)")
        return 1
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(text, encoding="utf-8")
    print(f"wrote: {OUT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
