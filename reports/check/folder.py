"""``afsmc-study check DIR [--thresholds FILE] [--draft FILE]``: thresholds on a results folder.

The bounds are the study's own, ``reports/thresholds/<study>.toml`` with the study named by
the folder's manifest (:mod:`reports.check.threshold_files`), unless ``--thresholds`` names a file.

Every check of the thresholds file (:mod:`reports.check.thresholds`) selects runs, aggregates one
metric and compares it with its bound; the command prints one line per check (name,
measured value, bound, pass / fail) and exits 1 if any check fails, 2 on a bad file. The
command itself is :mod:`afsmc_study.check`; this module holds the functions it calls.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from reports.check.thresholds import (
    Threshold,
    ThresholdError,
    ThresholdFile,
)
from reports.data.result_set import load_result_set

__all__ = [
    "CheckResult",
    "aggregate",
    "evaluate",
    "format_results",
    "run_checks",
    "select_runs",
]


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check: measured value, runs used, pass / fail and why.

    Attributes
    ----------
    threshold : Threshold
        The check.
    measured : float
        The aggregate of the selected runs (of a ratio: the quotient of the two aggregates);
        NaN when too few runs were selected or no finite value was left to aggregate.
    n_runs : int
        Runs selected (of a ratio: the smaller of its two selections).
    passed : bool
        Whether the measured value lies within the bound.
    reason : str
        Why the check failed (``"outside the bound"``, too few runs, no finite value); empty
        when it passed.
    """

    threshold: Threshold
    measured: float
    n_runs: int
    passed: bool
    reason: str = ""


def select_runs(
    df: pd.DataFrame, controllers: Sequence[str], where: dict[str, Any]
) -> pd.DataFrame:
    """Rows of ``df`` run by one of ``controllers`` (all if empty) that match ``where``.

    ``where`` maps a column to a value (equality; numbers compared with a relative
    tolerance of 1e-9), a list (membership) or a ``{min, max}`` table (inclusive range).

    Parameters
    ----------
    df : pandas.DataFrame
        A metrics table (one row per run, a ``controller`` column of labels).
    controllers : sequence of str
        Controller labels; empty: every controller.
    where : dict
        Column → selection, as above (empty: every run).

    Returns
    -------
    pandas.DataFrame
        The matching rows of ``df``, in its order and with its index.

    Raises
    ------
    KeyError
        If ``where`` names a column that ``df`` does not have.
    """
    mask = pd.Series(True, index=df.index)
    if controllers:
        mask &= df["controller"].isin(list(controllers))
    for column, selection in where.items():
        if column not in df.columns:
            raise KeyError(column)
        values = df[column]
        if isinstance(selection, dict):
            numeric = pd.to_numeric(values, errors="coerce")
            if "min" in selection:
                mask &= numeric >= selection["min"]
            if "max" in selection:
                mask &= numeric <= selection["max"]
        else:
            mask &= _matches(values, selection if isinstance(selection, list) else [selection])
    return df[mask]


def _matches(values: pd.Series, wanted: list[Any]) -> pd.Series:
    hit = pd.Series(False, index=values.index)
    for item in wanted:
        if (
            isinstance(item, (int, float))
            and not isinstance(item, bool)
            and pd.api.types.is_numeric_dtype(values)
        ):
            hit |= np.isclose(values.astype(float), float(item), rtol=1e-9, atol=0.0)
        else:
            hit |= values.astype(str) == str(item)
    return hit


_REDUCERS: dict[str, Callable[[np.ndarray], Any]] = {
    "median": np.median,
    "mean": np.mean,
    "min": np.min,
    "max": np.max,
}


