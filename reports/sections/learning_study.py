"""The learning studies in the report: what each AFSMC learned, and what each element adds.

Reads the tables of the ``learning`` (exciting reference) and ``learning-paper`` (the paper's
reference) studies, whose runs carry the learning metrics (:mod:`study.sim.learning_metrics`).
Every number below is generated from those tables:

* :func:`learning_table`: per reference, pendulum mass and controller, runs held, median tail
  RMS, tail RMS adapting against adaptation off (paired by scenario, the median ratio and its
  range over the pairs), RMS(f − f̂)/RMS(f), RMS‖G − Ĝ‖/RMS‖G − G₀‖, the learned share of u,
  and min and mean ‖ξ‖² of each fuzzy system;
* :func:`learning_findings`: the issue's targets, each met or missed with its number, and
  what each element of ``afsmc-cl`` contributes (its ablation against the full design).

The adaptation-off twin of a controller is the run of the same registered controller with
``adaptation_scale = 0`` and no other parameter (``afsmc-noadapt`` for the paper's AFSMC,
``afsmc-cl noadapt`` for every ``afsmc-cl`` variant: with θ = 0 and M = 0 its basis plays
no part).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import pandas as pd

from reports.data.params import first_params
from reports.render.html import Paragraph
from reports.render.numbers import format_change, format_number, format_ratio
from reports.render.tables import Table
from study.design.scenarios import pair_columns

__all__ = [
    "F_TARGET",
    "GAIN_TARGET",
    "OFF_TARGET",
    "learning_findings",
    "learning_table",
    "paired_off_ratios",
]

F_TARGET = 0.5
"""RMS(f − f̂)/RMS(f) over the last half, exciting reference, nominal plant: at most this."""
GAIN_TARGET = 0.5
"""RMS‖G − Ĝ‖/RMS‖G − G₀‖ with m1 × 2: at most this."""
OFF_TARGET = 0.5
"""Tail RMS adapting over adaptation off, m1 × 2, paired: at most this (halved)."""


def _off_twin(table: pd.DataFrame, controller: str) -> str | None:
    """The label of ``controller``'s adaptation-off twin in ``table`` (module docstring)."""
    rows = table[table["controller"] == controller]
    if rows.empty:
        return None
    name = rows["controller_name"].iloc[0]
    for label, group in table[table["controller_name"] == name].groupby("controller", sort=False):
        if first_params(group) == {"adaptation_scale": 0}:
            return None if label == controller else str(label)
    return None


def paired_off_ratios(table: pd.DataFrame, controller: str) -> pd.DataFrame:
    """Tail RMS of ``controller`` over its adaptation-off twin's, one row per scenario.

    Parameters
    ----------
    table : DataFrame
        A learning study's metrics table (``controller``, ``controller_name``, ``params``,
        ``rms_tail`` and the scenario columns of :func:`study.design.scenarios.pair_columns`).
    controller : str
        The adapting controller's label.

    Returns
    -------
    DataFrame
        The scenario columns, ``on``, ``off`` and ``ratio`` (NaN where either run failed);
        empty without a twin.
    """
    twin = _off_twin(table, controller)
    keys = pair_columns(table.columns)  # the scenario's identity, declared once
    if twin is None:
        return pd.DataFrame(columns=[*keys, "on", "off", "ratio"])
    on = table[table["controller"] == controller][[*keys, "rms_tail"]]
    off = table[table["controller"] == twin][[*keys, "rms_tail"]]
    pairs = on.merge(off, on=keys, suffixes=("_on", "_off"))
    pairs = pairs.rename(columns={"rms_tail_on": "on", "rms_tail_off": "off"})
    pairs["ratio"] = pairs["on"] / pairs["off"]
    return pairs


def _median(values: pd.Series) -> float:
    values = values.dropna()
    return float(values.median()) if len(values) else math.nan


def _ratio_text(ratio: float) -> str:
    """A ratio as ``0.04×``, or as a change (``−4e−5 %``) where it rounds to 1×."""
    if math.isfinite(ratio) and abs(ratio - 1.0) < 5e-4:
        return format_change(ratio - 1.0)
    return format_ratio(ratio)


