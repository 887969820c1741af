"""Crash-safe, deterministic file writes: temp file in the same folder, fsync, ``os.replace``, fsync the folder.

A reader (or a process killed at any instant) sees either the old file or the new one, never a torn one.
Parquet files are written with fixed options and no timestamps, so the same table gives the same bytes.
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any, BinaryIO

import pyarrow as pa
import pyarrow.parquet as pq

__all__ = ["TMP_MARK", "AtomicParquetWriter", "atomic_write_bytes", "atomic_write_json", "atomic_write_parquet",
           "json_bytes", "parquet_bytes", "remove_dead_temp_files"]

TMP_MARK = ".tmp-"  # temp files are ".<name>.<thread>.tmp-<pid>"; every scanner ignores names starting with "."
_TMP_PID = re.compile(re.escape(TMP_MARK) + r"(\d+)$")

# Fixed writer options (the ones LeRobot's own writer uses), spelled out so a pyarrow default change is visible.
_PARQUET_OPTIONS: dict[str, Any] = {
    "compression": "snappy",
    "use_dictionary": True,
    "version": "2.6",
    "data_page_version": "1.0",
    "write_statistics": True,
    "store_schema": True,
}


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _temp_beside(path: Path) -> Path:
    """A temp name beside ``path``, unique per process and thread (its folder is created if needed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    return path.with_name(f".{path.name}.{threading.get_ident()}{TMP_MARK}{os.getpid()}")


def _commit(fh: BinaryIO, tmp: Path, path: Path) -> None:
    """Flush, fsync and close ``fh`` (open on ``tmp``), rename ``tmp`` over ``path`` and fsync the folder."""
    fh.flush()
    os.fsync(fh.fileno())
    fh.close()
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _atomic_write(path: Path, write: Callable[[BinaryIO], None]) -> None:
    """Call ``write`` on a temp file beside ``path``, fsync it, and rename it over ``path``."""
    path = Path(path)
    tmp = _temp_beside(path)
    with open(tmp, "wb") as fh:
        write(fh)
        _commit(fh, tmp, path)


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that it appears whole or not at all.

    Args:
        path: Destination; its folder is created if needed.
        data: The complete file content.
    """
    _atomic_write(path, lambda fh: fh.write(data))


def parquet_bytes(table: pa.Table, row_group_size: int | None = None) -> bytes:
    """Serialise a table to Parquet bytes with the fixed writer options (deterministic for a given pyarrow).

    Args:
        table: The table; its schema metadata is kept as is.
        row_group_size: Rows per row group (default: pyarrow's, 1 Mi rows).
    """
    sink = io.BytesIO()
    pq.write_table(table, sink, row_group_size=row_group_size, **_PARQUET_OPTIONS)
    return sink.getvalue()


def atomic_write_parquet(path: Path, table: pa.Table) -> None:
    """Write ``table`` to ``path`` atomically with the fixed Parquet options (the bytes of :func:`parquet_bytes`,
    streamed to the temp file rather than held in memory)."""
    writer = AtomicParquetWriter(path, table.schema)
    writer.write(table)
    writer.commit()


class AtomicParquetWriter:
    """A Parquet file written piece by piece to a temp file beside ``path`` and renamed over it by :meth:`commit`,
    so that it appears whole or not at all while only the piece being written is in memory.

    Each :meth:`write` of up to 1 Mi rows is one row group; with the fixed options, the same sequence of tables
    gives the same bytes (one table gives those of :func:`parquet_bytes`).

    Args:
        path: Destination; its folder is created if needed.
        schema: Schema of every table written, with the file's key-value metadata.
    """

    def __init__(self, path: Path, schema: pa.Schema) -> None:
        self.path = Path(path)
        self._tmp = _temp_beside(self.path)
        self._fh = open(self._tmp, "wb")  # noqa: SIM115 - closed by commit() or abort()
        self._writer = pq.ParquetWriter(self._fh, schema, **_PARQUET_OPTIONS)

    def write(self, table: pa.Table) -> None:
        """Append ``table`` as the next row group (its schema must equal the writer's, metadata aside)."""
        self._writer.write_table(table)

    def commit(self) -> Path:
        """Finish the file, fsync it and rename it over ``path``; returns ``path``."""
        self._writer.close()
        _commit(self._fh, self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the temp file; ``path`` keeps its previous content."""
        self._writer.close()
        self._fh.close()
        self._tmp.unlink(missing_ok=True)


def _clean_json(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _clean_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean_json(v) for v in value]
    return value


def json_bytes(data: Any) -> bytes:
    """Canonical JSON: sorted keys, 4-space indent, UTF-8, trailing newline, NaN/inf written as ``null``."""
    text = json.dumps(_clean_json(data), indent=4, sort_keys=True, ensure_ascii=False, allow_nan=False)
    return (text + "\n").encode("utf-8")


def atomic_write_json(path: Path, data: Any) -> None:
    """Write canonical JSON (:func:`json_bytes`) to ``path`` atomically."""
    atomic_write_bytes(path, json_bytes(data))


def remove_dead_temp_files(folders: list[Path]) -> None:
    """Delete the temp files under ``folders`` left by killed processes (those whose pid no longer runs)."""
    for folder in folders:
        if not folder.is_dir():
            continue
        for path in folder.rglob(f".*{TMP_MARK}*"):
            match = _TMP_PID.search(path.name)
            if match and not _pid_alive(int(match.group(1))):
                path.unlink(missing_ok=True)


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
