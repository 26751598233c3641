"""Per-scenario effect of the adaptation gain in the ablation study, paired by scenario.

The ablation tables give medians; a median hides the spread over scenarios (a "change of at
most 8 %" in the median can be −2 % to −21 % scenario by scenario). For every family of the
ablation whose ``adaptation_scale`` is swept, and every value of its other swept parameter,
:func:`gain_effects` compares the largest gain with the gain 0 (adaptation off) scenario by
scenario (:func:`reports.stats.statistics.compare_pairs`: median ratio with bootstrap interval, the
range over scenarios, Holm-adjusted p across all of them) and states it in one sentence each.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from reports.sections.adaptation import families, swept_parameters
from reports.stats.statistics import compare_pairs, ratio_text

__all__ = ["gain_effects"]

GAIN = "adaptation_scale"


def _label(rows: pd.DataFrame) -> str | None:
    labels = rows["controller"].unique()
    return str(labels[0]) if len(labels) == 1 else None


def gain_effects(df: pd.DataFrame) -> list[str]:
    """Sentences: tail RMS at the largest adaptation gain against gain 0, per scenario.

    Parameters
    ----------
    df : DataFrame
        Augmented metrics table of the ablation study.

    Returns
    -------
    list of str
        One sentence per (family, other parameter value); empty when no family sweeps
        ``adaptation_scale`` down to 0.
    """
    wanted, where = [], []
    for family, runs in families(df).items():
        column = f"param_{GAIN}"
        if column not in runs or GAIN not in swept_parameters(runs):
            continue
        scales = pd.to_numeric(runs[column], errors="coerce")
        if not (scales == 0).any():
            continue
        high = float(scales.max())
        others = [k for k in swept_parameters(runs) if k != GAIN]
        values = sorted(runs[f"param_{others[0]}"].dropna().unique()) if others else [None]
        for value in values:
            mine = runs if value is None else runs[runs[f"param_{others[0]}"] == value]
            s = pd.to_numeric(mine[column], errors="coerce")
            on, off = _label(mine[s == high]), _label(mine[s == 0])
            if on and off:
                scope = family if value is None else f"{family}, {others[0]} = {value:g}"
                wanted.append((on, off, "rms_tail"))
                where.append((scope, high))
    if not wanted:
        return []
    found = compare_pairs(df, wanted)
    lines = []
    for c, (scope, high) in zip(found, where, strict=True):
        if c.n_both_ok == 0:
            lines.append(
                f"{scope}: {GAIN} = {high:g} against 0: no scenario where both "
                f"succeeded ({c.n_a_failed + c.n_both_failed} and "
                f"{c.n_b_failed + c.n_both_failed} of {c.n_pairs} failed)."
            )
            continue
        low, top = (ratio_text(v, 3, True) for v in c.ratio_range)
        p = "untestable" if not np.isfinite(c.p_holm) else f"{c.p_holm:.2g}"
        lines.append(
            f"{scope}: {GAIN} = {high:g} against 0 changes the tail RMS by "
            f"{c.interval_text(as_change=True)} (median of {c.n_both_ok} paired scenarios), "
            f"from {low} to {top} scenario by scenario; lower in {c.wins_a} of {c.n_pairs}; "
            f"Holm-adjusted p {p}."
        )
    return lines
