"""Dask and Optuna are extras: the main job never imports them, and asking for what needs one
without it installed names the extra to install."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from afsmc_study.main import main
from study.errors import MissingExtraError, import_extra
from study.run.scheduler import probe_scheduler

ROOT = Path(__file__).resolve().parents[1]
_EXTRAS = ("dask", "distributed", "optuna", "sqlalchemy")

TINY = """\
[study]
name = "extras"
seed = 1

[[controllers]]
name = "lqr"

[simulation]
T = 0.2
"""


def test_the_dependencies_leave_dask_and_optuna_to_extras_the_tests_install() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    names = [dep.split(">")[0].split("[")[0].strip() for dep in project["dependencies"]]
    assert not set(names) & {"dask", "distributed", "optuna"}
    extras = project["optional-dependencies"]
    assert any(dep.startswith("dask[distributed]") for dep in extras["dask"])
    assert any(dep.startswith("optuna") for dep in extras["tune"])
    assert "afsmc-study[dask,tune]" in extras["test"]  # CI installs .[test,...]


def test_the_main_jobs_commands_import_neither_dask_nor_optuna() -> None:
    modules = [f"afsmc_study.{name}" for name in ("run", "report", "check", "findings", "paper")]
    script = (
        "import importlib, sys\n"
        f"for name in {modules!r}: importlib.import_module(name)\n"
        "import reports.assemble.report, study.studies, study.run.runner\n"
        f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({_EXTRAS!r})))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert done.stdout.strip() == "[]"


def test_import_extra_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "optuna", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'afsmc-study\[tune\]'"):
        import_extra("optuna", "tune", "afsmc-study tune")


def test_scheduler_without_dask_names_the_extra(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(MissingExtraError, match="--scheduler needs distributed"):
        probe_scheduler("tcp://127.0.0.1:8786")
    config = tmp_path / "tiny.toml"
    config.write_text(TINY, encoding="utf-8")
    args = ["run", str(config), "--out", str(tmp_path / "out"), "--no-report", "--no-progress"]
    assert main([*args, "--scheduler", "tcp://127.0.0.1:8786"]) == 2
    err = capsys.readouterr().err
    assert "afsmc-study run: error: --scheduler needs distributed" in err
    assert "pip install 'afsmc-study[dask]'" in err
    assert not (tmp_path / "out" / "runs").exists()  # refused before any run


def test_tune_without_optuna_names_the_extra(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "optuna", None)
    out = tmp_path / "tune"
    assert main(["tune", "tune-smoke", "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "afsmc-study tune: error: afsmc-study tune needs optuna" in err
    assert "pip install 'afsmc-study[tune]'" in err
    assert not out.exists()  # refused before the folder is made
