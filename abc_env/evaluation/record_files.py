"""The record files: an append-only JSON-lines log that survives being killed, and CSV tables.

Runs are appended to the log one line each, flushed and fsynced as each run ends; a run
killed mid-write leaves at most one partial last line, which reading skips and
reopening cuts off. Tables are written whole through :mod:`abc_env.files` (atomically).
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from abc_env.files import atomic_open

__all__ = ["RecordLog", "read_jsonl", "write_csv"]


def write_csv(path: str | Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write rows (dicts with the same keys) as CSV, atomically (:func:`abc_env.files.atomic_open`).

    Args:
        path: destination file.
        rows: the table; the first row's keys name the columns.
    """
    with atomic_open(path, "w", newline="") as handle:
        if rows:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)


def read_jsonl(path: str | Path, *, repair: bool = False) -> list[dict[str, Any]]:
    """Read the records of a JSON-lines file, ignoring a truncated last line.

    A run killed mid-write leaves at most one partial line at the end; it is skipped
    (and, with ``repair``, cut off the file so that appending starts on a fresh line).

    Args:
        path: the file (a missing file reads as no records).
        repair: truncate the file after its last complete line.

    Returns:
        The parsed records, in file order.
    """
    path = Path(path)
    if not path.exists():
        return []
    data = path.read_bytes()
    records, good_end, offset = [], 0, 0
    for line in data.splitlines(keepends=True):
        offset += len(line)
        if not line.endswith(b"\n"):
            break  # a partial last line
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(record, dict):
            records.append(record)
        good_end = offset
    if repair and good_end < len(data):
        with path.open("r+b") as handle:
            handle.truncate(good_end)
    return records


class RecordLog:
    """An append-only JSON-lines file of run records that survives being killed.

    Opening it reads the records already there (a truncated last line, left by a
    killed run, is cut off); calling it appends one record as one line and flushes it to
    disk before returning, so every finished run is kept.

    Args:
        path: the ``.jsonl`` file (created with its directory if missing).

    Attributes:
        records: the records that were in the file when it was opened.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.records = read_jsonl(self.path, repair=True)
        self._handle = self.path.open("a", encoding="utf-8")

    def __call__(self, record: Mapping[str, Any]) -> None:
        """Append ``record`` as one line and flush it to disk."""
        self._handle.write(json.dumps(record, allow_nan=False) + "\n")
        self._handle.flush()
        os.fsync(self._handle.fileno())

    def close(self) -> None:
        """Close the file."""
        self._handle.close()

    def __enter__(self) -> RecordLog:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
