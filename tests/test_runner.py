"""study.run.runner, study.store.folder: same table whatever the jobs, failures recorded, resume."""

from __future__ import annotations

import io
import json
import os
import re
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from store_layout import chunk_runs, pack_of, rows_chunks, stored_runs

from afsmc import registry
from afsmc.adaptive import AdaptiveFuzzySlidingMode, make_afsmc
from afsmc.registry import available_controllers, make_controller
from afsmc_study.main import main
from study.config.study_config import parse_config
from study.design.scenarios import SCENARIO_COLUMNS, expand_runs
from study.run import execution
from study.run.runner import EXCEPTION_CAUSE, execute_run, run_study
from study.sim.metrics import METRIC_COLUMNS
from study.sim.simulator import simulate
from study.store.folder import NONDETERMINISTIC_COLUMNS
from study.store.reading import load_results, load_timeseries


def pendulum_controllers() -> list[str]:
    """Every registered controller that serves the pendulum (the study's default plant)."""
    return [
        name
        for name in available_controllers()
        if make_controller(name).plant_family in (None, "pendulum")
    ]


def tiny_text(controllers: list[str] | None = None, T: float = 1.0, angles: str = "") -> str:
    """A small study: every controller serving the pendulum (or the given names), four
    scenarios."""
    names = controllers if controllers is not None else pendulum_controllers()
    blocks = "".join(f'[[controllers]]\nname = "{name}"\n' for name in names)
    return (
        f'[study]\nname = "tiny"\nseed = 3\n{blocks}'
        '[[controllers]]\nlabel = "afsmc-noadapt"\nname = "afsmc"\n'
        "params = { adaptation_scale = 0 }\n"
        f"[simulation]\nT = {T}\nTs = 0.001\n"
        '[axes]\ndisturbance = [{ label = "none" }, '
        '{ label = "hum", kind = "noise", amplitude = 0.05, cutoff = 10.0 }]\n'
        "mass = { m1 = [1.0, 2.0] }\n"
        f"initial_angles = {angles or '[[0.2, 0.2]]'}\n"
        "[output]\nstore_every = 5\n"
    )


def deterministic(table: pd.DataFrame) -> pd.DataFrame:
    return table.drop(columns=list(NONDETERMINISTIC_COLUMNS))


def test_execute_run_row_and_decimated_series() -> None:
    specs = expand_runs(parse_config(tiny_text(["afsmc"]), file="tiny.toml"))
    nominal, other = specs[0], specs[1]
    row, series = execute_run(nominal)
    assert list(row) == list(METRIC_COLUMNS)
    assert row["success"] is True
    assert series is not None
    assert len(series) == 1001  # every sample for the nominal run
    row, series = execute_run(other)
    assert series is not None
    assert len(series) == 201
    assert series["time"].iloc[-1] == pytest.approx(1.0)
    assert series["q1"].dtype == np.float32
    assert series["time"].dtype == np.float64


def test_stored_series_are_the_decimated_samples_of_the_run() -> None:
    # the worker decimates the arrays and encodes the file; what reads back must be every
    # store_every-th sample of the full run (and its last one), float32 but time
    specs = expand_runs(
        parse_config(tiny_text(["afsmc"], angles="[[0.2, 0.2], [0.6, -0.6]]"), file="tiny.toml")
    )
    for spec in specs:
        _, encoded = execution.execute_stored(spec)
        assert encoded is not None
        stored = pq.read_table(io.BytesIO(encoded.data)).to_pandas()
        controller = execution.build_controller(spec.controller.name, spec.controller.params)
        full = simulate(
            controller,
            spec.plant(),
            spec.x0(),
            settings=spec.settings(),
            disturbance=spec.disturbance(),
            reference=spec.reference,
        ).to_pandas()
        rows = list(range(0, len(full), spec.store_every))
        rows += [len(full) - 1] if rows[-1] != len(full) - 1 else []
        expected = full.iloc[rows].reset_index(drop=True)
        expected = expected.astype({c: np.float32 for c in expected.columns if c != "time"})
        pd.testing.assert_frame_equal(stored, expected, check_exact=True)
        frame = execute_run(spec)[1]
        assert frame is not None
        pd.testing.assert_frame_equal(frame, expected, check_exact=True)


