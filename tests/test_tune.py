"""afsmc-study tune: reproducible trials, resume without extra trials, tuned.toml → run."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pytest
from parquet_damage import flip_value_byte, rewrite

from afsmc_study.main import main
from reports.sections.pareto import load_tune_table
from study.config.study_config import parse_config
from study.config.validation import ConfigError
from study.store.recorded_table import DamagedTableError
from study.tune.config import load_tune_config, parse_tune_config
from study.tune.search import tune
from study.tune.tuned_params import apply_tuned, read_tuned

TINY = """
[tune]
name = "tiny"
base = "smoke"
T = 1.0
tail_start = 0.5
seeds = [3, 4]
trials_per_dimension = 4
population = 2
budget_controller = "lqr"

[train]
mass = { m1 = [1.0] }
initial_angles = [[0.2, 0.2]]

[validation]
mass = { m1 = [1.25] }
initial_angles = [[0.1, -0.2]]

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
        ["controller", "seed", "trial", "params", "train_rms", "train_tv"]
    ].reset_index(drop=True)


def test_writes_every_trial_of_every_seed_the_paper_point_and_one_choice_each(
    tuned: Path,
) -> None:
    table = pd.read_parquet(tuned / "pareto.parquet")
    trials = table[table["kind"] == "trial"]
    # trials_per_dimension = 4: lqr searches 1 parameter, smc-boundary 2; two seeds each
    sizes = trials.groupby(["controller", "seed"]).size().to_dict()
    assert sizes == {("lqr", 3): 4, ("lqr", 4): 4, ("smc-boundary", 3): 8, ("smc-boundary", 4): 8}
    paper = table[table["kind"] == "paper"]
    assert sorted(paper["controller"]) == ["lqr", "smc-boundary"]
    assert (paper["seed"] == -1).all()
    assert trials["train_rms"].notna().all()
    held_out = table[table["pareto"] | (table["kind"] == "paper")]
    for column in ("validation_rms", "validation_tv", "test_rms", "test_tv"):
        assert held_out[column].notna().all(), column
        assert table[~table["pareto"] & (table["kind"] == "trial")][column].isna().all()
    assert (table.groupby("controller")["chosen"].sum() <= 1).all()
    chosen = read_tuned(tuned / "tuned.toml")
    assert set(chosen) == set(table[table["chosen"]]["controller"])
    if "smc-boundary" in chosen:
        assert set(chosen["smc-boundary"][1]) == {"K", "boundary"}
    summary = pd.read_csv(tuned / "tuned-summary.csv")
    assert summary["controller"].tolist() == ["lqr", "smc-boundary"]


