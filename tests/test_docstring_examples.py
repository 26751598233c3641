"""The examples in the docstrings of the report's ratio and comparison texts are what the code
writes (the project runs no doctests: each example is built here and looked up in its
docstring)."""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Callable
from typing import Any

import pytest

from reports.stats.pairing import ConditionRatio, ratio_cell, ratio_sentence, ratio_value_text
from reports.stats.statistics import PairedComparison

RATIO = ConditionRatio(
    controller="smc",
    metric="rms_tail",
    before={"plant": "paper"},
    after={"plant": "rigid"},
    key=("m1_factor",),
    n_total=8,
    n_ok_before=8,
    n_ok_after=7,
    n_both=7,
    median_ratio=3.1,
    ci=(2.4, 4.0),
    ratio_range=(1.9, 5.2),
    n_units=7,
)
"""The docstrings' paired ratio: 3.1× over 7 of 8 pairs, 7 units."""

COMPARISON = PairedComparison(
    a="a",
    b="b",
    metric="rms_tail",
    n_pairs=24,
    n_both_ok=24,
    n_a_failed=0,
    n_b_failed=0,
    n_both_failed=0,
    median_ratio=0.91,
    ci=(0.85, 0.97),
    ratio_range=(0.5, 1.2),
    wins_a=20,
    wins_b=4,
    ties=0,
    p_value=0.01,
    p_holm=0.01,
    n_units=24,
    n_ratio_units=24,
    improvement=0.83,
    improvement_ci=(0.71, 0.94),
)


def _cell(**changes: Any) -> str:
    ratio, detail = ratio_cell(dataclasses.replace(RATIO, **changes))
    return f'("{ratio}", "{detail}")'


EXAMPLES: list[tuple[Callable[..., object], Callable[[], str]]] = [
    (ratio_value_text, lambda: ratio_value_text(RATIO)),
    (
        ratio_sentence,
        lambda: ratio_sentence(
            RATIO,
            what="rigid against paper plant",
            scope="noise-free, unsaturated scenarios",
            sides=("on the paper plant", "on the rigid plant"),
            metric_name="tail RMS",
        ),
    ),
    (ratio_cell, _cell),
    (ratio_cell, lambda: _cell(n_both=3, n_units=3, ci=None, ratio_range=(2.1, 4.5))),
    (
        ratio_cell,
        lambda: _cell(
            n_both=8, n_ok_after=8, n_units=1, ci=None, median_ratio=1.0, ratio_range=(1.0, 1.0)
        ),
    ),
    (ratio_cell, lambda: _cell(n_total=1, n_both=1, n_units=1, ci=None, median_ratio=42.0)),
    (ratio_cell, lambda: _cell(n_both=0, n_units=0, ci=None, median_ratio=math.nan)),
    (PairedComparison.improvement_text, COMPARISON.improvement_text),
    (PairedComparison.interval_text, COMPARISON.interval_text),
]


@pytest.mark.parametrize(
    ("documented", "example"),
    EXAMPLES,
    ids=[f"{doc.__qualname__}-{i}" for i, (doc, _) in enumerate(EXAMPLES)],
)
def test_the_docstring_example_is_what_the_code_writes(
    documented: Callable[..., object], example: Callable[[], str]
) -> None:
    text = example()
    doc = " ".join((inspect.getdoc(documented) or "").split())
    assert text in doc, f"{documented.__qualname__} writes {text!r}, not in its docstring"


def test_an_undefined_improvement_names_both_contenders() -> None:
    undefined = dataclasses.replace(COMPARISON, improvement=math.nan)
    assert undefined.improvement_text() == "P(a better than b) undefined (no pair)"
