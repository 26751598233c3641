"""Thresholds and ``afsmc-study check``: selection, aggregates, bounds, file validation."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from afsmc_study.main import main
from reports.check.folder import aggregate, evaluate, select_runs
from reports.check.thresholds import (
    DEFAULT_THRESHOLDS,
    ThresholdError,
    load_thresholds,
    parse_thresholds,
)
from study.design.scenarios import SCENARIO_COLUMNS
from study.sim.metrics import METRIC_COLUMNS
from study.store.metrics_table import MANIFEST_KEY, write_metrics_table

NAN = math.nan


@pytest.fixture
def table() -> pd.DataFrame:
    """Six runs with known values: two controllers, two disturbances, three mass factors."""
    return pd.DataFrame(
        {
            "run_id": [f"r{i}" for i in range(6)],
            "controller": ["a", "a", "a", "b", "b", "b"],
            "disturbance": ["none", "none", "step", "none", "none", "step"],
            "m1_factor": [1.0, 2.0, 1.0, 1.0, 2.0, 1.0],
            "nominal": [True, False, False, True, False, False],
            "success": [True, True, False, True, True, True],
            "u_tv": [10.0, 20.0, NAN, 1000.0, 3000.0, 2000.0],
            "rms_tail_q1": [0.01, 0.03, NAN, 0.001, 0.002, 0.004],
            "rms_tail_q2": [0.01, 0.03, NAN, 0.001, 0.002, 0.004],
            "rms_tail": [0.01, 0.03, NAN, 0.001, 0.002, 0.004],
        }
    )


def write_results(folder: Path, table: pd.DataFrame, study: str = "t") -> None:
    """A finished results folder holding ``table``: the table and its record in the manifest."""
    record = write_metrics_table(folder, table)
    manifest = {"study": study, "complete": True, MANIFEST_KEY: record}
    (folder / "manifest.json").write_text(json.dumps(manifest))


@pytest.fixture
def results_dir(tmp_path: Path, table: pd.DataFrame) -> Path:
    folder = tmp_path / "results"
    folder.mkdir()
    write_results(folder, table)
    return folder


def _one(text: str):
    return parse_thresholds(text, "t.toml").checks[0]


def test_select_equality_list_and_range(table: pd.DataFrame) -> None:
    assert list(select_runs(table, ["a"], {})["run_id"]) == ["r0", "r1", "r2"]
    assert list(select_runs(table, [], {"disturbance": "step"})["run_id"]) == ["r2", "r5"]
    assert list(select_runs(table, ["a", "b"], {"m1_factor": [2]})["run_id"]) == ["r1", "r4"]
    in_range = select_runs(table, ["b"], {"m1_factor": {"min": 1.5}, "disturbance": "none"})
    assert list(in_range["run_id"]) == ["r4"]
    assert list(select_runs(table, [], {"m1_factor": {"max": 1.0}, "nominal": True})["run_id"]) == [
        "r0",
        "r3",
    ]
    with pytest.raises(KeyError):
        select_runs(table, [], {"no_such_column": 1})


def test_aggregates_compute_what_they_claim(table: pd.DataFrame) -> None:
    u = table[table["controller"] == "b"]["u_tv"]
    assert aggregate(u, "median") == 2000.0
    assert aggregate(u, "mean") == 2000.0
    assert aggregate(u, "min") == 1000.0
    assert aggregate(u, "max") == 3000.0
    a = table[table["controller"] == "a"]
    assert aggregate(a["u_tv"], "median") == 15.0  # the failed run's NaN is left out
    assert aggregate(a["success"], "rate") == pytest.approx(2 / 3)  # but counts in a rate
    assert math.isnan(aggregate(pd.Series([NAN, NAN]), "median"))


def test_ratio_divides_the_two_controllers_aggregates(table: pd.DataFrame) -> None:
    check = _one(
        '[[check]]\nname = "r"\ncontroller = "b"\nversus = "a"\nwhere = { disturbance = "none" }'
        '\nmetric = "u_tv"\naggregate = "ratio"\nof = "median"\nmin = 100\n'
    )
    result = evaluate(check, table)
    assert result.measured == pytest.approx(np.median([1000, 3000]) / np.median([10, 20]))
    assert result.passed
    assert result.n_runs == 2


def test_bound_met_passes_and_violated_fails(table: pd.DataFrame) -> None:
    text = '[[check]]\nname = "x"\ncontroller = "a"\nmetric = "u_tv"\naggregate = "max"\n'
    assert evaluate(_one(text + "max = 20.0\n"), table).passed  # bounds are inclusive
    violated = evaluate(_one(text + "max = 19.9\n"), table)
    assert not violated.passed
    assert violated.measured == 20.0
    assert not evaluate(_one(text + "min = 25\n"), table).passed
    assert evaluate(_one(text + "min = 5\nmax = 25\n"), table).passed


def test_success_rate_and_min_runs(table: pd.DataFrame) -> None:
    rate = '[[check]]\nname = "s"\ncontroller = "a"\naggregate = "rate"\nmin = 1.0\n'
    result = evaluate(_one(rate), table)
    assert result.measured == pytest.approx(2 / 3)
    assert not result.passed
    empty = evaluate(_one(rate.replace('"a"', '"nobody"')), table)
    assert not empty.passed
    assert "0 runs selected" in empty.reason
    few = '[[check]]\nname = "f"\ncontroller = "b"\naggregate = "rate"\nmin = 0\nmin_runs = 4\n'
    assert not evaluate(_one(few), table).passed


def test_stored_tail_rms_and_nan_measurement(results_dir: Path, table: pd.DataFrame) -> None:
    from reports.data.result_set import load_result_set
    from study.errors import UsageError

    df = load_result_set(results_dir).metrics
    check = _one(
        '[[check]]\nname = "t"\ncontroller = "a"\nmetric = "rms_tail"\n'
        'aggregate = "median"\nmax = 1\n'
    )
    assert evaluate(check, df).measured == pytest.approx(0.02)
    failed_only = _one(
        '[[check]]\nname = "n"\ncontroller = "a"\nwhere = { disturbance = "step" }'
        '\nmetric = "u_tv"\naggregate = "median"\nmax = 1e9\n'
    )
    result = evaluate(failed_only, df)
    assert not result.passed
    assert "no finite value" in result.reason
    # rms_tail is a stored metric: a table without it (an older engine's) is refused, not derived
    write_results(results_dir, table.drop(columns="rms_tail"))
    with pytest.raises(UsageError, match=r"no 'rms_tail' column.*older afsmc-study"):
        load_result_set(results_dir)


@pytest.mark.parametrize(
    ("body", "field", "value"),
    [
        ('name = "x"\nmetric = "u_tv"\naggregate = "average"\nmax = 1', "aggregate", "average"),
        ('name = "x"\nmetric = "u_tv"\naggregate = "max"', "min/max", "None"),
        ('name = "x"\nmetric = "u_tv"\naggregate = "max"\nmax = "big"', "max", "big"),
        ('name = "x"\nmetric = "u_tv"\naggregate = "max"\nmin = 2\nmax = 1', "min", "2.0"),
        ('name = "x"\nmetric = "u_tv"\naggregate = "max"\nmax = 1\nbound = 3', "bound", "3"),
        ('name = "x"\nmetric = "u_tv"\naggregate = "ratio"\nmax = 1', "versus", "None"),
        ('name = "x"\nmetric = "u_tv"\naggregate = "max"\nmax = 1\nversus = "a"', "versus", "a"),
        (
            'name = "x"\nmetric = "u_tv"\naggregate = "max"\nmax = 1\nwhere = { m1 = { lo = 1 } }',
            "where.m1",
            "lo",
        ),
        (
            'name = "x"\nmetric = "u_tv"\naggregate = "max"\nmax = 1\ncontroller = 3',
            "controller",
            "3",
        ),
        ('name = "x"\nmetric = "u_tv"\naggregate = "max"\nmax = 1\nmin_runs = 0', "min_runs", "0"),
    ],
)
def test_bad_entry_names_file_entry_field_and_value(body: str, field: str, value: str) -> None:
    with pytest.raises(ThresholdError) as info:
        parse_thresholds("[[check]]\n" + body + "\n", "bad.toml")
    message = str(info.value)
    assert message.startswith("bad.toml: check[0] (x)")
    assert f"field {field!r}" in message
    assert value in message
    assert info.value.field == field


def test_bad_file_level_errors() -> None:
    with pytest.raises(ThresholdError, match=r"bad.toml: field 'TOML syntax'"):
        parse_thresholds("[[check]\nname = 1", "bad.toml")
    with pytest.raises(ThresholdError, match=r"field 'checks'.*no such top-level key"):
        parse_thresholds("[[checks]]\nname = 'x'\n", "bad.toml")
    with pytest.raises(ThresholdError, match=r"field 'check'.*at least one"):
        parse_thresholds("study = 'smoke'\n", "bad.toml")
    twice = '[[check]]\nname = "x"\naggregate = "rate"\nmin = 1\n'
    with pytest.raises(ThresholdError, match=r"check\[1\] \(x\), field 'name'.*used once"):
        parse_thresholds(twice + twice, "bad.toml")


def test_unknown_metric_or_column_is_a_file_error(table: pd.DataFrame) -> None:
    check = _one('[[check]]\nname = "m"\nmetric = "u_tvv"\naggregate = "max"\nmax = 1\n')
    with pytest.raises(ThresholdError, match=r"t.toml: check\[0\] \(m\), field 'metric'.*u_tvv"):
        evaluate(check, table, "t.toml")
    check = _one('[[check]]\nname = "w"\nwhere = { mass = 1 }\naggregate = "rate"\nmin = 1\n')
    with pytest.raises(ThresholdError, match=r"field 'where.mass': got 1"):
        evaluate(check, table, "t.toml")


@pytest.mark.slow
def test_command_exit_codes(results_dir: Path, tmp_path: Path, capsys) -> None:
    met = tmp_path / "met.toml"
    met.write_text(
        '[[check]]\nname = "b tv"\ncontroller = "b"\nmetric = "u_tv"\n'
        'aggregate = "median"\nmax = 2000\nmeasured = 2000\n'
    )
    assert main(["check", str(results_dir), "--thresholds", str(met)]) == 0
    out = capsys.readouterr().out
    assert "b tv" in out
    assert "2000" in out
    assert "pass" in out
    assert "1 checks: 1 passed" in out
    violated = tmp_path / "violated.toml"
    violated.write_text(met.read_text().replace("max = 2000", "max = 1999"))
    assert main(["check", str(results_dir), "--thresholds", str(violated)]) == 1
    assert "FAIL" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"
    bad.write_text('[[check]]\nname = "b"\naggregate = "mode"\nmax = 1\n')
    assert main(["check", str(results_dir), "--thresholds", str(bad)]) == 2
    error = capsys.readouterr().err
    assert str(bad) in error
    assert "check[0] (b)" in error
    assert "'aggregate'" in error


def test_packaged_thresholds_are_valid_and_name_real_columns() -> None:
    thresholds = load_thresholds()
    assert thresholds.file == str(DEFAULT_THRESHOLDS)
    assert thresholds.study == "smoke"
    metrics = set(METRIC_COLUMNS)
    for check in thresholds.checks:
        assert check.metric in metrics, check.name
        assert set(check.where) <= set(SCENARIO_COLUMNS), check.name
        assert check.measured is not None, check.name
        assert check.margin, check.name
        # the value measured when the bound was set satisfies the bound
        assert check.min is None or check.measured >= check.min, check.name
        assert check.max is None or check.measured <= check.max, check.name


def _study_folder(tmp_path: Path, table: pd.DataFrame, study: str, name: str) -> Path:
    folder = tmp_path / name
    folder.mkdir()
    write_results(folder, table, study)
    return folder


def test_every_bundled_study_has_its_own_thresholds() -> None:
    from reports.check.threshold_files import available_studies, thresholds_for
    from study.config.study_config import bundled_configs

    assert {"smoke", "default", "roa", "ablation"} <= set(available_studies())
    for study in set(bundled_configs()) & set(available_studies()):
        assert load_thresholds(thresholds_for(study)).study == study
    with pytest.raises(FileNotFoundError, match="no-such-study"):
        thresholds_for("no-such-study")


def test_check_picks_the_study_file_and_fails_a_doctored_table(
    table: pd.DataFrame, tmp_path: Path, monkeypatch, capsys
) -> None:
    import reports.check.threshold_files as files

    good = _study_folder(tmp_path, table, "mystudy", "good")
    monkeypatch.setattr(files, "THRESHOLDS_DIR", tmp_path / "thresholds")
    (tmp_path / "thresholds").mkdir()
    draft = tmp_path / "thresholds" / "mystudy.toml"
    assert main(["check", str(good), "--draft", str(draft)]) == 0
    assert load_thresholds(draft).study == "mystudy"
    assert main(["check", str(good)]) == 0
    assert "mystudy.toml" in capsys.readouterr().out
    # one more failure of a, or b's error 2× larger: both are regressions
    fallen = table.copy()
    fallen.loc[0, "success"] = False
    assert main(["check", str(_study_folder(tmp_path, fallen, "mystudy", "fallen"))]) == 1
    worse = table.copy()
    worse[["rms_tail_q1", "rms_tail_q2", "rms_tail"]] *= 2
    assert main(["check", str(_study_folder(tmp_path, worse, "mystudy", "worse"))]) == 1
    assert "FAIL" in capsys.readouterr().out
    unknown = _study_folder(tmp_path, table, "other", "other")
    assert main(["check", str(unknown)]) == 2
    assert "'other'" in capsys.readouterr().err


@pytest.mark.parametrize("study", ["smoke", "default", "roa", "ablation", "montecarlo", "realism"])
def test_each_study_file_names_real_columns_and_holds_its_measured_value(study: str) -> None:
    from reports.check.threshold_files import thresholds_for

    thresholds = load_thresholds(thresholds_for(study))
    metrics = set(METRIC_COLUMNS)
    for check in thresholds.checks:
        assert check.metric in metrics, check.name
        assert check.measured is not None, check.name
        assert check.min is None or check.measured >= check.min, check.name
        assert check.max is None or check.measured <= check.max, check.name


# thresholds files that passed validation and then misled (issue 10)
BAD_THRESHOLDS = [
    (
        "rate-of-float",
        'aggregate = "rate"\nmetric = "rms_tail"\nmin = 0.5\n',
        "metric",
        "'rms_tail'",
        "a boolean metric for a rate",
    ),
    (
        "ratio-of-rate-float",
        'aggregate = "ratio"\nof = "rate"\nversus = "b"\nmetric = "u_tv"\nmax = 2\n',
        "metric",
        "'u_tv'",
        "a boolean metric for a rate",
    ),
]


@pytest.mark.parametrize(
    ("case", "body", "field", "value", "expected"),
    BAD_THRESHOLDS,
    ids=[b[0] for b in BAD_THRESHOLDS],
)
def test_bad_thresholds_name_file_field_and_value(
    tmp_path: Path, case: str, body: str, field: str, value: str, expected: str
) -> None:
    file = tmp_path / f"{case}.toml"
    file.write_text(f'[[check]]\nname = "x"\ncontroller = "a"\n{body}')
    with pytest.raises(ThresholdError) as info:
        load_thresholds(file)
    message = str(info.value)
    assert str(file) in message
    assert f"field {field!r}" in message
    assert value in message
    assert f"expected {expected}" in message


def test_rate_of_a_boolean_metric_is_accepted() -> None:
    check = _one('[[check]]\nname = "t"\naggregate = "rate"\nmetric = "tracked"\nmin = 0.5\n')
    assert check.metric == "tracked"


@pytest.mark.parametrize(("encoding", "offset"), [("latin-1", 18), ("utf-16", 0)])
def test_undecodable_thresholds_file(tmp_path: Path, encoding: str, offset: int) -> None:
    file = tmp_path / "t.toml"
    file.write_bytes('[[check]]\nname = "é"\naggregate = "rate"\nmin = 1\n'.encode(encoding))
    with pytest.raises(ThresholdError) as info:
        load_thresholds(file)
    message = str(info.value)
    assert message.startswith(f"{file}: field '(encoding)': got 'byte {offset}'")
    assert "expected a UTF-8 text file" in message
    assert main(["check", str(tmp_path), "--thresholds", str(file)]) == 2


def test_check_refuses_an_incomplete_folder(
    results_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (results_dir / "manifest.json").write_text('{"study": "t", "complete": false}')
    met = tmp_path / "met.toml"
    met.write_text(
        '[[check]]\nname = "b"\ncontroller = "b"\nmetric = "u_tv"\n'
        'aggregate = "median"\nmax = 2000\n'
    )
    assert main(["check", str(results_dir), "--thresholds", str(met)]) == 2
    assert "incomplete results of study 't'" in capsys.readouterr().err
