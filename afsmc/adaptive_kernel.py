"""The AFSMC's compiled sample (steps 1–5 of :mod:`afsmc.adaptive`), allocation-free.

One call does, with N rules and no array allocated:

1. the memberships of the four inputs (4 × n_sets exponentials, eq. 17), each input's divided
   by their sum, μ̄_kj = μ_kj / Σ_j μ_kj (4 × n_sets divisions);
2. ξ_l = (μ̄_1a μ̄_2b)(μ̄_3c μ̄_4d) (eq. 19 by the product factorisation of its denominator,
   as two n_sets² pair tables and one outer product) into a buffer on the kernel's stack, then
   f̂ = θᵀξ and Ĝ = wᵀξ (eqs. 22–23) in one vector pass over the six rows;
3. the control law in scalars (û_eq, eq. 26, eqs. 31–33);
4. the updates of θ (eq. 24) and w (eq. 25) with projection and the drift diagnostics
   ‖θ − θ0‖, ‖w − w0‖ (diag[2:4]) in one vector pass per row
   (:func:`afsmc.lanes.project_rows`); when every row of θ0 and w0 is one value (the
   defaults; header field ``initial_rows_constant``) the pass subtracts those six values
   instead of reading θ0 and w0, so its working set (θ, w
   and ξ, 35 KB at 625 rules) stays in a 48 KB L1 cache; the same operations either way.
   With ``initial_gain = "measured"`` w0's four row values are the run's own, read from the
   state z after w (:data:`afsmc.adaptive_layout.ROWS_MEASURED`), so the drift is measured
   from the estimate the run started from.

**The order of the floating-point operations is fixed here, the same on every machine**, and
differs from the straightforward implementation (:func:`afsmc.fuzzy.fuzzy_basis` and six
sequential sums), so results agree with it to rounding, not bit for bit:

* ξ from normalised memberships: (μ̄_1a μ̄_2b)(μ̄_3c μ̄_4d) instead of (((μ_1a/Σ_1) μ_2b/Σ_2)
  μ_3c/Σ_3) μ_4d/Σ_4: 20 divisions a sample instead of 780 (relative difference ≤ 4e-15);
* every sum over the rules (the six estimates, the drift norms) in eight interleaved lanes,
  lane j holding the terms 8q + j in the order of q, the last block zero-padded, reduced as
  ((S0 + S1) + (S2 + S3)) + ((S4 + S5) + (S6 + S7)) (:func:`afsmc.lanes.lane_dot_rows`,
  :func:`afsmc.lanes.project_rows`: explicit 8-wide vector operations in the IR, no
  fast-math flag, so the order does not depend on the CPU's vector width); the updates run
  from the rows' last block to their first (so the next sample's estimates find the first
  blocks in cache), so the drift lanes add their terms in that order; the drift norms sum the
  rows' squared distances as r0 + r1 (θ) and (r2 + r3) + (r4 + r5) (w). A sequential
  sum is a chain of 625 dependent additions per row; the lanes run eight times as wide.

Same config → same numbers bit for bit still holds. Against the stored tables of the five
bundled studies made with the sequential order: no run of default, roa, realism or
montecarlo changes outcome, and no metric moves by more than 5e-13 relative (roa, whose large
initial angles amplify rounding: 2.5e-5), medians ≈ 1e-16. In the ablation study, whose high
adaptation gains with little or no hitting control make trajectories sensitive to rounding,
one run of 174 changes outcome (afsmc-lowhit at adaptation scale 1e5, which failed at 11.2 s
and now holds) and metrics of such runs move by up to 16 %: a measure of how fragile those
configurations are, not of the new order.

* **The Ĝ guard without a second pass.** The guard rejects an update of w when
  |det Ĝ⁺(x)| < det_min, with Ĝ⁺ the estimate after the update. Since |w| ≤ M_w (projection),
  clipping is 1-Lipschitz and ξ ≥ 0 with Σξ ≤ 1 + O(ε),
  |Ĝ⁺_k − Ĝ_k| ≤ δ_k = |Δ_k| + (ε + 2γ_N) M_w, where Δ_k is row k's step and γ_N = Nε/(1−Nε)
  bounds the rounding of both sums (in any order of summation). If |det Ĝ| minus the
  resulting bound on the change of the determinant (with its own rounding) is still
  ≥ det_min, the update passes the guard for certain and Ĝ⁺ is never formed; otherwise Ĝ⁺ is
  formed (:func:`_guard_exact`, sequential sums) and decides. On the paper's run the
  shortcut decides every one of the 20,001 samples.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from afsmc.adaptive_layout import AFSMC_LAYOUT as _L
from afsmc.adaptive_layout import ROWS_CONSTANT as _CODE_CONSTANT
from afsmc.adaptive_layout import ROWS_MEASURED as _CODE_MEASURED
from afsmc.controller import STATUS_OK, STATUS_SINGULAR_GAIN
from afsmc.fuzzy import memberships
from afsmc.lanes import lane_dot_rows, project_rows
from afsmc.linalg2 import inverse_2x2, matvec_2x2
from afsmc.lowlevel import borrowed, stack_buffer
from afsmc.sliding import BLEND_SURFACE, hitting_term, nonzero_membership, sign, surface

__all__ = [
    "HEADER",
    "MAX_STACK_RULES",
    "N_INPUTS",
    "afsmc_kernel",
    "basis_and_estimates",
]

# Offsets into the packed parameter vector p, declared in afsmc.adaptive_layout (the header;
# the grid and θ0, w0 follow). Plain ints: numba freezes them as compile-time constants.
_ALPHA1, _ALPHA2, _K, _ETA, _FMAX = (
    _L.offset(f) for f in ("alpha1", "alpha2", "K", "eta", "f_max")
)
_GMAX, _GAMMA, _BETA = (_L.offset(f) for f in ("g_max", "gamma", "beta"))
_PHI, _MTHETA, _MW, _DETMIN = (
    _L.offset(f) for f in ("blend_width", "theta_bound", "w_bound", "det_min")
)
_HITTING, _BLEND, _NSETS = (_L.offset(f) for f in ("hitting", "blend", "n_sets"))
_ROWS_CONSTANT, _ROW_VALUES = (
    _L.offset(f) for f in ("initial_rows_constant", "initial_row_values")
)
HEADER = _L.size
"""Length of p's header; the grid centres and widths, θ0 and w0 follow."""
N_INPUTS = 4
"""Inputs of the fuzzy systems, x = (q1, q2, q̇1, q̇2)."""
MAX_STACK_RULES = 4096
"""Rule bases up to this size (8 sets per input) keep ξ on the stack; larger ones allocate."""
_MAX_STACK_SETS = 8
_STACK = MAX_STACK_RULES + N_INPUTS * _MAX_STACK_SETS + 2 * _MAX_STACK_SETS**2
_EPS = 2.0**-53  # unit roundoff of float64


