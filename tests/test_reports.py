"""The report: built from a small real study (the study engine, short runs), HTML and PDF.

One module-scoped study (main, region of attraction, frontier and ablation folders side by
side, the main manifest linking the others, as ``afsmc-study run`` writes them) feeds every
test; building it and the report takes a few
seconds once the kernels are compiled.
"""

from __future__ import annotations

import json
import re
import shutil
from html import unescape
from pathlib import Path

import pandas as pd
import pytest

from afsmc_study.main import main
from reports.assemble.report import SECTION_KEYS, build_report
from reports.data.result_set import load_result_set, nominal_run_ids, scenario_axes
from reports.render.pdf import write_pdf
from reports.render.tables import format_number, summary_cell
from reports.style import controller_order
from study.config.study_config import parse_config
from study.run.runner import run_study

_CONTROLLERS = """
[[controllers]]
name = "afsmc"

[[controllers]]
name = "afsmc"
label = "afsmc-noadapt"
params = { adaptation_scale = 0.0 }

[[controllers]]
name = "smc"
"""

_CONFIGS = {
    "main": _CONTROLLERS
    + """
[simulation]
T = 3.0

[axes]
disturbance = [{ label = "none", kind = "none" },
               { label = "step 0.2", kind = "step", amplitude = 0.2, t_on = 1.0 }]
mass = { m1 = [1.0, 2.0] }
initial_angles = [[0.2, 0.2], [0.4, -0.4]]
""",
    "roa": _CONTROLLERS
    + """
[[controllers]]
name = "afsmc"
label = "afsmc Ĝ(0)=G(q(0))"
params = { initial_gain = "measured" }

[simulation]
T = 1.0

[axes]
initial_angles = { q1 = [-0.7, 0.0, 0.7], q2 = [-0.7, 0.0, 0.7] }

[output]
timeseries = false
""",
    "frontier": """
[[controllers]]
name = "afsmc"
label = "afsmc f_max={f_max:g}"
sweep = { f_max = [8.0, 16.0] }

[[controllers]]
name = "smc"
label = "smc K={K:g}"
family = "smc (K)"
sweep = { K = [1.0, 4.0] }

[simulation]
T = 2.0

[axes]
mass = { m1 = [1.0, 2.0] }

[output]
timeseries = false
""",
    "ablation": """
[[controllers]]
name = "afsmc"
sweep = { adaptation_scale = [0.0, 1.0], blend_width = [0.05, 0.1] }

[simulation]
T = 2.0

[axes]
mass = { m1 = [1.0, 2.0] }

[output]
timeseries = false
""",
}


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Results folders ``results/{main,roa,frontier,ablation}``, the main one linking the
    others as the main job's does; returns the main one."""
    base = tmp_path_factory.mktemp("results")
    links = {name: base / name for name in _CONFIGS if name != "main"}
    for name, text in _CONFIGS.items():
        config = parse_config(f'[study]\nname = "test-{name}"\n' + text, file=f"{name}.toml")
        extra = {"companions": links} if name == "main" else {}
        run_study(config, base / name, jobs=1, progress=False, **extra)
    return base / "main"


@pytest.fixture(scope="module")
def report(study: Path) -> tuple[Path, str]:
    html = build_report(study)
    return html, html.read_text(encoding="utf-8")


@pytest.mark.slow
def test_report_writes_html_and_pdf_beside_the_results(
    report: tuple[Path, str], tmp_path: Path
) -> None:
    html, text = report
    assert html.name == "report.html"
    pdf = html.with_suffix(".pdf").read_bytes()
    assert pdf.startswith(b"%PDF")
    assert pdf.rstrip().endswith(b"%%EOF")
    # the PDF is the same HTML without the appendix's reference material: laying out the
    # whole HTML gives a larger document
    pages = write_pdf(text, tmp_path / "again.pdf")
    assert pages >= 8
    assert (tmp_path / "again.pdf").stat().st_size > len(pdf)


