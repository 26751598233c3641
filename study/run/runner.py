"""Run a study into its results folder: what is stored and current is reused, the rest runs.

:func:`run_study` runs one study; :func:`run_studies` runs several (the main job) as one stream
of runs through one set of workers, each study finished as soon as its last run arrives.

One run is :func:`~study.run.execution.execute_run` (a run that raises is a failed row and the
rest go on); runs execute where :func:`~study.run.backends.run_specs` sends them (this process,
local workers, a Dask cluster) and are stored by :mod:`study.store.folder` as they arrive, by run
id, by chunk (a thousand runs or a few seconds of results per file,
:class:`~study.store.folder.ResultStore`), then consolidated in spec order.

A stored run is reused only if its fingerprint (:mod:`study.store.fingerprint`) is current and its
files verify (:meth:`~study.store.folder.ResultStore.verify`). Faults end cleanly: Ctrl-C raises
:class:`~study.errors.StudyInterruptedError` and leaves ``complete: false`` (an interrupted
run is never stored, whatever numba turned the interrupt into: :mod:`study.run.interrupts`;
workers ignore SIGINT and are terminated),
local workers die with their parent (``PR_SET_PDEATHSIG``, also on SIGKILL), a lost Dask
scheduler raises :class:`~study.run.scheduler.SchedulerError`, and any other exception is an
:class:`~study.errors.InternalError` with its traceback in ``<out>/error.log``. Whatever ends a
study, the results already computed are flushed to the folder before the error propagates
(a SIGKILL loses at most the store's unflushed buffer, which a resume recomputes).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import sys
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from afsmc.registry import make_controller
from study.config.study_config import StudyConfig
from study.design.scenarios import RunSpec, expand_runs
from study.errors import (
    InternalError,
    StudyInterruptedError,
    StudyStoppedError,
    UsageError,
    storage_error,
)
from study.run.backends import run_specs
from study.run.execution import (
    EXCEPTION_CAUSE,
    default_jobs,
    execute_run,
    failed_metrics,
    warm_up,
)
from study.run.interrupts import interrupt_requested, watching_interrupts
from study.run.scheduler import check_address
from study.sim.series import EncodedSeries
from study.store.fingerprint import PartsMemo, controller_parts, fingerprint, run_parts
from study.store.folder import ResultStore
from study.store.manifest_record import companion_links

__all__ = [
    "EXCEPTION_CAUSE",
    "StudyJob",
    "StudySummary",
    "default_jobs",
    "execute_run",
    "failed_metrics",
    "run_fingerprints",
    "run_specs",
    "run_studies",
    "run_study",
    "warm_up",
]


def run_fingerprints(specs: Sequence[RunSpec]) -> dict[str, tuple[dict[str, Any], str]]:
    """Each run's fingerprint parts and fingerprint: run id → (parts, fingerprint).

    Each distinct controller (name and parameters) is built once and its shared parts
    computed once: its parameter hash per controller, its code hashes once per controller
    class and the package versions once (:class:`study.store.fingerprint.PartsMemo`).

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs of a study.

    Returns
    -------
    dict
        Run id → ``(parts, fingerprint)``: the run's fingerprint parts
        (:func:`~study.store.fingerprint.run_parts`) and their SHA-256 fingerprint (hex,
        :func:`~study.store.fingerprint.fingerprint`).

    Raises
    ------
    Exception
        Whatever a controller's factory raises (the config was validated, so a bug).
    """
    built: dict[str, tuple[Any, dict[str, Any]]] = {}
    memo = PartsMemo()  # one study: no source file changes meanwhile
    plant_parts: dict[str, dict[str, Any]] = {}  # each plant's part, computed once per study
    hashers: dict[tuple[str, str | None], Callable[[str], str]] = {}
    out: dict[str, tuple[dict[str, Any], str]] = {}
    for spec in specs:
        name, params = spec.controller.name, spec.controller.params
        key = json.dumps([name, params], sort_keys=True, default=str)
        if key not in built:
            controller = make_controller(name, **params)
            built[key] = (controller, controller_parts(controller, memo))
        parts = run_parts(spec.run_id, *built[key], plant=spec.scenario.plant, plants=plant_parts)
        group = (key, spec.scenario.plant)
        if group not in hashers:
            hashers[group] = _spliced_fingerprint(parts)
        out[spec.run_id] = (parts, hashers[group](spec.run_id))
    return out


def _spliced_fingerprint(parts: Mapping[str, Any]) -> Callable[[str], str]:
    """:func:`~study.store.fingerprint.fingerprint` of ``parts`` with another ``spec``, fast.

    The runs of one controller and plant share every part but ``spec``: the canonical JSON
    of their parts (sorted keys, compact separators) is one prefix, the run id's entry and one
    suffix, so the prefix is hashed once and each run hashes only its own bytes. The result is
    checked against :func:`~study.store.fingerprint.fingerprint` on ``parts`` itself; should
    they ever differ (another canonical form), every run is fingerprinted in full.
    """

    def dump(value: Any) -> str:
        return json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)

    names = sorted(parts)
    entries = [f"{dump(name)}:{dump(parts[name])}" for name in names]
    at = names.index("spec")
    prefix = hashlib.sha256(("{" + ",".join(entries[:at]) + ("," if at else "")).encode())
    suffix = ("," if at < len(names) - 1 else "") + ",".join(entries[at + 1 :]) + "}"

    def spliced(run_id: str) -> str:
        digest = prefix.copy()
        digest.update(f'"spec":{dump(run_id)}{suffix}'.encode())
        return digest.hexdigest()

    if spliced(parts["spec"]) == fingerprint(parts):
        return spliced
    return lambda run_id: fingerprint({**parts, "spec": run_id})


@dataclass(frozen=True)
class StudySummary:
    """What :func:`run_study` did.

    Attributes
    ----------
    path : Path
        The results folder.
    n_runs : int
        Runs of the config.
    n_computed : int
        Runs computed now.
    n_skipped : int
        Runs found already stored (and verified).
    n_failed : int
        Runs that did not succeed (diverged or raised).
    n_errors : int
        Runs that raised.
    wall_time : float
        Seconds spent by :func:`run_study` (of :func:`run_studies`: from the end of the study
        before it to its own end).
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


