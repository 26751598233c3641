"""The robustness–effort frontier: per-gain points, family summaries, sentences, figures."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from reports.data.manifest import AxisRecord, ControllerRecord, StudyRecord
from reports.render.tables import format_number
from reports.sections.frontier import (
    EFFORT_METRICS,
    POINT_COLUMNS,
    frontier_figures,
    frontier_points,
    frontier_sentences,
    frontier_table,
    summarise_families,
)
from study.config.study_config import load_config


def _record(controllers: list[ControllerRecord]) -> StudyRecord:
    axis = AxisRecord("scenario", ("scenario_id",), [], [])
    return StudyRecord(tuple(controllers), {"scenario": axis}, {})


def _entry(label: str, name: str, family: str, swept: str, value: float) -> ControllerRecord:
    return ControllerRecord(
        label=label,
        name=name,
        overrides={swept: value},
        parameters={"name": name, swept: value},
        family=family,
        swept=(swept,),
    )


def _runs(label: str, held: int, n: int, rms: float, tv: float, peak: float) -> list[dict]:
    rows = []
    for i in range(n):
        ok = i < held
        rows.append(
            {
                "controller": label,
                "scenario_id": i,
                "success": ok,
                "rms_tail": rms * (1 + 0.01 * i) if ok else math.nan,
                "u_tv": tv if ok else math.nan,
                "u_peak": peak if ok else math.nan,
                "u_energy": 2 * tv if ok else math.nan,
            }
        )
    return rows


@pytest.fixture
def study() -> tuple[pd.DataFrame, StudyRecord, StudyRecord]:
    """Two families of three gains on 10 scenarios, and a main study running two points."""
    controllers = [
        _entry("a K=1", "ctl-a", "A", "K", 1.0),
        _entry("a K=4", "ctl-a", "A", "K", 4.0),
        _entry("a K=2", "ctl-a", "A", "K", 2.0),  # out of order: points sort by the value
        _entry("b g=1", "ctl-b", "B", "g", 1.0),
        _entry("b g=2", "ctl-b", "B", "g", 2.0),
        _entry("b g=3", "ctl-b", "B", "g", 3.0),
    ]
    rows = (
        _runs("a K=1", 6, 10, 1e-2, 100.0, 10.0)  # the reference: the main study's first
        + _runs("a K=2", 9, 10, 8e-3, 150.0, 14.0)
        + _runs("a K=4", 10, 10, 5e-3, 300.0, 30.0)
        + _runs("b g=1", 7, 10, 4e-3, 90.0, 9.0)  # within the reference's effort, better
        + _runs("b g=2", 10, 10, 2e-3, 200.0, 12.0)
        + _runs("b g=3", 10, 10, 1e-3, 250.0, 20.0)
    )
    main = _record(
        [
            ControllerRecord("paper-a", "ctl-a", {}, {"name": "paper-a", "K": 1.0}),
            ControllerRecord("bundled-b", "ctl-b", {}, {"name": "bundled-b", "g": 3.0}),
        ]
    )
    return pd.DataFrame(rows), _record(controllers), main


def test_points_count_successes_and_take_medians_over_successful_runs(study) -> None:
    metrics, record, main = study
    points = frontier_points(metrics, record, main)
    assert list(points["label"]) == ["a K=1", "a K=2", "a K=4", "b g=1", "b g=2", "b g=3"]
    first = points.iloc[0]
    assert (first["successes"], first["n"]) == (6, 10)
    assert first["rms_tail"] == pytest.approx(np.median(1e-2 * (1 + 0.01 * np.arange(6))))
    assert first["success_low"] < 0.6 < first["success_high"]
    assert list(points["default_label"]) == ["paper-a", "", "", "", "", "bundled-b"]
    assert list(points["reference"]) == [True, False, False, False, False, False]


def test_family_summary_picks_least_effort_that_holds_all_and_best_within_reference(
    study,
) -> None:
    metrics, record, main = study
    summaries = {s.family: s for s in summarise_families(frontier_points(metrics, record, main))}
    assert summaries["A"].holds_all is not None
    assert summaries["A"].holds_all["label"] == "a K=4"
    assert summaries["B"].holds_all is not None
    assert summaries["B"].holds_all["label"] == "b g=2"  # less TV(u) than g=3, both hold all
    assert summaries["B"].within_reference is not None
    assert summaries["B"].within_reference["label"] == "b g=1"
    assert summaries["A"].within_reference is not None
    assert summaries["A"].within_reference["label"] == "a K=1"


def test_a_family_that_never_holds_everything_is_said_so(study) -> None:
    metrics, record, main = study
    metrics = metrics[~((metrics["controller"] == "a K=4") & (metrics["scenario_id"] == 9))]
    metrics = pd.concat([metrics, pd.DataFrame(_runs("a K=4", 9, 10, 5e-3, 300.0, 30.0)).iloc[9:]])
    points = frontier_points(metrics, record, main)
    text = " ".join(frontier_sentences(points))
    assert "At no swept gain holding all 10: A." in text
    assert frontier_table(points).rows[0][2] == "none (at most 9/10)"


def test_sentences_come_from_the_numbers(study) -> None:
    metrics, record, main = study
    sentences = frontier_sentences(frontier_points(metrics, record, main))
    assert sentences[0].startswith("Holding all 10 scenarios, by least effort: B from g = 2")
    within = next(s for s in sentences if s.startswith("Within the effort of a K=1"))
    # paired on the 6 scenarios the reference held: B's medians over those six, not its seven
    ratio = np.median(4e-3 * (1 + 0.01 * np.arange(6))) / np.median(
        1e-2 * (1 + 0.01 * np.arange(6))
    )
    assert f"({format_number(ratio)}×)" in within
    assert "paired on the 6 of 10 scenarios it held" in within
    assert "the best tracker is B at g = 1" in within


def test_one_figure_per_effort_measure(study) -> None:
    metrics, record, main = study
    figures = frontier_figures(frontier_points(metrics, record, main))
    assert [f.key for f in figures] == [f"fig-frontier-{m}" for m in EFFORT_METRICS]


def test_without_a_main_study_nothing_is_marked_and_no_reference(study) -> None:
    metrics, record, _ = study
    points = frontier_points(metrics, record)
    assert not points["reference"].any()
    assert (points["default_label"] == "").all()
    assert frontier_table(points).rows[0][-3] == "no reference"


def test_the_bundled_frontier_sweeps_every_default_study_point() -> None:
    """Each controller of the default study is one point of a frontier family, so that the
    report can mark the paper's and the bundled gains on their lines."""
    default, frontier = load_config("default"), load_config("frontier")
    families = {c.family for c in frontier.controllers}
    assert len(families) >= 9
    assert {c.name for c in default.controllers} <= {c.name for c in frontier.controllers}
    learning = [c for c in frontier.controllers if c.family == "afsmc-cl (hitting gain K)"]
    assert [c.name for c in learning] == ["afsmc-cl"] * 5  # as many points as afsmc's f_max
    assert sorted(c.params["K"] for c in learning) == [2.5, 5.0, 10.0, 20.0, 40.0]
    assert all(c.swept for c in frontier.controllers)
    from afsmc.registry import make_controller

    built = {
        (c.name, json.dumps(make_controller(c.name, **c.params).describe(), sort_keys=True))
        for c in frontier.controllers
    }
    for c in default.controllers:
        key = json.dumps(make_controller(c.name, **c.params).describe(), sort_keys=True)
        assert (c.name, key) in built, f"{c.label} is on no frontier"


