"""What a report covers: its own results, the companions given or linked, the sections that apply.

Tiny studies (two controllers, 0.3 s runs, no time series) are written into one ``results``
folder beside folders named as the main job's companions, so a report that read siblings would
show them. The PDF is not laid out here (WeasyPrint is slow): ``write_pdf`` is replaced by a
recorder of the HTML it is given, which is the HTML the PDF shows.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterator
from html import unescape
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from afsmc_study.main import main
from reports.assemble import report as report_command
from reports.assemble.report import SECTION_KEYS, build_report
from reports.assemble.scope import adaptation_pair
from reports.assemble.timing import STAGES, read_timing
from reports.data.manifest import ControllerRecord, StudyRecord
from study.config.report import ReportConfig
from study.config.study_config import parse_config
from study.run.runner import run_study

_SMALL = """
[[controllers]]
name = "lqr"

[[controllers]]
name = "smc"

[simulation]
T = 0.3

[axes]
mass = { m1 = [1.0, 2.0] }

[output]
timeseries = false
"""

_SAMPLED = """
[[controllers]]
name = "lqr"

[simulation]
T = 0.3

[sampling]
n = 2
m1 = [0.8, 1.2]

[output]
timeseries = false
"""

_MINE = (
    _SMALL
    + """
[report]
title = "My own study"
reference = "smc"
equivalence = 0.03
"""
)

#: the sections a study of lqr and smc without time series, roa, ablation, ... cannot have
_NOT_APPLICABLE = (
    "paper-figures",
    "frontier",
    "roa",
    "montecarlo",
    "chattering",
    "super-twisting",
    "adaptation",
    "learning",
    "realism",
)


def _run(base: Path, name: str, text: str, **options: Any) -> Path:
    config = parse_config(f'[study]\nname = "{name}"\n' + text, file=f"{name}.toml")
    run_study(config, base / name, jobs=1, progress=False, **options)
    return base / name


@pytest.fixture(scope="module")
def printed() -> Iterator[dict[Path, str]]:
    """``write_pdf`` replaced by a recorder: the report folder → the HTML the PDF would show."""
    seen: dict[Path, str] = {}

    def record(html: str, out: Path, **_: Any) -> int:
        seen[Path(out).parent] = html
        return 1

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(report_command, "write_pdf", record)
        yield seen


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory, printed: dict[Path, str]) -> Path:
    """``results/`` with the main job's companion names, ``mystudy`` and ``linked``."""
    base = tmp_path_factory.mktemp("scope") / "results"
    for name in ("roa", "ablation", "realism", "frontier"):
        _run(base, name, _SMALL)
    _run(base, "montecarlo", _SAMPLED)
    _run(base, "mystudy", _MINE)
    _run(
        base,
        "linked",
        _SMALL,
        companions={"roa": base / "roa", "realism": base / "realism", "tune": base / "tune"},
    )
    return base


def _sections(html: str) -> list[str]:
    return re.findall(r'<section id="([^"]+)"', html)


def _about(html: str) -> str:
    start = html.index('<section id="about"')
    return unescape(html[start : html.index("</section>", start)])


def test_a_study_beside_the_main_jobs_folders_reports_only_its_own_results(
    results: Path, printed: dict[Path, str]
) -> None:
    html = build_report(results / "mystudy", jobs=1).read_text(encoding="utf-8")
    for name in ("roa", "ablation", "realism", "frontier", "montecarlo"):
        assert str(results / name) not in html, name
    about = _about(html)
    assert "Companion results used: none; the report reads this study only." in about
    assert "4 runs of 2 controllers" in about  # 2 controllers × 2 masses: its own runs
    sections = _sections(html)
    assert sections[:2] == ["verdict", "about"]  # the report opens with the headline
    for key in _NOT_APPLICABLE:
        assert key not in sections, key
    for key in ("verdict", "provenance", "model", "comparison", "fairness", "heatmaps"):
        assert key in sections, key
    assert [key for key in SECTION_KEYS if key in sections] == sections  # the order kept
    # every left-out section is named once, with why
    assert "Region of attraction (no region-of-attraction study (--roa DIR))" in about
    assert "What the fuzzy systems learn (the study runs no afsmc controller)" in about
    assert "Super-twisting: its certificate and the sample period (the study runs no" in about
    assert "The paper's Fig. 4–7, nominal scenario (no nominal run's time series is stored" in about
    assert "section skipped" not in html
    assert "No region-of-attraction results" not in html


