"""Execute a study's runs: local processes by default, a dask.distributed cluster on request.

One run = build the controller (with the NOMINAL model: a mass mismatch changes only the true
plant), :func:`~study.simulator.simulate` it, :func:`~study.metrics.compute_metrics` → a row.
A run that raises becomes a failed row (``cause = "exception"``) and the rest go on. Results
return to the calling process, which stores each one as it arrives (:mod:`study.store`), so
workers need no shared file system. The table does not depend on the number of jobs or the
order of completion: rows are stored by run id and consolidated in spec order.

numba compiles (or loads from its disk cache) the simulation loop and each controller kernel
on first call in every process; :func:`warm_up` does it once in the parent before the worker
processes are forked from it, so the workers start with everything compiled.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

from afsmc.registry import make_controller
from study.config import StudyConfig
from study.metrics import METRIC_COLUMNS, compute_metrics
from study.scenarios import RunSpec, expand_runs
from study.simulator import SimulationSettings, simulate
from study.store import ResultStore

__all__ = [
    "EXCEPTION_CAUSE",
    "StudySummary",
    "default_jobs",
    "execute_run",
    "failed_metrics",
    "run_specs",
    "run_study",
    "warm_up",
]

EXCEPTION_CAUSE = "exception"
"""``cause`` of a run whose code raised (as opposed to a plant that diverged)."""

ResultCallback = Callable[[RunSpec, dict[str, Any], "pd.DataFrame | None"], None]


def default_jobs() -> int:
    """Number of CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def failed_metrics(exc: BaseException) -> dict[str, Any]:
    """The metric columns of a run that raised ``exc``: NaN, success False, the message."""
    row: dict[str, Any] = {name: math.nan for name in METRIC_COLUMNS}
    row.update(success=False, tracked=False, cause=EXCEPTION_CAUSE,
               message=f"{type(exc).__name__}: {exc}")
    return row


def _metric_options(spec: RunSpec) -> dict[str, float]:
    options = {"tail_start": spec.tail_start, "settle_band": spec.metrics.settle_band,
               "chatter_cutoff_hz": spec.metrics.chatter_cutoff_hz,
               "track_band": spec.metrics.track_band}
    return {key: value for key, value in options.items() if value is not None}


def _decimate(frame: pd.DataFrame, every: int) -> pd.DataFrame:
    rows = np.arange(0, len(frame), every)
    if rows.size and rows[-1] != len(frame) - 1:
        rows = np.append(rows, len(frame) - 1)  # keep the last sample (e.g. the fall)
    out = frame.iloc[rows].reset_index(drop=True)
    return out.astype({c: np.float32 for c in out.columns if c != "time"})


def execute_run(spec: RunSpec) -> tuple[dict[str, Any], pd.DataFrame | None]:
    """Run one spec; never raises for a failure inside the run.

    Returns
    -------
    row : dict
        The metric columns (:data:`~study.metrics.METRIC_COLUMNS`) of the run.
    timeseries : DataFrame or None
        The run's samples every ``spec.store_every`` (float32, ``time`` float64), or None when
        no time series is to be stored or the run raised.
    """
    try:
        controller = make_controller(spec.controller.name, **spec.controller.params)
        result = simulate(controller, spec.plant(), spec.x0(), settings=spec.settings(),
                          disturbance=spec.disturbance(), reference=spec.reference,
                          plant_model=spec.scenario.plant, meta={"run_id": spec.run_id})
        row = compute_metrics(result, **_metric_options(spec))
        frame = _decimate(result.to_pandas(), spec.store_every) if spec.store_every else None
    except Exception as exc:
        return failed_metrics(exc), None
    return {name: row[name] for name in METRIC_COLUMNS}, frame


def warm_up(controllers: Iterable[tuple[str, dict[str, Any]]]) -> int:
    """Compile the simulation loop for every distinct kernel among ``controllers``.

    Parameters
    ----------
    controllers : iterable of (name, params)
        Registered controller names and parameter overrides.

    Returns
    -------
    int
        Number of distinct kernels compiled (controllers that fail to build are skipped: their
        runs will report the error).
    """
    kernels: set[int] = set()
    settings = SimulationSettings(T=2e-3, Ts=1e-3)
    for name, params in controllers:
        try:
            controller = make_controller(name, **params)
            if id(controller.kernel) in kernels:
                continue
            kernels.add(id(controller.kernel))
            simulate(controller, settings=settings)
        except Exception:  # reported by the run itself
            continue
    return len(kernels)


def _distinct_controllers(specs: Sequence[RunSpec]) -> list[tuple[str, dict[str, Any]]]:
    seen: dict[str, tuple[str, dict[str, Any]]] = {}
    for spec in specs:
        seen.setdefault(spec.controller.name, (spec.controller.name, spec.controller.params))
    return list(seen.values())


class _Bar(tqdm):
    """tqdm without its monitor thread (no thread alive when the worker processes fork)."""

    monitor_interval = 0


