"""What gains buy and what structure buys: Pareto fronts of the tuning and paired counts.

The tuning (``afsmc-study tune``, :mod:`study.tune.search`) chooses on its validation scenarios only
(:mod:`study.tune.choice`); this module shows the held-out test outcomes of those choices and
never picks a point by its test value:

* :func:`pareto_figure`: per controller, the test-set tail RMS against TV(u) (log axes) of
  its Pareto points (every seed), the paper-gain point marked with a star, each seed's choice
  as a diamond and the point chosen for ``tuned.toml`` circled;
* :func:`chosen_table`: per controller, the chosen point's validation and test outcomes and
  the spread of the per-seed choices' test tail RMS across seeds (or "no point within the
  effort cap on validation");
* :func:`equal_effort_table`: at a few effort caps (validation TV(u) ≤ a multiple of the
  paper-gain AFSMC's validation TV(u)), each controller's per-seed choices under that cap by
  the validation rule, and their test tail RMS: median over seeds [min–max], ranked;
* :func:`beats_reference` / :func:`paired_paragraph`: in the main study, paired by scenario
  (equal on every pairing key, :data:`PAIR_KEYS`: every axis of the scenario), in how many
  scenarios a challenger (LQR, the frozen fuzzy SMC) holds where the AFSMC falls, and has the
  lower tail RMS where both hold.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from reports.render.figures import EmbeddedFigure, embed, new_figure
from reports.render.html import Paragraph, Section
from reports.render.tables import Cell, Table, format_number
from reports.render.words import join_words
from reports.style import controller_order, controller_style
from study.design.scenarios import AXIS_COLUMNS, PAIR_COLUMNS, pair_columns
from study.tune.choice import NO_CAP, NO_POINT, RULE, seed_choices, tuned_summary
from study.tune.table import read_tune_table

__all__ = [
    "PAIR_KEYS",
    "TUNE_COLUMNS",
    "PairedCount",
    "beats_reference",
    "chosen_table",
    "equal_effort_table",
    "fairness_section",
    "load_tune_table",
    "paired_paragraph",
    "pairing_words",
    "pareto_figure",
]

PAIR_KEYS = PAIR_COLUMNS
"""Columns that identify a scenario: two runs with equal values are a pair. The scenario's
identity as the study engine declares it once (:data:`study.design.scenarios.PAIR_COLUMNS`: the
``scenario`` column and every column of every axis), so that a new axis (the plant, the track
limit) is never left out of the pairing; a table's ``<parameter>_factor`` columns join them
(:func:`study.design.scenarios.pair_columns`)."""

BUDGET_FACTORS = (0.5, 1.0, 2.0)
"""Effort caps of :func:`equal_effort_table`, as multiples of the reference's TV(u)."""

TUNE_COLUMNS = (
    "seed",
    "validation_rms",
    "validation_tv",
    "validation_failures",
    "test_rms",
    "test_tv",
    "test_failures",
    "cap_tv",
    "seed_choice",
    "chosen",
)
"""Columns of ``pareto.parquet`` the section needs (written since the validation split)."""


def load_tune_table(folder: str | Path) -> pd.DataFrame | None:
    """``folder/pareto.parquet`` of ``afsmc-study tune``, verified against the checksum
    ``tune.json`` records (:func:`study.tune.table.read_tune_table`), or None when absent.

    Parameters
    ----------
    folder : str or Path
        The folder ``afsmc-study tune`` wrote.

    Returns
    -------
    DataFrame or None
        The tuning table, every check passed; None when ``folder`` has no ``pareto.parquet``.

    Raises
    ------
    DamagedTableError
        If the table cannot be verified or fails to (a damaged or hand-edited file).
    FolderLimitError
        If ``tune.json`` or the table exceeds its size limit.
    """
    return read_tune_table(folder)


def _tested(table: pd.DataFrame) -> pd.DataFrame:
    ok = table["test_rms"].notna() & (table["test_failures"] == 0)
    return table[ok & (table["pareto"].astype(bool) | (table["kind"] == "paper"))]


def _front(points: pd.DataFrame) -> pd.DataFrame:
    """The points not dominated on the test set (lower TV(u) and lower tail RMS), for display."""
    ordered = points.sort_values(["test_tv", "test_rms"])
    best = np.minimum.accumulate(ordered["test_rms"].to_numpy())
    keep = np.r_[True, ordered["test_rms"].to_numpy()[1:] < best[:-1]] if len(ordered) else []
    return ordered[keep]


def _budget_words(table: pd.DataFrame) -> str:
    """How many trials per seed and how many seeds, from the table."""
    trials = table[table["kind"] == "trial"]
    per = trials.groupby(["controller", "seed"]).size()
    seeds = trials["seed"].nunique()
    low, high = (int(per.min()), int(per.max())) if len(per) else (0, 0)
    count = f"{low}" if low == high else f"{low}–{high}"
    return (
        f"{count} trials per seed, the same number per searched parameter; "
        f"{seeds} seed{'s' if seeds != 1 else ''}"
    )


