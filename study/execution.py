"""One run of a study: build the controller, simulate, compute the metrics → a row.

The controller is built with the NOMINAL model (a mass mismatch changes only the true
plant), :func:`~study.simulator.simulate` runs it and :func:`~study.metrics.compute_metrics`
gives the row. A run that raises becomes a failed row (``cause = "exception"``), never an
exception. numba compiles (or loads from its disk cache) the simulation loop and each kernel
on first call in every process; :func:`warm_up` does it once in the parent before the worker
processes are forked from it, so the workers start with everything compiled.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from afsmc.registry import make_controller
from study.metrics import METRIC_COLUMNS, compute_metrics
from study.scenarios import RunSpec
from study.simulator import SimulationSettings, simulate

__all__ = [
    "EXCEPTION_CAUSE",
    "ResultCallback",
    "default_jobs",
    "distinct_controllers",
    "execute_run",
    "failed_metrics",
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
    row.update(
        success=False, tracked=False, cause=EXCEPTION_CAUSE, message=f"{type(exc).__name__}: {exc}"
    )
    return row


def _metric_options(spec: RunSpec) -> dict[str, float]:
    options = {
        "tail_start": spec.tail_start,
        "settle_band": spec.metrics.settle_band,
        "chatter_cutoff_hz": spec.metrics.chatter_cutoff_hz,
        "track_band": spec.metrics.track_band,
    }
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
        result = simulate(
            controller,
            spec.plant(),
            spec.x0(),
            settings=spec.settings(),
            disturbance=spec.disturbance(),
            reference=spec.reference,
            plant_model=spec.scenario.plant,
            meta={"run_id": spec.run_id},
        )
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


def distinct_controllers(specs: Sequence[RunSpec]) -> list[tuple[str, dict[str, Any]]]:
    """(name, params) of the first run of each registered controller name in ``specs``."""
    seen: dict[str, tuple[str, dict[str, Any]]] = {}
    for spec in specs:
        seen.setdefault(spec.controller.name, (spec.controller.name, spec.controller.params))
    return list(seen.values())
