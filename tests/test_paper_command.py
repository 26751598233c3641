"""``afsmc-study paper``: the §6 case, its data from study/ and its figures from reports/."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from afsmc_study.main import main
from study.run.paper import SUMMARY_COLUMNS, run_paper_case, write_paper_data


@pytest.mark.slow  # the whole command with its four figures, about 2.8 s
def test_paper_writes_data_figures_and_manifest(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--T", "0.5", "--controllers", "lqr,smc"]) == 0
    table = pd.read_csv(out / "metrics.csv")
    assert list(table["controller"]) == ["lqr", "smc"]
    assert list(table.columns[1 : len(SUMMARY_COLUMNS)]) == list(SUMMARY_COLUMNS[1:])
    series = pd.read_parquet(out / "timeseries.parquet")
    assert len(series) == 2 * 501  # 0.5 s at 1 ms, both ends
    manifest = json.loads((out / "manifest.json").read_text())
    assert (manifest["T"], manifest["Ts"], list(manifest["controllers"])) == (
        0.5,
        0.001,
        ["lqr", "smc"],
    )
    stems = ("fig4_q1_tracking", "fig5_q2_tracking", "fig6_e1_phase", "fig7_e2_phase")
    for stem in stems:
        assert (out / f"{stem}.png").stat().st_size > 0
        assert (out / f"{stem}.svg").stat().st_size > 0
    printed = capsys.readouterr().out
    assert printed.splitlines()[-1] == (
        f"wrote 8 figures, metrics.csv, timeseries.parquet, manifest.json to {out}"
    )


def test_the_data_are_written_without_the_figures(tmp_path: Path) -> None:
    results = run_paper_case(["lqr"], T=0.2)
    table, series = write_paper_data(results, tmp_path, T=0.2, Ts=1e-3)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "manifest.json",
        "metrics.csv",
        "timeseries.parquet",
    ]
    assert table["controller"].tolist() == ["lqr"]
    assert series["lqr"]["q1"].iloc[0] == pytest.approx(0.2)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--controllers", "lqr,nope"], "--controllers: got 'nope', expected comma-separated"),
        (["--T", "-1"], "--T, --Ts: simulation.T: got -1.0"),
        (["--Ts", "0"], "--T, --Ts: simulation.Ts"),
    ],
)
def test_bad_arguments_are_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    assert main(["paper", "--out", str(tmp_path / "p"), *args]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "p").exists()