def test_a_reused_controller_gives_the_numbers_of_a_fresh_one() -> None:
    # a study builds each controller once per process and reuses it for every run: the
    # state a run leaves in the controller must not reach the next run
    specs = expand_runs(parse_config(tiny_text(T=0.5), file="tiny.toml"))
    by_label: dict[str, list[Any]] = {}
    for spec in specs:
        by_label.setdefault(spec.controller.label, []).append(spec)
    execution.clear_controllers()
    reused = {label: [execute_run(s)[0] for s in runs] for label, runs in by_label.items()}
    for label, runs in by_label.items():
        for spec, row in zip(runs, reused[label], strict=True):
            execution.clear_controllers()
            fresh, _ = execute_run(spec)
            for key in METRIC_COLUMNS:
                if key != "wall_time":  # NaN is NaN: a failed run's metrics
                    both_nan = pd.isna(fresh[key]) and pd.isna(row[key])
                    assert fresh[key] == row[key] or both_nan, (label, key)
    execution.clear_controllers()


@pytest.fixture(scope="module")
def serial(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any]:
    out = tmp_path_factory.mktemp("serial")
    config = parse_config(tiny_text(), file="tiny.toml")
    return out, run_study(config, out, jobs=1, progress=False)


def test_results_folder(serial: tuple[Path, Any]) -> None:
    out, summary = serial
    table, manifest = load_results(out)
    n = len(pendulum_controllers()) + 1
    assert summary.n_runs == summary.n_computed == len(table) == 4 * n
    assert list(table.columns) == [*SCENARIO_COLUMNS, "param_adaptation_scale", *METRIC_COLUMNS]
    assert list(table["index"]) == list(range(len(table)))
    assert sorted(p.name for p in out.iterdir()) == [
        ".lock",
        "config.toml",
        "manifest.json",
        "metrics.parquet",
        "runs",
        "timeseries",
    ]
    assert manifest["complete"] is True
    assert set(manifest["fingerprints"]["controllers"]) == set(table["controller"])
    records = sorted(r for chunk in rows_chunks(out) for r in chunk_runs(chunk))
    assert records == sorted(table["run_id"])  # every run stored once, in a few chunks
    assert len(rows_chunks(out)) == manifest["layout"]["chunks"] < len(table)
    assert manifest["n_runs"] == len(table)
    assert manifest["n_failed"] == int((~table["success"]).sum())
    assert len(manifest["config_sha256"]) == 64
    assert manifest["config_text"].startswith("[study]")
    assert {"numpy", "scipy", "numba", "control", "pandas", "pyarrow", "matplotlib"} <= set(
        manifest["packages"]
    )
    assert manifest["code_version"].startswith(("git ", "0."))  # a commit or a built version
    assert manifest["seeds"]["study"] == 3
    series = load_timeseries(out, table["run_id"].iloc[0])
    assert {"time", "q1", "q2", "u1", "u2", "s1", "theta_drift"} <= set(series.columns)
    with zipfile.ZipFile(pack_of(out, table["run_id"].iloc[0])) as pack:
        data = pack.read(f"{table['run_id'].iloc[0]}.parquet")  # the worker's Parquet file
    stored = pq.read_schema(pa.BufferReader(data)).metadata
    decimation = json.loads(stored[b"afsmc.decimation"])  # a reader knows what it has
    every = decimation["store_every"]  # the nominal runs keep every sample, the others every 5th
    assert every in (1, 5)
    assert len(series) == len(range(0, 1001, every)) + (1000 % every != 0)  # and the last one
    assert decimation["sample_period_s"] == manifest["simulation"]["Ts"]
    assert decimation["stored_period_s"] == pytest.approx(every * manifest["simulation"]["Ts"])
    with pytest.raises(FileNotFoundError):
        load_timeseries(out, "0000000000000000")


def test_same_table_with_two_jobs(serial: tuple[Path, Any], tmp_path: Path) -> None:
    out, summary = serial
    config = parse_config(tiny_text(), file="tiny.toml")
    parallel = run_study(config, tmp_path, jobs=2, progress=False)
    pd.testing.assert_frame_equal(deterministic(parallel.table), deterministic(summary.table))
    pd.testing.assert_frame_equal(load_results(tmp_path)[0], parallel.table)
    for run_id in summary.table["run_id"]:
        pd.testing.assert_frame_equal(
            load_timeseries(tmp_path, run_id), load_timeseries(out, run_id)
        )


def test_rerun_skips_stored_runs(serial: tuple[Path, Any]) -> None:
    out, summary = serial
    config = parse_config(tiny_text(), file="tiny.toml")
    again = run_study(config, out, jobs=1, progress=False)
    assert (again.n_computed, again.n_skipped) == (0, summary.n_runs)
    pd.testing.assert_frame_equal(again.table, summary.table)


class _Raising(AdaptiveFuzzySlidingMode):
    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        if x0[0] > 0.25:
            raise RuntimeError(f"boom at q1(0) = {x0[0]}")
        return super().initial_state(x0)


