"""What the report's build cost, stage by stage: ``report-timing.json`` beside ``report.html``.

:func:`reports.assemble.report.build_report` measures each stage of the build — reading the
folders, the sections (each one's wall and CPU time, in the process that built it), the HTML,
the PDF's layout and its writing — and writes them as a :class:`ReportTiming` in
``report-timing.json`` (:data:`TIMING_FILE`) in the results folder, so that a section whose cost
grows shows in the record of every build, not only when someone profiles it. The stages follow
one another: their wall times add up to the build's :attr:`ReportTiming.total_s`. The sections
run side by side in worker processes (:mod:`reports.assemble.parallel`), so their times add up
to more than the stage "sections"; each one's ``worker`` and ``start_s`` say where and when it
ran.

The next build of the same folder reads the record back (:func:`expected_costs`) to start the
costliest sections first (:func:`reports.assemble.parallel.longest_first`); a folder without
one is scheduled by :data:`TYPICAL_CPU_S`.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from study.store.folder import write_bytes_atomic

__all__ = [
    "STAGES",
    "TIMING_FILE",
    "TYPICAL_CPU_S",
    "ReportTiming",
    "SectionTime",
    "StageClock",
    "StageTime",
    "expected_costs",
    "read_timing",
    "slowest_text",
]

TIMING_FILE = "report-timing.json"
"""The record's name, beside report.html."""

STAGES = ("read", "sections", "html", "pdf-layout", "pdf-write")
"""The build's stages, in order: read the folders (and the nominal time series), build the
sections, render and write report.html, lay out the PDF, write report.pdf."""

TYPICAL_CPU_S: Mapping[str, float] = {
    "realism": 3.0,
    "roa": 3.0,
    "arm": 2.6,
    "paper-figures": 2.4,
    "heatmaps": 2.4,
    "verdict": 2.2,
    "frontier": 1.7,
    "learning": 1.5,
    "arm-frontier": 1.4,
    "chattering": 1.3,
    "super-twisting": 1.0,
    "comparison": 0.8,
    "montecarlo": 0.8,
    "adaptation": 0.7,
}
"""CPU seconds each section of the main job's report typically takes (measured on a 2-core
machine), used to order the sections when the folder holds no earlier record; a section not
named here is taken as cheap (0.1 s)."""

_CHEAP_S = 0.1


@dataclass(frozen=True)
class StageTime:
    """One stage of the build.

    Attributes
    ----------
    stage : str
        One of :data:`STAGES`.
    wall_s : float
        Elapsed time, s.
    cpu_s : float
        CPU time of the building process, s (the sections' own CPU time is in
        :class:`SectionTime`; the building process only waits for them).
    start_s : float
        When it began, s after the build began.
    """

    stage: str
    wall_s: float
    cpu_s: float
    start_s: float = 0.0


@dataclass(frozen=True)
class SectionTime:
    """One section's build.

    Attributes
    ----------
    key : str
        The section's anchor id (:data:`reports.assemble.report.SECTION_KEYS`).
    title : str
        Its heading.
    wall_s : float
        Elapsed time of its builder, s.
    cpu_s : float
        CPU time of its builder, s.
    worker : int
        Which process built it: 0 the building process itself (one job), 1, 2, ... the worker
        processes, numbered in the report's order of the first section each built.
    start_s : float
        When it started, s after the stage "sections" began.
    """

    key: str
    title: str
    wall_s: float
    cpu_s: float
    worker: int = 0
    start_s: float = 0.0


@dataclass
class ReportTiming:
    """The cost of one report build (``report-timing.json``).

    Attributes
    ----------
    jobs : int
        Processes that built the sections.
    total_s : float
        Wall time of the whole build, s (the stages add up to it).
    stages : list of StageTime
        In the order of :data:`STAGES`.
    sections : list of SectionTime
        In the report's order (the "about" section, built with the plan, is not among them).
    pages : int
        Pages of report.pdf.
    """

    jobs: int
    total_s: float = 0.0
    stages: list[StageTime] = field(default_factory=list)
    sections: list[SectionTime] = field(default_factory=list)
    pages: int = 0

    def stage(self, name: str) -> StageTime:
        """The stage called ``name``.

        Raises
        ------
        KeyError
            If the record has no such stage.
        """
        for stage in self.stages:
            if stage.stage == name:
                return stage
        raise KeyError(f"stage: got {name!r}, expected one of {', '.join(STAGES)}")

    def to_json(self) -> str:
        """The record as JSON text (2-space indented, times in s to the millisecond)."""
        data = asdict(self)
        data = _rounded(data)
        return json.dumps({"version": 1, **data}, indent=2, ensure_ascii=False) + "\n"

    def write(self, folder: str | Path) -> Path:
        """Write :data:`TIMING_FILE` in ``folder``; return its path."""
        path = Path(folder) / TIMING_FILE
        write_bytes_atomic(path, self.to_json().encode("utf-8"))
        return path


