"""Robustness–effort frontiers: each controller family over a sweep of its gain.

A frontier study (``study/configs/frontier.toml``) expands one ``[[controllers]]`` entry per
family into one controller per gain value; the manifest records each controller's family
and swept parameter (:class:`reports.data.manifest.ControllerRecord`). Per gain this module
computes, over the study's scenarios,

* the success rate with its Wilson 95 % interval;
* the median tail RMS and the median effort (peak |u|, TV(u), ∫u² dt), each over the runs
  that succeeded;

and per family the two numbers a verdict needs: the least effort (median TV(u)) at which it
holds every scenario, and its best tracking within the reference controller's effort (the
paper-gain AFSMC's, identified as the frontier point whose parameters equal those the main
study's first controller ran with). The points the main study runs (the paper's and the
bundled gains) are found the same way, by equal parameters, and marked.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from reports.data.input_units import DEFAULT_INPUT_UNIT, effort_labels
from reports.data.manifest import StudyRecord
from reports.render.figures import EmbeddedFigure, embed, new_figure
from reports.render.tables import Table, format_number
from reports.stats.pairing import pairing_key
from reports.stats.statistics import success_rate
from reports.stats.units import signature_units

__all__ = [
    "EFFORT_METRICS",
    "POINT_COLUMNS",
    "FamilySummary",
    "frontier_figures",
    "frontier_points",
    "frontier_sentences",
    "frontier_table",
    "summarise_families",
]

EFFORT_METRICS = effort_labels()
"""The effort measures, each with its axis label; one frontier figure per measure."""
_MEDIANS = ("rms_tail", *EFFORT_METRICS)
POINT_COLUMNS: dict[str, str] = {
    "family": "object",
    "label": "object",
    "name": "object",
    "parameter": "object",
    "value": "float64",
    "value_text": "object",
    "n": "int64",
    "successes": "int64",
    "success_low": "float64",
    "success_high": "float64",
    "units": "int64",
    "default_label": "object",
    **dict.fromkeys(_MEDIANS, "float64"),
    "reference": "bool",
    "held_reference": "bool",
    **dict.fromkeys((f"paired_{metric}" for metric in _MEDIANS), "float64"),
}
"""The columns of :func:`frontier_points`, in order, with their dtypes (those of an empty
table too)."""

_COLOURS = [
    "#1b6ac9",
    "#9467bd",
    "#ff9896",
    "#d62728",
    "#8c564b",
    "#c49c94",
    "#ff7f0e",
    "#2ca02c",
    "#17becf",
    "#7f7f7f",
    "#bcbd22",
    "#e377c2",
]
_MARKERS = ["o", "s", "^", "v", "D", "P", "X", "<", ">", "h", "*", "p"]


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, default=str)


def _default_labels(record: StudyRecord, main: StudyRecord | None) -> dict[str, str]:
    """Frontier label → the label of the main study's controller with equal parameters."""
    if main is None:
        return {}
    wanted = {
        (c.name, _canonical({k: v for k, v in (c.parameters or {}).items() if k != "name"})): (
            c.label
        )
        for c in main.controllers
        if c.parameters is not None
    }
    found = {}
    for c in record.controllers:
        params = {k: v for k, v in (c.parameters or {}).items() if k != "name"}
        key = (c.name, _canonical(params))
        if c.parameters is not None and key in wanted:
            found[c.label] = wanted[key]
    return found


def _unit_range(points: pd.DataFrame) -> str:
    """``"9 to 36 units a point"`` from the points' unit counts."""
    units = pd.to_numeric(points.get("units", pd.Series(dtype=float)), errors="coerce").dropna()
    if units.empty:
        return "units not recorded"
    low, high = int(units.min()), int(units.max())
    return f"{low} units a point" if low == high else f"{low} to {high} units a point"


