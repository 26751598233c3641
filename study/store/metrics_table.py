"""A results folder's consolidated table, ``metrics.parquet``: written with a record, read verified.

:func:`write_metrics_table` writes the table with page checksums (CRC-32 of every data page)
and its key-value metadata naming the runs it holds (``afsmc.runs_sha256``, the hash of their
fingerprints that the manifest's ``fingerprints.runs_sha256`` also holds), and returns the
record the manifest keeps under :data:`MANIFEST_KEY`: the file's name, its size, its row
count and the SHA-256 of its bytes.

:func:`read_metrics_table` is the one reader of the table. It refuses, with
:class:`DamagedTableError` naming the file, what is wrong and how to fix it (run the same
study again into the folder: the runs' own files are reused, the table and the manifest are
rewritten), what :func:`study.store.recorded_table.read_recorded_table` refuses (no record: a folder
written by an older afsmc-study, which recorded none, or a rewrite interrupted before its
table; a file larger than :data:`study.store.folder_limits.MAX_TABLE_BYTES`; a failed page checksum;
bytes whose SHA-256 differs from the record; another row count than the record's), and:

* another row count than the manifest's ``n_runs`` (rows dropped);
* a table of other runs than the manifest's (an older table left by an interrupted rewrite
  under a manifest edited to say ``complete: true``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa

from study.store.folder_limits import MAX_TABLE_BYTES
from study.store.recorded_table import (
    DamagedTableError,
    read_recorded_table,
    write_recorded_table,
)
from study.store.recorded_table import table_record as _table_record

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


def _damaged(file: Path, problem: str) -> DamagedTableError:
    return DamagedTableError(f"{file}: {problem}: {_FIX}")


def table_record(data: bytes, rows: int) -> dict[str, Any]:
    """The manifest's record of a table file of content ``data`` holding ``rows`` rows.

    Parameters
    ----------
    data : bytes
        The file's content.
    rows : int
        The number of rows of the table it holds.

    Returns
    -------
    dict
        ``file`` (:data:`TABLE_FILE`), ``bytes``, ``rows`` and ``sha256`` (hex), as
        :func:`study.store.recorded_table.table_record` gives them.
    """
    return _table_record(TABLE_FILE, data, rows)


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
    if isinstance(table, pd.DataFrame):
        table = pa.Table.from_pandas(table, preserve_index=False)
    if runs_sha256:
        metadata = {**(table.schema.metadata or {}), _RUNS_KEY: runs_sha256.encode()}
        table = table.replace_schema_metadata(metadata)
    return write_recorded_table(Path(folder) / TABLE_FILE, table)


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
        If the file is larger than :data:`study.store.folder_limits.MAX_TABLE_BYTES`.
    """
    file = Path(folder) / TABLE_FILE
    if not file.is_file():
        raise FileNotFoundError(f"{Path(folder)}: no {TABLE_FILE} (is this a results folder?)")
    table = read_recorded_table(
        file,
        manifest.get(MANIFEST_KEY),
        limit=MAX_TABLE_BYTES,
        fix=_FIX,
        unrecorded=(
            f"manifest.json records no {MANIFEST_KEY!r} (its size, row count and SHA-256), "
            "expected the record of the table written with it (the folder was written by an "
            "older afsmc-study, or a rewrite of it was interrupted)"
        ),
    )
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
