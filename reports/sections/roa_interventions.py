"""Interventions on the AFSMC's starting point, read off the region-of-attraction grid.

An *intervention* is an AFSMC of the study that differs from the paper's (the label
``afsmc``) only in the fields choosing its initial estimates (``initial_gain``,
``initial_model``: :mod:`afsmc.starting_point`). Grid point by grid point,
:func:`compare_outcomes` sorts each into: both succeed, both fail (still failing), *rescued*
(the paper's AFSMC fails, the intervention succeeds) and *new failure* (the reverse).
:func:`intervention_figure` maps the four; :func:`intervention_table` counts them;
:func:`intervention_sentence` says, from the numbers, how far out from the origin the rescue
is complete.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib.colors import ListedColormap

from reports.data.params import first_params
from reports.render.figures import EmbeddedFigure, embed, mark_controller, new_figure, report_style
from reports.render.tables import Table, format_number
from reports.sections.roa import cell_edges

__all__ = [
    "OUTCOMES",
    "START_FIELDS",
    "compare_outcomes",
    "intervention_figure",
    "intervention_labels",
    "intervention_sentence",
    "intervention_table",
]

START_FIELDS = ("initial_gain", "initial_model")
"""The AFSMC fields an intervention may change (nothing else)."""
OUTCOMES = ("both succeed", "rescued", "still failing", "new failure")
"""The four outcomes of a grid point, in the figure's colour order."""
_COLOURS = ("#eeeeee", "#2ca02c", "#d62728", "#000000")
_COUNTED = {"rescued": "rescued", "new failure": "new failures"}
"""The outcomes whose counts each panel of :func:`intervention_figure` writes in → the word
after the count."""


def intervention_labels(df: pd.DataFrame, baseline: str = "afsmc") -> list[str]:
    """Labels of the controllers that differ from ``baseline`` only in :data:`START_FIELDS`.

    Parameters
    ----------
    df : DataFrame
        Metrics table (columns ``controller``, ``controller_name``, ``params``).
    baseline : str
        The reference controller's label.

    Returns
    -------
    list of str
        In the table's order of first appearance; empty without ``baseline``.
    """
    base = df[df["controller"] == baseline]
    if base.empty or "controller_name" not in df.columns:
        return []
    name, reference = base["controller_name"].iloc[0], first_params(base)
    found = []
    for label in pd.unique(df["controller"]):
        runs = df[df["controller"] == label]
        if label == baseline or runs["controller_name"].iloc[0] != name:
            continue
        params = first_params(runs)
        changed = {k for k in set(params) | set(reference) if params.get(k) != reference.get(k)}
        if changed and changed <= set(START_FIELDS):
            found.append(str(label))
    return found


def compare_outcomes(df: pd.DataFrame, intervention: str, baseline: str = "afsmc") -> pd.DataFrame:
    """The outcome of every (q1_0, q2_0) grid point under ``baseline`` and ``intervention``.

    A grid point succeeds under a controller when every run of it from there succeeded.

    Parameters
    ----------
    df : DataFrame
        Metrics table of the region-of-attraction study (``controller``, ``q1_0``, ``q2_0``,
        ``success``).
    intervention : str
        The intervention's label (:func:`intervention_labels`).
    baseline : str, optional
        The reference controller's label (default ``"afsmc"``).

    Returns
    -------
    DataFrame
        Columns ``q1_0``, ``q2_0``, ``baseline``, ``intervention`` (success, bool),
        ``outcome`` (one of :data:`OUTCOMES`) and ``norm2`` = ‖q(0)‖₂, sorted by ``norm2``;
        grid points run by only one of the two are left out.
    """
    key = ["q1_0", "q2_0"]

    def outcome_of(label: str) -> pd.Series:
        runs = df[df["controller"] == label]
        return runs.groupby(key)["success"].all()

    both = pd.concat(
        {"baseline": outcome_of(baseline), "intervention": outcome_of(intervention)}, axis=1
    ).dropna()
    both = both.astype(bool).reset_index()
    codes = 2 * (~both["baseline"]).astype(int) + (~both["intervention"]).astype(int)
    both["outcome"] = [OUTCOMES[c] for c in codes.map({0: 0, 2: 1, 3: 2, 1: 3})]
    both["norm2"] = np.hypot(both["q1_0"], both["q2_0"])
    return both.sort_values(["norm2", "q1_0", "q2_0"]).reset_index(drop=True)


