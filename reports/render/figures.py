"""Figures for the report: a print-friendly style and embedding as base64 PNG.

Figures are built on :class:`matplotlib.figure.Figure` with an explicit Agg canvas (no pyplot
state, nothing global touched), inside :func:`report_style`, sized for an A4 page (≈ 7 in
wide) with 9-pt text, and embedded into the HTML as ``data:image/png;base64`` URIs so that the
report is one file.
"""

from __future__ import annotations

import base64
import io
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from PIL import Image

from reports.style import controller_style

__all__ = [
    "PAGE_WIDTH_IN",
    "PNG_COMPRESS_LEVEL",
    "EmbeddedFigure",
    "embed",
    "legend_columns",
    "mark_controller",
    "new_figure",
    "png_rgb",
    "report_style",
    "save_figure",
    "wrap_title",
]

PAGE_WIDTH_IN = 7.0
PNG_COMPRESS_LEVEL = 3
"""zlib level of the embedded PNGs: on the report's figures 40 % less time than Pillow's
default 6 for files 3 % larger (levels 1–3 cost alike, 1 is 5 % larger)."""
_DPI = 150
_RC: Any = {  # a dict of rcParams (typed Any: matplotlib's stub wants literal keys)
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
    "figure.dpi": 100.0,
    "savefig.dpi": float(_DPI),
    "axes.formatter.limits": (-3, 4),
    "axes.formatter.use_mathtext": True,
}


@dataclass(frozen=True)
class EmbeddedFigure:
    """A rendered figure ready for the template.

    Attributes
    ----------
    key : str
        Anchor id, unique in the report.
    title : str
        Caption title ("Fig. 4 — q1 tracking").
    caption : str
        What is plotted (from the data, not a conclusion).
    uri : str
        ``data:image/png;base64,…``.
    width_in : float
        Width the figure was drawn at, in (the template shows it at that size in print,
        narrower if it is too tall for a page: :func:`reports.render.html.figure_width`).
    height_in : float
        Height it was drawn at, in (0: unknown, taken as ``width_in``).
    """

    key: str
    title: str
    caption: str
    uri: str
    width_in: float
    height_in: float = 0.0


@contextmanager
def report_style() -> Iterator[None]:
    """Context in which the report's figures are created (fonts, grid, no top/right spines)."""
    with matplotlib.rc_context(_RC):
        yield


def new_figure(height_in: float, width_in: float = PAGE_WIDTH_IN) -> Figure:
    """A figure on an Agg canvas with constrained layout, made inside :func:`report_style`.

    Parameters
    ----------
    height_in : float
        Height, in.
    width_in : float, optional
        Width, in (default :data:`PAGE_WIDTH_IN`, 7 in).

    Returns
    -------
    Figure
        The figure, its canvas a :class:`~matplotlib.backends.backend_agg.FigureCanvasAgg`
        (nothing global holds it).
    """
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def embed(fig: Figure, key: str, title: str, caption: str = "") -> EmbeddedFigure:
    """Render ``fig`` as PNG and wrap it for the template.

    Parameters
    ----------
    fig : Figure
        The figure (closed by garbage collection afterwards; nothing global holds it).
    key, title, caption : str
        See :class:`EmbeddedFigure`.

    Returns
    -------
    EmbeddedFigure
    """
    data = base64.b64encode(png_rgb(fig)).decode("ascii")
    width, height = (float(size) for size in fig.get_size_inches())
    return EmbeddedFigure(key, title, caption, f"data:image/png;base64,{data}", width, height)


def png_rgb(fig: Figure) -> bytes:
    """``fig`` drawn at the report's resolution on white, as an RGB PNG (no alpha channel).

    The pixels are those of ``fig.savefig(format="png", facecolor="white")``, whose alpha is
    opaque everywhere; without the channel the PNG is smaller and WeasyPrint puts it in the
    PDF without splitting off a transparency mask (an encoding of its own per figure). The
    file is compressed at zlib level :data:`PNG_COMPRESS_LEVEL`.

    Parameters
    ----------
    fig : Figure
        A figure on an Agg canvas (:func:`new_figure`).

    Returns
    -------
    bytes
        The PNG file.
    """
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    dpi, facecolor = fig.dpi, fig.get_facecolor()
    with report_style():
        try:  # what savefig(dpi=_DPI, facecolor="white") sets around its drawing
            fig.set_dpi(_DPI)
            fig.set_facecolor("white")
            canvas.draw()
            pixels = np.asarray(canvas.buffer_rgba())[..., :3]
        finally:
            fig.set_dpi(dpi)
            fig.set_facecolor(facecolor)
    buffer = io.BytesIO()
    image = Image.fromarray(np.ascontiguousarray(pixels), mode="RGB")
    image.save(buffer, format="png", compress_level=PNG_COMPRESS_LEVEL)
    return buffer.getvalue()