@pytest.mark.slow
def test_html_has_every_section_table_and_figure(report: tuple[Path, str]) -> None:
    _, text = report
    left_out = {"montecarlo", "realism", "super-twisting", "arm", "arm-frontier"}  # none run here
    for key in SECTION_KEYS:
        assert (f'<section id="{key}"' in text) == (key not in left_out), key
    tables = [
        "table-folders",
        "table-manifest-main",
        "table-plant",
        "table-simulation",
        "table-controllers",
        "table-deviations",
        "table-overall",
        "table-axis-disturbance",
        "table-axis-mass",
        "table-axis-q0",
        "table-roa",
        "table-roa-predictors",
        "table-roa-interventions",
        "table-chatter",
        "table-ablation-grid",
        "table-ablation-adaptation_scale",
        "table-ablation-blend_width",
        "table-failure-summary",
        "table-failures",
        "table-information",
        "table-frontier",
    ]
    figures = [
        "fig4",
        "fig5",
        "fig6",
        "fig7",
        "heatmap-success",
        "heatmap-rms",
        "roa-map",
        "roa-interventions",
        "chatter-zoom",
        "chatter-spectrum",
        "ablation-sweep",
        "fig-frontier-u_peak",
        "fig-frontier-u_tv",
        "fig-frontier-u_energy",
    ]
    for key in tables:
        assert f'class="table-block" id="{key}"' in text, key
    for key in figures:
        assert re.search(rf'<figure id="{key}">\s*<img src="data:image/png;base64,', text), key
    for key in ("config-main", "config-roa", "config-ablation", "manifest-main"):
        assert f'id="{key}"' in text, key
    assert "No region-of-attraction results" not in text


@pytest.mark.slow
def test_html_is_self_contained(report: tuple[Path, str]) -> None:
    _, text = report
    assert "<link" not in text
    assert not re.search(r'(src|href)="(?!data:|#)', text)


@pytest.mark.slow
def test_generated_sentences_come_from_the_numbers(study: Path, report: tuple[Path, str]) -> None:
    _, text = report
    ablation = load_result_set(study.parent / "ablation").metrics
    nominal = ablation[ablation["param_blend_width"] == 0.05]
    off = nominal[nominal["param_adaptation_scale"] == 0.0]["rms_tail"].median()
    on = nominal[nominal["param_adaptation_scale"] == 1.0]["rms_tail"].median()
    change = 100 * (on - off) / off
    expected = f"{'−' if change < 0 else '+'}{format_number(abs(change))} %"
    assert (
        f"afsmc, blend_width = 0.05: the median tail RMS changes by {expected} between "
        "adaptation_scale = 0 and 1"
    ) in text
    main_runs = load_result_set(study).metrics
    pairs = len(main_runs[main_runs["controller"] == "afsmc"])
    assert f"{pairs} scenarios were run by both afsmc and afsmc-noadapt" in text


@pytest.mark.slow
def test_tables_and_failures_match_the_data(study: Path, report: tuple[Path, str]) -> None:
    _, text = report
    df = load_result_set(study).metrics
    ok = df[(df["controller"] == "afsmc") & df["success"]]
    median, iqr = summary_cell(ok["rms_tail"])
    assert median == format_number(ok["rms_tail"].median())
    assert iqr.startswith("IQR ")
    n_failed = int((~df["success"]).sum())
    assert n_failed > 0  # smc loses the pendulum with m1 × 2
    assert f"{n_failed} failed runs (scenario: disturbance = disturbance;" in text
    for run_id in df[~df["success"]]["run_id"]:
        assert run_id in text


@pytest.mark.slow
def test_axes_nominal_runs_and_order(study: Path) -> None:
    result = load_result_set(study)
    df = result.metrics
    assert [axis.key for axis in scenario_axes(df, result.record.axes)] == [
        "disturbance",
        "mass",
        "q0",
    ]
    nominal = nominal_run_ids(df)
    assert list(nominal) == ["afsmc", "afsmc-noadapt", "smc"]
    rows = df.set_index("run_id").loc[list(nominal.values())]
    assert (rows["disturbance"] == "none").all()
    assert (rows["m1_factor"] == 1.0).all()
    assert controller_order(["zeta", "smc", "afsmc", "smc"]) == ["afsmc", "smc", "zeta"]


@pytest.mark.slow
def test_missing_siblings_give_notes_and_cli(study: Path, tmp_path: Path, capsys) -> None:
    alone = tmp_path / "alone" / "main"
    shutil.copytree(study, alone, ignore=shutil.ignore_patterns("report.*", "runs"))
    assert main(["report", str(alone)]) == 0
    assert "report.html" in capsys.readouterr().out
    text = unescape((alone / "report.html").read_text(encoding="utf-8"))
    # the copied manifest still links ../roa, ../frontier, ../ablation, which are not there
    unread = "Linked but not read (no results there): region of attraction"
    assert f"{unread} {alone.parent / 'roa'}" in text
    assert f"ablation {alone.parent / 'ablation'}" in text
    for key in ("roa", "frontier"):
        assert f'<section id="{key}"' not in text, key
    assert "Region of attraction (no region-of-attraction study (--roa DIR))" in text
    assert (alone / "report.pdf").read_bytes().startswith(b"%PDF")
    with pytest.raises(FileNotFoundError, match=r"no metrics\.parquet"):
        build_report(alone, roa_dir=tmp_path / "nowhere")


