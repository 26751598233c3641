"""A fuzzy basis that can resolve a function: normalised Gaussian sets on chosen inputs.

The paper's basis (:mod:`afsmc.fuzzy`, eq. 19) puts five Gaussians of width σ = 1 on
centres 0.2 apart on all four inputs: every rule then weighs about 1/625 everywhere
(‖ξ‖² ≈ 1/625), so θᵀξ is close to the mean of θ wherever the state is. The basis here is
built the way function approximation builds one:

* on each input, n sets on centres spread uniformly over the range the states visit, each
  of width σ = ``overlap`` × spacing (default 0.42: neighbouring sets cross near 0.5,
  exp(−½ (0.5/0.42)²) = 0.49, and a set two spacings away weighs 1e-5 of its peak);
* memberships normalised per input, μ̄_kj = μ_kj / Σ_j μ_kj, a partition of unity on each
  input, so the product basis ξ_l = Π_k μ̄_k,j_k(l) is one as well (Σ_l ξ_l = 1, ξ ≥ 0:
  eq. 19 with the same product inference and centre-average defuzzification);
* only on the inputs the function depends on: the gain G(x) of the pendulum depends on the
  angles alone, so its basis takes (q1, q2) only: 7 sets per angle need 49 rules where a
  4-input grid of 7 sets needs 2,401.

Beyond the last centre a normalised set saturates (the outermost set's share tends to one),
so the fuzzy system extrapolates as a constant. Rules are ordered with the first declared
input varying slowest, as :func:`afsmc.fuzzy.fuzzy_basis` orders them.

The packed form (:meth:`PartitionBasis.pack`) is what the compiled :func:`partition_basis`
reads: ``(n_inputs, index_1, n_1, …, index_k, n_k, centres…, widths…)``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numba
import numpy as np

from afsmc.fuzzy import memberships

__all__ = ["MAX_SETS", "PartitionBasis", "basis_prefix", "partition_basis", "uniform_basis"]

MAX_SETS = 64
"""The most sets one input may have (the kernels keep the memberships on the stack)."""

_memberships = numba.njit(inline="always")(memberships.py_func)


@dataclass(frozen=True)
class PartitionBasis:
    """Normalised Gaussian fuzzy sets on some inputs of x, and their product basis.

    Parameters
    ----------
    inputs : tuple of int
        Which entries of x the basis reads (e.g. (0, 1) for q1, q2).
    centres : tuple of tuple of float
        The centres of each input's sets, increasing.
    widths : tuple of tuple of float
        The standard deviation σ of each set, μ = exp(−½ ((x − c)/σ)²).

    Raises
    ------
    ValueError
        If the inputs repeat or are negative, an input has no set or more than
        :data:`MAX_SETS`, the centres are not increasing, or a width is not > 0.
    """

    inputs: tuple[int, ...]
    centres: tuple[tuple[float, ...], ...]
    widths: tuple[tuple[float, ...], ...]
    _packed: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.inputs or len(set(self.inputs)) != len(self.inputs):
            raise ValueError(f"basis.inputs: got {self.inputs!r}, expected distinct indices")
        if any(not isinstance(i, int) or i < 0 for i in self.inputs):
            raise ValueError(f"basis.inputs: got {self.inputs!r}, expected indices ≥ 0")
        if len(self.centres) != len(self.inputs) or len(self.widths) != len(self.inputs):
            raise ValueError(
                f"basis: {len(self.inputs)} inputs, {len(self.centres)} centre lists and "
                f"{len(self.widths)} width lists, expected one of each per input"
            )
        for k, (c, w) in enumerate(zip(self.centres, self.widths, strict=True)):
            if not 1 <= len(c) <= MAX_SETS or len(w) != len(c):
                raise ValueError(
                    f"basis.centres[{k}]: got {len(c)} centres and {len(w)} widths, expected "
                    f"1 to {MAX_SETS} of each, as many widths as centres"
                )
            if any(not math.isfinite(v) for v in c) or any(
                b <= a for a, b in itertools.pairwise(c)
            ):
                raise ValueError(f"basis.centres[{k}]: got {c!r}, expected increasing numbers")
            if any(not (math.isfinite(v) and v > 0) for v in w):
                raise ValueError(f"basis.widths[{k}]: got {w!r}, expected numbers > 0")
        head = [float(len(self.inputs))]
        for i, c in zip(self.inputs, self.centres, strict=True):
            head += [float(i), float(len(c))]
        values = [v for c in self.centres for v in c] + [v for w in self.widths for v in w]
        object.__setattr__(self, "_packed", np.array(head + values, dtype=np.float64))

    @property
    def n_rules(self) -> int:
        """Number of rules, the product of the inputs' set counts."""
        return math.prod(len(c) for c in self.centres)

    @property
    def n_sets(self) -> tuple[int, ...]:
        """Sets per input."""
        return tuple(len(c) for c in self.centres)

    def pack(self) -> np.ndarray:
        """The packed form :func:`partition_basis` reads (module docstring); a copy."""
        return self._packed.copy()

    def basis(self, x: np.ndarray) -> np.ndarray:
        """ξ(x) for one state (n,) or a batch (m, n) of states (n > max(inputs)).

        Parameters
        ----------
        x : ndarray, shape (n,) or (m, n)

        Returns
        -------
        ndarray, shape (n_rules,) or (m, n_rules)
        """
        x = np.asarray(x, dtype=np.float64)
        if x.ndim not in (1, 2) or x.shape[-1] <= max(self.inputs):
            raise ValueError(
                f"basis: x has shape {x.shape}, expected (n,) or (m, n) with n > {max(self.inputs)}"
            )
        batch = np.atleast_2d(x)
        out = np.empty((batch.shape[0], self.n_rules))
        mu = np.empty(sum(self.n_sets))
        for row, target in zip(batch, out, strict=True):
            partition_basis(np.ascontiguousarray(row), self._packed, 0, target, mu)
        return out if x.ndim == 2 else out[0]


