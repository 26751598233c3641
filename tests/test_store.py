"""study.store.folder: a results folder whose numbers match what it says made them (issue 10)."""

from __future__ import annotations

import contextlib
import importlib
import json
import math
import shutil
import subprocess
import sys
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from parquet_damage import flip_value_byte
from store_layout import (
    chunk_runs,
    edit_record,
    member,
    pack_of,
    record_of,
    rewrite_member,
    rows_chunks,
)

import study.store.folder as store_module
from afsmc import registry
from afsmc.adaptive import AdaptiveFuzzySlidingMode, make_afsmc
from afsmc_study.main import main
from study.config.study_config import parse_config
from study.errors import StudyInterruptedError, UsageError
from study.run.runner import run_study
from study.store import fingerprint
from study.store.folder import NONDETERMINISTIC_COLUMNS, ResultStore, StudyMismatchError
from study.store.lock import FolderInUseError, FolderLock
from study.store.reading import (
    IncompleteFolderError,
    load_results,
    load_timeseries,
    require_complete,
)


def text(
    controllers: tuple[str, ...] = ("afsmc", "fsmc"), T: float = 0.5, name: str = "store"
) -> str:
    blocks = "".join(f'[[controllers]]\nname = "{c}"\n' for c in controllers)
    return (
        f'[study]\nname = "{name}"\nseed = 5\n{blocks}'
        f"[simulation]\nT = {T}\nTs = 0.001\n"
        '[axes]\ndisturbance = [{ label = "none" }, '
        '{ label = "hum", kind = "noise", amplitude = 0.05, cutoff = 10.0 }]\n'
        "mass = { m1 = [1.0, 2.0] }\n[output]\nstore_every = 5\n"
    )


def run(out: Path, source: str | None = None, **options: Any) -> Any:
    config = parse_config(source or text(), file="store.toml")
    return run_study(config, out, jobs=1, progress=False, note=lambda line: None, **options)


def same_table(a: pd.DataFrame, b: pd.DataFrame) -> None:
    drop = list(NONDETERMINISTIC_COLUMNS)
    pd.testing.assert_frame_equal(a.drop(columns=drop), b.drop(columns=drop))


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any]:
    """The study stored in chunks of 3 runs (3, 3, 2), so damage can hit one chunk of several.

    The timed flush is switched off: with kernels still to compile (a cold numba cache, as when
    this file runs first after a source change), the first result came more than
    ``FLUSH_SECONDS`` after the store opened and made a chunk of its own (four chunks).
    """
    out = tmp_path_factory.mktemp("reference") / "out"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(store_module, "FLUSH_RUNS", 3)
        patch.setattr(store_module, "FLUSH_SECONDS", math.inf)
        return out, run(out)