def _params_words(params: str) -> str:
    """A point's parameters, three significant digits each."""
    values = json.loads(params) if params else {}
    return ", ".join(f"{key} {format_number(value)}" for key, value in values.items())


def pareto_figure(table: pd.DataFrame) -> EmbeddedFigure:
    """Test-set outcomes of the Pareto points, tail RMS against TV(u), one colour per controller.

    Parameters
    ----------
    table : DataFrame
        ``pareto.parquet`` of ``afsmc-study tune``.

    Returns
    -------
    EmbeddedFigure
        The figure with its caption (the cap, and that the choice was made on validation).
    """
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
        picks = rows[rows["seed_choice"].astype(bool)]
        ax.plot(
            picks["test_tv"],
            picks["test_rms"],
            marker="D",
            markersize=5,
            color=style["color"],
            linestyle="none",
            markeredgecolor="black",
        )
        chosen = rows[rows["chosen"].astype(bool)]
        ax.plot(
            chosen["test_tv"],
            chosen["test_rms"],
            marker="o",
            markersize=11,
            markerfacecolor="none",
            color=style["color"],
            linestyle="none",
        )
    cap = float(table["cap_tv"].iloc[0])
    if np.isfinite(cap):
        ax.axvline(cap, color="grey", linestyle=":", linewidth=1.0)
    ax.set(xscale="log", yscale="log", xlabel="test TV(u) (N)", ylabel="test tail RMS (rad)")
    for marker, size, text, face in (
        ("*", 10, "paper / default gains", "grey"),
        ("D", 5, "each seed's choice (on validation)", "grey"),
        ("o", 9, "chosen for tuned.toml", "none"),
    ):
        ax.plot(
            [],
            [],
            marker=marker,
            markerfacecolor=face,
            color="grey",
            linestyle="none",
            markersize=size,
            label=text,
        )
    ax.legend(fontsize=7, ncol=2, loc="best")
    return embed(
        fig,
        "fig-pareto",
        "Pareto fronts, shown on the held-out test scenarios",
        "Each controller's Pareto points on the training scenarios (the same NSGA-II; "
        f"{_budget_words(table)}), evaluated on the test scenarios (faint dots); the line joins "
        "those not dominated on the test set, for display only; stars: the paper's / "
        "default gains; diamonds: each seed's point chosen on the validation scenarios; "
        "circles: the point chosen for tuned.toml (the median seed on validation). "
        + (
            f"Dotted line: the effort cap, the paper-gain AFSMC's validation TV(u) = "
            f"{format_number(cap)} N (a choice within it on validation may exceed it on test). "
            if np.isfinite(cap)
            else "No effort cap (the paper-gain AFSMC fails a validation run). "
        )
        + "Points with a failed test run are left out.",
    )


def _spread(values: pd.Series) -> str:
    """Median over seeds and [min–max] of the test tail RMS, as text."""
    if not len(values):
        return "–"
    if len(values) == 1:
        return f"{format_number(values.iloc[0])} (1 seed)"
    return (
        f"{format_number(values.median())} [{format_number(values.min())}–"
        f"{format_number(values.max())}]"
    )


def chosen_table(table: pd.DataFrame) -> Table:
    """Per controller: the point chosen on validation, its test outcome, the seed spread.

    Parameters
    ----------
    table : DataFrame
        ``pareto.parquet`` of ``afsmc-study tune``.

    Returns
    -------
    Table
        One row per controller; a controller with no point within the cap says so and has
        no rank or numbers.
    """
    summary = {str(row["controller"]): row for _, row in tuned_summary(table).iterrows()}
    rows: list[list[Cell]] = []
    for label in controller_order(table["controller"]):
        row = summary[label]
        paper = format_number(row["paper_test_rms"])
        if row["status"] != "chosen":
            rows.append([label, (str(row["status"]), ""), "–", "–", "–", "–", paper])
            continue
        picks = table[(table["controller"] == label) & table["seed_choice"].astype(bool)]
        rows.append(
            [
                label,
                (
                    f"seed {int(row['seed'])}, trial {int(row['trial'])}",
                    _params_words(str(row["params"])),
                ),
                f"{format_number(row['validation_rms'])} / {format_number(row['validation_tv'])}",
                f"{format_number(row['test_rms'])} / {format_number(row['test_tv'])}",
                (_spread(picks["test_rms"]), f"{len(picks)} of {int(row['seeds'])} seeds"),
                f"{format_number(row['test_tv_min'])}–{format_number(row['test_tv_max'])}",
                paper,
            ]
        )
    cap = float(table["cap_tv"].iloc[0])
    return Table(
        "table-tuned",
        "The tuned points, chosen on validation, with their test outcomes",
        [
            "controller",
            "chosen point",
            "validation tail RMS (rad) / TV(u) (N)",
            "test tail RMS (rad) / TV(u) (N)",
            "test tail RMS over seeds: median [min–max]",
            "test TV(u) over seeds (N)",
            "paper gains: test tail RMS (rad)",
        ],
        rows,
        note=f"Rule: {RULE}. "
        + (
            f"Cap: {format_number(cap)} N. "
            if np.isfinite(cap)
            else "No cap: the paper-gain AFSMC fails a validation run. "
        )
        + "Over seeds: the per-seed choices of the seeds that have a point within the cap.",
    )


