"""Layout checks of a drawn figure: text that prints over other text.

:func:`text_overlaps` draws a figure and compares the window extents (the boxes the renderer
gives, in pixels) of its titles, axis labels, tick labels, legend entries and figure-level
texts. Two of them overlapping is a figure a reader cannot read: panel titles of long
controller labels running into each other, a tick label under the next panel's title.
:func:`texts_outside` lists the texts that run off the figure's edges (a legend of long
labels wider than the page), which the saved PNG cuts.
Text inside a panel (the values written in a heatmap's cells, a controller's colour swatch
beside its title) is not compared.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.backend_bases import RendererBase
from matplotlib.figure import Figure
from matplotlib.text import Text
from matplotlib.transforms import Bbox

__all__ = ["LabelledText", "Overlap", "figure_texts", "text_overlaps", "texts_outside"]


@dataclass(frozen=True)
class LabelledText:
    """A text artist of a figure and what it is.

    Attributes
    ----------
    artist : Text
        The artist.
    role : str
        ``"title"``, ``"xlabel"``, ``"ylabel"``, ``"xtick"``, ``"ytick"``, ``"xoffset"``,
        ``"yoffset"`` (an axis' offset or scale text, "×10⁻³"), ``"legend"`` or ``"figure"``.
    owner : int
        Index of its axes in ``fig.axes`` (a legend of the figure and figure-level texts: −1).
    group : str
        Texts of one group are not compared with each other (the tick labels of one axis,
        the entries of one legend), since their own layout places them.
    """

    artist: Text
    role: str
    owner: int
    group: str

    def describe(self) -> str:
        """'xtick of axes 2: "0.5"', for a failure message."""
        where = "figure" if self.owner < 0 else f"axes {self.owner}"
        return f'{self.role} of {where}: "{self.artist.get_text()}"'


@dataclass(frozen=True)
class Overlap:
    """Two texts whose window extents intersect.

    Attributes
    ----------
    first : LabelledText
        One of the two texts.
    second : LabelledText
        The other.
    area : float
        Area of the intersection, px².
    """

    first: LabelledText
    second: LabelledText
    area: float

    def __str__(self) -> str:
        return f"{self.first.describe()} overlaps {self.second.describe()} ({self.area:.0f} px²)"


def _shown(text: Text) -> bool:
    return bool(text.get_visible() and text.get_text().strip())


def _in_view(axis: Axis, loc: float) -> bool:
    low, high = sorted(axis.get_view_interval())
    span = high - low
    return bool(low - 1e-9 * abs(span) <= loc <= high + 1e-9 * abs(span))


def _tick_labels(axis: Axis) -> list[Text]:
    labels = []
    for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
        if not tick.get_visible() or not _in_view(axis, float(tick.get_loc())):
            continue
        labels += [label for label in (tick.label1, tick.label2) if _shown(label)]
    return labels


_TITLES = ("title", "_left_title", "_right_title")  # loc = center, left, right
_FIGURE_LABELS = ("_suptitle", "_supxlabel", "_supylabel")


def _axes_texts(index: int, ax: Axes) -> list[LabelledText]:
    texts = [
        LabelledText(title, "title", index, f"title {index} {n}")
        for n, title in enumerate(getattr(ax, name) for name in _TITLES)
        if _shown(title)
    ]
    for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
        if _shown(axis.label):
            texts.append(LabelledText(axis.label, f"{name}label", index, f"{name}label {index}"))
        if _shown(axis.offsetText):
            texts.append(
                LabelledText(axis.offsetText, f"{name}offset", index, f"{name}offset {index}")
            )
        texts += [
            LabelledText(label, f"{name}tick", index, f"{name}tick {index}")
            for label in _tick_labels(axis)
        ]
    legend = ax.get_legend()
    if legend is not None and legend.get_visible():
        texts += [
            LabelledText(text, "legend", index, f"legend {index}")
            for text in legend.get_texts()
            if _shown(text)
        ]
    return texts


def figure_texts(fig: Figure) -> list[LabelledText]:
    """The texts of ``fig`` that :func:`text_overlaps` compares.

    Parameters
    ----------
    fig : Figure
        A figure (drawn or not).

    Returns
    -------
    list of LabelledText
        Titles, axis labels, offset texts, tick labels in the view limits and legend
        entries of every visible axes (colour bars included), then the figure's legends,
        suptitle, supxlabel, supylabel and texts.
    """
    texts: list[LabelledText] = []
    for index, ax in enumerate(fig.axes):
        if ax.get_visible() and ax.axison:
            texts += _axes_texts(index, ax)
    for n, legend in enumerate(fig.legends):
        texts += [
            LabelledText(text, "legend", -1, f"figure legend {n}")
            for text in legend.get_texts()
            if _shown(text)
        ]
    extra: list[object] = [*fig.texts, *(getattr(fig, name, None) for name in _FIGURE_LABELS)]
    extra = list({id(text): text for text in extra}.values())  # a suptitle is in fig.texts too
    for n, text in enumerate(extra):
        if isinstance(text, Text) and _shown(text):
            texts.append(LabelledText(text, "figure", -1, f"figure text {n}"))
    return texts


def _extent(text: Text, renderer: RendererBase) -> Bbox:
    return text.get_window_extent(renderer)


def text_overlaps(fig: Figure, tolerance_px: float = 1.0) -> list[Overlap]:
    """Draw ``fig`` and list the pairs of its texts that print over each other.

    Parameters
    ----------
    fig : Figure
        A figure with a canvas (the report's :func:`reports.render.figures.new_figure` gives one);
        it is drawn, which also runs its constrained layout.
    tolerance_px : float
        Intersections no wider or no taller than this (boxes that touch, at the figure's
        dpi) are not counted.

    Returns
    -------
    list of Overlap
        Empty when no two texts of different groups (:class:`LabelledText`) overlap.
    """
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    texts = figure_texts(fig)
    boxes = np.array([_extent(text.artist, renderer).extents for text in texts]).reshape(-1, 4)
    overlaps = []
    for i in range(len(texts)):
        for j in range(i + 1, len(texts)):
            if texts[i].group == texts[j].group:
                continue
            width = min(boxes[i, 2], boxes[j, 2]) - max(boxes[i, 0], boxes[j, 0])
            height = min(boxes[i, 3], boxes[j, 3]) - max(boxes[i, 1], boxes[j, 1])
            if width > tolerance_px and height > tolerance_px:
                overlaps.append(Overlap(texts[i], texts[j], float(width * height)))
    return overlaps


def texts_outside(fig: Figure, tolerance_px: float = 1.0) -> list[LabelledText]:
    """Draw ``fig`` and list its texts (:func:`figure_texts`) that run off its edges.

    Parameters
    ----------
    fig : Figure
        A figure with a canvas; it is drawn.
    tolerance_px : float
        A text may pass an edge by this much.

    Returns
    -------
    list of LabelledText
        Empty when every text lies inside the figure (the saved image shows all of it).
    """
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    width, height = fig.bbox.width, fig.bbox.height
    outside = []
    for text in figure_texts(fig):
        x0, y0, x1, y1 = _extent(text.artist, renderer).extents
        if min(x0, y0) < -tolerance_px or x1 > width + tolerance_px or y1 > height + tolerance_px:
            outside.append(text)
    return outside
