"""The frame and signal tables of protocol/README.md, rendered from ``tork.dbc`` (text only;
``python -m hil.protocol_tools.tables`` prints them, a test keeps the README equal to them)."""

from __future__ import annotations

from protocol.can.codec import TorkCanCodec, default_codec

__all__ = ["markdown_frames", "markdown_signals"]


def markdown_frames(codec: TorkCanCodec | None = None) -> str:
    codec = codec if codec is not None else default_codec()
    rows = ["| id | frame | sender | receivers | cycle (ms) | E2E data ID | Python type |",
            "|---|---|---|---|---|---|---|"]
    for f in codec.frames:
        rows.append(f"| 0x{f.frame_id:03X} | {f.name} | {f.sender} | {', '.join(f.receivers)} "
                    f"| {f.cycle_time_ms} | 0x{f.data_id:04X} | `{f.message_type.__name__}` |")
    return "\n".join(rows)


def _num(x: float) -> str:
    return f"{x:.12g}"


def markdown_signals(codec: TorkCanCodec | None = None) -> str:
    codec = codec if codec is not None else default_codec()
    rows = ["| frame | signal | bits | type | unit | resolution | min | max | Python field |",
            "|---|---|---|---|---|---|---|---|---|"]
    for f in codec.frames:
        m = codec.db.get_message_by_name(f.name)
        fields = {s.name: s.bind.field for s in codec._frame(f.name).signals}
        for s in m.signals:
            kind = ("s" if s.is_signed else "u") + str(s.length)
            choices = ""
            if s.choices:
                choices = " (" + ", ".join(f"{k}={v}" for k, v in sorted(s.choices.items())) + ")"
            rows.append(
                f"| {f.name} | {s.name}{choices} | {s.start}..{s.start + s.length - 1} | {kind} "
                f"| {s.unit or '-'} | {_num(s.conversion.scale)} | {_num(s.minimum)} "
                f"| {_num(s.maximum)} | {fields.get(s.name, 'E2E')} |")
    return "\n".join(rows)