class StageClock:
    """Times stages that follow one another: each :meth:`lap` ends one and starts the next.

    The stages so timed add up to the time since the clock was made (:meth:`elapsed`), wall
    and CPU time alike.
    """

    def __init__(self) -> None:
        self._start = time.perf_counter()
        self._wall = self._start
        self._cpu = time.process_time()
        self.stages: list[StageTime] = []

    def lap(self, stage: str) -> StageTime:
        """End the stage called ``stage`` now; return its time (also kept in :attr:`stages`)."""
        wall, cpu = time.perf_counter(), time.process_time()
        timed = StageTime(stage, wall - self._wall, cpu - self._cpu, self._wall - self._start)
        self._wall, self._cpu = wall, cpu
        self.stages.append(timed)
        return timed

    def elapsed(self) -> float:
        """Wall time since the clock was made, s."""
        return time.perf_counter() - self._start

    def since_start(self, moment: float) -> float:
        """``moment`` (a :func:`time.perf_counter` reading) as s after the clock was made."""
        return moment - self._start


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return round(value, 3)
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    return value


def read_timing(folder: str | Path) -> ReportTiming | None:
    """The record of ``folder``'s last build (None when there is none or it cannot be read).

    Parameters
    ----------
    folder : str or Path
        A results folder.

    Returns
    -------
    ReportTiming or None
        None for a missing file, a file that is not JSON, or one whose entries are not those
        of :class:`ReportTiming`: the record only orders the next build's work, so a damaged
        one is ignored, never an error.
    """
    path = Path(folder) / TIMING_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        data.pop("version", None)
        return ReportTiming(
            jobs=int(data["jobs"]),
            total_s=float(data["total_s"]),
            stages=[StageTime(**stage) for stage in data["stages"]],
            sections=[SectionTime(**section) for section in data["sections"]],
            pages=int(data.get("pages", 0)),
        )
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return None


def expected_costs(keys: Sequence[str], previous: ReportTiming | None) -> list[float]:
    """What each section of ``keys`` is expected to cost, CPU s, to schedule the build.

    Parameters
    ----------
    keys : sequence of str
        Section keys.
    previous : ReportTiming or None
        The folder's last record (:func:`read_timing`): a section it holds costs what it
        cost then.

    Returns
    -------
    list of float
        One per key: the previous record's CPU time, else :data:`TYPICAL_CPU_S`, else 0.1 s.
    """
    measured = {s.key: s.cpu_s for s in previous.sections} if previous is not None else {}
    costs = []
    for key in keys:
        cost = measured.get(key, TYPICAL_CPU_S.get(key, _CHEAP_S))
        costs.append(float(cost) if math.isfinite(cost) and cost >= 0 else _CHEAP_S)
    return costs


def slowest_text(timing: ReportTiming, count: int = 4) -> str:
    """The costliest sections of ``timing`` and the stages, as one line of progress.

    Parameters
    ----------
    timing : ReportTiming
        A finished build's record.
    count : int
        How many sections to name.

    Returns
    -------
    str
        ``"sections 14.2 s on 2 processes (slowest: realism 3.1 s, ...); html 0.3 s; ..."``.
    """
    ranked = sorted(timing.sections, key=lambda s: s.wall_s, reverse=True)[:count]
    slowest = ", ".join(f"{s.key} {s.wall_s:.1f} s" for s in ranked)
    parts = []
    for stage in timing.stages:
        text = f"{stage.stage} {stage.wall_s:.1f} s"
        if stage.stage == "sections":
            plural = "es" if timing.jobs > 1 else ""
            text += f" on {timing.jobs} process{plural}"
            if slowest:
                text += f" (slowest: {slowest})"
        parts.append(text)
    return f"{'; '.join(parts)}; total {timing.total_s:.1f} s"
