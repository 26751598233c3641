"""One run of a study: build the controller, simulate, compute the metrics → a row.

The controller is built with the NOMINAL model (a mass mismatch changes only the true plant),
:func:`~study.sim.simulator.simulate` runs it and :func:`~study.sim.metrics.compute_metrics` gives
the row. A run that raises becomes a failed row (``cause = "exception"``), never an exception,
unless Ctrl-C was pressed: then whatever it raised is ``KeyboardInterrupt`` again
(:mod:`study.run.interrupts`), so an interrupt never becomes a row. numba compiles (or loads from
its disk cache) the simulation loop and each kernel on first call in every process; :func:`warm_up`
does it once in the parent before the worker processes are forked from it, so the workers start with
everything compiled (the local backend first compiles :func:`compile_tasks` on two processes at
once, :func:`study.run.backends.compile_in_parallel`).
"""

from __future__ import annotations

import functools
import json
import math
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any

import numpy as np
import pandas as pd

from afsmc.controller import KERNEL_SIGNATURE, Controller
from afsmc.estimates import PROBE_SIGNATURE
from afsmc.lowlevel import function_addresses
from afsmc.plants.registry import get_plant
from afsmc.registry import make_controller
from study.design.scenarios import RunSpec
from study.run.interrupts import reraise_if_interrupted
from study.sim.learning_metrics import compile_replay, learning_metrics, learning_trace
from study.sim.metrics import METRIC_COLUMNS, compute_metrics
from study.sim.result import SimulationResult
from study.sim.series import (
    EncodedSeries,
    decimation_meta,
    encode_series,
    series_frame,
    series_table,
)
from study.sim.simulator import SimulationSettings, compile_loop, simulate

__all__ = [
    "EXCEPTION_CAUSE",
    "ResultCallback",
    "build_controller",
    "clear_controllers",
    "compile_tasks",
    "default_jobs",
    "distinct_controllers",
    "execute_chunk",
    "execute_run",
    "execute_stored",
    "failed_metrics",
    "simulate_spec",
    "warm_up",
]

EXCEPTION_CAUSE = "exception"
"""``cause`` of a run whose code raised (as opposed to a plant that diverged)."""

ResultCallback = Callable[[RunSpec, dict[str, Any], "EncodedSeries | pd.DataFrame | None"], None]
"""``on_result(spec, row, timeseries)``: a finished run, its metric row and stored series."""


def default_jobs() -> int:
    """Number of CPUs this process may use.

    Returns
    -------
    int
        The CPUs of the process's affinity mask (on Linux); elsewhere ``os.cpu_count()``, or 1
        if that is unknown.
    """
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def failed_metrics(exc: BaseException) -> dict[str, Any]:
    """The metric columns of a run that raised ``exc``: NaN, success False, the message.

    Parameters
    ----------
    exc : BaseException
        What the run raised.

    Returns
    -------
    dict
        Every column of :data:`~study.sim.metrics.METRIC_COLUMNS` NaN, except ``success`` and
        ``tracked`` (False), ``cause`` (:data:`EXCEPTION_CAUSE`) and ``message`` (the
        exception's type name and message).
    """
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


_BUILT: dict[str, Controller] = {}
_MAX_BUILT = 256


def clear_controllers() -> None:
    """Forget the controllers built so far in this process (:func:`build_controller`)."""
    _BUILT.clear()


def build_controller(name: str, params: dict[str, Any]) -> Controller:
    """The controller ``name`` with ``params``, built once per process and study.

    A controller's construction is the same for every run that names it (LQR solves its
    Riccati equation, the fuzzy SMC fits its rule base): a controller whose class declares
    itself reusable (:attr:`~afsmc.controller.ControllerTags.reusable`: the project's own) is
    built once and reused; any other, and every Python controller, is built for every run.
    :func:`~study.run.backends.run_specs` clears the cache when it starts.

    Parameters
    ----------
    name : str
        The registered controller name (:func:`afsmc.registry.make_controller`).
    params : dict
        Its parameter overrides, passed as keyword arguments; with ``name`` they are the cache
        key (as sorted JSON).

    Returns
    -------
    Controller
        The controller built now, or the one built before with the same name and parameters
        (a reusable one; the cache is cleared when it holds 256).
    """
    key = json.dumps([name, params], sort_keys=True, default=str)
    controller = _BUILT.get(key)
    if controller is None:
        controller = make_controller(name, **params)
        if controller.is_reusable():  # the tag alone: no call into the controller's code
            if len(_BUILT) >= _MAX_BUILT:  # e.g. a tuning study: every trial is new
                _BUILT.clear()
            _BUILT[key] = controller
    return controller


