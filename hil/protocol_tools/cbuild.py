"""Builds the C side of the protocol for the host: compiler flags, the cffi binding, the C test.

* :data:`STRICT_FLAGS` are the flags every hand-written and generated C file must pass
  (``-std=c11 -Wall -Wextra -Werror``); :func:`compile_object` runs gcc or arm-none-eabi-gcc.
* :func:`load_binding` builds (cffi API mode, ``ffi.set_source``) a Python extension of

      protocol/generated/c/can/tork.c     cantools generate_c_source
      protocol/c/tork_e2e.c               hand-written E2E
      protocol/c/harness/tork_harness.c   test-only flat wrappers over the mavgen C

  into ``build/cffi/<content hash>/`` under the repo root and imports it. The hash covers
  every C source and header, the cdef and this file, so an unchanged tree reuses the build.
  The cdef of the generated CAN code is read out of ``generated/c/can/tork.h`` itself.
* :func:`build_cached` is the build-and-cache routine every cffi binding of the tree uses
  (this one, the C autopilot's :mod:`hil.cbinding.build`, the SIL's :mod:`hil.sil.build`).
* :func:`build_c_unit_test` compiles ``protocol/c/test_tork_e2e.c`` with the strict flags.

Writes only to the build directory; nothing here runs at import time.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from types import ModuleType

import protocol

PACKAGE_DIR = Path(protocol.__file__).resolve().parent  # protocol/
REPO_ROOT = PACKAGE_DIR.parent
BUILD_DIR = REPO_ROOT / "build"
C_DIR = PACKAGE_DIR / "c"
HARNESS_DIR = C_DIR / "harness"
CAN_GEN_DIR = PACKAGE_DIR / "generated" / "c" / "can"
MAVLINK_GEN_DIR = PACKAGE_DIR / "generated" / "c" / "mavlink"

STRICT_FLAGS = ("-std=c11", "-Wall", "-Wextra", "-Werror")
ARM_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16")
INCLUDE_DIRS = (C_DIR, HARNESS_DIR, CAN_GEN_DIR, MAVLINK_GEN_DIR)
BINDING_SOURCES = (CAN_GEN_DIR / "tork.c", C_DIR / "tork_e2e.c", HARNESS_DIR / "tork_harness.c")

__all__ = [
    "ARM_FLAGS",
    "BUILD_DIR",
    "STRICT_FLAGS",
    "build_c_unit_test",
    "build_cached",
    "can_cdef",
    "compile_object",
    "import_from",
    "load_binding",
]

_E2E_CDEF = """
typedef enum {
    TORK_E2E_OK = 0, TORK_E2E_WRONG_LENGTH = 1, TORK_E2E_BAD_CRC = 2,
    TORK_E2E_REPEATED_COUNTER = 3, TORK_E2E_COUNTER_JUMP = 4, TORK_E2E_BAD_ARGUMENT = 5
} tork_e2e_status_t;
typedef struct { uint8_t next_counter; } tork_e2e_sender_t;
typedef struct { uint8_t last_counter; bool has_last; } tork_e2e_receiver_t;
uint8_t tork_e2e_crc8(const uint8_t *data, size_t len);
uint8_t tork_e2e_frame_crc(uint16_t data_id, const uint8_t *frame, size_t len);
uint8_t tork_e2e_read_counter(const uint8_t *frame);
void tork_e2e_sender_init(tork_e2e_sender_t *sender);
int tork_e2e_protect(tork_e2e_sender_t *sender, uint16_t data_id, uint8_t *frame, size_t len);
int tork_e2e_protect_with_counter(uint16_t data_id, uint8_t counter, uint8_t *frame, size_t len);
void tork_e2e_receiver_init(tork_e2e_receiver_t *receiver);
tork_e2e_status_t tork_e2e_check(tork_e2e_receiver_t *receiver, uint16_t data_id,
                                 const uint8_t *frame, size_t len);
