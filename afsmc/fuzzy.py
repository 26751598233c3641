"""Fuzzy basis functions (paper eqs. 17–19) and fuzzy-system approximators (eqs. 22–23).

A grid of Gaussian fuzzy sets on each input, product inference and centre-average
defuzzification give the normalised basis (eq. 19)

    ξ_l(x) = Π_k μ_{A_k^l}(x_k) / Σ_l Π_k μ_{A_k^l}(x_k),

and a fuzzy system is a linear combination z(x) = θᵀ ξ(x) (eqs. 18, 22, 23). On a full grid
the denominator factorises, Σ_l Π_k μ = Π_k Σ_j μ_kj, so ξ is the outer product of the
per-input normalised memberships; the kernel uses that and costs O(N) for N rules.

The paper's grid has the same sets on every input; :meth:`GaussianGrid.covering` builds one
with its own centres and width per input (the same number of sets on each, which is all the
AFSMC's kernel needs: it reads each input's centres and widths from ``p``), so that a plant
whose angles and rates span different ranges (the arm) is covered without rescaling inputs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

__all__ = ["PAPER_GRID", "GaussianGrid", "fit_least_squares", "fuzzy_basis", "memberships"]


@numba.njit(cache=True)
def memberships(
    xk: float,
    centres: np.ndarray,
    centre_at: int,
    widths: np.ndarray,
    width_at: int,
    n_sets: int,
    mu: np.ndarray,
    mu_at: int,
) -> float:
    """Gaussian memberships μ_kj(x_k) of one input (eq. 17) into ``mu``; returns their sum.

    Parameters
    ----------
    xk : float
        The input's value.
    centres, widths : ndarray
        Flat arrays holding this input's centres c_kj at ``centre_at`` and widths σ_kj at
        ``width_at`` (j < n_sets); μ_kj = exp(−½ ((x_k − c_kj)/σ_kj)²).
    n_sets : int
        Number of sets on the input.
    mu : ndarray
        Receives μ_kj at ``mu_at + j``.

    Returns
    -------
    float
        Σ_j μ_kj, the input's factor of eq. 19's denominator. Far outside the grid, where every
        Gaussian underflows, the nearest set gets membership 1 and the sum is 1.
    """
    total = 0.0
    for j in range(n_sets):
        z = (xk - centres[centre_at + j]) / widths[width_at + j]
        value = math.exp(-0.5 * z * z)
        mu[mu_at + j] = value
        total += value
    if total <= 0.0:  # far outside the grid every Gaussian underflows: nearest set wins
        best = 0
        for j in range(n_sets):
            if abs(xk - centres[centre_at + j]) < abs(xk - centres[centre_at + best]):
                best = j
        for j in range(n_sets):
            mu[mu_at + j] = 1.0 if j == best else 0.0
        total = 1.0
    return total


@numba.njit(cache=True)
def fuzzy_basis(x: np.ndarray, centres: np.ndarray, widths: np.ndarray, out: np.ndarray) -> None:
    """Write the normalised fuzzy basis ξ(x) of eq. 19 into ``out``.

    Parameters
    ----------
    x : ndarray, shape (n_inputs,)
        Input vector.
    centres, widths : ndarray, shape (n_inputs, n_sets)
        Gaussian centres c_kj and widths σ_kj; μ_kj(x_k) = exp(−½ ((x_k − c_kj)/σ_kj)²).
    out : ndarray, shape (n_sets ** n_inputs,)
        Receives ξ, rules ordered with the first input varying slowest: rule
        l = ((j_1 n + j_2) n + …) n + j_last has ξ_l = (…((μ_1j1 / Σ_1) μ_2j2 / Σ_2)…) μ_kjk / Σ_k,
        each product then quotient rounded in that order: the straightforward reference (the
        AFSMC kernel normalises first and agrees with it to a few units of rounding,
        :mod:`afsmc.adaptive_kernel`).
    """
    n_inputs, n_sets = centres.shape
    out[0] = 1.0
    size = 1
    mu = np.empty(n_sets)
    for k in range(n_inputs):
        total = memberships(x[k], centres[k], 0, widths[k], 0, n_sets, mu, 0)
        # expand in place from the back so that earlier inputs vary slowest
        for i in range(size - 1, -1, -1):
            base = out[i]
            for j in range(n_sets):
                out[i * n_sets + j] = base * mu[j] / total
        size *= n_sets


@dataclass(frozen=True)
class GaussianGrid:
    """A full grid of Gaussian fuzzy sets: the same sets on every input, or sets per input.

    Parameters
    ----------
    centres : tuple of float
        Centres of the sets on each input (paper §6: −0.4, −0.2, 0, 0.2, 0.4); empty when
        ``input_centres`` gives them per input.
    width : float
        Standard deviation σ of every Gaussian (paper §6: exp(−0.5 (x − c)²), so σ = 1);
        unused with ``input_centres``.
    n_inputs : int
        Number of inputs (4 for x = (q1, q2, q̇1, q̇2)).
    input_centres : tuple of tuple of float
        Per-input centres, one tuple per input, each of the same length (default empty: the
        same ``centres`` on every input, the paper's grid). :meth:`covering` builds one.
    input_widths : tuple of float
        With ``input_centres``: the σ of every set of each input, one per input.

    Raises
    ------
    ValueError
        If the centres are empty, a width is not a number > 0, ``n_inputs`` is not an int
        ≥ 1, or the per-input centres and widths do not have one entry per input (centres of
        equal length) while ``centres`` is empty.
    """

    centres: tuple[float, ...] = (-0.4, -0.2, 0.0, 0.2, 0.4)
    width: float = 1.0
    n_inputs: int = 4
    input_centres: tuple[tuple[float, ...], ...] = ()
    input_widths: tuple[float, ...] = ()
    _centres: np.ndarray = field(init=False, repr=False, compare=False)
    _widths: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if int(self.n_inputs) != self.n_inputs or self.n_inputs < 1:
            raise ValueError(f"GaussianGrid.n_inputs: got {self.n_inputs!r}, expected an int ≥ 1")
        if self.input_centres or self.input_widths:
            self._per_input()
            return
        if len(self.centres) < 1:
            raise ValueError("GaussianGrid.centres: got an empty sequence, expected ≥ 1 centre")
        if not (math.isfinite(self.width) and self.width > 0):
            raise ValueError(f"GaussianGrid.width: got {self.width!r}, expected a number > 0")
        c = np.tile(np.asarray(self.centres, dtype=np.float64), (self.n_inputs, 1))
        object.__setattr__(self, "_centres", c)
        object.__setattr__(self, "_widths", np.full_like(c, float(self.width)))

    def _per_input(self) -> None:
        """Validate and store ``input_centres`` and ``input_widths``."""
        rows, widths = self.input_centres, self.input_widths
        if self.centres:
            raise ValueError(
                f"GaussianGrid.centres: got {self.centres!r} with input_centres, expected () "
                "(the centres are per input)"
            )
        if len(rows) != self.n_inputs or len(widths) != self.n_inputs:
            raise ValueError(
                f"GaussianGrid.input_centres, input_widths: got {len(rows)} and {len(widths)} "
                f"entries, expected one per input ({self.n_inputs})"
            )
        sizes = {len(row) for row in rows}
        if len(sizes) != 1 or 0 in sizes:
            raise ValueError(
                f"GaussianGrid.input_centres: got sets of sizes {sorted(sizes)}, expected the "
                "same number ≥ 1 on every input (the kernel's grid is n_sets per input)"
            )
        for k, w in enumerate(widths):
            if not (math.isfinite(w) and w > 0):
                raise ValueError(f"GaussianGrid.input_widths[{k}]: got {w!r}, expected > 0")
        c = np.array(rows, dtype=np.float64)
        if not np.all(np.isfinite(c)):
            raise ValueError(f"GaussianGrid.input_centres: got {rows!r}, expected finite numbers")
        object.__setattr__(self, "_centres", c)
        w_array = np.repeat(np.asarray(widths, dtype=np.float64)[:, None], c.shape[1], axis=1)
        object.__setattr__(self, "_widths", w_array)

    @classmethod
    def covering(
        cls,
        ranges: Sequence[tuple[float, float]],
        n_sets: int = 5,
        width_factor: float = 0.6,
    ) -> GaussianGrid:
        """A grid with ``n_sets`` evenly spaced centres spanning each input's (low, high).

        Parameters
        ----------
        ranges : sequence of (float, float)
            One (low, high) per input, low < high; the end centres sit on the ends.
        n_sets : int
            Sets per input (≥ 2; default 5, as the paper's grid).
        width_factor : float
            σ of each input's sets as a fraction of its centre spacing (default 0.6:
            neighbours cross at exp(−1/(8 · 0.36)) ≈ 0.71).

        Returns
        -------
        GaussianGrid
            With ``input_centres`` and ``input_widths`` set.

        Raises
        ------
        ValueError
            If a range is not finite with low < high, ``n_sets`` < 2 or the factor ≤ 0.
        """
        if isinstance(n_sets, bool) or not isinstance(n_sets, int) or n_sets < 2:
            raise ValueError(f"GaussianGrid.covering.n_sets: got {n_sets!r}, expected an int ≥ 2")
        if not (math.isfinite(width_factor) and width_factor > 0):
            raise ValueError(
                f"GaussianGrid.covering.width_factor: got {width_factor!r}, expected > 0"
            )
        centres, widths = [], []
        for k, (low, high) in enumerate(ranges):
            if not (math.isfinite(low) and math.isfinite(high) and low < high):
                raise ValueError(
                    f"GaussianGrid.covering.ranges[{k}]: got {(low, high)!r}, expected finite "
                    "low < high"
                )
            row = np.linspace(float(low), float(high), n_sets)
            centres.append(tuple(float(v) for v in row))
            widths.append(width_factor * (float(high) - float(low)) / (n_sets - 1))
        return cls((), 1.0, len(centres), tuple(centres), tuple(widths))

    @property
    def n_sets(self) -> int:
        """Sets per input."""
        return int(self._centres.shape[1])

    @property
    def n_rules(self) -> int:
        """Number of rules N = n_sets ** n_inputs (625 for the paper's grid)."""
        return self.n_sets**self.n_inputs

    def describe(self) -> dict[str, Any]:
        """The grid for a controller's ``describe()``: the paper's form or the per-input one."""
        if not self.input_centres:
            return {"centres": list(self.centres), "width": self.width}
        return {
            "input_centres": [list(row) for row in self.input_centres],
            "input_widths": list(self.input_widths),
        }

    @property
    def centre_array(self) -> np.ndarray:
        """Centres as an (n_inputs, n_sets) array for :func:`fuzzy_basis`."""
        return self._centres

    @property
    def width_array(self) -> np.ndarray:
        """Widths as an (n_inputs, n_sets) array for :func:`fuzzy_basis`."""
        return self._widths

    def basis(self, x: np.ndarray) -> np.ndarray:
        """Return ξ(x) (eq. 19) for one input of shape (n_inputs,) or a batch (n, n_inputs)."""
        x = np.asarray(x, dtype=np.float64)
        if x.shape[-1] != self.n_inputs or x.ndim > 2:
            raise ValueError(
                f"GaussianGrid.basis: x has shape {x.shape}, expected ({self.n_inputs},) "
                f"or (n, {self.n_inputs})"
            )
        batch = np.atleast_2d(x)
        out = np.empty((batch.shape[0], self.n_rules))
        for i, row in enumerate(batch):
            fuzzy_basis(np.ascontiguousarray(row), self._centres, self._widths, out[i])
        return out if x.ndim == 2 else out[0]


PAPER_GRID = GaussianGrid()
"""The §6 grid: five Gaussians exp(−0.5 (x − c)²), c ∈ {−0.4, −0.2, 0, 0.2, 0.4}, on 4 inputs."""


def fit_least_squares(
    grid: GaussianGrid, X: np.ndarray, Y: np.ndarray, ridge: float = 1e-8
) -> np.ndarray:
    """Fit consequent parameters θ so that θᵀ ξ(x) ≈ y in the least-squares sense.

    Parameters
    ----------
    grid : GaussianGrid
        The basis.
    X : ndarray, shape (n_samples, n_inputs)
        Sample inputs.
    Y : ndarray, shape (n_samples,) or (n_samples, n_outputs)
        Targets.
    ridge : float
        Tikhonov regularisation λ in min ‖Ξθ − Y‖² + λ‖θ‖²; the paper's wide Gaussians make
        Ξ badly conditioned, so a small λ keeps θ bounded.

    Returns
    -------
    ndarray, shape (n_rules,) or (n_rules, n_outputs)
    """
    if ridge < 0:
        raise ValueError(f"fit_least_squares: ridge={ridge!r}, expected ≥ 0")
    X = np.asarray(X, dtype=np.float64)
    Y = np.asarray(Y, dtype=np.float64)
    if X.ndim != 2 or X.shape[0] != Y.shape[0]:
        raise ValueError(
            f"fit_least_squares: X has shape {X.shape} and Y {Y.shape}, expected "
            "(n, n_inputs) and (n,) or (n, n_outputs)"
        )
    Xi = grid.basis(X)
    A = Xi.T @ Xi + ridge * np.eye(grid.n_rules)
    return np.linalg.solve(A, Xi.T @ Y)
