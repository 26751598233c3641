"""The findings blocks against the studies that generate them (reports.assemble.findings):
the default study's in README.md, the companions' (arm, arm-frontier, realism) in
docs/findings.md."""

from __future__ import annotations

from pathlib import Path

import pytest

from afsmc_study.main import main
from reports.assemble.findings import END, START, findings_markdown, markers, readme_block

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
FINDINGS_PAGE = ROOT / "docs" / "findings.md"
COMPANIONS = ("arm", "arm-frontier", "realism")
"""The studies whose blocks docs/findings.md quotes."""


def test_readme_block_is_found_between_the_markers():
    text = f"intro\n{START}\n- a finding\n{END}\nrest\n"
    assert readme_block(text) == f"{START}\n- a finding\n{END}\n"
    assert readme_block("no block here") is None


def test_each_block_is_in_the_file_that_holds_it():
    """The default study's block once, in the README; each companion's once, on the findings
    page (neither file holds a copy of the other's)."""
    readme = README.read_text(encoding="utf-8")
    page = FINDINGS_PAGE.read_text(encoding="utf-8")
    assert readme.count(START) == readme.count(END) == 1
    assert readme_block(page) is None
    for study in COMPANIONS:
        start, end = markers(study)
        assert page.count(start) == page.count(end) == 1, study
        assert readme_block(readme, study) is None, study


@pytest.mark.slow
def test_readme_quotes_the_default_study(tmp_path):
    out = tmp_path / "default"
    assert (
        main(["run", "default", "--out", str(out), "--jobs", "2", "--no-report", "--no-progress"])
        == 0
    )
    quoted = readme_block(README.read_text(encoding="utf-8"))
    generated = findings_markdown(out)
    assert quoted is not None, f"README.md has no {START} … {END} block"
    assert quoted == generated, (
        "README.md's findings differ from the default study's; regenerate the block with "
        "`afsmc-study findings results/default`"
    )


def test_an_incomplete_folder_is_refused(tmp_path, capsys):
    folder = tmp_path / "default"
    folder.mkdir()
    (folder / "manifest.json").write_text('{"study": "default", "complete": false}')
    assert main(["findings", str(folder)]) == 2
    assert "incomplete results of study 'default'" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("study", COMPANIONS)
def test_the_findings_page_quotes_the_companion_studies(study, tmp_path):
    """docs/findings.md's blocks of the second plant's studies and of the real drive and
    encoder (the realism study) are what those studies generate."""
    out = tmp_path / study
    argv = ["run", study, "--out", str(out), "--jobs", "2", "--no-report", "--no-progress"]
    assert main(argv) == 0
    quoted = readme_block(FINDINGS_PAGE.read_text(encoding="utf-8"), study)
    generated = findings_markdown(out)
    assert generated.startswith(f"<!-- findings:{study}:start -->")
    assert quoted is not None, f"docs/findings.md has no findings block of the {study} study"
    assert quoted == generated, (
        f"docs/findings.md's {study} findings differ from the study's; regenerate the block with "
        f"`afsmc-study findings results/{study}`"
    )
