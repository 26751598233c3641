"""Why the region of attraction ends where it does: the alignment of G(x) with Ĝ.

The AFSMC's hitting term reaches the plant as −G Ĝ⁻¹ u_h (paper eqs. 26–30 with the hitting
control u_h of eq. 26); the proof of eq. 30 needs G Ĝ⁻¹ ≈ I, or at least a positive definite
G Ĝ⁻¹, for the hitting term to drive s towards 0. :func:`alignment_grid` maps
λ_min(½(G Ĝ⁻¹ + (G Ĝ⁻¹)ᵀ)) over the initial-angle grid, with x = (q1, q2, 0, 0), G(x) of the
nominal plant (:func:`afsmc.plant.drift_and_gain`) and Ĝ = G(0), the AFSMC's initial estimate.
:func:`alignment_figure` draws it with the ROA outcome of a controller overlaid and
:func:`alignment_sentence` states, from the numbers, how well λ_min separates failures from
successes (the AUC of λ_min as a predictor of success: 1 = perfectly separated, computed by
:func:`success_auc`, which :mod:`reports.sections.gain_predictors` uses for every other predictor).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from afsmc.plant import NOMINAL, drift_and_gain
from reports.render.figures import EmbeddedFigure, embed, new_figure, report_style
from reports.render.tables import format_number

__all__ = [
    "alignment_figure",
    "alignment_grid",
    "alignment_sentence",
    "lambda_min",
    "success_auc",
]


def lambda_min(
    q1: float, q2: float, params: np.ndarray | None = None, G_hat: np.ndarray | None = None
) -> float:
    """λ_min of the symmetric part of G(x) Ĝ⁻¹ at x = (q1, q2, 0, 0).

    Parameters
    ----------
    q1, q2 : float
        Angles, rad.
    params : ndarray, optional
        Packed plant parameters (default the nominal plant).
    G_hat : ndarray, shape (2, 2), optional
        The estimate Ĝ (default G(0) of the same plant, the AFSMC's default start).

    Returns
    -------
    float
    """
    p = NOMINAL.as_array() if params is None else params
    G0 = drift_and_gain(np.zeros(4), p)[1] if G_hat is None else np.asarray(G_hat)
    _, G = drift_and_gain(np.array([q1, q2, 0.0, 0.0]), p)
    M = G @ np.linalg.inv(G0)
    return float(np.linalg.eigvalsh(0.5 * (M + M.T))[0])


def alignment_grid(df: pd.DataFrame, controller: str = "afsmc") -> pd.DataFrame:
    """λ_min and the outcome of ``controller`` at every (q1_0, q2_0) of a ROA table.

    Parameters
    ----------
    df : DataFrame
        Metrics table of the ROA study with ``controller``, ``q1_0``, ``q2_0`` (initial
        angles, rad) and ``success`` columns.
    controller : str, optional
        The controller whose runs are taken (default ``"afsmc"``).

    Returns
    -------
    DataFrame
        Columns ``q1_0``, ``q2_0``, ``lambda_min``, ``success`` (one row per grid point).
    """
    runs = df[df["controller"] == controller][["q1_0", "q2_0", "success"]].copy()
    runs["lambda_min"] = [lambda_min(a, b) for a, b in zip(runs["q1_0"], runs["q2_0"], strict=True)]
    return runs.reset_index(drop=True)


def alignment_sentence(grid: pd.DataFrame, controller: str = "afsmc") -> str:
    """What λ_min explains about ``controller``'s failures on the grid, from the numbers.

    Parameters
    ----------
    grid : DataFrame
        The table of :func:`alignment_grid`.
    controller : str, optional
        The controller's label, as the sentence names it (default ``"afsmc"``).

    Returns
    -------
    str
        The failure count, the median λ_min where it fails and where it succeeds, the AUC of
        λ_min against that of the Euclidean and ∞-norm radii of q(0), and the largest λ_min of
        a failure; a shorter sentence when ``controller`` succeeds or fails everywhere.
    """
    ok = grid["success"].astype(bool)
    lam = grid["lambda_min"]
    if ok.all() or not ok.any():
        state = "succeeds" if ok.all() else "fails"
        return (
            f"{controller} {state} everywhere on the grid; λ_min ranges from "
            f"{format_number(lam.min())} to {format_number(lam.max())}, nothing to separate."
        )
    auc = success_auc(lam, ok)
    radius = -pd.concat([grid["q1_0"].abs(), grid["q2_0"].abs()], axis=1).max(axis=1)
    auc_radius = success_auc(radius, ok)
    euclid = -np.hypot(grid["q1_0"].to_numpy(dtype=float), grid["q2_0"].to_numpy(dtype=float))
    auc_euclid = success_auc(pd.Series(euclid, index=grid.index), ok)
    worst_ok, best_fail = float(lam[ok].min()), float(lam[~ok].max())
    below = lam < best_fail
    return (
        f"{controller}: of the {len(grid)} grid points, {int((~ok).sum())} fail. λ_min of the "
        f"symmetric part of G(x) G(0)⁻¹ is {format_number(lam[~ok].median())} (median) where "
        f"it fails and {format_number(lam[ok].median())} where it succeeds; as a predictor of "
        f"success, λ_min has AUC {auc:.4f} (1 = separates perfectly, 0.5 = no better than "
        f"chance; the Euclidean radius ‖q(0)‖₂ alone has {auc_euclid:.4f} and the ∞-norm "
        f"radius {auc_radius:.4f}: λ_min at t = 0 is "
        f"{'no better a predictor than ‖q(0)‖₂' if auc_euclid >= auc else 'the better one'}"
        f"). Every failure has "
        f"λ_min ≤ {format_number(best_fail)}; below that value "
        f"{int((below & ok).sum())} of {int(below.sum())} points still succeed, and the "
        f"smallest λ_min of a success is {format_number(worst_ok)}."
    )


def success_auc(score: pd.Series, ok: pd.Series) -> float:
    """The AUC of ``score`` as a predictor of success (higher score: success predicted).

    The probability that a random success scores above a random failure, ties counting ½
    (the Mann–Whitney U statistic over the product of the two counts): 1 separates
    perfectly, 0.5 is chance, below 0.5 predicts the wrong way.

    Parameters
    ----------
    score : Series
        One value per grid point (e.g. λ_min, or −‖q(0)‖ so that small radii predict success).
    ok : Series of bool
        Success per grid point (both outcomes must occur).

    Returns
    -------
    float
    """
    ok = ok.astype(bool)
    u = stats.mannwhitneyu(score[ok], score[~ok], alternative="two-sided").statistic
    return float(u) / float(ok.sum() * (~ok).sum())


def alignment_figure(grid: pd.DataFrame, controller: str = "afsmc") -> EmbeddedFigure:
    """λ_min over the grid (colour) with ``controller``'s failures marked ×.

    λ_min is computed for the nominal plant on a 91 × 91 grid spanning the range of the
    initial angles in ``grid``.

    Parameters
    ----------
    grid : DataFrame
        The table of :func:`alignment_grid`.
    controller : str, optional
        The controller's label, as the legend and caption name it (default ``"afsmc"``).

    Returns
    -------
    EmbeddedFigure
        The figure, anchor ``roa-alignment``.
    """
    xs, ys = np.sort(grid["q1_0"].unique()), np.sort(grid["q2_0"].unique())
    fine = np.linspace(xs.min(), xs.max(), 91), np.linspace(ys.min(), ys.max(), 91)
    lam = np.array([[lambda_min(a, b) for a in fine[0]] for b in fine[1]])
    with report_style():
        fig = new_figure(3.9, 4.6)
        ax = fig.subplots()
        mesh = ax.pcolormesh(*fine, lam, cmap="viridis", shading="auto")
        contour = ax.contour(*fine, lam, levels=[0.25, 0.5, 0.75], colors="white", linewidths=0.7)
        ax.clabel(contour, fontsize=6)
        failed = grid[~grid["success"].astype(bool)]
        ax.plot(
            failed["q1_0"],
            failed["q2_0"],
            "x",
            color="red",
            markersize=4,
            label=f"{controller} fails",
        )
        ax.set_xlabel("q1(0) (rad)")
        ax.set_ylabel("q2(0) (rad)")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), frameon=False)
        fig.colorbar(mesh, ax=ax).set_label("λ_min(sym(G(x) G(0)⁻¹))")
    return embed(
        fig,
        "roa-alignment",
        "Alignment of the true input gain with the AFSMC's initial estimate",
        "Colour: smallest eigenvalue of the symmetric part of G(x) Ĝ⁻¹ with Ĝ = G(0) of the "
        "nominal model and x = (q1, q2, 0, 0); white lines: levels 0.25, 0.5, 0.75; ×: initial "
        f"angles from which {controller} fails in the ROA study.",
    )
