""".npz files written and read in bounded chunks of rows (issue 14 item 2: missions of any length).

Owns :class:`NpzStream`, the writer: each array's rows are appended to a raw part file beside
the target as they come (``.NAME.npz.ARRAY.part``), and :meth:`NpzStream.finish` packs the
parts into the ``.npz`` in 256 KiB copies (each member an ``.npy`` with the final shape, as
``np.savez`` / ``np.savez_compressed`` write them: ``np.load`` reads the same arrays), then
removes the parts. Memory: one copy buffer, whatever the length. A process killed before
``finish`` leaves its parts and no ``.npz`` (the reader finds none, as before; the next run
removes them, :func:`remove_parts`).

Owns :func:`iter_rows`, the reader: the rows of several members of an ``.npz`` chunk by chunk
(uncompressed or deflated members alike), without loading a member whole. Pure numpy and
zipfile: no clocks, nothing of the processes.
"""

from __future__ import annotations

import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

COPY_BYTES = 1 << 18  # 256 KiB: what the packing holds at once


def part_path(target: Path, name: str) -> Path:
    target = Path(target)
    return target.with_name(f".{target.name}.{name}.part")


def remove_parts(target: Path) -> None:
    """Remove what an earlier, interrupted writer of ``target`` left."""
    target = Path(target)
    for p in target.parent.glob(f".{target.name}.*.part"):
        p.unlink(missing_ok=True)


class NpzStream:
    """Rows of named arrays streamed to ``target`` (``fields``: name -> (dtype, row shape);
    the order of the members). ``compress``: deflate the members (``np.savez_compressed``;
    ``level``: the zlib level, default 6 as there)."""

    def __init__(self, target: Path, fields: dict[str, tuple[str, tuple[int, ...]]],
                 compress: bool = False, level: int | None = None) -> None:
        self.target = Path(target)
        self.fields = {k: (np.dtype(d), tuple(s)) for k, (d, s) in fields.items()}
        self.compress, self.level = compress, level
        self.rows = dict.fromkeys(self.fields, 0)
        remove_parts(self.target)
        self._fh = {k: open(part_path(self.target, k), "wb") for k in self.fields}

    def append(self, **arrays: np.ndarray) -> None:
        """Append rows to some of the arrays (each of its dtype and row shape)."""
        for k, a in arrays.items():
            dtype, shape = self.fields[k]
            a = np.ascontiguousarray(a, dtype=dtype)
            if a.shape[1:] != shape:
                raise ValueError(f"{self.target.name}: {k} rows of shape {a.shape[1:]}, "
                                 f"expected {shape}")
            self._fh[k].write(a.tobytes())
            self.rows[k] += len(a)

    def discard(self) -> None:
        """Drop every row written so far (the records start again)."""
        for k, fh in self._fh.items():
            fh.seek(0)
            fh.truncate()
            self.rows[k] = 0

    def part_file(self, name: str) -> Path:
        """The raw bytes of ``name`` so far (little-endian for the usual dtypes on x86)."""
        self._fh[name].flush()
        return part_path(self.target, name)

    def finish(self, scalars: dict[str, float] | None = None, keep_parts: bool = False) -> Path:
        """Write the ``.npz`` (the arrays, then ``scalars`` as 0-d arrays); remove the parts
        unless ``keep_parts`` (then :meth:`close` does)."""
        for fh in self._fh.values():
            fh.flush()
        comp = zipfile.ZIP_DEFLATED if self.compress else zipfile.ZIP_STORED
        with zipfile.ZipFile(self.target, mode="w", compression=comp, allowZip64=True,
                             compresslevel=self.level if self.compress else None) as zf:
            for k, (dtype, shape) in self.fields.items():
                header = {"descr": np.lib.format.dtype_to_descr(dtype), "fortran_order": False,
                          "shape": (self.rows[k], *shape)}
                with zf.open(k + ".npy", "w", force_zip64=True) as out, \
                        open(part_path(self.target, k), "rb") as src:
                    np.lib.format.write_array_header_1_0(out, header)
                    while chunk := src.read(COPY_BYTES):
                        out.write(chunk)
            for k, v in (scalars or {}).items():
                with zf.open(k + ".npy", "w", force_zip64=True) as out:
                    np.lib.format.write_array(out, np.asanyarray(v))
        if not keep_parts:
            self.close()
        return self.target

    def close(self) -> None:
        """Close and remove the part files."""
        for fh in self._fh.values():
            fh.close()
        remove_parts(self.target)


def iter_rows(path: Path, names: list[str], rows: int) -> Iterator[dict[str, np.ndarray]]:
    """The rows of members ``names`` of the ``.npz`` at ``path``, ``rows`` at a time (the
    members may differ in length: a shorter one yields empty arrays once it is done). 0-d
    members are not for this: read them with ``np.load``."""
    with zipfile.ZipFile(path) as zf:
        fhs, heads = {}, {}
        try:
            for k in names:
                fh = zf.open(k + ".npy")
                version = np.lib.format.read_magic(fh)
                shape, fortran, dtype = (np.lib.format.read_array_header_1_0(fh)
                                         if version == (1, 0)
                                         else np.lib.format.read_array_header_2_0(fh))
                if fortran or not shape:
                    raise ValueError(f"{path}: {k} is not a C-order array of rows")
                fhs[k], heads[k] = fh, (shape, dtype)
            left = {k: shape[0] for k, (shape, _) in heads.items()}
            while any(left.values()):
                out = {}
                for k, fh in fhs.items():
                    shape, dtype = heads[k]
                    m = min(rows, left[k])
                    size = int(np.prod(shape[1:], dtype=np.int64)) * dtype.itemsize
                    data = fh.read(m * size)
                    if len(data) != m * size:
                        raise ValueError(f"{path}: {k} ends early")
                    out[k] = np.frombuffer(data, dtype=dtype).reshape((m, *shape[1:]))
                    left[k] -= m
                yield out
        finally:
            for fh in fhs.values():
                fh.close()


def member_shape(path: Path, name: str) -> tuple[int, ...]:
    """The shape of member ``name`` of the ``.npz`` at ``path`` (its header only)."""
    with zipfile.ZipFile(path) as zf, zf.open(name + ".npy") as fh:
        version = np.lib.format.read_magic(fh)
        read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                else np.lib.format.read_array_header_2_0)
        return tuple(read(fh)[0])
