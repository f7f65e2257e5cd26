"""The CAN hub's wire record and its candump -L capture (:class:`CandumpLog`), formatted in bulk
from the records exactly as python-can's ``CanutilsLogWriter`` writes the frames.

Wire record (little endian, 24 bytes): float64 timestamp, uint32 arbitration id with bit 31 =
extended and bit 30 = remote, uint8 dlc, 3 pad bytes, 8 data bytes.
"""

from __future__ import annotations

import struct

__all__ = ["EXT_FLAG", "ID_MASK", "RECORD", "RTR_FLAG", "CandumpLog"]

RECORD = struct.Struct("<dIB3x8s")
EXT_FLAG = 1 << 31
RTR_FLAG = 1 << 30
ID_MASK = 0x1FFFFFFF


class CandumpLog:
    """A candump -L log of hub records, line for line what python-can's ``CanutilsLogWriter``
    writes for them (channel ``can0``, received ``R``; a timestamp below the first one is
    written as the first), but formatted in bulk from the records: ~1 us a frame."""

    def __init__(self, path: str, channel: str = "can0", hold_bytes: int = 0,
                 epoch_s: float = 0.0) -> None:
        """``epoch_s``: added to every timestamp written (the records keep theirs: sim time;
        see :mod:`hil.capture_time`). ``hold_bytes``: keep up to this many bytes of records
        in memory and format them in one go (at ``close`` or when the limit is passed):
        lockstep, where every microsecond after a forward is on the next hop's path; 0 formats
        each write at once (real time, where the hub has milliseconds to spare)."""
        if str(path).endswith(".gz"):  # a long run's compact capture: gzip as it goes
            import gzip
            import io

            self.fh = io.TextIOWrapper(io.BufferedWriter(gzip.GzipFile(path, "wb",
                                                                       compresslevel=1),
                                                         1 << 16), newline="")
        else:
            self.fh = open(path, "w", buffering=1 << 16)
        self.channel = channel
        self.epoch_s = float(epoch_s)
        self.first: float | None = None
        self.hold_bytes = int(hold_bytes)
        self._held: list[bytes] = []
        self._held_size = 0

    def write(self, records: bytes) -> None:
        if self.hold_bytes:
            self._held.append(records)
            self._held_size += len(records)
            if self._held_size > self.hold_bytes:
                self.flush()
            return
        self._format(records)

    def flush(self) -> None:
        """Format what is held and hand it to the file."""
        held, self._held, self._held_size = self._held, [], 0
        for records in held:
            self._format(records)
        self.fh.flush()

    def _format(self, records: bytes) -> None:
        if self.first is None and records:
            self.first = RECORD.unpack_from(records)[0] or 0.0
        first, ch, epoch = self.first, self.channel, self.epoch_s
        special = EXT_FLAG | RTR_FLAG
        lines = []
        add = lines.append
        for ts, aid, dlc, data in RECORD.iter_unpack(records):
            if not aid & special and dlc == 8 and ts >= first:  # the TORK bus's frames
                add(f"({ts + epoch:f}) {ch} {aid:03X}#{data.hex().upper()} R\n")
                continue
            if ts < first:
                ts = first
            fid = aid & ID_MASK
            ts += epoch
            head = f"({ts:f}) {ch} {fid:08X}#" if aid & EXT_FLAG else f"({ts:f}) {ch} {fid:03X}#"
            if aid & RTR_FLAG:
                add(head + "R R\n")
            else:
                add(head + data[:min(dlc, 8)].hex().upper() + " R\n")
        self.fh.write("".join(lines))

    def close(self) -> None:
        self.flush()
        self.fh.close()
