"""reports.sections.pareto: paired counts, test-set front, the chosen and equal-effort tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from reports.render.html import Paragraph
from reports.sections.pareto import (
    _front,
    beats_reference,
    chosen_table,
    equal_effort_table,
    fairness_section,
    paired_paragraph,
    pareto_figure,
)
from study.tune.choice import NO_POINT, choose_points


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
    assert "lqr (4 pairs) has the lower tail RMS than afsmc in 1 of the 2 scenarios" in text
    assert "holds in 1 scenarios where afsmc falls" in text
    assert text.endswith("afsmc falls in 2 scenarios, by initial angles: (0.2, 0) ×1, (0.3, 0) ×1.")


def test_paired_paragraph_counts_each_challengers_pairs_and_names_every_pairing_axis() -> None:
    """Two challengers with different pair counts: each states its own (no shared total from
    the first); the pairs share every axis the table has, the plant and track limit among
    them, not a fixed list."""
    metrics = _metrics()
    fsmc = metrics[metrics["controller"] == "lqr"].head(2).assign(controller="fsmc")
    metrics = pd.concat([metrics, fsmc], ignore_index=True)
    metrics = metrics.assign(plant="paper", track_limit=np.inf, Ts=1e-3)
    assert beats_reference(metrics, "fsmc").pairs == 2  # type: ignore[union-attr]
    text = paired_paragraph(metrics)
    assert text is not None
    assert text.startswith(
        "Paired by scenario (the same scenario label, disturbance, mass, initial_angles, Ts, "
        "plant and track_limit): lqr (4 pairs) has the lower tail RMS"
    )
    assert "; fsmc (2 pairs) has the lower tail RMS than afsmc in 1 of the 2 scenarios" in text
    assert "6 pairs" not in text
    one = paired_paragraph(metrics.drop(columns=["plant", "track_limit", "Ts"]), ("fsmc",))
    assert one is not None
    assert one.startswith("Paired by scenario (the same scenario label, disturbance, mass and ")


def _tune() -> pd.DataFrame:
    """Two controllers, two seeds; validation and test deliberately disagree.

    Points are (validation TV, validation RMS, test TV, test RMS); the cap (the paper-gain
    AFSMC's validation TV) is 60.
    """
    points = {
        "afsmc": {
            1: [(50.0, 0.01, 55.0, 0.02), (80.0, 0.005, 85.0, 0.001)],
            2: [(55.0, 0.012, 52.0, 0.015), (70.0, 0.004, 75.0, 0.002)],
        },
        "lqr": {
            1: [(40.0, 0.03, 45.0, 0.03), (90.0, 0.002, 95.0, 0.002), (200.0, 0.001, 210.0, 0.001)],
            2: [(65.0, 0.02, 30.0, 0.0005)],  # over the cap on validation, best on test
        },
    }
    rows = []
    for label, seeds in points.items():
        for seed, trials in seeds.items():
            for i, (vtv, vrms, ttv, trms) in enumerate(trials):
                rows.append(
                    {
                        "controller": label,
                        "controller_name": label,
                        "seed": seed,
                        "trial": i,
                        "kind": "trial",
                        "params": "{}",
                        "pareto": True,
                        "validation_tv": vtv,
                        "validation_rms": vrms,
                        "validation_failures": 0.0,
                        "test_tv": ttv,
                        "test_rms": trms,
                        "test_failures": 0.0,
                    }
                )
        rows.append(
            {
                "controller": label,
                "controller_name": label,
                "seed": -1,
                "trial": -1,
                "kind": "paper",
                "params": "{}",
                "pareto": False,
                "validation_tv": 60.0 if label == "afsmc" else 70.0,
                "validation_rms": 0.011,
                "validation_failures": 0.0,
                "test_tv": 61.0,
                "test_rms": 0.011,
                "test_failures": 0.0,
            }
        )
    return choose_points(pd.DataFrame(rows), "afsmc")


def test_front_drops_dominated_points() -> None:
    table = _tune()
    afsmc = table[(table["controller"] == "afsmc") & (table["kind"] == "trial")]
    assert _front(afsmc)["test_tv"].tolist() == [52.0, 75.0, 85.0]  # (55, 0.02) is dominated


def test_the_chosen_points_come_from_validation() -> None:
    table = _tune()
    chosen = table[table["chosen"]].set_index("controller")
    # afsmc: seed 1 picks (50, .01), seed 2 picks (55, .012); the median is seed 1's
    assert chosen.loc["afsmc", ["seed", "validation_tv"]].tolist() == [1, 50.0]
    assert chosen.loc["lqr", ["seed", "validation_tv"]].tolist() == [1, 40.0]
    rows = {row[0]: row for row in chosen_table(table).rows}
    assert rows["afsmc"][3] == "0.02 / 55"
    assert rows["afsmc"][4] == ("0.0175 [0.015–0.02]", "2 of 2 seeds")
    assert rows["lqr"][4] == ("0.03 (1 seed)", "1 of 2 seeds")  # seed 2 is over the cap


def test_a_controller_with_no_point_within_the_cap_is_not_ranked() -> None:
    table = _tune()
    lqr = table["controller"] == "lqr"
    over = choose_points(
        table.assign(validation_tv=table["validation_tv"].where(~lqr, 500.0)), "afsmc"
    )
    rows = {row[0]: row for row in chosen_table(over).rows}
    assert rows["lqr"][1] == (NO_POINT, "")
    equal = equal_effort_table(over).rows[1]
    assert equal[2] == ("–", "none")
    section = fairness_section(_metrics(), over, Path("tune"))
    first = section.blocks[1]
    assert isinstance(first, Paragraph)
    assert f"Not ranked ({NO_POINT}): lqr." in first.text


def test_equal_effort_table_ranks_the_validation_picks_by_their_test_outcome() -> None:
    table = equal_effort_table(_tune())
    half, equal, double = table.rows
    assert half[1:] == [("–", "none"), ("–", "none")]  # nothing at validation TV ≤ 30
    assert equal[1:] == [("0.0175 [0.015–0.02]", "rank 1"), ("0.03 (1 seed)", "rank 2")]
    # cap 120: afsmc seeds pick (80, .005) → .001 and (70, .004) → .002; lqr seed 1 picks
    # (90, .002) → .002 and seed 2 (65, .02) → .0005
    assert double[1:] == [("0.0015 [0.001–0.002]", "rank 2"), ("0.00125 [5.00e−4–0.002]", "rank 1")]


def test_test_values_do_not_move_the_tables_choices() -> None:
    table = _tune()
    shuffled = table.assign(test_rms=table["test_rms"][::-1].to_numpy())
    again = choose_points(shuffled, "afsmc")
    assert again["chosen"].equals(table["chosen"])
    assert again["seed_choice"].equals(table["seed_choice"])


def test_no_cap_when_the_reference_fails() -> None:
    table = _tune()
    paper = (table["controller"] == "afsmc") & (table["kind"] == "paper")
    failed = choose_points(table.assign(validation_failures=np.where(paper, 1.0, 0.0)), "afsmc")
    assert equal_effort_table(failed).rows == []
    assert "No effort cap" in pareto_figure(failed).caption
    assert not failed["chosen"].any()


def test_figure_and_section() -> None:
    figure = pareto_figure(_tune())
    assert figure.uri.startswith("data:image/png;base64,")
    assert "validation TV(u) = 60 N" in figure.caption
    assert "1–3 trials per seed" in figure.caption
    section = fairness_section(_metrics(), _tune(), Path("tune"))
    kinds = [type(b).__name__ for b in section.blocks]
    assert kinds == ["Paragraph", "Paragraph", "EmbeddedFigure", "Table", "Table"]
    alone = fairness_section(_metrics(), None, Path("nowhere"))
    assert isinstance(alone.blocks[-1], Paragraph)
    assert alone.blocks[-1].note
    old = _tune().drop(columns=["validation_rms", "cap_tv"])
    stale = fairness_section(_metrics(), old, Path("old"))
    assert isinstance(stale.blocks[-1], Paragraph)
    assert "predate the train / validation / test split (no validation_rms, cap_tv)" in (
        stale.blocks[-1].text
    )


def test_pairs_never_join_runs_of_different_plants_or_tracks() -> None:
    from reports.sections.pareto import PAIR_KEYS, beats_reference

    assert {"plant", "track_limit", "scenario"} <= set(PAIR_KEYS)
    rows = [
        {"controller": c, "scenario": "axes", "plant": plant, "success": True, "rms_tail": rms}
        for c, plant, rms in (
            ("a", "paper", 1.0),
            ("a", "rigid", 3.0),
            ("b", "paper", 2.0),
            ("b", "rigid", 2.5),
        )
    ]
    count = beats_reference(pd.DataFrame(rows), "a", "b")
    assert count is not None
    assert count.pairs == 2  # one pair per plant, not four
    assert count.lower_rms == 1  # a is better on the paper plant only
