"""Run a study into its results folder: what is stored and current is reused, the rest runs.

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
    "StudySummary",
    "default_jobs",
    "execute_run",
    "failed_metrics",
    "run_fingerprints",
    "run_specs",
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
        this study reads those folders and no others (the main job links its five).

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
    with watching_interrupts():
        return _run_study(
            config,
            out,
            jobs=jobs,
            scheduler=scheduler,
            progress=progress,
            replace=replace,
            note=note,
            companions=companions,
        )


def _run_study(
    config: StudyConfig,
    out: str | Path,
    *,
    jobs: int | None,
    scheduler: str | None,
    progress: bool,
    replace: bool,
    note: Callable[[str], None],
    companions: Mapping[str, str | Path] | None,
) -> StudySummary:
    """:func:`run_study` while SIGINT is watched.

    The watch is :func:`~study.run.interrupts.watching_interrupts`.
    """
    start = time.perf_counter()
    specs = expand_runs(config)
    if scheduler is not None:
        check_address(scheduler)
    store = ResultStore(out, config.name, replace=replace)
    done_before = 0
    todo: Sequence[RunSpec] = ()
    try:
        store.expect(run_fingerprints(specs))
        found = store.verify(specs)
        for line in found.notes:
            note(line)
        todo = found.todo
        done_before = len(specs) - len(todo)

        def on_result(
            spec: RunSpec, row: dict[str, Any], frame: EncodedSeries | pd.DataFrame | None
        ) -> None:
            store.mark_incomplete(config, specs)
            store.write_run(spec, row, frame)

        run_specs(
            todo, on_result, jobs=jobs, scheduler=scheduler, progress=progress, desc=config.name
        )
        store.mark_incomplete(config, specs)
        table = store.consolidate(specs)
        wall = time.perf_counter() - start
        summary = StudySummary(
            path=store.path,
            n_runs=len(specs),
            n_computed=len(todo),
            n_skipped=len(specs) - len(todo),
            n_failed=int((~table["success"].astype(bool)).sum()),
            n_errors=int((table["cause"] == EXCEPTION_CAUSE).sum()),
            wall_time=wall,
            table=table,
            recomputed=dict(found.reasons),
            notes=tuple(found.notes),
            moved_aside=store.moved_aside,
        )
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
    except KeyboardInterrupt:
        _flush_computed(store)
        raise _interrupted(store, config, specs, todo, done_before) from None
    except (UsageError, StudyStoppedError):
        _flush_computed(store)
        _discard_if_empty(store)
        raise
    except Exception as exc:
        _flush_computed(store)
        if interrupt_requested():  # Ctrl-C that surfaced as another exception
            raise _interrupted(store, config, specs, todo, done_before) from None
        refused = storage_error(exc) if isinstance(exc, OSError) else None
        if refused is not None:  # the disk, not a bug: no log file (it could not be written)
            raise refused from exc
        log = _write_log(store.path)
        raise InternalError(f"{type(exc).__name__}: {exc}", log) from exc
    finally:
        store.close()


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
