"""Paired ratios between two conditions of one controller: "rigid against paper plant".

A claim such as "on the rigid plant the tail RMS is ×3 the paper plant's" compares two
*conditions* (values of one or more scenario axes) for one controller. Medians over the
successful runs of each condition compare different sets of scenarios when the successes
differ; here the comparison is **paired**: a run in the condition ``before`` and one in
``after`` are a pair when they agree on every column of every *other* axis of the study
(:func:`pairing_key`: the columns come from the study's axes, the manifest's record or
:data:`STUDY_AXES`, never from a hand list). On the pairs where both runs held, the ratio
after / before of each pair; their median with a BCa bootstrap 95 % interval
(:func:`reports.stats.statistics.paired_comparison`, the same computation as the controller
comparisons). The successes of each side are counted over the pairs, separately.

:func:`condition_ratio` computes one such comparison (:class:`ConditionRatio`);
:func:`ratio_sentence` writes it as a sentence that names the pairing and the number of
pairs, :func:`ratio_value_text` and :func:`ratio_cell` as a value and a table cell. Over
fewer than :data:`MIN_PAIRS_FOR_INTERVAL` pairs no interval is shown: the range of the
pairs' ratios instead, and why.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from reports.render.numbers import format_number
from reports.stats.statistics import MIN_UNITS, compare_paired_values, ratio_text, units_text
from study.design.scenarios import AXIS_COLUMNS

__all__ = [
    "MIN_PAIRS_FOR_INTERVAL",
    "STUDY_AXES",
    "Condition",
    "ConditionRatio",
    "condition_ratio",
    "pairing_key",
    "ratio_cell",
    "ratio_sentence",
    "ratio_value_text",
]

STUDY_AXES: Mapping[str, tuple[str, ...]] = {**AXIS_COLUMNS, "scenario": ("scenario",)}
"""Each axis a study's manifest records → its columns: :data:`study.design.scenarios.AXIS_COLUMNS`
and ``scenario`` (the factorial ``"axes"`` or an explicit scenario's label), as
:func:`study.store.manifest_record.axis_map` writes them."""

MIN_PAIRS_FOR_INTERVAL = MIN_UNITS
"""Fewer independent units (:mod:`reports.stats.units`) with a pair where both held than this: no
interval, the pairs' range instead."""

Condition = Mapping[str, Any]
"""A condition: column → value that its runs have (``{"plant": "rigid"}``,
``{"noise_q": 1e-3}``, ``{"u_max": 25.0}``); floats compare with :func:`numpy.isclose`."""

_BEFORE, _AFTER = "before", "after"


def _axis_columns(axes: Mapping[str, Any] | None) -> dict[str, tuple[str, ...]]:
    source = STUDY_AXES if axes is None else axes
    # an AxisRecord of reports.data.manifest or a plain sequence of columns
    return {str(name): tuple(getattr(entry, "columns", entry)) for name, entry in source.items()}


def _with_factor_columns(
    columns: dict[str, tuple[str, ...]], table: Sequence[str]
) -> dict[str, tuple[str, ...]]:
    """``columns`` with the table's ``<parameter>_factor`` columns of plants other than the
    pendulum (e.g. the arm's ``me_factor``) added to the mass axis."""
    known = {c for cols in columns.values() for c in cols}
    extra = tuple(c for c in table if str(c).endswith("_factor") and c not in known)
    if not extra:
        return columns
    return {**columns, "mass": (*columns.get("mass", ()), *extra)}


def pairing_key(
    df: pd.DataFrame, axes: Mapping[str, Any] | None = None, *, vary: Sequence[str] = ()
) -> list[str]:
    """The columns two runs must agree on to be a pair: every axis but those varied.

    Parameters
    ----------
    df : DataFrame
        Metrics table.
    axes : mapping, optional
        Axis name → its columns (a sequence of column names, or a
        :class:`reports.data.manifest.AxisRecord`: ``ResultSet.record.axes``); by default
        :data:`STUDY_AXES`.
    vary : sequence of str
        Axes the comparison varies, each named by the axis (``"measurement_noise"``) or by
        one of its columns (``"noise_q"``): every column of those axes is left out.

    Returns
    -------
    list of str
        The columns of the other axes that ``df`` has, in axis order. Columns derived from
        several axes (``nominal``, ``disturbance_kind``) are not axis columns and so are
        never part of the key.

    Raises
    ------
    ValueError
        If an entry of ``vary`` is neither an axis nor a column of one.
    """
    columns = _axis_columns(axes)
    if axes is None:  # no manifest: a plant's own mismatch factors are axis columns too
        columns = _with_factor_columns(columns, [str(c) for c in df.columns])
    varied: set[str] = set()
    for name in vary:
        owners = [axis for axis, cols in columns.items() if name == axis or name in cols]
        if not owners:
            raise ValueError(
                f"vary: {name!r} is neither an axis nor an axis column; expected one of "
                f"{', '.join(sorted(columns))} or their columns"
            )
        varied.update(owners)
    key: list[str] = []
    for axis, cols in columns.items():
        if axis in varied:
            continue
        key += [c for c in cols if c in df.columns and c not in key]
    return key


@dataclass(frozen=True)
class ConditionRatio:
    """One controller's metric in condition ``after`` against ``before``, paired.

    Attributes
    ----------
    controller : str
        The controller compared (its label).
    metric : str
        The metric compared.
    before : dict
        The reference condition (column → value).
    after : dict
        The condition compared with it (column → value).
    key : tuple of str
        The pairing columns (:func:`pairing_key`).
    n_total : int
        Scenarios run in both conditions (the pairs).
    n_ok_before : int
        Pairs whose ``before`` run held.
    n_ok_after : int
        Pairs whose ``after`` run held.
    n_both : int
        Pairs where both runs held.
    median_ratio : float
        Median over the pairs where both held of after / before (NaN if none).
    ci : tuple of float or None
        Bootstrap 95 % interval of ``median_ratio``; None when the sample is degenerate
        (fewer than 3 ratios, all equal). Shown only over at least
        :data:`MIN_PAIRS_FOR_INTERVAL` pairs.
    ratio_range : tuple of float
        Smallest and largest ratio of a pair (NaN if none).
    n_units : int
        Independent units among the pairs where both held (pairs whose two outcomes agree to
        six significant digits count once, :mod:`reports.stats.units`); the interval rests on
        these.
    """

    controller: str
    metric: str
    before: dict[str, Any]
    after: dict[str, Any]
    key: tuple[str, ...]
    n_total: int
    n_ok_before: int
    n_ok_after: int
    n_both: int
    median_ratio: float
    ci: tuple[float, float] | None
    ratio_range: tuple[float, float]
    n_units: int = 0

    @property
    def has_interval(self) -> bool:
        """True when an interval is shown: enough units and a non-degenerate sample."""
        return self.ci is not None and self.n_units >= MIN_PAIRS_FOR_INTERVAL


def _matches(df: pd.DataFrame, condition: Condition, name: str) -> np.ndarray:
    mask = np.ones(len(df), dtype=bool)
    for column, value in condition.items():
        if column not in df.columns:
            raise KeyError(
                f"{name}: column {column!r} (= {value!r}) is not a column of the table; "
                "expected a scenario column such as plant, noise_q or u_max"
            )
        values = df[column]
        if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
            x = pd.to_numeric(values, errors="coerce").to_numpy(dtype=float)
            v = float(value)
            mask &= (x == v) if math.isinf(v) else np.isclose(x, v, rtol=1e-9, atol=0.0)
        else:
            mask &= (values == value).to_numpy(dtype=bool)
    return mask


def _by_scenario(
    columns: Sequence[np.ndarray], positions: np.ndarray, key: Sequence[str]
) -> dict[tuple[Any, ...], int]:
    """Each row's pairing key → its position in the controller's table (refusing repeats).

    ``columns`` holds the key columns of the controller's table (object arrays, in the order
    of ``key``), ``positions`` the rows of one condition. Float keys compare as floats (−0.0
    equals 0.0) and NaN equals NaN, as a merge on the columns would pair them.
    """
    found: dict[tuple[Any, ...], int] = {}
    for position in positions.tolist():
        cell = tuple(_normal(col[position]) for col in columns)
        if cell in found:
            raise ValueError(
                f"a scenario appears more than once (columns {', '.join(key)}); cannot pair runs"
            )
        found[cell] = position
    return found


def _normal(value: Any) -> Any:
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return "nan" if math.isnan(v) else v + 0.0
    return value


def condition_ratio(
    df: pd.DataFrame,
    metric: str,
    controller: str,
    before: Condition,
    after: Condition,
    *,
    within: Condition | None = None,
    axes: Mapping[str, Any] | None = None,
    seed: int = 0,
) -> ConditionRatio:
    """``controller``'s ``metric`` in condition ``after`` against ``before``, paired.

    Parameters
    ----------
    df : DataFrame
        Metrics table with ``controller``, ``success`` and ``metric`` (restrict it to the
        scope of the comparison first, e.g. to the noise-free runs).
    metric : str
        The metric column (positive values: a ratio of a zero is left out).
    controller : str
        Controller label.
    before, after : Condition
        The two conditions; the axes holding their columns are varied, every other axis
        column must match (:func:`pairing_key`).
    within : Condition, optional
        The scope: only runs with these values are paired (``{"noise_q": 0.0}``: the
        noise-free scenarios).
    axes : mapping, optional
        The study's axes (see :func:`pairing_key`).
    seed : int
        Seeds the bootstrap (same seed, same interval).

    Returns
    -------
    ConditionRatio

    Raises
    ------
    KeyError
        If ``metric`` or a column of a condition is not a column of ``df``.
    ValueError
        If ``controller`` has no run in ``df``, if the conditions name no column or
        select the same runs, or if a scenario appears twice in one condition (the pairing
        is ambiguous: a varying column that no axis holds). A scope or a condition without
        runs is no error: no pair (``n_total == 0``).
    """
    if metric not in df.columns:
        raise KeyError(f"metric {metric!r} is not a column of the table")
    if not before and not after:
        raise ValueError("before / after: both conditions are empty; expected column → value")
    named = [*before, *after, *(within or {})]
    missing = [c for c in dict.fromkeys(named) if c not in df.columns]
    if missing:
        raise KeyError(f"condition columns {', '.join(map(repr, missing))} are not in the table")
    rows = (df["controller"] == controller).to_numpy(dtype=bool)
    if not rows.any():
        raise ValueError(
            f"controller {controller!r} has no run in the table; expected one of "
            f"{', '.join(sorted(set(map(str, df['controller']))))}"
        )
    key = pairing_key(df, axes, vary=[*before, *after])
    mine = df.loc[rows, list(dict.fromkeys([*key, "success", metric, *named]))]
    if within:
        mine = mine[_matches(mine, within, "within")]
    in_before = _matches(mine, before, "before")
    in_after = _matches(mine, after, "after")
    if np.any(in_before & in_after):
        raise ValueError(
            f"before {dict(before)!r} and after {dict(after)!r} select the same runs of "
            f"{controller!r}; expected two conditions that differ"
        )
    columns = [mine[c].to_numpy(dtype=object) for c in key]
    before_rows = _by_scenario(columns, np.flatnonzero(in_before), key)
    after_rows = _by_scenario(columns, np.flatnonzero(in_after), key)
    common = [k for k in after_rows if k in before_rows]
    picked_after = [after_rows[k] for k in common]
    picked_before = [before_rows[k] for k in common]
    values = pd.to_numeric(mine[metric], errors="coerce").to_numpy(dtype=float)
    ok = mine["success"].fillna(False).to_numpy(dtype=bool) & np.isfinite(values)
    c = compare_paired_values(
        _AFTER,
        _BEFORE,
        metric,
        values[picked_after],
        values[picked_before],
        ok[picked_after],
        ok[picked_before],
        seed=seed,
        test=False,
        improvement=False,
    )
    return ConditionRatio(
        controller=controller,
        metric=metric,
        before=dict(before),
        after=dict(after),
        key=tuple(key),
        n_total=c.n_pairs,
        n_ok_before=c.n_both_ok + c.n_a_failed,
        n_ok_after=c.n_both_ok + c.n_b_failed,
        n_both=c.n_both_ok,
        median_ratio=c.median_ratio,
        ci=c.ci,
        ratio_range=c.ratio_range,
        n_units=c.n_ratio_units,
    )


def _x(ratio: float) -> str:
    return ratio_text(ratio)


def _no_interval(r: ConditionRatio) -> str:
    """Why no interval is shown, with the pairs' range."""
    low, high = r.ratio_range
    if r.n_both == 1:
        return "one pair, no interval"
    if low == high:
        return f"every one of the {r.n_both} pairs gives {_x(low)}, no interval"
    spread = f"the pairs range from {_x(low)} to {_x(high)}"
    if r.n_units < MIN_PAIRS_FOR_INTERVAL:
        units = units_text(r.n_units)
        return f"no interval over {units}, fewer than {MIN_PAIRS_FOR_INTERVAL}: {spread}"
    return f"no interval, the bootstrap sample is degenerate: {spread}"


def ratio_value_text(r: ConditionRatio) -> str:
    """``"3.1× (95 % CI 2.4× to 4×, 7 units; per pair 1.9× to 5.2×)"``; without an interval,
    the pairs' range and why.

    Parameters
    ----------
    r : ConditionRatio
        The paired comparison.

    Returns
    -------
    str
        The median ratio with its interval, units and per-pair range (an interval narrower
        than the printed digits as "within ±… % of it"); without an interval, the median
        ratio and why there is none; ``"undefined (no scenario where both held)"`` when no
        pair has both runs held.
    """
    if r.n_both == 0 or not math.isfinite(r.median_ratio):
        return "undefined (no scenario where both held)"
    if r.has_interval:
        assert r.ci is not None
        low, high = r.ratio_range
        main, ci_low, ci_high = _x(r.median_ratio), _x(r.ci[0]), _x(r.ci[1])
        if ci_low == main == ci_high:  # the interval is narrower than the printed digits
            half = 100.0 * max(abs(v / r.median_ratio - 1.0) for v in r.ci)
            interval = f"95 % CI within ±{format_number(half, 2)} % of it"
        else:
            interval = f"95 % CI {ci_low} to {ci_high}"
        spread = f"{_x(low)} to {_x(high)}"
        if _x(low) == _x(high):
            spread = f"all {_x(low)}"
        return f"{main} ({interval}, {units_text(r.n_units)}; per pair {spread})"
    return f"{_x(r.median_ratio)} ({_no_interval(r)})"


def ratio_sentence(
    r: ConditionRatio,
    *,
    what: str,
    scope: str,
    sides: tuple[str, str],
    metric_name: str,
    also: Sequence[tuple[str, ConditionRatio]] = (),
) -> str:
    """The comparison as a clause that names the pairing and the number of pairs.

    Parameters
    ----------
    r : ConditionRatio
    what : str
        The comparison, ``after`` first: ``"rigid against paper plant"``.
    scope : str
        The scenarios paired, plural: ``"noise-free, unsaturated scenarios"``.
    sides : (str, str)
        Where the ``before`` and the ``after`` runs ran:
        ``("on the paper plant", "on the rigid plant")``, ``("without noise", "with noise")``.
    metric_name : str
        ``"tail RMS"``.
    also : sequence of (str, ConditionRatio)
        Further metrics of the same comparison (``[("TV(u)", r_tv)]``), appended; a
        different number of pairs is said.

    Returns
    -------
    str
        ``"rigid against paper plant, paired over the 7 of 8 noise-free, unsaturated
        scenarios where both held (smc held in 8/8 on the paper plant, 7/8 on the rigid
        plant): tail RMS 3.1× (95 % CI 2.4× to 4×, 7 units; per pair 1.9× to 5.2×)"``
        (no final full stop; the ratio as :func:`ratio_value_text` writes it).
    """
    held = (
        f"{r.controller} held in {r.n_ok_before}/{r.n_total} {sides[0]}, "
        f"{r.n_ok_after}/{r.n_total} {sides[1]}"
    )
    if r.n_total == 0:
        return f"{what}: no {scope} run in both conditions, nothing to pair"
    if r.n_total == 1:
        both = "both held" if r.n_both else "not both held"
        over = f"paired over the {scope}, a single scenario ({both}; {held})"
    elif r.n_both == r.n_total:
        over = f"paired over all {r.n_total} {scope} (both held in every one; {held})"
    else:
        over = f"paired over the {r.n_both} of {r.n_total} {scope} where both held ({held})"
    text = f"{what}, {over}: {metric_name} {ratio_value_text(r)}"
    for name, other in also:
        text += f", {name} {ratio_value_text(other)}"
        if (other.n_both, other.n_total) != (r.n_both, r.n_total):
            text += f" over {other.n_both} of {other.n_total} pairs"
    return text


def ratio_cell(r: ConditionRatio) -> tuple[str, str]:
    """A table cell: the ratio, and the interval (or the pairs' range) with the pair count.

    ``("3.1×", "2.4×–4× · 7/8 pairs, 7 units")``; without an interval the pairs' range,
    ``("3.1×", "2.1×–4.5× range · 3/8 pairs, 3 units")``, or
    ``("1×", "every pair equal · 8/8 pairs, 1 unit")``; ``("42×", "1/1 pair")``;
    ``("–", "0/8 pairs")``. The count is the pairs where both held
    of the scenarios run in both conditions.

    Parameters
    ----------
    r : ConditionRatio
        The paired comparison.

    Returns
    -------
    ratio : str
        The median ratio; "–" when no pair has both runs held (or the median is not finite).
    detail : str
        The interval (or the pairs' range, marked "range", or "every pair equal") and the
        pair count, with the units when more than one pair has both runs held.
    """
    count = f"{r.n_both}/{r.n_total} {'pair' if r.n_total == 1 else 'pairs'}"
    if r.n_both > 1:
        count += f", {units_text(r.n_units)}"
    if r.n_both == 0 or not math.isfinite(r.median_ratio):
        return ("–", count)
    low, high = r.ci if r.has_interval and r.ci is not None else r.ratio_range
    if r.n_both == 1:
        return (_x(r.median_ratio), count)
    if not r.has_interval and low == high:
        return (_x(r.median_ratio), f"every pair equal · {count}")
    spread = f"{_x(low)}–{_x(high)}" + ("" if r.has_interval else " range")
    return (_x(r.median_ratio), f"{spread} · {count}")
