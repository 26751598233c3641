"""The controller overrides a run was built with, as the metrics table's ``params`` column
holds them (the JSON object :meth:`study.design.scenarios.RunSpec.flat` writes)."""

from __future__ import annotations

import json
from typing import Any

import pandas as pd

__all__ = ["first_params"]


def _missing(cell: Any) -> bool:
    """Whether a ``params`` cell holds nothing: None, NaN (a table concatenated with one
    without the column) or empty text."""
    if isinstance(cell, str):
        return not cell.strip()
    return cell is None or (pd.api.types.is_scalar(cell) and bool(pd.isna(cell)))


def first_params(runs: pd.DataFrame) -> dict[str, Any]:
    """The overrides of the first of ``runs``: its ``params`` cell read as a JSON object.

    Parameters
    ----------
    runs : DataFrame
        Runs of one controller (a metrics table's rows).

    Returns
    -------
    dict
        Parameter name → value; empty (no overrides) when ``runs`` is empty, has no
        ``params`` column, or its first cell is missing (None, NaN, empty text).

    Raises
    ------
    ValueError
        If the cell is text that is not a JSON object, or a value of another type; the
        message names the column, the row and the value.
    """
    if "params" not in runs.columns or runs.empty:
        return {}
    cell = runs["params"].iloc[0]
    if _missing(cell):
        return {}
    where = f"column 'params', row {runs.index[0]!r}"
    if not isinstance(cell, str):
        raise ValueError(
            f"{where}: {cell!r} ({type(cell).__name__}) is not JSON text; expected a JSON "
            "object of the controller's overrides, e.g. '{}' or '{\"initial_gain\": \"measured\"}'"
        )
    try:
        params = json.loads(cell)
    except json.JSONDecodeError as error:
        raise ValueError(
            f"{where}: {cell!r} is not valid JSON ({error.msg}); expected a JSON object of the "
            "controller's overrides, e.g. '{}'"
        ) from None
    if not isinstance(params, dict):
        raise ValueError(
            f"{where}: {cell!r} is a JSON {type(params).__name__}, not an object; expected a "
            "JSON object of the controller's overrides, e.g. '{}'"
        )
    return params
