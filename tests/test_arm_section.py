"""The arm's section computes its verdict and its friction ratios once, for every part that
quotes them (the findings paragraph, the verdict table, the friction table)."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pandas as pd
import pytest

from reports.render.tables import Table
from reports.sections import arm_section
from reports.sections.verdict import Verdict


def _arm() -> Any:
    metrics = pd.DataFrame({"controller": ["a", "b"], "success": [True, True]})
    record = SimpleNamespace(study="arm", report=SimpleNamespace(equivalence=0.01), axes={})
    return SimpleNamespace(metrics=metrics, record=record, path=Path("arm"))


def test_the_verdict_and_the_friction_ratios_are_computed_once(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    calls: Counter[str] = Counter()
    result = Verdict(n_runs=2, groups=[], aspects=[], findings=[], comparisons=[])
    result.headline = ["the headline."]
    given: dict[str, Any] = {}

    def verdict_of(arm: Any) -> Verdict:
        calls["verdict"] += 1
        return result

    def ratios_of(arm: Any) -> list:
        calls["friction_ratios"] += 1
        return []

    def table(key: str) -> Any:
        def make(*args: Any, **kwargs: Any) -> Table:
            given[key] = args
            return Table(key, key, ["controller"], [])

        return make

    monkeypatch.setattr(arm_section, "arm_verdict", verdict_of)
    monkeypatch.setattr(arm_section, "friction_ratios", ratios_of)
    monkeypatch.setattr(arm_section, "verdict_table", table("verdict"))
    monkeypatch.setattr(arm_section, "overall_table", table("overall"))
    monkeypatch.setattr(arm_section, "scenario_axes", lambda df, axes: [])
    monkeypatch.setattr(arm_section, "_tracking", lambda arm: [])
    section = arm_section.arm_section(_arm())
    assert calls == {"verdict": 1, "friction_ratios": 1}
    assert given["verdict"] == (result,)
    assert "the headline." in section.blocks[0].text
