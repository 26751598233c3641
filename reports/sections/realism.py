"""The report's section "Under real conditions": the realism study beside the idealised case.

The realism study (``study/configs/realism.toml``) runs every controller on two true plants
(the paper's §6 model and a rigid rod, :mod:`afsmc.rigid_plant`), with three levels of sensor
noise and with and without a 25 N saturation, and records the carriage. A *condition* is one
(plant, noise, saturation) triple of its factorial part; the *idealised* condition is the
paper's plant without noise or saturation, the setting of the rest of the report. Per
controller and condition the tables give the success rate and the medians over the successful
runs (and over every run, for the carriage travel). Every ratio the section states is
**paired** (:mod:`reports.stats.pairing`): a condition's run against the run of the same scenario
(disturbance, masses, initial angle, …) in the other condition, over the scenarios where both
held, with the number of pairs and each side's successes; :func:`paired_table` gives them per
controller and comparison (:func:`comparisons`: rigid against paper plant, the largest
sensor noise against none, saturation against none). The explicit runs on a finite track
(``track_limit``) show which controllers keep the carriage on a real XY table.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from reports.render.figures import EmbeddedFigure, embed, new_figure, report_style
from reports.render.html import Paragraph
from reports.render.tables import Cell, Table, format_number, success_cell
from reports.render.words import join_words
from reports.sections import hardware
from reports.stats.pairing import (
    ConditionRatio,
    condition_ratio,
    ratio_cell,
    ratio_sentence,
    ratio_value_text,
)
from reports.style import controller_order, controller_style
from study.design.scenarios import AXIS_COLUMNS

__all__ = [
    "REALISM_METRICS",
    "RealismComparison",
    "comparisons",
    "condition_frame",
    "condition_table",
    "findings",
    "paired_ratios",
    "paired_table",
    "paper_case_table",
    "realism_blocks",
    "realism_figure",
]

REALISM_METRICS = ("rms_tail", "u_tv", "chatter_hf_share", "carriage_travel")
"""The medians shown per condition (tail RMS, TV(u), HF power share, carriage travel)."""

_IDEAL = ("paper", "none", "none")
_IDEAL_CONDITION = {"plant": "paper", "noise_q": 0.0, "u_max": math.inf}
_METRIC_NAMES = {"rms_tail": "tail RMS", "u_tv": "TV(u)"}
_CONDITION_AXES = ("plant", "measurement_noise", "u_max", "track_limit")
"""The axes a condition (or the factorial's endless track) fixes; the others vary within it."""
_AXIS_NOUNS = {
    "disturbance": "disturbances",
    "mass": "mass factors",
    "initial_angles": "initial angles",
    "Ts": "sample periods",
}
"""How the condition table's note counts an axis's levels (any other: ``<axis> levels``)."""


@dataclass(frozen=True)
class RealismComparison:
    """One condition against another, paired per controller (:func:`paired_ratios`).

    Attributes
    ----------
    header : str
        Column header of :func:`paired_table`.
    what : str
        The comparison, ``after`` first: ``"rigid against paper plant"``.
    scope : str
        The scenarios paired, plural: ``"noise-free, unsaturated scenarios"``.
    sides : (str, str)
        Where the ``before`` and ``after`` runs ran (``"on the paper plant"``).
    metric : str
        Metric column.
    before : dict
        The reference condition (column → value, :func:`condition_ratio`).
    after : dict
        The condition compared with it (column → value).
    within : dict
        The scope: the columns every paired run shares (column → value).
    paper_case : bool
        Only the paper's §6 case (one scenario) is paired.
    """

    header: str
    what: str
    scope: str
    sides: tuple[str, str]
    metric: str
    before: dict[str, Any]
    after: dict[str, Any]
    within: dict[str, Any]
    paper_case: bool = False


def _noise_label(q: float, qdot: float) -> str:
    if q == 0 and qdot == 0:
        return "none"
    return f"σq {format_number(q, 1)}, σq̇ {format_number(qdot, 1)}"


def _saturation_label(u_max: float) -> str:
    return "none" if math.isinf(u_max) else f"{format_number(u_max)} N"


def condition_frame(df: pd.DataFrame) -> pd.DataFrame:
    """The factorial runs of a realism table with ``noise``, ``saturation``, ``condition``.

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table (:func:`reports.data.result_set.augment`) with the ``plant`` column.

    Returns
    -------
    DataFrame
        Rows of ``scenario == "axes"`` on an endless track; ``condition`` is
        "plant · noise · saturation".
    """
    runs = df[df["scenario"] == "axes"].copy() if "scenario" in df.columns else df.copy()
    if "track_limit" in runs.columns:
        runs = runs[np.isinf(runs["track_limit"].astype(float))]
    runs["noise"] = [
        _noise_label(q, qd) for q, qd in zip(runs["noise_q"], runs["noise_qdot"], strict=True)
    ]
    runs["saturation"] = [_saturation_label(float(u)) for u in runs["u_max"]]
    runs["condition"] = [
        f"{p} · noise {n} · sat {s}"
        for p, n, s in zip(runs["plant"], runs["noise"], runs["saturation"], strict=True)
    ]
    return runs


def _conditions(runs: pd.DataFrame) -> list[tuple[str, str, str]]:
    keys = runs[["plant", "noise", "saturation", "noise_q", "u_max"]].drop_duplicates()
    keys = keys.sort_values(["plant", "noise_q", "u_max"], ascending=[True, True, False])
    return [
        (p, n, s) for p, n, s in zip(keys["plant"], keys["noise"], keys["saturation"], strict=True)
    ]


def _median(values: pd.Series) -> float:
    x = pd.to_numeric(values, errors="coerce").to_numpy(dtype=float)
    x = x[np.isfinite(x)]
    return float(np.median(x)) if x.size else math.nan


def _summary(runs: pd.DataFrame) -> dict[str, float]:
    ok = runs[runs["success"]]
    out = {metric: _median(ok[metric]) for metric in REALISM_METRICS if metric in ok.columns}
    out["carriage_travel"] = _median(runs["carriage_travel"])  # every run, failed or not
    out["success"] = float(runs["success"].mean()) if len(runs) else math.nan
    return out


def _ratio_to_ideal(
    mine: pd.DataFrame, condition: tuple[str, str, str], cell: pd.DataFrame, metric: str
) -> str:
    """The paired ratio of a condition's runs to the idealised ones: "×4 · 7/8 pairs"."""
    if condition == _IDEAL:
        return "reference"
    first = cell.iloc[0]
    after = {
        "plant": first["plant"],
        "noise_q": float(first["noise_q"]),
        "u_max": float(first["u_max"]),
    }
    main, detail = ratio_cell(
        condition_ratio(mine, metric, str(first["controller"]), _IDEAL_CONDITION, after)
    )
    return f"{main} · {detail}"


def _cells(runs: pd.DataFrame) -> dict[tuple[str, str, str, str], pd.DataFrame]:
    """Each (controller, plant, noise, saturation) → its runs, in the table's order (one
    grouping of the table instead of a selection per cell)."""
    groups = runs.groupby(["controller", "plant", "noise", "saturation"], sort=False)
    return {
        (str(label), str(plant), str(noise), str(saturation)): cell
        for (label, plant, noise, saturation), cell in groups
    }


def _within_condition(runs: pd.DataFrame) -> str:
    """``"2 disturbances × 2 mass factors × 2 initial angles"``: the levels of every axis that
    varies within a condition (:data:`study.design.scenarios.AXIS_COLUMNS` less the condition's
    own), counted over ``runs``."""
    parts = []
    for axis, columns in AXIS_COLUMNS.items():
        present = [c for c in columns if c in runs.columns]
        if axis in _CONDITION_AXES or not present:
            continue
        levels = len(runs[present].drop_duplicates())
        if levels > 1:
            parts.append(f"{levels} {_AXIS_NOUNS.get(axis, f'{axis} levels')}")
    return " × ".join(parts) if parts else "one scenario"


def condition_table(runs: pd.DataFrame) -> Table:
    """Per controller and condition: success, medians and their paired ratio to the ideal.

    Parameters
    ----------
    runs : DataFrame
        The factorial runs (:func:`condition_frame`).

    Returns
    -------
    Table
        Anchor ``table-realism-conditions``: one row per controller and condition (plant,
        noise, saturation), its successes, the medians of tail RMS, TV(u), HF power share
        (over its successful runs) and carriage travel (over every run), tail RMS and TV(u)
        each with the paired ratio to the controller's idealised condition.
    """
    rows: list[list[Any]] = []
    groups: list[int] = []
    cells = _cells(runs)
    by_controller = dict(iter(runs.groupby("controller", sort=False)))
    for label in controller_order(runs["controller"]):
        mine = by_controller[label]
        groups.append(len(rows))
        for key in _conditions(mine):
            plant, noise, saturation = key
            cell = cells[(label, plant, noise, saturation)]
            s = _summary(cell)
            rows.append(
                [
                    label if len(rows) == groups[-1] else "",
                    plant,
                    noise,
                    saturation,
                    success_cell(cell["success"]),
                    (format_number(s["rms_tail"]), _ratio_to_ideal(mine, key, cell, "rms_tail")),
                    (format_number(s["u_tv"]), _ratio_to_ideal(mine, key, cell, "u_tv")),
                    format_number(s["chatter_hf_share"], 2),
                    format_number(s["carriage_travel"]),
                ]
            )
    return Table(
        "table-realism-conditions",
        "Under real conditions: every controller per plant, sensor noise and saturation",
        [
            "controller",
            "plant",
            "sensor noise (rad, rad/s)",
            "saturation",
            "success",
            "tail RMS (rad)",
            "TV(u) (N)",
            "HF power share",
            "carriage travel (m)",
        ],
        rows,
        note=f"Medians over the successful runs of each condition ({_within_condition(runs)}); "
        "carriage travel (largest distance from the start) over every run. Second line: "
        "k× = the median over the independent units (pairs whose outcomes agree to six digits "
        "count once) of the per-unit ratio to the same "
        "scenario in the controller's idealised condition (paper plant, no noise, no "
        "saturation: the first row of each controller, 'reference'), with its bootstrap 95 % "
        "interval (the pairs' range, marked 'range', over fewer than 5 units or a degenerate "
        "sample), k/n = pairs where both held / scenarios paired, and the units. The "
        "medians of two rows are over different runs when their successes differ; the "
        "ratio is not.",
        group_rows=groups[1:],
    )


def _paper_case(df: pd.DataFrame) -> pd.DataFrame:
    q0 = np.isclose(df["q1_0"], 0.2) & np.isclose(df["q2_0"], 0.2)
    quiet = (df["disturbance_kind"] == "none") & (df["noise_q"] == 0) & (df["noise_qdot"] == 0)
    masses = (
        np.isclose(df["m1_factor"], 1)
        & np.isclose(df["m0_factor"], 1)
        & np.isclose(df["l_factor"], 1)
    )
    return df[q0 & quiet & masses & np.isinf(df["u_max"].astype(float))]


def paper_case_table(df: pd.DataFrame) -> Table:
    """The paper's §6 case per controller and plant, endless track and a finite one.

    The §6 case: q(0) = (0.2, 0.2) rad, nominal masses and length, no disturbance, no noise,
    no saturation.

    Parameters
    ----------
    df : DataFrame
        The whole realism table (the explicit scenarios included), with ``track_limit``.

    Returns
    -------
    Table
        Anchor ``table-realism-paper-case``: one row per controller and plant that ran the
        case on an endless track, its outcome and carriage, and whether the same run on the
        finite track held ("–" without one).
    """
    case = _paper_case(df)
    endless = case[np.isinf(case["track_limit"].astype(float))]
    finite = case[np.isfinite(case["track_limit"].astype(float))]
    limits = sorted({format_number(float(v)) for v in finite["track_limit"]})
    track_header = f"on a ±{' / '.join(limits)} m track" if limits else "finite track"
    durations = sorted({float(t) for t in case["T"]}) if "T" in case.columns else []
    duration = f", {' / '.join(format_number(t) for t in durations)} s" if durations else ""
    rows: list[list[Any]] = []
    for label in controller_order(case["controller"]):
        for plant in sorted(set(case["plant"])):
            run = endless[(endless["controller"] == label) & (endless["plant"] == plant)]
            track = finite[(finite["controller"] == label) & (finite["plant"] == plant)]
            if run.empty:
                continue
            r = run.iloc[0]
            on_track: Cell
            if track.empty:
                on_track = "–"
            else:
                t = track.iloc[0]
                on_track = (
                    "held" if t["success"] else ("left", f"at t = {format_number(t['t_fail'])} s")
                )
            rows.append(
                [
                    label,
                    plant,
                    "yes" if r["success"] else "no",
                    format_number(r["rms_tail"]),
                    format_number(r["u_tv"]),
                    format_number(r["chatter_hf_share"], 2),
                    format_number(r["carriage_travel"]),
                    format_number(r["carriage_speed_peak"]),
                    on_track,
                ]
            )
    return Table(
        "table-realism-paper-case",
        "The paper's §6 case on both plants, with the carriage",
        [
            "controller",
            "plant",
            "success",
            "tail RMS (rad)",
            "TV(u) (N)",
            "HF power share",
            "carriage travel (m)",
            "peak carriage speed (m/s)",
            track_header,
        ],
        rows,
        note="Nominal masses, q(0) = (0.2, 0.2) rad, no disturbance, no noise, no saturation"
        f"{duration}. Carriage travel = largest distance of the carriage from its start. "
        "Last column: the same run with the carriage limited to ±track_limit per axis "
        "from its start (leaving the track ends the run as a failure).",
    )


def comparisons(runs: pd.DataFrame) -> list[RealismComparison]:
    """The paired comparisons the section makes, those ``runs`` can make.

    Rigid against paper plant over the noise-free, unsaturated scenarios (tail RMS, TV(u))
    and in the paper's §6 case alone (tail RMS); the largest sensor noise of the table
    against none on the paper plant without saturation (TV(u), tail RMS); the tightest
    saturation against none on the paper plant without noise (tail RMS, TV(u)).

    Parameters
    ----------
    runs : DataFrame
        The factorial runs (:func:`condition_frame`).

    Returns
    -------
    list of RealismComparison
        In column order of :func:`paired_table`.
    """
    out: list[RealismComparison] = []
    plants = set(runs["plant"])
    noise_q = pd.to_numeric(runs["noise_q"], errors="coerce").astype(float)
    u_max = pd.to_numeric(runs["u_max"], errors="coerce").astype(float)
    quiet = {"noise_q": 0.0, "u_max": math.inf}
    if {"paper", "rigid"} <= plants:
        for metric, paper_case in (("rms_tail", False), ("u_tv", False), ("rms_tail", True)):
            out.append(
                RealismComparison(
                    header=f"rigid / paper plant{', §6 case' if paper_case else ''}: "
                    f"{_METRIC_NAMES[metric]}",
                    what="rigid against paper plant",
                    scope="scenarios of the paper's §6 case (nominal masses, q(0) = (0.2, "
                    "0.2) rad, no disturbance)"
                    if paper_case
                    else "noise-free, unsaturated scenarios",
                    sides=("on the paper plant", "on the rigid plant"),
                    metric=metric,
                    before={"plant": "paper"},
                    after={"plant": "rigid"},
                    within=quiet,
                    paper_case=paper_case,
                )
            )
    if "paper" in plants and (noise_q > 0).any():
        q = float(noise_q.max())
        qdot = float(runs.loc[noise_q == q, "noise_qdot"].iloc[0])
        level = f"σq {format_number(q, 1)} rad, σq̇ {format_number(qdot, 1)} rad/s"
        for metric in ("u_tv", "rms_tail"):
            out.append(
                RealismComparison(
                    header=f"noise σq {format_number(q, 1)} / none: {_METRIC_NAMES[metric]}",
                    what=f"sensor noise {level} against none",
                    scope="unsaturated scenarios on the paper plant",
                    sides=("without noise", "with noise"),
                    metric=metric,
                    before={"noise_q": 0.0},
                    after={"noise_q": q},
                    within={"plant": "paper", "u_max": math.inf},
                )
            )
    finite = u_max[np.isfinite(u_max)]
    if "paper" in plants and len(finite):
        u = float(finite.min())
        for metric in ("rms_tail", "u_tv"):
            out.append(
                RealismComparison(
                    header=f"{format_number(u)} N / no saturation: {_METRIC_NAMES[metric]}",
                    what=f"{format_number(u)} N saturation against none",
                    scope="noise-free scenarios on the paper plant",
                    sides=("unsaturated", "saturated"),
                    metric=metric,
                    before={"u_max": math.inf},
                    after={"u_max": u},
                    within={"plant": "paper", "noise_q": 0.0},
                )
            )
    return out


def paired_ratios(runs: pd.DataFrame, *, seed: int = 0) -> dict[tuple[str, str], ConditionRatio]:
    """Every controller's paired ratio for every comparison of :func:`comparisons`.

    Parameters
    ----------
    runs : DataFrame
        The factorial runs (:func:`condition_frame`).
    seed : int
        Seeds the bootstrap intervals.

    Returns
    -------
    dict
        (controller, comparison header) → :class:`reports.stats.pairing.ConditionRatio`.
    """
    out: dict[tuple[str, str], ConditionRatio] = {}
    case = _paper_case(runs)
    for label in controller_order(runs["controller"]):
        for c in comparisons(runs):
            rows = case if c.paper_case else runs
            if not (rows["controller"] == label).any():
                continue
            out[(label, c.header)] = condition_ratio(
                rows, c.metric, label, c.before, c.after, within=c.within, seed=seed
            )
    return out


def paired_table(
    runs: pd.DataFrame, ratios: dict[tuple[str, str], ConditionRatio] | None = None
) -> Table:
    """Controller × comparison: the paired ratio, its interval and the number of pairs.

    Parameters
    ----------
    runs : DataFrame
        The factorial runs (:func:`condition_frame`).
    ratios : dict, optional
        :func:`paired_ratios` of ``runs`` (computed when not given).

    Returns
    -------
    Table
        Anchor ``table-realism-paired``: one row per controller, one column per comparison
        of :func:`comparisons` ("–" where the controller has no ratio).
    """
    found = comparisons(runs)
    ratios = paired_ratios(runs) if ratios is None else ratios
    rows: list[list[Cell]] = []
    for label in controller_order(runs["controller"]):
        cells: list[Cell] = [label]
        for c in found:
            r = ratios.get((label, c.header))
            cells.append("–" if r is None else ratio_cell(r))
        rows.append(cells)
    scopes = "; ".join(dict.fromkeys(f"{c.what}: {c.scope}" for c in found))
    return Table(
        "table-realism-paired",
        "Under real conditions, paired: each condition against its reference, per controller",
        ["controller", *(c.header for c in found)],
        rows,
        note="k× = median over the independent units (pairs whose outcomes agree to six digits "
        "count once) of the per-unit ratio (the first condition's run over the same "
        "scenario's run in the second: same disturbance, masses, initial angle and every "
        "other axis); second line: its BCa bootstrap 95 % interval over units, or the pairs' "
        "range (marked 'range') over fewer than 5 units or when the bootstrap sample is "
        "degenerate, k/n = pairs where both held / scenarios paired, and the units. "
        f"Scopes: {scopes}.",
    )


def _controller_findings(
    label: str, found: list[RealismComparison], ratios: dict[tuple[str, str], ConditionRatio]
) -> str:
    """One controller's paired ratios: a clause per condition pair, its metrics together."""
    groups: dict[tuple[str, bool], list[tuple[RealismComparison, ConditionRatio]]] = {}
    for c in found:
        r = ratios.get((label, c.header))
        if r is not None:
            groups.setdefault((c.what, c.paper_case), []).append((c, r))
    sentences: list[str] = []
    for (_, paper_case), members in groups.items():
        (c, r), rest = members[0], members[1:]
        if paper_case:  # a clause of the comparison before it
            case = ", ".join(f"{_METRIC_NAMES[m.metric]} {ratio_value_text(v)}" for m, v in members)
            clause = f"in the paper's §6 case alone (one scenario): {case}"
            sentences[-1:] = ["; ".join([*sentences[-1:], clause])]
            continue
        text = ratio_sentence(
            r,
            what=c.what,
            scope=c.scope,
            sides=c.sides,
            metric_name=_METRIC_NAMES[c.metric],
            also=[(_METRIC_NAMES[m.metric], v) for m, v in rest],
        )
        sentences.append(text[0].upper() + text[1:] if sentences else text)
    return f"{label}: " + ". ".join(sentences) + "."


def _track_clause(finite: pd.DataFrame) -> str:
    """Per track limit of the §6 case's finite-track runs: who holds on it and who leaves it."""
    clauses = []
    for limit, runs in finite.groupby(finite["track_limit"].astype(float), sort=True):
        held = [str(c) for c in controller_order(runs[runs["success"]]["controller"])]
        left = [str(c) for c in controller_order(runs[~runs["success"]]["controller"])]
        track = f"on a ±{format_number(float(limit))} m track"
        if not left:
            clauses.append(f"{track} every controller run there holds ({join_words(held)})")
        elif not held:
            clauses.append(f"{track} every controller run there leaves it ({join_words(left)})")
        else:
            holds = "holds" if len(held) == 1 else "hold"
            leaves = "leaves" if len(left) == 1 else "leave"
            clauses.append(f"{track} {join_words(held)} {holds} and {join_words(left)} {leaves} it")
    return "; ".join(clauses)


def _carriage_sentence(df: pd.DataFrame) -> str | None:
    """The carriage in the paper's §6 case on the paper plant: how far each controller takes it
    on the endless track, and who holds on the finite tracks (None without the case)."""
    case = _paper_case(df)
    case = case[case["plant"] == "paper"]
    endless = case[np.isinf(case["track_limit"].astype(float))]
    if endless.empty:
        return None
    travel = endless.set_index("controller")["carriage_travel"].astype(float)
    duration = f", {format_number(float(endless['T'].iloc[0]))} s" if "T" in endless else ""
    text = (
        f"In the paper's §6 case (paper plant, endless track{duration}) the carriage travels "
        f"{format_number(travel.min())}–{format_number(travel.max())} m from its start "
        f"({', '.join(f'{k} {format_number(v)} m' for k, v in travel.items())})"
    )
    finite = case[np.isfinite(case["track_limit"].astype(float))]
    if len(finite):
        text += "; " + _track_clause(finite)
    return text + "."


def findings(
    df: pd.DataFrame,
    runs: pd.DataFrame,
    ratios: dict[tuple[str, str], ConditionRatio] | None = None,
) -> list[str]:
    """Plain sentences from the numbers: the carriage, then per controller the paired ratios.

    The carriage's sentence (when the table has the paper's §6 case on the paper plant): each
    controller's carriage travel on the endless track and, per finite track, which
    controllers hold on it and which leave it.

    Parameters
    ----------
    df : DataFrame
        The whole realism table (the explicit scenarios included).
    runs : DataFrame
        Its factorial runs (:func:`condition_frame`).
    ratios : dict, optional
        :func:`paired_ratios` of ``runs`` (computed when not given).

    Returns
    -------
    list of str
    """
    out: list[str] = []
    text = _carriage_sentence(df)
    if text:
        out.append(text)
    found = comparisons(runs)
    ratios = paired_ratios(runs) if ratios is None else ratios
    for label in controller_order(runs["controller"]):
        out.append(_controller_findings(label, found, ratios))
    return out


def realism_figure(runs: pd.DataFrame) -> EmbeddedFigure:
    """Success, tail RMS, TV(u) and carriage travel per condition, one line per controller.

    Parameters
    ----------
    runs : DataFrame
        The factorial runs (:func:`condition_frame`).

    Returns
    -------
    EmbeddedFigure
        The figure, anchor ``realism-conditions``: four panels over the conditions, the
        idealised one shaded.
    """
    conditions = _conditions(runs)
    noise_q = dict(zip(runs["noise"], runs["noise_q"], strict=True))
    ticks = [
        f"{p}\nσq {format_number(noise_q[n], 1)}\n{'u∞' if s == 'none' else s}"
        for p, n, s in conditions
    ]
    x = np.arange(len(conditions))
    panels = (
        ("success", "success rate", False),
        ("rms_tail", "tail RMS (rad)", True),
        ("u_tv", "TV(u) (N)", True),
        ("carriage_travel", "carriage travel (m)", True),
    )
    cells = _cells(runs)
    empty = runs.iloc[:0]
    summaries = {
        label: [_summary(cells.get((label, p, n, s), empty)) for p, n, s in conditions]
        for label in controller_order(runs["controller"])
    }
    with report_style():
        fig = new_figure(7.6)
        axes = fig.subplots(len(panels), 1, sharex=True)
        for ax, (metric, title, log) in zip(axes, panels, strict=True):
            for label in controller_order(runs["controller"]):
                values = [summary[metric] for summary in summaries[label]]
                style = controller_style(label)
                ax.plot(x, values, marker="o", markersize=3, **style)
            ax.set_ylabel(title)
            if log:
                ax.set_yscale("log")
            ax.axvspan(-0.5, 0.5, color="0.92", zorder=0)
        axes[0].set_ylim(-0.05, 1.05)
        fig.legend(
            *axes[0].get_legend_handles_labels(),
            loc="outside upper center",
            ncols=4,
            fontsize="small",
        )
        axes[-1].set_xticks(x, ticks, fontsize="x-small")
    return embed(
        fig,
        "realism-conditions",
        "Under real conditions: per plant, sensor noise and saturation",
        "Medians over the successful runs of each condition (carriage travel: over every run); "
        "shaded: the idealised condition (paper plant, no noise, no saturation). σq: noise on "
        f"the angles (rad){_rate_noise_words(runs)}; u∞: no saturation.",
    )


def _rate_noise_words(runs: pd.DataFrame) -> str:
    """How the rates' noise σq̇ relates to σq over the noisy conditions of ``runs``."""
    q = pd.to_numeric(runs["noise_q"], errors="coerce").astype(float)
    qdot = pd.to_numeric(runs["noise_qdot"], errors="coerce").astype(float)
    ratios = sorted({float(r) for r in (qdot / q)[q > 0]})
    if not ratios:
        return ""
    if len(ratios) > 1:
        return "; the rates' σq̇ differs between conditions (the condition table)"
    if ratios[0] == 1:
        return ", the same on the rates (rad/s)"
    return f", with {format_number(ratios[0])} times that on the rates (rad/s)"


def realism_blocks(df: pd.DataFrame, cutoff_hz: float = 25.0) -> list[Any]:
    """Every block of the section: findings, the paired table, the paper-case table, the
    figure, the condition table; then, when the study has them, the real drive and encoder's
    findings and tables and the sample-period sweep's (:mod:`reports.sections.hardware`).

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table of a realism study (with ``plant`` and ``track_limit``).
    cutoff_hz : float
        The study's chattering cut-off (``[metrics] chatter_cutoff_hz``), Hz.

    Returns
    -------
    list
        Paragraphs, tables and a figure, in order.
    """
    runs = condition_frame(df)
    ratios = paired_ratios(runs)
    blocks: list[Any] = [Paragraph(text) for text in findings(df, runs, ratios)]
    out = [
        *blocks,
        paired_table(runs, ratios),
        paper_case_table(df),
        realism_figure(runs),
        dataclasses.replace(condition_table(runs), in_pdf=False),
    ]
    design, sweep = hardware.design_frame(df), hardware.sweep_frame(df)
    out += [Paragraph(text) for text in hardware.hardware_findings(df, cutoff_hz)]
    if not design.empty:
        out += [hardware.hardware_table(design), hardware.chattering_table(design, cutoff_hz)]
    if not sweep.empty:
        out.append(hardware.sweep_table(sweep, cutoff_hz))
    return out
