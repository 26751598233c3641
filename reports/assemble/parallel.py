"""Build the report's sections on every CPU: each section is a function of data already read.

The sections are independent (each draws its own figures on its own Agg canvas, statistics
are seeded per comparison), so :func:`build_sections` runs them in worker processes forked
from the caller, which inherit the data read and the modules imported, and return each
finished :class:`~reports.render.html.Section` (plain text and PNG data URIs). The result is the
same list, in the same order, as building them one after the other, whatever order they are
started in: :func:`longest_first` starts the costliest first, so that the last one to finish is
a cheap one and no process waits long at the end for another. A warning raised in a worker is
raised again in the caller, so that filters (pytest's ``error``) still apply.
:func:`build_timed_sections` also returns each builder's wall and CPU time, measured in the
process that ran it (:mod:`reports.assemble.timing`).
"""

from __future__ import annotations

import multiprocessing
import os
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

from reports.render.html import Section
from study.errors import UsageError
from study.run.execution import default_jobs

__all__ = ["BuilderTime", "build_sections", "build_timed_sections", "longest_first", "report_jobs"]

SectionBuilder = Callable[[], Section]
_BUILDERS: Sequence[SectionBuilder] = ()  # set before the fork; the workers inherit it

_Caught = list[tuple[str, type[Warning], str, int]]


@dataclass(frozen=True)
class BuilderTime:
    """What one builder cost, measured in the process that ran it.

    Attributes
    ----------
    wall_s : float
        Elapsed time, s.
    cpu_s : float
        CPU time (:func:`time.process_time` of that process), s.
    start : float
        :func:`time.perf_counter` when it started (one clock for every process of the machine).
    pid : int
        The process that ran it.
    """

    wall_s: float
    cpu_s: float
    start: float
    pid: int


def longest_first(costs: Sequence[float]) -> list[int]:
    """The indices of ``costs``, costliest first (ties in their given order).

    Parameters
    ----------
    costs : sequence of float
        Each builder's expected cost (any unit).

    Returns
    -------
    list of int
        The order to start the builders in: with each process taking the next builder as it
        frees up, the longest ones are spread over the processes first and the short ones
        fill in the gaps (longest processing time first).
    """
    return sorted(range(len(costs)), key=lambda i: (-costs[i], i))


def report_jobs() -> int:
    """CPUs this process may use (``AFSMC_STUDY_REPORT_JOBS`` overrides).

    Returns
    -------
    int
        The whole number ``AFSMC_STUDY_REPORT_JOBS`` gives (at least 1) when it is set and not
        empty, otherwise the CPUs this process may use
        (:func:`study.run.execution.default_jobs`).

    Raises
    ------
    UsageError
        If ``AFSMC_STUDY_REPORT_JOBS`` is not a whole number.
    """
    chosen = os.environ.get("AFSMC_STUDY_REPORT_JOBS")
    if chosen:
        try:
            return max(1, int(chosen))
        except ValueError:
            raise UsageError(
                f"AFSMC_STUDY_REPORT_JOBS: got {chosen!r}, expected a whole number of processes"
            ) from None
    return default_jobs()


def _ignore(index: int) -> None:
    """No progress wanted."""


def _timed(builder: SectionBuilder) -> tuple[Section, BuilderTime]:
    start, cpu = time.perf_counter(), time.process_time()
    section = builder()
    wall = time.perf_counter() - start
    return section, BuilderTime(wall, time.process_time() - cpu, start, os.getpid())


def _build(index: int) -> tuple[Section, BuilderTime, _Caught]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        section, spent = _timed(_BUILDERS[index])
    found = [(str(w.message), w.category, w.filename, w.lineno) for w in caught]
    return section, spent, found


def build_sections(
    builders: Sequence[SectionBuilder],
    jobs: int | None = None,
    done: Callable[[int], None] | None = None,
    order: Sequence[int] | None = None,
) -> list[Section]:
    """Every section of ``builders``, in order, built by up to ``jobs`` processes.

    Parameters
    ----------
    builders : sequence of callable
        Each returns one section (called once, in a forked worker when ``jobs`` > 1).
    jobs : int, optional
        Processes (default :func:`report_jobs`); 1 builds everything in this process.
    done : callable, optional
        Called in this process with a builder's index as soon as its section is built (in
        the order they finish): the report's progress.
    order : sequence of int, optional
        The order to start the builders in (a permutation of their indices, e.g.
        :func:`longest_first`); default as given. The result's order does not depend on it.

    Returns
    -------
    list of Section
        ``[builder() for builder in builders]``.

    Raises
    ------
    Exception
        Whatever a builder raises.
    ValueError
        If ``order`` is not a permutation of the builders' indices.
    """
    sections, _ = build_timed_sections(builders, jobs, done, order)
    return sections


def build_timed_sections(
    builders: Sequence[SectionBuilder],
    jobs: int | None = None,
    done: Callable[[int], None] | None = None,
    order: Sequence[int] | None = None,
) -> tuple[list[Section], list[BuilderTime]]:
    """:func:`build_sections`, and what each builder cost.

    Parameters
    ----------
    builders, jobs, done, order
        See :func:`build_sections`.

    Returns
    -------
    sections : list of Section
        ``[builder() for builder in builders]``.
    times : list of BuilderTime
        One per builder, in the same order.

    Raises
    ------
    Exception
        Whatever a builder raises.
    ValueError
        If ``order`` is not a permutation of the builders' indices.
    """
    global _BUILDERS
    started = list(range(len(builders))) if order is None else [int(i) for i in order]
    if sorted(started) != list(range(len(builders))):
        raise ValueError(
            f"order: got {list(order or [])}, expected a permutation of 0..{len(builders) - 1}"
        )
    jobs = report_jobs() if jobs is None else jobs
    jobs = min(jobs, len(builders))
    try:
        context = multiprocessing.get_context("fork")
    except ValueError:  # pragma: no cover - no fork on this platform
        jobs = 1
    finished = done if done is not None else _ignore
    if jobs <= 1:
        serial: dict[int, tuple[Section, BuilderTime]] = {}
        for index in started:
            serial[index] = _timed(builders[index])
            finished(index)
        return [serial[i][0] for i in range(len(builders))], [
            serial[i][1] for i in range(len(builders))
        ]
    _BUILDERS = builders
    try:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
            futures = {pool.submit(_build, index): index for index in started}
            for future in as_completed(futures):
                future.result()  # a builder's exception, as soon as it is raised
                finished(futures[future])
            by_index = {index: future.result() for future, index in futures.items()}
    finally:
        _BUILDERS = ()
    sections, times = [], []
    for index in range(len(builders)):
        section, spent, caught = by_index[index]
        for message, category, filename, lineno in caught:
            warnings.warn_explicit(message, category, filename, lineno)
        sections.append(section)
        times.append(spent)
    return sections, times
