"""Layout of the report's figures: no text printed over other text, at the bundled labels.

Every figure builder that draws one panel, line or legend entry per controller is drawn on
synthetic data for the controllers of the bundled default study, with the longest label of
the bundled configs (default.toml, frontier.toml) added; :mod:`reports.render.figure_checks` then
compares the window extents of the titles, axis labels, tick labels and legend entries with
each other and with the figure's edges.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest
from matplotlib.figure import Figure
from report_samples import metrics_for, report_labels, series_for

import reports.sections.chattering
import reports.sections.heatmaps
import reports.sections.montecarlo
import reports.sections.roa
from reports.data.result_set import MASS_AXIS, Q0_AXIS, ScenarioAxis
from reports.render.figure_checks import text_overlaps, texts_outside
from reports.render.figures import EmbeddedFigure
from reports.sections.tracking import draw_phase, draw_tracking


def test_the_labels_are_the_bundled_ones() -> None:
    labels = report_labels()
    assert len(labels) >= 9
    assert "smc-matched-boundary (matched K)" in labels
    assert "smc-matched-boundary (AFSMC's information) f_max=16" in labels
    assert "sta-smc (Levant gains)" in labels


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

    for module in (
        reports.sections.heatmaps,
        reports.sections.chattering,
        reports.sections.montecarlo,
        reports.sections.roa,
    ):
        monkeypatch.setattr(module, "embed", keep)
    return figures


_MASS = ScenarioAxis("mass", "m1 factor", MASS_AXIS, [1.0, 2.0])
_Q0 = ScenarioAxis("q0", "initial angle (q1_0, q2_0) (rad)", Q0_AXIS, ["(0.2, 0.2)"])

BUILDERS: dict[str, Callable[[list[str]], object]] = {
    "heatmaps": lambda labels: reports.sections.heatmaps.mass_angle_heatmaps(
        metrics_for(labels), [_MASS, _Q0]
    ),
    "chatter-zoom": lambda labels: reports.sections.chattering.zoom_figure(series_for(labels)),
    "chatter-spectrum": lambda labels: reports.sections.chattering.spectrum_figure(
        series_for(labels)
    ),
    "montecarlo-cdf": lambda labels: reports.sections.montecarlo.cdf_figure(metrics_for(labels)),
    "roa-map": lambda labels: reports.sections.roa.roa_figure(metrics_for(labels)),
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
    assert_readable(draw(series_for(report_labels()), axis))


def test_the_checker_sees_titles_running_into_each_other() -> None:
    from reports.render.figures import new_figure, report_style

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