def simulate_spec(controller: Controller, spec: RunSpec) -> SimulationResult:
    """Run ``controller`` in the scenario of ``spec``: its true plant and model, x0, settings,
    disturbance, friction, actuator, sensor and reference, as every stored run of a study is run.

    The actuator and the sensor are passed only when active (the ideal ones are the
    simulator's default path), so a simulator without these arguments runs the ideal studies.

    Parameters
    ----------
    controller : Controller
        The controller (``spec``'s own, or another one in the same scenario).
    spec : RunSpec
        The run whose scenario it is.

    Returns
    -------
    SimulationResult
    """
    scenario = spec.scenario
    extra: dict[str, Any] = {}
    if scenario.actuator.active:
        extra["actuator"] = scenario.actuator
    if scenario.sensor.active:
        extra["sensor"] = scenario.sensor
    return simulate(
        controller,
        spec.plant(),
        spec.x0(),
        settings=spec.settings(),
        disturbance=spec.disturbance(),
        reference=spec.reference,
        plant_model=spec.scenario.plant,
        meta={"run_id": spec.run_id},
        friction=scenario.friction,
        **extra,
    )


def _learning(controller: Controller, spec: RunSpec, result: SimulationResult) -> dict[str, float]:
    """The learning columns of a successful run (:mod:`study.sim.learning_metrics`)."""
    x0 = np.concatenate([np.asarray(spec.x0(), dtype=np.float64), np.zeros(4)])
    model = get_plant(get_plant(spec.scenario.plant).nominal_model)
    trace = learning_trace(
        controller,
        result,
        x0,
        spec.settings(),
        spec.plant(),
        spec.scenario.plant,
        nominal=model.packed(),
        nominal_model=model.name,
    )
    return learning_metrics(trace, spec.tail_start)


def _simulate(spec: RunSpec) -> tuple[dict[str, Any], SimulationResult | None]:
    """The run's metric row and its result (None if it raised: the row says why)."""
    try:
        controller = build_controller(spec.controller.name, spec.controller.params)
        result = simulate_spec(controller, spec)
        row = compute_metrics(result, **_metric_options(spec))
        if spec.metrics.learning and controller.estimates is not None and result.success:
            row.update(_learning(controller, spec, result))
    except Exception as exc:
        reraise_if_interrupted(exc)
        return failed_metrics(exc), None
    return {name: row[name] for name in METRIC_COLUMNS}, result


def execute_run(spec: RunSpec) -> tuple[dict[str, Any], pd.DataFrame | None]:
    """Run one spec; never raises for a failure inside the run (an interrupt is no failure).

    Parameters
    ----------
    spec : RunSpec
        The run: its controller, scenario, metric options and ``store_every``.

    Returns
    -------
    row : dict
        The metric columns (:data:`~study.sim.metrics.METRIC_COLUMNS`) of the run.
    timeseries : DataFrame or None
        The run's samples every ``spec.store_every`` (float32, ``time`` float64), or None when
        no time series is to be stored or the run raised.

    Raises
    ------
    KeyboardInterrupt
        If Ctrl-C was pressed during the run (whatever the run raised then).
    """
    row, result = _simulate(spec)
    if result is None or not spec.store_every:
        return row, None
    try:
        return row, series_frame(result, spec.store_every)
    except Exception as exc:
        reraise_if_interrupted(exc)
        return failed_metrics(exc), None


