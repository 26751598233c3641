"""A results folder is read only verified ("Trust, second pass").

The consolidated table against the manifest's record of it (study.store.metrics_table), and the
folder's files within their limits (study.store.folder_limits).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pyarrow as pa
import pytest
from parquet_damage import flip_value_byte, rewrite
from store_layout import member, pack_of

import study.store.reading as reading_module
from afsmc_study.main import main
from study.config.study_config import parse_config
from study.errors import StudyInterruptedError
from study.run.runner import run_study
from study.store.folder import ResultStore
from study.store.folder_limits import MAX_MANIFEST_BYTES, FolderLimitError
from study.store.reading import load_results, load_timeseries

COMMANDS = ("check", "findings", "report")


def text(T: float = 0.5) -> str:
    return (
        '[study]\nname = "integrity"\nseed = 5\n'
        '[[controllers]]\nname = "afsmc"\n[[controllers]]\nname = "fsmc"\n'
        f"[simulation]\nT = {T}\nTs = 0.001\n"
        '[axes]\ndisturbance = [{ label = "none" }, '
        '{ label = "hum", kind = "noise", amplitude = 0.05, cutoff = 10.0 }]\n'
        "mass = { m1 = [1.0, 2.0] }\n[output]\nstore_every = 5\n"
    )


def run(out: Path, source: str | None = None) -> Any:
    config = parse_config(source or text(), file="integrity.toml")
    return run_study(config, out, jobs=1, progress=False, note=lambda line: None)


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any]:
    out = tmp_path_factory.mktemp("reference") / "out"
    return out, run(out)


@pytest.fixture
def thresholds(tmp_path: Path) -> Path:
    file = tmp_path / "bounds.toml"
    file.write_text(
        '[[check]]\nname = "any"\nmetric = "rms_tail"\naggregate = "median"\nmax = 1e9\n'
    )
    return file


def arguments(command: str, out: Path, thresholds: Path) -> list[str]:
    return [command, str(out), *(["--thresholds", str(thresholds)] if command == "check" else [])]


def refused(
    capsys: pytest.CaptureFixture[str], command: str, out: Path, thresholds: Path, *words: str
) -> str:
    """Run ``command`` on ``out``: exit 2, one line naming the table and ``words``."""
    capsys.readouterr()
    assert main(arguments(command, out, thresholds)) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert str(out / "metrics.parquet") in lines[0]
    assert "run the same study again into the folder to rebuild it" in lines[0]
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


def _drop_rows(table: pa.Table) -> pa.Table:
    return table.slice(0, table.num_rows - 3)


def _edit_value(table: pa.Table) -> pa.Table:
    column = table.schema.get_field_index("rms_tail")
    values = table.column(column).to_pylist()
    values[0] = values[0] / 10
    return table.set_column(column, "rms_tail", pa.array(values, pa.float64()))


DAMAGES: dict[str, tuple[Callable[[Path], None], str]] = {
    "flipped byte": (lambda f: flip_value_byte(f, "rms_tail"), "page checksum fails"),
    "dropped rows": (lambda f: rewrite(f, _drop_rows), "differs from the SHA-256"),
    "edited value": (lambda f: rewrite(f, _edit_value), "differs from the SHA-256"),
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("damage", list(DAMAGES))
def test_a_damaged_table_is_refused_and_a_run_rebuilds_it(
    reference: tuple[Path, Any],
    tmp_path: Path,
    thresholds: Path,
    capsys: pytest.CaptureFixture[str],
    damage: str,
    command: str,
) -> None:
    out = tmp_path / "damaged"
    shutil.copytree(reference[0], out)
    change, words = DAMAGES[damage]
    change(out / "metrics.parquet")
    refused(capsys, command, out, thresholds, words)
    if command == "check":  # the runs' own files are intact: a run rebuilds the table
        again = run(out)
        assert again.n_computed == 0
        table, _ = load_results(out)
        assert table.drop(columns="wall_time").equals(reference[1].table.drop(columns="wall_time"))
        assert main(arguments("check", out, thresholds)) == 0


def test_the_row_count_is_checked_against_the_record(
    reference: tuple[Path, Any], tmp_path: Path, thresholds: Path, capsys: pytest.CaptureFixture
) -> None:
    # rows dropped, the file's size, hash (and the manifest's n_runs) edited to match
    out = tmp_path / "fewer"
    shutil.copytree(reference[0], out)
    file = out / "metrics.parquet"
    rewrite(file, _drop_rows)
    manifest = json.loads((out / "manifest.json").read_text())
    data = file.read_bytes()
    manifest["metrics_table"].update(bytes=len(data), sha256=hashlib.sha256(data).hexdigest())
    (out / "manifest.json").write_text(json.dumps(manifest))
    refused(capsys, "check", out, thresholds, "5 rows, the manifest records 8")
    manifest["metrics_table"]["rows"] = 5
    (out / "manifest.json").write_text(json.dumps(manifest))
    refused(capsys, "check", out, thresholds, "5 rows, the manifest's study has 8 runs")


@pytest.mark.parametrize("copy_record", [False, True], ids=["complete set", "record copied"])
def test_an_old_table_under_an_interrupted_rewrites_manifest_is_refused(
    reference: tuple[Path, Any],
    tmp_path: Path,
    thresholds: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    copy_record: bool,
) -> None:
    out = tmp_path / "rewrite"
    shutil.copytree(reference[0], out)
    old = json.loads((out / "manifest.json").read_text())
    original = ResultStore.write_run
    calls = {"n": 0}

    def interrupt(self: ResultStore, *args: Any) -> None:
        if calls["n"] == 2:
            raise KeyboardInterrupt
        calls["n"] += 1
        original(self, *args)

    monkeypatch.setattr(ResultStore, "write_run", interrupt)
    with pytest.raises(StudyInterruptedError):
        run(out, text(T=0.4))  # the old T = 0.5 table stays, the manifest says T = 0.4
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["simulation"]["T"] == 0.4
    manifest["complete"] = True  # by hand
    if copy_record:
        manifest["metrics_table"] = old["metrics_table"]
    (out / "manifest.json").write_text(json.dumps(manifest))
    words = "holds other runs than the manifest" if copy_record else "records no 'metrics_table'"
    for command in COMMANDS:
        refused(capsys, command, out, thresholds, words)


def test_a_folder_of_an_older_version_is_refused(
    reference: tuple[Path, Any], tmp_path: Path, thresholds: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "older"
    shutil.copytree(reference[0], out)
    manifest = json.loads((out / "manifest.json").read_text())
    del manifest["metrics_table"]
    (out / "manifest.json").write_text(json.dumps(manifest))
    for command in COMMANDS:
        refused(capsys, command, out, thresholds, "older afsmc-study")


def _limit_refused(capsys: pytest.CaptureFixture[str], argv: list[str], *words: str) -> None:
    capsys.readouterr()
    start = time.perf_counter()
    assert main(argv) == 2
    assert time.perf_counter() - start < 5.0
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    for word in words:
        assert word in lines[0], lines[0]


def test_a_30_mb_description_is_refused_at_once(
    reference: tuple[Path, Any], tmp_path: Path, thresholds: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "huge"
    shutil.copytree(reference[0], out)
    file = out / "manifest.json"
    manifest = json.loads(file.read_text())
    manifest["description"] = "x" * 30_000_000
    file.write_text(json.dumps(manifest))
    size = file.stat().st_size
    for command in COMMANDS:
        _limit_refused(
            capsys,
            arguments(command, out, thresholds),
            str(file),
            f"{size:,} bytes",
            f"at most {MAX_MANIFEST_BYTES:,}",
        )
    # within the file's limit, the description is held to a config's
    manifest["description"] = "x" * 20_000
    file.write_text(json.dumps(manifest))
    _limit_refused(
        capsys, ["report", str(out)], str(file), "description is 20,000 characters", "10,000"
    )


def test_config_copy_and_time_series_beyond_their_limits_are_refused(
    reference: tuple[Path, Any], tmp_path: Path, thresholds: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "large"
    shutil.copytree(reference[0], out)
    config = out / "config.toml"
    os.truncate(config, 2_000_000)
    _limit_refused(capsys, ["report", str(out)], str(config), "2,000,000 bytes", "1,000,000")
    run_id = reference[1].table["run_id"].iloc[0]
    info = member(out, run_id)  # a member claiming a size beyond the limit: refused unread
    limit = info.file_size - 1
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(reading_module, "MAX_TIMESERIES_BYTES", limit)
        words = f"{pack_of(out, run_id)}: member {run_id}.parquet is {info.file_size:,} bytes"
        with pytest.raises(FolderLimitError, match=f"{words}, expected at most {limit:,}"):
            load_timeseries(out, run_id)
