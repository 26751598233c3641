"""The verdict: a headline, one compact table, and the evidence behind them.

For each condition group of a study (:func:`reports.stats.conditions.condition_groups`; a group
appears when the table has runs in it) three questions are answered from the numbers:

- **tracking**: the lowest median tail RMS, a failed run counting as +∞ (so a controller that
  fails in more than half of the group cannot win), checked against the runner-up paired by
  scenario;
- **control effort**: the same for TV(u), the total variation of u;
- **robustness**: the highest success rate.

A paired median ratio within 1 ± the study's equivalence margin (``[report] equivalence``,
default :data:`EQUIVALENCE`, ±1 %) is a **tie** and names no winner whatever its p-value;
one above 1 + margin (the runner-up better on the scenarios both ran) names **no winner**: a
winner's sentence always agrees with its paired ratio. Every interval rests on the study's
independent units (:mod:`reports.stats.units`) and says how many; see
:mod:`reports.stats.statistics`.

The headline (:func:`headline`, at most five sentences) says who holds everything, who tracks
best at no more effort than the reference controller (``[report] reference``, default the
first controller), what adaptation changes, and where the reference stands among all
controllers (:mod:`reports.stats.profiles`).

Holm's correction is applied per table: the tests on the study's own table form one family
(the README's findings show exactly these), and the groups a linked realism study adds form a
second. Controllers and condition columns that a study adds appear without any change here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from reports.data.input_units import frame_input_unit
from reports.render.figures import EmbeddedFigure
from reports.render.html import Paragraph, Section
from reports.render.tables import INPUT_METRICS, Table
from reports.render.words import join_words
from reports.stats.conditions import GROUPS, column, condition_groups
from reports.stats.pairing import STUDY_AXES
from reports.stats.profiles import Profile, performance_profile, profile_figure, study_units
from reports.stats.statistics import (
    MIN_UNITS,
    PairedComparison,
    Proportion,
    holm,
    number_text,
    paired_comparison,
    ratio_text,
    scenario_columns,
    success_rate,
    units_text,
)
from reports.stats.units import declared_units, signature_units
from reports.style import controller_order

__all__ = [
    "EQUIVALENCE",
    "REAL_CONDITIONS",
    "Aspect",
    "Verdict",
    "headline",
    "improvement_table",
    "standing",
    "verdict",
    "verdict_section",
    "verdict_table",
    "within_columns",
]

ASPECTS = {"tracking": ("rms_tail", "median tail RMS", "rad"), "effort": ("u_tv", "TV(u)", "N")}
EQUIVALENCE = 0.01
"""Default practical-equivalence margin: a paired median ratio within 1 ± this (±1 %) is a
tie, and names no winner whatever its p-value."""
REAL_CONDITIONS = ("sensor noise", "rigid plant", "saturation")
"""Groups a second table (the realism study) contributes to the verdict."""
_WITHIN_TAU = 2.0
"""The headline's "within a factor of the best" (performance profile at τ = 2)."""


@dataclass
class Aspect:
    """The best controller of one group for one aspect, and how sure that is.

    Attributes
    ----------
    group : str
        The condition group's name.
    aspect : str
        ``"tracking"``, ``"effort"`` or ``"robustness"``.
    best : list of str
        Tracking and effort: the controller of the lowest median (a failed run counting as
        +∞), empty when no controller has a finite one; robustness: every controller of the
        highest success rate.
    value : str
        The best's number as text (e.g. its median tail RMS with the unit, or its success
        rate), or why there is none.
    comparison : PairedComparison or None
        The best against the runner-up, paired (None: no runner-up, or robustness).
    rates : dict of str to Proportion
        Robustness: each controller's success rate (empty for the other aspects).
    """

    group: str
    aspect: str
    best: list[str]
    value: str
    comparison: PairedComparison | None = None
    rates: dict[str, Proportion] = field(default_factory=dict)


