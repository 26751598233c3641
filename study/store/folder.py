"""The results folder of a study: its runs stored by chunk, a consolidated table, a manifest.

::

    <out>/
      .lock                          held (flock) by the one process writing the folder
      runs/part-<seq>.parquet        the rows of up to FLUSH_RUNS runs: scenario columns +
                                     metric columns, and per run its integrity record: run id,
                                     fingerprint (its parts once per controller in the file's
                                     metadata), SHA-256 of its series and of its row
                                     (study.store.chunks, study.store.run_row)
      timeseries/part-<seq>.zip      the series of those runs: members <run_id>.parquet, the
                                     worker's Parquet file unchanged (every output.store_every
                                     sample; every sample for the nominal scenario), ZIP_STORED
      timeseries/index.parquet       run id → pack, offset, size, SHA-256 of its live series
                                     (study.store.series_index); the manifest records it
      metrics.parquet                every run of the config, in spec order; the manifest
                                     records its size, row count and SHA-256
                                     (study.store.metrics_table)
      config.toml                    a copy of the config
      manifest.json                  config text and sha256, code and package versions, seeds,
                                     fingerprints, number of runs and failures, ``complete``;
                                     each controller's resolved parameters, the axis → column
                                     map, the simulation and report settings, the links to
                                     companion folders (study.store.manifest_record), the
                                     layout (version 2, number of chunks) and the index record

Why chunks: one file per run and per series (layout 1) cost the parent process ~5 ms per run
and a 100,000-run study 200,000 files; a chunk is two files per :data:`FLUSH_RUNS` runs (or
per :data:`FLUSH_BYTES` of series, or per :data:`FLUSH_SECONDS` of results), written in one
call each. The store buffers finished runs and flushes a chunk when one of those is reached, at
the end and, through the runner, on an interrupt or an error, so a result computed is stored
before the error propagates; a SIGKILL loses at most the unflushed buffer, which the resume
recomputes. :attr:`ResultStore.n_written` counts the runs flushed.

Every file is written to a temporary name and moved into place with :func:`os.replace`; a
chunk's series pack is written before its rows. Parquet files carry page checksums (CRC-32 of
every data page), so a flipped byte of a stored value fails the read; ZIP members carry a
CRC-32 and their SHA-256 is in their run's record. On resume :meth:`ResultStore.verify` reads
each rows chunk once, the latest first: of each run of the config, the latest record that
verifies is reused (a run recomputed into a later chunk supersedes its earlier record). A record
is not reused, and its run alone is recomputed, if its fingerprint is stale (the reason named,
:func:`study.store.fingerprint.describe_change`), its row is another run's (its identity
columns, :mod:`study.store.run_row`) or was edited (its row SHA-256), the run raised (retried),
or its series member is missing or fails its SHA-256; a rows chunk that cannot be read
whole (truncated, a failing page checksum) recomputes the runs it held, with one note naming it.

Garbage: once every run is stored, :meth:`ResultStore.consolidate` removes every chunk none of
whose records is live and compacts every chunk with more superseded records than live ones, so
a folder never holds more superseded records than live ones. Files of layout 1 found in a
folder are not reused (their fingerprints are stale since that release anyway): one note says
so and they are removed once the study is complete.

``manifest.json`` is written last, with ``complete: true`` only when ``metrics.parquet``
holds every run of the config; before the first change to a finished folder it is rewritten
with ``complete: false`` (:func:`study.store.reading.require_complete` refuses such a
folder). Readers go through :mod:`study.store.reading`.
"""

from __future__ import annotations

import datetime
import functools
import hashlib
import json
import os
import shutil
import time
import zipfile
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa

from afsmc.registry import controller_origin
from study.config.study_config import StudyConfig
from study.design.scenarios import SCENARIO_COLUMNS, RunSpec
from study.errors import UsageError
from study.sim.metrics import METRIC_COLUMNS
from study.sim.series import EncodedSeries, decimation_meta, encode_series
from study.store.chunks import (
    LAYOUT_VERSION,
    ChunkRecord,
    PartsCatalogue,
    chunk_files,
    chunk_name,
    chunk_seq,
    encode_pack,
    encode_rows,
    encode_rows_table,
    member_name,
    read_rows,
    readable_run_ids,
    select_rows,
)
from study.store.fingerprint import describe_change
from study.store.folder_limits import (
    MAX_TABLE_BYTES,
    MAX_TIMESERIES_BYTES,
    check_length,
    check_size,
)
from study.store.lock import FolderLock, created_by_this_process, remove_stale_temporaries
from study.store.manifest_record import (
    MANIFEST_FORMAT,
    axis_map,
    controller_records,
    report_record,
    simulation_record,
)
from study.store.metrics_table import MANIFEST_KEY, write_metrics_table
from study.store.provenance import provenance
from study.store.run_row import identity_mismatch, row_sha256
from study.store.series_index import INDEX_FILE, write_index
from study.store.series_index import MANIFEST_KEY as INDEX_KEY
from study.store.series_index import forget as forget_index

