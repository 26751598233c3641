"""How each controller on the arm does with joint friction against without, paired.

The arm study's ``friction`` axis (:mod:`afsmc.hardware.friction`) runs every scenario without
friction (the entry ``"none"``) and with each friction entry. A run with friction and the run
without it are a pair when they agree on every other axis
(:func:`reports.stats.pairing.condition_ratio`): per controller the paired median ratios of tail RMS
and TV(u) with friction over without, the successes of each side counted over the pairs.
:func:`friction_findings` writes them as sentences for the README's findings and the report,
:func:`friction_table` as a table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

from afsmc.hardware.friction import NO_FRICTION
from reports.data.result_set import ResultSet
from reports.render.numbers import format_number
from reports.render.tables import Cell, Table
from reports.stats.pairing import ConditionRatio, condition_ratio, ratio_cell

__all__ = [
    "FrictionRatios",
    "friction_findings",
    "friction_labels",
    "friction_ratios",
    "friction_table",
]

_COLUMN = "friction"


@dataclass(frozen=True)
class FrictionRatios:
    """One controller under one friction entry against none: tail RMS and TV(u), paired.

    Attributes
    ----------
    controller : str
        The controller's label.
    friction : str
        The friction entry (a label of the ``friction`` axis other than ``"none"``).
    rms : ConditionRatio
        Paired ratio of the tail RMS (``rms_tail``), with friction over without.
    tv : ConditionRatio
        Paired ratio of the control's total variation (``u_tv``), with friction over without.
    """

    controller: str
    friction: str
    rms: ConditionRatio
    tv: ConditionRatio


def friction_labels(df: pd.DataFrame) -> list[str]:
    """The friction entries of ``df`` other than ``"none"`` (none when it has no such run or no
    frictionless runs to pair them with).

    Parameters
    ----------
    df : DataFrame
        Metrics table; its ``friction`` column (when present) holds each run's entry.

    Returns
    -------
    list of str
        The entries in order of first appearance; empty when ``df`` has no ``friction``
        column or no run with the entry ``"none"``.
    """
    if _COLUMN not in df.columns:
        return []
    labels = list(dict.fromkeys(df[_COLUMN].dropna()))
    if NO_FRICTION.label not in labels:
        return []
    return [label for label in labels if label != NO_FRICTION.label]


def friction_ratios(arm: ResultSet) -> list[FrictionRatios]:
    """Every controller under every friction entry against none, in table order.

    Parameters
    ----------
    arm : ResultSet
        The arm study's results.

    Returns
    -------
    list of FrictionRatios
        Empty when the study has no friction axis.
    """
    df = arm.metrics
    out = []
    for label in friction_labels(df):
        before, after = {_COLUMN: NO_FRICTION.label}, {_COLUMN: label}
        for controller in dict.fromkeys(df["controller"]):
            rms, tv = (
                condition_ratio(df, metric, controller, before, after, axes=arm.record.axes)
                for metric in ("rms_tail", "u_tv")
            )
            out.append(FrictionRatios(controller, label, rms, tv))
    return out


def _coefficients(df: pd.DataFrame, label: str) -> str:
    row = df[df[_COLUMN] == label].iloc[0]
    return (
        f"b = ({row['viscous1']:g}, {row['viscous2']:g}) N·m s/rad, c = ({row['coulomb1']:g}, "
        f"{row['coulomb2']:g}) N·m, w = {row['friction_width']:g} rad/s"
    )


def friction_findings(arm: ResultSet, ratios_all: list[FrictionRatios] | None = None) -> list[str]:
    """One sentence per friction entry: what it is, and whom it hurts or helps, paired.

    A controller's tail RMS changes with friction when the bootstrap 95 % interval of its
    paired median ratio (with / without) lies beyond the study's equivalence margin of 1
    (``[report] equivalence``, ±1 % by default); the others are named as showing no change. Every
    controller's ratios, pairs and successes are in :func:`friction_table`.

    Parameters
    ----------
    arm : ResultSet
        The arm study's results.
    ratios_all : list of FrictionRatios, optional
        :func:`friction_ratios` of ``arm``, when the caller has them already (computed here
        otherwise).

    Returns
    -------
    list of str
        One sentence per friction entry; empty without a friction axis.
    """
    df = arm.metrics
    lines: list[str] = []
    if ratios_all is None:
        ratios_all = friction_ratios(arm)
    for ratios in _by_label(ratios_all).values():
        label = ratios[0].friction
        margin = arm.record.report.equivalence
        worse = [r for r in ratios if r.rms.ci is not None and r.rms.ci[0] > 1.0 + margin]
        better = [r for r in ratios if r.rms.ci is not None and r.rms.ci[1] < 1.0 - margin]
        same = [r.controller for r in ratios if r not in worse and r not in better]
        pairs = max((r.rms.n_total for r in ratios), default=0)
        parts = []
        if worse:
            parts.append("worse for " + _listed(worse))
        if better:
            parts.append("better for " + _listed(better))
        if same:
            parts.append(
                f"no change shown (an interval reaching within ±{100 * margin:g} % of 1) for "
                + ", ".join(same)
            )
        lines.append(
            f"Joint friction (entry `{label}`: {_coefficients(df, label)}; "
            f"τ_f = −b q̇ − c tanh(q̇/w)), each run paired with the same scenario's without "
            f"friction ({pairs} pairs a controller): tail RMS with / without is "
            + "; ".join(parts)
            + " (paired median ratios with bootstrap 95 % intervals; every controller's "
            "ratios, TV(u) and successes are in the report's friction table)."
        )
    return lines


def _listed(ratios: list[FrictionRatios]) -> str:
    """``"afsmc-cl 2.82× (95 % CI 1.74× to 3.26×), …"`` from each ratio's median and interval."""
    cells = []
    for r in ratios:
        low, high = r.rms.ci if r.rms.ci is not None else (math.nan, math.nan)
        cells.append(
            f"{r.controller} {format_number(r.rms.median_ratio)}× (95 % CI "
            f"{format_number(low)}× to {format_number(high)}×, {r.rms.n_units} units)"
        )
    return ", ".join(cells)