def test_choice_follows_the_validation_rule(tuned: Path) -> None:
    table = pd.read_parquet(tuned / "pareto.parquet")
    paper = table[(table["controller"] == "lqr") & (table["kind"] == "paper")].iloc[0]
    cap = paper["validation_tv"]
    assert paper["validation_failures"] == 0
    assert (table["cap_tv"] == cap).all()
    for (label, seed), group in table[table["pareto"]].groupby(["controller", "seed"]):
        ok = group[(group["validation_failures"] == 0) & (group["validation_tv"] <= cap)]
        picks = group[group["seed_choice"]]
        assert len(picks) == (1 if len(ok) else 0), (label, seed)
        if len(ok):
            assert picks["validation_rms"].iloc[0] == ok["validation_rms"].min()
    for label, group in table[table["seed_choice"]].groupby("controller"):
        values = sorted(group["validation_rms"])
        chosen = group[group["chosen"]]
        assert len(chosen) == 1
        assert chosen["validation_rms"].iloc[0] == values[(len(values) - 1) // 2], label
    text = (tuned / "tuned.toml").read_text(encoding="utf-8")
    assert "validation" in text.splitlines()[1]  # the rule, stated first, names validation
    assert 'rule = "validation only' in text


def test_same_seed_gives_the_same_trials(tiny: Path, tuned: Path, tmp_path: Path) -> None:
    tune(load_tune_config(tiny), tmp_path, progress=False)
    pd.testing.assert_frame_equal(_trials(tmp_path), _trials(tuned))
    first = pd.read_parquet(tuned / "pareto.parquet").drop(columns="fingerprint")
    again = pd.read_parquet(tmp_path / "pareto.parquet").drop(columns="fingerprint")
    pd.testing.assert_frame_equal(first, again)  # bit for bit, held-out columns included


def test_another_seed_gives_other_trials(tiny: Path, tuned: Path, tmp_path: Path) -> None:
    other = tmp_path / "other.toml"
    other.write_text(TINY.replace("seeds = [3, 4]", "seeds = [5, 6]"), encoding="utf-8")
    tune(load_tune_config(other), tmp_path / "out", progress=False)
    assert not _trials(tmp_path / "out")["params"].equals(_trials(tuned)["params"])


def test_every_family_gets_the_same_sampler_seed(tmp_path: Path) -> None:
    twin = TINY.replace(
        '[[controllers]]\nlabel = "smc-boundary"',
        '[[controllers]]\nlabel = "lqr-twin"\nname = "lqr"\n'
        "space = { R = { low = 1e-3, high = 1.0, log = true } }\n\n"
        '[[controllers]]\nlabel = "smc-boundary"',
    )
    config = parse_tune_config(twin, file=str(tmp_path / "twin.toml"))
    tune(config, tmp_path, progress=False)
    trials = _trials(tmp_path)
    mine = trials[trials["controller"] == "lqr"][["seed", "trial", "params"]]
    twin_trials = trials[trials["controller"] == "lqr-twin"][["seed", "trial", "params"]]
    # same space, same seeds, another label: the same points (no label in the sampler seed)
    pd.testing.assert_frame_equal(mine.reset_index(drop=True), twin_trials.reset_index(drop=True))
    assert mine.groupby("seed")["params"].apply(tuple).nunique() == 2  # the seeds differ


def test_resume_adds_no_trials_and_a_larger_budget_completes(tiny: Path, tmp_path: Path) -> None:
    config = load_tune_config(tiny)
    tune(config, tmp_path, progress=False)
    first = _trials(tmp_path)
    tune(config, tmp_path, progress=False)  # resume: nothing left to do
    pd.testing.assert_frame_equal(_trials(tmp_path), first)
    tune(config, tmp_path, trials_per_dimension=5, progress=False)
    sizes = _trials(tmp_path).groupby(["controller", "seed"]).size().tolist()
    assert sizes == [5, 5, 10, 10]
    with pytest.raises(ValueError, match=r"--trials-per-dimension: got 0"):
        tune(config, tmp_path, trials_per_dimension=0, progress=False)


def test_a_seed_added_on_resume_keeps_the_other_seeds_trials(
    tiny: Path, tuned: Path, tmp_path: Path
) -> None:
    more = tmp_path / "more.toml"
    more.write_text(TINY.replace("seeds = [3, 4]", "seeds = [3, 4, 9]"), encoding="utf-8")
    folder = tmp_path / "out"
    tune(load_tune_config(tiny), folder, progress=False)
    tune(load_tune_config(more), folder, progress=False)
    trials = _trials(folder)
    assert sorted(trials["seed"].unique()) == [3, 4, 9]
    pd.testing.assert_frame_equal(
        trials[trials["seed"] != 9].reset_index(drop=True), _trials(tuned)
    )


def test_a_changed_config_is_refused(tiny: Path, tuned: Path, tmp_path: Path) -> None:
    for old, new in (
        ("high = 50.0", "high = 60.0"),
        ("m1 = [1.25]", "m1 = [1.3]"),  # the validation set is part of the fingerprint
    ):
        changed = tmp_path / "changed.toml"
        changed.write_text(TINY.replace(old, new), encoding="utf-8")
        with pytest.raises(ValueError, match="tuned with another config"):
            tune(load_tune_config(changed), tuned, progress=False)


def test_a_tuned_label_falls_back_to_the_only_entry_of_that_name(tuned: Path) -> None:
    config = parse_config(
        STUDY.replace('name = "lqr"', 'name = "lqr"\nlabel = "lqr (Q, R)"'), file="study.toml"
    )
    applied = apply_tuned(config, tuned / "tuned.toml")
    labels = [e.label for e in applied.controllers]
    assert labels == ["lqr (Q, R) [tuned]", "smc-boundary [tuned]"]
    assert config.report.reference == "lqr (Q, R)"
    assert applied.report.reference == "lqr (Q, R) [tuned]"  # the reference follows its label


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
        ("seeds = [3, 4]", "seeds = []", r"tune\.seeds: got \[\], expected a non-empty list"),
        ("seeds = [3, 4]", "seeds = [3, 3]", r"tune\.seeds\[1\]: got 3.*repeats item 0"),
        ("seeds = [3, 4]", "seeds = [3, -1]", r"tune\.seeds\[1\]: got -1, expected an integer ≥ 0"),
        ("seeds = [3, 4]", "seed = 3", r"tune\.seed: got 3, expected seeds = \[\.\.\.\]"),
        (
            "seeds = [3, 4]",
            "seeds = [3, 4294967296]",  # Optuna's sampler seeds numpy's 32-bit MT19937
            r"tune\.seeds\[1\]: got 4294967296, expected an integer ≥ 0 and ≤ 4,294,967,295",
        ),
        ("trials_per_dimension = 4", "trials = 4", r"tune\.trials: .*trials_per_dimension"),
        ("trials_per_dimension = 4", "trials_per_dimension = 0", r"trials_per_dimension: got 0"),
        (
            "trials_per_dimension = 4",
            "trials_per_dimension = 1000000000000",
            r"tune\.trials_per_dimension: got 1000000000000, expected an integer ≥ 1 and ≤ 10,000",
        ),
        (
            "T = 1.0",
            "T = 1e9",
            r"tune\.T: got 1000000000\.0, expected a duration giving ≤ 2,000,000 samples",
        ),
        (
            "[validation]\nmass = { m1 = [1.25] }\ninitial_angles = [[0.1, -0.2]]\n",
            "",
            r"validation",
        ),
    ],
)
def test_bad_tune_configs_name_the_field(old: str, new: str, field: str) -> None:
    assert old in TINY
    with pytest.raises(ConfigError, match=field):
        parse_tune_config(TINY.replace(old, new, 1), file="t.toml")