def frontier_points(
    metrics: pd.DataFrame,
    record: StudyRecord,
    main: StudyRecord | None = None,
    reference: str | None = None,
) -> pd.DataFrame:
    """One row per controller of a frontier study: its family, gain, success and medians.

    Parameters
    ----------
    metrics : DataFrame
        The frontier study's metrics table.
    record : StudyRecord
        Its manifest record (families, swept parameters, parameters as built).
    main : StudyRecord, optional
        The main study's record, to mark the points it runs (``default_label``) and to find
        the reference point (``reference``: the point of its first controller).
    reference : str, optional
        Without a main study: the label of the frontier study's point that is the reference
        (e.g. its config's ``[report] reference``); ignored when ``main`` is given.

    Returns
    -------
    DataFrame
        Columns ``family``, ``label``, ``name``, ``parameter``, ``value`` (the sort key: a
        per-output pair sorts by its first entry), ``value_text`` (as printed), ``n``,
        ``successes``, ``success_low``, ``success_high`` (Wilson 95 % over ``units``, the
        point's independent units, :mod:`reports.stats.units`), ``units``, ``default_label``
        ("" when the main study does not run that point), the medians ``rms_tail``,
        ``u_peak``, ``u_tv``, ``u_energy`` (over successful runs; NaN without one),
        ``reference`` (bool), ``held_reference`` (bool: the point held every scenario the
        reference point held) and ``paired_rms_tail``, ``paired_u_peak``, ``paired_u_tv``,
        ``paired_u_energy`` (its medians over those scenarios; NaN unless
        ``held_reference``): :data:`POINT_COLUMNS`, in that order. Families keep the config's
        order, points the sweep's. No row, but the same columns, when no controller of
        ``record`` has a run in ``metrics``.
    """
    defaults = _default_labels(record, main)
    first = main.controllers[0].label if main is not None and main.controllers else None
    own_reference = reference if main is None else None
    rows = []
    for order, c in enumerate(record.controllers):
        runs = metrics[metrics["controller"] == c.label]
        if runs.empty:
            continue
        parameter = c.swept[0] if c.swept else ""
        raw = c.overrides.get(parameter) if parameter else None
        value, value_text = _swept_value(raw)
        ok = runs[runs["success"].astype(bool)]
        flags = runs["success"].fillna(False).astype(bool)
        outcome = pd.to_numeric(runs["rms_tail"], errors="coerce").to_numpy(dtype=float)
        units = signature_units([outcome], [flags.to_numpy(dtype=bool)])
        proportion = success_rate(flags, units=units)
        row: dict[str, Any] = {
            "family": c.family or c.label,
            "label": c.label,
            "name": c.name,
            "parameter": parameter,
            "value": value,
            "value_text": value_text,
            "order": order,
            "n": proportion.n,
            "successes": proportion.k,
            "success_low": proportion.low,
            "success_high": proportion.high,
            "units": proportion.units,
            "default_label": defaults.get(c.label, ""),
        }
        for metric in _MEDIANS:
            values = ok[metric].to_numpy(dtype=float) if metric in ok else np.array([])
            values = values[np.isfinite(values)]
            row[metric] = float(np.median(values)) if values.size else math.nan
        row["reference"] = (first is not None and row["default_label"] == first) or (
            own_reference is not None and c.label == own_reference
        )
        rows.append(row)
    table = pd.DataFrame(rows)
    if table.empty:
        return _no_points()
    _add_paired(table, metrics, record)
    families = list(dict.fromkeys(table["family"]))
    table["family_order"] = table["family"].map(families.index)
    table = table.sort_values(["family_order", "value", "order"], kind="stable")
    return table[list(POINT_COLUMNS)].reset_index(drop=True)


def _no_points() -> pd.DataFrame:
    """The table of :func:`frontier_points` without a row."""
    return pd.DataFrame({c: pd.Series(dtype=dtype) for c, dtype in POINT_COLUMNS.items()})


def _add_paired(table: pd.DataFrame, metrics: pd.DataFrame, record: StudyRecord) -> None:
    """Columns ``paired_*``: each point's medians over the scenarios the reference point held
    (NaN unless the point held every one of them), and ``held_reference`` (whether it did).

    Medians over each point's own successes compare different sets of scenarios (a point
    that falls in the hard ones looks cheaper); these compare like with like.
    """
    table["held_reference"] = False
    for metric in _MEDIANS:
        table[f"paired_{metric}"] = math.nan
    reference = table[table["reference"]]
    key = pairing_key(metrics, record.axes or None)
    if reference.empty or not key:
        return
    ref_runs = metrics[(metrics["controller"] == reference.iloc[0]["label"]) & metrics["success"]]
    held = set(ref_runs[key].itertuples(index=False, name=None))
    for i, label in table["label"].items():
        runs = metrics[metrics["controller"] == label]
        inside = [cell in held for cell in runs[key].itertuples(index=False, name=None)]
        ok = runs[np.asarray(inside, dtype=bool) & runs["success"].astype(bool).to_numpy()]
        if not held or len(ok) < len(held):
            continue
        table.loc[i, "held_reference"] = True
        for metric in _MEDIANS:
            values = ok[metric].to_numpy(dtype=float)
            table.loc[i, f"paired_{metric}"] = float(np.median(values[np.isfinite(values)]))