@dataclass
class Verdict:
    """Everything the verdict section and the README findings show.

    Attributes
    ----------
    n_runs : int
        Runs in the study's table.
    groups : list of (name, definition, scenarios, units, family)
        Each condition group, its number of scenarios and independent units, and the Holm
        family of its tests (``"study"`` or ``"realism"``).
    aspects : list of Aspect
        Three per group: tracking, effort, robustness.
    findings : list of str
        Further one-line findings (adaptation, the reference against each group's best
        tracker, failures).
    comparisons : list of PairedComparison
        Every test of the study family, Holm-adjusted together.
    headline : list of str
        At most five sentences.
    reference : str
        The reference controller.
    equivalence : float
        The equivalence margin used.
    improvements : list of PairedComparison
        The reference against every other controller (tail RMS and TV(u)), for the
        probability-of-improvement table (no test, estimates with intervals).
    profiles : list of Profile
        Performance profiles of tail RMS and TV(u).
    families : dict of str to int
        Holm family → number of tests in it.
    """

    n_runs: int
    groups: list[tuple[str, str, int, int, str]]
    aspects: list[Aspect]
    findings: list[str]
    comparisons: list[PairedComparison]
    headline: list[str] = field(default_factory=list)
    reference: str = ""
    equivalence: float = EQUIVALENCE
    improvements: list[PairedComparison] = field(default_factory=list)
    profiles: list[Profile] = field(default_factory=list)
    families: dict[str, int] = field(default_factory=dict)


def within_columns(df: pd.DataFrame, within_cell: Sequence[str]) -> list[str]:
    """The table columns of the declared within-cell axes (axis names or their columns).

    Parameters
    ----------
    df : DataFrame
        The metrics table.
    within_cell : sequence of str
        Axis names (keys of :data:`reports.stats.pairing.STUDY_AXES`) or columns of ``df``.

    Returns
    -------
    list of str
        The columns, each once, in the order given: an axis contributes those of its
        columns that ``df`` has.

    Raises
    ------
    ValueError
        If an entry is neither a known axis nor a column of ``df``.
    """
    out: list[str] = []
    for name in within_cell:
        if name in STUDY_AXES:
            out += [c for c in STUDY_AXES[name] if c in df.columns]
        elif name in df.columns:
            out.append(name)
        else:
            raise ValueError(
                f"within_cell: {name!r} is neither an axis nor a column; expected one of "
                f"{', '.join(sorted(STUDY_AXES))}"
            )
    return list(dict.fromkeys(out))


def _median_with_failures(rows: pd.DataFrame, metric: str) -> pd.Series:
    values = pd.to_numeric(rows[metric], errors="coerce").astype(float)
    values = values.where(rows["success"].astype(bool) & np.isfinite(values), np.inf)
    medians = values.groupby(rows["controller"]).median()
    return medians.reindex(controller_order(rows["controller"]))


def _ranked(rows: pd.DataFrame, metric: str) -> list[str]:
    medians = _median_with_failures(rows, metric)
    finite = medians[np.isfinite(medians)]
    return list(finite.sort_values(kind="stable").index)


def _first_controller(df: pd.DataFrame) -> str:
    order = df.sort_values("index")["controller"] if "index" in df.columns else df["controller"]
    return str(order.iloc[0])


def _group_units(rows: pd.DataFrame, within: Sequence[str]) -> int:
    """Independent units of a group: scenarios whose every outcome repeats count once."""
    if "rms_tail" not in rows.columns or rows.empty:
        return 0
    _, ids = study_units(rows, "rms_tail", within=within)
    return int(np.unique(ids).size)


def _rates(rows: pd.DataFrame, within: Sequence[str]) -> dict[str, Proportion]:
    """Each controller's success rate, its interval over the controller's own units."""
    rates = {}
    for label, g in rows.groupby("controller"):
        ok = g["success"].fillna(False).to_numpy(bool)
        if within:
            units = declared_units(g[scenario_columns(g)], [c for c in within if c in g])
        else:
            outcome = pd.to_numeric(column(g, "rms_tail", np.nan), errors="coerce")
            units = signature_units([outcome.to_numpy(float)], [ok])
        rates[str(label)] = success_rate(pd.Series(ok), units=units)
    return rates


