"""Paired statistics: how sure is a comparison of two controllers?

Two controllers of a study ran the same scenarios, so every comparison is **paired by
scenario**: a run of ``a`` and a run of ``b`` are a pair when they agree on every scenario
column (:func:`scenario_columns`: everything that describes the run except the controller,
its parameters, its label, ``run_id`` and ``index``). For a lower-is-better metric
(tail RMS, TV(u)) a pair is

- **both succeeded**: the ratio a/b is defined; ``a`` wins if a < b, ``b`` if b < a;
- **one side failed**: the failure loses (the other side wins); the ratio is undefined and
  the pair is counted, never silently dropped;
- **both failed**: no winner, no ratio (counted).

On the pairs where both succeeded (:func:`paired_comparison`):

- the median of the per-scenario ratio with a seeded BCa bootstrap 95 % interval
  (:func:`scipy.stats.bootstrap`); a degenerate sample (fewer than 3 ratios, or all equal)
  has **no interval**, said so rather than shown as NaN;
- the Wilcoxon signed-rank p-value of log(a) − log(b) (rounded to 1e-12 so that equal values
  tie exactly), zeros dropped (``zero_method="wilcox"``: an exact tie says nothing about
  the direction), computed by a seeded permutation test (:class:`scipy.stats.PermutationMethod`,
  exhaustive when n is small) because the normal approximation is poor with ties and small n;
- :func:`holm` adjusts the p-values of every comparison made together (Holm 1979).

Success rates carry a Wilson score interval (:func:`success_rate`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from study.scenarios import SCENARIO_COLUMNS

__all__ = [
    "NOT_SCENARIO",
    "PairedComparison",
    "Proportion",
    "compare_paired_values",
    "compare_pairs",
    "holm",
    "pair_runs",
    "paired_comparison",
    "ratio_text",
    "scenario_columns",
    "success_rate",
]

NOT_SCENARIO = ("controller", "controller_name", "label", "params", "run_id", "index")
"""Run columns that are not part of the scenario (they describe the controller or the row)."""

CONFIDENCE = 0.95
N_RESAMPLES = 9999
_ROUND = 12
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def scenario_columns(df: pd.DataFrame) -> list[str]:
    """The columns of ``df`` that identify a scenario (for pairing runs).

    Every column the study engine writes to describe a run (``study.scenarios.SCENARIO_COLUMNS``)
    and any ``plant`` / ``scenario_*`` column, less :data:`NOT_SCENARIO`; ``param_*`` columns
    (controller parameters) are left out.
    """
    known = set(SCENARIO_COLUMNS) | {"plant"}
    return [
        c for c in df.columns if (c in known or c.startswith("scenario_")) and c not in NOT_SCENARIO
    ]


def pair_runs(
    df: pd.DataFrame, a: str, b: str, metric: str, *, keys: Sequence[str] | None = None
) -> pd.DataFrame:
    """One row per scenario run by both ``a`` and ``b``.

    Parameters
    ----------
    df : DataFrame
        Metrics table with ``controller``, ``success`` and ``metric`` columns.
    a, b : str
        Controller labels.
    metric : str
        The metric to compare.
    keys : sequence of str, optional
        The columns two runs must agree on to be a pair; by default
        :func:`scenario_columns` of ``df`` (:func:`reports.pairing.pairing_key` gives the
        columns of a study's axes, less those of the axes a comparison varies).

    Returns
    -------
    DataFrame
        Columns ``a``, ``b`` (metric values), ``ok_a``, ``ok_b`` (success flags) and the
        scenario columns. A run counts as succeeded only if ``success`` is true and its metric
        is finite.

    Raises
    ------
    KeyError
        If ``metric`` is not a column of ``df``.
    ValueError
        If a scenario appears more than once for one controller (pairing is ambiguous).
    """
    if metric not in df.columns:
        raise KeyError(f"metric {metric!r} is not a column of the table")
    if keys is None:
        keys = scenario_columns(df)
    else:
        keys = list(keys)
        missing = [k for k in keys if k not in df.columns]
        if missing:
            raise KeyError(
                f"pairing keys {', '.join(map(repr, missing))} are not columns of the table"
            )
    sides = []
    for label, name in ((a, "a"), (b, "b")):
        rows = df[df["controller"] == label]
        if keys and rows.duplicated(keys).any():
            raise ValueError(
                f"controller {label!r}: a scenario appears more than once "
                f"(columns {', '.join(keys)}); cannot pair runs"
            )
        value = pd.to_numeric(rows[metric], errors="coerce").astype(float)
        ok = rows["success"].fillna(False).astype(bool) & np.isfinite(value)
        side = rows[keys].copy()
        side[name] = value.to_numpy()
        side[f"ok_{name}"] = ok.to_numpy()
        sides.append(side)
    if not keys:
        return sides[0].join(sides[1], how="inner")
    return sides[0].merge(sides[1], on=keys, how="inner")


@dataclass(frozen=True)
class PairedComparison:
    """``a`` against ``b`` on one metric (lower is better), paired by scenario.

    Attributes
    ----------
    a, b, metric : str
        What is compared.
    n_pairs : int
        Scenarios run by both.
    n_both_ok, n_a_failed, n_b_failed, n_both_failed : int
        Pairs where both succeeded, only ``a`` failed, only ``b`` failed, both failed.
    median_ratio : float
        Median over the ``n_both_ok`` pairs of a/b (NaN if none).
    ci : tuple of float or None
        Bootstrap 95 % interval of ``median_ratio``; None when the sample is degenerate.
    ratio_range : tuple of float
        Smallest and largest per-scenario ratio (NaN if none).
    wins_a, wins_b, ties : int
        a better, b better (a failure loses), neither (equal, or both failed).
    p_value, p_holm : float
        Wilcoxon signed-rank p-value of log a − log b, and after Holm's correction
        (equal to ``p_value`` until :func:`compare_pairs` sets it); NaN when untestable.
    """

    a: str
    b: str
    metric: str
    n_pairs: int
    n_both_ok: int
    n_a_failed: int
    n_b_failed: int
    n_both_failed: int
    median_ratio: float
    ci: tuple[float, float] | None
    ratio_range: tuple[float, float]
    wins_a: int
    wins_b: int
    ties: int
    p_value: float
    p_holm: float

    def interval_text(self, digits: int = 3, as_change: bool | None = None) -> str:
        """``"0.91× (95 % CI 0.85× to 0.97×)"``, or ``"0.91× (no interval: …)"``.

        Within 5 % of 1 (or with ``as_change``) the values read as changes, ``"−2 %"``.
        """
        if not math.isfinite(self.median_ratio):
            return "undefined (no scenario where both succeeded)"
        values = [self.median_ratio, *(self.ci or ())]
        change = all(abs(v - 1.0) < 0.05 for v in values) if as_change is None else as_change
        main = ratio_text(self.median_ratio, digits, change)
        if self.ci is None:
            why = (
                f"only {self.n_both_ok} scenario(s)" if self.n_both_ok < 3 else "degenerate sample"
            )
            return f"{main} (no interval: {why})"
        low, high = (ratio_text(v, digits, change) for v in self.ci)
        return f"{main} (95 % CI {low} to {high})"

    @property
    def significant(self) -> bool:
        """Holm-adjusted p < 0.05."""
        return math.isfinite(self.p_holm) and self.p_holm < 0.05


def ratio_text(ratio: float, digits: int = 3, as_change: bool | None = None) -> str:
    """A ratio for reading: ``"3.25×"``, or as a change when close to 1 (``"−4·10⁻⁵ %"``).

    Parameters
    ----------
    ratio : float
    digits : int
        Significant digits.
    as_change : bool, optional
        Force the change form (True) or the ratio form (False); by default the change form
        is used within 5 % of 1.

    Returns
    -------
    str
    """
    if not math.isfinite(ratio):
        return "undefined"
    if not (abs(ratio - 1.0) < 0.05 if as_change is None else as_change):
        return f"{ratio:.{digits}g}×"
    change = 100.0 * (ratio - 1.0)
    text = f"{change:+.2g} %" if change else "±0 %"
    if "e" in text:
        mantissa, exponent = text.split(" ")[0].split("e")
        text = f"{mantissa}·10{str(int(exponent)).translate(_SUPERSCRIPT)} %"
    return text.replace("-", "−")


def _bootstrap_median(ratios: np.ndarray, seed: int) -> tuple[float, float] | None:
    if ratios.size < 3 or np.ptp(ratios) == 0.0:
        return None
    # a degenerate sample (e.g. a median whose jackknife values all tie) gives a NaN BCa
    # interval with a DegenerateDataWarning or a RuntimeWarning: reported as "no interval"
    with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
        warnings.simplefilter("ignore", stats.DegenerateDataWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        result = stats.bootstrap(
            (ratios,),
            np.median,
            n_resamples=N_RESAMPLES,
            confidence_level=CONFIDENCE,
            method="BCa",
            rng=np.random.default_rng(seed),
        )
    low, high = result.confidence_interval
    if not (math.isfinite(low) and math.isfinite(high)):
        return None
    return float(low), float(high)


def _signed_rank_statistic(d: np.ndarray) -> Any:
    """Wilcoxon's R+ of ``d`` and of its sign flips, vectorised (zeros dropped).

    R+ is the sum of the ranks of |d_i| (average ranks for ties, zeros and NaN left out) over
    the d_i > 0. A sign flip leaves every |d_i| and so every rank unchanged: R+ of a flipped
    sample is the rank vector dotted with its positive mask. The ranks are integers or
    halves, so every sum is exact and equals :func:`scipy.stats.wilcoxon`'s statistic.
    """
    magnitude = np.abs(d)
    used = np.isfinite(magnitude) & (magnitude != 0)
    ranks = np.zeros(d.shape)
    ranks[used] = stats.rankdata(magnitude[used])

    def r_plus(flipped: np.ndarray, axis: int = -1) -> np.ndarray:
        return np.asarray(np.moveaxis(flipped, axis, -1) > 0, dtype=np.float64) @ ranks

    return r_plus


def _wilcoxon(log_a: np.ndarray, log_b: np.ndarray, seed: int) -> float:
    """The two-sided signed-rank p-value, by :func:`scipy.stats.permutation_test`.

    The same test as ``stats.wilcoxon(d, zero_method="wilcox", method=PermutationMethod(
    N_RESAMPLES, rng))`` (the same sign flips from the same generator, the same statistic),
    with the statistic evaluated for every resample at once instead of once per resample.
    """
    d = np.round(log_a - log_b, _ROUND)
    if np.count_nonzero(d) < 2:  # one non-zero difference cannot be tested
        return math.nan
    result = stats.permutation_test(
        (d,),
        _signed_rank_statistic(d),
        permutation_type="samples",
        vectorized=True,
        n_resamples=N_RESAMPLES,
        rng=np.random.default_rng(seed),
        alternative="two-sided",
        axis=-1,
    )
    return float(result.pvalue)


def paired_comparison(
    df: pd.DataFrame,
    a: str,
    b: str,
    metric: str = "rms_tail",
    *,
    seed: int = 0,
    keys: Sequence[str] | None = None,
) -> PairedComparison:
    """Compare ``a`` with ``b`` on ``metric`` (lower is better), paired by scenario.

    Parameters
    ----------
    df : DataFrame
        Metrics table (see :func:`pair_runs`).
    a, b : str
        Controller labels.
    metric : str
        Metric column; ratios need positive values (a zero of ``b`` makes that ratio undefined).
    seed : int
        Seeds the bootstrap and the permutation test (same seed, same interval).
    keys : sequence of str, optional
        The pairing columns (see :func:`pair_runs`).

    Returns
    -------
    PairedComparison

    Raises
    ------
    KeyError, ValueError
        See :func:`pair_runs`.
    """
    pairs = pair_runs(df, a, b, metric, keys=keys)
    return compare_paired_values(
        a,
        b,
        metric,
        pairs["a"].to_numpy(float),
        pairs["b"].to_numpy(float),
        pairs["ok_a"].to_numpy(bool),
        pairs["ok_b"].to_numpy(bool),
        seed=seed,
    )


def compare_paired_values(
    a: str,
    b: str,
    metric: str,
    values_a: np.ndarray,
    values_b: np.ndarray,
    ok_a: np.ndarray,
    ok_b: np.ndarray,
    *,
    seed: int = 0,
) -> PairedComparison:
    """The :class:`PairedComparison` of pairs already matched (element i of each array is
    one scenario), as :func:`paired_comparison` computes it after :func:`pair_runs`.

    Parameters
    ----------
    a, b, metric : str
        What is compared (carried into the result).
    values_a, values_b : ndarray
        The metric of each pair's two runs.
    ok_a, ok_b : ndarray of bool
        Whether each run succeeded (with a finite metric).
    seed : int
        Seeds the bootstrap and the permutation test.

    Returns
    -------
    PairedComparison
    """
    ok_a, ok_b = np.asarray(ok_a, dtype=bool), np.asarray(ok_b, dtype=bool)
    both = ok_a & ok_b
    va = np.asarray(values_a, dtype=float)[both]
    vb = np.asarray(values_b, dtype=float)[both]
    positive = (va > 0) & (vb > 0)
    ratios = va[positive] / vb[positive]
    wins_a = int(np.sum(va < vb) + np.sum(ok_a & ~ok_b))
    wins_b = int(np.sum(vb < va) + np.sum(ok_b & ~ok_a))
    p = _wilcoxon(np.log(va[positive]), np.log(vb[positive]), seed) if ratios.size else math.nan
    return PairedComparison(
        a=a,
        b=b,
        metric=metric,
        n_pairs=int(ok_a.size),
        n_both_ok=int(both.sum()),
        n_a_failed=int(np.sum(~ok_a & ok_b)),
        n_b_failed=int(np.sum(ok_a & ~ok_b)),
        n_both_failed=int(np.sum(~ok_a & ~ok_b)),
        median_ratio=float(np.median(ratios)) if ratios.size else math.nan,
        ci=_bootstrap_median(ratios, seed),
        ratio_range=(float(ratios.min()), float(ratios.max()))
        if ratios.size
        else (math.nan, math.nan),
        wins_a=wins_a,
        wins_b=wins_b,
        ties=int(ok_a.size) - wins_a - wins_b,
        p_value=p,
        p_holm=p,
    )


def holm(p_values: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjustment of ``p_values`` (NaN entries stay NaN, not counted).

    Parameters
    ----------
    p_values : sequence of float

    Returns
    -------
    ndarray
        Adjusted p-values, same order: sorted ascending, p_(i) × (m − i) (i from 0), made
        monotone by a running maximum and capped at 1; m is the number of finite p-values.
    """
    p = np.asarray(p_values, dtype=float)
    out = np.full(p.shape, np.nan)
    finite = np.flatnonzero(np.isfinite(p))
    m = finite.size
    if m == 0:
        return out
    order = finite[np.argsort(p[finite], kind="stable")]
    adjusted = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * p[order]))
    out[order] = adjusted
    return out


