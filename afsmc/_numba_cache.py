"""Point numba's on-disk cache at a folder keyed by a hash of this project's source.

numba invalidates a cached function only when *its own* file changes, not when a function it
calls (in another file) does; the simulator's loop inlines the plant, so a stale cache could
silently run old physics. Keying the folder by the source of every package of the project
makes any edit start a fresh cache. ``NUMBA_CACHE_DIR``, when set, is respected as is.

Imported first by ``afsmc``, ``baselines`` and ``study``, before any ``@njit(cache=True)``.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

__all__ = ["cache_directory"]

_PACKAGES = ("afsmc", "baselines", "study")


def _source_digest() -> str:
    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for package in _PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            digest.update(str(path.relative_to(root)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def cache_directory() -> Path:
    """The folder numba caches compiled functions in for this version of the source.

    Returns
    -------
    Path
        ``NUMBA_CACHE_DIR`` when set, else ``afsmc-study/numba/<digest>`` under
        ``XDG_CACHE_HOME`` (``~/.cache`` when it is unset, empty or relative), the digest a
        hash of the source of the ``afsmc``, ``baselines`` and ``study`` packages.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    if not base.is_absolute():  # empty or relative: ignored, as the XDG specification says
        base = Path.home() / ".cache"
    return base / "afsmc-study" / "numba" / _source_digest()


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = str(cache_directory())  # type: ignore[attr-defined]