def test_a_trial_budget_over_the_maximum_is_refused(tmp_path: Path) -> None:
    from study.errors import UsageError

    config = parse_tune_config(TINY, file="t.toml")
    with pytest.raises(UsageError, match=r"--trials-per-dimension: got 10+, expected .*≤ 10,000"):
        tune(config, tmp_path / "out", trials_per_dimension=10**12)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("first", "second", "old", "new"),
    [
        (
            "train",
            "validation",
            "m1 = [1.25] }\ninitial_angles = [[0.1, -0.2]]",
            "m1 = [1.0] }\ninitial_angles = [[0.2, 0.2]]",
        ),
        (
            "validation",
            "test",
            "m1 = [1.5] }\ninitial_angles = [[-0.2, 0.3]]",
            "m1 = [1.25, 2.0] }\ninitial_angles = [[0.1, -0.2]]",
        ),
        (
            "train",
            "test",
            "m1 = [1.5] }\ninitial_angles = [[-0.2, 0.3]]",
            "m1 = [1.0] }\ninitial_angles = [[0.2, 0.2]]",
        ),
    ],
)
def test_a_scenario_in_two_sets_is_an_error_naming_both_and_the_scenario(
    first: str, second: str, old: str, new: str
) -> None:
    assert old in TINY
    with pytest.raises(ConfigError) as info:
        parse_tune_config(TINY.replace(old, new, 1), file="t.toml")
    message = str(info.value)
    assert message.startswith(f"t.toml: {second}: [{first}] and [{second}] share the scenario")
    assert "q(0) = (" in message
    assert "mass factors (m0, m1, l) = (1, " in message


