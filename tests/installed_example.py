"""Install an example plugin package for a test module, as a user would, and take it away.

The package is installed with ``pip install --no-deps --no-build-isolation --target`` into a
temporary folder put on ``sys.path`` and ``PYTHONPATH`` (the test environment is left as it
was; worker processes find the plugin through their own entry-point scan). Both registries
are refreshed on the way in and out.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from afsmc import registry
from afsmc.plants import registry as plants

__all__ = ["installed_example"]


@contextlib.contextmanager
def installed_example(example: Path, target: Path, module: str) -> Iterator[Path]:
    """``example`` installed into ``target`` for the duration of the block.

    Parameters
    ----------
    example : Path
        The example's folder (its ``pyproject.toml``).
    target : Path
        An empty temporary folder.
    module : str
        The example's top-level module, forgotten afterwards.

    Yields
    ------
    Path
        ``target``.
    """
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(example),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    with pytest.MonkeyPatch.context() as patch:
        patch.syspath_prepend(str(target))
        patch.setenv(
            "PYTHONPATH",
            os.pathsep.join([str(target), *filter(None, [os.environ.get("PYTHONPATH")])]),
        )
        registry.refresh()
        plants.refresh_plants()
        try:
            yield target
        finally:
            registry.refresh()
            plants.refresh_plants()
            sys.modules.pop(module, None)
