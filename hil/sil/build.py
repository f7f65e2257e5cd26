"""Builds the SIL fast path: the generated hull kernel, the mission loop and the C autopilot
in one cffi API-mode extension per autopilot variant.

* The hull kernel is not written by hand: :func:`plant_server.kernel.c_source` emits it from
  the same term program that generates the Python kernel, with the coefficients read at run
  time from an array (:func:`plant_server.kernel.coefficients`), so one build serves every
  parameter set (a Monte Carlo draw changes the array, not the code).
* ``sil_mission.c`` (beside this file) is the mission loop: actuators, RK4, sensors, current,
  and ``ap_step`` of the firmware library, compiled with the sources, flags and defines
  :mod:`hil.cbinding` uses for that variant; its cdef is the binding's plus the one
  :func:`sil_cdef` reads out of ``sil_mission.h``.
* The build lands in ``build/sil/<variant>-<content hash>/`` (built and cached by
  :func:`hil.protocol_tools.cbuild.build_cached`) (the hash covers the generated
  kernel text, the C sources here, the firmware sources through the binding's own hash, this
  file and the Python version); an unchanged tree reuses it, so tests do not rebuild.
"""

from __future__ import annotations

import hashlib
import re
import sys
from functools import cache
from pathlib import Path
from types import ModuleType

from hil import cbinding as cb
from hil.protocol_tools.cbuild import build_cached
from plant_server import kernel

HERE = Path(__file__).resolve().parent
BUILD_DIR = cb.REPO_ROOT / "build" / "sil"
KERNEL_C = "tork_plant_kernel.c"

def sil_cdef() -> str:
    """The cdef of ``sil_mission.h`` read from the header itself: its ``SIL_*`` macros (as
    ``...``), structs and prototypes, comments and other preprocessor lines dropped."""
    text = re.sub(r"/\*.*?\*/", "", (HERE / "sil_mission.h").read_text(encoding="utf-8"),
                  flags=re.S)
    lines = []
    for line in text.splitlines():
        if line.lstrip().startswith("#"):
            m = re.match(r"#define (SIL_\w+) ", line)
            if m and not m.group(1).endswith("_H"):
                lines.append(f"#define {m.group(1)} ...")
        elif line.strip():
            lines.append(line)
    return "\n" + "\n".join(lines) + "\n"


SIL_CDEF = sil_cdef()

#: compile flags: the binding's (-O2, no FMA contraction: the Python arithmetic, op for op)
FLAGS = (*cb.COMPILE_FLAGS, "-Wall", "-Wextra")


def _digest(variant: str, kernel_c: str) -> str:
    h = hashlib.sha256()
    h.update(cb.content_hash(variant).encode())
    h.update(kernel_c.encode())
    h.update(SIL_CDEF.encode())
    h.update(" ".join(FLAGS).encode())
    h.update(Path(__file__).read_bytes())
    h.update(sys.version.encode())
    for name in ("sil_mission.c", "sil_mission.h"):
        h.update((HERE / name).read_bytes())
    return h.hexdigest()[:16]


@cache
def load(variant: str = "c-double") -> ModuleType:
    """The compiled module (``.ffi``, ``.lib``) of ``variant`` (c-double, c-float, c-fixed)."""
    if variant not in cb.VARIANTS:
        raise ValueError(f"controllers must be one of {tuple(cb.VARIANTS)}, got {variant!r}")
    kernel_c = kernel.c_source()
    digest = _digest(variant, kernel_c)
    name = f"_sil_{variant.replace('-', '_')}_{digest}"

    def configure(tmp: Path):
        import cffi

        (tmp / KERNEL_C).write_text(kernel_c, encoding="utf-8")
        ffi = cffi.FFI()
        ffi.cdef(cb.cdef_text(variant) + SIL_CDEF)
        ffi.set_source(
            name,
            '#include "ap_autopilot.h"\n#include "host/ap_host.h"\n#include "ap_fix.h"\n'
            '#include "ap_math.h"\n#include "ap_guidance.h"\n#include "sil_mission.h"\n'
            f'#include "{cb.DEFAULTS}.h"\n',
            sources=cb.sources(variant) + [str(HERE / "sil_mission.c"), str(tmp / KERNEL_C)],
            include_dirs=[str(cb.SRC_DIR), str(cb.SRC_DIR / "control"), str(cb.GENERATED_DIR),
                          str(HERE)],
            define_macros=[(f"AP_SCALAR_{cb.VARIANTS[variant]}", "1")],
            extra_compile_args=list(FLAGS),
            libraries=["m"],
        )
        return ffi

    # keep the extension and the generated kernel (to read)
    return build_cached(name, BUILD_DIR / f"{variant}-{digest}", configure,
                        keep=lambda p: p.name.endswith(".so") or p.name == KERNEL_C)