def aggregate(values: pd.Series, how: str) -> float:
    """Aggregate ``values``: median / mean / min / max of the finite ones, or the ``rate``.

    ``rate`` is the share of true values (of a boolean column such as ``success``), over all
    the values. NaN when nothing is left to aggregate.

    Parameters
    ----------
    values : pandas.Series
        One metric of the selected runs (missing values count as false for ``rate`` and are
        dropped, with the non-finite ones, otherwise).
    how : {"median", "mean", "min", "max", "rate"}
        The aggregate.

    Returns
    -------
    float
        The aggregate, NaN when there are no values (``rate``) or no finite ones.
    """
    if how == "rate":
        if len(values) == 0:
            return math.nan
        return float(values.fillna(False).astype(bool).mean())
    x = pd.to_numeric(values, errors="coerce").to_numpy(dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan
    return float(_REDUCERS[how](x))


def evaluate(threshold: Threshold, df: pd.DataFrame, file: str = "<thresholds>") -> CheckResult:
    """Evaluate one check on the metrics table ``df``.

    Parameters
    ----------
    threshold : Threshold
        The check.
    df : pandas.DataFrame
        The metrics table of a results folder.
    file : str, optional
        The thresholds file's name in error messages (default ``"<thresholds>"``).

    Returns
    -------
    CheckResult
        The measured value, the runs selected and whether it passed; a check with fewer than
        its ``min_runs`` runs selected, or with no finite value to aggregate, fails.

    Raises
    ------
    ThresholdError
        If the check names a metric or a ``where`` column that the table does not have.
    """
    if threshold.metric not in df.columns:
        raise ThresholdError(
            file,
            threshold.entry,
            "metric",
            threshold.metric,
            f"a column of the metrics table ({', '.join(map(str, df.columns))})",
        )
    try:
        runs = select_runs(df, threshold.controllers, threshold.where)
        other = select_runs(df, threshold.versus, threshold.where) if threshold.versus else None
    except KeyError as exc:
        column = exc.args[0]
        raise ThresholdError(
            file,
            threshold.entry,
            f"where.{column}",
            threshold.where[column],
            "a column of the metrics table",
        ) from None
    n = len(runs) if other is None else min(len(runs), len(other))
    if n < threshold.min_runs:
        return CheckResult(
            threshold,
            math.nan,
            n,
            False,
            f"{n} runs selected, at least {threshold.min_runs} needed",
        )
    if other is not None:
        top = aggregate(runs[threshold.metric], threshold.of)
        bottom = aggregate(other[threshold.metric], threshold.of)
        measured = top / bottom if bottom not in (0.0,) and math.isfinite(bottom) else math.nan
    else:
        measured = aggregate(runs[threshold.metric], threshold.aggregate)
    if math.isnan(measured):
        return CheckResult(threshold, measured, n, False, "no finite value to aggregate")
    passed = (threshold.min is None or measured >= threshold.min) and (
        threshold.max is None or measured <= threshold.max
    )
    return CheckResult(threshold, measured, n, passed, "" if passed else "outside the bound")


def run_checks(results_dir: str | Path, thresholds: ThresholdFile) -> list[CheckResult]:
    """Evaluate every check of ``thresholds`` on the results folder ``results_dir``.

    Parameters
    ----------
    results_dir : str or Path
        A results folder (its ``metrics.parquet`` is read).
    thresholds : ThresholdFile
        The validated checks.

    Returns
    -------
    list of CheckResult
        One per check, in the file's order (:func:`evaluate`).
    """
    table = load_result_set(results_dir).metrics
    return [evaluate(t, table, thresholds.file) for t in thresholds.checks]


def format_results(results: Sequence[CheckResult], study_note: str = "") -> str:
    """A fixed-width table of the results and a one-line summary.

    Columns: check name, measured value, bound, the value measured when the bound was set
    (the file's ``measured`` field), number of runs selected, and pass / FAIL with the reason.

    Parameters
    ----------
    results : sequence of CheckResult
        The evaluated checks, one row each.
    study_note : str, optional
        Text appended as the last line(s), after the summary (default: none).

    Returns
    -------
    str
        The header, one line per result, the summary line (checks, passed, failed) and the
        note, joined by newlines (no trailing newline).
    """
    width = max([len("check")] + [len(r.threshold.name) for r in results])
    header = f"{'check':<{width}}  {'measured':>12}  {'bound':<22}  {'when set':>10}  {'runs':>5}"
    lines = [header + "  result"]
    for r in results:
        value = "nan" if math.isnan(r.measured) else f"{r.measured:.4g}"
        recorded = "–" if r.threshold.measured is None else f"{r.threshold.measured:.4g}"
        verdict = "pass" if r.passed else f"FAIL ({r.reason})"
        lines.append(
            f"{r.threshold.name:<{width}}  {value:>12}  {r.threshold.bound_text():<22}  "
            f"{recorded:>10}  {r.n_runs:>5}  {verdict}"
        )
    failed = sum(not r.passed for r in results)
    lines.append(f"{len(results)} checks: {len(results) - failed} passed, {failed} failed")
    if study_note:
        lines.append(study_note)
    return "\n".join(lines)