@dataclass(frozen=True)
class FamilySummary:
    """What one family's frontier says.

    Attributes
    ----------
    family : str
        The family.
    parameter : str
        Its swept parameter ("" when the family sweeps none).
    values : tuple of float
        The swept values, in order (a per-output pair by its first entry).
    holds_all : pandas.Series or None
        The point of least median TV(u) among those that hold every scenario (None: none does).
    within_reference : pandas.Series or None
        Paired on the scenarios the reference point held: among the points that hold every
        one of them with median TV(u) and median peak |u| over them at most the reference's,
        the one of lowest median tail RMS over them (None: none qualifies, or there is no
        reference point).
    value_texts : tuple of str
        The swept values as the table prints them (empty: formatted from ``values``).
    """

    family: str
    parameter: str
    values: tuple[float, ...]
    holds_all: pd.Series | None
    within_reference: pd.Series | None
    value_texts: tuple[str, ...] = ()


def summarise_families(points: pd.DataFrame) -> list[FamilySummary]:
    """The :class:`FamilySummary` of every family of :func:`frontier_points`.

    Parameters
    ----------
    points : DataFrame
        The table of :func:`frontier_points` (one row per point; its ``reference`` row, when
        there is one, is the reference point).

    Returns
    -------
    list of FamilySummary
        One summary per family, in the order the families first appear in ``points``.
    """
    reference = points[points["reference"]] if "reference" in points else points.iloc[:0]
    ref = reference.iloc[0] if len(reference) else None
    summaries = []
    for family, group in points.groupby("family", sort=False):
        every = group[group["successes"] == group["n"]]
        holds = every.sort_values(["u_tv", "value"]).iloc[0] if len(every) else None
        within = None
        if ref is not None:
            ok = group[
                group["held_reference"].astype(bool)
                & (group["paired_u_tv"] <= ref["paired_u_tv"])
                & (group["paired_u_peak"] <= ref["paired_u_peak"])
            ]
            if len(ok):
                within = ok.sort_values(["paired_rms_tail", "value"]).iloc[0]
        summaries.append(
            FamilySummary(
                str(family),
                str(group["parameter"].iloc[0]),
                tuple(float(v) for v in group["value"]),
                holds,
                within,
                tuple(str(v) for v in group.get("value_text", pd.Series(dtype=str))),
            )
        )
    return summaries


def _swept_value(raw: Any) -> tuple[float, str]:
    """A point's swept value as (sort key, text): a number is itself; a per-output pair such as
    the arm's ``f_max = [80, 190]`` sorts by its first entry and reads ``(80, 190)``."""
    if isinstance(raw, (int, float)) and not isinstance(raw, bool):
        return float(raw), format_number(float(raw))
    if (
        isinstance(raw, (list, tuple))
        and raw
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in raw)
    ):
        return float(raw[0]), f"({', '.join(format_number(float(v)) for v in raw)})"
    return 0.0, ""


def _point_text(point: pd.Series, parameter: str) -> str:
    if not parameter:
        return str(point["label"])
    text = point.get("value_text", "")
    return f"{parameter} = {text or format_number(point['value'])}"