def verdict(
    df: pd.DataFrame,
    *,
    seed: int = 0,
    real: pd.DataFrame | None = None,
    reference: str | None = None,
    equivalence: float = EQUIVALENCE,
    within_cell: Sequence[str] = (),
) -> Verdict:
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
        :data:`REAL_CONDITIONS` are taken when ``df`` has none of its own (their tests form a
        Holm family of their own).
    reference : str, optional
        The reference controller of the headline and the improvement table (default the
        first controller of the table).
    equivalence : float
        The practical-equivalence margin (a ratio within 1 ± it is a tie).
    within_cell : sequence of str
        Axes (or columns) whose values are repeats within one independent unit; empty:
        units are detected from the outcomes.

    Returns
    -------
    Verdict

    Raises
    ------
    ValueError
        If ``reference`` is not a controller of the table, ``equivalence`` is outside
        [0, 0.5), or a ``within_cell`` entry is unknown.
    """
    labels = controller_order(df["controller"])
    reference = _first_controller(df) if reference is None else reference
    if reference not in labels:
        raise ValueError(
            f"reference: got {reference!r}, expected a controller of the study "
            f"({', '.join(labels)})"
        )
    if not 0.0 <= equivalence < 0.5:
        raise ValueError(f"equivalence: got {equivalence!r}, expected a number in [0, 0.5)")
    within = within_columns(df, within_cell)
    groups = [(n, d, r, "study") for n, d, r in condition_groups(df)]
    if real is not None:
        present = {name for name, _, _, _ in groups}
        groups += [
            (name, f"{definition} (realism study)", rows, "realism")
            for name, definition, rows in condition_groups(real)
            if name in REAL_CONDITIONS and name not in present
        ]
    aspects: list[Aspect] = []
    tests: list[tuple[int | None, str, str, str, pd.DataFrame, str]] = []
    for name, _, rows, family in groups:
        for aspect, (metric, title, unit) in ASPECTS.items():
            ranked = _ranked(rows, metric) if metric in rows.columns else []
            if not ranked:
                aspects.append(Aspect(name, aspect, [], "no controller succeeds in half the runs"))
                continue
            median = _median_with_failures(rows, metric)[ranked[0]]
            shown = frame_input_unit(rows) if metric in INPUT_METRICS else unit
            aspects.append(Aspect(name, aspect, ranked[:1], f"{title} {_num(median)} {shown}"))
            if len(ranked) > 1:
                tests.append((len(aspects) - 1, ranked[0], ranked[1], metric, rows, family))
        rates = _rates(rows, within)
        top = max(r.rate for r in rates.values())
        best = [label for label in controller_order(rates) if rates[label].rate == top]
        aspects.append(Aspect(name, "robustness", best, rates[best[0]].text(), rates=rates))
    extra = _extra_comparisons(df, groups, aspects, reference)
    tests += [(None, a, b, m, rows, "study") for a, b, m, rows, _ in extra]
    found = _run_tests(tests, seed, within)
    for (index, *_), comparison in zip(tests, found, strict=True):
        if index is not None:
            aspects[index].comparison = comparison
    study_found = [c for c, t in zip(found, tests, strict=True) if t[5] == "study"]
    n_groups_tests = sum(1 for t in tests if t[0] is not None)
    findings = _adaptation_findings(found[n_groups_tests:], extra, equivalence)
    findings += _failure_findings(df)
    improvements = [
        paired_comparison(
            df,
            reference,
            other,
            metric,
            seed=seed + 1000 + i,
            within=within,
            equivalence=equivalence,
            test=False,
        )
        for i, (other, metric) in enumerate(
            (o, m) for o in labels if o != reference for m in ("rms_tail", "u_tv")
        )
        if metric in df.columns
    ]
    profiles = [performance_profile(df, m, within=within) for m in _aspect_metrics(df)]
    result = Verdict(
        n_runs=len(df),
        groups=[
            (name, definition, _n_scenarios(rows), _group_units(rows, within), family)
            for name, definition, rows, family in groups
        ],
        aspects=aspects,
        findings=findings,
        comparisons=study_found,
        reference=reference,
        equivalence=equivalence,
        improvements=improvements,
        profiles=profiles,
        families={
            family: sum(
                1
                for c, t in zip(found, tests, strict=True)
                if t[5] == family and math.isfinite(c.p_value)
            )
            for family in dict.fromkeys(t[5] for t in tests)
        },
    )
    result.headline = headline(result, df)
    return result


def _aspect_metrics(df: pd.DataFrame) -> list[str]:
    """The aspect metrics the table has (tail RMS, TV(u))."""
    return [metric for metric, _, _ in ASPECTS.values() if metric in df.columns]


def _num(value: float) -> str:
    return number_text(float(value))


def _n_scenarios(rows: pd.DataFrame) -> int:
    return int(rows.groupby("controller").size().max())


def _extra_comparisons(
    df: pd.DataFrame, groups: list, aspects: list[Aspect], reference: str
) -> list[tuple[str, str, str, pd.DataFrame, str]]:
    labels = set(df["controller"])
    extra = []
    for label in controller_order(labels):
        if f"{label}-noadapt" in labels:
            for metric in ("rms_tail", "u_tv"):
                extra.append((label, f"{label}-noadapt", metric, df, "all scenarios"))
    for (name, _, rows, family), aspect in zip(groups, aspects[::3], strict=True):
        if family == "study" and aspect.best and aspect.best[0] != reference:
            extra.append((reference, aspect.best[0], "rms_tail", rows, name))
    return extra


def _run_tests(tests: list, seed: int, within: Sequence[str]) -> list[PairedComparison]:
    """Each test on its own rows; Holm's correction within each family."""
    found = [
        paired_comparison(rows, a, b, m, seed=seed + i, within=within)
        for i, (_, a, b, m, rows, _) in enumerate(tests)
    ]
    for family in dict.fromkeys(t[5] for t in tests):
        members = [i for i, t in enumerate(tests) if t[5] == family]
        adjusted = holm([found[i].p_value for i in members])
        for i, q in zip(members, adjusted, strict=True):
            found[i] = replace(found[i], p_holm=float(q))
    return found