@dataclass(frozen=True)
class StudyJob:
    """One study of :func:`run_studies`: its config, its folder and the folders it links.

    Attributes
    ----------
    config : StudyConfig
        A validated config.
    out : str or Path
        Its results folder.
    companions : mapping or None
        Role → the results folder of a companion study, for its manifest (default None: no
        links; :func:`run_study`'s ``companions``).
    """

    config: StudyConfig
    out: str | Path
    companions: Mapping[str, str | Path] | None = None


def run_study(
    config: StudyConfig,
    out: str | Path,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    replace: bool = False,
    note: Callable[[str], None] = _note,
    companions: Mapping[str, str | Path] | None = None,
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
    companions : mapping, optional
        Role (``roa``, ``ablation``, ...) → the results folder of a companion study: the
        manifest links them (``companions``, paths relative to ``out``), and the report of
        this study reads those folders and no others (the main job links its companions).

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
    (summary,) = run_studies(
        [StudyJob(config, out, companions)],
        jobs=jobs,
        scheduler=scheduler,
        progress=progress,
        replace=replace,
        note=note,
    )
    return summary


def run_studies(
    studies: Sequence[StudyJob],
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    replace: bool = False,
    note: Callable[[str], None] = _note,
    on_summary: Callable[[StudySummary, StudyConfig], None] | None = None,
) -> list[StudySummary]:
    """Run several studies as one stream of runs, each study finished as soon as its runs are.

    Every study is first opened as :func:`run_study` opens one (its folder, its fingerprints,
    its stored runs verified), so a folder refused stops the command before anything runs.
    Then the runs to compute, study after study in the order given, go to one set of workers
    (:func:`run_specs`: one pool, one warm-up), so no worker waits at the end of one study
    for the last run of another, and no study's opening or closing holds the workers. A
    study whose last run has arrived is consolidated and its manifest written while the
    workers go on with the next one (in the order given: a study is finished after those
    before it). Each study's folder, table and manifest are what :func:`run_study` of that
    study alone makes: the runs do not depend on where or in which order they execute.

    Parameters
    ----------
    studies : sequence of StudyJob
        The studies, in order (each folder at most once).
    jobs, scheduler, progress
        As for :func:`run_specs` (one progress for all the runs).
    replace : bool
        Move a folder holding another study aside instead of refusing it.
    note : callable
        Receives one line per damaged file found (default: printed on stderr).
    on_summary : callable, optional
        Called with each study's summary and config as soon as the study is finished.

    Returns
    -------
    list of StudySummary
        One per study, in order. A study's ``wall_time`` is the time from the end of the study
        before it (for the first, from the start) to its own end: the studies' times add up
        to the whole, though the workers overlap them.

    Raises
    ------
    UsageError, StudyInterruptedError, SchedulerError, InternalError
        As :func:`run_study`, for the first study not finished (the studies finished before
        are complete; every other one is left as an interrupted study is).
    """
    since = [time.perf_counter()]
    if scheduler is not None:
        check_address(scheduler)
    with watching_interrupts():
        runs: list[_StudyRun] = []
        summaries: list[StudySummary] = []
        try:
            for study in studies:
                runs.append(_StudyRun(study, replace=replace))
                runs[-1].open(note)
            owner = {id(spec): run for run in runs for spec in run.todo}

            def finish_ready() -> None:
                """Finish, in order, each study whose runs have all arrived."""
                while len(summaries) < len(runs) and runs[len(summaries)].outstanding == 0:
                    run = runs[len(summaries)]
                    summary = run.finish(since[0], jobs=jobs, scheduler=scheduler)
                    since[0] = time.perf_counter()
                    summaries.append(summary)
                    if on_summary is not None:
                        on_summary(summary, run.job.config)

            def on_result(
                spec: RunSpec, row: dict[str, Any], frame: EncodedSeries | pd.DataFrame | None
            ) -> None:
                run = owner[id(spec)]
                run.store_result(spec, row, frame)
                if run.outstanding == 0:
                    finish_ready()

            finish_ready()  # the studies with nothing to compute
            todo = [spec for run in runs for spec in run.todo]
            desc = runs[0].job.config.name if len(runs) == 1 else f"{len(runs)} studies"
            run_specs(todo, on_result, jobs=jobs, scheduler=scheduler, progress=progress, desc=desc)
            finish_ready()
            return summaries
        except BaseException as exc:
            unfinished = runs[len(summaries) :]
            errors = [run.failure(exc, first=i == 0) for i, run in enumerate(unfinished)]
            if not errors or errors[0] is None:
                raise
            error, cause = errors[0]
            raise error from cause
        finally:
            for run in runs:
                run.close()


class _StudyRun:
    """One study being run: its folder opened, its results stored, then finished or abandoned."""

    def __init__(self, job: StudyJob, *, replace: bool) -> None:
        self.job = job
        self.specs = expand_runs(job.config)
        self.store = ResultStore(job.out, job.config.name, replace=replace)
        self.todo: Sequence[RunSpec] = ()
        self.outstanding = 0
        self.done_before = 0
        self.reasons: dict[str, int] = {}
        self.notes: tuple[str, ...] = ()

    def open(self, note: Callable[[str], None]) -> None:
        """Fingerprint the runs and verify what the folder holds: :attr:`todo` is the rest."""
        self.store.expect(run_fingerprints(self.specs))
        found = self.store.verify(self.specs)
        for line in found.notes:
            note(line)
        self.todo = found.todo
        self.outstanding = len(self.todo)
        self.done_before = len(self.specs) - len(self.todo)
        self.reasons = dict(found.reasons)
        self.notes = tuple(found.notes)

    def store_result(
        self, spec: RunSpec, row: dict[str, Any], frame: EncodedSeries | pd.DataFrame | None
    ) -> None:
        """Store one finished run (the folder says ``complete: false`` from the first one)."""
        self.store.mark_incomplete(self.job.config, self.specs)
        self.store.write_run(spec, row, frame)
        self.outstanding -= 1

    def finish(self, since: float, *, jobs: int | None, scheduler: str | None) -> StudySummary:
        """Consolidate the table, write the manifest; the summary (wall time from ``since``)."""
        store, config, specs = self.store, self.job.config, self.specs
        store.mark_incomplete(config, specs)
        table = store.consolidate(specs)
        wall = time.perf_counter() - since
        summary = StudySummary(
            path=store.path,
            n_runs=len(specs),
            n_computed=len(self.todo),
            n_skipped=len(specs) - len(self.todo),
            n_failed=int((~table["success"].astype(bool)).sum()),
            n_errors=int((table["cause"] == EXCEPTION_CAUSE).sum()),
            wall_time=wall,
            table=table,
            recomputed=self.reasons,
            notes=self.notes,
            moved_aside=store.moved_aside,
        )
        companions = self.job.companions
        store.write_manifest(
            config,
            specs,
            table,
            n_computed=summary.n_computed,
            n_skipped=summary.n_skipped,
            recomputed=summary.recomputed,
            wall_time=round(wall, 3),
            jobs=(jobs or default_jobs()) if scheduler is None else None,
            scheduler=scheduler,
            **({"companions": companion_links(store.path, companions)} if companions else {}),
        )
        return summary

    def failure(
        self, exc: BaseException, *, first: bool
    ) -> tuple[BaseException, BaseException | None] | None:
        """Leave the folder as an unfinished study is left; the error to raise and its cause.

        Called in the ``except`` of ``exc``: the runs computed are flushed. None means: raise
        ``exc`` itself. The ``first`` unfinished study of the command is the one the error is
        about: only its folder gets the traceback of a bug (``error.log``), and an interrupt
        marks it ``complete: false`` as it marks a study that stored a run; a study after it
        that received no result yet is left as it was (it would have run later).
        """
        store = self.store
        if not isinstance(exc, Exception) and not isinstance(exc, KeyboardInterrupt):
            return None
        _flush_computed(store)
        if isinstance(exc, (UsageError, StudyStoppedError)):
            _discard_if_empty(store)
            return None
        if isinstance(exc, KeyboardInterrupt) or interrupt_requested():
            # also a Ctrl-C that surfaced as another exception
            started = first or self.outstanding < len(self.todo)
            todo = self.todo if started else ()
            return _interrupted(store, self.job.config, self.specs, todo, self.done_before), None
        refused = storage_error(exc) if isinstance(exc, OSError) else None
        if refused is not None:  # the disk, not a bug: no log file (it could not be written)
            return refused, exc
        path = _write_log(store.path) if first else None
        return InternalError(f"{type(exc).__name__}: {exc}", path), exc

    def close(self) -> None:
        """Release the folder."""
        self.store.close()


def _interrupted(
    store: ResultStore,
    config: StudyConfig,
    specs: Sequence[RunSpec],
    todo: Sequence[RunSpec],
    done_before: int,
) -> StudyInterruptedError:
    """End an interrupted study: the folder says ``complete: false`` if it was to change."""
    _discard_if_empty(store)
    if todo and not (store.created and store.n_written == 0):
        store.mark_incomplete(config, specs)
    return StudyInterruptedError(done_before + store.n_written, len(specs))


def _flush_computed(store: ResultStore) -> None:
    """Store the runs computed but not yet flushed before an error propagates (best effort).

    A flush that fails too (the disk full that raised the error, a second Ctrl-C) leaves
    them unstored: the resume recomputes them. The error reported is the first one.
    """
    with contextlib.suppress(Exception, KeyboardInterrupt):  # the first error is reported
        store.flush()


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
