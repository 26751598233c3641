"""Monte Carlo section: the distribution of tail RMS and the success probability per controller.

Shown for a sampled study (scenarios labelled ``mc-…`` by :mod:`study.config.sampling`), either the
main results or a sibling ``results/montecarlo``. The empirical CDF of the tail RMS counts a
failed run as +∞, so each curve ends at the controller's success share; the success
probability carries a Wilson 95 % interval (:func:`reports.stats.statistics.success_rate`). The
draws are independent by design, so each is one unit: :func:`population_table` gives the
reference controller against every other over them, estimates about the sampled population
that a designed grid's intervals cannot give.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from reports.render.figures import EmbeddedFigure, embed, new_figure, report_style
from reports.render.tables import Table, format_number
from reports.stats.statistics import paired_comparison, success_rate
from reports.style import controller_order, controller_style

__all__ = ["cdf_figure", "is_sampled", "population_table", "success_table"]


def is_sampled(df: pd.DataFrame) -> bool:
    """True when ``df`` holds Monte Carlo runs (a ``scenario`` label starting ``mc-``).

    Parameters
    ----------
    df : DataFrame
        A metrics table.

    Returns
    -------
    bool
        Whether ``df`` has a ``scenario`` column and at least one run's label starts ``mc-``.
    """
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


def population_table(
    df: pd.DataFrame, reference: str, *, seed: int = 0, equivalence: float = 0.01
) -> Table | None:
    """The reference against every controller over the draws: population estimates.

    The draws of a sampled study are independent by design, so each is one unit and the
    intervals estimate the population the ``[sampling]`` ranges define (unlike a designed
    grid's). None when the reference ran no draw.

    Parameters
    ----------
    df : DataFrame
        The sampled study's metrics table.
    reference : str
        The reference controller.
    seed : int
        Seeds the bootstraps.
    equivalence : float
        The study's equivalence margin (pairs within it are ties in P(better)).

    Returns
    -------
    Table or None
    """
    from reports.sections.verdict import improvement_table

    runs = _sampled(df)
    labels = controller_order(runs["controller"])
    if reference not in labels:
        return None
    comparisons = [
        paired_comparison(
            runs, reference, other, metric, seed=seed + i, equivalence=equivalence, test=False
        )
        for i, (other, metric) in enumerate(
            (o, m) for o in labels if o != reference for m in ("rms_tail", "u_tv")
        )
        if metric in runs.columns
    ]
    return improvement_table(
        comparisons=comparisons,
        key="table-montecarlo-improvement",
        scope=f"over the {runs['scenario'].nunique()} independent draws (population estimates)",
    )


def success_table(df: pd.DataFrame) -> Table:
    """Success probability (Wilson 95 % interval) and tail-RMS quantiles per controller.

    Parameters
    ----------
    df : DataFrame
        Metrics table with ``scenario``, ``controller``, ``success`` and ``rms_tail``; only
        the sampled runs (scenario ``mc-…``) are counted.

    Returns
    -------
    Table
        Anchor ``table-montecarlo``: one row per controller, its success rate with the
        Wilson interval over its draws, and the median and 90th percentile of the tail RMS
        over its successful runs.
    """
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
            "draws",
            "median tail RMS (rad)",
            "90th pct. tail RMS (rad)",
        ],
        rows,
        note="Each draw is an independent unit (a Latin-hypercube sample of the config's "
        "[sampling] ranges), so these intervals estimate the sampled population. Quantiles over "
        "the successful runs.",
    )
