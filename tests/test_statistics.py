"""Paired statistics on data with known answers (reports.stats.statistics)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from reports.stats import statistics as st


def _table(a_values, b_values, a_ok=None, b_ok=None) -> pd.DataFrame:
    n = len(a_values)
    rows = []
    for label, values, ok in (("a", a_values, a_ok), ("b", b_values, b_ok)):
        for i, value in enumerate(values):
            rows.append(
                {
                    "index": len(rows),
                    "run_id": f"{label}{i}",
                    "controller": label,
                    "params": "{}",
                    "param_gain": 1.0 if label == "a" else 2.0,  # controller side: not paired on
                    "m1_factor": 1.0 + i,
                    "q1_0": 0.2,
                    "success": True if ok is None else bool(ok[i]),
                    "rms_tail": value,
                }
            )
    assert len(rows) == 2 * n
    return pd.DataFrame(rows)


def test_scenario_columns_leave_out_the_controller_side():
    df = _table([1.0], [1.0])
    assert st.scenario_columns(df) == ["m1_factor", "q1_0"]


def test_constant_ratio_gives_median_exact_p_and_no_interval():
    b = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0])
    c = st.paired_comparison(_table(2 * b, b), "a", "b", seed=1)
    assert c.median_ratio == pytest.approx(2.0)
    assert c.ci is None
    assert "no interval: 8 units, every one giving the same ratio" in c.interval_text()
    assert (c.wins_a, c.wins_b, c.ties) == (0, 8, 0)
    # every log-difference positive: the exhaustive permutation p is 2 / 2^8
    assert c.p_value == pytest.approx(2 / 2**8)


def test_interval_covers_the_median_and_is_seeded():
    rng = np.random.default_rng(3)
    b = rng.uniform(1.0, 2.0, 60)
    ratio = np.exp(rng.normal(np.log(1.5), 0.2, 60))
    df = _table(b * ratio, b)
    one = st.paired_comparison(df, "a", "b", seed=7)
    two = st.paired_comparison(df, "a", "b", seed=7)
    assert one.ci == two.ci
    assert one.median_ratio == pytest.approx(np.median(ratio))
    low, high = one.ci
    assert low < one.median_ratio < high
    assert low > 1.3
    assert high < 1.7
    assert one.p_value < 1e-3


def test_failures_lose_and_are_counted_without_a_ratio():
    a_ok = [True, False, True, False, True]
    b_ok = [True, True, False, False, True]
    c = st.paired_comparison(_table([1.0, 9.0, 1.0, 9.0, 3.0], [2.0] * 5, a_ok, b_ok), "a", "b")
    assert (c.n_pairs, c.n_both_ok, c.n_a_failed, c.n_b_failed, c.n_both_failed) == (5, 2, 1, 1, 1)
    # scenario 0: a wins (1 < 2); 1: a failed, b wins; 2: b failed, a wins; 3: both failed; 4: b
    assert (c.wins_a, c.wins_b, c.ties) == (2, 2, 1)
    assert c.median_ratio == pytest.approx(np.median([0.5, 1.5]))
    assert c.ratio_range == pytest.approx((0.5, 1.5))


def test_a_scenario_twice_cannot_be_paired():
    df = _table([1.0, 2.0], [1.0, 2.0])
    df.loc[1, "m1_factor"] = 1.0
    with pytest.raises(ValueError, match="more than once"):
        st.paired_comparison(df, "a", "b")


def test_holm_against_the_definition():
    adjusted = st.holm([0.01, 0.04, float("nan"), 0.03])
    # m = 3 finite: 0.01·3 = 0.03, 0.03·2 = 0.06, max(0.04·1, 0.06) = 0.06
    assert adjusted[[0, 1, 3]] == pytest.approx([0.03, 0.06, 0.06])
    assert math.isnan(adjusted[2])
    assert st.holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])


def test_compare_pairs_sets_holm_across_the_family():
    b = np.arange(1.0, 9.0)
    df = _table(2 * b, b)
    found = st.compare_pairs(df, [("a", "b", "rms_tail"), ("b", "a", "rms_tail")])
    assert [c.p_holm for c in found] == pytest.approx([2 * 2 / 2**8] * 2)


def test_wilson_interval_known_value():
    p = st.success_rate([True] * 8 + [False] * 2)
    z = 1.959963984540054
    centre = (0.8 + z**2 / 20) / (1 + z**2 / 10)
    half = z / (1 + z**2 / 10) * math.sqrt(0.8 * 0.2 / 10 + z**2 / 400)
    assert (p.k, p.n) == (8, 10)
    assert (p.low, p.high) == pytest.approx((centre - half, centre + half))
    assert p.text() == "80 % (8/10; 95 % CI 49–94 %)"
    assert st.success_rate([]).text() == "no runs"


@pytest.mark.parametrize(
    ("ratio", "change", "text"),
    [
        (3.249, False, "3.25×"),
        (0.98, False, "0.98×"),
        (1.0, False, "1×"),
        (5361.2, False, "5360×"),
        (0.98, True, "−2 %"),
        (1.0, True, "±0 %"),
        (1 - 4.3e-9, True, "−4.3e−7 %"),
    ],
)
def test_ratio_text(ratio, change, text):
    assert st.ratio_text(ratio, as_change=change) == text


@pytest.mark.parametrize(
    ("value", "text"),
    [(0.31456, "0.315"), (2.5e-7, "2.50e−7"), (25510.0, "25500"), (-0.5, "−0.5")],
)
def test_number_text_is_the_reports_number_format(value, text):
    assert st.number_text(value) == text


def test_a_single_pair_is_untestable_and_has_no_interval():
    c = st.paired_comparison(_table([1.0], [2.0]), "a", "b")
    assert math.isnan(c.p_value)
    assert c.ci is None
    assert c.median_ratio == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("n", "shape"),
    [
        (8, "exhaustive"),
        (40, "ties"),
        pytest.param(60, "zeros", marks=pytest.mark.slow),  # about 1.2 s each: slow lane
        pytest.param(120, "plain", marks=pytest.mark.slow),
    ],
)
def test_vectorised_signed_rank_equals_scipys_wilcoxon(n: int, shape: str) -> None:
    # the report's p-values: the same test as scipy's wilcoxon with a PermutationMethod,
    # evaluated for every resample at once; the p-values must agree exactly
    rng = np.random.default_rng(n)
    a = rng.normal(size=n)
    b = a + rng.normal(0.2, 1.0, size=n)
    if shape == "ties":
        b = a + np.round(rng.normal(0.2, 1.0, size=n), 1)
    if shape == "zeros":
        b[: n // 3] = a[: n // 3]
    d = np.round(a - b, st._ROUND)
    method = stats.PermutationMethod(n_resamples=st.N_RESAMPLES, rng=np.random.default_rng(7))
    expected = stats.wilcoxon(d, zero_method="wilcox", method=method).pvalue
    assert st._wilcoxon(a, b, 7) == float(expected)
