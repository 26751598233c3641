"""The results folder of a study: one file per finished run, a consolidated table, a manifest.

::

    <out>/
      .lock                         held (flock) by the one process writing the folder
      runs/<run_id>.parquet         one row: scenario columns + metric columns; metadata: the
                                    run id, its fingerprint and parts (study.store.fingerprint),
                                    the SHA-256 of its time-series file and of the row
                                    (study.store.run_row)
      timeseries/<run_id>.parquet   the run's samples (every output.store_every; every sample
                                    for the nominal scenario), float32 but ``time``
      metrics.parquet               every run of the config, in spec order; the manifest
                                    records its size, row count and SHA-256
                                    (study.store.metrics_table)
      config.toml                   a copy of the config
      manifest.json                 config text and sha256, code and package versions, seeds,
                                    fingerprints, number of runs and failures, ``complete``;
                                    each controller's resolved parameters, the axis → column
                                    map, the simulation and report settings and the links
                                    to companion folders (study.store.manifest_record)

Every file is written to a temporary name and moved into place with :func:`os.replace`; a
run's time series is written before its row. Parquet files carry page checksums (CRC-32 of
every data page), so a flipped byte of a stored value fails the read. On resume
:meth:`ResultStore.verify` checks every run's row and time series: a missing, corrupt or
foreign file (another run's, whatever its metadata says: the row's identity columns and its
recorded SHA-256 bind it to its run, :mod:`study.store.run_row`), a stale fingerprint or a row that
raised is recomputed.

``manifest.json`` is written last, with ``complete: true`` only when ``metrics.parquet``
holds every run of the config; before the first change to a finished folder it is rewritten
with ``complete: false`` (:func:`require_complete` refuses such a folder).

Readers go through :func:`load_results`: the manifest within the folder limits
(:func:`study.store.folder_limits.read_manifest`), the table verified against the manifest's record
of it (:func:`study.store.metrics_table.read_metrics_table`); a damaged, truncated or hand-edited
table is refused, never read. ``run`` into the folder rebuilds both from the runs' files.
"""

from __future__ import annotations

import datetime
import functools
import hashlib
import json
import os
import shutil
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from afsmc.registry import controller_origin
from study.config.study_config import StudyConfig
from study.design.scenarios import SCENARIO_COLUMNS, RunSpec
from study.errors import UsageError
from study.sim.metrics import METRIC_COLUMNS
from study.sim.series import EncodedSeries, decimation_meta, encode_series, encode_table
from study.store.fingerprint import describe_change
from study.store.folder_limits import (
    MAX_CONFIG_BYTES,
    MAX_TIMESERIES_BYTES,
    check_size,
    read_manifest,
)
from study.store.lock import FolderLock, created_by_this_process, remove_stale_temporaries
from study.store.manifest_record import (
    MANIFEST_FORMAT,
    axis_map,
    controller_records,
    report_record,
    simulation_record,
)
from study.store.metrics_table import MANIFEST_KEY, read_metrics_table, write_metrics_table
from study.store.provenance import provenance
from study.store.run_row import ROW_SHA256_KEY, identity_mismatch, row_sha256

__all__ = [
    "BOOLEAN_COLUMNS",
    "NONDETERMINISTIC_COLUMNS",
    "IncompleteFolderError",
    "MissingFolderError",
    "ResultStore",
    "StudyMismatchError",
    "Verification",
    "load_results",
    "load_timeseries",
    "require_complete",
    "require_folder",
    "table_schema",
    "write_bytes_atomic",
]

NONDETERMINISTIC_COLUMNS = ("wall_time",)
"""Columns that differ between two executions of the same config (wall-clock time)."""
BOOLEAN_COLUMNS = ("nominal", "success", "tracked")
"""Boolean columns of the table (the metrics a success rate can be taken of, and nominal)."""

_STRINGS = {
    "run_id",
    "controller",
    "controller_name",
    "params",
    "scenario",
    "disturbance",
    "disturbance_kind",
    "cause",
    "message",
    "plant",
    "friction",
    "actuator",
    "sensor",
    "rate_estimate",
}
_INTEGERS = {"index", "noise_seed", "substeps", "encoder_counts"}
_KEY = "afsmc."  # prefix of our Parquet key-value metadata
_EXCEPTION = "exception"


