"""Replaying the AFSMC kernel over a recorded run (reports.sections.learning)."""

from __future__ import annotations

import importlib
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from afsmc.adaptive import make_afsmc
from afsmc.plant import NOMINAL, drift_and_gain
from reports.data.computed_cache import function_code
from reports.sections import learning_cache, learning_section
from reports.sections.learning import Replay, replay, xi_norm2


def test_replay_reproduces_the_simulation_exactly():
    r = replay(make_afsmc(adaptation_scale=1e4), T=1.0, every=1)
    assert r.success
    assert r.max_replay_error == 0.0
    # at t = 0, θ = θ0 = 0 and w = w0 = G(0) of the nominal model: f̂ = 0, Ĝ = G(0)
    _, G0 = drift_and_gain(np.zeros(4), NOMINAL.as_array())
    assert np.all(r.f_hat[0] == 0.0)
    assert r.G_hat[0] == pytest.approx(G0)
    assert np.abs(r.f_hat).max() > 0.0  # adaptation moved θ


def test_membership_width_reaches_the_grid():
    wide, narrow = make_afsmc(), make_afsmc(membership_width=0.1)
    assert narrow.grid.width == 0.1
    # wide sets: ξ nearly uniform over 625 rules, ‖ξ‖² ≈ 1/625
    assert xi_norm2(wide) == pytest.approx(1 / 625, rel=0.2)
    assert xi_norm2(narrow) > 10 * xi_norm2(wide)


def _fake_data() -> tuple[dict[float, Replay], list[dict[str, float]]]:
    rng = np.random.default_rng(3)
    run = Replay(
        t=np.arange(5) * 0.01,
        f=rng.normal(size=(5, 2)),
        f_hat=rng.normal(size=(5, 2)),
        G=rng.normal(size=(5, 2, 2)),
        G_hat=rng.normal(size=(5, 2, 2)),
        tail_rms=float("nan"),
        success=False,
        max_replay_error=0.1 + 0.2,
    )
    return {1.0: run}, [{"sigma": 0.3, "rms_on": 1 / 3, "rms_off": float("nan")}]


def test_learning_cache_reads_back_exactly_and_recomputes_when_stale(
    tmp_path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("AFSMC_STUDY_NO_CACHE", raising=False)
    calls = []

    def compute():
        calls.append(1)
        return _fake_data()

    first = learning_cache.learning_data((1.0,), compute)
    again = learning_cache.learning_data((1.0,), compute)
    assert len(calls) == 1  # the second build read the file
    (scale, run), (stored,) = next(iter(again[0].items())), again[1]
    expected = first[0][1.0]
    assert scale == 1.0
    for name in ("t", "f", "f_hat", "G", "G_hat"):
        assert np.array_equal(getattr(run, name), getattr(expected, name))
    assert np.isnan(run.tail_rms)
    assert run.success is False
    assert run.max_replay_error == expected.max_replay_error
    assert stored["rms_on"] == 1 / 3
    assert np.isnan(stored["rms_off"])
    learning_cache.learning_data((1.0, 2.0), compute)  # another key: computed
    assert len(calls) == 2
    path = learning_cache.cache_file(learning_cache.learning_key((1.0,), compute))
    path.write_bytes(b"not an npz")  # a damaged file is computed again, not an error
    learning_cache.learning_data((1.0,), compute)
    assert len(calls) == 3
    # one flipped byte inside a stored array: the zip's CRC refuses it, and it is recomputed
    stored_bytes = bytearray(path.read_bytes())
    entries = zipfile.ZipFile(path).infolist()
    stored_bytes[entries[4].header_offset - 2] ^= 0xFF  # the end of run0_G's values
    path.write_bytes(bytes(stored_bytes))
    again = learning_cache.learning_data((1.0,), compute)
    assert len(calls) == 4
    assert np.array_equal(again[0][1.0].f, expected.f)


def test_the_learning_key_covers_the_module_that_calls_the_sweep(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The section's compute function and its arguments live in learning_section: its source,
    what it calls (reports.sections.learning) and its constants make the key."""
    found = function_code(learning_section._compute)
    assert {"reports.sections.learning_section", "reports.sections.learning"} <= set(found.modules)
    assert found.values == {"SCALES": "[1.0, 10000.0]"}
    key = learning_cache.learning_key(learning_section.SCALES, learning_section._compute)
    monkeypatch.setattr(learning_section, "SCALES", (1.0, 1e3))  # the constant the sweep reads
    assert learning_cache.learning_key((1.0, 1e4), learning_section._compute) != key


def _package(root: Path, helper: str, sweep: str) -> None:
    (root / "fakelearn").mkdir(exist_ok=True)
    (root / "fakelearn" / "__init__.py").write_text("")
    (root / "fakelearn" / "helpers.py").write_text(f"WIDTHS = (1.0, 0.3)\n\n{helper}\n")
    (root / "fakelearn" / "section.py").write_text(
        "from fakelearn.helpers import WIDTHS, sweep\n\n"
        f"{sweep}\n\n\ndef compute():\n    return {{}}, sweep(WIDTHS, ARGS)\n"
    )


def test_the_learning_key_follows_every_module_the_compute_function_reaches(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Editing the module that defines the compute function, a module it calls, or a constant
    it imports from elsewhere changes the key; nothing else about it does."""
    monkeypatch.syspath_prepend(str(tmp_path))
    helper = "def sweep(widths, args):\n    return [{'sigma': w} for w in widths]"
    _package(tmp_path, helper, "ARGS = 1")
    for name in ("fakelearn", "fakelearn.helpers", "fakelearn.section"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    section = importlib.import_module("fakelearn.section")
    assert set(function_code(section.compute).modules) == {"fakelearn.helpers", "fakelearn.section"}
    key = learning_cache.learning_key((1.0,), section.compute)
    assert learning_cache.learning_key((1.0,), section.compute) == key  # deterministic
    _package(tmp_path, helper, "ARGS = 2")  # the section's own constant
    assert (edited_section := learning_cache.learning_key((1.0,), section.compute)) != key
    _package(tmp_path, helper + "  # edited", "ARGS = 2")  # the module it calls
    assert learning_cache.learning_key((1.0,), section.compute) not in (key, edited_section)
    edited_helper = learning_cache.learning_key((1.0,), section.compute)
    monkeypatch.setattr(section, "WIDTHS", (1.0, 0.1))  # a constant imported from elsewhere
    assert learning_cache.learning_key((1.0,), section.compute) != edited_helper


def test_function_code_refuses_what_is_not_a_python_function() -> None:
    with pytest.raises(TypeError, match=r"expected a Python function.*of type builtin_function"):
        function_code(len)