def uniform_basis(
    inputs: Sequence[int],
    ranges: Sequence[tuple[float, float]],
    counts: Sequence[int],
    overlap: float = 0.42,
) -> PartitionBasis:
    """Sets spread uniformly over each input's range, σ = ``overlap`` × spacing.

    Parameters
    ----------
    inputs : sequence of int
        Entries of x the basis reads.
    ranges : sequence of (low, high)
        The range of each input the sets cover (the outer centres sit at its ends).
    counts : sequence of int
        Sets per input (≥ 2; a single set is the constant 1 and gets width 1).
    overlap : float
        Width over spacing (default 0.42: neighbours cross near 0.5).

    Returns
    -------
    PartitionBasis

    Raises
    ------
    ValueError
        If the lengths differ, a range is empty, a count is < 1 or ``overlap`` ≤ 0.
    """
    if not len(inputs) == len(ranges) == len(counts):
        raise ValueError(
            f"uniform_basis: {len(inputs)} inputs, {len(ranges)} ranges and {len(counts)} "
            "counts, expected as many of each"
        )
    if not (math.isfinite(overlap) and overlap > 0):
        raise ValueError(f"basis.overlap: got {overlap!r}, expected a number > 0")
    centres: list[tuple[float, ...]] = []
    widths: list[tuple[float, ...]] = []
    for k, ((low, high), n) in enumerate(zip(ranges, counts, strict=True)):
        if not (isinstance(n, int) and 1 <= n <= MAX_SETS):
            raise ValueError(f"basis.counts[{k}]: got {n!r}, expected an int in [1, {MAX_SETS}]")
        if not (math.isfinite(low) and math.isfinite(high) and high > low):
            raise ValueError(f"basis.ranges[{k}]: got ({low!r}, {high!r}), expected low < high")
        if n == 1:
            centres.append((0.5 * (low + high),))
            widths.append((1.0,))
            continue
        spacing = (high - low) / (n - 1)
        centres.append(tuple(float(v) for v in np.linspace(low, high, n)))
        widths.append((overlap * spacing,) * n)
    return PartitionBasis(tuple(int(i) for i in inputs), tuple(centres), tuple(widths))


@numba.njit(cache=True, inline="always")
def basis_prefix(
    x: np.ndarray, p: np.ndarray, at: int, prefix: np.ndarray, mu: np.ndarray
) -> tuple[int, int, int]:
    """The normalised memberships of every input, and the products of all inputs but the last.

    ξ of :func:`partition_basis` is ξ_(i n_last + j) = prefix_i · μ̄_last,j: a caller can form
    it front to back in its own loop (the learning kernel does), which runs faster than the
    in-place expansion from the back and gives the same values.

    Parameters
    ----------
    x : ndarray
        The state; the basis reads the entries its header names.
    p : ndarray
        Holds the packed basis (:meth:`PartitionBasis.pack`) from ``at``.
    at : int
        Where the packed basis starts.
    prefix : ndarray, shape (≥ n_rules / n_last,)
        Receives prefix_i = (…(μ̄_1a μ̄_2b)…) over the inputs but the last, the first varying
        slowest (the single value 1.0 for a basis of one input).
    mu : ndarray, shape (≥ Σ n_k)
        Receives the normalised memberships μ̄_kj, input after input.

    Returns
    -------
    tuple of int
        (number of prefix products, where the last input's memberships start in ``mu``,
        number of sets of the last input).
    """
    n_inputs = int(p[at])
    values = at + 1 + 2 * n_inputs
    total_sets = 0
    for k in range(n_inputs):
        total_sets += int(p[at + 2 + 2 * k])
    widths = values + total_sets
    offset = 0
    for k in range(n_inputs):
        n_k = int(p[at + 2 + 2 * k])
        total = _memberships(
            x[int(p[at + 1 + 2 * k])], p, values + offset, p, widths + offset, n_k, mu, offset
        )
        for j in range(n_k):
            mu[offset + j] = mu[offset + j] / total
        offset += n_k
    prefix[0] = 1.0
    size = 1
    offset = 0
    for k in range(n_inputs - 1):
        n_k = int(p[at + 2 + 2 * k])
        for i in range(size - 1, -1, -1):  # expand in place from the back: input 1 slowest
            base = prefix[i]
            for j in range(n_k):
                prefix[i * n_k + j] = base * mu[offset + j]
        size *= n_k
        offset += n_k
    return size, offset, int(p[at + 2 * n_inputs])


@numba.njit(cache=True, inline="always")
def partition_basis(x: np.ndarray, p: np.ndarray, at: int, xi: np.ndarray, mu: np.ndarray) -> int:
    """Write ξ(x) of the packed basis at ``p[at:]`` into ``xi``; return the number of rules.

    Parameters
    ----------
    x : ndarray
        The state; the basis reads the entries its header names.
    p : ndarray
        Holds the packed basis (:meth:`PartitionBasis.pack`) from ``at``.
    at : int
        Where the packed basis starts.
    xi : ndarray, shape (≥ n_rules,)
        Receives ξ_l = Π_k μ̄_k,j_k(l), the first input varying slowest.
    mu : ndarray, shape (≥ Σ n_k)
        Scratch for the normalised memberships.
    """
    size, last, n_last = basis_prefix(x, p, at, xi, mu)
    for i in range(size - 1, -1, -1):  # the last input, in place from the back
        base = xi[i]
        for j in range(n_last):
            xi[i * n_last + j] = base * mu[last + j]
    return size * n_last