def standing(c: PairedComparison | None, equivalence: float = EQUIVALENCE) -> str:
    """How the group-median winner ``c.a`` stands against the runner-up ``c.b``, paired.

    Parameters
    ----------
    c : PairedComparison or None
    equivalence : float
        The practical-equivalence margin.

    Returns
    -------
    str
        ``"tie"`` when the paired median ratio lies within 1 ± ``equivalence``,
        ``"reversed"`` when it exceeds 1 + ``equivalence`` (the runner-up is better on the
        scenarios both ran: the two orderings disagree, so no winner is named), else
        ``"winner"`` (also without a comparison or a finite ratio).
    """
    if c is None or not np.isfinite(c.median_ratio):
        return "winner"
    if abs(c.median_ratio - 1.0) <= equivalence:
        return "tie"
    return "reversed" if c.median_ratio > 1.0 else "winner"


def _pct(margin: float) -> str:
    return f"±{100 * margin:g} %"


def headline(result: Verdict, df: pd.DataFrame) -> list[str]:
    """At most five plain sentences, generated from the numbers.

    Who holds everything; who tracks best at no more effort than the reference; what
    adaptation changes; where the reference stands among all controllers.

    Parameters
    ----------
    result : Verdict
        The verdict (its improvements and profiles).
    df : DataFrame
        The study's table.

    Returns
    -------
    list of str
    """
    ref, margin = result.reference, result.equivalence
    labels = controller_order(df["controller"])
    lines = []
    flags = df["success"].fillna(False).astype(bool)
    counts = {str(k): int(v) for k, v in flags.groupby(df["controller"]).sum().items()}
    sizes = {str(k): int(v) for k, v in df.groupby("controller").size().items()}
    held = [c for c in labels if counts[c] == sizes[c]]
    n = max(sizes.values())
    if held:
        verb = "holds" if len(held) == 1 else "hold"
        sentence = f"{join_words(held)} {verb} every one of the study's {n} scenarios"
    else:
        sentence = f"No controller holds every one of the {n} scenarios"
    if ref not in held:
        sentence += f"; {ref} holds {counts[ref]} of {sizes[ref]}"
    lines.append(sentence + ".")
    by = {(c.b, c.metric): c for c in result.improvements}
    lines.append(_equal_effort(ref, labels, by, counts, margin))
    adapt = next(
        (
            c
            for c in result.comparisons
            if (c.a, c.b, c.metric) == (ref, f"{ref}-noadapt", "rms_tail")
        ),
        None,
    )
    if adapt is not None:
        lines.append(_adaptation_sentence(adapt, margin))
    if result.profiles and not result.profiles[0].ratios.empty and len(labels) > 1:
        p = result.profiles[0]
        best_on = {c: p.share_within(c, 1.0) for c in p.ratios.columns}
        top = max(best_on, key=lambda c: best_on[c])
        units = len(p.ratios)
        mine = round(best_on[ref] * units)
        near = round(p.share_within(ref, _WITHIN_TAU) * units)
        sentence = (
            f"On tail RMS {ref} is the best of the {len(labels)} controllers on {mine} of the "
            f"study's {units} independent units and within {_WITHIN_TAU:g}× of the best on "
            f"{near}"
        )
        if top != ref:
            sentence += f"; {top} is best on the most, {round(best_on[top] * units)}"
        lines.append(sentence + ".")
    return lines[:5]


