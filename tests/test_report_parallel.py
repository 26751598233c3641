"""reports.assemble.parallel: sections built in forked workers are the sections built in order."""

from __future__ import annotations

import warnings

import pytest

from reports.assemble.parallel import build_sections, report_jobs
from reports.render.html import Section
from study.errors import UsageError


def _builders() -> list:
    def make(i: int):
        def build() -> Section:
            if i == 2:
                warnings.warn(f"section {i} says so", UserWarning, stacklevel=1)
            return Section(f"s{i}", f"Section {i}")

        return build

    return [make(i) for i in range(5)]


def test_forked_sections_equal_the_serial_ones_and_keep_their_warnings() -> None:
    with pytest.warns(UserWarning, match="section 2 says so"):
        serial = build_sections(_builders(), jobs=1)
    with pytest.warns(UserWarning, match="section 2 says so"):
        forked = build_sections(_builders(), jobs=2)
    assert [(s.key, s.title) for s in forked] == [(s.key, s.title) for s in serial]
    assert [s.key for s in forked] == ["s0", "s1", "s2", "s3", "s4"]


def test_a_builder_that_raises_raises_in_the_caller() -> None:
    def broken() -> Section:
        raise RuntimeError("no data for this section")

    with pytest.raises(RuntimeError, match="no data for this section"):
        build_sections([*_builders()[:2], broken], jobs=2)


def test_report_jobs_reads_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AFSMC_STUDY_REPORT_JOBS", "3")
    assert report_jobs() == 3
    monkeypatch.setenv("AFSMC_STUDY_REPORT_JOBS", "0")
    assert report_jobs() == 1
    monkeypatch.setenv("AFSMC_STUDY_REPORT_JOBS", "two")
    with pytest.raises(UsageError, match="AFSMC_STUDY_REPORT_JOBS: got 'two', expected a whole"):
        report_jobs()
