"""The paper's Fig. 4–7 from the nominal time series, every controller overlaid.

Fig. 4 / 5: q_i(t) against the reference q_d,i(t), with the tracking error e_i below it (on a
log scale of |e_i|, since the controllers differ by orders of magnitude). Fig. 6 / 7: the phase
plot ė_i against e_i, the whole run on the left and the tail (t ≥ T/2) on the right.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from reports.figures import EmbeddedFigure, embed, new_figure, report_style
from reports.style import REFERENCE_STYLE, controller_order, controller_style

__all__ = ["draw_phase", "draw_tracking", "paper_figures", "phase_figure", "tracking_figure"]

_FLOOR = 1e-7  # |e| floor on the log axis, rad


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
        fig = new_figure(4.1)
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
        fig.legend(
            *top.get_legend_handles_labels(),
            loc="outside upper center",
            ncols=min(4, len(series) + 1),
        )
    return fig


def tracking_figure(series: Mapping[str, pd.DataFrame], axis: int, number: int) -> EmbeddedFigure:
    """:func:`draw_tracking` embedded for the report as the paper's Fig. ``number``."""
    return embed(
        draw_tracking(series, axis),
        f"fig{number}",
        f"Fig. {number} — q{axis} tracking q_d{axis} (nominal scenario)",
        f"Top: angle q{axis} of each controller and the reference q_d{axis}. Bottom: absolute "
        f"tracking error on a log scale (floored at {_FLOOR:g} rad).",
    )


def draw_phase(series: Mapping[str, pd.DataFrame], axis: int) -> Figure:
    """Fig. 6 (``axis`` = 1) or Fig. 7 (``axis`` = 2): ė_i against e_i, whole run and tail.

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
    with report_style():
        fig = new_figure(3.1)
        whole, tail = fig.subplots(1, 2)
        for label in controller_order(series):
            df = series[label]
            e = df[f"e{axis}"].to_numpy()
            e_dot = (df[f"qd{axis}_dot"] - df[f"q{axis}_dot"]).to_numpy()
            t = df["time"].to_numpy()
            late = t >= t[-1] / 2
            style = {**controller_style(label), "linewidth": 0.9}
            whole.plot(e, e_dot, **style)
            whole.plot(e[:1], e_dot[:1], marker="o", color="black", linestyle="none")
            tail.plot(e[late], e_dot[late], **style)
        for ax, title in ((whole, "whole run (● = start)"), (tail, "tail, t ≥ T/2")):
            ax.set_xlabel(f"e{axis} (rad)")
            ax.set_ylabel(f"ė{axis} (rad/s)")
            ax.set_title(title)
            ax.axhline(0, color="0.5", linewidth=0.5)
            ax.axvline(0, color="0.5", linewidth=0.5)
            ax.xaxis.set_major_locator(MaxNLocator(5))
        handles, names = whole.get_legend_handles_labels()
        fig.legend(handles, names, loc="outside upper center", ncols=min(4, len(series)))
    return fig


def phase_figure(series: Mapping[str, pd.DataFrame], axis: int, number: int) -> EmbeddedFigure:
    """:func:`draw_phase` embedded for the report as the paper's Fig. ``number``."""
    return embed(
        draw_phase(series, axis),
        f"fig{number}",
        f"Fig. {number} — phase plot e{axis}–ė{axis} (nominal scenario)",
        f"ė{axis} = q̇_d{axis} − q̇{axis} against e{axis}; the right panel keeps the second "
        "half of the run at its own scale.",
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