class IncompleteFolderError(UsageError):
    """A results folder that is not (yet) a whole study."""


class MissingFolderError(UsageError):
    """A results folder that does not exist (or a file where a folder is expected)."""


class StudyMismatchError(UsageError):
    """A results folder that holds another study."""


def table_schema(param_keys: Sequence[str] = (), factor_keys: Sequence[str] = ()) -> pa.Schema:
    """Schema of ``metrics.parquet``: scenario columns, ``<name>_factor`` columns of the plant
    parameters a study scales besides m0, m1 and l, ``param_<key>`` columns, metrics."""
    names = [
        *SCENARIO_COLUMNS,
        *(f"{key}_factor" for key in factor_keys),
        *(f"param_{key}" for key in param_keys),
        *METRIC_COLUMNS,
    ]
    return pa.schema(
        [
            (
                name,
                pa.string()
                if name in _STRINGS
                else pa.int64()
                if name in _INTEGERS
                else pa.bool_()
                if name in BOOLEAN_COLUMNS
                else pa.float64(),
            )
            for name in names
        ]
    )


def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file moved into place.

    A reader sees the old file or the whole new one, never a part (two writers: the last wins).

    Parameters
    ----------
    path : Path
        The file to write; its folder must exist.
    data : bytes
        Its whole content.
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


@functools.cache
def _row_schema(param_keys: tuple[str, ...], factor_keys: tuple[str, ...] = ()) -> pa.Schema:
    return table_schema(param_keys, factor_keys)


def _write_text_atomic(path: Path, text: str) -> None:
    write_bytes_atomic(path, text.encode("utf-8"))


def _read(path: Path, columns: Sequence[str] | None = None) -> pa.Table:
    return pq.read_table(path, columns=columns, page_checksum_verification=True)


@dataclass
class Verification:
    """What :meth:`ResultStore.verify` found.

    Attributes
    ----------
    todo : list of RunSpec
        Runs to compute (new, or stored but not reusable), in spec order.
    reasons : Counter
        Why stored runs are recomputed: reason → number of runs.
    notes : list of str
        One line per missing, corrupt or foreign file.
    n_new : int
        Runs with no stored row.
    """

    todo: list[RunSpec] = field(default_factory=list)
    reasons: Counter[str] = field(default_factory=Counter)
    notes: list[str] = field(default_factory=list)
    n_new: int = 0


