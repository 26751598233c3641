"""reports.pareto: paired counts, the test-set front, the equal-effort table, the section."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from reports.html import Paragraph
from reports.pareto import (
    _front,
    beats_reference,
    equal_effort_table,
    fairness_section,
    paired_paragraph,
    pareto_figure,
)


def _metrics() -> pd.DataFrame:
    """Four scenarios: lqr better in one, worse in one, holds where afsmc falls, both fall."""
    rows = []
    for k, (rms_a, ok_a, rms_l, ok_l) in enumerate(
        [
            (0.01, True, 0.001, True),
            (0.01, True, 0.1, True),
            (np.nan, False, 0.002, True),
            (np.nan, False, np.nan, False),
        ]
    ):
        base = {
            "scenario": "axes",
            "disturbance": "none",
            "m1_factor": 1.0,
            "q1_0": 0.1 * k,
            "q2_0": 0.0,
        }
        rows.append({**base, "controller": "afsmc", "success": ok_a, "rms_tail": rms_a})
        rows.append({**base, "controller": "lqr", "success": ok_l, "rms_tail": rms_l})
    return pd.DataFrame(rows)


def test_paired_counts() -> None:
    count = beats_reference(_metrics(), "lqr")
    assert count is not None
    assert (count.pairs, count.both_hold, count.lower_rms) == (4, 2, 1)
    assert (count.holds_where_reference_falls, count.falls_where_reference_holds) == (1, 0)
    assert beats_reference(_metrics(), "fsmc") is None
    text = paired_paragraph(_metrics())
    assert text is not None
    assert "lqr has the lower tail RMS than afsmc in 1 of the 2 scenarios" in text
    assert "holds in 1 scenarios where afsmc falls" in text
    assert text.endswith("afsmc falls in 2 scenarios, by initial angles: (0.2, 0) ×1, (0.3, 0) ×1.")


def _tune() -> pd.DataFrame:
    rows = []
    for label, points in {
        "afsmc": [(50.0, 0.01), (80.0, 0.02)],
        "lqr": [(40.0, 0.03), (90.0, 0.002), (200.0, 0.001)],
    }.items():
        for i, (tv, rms) in enumerate(points):
            rows.append(
                {
                    "controller": label,
                    "trial": i,
                    "kind": "trial",
                    "pareto": True,
                    "test_tv": tv,
                    "test_rms": rms,
                    "test_failures": 0.0,
                    "chosen": i == 0,
                    "budget_tv": 60.0,
                }
            )
        rows.append(
            {
                "controller": label,
                "trial": -1,
                "kind": "paper",
                "pareto": False,
                "test_tv": 60.0 if label == "afsmc" else 70.0,
                "test_rms": 0.011,
                "test_failures": 0.0,
                "chosen": False,
                "budget_tv": 60.0,
            }
        )
    return pd.DataFrame(rows)


def test_front_drops_dominated_points() -> None:
    table = _tune()
    afsmc = table[(table["controller"] == "afsmc") & (table["kind"] == "trial")]
    assert _front(afsmc)["test_tv"].tolist() == [50.0]  # (80, 0.02) is dominated


def test_equal_effort_table_ranks_within_each_budget() -> None:
    table = equal_effort_table(_tune())
    half, equal, double = table.rows
    assert half[1:] == [("–", "none"), ("–", "none")]  # nothing at TV ≤ 30
    assert equal[1:] == [("0.01", "rank 1"), ("0.03", "rank 2")]
    assert double[1:] == [("0.01", "rank 2"), ("0.002", "rank 1")]


def test_no_budget_when_the_reference_fails() -> None:
    table = _tune().assign(budget_tv=np.nan)
    assert equal_effort_table(table).rows == []
    assert "no effort budget" in pareto_figure(table).caption


def test_figure_and_section() -> None:
    figure = pareto_figure(_tune())
    assert figure.uri.startswith("data:image/png;base64,")
    assert "60 N" in figure.caption
    section = fairness_section(_metrics(), _tune(), Path("tune"))
    assert [type(b).__name__ for b in section.blocks] == ["Paragraph", "EmbeddedFigure", "Table"]
    alone = fairness_section(_metrics(), None, Path("nowhere"))
    assert isinstance(alone.blocks[-1], Paragraph)
    assert alone.blocks[-1].note
