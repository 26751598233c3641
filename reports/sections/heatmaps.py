"""Heatmaps over mass factor × initial angle, one panel per controller.

Two figures: the success rate, and the median tail RMS over the successful runs (log colour
scale, shared by every panel). Each cell pools the runs of every other scenario axis
(disturbance, noise, …); its value is written in the cell.
"""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.colors import Colormap, LogNorm, Normalize
from matplotlib.ticker import FuncFormatter, PercentFormatter

from reports.data.result_set import MASS_AXIS, Q0_AXIS, ScenarioAxis
from reports.render.figures import EmbeddedFigure, embed, mark_controller, new_figure, report_style
from reports.render.tables import format_number
from reports.style import controller_order

__all__ = ["grid_values", "mass_angle_heatmaps"]


def grid_values(
    df: pd.DataFrame,
    x: str,
    y: str,
    metric: str,
    how: str,
    xs: list | None = None,
    ys: list | None = None,
) -> tuple[list, list, np.ndarray]:
    """Aggregate ``metric`` over the cells of the ``x`` × ``y`` grid.

    Parameters
    ----------
    df : DataFrame
        Runs of one controller.
    x, y : str
        Columns of the two axes.
    metric : str
        Column to aggregate.
    how : {"rate", "median"}
        "rate": mean of a boolean column; "median": median of the finite values of the
        successful runs.
    xs, ys : list, optional
        The axes' values (default: the sorted distinct values in ``df``).

    Returns
    -------
    xs, ys : list
        Sorted distinct values of each axis.
    values : ndarray, shape (len(ys), len(xs))
        NaN where a cell has no (successful) run.
    """
    xs = xs if xs is not None else sorted(df[x].dropna().unique().tolist(), key=_sort_key)
    ys = ys if ys is not None else sorted(df[y].dropna().unique().tolist(), key=_sort_key)
    values = np.full((len(ys), len(xs)), np.nan)
    for (xv, yv), cell in df.groupby([x, y]):
        if how == "rate":
            value = float(cell[metric].astype(bool).mean())
        else:
            ok = cell[cell["success"]][metric] if "success" in cell else cell[metric]
            ok = pd.to_numeric(ok, errors="coerce")
            ok = ok[np.isfinite(ok)]
            value = float(ok.median()) if len(ok) else math.nan
        values[ys.index(yv), xs.index(xv)] = value
    return xs, ys, values


def _sort_key(value: object) -> tuple[float, str]:
    if isinstance(value, (int, float)):
        return (float(value), "")
    text = str(value)
    try:
        first = float(text.strip("()").split(",")[0].split("×")[-1])
    except ValueError:
        first = math.inf
    return (first, text)


def _cell_text(value: float, how: str) -> str:
    if math.isnan(value):
        return "–"
    return f"{100 * value:.0f}" if how == "rate" else format_number(1e3 * value, 2)


def _text_colour(cmap: Colormap, norm: Normalize, value: float) -> str:
    if math.isnan(value):
        return "black"
    r, g, b, _ = cmap(norm(value))
    return "white" if 0.299 * r + 0.587 * g + 0.114 * b < 0.5 else "black"


_TITLE_LINE_IN = 0.17  # height of one more line of a panel title, in


def _panel_grid(n: int) -> tuple[int, int]:
    ncols = min(3, n)
    return math.ceil(n / ncols), ncols