def save_figure(fig: Figure, stem: Path, formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Write ``fig`` as ``stem.png``, ``stem.svg`` (…) in the report's style; return the paths.

    Parameters
    ----------
    fig : Figure
        The figure.
    stem : Path
        The files' path without suffix; each format's suffix is appended to it, so a dot in
        it stays (``fig4.q1`` → ``fig4.q1.png``).
    formats : tuple of str, optional
        The formats, each also the file's suffix (default ``("png", "svg")``); written at the
        report's resolution on white.

    Returns
    -------
    list of Path
        The files written, in ``formats`` order.
    """
    paths = []
    with report_style():
        for fmt in formats:
            path = stem.with_name(f"{stem.name}.{fmt}")
            fig.savefig(path, format=fmt, dpi=_DPI, facecolor="white")
            paths.append(path)
    return paths


_SWATCH_INDENT = "    "  # room for the colour swatch before a panel title's lines
_TITLE_ROOM = 0.8  # share of a panel's width (before the layout runs) a title line may take


def _text_width(fig: Figure, text: str, properties: FontProperties) -> float:
    """Width of ``text`` drawn in ``properties`` on ``fig``'s canvas, px."""
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    width, _, _ = renderer.get_text_width_height_descent(text, properties, ismath=False)
    return float(width)


def _words(paragraph: str) -> list[str]:
    """Break points of a title: spaces (kept on the left word) and after hyphens."""
    pieces = re.findall(r"[^\s-]*-|[^\s-]+\s*|\s+", paragraph)
    return [piece for piece in pieces if piece]


def wrap_title(fig: Figure, text: str, width_px: float, properties: FontProperties) -> list[str]:
    """Break ``text`` into lines no wider than ``width_px`` where it can.

    Parameters
    ----------
    fig : Figure
        Figure with a canvas (its renderer measures the text).
    text : str
        The title; a newline in it always breaks the line.
    width_px : float
        Room for one line, in the figure's pixels.
    properties : FontProperties
        Font the title is drawn in.

    Returns
    -------
    list of str
        The lines, without trailing spaces; a word wider than ``width_px`` on its own is
        broken after a hyphen if it has one, otherwise left whole.
    """
    lines: list[str] = []
    for paragraph in text.split("\n"):
        line = ""
        for word in _words(paragraph.strip()):
            candidate = line + word
            if line and _text_width(fig, candidate.rstrip(), properties) > width_px:
                lines.append(line.rstrip())
                line = word.lstrip()
            else:
                line = candidate
        lines.append(line.rstrip())
    return lines


def mark_controller(ax: Axes, label: str, extra: str = "") -> int:
    """Title a per-controller panel: a swatch of the controller's colour, its name, ``extra``.

    The title is broken into lines that fit the panel's width (a long label such as
    "smc-matched-boundary (matched K)" in a narrow panel of a grid), so that it does not
    run into the next panel's title.

    Parameters
    ----------
    ax : Axes
        The panel (its figure has a canvas, see :func:`new_figure`).
    label : str
        Controller label; its colour comes from :func:`reports.style.controller_style`.
    extra : str
        Appended to the label (a newline in it starts a new line).

    Returns
    -------
    int
        Number of lines of the title.
    """
    fig = ax.figure.figure  # the root figure (of a subfigure too)
    assert isinstance(fig, Figure)
    color = str(controller_style(label)["color"])
    properties = FontProperties(size=matplotlib.rcParams["axes.titlesize"], weight="bold")
    indent = _text_width(fig, _SWATCH_INDENT, properties)
    # the panel's width before the constrained layout runs, less a tenth: the layout widens
    # panels that share an axis and narrows those with their own tick and axis labels
    room = _TITLE_ROOM * ax.get_position().width * fig.bbox.width - indent
    lines = wrap_title(fig, f"{label}{extra}", room, properties)
    title = ax.set_title(
        "\n".join(_SWATCH_INDENT + line for line in lines), loc="left", fontweight="bold"
    )
    ax.annotate(
        "■",
        xy=(0.0, 1.0),
        xycoords=title,
        xytext=(0.0, 0.0),
        textcoords="offset points",
        va="top",
        ha="left",
        color=color,
        fontsize=12,
        annotation_clip=False,
    )
    return len(lines)


def legend_columns(fig: Figure, names: list[str], max_columns: int = 4) -> int:
    """Columns of a figure-wide legend of ``names`` that fit the width of ``fig``.

    Parameters
    ----------
    fig : Figure
        The figure (with a canvas, see :func:`new_figure`), inside :func:`report_style`.
    names : list of str
        The legend's entries.
    max_columns : int
        At most this many columns.

    Returns
    -------
    int
        Between 1 and ``max_columns``: the most columns whose entries (filled column by
        column, as matplotlib does) fit side by side with their line samples.
    """
    if not names:
        return 1
    rc = matplotlib.rcParams
    properties = FontProperties(size=rc["legend.fontsize"])
    em = properties.get_size_in_points() * fig.dpi / 72.0
    sample = (rc["legend.handlelength"] + rc["legend.handletextpad"]) * em
    spacing = rc["legend.columnspacing"] * em
    widths = [_text_width(fig, name, properties) + sample for name in names]
    room = 0.97 * fig.bbox.width - 2 * rc["legend.borderpad"] * em
    for ncols in range(min(max_columns, len(names)), 1, -1):
        # as matplotlib fills them: the first len % ncols columns take one entry more
        rows, longer = divmod(len(names), ncols)
        sizes = [rows + 1] * longer + [rows] * (ncols - longer)
        starts = [sum(sizes[:k]) for k in range(ncols)]
        columns = [max(widths[a : a + n]) for a, n in zip(starts, sizes, strict=True) if n]
        if sum(columns) + spacing * (len(columns) - 1) <= room:
            return ncols
    return 1
