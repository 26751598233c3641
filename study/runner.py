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

A stored run is reused only if its fingerprint (:mod:`study.fingerprint`) is current and its
files verify (:meth:`~study.store.ResultStore.verify`). Faults end cleanly: Ctrl-C raises
:class:`~study.errors.StudyInterruptedError` (workers ignore SIGINT and are terminated),
local workers die with their parent (``PR_SET_PDEATHSIG``, also on SIGKILL), a lost Dask
scheduler raises :class:`~study.scheduler.SchedulerError`, and any other exception is an
:class:`~study.errors.InternalError` with its traceback in ``<out>/error.log``.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import logging
import math
import multiprocessing
import os
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

from afsmc.controller import make_controller
from study.config import StudyConfig
from study.errors import InternalError, StudyInterruptedError, StudyStoppedError, UsageError
from study.fingerprint import fingerprint, run_parts
from study.metrics import METRIC_COLUMNS, compute_metrics
from study.scenarios import RunSpec, expand_runs
from study.scheduler import SchedulerError, check_address, probe_scheduler
from study.simulator import SimulationSettings, simulate
from study.store import ResultStore

__all__ = [
    "EXCEPTION_CAUSE",
    "StudySummary",
    "default_jobs",
    "execute_run",
    "failed_metrics",
    "run_fingerprints",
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
                          meta={"run_id": spec.run_id})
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



def run_fingerprints(specs: Sequence[RunSpec]) -> dict[str, tuple[dict[str, Any], str]]:
    """Each run's fingerprint parts and fingerprint: run id → (parts, fingerprint).

    Each distinct controller (name and parameters) is built once.

    Raises
    ------
    Exception
        Whatever a controller's factory raises (the config was validated, so a bug).
    """
    built: dict[str, Any] = {}
    out: dict[str, tuple[dict[str, Any], str]] = {}
    for spec in specs:
        key = json.dumps([spec.controller.name, spec.controller.params], sort_keys=True,
                         default=str)
        if key not in built:
            built[key] = make_controller(spec.controller.name, **spec.controller.params)
        parts = run_parts(spec.run_id, built[key])
        out[spec.run_id] = (parts, fingerprint(parts))
    return out


class _Bar(tqdm):
    """tqdm without its monitor thread (no thread alive when the worker processes fork)."""

    monitor_interval = 0


_PR_SET_PDEATHSIG = 1


