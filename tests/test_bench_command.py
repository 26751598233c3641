"""``afsmc-study bench`` runs end to end and prints every figure the speed issue asks for."""

from __future__ import annotations

import argparse
import re

import pytest

from afsmc_study import bench
from afsmc_study.main import main


@pytest.mark.slow
def test_bench_prints_every_figure(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(
        [
            "bench",
            "--repeats",
            "1",
            "--batch",
            "2",
            "--jobs",
            "1",
            "--pc-T",
            "0.01",
            "--pc-continuous-T",
            "0.01",
            "--overhead-runs",
            "30",
            "--parts",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    for label in (
        "(a)",
        "(b) plain loop",
        "(c) matrix throughput",
        "(d) python-control",
        "(e) per-run overhead",
        "(parts)",
    ):
        assert label in out, label
    # a ratio to the plain loop, runs/s, and python-control ratios with exact agreement
    assert re.search(r"afsmc through simulate / plain loop = [0-9.]+×", out)
    # every registered controller, the arm's on the arm, each held to the target
    targets = out.split("targets: ", 1)[1].splitlines()[0]
    for name in ("afsmc", "fsmc", "lqr", "ctc-arm", "slotine-li"):
        assert re.search(rf"(: |; ){re.escape(name)} [0-9.]+ s (meets|misses by [0-9.]+×)", targets)
    assert re.search(r"[0-9.]+ runs/s", out)
    assert re.search(r"afsmc\s+compiled\s+[0-9.]+\s+[0-9.]+\s+[0-9]+×\s+0\.0e\+00, 0\.0e\+00", out)
    # the numpy loop agrees to rounding (its own sums and solves), not bit for bit
    numpy_row = re.search(r"afsmc\s+numpy\s+[0-9.]+\s+[0-9.]+\s+[0-9]+×\s+(\S+), (\S+)", out)
    assert numpy_row
    assert max(float(numpy_row[1]), float(numpy_row[2])) < 1e-9
    assert re.search(r"lqr\s+numpy\s+[0-9.]+\s+[0-9.]+\s+[0-9]+×", out)
    assert re.search(r"median of the rounds' ratios; range [0-9.]+–[0-9.]+", out)
    assert "simulator loop (_run) with the AFSMC" in out
    overhead = re.search(
        r"\(e\) per-run overhead at ([0-9,]+) short runs.*overhead besides the simulation "
        r"([0-9.]+) ms/run .*the folder holds ([0-9,]+) files",
        out,
    )
    assert overhead
    assert int(overhead[1].replace(",", "")) >= 30
    assert float(overhead[2]) > 0


def test_bench_refuses_a_non_positive_duration(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--pc-continuous-T", "0"]) == 2
    assert "--pc-continuous-T: got 0.0, expected a duration > 0 s" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("option", "value"),
    [("--repeats", "0"), ("--batch", "-3"), ("--jobs", "0"), ("--overhead-runs", "0")],
)
def test_bench_refuses_a_count_below_one(
    capsys: pytest.CaptureFixture[str], option: str, value: str
) -> None:
    assert main(["bench", option, value]) == 2
    assert f"{option}: got {value}, expected an integer ≥ 1" in capsys.readouterr().err


def test_bench_refuses_more_overhead_runs_than_a_study_may_hold(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["bench", "--overhead-runs", "50001"]) == 2
    assert "--overhead-runs: got 50001, expected at most 50,000" in capsys.readouterr().err


def test_the_overhead_study_has_at_least_the_runs_asked_for_all_distinct() -> None:
    from study.bench.overhead import measure_overhead, overhead_config
    from study.design.scenarios import expand_runs

    for runs in (1, 7, 100, 101):
        specs = expand_runs(overhead_config(runs))
        assert runs <= len(specs) < runs + 2 * int(runs**0.5) + 2
        assert len({s.run_id for s in specs}) == len(specs)
    figures = measure_overhead(9)
    assert figures.runs == 9
    assert min(figures.simulation, figures.executed, figures.stored) > 0  # figures, not a test
    # the execution is timed in two passes around the stored study, and their mean compared
    assert min(figures.executed_passes) > 0
    assert figures.executed == sum(figures.executed_passes) / 2
    # a rows chunk and a series pack per chunk (and 5 files besides), not two files per run
    assert 7 <= figures.files < 2 * figures.runs


def test_the_usage_line_names_every_option_and_execute_counts_no_figures() -> None:
    """The usage line omitted ``--overhead-runs``; ``execute`` said "the four speed figures"
    while :func:`study.bench.suite.print_bench` prints (a)–(e) and (d')."""
    parser = argparse.ArgumentParser()
    bench.configure(parser)
    options = [a.option_strings[-1] for a in parser._actions if "-h" not in a.option_strings]
    assert bench.__doc__ is not None
    usage = bench.__doc__.split("\n\n", 1)[0]
    missing = [option for option in options if f"[{option}" not in usage]
    assert missing == [], f"the usage line omits {missing}"
    assert bench.execute.__doc__ is not None
    assert not re.search(r"\b(three|four|five|six) speed figures", bench.execute.__doc__)
