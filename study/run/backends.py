"""Where runs execute: this process, local worker processes, or a dask.distributed cluster.

Results return to the calling process, which stores each one as it arrives, so workers need no
shared file system; a worker gets its runs in tasks of a few (:func:`chunk_size` for local
processes, :func:`dask_chunk_size` on a Dask cluster, where a task is a batch of runs, not one
future per run: one round trip per task, its results streamed back as it finishes) and returns
each run's time series already encoded (:func:`~study.run.execution.execute_stored`); the table
does not depend on the number of jobs or the order of completion. Faults end cleanly: Ctrl-C is
one path in every backend (:mod:`study.run.interrupts`: it raises ``KeyboardInterrupt`` here
and is never stored as a run's result); local workers ignore SIGINT (Ctrl-C is the parent's)
and die with their parent (``PR_SET_PDEATHSIG``, also on SIGKILL); on an exception in the
parent they are terminated without waiting for the runs in flight; a scheduler that cannot be
reached or is lost mid-run raises :class:`~study.run.scheduler.SchedulerError`. Before the local
workers are forked, the parent compiles what they need on two processes at once
(:func:`compile_in_parallel`: a forked helper writes numba's disk cache, the parent loads it), so
a cold start does not compile on one core while the other idles.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

import pandas as pd

from study.design.scenarios import RunSpec
from study.errors import StudyStoppedError, UsageError
from study.progress import Progress
from study.run.execution import (
    ResultCallback,
    clear_controllers,
    compile_tasks,
    default_jobs,
    distinct_controllers,
    execute_chunk,
    execute_stored,
    warm_up,
)
from study.run.interrupts import reraise_if_interrupted, watching_interrupts
from study.run.scheduler import SchedulerError, check_address, probe_scheduler
from study.sim.series import EncodedSeries
from study.sim.simulator import loop_cache_writable

__all__ = ["chunk_size", "compile_in_parallel", "dask_chunk_size", "run_specs"]

_CHUNKS_PER_WORKER = 8
"""Tasks per local worker at least (so that the last ones finish close together)."""
_MAX_CHUNK = 16
"""Runs per task at most (a task's results reach the store together)."""


def chunk_size(n_runs: int, jobs: int) -> int:
    """Runs per task of a local pool: one task costs a round trip, so a few runs each.

    Parameters
    ----------
    n_runs : int
        Runs to execute.
    jobs : int
        Worker processes.

    Returns
    -------
    int
        Between 1 and 16, with at least 8 tasks per worker when there are enough runs.
    """
    return max(1, min(_MAX_CHUNK, n_runs // (jobs * _CHUNKS_PER_WORKER)))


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
        Show progress on stderr (:class:`study.progress.Progress`): a tqdm bar (runs done,
        failures, ETA) on a terminal, else a line per tenth of the runs and one at the end.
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
        On Ctrl-C (whatever a run raised after it), after the local workers are terminated;
        no run interrupted is passed to ``on_result``.
    """
    failures = 0
    bar = Progress(len(specs), desc, "run", enabled=progress)

    def finish(
        spec: RunSpec, row: dict[str, Any], frame: EncodedSeries | pd.DataFrame | None
    ) -> None:
        nonlocal failures
        on_result(spec, row, frame)
        failures += not row["success"]
        bar.update(1, failed=not row["success"])

    clear_controllers()  # a controller registered again since the last study is built anew
    try:
        if not specs:
            return 0
        with watching_interrupts():
            if scheduler is not None:
                _run_dask(specs, finish, check_address(scheduler))
            else:
                jobs = default_jobs() if jobs is None else jobs
                if jobs < 1:
                    raise UsageError(f"jobs: got {jobs!r}, expected an integer ≥ 1")
                jobs = min(jobs, len(specs))
                _warm_up_local(specs, jobs)
                _run_local(specs, finish, jobs)
    finally:
        bar.close()
    return failures


def _warm_up_local(specs: Sequence[RunSpec], jobs: int) -> None:
    """:func:`warm_up` before the local workers are forked, its compiling on two processes.

    With one job (one CPU asked for) or a disk cache numba cannot write (through which the
    helper hands its work over), everything compiles here, in order, as before.
    """
    if jobs > 1 and loop_cache_writable():
        compile_in_parallel(compile_tasks(specs))
    warm_up(distinct_controllers(specs))


_HELPER_GRACE = 60.0
"""Seconds the parent waits for the compiling helper beyond twice its own compiling time."""


def compile_in_parallel(tasks: Sequence[Callable[[], object]]) -> int:
    """Run compilation ``tasks`` on this process and a forked helper at once, then all here.

    The helper and this process take the tasks one at a time from a shared counter (whoever
    is free takes the next), so the two cores stay busy until the last one is taken. The
    helper writes what it compiles to numba's disk cache and exits; this process then runs
    every task itself: the ones it ran are no-ops, the helper's load from the disk cache, and
    any the helper did not finish (it failed, crashed, was too slow, or the cache could not
    be written) are compiled here. So the outcome is the serial one, whatever the helper did:
    the helper only saves time, when numba's disk cache can be written (else its work is
    lost: see :func:`~study.sim.simulator.loop_cache_writable`). Without fork, or with fewer
    than two tasks, the tasks run here, in order.

    The helper ignores Ctrl-C and dies with this process (as a local worker does); on any
    exception here (Ctrl-C included) it is killed before the exception propagates. It is
    waited for at most twice the time this process spent on its own tasks plus
    :data:`_HELPER_GRACE` seconds.

    Parameters
    ----------
    tasks : sequence of callable
        Zero-argument tasks, each compiling one function (loading it from numba's disk cache
        when there) and independent of the others (:func:`~study.run.execution.compile_tasks`);
        a task that raises is skipped by the helper and raises here.

    Returns
    -------
    int
        Number of tasks the helper finished (0 when no helper ran).
    """
    try:
        context = multiprocessing.get_context("fork")
    except ValueError:  # pragma: no cover - no fork on this platform
        context = None
    if context is None or len(tasks) < 2:
        for task in tasks:
            task()
        return 0
    taken = context.Value("i", 0)  # the next task to take, shared with the helper
    finished = context.Value("i", 0)  # tasks the helper finished
    helper = context.Process(
        target=_compile_helper, args=(tasks, taken, finished, os.getpid()), daemon=True
    )
    for stream in (sys.stdout, sys.stderr):  # nothing buffered here is written twice
        stream.flush()
    start = time.perf_counter()
    helper.start()
    try:
        while (index := _take(taken, len(tasks))) is not None:
            tasks[index]()  # an exception ends the warm-up as it would without the helper
        helper.join(timeout=2 * (time.perf_counter() - start) + _HELPER_GRACE)
    finally:
        if helper.is_alive():  # too slow, or this process is stopping: not waited for
            helper.kill()
            helper.join()
    for task in tasks:  # the helper's from the disk cache; its unfinished ones compiled
        task()
    return int(finished.value)


def _take(taken: Any, n_tasks: int) -> int | None:
    """The index of the next task nobody has taken (and take it), or None when none is left."""
    with taken.get_lock():
        index = int(taken.value)
        if index >= n_tasks:
            return None
        taken.value = index + 1
    return index


def _compile_helper(
    tasks: Sequence[Callable[[], object]], taken: Any, finished: Any, parent: int
) -> None:
    """The forked helper of :func:`compile_in_parallel`: take tasks until none is left."""
    _worker_init(parent)
    while (index := _take(taken, len(tasks))) is not None:
        try:
            tasks[index]()
        except Exception:  # the parent runs the task again and meets the error itself
            continue
        with finished.get_lock():
            finished.value += 1


def _run_local(specs: Sequence[RunSpec], finish: ResultCallback, jobs: int) -> None:
    if jobs == 1:
        for spec in specs:
            finish(spec, *execute_stored(spec))
        return
    # fork: the workers inherit the loop compiled by warm_up (and the controller registry)
    context: multiprocessing.context.BaseContext
    try:
        context = multiprocessing.get_context("fork")
    except ValueError:  # pragma: no cover - no fork on this platform: workers compile
        context = multiprocessing.get_context()
    pool = ProcessPoolExecutor(
        max_workers=jobs, mp_context=context, initializer=_worker_init, initargs=(os.getpid(),)
    )
    try:
        size = chunk_size(len(specs), jobs)
        chunks = [specs[i : i + size] for i in range(0, len(specs), size)]
        futures = {pool.submit(execute_chunk, chunk): chunk for chunk in chunks}
        for future in as_completed(futures):
            for spec, result in zip(futures[future], future.result(), strict=True):
                finish(spec, *result)
    except BaseException:
        _abandon(pool)
        raise
    pool.shutdown(wait=True)


_MANAGER_JOIN = 5.0
"""Seconds the pool's manager thread is given to end once its workers are dead."""


def _abandon(pool: ProcessPoolExecutor) -> None:
    """Stop ``pool`` at once, on an exception in the parent (a full disk, Ctrl-C, a bug).

    The runs in flight are not waited for: the workers are terminated. A worker terminated
    in the middle of sending a result leaves the pool's manager thread reading the rest of
    that message for ever (the parent holds the pipe's other end), and the interpreter joins
    that thread at exit: the parent's end is closed, so that the read ends (the pool reports
    itself broken) and the thread with it. A thread still alive after that is left to
    :func:`afsmc_study.main.console`, which then ends the process without joining it.
    """
    workers = list((getattr(pool, "_processes", None) or {}).values())
    writer = getattr(getattr(pool, "_result_queue", None), "_writer", None)
    manager = getattr(pool, "_executor_manager_thread", None)
    pool.shutdown(wait=False, cancel_futures=True)  # (it forgets the queues and the thread)
    for worker in workers:  # do not wait for the runs in flight
        worker.terminate()
    for worker in workers:
        worker.join(timeout=5)
        if worker.is_alive():  # pragma: no cover - SIGTERM blocked in the worker
            worker.kill()
            worker.join(timeout=5)
    with contextlib.suppress(OSError, AttributeError):
        if writer is not None and not any(w.is_alive() for w in workers):
            writer.close()  # no process writes results any more: the reader sees EOF
    if manager is not None:
        manager.join(timeout=_MANAGER_JOIN)


_LOST = "lost the scheduler"


_DASK_CHUNKS_PER_THREAD = 4
"""Tasks per Dask worker thread at least: a task is a batch of runs, one round trip."""
_MAX_DASK_CHUNK = 64
"""Runs per Dask task at most (a task's results stream back together)."""


def dask_chunk_size(n_runs: int, threads: int) -> int:
    """Runs per task on a Dask cluster of ``threads`` worker threads.

    A task costs a scheduler round trip and a serialised result, so runs go in batches as
    they do locally, not one future per run: at least :data:`_DASK_CHUNKS_PER_THREAD` tasks
    per thread when there are enough runs (so that the last ones finish close together and
    results stream back while the rest run), at most :data:`_MAX_DASK_CHUNK` runs each.

    Parameters
    ----------
    n_runs : int
        Runs to execute.
    threads : int
        Worker threads of the cluster (at least 1 is assumed).

    Returns
    -------
    int
        Between 1 and 64.
    """
    return max(1, min(_MAX_DASK_CHUNK, n_runs // (max(1, threads) * _DASK_CHUNKS_PER_THREAD)))


def _run_dask(specs: Sequence[RunSpec], finish: ResultCallback, address: str) -> None:
    probe_scheduler(address)  # first: says which extra to install if Dask is not there
    from distributed import Client
    from distributed import as_completed as dask_completed

    done = 0
    try:
        with _quiet_dask_logs(), Client(address, set_as_default=False, timeout=10) as client:
            client.run(warm_up, distinct_controllers(specs))
            threads = sum(client.nthreads().values())
            size = dask_chunk_size(len(specs), threads)
            chunks = [specs[i : i + size] for i in range(0, len(specs), size)]
            futures = [
                client.submit(
                    execute_chunk,
                    chunk,
                    key=f"afsmc-runs-{chunk[0].run_id}-{len(chunk)}",
                    pure=False,
                )
                for chunk in chunks
            ]
            by_key = {future.key: chunk for future, chunk in zip(futures, chunks, strict=True)}
            for future, results in dask_completed(
                futures, with_results=True, raise_errors=False, loop=client.loop
            ):
                if isinstance(results, BaseException) or future.status != "finished":
                    raise SchedulerError(
                        f"--scheduler {address}: {_LOST} after {done} runs "
                        f"({type(results).__name__}); rerun to resume"
                    )
                for spec, result in zip(by_key[future.key], results, strict=True):
                    finish(spec, *result)
                    done += 1
                future.release()
    except (StudyStoppedError, KeyboardInterrupt):
        raise
    except (OSError, TimeoutError) as exc:  # the comm to the scheduler broke
        raise SchedulerError(
            f"--scheduler {address}: {_LOST} after {done} runs "
            f"({type(exc).__name__}); rerun to resume"
        ) from None
    except Exception as exc:
        reraise_if_interrupted(exc)  # Ctrl-C inside the client's machinery
        if type(exc).__module__.startswith("distributed"):
            raise SchedulerError(
                f"--scheduler {address}: {_LOST} after {done} runs "
                f"({type(exc).__name__}); rerun to resume"
            ) from None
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
