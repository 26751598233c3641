"""A tune folder's ``pareto.parquet``: written with its record in ``tune.json``, read verified.

:func:`write_tune_table` writes the table of :func:`study.tune.search.tune` through
:func:`study.store.recorded_table.write_recorded_table` (page checksums, an atomic move) and keeps
its record (file, size, row count, SHA-256) in the folder's ``tune.json`` under
:data:`RECORD_KEY`, the way a results folder's manifest records ``metrics.parquet``.

:func:`read_tune_table` is the one reader of the table (the report's tuning section reads
through it): ``tune.json`` within :data:`study.store.folder_limits.MAX_MANIFEST_BYTES`, then the
table verified against the record, else :class:`~study.store.recorded_table.DamagedTableError`
naming the file. A folder tuned by an older afsmc-study has no record and is refused like a
damaged one: rerunning ``afsmc-study tune`` with the same config into it rewrites the table
and its record (the trials are reused from ``tune.db``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from study.store.folder_limits import MAX_MANIFEST_BYTES, MAX_TABLE_BYTES, check_size
from study.store.recorded_table import DamagedTableError, read_recorded_table, write_recorded_table

__all__ = [
    "META_FILE",
    "RECORD_KEY",
    "TABLE_FILE",
    "read_tune_meta",
    "read_tune_table",
    "write_tune_meta",
    "write_tune_table",
]

TABLE_FILE = "pareto.parquet"
META_FILE = "tune.json"
RECORD_KEY = "pareto_table"
"""``tune.json``'s entry recording the table: ``file``, ``bytes``, ``rows``, ``sha256``."""
_FIX = (
    "run afsmc-study tune with the same config into the folder again to rewrite it "
    "(its trials are reused)"
)


def read_tune_meta(folder: str | Path) -> dict[str, Any] | None:
    """The folder's ``tune.json`` (None: it has none).

    Parameters
    ----------
    folder : str or Path
        A tune folder.

    Returns
    -------
    dict or None
        The JSON object of its ``tune.json``; None when the folder has none.

    Raises
    ------
    DamagedTableError
        If the file is not a JSON object.
    FolderLimitError
        If it is larger than :data:`study.store.folder_limits.MAX_MANIFEST_BYTES`.
    """
    file = Path(folder) / META_FILE
    if not file.is_file():
        return None
    check_size(file, MAX_MANIFEST_BYTES)
    try:
        meta = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError) as exc:
        raise DamagedTableError(
            f"{file}: unreadable ({exc}), expected the JSON written by afsmc-study tune: {_FIX}"
        ) from None
    if not isinstance(meta, dict):
        raise DamagedTableError(
            f"{file}: a JSON {type(meta).__name__}, expected the object written by "
            f"afsmc-study tune: {_FIX}"
        )
    return meta


def write_tune_meta(folder: str | Path, meta: Mapping[str, Any]) -> None:
    """Write the folder's ``tune.json`` atomically (the folder must exist).

    Parameters
    ----------
    folder : str or Path
        The tune folder.
    meta : Mapping
        The content, JSON-serialisable (written indented, replacing the file).
    """
    from study.store.folder import write_bytes_atomic  # the store imports the recorded tables

    text = json.dumps(dict(meta), indent=2)
    write_bytes_atomic(Path(folder) / META_FILE, text.encode("utf-8"))


def write_tune_table(folder: str | Path, table: pd.DataFrame) -> dict[str, Any]:
    """Write ``folder/pareto.parquet`` and record it in ``folder/tune.json``; return the record.

    Parameters
    ----------
    folder : str or Path
        The tune folder (its ``tune.json`` written by :func:`study.tune.search.tune` first).
    table : DataFrame
        The tune table.

    Returns
    -------
    dict
        The record kept in ``tune.json`` under :data:`RECORD_KEY`.
    """
    record = write_recorded_table(Path(folder) / TABLE_FILE, table)
    write_tune_meta(folder, {**(read_tune_meta(folder) or {}), RECORD_KEY: record})
    return record


def read_tune_table(folder: str | Path) -> pd.DataFrame | None:
    """The verified ``folder/pareto.parquet`` (None: the folder has none).

    Parameters
    ----------
    folder : str or Path
        A tune folder.

    Returns
    -------
    DataFrame or None
        The table, every check passed.

    Raises
    ------
    DamagedTableError
        If the table cannot be verified (no ``tune.json`` or no record in it: a folder of an
        older afsmc-study) or fails to (a damaged, truncated or hand-edited file).
    FolderLimitError
        If ``tune.json`` or the table exceeds its limit.
    """
    file = Path(folder) / TABLE_FILE
    if not file.is_file():
        return None
    meta = read_tune_meta(folder) or {}
    table = read_recorded_table(
        file,
        meta.get(RECORD_KEY),
        limit=MAX_TABLE_BYTES,
        fix=_FIX,
        unrecorded=(
            f"{META_FILE} records no {RECORD_KEY!r} (its size, row count and SHA-256), "
            "expected the record of the table written with it (the folder was tuned by an "
            "older afsmc-study)"
        ),
        holder=META_FILE,
    )
    return table.to_pandas()