def _equal_effort(
    ref: str,
    labels: Sequence[str],
    by: dict[tuple[str, str], PairedComparison],
    held: dict[str, int],
    margin: float,
) -> str:
    """Who tracks best at no more effort (TV(u)) and no fewer successes than the reference."""
    holders: list[tuple[float, str, PairedComparison]] = []
    candidates: list[tuple[float, str, PairedComparison]] = []
    for other in labels:
        if other == ref or (other, "u_tv") not in by or (other, "rms_tail") not in by:
            continue
        effort, tracking = by[(other, "u_tv")], by[(other, "rms_tail")]  # ref / other
        if held[other] < held[ref] or not math.isfinite(effort.median_ratio):
            continue
        holders.append((1.0 / effort.median_ratio, other, tracking))
        if 1.0 / effort.median_ratio <= 1.0 + margin and math.isfinite(tracking.median_ratio):
            candidates.append((1.0 / tracking.median_ratio, other, tracking))
    scope = f"that hold at least as many scenarios as {ref}"
    if not candidates:
        if not holders:
            if any(o != ref and held[o] >= held[ref] for o in labels):
                return (
                    f"No controller that holds as many scenarios as {ref} shares a held "
                    "scenario with it to compare effort and tracking."
                )
            return f"No other controller holds as many scenarios as {ref}."
        more, other, closest = min(holders, key=lambda item: item[0])
        return (
            f"Every controller that holds at least as many scenarios as {ref} uses more "
            "control effort (paired TV(u)); the closest, "
            f"{other}, uses {ratio_text(more)} as much and has "
            f"{ratio_text(1.0 / closest.median_ratio)} {ref}'s tail RMS."
        )
    ratio, best, c = min(candidates, key=lambda item: item[0])
    if ratio >= 1.0 - margin:
        return (
            f"No controller that holds at least as many scenarios as {ref} with no more "
            f"control effort (paired TV(u)) tracks better than it beyond the {_pct(margin)} "
            "margin."
        )
    inverse = replace(
        c,
        median_ratio=1.0 / c.median_ratio,
        ci=None if c.ci is None else (1.0 / c.ci[1], 1.0 / c.ci[0]),
    )
    main, _, why = inverse.interval_text().partition(" (")
    return (
        f"Of the controllers {scope} with no more control effort (paired TV(u)), {best} tracks "
        f"best: its tail RMS is {main} {ref}'s ({why}."
    )


def _adaptation_sentence(c: PairedComparison, margin: float) -> str:
    change = c.interval_text(as_change=True)
    state = standing(c, margin)
    if state == "tie":
        verdict_text = f"a tie within the {_pct(margin)} equivalence margin"
    elif c.median_ratio < 1.0:
        verdict_text = "adaptation lowers it"
    else:
        verdict_text = "adaptation raises it"
    return f"Adaptation changes {c.a}'s tail RMS by {change}: {verdict_text}."