def _complete_radius(grid: pd.DataFrame) -> tuple[int, float]:
    """How many of the baseline's failures, nearest the origin first, are all rescued, and the
    ‖q(0)‖₂ of the first that is not (∞ when every failure is rescued)."""
    failed = grid[~grid["baseline"]]
    still = failed[~failed["intervention"]]
    if still.empty:
        return len(failed), math.inf
    first = float(still["norm2"].min())
    return int((failed["norm2"] < first).sum()), first


def intervention_table(df: pd.DataFrame, baseline: str = "afsmc") -> Table | None:
    """Per intervention: the baseline's failures it rescues, those left, the new failures.

    Parameters
    ----------
    df : DataFrame
        Metrics table of the region-of-attraction study (see :func:`intervention_labels`
        and :func:`compare_outcomes`).
    baseline : str, optional
        The reference controller's label (default ``"afsmc"``).

    Returns
    -------
    Table or None
        Anchor ``table-roa-interventions``: one row per intervention, the fields it changes
        and the counts and radii of its outcomes; None when ``df`` has no intervention.
    """
    labels = intervention_labels(df, baseline)
    if not labels:
        return None
    rows = []
    for label in labels:
        grid = compare_outcomes(df, label, baseline)
        counts = grid["outcome"].value_counts()
        rescued = grid[grid["outcome"] == "rescued"]
        left = grid[grid["outcome"] == "still failing"]
        nearest, _ = _complete_radius(grid)
        changed = first_params(df[df["controller"] == label])
        rows.append(
            [
                label,
                ", ".join(f"{k} = {changed[k]}" for k in START_FIELDS if k in changed),
                str(int((~grid["baseline"]).sum())),
                str(int(counts.get("rescued", 0))),
                (
                    f"{format_number(rescued['norm2'].min())}–"
                    f"{format_number(rescued['norm2'].max())}"
                    if len(rescued)
                    else "–"
                ),
                str(int(counts.get("still failing", 0))),
                format_number(left["norm2"].min()) if len(left) else "–",
                str(nearest),
                str(int(counts.get("new failure", 0))),
            ]
        )
    return Table(
        "table-roa-interventions",
        f"Interventions on the starting point of {baseline}: grid points rescued",
        [
            "intervention",
            "changed",
            f"{baseline} fails",
            "rescued",
            "rescued ‖q(0)‖₂ (rad)",
            "still failing",
            "nearest still failing ‖q(0)‖₂ (rad)",
            "nearest failures all rescued",
            "new failures",
        ],
        rows,
        note=f"rescued: {baseline} fails and the intervention succeeds from the same initial "
        "angle; new failure: the reverse. Nearest failures all rescued: how many of "
        f"{baseline}'s failures, in order of ‖q(0)‖₂, are rescued before the first one that is "
        "not.",
    )


