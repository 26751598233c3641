"""Condition groups of a study: nominal, mass mismatch, disturbance, large initial angle, ….

Each group is a row mask over a metrics table, built only from columns the table has (a
missing column means "the default": no noise, the paper's plant, no saturation), so a study
with new condition columns (``noise_q``, ``noise_qdot``, ``plant``, ``u_max``) gets the
matching groups and one without them simply has none. Groups overlap: a run with a mass
factor 2 and a step disturbance belongs to both.

A run is on a *nominal plant* when its plant is the model its controllers assume: the plant's
declared :attr:`~afsmc.plants.contract.Plant.nominal_model` is the plant itself (the paper's
pendulum, the arm; not the rigid rod, whose controllers assume the paper's model). A plant the
registry here does not know (a plugin not installed) is not counted as nominal.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from afsmc.plants.registry import PlantLoadError, get_plant
from study.config.axes import DEFAULT_PLANT

__all__ = ["GROUPS", "LARGE_ANGLE", "column", "condition_groups"]

LARGE_ANGLE = 0.5
"""rad: an initial angle is "large" when max(|q1(0)|, |q2(0)|) ≥ this."""


def column(df: pd.DataFrame, name: str, default: object) -> pd.Series:
    """Column ``name`` of ``df``, or a column of ``default`` when it is missing.

    Parameters
    ----------
    df : pandas.DataFrame
        A metrics table.
    name : str
        The column.
    default : object
        The value of every row when ``df`` has no such column.

    Returns
    -------
    pandas.Series
        The column itself (not a copy), or ``default`` on ``df``'s index.
    """
    return df[name] if name in df.columns else pd.Series(default, index=df.index)


def _num(df: pd.DataFrame, name: str, default: float) -> pd.Series:
    return pd.to_numeric(column(df, name, default), errors="coerce").fillna(default).astype(float)


def _undisturbed(df: pd.DataFrame) -> pd.Series:
    kind = column(df, "disturbance_kind", column(df, "disturbance", "none")).astype(str).str.lower()
    return kind.isin(["none", "", "nan"])


def _unit_masses(df: pd.DataFrame) -> pd.Series:
    ok = pd.Series(True, index=df.index)
    for column in ("m0_factor", "m1_factor", "l_factor"):
        ok &= np.isclose(_num(df, column, 1.0), 1.0)
    return ok


def _large(df: pd.DataFrame) -> pd.Series:
    angles = pd.concat([_num(df, "q1_0", 0.0).abs(), _num(df, "q2_0", 0.0).abs()], axis=1)
    return angles.max(axis=1) >= LARGE_ANGLE


def _noisy(df: pd.DataFrame) -> pd.Series:
    return (_num(df, "noise_q", 0.0) > 0) | (_num(df, "noise_qdot", 0.0) > 0)


def _plants(df: pd.DataFrame) -> pd.Series:
    return column(df, "plant", DEFAULT_PLANT).fillna(DEFAULT_PLANT).astype(str)


def _models_itself(name: str) -> bool:
    """Whether plant ``name`` is its own declared nominal model (False: not registered here)."""
    try:
        return get_plant(name).models_itself
    except (KeyError, PlantLoadError):
        return False


def _nominal_plant(df: pd.DataFrame) -> pd.Series:
    plants = _plants(df)
    return plants.map({name: _models_itself(name) for name in plants.unique()}).astype(bool)


def _rigid(df: pd.DataFrame) -> pd.Series:
    return _plants(df) == "rigid"


def _saturated(df: pd.DataFrame) -> pd.Series:
    return np.isfinite(_num(df, "u_max", np.inf))


GROUPS: tuple[tuple[str, str, Callable[[pd.DataFrame], pd.Series]], ...] = (
    (
        "nominal",
        f"nominal plant, no disturbance, initial angle below {LARGE_ANGLE} rad, no noise, "
        "no saturation",
        lambda d: (
            _undisturbed(d)
            & _unit_masses(d)
            & ~_large(d)
            & ~_noisy(d)
            & _nominal_plant(d)
            & ~_saturated(d)
        ),
    ),
    (
        "mass mismatch",
        "a mass or length factor ≠ 1 (any disturbance, angle)",
        lambda d: ~_unit_masses(d),
    ),
    ("disturbance", "a torque disturbance (any mass, angle)", lambda d: ~_undisturbed(d)),
    ("large initial angle", f"max |q(0)| ≥ {LARGE_ANGLE} rad (any mass, disturbance)", _large),
    ("sensor noise", "angle noise σ_q > 0 or rate noise σ_q̇ > 0", _noisy),
    ("rigid plant", "the rigid-body plant (plant = rigid)", _rigid),
    ("saturation", "a finite actuator limit u_max", _saturated),
)
"""(name, definition, row mask) of every condition group, in verdict order."""


def condition_groups(df: pd.DataFrame) -> list[tuple[str, str, pd.DataFrame]]:
    """The condition groups that have runs in ``df``: (name, definition, rows).

    Parameters
    ----------
    df : pandas.DataFrame
        A metrics table (the columns it lacks take their defaults, module docstring).

    Returns
    -------
    list of (str, str, pandas.DataFrame)
        For each group of :data:`GROUPS` with at least one row, in that order: its name, its
        definition and its rows of ``df``.
    """
    found = []
    for name, definition, mask in GROUPS:
        rows = df[mask(df).to_numpy(bool)]
        if len(rows):
            found.append((name, definition, rows))
    return found
