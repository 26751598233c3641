"""Independent units: pseudo-replicated scenarios count once (reports.stats.units, .statistics)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from reports.stats import statistics as st
from reports.stats import units


def _grid(n_cells: int, angles: tuple[float, ...], *, angle_matters: bool = False) -> pd.DataFrame:
    """Two controllers on n_cells (disturbance) × angles scenarios; by default the angle
    repeats each cell's outcome exactly (as it does for the default study's tail metrics)."""
    rng = np.random.default_rng(3)
    base = rng.uniform(0.5, 2.0, n_cells)
    rows = []
    for label, scale in (("a", 0.9), ("b", 1.0)):
        for cell in range(n_cells):
            for k, q in enumerate(angles):
                value = scale * base[cell] * (1 + 0.1 * rng.standard_normal())
                if not angle_matters:
                    value = scale * base[cell] * (1 + 0.05 * math.sin(cell))
                else:
                    value *= 1 + 0.01 * k
                rows.append(
                    {
                        "controller": label,
                        "run_id": f"{label}-{cell}-{k}",
                        "m1_factor": 1.0 + cell,
                        "q1_0": q,
                        "success": True,
                        "rms_tail": value,
                    }
                )
    return pd.DataFrame(rows)


def test_rounded_keeps_six_significant_digits():
    x = np.array([1.23456749, 1.23456751e-9, -98765.43, 0.0, np.inf, np.nan])
    r = units.rounded(x)
    assert r[:3] == pytest.approx([1.23457, 1.23457e-9, -98765.4], rel=1e-12)
    assert r[3] == 0.0
    assert r[4] == np.inf
    assert np.isnan(r[5])
    with pytest.raises(ValueError, match="digits: got 0"):
        units.rounded(x, 0)


def test_signature_units_merge_equal_outcomes_only():
    a = np.array([1.0, 1.0 + 1e-9, 2.0, 1.0, np.nan, np.nan])
    b = np.array([3.0, 3.0, 3.0, 3.0, 1.0, 1.0])
    ok = np.array([True, True, True, False, True, True])
    ids = units.signature_units([a, b], [ok, np.ones(6, bool)])
    assert ids[0] == ids[1]  # equal to six digits: one unit
    assert len({ids[0], ids[2], ids[3]}) == 3  # another value; a failure
    assert ids[4] != ids[5]  # an undefined outcome is its own unit


def test_angle_repeats_give_the_cell_count_as_effective_n():
    df = _grid(12, (0.1, 0.2, 0.4, 0.6, 0.8))
    c = st.paired_comparison(df, "a", "b")
    assert c.n_pairs == 60
    assert c.n_units == 12  # the 5 angles of a cell are one unit
    assert c.n_ratio_units == 12
    assert "12 units" in c.interval_text()
    assert c.median_ratio == pytest.approx(0.9)


def test_declared_within_cell_gives_the_cell_count_when_the_angle_matters():
    df = _grid(12, (0.1, 0.2, 0.4, 0.6, 0.8), angle_matters=True)
    detected = st.paired_comparison(df, "a", "b")
    assert detected.n_units == 60  # every outcome differs: detection cannot merge them
    declared = st.paired_comparison(df, "a", "b", within=["q1_0"])
    assert declared.n_units == 12
    assert "12 units" in declared.interval_text()


def test_fewer_than_five_units_print_no_interval_and_no_p():
    df = _grid(4, (0.1, 0.2, 0.4, 0.6))  # 16 scenarios, 4 cells
    c = st.paired_comparison(df, "a", "b")
    assert c.n_units == 4
    assert c.ci is None
    assert math.isnan(c.p_value)
    assert "no interval: 4 units, fewer than 5" in c.interval_text()
    assert c.p_min == pytest.approx(2 / 2**4)
    assert "smallest achievable p is 0.12" in c.p_text()


def test_smallest_p_of_the_permutation_test():
    assert st.smallest_p(5) == pytest.approx(2 / 32)  # above 0.05: five units cannot test
    assert st.smallest_p(6) == pytest.approx(2 / 64)
    assert st.smallest_p(40) == pytest.approx(2 / (st.N_RESAMPLES + 1))
    assert st.smallest_p(0) == 1.0


def test_probability_of_improvement_counts_units_and_failures():
    df = _grid(10, (0.1, 0.2))
    c = st.paired_comparison(df, "a", "b")
    assert c.improvement == 1.0  # a is 0.9× b in every cell
    assert c.improvement_ci is None  # every unit the same
    lost = df.copy()
    lost.loc[(lost["controller"] == "a") & (lost["m1_factor"] < 4), "success"] = False
    d = st.paired_comparison(lost, "a", "b")
    assert d.improvement == pytest.approx(7 / 10)
    assert d.improvement_ci is not None
    low, high = d.improvement_ci
    assert low < 0.7 < high
    assert "10 units" in d.improvement_text()


def test_a_success_rate_over_units_has_the_effective_sample_size():
    flags = [True] * 90 + [False] * 30  # 120 runs, each outcome repeated over 5 angles
    units = np.repeat(np.arange(24), 5)
    by_runs = st.success_rate(flags)
    by_units = st.success_rate(flags, units=units)
    assert by_units.rate == by_runs.rate == 0.75
    assert by_units.units == 24
    assert (by_units.high - by_units.low) > 1.8 * (by_runs.high - by_runs.low)  # ≈ √5 wider
    assert by_units.low <= 0.75 <= by_units.high
    assert "over 24 units" in by_units.text()
    few = st.success_rate(flags[:20], units=units[:20])
    assert "4 units: no interval" in few.text()