def _adaptation_findings(found: list[PairedComparison], extra: list, margin: float) -> list[str]:
    lines = []
    for c, (_, _, metric, _, scope) in zip(found, extra, strict=True):
        what = "tail RMS" if metric == "rms_tail" else "TV(u)"
        if c.b.endswith("-noadapt"):
            tie = " (a tie)" if standing(c, margin) == "tie" else ""
            lines.append(
                f"Adaptation ({c.a} against {c.b}, {scope}): adapting changes the {what} by "
                f"{c.interval_text(as_change=True)}{tie}; {c.a} failed in "
                f"{c.n_a_failed + c.n_both_failed}, {c.b} in {c.n_b_failed + c.n_both_failed} "
                f"of {c.n_pairs} scenarios; {c.p_text()}."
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
                f"{c.interval_text()}; {c.improvement_text()}; {c.p_text()}."
            )
    return lines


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
        lines.append(f"No failure: {', '.join(clean)}.")
    return lines


def _where_failed(mine: pd.DataFrame) -> str:
    parts = []
    for name, _, mask in GROUPS:
        k = int(mask(mine).sum())
        if k:
            parts.append(f"{k} {name}")
    return f"; by condition (groups overlap): {', '.join(parts)}" if parts else ""


def _tied(best: list[str], n: int) -> str:
    if len(best) == n == 2:
        return "both controllers"
    if len(best) == n > 1:
        return f"all {n} controllers"
    return " = ".join(best)


def _cell(a: Aspect, margin: float) -> tuple[str, str]:
    """A tracking / effort cell: the winner, "tie" or "no winner", and the paired ratio."""
    if not a.best:
        return ("none", a.value)
    c = a.comparison
    if c is None:
        return (a.best[0], f"{a.value}; the only controller")
    main, _, why = c.interval_text().partition(" (")
    ratio = f"{main} {c.b}'s" + (f" ({why}" if why else "")
    state = standing(c, margin)
    if state == "tie":
        return (f"tie: {c.a} = {c.b}", f"{ratio}, within {_pct(margin)}")
    if state == "reversed":
        return (
            "no winner",
            f"{c.a} has the lower group median, {c.b} the better paired ratio: {ratio}",
        )
    return (c.a, f"{ratio}; {c.p_text()}")


def verdict_table(result: Verdict) -> Table:
    """One row per condition group; tracking, effort and robustness cells.

    Parameters
    ----------
    result : Verdict
        The verdict (:func:`verdict`).

    Returns
    -------
    Table
        Anchor ``table-verdict``: per group its scenarios and units, the tracking and effort
        winners (or "tie", "no winner") with the paired ratio, and the most robust.
    """
    rows = []
    by = {(a.group, a.aspect): a for a in result.aspects}
    for name, _, n, units, family in result.groups:
        where = " (realism study)" if family == "realism" else ""
        cells: list = [(f"{name}{where}", f"{n} scenarios, {units_text(units)}")]
        for aspect in ("tracking", "effort"):
            cells.append(_cell(by[(name, aspect)], result.equivalence))
        r = by[(name, "robustness")]
        cells.append((_tied(r.best, len(r.rates)), r.value))
        rows.append(cells)
    return Table(
        "table-verdict",
        "Verdict: the best controller per condition (paired ratio to the runner-up, 95 % "
        "intervals over independent units)",
        ["condition", "tracking (tail RMS)", "control effort (TV(u))", "robustness (success)"],
        rows,
        note="; ".join(f"{name}: {definition}" for name, definition, *_ in result.groups)
        + ". Medians count a failed run as +∞. A ratio within "
        f"{_pct(result.equivalence)} of 1 is a tie; ratios are medians of per-unit ratios "
        "with BCa bootstrap intervals over units, success with Wilson intervals over units.",
    )


