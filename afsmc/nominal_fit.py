"""The AFSMC's rule base fitted offline to the nominal model's f(x) and G(x) (paper eq. 1).

The fit is ridge-regularised least squares (:func:`afsmc.fuzzy.fit_least_squares`) of the
consequents θ (eq. 22) and w (eq. 23) to the nominal model's f and G on random states of the
operating region |q_i| ≤ 0.6 rad, |q̇_i| ≤ 1 rad/s drawn from a fixed seed. Two controllers
use it: the frozen fuzzy SMC (:mod:`baselines.fuzzy_smc`, adaptation off) and the AFSMC's
information-matched start ``initial_model = "nominal"`` (:mod:`afsmc.starting_point`,
adaptation on). It lives here, below both, so that the paper's package does not import the
baselines.

The paper's Gaussians (σ = 1, centres within ±0.4) are nearly flat over the region, so the
normal equations are badly conditioned (cond(ΞᵀΞ) ≈ 3e19 on 4,000 samples) and an accurate
fit needs consequents far outside the AFSMC's projection bounds (|θ| ≤ 16, |w| ≤ 1.9): with the
default ridge λ = 1e-8, max |θ| ≈ 5,100 and max |w| ≈ 185 (λ = 1e-6: 590 and 45, for a 3.5×
larger held-out error of f̂ and a 3× larger tail tracking error in the fsmc's paper case).
Because ξ is a partition of unity, f̂ and Ĝ are still convex combinations of the consequents
and stay bounded. Clipping to the paper's bounds would wreck the fit: even λ = 0.1 leaves
max |θ| ≈ 37 while the held-out RMS error of f̂ has grown to 4 rad/s² (f's standard deviation
is 6.4). Its users therefore raise the bounds to the fitted maxima (:func:`bound_above`).

The fit is badly conditioned, so its last digits depend on how BLAS splits the sums of ΞᵀΞ:
OpenBLAS with 2 threads and with 1 (as under Dask's nanny) gave rows differing by 1e-11 to
3e-9 relative. It therefore runs with BLAS and LAPACK limited to one thread
(:func:`threadpoolctl.threadpool_limits`), the same on every backend, and is cached per process.

A plant of another family than the pendulum (the arm) is fitted by :func:`fit_plant_model`:
its own f and G (:attr:`afsmc.plants.contract.Plant.drift_and_gain`) on states drawn uniformly
from the ranges it declares (:attr:`~afsmc.plants.contract.Plant.fuzzy_ranges`), on the grid
:func:`plant_grid` whose centres span those ranges per input (5 sets per input, σ = 0.6 ×
spacing). On the arm, that grid's consequents stay moderate (max |θ| ≈ 220, max |w| ≈ 10 at
λ = 1e-8) for held-out RMS errors of about 4 % of f's standard deviation: wider sets
(σ = spacing) halve the error for consequents twenty times larger.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from afsmc.fuzzy import PAPER_GRID, GaussianGrid, fit_least_squares
from afsmc.plant import NOMINAL, PendulumParameters, drift_and_gain
from afsmc.plants.registry import get_plant

__all__ = [
    "DEFAULT_RIDGE",
    "FIT_REGION",
    "FIT_SEED",
    "PLANT_SETS",
    "PLANT_WIDTH_FACTOR",
    "TARGETS",
    "FuzzyModelFit",
    "bound_above",
    "fit_nominal_model",
    "fit_plant_model",
    "model_targets",
    "plant_grid",
    "plant_targets",
    "sample_region",
]

FIT_REGION = (0.6, 1.0)
"""Half-widths of the operating region: |q_i| ≤ 0.6 rad, |q̇_i| ≤ 1 rad/s."""
FIT_SEED = 20240501
"""Seed of the fit and held-out samples (a fixed seed: every process fits the same model)."""
DEFAULT_RIDGE = 1e-8
"""Ridge λ: held-out RMS error 0.089 rad/s² for f̂ (1.4 % of f's standard deviation) and 0.011
for each ĝ_ij; smaller λ gains little (0.054 at 1e-10) for twice the consequents' size."""
PLANT_WIDTH_FACTOR = 0.6
"""σ / centre spacing of :func:`plant_grid` (the module docstring says why 0.6)."""
PLANT_SETS = 5
"""Sets per input of :func:`plant_grid` (as the paper's grid: 625 rules)."""
TARGETS = ("f1", "f2", "g11", "g12", "g21", "g22")
"""Names of the six fitted functions, in the order of the fit's columns."""


def sample_region(n: int, rng: np.random.Generator) -> np.ndarray:
    """Draw ``n`` states uniformly from the operating region :data:`FIT_REGION`, shape (n, 4).

    Parameters
    ----------
    n : int
        Number of states.
    rng : numpy.random.Generator
        The generator drawn from (advanced by the draws).

    Returns
    -------
    ndarray, shape (n, 4)
        States (q1, q2, q̇1, q̇2): |q_i| ≤ 0.6 rad, |q̇_i| ≤ 1 rad/s.
    """
    q_max, qd_max = FIT_REGION
    X = np.empty((n, 4))
    X[:, 0:2] = rng.uniform(-q_max, q_max, (n, 2))
    X[:, 2:4] = rng.uniform(-qd_max, qd_max, (n, 2))
    return X


def model_targets(X: np.ndarray, nominal: PendulumParameters = NOMINAL) -> np.ndarray:
    """The model's (f1, f2, g11, g12, g21, g22) (paper eq. 1) at each row of X, shape (n, 6).

    Parameters
    ----------
    X : ndarray, shape (n, 4)
        States (q1, q2, q̇1, q̇2).
    nominal : PendulumParameters, optional
        The pendulum model evaluated (default :data:`afsmc.plant.NOMINAL`).

    Returns
    -------
    ndarray, shape (n, 6)
        Per row, f (rad/s²) and G row by row (g11, g12, g21, g22).
    """
    p = nominal.as_array()
    Y = np.empty((X.shape[0], 6))
    for i, x in enumerate(X):
        f, G = drift_and_gain(np.ascontiguousarray(x), p)
        Y[i, 0:2] = f
        Y[i, 2:6] = G.ravel()
    return Y


@dataclass(frozen=True)
class FuzzyModelFit:
    """Consequents fitted to the nominal model, with their training and held-out errors.

    Attributes
    ----------
    theta : ndarray, shape (2, n_rules)
        f̂ consequents (eq. 22).
    w : ndarray, shape (2, 2, n_rules)
        Ĝ consequents (eq. 23).
    ridge : float
        The ridge λ used.
    train_rms : ndarray, shape (6,)
        RMS error of (f̂1, f̂2, ĝ11, ĝ12, ĝ21, ĝ22) on the fit samples.
    holdout_rms : ndarray, shape (6,)
        RMS error of the same on the held-out samples.
    holdout_max : ndarray, shape (6,)
        Max |error| of the same on the held-out samples.
    holdout_scale : ndarray, shape (6,)
        Standard deviation of each target on the held-out samples (to read the RMS against).
    """

    theta: np.ndarray
    w: np.ndarray
    ridge: float
    train_rms: np.ndarray
    holdout_rms: np.ndarray
    holdout_max: np.ndarray
    holdout_scale: np.ndarray

    def summary(self) -> dict[str, float]:
        """Held-out RMS errors by target name, e.g. ``{"f1": 0.31, ..., "g22": 0.012}``."""
        return {name: float(v) for name, v in zip(TARGETS, self.holdout_rms, strict=True)}


@functools.lru_cache(maxsize=8)
def fit_nominal_model(
    nominal: PendulumParameters = NOMINAL,
    grid: GaussianGrid = PAPER_GRID,
    ridge: float = DEFAULT_RIDGE,
    n_fit: int = 4000,
    n_holdout: int = 1000,
    seed: int = FIT_SEED,
) -> FuzzyModelFit:
    """Fit θ and w to the nominal f and G by ridge least squares; cached per argument set.

    Parameters
    ----------
    nominal : PendulumParameters
        The model whose f and G are fitted.
    grid : GaussianGrid
        The rule base (the AFSMC's, paper §6).
    ridge : float
        Tikhonov λ > 0 of :func:`afsmc.fuzzy.fit_least_squares`.
    n_fit, n_holdout : int
        Numbers of fit and held-out states drawn from :data:`FIT_REGION`.
    seed : int
        Seed of both samples.

    Returns
    -------
    FuzzyModelFit
        Read-only arrays (the object is shared by every caller), bit-identical whatever the
        number of BLAS threads (the fit runs on one).
    """
    with threadpool_limits(limits=1):
        return _fit(nominal, grid, ridge, n_fit, n_holdout, seed)


def _fit(
    nominal: PendulumParameters,
    grid: GaussianGrid,
    ridge: float,
    n_fit: int,
    n_holdout: int,
    seed: int,
) -> FuzzyModelFit:
    rng = np.random.Generator(np.random.PCG64(seed))
    X, X_out = sample_region(n_fit, rng), sample_region(n_holdout, rng)
    Y, Y_out = model_targets(X, nominal), model_targets(X_out, nominal)
    return _fit_samples(grid, ridge, X, X_out, Y, Y_out)


def _fit_samples(
    grid: GaussianGrid,
    ridge: float,
    X: np.ndarray,
    X_out: np.ndarray,
    Y: np.ndarray,
    Y_out: np.ndarray,
) -> FuzzyModelFit:
    coefficients = fit_least_squares(grid, X, Y, ridge=ridge)  # (n_rules, 6)
    train = grid.basis(X) @ coefficients - Y
    held = grid.basis(X_out) @ coefficients - Y_out
    arrays = {
        "theta": np.ascontiguousarray(coefficients[:, 0:2].T),
        "w": np.ascontiguousarray(coefficients[:, 2:6].T.reshape(2, 2, -1)),
        "train_rms": np.sqrt(np.mean(train**2, axis=0)),
        "holdout_rms": np.sqrt(np.mean(held**2, axis=0)),
        "holdout_max": np.abs(held).max(axis=0),
        "holdout_scale": Y_out.std(axis=0),
    }
    for array in arrays.values():
        array.flags.writeable = False
    return FuzzyModelFit(ridge=ridge, **arrays)


def plant_grid(model: str) -> GaussianGrid:
    """The rule base of a fuzzy controller on plant ``model``: its declared ranges, per input.

    Parameters
    ----------
    model : str
        A registered plant.

    Returns
    -------
    GaussianGrid
        :data:`PLANT_SETS` centres spanning each of the plant's
        :attr:`~afsmc.plants.contract.Plant.fuzzy_ranges`, σ = :data:`PLANT_WIDTH_FACTOR` ×
        the spacing.
    """
    ranges = get_plant(model).fuzzy_ranges
    return GaussianGrid.covering(ranges, PLANT_SETS, PLANT_WIDTH_FACTOR)


def plant_targets(model: str, parameters: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Plant ``model``'s (f1, f2, g11, g12, g21, g22) at each row of X, shape (n, 6).

    Parameters
    ----------
    model : str
        A registered plant (its :attr:`~afsmc.plants.contract.Plant.drift_and_gain`).
    parameters : ndarray
        Its packed parameters.
    X : ndarray, shape (n, 4)
        States (q1, q2, q̇1, q̇2).

    Returns
    -------
    ndarray, shape (n, 6)
    """
    plant = get_plant(model)
    p = np.ascontiguousarray(parameters, dtype=np.float64)
    Y = np.empty((X.shape[0], 6))
    for i, x in enumerate(X):
        f, G = plant.drift_and_gain(np.ascontiguousarray(x), p)
        Y[i, 0:2] = f
        Y[i, 2:6] = np.asarray(G).ravel()
    return Y


@functools.lru_cache(maxsize=8)
def fit_plant_model(
    model: str,
    parameters: tuple[float, ...],
    grid: GaussianGrid,
    ridge: float = DEFAULT_RIDGE,
    n_fit: int = 4000,
    n_holdout: int = 1000,
    seed: int = FIT_SEED,
) -> FuzzyModelFit:
    """Fit θ and w to plant ``model``'s own f and G over its declared ranges; cached.

    The counterpart of :func:`fit_nominal_model` for a plant of another family than the
    pendulum: states are drawn uniformly from the plant's
    :attr:`~afsmc.plants.contract.Plant.fuzzy_ranges` (not :data:`FIT_REGION`), the targets
    are its :attr:`~afsmc.plants.contract.Plant.drift_and_gain`; the least squares are the
    same, on one BLAS thread.

    Parameters
    ----------
    model : str
        A registered plant.
    parameters : tuple of float
        Its packed parameters (a tuple, so that the fit can be cached).
    grid : GaussianGrid
        The rule base (normally :func:`plant_grid`).
    ridge : float
        Tikhonov λ > 0.
    n_fit, n_holdout : int
        Numbers of fit and held-out states.
    seed : int
        Seed of both samples.

    Returns
    -------
    FuzzyModelFit
        Read-only arrays shared by every caller.
    """
    ranges = get_plant(model).fuzzy_ranges
    p = np.array(parameters, dtype=np.float64)
    with threadpool_limits(limits=1):
        rng = np.random.Generator(np.random.PCG64(seed))

        def draw(n: int) -> np.ndarray:
            X = np.empty((n, 4))
            for k, (low, high) in enumerate(ranges):
                X[:, k] = rng.uniform(low, high, n)
            return X

        X, X_out = draw(n_fit), draw(n_holdout)
        Y, Y_out = plant_targets(model, p, X), plant_targets(model, p, X_out)
        return _fit_samples(grid, ridge, X, X_out, Y, Y_out)


def bound_above(values: np.ndarray) -> float:
    """max |values| rounded up to two significant digits (a projection bound that clips none).

    Parameters
    ----------
    values : ndarray
        Consequents, e.g. :attr:`FuzzyModelFit.theta`.

    Returns
    -------
    float
        E.g. 5,100 for max |θ| = 5,098.8; 0 for an all-zero array.
    """
    top = float(np.abs(values).max())
    scale = 10.0 ** (math.floor(math.log10(top)) - 1) if top > 0 else 1.0
    return math.ceil(top / scale) * scale
