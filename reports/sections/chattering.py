"""Chattering: a close look at u in the nominal run, and its spectrum.

The zoom shows a 0.5 s window of u1 and u2 starting at T/2 (the start of the tail) at the
stored resolution (the nominal run is stored at every sample, i.e. 1 ms at Ts = 1 ms). The
spectrum is Welch's estimate of the power spectral density of each input over the tail,
all controllers overlaid.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.lines import Line2D
from scipy.signal import welch

from reports.data.input_units import DEFAULT_INPUT_UNIT, frame_input_unit, squared
from reports.render.figures import (
    EmbeddedFigure,
    embed,
    legend_columns,
    mark_controller,
    new_figure,
    report_style,
)
from reports.render.numbers import format_column
from reports.render.tables import Table, metric_header
from reports.style import controller_order, controller_style

__all__ = ["WINDOW_S", "chatter_table", "spectrum_figure", "welch_psd", "zoom_figure"]

WINDOW_S = 0.5
"""Length of the zoom window, s."""


_U2_STYLE: dict[str, Any] = {"color": "0.45", "linewidth": 0.7, "linestyle": "--"}
_TITLE_LINE_IN = 0.17  # height of one more line of a panel title, in


def _step(df: pd.DataFrame) -> float:
    t = df["time"].to_numpy()
    return float(np.median(np.diff(t))) if len(t) > 1 else float("nan")


def _window_start(df: pd.DataFrame) -> float:
    """t0 = T/2 rounded down to 0.1 s."""
    return float(np.floor(df["time"].to_numpy()[-1] / 2 * 10) / 10)


def _zoom_grid(n: int) -> tuple[int, int]:
    """Rows and columns of the zoom's panels: one column up to four controllers, then two."""
    ncols = 1 if n <= 4 else 2
    return math.ceil(n / ncols), ncols


def zoom_figure(
    series: Mapping[str, pd.DataFrame], input_unit: str = DEFAULT_INPUT_UNIT
) -> EmbeddedFigure:
    """u1 and u2 over [T/2, T/2 + 0.5 s] of the nominal run, one panel per controller.

    Up to four controllers the panels are stacked; more are laid out in two columns, so that
    the figure fits a page.

    Parameters
    ----------
    series : mapping
        Controller label → nominal time series.
    input_unit : str
        The plants' input unit (:func:`reports.data.input_units.input_unit`), for the u axis.

    Returns
    -------
    EmbeddedFigure
    """
    labels = controller_order(series)
    nrows, ncols = _zoom_grid(len(labels))
    windows = {label: (_window_start(series[label]), _step(series[label])) for label in labels}
    shared = len(set(windows.values())) == 1
    with report_style():
        fig = new_figure(0.55 + 1.2 * nrows)
        axes = fig.subplots(nrows, ncols, sharex=True, squeeze=False).ravel()
        title_lines = []
        for ax, label in zip(axes, labels, strict=False):
            df = series[label]
            t = df["time"].to_numpy()
            start, step = windows[label]
            window = (t >= start) & (t <= start + WINDOW_S)
            style = controller_style(label)
            ax.step(
                t[window] - start,
                df["u1"].to_numpy()[window],
                where="post",
                color=style["color"],
                linewidth=0.9,
            )
            ax.step(t[window] - start, df["u2"].to_numpy()[window], where="post", **_U2_STYLE)
            ax.tick_params(labelbottom=True)
            extra = "" if shared else f"   t0 = {start:g} s, Δt = {1e3 * step:g} ms"
            title_lines.append(mark_controller(ax, label, extra))
        for ax in axes[len(labels) :]:
            ax.set_visible(False)
        for ax in axes[::ncols]:
            ax.set_ylabel(f"u ({input_unit})")
        start, step = windows[labels[0]]
        when = f"t0 = {start:g} s, Δt = {1e3 * step:g} ms" if shared else "t0 = T/2"
        fig.supxlabel(
            f"time since t0 (s), window {WINDOW_S:g} s; {when}",
            fontsize=matplotlib.rcParams["axes.labelsize"],
        )
        fig.legend(
            [Line2D([], [], color="black", linewidth=0.9), Line2D([], [], **_U2_STYLE)],
            ["u1 (in the controller's colour)", "u2"],
            loc="outside upper right",
            ncols=2,
        )
        extra_lines = sum(
            max(title_lines[row * ncols : (row + 1) * ncols]) - 1 for row in range(nrows)
        )
        fig.set_figheight(fig.get_figheight() + _TITLE_LINE_IN * extra_lines)
    return embed(
        fig,
        "chatter-zoom",
        "Chattering: control inputs over a 0.5 s window (nominal scenario)",
        "u is held between samples (zero-order hold), drawn as steps at the stored resolution "
        "Δt; t0 = T/2. Each panel has its own u scale.",
    )


