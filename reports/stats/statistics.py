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

The scenarios of a designed grid are not independent: an axis that does not change an
outcome (the initial angle, for the tail metrics) repeats it. Inference is done on
**independent units** (:mod:`reports.stats.units`): scenarios whose two outcomes agree to six
significant digits, or the cells the config's ``[report] within_cell`` declares. Each unit
contributes one value (the median of its pairs), and on those unit values
(:func:`paired_comparison`):

- the median of the per-unit ratio with a seeded BCa bootstrap 95 % interval over units
  (:func:`scipy.stats.bootstrap`); over fewer than :data:`MIN_UNITS` units, or a degenerate
  sample, there is **no interval**, and the text says why;
- the Wilcoxon signed-rank p-value of the units' log(a) − log(b) (rounded to 1e-12 so that
  equal values tie exactly), zeros dropped (``zero_method="wilcox"``), by a seeded
  permutation test (:class:`scipy.stats.PermutationMethod`, exhaustive when n is small). When
  the smallest p the test can give over n units (:func:`smallest_p`) is above :data:`LEVEL`,
  no p-value is computed: the achievable minimum is reported instead;
- the **probability of improvement** (the chance that ``a`` beats ``b`` on a unit drawn at
  random: 1 a win, ½ a tie, a failure losing) with a percentile bootstrap interval over units;
- :func:`holm` adjusts the p-values of every comparison made together (Holm 1979).

The intervals describe the units of *this* grid, not a population of conditions; statements
about a population need a sampled (Monte Carlo) study.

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

from reports.render.numbers import format_change, format_number, format_ratio
from reports.stats.units import declared_units, signature_units, unit_summary
from study.design.scenarios import ROW_COLUMNS, SCENARIO_COLUMNS

__all__ = [
    "LEVEL",
    "MIN_UNITS",
    "NOT_SCENARIO",
    "PairedComparison",
    "Proportion",
    "compare_paired_values",
    "compare_pairs",
    "holm",
    "number_text",
    "pair_runs",
    "paired_comparison",
    "ratio_text",
    "scenario_columns",
    "smallest_p",
    "success_rate",
    "units_text",
]

NOT_SCENARIO = (*ROW_COLUMNS, "label")
"""Run columns that are not part of the scenario (they describe the controller or the row):
:data:`study.design.scenarios.ROW_COLUMNS` and ``label``."""

CONFIDENCE = 0.95
N_RESAMPLES = 9999
LEVEL = 0.05
"""The significance level of every test (before Holm's correction)."""
MIN_UNITS = 5
"""Fewer independent units than this: no interval is printed."""
_ROUND = 12


