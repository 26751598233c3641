"""What made a result: code version, package versions, interpreter and machine."""

from __future__ import annotations

import datetime
import importlib.metadata
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

__all__ = ["PACKAGES", "code_version", "package_version", "provenance"]

PACKAGES = (
    "numpy",
    "scipy",
    "numba",
    "control",
    "pandas",
    "pyarrow",
    "matplotlib",
    "dask",
    "distributed",
    "tqdm",
    "jinja2",
    "weasyprint",
)


def package_version(name: str) -> str | None:
    """Installed version of the distribution ``name``, or None if it is not installed.

    Parameters
    ----------
    name : str
        The distribution's name (e.g. ``"numpy"``).

    Returns
    -------
    str or None
        Its version string, None if it is not installed.
    """
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return None


def code_version() -> str:
    """The commit the running code comes from.

    From a git work tree (an editable install or a checkout) this is ``git describe --always
    --dirty`` of that tree, so uncommitted edits show as ``-dirty``; from an installed wheel it
    is the package version, which setuptools-scm built from the commit (``0.1.devN+g<hash>``).

    Returns
    -------
    str
        ``"git <describe>"`` from a work tree, else the installed version of ``afsmc-study``,
        else ``"unknown"``.
    """
    try:
        described = subprocess.run(
            ["git", "describe", "--always", "--dirty"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        described = ""
    return f"git {described}" if described else package_version("afsmc-study") or "unknown"


def provenance() -> dict[str, Any]:
    """Code version, package versions, Python, date and platform, for a manifest.

    Returns
    -------
    dict
        ``code_version`` (:func:`code_version`), ``packages`` (each of :data:`PACKAGES` →
        its version or None), ``python`` (its version), ``date`` (UTC, ISO 8601 to the
        second) and ``platform`` (``system``, ``machine``, ``processor``, ``cpus``).
    """
    return {
        "code_version": code_version(),
        "packages": {name: package_version(name) for name in PACKAGES},
        "python": sys.version.split()[0],
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "platform": {
            "system": platform.platform(),
            "machine": platform.machine(),
            "processor": platform.processor(),
            "cpus": os.cpu_count(),
        },
    }
