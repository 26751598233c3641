"""The verdict: which controller is best where, at what cost, and how sure that is.

For each condition group of a study (:func:`condition_groups`; a group appears when the table
has runs in it) three questions are answered from the numbers:

- **tracking**: the lowest median tail RMS, a failed run counting as +∞ (so a controller that
  fails in more than half of the group cannot win); with the paired ratio to the runner-up;
- **control effort**: the same for TV(u), the total variation of u;
- a paired median ratio to the runner-up within ±1 % (:data:`EQUIVALENCE`) is a tie, and one
  above 1 (the runner-up better on the scenarios both ran) names no winner;
- **robustness**: the highest success rate, with its Wilson 95 % interval.

Then one-line findings: what adaptation changes (every ``X`` that has an ``X-noadapt``
companion), how the paper's method compares with the best tracker of each group, and where
each controller fails (counts by cause). Every comparison is paired by scenario
(:mod:`reports.statistics`) and the Wilcoxon p-values are Holm-corrected over all the
comparisons of the verdict together. Controllers and condition columns that a study adds
appear without any change here.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from reports.conditions import GROUPS, column, condition_groups
from reports.html import Paragraph, Section
from reports.statistics import (
    PairedComparison,
    Proportion,
    holm,
    paired_comparison,
    ratio_text,
    success_rate,
)
from reports.style import controller_order
from reports.tables import Table, format_number

__all__ = [
    "REAL_CONDITIONS",
    "Aspect",
    "Verdict",
    "group_sentences",
    "standing",
    "verdict",
    "verdict_section",
    "verdict_table",
]

ASPECTS = {"tracking": ("rms_tail", "median tail RMS", "rad"), "effort": ("u_tv", "TV(u)", "N")}
ADAPTIVE = "afsmc"
"""The paper's method, compared with the best tracker of each group."""
EQUIVALENCE = 0.01
"""Practical-equivalence margin: a paired median ratio within 1 ± this (±1 %) is a tie, and
names no winner whatever its p-value."""


@dataclass
class Aspect:
    """The best controller of one group for one aspect, and how sure that is."""

    group: str
    aspect: str
    best: list[str]
    value: str
    comparison: PairedComparison | None = None
    rates: dict[str, Proportion] = field(default_factory=dict)


@dataclass
class Verdict:
    """Everything the verdict section and the README findings show."""

    n_runs: int
    groups: list[tuple[str, str, int]]
    aspects: list[Aspect]
    findings: list[str]
    comparisons: list[PairedComparison]


def _median_with_failures(rows: pd.DataFrame, metric: str) -> pd.Series:
    values = pd.to_numeric(rows[metric], errors="coerce").astype(float)
    values = values.where(rows["success"].astype(bool) & np.isfinite(values), np.inf)
    medians = values.groupby(rows["controller"]).median()
    return medians.reindex(controller_order(rows["controller"]))


def _ranked(rows: pd.DataFrame, metric: str) -> list[str]:
    medians = _median_with_failures(rows, metric)
    finite = medians[np.isfinite(medians)]
    return list(finite.sort_values(kind="stable").index)


def _comparison_text(c: PairedComparison) -> str:
    won = f"lower in {c.wins_a} of {c.n_pairs} paired scenarios (a failure loses)"
    if not np.isfinite(c.p_holm):
        return f"ratio to {c.b} {c.interval_text()}; {won}; too few scenarios to test"
    sure = "significant" if c.significant else "not significant"
    return (
        f"ratio to {c.b} {c.interval_text()}; {won}; Holm-adjusted Wilcoxon p {_p(c.p_holm)} "
        f"({sure} at 5 %)"
    )


REAL_CONDITIONS = ("sensor noise", "rigid plant", "saturation")
"""Groups a second table (the realism study) contributes to the verdict."""