def _by_label(ratios: list[FrictionRatios]) -> dict[str, list[FrictionRatios]]:
    groups: dict[str, list[FrictionRatios]] = {}
    for r in ratios:
        groups.setdefault(r.friction, []).append(r)
    return groups


def friction_table(
    arm: ResultSet,
    key: str = "table-arm-friction",
    ratios_all: list[FrictionRatios] | None = None,
) -> Table | None:
    """Controller × (friction entry, metric): the paired ratio with friction over without.

    Parameters
    ----------
    arm : ResultSet
        The arm study's results.
    key : str
        The table's anchor.
    ratios_all : list of FrictionRatios, optional
        :func:`friction_ratios` of ``arm``, when the caller has them already (computed here
        otherwise).

    Returns
    -------
    Table or None
        None when the study has no friction axis.
    """
    if ratios_all is None:
        ratios_all = friction_ratios(arm)
    groups = _by_label(ratios_all)
    if not groups:
        return None
    columns = ["controller"]
    for label in groups:
        columns += [f"{label}: held (without, with)", f"{label}: tail RMS", f"{label}: TV(u)"]
    rows: list[list[Cell]] = []
    for i, controller in enumerate(dict.fromkeys(r.controller for r in ratios_all)):
        cells: list[Cell] = [controller]
        for ratios in groups.values():
            r = ratios[i]
            assert r.controller == controller
            n = r.rms.n_total
            held = f"{r.rms.n_ok_before}/{n}, {r.rms.n_ok_after}/{n}"
            cells += [held, ratio_cell(r.rms), ratio_cell(r.tv)]
        rows.append(cells)
    return Table(
        key,
        "The arm with joint friction against without, paired per controller",
        columns,
        rows,
        note="k× = median over the independent units of the per-pair ratio (the run with "
        "friction over the same scenario's run without: same payload, disturbance and initial "
        "state); second line: its BCa bootstrap 95 % interval over units, or the pairs' range, "
        "k/n = pairs where both held / scenarios paired. Held: runs that held without and with "
        "friction, over the pairs.",
    )