def scenario_columns(df: pd.DataFrame) -> list[str]:
    """The columns of ``df`` that identify a scenario (for pairing runs).

    Every column the study engine writes to describe a run
    (``study.design.scenarios.SCENARIO_COLUMNS``) and any ``plant`` / ``scenario_*`` /
    ``<parameter>_factor`` column (a plant's mismatch factors, e.g. the arm's ``me_factor``), less
    :data:`NOT_SCENARIO`; ``param_*`` columns (controller parameters) are left out.

    Parameters
    ----------
    df : pandas.DataFrame
        A metrics table.

    Returns
    -------
    list of str
        Those columns, in ``df``'s order.
    """
    known = set(SCENARIO_COLUMNS)
    return [
        c
        for c in df.columns
        if (c in known or c.startswith("scenario_") or str(c).endswith("_factor"))
        and c not in NOT_SCENARIO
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
        :func:`scenario_columns` of ``df`` (:func:`reports.stats.pairing.pairing_key` gives the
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
    both = df[df["controller"].isin([a, b])]
    # one integer code per scenario: a merge on one column instead of on every key column
    code = (
        both.groupby(keys, sort=False, dropna=False).ngroup().to_numpy()
        if keys
        else np.zeros(len(both), dtype=int)
    )
    sides = []
    for label, name in ((a, "a"), (b, "b")):
        mine = (both["controller"] == label).to_numpy()
        rows = both[mine]
        codes = pd.Series(code[mine], index=rows.index, name="_scenario")
        if keys and codes.duplicated().any():
            raise ValueError(
                f"controller {label!r}: a scenario appears more than once "
                f"(columns {', '.join(keys)}); cannot pair runs"
            )
        value = pd.to_numeric(rows[metric], errors="coerce").astype(float)
        ok = rows["success"].fillna(False).astype(bool) & np.isfinite(value)
        side = pd.DataFrame(
            {"_scenario": codes.to_numpy(), name: value.to_numpy(), f"ok_{name}": ok.to_numpy()}
        )
        if name == "a":
            side = pd.concat([rows[keys].reset_index(drop=True), side], axis=1)
        sides.append(side)
    if not keys:
        return (
            sides[0].drop(columns="_scenario").join(sides[1].drop(columns="_scenario"), how="inner")
        )
    return sides[0].merge(sides[1], on="_scenario", how="inner").drop(columns="_scenario")


@dataclass(frozen=True)
class PairedComparison:
    """``a`` against ``b`` on one metric (lower is better), paired by scenario, inferred on
    independent units.

    Attributes
    ----------
    a : str
        The controller label compared (the ratio's numerator).
    b : str
        The controller label it is compared against (the denominator).
    metric : str
        The metric compared.
    n_pairs : int
        Scenarios run by both.
    n_both_ok : int
        Pairs where both succeeded.
    n_a_failed : int
        Pairs where only ``a`` failed.
    n_b_failed : int
        Pairs where only ``b`` failed.
    n_both_failed : int
        Pairs where both failed.
    median_ratio : float
        Median over the units of the unit's a/b (the median of its pairs where both
        succeeded); NaN if no unit has one.
    ci : tuple of float or None
        Bootstrap 95 % interval of ``median_ratio`` over units; None over fewer than
        :data:`MIN_UNITS` units or when the sample is degenerate.
    ratio_range : tuple of float
        Smallest and largest per-scenario ratio (NaN if none).
    wins_a : int
        Pairs where ``a`` is better (a failure loses).
    wins_b : int
        Pairs where ``b`` is better (a failure loses).
    ties : int
        Pairs where neither is (equal, or both failed).
    p_value : float
        Wilcoxon signed-rank p-value of the units' log a − log b; NaN when untestable.
    p_holm : float
        ``p_value`` after Holm's correction (equal to ``p_value`` until a family sets it);
        NaN when untestable.
    n_units : int
        Independent units among the pairs (:mod:`reports.stats.units`).
    n_ratio_units : int
        Units with a ratio (at least one pair where both succeeded).
    p_min : float
        The smallest p-value the test can give over those units (:func:`smallest_p`); when it
        exceeds :data:`LEVEL` no test is made and ``p_value`` is NaN.
    improvement : float
        Probability of improvement: the mean over units of the share of pairs ``a`` wins
        (a tie within the equivalence margin, or two failures, count ½).
    improvement_ci : tuple of float or None
        Its percentile bootstrap 95 % interval over units (None: fewer than
        :data:`MIN_UNITS` units, or every unit the same).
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
    n_units: int = 0
    n_ratio_units: int = 0
    p_min: float = math.nan
    improvement: float = math.nan
    improvement_ci: tuple[float, float] | None = None

    def interval_text(self, digits: int = 3, as_change: bool = False) -> str:
        """``"0.91× (95 % CI 0.85× to 0.97×, 24 units)"``, or ``"… (no interval: …)"``.

        With ``as_change`` the values read as changes (``"−2.1 %"``).
        """
        if not math.isfinite(self.median_ratio):
            return "undefined (no scenario where both succeeded)"
        main = ratio_text(self.median_ratio, digits, as_change)
        units = units_text(self.n_ratio_units)
        if self.ci is None:
            if self.n_ratio_units < MIN_UNITS:
                why = f"{units}, fewer than {MIN_UNITS}"
            else:
                why = f"{units}, every one giving the same ratio to machine precision"
            return f"{main} (no interval: {why})"
        low, high = (ratio_text(v, digits, as_change) for v in self.ci)
        if low == main == high:
            half = 100.0 * max(abs(v / self.median_ratio - 1.0) for v in self.ci)
            return f"{main} (95 % CI within ±{number_text(half, 2)} % of it, {units})"
        return f"{main} (95 % CI {low} to {high}, {units})"

    def improvement_text(self) -> str:
        """``"P(a better than b) 0.83 (95 % CI 0.71 to 0.94, 24 units)"``."""
        if not math.isfinite(self.improvement):
            return f"P({self.a} better than {self.b}) undefined (no pair)"
        value = f"P({self.a} better than {self.b}) {self.improvement:.2f}"
        units = units_text(self.n_units)
        if self.improvement_ci is None:
            if self.n_units < MIN_UNITS:
                return f"{value} (no interval: {units}, fewer than {MIN_UNITS})"
            return f"{value} (all {units} agree)"
        low, high = self.improvement_ci
        return f"{value} (95 % CI {low:.2f} to {high:.2f}, {units})"

    def p_text(self) -> str:
        """The Holm-adjusted p-value, or why there is none."""
        if math.isfinite(self.p_holm):
            floor = " (the smallest this test gives)" if self.p_value <= self.p_min else ""
            return f"Holm-adjusted p {self.p_holm:.2g}{floor}"
        if math.isfinite(self.p_min) and self.p_min > LEVEL:
            return (
                f"no test: over {units_text(self.n_ratio_units)} the smallest achievable p is "
                f"{self.p_min:.2g}, above {LEVEL:g}"
            )
        return "no test: fewer than two units differ"

    @property
    def significant(self) -> bool:
        """Holm-adjusted p < :data:`LEVEL`."""
        return math.isfinite(self.p_holm) and self.p_holm < LEVEL


def units_text(n: int) -> str:
    """``"1 unit"``, ``"24 units"``: a count of independent units as every interval names it.

    Parameters
    ----------
    n : int
        The count.

    Returns
    -------
    str
        ``n`` followed by "unit" (for 1) or "units".
    """
    return f"{n} unit" if n == 1 else f"{n} units"


def number_text(value: float, digits: int = 3) -> str:
    """``value`` as the report writes numbers (:func:`reports.render.numbers.format_number`).

    Parameters
    ----------
    value : float
    digits : int
        Significant digits.

    Returns
    -------
    str
        e.g. ``"0.315"``, ``"2.50e−7"``, ``"25500"`` (``"−"`` for the minus sign).
    """
    if not math.isfinite(value):
        return "∞" if value > 0 else "−∞" if value < 0 else "undefined"
    return format_number(value, digits)


def ratio_text(ratio: float, digits: int = 3, as_change: bool = False) -> str:
    """A ratio for reading: ``"3.25×"``, or as a change (``"−4.3e−5 %"``).

    Parameters
    ----------
    ratio : float
    digits : int
        Significant digits.
    as_change : bool
        The change form 100 (ratio − 1) % instead of the ratio form (for a difference, e.g.
        what adaptation changes).

    Returns
    -------
    str
    """
    if not math.isfinite(ratio):
        return "undefined"
    if not as_change:
        return format_ratio(ratio, digits)
    if ratio == 1.0:
        return "±0 %"
    return format_change(ratio - 1.0, 2)


def smallest_p(n: int) -> float:
    """The smallest two-sided p-value the signed-rank permutation test can give over n units.

    Exhaustive over the 2ⁿ sign flips when 2ⁿ ≤ :data:`N_RESAMPLES` + 1 (then 2 / 2ⁿ), else
    randomised with :data:`N_RESAMPLES` resamples (then 2 / (N_RESAMPLES + 1)); 1 for n < 1.

    Parameters
    ----------
    n : int
        Non-zero differences (units).

    Returns
    -------
    float
    """
    if n < 1:
        return 1.0
    flips = 2.0**n if n < 64 else math.inf
    return min(1.0, 2.0 / min(flips, N_RESAMPLES + 1.0))


def _bootstrap(
    sample: np.ndarray, statistic: Any, method: str, seed: int
) -> tuple[float, float] | None:
    """The seeded 95 % bootstrap interval of ``statistic`` over ``sample`` (None: too few
    values, all equal, or a degenerate sample whose interval is not finite)."""
    if sample.size < MIN_UNITS or np.ptp(sample) == 0.0:
        return None
    # a degenerate sample (e.g. a median whose jackknife values all tie) gives a NaN BCa
    # interval with a DegenerateDataWarning or a RuntimeWarning: reported as "no interval"
    with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
        warnings.simplefilter("ignore", stats.DegenerateDataWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        result = stats.bootstrap(
            (sample,),
            statistic,
            n_resamples=N_RESAMPLES,
            confidence_level=CONFIDENCE,
            method=method,
            rng=np.random.default_rng(seed),
        )
    low, high = result.confidence_interval
    if not (math.isfinite(low) and math.isfinite(high)):
        return None
    return float(low), float(high)


def _bootstrap_median(ratios: np.ndarray, seed: int) -> tuple[float, float] | None:
    """BCa interval of the median unit ratio."""
    return _bootstrap(ratios, np.median, "BCa", seed)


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
    within: Sequence[str] = (),
    equivalence: float = 0.0,
    test: bool = True,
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
    within : sequence of str
        Columns whose values are repeats within one independent unit (the config's
        ``[report] within_cell`` axes' columns, :func:`reports.stats.units.declared_units`); empty:
        units are detected from the outcomes (:func:`reports.stats.units.signature_units`).
        Columns absent from the table are ignored.
    equivalence : float
        Pairs within 1 ± this count as ties in the probability of improvement.
    test : bool
        Run the signed-rank test (False: estimates only).

    Returns
    -------
    PairedComparison

    Raises
    ------
    KeyError, ValueError
        See :func:`pair_runs`.
    """
    pairs = pair_runs(df, a, b, metric, keys=keys)
    used = [c for c in (keys if keys is not None else scenario_columns(df)) if c in pairs]
    present = [c for c in within if c in used]
    units = declared_units(pairs[used], present) if present else None
    return compare_paired_values(
        a,
        b,
        metric,
        pairs["a"].to_numpy(float),
        pairs["b"].to_numpy(float),
        pairs["ok_a"].to_numpy(bool),
        pairs["ok_b"].to_numpy(bool),
        seed=seed,
        units=units,
        equivalence=equivalence,
        test=test,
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
    units: np.ndarray | None = None,
    equivalence: float = 0.0,
    test: bool = True,
    improvement: bool = True,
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
        Seeds the bootstraps and the permutation test.
    units : ndarray of int, optional
        The independent unit of each pair (:mod:`reports.stats.units`); by default the pairs whose
        two outcomes agree to six significant digits are one unit
        (:func:`reports.stats.units.signature_units`).
    equivalence : float
        For the probability of improvement only: a pair whose ratio lies within
        1 ± ``equivalence`` counts as a tie (½), not a win.
    test : bool
        Run the signed-rank test (False: estimates only, ``p_value`` NaN).
    improvement : bool
        Bootstrap the probability of improvement's interval (False: no interval).

    Returns
    -------
    PairedComparison
    """
    ok_a, ok_b = np.asarray(ok_a, dtype=bool), np.asarray(ok_b, dtype=bool)
    values_a = np.asarray(values_a, dtype=float)
    values_b = np.asarray(values_b, dtype=float)
    if units is None:
        units = signature_units([values_a, values_b], [ok_a, ok_b])
    units = np.asarray(units)
    both = ok_a & ok_b
    va, vb = values_a[both], values_b[both]
    positive = (va > 0) & (vb > 0)
    ratios = va[positive] / vb[positive]
    unit_ratios = unit_summary(ratios, units[both][positive])
    wins_a = int(np.sum(va < vb) + np.sum(ok_a & ~ok_b))
    wins_b = int(np.sum(vb < va) + np.sum(ok_b & ~ok_a))
    score = np.full(ok_a.size, 0.5)
    score[ok_a & ~ok_b] = 1.0
    score[ok_b & ~ok_a] = 0.0
    where = np.flatnonzero(both)
    with np.errstate(divide="ignore", invalid="ignore"):
        beyond = ~(np.abs(va / vb - 1.0) <= equivalence)
    score[where[(va < vb) & beyond]] = 1.0
    score[where[(vb < va) & beyond]] = 0.0
    unit_scores = unit_summary(score, units)
    log_units = np.log(unit_ratios)
    nonzero = int(np.count_nonzero(np.round(log_units, _ROUND)))
    p_min = smallest_p(nonzero)
    p = math.nan
    if test and unit_ratios.size and nonzero >= 2 and p_min <= LEVEL:
        p = _wilcoxon(log_units, np.zeros_like(log_units), seed)
    return PairedComparison(
        a=a,
        b=b,
        metric=metric,
        n_pairs=int(ok_a.size),
        n_both_ok=int(both.sum()),
        n_a_failed=int(np.sum(~ok_a & ok_b)),
        n_b_failed=int(np.sum(ok_a & ~ok_b)),
        n_both_failed=int(np.sum(~ok_a & ~ok_b)),
        median_ratio=float(np.median(unit_ratios)) if unit_ratios.size else math.nan,
        ci=_bootstrap_median(unit_ratios, seed),
        ratio_range=(float(ratios.min()), float(ratios.max()))
        if ratios.size
        else (math.nan, math.nan),
        wins_a=wins_a,
        wins_b=wins_b,
        ties=int(ok_a.size) - wins_a - wins_b,
        p_value=p,
        p_holm=p,
        n_units=int(unit_scores.size),
        n_ratio_units=int(unit_ratios.size),
        p_min=p_min,
        improvement=float(unit_scores.mean()) if unit_scores.size else math.nan,
        improvement_ci=_bootstrap_mean(unit_scores, seed) if improvement else None,
    )


def _bootstrap_mean(scores: np.ndarray, seed: int) -> tuple[float, float] | None:
    """Percentile bootstrap 95 % interval of the mean unit score (None: too few, or flat)."""
    return _bootstrap(scores, np.mean, "percentile", seed)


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
    df: pd.DataFrame,
    pairs: Sequence[tuple[str, str, str]],
    *,
    seed: int = 0,
    within: Sequence[str] = (),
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
    within : sequence of str
        Declared within-unit columns (see :func:`paired_comparison`).

    Returns
    -------
    list of PairedComparison
        In the order of ``pairs``, with ``p_holm`` set.
    """
    found = [
        paired_comparison(df, a, b, m, seed=seed + i, within=within)
        for i, (a, b, m) in enumerate(pairs)
    ]
    adjusted = holm([c.p_value for c in found])
    return [replace(c, p_holm=float(q)) for c, q in zip(found, adjusted, strict=True)]


@dataclass(frozen=True)
class Proportion:
    """k successes of n runs with a Wilson score 95 % interval (``low``, ``high``; NaN if
    n = 0), over ``units`` independent units when they are fewer than the runs.

    With units, the interval is Wilson's for the rate k / n with ``units`` trials instead of
    n: the effective sample size of a design whose runs repeat within units (a design effect
    of n / units). Over fewer than :data:`MIN_UNITS` units there is none.

    Attributes
    ----------
    k : int
        Successes.
    n : int
        Runs.
    low : float
        Lower end of the 95 % interval of k / n (NaN: none).
    high : float
        Upper end of the 95 % interval of k / n (NaN: none).
    units : int or None
        Independent units the interval is over (None: the runs themselves).
    """

    k: int
    n: int
    low: float
    high: float
    units: int | None = None

    @property
    def rate(self) -> float:
        """k / n (NaN if n = 0)."""
        return self.k / self.n if self.n else math.nan

    def text(self) -> str:
        """``"85 % (102/120; 95 % CI 77–90 %)"``, with units ``"… over 24 units)"``."""
        if not self.n:
            return "no runs"
        runs = f"{self.k}/{self.n}" if self.units is None else f"{self.k}/{self.n} runs"
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            return f"{100 * self.rate:.0f} % ({runs}, {units_text(self.units or 0)}: no interval)"
        over = "" if self.units is None else f" over {units_text(self.units)}"
        return (
            f"{100 * self.rate:.0f} % ({runs}; 95 % CI "
            f"{100 * self.low:.0f}–{100 * self.high:.0f} %{over})"
        )


def _wilson(rate: float, n: float) -> tuple[float, float]:
    z = stats.norm.ppf(0.5 + CONFIDENCE / 2)
    denominator = 1.0 + z * z / n
    centre = (rate + z * z / (2 * n)) / denominator
    half = z / denominator * math.sqrt(rate * (1 - rate) / n + z * z / (4 * n * n))
    # clamped to contain the rate: at 0 or 1 the two bounds meet it up to rounding
    return max(0.0, min(rate, centre - half)), min(1.0, max(rate, centre + half))


def success_rate(
    success: Sequence[bool] | pd.Series, *, units: np.ndarray | None = None
) -> Proportion:
    """Success rate of a set of runs with its Wilson score interval.

    Parameters
    ----------
    success : sequence of bool
        One flag per run (missing counts as a failure).
    units : ndarray of int, optional
        The independent unit of each run (:mod:`reports.stats.units`); the interval is then over
        the units (see :class:`Proportion`).

    Returns
    -------
    Proportion
    """
    flags = pd.Series(success, dtype="object").fillna(False).astype(bool).to_numpy()
    n, k = int(flags.size), int(flags.sum())
    if n == 0:
        return Proportion(0, 0, math.nan, math.nan)
    if units is None:
        ci = stats.binomtest(k, n).proportion_ci(confidence_level=CONFIDENCE, method="wilson")
        return Proportion(k, n, float(ci.low), float(ci.high))
    n_units = int(np.unique(np.asarray(units)).size)
    if n_units < MIN_UNITS:
        return Proportion(k, n, math.nan, math.nan, n_units)
    low, high = _wilson(k / n, float(min(n_units, n)))
    return Proportion(k, n, low, high, n_units)
