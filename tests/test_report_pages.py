"""Layout of the report's PDF: every figure inside its page, no page left blank.

A short document of the report's tall figures (the chattering zoom, the region-of-attraction
map, a phase plot, drawn for the bundled default study's controllers and the longest bundled
label) goes through the report's own path, :func:`reports.render.html.render_html` and
:func:`reports.render.pdf.layout_pdf`; :func:`reports.render.page_checks.page_problems` then checks
the boxes WeasyPrint laid out.
"""

from __future__ import annotations

import base64

import pytest
from report_samples import metrics_for, report_labels, series_for

from reports.render.figures import EmbeddedFigure, embed, new_figure, report_style
from reports.render.html import Paragraph, Section, render_html
from reports.render.page_checks import page_images, page_problems
from reports.render.pdf import layout_pdf
from reports.sections import chattering, roa, tracking


@pytest.fixture(scope="module")
def tall_figures() -> list[EmbeddedFigure]:
    """The report's tallest figures at the bundled labels."""
    labels = report_labels()
    series = series_for(labels)
    with report_style():
        fig = new_figure(12.0)  # taller than a page: the template must shrink it
        fig.subplots(6, 1)
    figures = [
        chattering.zoom_figure(series),
        chattering.spectrum_figure(series),
        roa.roa_figure(metrics_for(labels)),
        tracking.phase_figure(series, 1, 6),
        embed(fig, "too-tall", "A figure taller than a page"),
    ]
    return [figure for figure in figures if figure is not None]


def test_tall_figures_fit_their_pages(tall_figures: list[EmbeddedFigure]) -> None:
    sections = [
        Section("chattering", "Chattering").add(*tall_figures[:2]),
        Section("roa", "Region of attraction").add(
            Paragraph("The map of every controller."), tall_figures[2]
        ),
        Section("phase", "Phase plots").add(tall_figures[3]),
        Section("tall", "Taller than a page").add(tall_figures[4]),
    ]
    document = layout_pdf(render_html("Layout", "tall figures", sections, for_pdf=True))
    problems = page_problems(document)
    assert not problems, "\n".join(map(str, problems))
    images = [box for page in document.pages for box in page_images(page)]
    assert len(images) == len(tall_figures) == 5


_PNG = base64.b64encode(
    bytes.fromhex(
        "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
        "1f15c4890000000d49444154789c6360f8cfc0000003010100c9fe92ef0000000049454e44ae426082"
    )
).decode("ascii")


def test_the_checker_sees_an_image_past_the_page_and_a_blank_page() -> None:
    html = (
        "<html><head><style>@page { size: A4; margin: 20mm }</style></head><body>"
        "<h2>A heading alone</h2>"
        f'<img alt="tall" src="data:image/png;base64,{_PNG}" '
        'style="display: block; width: 100mm; height: 400mm; break-before: avoid">'
        "</body></html>"
    )
    problems = [str(problem) for problem in page_problems(layout_pdf(html))]
    assert "page 1: blank (nothing but headings)" in problems
    assert any(p.startswith('page 2: image "tall" leaves') and "bottom" in p for p in problems)
