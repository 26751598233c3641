"""What ``pip install .`` installs: the five top-level packages, every sub-package, the data."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOP = ("afsmc", "baselines", "study", "reports", "afsmc_study")
"""The packages the project was given, and the one named after the distribution."""
DATA = {"study.configs": "*.toml", "reports.templates": "*", "reports.thresholds": "*.toml"}
"""Data folders installed as package data (no ``__init__.py``)."""


def _setuptools() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"][
        "setuptools"
    ]


def test_the_packages_list_is_every_package_and_data_folder() -> None:
    found = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for top in TOP
        for init in (ROOT / top).rglob("__init__.py")
    }
    listed = _setuptools()["packages"]
    assert len(listed) == len(set(listed))
    assert set(listed) == found | set(DATA)
    assert {name.split(".")[0] for name in listed} == set(TOP)


def test_every_top_level_package_ships_py_typed_and_its_data() -> None:
    data = _setuptools()["package-data"]
    for top in TOP:
        assert (ROOT / top / "py.typed").is_file(), top
        assert "py.typed" in data[top], top
    for package, pattern in DATA.items():
        assert data[package] == [pattern], package
        assert list(ROOT.joinpath(*package.split(".")).glob(pattern)), package


def test_the_console_script_is_the_distribution_package() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["scripts"] == {"afsmc-study": "afsmc_study.main:console"}
    assert (ROOT / "afsmc_study" / "__main__.py").is_file()
