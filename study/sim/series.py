"""A run's stored time series: decimated in the worker, encoded there as Parquet bytes.

The stored series keeps every ``every``-th sample and the last one (e.g. the fall), every
column of :meth:`~study.sim.result.SimulationResult.to_pandas` as float32 except ``time``
(float64). The worker that ran the simulation decimates the arrays (no DataFrame of every
sample is built) and encodes the file (:func:`encode_series`), so the process that stores
the run only writes bytes it already has the SHA-256 of.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from study.sim.result import SimulationResult

__all__ = [
    "PARQUET_CHECKSUMS",
    "SERIES_OPTIONS",
    "EncodedSeries",
    "decimated_rows",
    "decimation_meta",
    "encode_series",
    "encode_table",
    "series_frame",
    "series_table",
]

SERIES_OPTIONS: dict[str, Any] = {
    "compression": "zstd",
    "compression_level": -1,
    "use_dictionary": False,
    "use_byte_stream_split": True,
    "write_statistics": False,
}
"""Parquet options of a time series: float samples compress about twice as well
byte-stream-split, with zstd and no dictionary. zstd's fast level −1 rather than Arrow's default
1: on the default study's series (2,001 rows × 24 columns) it encodes in about 9 % less CPU
(0.92 against 1.01 ms a run; the writer's own cost, 0.67 ms uncompressed, is most of it) for
files 0.14 % larger (101.2 against 101.05 kB); lz4 would save 28 % for files 3.7 % larger. No
min/max statistics (``write_statistics`` False): the writer computes them for every column chunk
and page and nothing reads them (a series is read whole, and checked by its file's SHA-256); on
the default study's first series (2,001 rows × 23 columns) that saves about 13 % of the encoding
CPU (0.96 against 1.11 ms) and 1.2 % of the file (115.1 against 116.5 kB)."""
PARQUET_CHECKSUMS: dict[str, Any] = {"write_page_checksum": True}
"""Every stored Parquet file carries a CRC-32 per data page (a flipped byte fails the read)."""


@dataclass(frozen=True)
class EncodedSeries:
    """A time-series file's content, ready to be written.

    Attributes
    ----------
    data : bytes
        The Parquet file.
    sha256 : str
        Its SHA-256 (hex), recorded in the run's row.
    """

    data: bytes
    sha256: str


def decimated_rows(n: int, every: int) -> np.ndarray:
    """Sample indices kept of ``n`` samples: every ``every``-th, and always the last one.

    Parameters
    ----------
    n : int
        Number of samples of the run.
    every : int
        Keep one sample every ``every`` (``output.store_every``, at least 1), from the first.

    Returns
    -------
    ndarray of int
        The indices kept, increasing: 0, every, 2 every, … and n − 1 if it is not among them
        (empty for ``n`` = 0).
    """
    rows = np.arange(0, n, every)
    if rows.size and rows[-1] != n - 1:
        rows = np.append(rows, n - 1)  # keep the last sample (e.g. the fall)
    return rows


def decimation_meta(every: int, Ts: float) -> dict[str, str]:
    """The key-value metadata a stored series carries about its decimation.

    Parameters
    ----------
    every : int
        ``output.store_every``: one stored row every ``every`` samples (and the last sample).
    Ts : float
        The controller's sample period, s.

    Returns
    -------
    dict
        ``afsmc.decimation``: a JSON object with ``store_every``, ``sample_period_s``,
        ``stored_period_s`` (= every × Ts) and ``last_sample_kept`` (true). A metric
        recomputed from the stored rows sees a signal sampled at ``stored_period_s``, not at
        Ts: the run's own metrics are computed from every sample (:mod:`study.sim.metrics`).
    """
    record = {
        "store_every": int(every),
        "sample_period_s": float(Ts),
        "stored_period_s": float(every) * float(Ts),
        "last_sample_kept": True,
    }
    return {"afsmc.decimation": json.dumps(record, sort_keys=True)}


def _stored_block(result: SimulationResult, every: int) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The columns as stored, at :func:`decimated_rows`: their names, ``time`` in float64, and
    the others as the rows of one C-contiguous float32 block, where a value beyond float32's
    range (±3.4e38, only in a diverging run's last samples) is stored as ±inf.

    The rows are taken as strided views of each of the result's blocks
    (:meth:`~study.sim.result.SimulationResult.column_blocks`: every ``every``-th sample, then
    the last one if it is not among them) and cast into the block's rows, a result's block at a
    time: no gather at the rows' indices, no array per column, the same values.
    """
    n = len(result.time)
    count = len(decimated_rows(n, every))
    split = len(range(0, n, every))  # the regular rows; then the last sample, if not among them
    regular = result.column_blocks(slice(0, n, every))
    last = result.column_blocks(slice(n - 1, n)) if count > split else None
    names = [name for block_names, _ in regular for name in block_names]
    time = np.empty(count, dtype=np.float64)
    block = np.empty((len(names) - 1, count), dtype=np.float32)
    row = 0
    with np.errstate(over="ignore"):
        for i, (block_names, values) in enumerate(regular):
            target = time[None, :] if i == 0 else block[row : row + len(block_names)]
            target[:, :split] = values.T
            if last is not None:
                target[:, split:] = last[i][1].T
            row += 0 if i == 0 else len(block_names)
    return names, time, block


def series_table(result: SimulationResult, every: int) -> pa.Table:
    """The stored time series of ``result``, one row every ``every`` samples, as a table.

    Parameters
    ----------
    result : SimulationResult
        The run, every sample.
    every : int
        Keep one sample every ``every`` (``output.store_every``, at least 1), and the last one
        (:func:`decimated_rows`).

    Returns
    -------
    pyarrow.Table
        One row per kept sample, the columns of
        :meth:`~study.sim.result.SimulationResult.to_pandas` in its order: ``time`` float64,
        the others float32 (a value beyond float32's range as ±inf), slices of one Arrow
        array (no copy of the float32 block).
    """
    names, time, block = _stored_block(result, every)
    count = len(time)
    flat = pa.array(block.reshape(-1))
    arrays = [pa.array(time), *(flat.slice(i * count, count) for i in range(len(block)))]
    return pa.Table.from_arrays(arrays, names=names)


def series_frame(result: SimulationResult, every: int) -> pd.DataFrame:
    """:func:`series_table` as a DataFrame (the same values, column types and order).

    Parameters
    ----------
    result : SimulationResult
        The run, every sample.
    every : int
        Keep one sample every ``every`` (``output.store_every``, at least 1), and the last one
        (:func:`decimated_rows`).

    Returns
    -------
    DataFrame
        One row per kept sample, ``time`` float64 and the other columns float32.
    """
    names, time, block = _stored_block(result, every)
    return pd.DataFrame(dict(zip(names, [time, *block], strict=True)))


def encode_table(table: pa.Table, **options: Any) -> bytes:
    """``table`` as the bytes of a Parquet file with page checksums and ``options``.

    Encoding into memory and writing the file in one call is several times faster than
    letting the Parquet writer issue its many small writes to the file.

    Parameters
    ----------
    table : pyarrow.Table
        The table to encode (its schema's metadata is kept).
    **options
        Keyword arguments of :func:`pyarrow.parquet.write_table` (e.g.
        :data:`SERIES_OPTIONS`), besides :data:`PARQUET_CHECKSUMS`.

    Returns
    -------
    bytes
        The Parquet file.
    """
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, **PARQUET_CHECKSUMS, **options)
    return bytes(sink.getvalue().to_pybytes())


def encode_series(table: pa.Table, meta: Mapping[str, str]) -> EncodedSeries:
    """A time-series table as a file's bytes (``meta`` in its key-value metadata).

    Parameters
    ----------
    table : pyarrow.Table
        The stored series (:func:`series_table`).
    meta : mapping of str to str
        Key-value metadata added to the table's own (e.g. ``afsmc.run_id`` and
        :func:`decimation_meta`); a key it already has is replaced.

    Returns
    -------
    EncodedSeries
        The Parquet file, encoded with :data:`SERIES_OPTIONS`, and its SHA-256.
    """
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    data = encode_table(table, **SERIES_OPTIONS)
    return EncodedSeries(data, hashlib.sha256(data).hexdigest())
