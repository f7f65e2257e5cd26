"""The tork MAVLink dialect where pymavlink's tools find it: ``mavlogdump.py --dialect tork``,
``mavloss.py --dialect tork``, ``mavutil.mavlink_connection(..., dialect="tork")``.

pymavlink imports a dialect ``NAME`` as ``pymavlink.dialects.v20.NAME`` (``MAVLINK20`` set:
mavlogdump.py sets it) or ``pymavlink.dialects.v10.NAME`` (unset: mavloss.py), and generates
the module into its own package from an XML when the import fails. :func:`install` writes the
module the project already generates (``protocol/generated/mavlink_tork.py``: mavgen, wire
protocol 2.0, which also parses v1 frames) as ``tork.py`` into both directories, with
``tork.xml`` beside it; ``make setup`` runs it (``python -m hil.dialect``), ``--check`` says
whether the installed copy is current. The project's own code never imports it from there.
"""

from __future__ import annotations

import argparse
import hashlib
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MODULE = ROOT / "protocol" / "generated" / "mavlink_tork.py"
XML = ROOT / "protocol" / "mavlink" / "tork.xml"
NAME = "tork"


def targets() -> list[Path]:
    """pymavlink's dialect directories (v20 first)."""
    import pymavlink.dialects as d

    base = Path(d.__path__[0])
    return [base / "v20", base / "v10"]


def _digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest() if p.exists() else ""


def stale() -> list[Path]:
    """The installed modules that are missing or differ from the generated one."""
    want = _digest(MODULE)
    return [t / f"{NAME}.py" for t in targets() if _digest(t / f"{NAME}.py") != want]


def install() -> list[Path]:
    """Copy the generated module (and the XML) into pymavlink's dialect directories; the
    files written."""
    if not MODULE.exists():
        raise FileNotFoundError(f"{MODULE}: not generated (python -m hil.protocol_tools.codegen)")
    written = []
    for t in targets():
        if not t.is_dir():
            raise FileNotFoundError(f"{t}: not a pymavlink dialect directory")
        dst = t / f"{NAME}.py"
        if _digest(dst) != _digest(MODULE):
            tmp = dst.with_suffix(".py.tmp")
            shutil.copyfile(MODULE, tmp)
            tmp.replace(dst)
            written.append(dst)
        shutil.copyfile(XML, t / f"{NAME}.xml")
    return written


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.dialect", description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true",
                    help="exit 1 when the installed dialect is missing or stale (install nothing)")
    a = ap.parse_args(argv)
    if a.check:
        bad = stale()
        for p in bad:
            print(f"dialect: missing or stale: {p}", file=sys.stderr)
        return 1 if bad else 0
    try:
        written = install()
    except (OSError, ImportError) as e:
        print(f"dialect: cannot install: {e}", file=sys.stderr)
        return 1
    for p in written:
        print(f"dialect: installed {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
