"""The arm's frontier study: its sweeps, per-output gains swept as pairs, a second frontier."""

from __future__ import annotations

import json

import pandas as pd

from afsmc.registry import make_controller
from reports.data.manifest import AxisRecord, ControllerRecord, StudyRecord
from reports.sections.frontier import frontier_figures, frontier_points, frontier_table
from study.config.study_config import load_config


def _built(name: str, params: dict) -> str:
    described = dict(make_controller(name, **params).describe())
    described.pop("name", None)
    return json.dumps(described, sort_keys=True, default=str)


def test_every_arm_study_controller_is_a_point_of_an_arm_frontier_family() -> None:
    """The report marks each arm-study gain on its family's line: the parameters as built of
    every arm controller (but the adaptation-off twin, no family) are one sweep point's."""
    arm, fronts = load_config("arm"), load_config("arm-frontier")
    points = {(e.name, _built(e.name, dict(e.params))) for e in fronts.controllers}
    families = {e.family for e in fronts.controllers}
    assert len(families) == 9
    for entry in arm.controllers:
        if entry.label == "afsmc-cl noadapt":
            continue
        assert (entry.name, _built(entry.name, dict(entry.params))) in points, entry.label
    assert all(e.params.get("nominal_model", "arm") == "arm" for e in fronts.controllers)
    assert fronts.axes.plant == ("arm",)


def _pair_study() -> tuple[pd.DataFrame, StudyRecord]:
    controllers, rows = [], []
    for pair, rms in (([80.0, 190.0], 0.03), ([20.0, 47.5], 0.02), ([320.0, 760.0], 0.05)):
        label = f"afsmc f_max={pair}"
        controllers.append(
            ControllerRecord(
                label=label,
                name="afsmc",
                overrides={"f_max": pair},
                parameters={"name": "afsmc", "f_max": pair},
                family="afsmc (hitting bound)",
                swept=("f_max",),
            )
        )
        for i in range(4):
            rows.append(
                {
                    "controller": label,
                    "scenario_id": i,
                    "plant": "arm",
                    "success": True,
                    "rms_tail": rms,
                    "u_tv": 1e4 * pair[0],
                    "u_peak": pair[0],
                    "u_energy": pair[1],
                }
            )
    axis = AxisRecord("scenario", ("scenario_id",), [], [])
    return pd.DataFrame(rows), StudyRecord(tuple(controllers), {"scenario": axis}, {})


def test_a_per_output_pair_sorts_by_its_first_entry_and_prints_as_a_pair() -> None:
    metrics, record = _pair_study()
    points = frontier_points(metrics, record)
    assert list(points["value"]) == [20.0, 80.0, 320.0]  # not 0, 0, 0 in config order
    assert list(points["value_text"]) == ["(20, 47.5)", "(80, 190)", "(320, 760)"]
    table = frontier_table(points, "N m", key="table-arm-frontier")
    assert table.key == "table-arm-frontier"
    assert table.rows[0][1] == "f_max ∈ {(20, 47.5), (80, 190), (320, 760)}"
    assert table.rows[0][2] == "f_max = (20, 47.5)"  # least TV(u) that holds all
    assert "TV(u) (N m)" in table.columns
    assert "∫u² dt ((N m)²s)" in table.columns


def test_two_frontiers_in_one_report_have_their_own_anchors() -> None:
    metrics, record = _pair_study()
    points = frontier_points(metrics, record)
    keys = [f.key for f in frontier_figures(points, "N m", prefix="fig-arm-frontier")]
    assert keys == ["fig-arm-frontier-u_peak", "fig-arm-frontier-u_tv", "fig-arm-frontier-u_energy"]
    assert frontier_table(points).key == "table-frontier"  # the pendulum's, unchanged