def _ratio_cell(pairs: pd.DataFrame) -> str:
    ratios = pairs["ratio"].dropna()
    if pairs.empty:
        return "–"
    if ratios.empty:
        return f"no pair held ({len(pairs)} pairs)"
    counted = (
        f"{len(ratios)} pairs"
        if len(ratios) == len(pairs)
        else (f"{len(ratios)} of {len(pairs)} pairs")
    )
    low, high = float(ratios.min()), float(ratios.max())
    near_one = all(abs(v - 1.0) < 5e-4 for v in (low, high))
    if len(ratios) == 1 or near_one or format_number(low) == format_number(high):
        return f"{_ratio_text(float(ratios.median()))} ({counted})"
    return (
        f"{_ratio_text(float(ratios.median()))} "
        f"({format_number(low)}–{format_number(high)}, {counted})"
    )


def learning_table(studies: Mapping[str, pd.DataFrame], key: str = "table-learning") -> list[Table]:
    """The learning metrics per m1 factor × controller, one table per reference.

    Parameters
    ----------
    studies : mapping
        Reference name (e.g. "exciting", "paper") → that learning study's metrics table.
    key : str
        Prefix of the tables' anchors (``<key>-<reference>``).

    Returns
    -------
    list of Table
        One table per reference, in the order of ``studies``; one row per m1 factor ×
        controller.
    """
    tables = []
    for reference, table in studies.items():
        rows = []
        for m1, by_mass in table.groupby("m1_factor", sort=True):
            for controller, group in by_mass.groupby("controller", sort=False):
                pairs = paired_off_ratios(by_mass, str(controller))
                held = group["success"].astype(bool)
                rows.append(
                    [
                        format_number(m1),
                        str(controller),
                        f"{int(held.sum())}/{len(group)}",
                        format_number(_median(group["rms_tail"])),
                        _ratio_cell(pairs),
                        format_number(_median(group["f_error_ratio"])),
                        format_number(_median(group["gain_mismatch_ratio"])),
                        format_number(_median(group["learned_share"])),
                        f"{format_number(_median(group['xi_f_min']))} / "
                        f"{format_number(_median(group['xi_f_mean']))}",
                        f"{format_number(_median(group['xi_g_min']))} / "
                        f"{format_number(_median(group['xi_g_mean']))}",
                    ]
                )
        tables.append(
            Table(
                f"{key}-{reference}",
                f"What each AFSMC learns, and what learning buys: the {reference} reference",
                [
                    "m1 factor",
                    "controller",
                    "held",
                    "tail RMS (rad)",
                    "tail RMS adapting / off (paired)",
                    "RMS(f − f̂)/RMS(f)",
                    "RMS‖G − Ĝ‖/RMS‖G − G₀‖",
                    "learned share of u",
                    "‖ξ_f‖² min / mean",
                    "‖ξ_G‖² min / mean",
                ],
                rows,
                note="Medians over the initial angles (last half of each 20 s run). The paired "
                "column divides each scenario's tail RMS by that of the same controller with "
                "adaptation_scale = 0 (afsmc-noadapt, afsmc-cl noadapt): median (range, pairs "
                "counted). RMS‖G − Ĝ‖/RMS‖G − G₀‖ is '–' on the nominal plant (G = G₀). The "
                "learned share is R_eq/(R_eq + R_h) of the RMS of the equivalent control and of "
                "the rest of u. The pairs describe these initial angles, not a population.",
            )
        )
    return tables


def _cell(table: pd.DataFrame, controller: str, m1: float, metric: str) -> float:
    rows = table[(table["controller"] == controller) & (table["m1_factor"] == m1)]
    return _median(rows[metric]) if len(rows) else math.nan


def _verdict(value: float, target: float) -> str:
    if not math.isfinite(value):
        return "not measured"
    return "met" if value <= target else "missed"


