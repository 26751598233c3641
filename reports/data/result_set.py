"""A results folder as the report sees it: the metrics table, the manifest, the time series.

The study engine writes ``metrics.parquet`` (one row per run), ``timeseries/`` (each run's series,
packed by chunk) and ``manifest.json``; :func:`load_result_set` reads them through
:mod:`study.store.folder` (the table verified against the manifest's record of it,
:mod:`study.store.metrics_table`). What ran —
each controller's parameters, each scenario axis and the columns holding it, the simulation settings
— is read from the manifest by :func:`reports.data.manifest.read_record` (:attr:`ResultSet.record`);
:func:`scenario_axes` presents the axes that vary in the table. Metrics, ``rms_tail`` included, are
the stored columns (:mod:`study.sim.metrics`); nothing is derived here but the display columns of
multi-column axes (mass factors, initial angle).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from reports.data.manifest import AxisRecord, StudyRecord, read_record
from reports.style import controller_order
from study.errors import UsageError
from study.store.reading import load_results, load_timeseries

__all__ = [
    "MASS_AXIS",
    "PYTHON_STR",
    "Q0_AXIS",
    "ResultSet",
    "ScenarioAxis",
    "augment",
    "load_result_set",
    "nominal_run_ids",
    "python_strings",
    "scenario_axes",
]

MASS_AXIS = "_mass_factor"
Q0_AXIS = "_initial_angle"
# (key, title, axis of the manifest, component): the one-column axes the report presents
_SIMPLE_AXES = (
    ("scenario", "scenario group", "scenario", 0),
    ("Ts", "sample time Ts (s)", "Ts", 0),
    ("noise", "angle noise σ_q (rad)", "measurement_noise", 0),
    ("noise_rate", "rate noise σ_q̇ (rad/s)", "measurement_noise", 1),
    ("u_max", "saturation u_max (N)", "u_max", 0),
    ("friction", "joint friction", "friction", 0),
    ("actuator", "actuator", "actuator", 0),
    ("sensor", "sensor", "sensor", 0),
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
        One row per run, with the display columns of the mass and initial-angle axes added.
    manifest : dict
        The manifest (empty when the folder has none).
    """

    path: Path
    metrics: pd.DataFrame
    manifest: dict[str, Any] = field(default_factory=dict)

    @functools.cached_property
    def record(self) -> StudyRecord:
        """What ran, from the manifest (:func:`reports.data.manifest.read_record`).

        Raises
        ------
        OlderResultsError
            If the manifest predates the record (the folder and the missing entries named).
        """
        return read_record(self.manifest, self.path)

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
        If the table has no ``controller`` column; if it cannot be verified against the
        manifest or fails to (:class:`study.store.metrics_table.DamagedTableError`); if a file of
        the folder exceeds its limit (:class:`study.store.folder_limits.FolderLimitError`).
    """
    path = Path(path)
    if not (path / "metrics.parquet").is_file():
        raise FileNotFoundError(f"{path}: no metrics.parquet (is this a results folder?)")
    metrics, manifest = load_results(path)
    for column in ("controller", "rms_tail"):
        if column not in metrics.columns:
            raise UsageError(
                f"{path / 'metrics.parquet'}: no {column!r} column, expected a study's metrics "
                "table (a folder written by an older afsmc-study: run the study into it again)"
            )
    manifest = dict(manifest or {})
    axes = manifest.get("axes")
    columns = (
        {str(k): tuple(v.get("columns", ())) for k, v in axes.items()}
        if isinstance(axes, Mapping)
        else {}
    )
    return ResultSet(path=path, metrics=augment(metrics, columns), manifest=manifest)


def augment(
    metrics: pd.DataFrame, axis_columns: Mapping[str, Sequence[str]] | None = None
) -> pd.DataFrame:
    """Return a copy with display columns for the mass and initial-angle axes.

    Parameters
    ----------
    metrics : DataFrame
        The metrics table.
    axis_columns : mapping, optional
        Axis → its columns (the manifest's ``axes``; :data:`study.design.scenarios.AXIS_COLUMNS`
        for a table the current engine wrote). Without it no display column is added.

    Returns
    -------
    DataFrame
        With :data:`MASS_AXIS` (the varying mass factors: a number when one varies, else a
        label such as ``m0×1.5, m1×2.0``) and :data:`Q0_AXIS` (``(q1_0, q2_0)``).
    """
    axis_columns = axis_columns or {}
    df = metrics.copy()
    df["controller"] = df["controller"].astype(str)
    if "run_id" not in df.columns:
        df["run_id"] = [f"row{i}" for i in range(len(df))]
    df["run_id"] = df["run_id"].astype(str)
    if "success" in df.columns:
        df["success"] = df["success"].fillna(False).astype(bool)
    mass = _varying(df, axis_columns.get("mass", ()))
    if len(mass) == 1:
        df[MASS_AXIS] = df[mass[0]].astype(float)
    elif mass:
        df[MASS_AXIS] = [
            ", ".join(
                f"{c.removesuffix('_factor')}×{_fmt(v)}" for c, v in zip(mass, row, strict=True)
            )
            for row in df[mass].itertuples(index=False)
        ]
    angles = [c for c in axis_columns.get("initial_angles", ()) if c in df.columns]
    if len(angles) == 2:
        a, b = angles
        df[Q0_AXIS] = [f"({_fmt(x)}, {_fmt(y)})" for x, y in zip(df[a], df[b], strict=True)]
    return python_strings(df)


PYTHON_STR = pd.StringDtype("python", na_value=np.nan)
"""The ``str`` dtype with its values in a NumPy object array instead of an Arrow array: the same
values and semantics (missing values are NaN), but selecting rows of a table (``df[mask]``, the
report's most frequent operation) takes each column with NumPy instead of one Arrow call per
column, about twice as fast on the study tables."""


def python_strings(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with every Arrow-backed ``str`` column held as :data:`PYTHON_STR` (in place).

    Parameters
    ----------
    df : DataFrame
        A table (the report's own copy: its columns are replaced).

    Returns
    -------
    DataFrame
        ``df``; equal to what it was (:meth:`pandas.DataFrame.equals`), column by column.
    """
    for name in df.columns:
        dtype = df[name].dtype
        if isinstance(dtype, pd.StringDtype) and dtype.storage == "pyarrow":
            df[name] = df[name].astype(PYTHON_STR)
    return df


def _varying(df: pd.DataFrame, columns: Sequence[str]) -> list[str]:
    return [c for c in columns if c in df.columns and df[c].nunique(dropna=True) > 1]


def _fmt(value: Any) -> str:
    if isinstance(value, float) and value.is_integer():
        return f"{value:.1f}"
    return f"{value:g}" if isinstance(value, (int, float)) else str(value)


def scenario_axes(df: pd.DataFrame, axes: Mapping[str, AxisRecord]) -> list[ScenarioAxis]:
    """The scenario axes that vary in ``df`` (an :func:`augment` ed metrics table).

    Parameters
    ----------
    df : DataFrame
        The metrics table.
    axes : mapping
        The study's axes as the manifest records them (:attr:`StudyRecord.axes`): which
        columns hold each axis.

    Returns
    -------
    list of ScenarioAxis
        Disturbance, mass factor, initial angle, scenario group, sample time, noise,
        saturation, joint friction, actuator, sensor — those present with more than one
        distinct value, in that order. An axis that splits the runs exactly as an earlier one
        does (e.g. the sample time of the one explicit scenario that also has noise and
        saturation) is left out.
    """

    def column(axis: str, component: int) -> str | None:
        record = axes.get(axis)
        if record is None or len(record.columns) <= component:
            return None
        name = record.columns[component]
        return name if name in df.columns else None

    candidates: list[tuple[str, str, str]] = []
    disturbance = column("disturbance", 0)
    if disturbance is not None:
        candidates.append(("disturbance", "disturbance", disturbance))
    if MASS_AXIS in df.columns:
        varying = _varying(df, axes["mass"].columns if "mass" in axes else ())
        title = (
            f"{varying[0].removesuffix('_factor')} factor" if len(varying) == 1 else "mass factor"
        )
        candidates.append(("mass", title, MASS_AXIS))
    if Q0_AXIS in df.columns:
        candidates.append(("q0", "initial angle (q1_0, q2_0) (rad)", Q0_AXIS))
    for key, title, axis, component in _SIMPLE_AXES:
        name = column(axis, component)
        if name is not None:
            candidates.append((key, title, name))
    found: list[ScenarioAxis] = []
    partitions: list[pd.Series] = []
    for key, title, name in candidates:
        values = df[name].dropna().unique().tolist()
        if len(values) < 2:
            continue
        codes = pd.Series(pd.factorize(df[name].astype(str))[0], index=df.index)
        if any(codes.equals(seen) for seen in partitions):
            continue
        partitions.append(codes)
        found.append(ScenarioAxis(key, title, name, _sorted(values)))
    return found


def _sorted(values: list[Any]) -> list[Any]:
    try:
        return sorted(values)
    except TypeError:
        return sorted(values, key=str)


def nominal_run_ids(df: pd.DataFrame) -> dict[str, str]:
    """The run of the nominal scenario for each controller.

    The rows the engine flagged in its ``nominal`` column (no disturbance, every factor 1,
    q(0) = (0.2, 0.2) rad, no noise, no saturation, the base Ts, the paper's plant, an endless
    track: :mod:`study.design.scenarios`). Among several (e.g. two disturbance labels of zero
    amplitude), the one without noise, without saturation and with the smallest Ts.

    Parameters
    ----------
    df : pandas.DataFrame
        A metrics table (``controller`` and ``run_id`` columns; ``nominal`` normally).

    Returns
    -------
    dict
        Controller label → run_id, in the report's controller order
        (:func:`reports.style.controller_order`; controllers without a nominal run are left
        out; empty for a table without the ``nominal`` column).
    """
    if "nominal" not in df.columns:
        return {}
    mask = df["nominal"].fillna(False).astype(bool)
    chosen: dict[str, str] = {}
    for label, group in df[mask].groupby("controller", sort=False):
        best = _preference(group).idxmin()
        chosen[str(label)] = str(group.at[best, "run_id"])
    return {label: chosen[label] for label in controller_order(chosen)}


def _preference(group: pd.DataFrame) -> pd.Series:
    score = pd.Series(0.0, index=group.index)
    for column in ("noise_q", "noise_qdot"):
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
