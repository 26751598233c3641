"""What gains buy and what structure buys: Pareto fronts of the tuning and paired counts.

* :func:`pareto_figure`: per controller, the test-set tail RMS against TV(u) (log axes) of
  its Pareto points from ``afsmc-study tune`` (:mod:`study.tune`), the paper-gain point marked
  with a star and the point chosen for ``tuned.toml`` circled;
* :func:`equal_effort_table`: at a few effort budgets (TV(u) ≤ a multiple of the paper-gain
  AFSMC's test TV(u)), the best test tail RMS of each controller, ranked;
* :func:`beats_reference` / :func:`paired_paragraph`: in the main study, paired by scenario
  (same disturbance, masses, initial angles, noise, u_max, Ts), in how many scenarios a
  challenger (LQR, the frozen fuzzy SMC) holds where the AFSMC falls, and has the lower tail
  RMS where both hold.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from reports.figures import EmbeddedFigure, embed, new_figure
from reports.html import Paragraph, Section
from reports.style import controller_order, controller_style
from reports.tables import Cell, Table, format_number

__all__ = [
    "PAIR_KEYS",
    "PairedCount",
    "beats_reference",
    "equal_effort_table",
    "fairness_section",
    "load_tune_table",
    "paired_paragraph",
    "pareto_figure",
]

PAIR_KEYS = (
    "scenario",
    "disturbance",
    "m0_factor",
    "m1_factor",
    "l_factor",
    "q1_0",
    "q2_0",
    "noise_q",
    "noise_qdot",
    "noise_seed",
    "u_max",
    "Ts",
)
"""Columns that identify a scenario: two runs with equal values are a pair."""

BUDGET_FACTORS = (0.5, 1.0, 2.0)
"""Effort budgets of :func:`equal_effort_table`, as multiples of the reference's TV(u)."""


def load_tune_table(folder: str | Path) -> pd.DataFrame | None:
    """``folder/pareto.parquet`` of ``afsmc-study tune``, or None when absent."""
    path = Path(folder) / "pareto.parquet"
    return pd.read_parquet(path) if path.is_file() else None


def _tested(table: pd.DataFrame) -> pd.DataFrame:
    ok = table["test_rms"].notna() & (table["test_failures"] == 0)
    return table[ok & (table["pareto"].astype(bool) | (table["kind"] == "paper"))]


def _front(points: pd.DataFrame) -> pd.DataFrame:
    """The points not dominated on the test set (lower TV(u) and lower tail RMS)."""
    ordered = points.sort_values(["test_tv", "test_rms"])
    best = np.minimum.accumulate(ordered["test_rms"].to_numpy())
    keep = np.r_[True, ordered["test_rms"].to_numpy()[1:] < best[:-1]] if len(ordered) else []
    return ordered[keep]


def pareto_figure(table: pd.DataFrame) -> EmbeddedFigure:
    """Test-set Pareto fronts, tail RMS against TV(u), one colour per controller."""
    fig = new_figure(4.2)
    ax = fig.add_subplot()
    tested = _tested(table)
    for label in controller_order(table["controller"]):
        style = controller_style(label)
        rows = tested[tested["controller"] == label]
        points = rows[rows["kind"] == "trial"]
        front = _front(points)
        ax.plot(
            points["test_tv"],
            points["test_rms"],
            marker="o",
            markersize=3,
            color=style["color"],
            linestyle="none",
            alpha=0.45,
        )
        ax.plot(
            front["test_tv"],
            front["test_rms"],
            marker="o",
            markersize=4,
            color=style["color"],
            linestyle=style["linestyle"],
            linewidth=1.1,
            drawstyle="steps-post",
            label=label,
        )
        paper = rows[rows["kind"] == "paper"]
        ax.plot(
            paper["test_tv"],
            paper["test_rms"],
            marker="*",
            markersize=12,
            color=style["color"],
            linestyle="none",
            markeredgecolor="black",
        )
        chosen = rows[rows["chosen"].astype(bool)]
        ax.plot(
            chosen["test_tv"],
            chosen["test_rms"],
            marker="o",
            markersize=10,
            markerfacecolor="none",
            color=style["color"],
            linestyle="none",
        )
    budget = float(table["budget_tv"].iloc[0])
    if np.isfinite(budget):
        ax.axvline(budget, color="grey", linestyle=":", linewidth=1.0)
    ax.set(xscale="log", yscale="log", xlabel="test TV(u) (N)", ylabel="test tail RMS (rad)")
    ax.plot(
        [],
        [],
        marker="*",
        color="grey",
        linestyle="none",
        markersize=10,
        label="paper / default gains",
    )
    ax.plot(
        [],
        [],
        marker="o",
        markerfacecolor="none",
        color="grey",
        linestyle="none",
        markersize=9,
        label="chosen for tuned.toml",
    )
    ax.legend(fontsize=7, ncol=2, loc="best")
    n_trials = int((table["kind"] == "trial").groupby(table["controller"]).sum().max())
    return embed(
        fig,
        "fig-pareto",
        "Pareto fronts on the held-out test scenarios",
        f"Each controller's Pareto points (on the training scenarios, {n_trials} trials "
        "of the same NSGA-II budget), evaluated on the test scenarios (faint dots); "
        "the line joins those not dominated on the test set; stars: the "
        "paper's / default gains; circles: the point chosen for tuned.toml; "
        + (
            f"dotted line: the effort budget, the paper-gain AFSMC's test TV(u) = "
            f"{format_number(budget)} N. "
            if np.isfinite(budget)
            else "no effort budget (the paper-gain AFSMC fails a test run). "
        )
        + "Points with a failed test run are left out.",
    )


