"""One family of an ablation study: tables, sentences and a figure of a parameter sweep.

A *family* is a set of runs of one controller that differ only in the swept parameters
(``param_<key>`` columns), e.g. AFSMC over ``adaptation_scale`` × ``blend_width``. The primary
parameter is the first swept one (``adaptation_scale`` when swept), the secondary the next.
Every sentence is a template filled with medians of the runs; none is written by hand.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from reports.render.figures import EmbeddedFigure, embed, new_figure, report_style
from reports.render.tables import Table, format_number
from reports.style import controller_style

__all__ = ["percent_change", "percent_text", "sweep_figure", "sweep_sentences", "sweep_tables"]


def percent_change(before: float, after: float) -> float:
    """100 (after − before) / before; NaN when before is 0 or either is not finite.

    Parameters
    ----------
    before : float
        The value changed from.
    after : float
        The value changed to.

    Returns
    -------
    float
        The change, in percent of ``before``.
    """
    if not (math.isfinite(before) and math.isfinite(after)) or before == 0:
        return math.nan
    return 100.0 * (after - before) / before


def percent_text(value: float) -> str:
    """A signed percentage ('+12.3 %', '−4 %'), '–' for NaN.

    Parameters
    ----------
    value : float
        A percentage (e.g. of :func:`percent_change`).

    Returns
    -------
    str
        Its sign (a minus sign for a negative value, '+' otherwise), its magnitude as
        :func:`reports.render.numbers.format_number` writes it, and ' %'.
    """
    if math.isnan(value):
        return "–"
    return f"{'−' if value < 0 else '+'}{format_number(abs(value))} %"


def _median(values: pd.Series) -> float:
    x = pd.to_numeric(values, errors="coerce")
    x = x[np.isfinite(x)]
    return float(x.median()) if len(x) else math.nan


def _cell_stats(runs: pd.DataFrame) -> dict[str, float]:
    ok = runs[runs["success"]]
    return {
        "n": float(len(runs)),
        "success": float(runs["success"].mean()) if len(runs) else math.nan,
        "rms_tail": _median(ok["rms_tail"]) if "rms_tail" in ok else math.nan,
        "u_tv": _median(ok["u_tv"]) if "u_tv" in ok else math.nan,
        "theta": _median(ok["theta_drift_final"]) if "theta_drift_final" in ok else math.nan,
        "w": _median(ok["w_drift_final"]) if "w_drift_final" in ok else math.nan,
    }


def _value(value: Any) -> str:
    return format_number(value)


def _grid_table(
    data: pd.DataFrame, primary: str, secondary: str | None, family: str, suffix: str
) -> Table:
    p_values = sorted(data[f"param_{primary}"].unique())
    s_values = sorted(data[f"param_{secondary}"].unique()) if secondary else [None]
    rows = []
    for p in p_values:
        row: list = [_value(p)]
        for s in s_values:
            runs = data[data[f"param_{primary}"] == p]
            if secondary:
                runs = runs[runs[f"param_{secondary}"] == s]
            stats = _cell_stats(runs)
            row.append(
                (format_number(stats["rms_tail"]), f"{int(runs['success'].sum())}/{len(runs)} ok")
            )
        rows.append(row)
    header = [f"{primary} \\ {secondary}" if secondary else primary]
    header += [f"{secondary} = {_value(s)}" for s in s_values] if secondary else ["all runs"]
    return Table(
        f"table-ablation-grid{suffix}",
        f"{family}: median tail RMS (rad) by {primary}"
        + (f" and {secondary}" if secondary else ""),
        header,
        rows,
        note="Median over the successful runs of each cell (every other swept parameter and "
        "scenario axis pooled); second line: successful / all runs.",
    )


def _line_table(data: pd.DataFrame, key: str, family: str, suffix: str) -> Table:
    rows = []
    for value in sorted(data[f"param_{key}"].unique()):
        runs = data[data[f"param_{key}"] == value]
        stats = _cell_stats(runs)
        rows.append(
            [
                _value(value),
                f"{int(runs['success'].sum())}/{len(runs)}",
                format_number(stats["rms_tail"]),
                format_number(stats["u_tv"]),
                format_number(stats["theta"]),
                format_number(stats["w"]),
            ]
        )
    return Table(
        f"table-ablation-{key}{suffix}",
        f"{family}: by {key} (every other swept parameter pooled)",
        [key, "success", "tail RMS (rad)", "TV(u) (N)", "‖θ − θ0‖ final", "‖w − w0‖ final"],
        rows,
        note="Medians over the successful runs. ‖θ − θ0‖, ‖w − w0‖: distance the adaptive "
        "parameters moved from their initial values by the end of the run (0 = no adaptation).",
    )


def _stats_at(data: pd.DataFrame, conditions: dict[str, float]) -> dict[str, float]:
    runs = data
    for key, value in conditions.items():
        runs = runs[np.isclose(runs[f"param_{key}"], value)]
    return _cell_stats(runs)


def sweep_sentences(
    data: pd.DataFrame, primary: str, secondary: str | None, family: str
) -> list[str]:
    """Generated sentences: the change of the median tail RMS along the sweep, success rates,
    parameter drift, and the effect of the secondary parameter; each starts with ``family``.

    The sweep is read at three values of ``primary``: the lowest, 1 when swept (else the
    second lowest) and the highest.

    Parameters
    ----------
    data : DataFrame
        The family's runs, the ``param_<key>`` columns of ``primary`` and ``secondary``
        filled (with ``success``, ``rms_tail``, ``u_tv`` and, when present,
        ``theta_drift_final`` and ``w_drift_final``).
    primary : str
        The primary swept parameter (its key, without ``param_``).
    secondary : str or None
        The secondary swept parameter, or None when only one is swept.
    family : str
        Name of the family, at the start of each sentence.

    Returns
    -------
    list of str
        One sentence on the tail RMS per value of ``secondary`` (one without it), one on
        success and drift, and, with ``secondary``, one on its effect at the middle value of
        ``primary``.
    """
    values = sorted(data[f"param_{primary}"].unique())
    low = values[0]
    middle = 1.0 if 1.0 in values and low != 1.0 else values[min(1, len(values) - 1)]
    high = values[-1]
    groups: list[Any] = sorted(data[f"param_{secondary}"].unique()) if secondary else [None]
    sentences = []
    for group in groups:
        where = f"{family}, {secondary} = {_value(group)}: the" if secondary else f"{family}: the"
        fixed: dict[str, float] = {secondary: float(group)} if secondary else {}
        a = _stats_at(data, {**fixed, primary: low})
        b = _stats_at(data, {**fixed, primary: middle})
        c = _stats_at(data, {**fixed, primary: high})
        missing = [_value(v) for v, st in ((low, a), (middle, b)) if math.isnan(st["rms_tail"])]
        if missing:
            sentences.append(
                f"{where} median tail RMS cannot be compared between {primary} = {_value(low)} "
                f"and {_value(middle)}: no successful run at {' and '.join(missing)}."
            )
            continue
        text = (
            f"{where} median tail RMS changes by "
            f"{percent_text(percent_change(a['rms_tail'], b['rms_tail']))} between {primary} = "
            f"{_value(low)} and {_value(middle)} ({format_number(a['rms_tail'])} → "
            f"{format_number(b['rms_tail'])} rad)"
        )
        if high != middle and not math.isnan(c["rms_tail"]):
            text += (
                f", and by {percent_text(percent_change(a['rms_tail'], c['rms_tail']))} between "
                f"{_value(low)} and {_value(high)} ({format_number(c['rms_tail'])} rad)"
            )
        sentences.append(text + ".")
    a, c = _stats_at(data, {primary: low}), _stats_at(data, {primary: high})
    text = (
        f"{family}: success rate {100 * a['success']:.0f} % at {primary} = {_value(low)}, "
        f"{100 * c['success']:.0f} % at {_value(high)}."
    )
    drift = [(v, st) for v, st in ((low, a), (high, c)) if not math.isnan(st["theta"])]
    if drift:
        text += " Median final ‖θ − θ0‖, ‖w − w0‖ over the successful runs: " + "; ".join(
            f"{format_number(st['theta'])}, {format_number(st['w'])} at {_value(v)}"
            for v, st in drift
        )
        text += (
            "."
            if len(drift) == 2
            else (f" (no successful run at {_value(low if drift[0][0] == high else high)}).")
        )
    sentences.append(text)
    if secondary:
        s_values = sorted(data[f"param_{secondary}"].unique())
        at = {primary: middle}
        a = _stats_at(data, {**at, secondary: s_values[0]})
        c = _stats_at(data, {**at, secondary: s_values[-1]})
        rms = percent_text(percent_change(a["rms_tail"], c["rms_tail"]))
        tv = percent_text(percent_change(a["u_tv"], c["u_tv"]))
        if math.isnan(a["rms_tail"]) or math.isnan(c["rms_tail"]):
            sentences.append(
                f"{family}, {primary} = {_value(middle)}: the effect of {secondary} cannot be "
                "stated: no successful run at one end of its range."
            )
            return sentences
        sentences.append(
            f"{family}, {primary} = {_value(middle)}: going from {secondary} = "
            f"{_value(s_values[0])} to {_value(s_values[-1])} changes the median tail RMS by "
            f"{rms} ({format_number(a['rms_tail'])} → {format_number(c['rms_tail'])} rad) and "
            f"TV(u) by {tv} ({format_number(a['u_tv'])} → {format_number(c['u_tv'])} N)."
        )
    return sentences


def sweep_figure(
    data: pd.DataFrame, primary: str, secondary: str | None, family: str, suffix: str = ""
) -> EmbeddedFigure:
    """Median tail RMS, TV(u) and final ‖θ − θ0‖ against ``primary``, a line per ``secondary``.

    Parameters
    ----------
    data : DataFrame
        The family's runs (see :func:`sweep_sentences`).
    primary : str
        The parameter on the x axis (its key, without ``param_``).
    secondary : str or None
        The parameter whose values get a line each, or None for one line of all runs.
    family : str
        Name of the family, in the caption.
    suffix : str, optional
        Appended to the anchor ``ablation-sweep`` (unique per family; default "").

    Returns
    -------
    EmbeddedFigure
        Three panels, medians over the successful runs of each setting.
    """
    values = sorted(data[f"param_{primary}"].unique())
    groups = sorted(data[f"param_{secondary}"].unique()) if secondary else [None]
    base = str(
        controller_style(
            str(data["controller_name"].iloc[0]) if "controller_name" in data else "afsmc"
        )["color"]
    )
    markers = "osD^v<>p*h"
    panels = (
        ("rms_tail", "median tail RMS (rad)", True),
        ("u_tv", "median TV(u) (N)", False),
        ("theta", "median final ‖θ − θ0‖", False),
    )
    with report_style():
        fig = new_figure(2.8)
        axes = fig.subplots(1, 3)
        for n, group in enumerate(groups):
            fixed: dict[str, float] = {secondary: float(group)} if secondary else {}
            stats = [_stats_at(data, {**fixed, primary: v}) for v in values]
            shade = 0.35 + 0.65 * (n + 1) / len(groups)
            label = f"{secondary} = {_value(group)}" if secondary else "all runs"
            for ax, (key, _, _) in zip(axes, panels, strict=True):
                ax.plot(
                    values,
                    [s[key] for s in stats],
                    marker=markers[n % len(markers)],
                    color=base,
                    alpha=shade,
                    linewidth=1.2,
                    markersize=4,
                    label=label,
                )
        positive = [v for v in values if v > 0]
        for ax, (_, ylabel, log_y) in zip(axes, panels, strict=True):
            if positive and max(positive) / min(positive) > 20:
                ax.set_xscale("symlog", linthresh=min(positive)) if min(values) <= 0 else (
                    ax.set_xscale("log")
                )
            if log_y:
                ax.set_yscale("log")
            ax.set_xlabel(primary)
            ax.set_ylabel(ylabel)
        handles, names = axes[0].get_legend_handles_labels()
        fig.legend(handles, names, loc="outside upper center", ncols=min(5, len(groups)))
    return embed(
        fig,
        f"ablation-sweep{suffix}",
        f"{family}: effect of {primary}" + (f" for each {secondary}" if secondary else ""),
        "Medians over the successful runs of each setting (other scenario axes pooled). "
        f"{primary} = 0 switches adaptation off when it is adaptation_scale.",
    )


def sweep_tables(data: pd.DataFrame, keys: list[str], family: str, suffix: str = "") -> list[Table]:
    """The grid table (primary × secondary) and one table per swept parameter.

    Parameters
    ----------
    data : DataFrame
        The family's runs, every ``param_<key>`` of ``keys`` filled.
    keys : list of str
        Swept parameters, primary first.
    family : str
        Name of the family, in the captions.
    suffix : str
        Appended to the anchors (unique per family).

    Returns
    -------
    list of Table
    """
    secondary = keys[1] if len(keys) > 1 else None
    return [_grid_table(data, keys[0], secondary, family, suffix)] + [
        _line_table(data, key, family, suffix) for key in keys
    ]
