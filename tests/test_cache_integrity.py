"""The report's caches hold numbers checked against a hash of their content ("Trust, second
pass"): a poisoned entry, its key kept, is computed again and never shown."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from reports.data import computed_cache
from reports.sections import learning_cache
from reports.sections.learning import Replay
from study.errors import UsageError


def _fake_data() -> tuple[dict[float, Replay], list[dict[str, float]]]:
    rng = np.random.default_rng(4)
    run = Replay(
        t=np.arange(5) * 0.01,
        f=rng.normal(size=(5, 2)),
        f_hat=rng.normal(size=(5, 2)),
        G=rng.normal(size=(5, 2, 2)),
        G_hat=rng.normal(size=(5, 2, 2)),
        tail_rms=0.25,
        success=True,
        max_replay_error=0.0,
    )
    return {1.0: run}, [{"sigma": 0.3, "rms_on": 1 / 3, "rms_off": 0.5}]


def test_a_poisoned_learning_cache_is_recomputed_not_shown(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("AFSMC_STUDY_NO_CACHE", raising=False)
    calls = []

    def compute() -> tuple[dict[float, Replay], list[dict[str, float]]]:
        calls.append(1)
        return _fake_data()

    fresh = learning_cache.learning_data((1.0,), compute)
    path = learning_cache.cache_file(learning_cache.learning_key((1.0,), compute))
    with np.load(path, allow_pickle=False) as stored:
        arrays = {name: stored[name] for name in stored.files}
    meta = json.loads(str(arrays["meta"]))
    meta["runs"]["0"]["tail_rms"] = 0.001  # the table's number, the key kept
    meta["rows"][0]["rms_on"] = 0.0
    arrays["meta"] = np.array(json.dumps(meta))
    arrays["run0_f_hat"] = arrays["run0_f_hat"] * 0.0  # the figure's numbers
    np.savez(path, **arrays)
    with pytest.warns(computed_cache.CacheContentWarning, match=f"{path}.*computed again"):
        shown = learning_cache.learning_data((1.0,), compute)
    assert len(calls) == 2
    assert shown[0][1.0].tail_rms == fresh[0][1.0].tail_rms == 0.25
    assert shown[1] == fresh[1]
    assert np.array_equal(shown[0][1.0].f_hat, fresh[0][1.0].f_hat)
    again = learning_cache.learning_data((1.0,), compute)  # rewritten: read back, silently
    assert len(calls) == 2
    assert again[0][1.0].tail_rms == 0.25


def test_a_poisoned_computed_cache_is_recomputed_not_shown(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("AFSMC_STUDY_NO_CACHE", raising=False)
    calls = []

    def compute() -> dict[str, Any]:
        calls.append(1)
        return {"margin": 0.125, "rows": [[1.0, 2.0]]}

    fresh = computed_cache.cached_numbers("t", "k" * 64, compute)
    (path,) = (tmp_path / "afsmc-study" / "t").iterdir()
    stored = json.loads(path.read_text())
    stored["value"]["margin"] = 99.0  # the key kept
    path.write_text(json.dumps(stored))
    with pytest.warns(computed_cache.CacheContentWarning, match="computed again"):
        shown = computed_cache.cached_numbers("t", "k" * 64, compute)
    assert shown == fresh == {"margin": 0.125, "rows": [[1.0, 2.0]]}
    assert len(calls) == 2
    assert computed_cache.cached_numbers("t", "k" * 64, compute) == fresh
    assert len(calls) == 2


@pytest.mark.parametrize(("value", "computations"), [("0", 1), ("off", 1), ("1", 2)])
def test_the_learning_cache_reads_the_switch_as_the_other_caches_do(
    value: str, computations: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setenv("AFSMC_STUDY_NO_CACHE", value)  # "0" turned the cache off before
    calls = []

    def compute() -> tuple[dict[float, Replay], list[dict[str, float]]]:
        calls.append(1)
        return _fake_data()

    learning_cache.learning_data((1.0,), compute)
    learning_cache.learning_data((1.0,), compute)
    assert len(calls) == computations


def test_the_learning_cache_refuses_an_unknown_switch(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AFSMC_STUDY_NO_CACHE", "maybe")
    with pytest.raises(UsageError, match="AFSMC_STUDY_NO_CACHE: got 'maybe'"):
        learning_cache.learning_data((1.0,), _fake_data)