def execute_stored(spec: RunSpec) -> tuple[dict[str, Any], EncodedSeries | None]:
    """:func:`execute_run` with the time series already encoded as its file's bytes.

    The series file carries the run id and its decimation in its metadata (``afsmc.run_id``,
    ``afsmc.decimation``, :func:`study.sim.series.decimation_meta`); the process that
    stores the run only writes the bytes (:meth:`study.store.folder.ResultStore.write_run`).

    Parameters
    ----------
    spec : RunSpec
        The run: its controller, scenario, metric options and ``store_every``.

    Returns
    -------
    row : dict
        The metric columns (:data:`~study.sim.metrics.METRIC_COLUMNS`) of the run.
    timeseries : EncodedSeries or None
        The Parquet file of the run's samples every ``spec.store_every`` and its SHA-256, or
        None when no time series is to be stored or the run raised.

    Raises
    ------
    KeyboardInterrupt
        If Ctrl-C was pressed during the run (whatever the run raised then).
    """
    row, result = _simulate(spec)
    if result is None or not spec.store_every:
        return row, None
    try:
        table = series_table(result, spec.store_every)
        meta = {"afsmc.run_id": spec.run_id, **decimation_meta(spec.store_every, spec.scenario.Ts)}
        return row, encode_series(table, meta)
    except Exception as exc:
        reraise_if_interrupted(exc)
        return failed_metrics(exc), None


def execute_chunk(specs: Sequence[RunSpec]) -> list[tuple[dict[str, Any], EncodedSeries | None]]:
    """:func:`execute_stored` of each spec, in order (one task of a worker pool).

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs of the task.

    Returns
    -------
    list of tuple
        ``(row, timeseries)`` of each run, in the order of ``specs``.
    """
    return [execute_stored(spec) for spec in specs]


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
    for _, controller in _built(controllers):
        if id(controller.kernel) in kernels:
            continue
        kernels.add(id(controller.kernel))
        _quietly(functools.partial(simulate, controller, settings=settings))()
    return len(kernels)


def _built(
    controllers: Iterable[tuple[str, dict[str, Any]]],
) -> Iterator[tuple[str, Controller]]:
    """(name, controller) of each of ``controllers`` that builds (the others are reported by
    their runs)."""
    for name, params in controllers:
        try:
            controller = make_controller(name, **params)
        except Exception as exc:
            reraise_if_interrupted(exc)
            continue
        yield name, controller


def _quietly(compile_one: Callable[[], object]) -> Callable[[], None]:
    """``compile_one`` as a task that never raises (a failure is reported by the runs)."""

    def task() -> None:
        try:
            compile_one()
        except Exception as exc:
            reraise_if_interrupted(exc)

    return task


def _compile_for(function: Any, signature: Any) -> Callable[[], None]:
    """A task compiling ``function`` for ``signature`` as numba does when the loop or the
    replay receives it (:func:`~afsmc.lowlevel.function_addresses`)."""
    return _quietly(lambda: function_addresses(function, signature))


def compile_tasks(specs: Sequence[RunSpec]) -> list[Callable[[], None]]:
    """The compilations :func:`warm_up` of ``specs`` waits for, as independent tasks.

    Each task compiles one function (or loads it from numba's disk cache) and needs no other
    task done first, so they can run in any order and in different processes
    (:func:`study.run.backends.compile_in_parallel`): the simulation loop, the kernel of
    each distinct controller of ``specs`` (:func:`distinct_controllers`; a kernel shared by
    several controllers once) and, when a run asks for the learning metrics, the replay and
    the estimate probe of each controller it replays.

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs of a study.

    Returns
    -------
    list of callable
        Zero-argument tasks, the simulation loop first (the longest); none raises (a function
        that fails to compile, or a controller that fails to build, is left to the runs,
        which report the error), except ``KeyboardInterrupt`` on Ctrl-C.
    """
    replayed = {spec.controller.name for spec in specs if spec.metrics.learning}
    tasks = [_quietly(compile_loop)]
    if replayed:
        tasks.append(_quietly(compile_replay))
    compiled: set[int] = set()
    for name, controller in _built(distinct_controllers(specs)):
        needed = [(controller.kernel, KERNEL_SIGNATURE)]
        if name in replayed and controller.estimates is not None:
            needed.append((controller.estimates, PROBE_SIGNATURE))
        for function, signature in needed:
            if id(function) not in compiled:
                compiled.add(id(function))
                tasks.append(_compile_for(function, signature))
    return tasks


def distinct_controllers(specs: Sequence[RunSpec]) -> list[tuple[str, dict[str, Any]]]:
    """(name, params) of the first run of each registered controller name in ``specs``.

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs of a study.

    Returns
    -------
    list of tuple
        ``(name, params)`` per distinct controller name, in order of first appearance (what
        :func:`warm_up` takes).
    """
    seen: dict[str, tuple[str, dict[str, Any]]] = {}
    for spec in specs:
        seen.setdefault(spec.controller.name, (spec.controller.name, spec.controller.params))
    return list(seen.values())
