"""A stored run's row bound to its run: the SHA-256 of its content, and its identity columns.

A rows chunk (``runs/part-<seq>.parquet``, :mod:`study.store.chunks`) holds the rows of many
runs, each beside its record: the run id, its fingerprint and the SHA-256 of its time series.
Neither the page checksums nor the record tie the row's values to the run: another run's row
under this run's record reads cleanly and carries the expected fingerprint. Two checks bind
them, applied by :meth:`study.store.folder.ResultStore.verify` before a stored row is reused:

* :func:`identity_mismatch`: the row's identity columns (:data:`IDENTITY_COLUMNS`, and the
  ``<name>_factor`` columns) must be those of the run the store expects
  (:meth:`study.design.scenarios.RunSpec.flat`). A column that a row lacks is not compared
  (such rows are verified by the columns they have);
* :func:`row_sha256`: the SHA-256 of the row's content (every column, in table order) and
  of the record it is stored with (run id, fingerprint, time-series SHA-256), kept in the
  record when the row is written, must match the row read.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from typing import Any

from study.design.scenarios import SCENARIO_COLUMNS, RunSpec

__all__ = ["IDENTITY_COLUMNS", "ROW_SHA256_KEY", "identity_mismatch", "row_sha256"]

ROW_SHA256_KEY = "afsmc.row_sha256"
"""The metadata key under which a layout-1 run file held :func:`row_sha256` of its row (a rows
chunk holds it in a column of each record, :data:`study.store.chunks.RECORD_COLUMNS`)."""

IDENTITY_COLUMNS = tuple(
    column for column in SCENARIO_COLUMNS if column not in ("index", "scenario", "nominal")
)
"""Scenario columns that say which run a row is (what its run id is made of), derived from
:data:`study.design.scenarios.SCENARIO_COLUMNS` so that a new axis is compared without a second
list. Not compared: ``index`` and ``scenario`` (the run's place and origin in the config, which a
reordered config changes), ``nominal`` and the ``param_<key>`` columns (derived from those
compared)."""

_BOUND_METADATA = ("afsmc.run_id", "afsmc.fingerprint", "afsmc.timeseries_sha256")


def row_sha256(row: Mapping[str, Any], metadata: Mapping[str, str]) -> str:
    """The SHA-256 binding a stored row to the metadata it is stored with.

    Parameters
    ----------
    row : mapping
        The row as read back from its table (column → Python value, in table order).
    metadata : mapping
        The file's key-value metadata (decoded); its run id, fingerprint and time-series
        SHA-256 enter the hash.

    Returns
    -------
    str
        Hex digest of the canonical JSON of the row's columns and values and that metadata.
    """
    content = {
        "columns": list(row),
        "values": [row[name] for name in row],
        "metadata": {key: metadata.get(key, "") for key in _BOUND_METADATA},
    }
    text = json.dumps(content, separators=(",", ":"), default=str, allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _same(stored: Any, expected: Any, column: str) -> bool:
    if column == "params" and isinstance(stored, str) and isinstance(expected, str):
        try:
            return bool(json.loads(stored) == json.loads(expected))
        except ValueError:
            return False
    if isinstance(stored, float) and isinstance(expected, float):
        return stored == expected or (math.isnan(stored) and math.isnan(expected))
    return bool(stored == expected)


def identity_mismatch(row: Mapping[str, Any], spec: RunSpec) -> str | None:
    """What in a stored row says it is another run than ``spec`` (None: nothing).

    Parameters
    ----------
    row : mapping
        The stored row (column → value).
    spec : RunSpec
        The run the store expects the file to hold.

    Returns
    -------
    str or None
        ``"column 'x' is <stored>, expected <value>"`` for the first identity column whose
        value differs (a missing ``run_id`` column included), else None.
    """
    expected = spec.flat()
    if "run_id" not in row:
        return f"no column 'run_id', expected one holding {spec.run_id!r}"
    columns = [*IDENTITY_COLUMNS, *(f"{key}_factor" for key in spec.factor_keys)]
    for column in columns:
        if column in row and not _same(row[column], expected[column], column):
            return f"column {column!r} is {row[column]!r}, expected {expected[column]!r}"
    return None