class ResultStore:
    """A results folder being written, locked by this process (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The folder; created if missing.
    study : str
        Name of the study about to be written (a folder holds one study).
    replace : bool
        If the folder holds another study, move it aside to ``<path>.old-<UTC time>``
        instead of refusing.

    Raises
    ------
    FolderInUseError
        If another process writes to the folder.
    StudyMismatchError
        If the folder holds another study and ``replace`` is False.
    """

    def __init__(self, path: str | Path, study: str, *, replace: bool = False) -> None:
        self.path = Path(path)
        self.created = not self.path.exists() or created_by_this_process(self.path)
        self.path.mkdir(parents=True, exist_ok=True)
        self._lock: FolderLock | None = FolderLock(self.path)
        self.moved_aside: Path | None = None
        owner = self._owner()
        if owner is not None and owner != study:
            if not replace:
                self.close()
                raise StudyMismatchError(
                    f"{self.path}: holds study {owner!r}, not {study!r}; use another --out, "
                    "or --replace to move the old folder aside"
                )
            self.moved_aside = self._move_aside()
        self.runs = self.path / "runs"
        self.timeseries = self.path / "timeseries"
        for folder in (self.runs, self.timeseries):
            self._check_damaged(folder)
        for folder in (self.path, self.runs, self.timeseries):
            folder.mkdir(parents=True, exist_ok=True)
            remove_stale_temporaries(folder)
        self._expected: dict[str, tuple[dict[str, Any], str]] = {}
        self._metrics: dict[str, dict[str, Any]] = {}
        self.n_written = 0
        self.marked_incomplete = False
        self._table_record: dict[str, Any] | None = None

    def _check_damaged(self, folder: Path) -> None:
        """Refuse a damaged layout: ``folder`` not a folder, or a folder where a file belongs."""
        problem = None
        if folder.exists() and not folder.is_dir():
            problem = f"{folder}: is a file, expected the folder {folder.name}/ of a results folder"
        elif folder.is_dir():
            inner = next((p for p in folder.glob("*.parquet") if p.is_dir()), None)
            if inner is not None:
                problem = f"{inner}: is a folder, expected a run file"
        if problem is not None:
            self.close()
            raise UsageError(
                f"{problem}; the results folder is damaged: remove that entry and rerun "
                "(the runs it held are recomputed)"
            )

    def _owner(self) -> str | None:
        file = self.path / "manifest.json"
        if file.is_file():
            try:
                manifest = json.loads(file.read_text(encoding="utf-8"))
            except (OSError, ValueError, RecursionError):
                return "(unreadable manifest.json)"
            if not isinstance(manifest, dict):  # e.g. [1, 2]: not a manifest this code wrote
                kind = type(manifest).__name__
                return f"(unreadable manifest.json: a JSON {kind}, not an object)"
            return str(manifest.get("study"))
        has_runs = any((self.path / "runs").glob("*.parquet"))
        return "(unknown: runs without manifest.json)" if has_runs else None

    def _move_aside(self) -> Path:
        stamp = datetime.datetime.now(datetime.UTC).strftime("%Y%m%dT%H%M%SZ")
        target = self.path.with_name(f"{self.path.name}.old-{stamp}")
        assert self._lock is not None
        self._lock.release()
        os.replace(self.path, target)
        self.path.mkdir(parents=True)
        self.created = True
        self._lock = FolderLock(self.path)
        return target

    def close(self) -> None:
        """Release the folder's lock."""
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def remove(self) -> None:
        """Delete the folder (only one this store created and wrote no run to)."""
        assert self.created
        assert self.n_written == 0
        shutil.rmtree(self.path, ignore_errors=True)
        self.close()

    def expect(self, fingerprints: Mapping[str, tuple[dict[str, Any], str]]) -> None:
        """Set each run's current fingerprint: run id → (parts, fingerprint)."""
        self._expected = dict(fingerprints)

    def verify(self, specs: Sequence[RunSpec]) -> Verification:
        """Check every stored run of ``specs``; list those to (re)compute and why."""
        found = Verification()
        for spec in specs:
            reason = self._check(spec, found.notes)
            if reason is None:
                continue
            found.todo.append(spec)
            if reason == "new":
                found.n_new += 1
            else:
                found.reasons[reason] += 1
        return found

    def _check(self, spec: RunSpec, notes: list[str]) -> str | None:
        """None if the stored run is current and whole, else why it is (re)computed."""
        file = self.runs / f"{spec.run_id}.parquet"
        if not file.is_file():
            return "new"
        try:
            table = _read(file)
            meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
        except (OSError, pa.ArrowException, UnicodeDecodeError) as exc:
            notes.append(f"{file}: corrupt ({type(exc).__name__}: {exc}); recomputed")
            return "corrupt or unreadable file"
        if meta.get(_KEY + "run_id", spec.run_id) != spec.run_id:
            notes.append(
                f"{file}: holds run {meta[_KEY + 'run_id']}, not {spec.run_id}; recomputed"
            )
            return "foreign file"
        parts, fingerprint = self._expected.get(spec.run_id, (None, None))
        if fingerprint is not None and meta.get(_KEY + "fingerprint") != fingerprint:
            old = json.loads(meta.get(_KEY + "parts", "null") or "null")
            return describe_change(spec.controller.label, old, parts or {})
        try:  # after the fingerprint: an older file may lack a metric added since
            stored = table.to_pylist()[0]
            row = {name: stored[name] for name in METRIC_COLUMNS}
        except (pa.ArrowException, KeyError, IndexError) as exc:
            notes.append(f"{file}: corrupt ({type(exc).__name__}: {exc}); recomputed")
            return "corrupt or unreadable file"
        other = identity_mismatch(stored, spec)
        if other is not None:
            notes.append(
                f"{file}: holds the row of another run ({other}), expected run "
                f"{spec.run_id}'s; recomputed"
            )
            return "foreign file"
        recorded = meta.get(ROW_SHA256_KEY)  # None: a file of an older afsmc-study
        if recorded is not None and row_sha256(stored, meta) != recorded:
            notes.append(
                f"{file}: row differs from the SHA-256 its metadata records (edited, or "
                "another run's row with this run's metadata); recomputed"
            )
            return "corrupt or unreadable file"
        if row["cause"] == _EXCEPTION:
            return "raised last time (retried)"
        series_sha = meta.get(_KEY + "timeseries_sha256") or None
        if series_sha is not None:
            series = self.timeseries / f"{spec.run_id}.parquet"
            if not series.is_file():
                notes.append(f"{series}: missing; recomputed")
                return "missing time series"
            if hashlib.sha256(series.read_bytes()).hexdigest() != series_sha:
                notes.append(f"{series}: checksum mismatch (corrupt or another run's); recomputed")
                return "corrupt time series"
        self._metrics[spec.run_id] = row
        return None

    def write_run(
        self,
        spec: RunSpec,
        metrics: dict[str, Any],
        timeseries: EncodedSeries | pd.DataFrame | None,
    ) -> None:
        """Store one finished run atomically: its time series (if any), then its row.

        Parameters
        ----------
        spec : RunSpec
            The run.
        metrics : dict
            Its metric columns.
        timeseries : EncodedSeries, DataFrame or None
            Its stored samples: a file already encoded by the worker
            (:func:`study.run.execution.execute_stored`), a frame encoded here, or none.
        """
        parts, fingerprint = self._expected.get(spec.run_id, ({}, ""))
        meta = {_KEY + "run_id": spec.run_id, _KEY + "fingerprint": fingerprint}
        series_sha = ""
        if isinstance(timeseries, pd.DataFrame):
            table = pa.Table.from_pandas(timeseries, preserve_index=False)
            decimation = decimation_meta(spec.store_every, spec.scenario.Ts)
            timeseries = encode_series(table, {_KEY + "run_id": spec.run_id, **decimation})
        if timeseries is not None:
            write_bytes_atomic(self.timeseries / f"{spec.run_id}.parquet", timeseries.data)
            series_sha = timeseries.sha256
        row = {**spec.flat(), **{name: metrics[name] for name in METRIC_COLUMNS}}
        table = pa.Table.from_pylist(
            [row], schema=_row_schema(tuple(spec.param_keys), tuple(spec.factor_keys))
        )
        meta = {
            **meta,
            _KEY + "parts": json.dumps(parts, sort_keys=True, default=str),
            _KEY + "timeseries_sha256": series_sha,
        }
        meta[ROW_SHA256_KEY] = row_sha256(table.to_pylist()[0], meta)
        table = table.replace_schema_metadata(meta)
        write_bytes_atomic(
            self.runs / f"{spec.run_id}.parquet", encode_table(table, use_dictionary=False)
        )
        self._metrics[spec.run_id] = {name: metrics[name] for name in METRIC_COLUMNS}
        self.n_written += 1

    def consolidate(self, specs: Sequence[RunSpec]) -> pd.DataFrame:
        """Write ``metrics.parquet`` with every run of ``specs``, in spec order, and return it.

        Scenario columns come from ``specs`` (so a renamed label shows its new name), metric
        columns from the runs verified or written by this store.

        Raises
        ------
        FileNotFoundError
            If a run of ``specs`` has not been verified or stored.
        """
        rows = []
        for spec in specs:
            if spec.run_id not in self._metrics:
                raise FileNotFoundError(
                    f"{self.runs / spec.run_id}.parquet: run {spec.index} "
                    f"({spec.controller.label}) has not been stored"
                )
            rows.append({**spec.flat(), **self._metrics[spec.run_id]})
        schema = table_schema(
            specs[0].param_keys if specs else (), specs[0].factor_keys if specs else ()
        )
        table = pa.Table.from_pylist(rows, schema=schema)
        runs_sha256 = _fingerprint_summary(specs, self._expected)["runs_sha256"]
        self._table_record = write_metrics_table(self.path, table, runs_sha256)
        return table.to_pandas()

    def mark_incomplete(self, config: StudyConfig, specs: Sequence[RunSpec]) -> None:
        """Say the folder is being changed: ``manifest.json`` with ``complete: false``."""
        if not self.marked_incomplete:
            self.write_manifest(config, specs, None)
            self.marked_incomplete = True

    def write_manifest(
        self,
        config: StudyConfig,
        specs: Sequence[RunSpec],
        table: pd.DataFrame | None,
        **extra: Any,
    ) -> dict[str, Any]:
        """Write ``config.toml``, then ``manifest.json`` (both atomic); return the manifest.

        ``complete`` is True only with a ``table`` holding every run of ``specs``, written by
        :meth:`consolidate` (whose record, :data:`study.store.metrics_table.MANIFEST_KEY`, the
        manifest keeps).
        """
        record = self._table_record
        complete = (
            table is not None
            and len(table) == len(specs)
            and record is not None
            and record["rows"] == len(specs)
        )
        failed = None if table is None else int((~table["success"].astype(bool)).sum())
        errors = None if table is None else int((table["cause"] == _EXCEPTION).sum())
        manifest = {
            "study": config.name,
            "complete": complete,
            "description": config.description,
            "config_file": config.file,
            "config_sha256": config.sha256,
            "config_text": config.text,
            **provenance(),
            "seeds": _seeds(config),
            "manifest_format": MANIFEST_FORMAT,
            "controllers": controller_records(
                config, specs, self._expected, {c.name: _origin(c.name) for c in config.controllers}
            ),
            "axes": axis_map(config),
            "simulation": simulation_record(config),
            "report": report_record(config),
            "fingerprints": _fingerprint_summary(specs, self._expected),
            "n_runs": len(specs),
            "n_failed": failed,
            "n_errors": errors,
            **({MANIFEST_KEY: record} if complete else {}),
            **extra,
        }
        if complete:
            _write_text_atomic(self.path / "config.toml", config.text)
        text = json.dumps(manifest, indent=2, default=str, allow_nan=True)
        _write_text_atomic(self.path / "manifest.json", text + "\n")
        return manifest