def test_summary_cell_median_and_iqr() -> None:
    main_line, iqr = summary_cell(pd.Series([1.0, 2.0, 3.0, 4.0, float("nan")]))
    assert main_line == "2.5"
    assert iqr == "IQR 1.75–3.25"
    assert summary_cell(pd.Series([float("nan")])) == "–"


def test_gain_alignment_is_one_at_the_origin_and_the_issue_value():
    from reports.sections.gain_alignment import alignment_sentence, lambda_min

    assert lambda_min(0.0, 0.0) == pytest.approx(1.0)
    assert lambda_min(0.6, -0.6) == pytest.approx(0.42, abs=0.01)  # the issue's value
    grid = pd.DataFrame(
        {"q1_0": [0.0, 0.6, 0.1], "q2_0": [0.0, -0.6, 0.1], "success": [True, False, True]}
    )
    grid["lambda_min"] = [lambda_min(a, b) for a, b in zip(grid.q1_0, grid.q2_0, strict=True)]
    assert "AUC 1.000" in alignment_sentence(grid)


def test_gain_effects_pair_the_ablation_by_scenario():
    from reports.sections.ablation_pairs import gain_effects

    rows = []
    for scale, factor, last in ((0.0, 1.0, 1.0), (100.0, 0.9, 1.2)):
        for i, m1 in enumerate((1.0, 1.5, 2.0, 0.5)):
            rows.append(
                {
                    "run_id": f"{scale}-{i}",
                    "controller": f"afsmc a={scale:g}",
                    "controller_name": "afsmc",
                    "params": json.dumps({"adaptation_scale": scale}),
                    "param_adaptation_scale": scale,
                    "m1_factor": m1,
                    "success": True,
                    "rms_tail": 0.01 * (1 + i) * (factor if i < 3 else last),
                }
            )
    lines = gain_effects(pd.DataFrame(rows))
    assert len(lines) == 1
    # per scenario: −10 %, −10 %, −10 %, +20 % (the last scenario gets worse)
    assert "from −10 % to +20 % scenario by scenario" in lines[0]
    assert "lower in 3 of 4" in lines[0]


def test_failure_list_shows_every_failed_run_grouped_by_controller_and_cause():
    from reports.sections.failures import failure_list

    n = 50
    df = pd.DataFrame(
        {
            "run_id": [f"r{i}" for i in range(n)],
            "controller": ["smc"] * 45 + ["lqr"] * 5,
            "success": [False] * n,
            "cause": ["fell"] * 30 + ["diverged"] * 15 + ["fell"] * 5,
            "t_fail": [float(i) for i in range(n)],
        }
    )
    table = failure_list(df, [])
    assert len(table.rows) == n  # no cap
    assert table.rows[0][0] == ("smc", "15 diverged")
    assert table.group_rows == [15, 45]  # smc/fell starts at 15, lqr/fell at 45
    assert "All 50 failed runs" in table.note


def test_reference_material_is_collapsed_in_the_html_and_left_out_of_the_pdf() -> None:
    from reports.render.html import Paragraph, Preformatted, Section, render_html

    sections = [
        Section("verdict", "Verdict").add(Paragraph("the finding")),
        Section("appendix", "Appendix", in_pdf=False).add(
            Preformatted("Manifest", "MANIFEST-TEXT", key="manifest-main")
        ),
    ]
    html = render_html("t", "s", sections)
    printed = render_html("t", "s", sections, for_pdf=True)
    assert "MANIFEST-TEXT" in html
    assert html.index("<details>") < html.index("MANIFEST-TEXT") < html.index("</details>")
    assert "MANIFEST-TEXT" not in printed
    assert "the finding" in printed
    assert '<section id="appendix"' in printed  # numbering and contents stay the same


@pytest.mark.slow
def test_the_frontier_section_marks_the_main_studys_point_and_writes_its_table(
    study: Path, report: tuple[Path, str]
) -> None:
    _, text = report
    points = pd.read_csv(study.parent / "frontier" / "frontier-points.csv")
    reference = points[points["reference"]]
    assert list(reference["label"]) == ["afsmc f_max=16"]  # the main study's first controller
    marked = dict(zip(points["label"], points["default_label"].fillna(""), strict=True))
    assert marked["smc K=1"] == "smc"
    assert "No frontier results" not in text
    n = int(points["n"].max())
    assert n == 2  # the frontier fixture's two pendulum masses
    assert f"Holding all {n} scenarios, by least effort:" in text
