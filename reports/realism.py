"""The report's section "Under real conditions": the realism study beside the idealised case.

The realism study (``study/configs/realism.toml``) runs every controller on two true plants
(the paper's §6 model and a rigid rod, :mod:`afsmc.rigid_plant`), with three levels of sensor
noise and with and without a 25 N saturation, and records the carriage. A *condition* is one
(plant, noise, saturation) triple of its factorial part; the *idealised* condition is the
paper's plant without noise or saturation, the setting of the rest of the report. Per
controller and condition the tables give the success rate and the medians over the successful
runs (and over every run, for the carriage travel), and the ratio of each median to the
controller's idealised one. The explicit runs on a finite track (``track_limit``) show which
controllers keep the carriage on a real XY table.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from reports.figures import EmbeddedFigure, embed, new_figure, report_style
from reports.html import Paragraph
from reports.style import controller_order, controller_style
from reports.tables import Cell, Table, format_number, success_cell

__all__ = [
    "REALISM_METRICS",
    "condition_frame",
    "condition_table",
    "findings",
    "paper_case_table",
    "realism_blocks",
    "realism_figure",
]

REALISM_METRICS = ("rms_tail", "u_tv", "chatter_hf_share", "carriage_travel")
"""The medians shown per condition (tail RMS, TV(u), HF power share, carriage travel)."""

_IDEAL = ("paper", "none", "none")
_CARRIAGE_CONTROLLERS = ("lqr-carriage",)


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
        Augmented metrics table (:func:`reports.data.augment`) with the ``plant`` column.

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


def _ratio(value: float, ideal: float) -> str:
    if not (math.isfinite(value) and math.isfinite(ideal)) or ideal == 0:
        return "–"
    return f"×{format_number(value / ideal, 2)}"


def condition_table(runs: pd.DataFrame) -> Table:
    """Per controller and condition: success, medians and their ratio to the idealised one."""
    rows: list[list[Any]] = []
    groups: list[int] = []
    for label in controller_order(runs["controller"]):
        mine = runs[runs["controller"] == label]
        ideal = _summary(
            mine[
                (mine["plant"] == _IDEAL[0])
                & (mine["noise"] == _IDEAL[1])
                & (mine["saturation"] == _IDEAL[2])
            ]
        )
        groups.append(len(rows))
        for plant, noise, saturation in _conditions(mine):
            cell = mine[
                (mine["plant"] == plant)
                & (mine["noise"] == noise)
                & (mine["saturation"] == saturation)
            ]
            s = _summary(cell)
            rows.append(
                [
                    label if len(rows) == groups[-1] else "",
                    plant,
                    noise,
                    saturation,
                    success_cell(cell["success"]),
                    (format_number(s["rms_tail"]), _ratio(s["rms_tail"], ideal["rms_tail"])),
                    (format_number(s["u_tv"]), _ratio(s["u_tv"], ideal["u_tv"])),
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
        note="Medians over the successful runs of each condition (2 disturbances × 2 mass "
        "factors × 2 initial angles); carriage travel (largest distance from the start) "
        "over every run. ×k = the median divided by the controller's own idealised one "
        "(paper plant, no noise, no saturation: the first row of each controller).",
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
    """The paper's §6 case per controller and plant, endless track and a finite one."""
    case = _paper_case(df)
    endless = case[np.isinf(case["track_limit"].astype(float))]
    finite = case[np.isfinite(case["track_limit"].astype(float))]
    limits = sorted({format_number(float(v)) for v in finite["track_limit"]})
    track_header = f"on a ±{' / '.join(limits)} m track" if limits else "finite track"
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
        note="Nominal masses, q(0) = (0.2, 0.2) rad, no disturbance, no noise, no saturation, "
        "20 s. Carriage travel = largest distance of the carriage from its start. "
        "Last column: the same run with the carriage limited to ±track_limit per axis "
        "from its start (leaving the track ends the run as a failure).",
    )


