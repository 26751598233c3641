"""The files of a results folder that hold its runs: rows chunks and series packs, by the thousand.

A study of 100,000 runs stored one file per run and series (layout 1) made 200,000 files and
cost the parent process ~5 ms per run in file-system calls. Layout 2 (:data:`LAYOUT_VERSION`)
stores runs by *chunk*, one sequence number ``<seq>`` per chunk:

``runs/part-<seq>.parquet`` (:func:`encode_rows`, :func:`read_rows`)
    The rows of many runs (scenario and metric columns, as ``metrics.parquet``) and, per run,
    its integrity record in the columns :data:`RECORD_COLUMNS`: its run id, its fingerprint,
    the key of its fingerprint parts, the SHA-256 of its series and the SHA-256 of its row
    (:func:`study.store.run_row.row_sha256`, binding the row to the run id, fingerprint and
    series SHA-256 beside it). The fingerprint parts are shared by every run of a controller
    but for their ``spec`` (the run id): they are stored once per distinct value in the file's
    key-value metadata (:data:`PARTS_KEY`), keyed by their SHA-256, so a chunk of 1,000 runs of
    one controller holds them once.
``timeseries/part-<seq>.zip`` (:func:`encode_pack`)
    A ZIP archive (stdlib :mod:`zipfile`, ``ZIP_STORED``: no compression on top of the
    members' own zstd) whose members ``<run_id>.parquet`` are the workers' encoded series
    unchanged (:class:`study.sim.series.EncodedSeries`): each stays a Parquet file with page
    CRCs, its SHA-256 recorded in its run's row, and ZIP's own CRC-32 on top. The pack is
    written before its rows chunk, so a chunk never names a series not yet stored.

Why this shape: Parquet and ZIP are both readable by any tool; a rows chunk is read whole at
once by a resume (one read per 1,000 runs), while a report reads single series, which a ZIP's
central directory (or the folder's index, :mod:`study.store.series_index`) locates without
reading the rest of the pack; the members' bytes stay exactly what the worker encoded, so no
run's series is decoded or re-encoded by the parent process.

A run may have records in several chunks (recomputed into a later chunk after a code change
or damage); within a chunk, a later row supersedes an earlier one. Which record is live is
decided by :meth:`study.store.folder.ResultStore.verify` (the latest that verifies).
"""

from __future__ import annotations

import hashlib
import io
import json
import re
import struct
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from study.sim.series import encode_table
from study.store.run_row import row_sha256

__all__ = [
    "LAYOUT_VERSION",
    "PARTS_KEY",
    "RECORD_COLUMNS",
    "ChunkRecord",
    "PartsCatalogue",
    "chunk_files",
    "chunk_name",
    "chunk_seq",
    "encode_pack",
    "encode_rows",
    "encode_rows_table",
    "member_name",
    "read_member",
    "read_rows",
    "readable_run_ids",
    "select_rows",
]

LAYOUT_VERSION = 2
"""The layout of the runs' files: 2 = chunks (this module); 1 = one file per run and series."""
PARTS_KEY = "afsmc.parts"
"""A rows chunk's metadata key: JSON object, parts key → fingerprint parts without ``spec``."""
_LAYOUT_KEY = "afsmc.layout"
RUN_ID = "_afsmc_run_id"
FINGERPRINT = "_afsmc_fingerprint"
PARTS = "_afsmc_parts"
SERIES_SHA256 = "_afsmc_timeseries_sha256"
ROW_SHA256 = "_afsmc_row_sha256"
RECORD_COLUMNS = (RUN_ID, FINGERPRINT, PARTS, SERIES_SHA256, ROW_SHA256)
"""The integrity record of each row of a rows chunk, after the row's own columns."""
_PART = re.compile(r"part-(\d{6,})\.(parquet|zip)")
_LOCAL_HEADER = struct.Struct("<4s2B4HL2L2H")  # a ZIP local file header, 30 bytes