def learning_findings(
    studies: Mapping[str, pd.DataFrame], learner: str = "afsmc-cl", paper: str = "afsmc"
) -> list[Paragraph]:
    """The targets, met or missed with their numbers, and each element's contribution.

    Parameters
    ----------
    studies : mapping
        Reference name → learning study table; "exciting" carries the targets.
    learner, paper : str
        Labels of the learning AFSMC and the paper's AFSMC.

    Returns
    -------
    list of Paragraph
        The targets paragraph, then (when ``learner`` has ablations) each element's
        contribution, then (with a "paper" study running ``learner``) the paper reference's
        numbers; empty when there is no "exciting" study or ``learner`` is not in it.
    """
    out: list[Paragraph] = []
    table = studies.get("exciting")
    if table is None or learner not in set(table["controller"]):
        return out
    f_cl = _cell(table, learner, 1.0, "f_error_ratio")
    f_paper = _cell(table, paper, 1.0, "f_error_ratio")
    g_cl = _cell(table, learner, 2.0, "gain_mismatch_ratio")
    g_paper = _cell(table, paper, 2.0, "gain_mismatch_ratio")
    masses = table[table["m1_factor"] == 2.0]
    pairs_cl = paired_off_ratios(masses, learner)["ratio"].dropna()
    pairs_paper = paired_off_ratios(masses, paper)["ratio"].dropna()
    off_cl = float(pairs_cl.median()) if len(pairs_cl) else math.nan
    off_paper = float(pairs_paper.median()) if len(pairs_paper) else math.nan
    out.append(
        Paragraph(
            f"Exciting reference, nominal plant: {learner}'s f̂ leaves RMS(f − f̂)/RMS(f) = "
            f"{format_number(f_cl)} over the last half (target ≤ {F_TARGET:g}: "
            f"{_verdict(f_cl, F_TARGET)}); the paper's AFSMC {format_number(f_paper)}. With "
            f"m1 × 2, RMS‖G − Ĝ‖/RMS‖G − G₀‖ = {format_number(g_cl)} (target ≤ "
            f"{GAIN_TARGET:g}: {_verdict(g_cl, GAIN_TARGET)}); the paper's AFSMC "
            f"{format_number(g_paper)}. With m1 × 2, adapting against adaptation off divides "
            f"the tail RMS by {format_number(1 / off_cl) if off_cl > 0 else '–'} "
            f"({learner}, median of {len(pairs_cl)} paired scenarios; target: at least 2, "
            f"{_verdict(off_cl, OFF_TARGET)}); for the paper's AFSMC adapting changes it by "
            f"{format_change(off_paper - 1)} ({len(pairs_paper)} pairs)."
        )
    )
    ablations = [c for c in table["controller"].unique() if c.startswith(f"{learner} ")]
    parts = []
    for label in ablations:
        if _off_twin(table, learner) == label:
            continue
        rms_ratio = _cell(table, label, 2.0, "rms_tail") / _cell(table, learner, 2.0, "rms_tail")
        f_error = _cell(table, label, 1.0, "f_error_ratio")
        gain_error = _cell(table, label, 2.0, "gain_mismatch_ratio")
        parts.append(
            f"{label.removeprefix(learner + ' ')}: f error {format_number(f_error)}, "
            f"gain error {format_number(gain_error)}, "
            f"tail RMS {format_ratio(rms_ratio)} the full design's"
        )
    if parts:
        out.append(
            Paragraph(
                f"Each element of {learner} switched off in turn (exciting reference; f error "
                "nominal, gain error and tail RMS with m1 × 2, medians): "
                + "; ".join(parts)
                + f". The full design: f error {format_number(f_cl)}, gain error "
                f"{format_number(g_cl)}."
            )
        )
    paper_table = studies.get("paper")
    if paper_table is not None and learner in set(paper_table["controller"]):
        out.append(
            Paragraph(
                f"On the paper's single-sinusoid reference {learner}'s f error is "
                f"{format_number(_cell(paper_table, learner, 1.0, 'f_error_ratio'))} (nominal) "
                "and its gain error "
                f"{format_number(_cell(paper_table, learner, 2.0, 'gain_mismatch_ratio'))} "
                f"(m1 × 2); the paper's AFSMC's "
                f"{format_number(_cell(paper_table, paper, 1.0, 'f_error_ratio'))} and "
                f"{format_number(_cell(paper_table, paper, 2.0, 'gain_mismatch_ratio'))}."
            )
        )
    return out
