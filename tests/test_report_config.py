"""The ``[report]`` table: its defaults, every bad value refused, kept in the manifest."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from reports.data.manifest import read_record
from study.config.study_config import ReportConfig, load_config, parse_config
from study.config.validation import ConfigError
from study.run.runner import run_study

BASE = """
[study]
name = "mine"

[[controllers]]
name = "lqr"

[[controllers]]
name = "smc"
label = "smc K=1"

[simulation]
T = 0.3

[axes]
mass = { m1 = [1.0, 2.0] }
initial_angles = [[0.2, 0.2], [0.0, 0.0]]
"""


def _parse(report: str, base: str = BASE) -> ReportConfig:
    return parse_config(base + "\n[report]\n" + report, file="mine.toml").report


def test_defaults_without_a_report_table() -> None:
    report = parse_config(BASE, file="mine.toml").report
    assert report == ReportConfig(
        title="Study report: mine", reference="lqr", equivalence=0.01, within_cell=()
    )


def test_every_key_given() -> None:
    report = _parse(
        'title = "My title"\nreference = "smc K=1"\nequivalence = 0.05\n'
        'within_cell = ["initial_angles", "mass"]'
    )
    assert report == ReportConfig("My title", "smc K=1", 0.05, ("initial_angles", "mass"))
    assert _parse("equivalence = 0").equivalence == 0.0  # an integer, the lower bound included


def test_the_reference_may_be_a_swept_label() -> None:
    base = BASE.replace('label = "smc K=1"', 'label = "smc K={K:g}"\nsweep = { K = [1.0, 2.0] }')
    assert _parse('reference = "smc K=2"', base).reference == "smc K=2"


def test_the_bundled_default_study_sets_the_main_jobs_title() -> None:
    report = load_config("default", check_controllers=False).report
    assert report.title == "Adaptive fuzzy sliding mode control: study report"
    assert report.reference == "afsmc"
    assert load_config("smoke", check_controllers=False).report.title == "Study report: smoke"


@pytest.mark.parametrize(
    ("report", "field", "message"),
    [
        ("bogus = 1", "report.bogus", "unknown key 'bogus'"),
        ("title = 3", "report.title", "got 3, expected a non-empty string"),
        ('title = " "', "report.title", "expected a non-empty string"),
        ("reference = 1", "report.reference", "got 1, expected a non-empty string"),
        (
            'reference = "afsmc"',
            "report.reference",
            "got 'afsmc', expected a controller label of the study ('lqr', 'smc K=1')",
        ),
        ("equivalence = -0.01", "report.equivalence", "got -0.01, expected a number ≥ 0 and < 0.5"),
        ("equivalence = 0.5", "report.equivalence", "got 0.5, expected a number ≥ 0 and < 0.5"),
        ("equivalence = nan", "report.equivalence", "got nan, expected a number ≥ 0"),
        ("equivalence = true", "report.equivalence", "got True, expected a number ≥ 0"),
        ('equivalence = "1 %"', "report.equivalence", "got '1 %', expected a number ≥ 0"),
        ('within_cell = "mass"', "report.within_cell", "got 'mass', expected a list"),
        ("within_cell = [1]", "report.within_cell[0]", "got 1, expected a non-empty string"),
        (
            'within_cell = ["q0"]',
            "report.within_cell[0]",
            "got 'q0', expected an axis of the study's [axes] ('mass', 'initial_angles')",
        ),
        (
            'within_cell = ["u_max"]',  # an axis name, but not one this study's [axes] lists
            "report.within_cell[0]",
            "got 'u_max', expected an axis of the study's [axes]",
        ),
        (
            'within_cell = ["mass", "mass"]',
            "report.within_cell[1]",
            "got 'mass', expected a value not already in report.within_cell",
        ),
    ],
)
def test_each_bad_value_is_one_error_naming_field_value_and_expectation(
    report: str, field: str, message: str
) -> None:
    with pytest.raises(ConfigError, match=re.escape(f"mine.toml: {field}: ")) as info:
        _parse(report)
    assert info.value.field == field
    assert message in str(info.value)


def test_within_cell_needs_an_axes_table() -> None:
    explicit = BASE.split("[axes]")[0] + '[[scenarios]]\nlabel = "one"\n'
    assert _parse("", explicit).within_cell == ()
    with pytest.raises(ConfigError, match=r"report\.within_cell\[0\]: got 'mass', expected no "):
        _parse('within_cell = ["mass"]', explicit)


def test_the_report_table_is_recorded_in_the_manifest_and_read_back(tmp_path: Path) -> None:
    config = parse_config(
        BASE.replace("[[0.2, 0.2], [0.0, 0.0]]", "[[0.2, 0.2]]").replace("[1.0, 2.0]", "[1.0]")
        + '\n[report]\ntitle = "T"\nreference = "smc K=1"\nequivalence = 0.02\n'
        'within_cell = ["initial_angles"]\n',
        file="mine.toml",
    )
    out = tmp_path / "mine"
    run_study(config, out, jobs=1, progress=False)
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["report"] == {
        "title": "T",
        "reference": "smc K=1",
        "equivalence": 0.02,
        "within_cell": ["initial_angles"],
    }
    assert manifest["manifest_format"] == 3
    assert "companions" not in manifest  # a study run on its own links nothing
    record = read_record(manifest, out)
    assert record.report == config.report
    assert record.companions == {}
    # a manifest from before [report]: the defaults, derived from its controllers
    older = {k: v for k, v in manifest.items() if k != "report"}
    assert read_record(older, out).report == ReportConfig("Study report: mine", "lqr")


def test_companions_are_linked_relative_to_the_study_folder(tmp_path: Path) -> None:
    config = parse_config(
        BASE.replace("[[0.2, 0.2], [0.0, 0.0]]", "[[0.2, 0.2]]").replace("[1.0, 2.0]", "[1.0]"),
        file="mine.toml",
    )
    out = tmp_path / "results" / "default"
    companions = {"roa": tmp_path / "results" / "roa", "tune": tmp_path / "elsewhere" / "tune"}
    run_study(config, out, jobs=1, progress=False, companions=companions)
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["companions"] == {"roa": "../roa", "tune": "../../elsewhere/tune"}
    assert manifest["complete"] is True
    assert read_record(manifest, out).companions == manifest["companions"]
