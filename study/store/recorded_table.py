"""A stored table with a record of it: written with page checksums, read only if it verifies.

A table a folder's readers rely on (a results folder's ``metrics.parquet``, a tune folder's
``pareto.parquet``) is written by :func:`write_recorded_table`: Parquet with page checksums
(CRC-32 of every data page), moved into place atomically, and a *record* returned for the
folder's manifest to keep: the file's name, its size, its row count and the SHA-256 of its
bytes. :func:`read_recorded_table` reads it back only when every check passes, else raises
:class:`DamagedTableError` naming the file, what is wrong and how to fix it:

* no record (a folder written before its tables were recorded, or a rewrite interrupted
  before its table): there is nothing to verify the table with;
* a file larger than the limit the caller gives;
* a data page whose checksum fails (a flipped byte of a stored value);
* bytes whose SHA-256 differs from the record (a table edited and written again by hand, its
  page checksums valid);
* another row count than the record's (rows dropped).
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from study.errors import UsageError
from study.sim.series import encode_table
from study.store.folder_limits import check_size

__all__ = [
    "DamagedTableError",
    "is_record",
    "read_recorded_table",
    "table_record",
    "write_recorded_table",
]


class DamagedTableError(UsageError):
    """A recorded table that cannot be verified against its record, or fails to."""


def table_record(name: str, data: bytes, rows: int) -> dict[str, Any]:
    """The record of a table file ``name`` of content ``data`` holding ``rows`` rows.

    Parameters
    ----------
    name : str
        The file's name within its folder.
    data : bytes
        Its content.
    rows : int
        Its row count.

    Returns
    -------
    dict
        ``file``, ``bytes``, ``rows`` and ``sha256`` (hex).
    """
    return {
        "file": name,
        "bytes": len(data),
        "rows": rows,
        "sha256": hashlib.sha256(data).hexdigest(),
    }


def is_record(record: Any) -> bool:
    """Whether ``record`` has the fields of a :func:`table_record` (of the right types).

    Parameters
    ----------
    record : object
        What a manifest holds for a table (any JSON value, or None).

    Returns
    -------
    bool
        True if it is a mapping whose ``file`` and ``sha256`` are strs and whose ``rows`` and
        ``bytes`` are ints ≥ 0 (not bools, which JSON keeps apart), else False.
    """
    return (
        isinstance(record, Mapping)
        and isinstance(record.get("file"), str)
        and isinstance(record.get("sha256"), str)
        and all(_is_count(record.get(key)) for key in ("rows", "bytes"))
    )


def _is_count(value: Any) -> bool:
    """Whether ``value`` is an int ≥ 0 and not a bool."""
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def write_recorded_table(path: str | Path, table: pa.Table | pd.DataFrame) -> dict[str, Any]:
    """Write ``table`` to ``path`` atomically, with page checksums; return its record.

    Parameters
    ----------
    path : str or Path
        The file (its folder must exist).
    table : Table or DataFrame
        The table (a frame is written without its index).

    Returns
    -------
    dict
        Its :func:`table_record`, for the folder's manifest to keep.
    """
    from study.store.folder import write_bytes_atomic  # the store imports this module's users

    if isinstance(table, pd.DataFrame):
        table = pa.Table.from_pandas(table, preserve_index=False)
    path = Path(path)
    data = encode_table(table)
    write_bytes_atomic(path, data)
    return table_record(path.name, data, table.num_rows)


def read_recorded_table(
    path: str | Path,
    record: Any,
    *,
    limit: int,
    fix: str,
    unrecorded: str,
    holder: str = "the manifest",
) -> pa.Table:
    """The table of ``path``, verified against its ``record`` (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The file.
    record : Any
        What the folder's manifest keeps of it (a :func:`table_record`, if anything).
    limit : int
        The largest size the file may have, bytes.
    fix : str
        How to fix a refused table, ending every message.
    unrecorded : str
        What is wrong when there is no record (what was expected, why it may be missing).
    holder : str
        The file keeping the record, as messages name it.

    Returns
    -------
    Table
        The table, every check passed.

    Raises
    ------
    DamagedTableError
        If there is no record, or the file fails a check.
    FolderLimitError
        If the file is larger than ``limit``.
    """
    file = Path(path)

    def damaged(problem: str) -> DamagedTableError:
        return DamagedTableError(f"{file}: {problem}: {fix}")

    if not is_record(record):
        raise damaged(unrecorded)
    check_size(file, limit)
    data = file.read_bytes()
    try:
        table = pq.read_table(pa.BufferReader(data), page_checksum_verification=True)
    except (OSError, pa.ArrowException) as exc:
        raise damaged(f"unreadable or a page checksum fails ({exc})") from None
    if hashlib.sha256(data).hexdigest() != record["sha256"]:
        raise damaged(
            f"content ({len(data):,} bytes) differs from the SHA-256 {holder} records "
            f"({record['bytes']:,} bytes; edited or replaced after it was written)"
        )
    if table.num_rows != record["rows"]:
        raise damaged(f"{table.num_rows} rows, {holder} records {record['rows']}")
    return table
