"""Report section "A second plant: the two-link arm", from the arm study's results.

The arm study (``study/configs/arm.toml``) runs every controller that serves Slotine & Li's
two-link arm over its payload, disturbance and initial-state axes. The section gives its
verdict (:func:`reports.sections.verdict.verdict` on the arm's own table, the same statistics as the
main verdict: paired ratios over independent units, Holm within the arm's family), the
per-controller table, one table per payload factor, each controller with joint friction
against without (:mod:`reports.sections.arm_friction`, when the study has a friction axis), and the
tracking figures of the nominal run; :func:`arm_findings` gives the sentences the README's
findings quote.
"""

from __future__ import annotations

import dataclasses

import pandas as pd

from afsmc.plants.registry import get_plant
from reports.data.result_set import ResultSet, nominal_run_ids, scenario_axes
from reports.render.figures import embed
from reports.render.html import Paragraph, Section
from reports.render.tables import axis_table, overall_table
from reports.sections.arm_friction import (
    FrictionRatios,
    friction_findings,
    friction_labels,
    friction_ratios,
    friction_table,
)
from reports.sections.tracking import draw_tracking
from reports.sections.verdict import Verdict, verdict, verdict_table
from reports.stats.statistics import paired_comparison

__all__ = ["ARM_REFERENCE", "GOLD", "arm_findings", "arm_section", "arm_verdict"]

ARM_REFERENCE = "afsmc-cl"
"""The controller the arm's paired comparisons are made against (when the study runs it)."""
GOLD = "slotine-li"
"""The gold standard on the arm: the adaptive controller given the arm's regressor."""


def arm_verdict(arm: ResultSet) -> Verdict:
    """The verdict on the arm study's table, against :data:`ARM_REFERENCE` when it runs.

    Parameters
    ----------
    arm : ResultSet
        The arm study's results.

    Returns
    -------
    Verdict
    """
    labels = list(dict.fromkeys(arm.metrics["controller"]))
    reference = ARM_REFERENCE if ARM_REFERENCE in labels else labels[0]
    report = arm.record.report
    return verdict(
        arm.metrics,
        reference=reference,
        equivalence=report.equivalence,
        within_cell=report.within_cell,
    )


def _payloads(metrics: pd.DataFrame) -> str:
    if "me_factor" not in metrics.columns:
        return "the nominal payload"
    factors = ", ".join(f"{v:g}" for v in sorted(metrics["me_factor"].unique()))
    return f"the payload me × {factors}"


def arm_findings(
    arm: ResultSet,
    result: Verdict | None = None,
    ratios: list[FrictionRatios] | None = None,
) -> list[str]:
    """Sentences on the arm for the README's findings, every number from the arm's table.

    Parameters
    ----------
    arm : ResultSet
        The arm study's results.
    result : Verdict, optional
        :func:`arm_verdict` of ``arm``, when the caller has it already (computed here
        otherwise).
    ratios : list of FrictionRatios, optional
        :func:`reports.sections.arm_friction.friction_ratios` of ``arm``, likewise.

    Returns
    -------
    list of str
        The study in one sentence, the verdict's headline, then the paper's AFSMC and
        :data:`ARM_REFERENCE` each against :data:`GOLD` (paired ratios of tail RMS and TV(u)),
        then, with a friction axis, each controller with joint friction against without
        (:func:`reports.sections.arm_friction.friction_findings`).
    """
    if result is None:
        result = arm_verdict(arm)
    df = arm.metrics
    controllers = len(df["controller"].unique())
    friction = ", without and with joint friction" if friction_labels(df) else ""
    lines = [
        f"On the second plant, Slotine & Li's two-link arm (`{arm.record.study or arm.path.name}` "
        f"study: {len(df)} runs of {controllers} controllers, {_payloads(df)}, torque steps and "
        f"sinusoids, two initial states{friction}; the gold standard is the Slotine–Li adaptive "
        "controller with the arm's true regressor):",
        " ".join(result.headline),
    ]
    labels = set(df["controller"])
    equivalence = arm.record.report.equivalence
    for a in ("afsmc", ARM_REFERENCE):
        if a in labels and GOLD in labels:
            rms = paired_comparison(df, a, GOLD, "rms_tail", equivalence=equivalence)
            tv = paired_comparison(df, a, GOLD, "u_tv", equivalence=equivalence)
            lines.append(
                f"{a} against {GOLD}: tail RMS {rms.interval_text()}, TV(u) "
                f"{tv.interval_text()}; {rms.improvement_text()} (estimates, not tests)."
            )
    return lines + friction_findings(arm, ratios)


def _tracking(arm: ResultSet) -> list:
    series = {}
    for label, run_id in nominal_run_ids(arm.metrics).items():
        frame = arm.timeseries(run_id)
        if frame is not None and len(frame) > 1:
            series[label] = frame
    if not series:
        return []
    figures = []
    for axis in (1, 2):
        figures.append(
            embed(
                draw_tracking(series, axis),
                f"arm-tracking-q{axis}",
                f"The arm: joint {axis} tracking q_d{axis} (nominal payload, at rest at q = 0)",
                f"Top: joint angle q{axis} of each controller and the reference q_d{axis}. "
                "Bottom: absolute tracking error on a log scale.",
            )
        )
    return figures


def arm_section(arm: ResultSet, key: str = "arm", title: str = "A second plant") -> Section:
    """The arm's section of the report.

    Parameters
    ----------
    arm : ResultSet
        The arm study's results.
    key, title : str
        The section's anchor and heading.

    Returns
    -------
    Section
    """
    section = Section(key, title)
    df = arm.metrics
    result = arm_verdict(arm)
    ratios = friction_ratios(arm)  # for the findings and the friction table alike
    unit = get_plant("arm").input_unit
    section.add(Paragraph(" ".join(arm_findings(arm, result, ratios))))
    section.add(
        dataclasses.replace(verdict_table(result), key="table-arm-verdict"),
        overall_table(df, key="table-arm-overall", input_unit=unit),
    )
    paired = friction_table(arm, ratios_all=ratios)
    if paired is not None:
        section.add(paired)
    for axis in scenario_axes(df, arm.record.axes):
        table = axis_table(df, axis, input_unit=unit)
        section.add(dataclasses.replace(table, key=f"table-arm-{table.key}", in_pdf=False))
    section.add(*_tracking(arm))
    section.add(
        Paragraph(
            f"Arm study: {arm.path} ({len(df)} runs). Its own report (afsmc-study report "
            f"{arm.path}) has the per-scenario statistics, the phase plots and every failure."
        )
    )
    return section
