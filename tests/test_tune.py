"""afsmc-study tune: reproducible trials, resume without extra trials, tuned.toml → run."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from cli.main import main
from study.config import parse_config
from study.tune import tune
from study.tune_config import load_tune_config, parse_tune_config
from study.tuned_params import apply_tuned, read_tuned
from study.validation import ConfigError

TINY = """
[tune]
name = "tiny"
base = "smoke"
T = 1.0
tail_start = 0.5
seed = 3
trials = 4
population = 2
budget_controller = "lqr"

[train]
mass = { m1 = [1.0] }
initial_angles = [[0.2, 0.2]]

[test]
mass = { m1 = [1.5] }
initial_angles = [[-0.2, 0.3]]

[[controllers]]
name = "lqr"
space = { R = { low = 1e-3, high = 1.0, log = true } }

[[controllers]]
label = "smc-boundary"
name = "smc-boundary"
space = { K = { low = 0.5, high = 50.0, log = true }, boundary = { low = 0.01, high = 0.3 } }
"""

STUDY = """
[study]
name = "tiny-run"
[[controllers]]
name = "lqr"
[[controllers]]
name = "smc-boundary"
[simulation]
T = 0.5
[axes]
initial_angles = [[0.2, 0.2]]
"""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("tune")
    path = folder / "tiny.toml"
    path.write_text(TINY, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def tuned(tiny: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("tuned")
    tune(load_tune_config(tiny), out, progress=False)
    return out


def _trials(out: Path) -> pd.DataFrame:
    table = pd.read_parquet(out / "pareto.parquet")
    return table[table["kind"] == "trial"][
        ["controller", "trial", "params", "train_rms", "train_tv"]
    ].reset_index(drop=True)


def test_writes_every_trial_the_paper_point_and_one_choice_each(tuned: Path) -> None:
    table = pd.read_parquet(tuned / "pareto.parquet")
    assert sorted(table.groupby("controller").size().tolist()) == [5, 5]  # 4 trials + paper
    assert (table[table["pareto"]]["test_rms"].notna()).all()
    assert table.groupby("controller")["chosen"].sum().tolist() == [1, 1]
    chosen = read_tuned(tuned / "tuned.toml")
    assert set(chosen) == {"lqr", "smc-boundary"}
    assert set(chosen["smc-boundary"][1]) == {"K", "boundary"}


def test_choice_follows_the_budget_rule(tuned: Path) -> None:
    table = pd.read_parquet(tuned / "pareto.parquet")
    budget = table[(table["controller"] == "lqr") & (table["kind"] == "paper")]["test_tv"].iloc[0]
    assert (table["budget_tv"] == budget).all()
    for _, group in table[table["pareto"]].groupby("controller"):
        chosen = group[group["chosen"]].iloc[0]
        ok = group[(group["test_failures"] == 0) & (group["test_tv"] <= budget)]
        assert bool(chosen["within_budget"]) == (len(ok) > 0)
        if len(ok):
            assert chosen["test_rms"] == ok["test_rms"].min()


def test_same_seed_gives_the_same_trials(tiny: Path, tuned: Path, tmp_path: Path) -> None:
    tune(load_tune_config(tiny), tmp_path, progress=False)
    pd.testing.assert_frame_equal(_trials(tmp_path), _trials(tuned))


def test_another_seed_gives_other_trials(tiny: Path, tuned: Path, tmp_path: Path) -> None:
    other = tmp_path / "other.toml"
    other.write_text(TINY.replace("seed = 3", "seed = 4"), encoding="utf-8")
    tune(load_tune_config(other), tmp_path / "out", progress=False)
    assert not _trials(tmp_path / "out")["params"].equals(_trials(tuned)["params"])


def test_resume_adds_no_trials_and_a_larger_budget_completes(tiny: Path, tmp_path: Path) -> None:
    config = load_tune_config(tiny)
    tune(config, tmp_path, progress=False)
    first = _trials(tmp_path)
    tune(config, tmp_path, progress=False)  # resume: nothing left to do
    pd.testing.assert_frame_equal(_trials(tmp_path), first)
    tune(config, tmp_path, trials=5, progress=False)
    assert _trials(tmp_path).groupby("controller").size().tolist() == [5, 5]


def test_a_changed_config_is_refused(tiny: Path, tuned: Path, tmp_path: Path) -> None:
    changed = tmp_path / "changed.toml"
    changed.write_text(TINY.replace("high = 50.0", "high = 60.0"), encoding="utf-8")
    with pytest.raises(ValueError, match="tuned with another config"):
        tune(load_tune_config(changed), tuned, progress=False)


def test_a_tuned_label_falls_back_to_the_only_entry_of_that_name(tuned: Path) -> None:
    config = parse_config(
        STUDY.replace('name = "lqr"', 'name = "lqr"\nlabel = "lqr (Q, R)"'), file="study.toml"
    )
    labels = [e.label for e in apply_tuned(config, tuned / "tuned.toml").controllers]
    assert labels == ["lqr (Q, R) [tuned]", "smc-boundary [tuned]"]


def test_tuned_toml_round_trips_into_run_params(tuned: Path, tmp_path: Path) -> None:
    study = tmp_path / "study.toml"
    study.write_text(STUDY, encoding="utf-8")
    config = apply_tuned(parse_config(STUDY, file=str(study)), tuned / "tuned.toml")
    chosen = read_tuned(tuned / "tuned.toml")
    for entry in config.controllers:
        assert entry.label.endswith(" [tuned]")
        assert entry.params == chosen[entry.label.removesuffix(" [tuned]")][1]
    code = main(
        [
            "run",
            str(study),
            "--out",
            str(tmp_path / "res"),
            "--params",
            str(tuned / "tuned.toml"),
            "--no-report",
            "--no-progress",
            "--jobs",
            "1",
        ]
    )
    assert code == 0
    table = pd.read_parquet(tmp_path / "res" / "metrics.parquet")
    stored = table.set_index("controller")["param_K"]["smc-boundary [tuned]"]
    assert stored == chosen["smc-boundary"][1]["K"]


def test_unknown_label_or_parameter_is_a_clear_error(tuned: Path, tmp_path: Path) -> None:
    text = (tuned / "tuned.toml").read_text(encoding="utf-8")
    config = parse_config(
        STUDY.replace('name = "lqr"\n[[', "[[", 1).replace(
            "[[controllers]]\n[[controllers]]", "[[controllers]]"
        ),
        file="study.toml",
    )
    with pytest.raises(ConfigError, match=r"controllers\.lqr: unknown controller 'lqr' \(0"):
        apply_tuned(config, tuned / "tuned.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('"R" =', '"Rx" ='), encoding="utf-8")
    with pytest.raises(ConfigError, match=r"controllers\.lqr\.params.*Rx"):
        apply_tuned(parse_config(STUDY, file="study.toml"), bad)


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("high = 50.0", "high = 0.1", r"controllers\[1\]\.space\.K\.high"),
        ("low = 1e-3", "low = -1.0", r"controllers\[0\]\.space\.R\.low"),
        ("space = { R", "space = { Rq", r"controllers\[0\]\.space\.Rq"),
        ('budget_controller = "lqr"', 'budget_controller = "x"', r"tune\.budget_controller"),
        ("m1 = [1.5]", "m1 = [1.0]", r"test"),
    ],
)
def test_bad_tune_configs_name_the_field(old: str, new: str, field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        parse_tune_config(
            TINY.replace(old, new, 1).replace("[[-0.2, 0.3]]", "[[0.2, 0.2]]")
            if "m1 = [1.0]" in new
            else TINY.replace(old, new, 1),
            file="t.toml",
        )


@pytest.mark.parametrize("encoding", ["latin-1", "utf-16"])
def test_undecodable_tune_and_tuned_files_name_the_file_and_byte(
    tmp_path: Path, encoding: str
) -> None:
    file = tmp_path / "tuned.toml"
    file.write_bytes('[controllers.afsmc]\nname = "afsmc"\n# é\n'.encode(encoding))
    for read in (read_tuned, load_tune_config):
        with pytest.raises(ConfigError, match=r"\(encoding\).*expected a UTF-8 text file") as info:
            read(file)
        assert str(file) in str(info.value)
    assert main(["run", "smoke", "--params", str(file), "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()  # refused before anything was written
