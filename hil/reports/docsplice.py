"""Generated sections of a document: text between a BEGIN and an END marker, replaced whole.

``hil reproduce`` and ``hil compare`` both keep their tables in docs/reproduction.md, each
between its own pair of markers; this is the one place that splices them in.
"""

from __future__ import annotations

from pathlib import Path


def splice(text: str, begin: str, end: str, body: str) -> str:
    """``text`` with what lies between the first ``begin`` and the first ``end`` after it
    replaced by ``body`` (the markers stay). ValueError names a marker that is missing."""
    i = text.find(begin)
    if i < 0:
        raise ValueError(f"marker {begin!r} not found")
    j = text.find(end, i + len(begin))
    if j < 0:
        raise ValueError(f"marker {end!r} not found after {begin!r}")
    return text[: i + len(begin)] + body + text[j:]


def update_file(path: Path, begin: str, end: str, body: str,
                missing: str | None = None) -> bool:
    """Splice ``body`` into the file ``path`` between its markers; True if the file changed.
    ``missing``: a missing file is first written with this text (which holds the markers);
    without it, a missing file is an error (FileNotFoundError)."""
    path = Path(path)
    if missing is not None and not path.exists():
        path.write_text(missing, encoding="utf-8")
    text = path.read_text(encoding="utf-8")
    try:
        new = splice(text, begin, end, body)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc
    if new == text:
        return False
    path.write_text(new, encoding="utf-8")
    return True