def equal_effort_table(table: pd.DataFrame) -> Table:
    """ "At equal control effort, who tracks best": the validation rule at several caps.

    Parameters
    ----------
    table : DataFrame
        ``pareto.parquet`` of ``afsmc-study tune``.

    Returns
    -------
    Table
        One row per cap (a multiple of the paper-gain AFSMC's validation TV(u)): per
        controller the test tail RMS of its per-seed choices under that cap, median
        [min–max] over seeds, ranked by the median; "none" when no seed has a point.
    """
    reference = float(table["cap_tv"].iloc[0])
    labels = controller_order(table["controller"])
    columns = ["validation TV(u) cap (N)", *labels]
    rows: list[list[Cell]] = []
    if not np.isfinite(reference):
        return Table(
            "table-equal-effort",
            "At equal control effort, who tracks best",
            columns,
            rows,
            note=f"No effort cap ({NO_CAP}).",
        )
    for factor in BUDGET_FACTORS:
        cap = factor * reference
        picks = table[seed_choices(table, cap)]
        values = {label: picks[picks["controller"] == label]["test_rms"] for label in labels}
        median = {k: float(v.median()) if len(v) else np.nan for k, v in values.items()}
        ranked = sorted(labels, key=lambda k: (np.isnan(median[k]), median[k]))
        rank = {label: i + 1 for i, label in enumerate(ranked) if not np.isnan(median[label])}
        cells: list[Cell] = [f"≤ {format_number(cap)} ({factor:g} ×)"]
        cells += [(_spread(values[k]), f"rank {rank[k]}" if k in rank else "none") for k in labels]
        rows.append(cells)
    return Table(
        "table-equal-effort",
        "At equal control effort, who tracks best",
        columns,
        rows,
        note="Under each cap, every (controller, seed) picks by the validation rule (the "
        "lowest validation tail RMS among its Pareto points within the cap on validation, "
        "every validation run holding); cells: the test tail RMS (rad) of those picks, "
        f"median [min–max] over seeds, ranked by the median; none: {NO_POINT}. Caps are "
        "multiples of the paper-gain AFSMC's validation TV(u); nothing here is chosen on "
        "the test set.",
    )