def welch_psd(t: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Welch power spectral density of ``u`` sampled at the times ``t``.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Uniform sample times, s.
    u : ndarray, shape (n,)
        Signal (in the plant's input unit, e.g. N).

    Returns
    -------
    f : ndarray
        Frequencies, Hz (the zero frequency dropped).
    psd : ndarray
        Power spectral density, (unit of u)²/Hz (Hann window, segments of ≤ 1024 samples,
        50 % overlap).
    """
    fs = 1.0 / float(np.median(np.diff(t)))
    nperseg = int(min(len(u), 1024))
    f, psd = welch(u, fs=fs, nperseg=nperseg, detrend="constant")
    return f[1:], psd[1:]


def spectrum_figure(
    series: Mapping[str, pd.DataFrame], input_unit: str = DEFAULT_INPUT_UNIT
) -> EmbeddedFigure:
    """Welch PSD of u1 and u2 over the tail (t ≥ T/2) of the nominal run, controllers overlaid.

    Parameters
    ----------
    series : mapping
        Controller label → nominal time series.
    input_unit : str
        The plants' input unit, for the PSD axis.

    Returns
    -------
    EmbeddedFigure
    """
    n = len(series)
    with report_style():
        fig = new_figure(2.6)
        axes = fig.subplots(1, 2, sharey=True)
        for label in controller_order(series):
            df = series[label]
            t = df["time"].to_numpy()
            tail = t >= t[-1] / 2
            for ax, name in zip(axes, ("u1", "u2"), strict=True):
                f, psd = welch_psd(t[tail][:-1], df[name].to_numpy()[tail][:-1])
                ax.loglog(
                    f, np.maximum(psd, 1e-16), **{**controller_style(label), "linewidth": 0.9}
                )
        for ax, name in zip(axes, ("u1", "u2"), strict=True):
            ax.set_xlabel("frequency (Hz)")
            ax.set_title(f"PSD of {name}")
        axes[0].set_ylabel(f"PSD ({squared(input_unit)}/Hz)")
        handles, names = axes[0].get_legend_handles_labels()
        ncols = legend_columns(fig, names)
        fig.set_figheight(2.6 + 0.18 * math.ceil(n / ncols))  # room for the legend below
        fig.legend(handles, names, loc="outside lower center", ncols=ncols)
    return embed(
        fig,
        "chatter-spectrum",
        "Chattering: spectrum of the control inputs (nominal scenario, tail)",
        "Welch estimate (Hann window, ≤ 1024-sample segments, mean removed) over t ≥ T/2; "
        f"the last sample, never applied, is left out. Floor 1e−16 {squared(input_unit)}/Hz.",
    )


_CHATTER_METRICS = ("u_tv", "chatter_hf_share", "u_peak")


def chatter_table(nominal: pd.DataFrame, series: Mapping[str, pd.DataFrame]) -> Table:
    """Chattering measures of the nominal run of each controller.

    Parameters
    ----------
    nominal : DataFrame
        The nominal rows of the metrics table (one per controller); their ``plant`` column
        gives the input unit.
    series : mapping
        Controller label → nominal time series (for the tail RMS of Δu per sample).

    Returns
    -------
    Table
    """
    metrics = [m for m in _CHATTER_METRICS if m in nominal.columns]
    unit = frame_input_unit(nominal)
    labels = controller_order(nominal["controller"])
    columns: list[list[object]] = [[] for _ in range(len(metrics) + 1)]
    for label in labels:
        row = nominal[nominal["controller"] == label].iloc[0]
        for column, metric in zip(columns, metrics, strict=False):
            column.append(row[metric])
        df = series.get(label)
        if df is not None:
            t = df["time"].to_numpy()
            tail = t >= t[-1] / 2
            du = np.diff(df[["u1", "u2"]].to_numpy()[tail][:-1], axis=0)
            columns[-1].append(float(np.sqrt(np.mean(du**2))) if du.size else np.nan)
        else:
            columns[-1].append(None)
    formatted = [format_column(column) for column in columns]  # one notation per column
    rows = [[label, *cells] for label, *cells in zip(labels, *formatted, strict=True)]
    return Table(
        "table-chatter",
        "Chattering measures, nominal scenario",
        [
            "controller",
            *(metric_header(m, unit) for m in metrics),
            f"tail RMS of Δu per stored sample ({unit})",
        ],
        rows,
        note="TV(u) = Σ_k Σ_i |u_i,k+1 − u_i,k| over the run; HF power share = share of the "
        "periodogram power of u above the cut-off of study.sim.metrics (25 Hz by default) over the "
        "tail.",
    )
