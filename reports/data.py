"""A results folder as the report sees it: the metrics table, the manifest, the time series.

The study engine writes ``metrics.parquet`` (one row per run), ``timeseries/<run_id>.parquet``
and ``manifest.json``; :func:`load_result_set` reads them through :mod:`study.store`. The
scenario's column names are read defensively: :func:`scenario_axes` derives the axes
(disturbance, mass factor, initial angle, …) from whichever known columns exist, so that the
report works on any study the engine can run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from reports.style import controller_order
from study.errors import UsageError
from study.store import load_results, load_timeseries

__all__ = [
    "MASS_AXIS",
    "Q0_AXIS",
    "ResultSet",
    "ScenarioAxis",
    "load_result_set",
    "nominal_run_ids",
    "scenario_axes",
]

MASS_AXIS = "_mass_factor"
Q0_AXIS = "_initial_angle"
_MASS_COLUMNS = ("m0_factor", "m1_factor", "l_factor", "mass_factor", "m0", "m1", "l")
_SIMPLE_AXES = (
    ("disturbance", "disturbance", ("disturbance", "disturbance_label", "disturbance_kind")),
    ("scenario", "scenario group", ("scenario",)),
    ("Ts", "sample time Ts (s)", ("Ts", "ts", "sample_time")),
    ("noise", "angle noise σ_q (rad)", ("noise_q", "noise")),
    ("noise_rate", "rate noise σ_q̇ (rad/s)", ("noise_qdot",)),
    ("u_max", "saturation u_max (N)", ("u_max", "saturation")),
)


@dataclass(frozen=True)
class ScenarioAxis:
    """One axis of the scenario matrix present in a metrics table.

    Attributes
    ----------
    key : str
        Short name (``disturbance``, ``mass``, ``q0``, ``Ts``, ``noise``, ``u_max``).
    title : str
        Human-readable name with unit.
    column : str
        Column of the (augmented) metrics table holding the axis value.
    values : list
        Distinct values in display order.
    """

    key: str
    title: str
    column: str
    values: list[Any]


@dataclass
class ResultSet:
    """A loaded results folder.

    Attributes
    ----------
    path : Path
        The folder.
    metrics : DataFrame
        One row per run, with the derived columns ``rms_tail`` and the axis columns added.
    manifest : dict
        The manifest (empty when the folder has none).
    """

    path: Path
    metrics: pd.DataFrame
    manifest: dict[str, Any] = field(default_factory=dict)

    @property
    def controllers(self) -> list[str]:
        """Controller labels in report order."""
        return controller_order(self.metrics["controller"])

    def timeseries(self, run_id: str) -> pd.DataFrame | None:
        """The stored time series of ``run_id`` (None when it was not stored)."""
        try:
            return load_timeseries(self.path, run_id)
        except FileNotFoundError:
            return None


def load_result_set(path: str | Path) -> ResultSet:
    """Read a results folder written by the study engine.

    Parameters
    ----------
    path : str or Path
        Folder holding ``metrics.parquet`` (and usually ``manifest.json``, ``timeseries/``).

    Returns
    -------
    ResultSet

    Raises
    ------
    FileNotFoundError
        If the folder or its ``metrics.parquet`` does not exist.
    UsageError
        If the table has no ``controller`` column.
    """
    path = Path(path)
    if not (path / "metrics.parquet").is_file():
        raise FileNotFoundError(f"{path}: no metrics.parquet (is this a results folder?)")
    metrics, manifest = load_results(path)
    if "controller" not in metrics.columns:
        raise UsageError(
            f"{path / 'metrics.parquet'}: no 'controller' column, expected a study's metrics table"
        )
    return ResultSet(path=path, metrics=augment(metrics), manifest=dict(manifest or {}))


def augment(metrics: pd.DataFrame) -> pd.DataFrame:
    """Return a copy with derived columns: ``rms_tail``, the mass and initial-angle axes.

    ``rms_tail`` = √((rms_tail_q1² + rms_tail_q2²) / 2), the tail RMS over both angles (rad).
    """
    df = metrics.copy()
    df["controller"] = df["controller"].astype(str)
    if "run_id" not in df.columns:
        df["run_id"] = [f"row{i}" for i in range(len(df))]
    df["run_id"] = df["run_id"].astype(str)
    if "success" in df.columns:
        df["success"] = df["success"].fillna(False).astype(bool)
    if {"rms_tail_q1", "rms_tail_q2"} <= set(df.columns) and "rms_tail" not in df.columns:
        df["rms_tail"] = np.sqrt((df["rms_tail_q1"] ** 2 + df["rms_tail_q2"] ** 2) / 2)
    mass = [c for c in _MASS_COLUMNS if c in df.columns and df[c].nunique(dropna=True) > 1]
    if len(mass) == 1:
        df[MASS_AXIS] = df[mass[0]].astype(float)
    elif mass:
        df[MASS_AXIS] = [
            ", ".join(
                f"{c.removesuffix('_factor')}×{_fmt(v)}" for c, v in zip(mass, row, strict=True)
            )
            for row in df[mass].itertuples(index=False)
        ]
    if {"q1_0", "q2_0"} <= set(df.columns):
        df[Q0_AXIS] = [
            f"({_fmt(a)}, {_fmt(b)})" for a, b in zip(df["q1_0"], df["q2_0"], strict=True)
        ]
    return df


def _fmt(value: Any) -> str:
    if isinstance(value, float) and value.is_integer():
        return f"{value:.1f}"
    return f"{value:g}" if isinstance(value, (int, float)) else str(value)


def scenario_axes(df: pd.DataFrame) -> list[ScenarioAxis]:
    """The scenario axes that vary in ``df`` (an :func:`augment` ed metrics table).

    Returns
    -------
    list of ScenarioAxis
        Disturbance, mass factor, initial angle, scenario group, sample time, noise,
        saturation — those present with more than one distinct value, in that order. An axis
        that splits the runs exactly as an earlier one does (e.g. the sample time of the one
        explicit scenario that also has noise and saturation) is left out.
    """
    axes: list[ScenarioAxis] = []
    candidates = [_simple_axis(df, *_SIMPLE_AXES[0])]
    if MASS_AXIS in df.columns:
        varying = [c for c in _MASS_COLUMNS if c in df.columns and df[c].nunique(dropna=True) > 1]
        title = (
            f"{varying[0].removesuffix('_factor')} factor" if len(varying) == 1 else "mass factor"
        )
        candidates.append(("mass", title, MASS_AXIS))
    if Q0_AXIS in df.columns:
        candidates.append(("q0", "initial angle (q1_0, q2_0) (rad)", Q0_AXIS))
    candidates += [_simple_axis(df, *spec) for spec in _SIMPLE_AXES[1:]]
    partitions: list[pd.Series] = []
    for key, title, column in filter(None, candidates):
        values = df[column].dropna().unique().tolist()
        if len(values) < 2:
            continue
        codes = pd.Series(pd.factorize(df[column].astype(str))[0], index=df.index)
        if any(codes.equals(seen) for seen in partitions):
            continue
        partitions.append(codes)
        axes.append(ScenarioAxis(key, title, column, _sorted(values)))
    return axes


def _simple_axis(
    df: pd.DataFrame, key: str, title: str, names: tuple[str, ...]
) -> tuple[str, str, str] | None:
    column = next((c for c in names if c in df.columns and df[c].nunique(dropna=True) > 1), None)
    return None if column is None else (key, title, column)


def _sorted(values: list[Any]) -> list[Any]:
    try:
        return sorted(values)
    except TypeError:
        return sorted(values, key=str)


def nominal_run_ids(df: pd.DataFrame) -> dict[str, str]:
    """The run of the nominal scenario for each controller.

    The rows flagged by the engine's ``nominal`` column; without it, the rows with no
    disturbance, every mass / length factor 1 and q(0) = (0.2, 0.2) rad. Among several
    matches (e.g. a noise or sample-time axis), the one without noise, without saturation
    and with the smallest Ts.

    Returns
    -------
    dict
        Controller label → run_id (controllers without a nominal run are left out).
    """
    if "nominal" in df.columns and df["nominal"].fillna(False).astype(bool).any():
        mask = df["nominal"].fillna(False).astype(bool)
    else:
        mask = pd.Series(True, index=df.index)
        if "disturbance" in df.columns:
            names = df["disturbance"].astype(str).str.lower()
            mask &= names.isin(["none", "", "nan", "0", "no disturbance"])
        for column in ("m0_factor", "m1_factor", "l_factor", "mass_factor"):
            if column in df.columns:
                mask &= np.isclose(df[column].astype(float), 1.0)
        for column in ("q1_0", "q2_0"):
            if column in df.columns:
                mask &= np.isclose(df[column].astype(float), 0.2)
    chosen: dict[str, str] = {}
    for label, group in df[mask].groupby("controller", sort=False):
        best = _preference(group).idxmin()
        chosen[str(label)] = str(group.at[best, "run_id"])
    return {label: chosen[label] for label in controller_order(chosen)}


def _preference(group: pd.DataFrame) -> pd.Series:
    score = pd.Series(0.0, index=group.index)
    for column in ("noise", "noise_q", "noise_qdot"):
        if column in group.columns and pd.api.types.is_numeric_dtype(group[column]):
            score += 10.0 * (group[column].fillna(0) > 0)
    if "u_max" in group.columns and pd.api.types.is_numeric_dtype(group["u_max"]):
        score += 10.0 * np.isfinite(group["u_max"].astype(float))
    if "Ts" in group.columns:
        ts = group["Ts"].astype(float)
        score += ts.rank(method="first") / (len(ts) + 1)
    return score


def is_number(value: Any) -> bool:
    """True for a finite real number (not bool)."""
    return (
        isinstance(value, (int, float, np.floating, np.integer))
        and not isinstance(value, bool)
        and math.isfinite(float(value))
    )
