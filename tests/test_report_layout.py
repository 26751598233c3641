"""Layout of the report's figures: no text printed over other text, at the bundled labels.

Every figure builder that draws one panel, line or legend entry per controller is drawn on
synthetic data for the controllers of the bundled default study, with the longest label of
the bundled configs (default.toml, frontier.toml) added; :mod:`reports.figure_checks` then
compares the window extents of the titles, axis labels, tick labels and legend entries with
each other and with the figure's edges.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

import reports.chattering
import reports.heatmaps
import reports.montecarlo
import reports.roa
from reports.data import MASS_AXIS, Q0_AXIS, ScenarioAxis
from reports.figure_checks import text_overlaps, texts_outside
from reports.figures import EmbeddedFigure
from reports.tracking import draw_phase, draw_tracking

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


def test_the_labels_are_the_bundled_ones() -> None:
    labels = report_labels()
    assert len(labels) >= 9
    assert "smc-matched-boundary (matched K)" in labels
    assert "smc-matched-boundary (AFSMC's information) f_max=16" in labels
    assert "sta-smc (Levant gains)" in labels


def _series(labels: list[str], T: float = 4.0, dt: float = 1e-3) -> dict[str, pd.DataFrame]:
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


def _metrics(labels: list[str]) -> pd.DataFrame:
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


def assert_readable(fig: Figure) -> None:
    """No two texts of ``fig`` overlap and none runs off its edges."""
    overlaps = text_overlaps(fig)
    assert not overlaps, "\n".join(map(str, overlaps))
    outside = texts_outside(fig)
    assert not outside, "off the figure: " + "; ".join(text.describe() for text in outside)


@pytest.fixture
def drawn(monkeypatch: pytest.MonkeyPatch) -> list[Figure]:
    """The figures the builders hand to ``embed`` (kept instead of only their PNG)."""
    figures: list[Figure] = []

    def keep(fig: Figure, key: str, title: str, caption: str = "") -> EmbeddedFigure:
        figures.append(fig)
        return EmbeddedFigure(key, title, caption, "data:,", float(fig.get_figwidth()))

    for module in (reports.heatmaps, reports.chattering, reports.montecarlo, reports.roa):
        monkeypatch.setattr(module, "embed", keep)
    return figures


_MASS = ScenarioAxis("mass", "m1 factor", MASS_AXIS, [1.0, 2.0])
_Q0 = ScenarioAxis("q0", "initial angle (q1_0, q2_0) (rad)", Q0_AXIS, ["(0.2, 0.2)"])

BUILDERS: dict[str, Callable[[list[str]], object]] = {
    "heatmaps": lambda labels: reports.heatmaps.mass_angle_heatmaps(_metrics(labels), [_MASS, _Q0]),
    "chatter-zoom": lambda labels: reports.chattering.zoom_figure(_series(labels)),
    "chatter-spectrum": lambda labels: reports.chattering.spectrum_figure(_series(labels)),
    "montecarlo-cdf": lambda labels: reports.montecarlo.cdf_figure(_metrics(labels)),
    "roa-map": lambda labels: reports.roa.roa_figure(_metrics(labels)),
}
"""Builder name → a call that draws its figures for the given labels."""


@pytest.mark.parametrize("name", sorted(BUILDERS))
def test_embedded_figures_have_no_overlapping_text(name: str, drawn: list[Figure]) -> None:
    BUILDERS[name](report_labels())
    assert drawn
    for fig in drawn:
        assert_readable(fig)


@pytest.mark.parametrize("draw", [draw_tracking, draw_phase])
@pytest.mark.parametrize("axis", [1, 2])
def test_paper_figures_have_no_overlapping_text(draw: Callable, axis: int) -> None:
    assert_readable(draw(_series(report_labels()), axis))


def test_the_checker_sees_titles_running_into_each_other() -> None:
    from reports.figures import new_figure, report_style

    with report_style():
        fig = new_figure(2.0, 4.0)
        left, right = fig.subplots(1, 2)
        left.set_title("a title much longer than its panel is wide", loc="left")
        right.set_title("another", loc="left")
    overlaps = text_overlaps(fig)
    assert overlaps
    assert "a title much longer" in str(overlaps[0])
    left.plot([0, 1], label="an entry far too long")
    left.plot([1, 0], label="for the figure")
    fig.legend(loc="center left", bbox_to_anchor=(0.9, 0.5))
    assert [text.artist.get_text() for text in texts_outside(fig)] == [
        "an entry far too long",
        "for the figure",
    ]
