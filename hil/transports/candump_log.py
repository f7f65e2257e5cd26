"""The CAN hub's wire record and its candump -L capture (:class:`CandumpLog`), formatted in bulk
from the records exactly as python-can's ``CanutilsLogWriter`` writes the frames.

Wire record (little endian, 24 bytes): float64 timestamp, uint32 arbitration id with bit 31 =
extended and bit 30 = remote, uint8 dlc, 3 pad bytes, 8 data bytes.
"""

from __future__ import annotations

import struct

__all__ = ["EXT_FLAG", "ID_MASK", "RECORD", "RTR_FLAG", "CandumpLog"]

RECORD = struct.Struct("<dIB3x8s")
_HEAD = struct.Struct("<dIB11x")  # a record without its data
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
        self._ids: dict[int, str] = {}  # arbitration id -> "can0 123#"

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
        """The lines of ``records``. Per frame no number is formatted where it can be helped:
        the data of every record hex-coded in one call (a record's 8 bytes are the 16 digits
        at 48 i + 32), each tick's time once for its frames, each id once for the log."""
        if self.first is None and records:
            self.first = RECORD.unpack_from(records)[0] or 0.0
        first, ch, epoch = self.first, self.channel, self.epoch_s
        special = EXT_FLAG | RTR_FLAG
        hexed = records.hex().upper()
        ids = self._ids
        lines = []
        add = lines.append
        last_ts, stamp = None, ""
        o = 32 - 48
        for ts, aid, dlc in _HEAD.iter_unpack(records):
            o += 48
            if not aid & special and dlc == 8 and ts >= first:  # the TORK bus's frames
                if ts != last_ts:
                    last_ts, stamp = ts, f"({ts + epoch:f}) "
                head = ids.get(aid)
                if head is None:
                    head = ids[aid] = f"{ch} {aid:03X}#"
                add(stamp + head + hexed[o:o + 16] + " R\n")
                continue
            if ts < first:
                ts = first
            fid = aid & ID_MASK
            ts += epoch
            head = f"({ts:f}) {ch} {fid:08X}#" if aid & EXT_FLAG else f"({ts:f}) {ch} {fid:03X}#"
            if aid & RTR_FLAG:
                add(head + "R R\n")
            else:
                add(head + hexed[o:o + 2 * min(dlc, 8)] + " R\n")
        self.fh.write("".join(lines))

    def close(self) -> None:
        self.flush()
        self.fh.close()
