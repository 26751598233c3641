"""Figures for the report: a print-friendly style and embedding as base64 PNG.

Figures are built on :class:`matplotlib.figure.Figure` with an explicit Agg canvas (no pyplot
state, nothing global touched), inside :func:`report_style`, sized for an A4 page (≈ 7 in
wide) with 9-pt text, and embedded into the HTML as ``data:image/png;base64`` URIs so that the
report is one file.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from reports.style import controller_style

__all__ = [
    "PAGE_WIDTH_IN",
    "EmbeddedFigure",
    "embed",
    "mark_controller",
    "new_figure",
    "report_style",
    "save_figure",
]

PAGE_WIDTH_IN = 7.0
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
        Width the figure was drawn at, in (the template shows it at that size in print).
    """

    key: str
    title: str
    caption: str
    uri: str
    width_in: float


@contextmanager
def report_style() -> Iterator[None]:
    """Context in which the report's figures are created (fonts, grid, no top/right spines)."""
    with matplotlib.rc_context(_RC):
        yield


def new_figure(height_in: float, width_in: float = PAGE_WIDTH_IN) -> Figure:
    """A figure on an Agg canvas with constrained layout, made inside :func:`report_style`."""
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
    buffer = io.BytesIO()
    with report_style():
        fig.savefig(buffer, format="png", dpi=_DPI, facecolor="white")
    data = base64.b64encode(buffer.getvalue()).decode("ascii")
    width = float(fig.get_size_inches()[0])
    return EmbeddedFigure(key, title, caption, f"data:image/png;base64,{data}", width)


def save_figure(fig: Figure, stem: Path, formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Write ``fig`` as ``stem.png``, ``stem.svg`` (…) in the report's style; return the paths."""
    paths = []
    with report_style():
        for fmt in formats:
            path = stem.with_suffix(f".{fmt}")
            fig.savefig(path, format=fmt, dpi=_DPI, facecolor="white")
            paths.append(path)
    return paths


def mark_controller(ax: Axes, label: str, extra: str = "") -> None:
    """Title a per-controller panel: a swatch of the controller's colour, its name, ``extra``."""
    color = str(controller_style(label)["color"])
    title = ax.set_title(f"     {label}{extra}", loc="left", fontweight="bold")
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
