"""reports.sections.provenance.package_differences: every folder's versions against the main's."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from reports.data.result_set import ResultSet
from reports.sections.provenance import package_differences


def _folder(packages: dict[str, str], code: str = "0.1") -> ResultSet:
    manifest = {"packages": packages, "code_version": code}
    return ResultSet(Path("."), pd.DataFrame(), manifest)


def test_a_package_missing_on_either_side_is_reported() -> None:
    main = _folder({"numpy": "2.0", "scipy": "1.13", "numba": "0.60"})
    sets = {
        "main": main,
        "roa": _folder({"numpy": "2.0", "numba": "0.60"}),  # scipy not recorded
        "frontier": _folder({"numpy": "2.0", "scipy": "1.13", "numba": "0.60", "control": "0.10"}),
        "same": _folder({"numpy": "2.0", "scipy": "1.13", "numba": "0.60"}),
    }
    roa, frontier, same = package_differences(sets)
    assert roa == "The roa results differ from the main ones in: scipy 1.13 → absent."
    assert frontier == "The frontier results differ from the main ones in: control absent → 0.10."
    assert same.startswith("The same results were produced with the same code and package")
    code = package_differences({"main": main, "tune": _folder({"numpy": "2.1"}, "0.2")})
    assert code == [
        "The tune results differ from the main ones in: code 0.1 → 0.2; numpy 2.0 → 2.1; "
        "scipy 1.13 → absent; numba 0.60 → absent."
    ]


def test_without_a_main_folder_the_error_says_so() -> None:
    with pytest.raises(ValueError, match=r"no 'main' results folder among the roles \['roa'\]"):
        package_differences({"roa": _folder({})})
    assert package_differences({"main": _folder({})}) == []
