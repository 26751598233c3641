"""reports.data.computed_cache: where the file is, and which values of AFSMC_STUDY_NO_CACHE turn
the cache off."""

from __future__ import annotations

from pathlib import Path

import pytest

from reports.data import computed_cache
from study.errors import UsageError

KEY = "0123456789abcdef" * 4
VARIABLE = "AFSMC_STUDY_NO_CACHE"


@pytest.fixture
def home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A home folder of its own, the cache variables unset."""
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.delenv(VARIABLE, raising=False)
    return tmp_path / "home"


@pytest.mark.parametrize("xdg", [None, "", "relative/cache"])
def test_an_unset_empty_or_relative_xdg_cache_home_means_dot_cache(
    home: Path, monkeypatch: pytest.MonkeyPatch, xdg: str | None
) -> None:
    if xdg is not None:
        monkeypatch.setenv("XDG_CACHE_HOME", xdg)
    assert computed_cache.cache_folder("t") == home / ".cache" / "afsmc-study" / "t"


def test_an_absolute_xdg_cache_home_holds_the_file_named_by_32_digits_of_the_key(
    home: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert computed_cache.cached_numbers("t", KEY, lambda: [1.5]) == [1.5]
    found = list((tmp_path / "xdg").rglob("*.json"))
    assert found == [tmp_path / "xdg" / "afsmc-study" / "t" / f"{KEY[:32]}.json"]
    assert "<key[:32]>.json" in str(computed_cache.__doc__)


def _calls(monkeypatch: pytest.MonkeyPatch, value: str) -> int:
    """How often the value is computed over two reads with the variable set to ``value``."""
    monkeypatch.setenv(VARIABLE, value)
    calls = []
    for _ in range(2):
        computed_cache.cached_numbers("t", KEY, lambda: calls.append(1) or 1.0)
    return len(calls)


@pytest.mark.parametrize("value", ["1", "true", "YES", " on "])
def test_the_documented_values_turn_the_cache_off(
    home: Path, monkeypatch: pytest.MonkeyPatch, value: str
) -> None:
    assert _calls(monkeypatch, value) == 2
    assert not (home / ".cache").exists()


@pytest.mark.parametrize("value", ["", "0", "false", "No", "off"])
def test_the_documented_values_leave_the_cache_on(
    home: Path, monkeypatch: pytest.MonkeyPatch, value: str
) -> None:
    assert _calls(monkeypatch, value) == 1


def test_another_value_is_an_error_naming_the_variable_and_the_value(
    home: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(VARIABLE, "maybe")
    with pytest.raises(UsageError, match=r"AFSMC_STUDY_NO_CACHE: got 'maybe', expected one of 1"):
        computed_cache.cached_numbers("t", KEY, lambda: 1.0)
