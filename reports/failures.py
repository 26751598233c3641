"""Failures: which runs fell, when, and why.

A summary (failed runs per controller and cause, with the earliest and median failure time)
and the list of failed runs with their scenario; the list is capped so that a study where
one controller fails everywhere still gives a readable report (the cap is stated).
"""

from __future__ import annotations

import pandas as pd

from reports.data import ScenarioAxis
from reports.style import controller_order
from reports.tables import Table, format_number

__all__ = ["MAX_LISTED", "failure_list", "failure_summary"]

MAX_LISTED = 40
"""Failed runs listed one by one at most (the summary counts all of them)."""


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


def failure_list(df: pd.DataFrame, axes: list[ScenarioAxis]) -> Table:
    """Every failed run (up to :data:`MAX_LISTED`): controller, scenario, time and message.

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table.
    axes : list of ScenarioAxis
        The varying scenario axes (their values identify the run).

    Returns
    -------
    Table
        Sorted by controller (report order), then by t_fail.
    """
    failed = _failed(df).copy()
    order = {label: i for i, label in enumerate(controller_order(df["controller"]))}
    failed["_order"] = failed["controller"].map(order)
    failed = failed.sort_values(["_order", "t_fail"] if "t_fail" in failed else ["_order"])
    shown = failed.head(MAX_LISTED)
    rows = []
    for _, run in shown.iterrows():
        rows.append(
            [
                str(run["controller"]),
                "; ".join(f"{axis.key} {format_number(run[axis.column])}" for axis in axes),
                format_number(run.get("t_fail")),
                _what(run),
                str(run["run_id"]),
            ]
        )
    legend = "; ".join(f"{axis.key} = {axis.title}" for axis in axes)
    note = f"{len(failed)} failed runs" + (f" (scenario: {legend})" if legend else "")
    if len(failed) > MAX_LISTED:
        note += f"; the first {MAX_LISTED} are listed (the summary above counts every one)"
    return Table(
        "table-failures",
        "Failed runs",
        ["controller", "scenario", "t_fail (s)", "cause (message)", "run_id"],
        rows,
        note=note + ".",
    )
