"""A results folder that is not there is named as missing, not as a folder without a manifest."""

from __future__ import annotations

from pathlib import Path

import pytest

from afsmc_study.main import main
from study.store.reading import MissingFolderError, load_results, load_timeseries, require_complete


@pytest.mark.parametrize("command", ["report", "check", "findings"])
def test_a_missing_folder_is_named_missing(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "no" / "such" / "dir"
    assert main([command, str(missing)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"afsmc-study {command}: error: {missing}: no such folder")
    assert "manifest" not in err
    assert not missing.exists()  # nothing made on the way


@pytest.mark.parametrize("command", ["report", "check", "findings"])
def test_a_file_is_not_a_folder(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = tmp_path / "metrics.csv"
    file.write_text("a,b\n", encoding="utf-8")
    assert main([command, str(file)]) == 2
    assert f"{file}: not a folder, expected a results folder" in capsys.readouterr().err


def test_an_empty_folder_still_lacks_its_manifest(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["check", str(tmp_path)]) == 2
    assert f"{tmp_path}: no manifest.json" in capsys.readouterr().err


def test_the_readers_refuse_a_missing_folder(tmp_path: Path) -> None:
    for reader in (require_complete, load_results):
        with pytest.raises(MissingFolderError, match="no such folder"):
            reader(tmp_path / "gone")


def test_the_time_series_reader_refuses_a_missing_folder(tmp_path: Path) -> None:
    """It named the folder's missing ``timeseries`` as "no time series stored for run …"."""
    gone = tmp_path / "gone"
    with pytest.raises(MissingFolderError, match=rf"^{gone}: no such folder"):
        load_timeseries(gone, "0123abcd")
    file = tmp_path / "metrics.csv"
    file.write_text("a,b\n", encoding="utf-8")
    with pytest.raises(MissingFolderError, match=rf"^{file}: not a folder"):
        load_timeseries(file, "0123abcd")
    assert not gone.exists()
