"""A results folder's consolidated table, ``metrics.parquet``: written with a record, read verified.

:func:`write_metrics_table` writes the table with page checksums (CRC-32 of every data page)
and its key-value metadata naming the runs it holds (``afsmc.runs_sha256``, the hash of their
fingerprints that the manifest's ``fingerprints.runs_sha256`` also holds), and returns the
record the manifest keeps under :data:`MANIFEST_KEY`: the file's name, its size, its row
count and the SHA-256 of its bytes.

:func:`read_metrics_table` is the one reader of the table. It refuses, with
:class:`DamagedTableError` naming the file, what is wrong and how to fix it (run the same
study again into the folder: the runs' own files are reused, the table and the manifest are
rewritten):

* a manifest without the record (a folder written by an older afsmc-study, which recorded
  none, or a rewrite interrupted before its table: there is nothing to verify the table with);
* a file larger than :data:`study.folder_limits.MAX_TABLE_BYTES`;
* a data page whose checksum fails (a flipped byte of a stored value);
* bytes whose SHA-256 differs from the record (a table edited and written again by hand, its
  page checksums valid);
* another row count than the record's or the manifest's ``n_runs`` (rows dropped);
* a table of other runs than the manifest's (an older table left by an interrupted rewrite
  under a manifest edited to say ``complete: true``).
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
from study.folder_limits import MAX_TABLE_BYTES, check_size
from study.series import encode_table

__all__ = [
    "MANIFEST_KEY",
    "TABLE_FILE",
    "DamagedTableError",
    "read_metrics_table",
    "table_record",
    "write_metrics_table",
]

TABLE_FILE = "metrics.parquet"
MANIFEST_KEY = "metrics_table"
"""The manifest's entry recording the table: ``file``, ``bytes``, ``rows``, ``sha256``."""
_RUNS_KEY = b"afsmc.runs_sha256"
_FIX = "run the same study again into the folder to rebuild it (its runs are reused)"


class DamagedTableError(UsageError):
    """A consolidated table that cannot be verified against its manifest, or fails to."""


def _damaged(file: Path, problem: str) -> DamagedTableError:
    return DamagedTableError(f"{file}: {problem}: {_FIX}")


def table_record(data: bytes, rows: int) -> dict[str, Any]:
    """The manifest's record of a table file of content ``data`` holding ``rows`` rows."""
    return {
        "file": TABLE_FILE,
        "bytes": len(data),
        "rows": rows,
        "sha256": hashlib.sha256(data).hexdigest(),
    }


def write_metrics_table(
    folder: str | Path, table: pa.Table | pd.DataFrame, runs_sha256: str = ""
) -> dict[str, Any]:
    """Write ``folder/metrics.parquet`` atomically, with page checksums; return its record.

    Parameters
    ----------
    folder : str or Path
        The results folder (it must exist).
    table : Table or DataFrame
        The consolidated table.
    runs_sha256 : str
        The hash of the runs' fingerprints (the manifest's ``fingerprints.runs_sha256``),
        kept in the file's metadata; empty: none.

    Returns
    -------
    dict
        The record to keep in the manifest under :data:`MANIFEST_KEY`.
    """
    from study.store import write_bytes_atomic  # the store imports this module

    if isinstance(table, pd.DataFrame):
        table = pa.Table.from_pandas(table, preserve_index=False)
    if runs_sha256:
        metadata = {**(table.schema.metadata or {}), _RUNS_KEY: runs_sha256.encode()}
        table = table.replace_schema_metadata(metadata)
    data = encode_table(table)
    write_bytes_atomic(Path(folder) / TABLE_FILE, data)
    return table_record(data, table.num_rows)


def _record(file: Path, manifest: Mapping[str, Any]) -> Mapping[str, Any]:
    record = manifest.get(MANIFEST_KEY)
    if (
        not isinstance(record, Mapping)
        or not isinstance(record.get("sha256"), str)
        or not isinstance(record.get("rows"), int)
        or not isinstance(record.get("bytes"), int)
    ):
        raise _damaged(
            file,
            f"manifest.json records no {MANIFEST_KEY!r} (its size, row count and SHA-256), "
            "expected the record of the table written with it (the folder was written by an "
            "older afsmc-study, or a rewrite of it was interrupted)",
        )
    return record


def read_metrics_table(folder: str | Path, manifest: Mapping[str, Any]) -> pd.DataFrame:
    """The verified ``folder/metrics.parquet`` (see the module docstring).

    Parameters
    ----------
    folder : str or Path
        The results folder.
    manifest : mapping
        Its parsed ``manifest.json``.

    Returns
    -------
    DataFrame
        The table, every check passed.

    Raises
    ------
    FileNotFoundError
        If the folder has no ``metrics.parquet``.
    DamagedTableError
        If the table cannot be verified, or fails a check.
    FolderLimitError
        If the file is larger than :data:`study.folder_limits.MAX_TABLE_BYTES`.
    """
    file = Path(folder) / TABLE_FILE
    if not file.is_file():
        raise FileNotFoundError(f"{Path(folder)}: no {TABLE_FILE} (is this a results folder?)")
    record = _record(file, manifest)
    check_size(file, MAX_TABLE_BYTES)
    data = file.read_bytes()
    try:
        table = pq.read_table(pa.BufferReader(data), page_checksum_verification=True)
    except (OSError, pa.ArrowException) as exc:
        raise _damaged(file, f"unreadable or a page checksum fails ({exc})") from None
    if hashlib.sha256(data).hexdigest() != record["sha256"]:
        raise _damaged(
            file,
            f"content ({len(data):,} bytes) differs from the SHA-256 the manifest records "
            f"({record['bytes']:,} bytes; edited or replaced after it was written)",
        )
    if table.num_rows != record["rows"]:
        raise _damaged(file, f"{table.num_rows} rows, the manifest records {record['rows']}")
    n_runs = manifest.get("n_runs")
    if isinstance(n_runs, int) and table.num_rows != n_runs:
        raise _damaged(file, f"{table.num_rows} rows, the manifest's study has {n_runs} runs")
    stored = (table.schema.metadata or {}).get(_RUNS_KEY, b"").decode()
    fingerprints = manifest.get("fingerprints")
    expected = fingerprints.get("runs_sha256") if isinstance(fingerprints, Mapping) else None
    if stored and expected and stored != expected:
        raise _damaged(
            file,
            "holds other runs than the manifest describes (runs_sha256 "
            f"{stored[:12]}…, the manifest's {str(expected)[:12]}…: a table left by an "
            "interrupted rewrite)",
        )
    return table.to_pandas()
