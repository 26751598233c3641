"""``afsmc-study --version``: the installed package version and the code version."""

from __future__ import annotations

import importlib.metadata

import pytest

from afsmc_study.main import main
from study.store.provenance import code_version


def test_version_prints_package_and_code_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    out = capsys.readouterr().out.strip()
    assert out == (
        f"afsmc-study {importlib.metadata.version('afsmc-study')} (code {code_version()})"
    )