def frontier_table(
    points: pd.DataFrame, input_unit: str = DEFAULT_INPUT_UNIT, key: str = "table-frontier"
) -> Table:
    """Per family: the least effort that holds every scenario, and the best tracking within
    the reference point's effort (the effort in ``input_unit``, the plants'; ``key``: the
    table's anchor, unique in a report that draws two frontiers).

    Parameters
    ----------
    points : DataFrame
        The table of :func:`frontier_points`.
    input_unit : str, optional
        The plants' input unit, used in the effort column labels and the note (default
        :data:`reports.data.input_units.DEFAULT_INPUT_UNIT`, ``"N"``).
    key : str, optional
        The table's anchor (default ``"table-frontier"``).

    Returns
    -------
    Table
        One row per family: its swept values, the point of least median TV(u) that holds
        every scenario with its medians (``none (at most k/n)`` when no point does), and the
        best tracker within the reference's effort with its successes and paired tail RMS; no
        row when ``points`` is empty.
    """
    effort = effort_labels(input_unit)
    if points.empty:
        points = _no_points()
    summaries = summarise_families(points)
    n = int(points["n"].max()) if len(points) else 0
    ref = points[points["reference"]]
    rows = []
    for s in summaries:
        swept = (
            f"{s.parameter} ∈ {{{', '.join(s.value_texts or map(format_number, s.values))}}}"
            if s.parameter
            else "–"
        )
        row = [s.family, swept]
        if s.holds_all is not None:
            h = s.holds_all
            row += [
                _point_text(h, s.parameter),
                format_number(h["rms_tail"]),
                format_number(h["u_peak"]),
                format_number(h["u_tv"]),
                format_number(h["u_energy"]),
            ]
        else:
            best = points[points["family"] == s.family]["successes"].max()
            row += [f"none (at most {int(best)}/{n})", "–", "–", "–", "–"]
        if s.within_reference is not None:
            w = s.within_reference
            row += [
                _point_text(w, s.parameter),
                f"{int(w['successes'])}/{int(w['n'])}",
                format_number(w["paired_rms_tail"]),
            ]
        else:
            row += ["none" if len(ref) else "no reference", "–", "–"]
        rows.append(row)
    reference_text = (
        f"the reference point {ref.iloc[0]['label']} over the "
        f"{int(ref.iloc[0]['successes'])} scenarios it held (median TV(u) "
        f"{format_number(ref.iloc[0]['paired_u_tv'])} {input_unit}, median peak |u| "
        f"{format_number(ref.iloc[0]['paired_u_peak'])} {input_unit}, tail RMS "
        f"{format_number(ref.iloc[0]['paired_rms_tail'])} rad)"
        if len(ref)
        else "no reference point (the main study's first controller is not on a frontier)"
    )
    return Table(
        key,
        f"Least effort that holds all {n} scenarios, and the best tracking within the "
        "reference's effort",
        [
            "family",
            "swept",
            "holds all at",
            "tail RMS (rad)",
            effort["u_peak"],
            effort["u_tv"],
            effort["u_energy"],
            "best within reference effort",
            "held",
            "its tail RMS there (rad)",
        ],
        rows,
        note=(
            "'Holds all at': of the points that hold every scenario, the one of least median "
            "TV(u); its medians are over all scenarios. 'Best within reference effort', paired "
            "on the scenarios the reference held: of the points that hold every one of them "
            "and whose median TV(u) and median peak |u| over them are at most those of "
            f"{reference_text}, the one of least median tail RMS over them."
        ),
    )


def frontier_sentences(points: pd.DataFrame, input_unit: str = DEFAULT_INPUT_UNIT) -> list[str]:
    """Generated sentences: who holds everything at what effort (in ``input_unit``), who
    tracks best within the reference's effort, and where the reference's own family stands.

    Parameters
    ----------
    points : DataFrame
        The table of :func:`frontier_points`.
    input_unit : str, optional
        The plants' input unit the effort figures are given in (default
        :data:`reports.data.input_units.DEFAULT_INPUT_UNIT`, ``"N"``).

    Returns
    -------
    list of str
        The sentences, in that order; empty when ``points`` is empty. The last two are left
        out when there is no reference point.
    """
    if points.empty:
        return []
    n = int(points["n"].max())
    summaries = summarise_families(points)
    ref_rows = points[points["reference"]]
    sentences = []
    holding = [s for s in summaries if s.holds_all is not None]
    holding.sort(key=lambda s: float(s.holds_all["u_tv"]) if s.holds_all is not None else 0)
    if holding:
        parts = [
            f"{s.family} from {_point_text(s.holds_all, s.parameter)} (median TV(u) "
            f"{format_number(s.holds_all['u_tv'])} {input_unit}, peak |u| "
            f"{format_number(s.holds_all['u_peak'])} {input_unit}, tail RMS "
            f"{format_number(s.holds_all['rms_tail'])} rad)"
            for s in holding
            if s.holds_all is not None
        ]
        sentences.append(f"Holding all {n} scenarios, by least effort: " + "; ".join(parts) + ".")
    never = [s.family for s in summaries if s.holds_all is None]
    if never:
        sentences.append(f"At no swept gain holding all {n}: {', '.join(never)}.")
    if len(ref_rows):
        ref = ref_rows.iloc[0]
        within = [s for s in summaries if s.within_reference is not None]
        within.sort(
            key=lambda s: (
                float(s.within_reference["paired_rms_tail"])
                if s.within_reference is not None
                else 0
            )
        )
        if within:
            best = within[0]
            w = best.within_reference
            assert w is not None
            ratio = float(w["paired_rms_tail"]) / float(ref["paired_rms_tail"])
            sentences.append(
                f"Within the effort of {ref['label']}, paired on the "
                f"{int(ref['successes'])} of {n} scenarios it held (median TV(u) "
                f"{format_number(ref['paired_u_tv'])} {input_unit}, peak |u| "
                f"{format_number(ref['paired_u_peak'])} {input_unit} there), the best tracker is "
                f"{best.family} at {_point_text(w, best.parameter)}: median tail RMS "
                f"{format_number(w['paired_rms_tail'])} rad against "
                f"{format_number(ref['paired_rms_tail'])} ({format_number(ratio)}×), and it "
                f"holds {int(w['successes'])} of all {n}."
            )
        own = next((s for s in summaries if s.family == ref["family"]), None)
        if own is not None and own.holds_all is not None:
            h = own.holds_all
            sentences.append(
                f"{ref['family']} itself holds all {n} from "
                f"{_point_text(h, own.parameter)}, at median TV(u) "
                f"{format_number(h['u_tv'])} {input_unit} and peak |u| "
                f"{format_number(h['u_peak'])} {input_unit}."
            )
    return sentences