def chunk_name(seq: int, suffix: str) -> str:
    """The file name of chunk ``seq`` ending in ``suffix``: ``part-000012.zip``.

    Parameters
    ----------
    seq : int
        The chunk's sequence number (at least six digits, zero-padded).
    suffix : str
        The file's ending, dot included: ``".parquet"`` (rows) or ``".zip"`` (series pack).

    Returns
    -------
    str
        ``part-<seq><suffix>``.
    """
    return f"part-{seq:06d}{suffix}"


def chunk_seq(path: Path) -> int | None:
    """The sequence number of a chunk file (None: not a chunk's name).

    Parameters
    ----------
    path : Path
        A file; only its name is looked at.

    Returns
    -------
    int or None
        The ``<seq>`` of a name ``part-<seq>.parquet`` or ``part-<seq>.zip`` (six digits or
        more), else None.
    """
    match = _PART.fullmatch(path.name)
    return int(match.group(1)) if match else None


def chunk_files(folder: Path, suffix: str) -> dict[int, Path]:
    """The chunk files of ``folder`` ending in ``suffix``, by sequence number.

    Parameters
    ----------
    folder : Path
        The folder searched (not its subfolders): ``runs`` or ``timeseries``.
    suffix : str
        The files' ending, dot included: ``".parquet"`` or ``".zip"``.

    Returns
    -------
    dict
        Sequence number → path, in increasing order; names that are not a chunk's
        (:func:`chunk_seq`) are left out.
    """
    found = {}
    for path in folder.glob(f"part-*{suffix}"):
        seq = chunk_seq(path)
        if seq is not None:
            found[seq] = path
    return dict(sorted(found.items()))


def member_name(run_id: str) -> str:
    """The name of run ``run_id``'s series in its pack.

    Parameters
    ----------
    run_id : str
        The run's id.

    Returns
    -------
    str
        ``<run_id>.parquet``.
    """
    return f"{run_id}.parquet"


