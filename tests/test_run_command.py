"""afsmc_study.run: which studies ``afsmc-study run`` runs, where, and what it prints last."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from afsmc_study import run as run_command
from afsmc_study.main import main
from study.progress import stage_note
from study.run.runner import StudyJob, StudySummary


@pytest.fixture
def recorded(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> list[tuple[str, Any]]:
    """Replace the study runner and the report builder by recorders; run in tmp_path."""
    calls: list[tuple[str, Any]] = []

    def fake_run_studies(studies: list[StudyJob], **options: Any) -> list[StudySummary]:
        summaries = []
        for study in studies:
            config, out = study.config, Path(study.out)
            calls.append(("run", (config.name, out, options["jobs"])))
            if study.companions:
                calls.append(("companions", dict(study.companions)))
            if options["replace"]:
                calls.append(("replace", out))
            table = pd.DataFrame({"success": [True], "cause": [""]})
            summary = StudySummary(
                out,
                1,
                1,
                0,
                0,
                0,
                0.1,
                table,
                recomputed={"code of fsmc changed (baselines.fuzzy_smc)": 1},
            )
            options["on_summary"](summary, config)
            summaries.append(summary)
        return summaries

    def fake_build_report(results_dir: Path, **dirs: Any) -> Path:
        calls.append(("report", (Path(results_dir), dirs)))
        return Path(results_dir) / "report.html"

    monkeypatch.setattr(run_command, "run_studies", fake_run_studies)
    monkeypatch.setattr(run_command, "_report_builder", lambda: fake_build_report)
    monkeypatch.chdir(tmp_path)
    return calls


def test_no_config_runs_default_and_companions(
    recorded: list[tuple[str, Any]], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", "--jobs", "2"]) == 0
    results = Path("results")
    companions = (
        "roa",
        "ablation",
        "realism",
        "montecarlo",
        "frontier",
        "learning",
        "learning-paper",
        "arm",
        "arm-frontier",
    )
    assert recorded == [
        ("run", ("default", results / "default", 2)),
        # the default study's manifest links the companions; the report reads the links
        ("companions", {name: results / name for name in companions}),
        *[("run", (name, results / name, 2)) for name in companions],
        ("report", (results / "default", {"note": stage_note})),  # its stages on stderr
    ]
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1] == str(results / "default" / "report.html")
    assert lines[0].startswith("default: 1 runs (1 computed, 0 already stored)")


def test_the_main_job_links_existing_tuning_results(
    recorded: list[tuple[str, Any]], tmp_path: Path
) -> None:
    (tmp_path / "results" / "tune").mkdir(parents=True)
    (tmp_path / "results" / "tune" / "pareto.parquet").write_bytes(b"")
    assert main(["run", "--no-report"]) == 0
    links = dict(recorded)["companions"]
    assert links["tune"] == Path("results") / "tune"
    assert main(["run", "smoke", "--no-report"]) == 0  # a study of its own links nothing
    assert [call for call in recorded if call[0] == "companions"] == [("companions", links)]


def test_one_config_by_name(recorded: list[tuple[str, Any]]) -> None:
    assert main(["run", "smoke", "--out", "elsewhere", "--no-report"]) == 0
    assert recorded == [("run", ("smoke", Path("elsewhere"), None))]


def test_the_report_is_built_by_the_reports_package() -> None:
    from reports.assemble.report import build_report

    assert run_command._report_builder() is build_report


def test_bad_arguments(recorded: list[tuple[str, Any]], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "no-such-config"]) == 2
    assert "neither a file nor a bundled config" in capsys.readouterr().err
    assert main(["run", "--out", "x"]) == 2
    assert main(["run", "smoke", "--jobs", "0"]) == 2
    assert recorded == []


def test_summary_says_what_was_recomputed_and_why(
    recorded: list[tuple[str, Any]], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", "smoke", "--no-report"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1] == "  recomputed 1: code of fsmc changed (baselines.fuzzy_smc)"


def test_replace_is_passed_on(recorded: list[tuple[str, Any]]) -> None:
    assert main(["run", "smoke", "--out", "x", "--replace", "--no-report"]) == 0
    assert recorded == [("run", ("smoke", Path("x"), None)), ("replace", Path("x"))]


def test_matrix_size_limit(
    recorded: list[tuple[str, Any]], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", "smoke", "--max-runs", "50", "--no-report"]) == 2
    err = capsys.readouterr().err
    assert "smoke.toml: the matrix has 90 runs, expected at most --max-runs = 50" in err
    assert recorded == []  # refused before anything ran
    assert main(["run", "smoke", "--max-runs", "90", "--no-report"]) == 0
    assert main(["run", "smoke", "--max-runs", "0"]) == 2


def test_the_docs_of_the_main_job_refer_to_companions_rather_than_count_them() -> None:
    """The module docstring listed seven companions and ``execute`` said "the main job's five"
    while COMPANIONS held nine: the text names the tuple, so it cannot go stale."""
    counts = r"\b(two|three|four|five|six|seven|eight|nine|ten|eleven|twelve)\b"
    for doc in (run_command.__doc__, run_command.execute.__doc__):
        assert doc is not None
        assert ":data:`COMPANIONS`" in doc
        assert not re.search(counts, doc), re.search(counts, doc)
    listed = [name for name in run_command.COMPANIONS if f"``{name}``" in run_command.__doc__]
    assert listed == [], f"the module docstring lists {listed} by hand"
