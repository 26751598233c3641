"""``afsmc-study bench`` runs end to end and prints every figure the speed issue asks for."""

from __future__ import annotations

import re

import pytest

from cli.main import main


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
        "(parts)",
    ):
        assert label in out, label
    # a ratio to the plain loop, runs/s, and python-control ratios with exact agreement
    assert re.search(r"afsmc through simulate / plain loop = [0-9.]+×", out)
    assert re.search(r"[0-9.]+ runs/s", out)
    assert re.search(r"afsmc\s+compiled\s+[0-9.]+\s+[0-9.]+\s+[0-9]+×\s+0\.0e\+00, 0\.0e\+00", out)
    # the numpy loop agrees to rounding (its own sums and solves), not bit for bit
    numpy_row = re.search(r"afsmc\s+numpy\s+[0-9.]+\s+[0-9.]+\s+[0-9]+×\s+(\S+), (\S+)", out)
    assert numpy_row
    assert max(float(numpy_row[1]), float(numpy_row[2])) < 1e-9
    assert re.search(r"lqr\s+numpy\s+[0-9.]+\s+[0-9.]+\s+[0-9]+×", out)
    assert re.search(r"median of the rounds' ratios; range [0-9.]+–[0-9.]+", out)
    assert "simulator loop (_run) with the AFSMC" in out


def test_bench_refuses_a_non_positive_duration(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--pc-continuous-T", "0"]) == 2
    assert "--pc-continuous-T: got 0.0, expected a duration > 0 s" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("option", "value"), [("--repeats", "0"), ("--batch", "-3"), ("--jobs", "0")]
)
def test_bench_refuses_a_count_below_one(
    capsys: pytest.CaptureFixture[str], option: str, value: str
) -> None:
    assert main(["bench", option, value]) == 2
    assert f"{option}: got {value}, expected an integer ≥ 1" in capsys.readouterr().err
