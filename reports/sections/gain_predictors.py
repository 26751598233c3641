"""Which number predicts the AFSMC's success on the region-of-attraction grid, honestly ranked.

The candidates, each scored at every grid point and ranked by the same AUC
(:func:`reports.sections.gain_alignment.success_auc`: the probability that a success scores above a
failure):

* λ_min(sym(G(x0) Ĝ0⁻¹)) at t = 0, with x0 = (q(0), 0) and Ĝ0 the controller's initial
  estimate (G(0) for the paper's start, G(q(0)) for ``initial_gain = "measured"``, where it is
  1 everywhere);
* the size of the initial angle alone, ‖q(0)‖₂ and ‖q(0)‖∞ (smaller predicts success);
* λ_min(sym(G(q(t)) Ĝ0⁻¹)) along the stored trajectory, its minimum over three windows: up
  to the last stored sample before the controller's earliest failure on the grid (no run has
  fallen yet: a prediction), over the first second and over the whole run. A failing run's
  series ends where it fell, and a fall itself drives λ_min down, so the last two windows
  partly describe the outcome rather than predict it; the table says so.

**Ĝ along the run.** The time series store the states and ‖w − w0‖, not w. Ĝ(t) is taken as
its start Ĝ0. That is exact to within the adaptation's drift: since ξ is a partition of unity
(eq. 19), |ĝ_ij(t) − ĝ_ij(0)| ≤ max_l |w_ijl(t) − w_ijl(0)| ≤ ‖w(t) − w0‖ =: δ, so
‖Ĝ(t) − Ĝ0‖₂ ≤ ‖Ĝ(t) − Ĝ0‖_F ≤ δ, and by Weyl's inequality every λ_min here is off by at
most ‖G‖₂ ‖Ĝ0⁻¹‖₂² δ / (1 − ‖Ĝ0⁻¹‖₂ δ). :func:`predictor_grid` computes that bound at every
stored sample and the table reports its largest value.

G depends on q only (paper §6: H(q), N(q)), so G(x(t)) needs only the stored angles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from afsmc.plant import NOMINAL, drift_and_gain
from reports.data.params import first_params
from reports.data.result_set import ResultSet
from reports.render.tables import Table, format_number
from reports.sections.gain_alignment import success_auc
from reports.sections.roa_interventions import intervention_labels

__all__ = [
    "PREDICTORS",
    "PredictorGrid",
    "best_threshold_errors",
    "initial_gain_of",
    "predictor_grid",
    "predictor_grids",
    "predictor_scores",
    "predictor_sentence",
    "predictor_table",
    "sym_lambda_min",
]

PREDICTORS: dict[str, tuple[str, str]] = {
    "lambda_0": ("λ_min(sym(G(x0) Ĝ0⁻¹)) at t = 0", ""),
    "norm2": ("‖q(0)‖₂ (smaller: success)", ""),
    "norminf": ("‖q(0)‖∞ (smaller: success)", ""),
    "lambda_early": (
        "min λ_min along the run, before any run fell",
        "a prediction: the window ends before the earliest failure",
    ),
    "lambda_1s": ("min λ_min along the run, t ≤ 1 s", "includes falls that happen by 1 s"),
    "lambda_run": ("min λ_min along the whole run", "includes every fall: describes, not predicts"),
}
"""Predictor column → (table label, caveat)."""
_SIGN = {"norm2": -1.0, "norminf": -1.0}
"""Predictors where a smaller value predicts success: scored negated."""
_DECIMALS = 12


@dataclass(frozen=True)
class PredictorGrid:
    """Every predictor at every grid point of one controller.

    Attributes
    ----------
    table : DataFrame
        One row per grid point: ``run_id``, ``q1_0``, ``q2_0``, ``success`` and one column per
        key of :data:`PREDICTORS` (trajectory columns NaN when no time series was stored).
    early : float
        End of the "before any run fell" window, s (NaN without a failure or a series).
    max_drift : float
        Largest stored ‖w − w0‖ in that window; NaN without series.
    drift_bound : float
        The largest bound it gives on the error of a λ_min from taking Ĝ(t) as Ĝ0 (module
        docstring); NaN without series (∞: the bound does not apply, ‖Ĝ0⁻¹‖₂ δ ≥ 1).
    max_drift_all : float
        Largest stored ‖w − w0‖ over every stored sample, the falls included; NaN without
        series.
    drift_bound_all : float
        The largest bound over every stored sample, the falls included; NaN without series
        (∞: the bound does not apply, ‖Ĝ0⁻¹‖₂ δ ≥ 1).
    has_series : bool
        Whether every run's time series was found.
    """

    table: pd.DataFrame
    early: float
    max_drift: float
    drift_bound: float
    max_drift_all: float
    drift_bound_all: float
    has_series: bool


def sym_lambda_min(M: np.ndarray) -> np.ndarray:
    """λ_min of the symmetric part of each 2 × 2 matrix in ``M``, shape (..., 2, 2), closed form.

    Parameters
    ----------
    M : ndarray, shape (..., 2, 2)
        The matrices.

    Returns
    -------
    ndarray, shape (...)
        The smaller eigenvalue of ½(M + Mᵀ) of each matrix.
    """
    a, c = M[..., 0, 0], M[..., 1, 1]
    b = 0.5 * (M[..., 0, 1] + M[..., 1, 0])
    return 0.5 * (a + c) - np.hypot(0.5 * (a - c), b)


def initial_gain_of(runs: pd.DataFrame) -> str:
    """The ``initial_gain`` of a controller's runs, from their ``params`` column ("origin").

    Parameters
    ----------
    runs : DataFrame
        The controller's runs; the JSON overrides in the ``params`` column of the first row
        are read.

    Returns
    -------
    str
        The ``initial_gain`` override (e.g. ``"measured"``); ``"origin"`` when ``runs`` is
        empty, has no ``params`` column, a missing (NaN) first cell, or does not override it.

    Raises
    ------
    ValueError
        If the first ``params`` cell is not a JSON object
        (:func:`reports.data.params.first_params`).
    """
    return str(first_params(runs).get("initial_gain", "origin"))


def _gain(q1: float, q2: float, p: np.ndarray) -> np.ndarray:
    return drift_and_gain(np.array([q1, q2, 0.0, 0.0]), p)[1]


def predictor_grid(result: ResultSet, controller: str = "afsmc") -> PredictorGrid:
    """Score every predictor of :data:`PREDICTORS` at every grid point of ``controller``.

    Parameters
    ----------
    result : ResultSet
        The region-of-attraction study (``q1_0``, ``q2_0`` columns; time series if stored).
    controller : str
        A label of an AFSMC (its Ĝ0 follows its ``initial_gain``, :func:`initial_gain_of`).

    Returns
    -------
    PredictorGrid
    """
    df = result.metrics
    runs = df[df["controller"] == controller].reset_index(drop=True)
    p = NOMINAL.as_array()
    measured = initial_gain_of(runs) == "measured"
    G_origin = _gain(0.0, 0.0, p)
    failed_at = runs.loc[~runs["success"].astype(bool), "t_fail"]
    first_failure = float(failed_at.to_numpy(dtype=float).min()) if len(failed_at) else math.inf
    rows, series_found, early = [], True, -math.inf
    drift = {"early": [0.0], "all": [0.0]}
    bounds: dict[str, list[float]] = {"early": [0.0], "all": [0.0]}
    columns = (
        runs["run_id"].astype(str).tolist(),
        runs["q1_0"].to_numpy(dtype=float).tolist(),
        runs["q2_0"].to_numpy(dtype=float).tolist(),
        runs["success"].to_numpy(dtype=bool).tolist(),
    )
    for run_id, q1_0, q2_0, success in zip(*columns, strict=True):
        q0 = (q1_0, q2_0)
        G_hat = _gain(*q0, p) if measured else G_origin
        inverse = np.linalg.inv(G_hat)
        row = {
            "run_id": run_id,
            "q1_0": q1_0,
            "q2_0": q2_0,
            "success": success,
            "lambda_0": float(sym_lambda_min(_gain(*q0, p) @ inverse)),
            "norm2": math.hypot(*q0),
            "norminf": max(abs(q0[0]), abs(q0[1])),
        }
        series = result.timeseries(run_id)
        if series is None:
            series_found = False
            row.update(lambda_early=math.nan, lambda_1s=math.nan, lambda_run=math.nan)
            rows.append(row)
            continue
        t = series["time"].to_numpy()
        G = np.array([_gain(a, b, p) for a, b in zip(series["q1"], series["q2"], strict=True)])
        lam = sym_lambda_min(G @ inverse)
        before = t < first_failure
        early = max(early, float(t[before].max())) if before.any() else early
        row.update(
            lambda_early=float(lam[before].min()) if before.any() else math.nan,
            lambda_1s=float(lam[t <= 1.0].min()),
            lambda_run=float(lam.min()),
        )
        delta = series["w_drift"].to_numpy()
        stepped = np.isfinite(delta)  # a failed run's last sample has no controller step
        norm_inv = float(np.linalg.norm(inverse, 2))
        g_norm = np.linalg.norm(G, 2, axis=(1, 2))
        bound = np.full(delta.shape, np.inf)
        small = stepped & (norm_inv * delta < 1)
        bound[small] = g_norm[small] * norm_inv**2 * delta[small] / (1 - norm_inv * delta[small])
        for window, keep in (("early", stepped & before), ("all", stepped)):
            drift[window].append(float(delta[keep].max(initial=0.0)))
            bounds[window].append(float(bound[keep].max(initial=0.0)))
        rows.append(row)
    has = series_found and len(rows) > 0
    nan = math.nan
    return PredictorGrid(
        table=pd.DataFrame(rows),
        early=early if has and math.isfinite(first_failure) else nan,
        max_drift=max(drift["early"]) if has else nan,
        drift_bound=max(bounds["early"]) if has else nan,
        max_drift_all=max(drift["all"]) if has else nan,
        drift_bound_all=max(bounds["all"]) if has else nan,
        has_series=has,
    )


def predictor_grids(result: ResultSet, baseline: str = "afsmc") -> dict[str, PredictorGrid]:
    """:func:`predictor_grid` of ``baseline`` and of each of its interventions that starts Ĝ
    at G(q(0)) (:func:`reports.sections.roa_interventions.intervention_labels`), by label.

    Parameters
    ----------
    result : ResultSet
        The region-of-attraction study (see :func:`predictor_grid`).
    baseline : str, optional
        Label of the baseline AFSMC (default ``"afsmc"``).

    Returns
    -------
    dict of str to PredictorGrid
        Controller label → its grid: ``baseline`` first, then each intervention whose
        ``initial_gain`` is ``"measured"``.
    """
    df = result.metrics
    labels = [
        label
        for label in intervention_labels(df, baseline)
        if initial_gain_of(df[df["controller"] == label]) == "measured"
    ]
    return {label: predictor_grid(result, label) for label in [baseline, *labels]}


def best_threshold_errors(score: pd.Series, ok: pd.Series) -> int:
    """Fewest misclassified points over every threshold "success iff score > c".

    Parameters
    ----------
    score : Series
        One value per grid point (higher: success predicted).
    ok : Series of bool
        Success per grid point.

    Returns
    -------
    int
        The fewest points whose predicted and actual outcomes differ, over every cut c at
        −∞ and at each distinct value of ``score``.
    """
    values = score.to_numpy(dtype=float)
    success = ok.to_numpy(dtype=bool)
    cuts = np.concatenate([[-np.inf], np.unique(values)])
    return int(min(np.sum((values > c) != success) for c in cuts))


def predictor_scores(grid: PredictorGrid) -> dict[str, tuple[float, float]]:
    """AUC and fewest errors at the best threshold of each predictor (NaN when not computable).

    Parameters
    ----------
    grid : PredictorGrid
        The predictors at every grid point of one controller (:func:`predictor_grid`).

    Returns
    -------
    dict
        Key of :data:`PREDICTORS` → (AUC, errors at the best threshold).
    """
    table = grid.table
    ok = table["success"].astype(bool)
    both = bool(ok.any() and (~ok).any())
    out: dict[str, tuple[float, float]] = {}
    for key in PREDICTORS:
        # to 12 decimals: values equal but for rounding (λ_min = 1 ± 1e-16 where Ĝ0 = G(q(0)),
        # the radii of mirrored grid points) tie instead of ranking by their last bits
        score = (_SIGN.get(key, 1.0) * table[key]).round(_DECIMALS)
        if not both or score.isna().any():
            out[key] = (math.nan, math.nan)
            continue
        out[key] = (success_auc(score, ok), float(best_threshold_errors(score, ok)))
    return out


def predictor_table(grids: dict[str, PredictorGrid]) -> Table:
    """AUC (and errors at the best threshold) of each predictor, one column pair per controller.

    Parameters
    ----------
    grids : dict of str to PredictorGrid
        Controller label → its grid (:func:`predictor_grids`), in column order.

    Returns
    -------
    Table
        Anchor ``table-roa-predictors``: one row per key of :data:`PREDICTORS` with its
        caveat, "–" where a score is not computable.
    """
    labels = list(grids)
    scores = {label: predictor_scores(grid) for label, grid in grids.items()}
    rows = []
    for key, (name, caveat) in PREDICTORS.items():
        if key == "lambda_early":
            ends = {format_number(g.early) for g in grids.values() if math.isfinite(g.early)}
            name = f"{name} (t ≤ {' / '.join(sorted(ends))} s)" if ends else name
        cells: list = [name]
        for label in labels:
            auc, errors = scores[label][key]
            cells.append("–" if math.isnan(auc) else f"{auc:.4f}")
            cells.append("–" if math.isnan(errors) else str(int(errors)))
        cells.append(caveat)
        rows.append(cells)
    columns = ["predictor"]
    for label in labels:
        columns += [f"AUC, {label}", f"errors at best cut, {label}"]
    bounds = [g.drift_bound for g in grids.values() if g.has_series]
    note = (
        "AUC: probability that a successful grid point scores above a failing one (ties ½); "
        "errors: fewest grid points misclassified by any one threshold. Ĝ along the run is "
        "taken as its start Ĝ0 (G(0), or G(q(0)) when Ĝ(0) = G(q(0)))"
    )
    note += (
        "; before the first fall the adaptation's drift changes a trajectory λ_min by at most "
        f"{format_number(max(bounds))}."
        if bounds
        else "; no time series stored: the trajectory predictors are not computed."
    )
    return Table(
        "table-roa-predictors",
        "Predictors of success on the initial-angle grid",
        columns,
        rows,
        note=note,
    )


def predictor_sentence(grid: PredictorGrid, controller: str = "afsmc") -> str:
    """What ranks first as a predictor of ``controller``'s success, from the numbers.

    Parameters
    ----------
    grid : PredictorGrid
        The controller's predictors (:func:`predictor_grid`).
    controller : str, optional
        The controller's label, as the sentence names it (default ``"afsmc"``).

    Returns
    -------
    str
        The failure count, the static predictors ranked by AUC, and, with stored time series,
        the AUC of the trajectory predictors and the drift bound; a short sentence when
        ``controller`` succeeds or fails at every grid point.
    """
    table = grid.table
    ok = table["success"].astype(bool)
    if ok.all() or not ok.any():
        state = "succeeds" if ok.all() else "fails"
        return f"{controller} {state} at every grid point: no predictor to rank."
    scores = predictor_scores(grid)
    static = sorted(("lambda_0", "norm2", "norminf"), key=lambda k: -scores[k][0])
    names = {"lambda_0": "λ_min at t = 0", "norm2": "‖q(0)‖₂", "norminf": "‖q(0)‖∞"}
    ranked = ", ".join(
        f"{names[k]} (AUC {scores[k][0]:.4f}, {int(scores[k][1])} errors at its best threshold)"
        for k in static
    )
    text = (
        f"{controller}: {int((~ok).sum())} of {len(table)} grid points fail. Ranked as "
        f"predictors of success: {ranked}"
    )
    if table["lambda_0"].round(_DECIMALS).nunique() > 1:
        rho = stats.spearmanr(table["lambda_0"], -table["norm2"]).statistic
        text += (
            f". λ_min at t = 0 and −‖q(0)‖₂ have Spearman correlation {rho:.3f} over the grid: "
            "on it, both mostly measure how far from upright the pendulum starts"
        )
    else:
        text += f". λ_min at t = 0 is {format_number(table['lambda_0'].iloc[0])} everywhere"
    if grid.has_series and math.isfinite(grid.early):
        text += (
            f". Along the stored trajectory, the minimum of λ_min up to t = "
            f"{format_number(grid.early)} s (before the first fall on the grid) has AUC "
            f"{scores['lambda_early'][0]:.4f}; over the first second "
            f"{scores['lambda_1s'][0]:.4f} and over the whole run "
            f"{scores['lambda_run'][0]:.4f}, windows that contain the falls themselves. "
            f"Ĝ is taken as its start throughout: before the first fall the largest stored "
            f"‖w − w0‖ is {format_number(grid.max_drift)}, which moves a λ_min by at most "
            f"{format_number(grid.drift_bound)}; over whole runs, falls included, it reaches "
            f"{format_number(grid.max_drift_all)} (bound "
            f"{format_number(grid.drift_bound_all)})."
        )
    else:
        text += "; no time series stored, so no trajectory predictor."
    return text