def test_a_point_that_falls_where_the_reference_held_is_not_within_its_effort(study) -> None:
    """Paired on the reference's held scenarios: a cheap point that falls in one of them is
    not compared at all (its medians over its own successes would flatter it)."""
    metrics, record, main = study
    cheap = (metrics["controller"] == "b g=1") & (metrics["scenario_id"] == 0)
    metrics = metrics.copy()
    metrics.loc[cheap, ["success", "rms_tail", "u_tv", "u_peak", "u_energy"]] = [
        False,
        math.nan,
        math.nan,
        math.nan,
        math.nan,
    ]
    points = frontier_points(metrics, record, main)
    row = points[points["label"] == "b g=1"].iloc[0]
    assert not row["held_reference"]
    summaries = {s.family: s for s in summarise_families(points)}
    assert summaries["B"].within_reference is None


def test_the_points_have_the_documented_columns_and_an_empty_study_draws_nothing(study) -> None:
    metrics, record, main = study
    assert list(frontier_points(metrics, record, main).columns) == list(POINT_COLUMNS)
    assert {"units", "held_reference", "paired_rms_tail", "paired_u_tv"} <= set(POINT_COLUMNS)
    none = frontier_points(metrics.assign(controller="not on a frontier"), record, main)
    assert none.empty
    assert list(none.columns) == list(POINT_COLUMNS)
    assert none["reference"].dtype == bool
    for points in (none, pd.DataFrame()):
        table = frontier_table(points)
        assert table.rows == []
        assert "no reference point" in (table.note or "")
        assert frontier_figures(points) == []
        assert frontier_sentences(points) == []
        assert summarise_families(none) == []