_memberships = numba.njit(inline="always")(memberships.py_func)
""":func:`afsmc.fuzzy.memberships` inlined (no call, so no reference counting of its arrays)."""


@numba.njit(cache=True, inline="always")
def _normalise(mu: np.ndarray, at: int, n_sets: int, total: float) -> None:
    """μ̄_kj = μ_kj / Σ_j μ_kj in place (the per-input factor of eq. 19)."""
    for j in range(n_sets):
        mu[at + j] = mu[at + j] / total


@numba.njit(cache=True, inline="always")
def _outer(a: np.ndarray, a_at: int, b: np.ndarray, b_at: int, n: int, out: np.ndarray) -> None:
    """out[i·n + j] = a[a_at + i] · b[b_at + j] for i, j < n."""
    for i in range(n):
        v = a[a_at + i]
        for j in range(n):
            out[i * n + j] = v * b[b_at + j]


@numba.njit(cache=True, inline="always")
def basis_and_estimates(
    x: np.ndarray, p: np.ndarray, z: np.ndarray, xi: np.ndarray, mu: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """ξ(x) (eq. 19) into ``xi`` and (f̂1, f̂2, ĝ11, ĝ12, ĝ21, ĝ22) (eqs. 22–23), one pass.

    Parameters
    ----------
    x : ndarray, shape (4,)
        Measured state, the fuzzy systems' input.
    p : ndarray
        The AFSMC's packed parameters (grid at :data:`HEADER`).
    z : ndarray
        The AFSMC's state (∫e, θ, w).
    xi : ndarray, shape (≥ N,)
        Receives ξ_l = (μ̄_1a μ̄_2b)(μ̄_3c μ̄_4d), μ̄_kj = μ_kj / Σ_j μ_kj (module docstring);
        equal to :func:`afsmc.fuzzy.fuzzy_basis` up to rounding.
    mu : ndarray, shape (≥ :data:`N_INPUTS` n_sets + 2 n_sets²)
        Scratch for the memberships and the two pair products.

    Returns
    -------
    tuple of float
        f̂_i = θ_iᵀ ξ and ĝ_ij = w_ijᵀ ξ, each summed in the lane order of
        :func:`afsmc.lanes.lane_dot_rows`, then plus its last N mod 8 terms in order.
    """
    n_sets = int(p[_NSETS])
    n = n_sets**N_INPUTS
    pairs = n_sets * n_sets
    if xi.shape[0] < n or mu.shape[0] < N_INPUTS * n_sets + 2 * pairs:
        raise ValueError("basis_and_estimates: xi or mu is shorter than N, 4 n_sets + 2 n_sets²")
    widths_at = HEADER + N_INPUTS * n_sets
    for k in range(N_INPUTS):
        at = k * n_sets
        total = _memberships(x[k], p, HEADER + at, p, widths_at + at, n_sets, mu, at)
        _normalise(mu, at, n_sets, total)
    first = mu[N_INPUTS * n_sets : N_INPUTS * n_sets + pairs]
    second = mu[N_INPUTS * n_sets + pairs : N_INPUTS * n_sets + 2 * pairs]
    _outer(mu, 0, mu, n_sets, n_sets, first)  # μ̄_1a μ̄_2b, a slowest
    _outer(mu, 2 * n_sets, mu, 3 * n_sets, n_sets, second)  # μ̄_3c μ̄_4d
    _outer(first, 0, second, 0, pairs, xi)  # rule l = (a n + b) n² + (c n + d)
    f0, f1, g00, g01, g10, g11 = lane_dot_rows(xi, z, 2, n, 6, n)
    return f0, f1, g00, g01, g10, g11


@numba.njit(cache=True, inline="always")
def _clip(v: float, bound: float) -> float:
    """min(bound, max(−bound, v)) as numba's builtins evaluate it (NaN → −bound), branch-free."""
    v = v if v > -bound else -bound
    return v if v < bound else bound


@numba.njit(cache=True)
def _guard_passes_surely(
    g00: float,
    g01: float,
    g10: float,
    g11: float,
    det_hat: float,
    d00: float,
    d01: float,
    d10: float,
    d11: float,
    bound: float,
    det_min: float,
    n: int,
) -> bool:
    """True only if the update with row steps d passes the Ĝ guard (module docstring)."""
    gamma = n * _EPS / (1.0 - n * _EPS)
    slack = (_EPS + 2.0 * gamma) * bound
    e0 = 1.001 * (abs(d00) + slack)
    e1 = 1.001 * (abs(d01) + slack)
    e2 = 1.001 * (abs(d10) + slack)
    e3 = 1.001 * (abs(d11) + slack)
    a0, a1, a2, a3 = abs(g00), abs(g01), abs(g10), abs(g11)
    change = a0 * e3 + e0 * a3 + e0 * e3 + a1 * e2 + e1 * a2 + e1 * e2
    size = (a0 + e0) * (a3 + e3) + (a1 + e1) * (a2 + e2)
    lowest = abs(det_hat) - (1.01 * change + 16.0 * _EPS * (size + abs(det_hat)))
    return lowest >= det_min  # False for NaN: then the exact test decides


@numba.njit(cache=True)
def _guard_exact(
    z: np.ndarray,
    w_at: int,
    n: int,
    xi: np.ndarray,
    d00: float,
    d01: float,
    d10: float,
    d11: float,
    bound: float,
) -> float:
    """|det Ĝ⁺(x)| with Ĝ⁺ formed from the projected update (the guard's own test)."""
    g0 = g1 = g2 = g3 = 0.0
    for l in range(n):
        a = xi[l]
        g0 += _clip(z[w_at + l] + d00 * a, bound) * a
        g1 += _clip(z[w_at + n + l] + d01 * a, bound) * a
        g2 += _clip(z[w_at + 2 * n + l] + d10 * a, bound) * a
        g3 += _clip(z[w_at + 3 * n + l] + d11 * a, bound) * a
    return abs(g0 * g3 - g1 * g2)


@numba.njit(cache=True)
def afsmc_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """One AFSMC sample (module docstring); the kernel contract of :mod:`afsmc.controller`.

    State z = (∫e (2), θ (2 × N), w (4 × N)[, w0's 4 row values when ``initial_gain`` is
    "measured"]); p = header, grid centres and widths, θ0, w0.
    """
    x, r, z, p, u, diag = (
        borrowed(x),
        borrowed(r),
        borrowed(z),
        borrowed(p),
        borrowed(u),
        borrowed(diag),
    )
    n_sets = int(p[_NSETS])
    n = n_sets**N_INPUTS
    if n <= MAX_STACK_RULES and n_sets <= _MAX_STACK_SETS:
        scratch = stack_buffer(_STACK)
    else:
        scratch = np.empty(n + N_INPUTS * n_sets + 2 * n_sets * n_sets)
    xi = scratch[:n]
    mu = scratch[n:]

    # 1. errors (eq. 2), surface (eq. 5) and the feedback of its rate (eq. 6)
    e0 = r[0] - x[0]
    e1 = r[1] - x[1]
    s0, rho0 = surface(e0, r[2] - x[2], z[0], p[_ALPHA1], p[_ALPHA2])
    s1, rho1 = surface(e1, r[3] - x[3], z[1], p[_ALPHA1 + 1], p[_ALPHA2 + 1])
    ydd0, ydd1 = r[4], r[5]

    # 2. ξ(x) (eq. 19), f̂ (eq. 22), Ĝ (eq. 23)
    f0, f1, g00, g01, g10, g11 = basis_and_estimates(x, p, z, xi, mu)
    i00, i01, i10, i11, det = inverse_2x2(g00, g01, g10, g11)
    diag[0] = s0
    diag[1] = s1
    if not abs(det) > 1e-12:
        u[0] = 0.0
        u[1] = 0.0
        return STATUS_SINGULAR_GAIN

    # 3. û_eq = Ĝ⁻¹ (ÿ_d − f̂ + ρ + K η sgn s), hitting control (eq. 26), blend (eqs. 31–33)
    v0 = p[_K] * p[_ETA] * sign(s0)
    v1 = p[_K + 1] * p[_ETA + 1] * sign(s1)
    q0, q1 = ydd0 - f0 + rho0 + v0, ydd1 - f1 + rho1 + v1
    ueq0, ueq1 = matvec_2x2(i00, i01, i10, i11, q0, q1)
    if p[_HITTING] > 0.0:
        h0 = hitting_term(s0, p[_FMAX], p[_GMAX], p[_GMAX + 1], ueq0, ueq1, ydd0, rho0)
        h1 = hitting_term(s1, p[_FMAX + 1], p[_GMAX + 2], p[_GMAX + 3], ueq0, ueq1, ydd1, rho1)
        m0 = nonzero_membership(s0, p[_PHI])
        m1 = nonzero_membership(s1, p[_PHI])
        if int(p[_BLEND]) == BLEND_SURFACE:
            c0, c1 = matvec_2x2(i00, i01, i10, i11, m0 * h0, m1 * h1)
            u[0] = ueq0 + c0
            u[1] = ueq1 + c1
        else:
            c0, c1 = matvec_2x2(i00, i01, i10, i11, h0, h1)
            u[0] = ueq0 + m0 * c0
            u[1] = ueq1 + m1 * c1
    else:
        u[0] = ueq0
        u[1] = ueq1

    # 4. ∫e, and the adaptive laws (eqs. 24–25) by forward Euler with projection (eqs. 20–21)
    z[0] = z[0] + dt * e0
    z[1] = z[1] + dt * e1
    theta_on = not (p[_GAMMA] == 0.0 and p[_GAMMA + 1] == 0.0)
    w_on = not (
        p[_BETA] == 0.0 and p[_BETA + 1] == 0.0 and p[_BETA + 2] == 0.0 and p[_BETA + 3] == 0.0
    )
    if not (theta_on or w_on):
        diag[2] = 0.0  # adaptation off: θ and w stay at θ0 and w0
        diag[3] = 0.0
        return STATUS_OK
    st0 = st1 = d00 = d01 = d10 = d11 = 0.0  # a zero step leaves its row untouched
    if theta_on:
        st0 = -dt * p[_GAMMA] * s0
        st1 = -dt * p[_GAMMA + 1] * s1
    w_at = 2 + 2 * n
    m_theta, m_w = p[_MTHETA], p[_MW]
    if w_on:
        d00 = -dt * p[_BETA] * s0 * ueq0
        d01 = -dt * p[_BETA + 1] * s0 * ueq1
        d10 = -dt * p[_BETA + 2] * s1 * ueq0
        d11 = -dt * p[_BETA + 3] * s1 * ueq1
        if not (
            _guard_passes_surely(g00, g01, g10, g11, det, d00, d01, d10, d11, m_w, p[_DETMIN], n)
            or not (_guard_exact(z, w_at, n, xi, d00, d01, d10, d11, m_w) < p[_DETMIN])
        ):
            d00 = d01 = d10 = d11 = 0.0  # the guard rejects the update of w
    steps = (st0, st1, d00, d01, d10, d11)
    bounds = (m_theta, m_theta, m_w, m_w, m_w, m_w)
    rows_code = p[_ROWS_CONSTANT]
    if rows_code == _CODE_CONSTANT:  # θ0, w0 row-constant: their six values, not 30 KB read
        at = _ROW_VALUES
        initial = (p[at], p[at + 1], p[at + 2], p[at + 3], p[at + 4], p[at + 5])
        r0, r1, r2, r3, r4, r5 = project_rows(xi, z, 2, n, 6, steps, bounds, initial, 0, n)
    elif rows_code == _CODE_MEASURED:  # w0's rows measured at x(0): kept in z after w
        at, tail = _ROW_VALUES, 2 + 6 * n
        initial = (p[at], p[at + 1], z[tail], z[tail + 1], z[tail + 2], z[tail + 3])
        r0, r1, r2, r3, r4, r5 = project_rows(xi, z, 2, n, 6, steps, bounds, initial, 0, n)
    else:
        theta0_at = HEADER + 2 * N_INPUTS * n_sets  # θ0 and w0 follow the grid in p
        r0, r1, r2, r3, r4, r5 = project_rows(xi, z, 2, n, 6, steps, bounds, p, theta0_at, n)
    diag[2] = math.sqrt(r0 + r1) if theta_on else 0.0
    diag[3] = math.sqrt((r2 + r3) + (r4 + r5)) if w_on else 0.0
    return STATUS_OK
