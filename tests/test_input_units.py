"""Labels that show u take their unit from the study's plants (reports.data.input_units)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from reports.data.input_units import (
    DEFAULT_INPUT_UNIT,
    MIXED_UNITS,
    effort_labels,
    frame_input_unit,
    input_unit,
    squared,
)
from reports.render.tables import metric_header
from reports.sections.chattering import chatter_table
from reports.sections.verdict import verdict


def test_each_plant_declares_its_unit_and_a_mixture_claims_none() -> None:
    assert input_unit(["paper", "rigid", "paper"]) == "N"
    assert input_unit(["arm"]) == "N m"
    assert input_unit(["paper", "arm"]) == MIXED_UNITS
    assert input_unit(["no-such-plant"]) == MIXED_UNITS  # not installed: no unit is claimed
    assert input_unit([]) == DEFAULT_INPUT_UNIT


def test_a_table_without_a_plant_column_is_the_pendulum_s() -> None:
    assert frame_input_unit(pd.DataFrame({"controller": ["a"]})) == "N"
    assert frame_input_unit(pd.DataFrame({"plant": ["arm", "arm"]})) == "N m"


def test_squares_and_effort_labels() -> None:
    assert squared("N") == "N²"
    assert squared("N m") == "(N m)²"
    assert effort_labels() == {
        "u_peak": "peak |u| (N)",
        "u_tv": "TV(u) (N)",
        "u_energy": "∫u² dt (N²s)",
    }
    assert effort_labels("N m")["u_energy"] == "∫u² dt ((N m)²s)"
    assert metric_header("u_energy", "N m") == "∫u² dt ((N m)²·s)"
    assert metric_header("u_tv") == "TV(u) (N)"


def _series() -> pd.DataFrame:
    t = np.arange(0.0, 2.0, 0.01)
    return pd.DataFrame({"time": t, "u1": np.sin(40 * t), "u2": np.cos(40 * t)})


def test_the_chattering_table_of_an_arm_study_is_in_newton_metres() -> None:
    nominal = pd.DataFrame({"controller": ["a"], "plant": ["arm"], "u_tv": [3.0], "u_peak": [1.0]})
    columns = chatter_table(nominal, {"a": _series()}).columns
    assert "TV(u) (N m)" in columns
    assert "tail RMS of Δu per stored sample (N m)" in columns
    pendulum = chatter_table(nominal.assign(plant="paper"), {"a": _series()}).columns
    assert "TV(u) (N)" in pendulum


def test_the_verdict_states_effort_in_the_plant_s_unit() -> None:
    rows = [
        {
            "run_id": f"{label}-{m}",
            "controller": label,
            "plant": "arm",
            "disturbance": "none",
            "me_factor": m,
            "q1_0": 0.0,
            "q2_0": 0.0,
            "success": True,
            "cause": "",
            "rms_tail": scale * 0.01 * m,
            "u_tv": 10.0 * scale * m,
        }
        for label, scale in (("a", 1.0), ("b", 2.0))
        for m in (0.5, 1.0, 2.0)
    ]
    effort = [a for a in verdict(pd.DataFrame(rows)).aspects if a.aspect == "effort"]
    assert effort
    assert any(a.best for a in effort)
    assert all(a.value.endswith(" N m") for a in effort if a.best), [a.value for a in effort]
