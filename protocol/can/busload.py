"""CAN bus load of the TORK bus at its nominal rates, computed from ``tork.dbc``.

Worst-case length of a classic standard (11-bit id) data frame with n data bytes, including
the worst-case stuff bits (Davis et al. 2007, "Controller Area Network (CAN) schedulability
analysis: refuted, revisited and revised", eq. (2) with g = 34 for standard ids):

    bits(n) = 47 + 8 n + floor((34 + 8 n - 1) / 4)

47 bits are the fixed overhead (SOF, id, control, CRC, delimiters, ACK, EOF, 3-bit intermission);
34 + 8n of them are exposed to stuffing, at worst one stuff bit per 4 after the first. The load
is sum(bits(dlc) * 1000 / cycle_ms) / bitrate over every frame with a ``GenMsgCycleTime``.

``python -m hil.protocol_tools.tables`` prints the table that protocol/README.md carries.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from protocol.can.dbc import DBC_PATH, load

__all__ = ["BITRATES", "FrameLoad", "bus_load", "frame_bits", "markdown_table", "total_bits_per_s"]

BITRATES = (500_000, 1_000_000)


def frame_bits(dlc: int) -> int:
    """Worst-case bits on the wire of one standard-id classic CAN frame with ``dlc`` bytes."""
    if not 0 <= dlc <= 8:
        raise ValueError(f"classic CAN DLC is 0..8, got {dlc}")
    return 47 + 8 * dlc + (34 + 8 * dlc - 1) // 4


@dataclass(frozen=True)
class FrameLoad:
    """One cyclic frame's share of the bus: its DLC, cycle time and worst-case bits."""
    name: str
    frame_id: int
    dlc: int
    cycle_ms: int
    bits: int

    @property
    def frames_per_s(self) -> float:
        return 1000.0 / self.cycle_ms

    @property
    def bits_per_s(self) -> float:
        return self.bits * self.frames_per_s


def bus_load(dbc_path: Path | str = DBC_PATH) -> list[FrameLoad]:
    """One :class:`FrameLoad` per cyclic frame of the DBC (read by :func:`protocol.can.dbc.load`,
    its one reader), in id order."""
    db, _ = load(dbc_path)
    rows = []
    for m in sorted(db.messages, key=lambda m: m.frame_id):
        if not m.cycle_time:
            raise ValueError(f"{m.name} has no GenMsgCycleTime")
        rows.append(FrameLoad(m.name, m.frame_id, m.length, int(m.cycle_time),
                              frame_bits(m.length)))
    return rows


def total_bits_per_s(rows: list[FrameLoad]) -> float:
    return sum(r.bits_per_s for r in rows)


def markdown_table(rows: list[FrameLoad] | None = None) -> str:
    """The bus-load table of protocol/README.md (a test keeps the two equal)."""
    rows = bus_load() if rows is None else rows
    out = ["| id | frame | DLC | cycle (ms) | frames/s | worst-case bits | bit/s |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| 0x{r.frame_id:03X} | {r.name} | {r.dlc} | {r.cycle_ms} | "
                   f"{r.frames_per_s:g} | {r.bits} | {r.bits_per_s:,.0f} |")
    total = total_bits_per_s(rows)
    fps = sum(r.frames_per_s for r in rows)
    out.append(f"| | **total** | | | {fps:g} | | {total:,.0f} |")
    out.append("")
    for rate in BITRATES:
        out.append(f"- load at {rate // 1000} kbit/s: **{100 * total / rate:.2f} %**")
    return "\n".join(out)