def intervention_sentence(df: pd.DataFrame, baseline: str = "afsmc") -> str | None:
    """What each intervention does to ``baseline``'s failures, from the numbers.

    Parameters
    ----------
    df : DataFrame
        Metrics table of the region-of-attraction study (see :func:`intervention_labels`
        and :func:`compare_outcomes`).
    baseline : str, optional
        The reference controller's label (default ``"afsmc"``).

    Returns
    -------
    str or None
        One clause per intervention (failures rescued, how many nearest the origin are all
        rescued, new failures), joined into one sentence; None when ``df`` has no
        intervention.
    """
    labels = intervention_labels(df, baseline)
    if not labels:
        return None
    parts = []
    for label in labels:
        grid = compare_outcomes(df, label, baseline)
        failures = int((~grid["baseline"]).sum())
        rescued = int((grid["outcome"] == "rescued").sum())
        new = int((grid["outcome"] == "new failure").sum())
        nearest, first_left = _complete_radius(grid)
        text = f"{label} rescues {rescued} of {baseline}'s {failures} failures"
        if failures and math.isfinite(first_left):
            text += (
                f", among them all {nearest} nearest the origin (the first it does not rescue "
                f"has ‖q(0)‖₂ = {format_number(first_left)} rad)"
            )
        elif failures:
            text += ", every one of them"
        where = "point" if new == 1 else "points"
        text += f", and fails at {new} grid {where} where {baseline} succeeds"
        parts.append(text)
    return "; ".join(parts) + "."


def intervention_figure(df: pd.DataFrame, baseline: str = "afsmc") -> EmbeddedFigure | None:
    """One panel per intervention: each grid point coloured by its outcome (:data:`OUTCOMES`).

    Parameters
    ----------
    df : DataFrame
        Metrics table of the region-of-attraction study (see :func:`intervention_labels`
        and :func:`compare_outcomes`).
    baseline : str, optional
        The reference controller's label (default ``"afsmc"``).

    Returns
    -------
    EmbeddedFigure or None
        The figure, anchor ``roa-interventions``; None when ``df`` has no intervention.
    """
    labels = intervention_labels(df, baseline)
    if not labels:
        return None
    cmap = ListedColormap(list(_COLOURS))
    with report_style():
        ncols = min(3, len(labels))
        nrows = math.ceil(len(labels) / ncols)
        fig = new_figure(nrows * (6.6 / max(ncols, 2) + 0.3) + 0.6)
        axes = fig.subplots(nrows, max(ncols, 2), squeeze=False, sharex=True, sharey=True)
        flat = axes.ravel()
        for ax, label in zip(flat, labels, strict=False):
            grid = compare_outcomes(df, label, baseline)
            xs, ys = sorted(grid["q1_0"].unique()), sorted(grid["q2_0"].unique())
            codes = np.full((len(ys), len(xs)), np.nan)
            for row in grid.itertuples(index=False):
                codes[ys.index(row.q2_0), xs.index(row.q1_0)] = OUTCOMES.index(row.outcome)
            ax.pcolormesh(
                cell_edges(xs),
                cell_edges(ys),
                np.ma.masked_invalid(codes),
                cmap=cmap,
                vmin=-0.5,
                vmax=len(OUTCOMES) - 0.5,
                edgecolors="0.8",
                linewidth=0.3,
            )
            counts = grid["outcome"].value_counts()
            mark_controller(ax, label)
            ax.text(
                0.5,
                0.5,
                "\n".join(f"{int(counts.get(o, 0))} {word}" for o, word in _COUNTED.items()),
                transform=ax.transAxes,
                ha="center",
                va="center",
                fontsize=8,
            )
            ax.set_xlabel("q1(0) (rad)")
            ax.grid(False)
        for ax in flat[len(labels) :]:
            ax.set_visible(False)
        for ax in axes[:, 0]:
            ax.set_ylabel("q2(0) (rad)")
        handles = [
            flat[0].fill_between([], [], color=c, label=o)
            for c, o in zip(_COLOURS, OUTCOMES, strict=True)
        ]
        fig.legend(handles=handles, loc="outside lower center", ncols=4, frameon=False)
    return embed(
        fig,
        "roa-interventions",
        f"What changing the starting point of {baseline} does on the initial-angle grid",
        f"Each cell: the outcome from (q1(0), q2(0)), q̇(0) = 0, under {baseline} and under the "
        f"intervention — rescued ({baseline} fails, the intervention succeeds), still failing, "
        f"new failure, or both succeed; written in each panel: its numbers of "
        f"{' and of '.join(f'{o} points' for o in _COUNTED)}.",
    )
