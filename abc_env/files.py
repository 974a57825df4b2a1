"""Atomic file writes: every file abc_env writes appears whole or not at all.

A file is written to a hidden temporary name beside its destination (``.NAME.tmp``),
flushed to disk, then renamed over the destination with ``os.replace`` (atomic on POSIX
and Windows). A process killed mid-write leaves the old file, or none, and a temporary
that the next write replaces; never a partial file. Records (append-only JSONL), tables,
figures, GIFs, the suite's report and training checkpoints all go through here.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any


def temporary_path(path: str | Path) -> Path:
    """The hidden temporary name used while ``path`` is written: ``.NAME.tmp`` beside it."""
    path = Path(path)
    return path.with_name(f".{path.name}.tmp")


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path to write; on success it is renamed to ``path``.

    For libraries that write to a path themselves (``figure.savefig``, ``Image.save``,
    ``model.save``). On an exception the temporary is removed and ``path`` is untouched.

    Args:
        path: the destination file; its folder must exist.

    Yields:
        The temporary path (same folder, so the rename never crosses file systems).
    """
    path = Path(path)
    temporary = temporary_path(path)
    try:
        yield temporary
        with open(temporary, "rb+") as handle:  # data on disk before the rename
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


@contextmanager
def atomic_open(path: str | Path, mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """Open a temporary file for writing; on success it replaces ``path``.

    Args:
        path: the destination file.
        mode: ``"w"`` (text) or ``"wb"`` (binary).
        **kwargs: passed to :func:`open` (``encoding``, ``newline``).

    Yields:
        The open file handle.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open: mode must be 'w' or 'wb', got {mode!r}")
    if mode == "w":
        kwargs.setdefault("encoding", "utf-8")
    with atomic_path(path) as temporary, open(temporary, mode, **kwargs) as handle:
        yield handle
        handle.flush()


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_open(path, "w") as handle:
        handle.write(text)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as handle:
        handle.write(data)
