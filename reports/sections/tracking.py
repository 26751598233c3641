"""The paper's Fig. 4–7 from the nominal time series, every controller overlaid.

Fig. 4 / 5: q_i(t) against the reference q_d,i(t), with the tracking error e_i below it (on a
log scale of |e_i|, since the controllers differ by orders of magnitude). Fig. 6 / 7: the phase
plot ė_i against e_i, the whole run on top and, below it, the tail (t ≥ T/2) of each
controller in a panel of its own at its own scale: the tails differ by orders of magnitude,
and on one shared scale a chattering controller hides all the others.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from reports.render.figures import (
    EmbeddedFigure,
    embed,
    legend_columns,
    mark_controller,
    new_figure,
    report_style,
)
from reports.style import REFERENCE_STYLE, controller_order, controller_style

__all__ = ["draw_phase", "draw_tracking", "paper_figures", "phase_figure", "tracking_figure"]

_FLOOR = 1e-7  # |e| floor on the log axis, rad
_LEGEND_ROW_IN = 0.18  # height of one row of a figure legend, in


def draw_tracking(series: Mapping[str, pd.DataFrame], axis: int) -> Figure:
    """Fig. 4 (``axis`` = 1) or Fig. 5 (``axis`` = 2): q_i and q_d,i, and |e_i| below.

    Parameters
    ----------
    series : mapping
        Controller label → nominal time series (``SimulationResult.to_pandas()`` columns).
    axis : {1, 2}
        Which angle.

    Returns
    -------
    matplotlib.figure.Figure
    """
    with report_style():
        fig = new_figure(3.75)
        top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
        first = next(iter(series.values()))
        top.plot(first["time"], first[f"qd{axis}"], **REFERENCE_STYLE)
        for label in controller_order(series):
            df = series[label]
            style = controller_style(label)
            top.plot(df["time"], df[f"q{axis}"], **style)
            error = np.maximum(np.abs(df[f"e{axis}"].to_numpy()), _FLOOR)
            bottom.semilogy(df["time"], error, **{**style, "linewidth": 0.9})
        top.set_ylabel(f"q{axis}, q_d{axis} (rad)")
        bottom.set_ylabel(f"|e{axis}| = |q_d{axis} − q{axis}| (rad)")
        bottom.set_xlabel("time t (s)")
        handles, names = top.get_legend_handles_labels()
        ncols = legend_columns(fig, names)
        fig.set_figheight(3.75 + _LEGEND_ROW_IN * math.ceil(len(names) / ncols))
        fig.legend(handles, names, loc="outside upper center", ncols=ncols)
    return fig


def tracking_figure(series: Mapping[str, pd.DataFrame], axis: int, number: int) -> EmbeddedFigure:
    """:func:`draw_tracking` embedded for the report as the paper's Fig. ``number``.

    Parameters
    ----------
    series : mapping
        Controller label → nominal time series (see :func:`draw_tracking`).
    axis : {1, 2}
        Which angle.
    number : int
        The paper's figure number (4 or 5): the anchor is ``fig<number>``.

    Returns
    -------
    EmbeddedFigure
        The figure with its caption.
    """
    return embed(
        draw_tracking(series, axis),
        f"fig{number}",
        f"Fig. {number} — q{axis} tracking q_d{axis} (nominal scenario)",
        f"Top: angle q{axis} of each controller and the reference q_d{axis}. Bottom: absolute "
        f"tracking error on a log scale (floored at {_FLOOR:g} rad).",
    )


_PREFIXES = ((1.0, ""), (1e3, "m"), (1e6, "µ"), (1e9, "n"))


def _unit_scale(values: np.ndarray) -> tuple[float, str]:
    """Factor and SI prefix that show ``values`` with at most three digits before the point."""
    finite = np.abs(values[np.isfinite(values)])
    peak = float(finite.max()) if finite.size else 0.0
    for factor, prefix in _PREFIXES:
        if peak * factor >= 0.1:
            return factor, prefix
    return _PREFIXES[-1]


_TAIL_COLUMNS = 4


def draw_phase(series: Mapping[str, pd.DataFrame], axis: int) -> Figure:
    """Fig. 6 (``axis`` = 1) or Fig. 7 (``axis`` = 2): ė_i against e_i, whole run and tails.

    The whole run of every controller is drawn in one panel; below it, the tail (t ≥ T/2)
    of each controller in a small panel of its own, at its own scale (its units, rad, mrad,
    µrad…, in its axis labels).

    Parameters
    ----------
    series : mapping
        Controller label → nominal time series.
    axis : {1, 2}
        Which error.

    Returns
    -------
    matplotlib.figure.Figure
    """
    labels = controller_order(series)
    ncols = min(_TAIL_COLUMNS, max(1, len(labels)))
    nrows = math.ceil(len(labels) / ncols)
    with report_style():
        fig = new_figure(2.6 + 1.75 * nrows)
        grid = fig.add_gridspec(1 + nrows, ncols, height_ratios=(2.4, *[1.6] * nrows))
        whole = fig.add_subplot(grid[0, :])
        for n, label in enumerate(labels):
            df = series[label]
            e = df[f"e{axis}"].to_numpy()
            e_dot = (df[f"qd{axis}_dot"] - df[f"q{axis}_dot"]).to_numpy()
            t = df["time"].to_numpy()
            late = t >= t[-1] / 2
            style: dict[str, Any] = {**controller_style(label), "linewidth": 0.9}
            whole.plot(e, e_dot, **style)
            whole.plot(e[:1], e_dot[:1], marker="o", color="black", linestyle="none")
            tail = fig.add_subplot(grid[1 + n // ncols, n % ncols])
            x_factor, x_prefix = _unit_scale(e[late])
            y_factor, y_prefix = _unit_scale(e_dot[late])
            tail.plot(x_factor * e[late], y_factor * e_dot[late], **style)
            tail.set_xlabel(f"e{axis} ({x_prefix}rad)")
            tail.set_ylabel(f"ė{axis} ({y_prefix}rad/s)")
            mark_controller(tail, label)
        whole.set_xlabel(f"e{axis} (rad)")
        whole.set_ylabel(f"ė{axis} (rad/s)")
        whole.set_title("whole run (● = start); below: the tail t ≥ T/2, each at its own scale")
        whole.axhline(0, color="0.5", linewidth=0.5)  # not in the tails: it would widen
        whole.axvline(0, color="0.5", linewidth=0.5)  # a tail's limits to take in 0
        for ax in fig.axes:
            ax.xaxis.set_major_locator(MaxNLocator(5 if ax is whole else 3))
            ax.yaxis.set_major_locator(MaxNLocator(5 if ax is whole else 3))
        handles, names = whole.get_legend_handles_labels()
        ncols = legend_columns(fig, names)
        fig.set_figheight(fig.get_figheight() + _LEGEND_ROW_IN * math.ceil(len(names) / ncols))
        fig.legend(handles, names, loc="outside upper center", ncols=ncols)
    return fig


def phase_figure(series: Mapping[str, pd.DataFrame], axis: int, number: int) -> EmbeddedFigure:
    """:func:`draw_phase` embedded for the report as the paper's Fig. ``number``.

    Parameters
    ----------
    series : mapping
        Controller label → nominal time series (see :func:`draw_phase`).
    axis : {1, 2}
        Which error.
    number : int
        The paper's figure number (6 or 7): the anchor is ``fig<number>``.

    Returns
    -------
    EmbeddedFigure
        The figure with its caption.
    """
    return embed(
        draw_phase(series, axis),
        f"fig{number}",
        f"Fig. {number} — phase plot e{axis}–ė{axis} (nominal scenario)",
        f"ė{axis} = q̇_d{axis} − q̇{axis} against e{axis}. Top: the whole run of every "
        "controller. Below: the second half of the run (t ≥ T/2) of each controller, each "
        "panel at its own scale (units in its axis labels), since the tails differ by orders "
        "of magnitude.",
    )


def paper_figures(series: Mapping[str, pd.DataFrame]) -> list[EmbeddedFigure]:
    """Fig. 4–7 of the paper from the nominal time series of each controller.

    Parameters
    ----------
    series : mapping
        Controller label → nominal time series; empty gives no figures.

    Returns
    -------
    list of EmbeddedFigure
        Fig. 4, 5 (tracking) and Fig. 6, 7 (phase plots).
    """
    if not series:
        return []
    return [
        tracking_figure(series, 1, 4),
        tracking_figure(series, 2, 5),
        phase_figure(series, 1, 6),
        phase_figure(series, 2, 7),
    ]
