"""The learning studies in the report: the table and the targets, generated from the numbers."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

from reports.sections.learning_study import learning_findings, learning_table, paired_off_ratios
from study.config.study_config import load_config
from study.design.scenarios import expand_runs
from study.run.execution import execute_run
from study.sim.learning_metrics import LEARNING_COLUMNS

ANGLES = [(0.2, 0.2), (-0.2, 0.1), (0.1, -0.2)]


def _rows(label: str, name: str, params: dict, m1: float, **metrics: float) -> list[dict]:
    rows = []
    for i, (q1, q2) in enumerate(ANGLES):
        row = {
            "controller": label,
            "controller_name": name,
            "params": json.dumps(params),
            "m0_factor": 1.0,
            "m1_factor": m1,
            "l_factor": 1.0,
            "q1_0": q1,
            "q2_0": q2,
            "disturbance": "none",
            "plant": "paper",
            "success": True,
            **{k: math.nan for k in LEARNING_COLUMNS},
        }
        row.update({k: v * (1 + 0.01 * i) for k, v in metrics.items()})
        rows.append(row)
    return rows


def _study(gain_error: float) -> pd.DataFrame:
    rows = []
    for m1 in (1.0, 2.0):
        rows += _rows("afsmc", "afsmc", {}, m1, rms_tail=0.01, f_error_ratio=1.0)
        rows += _rows("afsmc-noadapt", "afsmc", {"adaptation_scale": 0}, m1, rms_tail=0.01)
        rows += _rows(
            "afsmc-cl",
            "afsmc-cl",
            {},
            m1,
            rms_tail=0.001,
            f_error_ratio=0.2,
            gain_mismatch_ratio=gain_error,
            learned_share=0.9,
            xi_f_min=0.1,
            xi_f_mean=0.2,
        )
        rows += _rows(
            "afsmc-cl no composite",
            "afsmc-cl",
            {"composite": 0},
            m1,
            rms_tail=0.004,
            f_error_ratio=0.8,
            gain_mismatch_ratio=0.9,
        )
        rows += _rows("afsmc-cl noadapt", "afsmc-cl", {"adaptation_scale": 0}, m1, rms_tail=0.008)
    table = pd.DataFrame(rows)
    table.loc[table["m1_factor"] == 1.0, "gain_mismatch_ratio"] = math.nan
    return table


def test_adapting_is_paired_with_the_adaptation_off_twin_by_scenario() -> None:
    pairs = paired_off_ratios(_study(0.4), "afsmc-cl")
    assert len(pairs) == 6  # 3 angles × 2 masses
    assert pairs["ratio"].tolist() == pytest.approx([0.125] * 6)
    assert paired_off_ratios(_study(0.4), "afsmc-cl noadapt").empty  # it is the twin


def test_a_missing_params_cell_reads_as_no_overrides_when_the_twin_is_sought() -> None:
    table = _study(0.4)
    table.loc[table["controller"] == "afsmc-cl", "params"] = math.nan  # e.g. an older table
    pairs = paired_off_ratios(table, "afsmc-cl")  # json.loads(nan) raised here before
    assert len(pairs) == 6


@pytest.mark.parametrize(("gain_error", "verdict"), [(0.4, "met"), (0.7, "missed")])
def test_the_targets_are_stated_from_the_numbers(gain_error: float, verdict: str) -> None:
    text = " ".join(p.text for p in learning_findings({"exciting": _study(gain_error)}))
    assert "RMS(f − f̂)/RMS(f) = 0.202" in text
    assert "target ≤ 0.5: met" in text
    assert f"RMS‖G − Ĝ‖/RMS‖G − G₀‖ = {gain_error * 1.01:.3g}" in text
    assert f"(target ≤ 0.5: {verdict})" in text
    assert "divides the tail RMS by 8" in text
    assert "no composite: f error 0.808" in text


def test_one_table_per_reference_with_the_pairs_counted() -> None:
    tables = learning_table({"exciting": _study(0.4), "paper": _study(0.6)})
    assert [t.key for t in tables] == ["table-learning-exciting", "table-learning-paper"]
    row = next(r for r in tables[0].rows if r[1] == "afsmc-cl" and r[0] == "2")
    assert row[4] == "0.125× (3 pairs)"


def test_a_learning_study_stores_the_learning_columns() -> None:
    config = load_config("learning")
    assert config.metrics.learning
    specs = {s.controller.label: s for s in expand_runs(config) if s.scenario.mass.m1 == 2.0}
    row, _ = execute_run(specs["afsmc-cl"])
    assert row["success"]
    assert row["f_error_ratio"] < 0.5
    assert 0 < row["gain_mismatch_ratio"] < 1
    assert row["xi_f_min"] <= row["xi_f_mean"]
    other = next(s for s in expand_runs(load_config("smoke")) if s.controller.name == "afsmc-cl")
    row, _ = execute_run(other)  # a study that does not ask for them
    assert all(math.isnan(row[c]) for c in LEARNING_COLUMNS)
