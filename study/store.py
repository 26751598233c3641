"""The results folder of a study: one file per finished run, a consolidated table, a manifest.

::

    <out>/
      runs/<run_id>.parquet         one row: scenario columns + metric columns
      timeseries/<run_id>.parquet   the run's samples (every output.store_every; every sample
                                    for the nominal scenario), float32 but ``time``
      metrics.parquet               every run of the config, in spec order
      manifest.json                 config text and sha256, code and package versions, seeds,
                                    date, platform, number of runs and failures
      config.toml                   a copy of the config

Every file is written to a temporary name and moved into place with :func:`os.replace`, and
a run's time series is written before its row, so a killed study leaves only complete runs:
a rerun skips every run whose ``runs/<run_id>.parquet`` exists.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from afsmc.registry import controller_origin
from study.config import StudyConfig
from study.metrics import METRIC_COLUMNS
from study.provenance import provenance
from study.scenarios import SCENARIO_COLUMNS, RunSpec

__all__ = [
    "NONDETERMINISTIC_COLUMNS",
    "ResultStore",
    "load_results",
    "load_timeseries",
    "table_schema",
]

NONDETERMINISTIC_COLUMNS = ("wall_time",)
"""Columns that differ between two executions of the same config (wall-clock time)."""

_STRINGS = {"run_id", "controller", "controller_name", "params", "scenario", "disturbance",
            "disturbance_kind", "cause", "message", "plant"}
_INTEGERS = {"index", "noise_seed", "substeps"}
_BOOLEANS = {"nominal", "success", "tracked"}

def table_schema(param_keys: Sequence[str] = ()) -> pa.Schema:
    """Schema of ``metrics.parquet``: scenario columns, ``param_<key>`` columns, metrics."""
    names = [*SCENARIO_COLUMNS, *(f"param_{key}" for key in param_keys), *METRIC_COLUMNS]
    return pa.schema([
        (name, pa.string() if name in _STRINGS else pa.int64() if name in _INTEGERS
         else pa.bool_() if name in _BOOLEANS else pa.float64()) for name in names])


# float samples compress about twice as well byte-stream-split, with zstd and no dictionary
_SERIES_OPTIONS = {"compression": "zstd", "use_dictionary": False, "use_byte_stream_split": True}


def _write_atomic(table: pa.Table, path: Path, **options: Any) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp, **options)
    os.replace(tmp, path)


class ResultStore:
    """A results folder being written (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The folder; created if missing. Left-over temporary files are removed.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.runs = self.path / "runs"
        self.timeseries = self.path / "timeseries"
        for folder in (self.runs, self.timeseries):
            folder.mkdir(parents=True, exist_ok=True)
            for stale in folder.glob(".*.tmp"):
                stale.unlink(missing_ok=True)

    def done(self) -> set[str]:
        """Run ids already stored (with every current metric column; others are redone)."""
        ids = set()
        for path in self.runs.glob("*.parquet"):
            try:
                names = set(pq.read_schema(path).names)
            except (OSError, pa.ArrowException):
                continue
            if names >= set(METRIC_COLUMNS):
                ids.add(path.stem)
        return ids

    def write_run(self, spec: RunSpec, metrics: dict[str, Any],
                  timeseries: pd.DataFrame | None) -> None:
        """Store one finished run atomically: its time series (if any), then its row."""
        if timeseries is not None:
            table = pa.Table.from_pandas(timeseries, preserve_index=False)
            _write_atomic(table, self.timeseries / f"{spec.run_id}.parquet", **_SERIES_OPTIONS)
        row = {**spec.flat(), **{name: metrics[name] for name in METRIC_COLUMNS}}
        table = pa.Table.from_pylist([row], schema=table_schema(spec.param_keys))
        _write_atomic(table, self.runs / f"{spec.run_id}.parquet")

    def consolidate(self, specs: Sequence[RunSpec]) -> pd.DataFrame:
        """Write ``metrics.parquet`` with every run of ``specs``, in spec order, and return it.

        Scenario columns come from ``specs`` (so a renamed label shows its new name), metric
        columns from the stored runs.

        Raises
        ------
        FileNotFoundError
            If a run of ``specs`` has not been stored.
        """
        rows = []
        for spec in specs:
            file = self.runs / f"{spec.run_id}.parquet"
            if not file.is_file():
                raise FileNotFoundError(f"{file}: run {spec.index} ({spec.controller.label}) "
                                        "has not been stored")
            stored = pq.read_table(file, columns=list(METRIC_COLUMNS)).to_pylist()[0]
            rows.append({**spec.flat(), **stored})
        schema = table_schema(specs[0].param_keys if specs else ())
        table = pa.Table.from_pylist(rows, schema=schema)
        _write_atomic(table, self.path / "metrics.parquet")
        return table.to_pandas()

    def write_manifest(self, config: StudyConfig, specs: Sequence[RunSpec],
                       table: pd.DataFrame | None, **extra: Any) -> dict[str, Any]:
        """Write ``manifest.json`` and ``config.toml``; return the manifest."""
        failed = None if table is None else int((~table["success"].astype(bool)).sum())
        errors = None if table is None else int((table["cause"] == "exception").sum())
        manifest = {
            "study": config.name,
            "description": config.description,
            "config_file": config.file,
            "config_sha256": config.sha256,
            "config_text": config.text,
            **provenance(),
            "seeds": _seeds(config),
            "controllers": [{"label": c.label, "name": c.name, "params": c.params,
                             **_origin(c.name)} for c in config.controllers],
            "n_runs": len(specs),
            "n_failed": failed,
            "n_errors": errors,
            "complete": table is not None,
            **extra,
        }
        text = json.dumps(manifest, indent=2, default=str, allow_nan=True)
        tmp = self.path / f".manifest.json.{os.getpid()}.tmp"
        tmp.write_text(text + "\n", encoding="utf-8")
        os.replace(tmp, self.path / "manifest.json")
        (self.path / "config.toml").write_text(config.text, encoding="utf-8")
        return manifest


def _origin(name: str) -> dict[str, str]:
    """The distribution and version that provide controller ``name`` (empty if unknown)."""
    try:
        distribution, version = controller_origin(name)
    except KeyError:
        return {}
    return {"distribution": distribution, "version": version}


def _seeds(config: StudyConfig) -> dict[str, Any]:
    seeds: dict[str, Any] = {"study": config.seed, "disturbance": {}, "measurement_noise": []}
    entries = list(config.axes.disturbance if config.axes else ()) + [
        s.disturbance for s in config.scenarios]
    for entry in entries:
        spec = dict(entry.spec)
        if spec.get("kind") == "noise":
            seeds["disturbance"][entry.label] = spec.get("seed")
    noises = list(config.axes.measurement_noise if config.axes else ()) + [
        s.measurement_noise for s in config.scenarios]
    seeds["measurement_noise"] = sorted({n.seed for n in noises if n.q or n.qdot})
    return seeds


def load_results(path: str | Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a results folder: the metrics table (spec order) and the manifest.

    Raises
    ------
    FileNotFoundError
        If ``path`` has no ``metrics.parquet``.
    """
    path = Path(path)
    table = pd.read_parquet(path / "metrics.parquet")
    file = path / "manifest.json"
    manifest = json.loads(file.read_text(encoding="utf-8")) if file.is_file() else {}
    return table, manifest


def load_timeseries(path: str | Path, run_id: str) -> pd.DataFrame:
    """The stored time series of one run (columns of ``SimulationResult.to_pandas``).

    Raises
    ------
    FileNotFoundError
        If the run has no stored time series.
    """
    file = Path(path) / "timeseries" / f"{run_id}.parquet"
    if not file.is_file():
        raise FileNotFoundError(f"{file}: no time series stored for run {run_id!r}")
    return pd.read_parquet(file)