def _heatmap(
    df: pd.DataFrame, metric: str, how: str, x_title: str, key: str, title: str
) -> EmbeddedFigure:
    labels = controller_order(df["controller"])
    xs = sorted(df["_x"].dropna().unique().tolist(), key=_sort_key)
    ys = sorted(df["_y"].dropna().unique().tolist(), key=_sort_key)
    grids = {
        label: grid_values(df[df["controller"] == label], "_x", "_y", metric, how, xs, ys)[2]
        for label in labels
    }
    if how == "rate":
        norm: Normalize = Normalize(0.0, 1.0)
        cmap = matplotlib.colormaps["cividis"].with_extremes(bad="#eeeeee")
    else:
        values = np.concatenate([g.ravel() for g in grids.values()])
        positive = values[np.isfinite(values) & (values > 0)]
        low, high = (positive.min(), positive.max()) if positive.size else (1e-4, 1e-1)
        norm = LogNorm(low, high if high > low * 1.01 else low * 10)
        cmap = matplotlib.colormaps["viridis"].with_extremes(bad="#eeeeee")
    nrows, ncols = _panel_grid(len(labels))
    with report_style():
        fig = new_figure(nrows * (0.75 + 0.3 * len(ys)) + 0.2)
        axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True).ravel()
        image = None
        title_lines = []
        for n, (ax, label) in enumerate(zip(axes, labels, strict=False)):
            image = ax.imshow(grids[label], cmap=cmap, norm=norm, aspect="auto", origin="lower")
            for (i, j), value in np.ndenumerate(grids[label]):
                colour = _text_colour(cmap, norm, value)
                ax.text(
                    j,
                    i,
                    _cell_text(value, how),
                    ha="center",
                    va="center",
                    fontsize=6.5 if len(xs) > 4 else 7,
                    color=colour,
                )
            ax.set_xticks(range(len(xs)), [format_number(v) for v in xs])
            ax.set_yticks(range(len(ys)), [str(v) for v in ys])
            ax.tick_params(labelbottom=True)
            ax.grid(False)
            if n >= len(labels) - ncols:
                ax.set_xlabel(x_title)
            title_lines.append(mark_controller(ax, label))
        # one label for the rows' shared axis; the height grows with the titles' extra lines
        fig.supylabel("(q1(0), q2(0)) (rad)", fontsize=matplotlib.rcParams["axes.labelsize"])
        extra = sum(max(title_lines[row * ncols : (row + 1) * ncols]) - 1 for row in range(nrows))
        fig.set_figheight(fig.get_figheight() + _TITLE_LINE_IN * extra)
        for ax in axes[len(labels) :]:
            ax.set_visible(False)
        if image is not None:
            bar = fig.colorbar(image, ax=list(axes[: len(labels)]), shrink=0.9)
            if how == "rate":
                bar.ax.yaxis.set_major_formatter(PercentFormatter(xmax=1.0))
                bar.set_label("success rate (%)")
            else:
                bar.set_label("median tail RMS (mrad)")
                bar.ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{1e3 * v:g}"))
    if how == "rate":
        caption = "Share of runs that did not fail in each cell, written in % in the cell"
    else:
        caption = (
            "Median over the successful runs of the tail RMS √((RMS e1² + RMS e2²)/2) over the "
            "metric tail, written in mrad in each cell; '–' = no successful run in the cell"
        )
    return embed(fig, key, title, caption + "; every other scenario axis is pooled.")


def mass_angle_heatmaps(df: pd.DataFrame, axes: list[ScenarioAxis]) -> list[EmbeddedFigure]:
    """Success-rate and tail-RMS heatmaps over mass factor × initial angle per controller.

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table (see :func:`reports.data.result_set.augment`).
    axes : list of ScenarioAxis
        The varying axes; the figures need the mass or the initial-angle axis to vary.

    Returns
    -------
    list of EmbeddedFigure
        Empty when neither axis varies.
    """
    keys = {axis.key: axis for axis in axes}
    if "mass" not in keys and "q0" not in keys:
        return []
    data = df.copy()
    data["_x"] = data[MASS_AXIS] if "mass" in keys else 1.0
    data["_y"] = data[Q0_AXIS] if Q0_AXIS in data.columns else "(q0)"
    x_title = keys["mass"].title if "mass" in keys else "mass factor"
    figures = [
        _heatmap(
            data,
            "success",
            "rate",
            x_title,
            "heatmap-success",
            "Success rate over mass factor × initial angle",
        )
    ]
    if "rms_tail" in data.columns:
        figures.append(
            _heatmap(
                data,
                "rms_tail",
                "median",
                x_title,
                "heatmap-rms",
                "Median tail RMS over mass factor × initial angle",
            )
        )
    return figures
