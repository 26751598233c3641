"""The README and the pages it sends readers to: its length, its Quickstart commands (the ones
``.ci/run`` runs), the main job's run counts and measured duration where they are quoted, and
its links."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from afsmc_study.run import COMPANIONS
from study.config.study_config import load_config
from study.design.scenarios import expand_runs

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAIN_JOB_PAGES = ("README.md", "docs/quickstart.md", "docs/speed.md")
"""The files that state the main job's run counts and its measured duration."""
MAIN_JOB = "python3 -m venv .venv && .venv/bin/pip install . && .venv/bin/afsmc-study run"
TESTS = (
    "python3 -m venv .venv && .venv/bin/pip install '.[test]' && .venv/bin/python -m pytest"
    " && .venv/bin/python -m pytest -m slow"
)


def _text(name: str) -> str:
    """The file ``name`` of the repository with every run of whitespace one space."""
    return " ".join((ROOT / name).read_text(encoding="utf-8").split())


def test_the_readme_is_short() -> None:
    lines = README.read_text(encoding="utf-8").count("\n")
    assert lines <= 150, f"README.md has {lines} lines; move the detail to a docs page"


def test_the_quickstart_commands_are_the_ones_ci_runs() -> None:
    lines = README.read_text(encoding="utf-8").splitlines()
    assert MAIN_JOB in lines
    assert TESTS in lines
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    # CI adds its coverage options (--cov…) to the default lane; the rest is the README's command
    commands = [" ".join(w for w in line.split() if not w.startswith("--cov")) for line in ci]
    assert "python -m pytest" in commands
    assert "python -m pytest -m slow" in commands
    default_lane = ci[commands.index("python -m pytest")]
    assert "--cov-fail-under=" in default_lane  # the coverage floor is held


@pytest.mark.parametrize("name", MAIN_JOB_PAGES)
def test_the_main_jobs_run_counts_are_the_configs(name: str) -> None:
    match = re.search(r"The main job is ([\d,]+) runs \(([^)]*)\)", _text(name))
    assert match is not None, f"{name} does not say 'The main job is N runs (…)'"
    quoted = dict(
        (part.rsplit(" ", 1)[0], int(part.rsplit(" ", 1)[1].replace(",", "")))
        for part in re.sub(r";.*", "", match.group(2)).split(", ")
    )
    expanded = {study: len(expand_runs(load_config(study))) for study in ("default", *COMPANIONS)}
    assert quoted == expanded, name
    assert int(match.group(1).replace(",", "")) == sum(expanded.values()), name


def test_the_main_jobs_measured_duration_is_quoted_alike() -> None:
    """docs/quickstart.md once gave the main job another duration than the README's measured
    one; every page quotes the same measurement."""
    durations = {
        name: re.findall(r"took (\d+ s and \d+ s)", _text(name)) for name in MAIN_JOB_PAGES
    }
    assert all(durations.values()), durations
    assert len({found[0] for found in durations.values()}) == 1, durations


def test_every_relative_link_of_the_readme_exists() -> None:
    links = re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", README.read_text(encoding="utf-8"))
    assert links
    missing = [link for link in links if not (ROOT / link).is_file()]
    assert not missing, f"README.md links to missing files {missing}"