def test_damaged_files_are_recomputed_exactly(reference: tuple[Path, Any], tmp_path: Path) -> None:
    ref_out, ref = reference
    out = tmp_path / "damaged"
    shutil.copytree(ref_out, out)
    first, second, _ = rows_chunks(out)
    flipped = chunk_runs(first)  # a corrupt chunk: only its runs are recomputed
    assert len(flipped) == 3
    flip_value_byte(first, "rms_tail_q1")
    # the flip reached a stored value: unchecked, the reader returns another number
    unchecked = pq.read_table(first, columns=["rms_tail_q1"]).column(0).to_pylist()
    assert unchecked != list(ref.table.set_index("run_id").loc[flipped, "rms_tail_q1"])
    deleted, truncated = chunk_runs(second)[:2]
    rewrite_member(out, deleted, None)
    data = (out / "timeseries" / second.name.replace(".parquet", ".zip")).read_bytes()
    info = member(out, truncated)
    rewrite_member(out, truncated, data[info.header_offset + 30 :][: info.file_size // 2])
    notes: list[str] = []
    config = parse_config(text(), file="store.toml")
    again = run_study(config, out, jobs=1, progress=False, note=notes.append)
    ids = list(ref.table["run_id"])
    assert (again.n_computed, again.n_skipped) == (5, len(ids) - 5)
    assert sorted(again.recomputed.items()) == [
        ("corrupt or unreadable file", 3),
        ("corrupt time series", 1),
        ("missing time series", 1),
    ]
    assert len(notes) == 3, notes
    for name, words in (
        (first.name, "CRC"),
        (f"no member {deleted}.parquet", "recomputed"),
        (f"member {truncated}.parquet", "checksum mismatch"),
    ):
        assert sum(name in line and words in line for line in notes) == 1, notes
    same_table(again.table, ref.table)
    for run_id in ids:
        pd.testing.assert_frame_equal(
            load_timeseries(out, run_id), load_timeseries(ref_out, run_id)
        )
    assert json.loads((out / "manifest.json").read_text())["complete"] is True
    assert not first.exists()  # garbage: no live record left in it


def test_a_later_record_supersedes_and_no_dead_chunk_is_left(
    reference: tuple[Path, Any], tmp_path: Path
) -> None:
    ref_out, ref = reference
    out = tmp_path / "superseded"
    shutil.copytree(ref_out, out)
    ids = list(ref.table["run_id"])
    first, second, third = rows_chunks(out)
    target = chunk_runs(second)[1]
    edit_record(out, target, lambda row: {**row, "rms_tail_q1": 1e-9})  # edited by hand
    notes: list[str] = []
    again = run_study(
        parse_config(text(), file="store.toml"), out, jobs=1, progress=False, note=notes.append
    )
    assert (again.n_computed, again.n_skipped) == (1, len(ids) - 1)
    assert again.recomputed == {"corrupt or unreadable file": 1}
    assert f"{second} (run {target}): row differs from the SHA-256" in notes[0], notes
    fourth = rows_chunks(out)[-1]
    assert record_of(out, target) == (fourth, 0)  # recomputed into a later chunk
    assert target in chunk_runs(second)  # its superseded record is kept (2 live of 3)
    same_table(again.table, ref.table)
    # the later record wins: the earlier one, damaged further, is not even checked
    table = pq.read_table(second)
    rows = table.to_pylist()
    rows[chunk_runs(second).index(target)]["rms_tail_q1"] = 2e-9
    pq.write_table(
        pa.Table.from_pylist(rows, schema=table.schema), second, write_page_checksum=True
    )
    reused = run(out)
    assert (reused.n_computed, reused.recomputed) == (0, {})
    # the other runs of chunk 2 recomputed (a stale fingerprint, by hand): chunk 2 is all dead
    for run_id in chunk_runs(second):
        if run_id != target:
            edit_record(out, run_id, lambda row: {**row, "_afsmc_fingerprint": "0" * 64})
    redone = run(out)
    assert redone.n_computed == 2
    assert not second.exists()
    assert first.exists()
    assert third.exists()
    for chunk in rows_chunks(out):
        assert (out / "timeseries" / chunk.name.replace(".parquet", ".zip")).exists()
    assert len(list((out / "timeseries").glob("part-*.zip"))) == len(rows_chunks(out))
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["layout"] == {"version": 2, "chunks": len(rows_chunks(out))}
    same_table(redone.table, ref.table)


def test_mostly_dead_chunks_are_compacted(reference: tuple[Path, Any], tmp_path: Path) -> None:
    ref_out, ref = reference
    out = tmp_path / "compacted"
    shutil.copytree(ref_out, out)
    first = rows_chunks(out)[0]
    keep, *stale = chunk_runs(first)
    for run_id in stale:  # 2 of 3 recomputed: more superseded records than live ones
        edit_record(out, run_id, lambda row: {**row, "_afsmc_fingerprint": "0" * 64})
    again = run(out)
    assert again.n_computed == 2
    assert not first.exists()
    chunk, position = record_of(out, keep)
    assert chunk_runs(chunk) == [keep]  # its live record, rewritten alone
    assert position == 0
    same_table(again.table, ref.table)
    pd.testing.assert_frame_equal(load_timeseries(out, keep), load_timeseries(ref_out, keep))
    reused = run(out)
    assert (reused.n_computed, reused.n_skipped) == (0, len(ref.table))


def test_files_of_the_one_file_per_run_layout_are_not_reused_and_removed(
    reference: tuple[Path, Any], tmp_path: Path
) -> None:
    ref_out, ref = reference
    out = tmp_path / "older"
    shutil.copytree(ref_out, out)
    for chunk in rows_chunks(out):
        chunk.unlink()
    for pack in (out / "timeseries").glob("part-*.zip"):
        pack.unlink()
    ids = list(ref.table["run_id"])
    for run_id in ids:  # a folder of the last release: one file per run and per series
        (out / "runs" / f"{run_id}.parquet").write_bytes(b"PAR1 an old run file")
        (out / "timeseries" / f"{run_id}.parquet").write_bytes(b"PAR1 an old series")
    notes: list[str] = []
    again = run_study(
        parse_config(text(), file="store.toml"), out, jobs=1, progress=False, note=notes.append
    )
    assert again.n_computed == len(ids)
    assert len(notes) == 1, notes
    assert "16 files of the one-file-per-run layout" in notes[0], notes
    assert not [p for p in out.rglob("*.parquet") if p.stem in ids]  # removed when complete
    same_table(again.table, ref.table)


def test_runs_carry_their_fingerprint(reference: tuple[Path, Any]) -> None:
    out, ref = reference
    first = ref.table.iloc[0]
    records = pd.concat([pq.read_table(f).to_pandas() for f in rows_chunks(out)])
    records = records.set_index("_afsmc_run_id")
    catalogues = [json.loads(pq.read_schema(f).metadata[b"afsmc.parts"]) for f in rows_chunks(out)]
    catalogue = {key: value for c in catalogues for key, value in c.items()}
    assert len(catalogue) == 2  # the parts, stored once per controller, not per run
    assert all(len(c) <= 2 for c in catalogues)

    def parts_of(run_id: str) -> dict[str, Any]:
        return {**catalogue[records.loc[run_id, "_afsmc_parts"]], "spec": run_id}

    parts = parts_of(first["run_id"])
    assert records.loc[first["run_id"], "_afsmc_fingerprint"] == fingerprint.fingerprint(parts)
    assert set(parts["packages"]) == {"numpy", "scipy", "numba", "control"}
    fsmc = ref.table[ref.table["controller"] == "fsmc"].iloc[0]["run_id"]
    fsmc_parts = parts_of(fsmc)
    assert "baselines.fuzzy_smc" in fsmc_parts["code"]
    assert "baselines.fuzzy_smc" not in parts["code"]  # afsmc runs do not depend on it
    for module in ("afsmc.adaptive", "afsmc.plant", "study.sim.simulator", "study.sim.metrics"):
        assert module in parts["code"]
    summary = json.loads((out / "manifest.json").read_text())["fingerprints"]
    assert set(summary["controllers"]) == {"afsmc", "fsmc"}
    for run_id in ref.table["run_id"]:  # each series is the worker's Parquet file, its SHA kept
        with zipfile.ZipFile(pack_of(out, run_id)) as pack:
            data = pack.read(f"{run_id}.parquet")
        assert (
            __import__("hashlib").sha256(data).hexdigest()
            == (records.loc[run_id, "_afsmc_timeseries_sha256"])
        )
        assert member(out, run_id).compress_type == zipfile.ZIP_STORED


PLUGIN = '''
from afsmc.adaptive import AdaptiveFuzzySlidingMode, make_afsmc


class PluginController(AdaptiveFuzzySlidingMode):
    """A plugin: the AFSMC under another class, in a module of its own."""


def make(**overrides):
    controller = make_afsmc(**overrides)
    controller.__class__ = PluginController
    return controller
'''


@pytest.mark.usefixtures("fresh_source_hashes")
def test_changed_controller_source_recomputes_only_its_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, request: pytest.FixtureRequest
) -> None:
    module_file = tmp_path / "plugin_ctl.py"
    module_file.write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    plugin = importlib.import_module("plugin_ctl")
    registry.register_controller("plugin", plugin.make)
    request.addfinalizer(lambda: registry.unregister_controller("plugin"))
    monkeypatch.delitem(sys.modules, "plugin_ctl")
    source = text(("afsmc", "plugin"))
    first = run(tmp_path / "out", source)
    assert first.n_computed == 8
    module_file.write_text(PLUGIN + "\nGAIN = 2.0  # an edit of the plugin's source\n")
    fingerprint._source_sha256.cache_clear()  # as in a new process
    again = run(tmp_path / "out", source)
    assert (again.n_computed, again.n_skipped) == (4, 4)
    assert again.recomputed == {"code of plugin changed (plugin_ctl)": 4}
    same_table(again.table, first.table)  # the edit changed no number


FAULT = {"on": True}


class _Raising(AdaptiveFuzzySlidingMode):
    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        if FAULT["on"]:
            raise MemoryError("transient")
        return super().initial_state(x0)


def test_rows_that_raised_are_retried(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, request: pytest.FixtureRequest
) -> None:
    def flaky(**overrides: Any) -> AdaptiveFuzzySlidingMode:
        controller = make_afsmc(**overrides)
        controller.__class__ = _Raising
        return controller

    registry.register_controller("flaky", flaky)
    request.addfinalizer(lambda: registry.unregister_controller("flaky"))
    source = text(("afsmc", "flaky"))
    first = run(tmp_path / "out", source)
    assert first.n_errors == 4
    monkeypatch.setitem(FAULT, "on", False)  # the fault went away; the code is the same
    again = run(tmp_path / "out", source)
    assert again.n_errors == 0
    assert (again.n_computed, again.n_skipped) == (4, 4)
    assert again.recomputed == {"raised last time (retried)": 4}


def test_interrupted_rerun_of_a_changed_config_is_refused(
    reference: tuple[Path, Any],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "changed"
    shutil.copytree(reference[0], out)
    require_complete(out)
    original = ResultStore.write_run
    calls = {"n": 0}

    def interrupt_after_two(self: ResultStore, *args: Any) -> None:
        if calls["n"] == 2:
            raise KeyboardInterrupt
        calls["n"] += 1
        original(self, *args)

    monkeypatch.setattr(ResultStore, "write_run", interrupt_after_two)
    changed = text(T=0.4)
    with pytest.raises(StudyInterruptedError, match="interrupted after 2 of 8 runs"):
        run(out, changed)
    with pytest.raises(IncompleteFolderError, match="incomplete results of study 'store'"):
        require_complete(out)
    assert main(["check", str(out)]) == 2
    assert main(["report", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("incomplete results of study 'store'") == 2
    monkeypatch.setattr(ResultStore, "write_run", original)
    finished = run(out, changed)
    assert (finished.n_computed, finished.n_skipped) == (6, 2)
    assert require_complete(out)["config_text"] == changed
    assert (out / "config.toml").read_text() == changed


@contextlib.contextmanager
def held_by_another_process(folder: Path) -> Iterator[int]:
    """The lock of ``folder`` held by a child process for the block; yields its pid."""
    code = (
        "import sys, time; from pathlib import Path; from study.store.lock import FolderLock; "
        "FolderLock(Path(sys.argv[1])); print('locked', flush=True); time.sleep(120)"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code, str(folder)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "locked"
        yield child.pid
    finally:
        child.kill()
        child.wait()
        if child.stdout is not None:
            child.stdout.close()


def test_a_lock_is_reentrant_within_a_process_and_exclusive_across(tmp_path: Path) -> None:
    folder = tmp_path / "folder"
    folder.mkdir()
    outer, inner = FolderLock(folder), FolderLock(folder)  # one process: one flock, counted
    inner.release()
    code = (
        "import sys; from pathlib import Path; from study.store.lock import FolderLock; "
        "FolderLock(Path(sys.argv[1]))"
    )
    refused = subprocess.run(
        [sys.executable, "-c", code, str(folder)], capture_output=True, text=True
    )
    assert "FolderInUseError" in refused.stderr  # still held by the outer holder
    outer.release()
    taken = subprocess.run(
        [sys.executable, "-c", code, str(folder)], capture_output=True, text=True
    )
    assert taken.returncode == 0, taken.stderr


def test_one_writer_and_live_temporaries_kept(reference: tuple[Path, Any], tmp_path: Path) -> None:
    out = tmp_path / "locked"
    shutil.copytree(reference[0], out)
    live = out / "runs" / f".x.parquet.{__import__('os').getpid()}.tmp"
    dead = out / "runs" / ".y.parquet.999999999.tmp"
    live.write_text("being written")
    dead.write_text("left by a dead writer")
    with held_by_another_process(out) as pid:
        with pytest.raises(FolderInUseError, match=rf"another afsmc-study run \(pid {pid}\)"):
            run(out)
        assert live.exists()  # the other writer's files are untouched
        assert dead.exists()
    live.unlink()
    run(out)
    assert not dead.exists()  # a dead writer's temporary file is cleaned up under the lock


def test_another_study_is_refused_or_moved_aside(
    reference: tuple[Path, Any], tmp_path: Path
) -> None:
    out = tmp_path / "used"
    shutil.copytree(reference[0], out)
    other = text(name="other")
    with pytest.raises(StudyMismatchError, match="holds study 'store', not 'other'"):
        run(out, other)
    assert require_complete(out)["study"] == "store"  # nothing was touched
    moved = run(out, other, replace=True)
    assert moved.moved_aside is not None
    assert moved.moved_aside.name.startswith("used.old-")
    assert require_complete(moved.moved_aside)["study"] == "store"
    same_table(load_results(moved.moved_aside)[0], reference[1].table)
    assert require_complete(out)["study"] == "other"
    assert moved.n_computed == moved.n_runs  # nothing of the old study was reused


def test_a_manifest_that_is_not_an_object_is_refused(tmp_path: Path) -> None:
    (tmp_path / "manifest.json").write_text("[1, 2]\n")
    with pytest.raises(StudyMismatchError, match=r"manifest\.json: a JSON list, not an object"):
        run(tmp_path)
    assert (tmp_path / "manifest.json").read_text() == "[1, 2]\n"  # nothing was touched


@pytest.mark.parametrize("damage", ["timeseries-is-a-file", "run-is-a-folder"])
def test_a_damaged_layout_is_refused_by_name(
    reference: tuple[Path, Any], tmp_path: Path, damage: str
) -> None:
    out = tmp_path / "damaged"
    shutil.copytree(reference[0], out)
    if damage == "timeseries-is-a-file":
        shutil.rmtree(out / "timeseries")
        (out / "timeseries").write_text("x\n")
        named, words = out / "timeseries", "is a file"
    else:
        named = rows_chunks(out)[0]
        named.unlink()
        named.mkdir()
        words = "is a folder, expected a rows chunk file"
    with pytest.raises(UsageError, match=f"{named}: {words}.*the results folder is damaged"):
        run(out)
    config = out.parent / "store.toml"
    config.write_text(text())
    assert main(["run", str(config), "--out", str(out), "--no-report", "--no-progress"]) == 2


def test_require_complete_messages(tmp_path: Path) -> None:
    with pytest.raises(IncompleteFolderError, match=r"no manifest\.json, expected a finished"):
        require_complete(tmp_path)
    (tmp_path / "manifest.json").write_text("{not json")
    with pytest.raises(IncompleteFolderError, match="unreadable"):
        require_complete(tmp_path)


def test_a_damaged_series_is_a_clear_error_for_readers(
    reference: tuple[Path, Any], tmp_path: Path
) -> None:
    out = tmp_path / "damaged"
    shutil.copytree(reference[0], out)
    run_id = reference[1].table["run_id"].iloc[0]
    pack, info = pack_of(out, run_id), member(out, run_id)
    data = bytearray(pack.read_bytes())
    data[info.header_offset + 30 + len(info.filename) + info.file_size // 2] ^= 0x10
    pack.write_bytes(bytes(data))  # in place: the index still locates the member
    with pytest.raises(IncompleteFolderError, match=r"damaged .*rerun the study command"):
        load_timeseries(out, run_id)
    other = reference[1].table["run_id"].iloc[1]  # the other members read as before
    pd.testing.assert_frame_equal(load_timeseries(out, other), load_timeseries(reference[0], other))


def test_a_second_run_is_refused_before_its_config_is_read(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "busy"
    out.mkdir()
    bad = tmp_path / "bad.toml"
    bad.write_text("[study]\nname = 3\n", encoding="utf-8")  # invalid: read only if not refused
    with held_by_another_process(out) as pid:
        assert main(["run", str(bad), "--out", str(out), "--no-report"]) == 2
        assert f"another afsmc-study run (pid {pid})" in capsys.readouterr().err
        assert main(["tune", "tune-smoke", "--out", str(out), "--no-progress"]) == 2
        assert f"another afsmc-study run (pid {pid})" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == [".lock"]  # nothing written by either


def test_a_refused_config_leaves_no_new_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[study]\nname = 3\n", encoding="utf-8")
    out = tmp_path / "new" / "folder"
    assert main(["run", str(bad), "--out", str(out), "--no-report"]) == 2
    assert "bad.toml" in capsys.readouterr().err
    assert not out.exists()
    file = tmp_path / "a-file"
    file.write_text("x", encoding="utf-8")
    assert main(["run", "smoke", "--out", str(file), "--no-report"]) == 2
    assert "is a file, expected a results folder" in capsys.readouterr().err


def test_a_full_disk_is_named_with_its_file_and_the_study_resumes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import errno

    import study.store.folder as store_module

    config = tmp_path / "tiny.toml"
    config.write_text(
        '[study]\nname = "tiny"\n[[controllers]]\nname = "lqr"\n[[controllers]]\nname = "smc"\n'
        "[simulation]\nT = 0.5\n[axes]\ninitial_angles = [[0.1, 0.1], [0.2, 0.2]]\n",
        encoding="utf-8",
    )
    out = tmp_path / "out"
    real = store_module.write_bytes_atomic
    calls = {"n": 0}

    def full_after_two(path: Path, data: bytes) -> None:
        calls["n"] += 1
        if calls["n"] > 2:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        real(path, data)

    monkeypatch.setattr(store_module, "write_bytes_atomic", full_after_two)
    args = ["run", str(config), "--out", str(out), "--no-report", "--no-progress", "--jobs", "1"]
    code = main(args)
    err = capsys.readouterr().err
    assert code == 1
    assert "no space left on device (errno 28)" in err
    assert str(out) in err  # the file it could not write is named
    assert "internal error" not in err
    assert len(err.strip().splitlines()) == 1
    monkeypatch.setattr(store_module, "write_bytes_atomic", real)
    assert main(args) == 0
    assert "4 runs" in capsys.readouterr().out


def _forge(out: Path, source: str, target: str) -> None:
    """Write run ``source``'s row into ``target``'s record, ``target``'s record columns kept."""
    file, position = record_of(out, source)
    row = pq.read_table(file).to_pylist()[position]
    own = ("_afsmc_",)
    edit_record(out, target, lambda old: {k: old[k] if k.startswith(own) else row[k] for k in old})


FORGERIES = {
    # another run's row under this run's record
    "another row": lambda out, source, target: _forge(out, source, target),
    # the same, its run_id column edited to this run's too
    "another row, run id edited": lambda out, source, target: (
        _forge(out, source, target),
        edit_record(out, target, lambda row: {**row, "run_id": target}),
    ),
    # this run's row, a metric edited by hand (identity and record intact)
    "a value edited": lambda out, source, target: edit_record(
        out, target, lambda row: {**row, "rms_tail_q1": 1e-9}
    ),
}


@pytest.mark.parametrize("forgery", list(FORGERIES))
def test_a_forged_record_is_recomputed_not_reused(
    reference: tuple[Path, Any], tmp_path: Path, forgery: str
) -> None:
    ref_out, ref = reference
    out = tmp_path / "forged"
    shutil.copytree(ref_out, out)
    ids = list(ref.table["run_id"])
    source, target = ids[0], ids[3]  # another scenario of the same controller
    FORGERIES[forgery](out, source, target)
    notes: list[str] = []
    config = parse_config(text(), file="store.toml")
    again = run_study(config, out, jobs=1, progress=False, note=notes.append)
    assert (again.n_computed, again.n_skipped) == (1, len(ids) - 1)
    assert sum(target in line and "recomputed" in line for line in notes) == 1, notes
    if forgery == "another row":
        assert again.recomputed == {"foreign file": 1}
        assert f"column 'run_id' is '{source}', expected '{target}'" in notes[0], notes
    same_table(again.table, ref.table)
