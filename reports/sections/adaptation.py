"""What adaptation adds: the ablation and gain sweep, stated from the numbers.

Two sources:

* the main study, where ``afsmc`` and ``afsmc-noadapt`` (adaptation off) run the same
  scenarios: paired relative differences of the tail RMS;
* the ablation study, whose controllers sweep parameters (``param_<key>`` columns, e.g.
  ``adaptation_scale`` × ``blend_width``): tables of the median tail RMS, success and
  parameter drift per parameter value, a figure, and sentences computed from those tables.

Every sentence is a template filled with numbers; none is written by hand.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from reports.data.manifest import StudyRecord
from reports.render.figures import EmbeddedFigure
from reports.render.tables import Table
from reports.sections.sweep import (
    percent_change,
    percent_text,
    sweep_figure,
    sweep_sentences,
    sweep_tables,
)
from reports.stats.statistics import pair_runs

__all__ = [
    "AdaptationFindings",
    "ablation_findings",
    "families",
    "paired_findings",
    "swept_parameters",
]

_PREFERRED = ("adaptation_scale", "blend_width")


@dataclass
class AdaptationFindings:
    """Tables, figures and generated sentences of the adaptation section.

    Attributes
    ----------
    sentences : list of str
        Generated sentences, in order (empty by default).
    tables : list of Table
        Tables of the section (empty by default).
    figures : list of EmbeddedFigure
        Figures of the section (empty by default).
    """

    sentences: list[str] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    figures: list[EmbeddedFigure] = field(default_factory=list)


def paired_findings(
    df: pd.DataFrame, adaptive: str = "afsmc", ablated: str = "afsmc-noadapt"
) -> AdaptationFindings:
    """Compare ``adaptive`` and ``ablated`` run by run over the scenarios both ran.

    Parameters
    ----------
    df : DataFrame
        Metrics table of the main study with ``controller``, ``success`` and ``rms_tail``
        columns; runs are paired by :func:`reports.stats.statistics.pair_runs`.
    adaptive : str, optional
        Label of the adaptive controller (default ``"afsmc"``).
    ablated : str, optional
        Label of the controller with adaptation off (default ``"afsmc-noadapt"``).

    Returns
    -------
    AdaptationFindings
        Sentences only (no table or figure): the counts of paired scenarios and successes and,
        when some pair succeeded with both, the median, range and largest paired percentage
        change of the tail RMS from ``adaptive`` to ``ablated``. One sentence when either
        label is missing.
    """
    found = AdaptationFindings()
    labels = set(df["controller"])
    if not {adaptive, ablated} <= labels:
        found.sentences.append(
            f"The main study does not run both {adaptive!r} and {ablated!r}; no paired comparison."
        )
        return found
    pairs = pair_runs(df, adaptive, ablated, "rms_tail").rename(
        columns={
            "a": "rms_tail_on",
            "b": "rms_tail_off",
            "ok_a": "success_on",
            "ok_b": "success_off",
        }
    )
    both = pairs[pairs["success_on"] & pairs["success_off"]]
    changes = [
        percent_change(x, y) for x, y in zip(both["rms_tail_on"], both["rms_tail_off"], strict=True)
    ]
    change = np.asarray([c for c in changes if math.isfinite(c)])
    found.sentences.append(
        f"{len(pairs)} scenarios were run by both {adaptive} and {ablated}; {adaptive} succeeded "
        f"in {int(pairs['success_on'].sum())}, {ablated} in {int(pairs['success_off'].sum())}."
    )
    if change.size:
        median, low, high = (percent_text(float(f(change))) for f in (np.median, np.min, np.max))
        largest = percent_text(float(change[np.argmax(np.abs(change))]))
        found.sentences.append(
            f"Over the {change.size} scenarios where both succeeded, switching adaptation off "
            f"changes the tail RMS by a median of {median} (from {low} to {high}); the largest "
            f"absolute change is {largest}."
        )
    return found


def swept_parameters(df: pd.DataFrame) -> list[str]:
    """Parameter keys with a ``param_<key>`` column taking more than one value in ``df``.

    ``adaptation_scale`` and ``blend_width`` come first, the others in column order.

    Parameters
    ----------
    df : DataFrame
        Metrics table; only its numeric ``param_<key>`` columns are looked at (NaN is not a
        value).

    Returns
    -------
    list of str
        The swept keys, without the ``param_`` prefix.
    """
    keys = [
        c.removeprefix("param_")
        for c in df.columns
        if c.startswith("param_")
        and pd.api.types.is_numeric_dtype(df[c])
        and df[c].nunique(dropna=True) > 1
    ]
    return [k for k in _PREFERRED if k in keys] + [k for k in keys if k not in _PREFERRED]


def _fill_defaults(df: pd.DataFrame, keys: list[str], record: StudyRecord) -> pd.DataFrame:
    """Fill NaN parameter cells with the value the controller ran with (when a number)."""
    out = df.copy()
    for label in out["controller"].dropna().unique():
        ran = record.parameters(str(label))
        rows = out["controller"] == label
        for key in keys:
            value = ran.get(key)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                out.loc[rows, f"param_{key}"] = out.loc[rows, f"param_{key}"].fillna(float(value))
    return out


def families(df: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Split runs into families: same controller name, same parameters apart from the swept.

    The family's name is the controller name and its fixed overrides (from the ``params``
    column), e.g. ``afsmc`` and ``afsmc (hitting = false)``.

    Parameters
    ----------
    df : DataFrame
        Metrics table with ``param_<key>`` columns and a ``controller_name`` column (else
        ``controller`` names the runs); an optional ``params`` column holds each run's
        overrides as JSON.

    Returns
    -------
    dict of str to DataFrame
        Family name → its runs (the rows of ``df``), in order of first appearance.
    """
    keys = set(swept_parameters(df))
    names = df["controller_name"] if "controller_name" in df.columns else df["controller"]
    if "params" in df.columns:
        fixed = [_fixed(text, keys) for text in df["params"]]
    else:
        fixed = [""] * len(df)
    label = [f"{n} ({f})" if f else str(n) for n, f in zip(names, fixed, strict=True)]
    grouped = df.assign(_family=label).groupby("_family", sort=False)
    return {str(name): group.drop(columns="_family") for name, group in grouped}