def equal_effort_table(table: pd.DataFrame) -> Table:
    """ "At equal control effort, who tracks best": best test tail RMS under each budget."""
    tested = _tested(table)
    reference = float(table["budget_tv"].iloc[0])
    labels = controller_order(table["controller"])
    rows: list[list[Cell]] = []
    if not np.isfinite(reference):
        return Table(
            "table-equal-effort",
            "At equal control effort, who tracks best",
            ["test TV(u) budget (N)", *labels],
            rows,
            note="No effort budget: the paper-gain AFSMC fails a test run.",
        )
    for factor in BUDGET_FACTORS:
        budget = factor * reference
        best = {}
        for label in labels:
            candidates = tested[(tested["controller"] == label) & (tested["test_tv"] <= budget)]
            best[label] = candidates["test_rms"].min() if len(candidates) else np.nan
        ranked = sorted(labels, key=lambda k: (np.isnan(best[k]), best[k]))
        rank = {label: i + 1 for i, label in enumerate(ranked) if not np.isnan(best[label])}
        cells: list[Cell] = [f"≤ {format_number(budget)} ({factor:g} ×)"]
        cells += [
            (format_number(best[k]), f"rank {rank[k]}" if k in rank else "none") for k in labels
        ]
        rows.append(cells)
    return Table(
        "table-equal-effort",
        "At equal control effort, who tracks best",
        ["test TV(u) budget (N)", *labels],
        rows,
        note="Best test tail RMS (rad) among each controller's Pareto and paper-gain "
        "points whose test TV(u) is within the budget and whose test runs all "
        "held; budgets are multiples of the paper-gain AFSMC's test TV(u).",
    )


@dataclass(frozen=True)
class PairedCount:
    """A challenger against the reference over the scenarios both ran."""

    challenger: str
    reference: str
    pairs: int
    both_hold: int
    lower_rms: int
    holds_where_reference_falls: int
    falls_where_reference_holds: int


def beats_reference(
    metrics: pd.DataFrame, challenger: str, reference: str = "afsmc"
) -> PairedCount | None:
    """Count the paired scenarios where ``challenger`` beats ``reference`` (module docstring).

    Returns None when either label is missing.
    """
    if not {challenger, reference} <= set(metrics["controller"]):
        return None
    keys = [k for k in PAIR_KEYS if k in metrics.columns]
    columns = [*keys, "success", "rms_tail"]
    a = metrics[metrics["controller"] == challenger][columns]
    b = metrics[metrics["controller"] == reference][columns]
    pairs = a.merge(b, on=keys, suffixes=("_c", "_r"))
    hold_c = pairs["success_c"].astype(bool)
    hold_r = pairs["success_r"].astype(bool)
    both = pairs[hold_c & hold_r]
    return PairedCount(
        challenger,
        reference,
        len(pairs),
        len(both),
        int((both["rms_tail_c"] < both["rms_tail_r"]).sum()),
        int((hold_c & ~hold_r).sum()),
        int((~hold_c & hold_r).sum()),
    )


def paired_paragraph(
    metrics: pd.DataFrame, challengers: tuple[str, ...] = ("lqr", "fsmc"), reference: str = "afsmc"
) -> str | None:
    """One paragraph stating where each challenger beats the reference, with paired counts."""
    parts = []
    for challenger in challengers:
        count = beats_reference(metrics, challenger, reference)
        if count is None:
            continue
        parts.append(
            f"{challenger} has the lower tail RMS than {reference} in {count.lower_rms} of the "
            f"{count.both_hold} scenarios both hold, holds in {count.holds_where_reference_falls}"
            f" scenarios where {reference} falls and falls in "
            f"{count.falls_where_reference_holds} where {reference} holds"
        )
    if not parts:
        return None
    n = beats_reference(metrics, challengers[0], reference)
    total = n.pairs if n is not None else 0
    text = (
        f"Paired by scenario (same disturbance, masses, initial angles, noise, u_max and "
        f"Ts; {total} pairs): " + "; ".join(parts) + "."
    )
    falls = metrics[(metrics["controller"] == reference) & ~metrics["success"].astype(bool)]
    if len(falls) and {"q1_0", "q2_0"} <= set(falls.columns):
        starts = falls.groupby(["q1_0", "q2_0"]).size().sort_values(ascending=False)
        listed = ", ".join(
            f"({float(q1):g}, {float(q2):g}) ×{int(k)}"
            for (q1, q2), k in zip(starts.index.to_list(), starts.to_list(), strict=True)
        )
        text += f" {reference} falls in {len(falls)} scenarios, by initial angles: {listed}."
    return text


def fairness_section(metrics: pd.DataFrame, tune: pd.DataFrame | None, folder: Path) -> Section:
    """The report section "Gains or structure": paired counts, then the tuning's results.

    Parameters
    ----------
    metrics : DataFrame
        The main study's runs (for the paired counts).
    tune : DataFrame or None
        ``pareto.parquet`` of ``afsmc-study tune`` (None: the tuning part is a note).
    folder : Path
        Where the tuning results were looked for (named in the note).
    """
    section = Section("fairness", "Gains or structure: paired counts and equal-budget tuning")
    text = paired_paragraph(metrics)
    if text is not None:
        section.add(Paragraph(text))
    if tune is None or tune.empty:
        return section.note(f"No tuning results at {folder} (afsmc-study tune); no Pareto fronts.")
    return section.add(pareto_figure(tune), equal_effort_table(tune))