def test_the_title_and_the_reference_come_from_the_report_table(
    results: Path, printed: dict[Path, str]
) -> None:
    html = build_report(results / "mystudy", jobs=1).read_text(encoding="utf-8")
    assert "<title>My own study</title>" in html
    assert "<h1>My own study</h1>" in html
    assert "paired comparisons are made against smc (the [report] reference)" in _about(html)
    start = html.index('<section id="fairness"')
    fairness = html[start : html.index("</section>", start)]
    assert re.search(r"lqr \(\d+ pairs?\) has the lower tail RMS than smc in", fairness)
    assert "than afsmc" not in html
    assert "No tuning results given or linked (--tune DIR)" in fairness
    default = build_report(results / "roa", jobs=1).read_text(encoding="utf-8")
    assert "<h1>Study report: roa</h1>" in default  # no [report]: the default title


def test_linked_companions_are_used_and_said_so(results: Path, printed: dict[Path, str]) -> None:
    html = build_report(results / "linked", jobs=1).read_text(encoding="utf-8")
    sections = _sections(html)
    assert "roa" in sections
    assert "realism" in sections
    assert "ablation" not in sections
    assert "frontier" not in sections
    about = _about(html)
    assert f"region of attraction {results / 'roa'} (linked by the manifest)" in about
    assert f"realism {results / 'realism'} (linked by the manifest)" in about
    assert f"Linked but not read (no results there): tuning {results / 'tune'}." in about
    assert f"Region-of-attraction study: {results / 'roa'} (" in html


def test_arguments_name_companions_and_win_over_links(
    results: Path, printed: dict[Path, str], capsys: pytest.CaptureFixture[str]
) -> None:
    given = {"ablation_dir": results / "ablation", "montecarlo_dir": results / "montecarlo"}
    html = build_report(results / "mystudy", **given).read_text(encoding="utf-8")
    sections = _sections(html)
    assert "adaptation" in sections
    assert "montecarlo" in sections
    assert f"ablation {results / 'ablation'} (given as an argument)" in _about(html)
    assert main(["report", str(results / "linked"), "--roa", str(results / "frontier")]) == 0
    assert "report.html" in capsys.readouterr().out
    text = (results / "linked" / "report.html").read_text(encoding="utf-8")
    assert f"region of attraction {results / 'frontier'} (given as an argument)" in text
    with pytest.raises(FileNotFoundError, match=r"no metrics\.parquet"):
        build_report(results / "mystudy", roa_dir=results / "nowhere")


def test_reference_material_is_in_the_html_only_and_the_pdf_says_where(
    results: Path, printed: dict[Path, str]
) -> None:
    html = build_report(results / "mystudy", jobs=1).read_text(encoding="utf-8")
    pdf = printed[results / "mystudy"]
    for key in ("table-folders", "table-manifest-main", "config-main", "table-controllers"):
        assert f'id="{key}"' in html, key
        assert f'id="{key}"' not in pdf, key
    assert "<details>" in html.split('<section id="provenance"')[1].split("</section>")[0]
    about = _about(pdf)
    assert "Reference material is in report.html only (collapsed sections 3. Provenance, " in about
    folder = results / "mystudy"
    assert f"{folder / 'manifest.json'}, {folder / 'config.toml'}" in about