def _origin(name: str) -> dict[str, str]:
    """The distribution and version that provide controller ``name`` (empty if unknown)."""
    try:
        distribution, version = controller_origin(name)
    except KeyError:
        return {}
    return {"distribution": distribution, "version": version}


def _fingerprint_summary(
    specs: Sequence[RunSpec], expected: Mapping[str, tuple[dict[str, Any], str]]
) -> dict[str, Any]:
    """Per controller label: its code hashes and parameter hash; the packages; a study hash."""
    controllers: dict[str, Any] = {}
    packages: dict[str, Any] = {}
    for spec in specs:
        parts, _ = expected.get(spec.run_id, ({}, ""))
        if parts and spec.controller.label not in controllers:
            controllers[spec.controller.label] = {
                "parameters_sha256": parts["controller"]["parameters_sha256"],
                "code": parts["code"],
            }
            packages = parts["packages"]
    runs = "".join(expected[s.run_id][1] for s in specs if s.run_id in expected)
    return {
        "runs_sha256": hashlib.sha256(runs.encode()).hexdigest(),
        "packages": packages,
        "controllers": controllers,
    }


def _seeds(config: StudyConfig) -> dict[str, Any]:
    seeds: dict[str, Any] = {"study": config.seed, "disturbance": {}, "measurement_noise": []}
    entries = list(config.axes.disturbance if config.axes else ()) + [
        s.disturbance for s in config.scenarios
    ]
    for entry in entries:
        spec = dict(entry.spec)
        if spec.get("kind") == "noise":
            seeds["disturbance"][entry.label] = spec.get("seed")
    noises = list(config.axes.measurement_noise if config.axes else ()) + [
        s.measurement_noise for s in config.scenarios
    ]
    seeds["measurement_noise"] = sorted({n.seed for n in noises if n.q or n.qdot})
    return seeds


