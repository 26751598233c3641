"""``afsmc-study --version``: the installed package version and the commit the code is from.

Checked against sources other than the code that prints it: the version must be a PEP 440
version of this distribution, and the code version is what ``git`` says of the checkout the
package is imported from (an installed wheel: the package version, which carries the commit).
"""

from __future__ import annotations

import importlib.metadata
import re
import subprocess
import sys
from pathlib import Path

import pytest

import afsmc_study
from afsmc_study.main import main

ROOT = Path(__file__).resolve().parents[1]

_HEAVY = ("numba", "numpy", "pandas", "matplotlib", "study", "reports", "afsmc", "baselines")
"""What ``--version`` (and a refused command) must not import: it took 6 s when it did."""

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


def _imported_after(argv: list[str]) -> tuple[int, list[str], str]:
    """Run ``main(argv)`` in a fresh interpreter: its exit code, the heavy modules it
    imported, and what it printed on stderr."""
    script = (
        "import sys\n"
        "from afsmc_study.main import main\n"
        "try:\n"
        f"    code = main({argv!r})\n"
        "except SystemExit as stop:\n"
        "    code = stop.code\n"
        f"heavy = [m for m in {_HEAVY!r} if m in sys.modules]\n"
        "print(code, ' '.join(heavy))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, check=True
    )
    code, _, heavy = done.stdout.strip().splitlines()[-1].partition(" ")
    return int(code), heavy.split(), done.stderr


def test_version_imports_neither_numba_nor_the_study() -> None:
    code, heavy, _ = _imported_after(["--version"])
    assert code == 0
    assert heavy == []


def test_a_mistyped_command_is_refused_before_any_import_with_a_hint() -> None:
    code, heavy, err = _imported_after(["rnu"])
    assert code == 2
    assert heavy == []
    assert "invalid choice: 'rnu'" in err
    assert "did you mean 'run'?" in err


def test_a_command_far_from_any_gets_no_hint(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["xyzzy"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'xyzzy'" in err
    assert "did you mean" not in err
