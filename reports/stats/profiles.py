"""Dolan–Moré performance profiles over the independent units of a study.

For a lower-is-better metric and a set of controllers, each independent unit p
(:mod:`reports.stats.units`: the scenarios whose outcomes repeat, counted once) has a value t(p, s)
per controller s: the median over the unit's scenarios, +∞ where the controller failed. The
performance ratio is r(p, s) = t(p, s) / min over s of t(p, s), and the profile of s is

    ρ_s(τ) = |{p : r(p, s) ≤ τ}| / n_p,

the share of units on which s is within a factor τ of the best (Dolan & Moré, "Benchmarking
optimization software with performance profiles", Math. Program. 91, 2002). ρ_s(1) is the
share of units s is best on; the limit for large τ is the share s succeeds on. Units on which
every controller failed have no best and are left out (their number is said).

Units are found across all controllers at once (:func:`study_units`): two scenarios are one
unit when every controller's outcome agrees to six significant digits (or they differ only in
the declared within-cell columns).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from reports.render.figures import EmbeddedFigure, embed, new_figure, report_style
from reports.render.tables import METRIC_INFO
from reports.stats.statistics import scenario_columns
from reports.stats.units import declared_units, signature_units
from reports.style import controller_order, controller_style

__all__ = [
    "Profile",
    "performance_profile",
    "profile_figure",
    "study_units",
]


def _wide(df: pd.DataFrame, metric: str, keys: Sequence[str]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Scenario × controller tables of the metric as measured and of success (NaN: not run)."""
    values = pd.to_numeric(df[metric], errors="coerce").astype(float)
    ok = df["success"].fillna(False).astype(bool) & np.isfinite(values)
    index = [*keys, "controller"] if keys else ["controller"]
    frame = df[index].assign(_v=values.to_numpy(), _ok=ok.to_numpy(float))
    frame = frame.drop_duplicates(index).set_index(index)
    wide = frame.unstack("controller")
    return pd.DataFrame(wide["_v"]), pd.DataFrame(wide["_ok"])


def study_units(
    df: pd.DataFrame, metric: str, *, within: Sequence[str] = ()
) -> tuple[pd.DataFrame, np.ndarray]:
    """Every scenario run by every controller, and its independent unit.

    Parameters
    ----------
    df : DataFrame
        Metrics table: ``controller``, ``success``, ``metric`` and the scenario columns.
    metric : str
        The outcome the units are found on.
    within : sequence of str
        Declared within-unit columns (:func:`reports.stats.units.declared_units`); empty: units from
        the outcomes of every controller (:func:`reports.stats.units.signature_units`).

    Returns
    -------
    (DataFrame, ndarray)
        The scenario × controller table of the metric (+∞ where a run failed; only scenarios
        every controller ran) and one unit id per row.
    """
    keys = scenario_columns(df)
    value, success = _wide(df, metric, keys)
    complete = success.notna().all(axis=1).to_numpy()
    value, success = value[complete], success[complete] == 1.0
    present = [c for c in within if c in keys]
    if present:
        ids = declared_units(value.index.to_frame(index=False), present)
    elif not keys:
        ids = np.zeros(len(value), dtype=int)
    else:
        columns = list(value.columns)
        ids = signature_units(
            [value[c].to_numpy(float) for c in columns],
            [success[c].to_numpy(bool) for c in columns],
        )
    return value.where(success, np.inf), ids


@dataclass(frozen=True)
class Profile:
    """The performance ratios of one metric: units × controllers.

    Attributes
    ----------
    metric : str
    ratios : DataFrame
        One row per unit with a best, one column per controller: t / min t (+∞ where failed).
    n_units : int
        Independent units in the study (including those every controller failed).
    n_all_failed : int
        Units left out because every controller failed on them.
    """

    metric: str
    ratios: pd.DataFrame
    n_units: int
    n_all_failed: int

    def share_within(self, label: str, tau: float) -> float:
        """ρ(τ): the share of the units with a best on which ``label`` is within τ of it."""
        if self.ratios.empty:
            return float("nan")
        return float((self.ratios[label] <= tau).mean())


def performance_profile(df: pd.DataFrame, metric: str, *, within: Sequence[str] = ()) -> Profile:
    """The performance ratios of every controller of ``df`` on ``metric`` over units.

    Parameters
    ----------
    df : DataFrame
        Metrics table (see :func:`study_units`).
    metric : str
        A lower-is-better metric column.
    within : sequence of str
        Declared within-unit columns.

    Returns
    -------
    Profile

    Raises
    ------
    KeyError
        If ``metric`` is not a column of ``df``.
    """
    if metric not in df.columns:
        raise KeyError(f"metric {metric!r} is not a column of the table")
    value, ids = study_units(df, metric, within=within)
    by_unit = value.groupby(ids, sort=False).median()
    by_unit = by_unit[controller_order(by_unit.columns)]
    best = by_unit.min(axis=1)
    has_best = np.isfinite(best) & (best > 0)
    ratios = by_unit[has_best].div(best[has_best], axis=0)
    n_all_failed = int((~np.isfinite(best)).sum())
    return Profile(metric, ratios.reset_index(drop=True), int(by_unit.shape[0]), n_all_failed)


def profile_figure(
    profiles: Sequence[Profile], key: str = "fig-performance-profiles"
) -> EmbeddedFigure:
    """One panel per metric: ρ_s(τ) against τ (log scale), one line per controller.

    Parameters
    ----------
    profiles : sequence of Profile
        Typically tail RMS and TV(u).
    key : str
        The figure's anchor.

    Returns
    -------
    EmbeddedFigure
    """
    with report_style():
        fig = new_figure(3.2)
        axes = fig.subplots(1, len(profiles), squeeze=False)[0]
        for ax, profile in zip(axes, profiles, strict=True):
            name = METRIC_INFO.get(profile.metric, (profile.metric, ""))[0]
            finite = profile.ratios.to_numpy(float)
            finite = finite[np.isfinite(finite)]
            top = max(2.0, float(finite.max()) * 1.5) if finite.size else 2.0
            taus = np.geomspace(1.0, top, 400)
            for label in profile.ratios.columns:
                r = np.sort(profile.ratios[label].to_numpy(float))
                rho = np.searchsorted(r, taus, side="right") / max(len(r), 1)
                style = controller_style(str(label))
                ax.step(taus, rho, where="post", **style)
            ax.set_xscale("log")
            ax.set_ylim(-0.02, 1.02)
            ax.set_xlabel("τ (within a factor τ of the best)")
            ax.set_ylabel("share of units ρ(τ)")
            ax.set_title(f"{name}: {len(profile.ratios)} units", loc="left")
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=7)
    left_out = sum(p.n_all_failed for p in profiles)
    caption = (
        "Dolan–Moré performance profiles: for each controller the share of the study's "
        "independent units (scenarios whose outcomes repeat counted once) on which its median "
        "is within a factor τ of the best controller's; a failed run is +∞ (never within any "
        "τ), so a curve's plateau is the share of units the controller holds. "
        + (f"{left_out} unit(s) where every controller failed are left out." if left_out else "")
    )
    return embed(fig, key, "Performance profiles", caption.strip())