uint16_t tork_e2e_data_id_for(uint32_t frame_id, int *found);
uint64_t tork_tick_time_ms(uint32_t tick, uint16_t low_ms, uint32_t period_ns);
"""


def _harness_cdef() -> str:
    """The prototypes and struct of tork_harness.h, minus comments and preprocessor lines."""
    text = (HARNESS_DIR / "tork_harness.h").read_text(encoding="utf-8")
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("#"))
    return text.replace("TORK_HARNESS_MAX_VALUES", "64")


def can_cdef() -> str:
    """Struct definitions and function prototypes of the generated ``tork.h``, for cffi."""
    text = (CAN_GEN_DIR / "tork.h").read_text(encoding="utf-8")
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    structs = re.findall(r"^struct tork_\w+_t \{.*?^\};", text, flags=re.S | re.M)
    protos = re.findall(r"^(?:int|bool|double|u?int\d+_t) tork_\w+\([^;]*?\);", text,
                        flags=re.S | re.M)
    if len(structs) < 10 or len(protos) < 50:
        raise RuntimeError("could not read the generated tork.h (cantools output changed?)")
    return "\n".join(structs + protos)


def _cdef() -> str:
    return "\n".join([can_cdef(), _E2E_CDEF, _harness_cdef()])


_SOURCE = """
#include "tork.h"
#include "tork_e2e.h"
#include "tork_e2e_ids.h"
#include "tork_harness.h"
"""


def _content_hash(cdef: str) -> str:
    h = hashlib.sha256()
    h.update(cdef.encode())
    h.update(_SOURCE.encode())
    h.update(Path(__file__).read_bytes())
    h.update(sys.version.encode())
    for root in INCLUDE_DIRS:
        for path in sorted(root.rglob("*.[ch]")):
            h.update(str(path.relative_to(PACKAGE_DIR)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


def import_from(directory: Path, name: str) -> ModuleType:
    """Import the built extension ``name`` (``name*.so``) found in ``directory``."""
    for candidate in directory.glob(f"{name}*.so"):
        spec = importlib.util.spec_from_file_location(name, candidate)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    raise ImportError(f"no built {name} in {directory}")


def build_cached(name: str, target: Path, configure: Callable[[Path], object],
                 keep: Callable[[Path], bool] = lambda p: p.name.endswith(".so")) -> ModuleType:
    """The cffi extension ``name`` in ``target`` (a directory named after a content hash):
    imported if it is there, else built and then imported. The one build-and-cache routine of
    every cffi binding (this one, :mod:`hil.cbinding.build`, :mod:`hil.sil.build`).

    ``configure(tmp)`` returns the ``cffi.FFI`` (cdef and ``set_source`` done; it may write
    generated sources into ``tmp``); it is compiled in ``tmp`` beside ``target``, everything
    but what ``keep`` accepts (the extension) removed, and ``tmp`` renamed to ``target``
    atomically: a process that loses the race uses the winner's build."""
    if target.is_dir():
        try:
            return import_from(target, name)
        except ImportError:
            shutil.rmtree(target, ignore_errors=True)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f"{target.name}.", dir=target.parent))
    try:
        ffi = configure(tmp)
        ffi.compile(tmpdir=str(tmp), verbose=False)
        for junk in tmp.iterdir():
            if not keep(junk):
                shutil.rmtree(junk) if junk.is_dir() else junk.unlink()
        try:
            os.replace(tmp, target)
        except OSError:  # another process won the race; use its build
            shutil.rmtree(tmp, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return import_from(target, name)


@lru_cache(maxsize=1)
def load_binding() -> ModuleType:
    """The compiled cffi module (``.ffi``, ``.lib``), built on first use and cached on disk."""
    cdef = _cdef()
    digest = _content_hash(cdef)
    name = f"_tork_c_{digest}"

    def configure(_tmp: Path):
        import cffi

        ffi = cffi.FFI()
        ffi.cdef(cdef)
        ffi.set_source(
            name,
            _SOURCE,
            sources=[str(p) for p in BINDING_SOURCES],
            include_dirs=[str(p) for p in INCLUDE_DIRS],
            extra_compile_args=["-std=c11", "-O1"],
            libraries=["m"],
        )
        return ffi

    return build_cached(name, BUILD_DIR / "cffi" / digest, configure)


def compile_object(source: Path, output: Path, compiler: str = "gcc",
                   extra_flags: tuple[str, ...] = ()) -> subprocess.CompletedProcess[str]:
    """Compile one C file with :data:`STRICT_FLAGS` (``-c``); returns the finished process."""
    cmd = [compiler, *STRICT_FLAGS, *extra_flags, *(f"-I{d}" for d in INCLUDE_DIRS),
           "-c", str(source), "-o", str(output)]
    return subprocess.run(cmd, capture_output=True, text=True, check=False)


def build_c_unit_test(output_dir: Path | None = None) -> Path:
    """Compile and link ``protocol/c/test_tork_e2e.c`` with the strict flags; return its path."""
    output_dir = output_dir if output_dir is not None else BUILD_DIR / "c"
    output_dir.mkdir(parents=True, exist_ok=True)
    exe = output_dir / "test_tork_e2e"
    cmd = ["gcc", *STRICT_FLAGS, *(f"-I{d}" for d in INCLUDE_DIRS),
           str(C_DIR / "test_tork_e2e.c"), str(C_DIR / "tork_e2e.c"),
           str(CAN_GEN_DIR / "tork.c"), "-lm", "-o", str(exe)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"C unit test did not build:\n{proc.stderr}")
    return exe