def verdict(df: pd.DataFrame, *, seed: int = 0, real: pd.DataFrame | None = None) -> Verdict:
    """The verdict of a metrics table (an augmented table with ``rms_tail``).

    Parameters
    ----------
    df : DataFrame
        One row per run: ``controller``, ``success``, ``rms_tail``, ``u_tv``, ``cause`` and
        the scenario columns.
    seed : int
        Seeds the bootstrap intervals and permutation tests.
    real : DataFrame, optional
        A second table (the realism study's) from which the groups of
        :data:`REAL_CONDITIONS` are taken when ``df`` has none of its own.

    Returns
    -------
    Verdict
    """
    groups = condition_groups(df)
    if real is not None:
        present = {name for name, _, _ in groups}
        groups += [
            (name, f"{definition} (realism study)", rows)
            for name, definition, rows in condition_groups(real)
            if name in REAL_CONDITIONS and name not in present
        ]
    aspects: list[Aspect] = []
    wanted: list[tuple[str, str, str]] = []
    where: list[tuple[int, pd.DataFrame]] = []
    for name, _, rows in groups:
        for aspect, (metric, title, unit) in ASPECTS.items():
            ranked = _ranked(rows, metric) if metric in rows.columns else []
            if not ranked:
                aspects.append(Aspect(name, aspect, [], "no controller succeeds in half the runs"))
                continue
            median = _median_with_failures(rows, metric)[ranked[0]]
            value = f"{title} {format_number(median)} {unit}"
            aspects.append(Aspect(name, aspect, ranked[:1], value))
            if len(ranked) > 1:
                wanted.append((ranked[0], ranked[1], metric))
                where.append((len(aspects) - 1, rows))
        rates = {str(label): success_rate(g["success"]) for label, g in rows.groupby("controller")}
        top = max(r.rate for r in rates.values())
        best = [label for label in controller_order(rates) if rates[label].rate == top]
        aspects.append(Aspect(name, "robustness", best, rates[best[0]].text(), rates=rates))
    extra = _extra_comparisons(df, groups, aspects)
    found = _run_comparisons(df, where, wanted, extra, seed)
    for (index, _), comparison in zip(where, found, strict=False):
        aspects[index].comparison = comparison
    findings = _adaptation_findings(found[len(where) :], extra)
    findings += _failure_findings(df)
    return Verdict(
        n_runs=len(df),
        groups=[(name, definition, _n_scenarios(rows)) for name, definition, rows in groups],
        aspects=aspects,
        findings=findings,
        comparisons=found,
    )


def _n_scenarios(rows: pd.DataFrame) -> int:
    return int(rows.groupby("controller").size().max())


def _extra_comparisons(
    df: pd.DataFrame, groups: list, aspects: list[Aspect]
) -> list[tuple[str, str, str, pd.DataFrame, str]]:
    labels = set(df["controller"])
    extra = []
    for label in controller_order(labels):
        if f"{label}-noadapt" in labels:
            for metric in ("rms_tail", "u_tv"):
                extra.append((label, f"{label}-noadapt", metric, df, "all scenarios"))
    if ADAPTIVE in labels:
        for (name, _, rows), aspect in zip(groups, aspects[::3], strict=True):
            if aspect.best and aspect.best[0] != ADAPTIVE:
                extra.append((ADAPTIVE, aspect.best[0], "rms_tail", rows, name))
    return extra


def _run_comparisons(df, where, wanted, extra, seed) -> list[PairedComparison]:
    # one Holm family: the group comparisons and the findings, each on its own rows
    found = [
        paired_comparison(rows, a, b, m, seed=seed + i)
        for i, ((_, rows), (a, b, m)) in enumerate(zip(where, wanted, strict=True))
    ]
    found += [
        paired_comparison(rows, a, b, m, seed=seed + len(found) + i)
        for i, (a, b, m, rows, _) in enumerate(extra)
    ]
    adjusted = holm([c.p_value for c in found])
    return [replace(c, p_holm=float(q)) for c, q in zip(found, adjusted, strict=True)]