def require_folder(path: str | Path) -> None:
    """Refuse a results folder that is not there (before looking for what it holds).

    Raises
    ------
    MissingFolderError
        If ``path`` does not exist, or is a file.
    """
    folder = Path(path)
    if folder.is_dir():
        return
    if folder.exists():
        raise MissingFolderError(f"{path}: not a folder, expected a results folder")
    raise MissingFolderError(
        f"{path}: no such folder, expected a results folder (run a study into it first: "
        f"afsmc-study run CONFIG --out {path})"
    )


def require_complete(path: str | Path) -> dict[str, Any]:
    """The manifest of a finished results folder; refuse an incomplete one.

    Raises
    ------
    MissingFolderError
        If ``path`` does not exist or is not a folder.
    IncompleteFolderError
        If ``path`` has no manifest or its manifest says ``complete: false`` (a study is
        being written there, or was interrupted).
    """
    require_folder(path)
    manifest = _manifest(path)
    if manifest is None:
        raise IncompleteFolderError(
            f"{path}: no manifest.json, expected a finished results "
            "folder (run the study into it first)"
        )
    if manifest.get("complete") is not True:
        raise IncompleteFolderError(
            f"{path}: incomplete results of study {manifest.get('study')!r} (a run is in "
            "progress or was interrupted), expected a finished folder: rerun the same "
            "command to complete it"
        )
    return manifest


