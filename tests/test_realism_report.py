"""reports/sections/realism.py: "Under real conditions" from a table with known numbers."""

from __future__ import annotations

import itertools
import math

import pandas as pd

from reports.data.result_set import augment
from reports.render.figures import EmbeddedFigure
from reports.sections.realism import (
    condition_frame,
    condition_table,
    findings,
    paired_ratios,
    paired_table,
    paper_case_table,
    realism_blocks,
)
from study.design.scenarios import AXIS_COLUMNS


def _row(controller, plant, noise, u_max, rms, travel, track=math.inf, success=True):
    return {
        "run_id": f"{controller}-{plant}-{noise}-{u_max}-{track}",
        "controller": controller,
        "scenario": "axes" if math.isinf(track) else "track",
        "plant": plant,
        "disturbance_kind": "none",
        "m0_factor": 1.0,
        "m1_factor": 1.0,
        "l_factor": 1.0,
        "q1_0": 0.2,
        "q2_0": 0.2,
        "noise_q": noise,
        "noise_qdot": 10 * noise,
        "u_max": u_max,
        "track_limit": track,
        "T": 20.0,
        "success": success,
        "t_fail": math.nan if success else 2.5,
        "rms_tail_q1": rms,
        "rms_tail_q2": rms,
        "rms_tail": rms,
        "u_tv": 100.0 + 1e6 * noise,
        "chatter_hf_share": 0.01,
        "carriage_travel": travel,
        "carriage_speed_peak": 1.0,
    }


def _table() -> pd.DataFrame:
    rows = []
    for plant, noise, u_max in itertools.product(("paper", "rigid"), (0.0, 1e-3), (math.inf, 25.0)):
        factor = 4.0 if plant == "rigid" else 1.0
        rows.append(_row("lqr", plant, noise, u_max, 1e-3 * factor, 50.0))
        rows.append(_row("lqr-carriage", plant, noise, u_max, 2e-3, 3.5))
    rows.append(_row("lqr", "paper", 0.0, math.inf, math.nan, 5.1, track=5.0, success=False))
    rows.append(_row("lqr-carriage", "paper", 0.0, math.inf, 2e-3, 3.5, track=5.0))
    return augment(pd.DataFrame(rows), AXIS_COLUMNS)


def test_conditions_exclude_the_finite_track_runs():
    runs = condition_frame(_table())
    assert len(runs) == 16
    assert set(runs["condition"]) >= {
        "paper · noise none · sat none",
        "rigid · noise σq 0.001, σq̇ 0.01 · sat 25 N",
    }


def test_condition_table_gives_ratios_to_the_idealised_case():
    table = condition_table(condition_frame(_table()))
    lqr_rows = [row for row in table.rows[:8]]
    assert lqr_rows[0][0] == "lqr"
    assert lqr_rows[0][1] == "paper"
    assert lqr_rows[0][5] == ("0.001", "reference")
    rigid = [row for row in lqr_rows if row[1] == "rigid"]
    # paired with the idealised run of the same scenario: one pair per condition here
    assert all(row[5] == ("0.004", "4× · 1/1 pair") for row in rigid)
    assert table.group_rows == [8]


def test_paper_case_table_shows_the_finite_track():
    table = paper_case_table(_table())
    cells = {(row[0], row[1]): row for row in table.rows}
    assert cells[("lqr", "paper")][8] == ("left", "at t = 2.5 s")
    assert cells[("lqr-carriage", "paper")][8] == "held"
    assert table.columns[-1] == "on a ±5 m track"
    assert cells[("lqr", "rigid")][8] == "–"


def test_findings_state_the_carriage_travel_and_who_holds_on_the_track():
    df = _table()
    text = findings(df, condition_frame(df))
    assert text[0] == (
        "In the paper's §6 case (paper plant, endless track, 20 s) the carriage travels "
        "3.5–50 m from its start (lqr 50 m, lqr-carriage 3.5 m); on a ±5 m track lqr-carriage "
        "holds and lqr leaves it."
    )
    lqr = next(line for line in text if line.startswith("lqr:"))
    assert lqr.startswith(
        "lqr: rigid against paper plant, paired over the noise-free, unsaturated scenarios, "
        "a single scenario (both held; lqr held in 1/1 on the paper plant, 1/1 on the rigid "
        "plant): tail RMS 4× (one pair, no interval)"
    )
    assert "Sensor noise σq 0.001 rad, σq̇ 0.01 rad/s against none" in lqr
    assert "TV(u) 11× (one pair, no interval)" in lqr  # (100 + 1000) / 100


