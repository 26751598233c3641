"""Damage a stored Parquet file the ways the integrity tests need (shared by those tests)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

__all__ = ["flip_value_byte", "rewrite"]


def flip_value_byte(file: Path, column: str) -> None:
    """Flip one bit inside the data page holding ``column``'s values."""
    meta = pq.ParquetFile(file).metadata
    chunk = meta.row_group(0).column(meta.schema.names.index(column))
    data = bytearray(file.read_bytes())
    data[chunk.data_page_offset + chunk.total_compressed_size - 2] ^= 0x04
    file.write_bytes(bytes(data))


def rewrite(file: Path, change: Callable[[pa.Table], pa.Table]) -> None:
    """Rewrite the table by hand, changed, with valid page checksums."""
    table = pq.read_table(file)
    pq.write_table(change(table), file, write_page_checksum=True)