def _make_raising(**overrides: Any) -> AdaptiveFuzzySlidingMode:
    controller = make_afsmc(**overrides)
    controller.__class__ = _Raising
    return controller


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_run_that_raises_is_a_failed_row(
    request: pytest.FixtureRequest, tmp_path: Path, jobs: int
) -> None:
    registry.register_controller("raising", _make_raising)
    request.addfinalizer(lambda: registry.unregister_controller("raising"))
    text = tiny_text(["raising"], angles="[[0.2, 0.2], [0.3, 0.1]]")
    summary = run_study(
        parse_config(text, file="raising.toml"), tmp_path, jobs=jobs, progress=False
    )
    table = summary.table
    raised = table[(table["controller"] == "raising") & (table["q1_0"] == 0.3)]
    assert len(raised) == 4
    assert summary.n_errors == 4
    assert set(raised["cause"]) == {EXCEPTION_CAUSE}
    assert not raised["success"].any()
    assert raised["message"].str.contains("RuntimeError: boom at q1").all()
    assert raised["iae"].isna().all()
    assert table.drop(raised.index)["success"].all()  # the rest went on
    names = set()
    for pack in (tmp_path / "timeseries").glob("part-*.zip"):
        with zipfile.ZipFile(pack) as archive:
            names |= set(archive.namelist())
    assert f"{raised['run_id'].iloc[0]}.parquet" not in names
    assert len(names) == len(table) - len(raised)


def _stored(out: Path) -> dict[str, tuple[str, int, int]]:
    """Run id → (its chunk, the chunk's inode and mtime)."""
    stored = {}
    for chunk in rows_chunks(out):
        info = chunk.stat()
        for run_id in chunk_runs(chunk):
            stored[run_id] = (chunk.name, info.st_ino, info.st_mtime_ns)
    return stored


_SMALL_CHUNKS = (
    "import sys; import study.store.folder as f; f.FLUSH_RUNS = 4; "
    "from afsmc_study.main import console; sys.argv[0] = 'afsmc-study'; console()"
)


@pytest.mark.slow
def test_resume_after_sigkill(tmp_path: Path) -> None:
    angles = "{ q1 = [0.0, 0.1, 0.2, 0.3], q2 = [0.2, -0.2, 0.0] }"
    config_file = tmp_path / "resume.toml"
    config_file.write_text(tiny_text(["afsmc"], T=2.0, angles=angles))
    out = tmp_path / "killed"
    command = [
        sys.executable,
        "-c",
        _SMALL_CHUNKS,  # chunks of 4 runs: several stored before the kill
        "run",
        str(config_file),
        "--out",
        str(out),
        "--jobs",
        "1",
        "--no-report",
        "--no-progress",
    ]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if stored_runs(out) >= 8:
            break
        time.sleep(0.005)
    os.kill(process.pid, signal.SIGKILL)
    process.communicate()
    assert process.returncode == -signal.SIGKILL
    before = _stored(out)
    total = 2 * 2 * 2 * 12  # controllers × disturbances × masses × angles
    assert 8 <= len(before) < total, "the study was not interrupted mid-way"

    rerun = subprocess.run(command, capture_output=True, text=True, timeout=300, check=True)
    summary = rerun.stdout.strip().splitlines()[-1]
    computed, skipped = map(int, re.search(r"\((\d+) computed, (\d+) already", summary).groups())
    assert (computed, skipped) == (total - len(before), len(before))
    after = _stored(out)
    assert {k: after[k] for k in before} == before  # no finished run was recomputed
    assert not list(out.rglob("*.tmp"))

    fresh = run_study(
        parse_config(config_file.read_text(), file=str(config_file)),
        tmp_path / "fresh",
        jobs=1,
        progress=False,
    )
    resumed, _ = load_results(out)
    pd.testing.assert_frame_equal(deterministic(resumed), deterministic(fresh.table))


def test_cli_run_and_bad_config(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = tmp_path / "cli.toml"
    good.write_text(tiny_text(["afsmc"]))
    code = main(
        [
            "run",
            str(good),
            "--out",
            str(tmp_path / "out"),
            "--jobs",
            "1",
            "--no-report",
            "--no-progress",
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "tiny: 8 runs (8 computed, 0 already stored)" in out  # afsmc, afsmc-noadapt × 4
    bad = tmp_path / "bad.toml"
    bad.write_text(tiny_text(["afsmc"]).replace("T = 1.0", "T = -1.0"))
    assert main(["run", str(bad), "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: simulation.T: got -1.0, expected a number > 0" in err
    assert not (tmp_path / "bad").exists()  # validated before anything ran
