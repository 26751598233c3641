"""Read and damage a results folder's chunks the ways the store tests need (shared by them)."""

from __future__ import annotations

import contextlib
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from study.store.chunks import RUN_ID, encode_pack

__all__ = [
    "chunk_runs",
    "edit_record",
    "member",
    "pack_of",
    "record_of",
    "rewrite_member",
    "rows_chunks",
    "stored_runs",
]


def rows_chunks(out: Path) -> list[Path]:
    """The folder's rows chunks, in sequence order."""
    return sorted((out / "runs").glob("part-*.parquet"))


def stored_runs(out: Path) -> int:
    """How many records the folder's rows chunks hold (0 while it has none)."""
    total = 0
    for file in rows_chunks(out):
        with contextlib.suppress(OSError, pa.ArrowException):  # removed meanwhile
            total += pq.read_metadata(file).num_rows
    return total


def chunk_runs(file: Path) -> list[str]:
    """The run ids of a rows chunk's records, in row order."""
    return [str(r) for r in pq.read_table(file, columns=[RUN_ID]).column(0).to_pylist()]


def record_of(out: Path, run_id: str) -> tuple[Path, int]:
    """The rows chunk and row of run ``run_id``'s latest record."""
    for file in reversed(rows_chunks(out)):
        runs = chunk_runs(file)
        if run_id in runs:
            return file, len(runs) - 1 - runs[::-1].index(run_id)
    raise LookupError(f"{out}: no record of run {run_id}")


def edit_record(out: Path, run_id: str, change: Callable[[dict[str, Any]], dict[str, Any]]) -> None:
    """Rewrite run ``run_id``'s record changed, with its chunk's metadata and valid page CRCs."""
    file, position = record_of(out, run_id)
    table = pq.read_table(file)
    rows = table.to_pylist()
    rows[position] = change(dict(rows[position]))
    edited = pa.Table.from_pylist(rows, schema=table.schema)
    pq.write_table(edited, file, write_page_checksum=True, use_dictionary=False)


def pack_of(out: Path, run_id: str) -> Path:
    """The series pack beside run ``run_id``'s latest record."""
    file, _ = record_of(out, run_id)
    return out / "timeseries" / file.name.replace(".parquet", ".zip")


def member(out: Path, run_id: str) -> zipfile.ZipInfo:
    """The pack member of run ``run_id``'s series."""
    with zipfile.ZipFile(pack_of(out, run_id)) as pack:
        return pack.getinfo(f"{run_id}.parquet")


def rewrite_member(out: Path, run_id: str, data: bytes | None) -> None:
    """Rewrite run ``run_id``'s pack with its member's bytes replaced (None: left out)."""
    file = pack_of(out, run_id)
    with zipfile.ZipFile(file) as pack:
        members = [(name, pack.read(name)) for name in pack.namelist()]
    name = f"{run_id}.parquet"
    kept = [(n, data if n == name else d) for n, d in members if n != name or data is not None]
    file.write_bytes(encode_pack([(n, d) for n, d in kept if d is not None]))
