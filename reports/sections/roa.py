"""Region-of-attraction maps: success over the q1(0) × q2(0) grid, one panel per controller.

Each cell is shaded from white (every run from that initial angle failed) to the
controller's own colour (every run succeeded); with several runs per cell (other scenario
axes) the shade is the success rate. The paper's initial angle (0.2, 0.2) rad is marked.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib.colors import LinearSegmentedColormap
from matplotlib.ticker import MaxNLocator

from reports.render.figures import EmbeddedFigure, embed, mark_controller, new_figure, report_style
from reports.render.tables import Table, format_number
from reports.sections.heatmaps import grid_values
from reports.style import controller_order, controller_style

__all__ = ["cell_edges", "roa_figure", "roa_table"]

_PAPER_Q0 = (0.2, 0.2)


def cell_edges(centres: list[float]) -> np.ndarray:
    """Edges of cells centred on the sorted ``centres`` (midpoints; outer cells symmetric).

    Parameters
    ----------
    centres : list of float
        The cell centres, ascending.

    Returns
    -------
    ndarray
        ``len(centres) + 1`` edges; a single centre c gets the edges c ± 0.05.
    """
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        return np.array([c[0] - 0.05, c[0] + 0.05])
    mid = (c[1:] + c[:-1]) / 2
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def roa_figure(df: pd.DataFrame) -> EmbeddedFigure | None:
    """Success over the (q1_0, q2_0) grid for each controller; None without those columns.

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table of the region-of-attraction study.

    Returns
    -------
    EmbeddedFigure or None
    """
    if not {"q1_0", "q2_0", "success"} <= set(df.columns):
        return None
    labels = controller_order(df["controller"])
    ncols = min(3, len(labels))
    nrows = math.ceil(len(labels) / ncols)
    with report_style():
        fig = new_figure(nrows * (6.6 / ncols + 0.3) + 0.3)
        axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True).ravel()
        for ax, label in zip(axes, labels, strict=False):
            runs = df[df["controller"] == label]
            xs, ys, rate = grid_values(runs, "q1_0", "q2_0", "success", "rate")
            colour = str(controller_style(label)["color"])
            cmap = LinearSegmentedColormap.from_list(label, ["white", colour])
            ax.pcolormesh(
                cell_edges(xs),
                cell_edges(ys),
                np.ma.masked_invalid(rate),
                cmap=cmap,
                vmin=0,
                vmax=1,
                edgecolors="0.8",
                linewidth=0.3,
            )
            ax.plot(*_PAPER_Q0, marker="+", color="black", markersize=8, linestyle="none")
            ok, n = int(runs["success"].sum()), len(runs)
            # a long label (the starting-point interventions) takes the count to a second line
            mark_controller(ax, label, f"  {ok}/{n}" if len(label) <= 16 else f"\n     {ok}/{n}")
            ax.grid(False)
            ax.xaxis.set_major_locator(MaxNLocator(5))
            ax.yaxis.set_major_locator(MaxNLocator(5))
        for ax in axes[len(labels) :]:
            ax.set_visible(False)
        for ax in axes[(nrows - 1) * ncols :]:
            ax.set_xlabel("q1(0) (rad)")
        for ax in axes[::ncols]:
            ax.set_ylabel("q2(0) (rad)")
    return embed(
        fig,
        "roa-map",
        "Region of attraction: success over the initial-angle grid",
        "Shade: share of successful runs started at (q1(0), q2(0)), q̇(0) = 0 — white = all "
        "failed, full controller colour = all succeeded; + = the paper's (0.2, 0.2) rad. "
        "Panel titles: successful / all runs.",
    )


def roa_table(df: pd.DataFrame) -> Table:
    """Per controller: successful initial angles, and the largest radius r such that every
    grid point with max(|q1(0)|, |q2(0)|) ≤ r succeeded.

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table of the region-of-attraction study (``controller``, ``q1_0``,
        ``q2_0`` in rad, and ``success`` columns).

    Returns
    -------
    Table
        Anchor ``table-roa``: one row per controller, its successful runs and share, the
        largest all-success radius and the smallest failing radius (rad).
    """
    rows = []
    for label in controller_order(df["controller"]):
        runs = df[df["controller"] == label]
        radius = np.maximum(runs["q1_0"].abs(), runs["q2_0"].abs())
        failed = radius[~runs["success"]]
        inner = radius[radius < failed.min()] if len(failed) else radius
        r_ok = float(inner.max()) if len(inner) else math.nan
        ok = int(runs["success"].sum())
        if len(failed):
            inside, fails_at = format_number(r_ok), format_number(float(failed.min()))
        else:
            edge = format_number(float(radius.max()))
            inside, fails_at = f"beyond the grid (≥ {edge})", "none on the grid"
        if len(failed) and not len(inner):
            inside = "none (fails at the smallest radius)"
        rows.append([label, f"{ok}/{len(runs)}", f"{100 * ok / len(runs):.0f} %", inside, fails_at])
    return Table(
        "table-roa",
        "Region of attraction, per controller",
        [
            "controller",
            "successful runs",
            "share",
            "largest all-success radius (rad)",
            "smallest failing radius (rad)",
        ],
        rows,
        note='radius = max(|q1(0)|, |q2(0)|) on the grid (∞-norm). "beyond the grid (≥ r)": '
        "every grid point succeeded, so the true radius is at least the grid's edge r and "
        "unknown beyond it.",
    )
