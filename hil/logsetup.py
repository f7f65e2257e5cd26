"""The command lines' shared flags and their one logging set-up: ``--version``, ``-v``/``-q``.

Owns :func:`version` (the installed distribution's, else the source tree's pyproject),
:func:`add_common` (the flags every console script takes: ``hil``, ``plant-server``,
``autopilot``) and :func:`setup_logging` (stderr, WARNING by default, ``-v`` INFO, ``-vv``
DEBUG, ``-q`` ERROR). A leaf module: the process shells import it without loading the
orchestration (``hil.cli`` re-exports the three names).
"""

from __future__ import annotations

import argparse
import logging
import sys


def version() -> str:
    """The installed distribution's version (the source tree's pyproject when not installed)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version

    try:
        return dist_version("tork-auv")
    except PackageNotFoundError:
        import tomllib
        from pathlib import Path

        pp = Path(__file__).resolve().parent.parent / "pyproject.toml"
        return tomllib.loads(pp.read_text())["project"]["version"]


def add_common(ap: argparse.ArgumentParser, prog: str) -> None:
    """``--version``, ``-v``/``-q`` (shared by hil, plant-server and autopilot)."""
    ap.add_argument("--version", action="version", version=f"{prog} (tork-auv) {version()}")
    ap.add_argument("-v", "--verbose", action="count", default=0,
                    help="more log lines on stderr (-v: info, -vv: debug; default: warnings)")
    ap.add_argument("-q", "--quiet", action="count", default=0,
                    help="fewer log lines on stderr (-q: errors only)")


def setup_logging(verbose: int = 0, quiet: int = 0) -> int:
    """One logging set-up for the command line: stderr, WARNING by default, -v INFO, -vv
    DEBUG, -q ERROR; the level set."""
    level = max(logging.DEBUG, min(logging.CRITICAL,
                                   logging.WARNING - 10 * int(verbose) + 10 * int(quiet)))
    logging.basicConfig(level=level, stream=sys.stderr, format="%(name)s: %(message)s",
                        force=True)
    return level
