"""study.tune.choice: the chosen points depend on the validation columns and never on the test.

Synthetic tune tables (three controllers, three seeds, random objectives): perturbing every
test column arbitrarily leaves every choice as it was, while a change of one validation value
moves it; a controller with no point within the cap is reported, never ranked.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from study.config.study_config import parse_config
from study.config.validation import ConfigError
from study.design.scenarios import count_runs, expand_runs
from study.tune.choice import (
    NO_CAP,
    NO_POINT,
    choose_points,
    effort_cap,
    seed_choices,
    tuned_summary,
)
from study.tune.config import load_tune_config
from study.tune.tuned_params import apply_tuned, read_tuned, write_tuned

SEEDS = (11, 12, 13)
CAP = 100.0
SETS = ("train", "validation", "test")


def _table(
    rng: np.random.Generator, labels: tuple[str, ...] = ("afsmc", "lqr", "sta-smc")
) -> pd.DataFrame:
    """Per (controller, seed) 12 trials, half of them Pareto, and one paper point each."""
    rows = []
    for label in labels:
        for seed in SEEDS:
            for trial in range(12):
                row = {
                    "controller": label,
                    "seed": seed,
                    "trial": trial,
                    "kind": "trial",
                    "pareto": trial % 2 == 0,
                    "controller_name": label,
                    "params": json.dumps({"x": float(rng.uniform())}),
                }
                for name in SETS:
                    held = name == "train" or row["pareto"]
                    row[f"{name}_rms"] = float(rng.uniform(0.001, 0.1)) if held else math.nan
                    row[f"{name}_tv"] = float(rng.uniform(10.0, 200.0)) if held else math.nan
                    row[f"{name}_failures"] = float(rng.random() < 0.1) if held else math.nan
                rows.append(row)
        paper = {"controller": label, "seed": -1, "trial": -1, "kind": "paper", "pareto": False}
        paper.update(controller_name=label, params="{}")
        for name in SETS:
            paper.update({f"{name}_rms": 0.05, f"{name}_tv": CAP, f"{name}_failures": 0.0})
        rows.append(paper)
    return pd.DataFrame(rows)


def _picks(table: pd.DataFrame) -> tuple[list[int], list[int]]:
    chosen = choose_points(table, "afsmc")
    return (
        chosen.index[chosen["seed_choice"]].tolist(),
        chosen.index[chosen["chosen"]].tolist(),
    )


@pytest.mark.parametrize("seed", range(5))
def test_no_test_value_can_change_the_choice(seed: int) -> None:
    rng = np.random.default_rng(seed)
    table = _table(rng)
    before = _picks(table)
    assert len(before[1]) == 3  # one point per controller
    perturbed = table.copy()
    n = len(perturbed)
    perturbed["test_rms"] = rng.uniform(0.0, 10.0, n)
    perturbed["test_tv"] = rng.uniform(0.0, 1e6, n)
    perturbed["test_failures"] = rng.integers(0, 5, n).astype(float)
    assert _picks(perturbed) == before
    # the test columns are reported: the summary does see them
    assert not tuned_summary(choose_points(perturbed, "afsmc"))["test_rms"].equals(
        tuned_summary(choose_points(table, "afsmc"))["test_rms"]
    )


@pytest.mark.parametrize("seed", range(5))
def test_a_validation_value_does_change_it(seed: int) -> None:
    table = _table(np.random.default_rng(seed))
    seed_picks, chosen = _picks(table)
    better = table.copy()
    other = better.index[
        (better["controller"] == "afsmc")
        & (better["seed"] == SEEDS[0])
        & better["pareto"]
        & ~better.index.isin(seed_picks)
    ][0]
    better.loc[other, ["validation_rms", "validation_tv", "validation_failures"]] = [0, 1, 0]
    assert other in _picks(better)[0]
    assert other not in seed_picks
    over = table.copy()
    over.loc[chosen[0], "validation_tv"] = 2 * CAP  # the chosen one breaks the cap
    assert chosen[0] not in _picks(over)[1]


def test_the_choice_is_the_rule() -> None:
    table = choose_points(_table(np.random.default_rng(7)), "afsmc")
    assert (table["cap_tv"] == CAP).all()
    for (label, seed), group in table[table["kind"] == "trial"].groupby(["controller", "seed"]):
        ok = group[
            group["pareto"] & (group["validation_failures"] == 0) & (group["validation_tv"] <= CAP)
        ]
        pick = group[group["seed_choice"]]
        assert len(pick) == int(len(ok) > 0)
        if len(ok):
            assert pick["validation_rms"].iloc[0] == ok["validation_rms"].min(), (label, seed)
    for label, group in table[table["seed_choice"]].groupby("controller"):
        chosen = group[group["chosen"]]
        assert len(chosen) == 1
        below = (group["validation_rms"] < chosen["validation_rms"].iloc[0]).sum()
        assert below == (len(group) - 1) // 2, label  # the (lower) median seed


def test_a_controller_with_no_point_within_the_cap_is_not_ranked(tmp_path: Path) -> None:
    table = _table(np.random.default_rng(3))
    lqr = (table["controller"] == "lqr") & (table["kind"] == "trial")
    table.loc[lqr, "validation_tv"] = 2 * CAP
    table.loc[lqr, "test_tv"] = 1.0  # within the cap on test: must not matter
    chosen = choose_points(table, "afsmc")
    assert not chosen[chosen["controller"] == "lqr"][["seed_choice", "chosen"]].any().any()
    summary = tuned_summary(chosen).set_index("controller")
    assert summary.loc["lqr", "status"] == NO_POINT
    assert summary.loc["lqr", "seeds_within_cap"] == 0
    assert math.isnan(summary.loc["lqr", "test_rms"])
    assert summary.loc["afsmc", "status"] == "chosen"
    config = load_tune_config("tune-smoke")
    write_tuned(tuned_summary(chosen), tmp_path / "tuned.toml", config)
    text = (tmp_path / "tuned.toml").read_text(encoding="utf-8")
    assert f'"lqr" = "{NO_POINT}"' in text
    assert set(read_tuned(tmp_path / "tuned.toml")) == {"afsmc", "sta-smc"}


def test_no_cap_when_the_budget_controllers_paper_point_fails(tmp_path: Path) -> None:
    table = _table(np.random.default_rng(4))
    paper = (table["controller"] == "afsmc") & (table["kind"] == "paper")
    table.loc[paper, "validation_failures"] = 1.0
    assert math.isnan(effort_cap(table, "afsmc"))
    assert not seed_choices(table, math.nan).any()
    chosen = choose_points(table, "afsmc")
    assert not chosen["chosen"].any()
    summary = tuned_summary(chosen)
    assert (summary["status"] == NO_CAP).all()
    write_tuned(summary, tmp_path / "tuned.toml", load_tune_config("tune-smoke"))
    assert read_tuned(tmp_path / "tuned.toml") == {}
    study = parse_config('[[controllers]]\nname = "lqr"\n[axes]\n', file="s.toml")
    with pytest.raises(ConfigError, match=r"controllers: got \{\}, expected at least one tuned"):
        apply_tuned(study, tmp_path / "tuned.toml")


def test_the_summary_spreads_the_per_seed_choices() -> None:
    chosen = choose_points(_table(np.random.default_rng(5)), "afsmc")
    summary = tuned_summary(chosen).set_index("controller")
    for label, row in summary.iterrows():
        picks = chosen[(chosen["controller"] == label) & chosen["seed_choice"]]
        assert row["seeds"] == len(SEEDS)
        assert row["seeds_within_cap"] == len(picks)
        assert row["test_rms_min"] == picks["test_rms"].min()
        assert row["test_rms_max"] == picks["test_rms"].max()
        assert row["test_rms_median"] == picks["test_rms"].median()
        assert row["test_rms_min"] <= row["test_rms"] <= row["test_rms_max"]


def test_a_scenario_restricted_to_a_tuned_controller_keeps_its_runs(tmp_path: Path) -> None:
    study = parse_config(
        '[[controllers]]\nname = "smc"\n[[controllers]]\nname = "lqr"\n'
        '[[scenarios]]\nlabel = "only-smc"\ncontrollers = ["smc"]\n',
        file="s.toml",
    )
    tuned = tmp_path / "tuned.toml"
    tuned.write_text('[controllers.smc]\nname = "smc"\nparams = { }\n', encoding="utf-8")
    applied = apply_tuned(study, tuned)
    assert applied.scenarios[0].controllers == ("smc [tuned]",)
    runs = expand_runs(applied)
    assert [run.controller.label for run in runs] == ["smc [tuned]"]
    assert count_runs(applied) == len(runs) == len(expand_runs(study)) == 1