def _manifest(path: str | Path) -> dict[str, Any] | None:
    """The folder's manifest within the limits (None: it has none)."""
    file = Path(path) / "manifest.json"
    try:
        return read_manifest(path)
    except UsageError:
        raise
    except (OSError, ValueError) as exc:
        raise IncompleteFolderError(
            f"{file}: unreadable ({exc}), expected a manifest written by afsmc-study run"
        ) from None


def load_results(path: str | Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a results folder: the verified metrics table (spec order) and the manifest.

    The one reader of ``metrics.parquet``: the manifest within the folder limits, the table
    verified against the manifest's record of it (:mod:`study.store.metrics_table`).

    Raises
    ------
    MissingFolderError
        If ``path`` does not exist or is not a folder.
    FileNotFoundError
        If ``path`` has no ``metrics.parquet``.
    IncompleteFolderError
        If the folder has no readable ``manifest.json``.
    DamagedTableError
        If the table cannot be verified (a folder of an older afsmc-study) or fails to (a
        damaged, truncated or hand-edited table).
    FolderLimitError
        If the manifest, ``config.toml`` or the table exceeds its limit
        (:mod:`study.store.folder_limits`).
    """
    path = Path(path)
    require_folder(path)
    if not (path / "metrics.parquet").is_file():
        raise FileNotFoundError(f"{path}: no metrics.parquet (is this a results folder?)")
    manifest = _manifest(path)
    if manifest is None:
        raise IncompleteFolderError(
            f"{path}: no manifest.json, expected a results folder written by afsmc-study run "
            "(run the study into it again)"
        )
    config = path / "config.toml"
    if config.is_file():
        check_size(config, MAX_CONFIG_BYTES)
    return read_metrics_table(path, manifest), manifest


def load_timeseries(path: str | Path, run_id: str) -> pd.DataFrame:
    """The stored time series of one run (columns of ``SimulationResult.to_pandas``).

    Raises
    ------
    FileNotFoundError
        If the run has no stored time series.
    IncompleteFolderError
        If the file is damaged (a rerun of the study recomputes it).
    FolderLimitError
        If the file is larger than :data:`study.store.folder_limits.MAX_TIMESERIES_BYTES`.
    """
    file = Path(path) / "timeseries" / f"{run_id}.parquet"
    if not file.is_file():
        raise FileNotFoundError(f"{file}: no time series stored for run {run_id!r}")
    check_size(file, MAX_TIMESERIES_BYTES)
    try:
        return _read(file).to_pandas()
    except (OSError, pa.ArrowException) as exc:
        raise IncompleteFolderError(
            f"{file}: damaged ({type(exc).__name__}: {exc}), expected "
            "a readable time series: rerun the study command to "
            "recompute it"
        ) from None
