"""Synthetic report inputs at the bundled configs' controller labels, for the layout tests.

:func:`report_labels` gives the default study's controller labels and the longest label of
the bundled configs; :func:`series_for` and :func:`metrics_for` give nominal time series and
an augmented metrics table for them, enough for every per-controller figure builder.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd

from reports.data.result_set import MASS_AXIS, Q0_AXIS

__all__ = ["bundled_labels", "metrics_for", "report_labels", "series_for"]

CONFIGS = Path(__file__).resolve().parents[1] / "study" / "configs"


def bundled_labels(name: str) -> list[str]:
    """The controller labels of a bundled config, a sweep's label at its first value."""
    config = tomllib.loads((CONFIGS / name).read_text(encoding="utf-8"))
    labels = []
    for entry in config.get("controllers", []):
        label = entry.get("label", entry["name"])
        first = {key: values[0] for key, values in entry.get("sweep", {}).items()}
        labels.append(label.format(**first))
    return labels


def report_labels() -> list[str]:
    """The default study's labels and the longest label of the bundled configs."""
    labels = bundled_labels("default.toml")
    longest = max([*labels, *bundled_labels("frontier.toml")], key=len)
    return labels if longest in labels else [*labels, longest]


def series_for(labels: list[str], T: float = 4.0, dt: float = 1e-3) -> dict[str, pd.DataFrame]:
    """Nominal time series: sinusoid tracking, one controller chattering hard."""
    t = np.arange(0.0, T + dt / 2, dt)
    out = {}
    for n, label in enumerate(labels):
        scale = 10.0 ** -(n % 5)
        chatter = n == 6
        e1 = 0.2 * np.exp(-2 * t) + scale * 1e-3 * np.sin(7 * t)
        e2 = 0.2 * np.exp(-3 * t) + scale * 1e-3 * np.cos(5 * t)
        sign = np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0)
        if chatter:
            e1 = e1 + 2e-3 * sign
            e2 = e2 - 2e-3 * sign
        qd1, qd2 = math.pi / 15 * np.sin(t), math.pi / 10 * np.cos(t)
        u1 = -3 + 0.1 * t + (75 * sign if chatter else 0.0)
        out[label] = pd.DataFrame(
            {
                "time": t,
                "q1": qd1 - e1,
                "q2": qd2 - e2,
                "qd1": qd1,
                "qd2": qd2,
                "e1": e1,
                "e2": e2,
                "qd1_dot": math.pi / 15 * np.cos(t),
                "qd2_dot": -math.pi / 10 * np.sin(t),
                "q1_dot": math.pi / 15 * np.cos(t) - np.gradient(e1, t),
                "q2_dot": -math.pi / 10 * np.sin(t) - np.gradient(e2, t),
                "u1": u1,
                "u2": 1.5 + 0.2 * t - (60 * sign if chatter else 0.0),
            }
        )
    return out


def metrics_for(labels: list[str]) -> pd.DataFrame:
    """An augmented metrics table over 2 masses × 2 initial angles, 2 disturbances."""
    rng = np.random.default_rng(0)
    rows = []
    for n, label in enumerate(labels):
        for mass in (1.0, 2.0):
            for q0 in ((0.2, 0.2), (0.4, -0.4)):
                for k in range(2):
                    ok = not (label.startswith("smc") and mass == 2.0 and k == 0)
                    rows.append(
                        {
                            "controller": label,
                            "scenario": f"mc-{len(rows)}",
                            "success": ok,
                            "rms_tail": 10.0 ** (-2 - n % 4) * (1 + rng.random()) if ok else np.nan,
                            MASS_AXIS: mass,
                            Q0_AXIS: f"({q0[0]:g}, {q0[1]:g})",
                            "q1_0": q0[0],
                            "q2_0": q0[1],
                        }
                    )
    return pd.DataFrame(rows)
