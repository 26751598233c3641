"""How each controller on the arm does with joint friction against without, paired.

The arm study's ``friction`` axis (:mod:`study.friction`) runs every scenario without friction
(the entry ``"none"``) and with each friction entry. A run with friction and the run without
it are a pair when they agree on every other axis (:func:`reports.pairing.condition_ratio`):
per controller the paired median ratios of tail RMS and TV(u) with friction over without, the
successes of each side counted over the pairs. :func:`friction_findings` writes them as
sentences for the README's findings and the report, :func:`friction_table` as a table.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from reports.data import ResultSet
from reports.pairing import ConditionRatio, condition_ratio, ratio_cell, ratio_sentence
from reports.tables import Cell, Table
from study.friction import NO_FRICTION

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
    """One controller under one friction entry against none: tail RMS and TV(u), paired."""

    controller: str
    friction: str
    rms: ConditionRatio
    tv: ConditionRatio


def friction_labels(df: pd.DataFrame) -> list[str]:
    """The friction entries of ``df`` other than ``"none"`` (none when it has no such run or no
    frictionless runs to pair them with)."""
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


def friction_findings(arm: ResultSet) -> list[str]:
    """Sentences: per friction entry, what it is, then each controller with it against without.

    Parameters
    ----------
    arm : ResultSet
        The arm study's results.

    Returns
    -------
    list of str
        For each friction entry a sentence naming its coefficients, then one per controller
        (:func:`reports.pairing.ratio_sentence`: the pairs counted, the successes of each side,
        tail RMS and TV(u) with friction over without); empty without a friction axis.
    """
    df = arm.metrics
    lines: list[str] = []
    for ratios in _by_label(friction_ratios(arm)).values():
        label = ratios[0].friction
        lines.append(
            f"Joint friction (entry `{label}`: {_coefficients(df, label)}; "
            "τ_f = −b q̇ − c tanh(q̇/w)) against none, each controller's runs paired with the "
            "same scenario's without friction; ratios are with / without (estimates, not tests):"
        )
        lines += [
            ratio_sentence(
                r.rms,
                what=f"{r.controller}",
                scope="scenarios",
                sides=("without friction", "with it"),
                metric_name="tail RMS",
                also=[("TV(u)", r.tv)],
            )
            + "."
            for r in ratios
        ]
    return lines


def _by_label(ratios: list[FrictionRatios]) -> dict[str, list[FrictionRatios]]:
    groups: dict[str, list[FrictionRatios]] = {}
    for r in ratios:
        groups.setdefault(r.friction, []).append(r)
    return groups


def friction_table(arm: ResultSet, key: str = "table-arm-friction") -> Table | None:
    """Controller × (friction entry, metric): the paired ratio with friction over without.

    Parameters
    ----------
    arm : ResultSet
        The arm study's results.
    key : str
        The table's anchor.

    Returns
    -------
    Table or None
        None when the study has no friction axis.
    """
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