def frontier_figures(
    points: pd.DataFrame, input_unit: str = DEFAULT_INPUT_UNIT, prefix: str = "fig-frontier"
) -> list[EmbeddedFigure]:
    """One figure per effort measure (in ``input_unit``, the plants'): success rate and tail
    RMS against it, a line a family; the figures' anchors are ``prefix``-``metric``.

    Parameters
    ----------
    points : DataFrame
        The table of :func:`frontier_points`.
    input_unit : str, optional
        The plants' input unit, used in the axis labels (default
        :data:`reports.data.input_units.DEFAULT_INPUT_UNIT`, ``"N"``).
    prefix : str, optional
        Start of each figure's anchor, followed by ``-`` and the effort metric (default
        ``"fig-frontier"``).

    Returns
    -------
    list of EmbeddedFigure
        One figure per measure of
        :func:`reports.data.input_units.effort_labels` (peak |u|, TV(u), ∫u² dt); none when
        ``points`` is empty.
    """
    if points.empty:
        return []
    figures = []
    n = int(points["n"].max())
    families = list(dict.fromkeys(points["family"]))
    ref = points[points["reference"]]
    for metric, axis_label in effort_labels(input_unit).items():
        fig = new_figure(3.9)
        left, right = fig.subplots(1, 2)
        for i, family in enumerate(families):
            group = points[points["family"] == family]
            style = {
                "color": _COLOURS[i % len(_COLOURS)],
                "marker": _MARKERS[i % len(_MARKERS)],
                "markersize": 4,
                "linewidth": 1.1,
            }
            x = group[metric].to_numpy(dtype=float)
            rate = group["successes"].to_numpy(dtype=float) / group["n"].to_numpy(dtype=float)
            low = rate - group["success_low"].to_numpy(dtype=float)
            high = group["success_high"].to_numpy(dtype=float) - rate
            left.errorbar(x, 100 * rate, yerr=100 * np.vstack([low, high]), capsize=2, **style)
            right.plot(x, group["rms_tail"].to_numpy(dtype=float), label=family, **style)
            marked = group[group["default_label"] != ""]
            for ax, y in (
                (left, 100 * marked["successes"] / marked["n"]),
                (right, marked["rms_tail"]),
            ):
                ax.plot(
                    marked[metric],
                    y,
                    linestyle="none",
                    marker="o",
                    markersize=9,
                    markerfacecolor="none",
                    markeredgecolor="black",
                    markeredgewidth=0.9,
                )
        if len(ref):
            for ax in (left, right):
                ax.axvline(float(ref.iloc[0][metric]), color="grey", linestyle=":", linewidth=1)
        left.set(xscale="log", xlabel=axis_label, ylabel=f"scenarios held (% of {n})")
        right.set(xscale="log", yscale="log", xlabel=axis_label, ylabel="median tail RMS (rad)")
        handles, labels = right.get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=6.5)
        figures.append(
            embed(
                fig,
                f"{prefix}-{metric}",
                f"Robustness and tracking against {axis_label.split(' (')[0]}, one line a family",
                f"Each point is one gain of a family's sweep over the {n} scenarios: left, the "
                "share held (Wilson 95 % intervals over each point's independent units, "
                f"{_unit_range(points)}); right, the median tail RMS of the runs "
                f"that held, both against the median {axis_label.split(' (')[0]} of those "
                "runs. Black rings: the points the main study runs (the paper's and the "
                "bundled gains)"
                + (
                    f"; dotted line: the reference point {ref.iloc[0]['label']}."
                    if len(ref)
                    else "."
                ),
            )
        )
    return figures
