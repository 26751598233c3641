"""The realism study's real drive and encoder section (reports.sections.hardware), on a
synthetic table whose effects are known."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from reports.sections.hardware import (
    chatter_cutoff,
    chattering_table,
    design_frame,
    factor_effects,
    hardware_findings,
    hardware_table,
    sweep_frame,
    sweep_table,
)

DELAYS = (0.0, 0.001, 0.005, 0.010)
DRIVES = (("ideal", math.inf), ("200 Hz", 200.0), ("50 Hz", 50.0), ("20 Hz", 20.0))


def _row(controller: str, scenario: str, **values: object) -> dict:
    row = {
        "controller": controller,
        "scenario": scenario,
        "plant": "rigid",
        "m0_factor": 1.0,
        "m1_factor": 1.0,
        "l_factor": 1.0,
        "noise_q": 0.0,
        "u_max": math.inf,
        "track_limit": math.inf,
        "disturbance_kind": "none",
        "q1_0": 0.2,
        "q2_0": 0.2,
        "Ts": 1e-3,
        "actuator": "ideal",
        "actuator_bandwidth": math.inf,
        "delay": 0.0,
        "encoder_counts": 0,
        "friction": "none",
        "success": True,
        "rms_tail": 1e-3,
        "u_tv": 100.0,
        "u_hf_power": 1.0,
        "u_rate_rms": 10.0,
    }
    row.update(values)
    return row


def _table() -> pd.DataFrame:
    """Two controllers on the 16-point array: "robust" whose tail RMS is ×4 with the encoder;
    "fragile" that falls with friction and whose drive's HF power is the larger."""
    rows = []
    for a in range(4):
        for b in range(4):
            noise, friction = (a & 1) ^ (b & 1), (a >> 1) ^ (b >> 1)
            encoder = noise ^ friction
            drive, bandwidth = DRIVES[b]
            scenario = "axes" if a == b == 0 else f"hardware {a}{b}"
            common = {
                "delay": DELAYS[a],
                "actuator": drive,
                "actuator_bandwidth": bandwidth,
                "noise_q": 1e-4 if noise else 0.0,
                "friction": "pivot and carriage" if friction else "none",
                "encoder_counts": 4096 if encoder else 0,
            }
            rows.append(
                _row(
                    "robust",
                    scenario,
                    **common,
                    rms_tail=4e-3 if encoder else 1e-3,
                    u_tv=50.0,
                    u_hf_power=0.5 if b else 5.0,
                )
            )
            rows.append(
                _row(
                    "fragile",
                    scenario,
                    **common,
                    success=not friction,
                    rms_tail=2e-3,
                    u_tv=20.0,
                    u_hf_power=3.0 if b else 0.1,
                )
            )
    rows.append(_row("robust", "axes", m1_factor=1.5))  # a factorial run outside the design
    for Ts in (2.5e-4, 5e-4, 2e-3):
        rows.append(_row("robust", f"Ts sweep: {Ts * 1e3:g} ms, ideal drive", Ts=Ts, u_tv=7.0))
    return pd.DataFrame(rows)


def test_the_design_frame_takes_the_array_and_its_ideal_point_from_the_factorial() -> None:
    design = design_frame(_table())
    assert len(design) == 32  # 16 points × 2 controllers, the m1 × 1.5 run left out
    assert set(design["delay_level"]) == {"0 ms", "1 ms", "5 ms", "10 ms"}
    ideal = design[(design["scenario"] == "axes")]
    assert len(ideal) == 2
    assert design_frame(_table()[~_table()["scenario"].str.startswith("hardware")]).empty


def test_main_effects_recover_the_effects_put_in() -> None:
    effects = {(e.controller, e.factor): e for e in factor_effects(design_frame(_table()))}
    assert effects["robust", "encoder"].ratio == pytest.approx(4.0)
    for factor in ("delay", "drive", "noise", "friction"):  # balanced: no leak into the others
        assert effects["robust", factor].ratio == pytest.approx(2.5 / 2.5), factor
    fragile = effects["fragile", "friction"]
    assert (fragile.held, fragile.runs, fragile.held_base, fragile.runs_base) == (0, 8, 8, 8)
    assert math.isnan(fragile.ratio)  # nothing held with friction
    assert effects["robust", "drive"].level == "20 Hz"
    assert effects["robust", "delay"].level == "10 ms"


def test_findings_name_who_holds_what_fails_with_and_the_chattering_ranking() -> None:
    text = hardware_findings(_table(), 25.0)
    assert "robust hold every run" in text[0]
    assert "fragile 8/16 (all 8 with friction)" in text[0]
    assert "robust encoder on 4×" in text[1]
    assert "least first: robust, fragile" in text[2]  # HF power with the real drives
    assert (
        "TV(u) of the held command as the study's other findings measure it: fragile, robust"
        in text[2]
    )
    assert text[-1].startswith("Sample period Ts = 0.25 to 2 ms")
    assert "robust, ideal drive: TV(u) 7 to 7 N" in text[-1]


