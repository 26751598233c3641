"""Fuzzy basis (eq. 19) and fuzzy approximators (eqs. 22–23)."""

from __future__ import annotations

import numpy as np
import pytest

from afsmc.fuzzy import PAPER_GRID, GaussianGrid, fit_least_squares


def test_paper_grid_has_625_rules():
    assert PAPER_GRID.n_rules == 625


def test_basis_is_a_positive_partition_of_unity():
    rng = np.random.default_rng(0)
    X = rng.uniform(-3, 3, (500, 4))
    Xi = PAPER_GRID.basis(X)
    assert Xi.shape == (500, 625)
    assert np.all(Xi > 0)
    np.testing.assert_allclose(Xi.sum(axis=1), 1.0, rtol=1e-13)


def test_basis_matches_eq_19_written_out():
    """ξ_l = Π_k μ_k(x_k) / Σ_l Π_k μ_k(x_k), rules ordered with x1 varying slowest."""
    x = np.array([0.13, -0.31, 0.05, 0.27])
    c = np.array(PAPER_GRID.centres)
    mu = np.exp(-0.5 * (x[:, None] - c[None, :]) ** 2)
    products = np.einsum("a,b,c,d->abcd", *mu).ravel()
    np.testing.assert_allclose(PAPER_GRID.basis(x), products / products.sum(), rtol=1e-13)


def test_far_outside_the_grid_the_nearest_set_takes_over():
    grid = GaussianGrid(width=0.01)
    xi = grid.basis(np.array([50.0, -50.0, 0.0, 0.0]))
    assert np.isfinite(xi).all()
    np.testing.assert_allclose(xi.sum(), 1.0)


def test_least_squares_fit_of_a_smooth_function_is_accurate():
    def target(X):
        return np.sin(X[:, 0]) + 0.5 * X[:, 1] * X[:, 2] - 0.3 * X[:, 3] ** 2

    rng = np.random.default_rng(1)
    train = rng.uniform(-0.5, 0.5, (4000, 4))
    test = rng.uniform(-0.5, 0.5, (1000, 4))
    theta = fit_least_squares(PAPER_GRID, train, target(train))
    residual = PAPER_GRID.basis(test) @ theta - target(test)
    scale = np.sqrt(np.mean(target(test) ** 2))
    # measured: 4.6e-3 of the function's RMS (the paper's σ = 1 Gaussians are nearly collinear
    # over ±0.5, so the ridge of fit_least_squares limits the accuracy); bound 1e-2
    assert np.sqrt(np.mean(residual**2)) < 1e-2 * scale


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match="width"):
        GaussianGrid(width=0.0)
    with pytest.raises(ValueError, match="shape"):
        PAPER_GRID.basis(np.zeros(3))
    with pytest.raises(ValueError, match="ridge"):
        fit_least_squares(PAPER_GRID, np.zeros((3, 4)), np.zeros(3), ridge=-1)
