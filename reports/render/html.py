"""The report's HTML: sections of blocks rendered by one Jinja2 template.

The same HTML string is written as ``report.html`` and given to WeasyPrint for
``report.pdf`` (:mod:`reports.render.pdf`), so both carry the same content. The template and its
style sheet live in ``reports/templates`` and are inlined: the HTML is one self-contained
file (figures are ``data:`` URIs) that opens offline.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import jinja2

from reports.render.figures import EmbeddedFigure
from reports.render.tables import Table

__all__ = [
    "FIGURE_MAX_HEIGHT_IN",
    "TEMPLATE_DIR",
    "Block",
    "Paragraph",
    "Preformatted",
    "Section",
    "figure_width",
    "render_html",
]

TEMPLATE_DIR = Path(__file__).parent.parent / "templates"

FIGURE_MAX_HEIGHT_IN = 8.5
"""Tallest a figure is shown in print, in: an A4 page's content area (267 mm between the
margins of report.css) less a section heading, the figure's margins and a caption of three
lines, so that a figure follows its heading on one page and its caption stays clear of the
page footer."""


def figure_width(figure: EmbeddedFigure) -> str:
    """CSS width of ``figure``'s image: its drawn width, less if it would be too tall.

    Parameters
    ----------
    figure : EmbeddedFigure
        A rendered figure.

    Returns
    -------
    str
        A CSS length in inches, such that the image (its aspect kept) is at most
        :data:`FIGURE_MAX_HEIGHT_IN` tall; the style sheet also keeps it within the page's
        width (``max-width: 100%``).
    """
    width = figure.width_in
    if figure.height_in > FIGURE_MAX_HEIGHT_IN:
        width = width * FIGURE_MAX_HEIGHT_IN / figure.height_in
    return f"{width:.3f}in"


@dataclass(frozen=True)
class Paragraph:
    """A paragraph of generated text; ``note`` paragraphs say what is missing and why.

    Attributes
    ----------
    text : str
        The paragraph (plain text; the template escapes it).
    note : bool
        True for a note (styled ``note``), False for a finding (default).
    """

    text: str
    note: bool = False
    kind: ClassVar[str] = "paragraph"


@dataclass(frozen=True)
class Preformatted:
    """Verbatim text (a config file, a manifest) with a caption.

    Attributes
    ----------
    title : str
        The caption.
    text : str
        The verbatim text (shown in a ``<pre>`` element).
    key : str
        Anchor id of the block (empty: none).
    """

    title: str
    text: str
    key: str = ""
    kind: ClassVar[str] = "pre"


Block = Paragraph | Preformatted | Table | EmbeddedFigure
"""Anything a section holds."""


@dataclass
class Section:
    """A numbered section of the report.

    Attributes
    ----------
    key : str
        Anchor id (``provenance``, ``model``, …), used by the table of contents and the tests.
    title : str
        Heading.
    blocks : list of Block
        Content in order.
    in_pdf : bool
        False for reference material (configs, manifests, every failed run): the PDF keeps
        the heading and a line saying where the content is, and report.html shows it
        collapsed (a ``<details>`` element, opened by a click).
    """

    key: str
    title: str
    blocks: list[Block] = field(default_factory=list)
    in_pdf: bool = True

    def add(self, *blocks: Block | None) -> Section:
        """Append the blocks that are not None; return self."""
        self.blocks.extend(b for b in blocks if b is not None)
        return self

    def note(self, text: str) -> Section:
        """Append a plain note (e.g. that a results folder is absent); return self."""
        self.blocks.append(Paragraph(text, note=True))
        return self


def _kind(block: Block) -> str:
    if isinstance(block, Table):
        return "table"
    if isinstance(block, EmbeddedFigure):
        return "figure"
    return block.kind


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATE_DIR),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["kind"] = _kind
    env.filters["figure_width"] = figure_width
    return env


def render_html(
    title: str, subtitle: str, sections: list[Section], *, for_pdf: bool = False
) -> str:
    """Render the report.

    Parameters
    ----------
    title, subtitle : str
        Heading of the first page.
    sections : list of Section
        Numbered in order.
    for_pdf : bool
        Render for the PDF: a section with ``in_pdf`` false keeps its heading and a line
        saying the content is in report.html (default: the HTML, where such a section is
        collapsed).

    Returns
    -------
    str
        A complete HTML document with the style sheet inlined.
    """
    env = _environment()
    css = (TEMPLATE_DIR / "report.css").read_text(encoding="utf-8")
    template = env.get_template("report.html.j2")
    return template.render(
        title=title, subtitle=subtitle, sections=sections, css=css, for_pdf=for_pdf
    )
