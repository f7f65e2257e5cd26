"""The codec's frames without cantools: from the tables the generator writes beside the fast
path in ``protocol/generated/tork_can_fast.py`` (``DBC_SHA256``, ``FRAMES``; one row per frame:
what :mod:`protocol.can.dbc` derives from ``tork.dbc`` at load, as literals).

Why: cantools imports python-can and asyncio (about 0.3 s of CPU), and every process of a run
loads the codec; the fast path needs only these numbers. The DBC stays the one definition the
Python and the C codecs come from: :func:`current_frames` gives the tables only when the DBC's
sha256 is the one they were generated from (else None, and the codec loads the DBC with
cantools and refuses a stale fast path), and the first use of the reference path (cantools'
packer) loads the DBC and checks that its frames equal these
(:attr:`protocol.can.codec.TorkCanCodec.db`). The generator's output is compared byte for byte
with the committed copy (``python -m hil.protocol_tools.codegen --check``).

The one file read here is the package's own data, ``tork.dbc``, whose bytes are hashed.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from types import ModuleType

from protocol.can.binding import BINDINGS
from protocol.can.dbc import Frame, FrameInfo, Signal
from protocol.errors import DefinitionError
from protocol.kinds import KINDS

__all__ = ["current_frames", "frame_row", "frames_from_rows", "sha256_of"]


def sha256_of(path: Path | str) -> str:
    """The hex sha256 of the file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def frame_row(frame: Frame) -> tuple:
    """The generated table's row of ``frame``: ``(frame_id, data_id, cycle_time_ms, sender,
    receivers, defined_mask, message type name, signals)``, each signal ``(name, field, scale,
    offset, raw_min, raw_max, unit, start, length, is_signed)``."""
    i = frame.info
    sigs = tuple((s.name, s.bind.field, s.scale, s.offset, s.raw_min, s.raw_max, s.unit,
                  s.start, s.length, s.is_signed) for s in frame.signals)
    return (i.frame_id, i.data_id, i.cycle_time_ms, i.sender, i.receivers, i.defined_mask,
            i.message_type.__name__, sigs)


def frames_from_rows(rows: dict[str, tuple]) -> tuple[Frame, ...]:
    """Every frame of ``rows`` (:func:`frame_row`'s form), in the kind table's order, bound to
    the binding table; a row that does not fit the kind or binding table is a
    DefinitionError."""
    if set(rows) != {k.frame for k in KINDS}:
        raise DefinitionError(f"generated frame table {sorted(rows)} != the kind table's frames")
    frames = []
    for k in KINDS:
        (frame_id, data_id, cycle_ms, sender, receivers, mask, type_name,
         sigs) = rows[k.frame]
        binds = BINDINGS[k.message_type]
        if type_name != k.message_type.__name__ or [(b.signal, b.field) for b in binds] != [
                (s[0], s[1]) for s in sigs]:
            raise DefinitionError(f"{k.frame}: generated frame table does not match the kind "
                                  "and binding tables: regenerate (python -m "
                                  "hil.protocol_tools.codegen)")
        signals = tuple(Signal(b, name, scale, offset, lo, hi, unit, start, length, signed)
                        for b, (name, _f, scale, offset, lo, hi, unit, start, length, signed)
                        in zip(binds, sigs, strict=True))
        info = FrameInfo(name=k.frame, frame_id=frame_id, data_id=data_id,
                         cycle_time_ms=cycle_ms, sender=sender, receivers=tuple(receivers),
                         message_type=k.message_type, defined_mask=mask)
        frames.append(Frame(info, None, signals))
    return tuple(frames)


def current_frames(generated: ModuleType, dbc_path: Path | str) -> tuple[Frame, ...] | None:
    """The frames of the generated tables if ``dbc_path`` is the DBC they were generated from
    (same sha256), else None."""
    want = getattr(generated, "DBC_SHA256", None)
    rows = getattr(generated, "FRAMES", None)
    if want is None or rows is None or sha256_of(dbc_path) != want:
        return None
    return frames_from_rows(rows)
