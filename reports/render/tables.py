"""Tables of the report: a small table type, number formatting, the comparison tables.

The comparison tables give, per controller, the success rate and the median and
inter-quartile range (IQR, 25th–75th percentile) of each metric over the successful runs
(the tracking and effort metrics of a failed run are NaN by definition, see
:mod:`study.sim.metrics`): overall, and split by each scenario axis that varies.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from reports.data.input_units import squared
from reports.data.result_set import ScenarioAxis
from reports.render.numbers import Notation, column_notation, format_number
from reports.style import controller_order

__all__ = [
    "INPUT_METRICS",
    "METRIC_INFO",
    "Cell",
    "Table",
    "axis_table",
    "comparison_tables",
    "format_number",
    "overall_table",
    "summary_cell",
]

Cell = str | tuple[str, str]
"""A table cell: plain text, or (main line, small second line)."""

METRIC_INFO: dict[str, tuple[str, str]] = {
    "rms_tail": ("tail RMS", "rad"),
    "rms_tail_q1": ("tail RMS q1", "rad"),
    "rms_tail_q2": ("tail RMS q2", "rad"),
    "max_abs_err_tail": ("tail max |e|", "rad"),
    "iae": ("IAE", "rad·s"),
    "ise": ("ISE", "rad²·s"),
    "itae": ("ITAE", "rad·s²"),
    "settling_time": ("settling time", "s"),
    "u_tv": ("TV(u)", "N"),
    "u_energy": ("∫u² dt", "N²·s"),
    "u_peak": ("max |u|", "N"),
    "chatter_hf_share": ("HF power share", "–"),
    "u_hf_power": ("HF power of u", "N²"),
    "u_rate_rms": ("RMS du/dt", "N/s"),
    "theta_drift_final": ("‖θ − θ0‖ final", "–"),
    "w_drift_final": ("‖w − w0‖ final", "–"),
    "t_fail": ("t_fail", "s"),
    "wall_time": ("wall time", "s"),
}
OVERALL_METRICS = ("rms_tail", "rms_tail_q1", "rms_tail_q2", "u_tv", "u_energy", "u_peak")
AXIS_METRICS = ("rms_tail", "u_tv", "u_energy", "u_peak")


@dataclass
class Table:
    """A rendered table.

    Attributes
    ----------
    key : str
        Anchor id (unique in the report).
    title : str
        Caption.
    columns : list of str
        Header cells.
    rows : list of list of Cell
        Body rows, already formatted.
    note : str
        A line under the table (definitions, what was left out).
    group_rows : list of int
        Indices of rows that start a new group (drawn with a rule above).
    in_pdf : bool
        False for a detail table (one row per condition of every axis): the PDF prints one
        line naming it and saying it is in report.html.
    """

    key: str
    title: str
    columns: list[str]
    rows: Sequence[Sequence[Cell]]
    note: str = ""
    group_rows: list[int] = field(default_factory=list)
    in_pdf: bool = True


INPUT_METRICS = ("u_tv", "u_energy", "u_peak", "u_hf_power", "u_rate_rms")
"""Metrics of the control input, in the plant's input unit (N for the pendulum's forces)."""


def metric_header(metric: str, input_unit: str = "N") -> str:
    """Column header 'name (unit)' of a metric; the input metrics in ``input_unit``."""
    name, unit = METRIC_INFO.get(metric, (metric, ""))
    if metric in INPUT_METRICS and input_unit != "N":
        unit = {
            "u_energy": f"{squared(input_unit)}·s",
            "u_hf_power": squared(input_unit),
            "u_rate_rms": f"{input_unit}/s",
        }.get(metric, input_unit)
    return f"{name} ({unit})" if unit and unit != "–" else name


def _quartiles(values: pd.Series) -> tuple[float, float, float] | None:
    """25th, 50th and 75th percentiles of the finite ``values`` (None when there are none)."""
    x = pd.to_numeric(values, errors="coerce").to_numpy(dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return None
    q25, q50, q75 = np.percentile(x, [25, 50, 75])
    return float(q25), float(q50), float(q75)


def summary_cell(values: pd.Series, notation: Notation | None = None) -> Cell:
    """Median, and the IQR on a second line, of the finite ``values`` ("–" when none).

    Parameters
    ----------
    values : Series
        The runs' values of one metric.
    notation : {"plain", "sci"}, optional
        The notation of the cell's column (:func:`reports.render.numbers.column_notation`); by
        default each number's own.

    Returns
    -------
    Cell
    """
    quartiles = _quartiles(values)
    if quartiles is None:
        return "–"
    q25, q50, q75 = (format_number(q, notation=notation) for q in quartiles)
    return q50, f"IQR {q25}–{q75}"


def _notations(groups: Sequence[pd.DataFrame], metrics: Sequence[str]) -> dict[str, Notation]:
    """One notation per metric column, from the quartiles its cells show over ``groups``."""
    notations: dict[str, Notation] = {}
    for metric in metrics:
        shown = []
        for group in groups:
            ok = group[group["success"]] if "success" in group.columns else group
            if metric in ok.columns:
                shown += list(_quartiles(ok[metric]) or ())
        notations[metric] = column_notation(shown)
    return notations


def success_cell(success: pd.Series) -> Cell:
    """'k/n' and the percentage."""
    n, k = len(success), int(success.sum())
    return f"{k}/{n}", f"{100.0 * k / n:.0f} %" if n else "–"


def _rate_columns(df: pd.DataFrame) -> list[str]:
    """The rate columns present: ``success`` (stayed up) and ``tracked`` (and stayed close)."""
    return [column for column in ("success", "tracked") if column in df.columns]


def _row(group: pd.DataFrame, metrics: Sequence[str], notations: dict[str, Notation]) -> list[Cell]:
    ok = group[group["success"]] if "success" in group.columns else group
    cells: list[Cell] = [success_cell(group[column]) for column in _rate_columns(group)]
    for metric in metrics:
        cells.append(summary_cell(ok[metric], notations[metric]) if metric in ok.columns else "–")
    return cells


def overall_table(df: pd.DataFrame, key: str = "table-overall", input_unit: str = "N") -> Table:
    """Per controller over every run: success rate, median and IQR of the main metrics (the
    input metrics in ``input_unit``, the plant's: N for the pendulum's forces).

    Parameters
    ----------
    df : pandas.DataFrame
        A metrics table (a ``controller`` column; the rate and metric columns it has are
        shown).
    key : str, optional
        Anchor id of the table (default ``"table-overall"``).
    input_unit : str, optional
        The plants' input unit (:func:`reports.data.input_units.input_unit`; default
        ``"N"``).

    Returns
    -------
    Table
        One row per controller, in the report's order (:func:`reports.style.controller_order`):
        the rate columns (``success``, ``tracked``) and the median and IQR of each overall
        metric over the successful runs.
    """
    metrics = [m for m in OVERALL_METRICS if m in df.columns]
    groups = {label: df[df["controller"] == label] for label in controller_order(df["controller"])}
    notations = _notations(list(groups.values()), metrics)
    rows = [[label, *_row(group, metrics, notations)] for label, group in groups.items()]
    return Table(
        key,
        "All runs, per controller",
        ["controller", *_rate_columns(df), *(metric_header(m, input_unit) for m in metrics)],
        rows,
        note=_NOTE,
    )


def axis_table(df: pd.DataFrame, axis: ScenarioAxis, input_unit: str = "N") -> Table:
    """Per value of ``axis`` and per controller: success rate, median and IQR of the metrics
    (the input metrics in ``input_unit``).

    Parameters
    ----------
    df : pandas.DataFrame
        An augmented metrics table (:func:`reports.data.result_set.augment`) holding the
        axis's column.
    axis : ScenarioAxis
        The scenario axis to split by.
    input_unit : str, optional
        The plants' input unit (:func:`reports.data.input_units.input_unit`; default
        ``"N"``).

    Returns
    -------
    Table
        Anchor ``table-axis-<key>``: for each value of the axis, one row per controller
        that has runs at it (the value shown on the group's first row; ``group_rows`` lists
        where each group starts).
    """
    metrics = [m for m in AXIS_METRICS if m in df.columns]
    rows: list[list[Cell]] = []
    groups: list[int] = []
    labels = controller_order(df["controller"])
    cells = {
        (value, label): df[(df[axis.column] == value) & (df["controller"] == label)]
        for value in axis.values
        for label in labels
    }
    notations = _notations([runs for runs in cells.values() if not runs.empty], metrics)
    for value in axis.values:
        start = len(rows)
        for label in labels:
            runs = cells[value, label]
            if not runs.empty:
                shown = format_number(value) if len(rows) == start else ""
                rows.append([shown, label, *_row(runs, metrics, notations)])
        if len(rows) > start:
            groups.append(start)
    return Table(
        f"table-axis-{axis.key}",
        f"By {axis.title}",
        [
            axis.title,
            "controller",
            *_rate_columns(df),
            *(metric_header(m, input_unit) for m in metrics),
        ],
        rows,
        note=_NOTE + " Each group pools every other scenario axis.",
        group_rows=groups,
    )


def comparison_tables(
    df: pd.DataFrame, axes: Sequence[ScenarioAxis], input_unit: str = "N"
) -> list[Table]:
    """The overall table and one table per varying scenario axis (the latter in report.html
    only: :attr:`Table.in_pdf`); the input metrics in ``input_unit``.

    Parameters
    ----------
    df : pandas.DataFrame
        An augmented metrics table (:func:`reports.data.result_set.augment`).
    axes : sequence of ScenarioAxis
        The scenario axes that vary (:func:`reports.data.result_set.scenario_axes`).
    input_unit : str, optional
        The plants' input unit (:func:`reports.data.input_units.input_unit`; default
        ``"N"``).

    Returns
    -------
    list of Table
        :func:`overall_table`, then :func:`axis_table` of each axis in order, marked
        HTML-only.
    """
    details = [dataclasses.replace(axis_table(df, axis, input_unit), in_pdf=False) for axis in axes]
    return [overall_table(df, input_unit=input_unit), *details]


_NOTE = (
    "success: runs that ended without a failure / all runs; tracked: successful runs whose "
    "tail error stayed within the metrics' track band (max|e| ≤ 0.05 rad unless the config "
    "sets [metrics] track_band) / all runs. Other columns: median over the "
    "successful runs, IQR = 25th–75th percentile; tail = the metric tail of the study "
    "(see Simulation and reference); tail RMS = "
    "√((RMS e1² + RMS e2²)/2); TV(u) = Σ|Δu|."
)
