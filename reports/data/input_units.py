"""The unit of a study's control inputs, read from its plants' declarations.

The effort metrics (TV(u), ∫u² dt, max |u|) and every axis that shows u are in the unit the
plant declares for its inputs (:attr:`afsmc.plants.contract.Plant.input_unit`): N for the
pendulum's carriage forces, N m for the arm's joint torques. Nothing in the report assumes
a pendulum; a label that shows u asks this module.
"""

from __future__ import annotations

from collections.abc import Iterable

import pandas as pd

from afsmc.plants.registry import PlantLoadError, get_plant

__all__ = [
    "DEFAULT_INPUT_UNIT",
    "MIXED_UNITS",
    "effort_labels",
    "frame_input_unit",
    "input_unit",
    "squared",
]

DEFAULT_INPUT_UNIT = "N"
"""The unit of a table that names no plant (a study written before plants were declared ran
the pendulum, whose inputs are forces)."""

MIXED_UNITS = "plant's input unit"
"""What a label says when the rows' plants declare different input units."""


def input_unit(plants: Iterable[str]) -> str:
    """The input unit the named plants share.

    Parameters
    ----------
    plants : iterable of str
        Registered plant names (repeats are fine).

    Returns
    -------
    str
        Their common input unit; :data:`DEFAULT_INPUT_UNIT` when no plant is named;
        :data:`MIXED_UNITS` when they differ or a plant is not installed here (its unit
        cannot be read, so no unit is claimed).
    """
    names = sorted({str(name) for name in plants})
    if not names:
        return DEFAULT_INPUT_UNIT
    units = set()
    for name in names:
        try:
            units.add(get_plant(name).input_unit)
        except (KeyError, PlantLoadError):
            return MIXED_UNITS
    return units.pop() if len(units) == 1 else MIXED_UNITS


def frame_input_unit(df: pd.DataFrame) -> str:
    """The input unit of the plants in a metrics table's ``plant`` column (see :func:`input_unit`).

    Parameters
    ----------
    df : DataFrame
        Metrics rows; without a ``plant`` column they are the pendulum's.

    Returns
    -------
    str
    """
    if "plant" not in df.columns:
        return DEFAULT_INPUT_UNIT
    return input_unit(df["plant"].dropna().astype(str))


def squared(unit: str) -> str:
    """The square of a unit as a label writes it: ``N`` → ``N²``, ``N m`` → ``(N m)²``.

    Parameters
    ----------
    unit : str
        An input unit (:func:`input_unit`).

    Returns
    -------
    str
        ``unit`` followed by ² when it is a single alphanumeric word, else in parentheses
        followed by ².
    """
    return f"{unit}²" if unit.isalnum() else f"({unit})²"


def effort_labels(unit: str = DEFAULT_INPUT_UNIT) -> dict[str, str]:
    """Axis and column labels of the three effort measures in the input ``unit``.

    Parameters
    ----------
    unit : str
        The plants' input unit (:func:`input_unit`).

    Returns
    -------
    dict
        ``u_peak``, ``u_tv`` and ``u_energy`` → label, e.g. ``"TV(u) (N m)"``.
    """
    return {
        "u_peak": f"peak |u| ({unit})",
        "u_tv": f"TV(u) ({unit})",
        "u_energy": f"∫u² dt ({squared(unit)}s)",
    }
