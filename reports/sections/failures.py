"""Failures: which runs fell, when, and why.

A summary (failed runs per controller and cause, with the earliest and median failure time)
and the list of every failed run with its scenario, grouped by controller and cause (the
report puts the full list in an appendix, after the summary).
"""

from __future__ import annotations

import pandas as pd

from reports.data.result_set import ScenarioAxis
from reports.render.tables import Cell, Table, format_number
from reports.style import controller_order

__all__ = ["failure_list", "failure_summary"]


def _failed(df: pd.DataFrame) -> pd.DataFrame:
    return df[~df["success"]] if "success" in df.columns else df.iloc[0:0]


def failure_summary(
    df: pd.DataFrame,
    key: str = "table-failure-summary",
    title: str = "Failed runs per controller and cause",
    only_failing: bool = False,
) -> Table:
    """Failed / all runs per controller and cause, earliest and median t_fail.

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table.
    key, title : str
        Anchor and caption (the same function serves the main, ROA and ablation results).
    only_failing : bool
        Leave out the controllers without failures (counted in the note instead).

    Returns
    -------
    Table
        One row per (controller, cause); controllers without failures get a row "none"
        unless ``only_failing``.
    """
    failed = _failed(df)
    rows = []
    clean = 0
    for label in controller_order(df["controller"]):
        n = int((df["controller"] == label).sum())
        mine = failed[failed["controller"] == label]
        if mine.empty:
            clean += 1
            if not only_failing:
                rows.append([label, f"0/{n}", "none", "–", "–"])
            continue
        for cause, group in mine.groupby(mine.get("cause", pd.Series("", index=mine.index))):
            t = pd.to_numeric(group["t_fail"], errors="coerce")
            rows.append(
                [
                    label,
                    f"{len(group)}/{n}",
                    str(cause) or "unknown",
                    format_number(t.min()),
                    format_number(t.median()),
                ]
            )
    return Table(
        key,
        title,
        ["controller", "failed / runs", "cause", "earliest t_fail (s)", "median t_fail (s)"],
        rows,
        note=f"{clean} controller(s) without any failure are not listed." if only_failing else "",
    )


def _what(run: pd.Series) -> str:
    cause, message = str(run.get("cause", "") or ""), str(run.get("message", "") or "")
    if not message or (cause and message.startswith(cause)):
        return cause or "unknown"
    return f"{cause}: {message}" if cause else message


def failure_list(df: pd.DataFrame, axes: list[ScenarioAxis], key: str = "table-failures") -> Table:
    """Every failed run, grouped by controller and cause: scenario, time and message.

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table.
    axes : list of ScenarioAxis
        The varying scenario axes (their values identify the run).
    key : str
        Anchor of the table.

    Returns
    -------
    Table
        Sorted by controller (report order), cause, then t_fail; a rule starts each
        (controller, cause) group, whose first row carries the group's count.
    """
    failed = _failed(df).copy()
    order = {label: i for i, label in enumerate(controller_order(df["controller"]))}
    failed["_order"] = failed["controller"].map(order)
    failed["_cause"] = failed.get("cause", pd.Series("", index=failed.index)).fillna("")
    failed = failed.sort_values(
        ["_order", "_cause", "t_fail"] if "t_fail" in failed else ["_order", "_cause"],
        kind="stable",
    )
    rows: list[list[Cell]] = []
    starts: list[int] = []
    counts = failed.groupby(["controller", "_cause"]).size()
    previous = None
    for _, run in failed.iterrows():
        group = (run["controller"], run["_cause"])
        first = group != previous
        if first:
            starts.append(len(rows))
        previous = group
        rows.append(
            [
                (str(run["controller"]), f"{counts[group]} {run['_cause'] or 'unknown'}")
                if first
                else "",
                "; ".join(f"{axis.key} {format_number(run[axis.column])}" for axis in axes),
                format_number(run.get("t_fail")),
                _what(run),
                str(run["run_id"]),
            ]
        )
    legend = "; ".join(f"{axis.key} = {axis.title}" for axis in axes)
    note = f"All {len(failed)} failed runs" + (f" (scenario: {legend})" if legend else "")
    return Table(
        key,
        "Every failed run, by controller and cause",
        ["controller (runs, cause)", "scenario", "t_fail (s)", "cause (message)", "run_id"],
        rows,
        note=note + ".",
        group_rows=starts[1:],
    )