def _fixed(text: object, swept: set[str]) -> str:
    try:
        params = json.loads(str(text)) if text else {}
    except json.JSONDecodeError:
        return str(text)
    items = sorted((k, v) for k, v in params.items() if k not in swept)
    return ", ".join(f"{k} = {json.dumps(v)}" for k, v in items)


def ablation_findings(df: pd.DataFrame, record: StudyRecord) -> AdaptationFindings:
    """Tables, figures and sentences of the ablation / gain-sweep results, per family.

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table of the ablation study (``param_<key>`` columns).
    record : StudyRecord
        The ablation folder's record: a controller that did not override a swept parameter
        is placed at the value it ran with.

    Returns
    -------
    AdaptationFindings
        With one explanatory sentence only when no parameter is swept.
    """
    found = AdaptationFindings()
    for n, (family, runs) in enumerate(families(df).items()):
        keys = swept_parameters(runs)
        data = _fill_defaults(runs, keys, record).dropna(subset=[f"param_{k}" for k in keys])
        keys = swept_parameters(data)
        if not keys:
            found.sentences.append(f"{family}: no controller parameter is swept.")
            continue
        primary, secondary = keys[0], (keys[1] if len(keys) > 1 else None)
        suffix = "" if n == 0 else f"-{n + 1}"
        found.sentences += sweep_sentences(data, primary, secondary, family)
        found.tables += sweep_tables(data, keys, family, suffix)
        settings = data[data["success"]][f"param_{primary}"].nunique()
        if settings >= 2:  # one point per panel is not a figure; the tables show it
            found.figures.append(sweep_figure(data, primary, secondary, family, suffix))
    if not found.sentences:
        found.sentences.append("The ablation results hold no runs.")
    return found
