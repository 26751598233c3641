"""reports/stats/pairing.py: paired ratios between two conditions of one controller."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from reports.render.numbers import format_ratio
from reports.stats.pairing import (
    MIN_PAIRS_FOR_INTERVAL,
    STUDY_AXES,
    condition_ratio,
    pairing_key,
    ratio_cell,
    ratio_sentence,
    ratio_value_text,
)
from reports.stats.statistics import pair_runs

SIDES = ("on the paper plant", "on the rigid plant")


def _runs(values: dict[str, list[float]], held: dict[str, list[bool]]) -> pd.DataFrame:
    """One controller ``c`` on both plants, scenario i = mass factor 1 + i/10."""
    rows = []
    for plant in ("paper", "rigid"):
        for i, (value, ok) in enumerate(zip(values[plant], held[plant], strict=True)):
            rows.append(
                {
                    "run_id": f"{plant}{i}",
                    "controller": "c",
                    "scenario": "axes",
                    "plant": plant,
                    "disturbance": "none",
                    "disturbance_kind": "none",
                    "m0_factor": 1.0,
                    "m1_factor": 1.0 + i / 10,
                    "l_factor": 1.0,
                    "q1_0": 0.2,
                    "q2_0": 0.2,
                    "noise_q": 0.0,
                    "noise_qdot": 0.0,
                    "noise_seed": 0,
                    "u_max": math.inf,
                    "track_limit": math.inf,
                    "Ts": 1e-3,
                    # derived from every axis: true for one paper-plant run only
                    "nominal": plant == "paper" and i == 0,
                    "success": ok,
                    "rms_tail": value if ok else math.nan,
                }
            )
    return pd.DataFrame(rows)


def _degrading(n: int = 12, n_fail: int = 5) -> tuple[pd.DataFrame, np.ndarray]:
    """The rigid plant fails in the ``n_fail`` scenarios with the lowest paper values."""
    paper = np.arange(1.0, n + 1.0)
    ratio = 2.0 * (1.0 + 0.05 * np.sin(np.arange(n)))  # about ×2, not constant
    held = [i >= n_fail for i in range(n)]
    df = _runs(
        {"paper": list(paper), "rigid": list(paper * ratio)}, {"paper": [True] * n, "rigid": held}
    )
    return df, ratio[n_fail:]


def _plant_ratio(df: pd.DataFrame):
    return condition_ratio(df, "rms_tail", "c", {"plant": "paper"}, {"plant": "rigid"})


def test_paired_ratio_is_over_the_common_success_set_not_the_unpaired_medians():
    df, paired = _degrading()
    r = _plant_ratio(df)
    assert r.median_ratio == pytest.approx(float(np.median(paired)))
    ok = df[df["success"]]
    unpaired = ok[ok["plant"] == "rigid"]["rms_tail"].median() / (
        ok[ok["plant"] == "paper"]["rms_tail"].median()
    )
    assert abs(unpaired - r.median_ratio) > 0.5  # the failures shift the unpaired medians
    assert (r.n_total, r.n_ok_before, r.n_ok_after, r.n_both) == (12, 12, 7, 7)
    assert r.ratio_range == (pytest.approx(paired.min()), pytest.approx(paired.max()))
    assert r.has_interval
    assert r.ci is not None
    assert r.ci[0] <= r.median_ratio <= r.ci[1]


def test_a_column_derived_from_the_varied_axis_does_not_break_the_pairs():
    df, _ = _degrading()
    # "nominal" differs between the two plants' runs of scenario 0; it is no axis column
    assert "nominal" not in pairing_key(df, vary=["plant"])
    assert _plant_ratio(df).n_total == 12


def test_pairing_key_comes_from_the_axes_and_drops_the_varied_axis_whole():
    df, _ = _degrading()
    key = pairing_key(df, vary=["noise_q"])
    assert {"plant", "track_limit", "scenario", "m1_factor", "u_max"} <= set(key)
    assert not {"noise_q", "noise_qdot", "noise_seed"} & set(key)
    assert pairing_key(df, vary=["measurement_noise"]) == key
    every = [c for cols in STUDY_AXES.values() for c in cols]
    assert set(pairing_key(df)) == set(every) & set(df.columns)
    axes = {"plant": ("plant",), "mass": ("m1_factor",)}
    assert pairing_key(df, axes, vary=["plant"]) == ["m1_factor"]


def test_pairing_key_rejects_an_unknown_axis():
    with pytest.raises(ValueError, match="'backlash' is neither an axis"):
        pairing_key(_degrading()[0], vary=["backlash"])


def test_sentence_names_the_pairing_and_the_number_of_pairs():
    df, _ = _degrading()
    r = _plant_ratio(df)
    text = ratio_sentence(
        r,
        what="rigid against paper plant",
        scope="test scenarios",
        sides=SIDES,
        metric_name="tail RMS",
    )
    assert text.startswith("rigid against paper plant, paired over the 7 of 12 test scenarios")
    assert "c held in 12/12 on the paper plant, 7/12 on the rigid plant" in text
    assert f"tail RMS {format_ratio(r.median_ratio)}" in text
    assert "7 units" in text
    assert "95 % CI" in text
    main, detail = ratio_cell(r)
    assert main == format_ratio(r.median_ratio)
    assert detail.endswith("· 7/12 pairs, 7 units")


def test_fewer_than_five_pairs_give_the_range_and_no_interval():
    n_both = MIN_PAIRS_FOR_INTERVAL - 1
    df, paired = _degrading(n=10, n_fail=10 - n_both)
    r = _plant_ratio(df)
    assert r.n_both == n_both
    assert r.ci is None  # over fewer than five units no interval is computed
    assert r.n_units == n_both
    assert not r.has_interval
    text = ratio_value_text(r)
    assert "95 % CI" not in text
    assert f"no interval over {n_both} units, fewer than {MIN_PAIRS_FOR_INTERVAL}" in text
    assert f"{format_ratio(paired.min())} to {format_ratio(paired.max())}" in text
    assert ratio_cell(r)[1].endswith(f"range · {n_both}/10 pairs, {n_both} units")


def test_one_pair_and_no_pair():
    df, _ = _degrading(n=6, n_fail=5)
    one = _plant_ratio(df)
    assert one.n_both == 1
    assert ratio_value_text(one).endswith("(one pair, no interval)")
    df, _ = _degrading(n=6, n_fail=6)
    none = _plant_ratio(df)
    assert (none.n_both, none.n_total) == (0, 6)
    assert ratio_value_text(none) == "undefined (no scenario where both held)"
    assert ratio_cell(none) == ("–", "0/6 pairs")


def test_within_restricts_the_scope():
    df, _ = _degrading()
    r = condition_ratio(
        df, "rms_tail", "c", {"plant": "paper"}, {"plant": "rigid"}, within={"m1_factor": 1.0}
    )
    assert (r.n_total, r.n_both) == (1, 0)


def test_bad_input_names_the_field():
    df, _ = _degrading()
    with pytest.raises(KeyError, match="'friction'"):
        condition_ratio(df, "rms_tail", "c", {"friction": 1.0}, {"plant": "rigid"})
    with pytest.raises(KeyError, match="'iae'"):
        condition_ratio(df, "iae", "c", {"plant": "paper"}, {"plant": "rigid"})
    with pytest.raises(ValueError, match="controller 'x'"):
        condition_ratio(df, "rms_tail", "x", {"plant": "paper"}, {"plant": "rigid"})
    with pytest.raises(ValueError, match="select the same runs"):
        condition_ratio(df, "rms_tail", "c", {"plant": "paper"}, {"noise_q": 0.0})


def test_a_varying_column_no_axis_holds_makes_the_pairing_ambiguous():
    df, _ = _degrading()
    df["m1_factor"] = 1.0  # every scenario of a plant now looks the same
    with pytest.raises(ValueError, match="appears more than once"):
        _plant_ratio(df)


def test_pair_runs_rejects_a_key_that_is_not_a_column():
    df, _ = _degrading()
    with pytest.raises(KeyError, match="'friction'"):
        pair_runs(df, "c", "c", "rms_tail", keys=["friction"])


def test_scenarios_differing_only_in_plant_or_track_limit_are_separate_pairs() -> None:
    from reports.sections.learning_study import paired_off_ratios
    from reports.sections.pareto import PAIR_KEYS, beats_reference
    from study.design.scenarios import PAIR_COLUMNS

    assert PAIR_KEYS == PAIR_COLUMNS  # one declaration
    # three scenarios, equal in every pairing column but the plant or the track limit
    scenarios = [("paper", math.inf), ("rigid", math.inf), ("paper", 0.5)]
    rows = []
    for controller, params, rms in (("a", "{}", 1.0), ("b", '{"adaptation_scale": 0}', 2.0)):
        for i, (plant, track_limit) in enumerate(scenarios):
            row: dict[str, object] = dict.fromkeys(PAIR_COLUMNS, 0.0)
            row |= {"scenario": "axes", "plant": plant, "track_limit": track_limit}
            row |= {"run_id": f"{controller}{i}", "controller": controller, "params": params}
            row |= {"controller_name": "afsmc-cl", "success": True, "rms_tail": rms + i}
            rows.append(row)
    df = pd.DataFrame(rows)
    count = beats_reference(df, "a", "b")
    assert count is not None
    assert (count.pairs, count.both_hold, count.lower_rms) == (3, 3, 3)  # not 5: 2 x 2 + 1
    assert len(pair_runs(df, "a", "b", "rms_tail")) == 3
    off = paired_off_ratios(df, "a")
    assert len(off) == 3
    assert sorted(zip(off["plant"], off["track_limit"], strict=True)) == sorted(scenarios)
    # plant against plant: only the scenario with the same track limit has a twin
    ratio = condition_ratio(df, "rms_tail", "a", {"plant": "paper"}, {"plant": "rigid"})
    assert ratio.n_total == 1
    assert {"plant", "track_limit"} <= set(pairing_key(df)) - {"success", "rms_tail"}
