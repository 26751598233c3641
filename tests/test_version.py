"""``afsmc-study --version``: the installed package version and the commit the code is from.

Checked against sources other than the code that prints it: the version must be a PEP 440
version of this distribution, and the code version is what ``git`` says of the checkout the
package is imported from (an installed wheel: the package version, which carries the commit).
"""

from __future__ import annotations

import importlib.metadata
import re
import subprocess
from pathlib import Path

import pytest

import afsmc_study
from afsmc_study.main import main

PEP440 = re.compile(r"\d+(\.\d+)*((a|b|rc)\d+)?(\.post\d+)?(\.dev\d+)?(\+[a-z0-9.]+)?")


def _git_describe(folder: Path) -> str | None:
    try:
        done = subprocess.run(
            ["git", "describe", "--always", "--dirty"],
            cwd=folder,
            capture_output=True,
            text=True,
            check=True,
        )
    except (OSError, subprocess.CalledProcessError):
        return None
    return done.stdout.strip() or None


def test_version_prints_the_package_version_and_the_commit(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    out = capsys.readouterr().out.strip()
    found = re.fullmatch(r"afsmc-study (\S+) \(code (.+)\)", out)
    assert found, out
    version, code = found.groups()
    assert PEP440.fullmatch(version), version
    assert version == importlib.metadata.version("afsmc-study")
    described = _git_describe(Path(afsmc_study.__file__).resolve().parent)
    if described is None:  # an installed wheel: its version names the commit
        assert code == version
    else:
        assert code == f"git {described}"
        commit = described.removesuffix("-dirty").rsplit("-g", 1)[-1]
        assert re.fullmatch(r"[0-9a-f]{7,40}", commit), described