def _adaptation_findings(found: list[PairedComparison], extra: list) -> list[str]:
    lines = []
    for c, (_, _, metric, _, scope) in zip(found, extra, strict=True):
        change = c.b.endswith("-noadapt")
        low, high = (ratio_text(v, 3, True if change else None) for v in c.ratio_range)
        what = "tail RMS" if metric == "rms_tail" else "TV(u)"
        if c.b.endswith("-noadapt"):
            lines.append(
                f"Adaptation ({c.a} against {c.b}, {scope}): adapting changes the {what} by "
                f"{c.interval_text(as_change=True)} (median), from {low} to {high} scenario by "
                f"scenario over the {c.n_both_ok} scenarios where both "
                f"succeeded; {c.a} failed in {c.n_a_failed + c.n_both_failed}, {c.b} in "
                f"{c.n_b_failed + c.n_both_failed} of {c.n_pairs}; Holm-adjusted p "
                f"{_p(c.p_holm)}."
            )
        elif c.n_both_ok == 0:
            lines.append(
                f"{c.a} against the best tracker {c.b} ({scope}): no scenario where both "
                f"succeeded ({c.a} failed in {c.n_a_failed + c.n_both_failed} of {c.n_pairs}, "
                f"{c.b} in {c.n_b_failed + c.n_both_failed})."
            )
        else:
            lines.append(
                f"{c.a} against the best tracker {c.b} ({scope}): tail RMS ratio "
                f"{c.interval_text()}, per scenario {low} to {high} over {c.n_both_ok} "
                f"scenarios where both succeeded; {c.a} is better in {c.wins_a} of "
                f"{c.n_pairs} scenarios."
            )
    return lines


def _p(p: float) -> str:
    return "untestable" if not np.isfinite(p) else f"{p:.2g}"


def _failure_findings(df: pd.DataFrame) -> list[str]:
    failed = df[~df["success"].astype(bool)]
    clean = []
    lines = []
    for label in controller_order(df["controller"]):
        n = int((df["controller"] == label).sum())
        mine = failed[failed["controller"] == label]
        if mine.empty:
            clean.append(label)
            continue
        causes = column(mine, "cause", "unknown").astype(str).replace("", "unknown").value_counts()
        parts = ", ".join(f"{count} {cause}" for cause, count in causes.items())
        where = _where_failed(mine)
        lines.append(f"{label} fails in {len(mine)} of {n} runs ({parts}){where}.")
    if clean:
        names = ", ".join(clean)
        lines.append(f"No failure: {names}.")
    return lines


def _where_failed(mine: pd.DataFrame) -> str:
    parts = []
    for name, _, mask in GROUPS:
        k = int(mask(mine).sum())
        if k:
            parts.append(f"{k} {name}")
    return f"; by condition (groups overlap): {', '.join(parts)}" if parts else ""


def _tied(best: list[str], n: int) -> str:
    if len(best) == n > 1:
        return f"all {n} controllers"
    return " = ".join(best)


def verdict_table(result: Verdict) -> Table:
    """The verdict as a table: one row per condition group, one column per aspect."""
    rows = []
    by = {(a.group, a.aspect): a for a in result.aspects}
    for name, _, n in result.groups:
        cells: list = [(name, f"{n} scenarios")]
        for aspect in ("tracking", "effort", "robustness"):
            a = by[(name, aspect)]
            if not a.best:
                cells.append(("none", a.value))
                continue
            if aspect == "robustness":
                cells.append((_tied(a.best, len(a.rates)), a.value))
                continue
            c = a.comparison
            detail = a.value if c is None else f"{a.value}; {_comparison_text(c)}"
            state = standing(c)
            head = a.best[0] if state == "winner" or c is None else f"tie: {c.a} = {c.b}"
            if state == "reversed" and c is not None:
                head = f"no winner: {c.a} (group median) or {c.b} (paired)"
            cells.append((head, detail))
        rows.append(cells)
    return Table(
        "table-verdict",
        "Best controller per condition group (paired by scenario, 95 % intervals)",
        ["condition", "tracking (tail RMS)", "control effort (TV(u))", "robustness (success)"],
        rows,
        note="; ".join(f"{name}: {definition}" for name, definition, _ in result.groups)
        + ". Medians count a failed run as +∞. Ratios: median of the per-scenario ratio over "
        "the scenarios both succeeded, BCa bootstrap 95 % interval; success: Wilson 95 % interval.",
    )


