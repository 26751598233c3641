"""How the report writes numbers: 3 significant digits, one notation per column, ×, %.

Also the reference trajectory as a formula and the parameters "as run" without 17 digits.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

from reports.render.numbers import (
    column_notation,
    format_change,
    format_column,
    format_number,
    format_ratio,
    format_value,
)
from reports.render.reference_text import pi_fraction, reference_text
from reports.render.tables import format_number as tables_format_number
from reports.render.tables import overall_table, summary_cell


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (25510, "25500"),
        (265047, "265000"),
        (6.45e6, "6.45e6"),
        (0.20943951023931953, "0.209"),
        (105.55398930253199, "106"),
        (0.0125, "0.0125"),
        (5.44e-5, "5.44e−5"),
        (-3.14159, "−3.14"),
        (999.6, "1000"),
        (2.0, "2"),
        (0, "0"),
        (math.nan, "–"),
        (None, "–"),
        (math.inf, "∞"),
        (True, "yes"),
        ("text", "text"),
    ],
)
def test_format_number_gives_three_significant_digits(value: object, text: str) -> None:
    assert format_number(value) == text
    assert tables_format_number(value) == text  # the old import path and signature


def _significant(text: str) -> int:
    digits = re.sub(r"e.*$", "", text).replace("−", "").replace(".", "").lstrip("0")
    return len(digits.rstrip("0")) if "e" not in text else len(digits)


def test_no_number_has_more_than_three_significant_digits() -> None:
    rng = np.random.default_rng(1)
    for x in 10.0 ** rng.uniform(-8, 9, 500) * rng.choice([-1, 1], 500):
        assert _significant(format_number(x)) <= 3, (x, format_number(x))
        assert _significant(format_number(x, notation="plain")) <= 3
        assert abs(float(format_number(x).replace("−", "-")) / x - 1) < 5e-3


def test_a_column_spanning_many_decades_is_scientific_throughout() -> None:
    cells = format_column([25510, 6.45e6, 265047, math.nan])
    assert cells == ["2.55e4", "6.45e6", "2.65e5", "–"]
    assert column_notation([96, 27609, 53.1]) == "plain"  # under four decades
    assert format_column([96, 27609, 53.1]) == ["96", "27600", "53.1"]
    assert column_notation([0.0125, 5.44e-5]) == "sci"  # a value below 10⁻³
    assert column_notation([1.0, 2e4]) == "sci"  # four decades
    assert column_notation(["text", None, math.nan]) == "plain"


def test_ratios_and_differences() -> None:
    assert format_ratio(2.5) == "2.5×"
    assert format_ratio(1234.5) == "1230×"
    assert format_ratio(math.nan) == "–"
    assert format_change(0.1234) == "+12.3 %"
    assert format_change(-0.034) == "−3.4 %"
    assert format_change(0.0) == "0 %"


def test_parameters_as_run_print_three_digits() -> None:
    value = {"f1": 0.08889320477214623, "K": [105.55398930253199, 105.55398930253199]}
    assert format_value(value) == "{f1: 0.0889, K: [106, 106]}"
    assert format_value([1e-8, 0.5]) == "[1.00e−8, 5.00e−1]"
    assert format_value([True, "sign"]) == "[true, sign]"


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (False, "false"),
        (np.True_, "true"),
        ([False, False], "[false, false]"),
        ([True, False], "[true, false]"),
        ([0, False], "[0, false]"),
        (np.array([False, True]), "[false, true]"),
        ({"on": [False]}, "{on: [false]}"),
        ([0, 0.5], "[0, 0.5]"),
    ],
)
def test_a_bool_is_true_or_false_alone_or_in_a_list(value: object, text: str) -> None:
    assert format_value(value) == text


def test_the_overall_table_keeps_one_notation_per_column() -> None:
    rows = []
    for label, energy in (("afsmc", 96.0), ("smc", 27609.0), ("smc-matched (matched K)", 3.22e6)):
        for k in range(3):
            rows.append(
                {
                    "controller": label,
                    "success": True,
                    "rms_tail": 0.0125 * (k + 1),
                    "u_energy": energy * (1 + 0.1 * k),
                }
            )
    table = overall_table(pd.DataFrame(rows))
    energy = [row[-1] for row in table.rows]
    medians = [cell[0] for cell in energy]
    assert medians == ["1.06e2", "3.04e4", "3.54e6"]
    assert all("e" in cell[1] for cell in energy)  # the IQR lines too
    assert [row[-2][0] for row in table.rows] == ["0.025"] * 3
    assert summary_cell(pd.Series([25510.0])) == ("25500", "IQR 25500–25500")


@pytest.mark.parametrize(
    ("terms", "text"),
    [
        ((math.pi / 10, 1.0, math.pi / 2, 0.0), "q_d2(t) = 0.314 sin(t + π/2) rad"),
        ((math.pi / 15, 1.0, 0.0, 0.0), "q_d2(t) = 0.209 sin(t) rad"),
        ((0.1, 2.0, -0.3, -0.05), "q_d2(t) = 0.1 sin(2 t − 0.3) − 0.05 rad"),
        ((1.0, 1.0, -3 * math.pi / 4, 0.2), "q_d2(t) = sin(t − 3π/4) + 0.2 rad"),
        ((0.0, 1.0, 0.0, 0.0), "q_d2(t) = 0 rad"),
        ((0.0, 1.0, 0.0, 0.3), "q_d2(t) = 0.3 rad"),
    ],
)
def test_the_reference_reads_as_a_formula(terms: tuple[float, ...], text: str) -> None:
    assert reference_text(2, *terms) == text


def test_pi_fractions() -> None:
    assert pi_fraction(math.pi) == "π"
    assert pi_fraction(-math.pi / 6) == "−π/6"
    assert pi_fraction(2 * math.pi / 3) == "2π/3"
    assert pi_fraction(1.0) is None
