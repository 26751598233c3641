"""Reading a results folder that :class:`study.store.folder.ResultStore` wrote.

Readers go through :func:`load_results`: the manifest within the folder limits
(:func:`study.store.folder_limits.read_manifest`), the table verified against the manifest's record
of it (:func:`study.store.metrics_table.read_metrics_table`); a damaged, truncated or hand-edited
table is refused, never read. ``run`` into the folder rebuilds both from the chunks. A run's
series is read by :func:`load_timeseries` alone, located through the series index. A missing
folder is a :class:`MissingFolderError`, one that is not a whole study an
:class:`IncompleteFolderError` (:func:`require_complete`).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from study.errors import UsageError
from study.store.chunks import member_name, read_member
from study.store.folder_limits import (
    MAX_CONFIG_BYTES,
    MAX_TIMESERIES_BYTES,
    check_length,
    check_size,
    read_manifest,
)
from study.store.metrics_table import read_metrics_table
from study.store.series_index import locate

__all__ = [
    "IncompleteFolderError",
    "MissingFolderError",
    "load_results",
    "load_timeseries",
    "require_complete",
    "require_folder",
]


class IncompleteFolderError(UsageError):
    """A results folder that is not (yet) a whole study."""


class MissingFolderError(UsageError):
    """A results folder that does not exist (or a file where a folder is expected)."""


def require_folder(path: str | Path) -> None:
    """Refuse a results folder that is not there (before looking for what it holds).

    Parameters
    ----------
    path : str or Path
        The results folder.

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

    Parameters
    ----------
    path : str or Path
        The results folder.

    Returns
    -------
    dict
        The folder's ``manifest.json`` (read within its size limit), ``complete`` true.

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

    Parameters
    ----------
    path : str or Path
        The results folder.

    Returns
    -------
    table : DataFrame
        The metrics table, one row per run in spec order.
    manifest : dict
        The folder's ``manifest.json``.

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

    The run's member is found through the folder's series index, cached per folder
    (:func:`study.store.series_index.locate`), and read alone; its bytes must have the
    SHA-256 its run's record holds and every page checksum must pass.

    Parameters
    ----------
    path : str or Path
        The results folder.
    run_id : str
        The run's id.

    Returns
    -------
    DataFrame
        The run's stored samples (every ``store_every``-th and the last; ``time`` float64, the
        other columns float32).

    Raises
    ------
    MissingFolderError
        If ``path`` does not exist or is not a folder.
    FileNotFoundError
        If the run has no stored time series.
    IncompleteFolderError
        If its member is damaged (a rerun of the study recomputes it).
    FolderLimitError
        If the member is larger than :data:`study.store.folder_limits.MAX_TIMESERIES_BYTES`.
    """
    require_folder(path)
    entry = locate(path, run_id)
    folder = Path(path) / "timeseries"
    if entry is None:
        raise FileNotFoundError(f"{folder}: no time series stored for run {run_id!r}")
    file = folder / entry.pack
    name = member_name(run_id)
    check_length(f"{file}: member {name}", entry.size, MAX_TIMESERIES_BYTES)

    def damaged(problem: str) -> IncompleteFolderError:
        return IncompleteFolderError(
            f"{file}: member {name} damaged ({problem}), expected a readable time series: "
            "rerun the study command to recompute it"
        )

    try:
        data = read_member(file, name, entry.offset, entry.size)
    except (OSError, ValueError) as exc:
        raise damaged(f"{type(exc).__name__}: {exc}") from None
    if hashlib.sha256(data).hexdigest() != entry.sha256:
        raise damaged("its SHA-256 differs from the one its run's record holds")
    try:
        # ParquetFile, not read_table: one file in memory needs none of the dataset machinery
        # read_table sets up (the same table, in about half the time)
        member = pq.ParquetFile(pa.BufferReader(data), page_checksum_verification=True)
        return member.read().to_pandas()
    except (OSError, pa.ArrowException) as exc:
        raise damaged(f"{type(exc).__name__}: {exc}") from None
