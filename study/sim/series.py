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
    "use_dictionary": False,
    "use_byte_stream_split": True,
}
"""Parquet options of a time series: float samples compress about twice as well
byte-stream-split, with zstd and no dictionary."""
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
    """Sample indices kept of ``n`` samples: every ``every``-th, and always the last one."""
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


def _stored_columns(columns: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The columns as stored: time in float64, the rest in float32, where a value beyond
    float32's range (±3.4e38, only in a diverging run's last samples) is stored as ±inf."""
    with np.errstate(over="ignore"):
        return {
            name: values if name == "time" else values.astype(np.float32)
            for name, values in columns.items()
        }


def series_table(result: SimulationResult, every: int) -> pa.Table:
    """The stored time series of ``result``, one row every ``every`` samples, as a table."""
    rows = decimated_rows(len(result.time), every)
    return pa.table(_stored_columns(result.columns(rows)))


def series_frame(result: SimulationResult, every: int) -> pd.DataFrame:
    """:func:`series_table` as a DataFrame (the same values, column types and order)."""
    rows = decimated_rows(len(result.time), every)
    return pd.DataFrame(_stored_columns(result.columns(rows)))


def encode_table(table: pa.Table, **options: Any) -> bytes:
    """``table`` as the bytes of a Parquet file with page checksums and ``options``.

    Encoding into memory and writing the file in one call is several times faster than
    letting the Parquet writer issue its many small writes to the file.
    """
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, **PARQUET_CHECKSUMS, **options)
    return bytes(sink.getvalue().to_pybytes())


def encode_series(table: pa.Table, meta: Mapping[str, str]) -> EncodedSeries:
    """A time-series table as a file's bytes (``meta`` in its key-value metadata)."""
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    data = encode_table(table, **SERIES_OPTIONS)
    return EncodedSeries(data, hashlib.sha256(data).hexdigest())