def test_tables_have_a_row_per_controller_and_the_sweep_a_row_per_metric() -> None:
    design = design_frame(_table())
    effects = hardware_table(design)
    assert [row[0] for row in effects.rows] == ["robust", "fragile"]
    assert effects.rows[1][1] == "8/16"
    chatter = chattering_table(design, 25.0)
    assert chatter.rows[0][4] == "0.5"  # robust's HF power with a real drive
    sweep = sweep_frame(_table())
    assert sorted(sweep["Ts"]) == [2.5e-4, 5e-4, 1e-3, 2e-3]  # the 1 ms run from the factorial


def test_the_cutoff_is_read_from_the_config_text_or_defaults() -> None:
    assert chatter_cutoff({"config_text": "[metrics]\nchatter_cutoff_hz = 40.0\n"}) == 40.0
    assert chatter_cutoff({"config_text": "[study]\nname = 'x'\n"}) == 25.0
    assert chatter_cutoff({}) == 25.0
    assert chatter_cutoff({"config_text": "not = = toml"}) == 25.0
    assert np.isfinite(chatter_cutoff({"config_text": ""}))


def test_the_sweep_table_tells_a_missing_run_from_one_that_fell() -> None:
    table = _table()
    fell = _row("fragile", "Ts sweep: 0.5 ms, ideal drive", Ts=5e-4, success=False)
    sweep = sweep_frame(pd.concat([table, pd.DataFrame([fell])], ignore_index=True))
    out = sweep_table(sweep, 25.0)
    rows = {(row[0], row[2]): row[3:] for row in out.rows}
    assert out.columns[3:] == ["Ts 0.25 ms", "Ts 0.5 ms", "Ts 1 ms", "Ts 2 ms"]
    # fragile ran at 0.5 ms (and fell) and at 1 ms (the factorial's run), never at 0.25 or 2 ms
    assert rows["fragile", "tail RMS (rad)"] == ["–", "fell", "0.002", "–"]
    assert rows["robust", "TV(u) (N)"] == ["7", "7", "50", "7"]
    assert "fell: the run failed; –: no run of that controller and drive" in (out.note or "")


def test_the_design_sentence_follows_the_design() -> None:
    """Points, orthogonality, starts, encoder counts, rate estimate, friction and plant are
    read from the table, not written in."""
    table = _table()
    first = hardware_findings(table, 25.0)[0]
    assert first.startswith(
        "Under a real drive and encoder (the rigid plant; a 16-point orthogonal array of delay "
        "0, 1, 5, 10 ms, a first-order drive of 200, 50, 20 Hz or the ideal one, sensor noise, "
        "pivot and carriage friction, and a 4,096-count encoder; 16 runs a controller from one "
        "start): "
    )
    assert "(16-point orthogonal array × 1 start;" in (
        hardware_table(design_frame(table)).note or ""
    )
    other = pd.concat([table, table[table["scenario"] != "axes"].assign(q1_0=0.4)])
    other = other[other["scenario"] != "hardware 33"]  # one point fewer: no longer balanced
    other["encoder_counts"] = other["encoder_counts"].replace(4096, 8192)
    other["friction"] = other["friction"].replace("pivot and carriage", "pivot")
    other["rate_estimate"] = np.where(other["encoder_counts"] > 0, "difference", "measured")
    other["rate_cutoff"] = 50.0
    first = hardware_findings(other, 25.0)[0]
    assert "a 15-point design of delay" in first
    assert "pivot friction, and an 8,192-count encoder with a filtered-difference rate;" in first
    assert "29 runs a controller from two starts" in first  # 15 points at 0.2, 14 at 0.4
    note = hardware_table(design_frame(other)).note or ""
    assert "(15-point design × 2 starts;" in note


def test_the_sweep_sentence_and_note_say_where_the_sweep_ran() -> None:
    table = _table()
    assert "(rigid plant, the paper's start;" in hardware_findings(table, 25.0)[-1]
    sweep = table["scenario"].str.startswith("Ts sweep")
    moved = table.assign(
        q1_0=np.where(sweep, 0.4, table["q1_0"]), q2_0=np.where(sweep, -0.4, table["q2_0"])
    )
    text = hardware_findings(moved, 25.0)[-1]
    assert text.startswith("Sample period Ts = 0.25 to 2 ms (rigid plant, q(0) = (0.4, −0.4) rad;")
    note = sweep_table(sweep_frame(moved), 25.0).note or ""
    assert note.startswith("Rigid plant, q(0) = (0.4, −0.4) rad, one run per cell")