class PartsCatalogue:
    """The distinct fingerprint parts (without ``spec``) of the runs written, each keyed once.

    The key of a run's parts is memoised by the identity of their values: the runs of one
    controller share those objects (:func:`study.store.fingerprint.run_parts`), so the JSON of
    the shared parts is computed once per controller, not once per run.
    """

    def __init__(self) -> None:
        self._memo: dict[tuple[tuple[str, int], ...], tuple[str, dict[str, Any]]] = {}

    def key(self, parts: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
        """The key of ``parts`` and the parts without ``spec`` it stands for."""
        memo = tuple((name, id(value)) for name, value in parts.items() if name != "spec")
        found = self._memo.get(memo)
        if found is None:
            shared = {name: value for name, value in parts.items() if name != "spec"}
            text = json.dumps(shared, sort_keys=True, default=str)
            found = (hashlib.sha256(text.encode()).hexdigest()[:16], json.loads(text))
            self._memo[memo] = found
        return found


@dataclass(frozen=True)
class ChunkRecord:
    """One row of a rows chunk and its integrity record.

    Attributes
    ----------
    run_id : str
        The run the record is of (its record's run id, not the row's column).
    row : dict
        The row's own columns (scenario and metrics), as read.
    fingerprint : str
        The run's fingerprint when it was stored.
    parts : dict or None
        Its fingerprint parts (None: the chunk does not hold them).
    series_sha256 : str
        The SHA-256 of its series member ("" : no series stored).
    row_sha256 : str
        The recorded SHA-256 of the row.
    position : int
        Its row's index in the chunk.
    """

    run_id: str
    row: dict[str, Any]
    fingerprint: str
    parts: dict[str, Any] | None
    series_sha256: str
    row_sha256: str
    position: int

    def bound_metadata(self) -> dict[str, str]:
        """What :func:`study.store.run_row.row_sha256` binds the row to."""
        return _bound(self.run_id, self.fingerprint, self.series_sha256)


def _bound(run_id: str, fingerprint: str, series_sha256: str) -> dict[str, str]:
    return {
        "afsmc.run_id": run_id,
        "afsmc.fingerprint": fingerprint,
        "afsmc.timeseries_sha256": series_sha256,
    }


def encode_rows(
    rows: Sequence[Mapping[str, Any]],
    schema: pa.Schema,
    records: Sequence[tuple[str, str, str, str]],
    parts: Mapping[str, Mapping[str, Any]],
) -> bytes:
    """A rows chunk's bytes.

    Parameters
    ----------
    rows : sequence of mapping
        Each run's row (the columns of ``schema``).
    schema : Schema
        The rows' schema (:func:`study.store.folder.table_schema`).
    records : sequence of tuple
        Each run's (run id, fingerprint, parts key, series SHA-256).
    parts : mapping
        Parts key → fingerprint parts without ``spec``, for every key of ``records``.

    Returns
    -------
    bytes
        The Parquet file: the rows, then :data:`RECORD_COLUMNS` (the row SHA-256 computed of
        each row as read back from the table), page checksums on.
    """
    table = pa.Table.from_pylist(list(rows), schema=schema)
    read_back = table.to_pylist()
    row_hashes = [
        row_sha256(row, _bound(run_id, fingerprint, series))
        for row, (run_id, fingerprint, _, series) in zip(read_back, records, strict=True)
    ]
    columns = list(zip(*records, strict=True)) if records else [(), (), (), ()]
    for name, values in zip(RECORD_COLUMNS, [*columns, row_hashes], strict=True):
        table = table.append_column(pa.field(name, pa.string()), pa.array(values, pa.string()))
    used = {key: parts[key] for key in dict.fromkeys(record[2] for record in records)}
    meta = {
        _LAYOUT_KEY: str(LAYOUT_VERSION),
        PARTS_KEY: json.dumps(used, sort_keys=True, default=str),
    }
    return encode_table(table.replace_schema_metadata(meta), use_dictionary=False)


def read_rows(path: Path) -> list[ChunkRecord]:
    """The records of a rows chunk, in row order (every page checksum verified).

    Parameters
    ----------
    path : Path
        The rows chunk (``runs/part-<seq>.parquet``).

    Returns
    -------
    list of ChunkRecord
        One per row, ``position`` its index; ``parts`` the catalogued parts with the run id as
        ``spec`` (None if the catalogue lacks its key).

    Raises
    ------
    OSError, pyarrow.ArrowException, ValueError, KeyError, UnicodeDecodeError
        If the file cannot be read whole (truncated, a page checksum failing, a column or
        the metadata missing or malformed).
    """
    table = pq.read_table(path, page_checksum_verification=True)
    meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    catalogue = json.loads(meta[PARTS_KEY])
    if not isinstance(catalogue, dict):
        raise ValueError(f"metadata {PARTS_KEY!r} is a JSON {type(catalogue).__name__}")
    record = {name: table.column(name).to_pylist() for name in RECORD_COLUMNS}
    rows = table.drop_columns(list(RECORD_COLUMNS)).to_pylist()
    out = []
    for i, row in enumerate(rows):
        shared = catalogue.get(record[PARTS][i])
        run_id = record[RUN_ID][i]
        out.append(
            ChunkRecord(
                run_id=run_id,
                row=row,
                fingerprint=record[FINGERPRINT][i] or "",
                parts=None if not isinstance(shared, dict) else {**shared, "spec": run_id},
                series_sha256=record[SERIES_SHA256][i] or "",
                row_sha256=record[ROW_SHA256][i] or "",
                position=i,
            )
        )
    return out


def readable_run_ids(path: Path) -> list[str]:
    """The run ids a damaged rows chunk still shows (its record's run-id column), if any.

    Parameters
    ----------
    path : Path
        The rows chunk.

    Returns
    -------
    list of str
        The non-empty run ids of the column, in row order; empty when even that column cannot
        be read.
    """
    try:
        table = pq.read_table(path, columns=[RUN_ID], page_checksum_verification=True)
        return [str(run_id) for run_id in table.column(0).to_pylist() if run_id]
    except (OSError, pa.ArrowException, KeyError, ValueError):
        return []


def select_rows(path: Path, positions: Sequence[int]) -> tuple[pa.Table, dict[str, Any]]:
    """Rows ``positions`` of a rows chunk, record columns included, and its parts catalogue.

    Parameters
    ----------
    path : Path
        The rows chunk (read whole, every page checksum verified).
    positions : sequence of int
        Indices of the rows to keep, in the order wanted.

    Returns
    -------
    table : pyarrow.Table
        Those rows, every column (:data:`RECORD_COLUMNS` included).
    catalogue : dict
        The chunk's :data:`PARTS_KEY` metadata: parts key → fingerprint parts without
        ``spec``.
    """
    table = pq.read_table(path, page_checksum_verification=True)
    meta = table.schema.metadata or {}
    catalogue = json.loads(meta[PARTS_KEY.encode()].decode())
    return table.take(pa.array(positions, pa.int64())), catalogue


def encode_rows_table(table: pa.Table, catalogue: Mapping[str, Any]) -> bytes:
    """A rows chunk's bytes from rows already holding their records (a compaction's).

    Parameters
    ----------
    table : pyarrow.Table
        Rows with their :data:`RECORD_COLUMNS` (:func:`select_rows`).
    catalogue : mapping
        Parts key → fingerprint parts without ``spec``; only the keys the rows name are
        stored.

    Returns
    -------
    bytes
        The Parquet file, page checksums on, the rows' parts in its metadata.
    """
    used = dict.fromkeys(table.column(PARTS).to_pylist())
    meta = {
        _LAYOUT_KEY: str(LAYOUT_VERSION),
        PARTS_KEY: json.dumps({k: catalogue[k] for k in used if k in catalogue}, sort_keys=True),
    }
    return encode_table(table.replace_schema_metadata(meta), use_dictionary=False)


def encode_pack(members: Sequence[tuple[str, bytes]]) -> bytes:
    """A series pack's bytes: a ZIP archive, ``ZIP_STORED``, of ``(name, data)`` members.

    Parameters
    ----------
    members : sequence of tuple
        ``(name, data)`` of each member, in order: its name in the archive
        (:func:`member_name`) and its bytes (an encoded series).

    Returns
    -------
    bytes
        The ZIP archive (every member dated 1980-01-01 00:00, so the same members give the
        same bytes).
    """
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_STORED) as pack:
        for name, data in members:
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            pack.writestr(info, data)
    return buffer.getvalue()


