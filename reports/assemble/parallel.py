"""Build the report's sections on every CPU: each section is a function of data already read.

The sections are independent (each draws its own figures on its own Agg canvas, statistics
are seeded per comparison), so :func:`build_sections` runs them in worker processes forked
from the caller, which inherit the data read and the modules imported, and return each
finished :class:`~reports.render.html.Section` (plain text and PNG data URIs). The result is the
same list, in the same order, as building them one after the other. A warning raised in a
worker is raised again in the caller, so that filters (pytest's ``error``) still apply.
"""

from __future__ import annotations

import multiprocessing
import os
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed

from reports.render.html import Section
from study.errors import UsageError
from study.run.execution import default_jobs

__all__ = ["build_sections", "report_jobs"]

SectionBuilder = Callable[[], Section]
_BUILDERS: Sequence[SectionBuilder] = ()  # set before the fork; the workers inherit it

_Caught = list[tuple[str, type[Warning], str, int]]


def report_jobs() -> int:
    """CPUs this process may use (``AFSMC_STUDY_REPORT_JOBS`` overrides).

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


def _build(index: int) -> tuple[Section, _Caught]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        section = _BUILDERS[index]()
    found = [(str(w.message), w.category, w.filename, w.lineno) for w in caught]
    return section, found


def build_sections(
    builders: Sequence[SectionBuilder],
    jobs: int | None = None,
    done: Callable[[int], None] | None = None,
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

    Returns
    -------
    list of Section
        ``[builder() for builder in builders]``.

    Raises
    ------
    Exception
        Whatever a builder raises.
    """
    global _BUILDERS
    jobs = report_jobs() if jobs is None else jobs
    jobs = min(jobs, len(builders))
    try:
        context = multiprocessing.get_context("fork")
    except ValueError:  # pragma: no cover - no fork on this platform
        jobs = 1
    finished = done if done is not None else _ignore
    if jobs <= 1:
        serial = []
        for index, builder in enumerate(builders):
            serial.append(builder())
            finished(index)
        return serial
    _BUILDERS = builders
    try:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
            futures = {pool.submit(_build, index): index for index in range(len(builders))}
            for future in as_completed(futures):
                future.result()  # a builder's exception, as soon as it is raised
                finished(futures[future])
            built = [future.result() for future in futures]
    finally:
        _BUILDERS = ()
    sections = []
    for section, caught in built:
        for message, category, filename, lineno in caught:
            warnings.warn_explicit(message, category, filename, lineno)
        sections.append(section)
    return sections
