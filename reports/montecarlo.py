"""Monte Carlo section: the distribution of tail RMS and the success probability per controller.

Shown for a sampled study (scenarios labelled ``mc-…`` by :mod:`study.sampling`), either the
main results or a sibling ``results/montecarlo``. The empirical CDF of the tail RMS counts a
failed run as +∞, so each curve ends at the controller's success share; the success
probability carries a Wilson 95 % interval (:func:`reports.statistics.success_rate`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from reports.figures import EmbeddedFigure, embed, new_figure, report_style
from reports.statistics import success_rate
from reports.style import controller_order, controller_style
from reports.tables import Table, format_number

__all__ = ["cdf_figure", "is_sampled", "success_table"]


def is_sampled(df: pd.DataFrame) -> bool:
    """True when ``df`` holds Monte Carlo runs (a ``scenario`` label starting ``mc-``)."""
    return "scenario" in df.columns and bool(df["scenario"].astype(str).str.startswith("mc-").any())


def _sampled(df: pd.DataFrame) -> pd.DataFrame:
    return df[df["scenario"].astype(str).str.startswith("mc-")]


def cdf_figure(df: pd.DataFrame) -> EmbeddedFigure:
    """Empirical CDF of the tail RMS per controller over the sampled scenarios.

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table with ``rms_tail`` and ``success``.

    Returns
    -------
    EmbeddedFigure
    """
    runs = _sampled(df)
    with report_style():
        fig = new_figure(3.2)
        ax = fig.subplots()
        for label in controller_order(runs["controller"]):
            mine = runs[runs["controller"] == label]
            ok = mine["success"].astype(bool) & np.isfinite(mine["rms_tail"])
            x = np.sort(mine.loc[ok, "rms_tail"].to_numpy(float))
            if not x.size:
                continue
            y = np.arange(1, x.size + 1) / len(mine)
            style: dict = controller_style(label)
            ax.step(np.r_[x[0], x], np.r_[0.0, y], where="post", **style)
        ax.set_xscale("log")
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("tail RMS (rad)")
        ax.set_ylabel("share of sampled scenarios")
        ax.legend(fontsize=7, loc="upper left")
    n = runs["scenario"].nunique()
    return embed(
        fig,
        "montecarlo-cdf",
        "Monte Carlo: empirical CDF of the tail RMS",
        f"Over {n} Latin-hypercube scenarios; a failed run counts as +∞, so each curve ends at "
        "the controller's success share.",
    )


def success_table(df: pd.DataFrame) -> Table:
    """Success probability (Wilson 95 % interval) and tail-RMS quantiles per controller."""
    runs = _sampled(df)
    rows = []
    for label in controller_order(runs["controller"]):
        mine = runs[runs["controller"] == label]
        rate = success_rate(mine["success"])
        ok = mine.loc[mine["success"].astype(bool), "rms_tail"].to_numpy(float)
        q = np.percentile(ok, [50, 90]) if ok.size else [np.nan, np.nan]
        rows.append(
            [
                label,
                f"{100 * rate.rate:.0f} %",
                f"{100 * rate.low:.0f}–{100 * rate.high:.0f} %",
                f"{rate.k}/{rate.n}",
                format_number(q[0]),
                format_number(q[1]),
            ]
        )
    return Table(
        "table-montecarlo",
        "Monte Carlo: success probability and tail RMS per controller",
        [
            "controller",
            "success",
            "95 % CI (Wilson)",
            "runs",
            "median tail RMS (rad)",
            "90th pct. tail RMS (rad)",
        ],
        rows,
        note="Quantiles over the successful runs; the draws and their ranges are in the "
        "config's [sampling] table (appendix).",
    )
