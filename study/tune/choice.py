"""The rule that picks one tuned point per controller: validation only, never the test set.

A tune table (``pareto.parquet`` of :func:`study.tune.search.tune`) has one row per trial of each
(controller, seed) study with its training objectives, and, for the Pareto points of each
study and for the controller's paper-gain point (``kind = "paper"``, ``seed = -1``), the same
objectives on the validation and the test scenarios (``validation_*``, ``test_*``).

The rule (:data:`RULE`, :func:`choose_points`) reads the validation columns only:

1. **The effort cap** is the validation TV(u) of the ``budget_controller``'s paper-gain point
   (:func:`effort_cap`). If that point fails a validation run its mean TV(u) holds a penalty
   and means nothing: there is no cap and no point is chosen (:data:`NO_CAP`).
2. **Per (controller, seed)**: among that study's Pareto points (Pareto on the training set)
   with no failed validation run and validation TV(u) ≤ the cap, the lowest validation tail
   RMS; ties go to the lower validation TV(u), then to the lower trial number
   (:func:`seed_choices`, column ``seed_choice``).
3. **Per controller**: of its seeds that have such a point, the seed whose validation tail RMS
   is the median (the lower median for an even count; ties by seed) gives the point written
   to ``tuned.toml`` (column ``chosen``). The median rather than the best: the chosen point is
   what one tuning run of this budget typically gives, not the luckiest of several.
4. A controller none of whose seeds has a point within the cap is reported as
   :data:`NO_POINT` and never ranked: no over-cap point stands in for it.

The test columns are then read for the report only: :func:`tuned_summary` gives, per
controller, the chosen point's validation and test outcomes and the spread of the per-seed
choices' test outcomes across seeds.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

__all__ = [
    "CHOICE_COLUMNS",
    "NO_CAP",
    "NO_POINT",
    "RULE",
    "choose_points",
    "effort_cap",
    "seed_choices",
    "tuned_summary",
]

RULE = (
    "validation only: per (controller, seed) the lowest validation tail RMS among that "
    "study's Pareto points (Pareto on train) with no failed validation run and validation "
    "TV(u) <= the cap, the budget controller's paper-gain validation TV(u) (ties: lower "
    "validation TV(u), then lower trial); per controller the seed whose choice has the median "
    "validation tail RMS (lower median; ties by seed); a controller with no such point is "
    "not ranked; the test set is reported, never used to choose"
)
"""The rule in one line, as ``tuned.toml`` states it."""

NO_POINT = "no point within the effort cap on validation"
"""Status of a controller none of whose seeds has a Pareto point within the cap."""

NO_CAP = "no effort cap: the budget controller's paper-gain point fails a validation run"
"""Status of every controller when the cap is undefined."""

CHOICE_COLUMNS = (
    "controller",
    "seed",
    "trial",
    "kind",
    "pareto",
    "validation_rms",
    "validation_tv",
    "validation_failures",
)
"""The only columns the rule reads."""


def effort_cap(table: pd.DataFrame, budget_controller: str) -> float:
    """The validation TV(u) of ``budget_controller``'s paper-gain point; NaN if it fails a run.

    Parameters
    ----------
    table : DataFrame
        A tune table.
    budget_controller : str
        The label whose paper-gain point sets the cap.

    Returns
    -------
    float
        The cap in N, or NaN (no paper-gain row, or a failed validation run).
    """
    paper = table[(table["controller"] == budget_controller) & (table["kind"] == "paper")]
    if len(paper) != 1 or paper["validation_failures"].iloc[0] != 0:
        return math.nan
    return float(paper["validation_tv"].iloc[0])


def seed_choices(table: pd.DataFrame, cap: float) -> pd.Series:
    """Step 2 of the rule: the per-(controller, seed) choice under ``cap``.

    Parameters
    ----------
    table : DataFrame
        A tune table; only :data:`CHOICE_COLUMNS` are read.
    cap : float
        The validation TV(u) cap, N (NaN: nothing qualifies).

    Returns
    -------
    Series of bool
        On ``table``'s index: True for the one chosen row of each (controller, seed) that has
        a Pareto point within the cap.
    """
    view = table.loc[:, list(CHOICE_COLUMNS)]
    out = pd.Series(False, index=table.index)
    if math.isnan(cap):
        return out
    ok = (
        (view["kind"] == "trial")
        & view["pareto"].astype(bool)
        & (view["validation_failures"] == 0)
        & (view["validation_tv"] <= cap)
    )
    ranked = view[ok].sort_values(
        ["controller", "seed", "validation_rms", "validation_tv", "trial"], kind="mergesort"
    )
    first = ranked.groupby(["controller", "seed"], sort=False).head(1)
    out[first.index] = True
    return out


def choose_points(table: pd.DataFrame, budget_controller: str) -> pd.DataFrame:
    """Add the rule's columns to a tune table (module docstring).

    Parameters
    ----------
    table : DataFrame
        A tune table.
    budget_controller : str
        The label whose paper-gain validation TV(u) is the cap.

    Returns
    -------
    DataFrame
        A copy with ``cap_tv`` (N), ``seed_choice`` (step 2) and ``chosen`` (step 3: at most
        one row per controller).
    """
    out = table.copy()
    cap = effort_cap(out, budget_controller)
    out["cap_tv"] = cap
    out["seed_choice"] = seed_choices(out, cap)
    out["chosen"] = False
    picks = out[out["seed_choice"]].loc[:, list(CHOICE_COLUMNS)]
    for _, group in picks.groupby("controller", sort=False):
        ordered = group.sort_values(["validation_rms", "seed"], kind="mergesort")
        out.loc[ordered.index[(len(ordered) - 1) // 2], "chosen"] = True
    return out


def tuned_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per controller: the chosen point, its validation and test outcomes, the seed spread.

    Parameters
    ----------
    table : DataFrame
        A tune table with the columns of :func:`choose_points`.

    Returns
    -------
    DataFrame
        One row per controller (in table order): ``controller``, ``controller_name``,
        ``status`` ("chosen", :data:`NO_POINT` or
        :data:`NO_CAP`), ``seeds`` (seeds tuned), ``seeds_within_cap``, the chosen
        ``seed``, ``trial`` and ``params``, its ``validation_rms``, ``validation_tv``,
        ``test_rms``, ``test_tv``; over the per-seed choices ``test_rms_min``,
        ``test_rms_median``, ``test_rms_max``, ``test_tv_min``, ``test_tv_max``; the
        paper-gain point's ``paper_validation_rms`` and ``paper_test_rms``; and ``cap_tv``.
    """
    cap = float(table["cap_tv"].iloc[0]) if len(table) else math.nan
    rows = []
    for label in pd.unique(table["controller"]):
        rows_of = table[table["controller"] == label]
        trials = rows_of[rows_of["kind"] == "trial"]
        picks = rows_of[rows_of["seed_choice"].astype(bool)]
        chosen = rows_of[rows_of["chosen"].astype(bool)]
        paper = rows_of[rows_of["kind"] == "paper"]
        row: dict[str, object] = {
            "controller": label,
            "controller_name": str(rows_of["controller_name"].iloc[0]),
            "status": "chosen" if len(chosen) else (NO_CAP if math.isnan(cap) else NO_POINT),
            "seeds": int(trials["seed"].nunique()),
            "seeds_within_cap": len(picks),
            "cap_tv": cap,
        }
        first = chosen.iloc[0] if len(chosen) else None
        row["seed"] = int(first["seed"]) if first is not None else -1
        row["trial"] = int(first["trial"]) if first is not None else -1
        row["params"] = str(first["params"]) if first is not None else ""
        for key in ("validation_rms", "validation_tv", "test_rms", "test_tv"):
            row[key] = float(first[key]) if first is not None else math.nan
        for key, stats in (("test_rms", ("min", "median", "max")), ("test_tv", ("min", "max"))):
            values = picks[key].to_numpy(dtype=float)
            for stat in stats:
                row[f"{key}_{stat}"] = float(getattr(np, stat)(values)) if len(values) else math.nan
        for key in ("validation_rms", "test_rms"):
            row[f"paper_{key}"] = float(paper[key].iloc[0]) if len(paper) else math.nan
        rows.append(row)
    return pd.DataFrame(rows)
