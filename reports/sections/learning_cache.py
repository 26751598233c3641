"""The learning section's simulations, computed once per version of the code that makes them.

"What the fuzzy systems learn" (:mod:`reports.sections.learning_section`) replays the paper's case
at each adaptation scale and runs a width sweep: with the section's defaults 15 simulations (two
replays of the paper's case; the sweep's paper trajectory, then per width and plant one replay
adapting and one with adaptation off, 12) that do not depend on any results folder (seconds of CPU
at every build). They are deterministic, so :func:`learning_data` keeps them in a file keyed by a
fingerprint of everything that makes them — the source of every module an AFSMC run reaches
(:func:`study.store.fingerprint.code_hashes`), of this module, of the module that defines the
compute function and of the module closure of what it calls, derived from the function itself
(:func:`reports.data.computed_cache.function_code`), the versions of the numeric packages and the
scales — and computes them again only when the key changes or the file does not read back. The
file is ``$XDG_CACHE_HOME/afsmc-study/learning/<key>.npz`` (default ``~/.cache``; numbers only,
read without pickle); ``AFSMC_STUDY_NO_CACHE`` turns the cache off as it does the other
computed caches (:func:`reports.data.computed_cache.cache_disabled`).

The key says what made the numbers, not what they are: the file also holds the SHA-256 of its
content (every array's name, type, shape and bytes, and the scalars; :func:`content_sha256`),
written with it and checked when it is read. A file whose numbers no longer match it (edited
by hand, or by anything but this module) is computed again, with one
:class:`~reports.data.computed_cache.CacheContentWarning` naming it; its numbers are never shown.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import warnings
import zipfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from reports.data.computed_cache import (
    CacheContentWarning,
    cache_disabled,
    cache_folder,
    computed_key,
)
from reports.sections.learning import Replay, afsmc
from study.store.folder import write_bytes_atomic

__all__ = ["cache_file", "content_sha256", "learning_data", "learning_key"]

LearningData = tuple[dict[float, Replay], list[dict[str, float]]]
"""Replays by adaptation scale, and the rows of the width sweep."""

_ARRAYS = ("t", "f", "f_hat", "G", "G_hat")
_SCALARS = ("tail_rms", "success", "max_replay_error")
_META = "meta"
_SHA = "sha256"


def content_sha256(arrays: Mapping[str, np.ndarray], meta: str) -> str:
    """SHA-256 of a cache file's content: each array (name, dtype, shape, bytes) and ``meta``.

    Parameters
    ----------
    arrays : mapping
        The file's arrays by name (``meta`` and the hash itself excluded).
    meta : str
        The JSON text of its key and scalars.

    Returns
    -------
    str
        The hex digest (64 characters).
    """
    digest = hashlib.sha256()
    for name in sorted(arrays):
        array = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}|{array.dtype.str}|{array.shape}|".encode())
        digest.update(array.tobytes())
    digest.update(meta.encode())
    return digest.hexdigest()


def learning_key(scales: Sequence[float], compute: Callable[[], LearningData]) -> str:
    """SHA-256 of what makes the learning data: code, package versions, ``scales``
    (:func:`reports.data.computed_cache.computed_key`).

    The code is the module closure of the AFSMC, the source of this module (the file's
    layout), and what :func:`~reports.data.computed_cache.function_code` derives from
    ``compute``: the module that defines it (with the constants and arguments it passes, e.g.
    the scales and the width sweep's of :mod:`reports.sections.learning_section`), the module
    closure of every function it calls (:mod:`reports.sections.learning`) and the plain
    values it names.

    Parameters
    ----------
    scales : sequence of float
        Adaptation scales of the replays.
    compute : callable
        The Python function that computes the data.

    Returns
    -------
    str
        The hex digest (64 characters).
    """
    return computed_key(
        [afsmc()], [__name__], {"scales": [float(s) for s in scales]}, functions=[compute]
    )


def cache_file(key: str) -> Path:
    """Where the learning data of ``key`` is kept.

    Parameters
    ----------
    key : str
        The data's key (:func:`learning_key`); its first 32 characters name the file.

    Returns
    -------
    Path
        ``$XDG_CACHE_HOME/afsmc-study/learning/<key[:32]>.npz`` (default ``~/.cache``); the
        file need not exist.
    """
    return cache_folder("learning") / f"{key[:32]}.npz"


def _save(path: Path, key: str, data: LearningData) -> None:
    runs, rows = data
    arrays: dict[str, np.ndarray] = {}
    scalars = {}
    for i, (scale, r) in enumerate(runs.items()):
        for name in _ARRAYS:
            arrays[f"run{i}_{name}"] = getattr(r, name)
        scalars[str(i)] = {"scale": scale, **{name: getattr(r, name) for name in _SCALARS}}
    text = json.dumps({"key": key, "runs": scalars, "rows": rows})
    sha = content_sha256(arrays, text)
    arrays[_META] = np.array(text)
    arrays[_SHA] = np.array(sha)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)  # type: ignore[arg-type]
    path.parent.mkdir(parents=True, exist_ok=True)
    write_bytes_atomic(path, buffer.getvalue())


def _load(path: Path, key: str) -> LearningData | None:
    try:
        with np.load(path, allow_pickle=False) as stored:
            text = str(stored[_META])
            meta = json.loads(text)
            if meta.get("key") != key:
                return None
            arrays = {name: stored[name] for name in stored.files if name not in (_META, _SHA)}
            if _SHA not in stored.files or str(stored[_SHA]) != content_sha256(arrays, text):
                warnings.warn(
                    f"{path}: cached learning numbers differ from the SHA-256 stored with "
                    "them (edited after they were written); computed again, not shown",
                    CacheContentWarning,
                    stacklevel=3,
                )
                return None
            runs = {}
            for i, scalars in sorted(meta["runs"].items(), key=lambda item: int(item[0])):
                arrays = {name: stored[f"run{i}_{name}"] for name in _ARRAYS}
                runs[float(scalars["scale"])] = Replay(
                    **arrays,
                    tail_rms=float(scalars["tail_rms"]),
                    success=bool(scalars["success"]),
                    max_replay_error=float(scalars["max_replay_error"]),
                )
            rows = [{name: float(value) for name, value in row.items()} for row in meta["rows"]]
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile):
        return None  # missing, damaged (the zip CRC) or of another layout: computed again
    return runs, rows


def learning_data(scales: Sequence[float], compute: Callable[[], LearningData]) -> LearningData:
    """The learning data of ``scales``: from the cache when its key is current, else computed.

    Parameters
    ----------
    scales : sequence of float
        Adaptation scales of the replays (part of the key).
    compute : callable
        The Python function that computes the data (called only when the cache has no current
        copy); its code is part of the key (:func:`learning_key`).

    Returns
    -------
    tuple
        Replays by scale, and the width sweep's rows, exactly as ``compute`` returns them.
    """
    if cache_disabled():
        return compute()
    key = learning_key(scales, compute)
    path = cache_file(key)
    found = _load(path, key) if path.is_file() else None
    if found is not None:
        return found
    data = compute()
    with contextlib.suppress(OSError):  # a read-only home: the report is built all the same
        _save(path, key, data)
    return data
