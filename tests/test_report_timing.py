"""reports.assemble.timing and the order of the parallel build: what the report's build cost.

The record of a real build is checked in tests/test_report_scope.py (every section present,
the stages adding up to the total); here its parts: the clock, the file, the schedule.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from reports.assemble.parallel import build_sections, build_timed_sections, longest_first
from reports.assemble.timing import (
    TIMING_FILE,
    TYPICAL_CPU_S,
    ReportTiming,
    SectionTime,
    StageClock,
    StageTime,
    expected_costs,
    read_timing,
    slowest_text,
)
from reports.render.html import Section


def test_the_laps_of_the_clock_add_up_to_its_elapsed_time() -> None:
    clock = StageClock()
    sum(range(200_000))
    clock.lap("read")
    sum(range(100_000))
    clock.lap("sections")
    total = clock.elapsed()
    first, second = clock.stages
    assert (first.stage, second.stage) == ("read", "sections")
    assert first.start_s == 0.0
    assert second.start_s == pytest.approx(first.wall_s)
    assert first.wall_s + second.wall_s <= total
    assert first.cpu_s > 0
    assert second.cpu_s >= 0


def _timing() -> ReportTiming:
    return ReportTiming(
        jobs=2,
        total_s=3.0,
        stages=[StageTime("read", 0.5, 0.4), StageTime("sections", 2.5, 0.1, 0.5)],
        sections=[
            SectionTime("verdict", "Verdict", 2.0, 1.9, worker=1),
            SectionTime("realism", "Under real conditions", 2.4, 2.3, worker=2, start_s=0.1),
        ],
        pages=7,
    )


def test_the_record_reads_back_as_it_was_written(tmp_path: Path) -> None:
    written = _timing().write(tmp_path)
    assert written == tmp_path / TIMING_FILE
    assert json.loads(written.read_text(encoding="utf-8"))["version"] == 1
    assert read_timing(tmp_path) == _timing()
    assert _timing().stage("sections").wall_s == 2.5
    with pytest.raises(KeyError, match="stage: got 'pdf', expected one of read, sections"):
        _timing().stage("pdf")


@pytest.mark.parametrize(
    "text", ["", "not json", "[]", '{"jobs": 2}', '{"jobs": 2, "total_s": 1, "stages": [1]}']
)
def test_a_missing_or_damaged_record_is_ignored(tmp_path: Path, text: str) -> None:
    assert read_timing(tmp_path) is None  # no file
    (tmp_path / TIMING_FILE).write_text(text, encoding="utf-8")
    assert read_timing(tmp_path) is None


def test_the_costs_come_from_the_last_build_else_the_typical_ones() -> None:
    keys = ["verdict", "realism", "roa", "model"]
    assert expected_costs(keys, _timing()) == [1.9, 2.3, TYPICAL_CPU_S["roa"], 0.1]
    assert expected_costs(keys, None)[:3] == [TYPICAL_CPU_S[k] for k in keys[:3]]


def test_longest_first_orders_by_cost_keeping_ties_in_order() -> None:
    assert longest_first([1.0, 3.0, 2.0, 3.0]) == [1, 3, 2, 0]
    assert longest_first([]) == []


def test_the_builders_start_in_the_order_given_and_return_in_theirs() -> None:
    calls: list[int] = []

    def make(i: int):
        def build() -> Section:
            calls.append(i)
            return Section(f"s{i}", f"Section {i}")

        return build

    builders = [make(i) for i in range(4)]
    sections = build_sections(builders, jobs=1, order=[2, 0, 3, 1])
    assert calls == [2, 0, 3, 1]
    assert [s.key for s in sections] == ["s0", "s1", "s2", "s3"]
    forked, times = build_timed_sections(builders, jobs=2, order=[3, 2, 1, 0])
    assert [s.key for s in forked] == ["s0", "s1", "s2", "s3"]
    assert len(times) == 4
    assert all(t.wall_s >= 0 and t.cpu_s >= 0 for t in times)
    with pytest.raises(ValueError, match=r"order: got \[0, 0, 1, 2\], expected a permutation"):
        build_sections(builders, jobs=1, order=[0, 0, 1, 2])


def test_the_summary_line_names_the_slowest_sections_and_every_stage() -> None:
    text = slowest_text(_timing(), count=1)
    assert text == (
        "read 0.5 s; sections 2.5 s on 2 processes (slowest: realism 2.4 s); total 3.0 s"
    )
