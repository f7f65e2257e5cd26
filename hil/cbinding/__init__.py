"""The C autopilot of firmware_c/ on the host, behind the Python Autopilot's interface.

    build.py      the cdef, the source list and the cffi build (cached under build/firmware/cffi)
    autopilot.py  CAutopilot: params designed in Python and filled into ap_params_t, ap_step

    ap = CAutopilot(config, schedule, variant="c-fixed")   # or "c-double", "c-float"

Importing this package registers ``c-double``, ``c-float`` and ``c-fixed`` into
:data:`autopilot.factory.IMPLEMENTATIONS` (autopilot does not import hil, nor build anything:
hil registers into autopilot's table, as :mod:`hil.pil` does). The C library is compiled only
when such an autopilot (or :func:`load`) is first asked for.
"""

from __future__ import annotations

from autopilot import factory
from hil.cbinding.autopilot import (
    TELEMETRY_FIELDS,
    CAutopilot,
    Converter,
    c_field_name,
    design_all,
    fill_params,
    fill_struct,
)
from hil.cbinding.build import (
    BUILD_DIR,
    COMPILE_FLAGS,
    DEFAULTS,
    GENERATED_DIR,
    GENERATED_SOURCES,
    HOST_SOURCES,
    LIB_SOURCES,
    MATH_SOURCES,
    REPO_ROOT,
    SRC_DIR,
    VARIANTS,
    cdef_text,
    content_hash,
    load,
    sources,
)

__all__ = ["BUILD_DIR", "COMPILE_FLAGS", "DEFAULTS", "GENERATED_DIR", "GENERATED_SOURCES",
           "HOST_SOURCES", "LIB_SOURCES", "MATH_SOURCES", "REPO_ROOT", "SRC_DIR",
           "TELEMETRY_FIELDS", "VARIANTS", "CAutopilot", "Converter", "c_field_name",
           "cdef_text", "content_hash", "design_all", "fill_params", "fill_struct", "load",
           "register", "sources"]


def _maker(variant: str):
    def make(config, schedule):
        return CAutopilot(config, schedule, variant=variant)

    make.__name__ = f"make_{variant.replace('-', '_')}"
    return make


_MAKERS = {v: _maker(v) for v in VARIANTS}


def register() -> None:
    """Register c-double, c-float and c-fixed (idempotent)."""
    for name, maker in _MAKERS.items():
        factory.register(name, maker)


register()