def test_paired_table_shows_each_controller_and_comparison():
    runs = condition_frame(_table())
    table = paired_table(runs)
    assert [row[0] for row in table.rows] == ["lqr", "lqr-carriage"]
    assert table.columns[1] == "rigid / paper plant: tail RMS"
    cells = dict(zip(table.columns, table.rows[0], strict=True))
    assert cells["rigid / paper plant: tail RMS"] == ("4×", "1/1 pair")
    assert cells["noise σq 0.001 / none: TV(u)"] == ("11×", "1/1 pair")
    assert cells["25 N / no saturation: tail RMS"] == ("1×", "1/1 pair")
    carriage = dict(zip(table.columns, table.rows[1], strict=True))
    assert carriage["rigid / paper plant: tail RMS"] == ("1×", "1/1 pair")


def test_a_failure_in_one_condition_leaves_its_scenario_out_of_the_pairs():
    df = _table()
    rigid = (df["controller"] == "lqr") & (df["plant"] == "rigid") & (df["noise_q"] == 0)
    df.loc[rigid, ["success", "rms_tail"]] = [False, math.nan]
    runs = condition_frame(df)
    ratios = paired_ratios(runs)
    r = ratios[("lqr", "rigid / paper plant: tail RMS")]
    assert (r.n_total, r.n_ok_before, r.n_ok_after, r.n_both) == (1, 1, 0, 0)
    assert paired_table(runs, ratios).rows[0][1] == ("–", "0/1 pair")


def test_realism_blocks_hold_a_figure_and_three_tables():
    blocks = realism_blocks(_table())
    assert sum(isinstance(b, EmbeddedFigure) for b in blocks) == 1
    assert [getattr(b, "key", "") for b in blocks if hasattr(b, "columns")] == [
        "table-realism-paired",
        "table-realism-paper-case",
        "table-realism-conditions",
    ]


def test_the_carriage_sentence_follows_the_runs():
    """Who holds on the track, the travel and the duration come from the table: nothing is
    said of a controller by its name."""
    df = _table()
    track = df["scenario"] == "track"
    df.loc[track & (df["controller"] == "lqr"), ["success", "carriage_travel"]] = [True, 4.0]
    df.loc[df["controller"] == "lqr", "carriage_travel"] = 4.0
    df["T"] = 10.0
    text = findings(df, condition_frame(df))[0]
    assert text.startswith("In the paper's §6 case (paper plant, endless track, 10 s)")
    assert "travels 3.5–4 m from its start (lqr 4 m, lqr-carriage 3.5 m)" in text
    assert text.endswith("on a ±5 m track every controller run there holds (lqr and lqr-carriage).")
    df.loc[track, "success"] = False
    text = findings(df, condition_frame(df))[0]
    assert text.endswith("every controller run there leaves it (lqr and lqr-carriage).")
    assert "on a" not in findings(df[~track], condition_frame(df[~track]))[0]


def test_the_notes_and_caption_follow_the_scenarios_and_the_noise():
    df = _table()
    runs = condition_frame(df)
    assert "each condition (one scenario);" in (condition_table(runs).note or "")
    assert ", 20 s. Carriage travel" in (paper_case_table(df).note or "")
    blocks = realism_blocks(df)
    figure = next(b for b in blocks if isinstance(b, EmbeddedFigure))
    assert "σq: noise on the angles (rad), with 10 times that on the rates (rad/s);" in (
        figure.caption
    )
    rows = []
    for q0, kind in itertools.product(((0.2, 0.2), (0.4, -0.4), (0.1, 0.1)), ("none", "step")):
        more = df.assign(q1_0=q0[0], q2_0=q0[1], disturbance=kind, noise_qdot=df["noise_q"], T=5.0)
        rows.append(more.assign(run_id=more["run_id"] + f"-{q0}-{kind}"))
    wider = pd.concat(rows, ignore_index=True)
    note = condition_table(condition_frame(wider)).note or ""
    assert "each condition (2 disturbances × 3 initial angles);" in note
    assert ", 5 s. Carriage travel" in (paper_case_table(wider).note or "")
    figure = next(b for b in realism_blocks(wider) if isinstance(b, EmbeddedFigure))
    assert "σq: noise on the angles (rad), the same on the rates (rad/s);" in figure.caption