__all__ = [
    "BOOLEAN_COLUMNS",
    "FLUSH_BYTES",
    "FLUSH_RUNS",
    "FLUSH_SECONDS",
    "NONDETERMINISTIC_COLUMNS",
    "ResultStore",
    "StudyMismatchError",
    "Verification",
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
_CORRUPT = "corrupt or unreadable file"
_UNREADABLE = (OSError, pa.ArrowException, ValueError, KeyError, UnicodeDecodeError)

FLUSH_RUNS = 1_000
"""A chunk is flushed when it holds this many runs..."""
FLUSH_BYTES = 64 * 2**20
"""... or this many bytes of series..."""
FLUSH_SECONDS = 5.0
"""... or when a result arrives this many seconds or more after the first run the buffer holds
(a store opened long before its first result, as the later studies of the main job are, does
not flush that result alone)."""


class StudyMismatchError(UsageError):
    """A results folder that holds another study."""


def table_schema(param_keys: Sequence[str] = (), factor_keys: Sequence[str] = ()) -> pa.Schema:
    """Schema of ``metrics.parquet``: scenario columns, ``<name>_factor`` columns of the plant
    parameters a study scales besides m0, m1 and l, ``param_<key>`` columns, metrics.

    Parameters
    ----------
    param_keys : sequence of str, optional
        The numeric controller parameters that get a ``param_<key>`` column (default none).
    factor_keys : sequence of str, optional
        The further plant parameters scaled, each a ``<key>_factor`` column (default none).

    Returns
    -------
    pyarrow.Schema
        :data:`~study.design.scenarios.SCENARIO_COLUMNS`, the factor columns, the parameter
        columns and :data:`~study.sim.metrics.METRIC_COLUMNS`, in that order: string, int64
        and boolean columns as such, every other one float64.
    """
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

    Finished runs are buffered and stored by chunk (:meth:`flush`): when the buffer holds
    :data:`FLUSH_RUNS` runs or :data:`FLUSH_BYTES` of series, when a result arrives
    :data:`FLUSH_SECONDS` or more after the buffer's first run, and at :meth:`consolidate`; the
    runner flushes on an interrupt or an error too. :attr:`n_written` counts the runs stored.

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
        self._live: dict[str, tuple[int, int, str]] = {}  # run id → (chunk, row, series sha)
        self._rows_in: dict[int, int] = {}  # chunk → its number of records
        self._pending: list[_Pending] = []
        self._pending_bytes = 0
        self._pending_keys: tuple[tuple[str, ...], tuple[str, ...]] | None = None
        self._buffer_started = time.monotonic()
        self._catalogue = PartsCatalogue()
        self._seq = 1 + max(
            [0, *chunk_files(self.runs, ".parquet"), *chunk_files(self.timeseries, ".zip")]
        )
        self.n_written = 0
        self.marked_incomplete = False
        self._table_record: dict[str, Any] | None = None
        self._index_record: dict[str, Any] | None = None

    def _check_damaged(self, folder: Path) -> None:
        """Refuse a damaged layout: ``folder`` not a folder, or a folder where a file belongs."""
        problem = None
        if folder.exists() and not folder.is_dir():
            problem = f"{folder}: is a file, expected the folder {folder.name}/ of a results folder"
        elif folder.is_dir():
            inner = next((p for p in folder.glob("part-*") if p.is_dir()), None)
            if inner is not None:
                kind = "rows chunk" if folder.name == "runs" else "series pack"
                problem = f"{inner}: is a folder, expected a {kind} file"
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

    def _old_layout_files(self) -> list[Path]:
        """Files of the one-file-per-run layout (layout 1) in the folder."""
        return [
            path
            for folder in (self.runs, self.timeseries)
            for path in folder.glob("*.parquet")
            if chunk_seq(path) is None and path.name != INDEX_FILE and path.is_file()
        ]

    def verify(self, specs: Sequence[RunSpec]) -> Verification:
        """Check every stored run of ``specs``; list those to (re)compute and why.

        Each rows chunk is read once, the latest first; a run's latest record that verifies is
        reused, and the reason a run is recomputed is its latest record's fault.
        """
        found = Verification()
        old = self._old_layout_files()
        if old:
            found.notes.append(
                f"{self.path}: {len(old)} files of the one-file-per-run layout of an older "
                "afsmc-study (runs/<run_id>.parquet, timeseries/<run_id>.parquet): not "
                "reused (their runs are recomputed); removed once the study is complete"
            )
        wanted = {spec.run_id: spec for spec in specs}
        faults: dict[str, tuple[str, str | None]] = {}  # run id → (reason, note): the latest
        packs = _Packs(self.timeseries, found.notes)
        self._live = {}
        self._rows_in = {}
        for seq, file in reversed(chunk_files(self.runs, ".parquet").items()):
            try:
                check_size(file, MAX_TABLE_BYTES)
                records = read_rows(file)
            except UsageError:
                raise
            except _UNREADABLE as exc:
                runs = readable_run_ids(file) or packs.names(seq)
                found.notes.append(
                    f"{file}: corrupt ({type(exc).__name__}: {exc}); its runs are recomputed"
                )
                for run_id in runs:
                    if run_id in wanted and run_id not in self._live:
                        faults.setdefault(run_id, ("corrupt or unreadable file", None))
                continue
            self._rows_in[seq] = len(records)
            for record in reversed(records):
                spec = wanted.get(record.run_id)
                if spec is None or record.run_id in self._live:
                    continue  # another config's run, or superseded by a later record
                fault = self._check(spec, record, file, packs.pack(seq))
                if fault is None:
                    self._live[record.run_id] = (seq, record.position, record.series_sha256)
                else:
                    faults.setdefault(record.run_id, fault)
        packs.close()
        for spec in specs:
            if spec.run_id in self._live:
                continue
            found.todo.append(spec)
            fault = faults.get(spec.run_id)
            if fault is None:
                found.n_new += 1
                continue
            reason, line = fault
            found.reasons[reason] += 1
            if line is not None:
                found.notes.append(line)
        return found

    def _check(
        self, spec: RunSpec, record: ChunkRecord, file: Path, pack: _Pack
    ) -> tuple[str, str | None] | None:
        """None if ``record`` is a current and whole record of ``spec``, else (reason, note)."""
        where = f"{file} (run {spec.run_id})"
        parts, fingerprint = self._expected.get(spec.run_id, (None, None))
        if fingerprint is not None and record.fingerprint != fingerprint:
            return describe_change(spec.controller.label, record.parts, parts or {}), None
        stored = record.row
        try:  # after the fingerprint: an older record may lack a metric added since
            row = {name: stored[name] for name in METRIC_COLUMNS}
        except KeyError as exc:
            return _CORRUPT, f"{where}: corrupt (no column {exc}); recomputed"
        other = identity_mismatch(stored, spec)
        if other is not None:
            line = f"{where}: holds the row of another run ({other}); recomputed"
            return "foreign file", line
        if row_sha256(stored, record.bound_metadata()) != record.row_sha256:
            line = (
                f"{where}: row differs from the SHA-256 its record holds (edited, or "
                "another run's row with this run's record); recomputed"
            )
            return _CORRUPT, line
        if row["cause"] == _EXCEPTION:
            return "raised last time (retried)", None
        if record.series_sha256:
            fault = pack.check(member_name(spec.run_id), record.series_sha256)
            if fault is not None:
                return fault
        self._metrics[spec.run_id] = row
        return None

    def write_run(
        self,
        spec: RunSpec,
        metrics: dict[str, Any],
        timeseries: EncodedSeries | pd.DataFrame | None,
    ) -> None:
        """Take one finished run; it is stored with its chunk (:meth:`flush`).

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
        if isinstance(timeseries, pd.DataFrame):
            table = pa.Table.from_pandas(timeseries, preserve_index=False)
            decimation = decimation_meta(spec.store_every, spec.scenario.Ts)
            timeseries = encode_series(table, {_KEY + "run_id": spec.run_id, **decimation})
        keys = (tuple(spec.param_keys), tuple(spec.factor_keys))
        if self._pending and keys != self._pending_keys:
            self.flush()  # one schema per chunk
        self._pending_keys = keys
        values = {name: metrics[name] for name in METRIC_COLUMNS}
        if not self._pending:  # the buffer's clock starts with its first run
            self._buffer_started = time.monotonic()
        self._pending.append(_Pending(spec, {**spec.flat(), **values}, timeseries))
        self._pending_bytes += 0 if timeseries is None else len(timeseries.data)
        self._metrics[spec.run_id] = values
        if (
            len(self._pending) >= FLUSH_RUNS
            or self._pending_bytes >= FLUSH_BYTES
            or time.monotonic() - self._buffer_started >= FLUSH_SECONDS
        ):
            self.flush()

    def flush(self) -> None:
        """Store the buffered runs as one chunk: their series pack, then their rows chunk."""
        if not self._pending:
            return
        pending, keys = self._pending, self._pending_keys
        assert keys is not None
        seq = self._seq
        self._seq += 1
        members = [
            (member_name(p.spec.run_id), p.series.data) for p in pending if p.series is not None
        ]
        if members:
            write_bytes_atomic(self.timeseries / chunk_name(seq, ".zip"), encode_pack(members))
        records, catalogue = [], {}
        for p in pending:
            parts, fingerprint = self._expected.get(p.spec.run_id, ({}, ""))
            key, shared = self._catalogue.key(parts)
            catalogue[key] = shared
            series = "" if p.series is None else p.series.sha256
            records.append((p.spec.run_id, fingerprint, key, series))
        data = encode_rows([p.row for p in pending], _row_schema(*keys), records, catalogue)
        write_bytes_atomic(self.runs / chunk_name(seq, ".parquet"), data)
        for position, (run_id, _, _, series) in enumerate(records):
            self._live[run_id] = (seq, position, series)
        self._rows_in[seq] = len(pending)
        self.n_written += len(pending)
        self._pending, self._pending_bytes = [], 0

    def consolidate(self, specs: Sequence[RunSpec]) -> pd.DataFrame:
        """Write ``metrics.parquet`` with every run of ``specs``, in spec order, and return it.

        The buffered runs are flushed first. Scenario columns come from ``specs`` (so a renamed
        label shows its new name), metric columns from the runs verified or written by this
        store. The table written, the garbage is collected (:meth:`_collect_garbage`) and the
        series index written (:func:`study.store.series_index.write_index`).

        Raises
        ------
        FileNotFoundError
            If a run of ``specs`` has not been verified or stored.
        """
        self.flush()
        rows = []
        for spec in specs:
            if spec.run_id not in self._metrics or spec.run_id not in self._live:
                raise FileNotFoundError(
                    f"{self.runs}: run {spec.run_id} ({spec.index}, {spec.controller.label}) "
                    "has not been stored"
                )
            rows.append({**spec.flat(), **self._metrics[spec.run_id]})
        schema = table_schema(
            specs[0].param_keys if specs else (), specs[0].factor_keys if specs else ()
        )
        table = pa.Table.from_pylist(rows, schema=schema)
        runs_sha256 = _fingerprint_summary(specs, self._expected)["runs_sha256"]
        self._table_record = write_metrics_table(self.path, table, runs_sha256)
        self._collect_garbage(specs)
        forget_index(self.path)
        live = [(spec.run_id, *self._live[spec.run_id]) for spec in specs]
        self._index_record = write_index(
            self.path, ((run_id, seq, sha) for run_id, seq, _, sha in live if sha)
        )
        return table.to_pandas()

    def _collect_garbage(self, specs: Sequence[RunSpec]) -> None:
        """Once every run of ``specs`` is stored: remove what no live record needs.

        A chunk none of whose records is live (superseded by a later record, stale, damaged,
        or of a run the config no longer holds) is removed, rows chunk first, then its pack; a
        chunk with more superseded records than live ones is compacted: its live rows (with
        their records) and series members (bytes unchanged) are written as a new chunk, then
        it is removed. So superseded records never outnumber live ones after a study, and
        the folder holds O(runs / :data:`FLUSH_RUNS`) chunks. A pack without a rows chunk (a
        flush cut short) and the files of the one-file-per-run layout are removed too.
        """
        by_seq: dict[int, list[tuple[str, int, str]]] = {}
        for spec in specs:
            seq, position, sha = self._live[spec.run_id]
            by_seq.setdefault(seq, []).append((spec.run_id, position, sha))
        rows_files = chunk_files(self.runs, ".parquet")
        for seq, file in rows_files.items():
            live = by_seq.get(seq, [])
            total = self._rows_in.get(seq)
            if total is None:  # not read by verify (unreadable): nothing of it is live
                total = len(live) + 1
            if not live:
                file.unlink(missing_ok=True)
            elif len(live) < total - len(live):
                self._compact(seq, live)
        packs = chunk_files(self.timeseries, ".zip")
        rows_left = chunk_files(self.runs, ".parquet")
        for seq, pack in packs.items():
            if seq not in rows_left:
                pack.unlink(missing_ok=True)
        for path in self._old_layout_files():
            path.unlink(missing_ok=True)

    def _compact(self, seq: int, live: Sequence[tuple[str, int, str]]) -> None:
        """Rewrite chunk ``seq``'s ``live`` records as a new chunk, then remove it."""
        new = self._seq
        self._seq += 1
        old_pack = self.timeseries / chunk_name(seq, ".zip")
        members = [(member_name(run_id), sha) for run_id, _, sha in live if sha]
        if members:
            with zipfile.ZipFile(old_pack) as pack:
                data = [(name, pack.read(name)) for name, _ in members]
            write_bytes_atomic(self.timeseries / chunk_name(new, ".zip"), encode_pack(data))
        old_rows = self.runs / chunk_name(seq, ".parquet")
        table, catalogue = select_rows(old_rows, [position for _, position, _ in live])
        write_bytes_atomic(
            self.runs / chunk_name(new, ".parquet"), encode_rows_table(table, catalogue)
        )
        for i, (run_id, _, sha) in enumerate(live):
            self._live[run_id] = (new, i, sha)
        self._rows_in[new] = len(live)
        old_rows.unlink()
        old_pack.unlink(missing_ok=True)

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
            "layout": {
                "version": LAYOUT_VERSION,
                "chunks": len(chunk_files(self.runs, ".parquet")),
            },
            **({MANIFEST_KEY: record} if complete else {}),
            **({INDEX_KEY: self._index_record} if complete and self._index_record else {}),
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


class _Pending:
    """A run taken by :meth:`ResultStore.write_run`, not yet flushed."""

    __slots__ = ("row", "series", "spec")

    def __init__(self, spec: RunSpec, row: dict[str, Any], series: EncodedSeries | None) -> None:
        self.spec, self.row, self.series = spec, row, series


class _Pack:
    """One series pack as :meth:`ResultStore.verify` reads it (opened on first use)."""

    def __init__(self, file: Path, notes: list[str]) -> None:
        self.file = file
        self._notes = notes
        self._zip: zipfile.ZipFile | None = None
        self._fault: tuple[str, str] | None = None
        self._opened = False

    def _open(self) -> None:
        self._opened = True
        if not self.file.is_file():
            self._fault = ("missing time series", "missing")
        else:
            try:
                self._zip = zipfile.ZipFile(self.file)
            except (OSError, zipfile.BadZipFile, ValueError) as exc:
                self._fault = ("corrupt time series", f"corrupt ({type(exc).__name__}: {exc})")
        if self._fault is not None:
            self._notes.append(f"{self.file}: {self._fault[1]}; the runs it held are recomputed")

    def names(self) -> list[str]:
        """The run ids of its members (none if unreadable)."""
        if not self.file.is_file():
            return []
        if not self._opened:
            self._open()
        if self._zip is None:
            return []
        return [n.removesuffix(".parquet") for n in self._zip.namelist() if n.endswith(".parquet")]

    def check(self, name: str, sha256: str) -> tuple[str, str | None] | None:
        """None if member ``name`` is there with SHA-256 ``sha256``, else (reason, note)."""
        if not self._opened:
            self._open()
        if self._zip is None:
            assert self._fault is not None
            return self._fault[0], None
        try:
            info = self._zip.getinfo(name)
            check_length(f"{self.file}: member {name}", info.file_size, MAX_TIMESERIES_BYTES)
            data = self._zip.read(info)
        except KeyError:
            return "missing time series", f"{self.file}: no member {name}; recomputed"
        except (OSError, zipfile.BadZipFile, ValueError) as exc:
            return "corrupt time series", (
                f"{self.file}: member {name} unreadable ({type(exc).__name__}: {exc}); recomputed"
            )
        if hashlib.sha256(data).hexdigest() != sha256:
            return "corrupt time series", (
                f"{self.file}: member {name}: checksum mismatch (corrupt or another run's); "
                "recomputed"
            )
        return None

    def close(self) -> None:
        """Close the archive."""
        if self._zip is not None:
            self._zip.close()


class _Packs:
    """The series packs of a folder as :meth:`ResultStore.verify` reads them, each once."""

    def __init__(self, folder: Path, notes: list[str]) -> None:
        self._folder, self._notes = folder, notes
        self._packs: dict[int, _Pack] = {}

    def pack(self, seq: int) -> _Pack:
        """The pack of chunk ``seq``."""
        if seq not in self._packs:
            self._packs[seq] = _Pack(self._folder / chunk_name(seq, ".zip"), self._notes)
        return self._packs[seq]

    def names(self, seq: int) -> list[str]:
        """The run ids the pack of chunk ``seq`` holds series of."""
        return self.pack(seq).names()

    def close(self) -> None:
        """Close every pack opened."""
        for pack in self._packs.values():
            pack.close()