def _tied_with(c: PairedComparison) -> bool:
    """Not significant and the interval holds 1 (or there is none): no winner to name."""
    inside = c.ci is None or c.ci[0] <= 1.0 <= c.ci[1]
    return not c.significant and inside


def standing(c: PairedComparison | None) -> str:
    """How the group-median winner ``c.a`` stands against the runner-up ``c.b``, paired.

    Returns
    -------
    str
        ``"tie"`` when the paired median ratio lies within 1 ± :data:`EQUIVALENCE`,
        ``"reversed"`` when it exceeds 1 + :data:`EQUIVALENCE` (the runner-up is better on the
        scenarios both ran: the two orderings disagree, so no winner is named), else
        ``"winner"`` (also without a comparison or a finite ratio).
    """
    if c is None or not np.isfinite(c.median_ratio):
        return "winner"
    if abs(c.median_ratio - 1.0) <= EQUIVALENCE:
        return "tie"
    return "reversed" if c.median_ratio > 1.0 else "winner"


def group_sentences(result: Verdict) -> list[str]:
    """One sentence per condition group: the best for tracking, effort and robustness."""
    by = {(a.group, a.aspect): a for a in result.aspects}
    lines = []
    for name, _, n in result.groups:
        parts = []
        for aspect, verb in (("tracking", "tracks best"), ("effort", "uses the least effort")):
            a = by[(name, aspect)]
            if not a.best:
                parts.append(f"no controller {verb.split()[0]} in half the runs")
                continue
            c = a.comparison
            detail = a.value
            if c is not None:
                sure = (
                    ""
                    if c.significant
                    else ", untestable"
                    if not np.isfinite(c.p_holm)
                    else ", not significant after Holm"
                )
                detail += (
                    f"; ratio to {c.b} {c.interval_text()}, paired over the "
                    f"{c.n_both_ok} scenarios where both held{sure}"
                )
            state = standing(c)
            if c is not None and state == "tie":
                parts.append(
                    f"{c.a} and {c.b} tie on {aspect} (within the ±{100 * EQUIVALENCE:g} % "
                    f"equivalence margin; {detail})"
                )
                continue
            if c is not None and state == "reversed":
                parts.append(
                    f"no {aspect} winner: {c.a} has the lower group median but {c.b} is "
                    f"better paired ({detail})"
                )
                continue
            tie = f", not distinguishable from {c.b}" if c is not None and _tied_with(c) else ""
            parts.append(f"{a.best[0]} {verb}{tie} ({detail})")
        r = by[(name, "robustness")]
        parts.append(f"most robust: {_tied(r.best, len(r.rates))}, {r.value}")
        lines.append(f"{name.capitalize()} ({n} scenarios): " + "; ".join(parts) + ".")
    return lines


def verdict_section(
    df: pd.DataFrame, *, seed: int = 0, real: pd.DataFrame | None = None
) -> Section:
    """The report's verdict section (anchor ``verdict``) for the metrics table ``df``.

    ``real`` (the realism study's table, if any) adds its sensor-noise, rigid-plant and
    saturation groups.
    """
    section = Section("verdict", "Verdict")
    if "success" not in df.columns or "rms_tail" not in df.columns:
        return section.note("The table has no success / rms_tail columns; no verdict.")
    result = verdict(df, seed=seed, real=real)
    section.add(*(Paragraph(text) for text in group_sentences(result)))
    section.add(verdict_table(result))
    section.add(Paragraph("Findings:"), *(Paragraph(text) for text in result.findings))
    return section.add(
        Paragraph(
            f"All {len(result.comparisons)} paired comparisons above form one family for "
            "Holm's correction; Wilcoxon signed-rank tests on log ratios by a seeded "
            "permutation test (9999 resamples; its smallest p is 1e-4, so adjusted values near "
            "1e-4 × the number of tests are at that floor).",
            note=True,
        )
    )