@dataclass(frozen=True)
class PairedCount:
    """A challenger against the reference over the scenarios both ran.

    Attributes
    ----------
    challenger : str
        The challenger's label.
    reference : str
        The reference controller's label.
    pairs : int
        Scenarios both ran (paired on :func:`study.design.scenarios.pair_columns`).
    both_hold : int
        Pairs where both runs held.
    lower_rms : int
        Pairs where both held and the challenger's tail RMS is strictly the lower.
    holds_where_reference_falls : int
        Pairs where the challenger holds and the reference falls.
    falls_where_reference_holds : int
        Pairs where the challenger falls and the reference holds.
    """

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

    Parameters
    ----------
    metrics : DataFrame
        The main study's metrics table (``controller``, ``success``, ``rms_tail`` and the
        scenario columns).
    challenger : str
        The challenger's label.
    reference : str, optional
        The reference controller's label (default ``"afsmc"``).

    Returns
    -------
    PairedCount or None
        The counts; None when either label has no run in ``metrics``.
    """
    if not {challenger, reference} <= set(metrics["controller"]):
        return None
    keys = pair_columns(metrics.columns)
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


def pairing_words(keys: list[str]) -> str:
    """The pairing keys of a table in words: each axis of the scenario once, by its name.

    Parameters
    ----------
    keys : list of str
        Pairing columns (:func:`study.design.scenarios.pair_columns`).

    Returns
    -------
    str
        The keys in their order, each axis's columns named once by the axis
        (:data:`study.design.scenarios.AXIS_COLUMNS`: ``q1_0``, ``q2_0`` → ``initial_angles``),
        ``scenario`` as ``scenario label`` and any other column (a plant's ``me_factor``) by
        its name: ``"scenario label, disturbance, mass, initial_angles and Ts"``.
    """
    axis_of = {column: axis for axis, columns in AXIS_COLUMNS.items() for column in columns}
    names = ["scenario label" if key == "scenario" else axis_of.get(key, key) for key in keys]
    return join_words(list(dict.fromkeys(names)))


def paired_paragraph(
    metrics: pd.DataFrame, challengers: tuple[str, ...] = ("lqr", "fsmc"), reference: str = "afsmc"
) -> str | None:
    """One paragraph stating where each challenger beats the reference, with paired counts.

    Parameters
    ----------
    metrics : DataFrame
        The main study's metrics table (see :func:`beats_reference`).
    challengers : tuple of str, optional
        The challengers' labels (default ``("lqr", "fsmc")``); those without runs are
        skipped.
    reference : str, optional
        The reference controller's label (default ``"afsmc"``).

    Returns
    -------
    str or None
        The paragraph: what the pairs share (:func:`pairing_words` of the table's pairing
        keys), the counts of :func:`beats_reference` per challenger with its own number of
        pairs, then the reference's falls by initial angles; None when no challenger could be
        paired.
    """
    parts = []
    for challenger in challengers:
        count = beats_reference(metrics, challenger, reference)
        if count is None:
            continue
        parts.append(
            f"{challenger} ({count.pairs} {'pair' if count.pairs == 1 else 'pairs'}) has the "
            f"lower tail RMS than {reference} in {count.lower_rms} of the {count.both_hold} "
            f"scenarios both hold, holds in {count.holds_where_reference_falls} scenarios where "
            f"{reference} falls and falls in {count.falls_where_reference_holds} where "
            f"{reference} holds"
        )
    if not parts:
        return None
    shared = pairing_words(pair_columns(metrics.columns))
    text = f"Paired by scenario (the same {shared}): " + "; ".join(parts) + "."
    falls = metrics[(metrics["controller"] == reference) & ~metrics["success"].astype(bool)]
    if len(falls) and {"q1_0", "q2_0"} <= set(falls.columns):
        starts = falls.groupby(["q1_0", "q2_0"]).size().sort_values(ascending=False)
        listed = ", ".join(
            f"({float(q1):g}, {float(q2):g}) ×{int(k)}"
            for (q1, q2), k in zip(starts.index.to_list(), starts.to_list(), strict=True)
        )
        text += f" {reference} falls in {len(falls)} scenarios, by initial angles: {listed}."
    return text


def fairness_section(
    metrics: pd.DataFrame,
    tune: pd.DataFrame | None,
    folder: Path | None,
    *,
    reference: str = "afsmc",
    challengers: tuple[str, ...] = ("lqr", "fsmc"),
) -> Section:
    """The report section "Gains or structure": paired counts, then the tuning's results.

    Parameters
    ----------
    metrics : DataFrame
        The main study's runs (for the paired counts).
    tune : DataFrame or None
        ``pareto.parquet`` of ``afsmc-study tune`` (None: the tuning part is a note).
    folder : Path or None
        Where the tuning results were looked for (named in the note; None: nowhere, no
        tuning folder was given or linked).
    reference : str
        The controller the challengers are paired with (the study's ``[report] reference``).
    challengers : tuple of str
        The controllers paired with ``reference``.

    Returns
    -------
    Section
        Anchor ``fairness``: the paired paragraph (when a challenger pairs), then the tuning's
        paragraph, Pareto figure and tables, or a note when the tuning results are absent or
        predate the validation split.
    """
    section = Section("fairness", "Gains or structure: paired counts and equal-budget tuning")
    text = paired_paragraph(metrics, challengers, reference) if challengers else None
    if text is not None:
        section.add(Paragraph(text))
    if tune is None or tune.empty:
        where = f"at {folder}" if folder is not None else "given or linked (--tune DIR)"
        return section.note(f"No tuning results {where} (afsmc-study tune); no Pareto fronts.")
    missing = [column for column in TUNE_COLUMNS if column not in tune.columns]
    if missing:
        return section.note(
            f"The tuning results at {folder} predate the train / validation / test split "
            f"(no {', '.join(missing)}); rerun afsmc-study tune into a new folder."
        )
    section.add(
        Paragraph(
            f"Equal-budget tuning ({_budget_words(tune)}): the optimiser minimises on the "
            "training scenarios, one point per controller is chosen on the validation "
            "scenarios, and the test scenarios are only reported. " + _status_words(tune)
        )
    )
    return section.add(pareto_figure(tune), chosen_table(tune), equal_effort_table(tune))


def _status_words(tune: pd.DataFrame) -> str:
    """Which controllers have no point within the cap, in one sentence (or nothing)."""
    summary = tuned_summary(tune)
    left = summary[summary["status"] != "chosen"]
    if not len(left):
        return ""
    names = ", ".join(str(label) for label in left["controller"])
    return f"Not ranked ({left['status'].iloc[0]}): {names}."
