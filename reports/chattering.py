"""Chattering: a close look at u in the nominal run, and its spectrum.

The zoom shows a 0.5 s window of u1 and u2 starting at T/2 (the start of the tail) at the
stored resolution (the nominal run is stored at every sample, i.e. 1 ms at Ts = 1 ms). The
spectrum is Welch's estimate of the power spectral density of each input over the tail,
all controllers overlaid.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pandas as pd
from scipy.signal import welch

from reports.figures import EmbeddedFigure, embed, mark_controller, new_figure, report_style
from reports.style import controller_order, controller_style
from reports.tables import Table, format_number, metric_header

__all__ = ["WINDOW_S", "chatter_table", "spectrum_figure", "welch_psd", "zoom_figure"]

WINDOW_S = 0.5
"""Length of the zoom window, s."""


def _step(df: pd.DataFrame) -> float:
    t = df["time"].to_numpy()
    return float(np.median(np.diff(t))) if len(t) > 1 else float("nan")


def zoom_figure(series: Mapping[str, pd.DataFrame]) -> EmbeddedFigure:
    """u1 and u2 over [T/2, T/2 + 0.5 s] of the nominal run, one panel per controller.

    Parameters
    ----------
    series : mapping
        Controller label → nominal time series.

    Returns
    -------
    EmbeddedFigure
    """
    labels = controller_order(series)
    with report_style():
        fig = new_figure(0.35 + 1.25 * len(labels))
        axes = fig.subplots(len(labels), 1, sharex=True, squeeze=False).ravel()
        for ax, label in zip(axes, labels, strict=True):
            df = series[label]
            t = df["time"].to_numpy()
            start = np.floor(t[-1] / 2 * 10) / 10
            window = (t >= start) & (t <= start + WINDOW_S)
            style = controller_style(label)
            ax.step(
                t[window] - start,
                df["u1"].to_numpy()[window],
                where="post",
                color=style["color"],
                linewidth=0.9,
                label="u1",
            )
            ax.step(
                t[window] - start,
                df["u2"].to_numpy()[window],
                where="post",
                color="0.45",
                linewidth=0.7,
                linestyle="--",
                label="u2",
            )
            ax.set_ylabel("u (N)")
            mark_controller(ax, label, f"   t0 = {start:g} s, Δt = {1e3 * _step(df):g} ms")
        axes[0].legend(loc="upper right", ncols=2, bbox_to_anchor=(1.0, 1.32))
        axes[-1].set_xlabel(f"time since t0 (s), window {WINDOW_S} s")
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
        Signal, N.

    Returns
    -------
    f : ndarray
        Frequencies, Hz (the zero frequency dropped).
    psd : ndarray
        Power spectral density, N²/Hz (Hann window, segments of ≤ 1024 samples, 50 % overlap).
    """
    fs = 1.0 / float(np.median(np.diff(t)))
    nperseg = int(min(len(u), 1024))
    f, psd = welch(u, fs=fs, nperseg=nperseg, detrend="constant")
    return f[1:], psd[1:]


def spectrum_figure(series: Mapping[str, pd.DataFrame]) -> EmbeddedFigure:
    """Welch PSD of u1 and u2 over the tail (t ≥ T/2) of the nominal run, controllers overlaid.

    Parameters
    ----------
    series : mapping
        Controller label → nominal time series.

    Returns
    -------
    EmbeddedFigure
    """
    n = len(series)
    with report_style():
        fig = new_figure(2.6 + 0.18 * math.ceil(n / 4))  # room for a 4-column legend below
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
        axes[0].set_ylabel("PSD (N²/Hz)")
        handles, names = axes[0].get_legend_handles_labels()
        fig.legend(handles, names, loc="outside lower center", ncols=min(4, n))
    return embed(
        fig,
        "chatter-spectrum",
        "Chattering: spectrum of the control inputs (nominal scenario, tail)",
        "Welch estimate (Hann window, ≤ 1024-sample segments, mean removed) over t ≥ T/2; "
        "the last sample, never applied, is left out. Floor 1e−16 N²/Hz.",
    )


_CHATTER_METRICS = ("u_tv", "chatter_hf_share", "u_peak")


def chatter_table(nominal: pd.DataFrame, series: Mapping[str, pd.DataFrame]) -> Table:
    """Chattering measures of the nominal run of each controller.

    Parameters
    ----------
    nominal : DataFrame
        The nominal rows of the metrics table (one per controller).
    series : mapping
        Controller label → nominal time series (for the tail RMS of Δu per sample).

    Returns
    -------
    Table
    """
    metrics = [m for m in _CHATTER_METRICS if m in nominal.columns]
    rows = []
    for label in controller_order(nominal["controller"]):
        row = nominal[nominal["controller"] == label].iloc[0]
        cells = [label, *(format_number(row[m]) for m in metrics)]
        df = series.get(label)
        if df is not None:
            t = df["time"].to_numpy()
            tail = t >= t[-1] / 2
            du = np.diff(df[["u1", "u2"]].to_numpy()[tail][:-1], axis=0)
            cells.append(format_number(float(np.sqrt(np.mean(du**2))) if du.size else np.nan))
        else:
            cells.append("–")
        rows.append(cells)
    return Table(
        "table-chatter",
        "Chattering measures, nominal scenario",
        ["controller", *map(metric_header, metrics), "tail RMS of Δu per stored sample (N)"],
        rows,
        note="TV(u) = Σ_k Σ_i |u_i,k+1 − u_i,k| over the run; HF power share = share of the "
        "periodogram power of u above the cut-off of study.metrics (25 Hz by default) over the "
        "tail.",
    )
