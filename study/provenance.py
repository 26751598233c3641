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

PACKAGES = ("numpy", "scipy", "numba", "control", "pandas", "pyarrow", "matplotlib", "dask",
            "distributed", "tqdm", "jinja2", "weasyprint")


def package_version(name: str) -> str | None:
    """Installed version of the distribution ``name``, or None if it is not installed."""
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return None


def code_version() -> str:
    """This package's version (setuptools-scm: it carries the git commit it was built from).

    When the code runs from a git work tree (an editable install), ``git describe --always
    --dirty`` of that tree is appended, so uncommitted edits show as ``-dirty``.
    """
    version = package_version("afsmc-study") or "unknown"
    try:
        described = subprocess.run(
            ["git", "describe", "--always", "--dirty"], cwd=Path(__file__).resolve().parent,
            capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return version
    return f"{version}+git.{described}" if described else version


def provenance() -> dict[str, Any]:
    """Code version, package versions, Python, date and platform, for a manifest."""
    return {
        "code_version": code_version(),
        "packages": {name: package_version(name) for name in PACKAGES},
        "python": sys.version.split()[0],
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "platform": {"system": platform.platform(), "machine": platform.machine(),
                     "processor": platform.processor(), "cpus": os.cpu_count()},
    }
