"""Replaying the AFSMC kernel over a recorded run (reports.sections.learning)."""

from __future__ import annotations

import dataclasses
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


def test_the_scale_sentence_says_how_far_g_hat_moved_from_the_replay() -> None:
    """No fixed "Ĝ stays near its initial value": the drift is computed from Ĝ's series."""
    run = _fake_data()[0][1.0]
    still = dataclasses.replace(run, G_hat=np.repeat(run.G_hat[:1], len(run.t), axis=0))
    assert still.gain_drift() == 0.0
    assert "Ĝ moves from its start Ĝ₀ by RMS‖Ĝ − Ĝ₀‖/‖Ĝ₀‖ = 0." in (
        learning_section._scale_sentence(1.0, still)
    )
    moved = dataclasses.replace(still, G_hat=still.G_hat * np.linspace(1, 3, 5)[:, None, None])
    drift = np.sqrt(np.mean(np.linspace(0, 2, 5) ** 2))  # ‖Ĝ − Ĝ₀‖ = (k − 1)‖Ĝ₀‖
    assert moved.gain_drift() == pytest.approx(drift)
    text = learning_section._scale_sentence(1e4, moved)
    assert text.startswith("10000 × the paper's gains")
    assert f"RMS‖Ĝ − Ĝ₀‖/‖Ĝ₀‖ = {learning_section.format_number(drift)}." in text
    assert "stays near" not in text


def test_the_sweep_sentence_gives_the_runs_duration() -> None:
    rows = [
        {"sigma": s, "m1_factor": 1.0, "rms_on": 1.0, "rms_off": 1.0, "f_error": 0.9, "T": 5.0}
        for s in (1.0, 0.3)
    ]
    assert learning_section._sweep_sentence(rows).endswith("learn f within the 5 s run.")


def test_the_width_sweep_rows_carry_what_the_table_note_states() -> None:
    rows = learning_section.width_sweep(widths=(1.0,), m1_factors=(1.0,), T=0.5)
    assert (rows[0]["T"], rows[0]["reference_scale"], rows[0]["scale"]) == (0.5, 1e4, 1e4)


def test_the_section_writes_its_sweep_note_from_the_rows(monkeypatch: pytest.MonkeyPatch) -> None:
    run = _fake_data()[0][1.0]
    row = {
        "sigma": 0.3,
        "m1_factor": 2.0,
        "scale": 50.0,
        "max_f_hat": 1.0,
        "f_error": 0.5,
        "rms_on": 0.01,
        "rms_off": 0.02,
        "T": 5.0,
        "reference_scale": 100.0,
    }
    monkeypatch.setattr(learning_section, "_computed", lambda: ({1.0: run}, [row]))
    section = learning_section.learning_section()
    table = next(b for b in section.blocks if getattr(b, "key", "") == "table-width-sweep")
    assert (table.note or "").startswith("Paper's case (5 s); the gains are scaled")
    assert "equals that of σ = 1 at 100 × the paper's gains." in (table.note or "")
    texts = [b.text for b in section.blocks if isinstance(b, learning_section.Paragraph)]
    assert any("RMS‖Ĝ − Ĝ₀‖/‖Ĝ₀‖ = " in text for text in texts)
