"""The verdict on a small synthetic table (reports.sections.verdict)."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator

import pandas as pd
import pytest

from afsmc.plants.pendulum import RIGID_PLANT
from afsmc.plants.registry import register_plant, unregister_plant
from reports.sections.verdict import improvement_table, verdict, verdict_table
from reports.stats.conditions import condition_groups


def _table() -> pd.DataFrame:
    rows = []
    scenarios = [(m1, q) for m1 in (1.0, 1.5, 2.0) for q in (0.0, 0.2, 0.3, 0.6)]
    for label, scale, fails_heavy in (
        ("good", 1.0, False),
        ("bad", 3.0, True),
        ("good-noadapt", 1.0, False),
        ("new-ctrl", 2.0, False),
    ):
        for m1, q in scenarios:
            failed = fails_heavy and m1 == 2.0
            rows.append(
                {
                    "run_id": f"{label}-{m1}-{q}",
                    "controller": label,
                    "params": "{}",
                    "disturbance": "none",
                    "disturbance_kind": "none",
                    "m0_factor": 1.0,
                    "m1_factor": m1,
                    "l_factor": 1.0,
                    "q1_0": q,
                    "q2_0": -q,
                    "noise_q": 0.0,
                    "u_max": float("inf"),
                    "success": not failed,
                    "cause": "fell" if failed else "",
                    "rms_tail": float("nan") if failed else scale * 0.01 * (1 + m1 + q),
                    "u_tv": float("nan") if failed else 100.0 / scale,
                }
            )
    return pd.DataFrame(rows)


def test_groups_follow_the_columns_present():
    names = [name for name, _, _ in condition_groups(_table())]
    assert names == ["nominal", "mass mismatch", "large initial angle"]
    with_noise = _table().assign(noise_q=0.01, plant="rigid")
    assert "sensor noise" in [n for n, _, _ in condition_groups(with_noise)]
    assert "rigid plant" in [n for n, _, _ in condition_groups(with_noise)]


@pytest.fixture
def flexible() -> Iterator[str]:
    """A registered pendulum whose controllers assume the paper's model (as the rigid rod's)."""
    plant = register_plant(dataclasses.replace(RIGID_PLANT, name="flexible"))
    yield plant.name
    unregister_plant(plant.name)


def _group_plants(df: pd.DataFrame, group: str) -> set[str]:
    rows = {name: rows for name, _, rows in condition_groups(df)}
    return set(rows[group]["plant"]) if group in rows else set()


def test_the_nominal_group_holds_the_plants_that_are_their_own_nominal_model(
    flexible: str,
) -> None:
    table = _table()
    plants = ["paper", "arm", "rigid", flexible, "not-installed"]
    mixed = pd.concat([table.assign(plant=plant) for plant in plants], ignore_index=True)
    assert _group_plants(mixed, "nominal") == {"paper", "arm"}
    assert _group_plants(mixed, "rigid plant") == {"rigid"}


@pytest.mark.parametrize(("q", "qdot"), [(0.01, 0.0), (0.0, 0.01), (0.01, 0.01)])
def test_sensor_noise_is_noise_on_either_channel(q: float, qdot: float) -> None:
    noisy = _table().assign(noise_q=q, noise_qdot=qdot)
    names = [name for name, _, _ in condition_groups(noisy)]
    assert "sensor noise" in names
    assert "nominal" not in names
    quiet = [name for name, _, _ in condition_groups(_table().assign(noise_qdot=0.0))]
    assert "sensor noise" not in quiet


def test_verdict_names_the_best_and_its_uncertainty():
    result = verdict(_table())
    by = {(a.group, a.aspect): a for a in result.aspects}
    assert by[("mass mismatch", "tracking")].best == ["good"]
    # bad has the least TV(u) where it survives, but fails in half of the mismatched runs:
    # the failures count as +∞, so its median is +∞ and new-ctrl uses the least effort
    assert by[("mass mismatch", "effort")].best == ["new-ctrl"]
    assert by[("nominal", "effort")].best == ["bad"]
    robust = by[("mass mismatch", "robustness")]
    assert robust.best == ["good", "good-noadapt", "new-ctrl"]
    assert robust.rates["bad"].k == 4
    comparison = by[("mass mismatch", "tracking")].comparison
    assert comparison is not None
    assert comparison.b in ("good-noadapt", "new-ctrl")
    text = " ".join(result.headline + result.findings)
    assert len(result.headline) <= 5
    assert result.reference == "good"  # the first controller of the table
    assert "bad fails in 4 of 12 runs (4 fell)" in text
    assert "Adaptation (good against good-noadapt" in text
    assert "new-ctrl" in " ".join(str(c) for row in verdict_table(result).rows for c in row)
    assert [row[0] for row in improvement_table(result).rows] == ["bad", "good-noadapt", "new-ctrl"]


def _pair_table(values: dict[str, list[float]]) -> pd.DataFrame:
    """Mass-mismatch scenarios (one per value) where every run holds with the given tail RMS."""
    rows = []
    for label, rms in values.items():
        for i, value in enumerate(rms):
            m1 = 1.5 + 0.25 * i
            rows.append(
                {
                    "run_id": f"{label}-{i}",
                    "controller": label,
                    "params": "{}",
                    "disturbance": "none",
                    "disturbance_kind": "none",
                    "m0_factor": 1.0,
                    "m1_factor": m1,
                    "l_factor": 1.0,
                    "q1_0": 0.2,
                    "q2_0": 0.2,
                    "noise_q": 0.0,
                    "u_max": float("inf"),
                    "success": True,
                    "cause": "",
                    "rms_tail": value,
                    "u_tv": 100.0 + i,
                }
            )
    return pd.DataFrame(rows)


def _cells(table: pd.DataFrame, **options) -> list:
    return verdict_table(verdict(table, **options)).rows[0]


def test_two_controllers_1e_minus_7_percent_apart_tie() -> None:
    base = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3]
    table = _pair_table({"a": base, "b": [v * (1 + 1e-9) for v in base]})  # 1e-7 %
    row = _cells(table)
    assert row[1][0] == "tie: a = b"
    assert "within ±1 %" in row[1][1]
    assert "6 units" in row[1][1]


def test_the_equivalence_margin_is_a_parameter() -> None:
    base = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3]
    table = _pair_table({"a": base, "b": [v * 1.03 for v in base]})  # a 2.9 % better
    assert _cells(table)[1][0] == "a"
    assert _cells(table, equivalence=0.05)[1][0] == "tie: a = b"


def test_no_winner_when_the_group_median_and_the_paired_ratio_disagree() -> None:
    # a has the lower median (3e-3 against 5e-3), but is 11 % worse in four of five pairs
    table = _pair_table(
        {"a": [1e-3, 2e-3, 3e-3, 10e-3, 10e-3], "b": [0.9e-3, 1.8e-3, 5e-3, 9e-3, 9e-3]}
    )
    row = _cells(table)
    assert row[1][0] == "no winner"
    assert "a has the lower group median, b the better paired ratio" in row[1][1]


def test_a_clear_winner_is_still_named() -> None:
    base = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3]
    table = _pair_table({"a": base, "b": [2 * v for v in base]})
    row = _cells(table)
    assert row[1][0] == "a"
    assert row[1][1].startswith("0.5× b's (")


def test_the_headline_names_the_reference_and_is_short() -> None:
    base = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3]
    table = _pair_table({"a": base, "b": [2 * v for v in base], "b-noadapt": base})
    result = verdict(table, reference="b")
    assert result.reference == "b"
    text = " ".join(result.headline)
    assert 1 <= len(result.headline) <= 5
    assert "a, b and b-noadapt hold every one of the study's 6 scenarios" in text
    assert "Adaptation changes b's tail RMS by +100 %" in text
    with pytest.raises(ValueError, match="reference: got 'zz', expected a controller"):
        verdict(table, reference="zz")


def test_one_controller_and_no_success_give_a_verdict_not_an_error() -> None:
    base = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3]
    alone = verdict(_pair_table({"a": base}))
    assert alone.headline[0] == "a holds every one of the study's 6 scenarios."
    assert "No other controller holds as many scenarios as a." in alone.headline
    assert verdict_table(alone).rows[0][1] == (
        "a",
        "median tail RMS 0.0035 rad; the only controller",
    )
    failed = _pair_table({"a": base, "b": base}).assign(success=False)
    result = verdict(failed)
    assert result.headline[0].startswith("No controller holds every one of the 6 scenarios")
    row = verdict_table(result).rows[0]
    assert row[1] == ("none", "no controller succeeds in half the runs")
    assert row[3][0] == "both controllers"