def findings(df: pd.DataFrame, runs: pd.DataFrame) -> list[str]:
    """Plain sentences from the numbers: carriage, rigid plant, noise, saturation."""
    out: list[str] = []
    case = _paper_case(df)
    case = case[np.isinf(case["track_limit"].astype(float)) & (case["plant"] == "paper")]
    if not case.empty:
        travel = case.set_index("controller")["carriage_travel"]
        others = travel.drop([c for c in _CARRIAGE_CONTROLLERS if c in travel.index])
        held = travel.drop(others.index)
        duration = format_number(float(case["T"].iloc[0])) if "T" in case.columns else "–"
        text = (
            "No controller but lqr-carriage regulates the carriage (the paper's does not): "
            "in the paper's §6 case the carriage travels "
            f"{format_number(others.min())}–{format_number(others.max())} m in "
            f"{duration} s "
            f"({', '.join(f'{k} {format_number(v)} m' for k, v in others.items())})"
        )
        if len(held):
            text += (
                f", lqr-carriage {format_number(float(held.iloc[0]))} m (it oscillates "
                "about its start as tilting the pendulum along the reference requires)"
            )
        out.append(text + ".")
    for label in controller_order(runs["controller"]):
        mine = runs[runs["controller"] == label]
        base = mine[(mine["noise"] == "none") & (mine["saturation"] == "none")]
        paper = _summary(base[base["plant"] == "paper"])
        rigid = _summary(base[base["plant"] == "rigid"])
        noisy = mine[
            (mine["plant"] == "paper")
            & (mine["saturation"] == "none")
            & (mine["noise_q"] == mine["noise_q"].max())
        ]
        saturated = mine[
            (mine["plant"] == "paper") & (mine["noise"] == "none") & (mine["saturation"] != "none")
        ]
        n = _summary(noisy)
        s = _summary(saturated)
        out.append(
            f"{label}: on the rigid plant the median tail RMS is "
            f"{_ratio(rigid['rms_tail'], paper['rms_tail'])} the paper plant's "
            f"({format_number(rigid['rms_tail'])} vs {format_number(paper['rms_tail'])} rad; "
            f"success {100 * rigid['success']:.0f} % vs {100 * paper['success']:.0f} %); "
            f"with the largest sensor noise TV(u) is {format_number(n['u_tv'])} N "
            f"({_ratio(n['u_tv'], paper['u_tv'])} the noise-free {format_number(paper['u_tv'])}"
            f" N, HF power share {format_number(n['chatter_hf_share'], 2)}) and success "
            f"{100 * n['success']:.0f} %; with 25 N saturation success is "
            f"{100 * s['success']:.0f} %."
        )
    return out


def realism_figure(runs: pd.DataFrame) -> EmbeddedFigure:
    """Success, tail RMS, TV(u) and carriage travel per condition, one line per controller."""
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
    with report_style():
        fig = new_figure(7.6)
        axes = fig.subplots(len(panels), 1, sharex=True)
        for ax, (metric, title, log) in zip(axes, panels, strict=True):
            for label in controller_order(runs["controller"]):
                mine = runs[runs["controller"] == label]
                values = [
                    _summary(
                        mine[
                            (mine["plant"] == p) & (mine["noise"] == n) & (mine["saturation"] == s)
                        ]
                    )[metric]
                    for p, n, s in conditions
                ]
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
        "the angles (rad), with ten times that on the rates (rad/s); u∞: no saturation.",
    )


def realism_blocks(df: pd.DataFrame) -> list[Any]:
    """Every block of the section: findings, the paper-case table, the figure, the table.

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table of a realism study (with ``plant`` and ``track_limit``).

    Returns
    -------
    list
        Paragraphs, tables and a figure, in order.
    """
    runs = condition_frame(df)
    blocks: list[Any] = [Paragraph(text) for text in findings(df, runs)]
    return [*blocks, paper_case_table(df), realism_figure(runs), condition_table(runs)]