def run_specs(
    specs: Sequence[RunSpec],
    on_result: ResultCallback,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    desc: str = "runs",
) -> int:
    """Execute ``specs`` and call ``on_result(spec, row, timeseries)`` in the calling process.

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs to execute.
    on_result : callable
        Called once per run, as it finishes (in completion order).
    jobs : int, optional
        Local worker processes (default: every CPU); 1 runs everything in this process.
    scheduler : str, optional
        Address of a dask.distributed scheduler (e.g. ``tcp://127.0.0.1:8786``); when given,
        the runs go to that cluster and ``jobs`` is ignored.
    progress : bool
        Show a tqdm progress bar (runs done, failures, ETA) on stderr.
    desc : str
        Label of the progress bar.

    Returns
    -------
    int
        Number of failed runs (diverged or raised).
    """
    failures = 0
    bar = _Bar(total=len(specs), unit="run", desc=desc, disable=not progress or not specs,
               file=sys.stderr, dynamic_ncols=True)

    def finish(spec: RunSpec, row: dict[str, Any], frame: pd.DataFrame | None) -> None:
        nonlocal failures
        on_result(spec, row, frame)
        failures += not row["success"]
        bar.set_postfix(failed=failures, refresh=False)
        bar.update(1)

    try:
        if not specs:
            return 0
        if scheduler is not None:
            _run_dask(specs, finish, scheduler)
        else:
            jobs = default_jobs() if jobs is None else jobs
            if jobs < 1:
                raise ValueError(f"jobs: got {jobs!r}, expected an integer ≥ 1")
            warm_up(_distinct_controllers(specs))
            _run_local(specs, finish, min(jobs, len(specs)))
    finally:
        bar.close()
    return failures


def _run_local(specs: Sequence[RunSpec], finish: ResultCallback, jobs: int) -> None:
    if jobs == 1:
        for spec in specs:
            finish(spec, *execute_run(spec))
        return
    # fork: the workers inherit the loop compiled by warm_up (and the controller registry)
    context: multiprocessing.context.BaseContext
    try:
        context = multiprocessing.get_context("fork")
    except ValueError:  # pragma: no cover - no fork on this platform: workers compile
        context = multiprocessing.get_context()
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        futures = {pool.submit(execute_run, spec): spec for spec in specs}
        try:
            for future in as_completed(futures):
                finish(futures[future], *future.result())
        except BaseException:
            pool.shutdown(wait=True, cancel_futures=True)
            raise


def _run_dask(specs: Sequence[RunSpec], finish: ResultCallback, address: str) -> None:
    from distributed import Client
    from distributed import as_completed as dask_completed

    with Client(address, set_as_default=False) as client:
        client.run(warm_up, _distinct_controllers(specs))
        futures = [client.submit(execute_run, spec, key=f"afsmc-run-{spec.run_id}", pure=False)
                   for spec in specs]
        by_key = {future.key: spec for future, spec in zip(futures, specs, strict=True)}
        for future, (row, frame) in dask_completed(futures, with_results=True,
                                                   loop=client.loop):
            finish(by_key[future.key], row, frame)
            future.release()


@dataclass(frozen=True)
class StudySummary:
    """What :func:`run_study` did.

    Attributes
    ----------
    path : Path
        The results folder.
    n_runs, n_computed, n_skipped : int
        Runs of the config, computed now, and found already stored.
    n_failed, n_errors : int
        Runs that did not succeed (diverged or raised), and those that raised.
    wall_time : float
        Seconds spent by :func:`run_study`.
    table : DataFrame
        The consolidated metrics table.
    """

    path: Path
    n_runs: int
    n_computed: int
    n_skipped: int
    n_failed: int
    n_errors: int
    wall_time: float
    table: pd.DataFrame


def run_study(
    config: StudyConfig,
    out: str | Path,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> StudySummary:
    """Run every run of ``config`` not yet stored in ``out``, then consolidate the table.

    Parameters
    ----------
    config : StudyConfig
        A validated config.
    out : str or Path
        Results folder (created; runs already stored there are skipped).
    jobs, scheduler, progress
        As for :func:`run_specs`.

    Returns
    -------
    StudySummary

    Raises
    ------
    ConfigError
        If the config expands to duplicate runs (before anything runs).
    """
    start = time.perf_counter()
    specs = expand_runs(config)
    store = ResultStore(out)
    done = store.done()
    todo = [spec for spec in specs if spec.run_id not in done]
    store.write_manifest(config, specs, None)
    run_specs(todo, store.write_run, jobs=jobs, scheduler=scheduler, progress=progress,
              desc=config.name)
    table = store.consolidate(specs)
    wall = time.perf_counter() - start
    summary = StudySummary(
        path=store.path, n_runs=len(specs), n_computed=len(todo),
        n_skipped=len(specs) - len(todo),
        n_failed=int((~table["success"].astype(bool)).sum()),
        n_errors=int((table["cause"] == EXCEPTION_CAUSE).sum()),
        wall_time=wall, table=table)
    store.write_manifest(config, specs, table, n_computed=summary.n_computed,
                         n_skipped=summary.n_skipped, wall_time=round(wall, 3),
                         jobs=(jobs or default_jobs()) if scheduler is None else None,
                         scheduler=scheduler)
    return summary
