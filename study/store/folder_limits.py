"""The limits on what a results folder's files may be, and the bounded reader of its manifest.

A results folder is input like a config: a command that reads one (``check``, ``findings``,
``report``) must not run for minutes or exhaust memory on a file edited by hand. The limits,
each derived from what the largest study a config may describe writes:

===========================  ==============================================================
:data:`MAX_MANIFEST_BYTES`   ``manifest.json``: a measured manifest takes ~130 bytes per run
                             (1,476 runs, 189 KB); :data:`study.config.validation.MAX_RUNS`
                             runs, ≈ 6.4 MB, plus a config of
                             :data:`~study.config.validation.MAX_FILE_BYTES` escaped, fit well
                             under 16 MiB
:data:`MAX_CONFIG_BYTES`     ``config.toml`` and the manifest's ``config_text``: a config file's
                             own limit (:data:`study.config.validation.MAX_FILE_BYTES`)
:data:`MAX_STRING`           every other string of the manifest (key or value): a description's
                             limit (:data:`study.config.validation.MAX_TEXT` characters)
:data:`MAX_TIMESERIES_BYTES` a run's series, a member of ``timeseries/part-<seq>.zip``:
                             :data:`~study.config.validation.MAX_SAMPLES` samples × 96 bytes
                             (time float64, 22 float32), 192 MB, stored uncompressed at
                             worst, rounded up to 256 MiB
:data:`MAX_TABLE_BYTES`      ``metrics.parquet``, a rows chunk ``runs/part-<seq>.parquet`` and
                             ``timeseries/index.parquet``: 1 GiB (a measured table takes
                             ~150 bytes per run)
===========================  ==============================================================

A file beyond its limit is refused with :class:`FolderLimitError`, one line naming the file,
the limit and the size, before it is read.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from study.config.validation import MAX_FILE_BYTES, MAX_TEXT
from study.errors import UsageError

__all__ = [
    "MAX_CONFIG_BYTES",
    "MAX_MANIFEST_BYTES",
    "MAX_STRING",
    "MAX_TABLE_BYTES",
    "MAX_TIMESERIES_BYTES",
    "FolderLimitError",
    "check_length",
    "check_size",
    "read_manifest",
]

MAX_MANIFEST_BYTES = 16 * 2**20
MAX_CONFIG_BYTES = MAX_FILE_BYTES
MAX_STRING = MAX_TEXT
MAX_TIMESERIES_BYTES = 256 * 2**20
MAX_TABLE_BYTES = 2**30

_CONFIG_TEXT = "config_text"


class FolderLimitError(UsageError):
    """A file of a results folder beyond its limit (the file, the limit and the size named)."""


def _too_large(file: Path, what: str, size: int, limit: int) -> FolderLimitError:
    return FolderLimitError(
        f"{file}: {what} is {size:,} bytes, expected at most {limit:,} (the limit for "
        "a folder written by afsmc-study run): run the same study again into the folder "
        "to rewrite it"
    )


def check_size(file: Path, limit: int) -> int:
    """The size of ``file`` in bytes; refuse one larger than ``limit``.

    Parameters
    ----------
    file : Path
        An existing file.
    limit : int
        Its largest allowed size, bytes.

    Returns
    -------
    int
        Its size.

    Raises
    ------
    FolderLimitError
        If the file is larger than ``limit``.
    """
    size = file.stat().st_size
    if size > limit:
        raise _too_large(file, "the file", size, limit)
    return size


def check_length(what: str, size: int, limit: int) -> None:
    """Refuse a part of a file (e.g. a pack's member, ``what``) of ``size`` bytes over ``limit``.

    Parameters
    ----------
    what : str
        What the part is, as the error names it (e.g. ``"<pack>: member <run_id>.parquet"``).
    size : int
        Its size, bytes.
    limit : int
        The largest size allowed, bytes.

    Raises
    ------
    FolderLimitError
        If ``size`` > ``limit``.
    """
    if size > limit:
        raise FolderLimitError(
            f"{what} is {size:,} bytes, expected at most {limit:,} (the limit for a folder "
            "written by afsmc-study run): run the same study again into the folder to "
            "rewrite it"
        )


def _check_strings(file: Path, value: Any, where: str) -> None:
    """Refuse a string of the manifest beyond its limit (``config_text``: a config's)."""
    if isinstance(value, str):
        limit = MAX_CONFIG_BYTES if where == _CONFIG_TEXT else MAX_STRING
        if len(value) > limit:
            raise FolderLimitError(
                f"{file}: {where} is {len(value):,} characters, expected at most {limit:,} "
                "(the limit of a config's text): run the same study again into the folder "
                "to rewrite it"
            )
    elif isinstance(value, Mapping):
        for key, item in value.items():
            name = f"{where}.{key}" if where else str(key)
            _check_strings(file, str(key), name if len(str(key)) <= MAX_STRING else "a key")
            _check_strings(file, item, name)
    elif isinstance(value, list):
        for i, item in enumerate(value):
            _check_strings(file, item, f"{where}[{i}]")


def read_manifest(folder: str | Path) -> dict[str, Any] | None:
    """The parsed ``manifest.json`` of ``folder`` (None when it has none), within the limits.

    Parameters
    ----------
    folder : str or Path
        A results folder.

    Returns
    -------
    dict or None
        The manifest.

    Raises
    ------
    FolderLimitError
        If the file is larger than :data:`MAX_MANIFEST_BYTES`, or a string in it longer than
        its limit (:data:`MAX_CONFIG_BYTES` for ``config_text``, :data:`MAX_STRING` else).
    ValueError
        If it does not parse as a JSON object.
    """
    file = Path(folder) / "manifest.json"
    if not file.is_file():
        return None
    check_size(file, MAX_MANIFEST_BYTES)
    try:
        manifest = json.loads(file.read_text(encoding="utf-8"))
    except RecursionError:
        raise ValueError("nested too deeply") from None
    if not isinstance(manifest, dict):
        raise ValueError(f"got a JSON {type(manifest).__name__}, expected an object")
    _check_strings(file, manifest, "")
    return manifest
