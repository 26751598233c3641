"""Progress: a bar on a terminal; in a log (CI, ``2>file``) a line per stage, never a ``\\r``."""

from __future__ import annotations

import io
import re
import subprocess
import sys
from pathlib import Path

from study.progress import LINES, Progress

ROOT = Path(__file__).resolve().parents[1]

TINY = """\
[study]
name = "progress"
seed = 1

[[controllers]]
name = "lqr"

[simulation]
T = 0.2

[axes]
initial_angles = { q1 = [0.0, 0.05, 0.1, 0.15, 0.2], q2 = [0.0, 0.1, -0.1, 0.2] }
"""


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_log_gets_a_line_per_tenth_and_no_carriage_return() -> None:
    log = io.StringIO()
    with Progress(1000, "realism", "run", stream=log) as bar:
        for i in range(1000):
            bar.update(1, failed=i % 100 == 0)
    text = log.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert lines[0] == "realism: 1,000 runs to do"
    assert len(lines) == LINES + 1  # the first, 10 %, …, 90 %, and the last
    assert lines[1].startswith("realism: 100/1,000 runs (10 %), 1 failed, ")
    assert re.fullmatch(r"realism: 1,000 runs done in \d+\.\d s, 10 failed", lines[-1])


def test_a_few_items_get_at_most_one_line_each() -> None:
    log = io.StringIO()
    with Progress(3, "smoke", "run", stream=log) as bar:
        bar.update(1)
        bar.update(1)
        bar.update(1)
    lines = log.getvalue().splitlines()
    assert lines[0] == "smoke: 3 runs to do"
    assert lines[-1].startswith("smoke: 3 runs done in ")
    assert len(lines) == 4


def test_an_interrupted_stage_says_how_far_it_got() -> None:
    log = io.StringIO()
    bar = Progress(50, "roa", "run", stream=log)
    bar.update(7)
    bar.close()
    bar.close()  # once only
    assert log.getvalue().splitlines()[-1].startswith("roa: 7/50 runs done in ")
    assert log.getvalue().count("done in") == 1


def test_a_terminal_gets_the_bar() -> None:
    screen = _Terminal()
    with Progress(20, "smoke", "run", stream=screen) as bar:
        for _ in range(20):
            bar.update(1)
    assert "\r" in screen.getvalue()
    assert "20/20" in screen.getvalue()


def test_no_progress_and_an_empty_stage_show_nothing() -> None:
    for stream, total, enabled in ((_Terminal(), 5, False), (io.StringIO(), 5, False)):
        with Progress(total, "x", "run", stream=stream, enabled=enabled) as bar:
            bar.update(5)
        assert stream.getvalue() == ""
    log = io.StringIO()
    with Progress(0, "x", "run", stream=log):
        pass
    assert log.getvalue() == ""


def test_a_study_run_into_a_log_writes_stage_lines_and_no_frames(tmp_path: Path) -> None:
    """As in CI or ``afsmc-study run > log 2>&1``: stderr is a file, not a terminal."""
    config = tmp_path / "progress.toml"
    config.write_text(TINY, encoding="utf-8")
    log = tmp_path / "log.txt"
    args = ["run", str(config), "--out", str(tmp_path / "o"), "--no-report", "--jobs", "1"]
    with log.open("wb") as stream:
        subprocess.run(
            [sys.executable, "-m", "afsmc_study", *args],
            cwd=ROOT,
            stdout=stream,
            stderr=subprocess.STDOUT,
            check=True,
        )
    text = log.read_text(encoding="utf-8")
    assert "\r" not in text
    assert "progress: 20 runs to do" in text
    assert "progress: 10/20 runs (50 %), 0 failed" in text
    assert re.search(r"progress: 20 runs done in \d+\.\d s, 0 failed", text)
    assert "20 computed, 0 already stored" in text