def read_member(file: Path, name: str, offset: int, size: int) -> bytes:
    """The ``size`` bytes of stored member ``name`` whose local header is at ``offset``.

    Reads only that member (no central directory), as :mod:`study.store.series_index`
    locates it.

    Parameters
    ----------
    file : Path
        The series pack.
    name : str
        The member's name (:func:`member_name`).
    offset : int
        Byte offset of the member's local file header in ``file``.
    size : int
        The member's size, bytes.

    Returns
    -------
    bytes
        The member's data.

    Raises
    ------
    OSError
        If the file cannot be read.
    ValueError
        If no local header of ``name`` is at ``offset``, the member is compressed, or the
        file ends within it.
    """
    with file.open("rb") as handle:
        handle.seek(offset)
        header = handle.read(_LOCAL_HEADER.size)
        if len(header) < _LOCAL_HEADER.size:
            raise ValueError(f"no member header at byte {offset:,} (truncated)")
        fields = _LOCAL_HEADER.unpack(header)
        if fields[0] != b"PK\x03\x04" or fields[4] != zipfile.ZIP_STORED:
            raise ValueError(f"no stored member header at byte {offset:,}")
        stored = handle.read(fields[10])
        if stored != name.encode():
            raise ValueError(f"member at byte {offset:,} is {stored!r}, expected {name!r}")
        handle.seek(fields[11], io.SEEK_CUR)
        data = handle.read(size)
    if len(data) != size:
        raise ValueError(f"member {name} ends after {len(data):,} of {size:,} bytes (truncated)")
    return data