def test_a_disturbance_is_compared_by_content_not_label() -> None:
    step = '{{ label = "{}", kind = "step", amplitude = [0.1, 0.1], t_on = 0.5 }}'
    text = TINY.replace("[train]\n", f"[train]\ndisturbance = [{step.format('a')}]\n").replace(
        "[test]\nmass = { m1 = [1.5] }\ninitial_angles = [[-0.2, 0.3]]",
        f"[test]\ndisturbance = [{step.format('b')}]\nmass = {{ m1 = [1.0] }}\n"
        "initial_angles = [[0.2, 0.2]]",
    )
    with pytest.raises(
        ConfigError,
        match=r"\[train\] and \[test\] share the scenario "
        r"disturbance 'b'",
    ):
        parse_tune_config(text, file="t.toml")
    parse_tune_config(  # another step time: another scenario
        text.replace(
            '"b", kind = "step", amplitude = [0.1, 0.1], t_on = 0.5',
            '"b", kind = "step", amplitude = [0.1, 0.1], t_on = 0.6',
        ),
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


@pytest.mark.parametrize(
    ("case", "content"),
    [
        ("folder", None),
        ("device", None),
        ("nominal", '[controllers.afsmc]\nname = "afsmc"\nparams = { nominal = 1.0 }\n'),
    ],
)
def test_bad_params_files_are_bad_input(tmp_path: Path, case: str, content: str | None) -> None:
    file = {"folder": tmp_path, "device": Path("/dev/zero")}.get(case, tmp_path / "p.toml")
    if content is not None:
        file.write_text(content)
    assert main(["run", "smoke", "--params", str(file), "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()  # refused before anything was written
    if case == "nominal":
        with pytest.raises(ConfigError, match=r"controllers\.afsmc\.params\.nominal: got 1\.0"):
            read_tuned(file)


@pytest.mark.parametrize(
    "content",
    ["secret-token: 1234\n", '[project]\nname = "secret-token"\n', b"secret-token\xff\n"],
)
def test_a_base_that_is_not_a_study_config_is_named_not_echoed(
    tmp_path: Path, content: str | bytes
) -> None:
    other = tmp_path / "notes.txt"
    if isinstance(content, bytes):
        other.write_bytes(content)
    else:
        other.write_text(content)
    file = tmp_path / "t.toml"
    file.write_text(TINY.replace('base = "smoke"', f'base = "{other}"', 1))
    with pytest.raises(ConfigError) as info:
        load_tune_config(file)
    message = str(info.value)
    assert message.startswith(f"{file}: tune.base: {other} is not a valid study config")
    assert "secret-token" not in message
    assert main(["tune", str(file), "--out", str(tmp_path / "o")]) == 2


def test_the_tune_schema_declares_exactly_the_parsers_keys() -> None:
    from study.config.schema import render_rst
    from study.tune import config as tune_config
    from study.tune.schema import TUNE_SCHEMA

    keys = {table.path: sorted(table.key_names) for table in TUNE_SCHEMA}
    assert keys == {
        "(top level)": sorted(tune_config.SECTIONS),
        "tune": sorted(tune_config.TUNE_KEYS),
        "controllers": sorted(tune_config.CONTROLLER_KEYS),
        "controllers.space.<parameter>": sorted(tune_config.DIMENSION_KEYS),
    }
    assert render_rst(TUNE_SCHEMA).count(".. list-table::") == len(TUNE_SCHEMA)


def _edit_rms(table: pa.Table) -> pa.Table:
    column = table.schema.get_field_index("test_rms")
    values = [v if v is None else v / 10 for v in table.column(column).to_pylist()]
    return table.set_column(column, "test_rms", pa.array(values, pa.float64()))


def _unrecord(folder: Path) -> None:
    meta = json.loads((folder / "tune.json").read_text())
    del meta["pareto_table"]
    (folder / "tune.json").write_text(json.dumps(meta))


DAMAGES = {
    "flipped byte": (lambda f: flip_value_byte(f / "pareto.parquet", "train_rms"), "checksum"),
    "edited value": (lambda f: rewrite(f / "pareto.parquet", _edit_rms), "SHA-256"),
    "older folder": (_unrecord, "records no 'pareto_table'"),
}


@pytest.mark.parametrize("damage", list(DAMAGES))
def test_a_damaged_tune_table_is_refused_by_name_and_a_rerun_rewrites_it(
    tiny: Path, tuned: Path, tmp_path: Path, damage: str
) -> None:
    out = tmp_path / "tuned"
    shutil.copytree(tuned, out)
    change, words = DAMAGES[damage]
    change(out)
    with pytest.raises(DamagedTableError) as refused:
        load_tune_table(out)
    message = str(refused.value)
    assert str(out / "pareto.parquet") in message
    assert words in message
    assert "afsmc-study tune" in message  # how to fix it
    tune(load_tune_config(tiny), out, progress=False)  # the trials reused, the table rewritten
    again = load_tune_table(out)
    assert again is not None
    pd.testing.assert_frame_equal(again, pd.read_parquet(tuned / "pareto.parquet"))