def improvement_table(
    result: Verdict | None = None,
    *,
    comparisons: Sequence[PairedComparison] | None = None,
    key: str = "table-improvement",
    scope: str = "paired over independent units",
) -> Table:
    """The reference against every other controller: ratios and probabilities of improvement.

    Parameters
    ----------
    result : Verdict, optional
        A verdict (its ``improvements``).
    comparisons : sequence of PairedComparison, optional
        Or the comparisons themselves (reference as ``a``; tail RMS and TV(u)).
    key : str
        The table's anchor.
    scope : str
        Ends the title (what the pairs are).

    Returns
    -------
    Table
    """
    found = list(comparisons if comparisons is not None else result.improvements if result else [])
    ref = found[0].a if found else (result.reference if result else "")
    rows = []
    by = {(c.b, c.metric): c for c in found}
    for other in dict.fromkeys(c.b for c in found):
        cells: list = [other]
        for metric in ("rms_tail", "u_tv"):
            c = by.get((other, metric))
            if c is None:
                cells += ["–", "–"]
                continue
            main = ratio_text(c.median_ratio) if math.isfinite(c.median_ratio) else "–"
            detail = c.interval_text().removeprefix(main).strip(" ()")
            cells.append((main, detail))
            p = c.improvement_text().split(") ", 1)[-1]
            if c.improvement_ci is not None:
                low, high = c.improvement_ci
                cells.append((f"{c.improvement:.2f}", f"{low:.2f}–{high:.2f}, {c.n_units} units"))
            else:
                cells.append((f"{c.improvement:.2f}", p.split("(")[-1].rstrip(")")))
        rows.append(cells)
    return Table(
        key,
        f"{ref} against each controller, {scope}",
        [
            "against",
            f"tail RMS: {ref} / other",
            f"P({ref} tracks better)",
            f"TV(u): {ref} / other",
            f"P({ref} uses less)",
        ],
        rows,
        note=(
            "Ratio: median over units of the per-unit ratio (BCa 95 % interval). "
            f"P(better): the probability that {ref} beats the other on a unit drawn at random "
            "(a failure loses; a pair within the equivalence margin, or two failures, counts "
            "½), with a percentile bootstrap 95 % interval over "
            f"units; none over fewer than {MIN_UNITS} units. Estimates, not tests."
        ),
    )


def _families_note(result: Verdict) -> str:
    parts = []
    for family, n in result.families.items():
        if family == "study":
            parts.append(
                f"the {n} Wilcoxon tests on the study's own table (group winners against "
                "runners-up, adaptation, the reference against each group's best tracker; the "
                "README's findings show the same family)"
            )
        else:
            parts.append(f"the {n} tests on the groups the {family} study adds")
    return (
        "Holm's correction: "
        + "; ".join(parts)
        + ". Signed-rank tests on the units' log ratios by a seeded permutation test (9999 "
        "resamples when 2ⁿ exceeds them, exhaustive otherwise); no test where the smallest "
        "achievable p exceeds 0.05 (five units or fewer). The intervals describe this grid's "
        "units, not a population of conditions: the Monte Carlo study samples one."
    )


def verdict_section(
    df: pd.DataFrame,
    *,
    seed: int = 0,
    real: pd.DataFrame | None = None,
    reference: str | None = None,
    equivalence: float = EQUIVALENCE,
    within_cell: Sequence[str] = (),
) -> Section:
    """The report's verdict section (anchor ``verdict``) for the metrics table ``df``.

    Parameters are those of :func:`verdict`. The section opens with the headline and the
    compact table; the performance profiles, the probability-of-improvement table and the
    further findings follow.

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
    reference : str, optional
        The reference controller of the headline and the improvement table (default the
        first controller of the table).
    equivalence : float
        The practical-equivalence margin (a ratio within 1 ± it is a tie).
    within_cell : sequence of str
        Axes (or columns) whose values are repeats within one independent unit; empty:
        units are detected from the outcomes.

    Returns
    -------
    Section
        The section; only a note when ``df`` has no ``success`` or ``rms_tail`` column.

    Raises
    ------
    ValueError
        As :func:`verdict` does.
    """
    section = Section("verdict", "Verdict")
    if "success" not in df.columns or "rms_tail" not in df.columns:
        return section.note("The table has no success / rms_tail columns; no verdict.")
    result = verdict(
        df,
        seed=seed,
        real=real,
        reference=reference,
        equivalence=equivalence,
        within_cell=within_cell,
    )
    section.add(Paragraph(" ".join(result.headline)), verdict_table(result))
    blocks: list[Paragraph | Table | EmbeddedFigure] = []
    if result.profiles and any(not p.ratios.empty for p in result.profiles):
        blocks.append(profile_figure(result.profiles))
    if result.improvements:
        blocks.append(improvement_table(result))
    section.add(*blocks)
    section.add(Paragraph("Further findings:"), *(Paragraph(text) for text in result.findings))
    return section.add(Paragraph(_families_note(result), note=True))
