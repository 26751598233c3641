"""Where each run's series is in a results folder's packs: ``timeseries/index.parquet``, cached.

A report reads the series of many runs, one at a time
(:func:`study.store.reading.load_timeseries`); each must be found without reading the
folder's rows chunks or every pack's central directory again. At a complete consolidation the
store writes the index of the live series (:func:`write_index`): one row per run with a
series, its pack, the offset of its member's local header in the pack, the member's size and
its SHA-256 (the one its run's row records). The manifest keeps the index's record
(:data:`MANIFEST_KEY`: size, rows, SHA-256, :mod:`study.store.recorded_table`).

:func:`locate` finds a run's entry through a per-folder cache (keyed by the folder and the
state of its manifest, its index and its two chunk folders, so a folder written again is read
again). A folder whose index is missing, unrecorded or fails its record (an interrupted study,
a folder edited by hand) has its index rebuilt in memory from the chunks' own records: the
latest record of each run in the rows chunks, located in its pack's central directory.
"""

from __future__ import annotations

import zipfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from study.errors import UsageError
from study.store.chunks import RUN_ID, SERIES_SHA256, chunk_files, chunk_name, member_name
from study.store.folder_limits import MAX_TABLE_BYTES, read_manifest
from study.store.recorded_table import read_recorded_table, write_recorded_table

__all__ = ["INDEX_FILE", "MANIFEST_KEY", "SeriesEntry", "forget", "locate", "write_index"]

INDEX_FILE = "index.parquet"
"""The index's name in ``timeseries/``."""
MANIFEST_KEY = "timeseries_index"
"""The manifest's entry recording the index: ``file``, ``bytes``, ``rows``, ``sha256``."""


@dataclass(frozen=True)
class SeriesEntry:
    """Where one run's series is: its pack's name, its member's header offset, size, SHA-256.

    Attributes
    ----------
    pack : str
        The pack's file name in ``timeseries/`` (``part-<seq>.zip``).
    offset : int
        Byte offset of the member's local file header in the pack.
    size : int
        The member's size, bytes (stored uncompressed).
    sha256 : str
        The SHA-256 (hex) of the member's bytes, as its run's record holds it.
    """

    pack: str
    offset: int
    size: int
    sha256: str


_CACHE: dict[str, tuple[tuple[Any, ...], dict[str, SeriesEntry]]] = {}


def _entries(folder: Path, live: Iterable[tuple[str, int, str]]) -> dict[str, SeriesEntry]:
    """Entries of ``(run id, chunk seq, series SHA-256)``, located in their packs."""
    by_seq: dict[int, list[tuple[str, str]]] = {}
    for run_id, seq, sha in live:
        by_seq.setdefault(seq, []).append((run_id, sha))
    out: dict[str, SeriesEntry] = {}
    for seq, runs in sorted(by_seq.items()):
        name = chunk_name(seq, ".zip")
        try:
            with zipfile.ZipFile(folder / "timeseries" / name) as pack:
                infos = {info.filename: info for info in pack.infolist()}
        except (OSError, zipfile.BadZipFile, ValueError):
            continue  # a damaged pack: its runs have no entry (a rerun recomputes them)
        for run_id, sha in runs:
            info = infos.get(member_name(run_id))
            if info is not None:
                out[run_id] = SeriesEntry(name, info.header_offset, info.file_size, sha)
    return out


def write_index(folder: Path, live: Iterable[tuple[str, int, str]]) -> dict[str, Any]:
    """Write ``timeseries/index.parquet`` for the live series; return its record.

    Parameters
    ----------
    folder : Path
        The results folder.
    live : iterable of tuple
        ``(run id, chunk seq, series SHA-256)`` of every run with a stored series.

    Returns
    -------
    dict
        The index's record, for the manifest (:data:`MANIFEST_KEY`).
    """
    entries = _entries(folder, live)
    table = pa.table(
        {
            "run_id": pa.array(list(entries), pa.string()),
            "pack": pa.array([e.pack for e in entries.values()], pa.string()),
            "offset": pa.array([e.offset for e in entries.values()], pa.int64()),
            "size": pa.array([e.size for e in entries.values()], pa.int64()),
            "sha256": pa.array([e.sha256 for e in entries.values()], pa.string()),
        }
    )
    return write_recorded_table(folder / "timeseries" / INDEX_FILE, table)


def _stamp(folder: Path) -> tuple[Any, ...]:
    stamp: list[Any] = []
    for path in (
        folder / "manifest.json",
        folder / "timeseries" / INDEX_FILE,
        folder / "runs",
        folder / "timeseries",
    ):
        try:
            info = path.stat()
            stamp.append((info.st_ino, info.st_mtime_ns, info.st_size))
        except OSError:
            stamp.append(None)
    return tuple(stamp)


def _recorded(folder: Path) -> dict[str, SeriesEntry] | None:
    """The entries of the folder's recorded index (None: none that verifies)."""
    try:
        manifest = read_manifest(folder)
        record = None if manifest is None else manifest.get(MANIFEST_KEY)
        table = read_recorded_table(
            folder / "timeseries" / INDEX_FILE,
            record,
            limit=MAX_TABLE_BYTES,
            fix="rebuilt from the chunks",
            unrecorded="no record",
        )
        columns = {name: table.column(name).to_pylist() for name in table.column_names}
        return {
            run_id: SeriesEntry(pack, offset, size, sha)
            for run_id, pack, offset, size, sha in zip(
                columns["run_id"],
                columns["pack"],
                columns["offset"],
                columns["size"],
                columns["sha256"],
                strict=True,
            )
        }
    except (UsageError, OSError, ValueError, KeyError, pa.ArrowException):
        return None


def _rebuilt(folder: Path) -> dict[str, SeriesEntry]:
    """Entries from the rows chunks' records (the latest of each run), an unreadable one skipped."""
    latest: dict[str, tuple[int, str]] = {}
    for seq, file in chunk_files(folder / "runs", ".parquet").items():
        try:
            table = pq.read_table(
                file, columns=[RUN_ID, SERIES_SHA256], page_checksum_verification=True
            )
        except (OSError, pa.ArrowException, KeyError, ValueError):
            continue
        for run_id, sha in zip(*(table.column(i).to_pylist() for i in range(2)), strict=True):
            latest[run_id] = (seq, sha or "")
    return _entries(folder, ((r, seq, sha) for r, (seq, sha) in latest.items() if sha))


def locate(folder: str | Path, run_id: str) -> SeriesEntry | None:
    """Where run ``run_id``'s series is in ``folder`` (None: no series stored for it).

    Parameters
    ----------
    folder : str or Path
        The results folder.
    run_id : str
        The run's id.

    Returns
    -------
    SeriesEntry or None
        The run's entry in the folder's index (the recorded one if it verifies, else one
        rebuilt from the chunks' records), None if the run has no series there.
    """
    folder = Path(folder)
    key = str(folder.resolve())
    stamp = _stamp(folder)
    cached = _CACHE.get(key)
    if cached is None or cached[0] != stamp:
        entries = _recorded(folder)
        cached = (stamp, entries if entries is not None else _rebuilt(folder))
        _CACHE[key] = cached
    return cached[1].get(run_id)


def forget(folder: str | Path) -> None:
    """Drop the cached index of ``folder`` (it is being rewritten).

    Parameters
    ----------
    folder : str or Path
        The results folder (the cache is keyed by its resolved path).
    """
    _CACHE.pop(str(Path(folder).resolve()), None)