def _worker_init(parent: int) -> None:
    """In each local worker: die with the parent (even on SIGKILL), leave Ctrl-C to it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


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

    Raises
    ------
    UsageError
        If ``jobs`` < 1 or ``scheduler`` is not an address.
    SchedulerError
        If the scheduler cannot be reached or is lost mid-run.
    KeyboardInterrupt
        On Ctrl-C, after the local workers are terminated.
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
            _run_dask(specs, finish, check_address(scheduler))
        else:
            jobs = default_jobs() if jobs is None else jobs
            if jobs < 1:
                raise UsageError(f"jobs: got {jobs!r}, expected an integer ≥ 1")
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
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=context,
                               initializer=_worker_init, initargs=(os.getpid(),))
    try:
        futures = {pool.submit(execute_run, spec): spec for spec in specs}
        for future in as_completed(futures):
            finish(futures[future], *future.result())
    except BaseException:
        workers = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for worker in workers:  # do not wait for the runs in flight
            worker.terminate()
        for worker in workers:
            worker.join(timeout=5)
        raise
    pool.shutdown(wait=True)


_LOST = "lost the scheduler"


def _run_dask(specs: Sequence[RunSpec], finish: ResultCallback, address: str) -> None:
    from distributed import Client
    from distributed import as_completed as dask_completed

    probe_scheduler(address)
    done = 0
    try:
        with _quiet_dask_logs(), Client(address, set_as_default=False, timeout=10) as client:
            client.run(warm_up, _distinct_controllers(specs))
            futures = [client.submit(execute_run, spec, key=f"afsmc-run-{spec.run_id}",
                                     pure=False) for spec in specs]
            by_key = {future.key: spec for future, spec in zip(futures, specs, strict=True)}
            for future, result in dask_completed(futures, with_results=True,
                                                 raise_errors=False, loop=client.loop):
                if isinstance(result, BaseException) or future.status != "finished":
                    raise SchedulerError(f"--scheduler {address}: {_LOST} after {done} runs "
                                         f"({type(result).__name__}); rerun to resume")
                finish(by_key[future.key], *result)
                done += 1
                future.release()
    except (StudyStoppedError, KeyboardInterrupt):
        raise
    except (OSError, TimeoutError) as exc:  # the comm to the scheduler broke
        raise SchedulerError(f"--scheduler {address}: {_LOST} after {done} runs "
                             f"({type(exc).__name__}); rerun to resume") from None
    except Exception as exc:
        if type(exc).__module__.startswith("distributed"):
            raise SchedulerError(f"--scheduler {address}: {_LOST} after {done} runs "
                                 f"({type(exc).__name__}); rerun to resume") from None
        raise


@contextlib.contextmanager
def _quiet_dask_logs() -> Iterator[None]:
    """Keep distributed's own tracebacks off stderr: a lost scheduler is reported once.

    On a lost scheduler, logging stays disabled: the Client's background reconnection keeps
    logging errors after it is closed, and the process is about to exit.
    """
    logging.disable(logging.CRITICAL)
    yield
    logging.disable(logging.NOTSET)


@dataclass(frozen=True)
class StudySummary:
    """What :func:`run_study` did.

    Attributes
    ----------
    path : Path
        The results folder.
    n_runs, n_computed, n_skipped : int
        Runs of the config, computed now, and found already stored (and verified).
    n_failed, n_errors : int
        Runs that did not succeed (diverged or raised), and those that raised.
    wall_time : float
        Seconds spent by :func:`run_study`.
    table : DataFrame
        The consolidated metrics table.
    recomputed : dict
        Stored runs computed again, by reason (``{"code of fsmc changed (...)": 150}``).
    notes : tuple of str
        One line per missing, corrupt or foreign file found.
    moved_aside : Path or None
        Where ``replace`` moved a folder holding another study.
    """

    path: Path
    n_runs: int
    n_computed: int
    n_skipped: int
    n_failed: int
    n_errors: int
    wall_time: float
    table: pd.DataFrame
    recomputed: dict[str, int] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    moved_aside: Path | None = None


def _note(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def run_study(
    config: StudyConfig,
    out: str | Path,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    replace: bool = False,
    note: Callable[[str], None] = _note,
) -> StudySummary:
    """Run every run of ``config`` not validly stored in ``out``, then consolidate the table.

    Parameters
    ----------
    config : StudyConfig
        A validated config.
    out : str or Path
        Results folder (created; runs stored there whose fingerprint and files verify are
        reused, the others recomputed).
    jobs, scheduler, progress
        As for :func:`run_specs`.
    replace : bool
        Move a folder holding another study aside instead of refusing it.
    note : callable
        Receives one line per damaged file found (default: printed on stderr).

    Returns
    -------
    StudySummary

    Raises
    ------
    ConfigError
        If the config expands to duplicate runs (before anything runs).
    UsageError
        If the folder is in use by another process or holds another study, or an argument
        is bad.
    StudyInterruptedError
        On Ctrl-C (what is stored is intact).
    SchedulerError
        If the Dask scheduler cannot be reached or is lost.
    InternalError
        On any other exception; the traceback is in ``<out>/error.log``.
    """
    start = time.perf_counter()
    specs = expand_runs(config)
    if scheduler is not None:
        check_address(scheduler)
    store = ResultStore(out, config.name, replace=replace)
    done_before = 0
    try:
        store.expect(run_fingerprints(specs))
        found = store.verify(specs)
        for line in found.notes:
            note(line)
        todo = found.todo
        done_before = len(specs) - len(todo)

        def on_result(spec: RunSpec, row: dict[str, Any], frame: pd.DataFrame | None) -> None:
            store.mark_incomplete(config, specs)
            store.write_run(spec, row, frame)

        run_specs(todo, on_result, jobs=jobs, scheduler=scheduler, progress=progress,
                  desc=config.name)
        store.mark_incomplete(config, specs)
        table = store.consolidate(specs)
        wall = time.perf_counter() - start
        summary = StudySummary(
            path=store.path, n_runs=len(specs), n_computed=len(todo),
            n_skipped=len(specs) - len(todo),
            n_failed=int((~table["success"].astype(bool)).sum()),
            n_errors=int((table["cause"] == EXCEPTION_CAUSE).sum()),
            wall_time=wall, table=table, recomputed=dict(found.reasons),
            notes=tuple(found.notes), moved_aside=store.moved_aside)
        store.write_manifest(config, specs, table, n_computed=summary.n_computed,
                             n_skipped=summary.n_skipped, recomputed=summary.recomputed,
                             wall_time=round(wall, 3),
                             jobs=(jobs or default_jobs()) if scheduler is None else None,
                             scheduler=scheduler)
        return summary
    except KeyboardInterrupt:
        _discard_if_empty(store)
        raise StudyInterruptedError(done_before + store.n_written, len(specs)) from None
    except (UsageError, StudyStoppedError):
        _discard_if_empty(store)
        raise
    except Exception as exc:
        log = _write_log(store.path)
        raise InternalError(f"{type(exc).__name__}: {exc}", log) from exc
    finally:
        store.close()


def _discard_if_empty(store: ResultStore) -> None:
    """Leave no folder behind when this process created it and stored nothing."""
    if store.created and store.n_written == 0:
        store.remove()


def _write_log(folder: Path) -> Path | None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        log = folder / "error.log"
        with log.open("a", encoding="utf-8") as handle:
            handle.write(f"--- {time.strftime('%Y-%m-%d %H:%M:%S')} pid {os.getpid()}\n")
            handle.write(traceback.format_exc())
        return log
    except OSError:  # pragma: no cover - a read-only folder: the caller prints without it
        return None
