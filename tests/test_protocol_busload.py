"""Bus load from the DBC (protocol/can/busload.py) and the README tables that match the code."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from protocol.can import busload, frametable

README = Path(busload.__file__).parents[1].joinpath("README.md").read_text(encoding="utf-8")


@pytest.mark.parametrize("dlc,bits", [(0, 55), (1, 65), (2, 75), (4, 95), (5, 105), (8, 135)])
def test_worst_case_frame_bits(dlc, bits):
    # 47 + 8n + floor((34 + 8n - 1) / 4), by hand: n=8 -> 47 + 64 + 24
    assert busload.frame_bits(dlc) == bits


def test_frame_bits_rejects_fd_lengths():
    with pytest.raises(ValueError):
        busload.frame_bits(9)


def test_load_from_the_dbc():
    rows = busload.bus_load()
    assert len(rows) == 15 and all(r.dlc == 8 for r in rows)
    total = busload.total_bits_per_s(rows)
    # 7 frames at 100 Hz, 2 at 50 Hz, 6 at 10 Hz, 135 bits each
    assert total == pytest.approx(135 * (7 * 100 + 2 * 50 + 6 * 10))
    assert total / 500_000 <= 0.30
    assert total / 1_000_000 == pytest.approx(0.1161)


def _block(name: str) -> str:
    m = re.search(rf"<!-- {name}:begin -->\n(.*?)\n<!-- {name}:end -->", README, flags=re.S)
    assert m is not None, f"README has no {name} block"
    return m.group(1)


def test_readme_busload_table_matches_the_computation():
    assert _block("busload") == busload.markdown_table()


def test_readme_frame_and_signal_tables_match_the_dbc():
    assert _block("frametable:frames") == frametable.markdown_frames()
    assert _block("frametable:signals") == frametable.markdown_signals()


def test_readme_quickstart_runs():
    code = re.search(r"Quickstart:\n\n```python\n(.*?)```", README, flags=re.S)
    assert code is not None
    namespace: dict = {}
    exec(compile(code.group(1), "README quickstart", "exec"), namespace)
    assert namespace["d"].ok and namespace["can_id"] == 0x103