def compare_pairs(
    df: pd.DataFrame, pairs: Sequence[tuple[str, str, str]], *, seed: int = 0
) -> list[PairedComparison]:
    """Every (a, b, metric) comparison, with Holm's correction across all of them.

    Parameters
    ----------
    df : DataFrame
        Metrics table.
    pairs : sequence of (a, b, metric)
        The comparisons made together (one family for the correction).
    seed : int
        Base seed; comparison i uses ``seed + i``.

    Returns
    -------
    list of PairedComparison
        In the order of ``pairs``, with ``p_holm`` set.
    """
    found = [paired_comparison(df, a, b, m, seed=seed + i) for i, (a, b, m) in enumerate(pairs)]
    adjusted = holm([c.p_value for c in found])
    return [replace(c, p_holm=float(q)) for c, q in zip(found, adjusted, strict=True)]


@dataclass(frozen=True)
class Proportion:
    """k successes of n with a Wilson score 95 % interval (``low``, ``high``; NaN if n = 0)."""

    k: int
    n: int
    low: float
    high: float

    @property
    def rate(self) -> float:
        """k / n (NaN if n = 0)."""
        return self.k / self.n if self.n else math.nan

    def text(self) -> str:
        """``"85 % (102/120; 95 % CI 77–90 %)"``."""
        if not self.n:
            return "no runs"
        return (
            f"{100 * self.rate:.0f} % ({self.k}/{self.n}; 95 % CI "
            f"{100 * self.low:.0f}–{100 * self.high:.0f} %)"
        )


def success_rate(success: Sequence[bool] | pd.Series) -> Proportion:
    """Success rate of a set of runs with its Wilson score interval.

    Parameters
    ----------
    success : sequence of bool
        One flag per run (missing counts as a failure).

    Returns
    -------
    Proportion
    """
    flags = pd.Series(success, dtype="object").fillna(False).astype(bool).to_numpy()
    n, k = int(flags.size), int(flags.sum())
    if n == 0:
        return Proportion(0, 0, math.nan, math.nan)
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=CONFIDENCE, method="wilson")
    return Proportion(k, n, float(ci.low), float(ci.high))
