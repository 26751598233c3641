"""Independent units of a designed study: which scenarios are repeats of one another.

A designed grid can repeat one outcome many times. In the default study the initial angle
changes the transient but not the tail metrics: the 120 "mass mismatch" scenarios of a
controller are about 24 distinct (disturbance, mass) cells seen from five initial angles. An
interval or a test that counts the 120 as independent claims five times the precision the
design holds (pseudo-replication). Inference is therefore done on **units**, the groups of
scenarios that are repeats, found in one of two ways:

- **declared** (:func:`declared_units`): the config's ``[report] within_cell`` names the
  axes whose values are repeats inside one unit (``["q0"]``: the initial angles of one
  cell); a unit is then a value of every other scenario column;
- **detected** (:func:`signature_units`, the default): scenarios whose outcomes agree in
  every compared value to :data:`SIGNIFICANT_DIGITS` significant digits (and in success)
  are one unit. Rounding to a fixed number of digits can split two values that straddle a
  rounding boundary (e.g. 1.2345649 and 1.2345651); that errs towards *more* units, never
  merges outcomes that differ in the first :data:`SIGNIFICANT_DIGITS` − 1 digits.

:func:`unit_summary` aggregates one value per unit (the median of its scenarios), the
two-stage ("summary statistics") equivalent of a mixed-effects model that the statistics of
:mod:`reports.stats.statistics` use: the bootstrap resamples units, the signed-rank test ranks
units, and every interval prints the number of units it rests on.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

__all__ = [
    "SIGNIFICANT_DIGITS",
    "declared_units",
    "rounded",
    "signature_units",
    "unit_summary",
]

SIGNIFICANT_DIGITS = 6
"""Digits to which two outcomes must agree to be repeats of one unit."""


def rounded(values: np.ndarray, digits: int = SIGNIFICANT_DIGITS) -> np.ndarray:
    """``values`` rounded to ``digits`` significant digits (0, ±inf and NaN kept as they are).

    Parameters
    ----------
    values : ndarray
        Any real values.
    digits : int
        Significant digits (≥ 1).

    Returns
    -------
    ndarray of float

    Raises
    ------
    ValueError
        If ``digits`` < 1.
    """
    if digits < 1:
        raise ValueError(f"digits: got {digits}, expected an integer ≥ 1")
    x = np.asarray(values, dtype=float)
    out = x.copy()
    finite = np.isfinite(x) & (x != 0)
    exponent = np.floor(np.log10(np.abs(x[finite])))
    scale = 10.0 ** (digits - 1 - exponent)
    out[finite] = np.round(x[finite] * scale) / scale
    return out


def signature_units(
    values: Sequence[np.ndarray],
    ok: Sequence[np.ndarray],
    *,
    digits: int = SIGNIFICANT_DIGITS,
) -> np.ndarray:
    """Unit ids by outcome: element i and j are one unit when every value and flag agree.

    Parameters
    ----------
    values : sequence of ndarray
        One array per compared side (e.g. the two controllers' metric), all of one length n;
        element i of each is one scenario.
    ok : sequence of ndarray of bool
        Success flags, the same shapes.
    digits : int
        Significant digits the values must agree to (:func:`rounded`).

    Returns
    -------
    ndarray of int
        n unit ids, numbered 0, 1, … in order of first appearance. A NaN value never matches
        another (a scenario with an undefined outcome is its own unit).

    Raises
    ------
    ValueError
        If the arrays differ in length, or ``values`` and ``ok`` differ in number.
    """
    if len(values) != len(ok):
        raise ValueError(f"values, ok: got {len(values)} and {len(ok)} arrays, expected as many")
    lengths = {np.asarray(v).shape[0] for v in [*values, *ok]}
    if len(lengths) > 1:
        raise ValueError(f"values, ok: arrays of lengths {sorted(lengths)}, expected one length")
    n = lengths.pop() if lengths else 0
    if n == 0:
        return np.zeros(0, dtype=int)
    columns = []
    lonely = np.zeros(n, dtype=bool)
    for v, flag in zip(values, ok, strict=True):
        r = rounded(np.asarray(v, dtype=float), digits)
        lonely |= np.isnan(r)
        columns += [np.where(np.isnan(r), 0.0, r), np.asarray(flag, dtype=float)]
    columns.append(np.where(lonely, np.arange(n), -1.0))
    return _first_appearance(np.column_stack(columns))


def _first_appearance(rows: np.ndarray) -> np.ndarray:
    """Ids of equal rows of ``rows``, numbered 0, 1, … in order of first appearance."""
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    order = np.empty(first.size, dtype=int)
    order[np.argsort(first, kind="stable")] = np.arange(first.size)
    return order[inverse.reshape(-1)]


def declared_units(
    keys: pd.DataFrame, within: Sequence[str], *, unit_columns: Sequence[str] | None = None
) -> np.ndarray:
    """Unit ids from declared within-unit columns: a unit is a value of every other column.

    Parameters
    ----------
    keys : DataFrame
        One row per scenario (or pair), its scenario columns.
    within : sequence of str
        Columns whose values are repeats within one unit (e.g. ``q1_0``, ``q2_0``).
    unit_columns : sequence of str, optional
        The columns that identify a unit; default every column of ``keys`` not in ``within``.

    Returns
    -------
    ndarray of int
        One unit id per row of ``keys``, numbered in order of first appearance.

    Raises
    ------
    KeyError
        If a ``within`` column is not a column of ``keys``.
    """
    missing = [c for c in within if c not in keys.columns]
    if missing:
        raise KeyError(f"within-unit columns {', '.join(map(repr, missing))} are not in the table")
    columns = (
        list(unit_columns)
        if unit_columns is not None
        else [c for c in keys.columns if c not in set(within)]
    )
    if not columns or keys.empty:
        return np.zeros(len(keys), dtype=int)
    return keys.groupby(columns, sort=False, dropna=False).ngroup().to_numpy(dtype=int)


def unit_summary(values: np.ndarray, units: np.ndarray) -> np.ndarray:
    """The median of ``values`` in each unit, in order of the unit ids' first appearance.

    Parameters
    ----------
    values : ndarray
        One value per element.
    units : ndarray of int
        The unit of each element (:func:`signature_units`, :func:`declared_units`).

    Returns
    -------
    ndarray
        One median per unit that has at least one element.
    """
    values = np.asarray(values, dtype=float)
    units = np.asarray(units)
    if values.size == 0:
        return np.zeros(0)
    _, first, inverse = np.unique(units, return_index=True, return_inverse=True)
    if first.size == values.size:  # every element its own unit: the values, in their order
        return values.copy()
    inverse = inverse.reshape(-1)
    medians = np.array([np.median(values[inverse == k]) for k in range(first.size)])
    return medians[np.argsort(first, kind="stable")]
