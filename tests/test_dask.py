"""study.run.runner on a dask.distributed cluster: the same table as a local run."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from study.config.study_config import parse_config
from study.run.backends import dask_chunk_size
from study.run.runner import StudyJob, run_studies, run_study
from study.store.folder import NONDETERMINISTIC_COLUMNS
from study.store.reading import load_timeseries

distributed = pytest.importorskip("distributed")

TEXT = """
[study]
name = "dask"
seed = 9

[[controllers]]
name = "afsmc"

[[controllers]]
label = "afsmc-noadapt"
name = "afsmc"
params = { adaptation_scale = 0 }

[simulation]
T = 1.0

[axes]
disturbance = [
    { label = "none" },
    { label = "hum", kind = "noise", amplitude = 0.05, cutoff = 10.0 },
]
mass = { m1 = [1.0, 2.0] }
initial_angles = [[0.2, 0.2], [0.4, -0.4]]

# a real drive and encoder: a fractional delay, noise, quantisation, the rate estimate and
# carriage friction, pure functions of (config, seed, t) like the noise
[[scenarios]]
label = "hardware"
actuator = { bandwidth = 50.0, rate_limit = 2000.0 }
sensor = { delay = 0.0025, counts = 4096, rate = "difference", rate_cutoff = 50.0 }
measurement_noise = { q = 1e-4, qdot = 1e-3 }
friction = { label = "carriage", carriage_viscous = 1.0, carriage_coulomb = 0.5 }
"""


def test_dask_tasks_are_batches_of_runs() -> None:
    assert dask_chunk_size(18, 2) == 2  # 4 tasks a thread at least: 9 tasks of 2
    assert dask_chunk_size(100_000, 8) == 64  # at most 64 runs a task
    assert dask_chunk_size(5, 16) == 1
    assert dask_chunk_size(1_000, 0) == 64  # a cluster reporting no threads: one assumed


class _TaskKeys(distributed.diagnostics.plugin.SchedulerPlugin):
    """The keys of the tasks the scheduler saw finish."""

    def __init__(self) -> None:
        self.finished: set[str] = set()

    def transition(
        self, key: str, start: str, finish: str, *args: object, **kwargs: object
    ) -> None:
        if finish == "memory":
            self.finished.add(str(key))


def _loopback_cluster() -> distributed.LocalCluster:
    """One in-process worker of two threads, reached over TCP on 127.0.0.1 (the runner only
    sees the scheduler's address)."""
    return distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address=None,
    )


@pytest.mark.slow
def test_dask_cluster_gives_the_same_table(tmp_path: Path) -> None:
    config = parse_config(TEXT, file="dask.toml")
    local = run_study(config, tmp_path / "local", jobs=1, progress=False)
    with _loopback_cluster() as cluster:
        tasks = _TaskKeys()
        cluster.scheduler.add_plugin(tasks, name="afsmc-task-keys")
        remote = run_study(
            config, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False
        )
    assert remote.n_computed == remote.n_runs == 18
    # batched as locally, not one future per run: 18 runs in 9 tasks of 2 on 2 threads
    run_tasks = sorted(key for key in tasks.finished if key.startswith("afsmc-runs-"))
    assert len(run_tasks) == 9, run_tasks
    drop = list(NONDETERMINISTIC_COLUMNS)
    pd.testing.assert_frame_equal(remote.table.drop(columns=drop), local.table.drop(columns=drop))
    for run_id in local.table["run_id"]:
        pd.testing.assert_frame_equal(
            load_timeseries(tmp_path / "dask", run_id), load_timeseries(tmp_path / "local", run_id)
        )


SECOND_TEXT = """
[study]
name = "dask-second"
seed = 4

[[controllers]]
name = "smc"

[[controllers]]
name = "lqr"

[simulation]
T = 0.5

[axes]
mass = { m1 = [1.0, 1.5] }
initial_angles = [[0.1, 0.1], [0.3, -0.2]]
"""


@pytest.mark.slow
def test_studies_as_one_stream_on_dask_give_each_studys_local_table(tmp_path: Path) -> None:
    """The main job's stream (one submission for every study's runs) on a cluster: each folder
    holds the table and series its study gives alone in this process."""
    first, second = parse_config(TEXT, file="dask.toml"), parse_config(SECOND_TEXT, file="b.toml")
    with _loopback_cluster() as cluster:
        remote = run_studies(
            [StudyJob(first, tmp_path / "a"), StudyJob(second, tmp_path / "b")],
            scheduler=cluster.scheduler_address,
            progress=False,
        )
    drop = list(NONDETERMINISTIC_COLUMNS)
    for config, summary in zip((first, second), remote, strict=True):
        local = run_study(config, tmp_path / f"{config.name}-local", jobs=1, progress=False)
        assert summary.n_computed == summary.n_runs == local.n_runs
        pd.testing.assert_frame_equal(
            summary.table.drop(columns=drop), local.table.drop(columns=drop)
        )
        for run_id in local.table["run_id"]:
            pd.testing.assert_frame_equal(
                load_timeseries(summary.path, run_id), load_timeseries(local.path, run_id)
            )


BACKENDS_TEXT = TEXT.replace(
    '[[controllers]]\nname = "afsmc"\n',
    '[[controllers]]\nname = "afsmc"\n\n[[controllers]]\nname = "fsmc"\n',
    1,
).replace('name = "dask"', 'name = "backends"')


def _subprocess_run(config: Path, out: Path, threads: str, *extra: str) -> pd.DataFrame:
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(root), "OPENBLAS_NUM_THREADS": threads}
    subprocess.run(
        [
            sys.executable,
            "-m",
            "afsmc_study",
            "run",
            str(config),
            "--out",
            str(out),
            "--no-report",
            "--no-progress",
            *extra,
        ],
        env=env,
        check=True,
        capture_output=True,
        timeout=600,
    )
    return pd.read_parquet(out / "metrics.parquet")


@pytest.mark.slow
def test_bit_identical_on_every_backend(tmp_path: Path) -> None:
    """fsmc's offline fit used to depend on the BLAS thread count (Dask's nanny sets it to 1)."""
    config = tmp_path / "backends.toml"
    config.write_text(BACKENDS_TEXT)
    drop = list(NONDETERMINISTIC_COLUMNS)
    tables = {
        "jobs 1, 1 BLAS thread": _subprocess_run(config, tmp_path / "a", "1", "--jobs", "1"),
        "default jobs, 2 BLAS threads": _subprocess_run(config, tmp_path / "b", "2"),
    }
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=True,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        remote = run_study(
            parse_config(BACKENDS_TEXT, file=str(config)),
            tmp_path / "dask",
            scheduler=cluster.scheduler_address,
            progress=False,
        )
    tables["Dask nanny worker"] = remote.table
    reference = tables.pop("jobs 1, 1 BLAS thread").drop(columns=drop)
    assert (reference["controller"] == "fsmc").sum() == 9
    for name, table in tables.items():
        pd.testing.assert_frame_equal(
            table.drop(columns=drop), reference, check_exact=True, obj=name
        )
