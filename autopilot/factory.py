"""Build the autopilot implementation a run asks for: the Python mirror, or one registered by
a package above (``hil.cbinding`` registers the C builds c-double, c-float and c-fixed,
``hil.pil`` its processor-in-the-loop builds: autopilot compiles nothing itself).

:data:`IMPLEMENTATIONS` is the one table of choices (name -> maker(config, schedule)); the
command lines read it when they parse, so a registered name is a valid ``--controllers``.
"""

from __future__ import annotations

from collections.abc import Callable

from autopilot.config import AutopilotConfig
from autopilot.reference import Schedule

__all__ = ["IMPLEMENTATIONS", "make_autopilot", "register"]

Maker = Callable[[AutopilotConfig, Schedule], object]


def _python(config: AutopilotConfig, schedule: Schedule):
    from autopilot.core import Autopilot

    return Autopilot(config, schedule)


#: name -> maker; iterating gives the names in registration order
IMPLEMENTATIONS: dict[str, Maker] = {"py": _python}


def register(name: str, maker: Maker) -> None:
    """Add implementation ``name`` (an autopilot with ``step_values``, ``reset``, ``mode``...,
    as :class:`autopilot.Autopilot`); registering a name twice with another maker is an error."""
    old = IMPLEMENTATIONS.get(name)
    if old is not None and old is not maker:
        raise ValueError(f"controllers {name!r} is registered already")
    IMPLEMENTATIONS[name] = maker


def make_autopilot(config: AutopilotConfig, schedule: Schedule, controllers: str = "py"):
    """The autopilot ``controllers`` names, built for ``config`` and ``schedule``."""
    maker = IMPLEMENTATIONS.get(controllers)
    if maker is None:
        raise ValueError(f"controllers must be one of {tuple(IMPLEMENTATIONS)}, "
                         f"got {controllers!r}")
    return maker(config, schedule)