def test_the_verdict_is_given_the_reports_settings(
    results: Path, printed: dict[Path, str], monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[dict[str, Any]] = []

    def verdict_section(
        df: pd.DataFrame,
        *,
        seed: int = 0,
        real: pd.DataFrame | None = None,
        reference: str = "",
        equivalence: float = 0.0,
        within_cell: tuple[str, ...] = (),
    ) -> report_command.Section:
        calls.append({"reference": reference, "equivalence": equivalence, "within": within_cell})
        return report_command.Section("verdict", "Verdict")

    monkeypatch.setattr(report_command, "verdict_section", verdict_section)
    build_report(results / "mystudy", jobs=1)
    # the study's own margin (the default is 0.01): a seam that passed the default fails here
    assert calls == [{"reference": "smc", "equivalence": 0.03, "within": ()}]


def _afsmc(label: str, scale: float, **other: Any) -> ControllerRecord:
    parameters = {"name": "afsmc", "adaptation_scale": scale, "blend_width": 0.05, **other}
    return ControllerRecord(label, "afsmc", {}, parameters)


def test_the_adaptation_pair_is_an_afsmc_and_its_adaptation_off_twin() -> None:
    def record(*controllers: ControllerRecord, reference: str = "") -> StudyRecord:
        report = ReportConfig("t", reference or controllers[0].label)
        return StudyRecord(tuple(controllers), {}, {}, stored_report=report)

    on, off = _afsmc("afsmc", 1.0), _afsmc("afsmc-noadapt", 0.0)
    wide = _afsmc("afsmc wide", 1.0, blend_width=0.2)
    smc = ControllerRecord("smc", "smc", {}, {"K": 1.0})
    assert adaptation_pair(record(smc, on, off)) == ("afsmc", "afsmc-noadapt")
    assert adaptation_pair(record(wide, on, off)) == ("afsmc", "afsmc-noadapt")  # twins only
    assert adaptation_pair(record(smc, wide, off)) is None
    assert adaptation_pair(record(smc, on)) is None
    strong = _afsmc("afsmc ×10", 10.0)
    assert adaptation_pair(record(on, strong, off, reference="afsmc ×10")) == (
        "afsmc ×10",
        "afsmc-noadapt",
    )


def test_the_super_twisting_sample_period_table_is_in_the_html_only() -> None:
    from reports.sections.super_twisting import _sweep_table

    assert _sweep_table([]).in_pdf is False  # its figure and sentences carry it in the PDF


def test_the_report_command_prints_a_line_per_stage_on_stderr(
    results: Path, printed: dict[Path, str], capsys: pytest.CaptureFixture[str]
) -> None:
    """The build takes 20–45 s for the main job: it says what it is doing, on stderr."""
    assert main(["report", str(results / "linked")]) == 0
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert lines[0].startswith(f"report: read {results / 'linked'}, 4 runs (")
    assert lines[1].startswith("report: read the companions roa, realism (")
    built = re.fullmatch(r"report: building (\d+) sections on \d process(es)? \(.*", lines[2])
    assert built is not None
    n = int(built.group(1))
    sections = [line for line in lines if line.startswith("report: section ")]
    assert [line.split(":")[1] for line in sections] == [
        f" section {i}/{n}" for i in range(1, n + 1)
    ]
    assert any(": Region of attraction (" in line for line in sections)
    assert lines[-3].startswith(f"report: wrote {results / 'linked' / 'report.html'}; laying")
    assert lines[-2].startswith(f"report: wrote {results / 'linked' / 'report.pdf'} (")
    # what each stage cost, and the record of it beside the report
    summary = r"report: read .* s; sections .*; total .* s \(report-timing\.json\)"
    assert re.fullmatch(summary, lines[-1])
    assert "report:" not in captured.out  # stdout keeps the one line it had
    assert main(["report", str(results / "linked"), "--no-progress"]) == 0
    assert capsys.readouterr().err == ""


def test_the_build_records_what_each_stage_and_section_cost(
    results: Path, printed: dict[Path, str]
) -> None:
    """report-timing.json: every section built, each stage in order, the stages add up."""
    html = build_report(results / "linked", jobs=2).read_text(encoding="utf-8")
    timing = read_timing(results / "linked")
    assert timing is not None
    assert timing.jobs == 2
    # every section of the report (the "about" section is made with the plan, in "read")
    assert [s.key for s in timing.sections] == [k for k in _sections(html) if k != "about"]
    sections = timing.stage("sections")
    for section in timing.sections:
        assert section.wall_s >= 0, section
        assert section.cpu_s >= 0, section
        assert section.worker in (1, 2), section  # built in a forked worker
        assert section.start_s + section.wall_s <= sections.wall_s + 0.01, section
    assert [s.stage for s in timing.stages] == list(STAGES)
    assert all(s.wall_s >= 0 and s.cpu_s >= 0 for s in timing.stages)
    # the stages follow one another: each begins where the one before ended, and they make
    # up the build's total (each is rounded to the millisecond in the file)
    for before, after in itertools.pairwise(timing.stages):
        assert after.start_s == pytest.approx(before.start_s + before.wall_s, abs=0.002)
    assert sum(s.wall_s for s in timing.stages) == pytest.approx(timing.total_s, abs=0.01)
    assert timing.pages == 1  # the recorder's page count


def test_the_next_build_starts_the_costliest_sections_first(
    results: Path, printed: dict[Path, str], monkeypatch: pytest.MonkeyPatch
) -> None:
    build_report(results / "linked", jobs=1)
    before = read_timing(results / "linked")
    assert before is not None
    assert before.jobs == 1
    assert {s.worker for s in before.sections} == {0}  # built in this process
    started: list[list[int]] = []
    real = report_command.build_timed_sections

    def spy(builders: Any, jobs: Any, done: Any = None, order: Any = None) -> Any:
        started.append(list(order))
        return real(builders, jobs, done, order)

    monkeypatch.setattr(report_command, "build_timed_sections", spy)
    build_report(results / "linked", jobs=1)
    costs = {s.key: s.cpu_s for s in before.sections}
    keys = [s.key for s in before.sections]
    assert [costs[keys[i]] for i in started[0]] == sorted(costs.values(), reverse=True)
