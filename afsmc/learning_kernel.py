"""The compiled sample of the learning AFSMC (``afsmc-cl``, :mod:`afsmc.learning_afsmc`).

One call, with x the measured state and r = (y_d, ẏ_d, ÿ_d):

1. e, s, ρ (eqs. 2, 5, 6);
2. ξ_f(x) and ξ_G(q) (:func:`afsmc.partition_basis.partition_basis`), f̂_i = θ_iᵀξ_f
   (eq. 22's form), M(q) = Σ_l ξ_G,l M_l and Ĝ = G₀(I + M) (the anchored eq. 23);
3. u = Ĝ⁻¹ (ÿ_d − f̂ + ρ) + Ĝ⁻¹ K sat(s/φ): the equivalent control from the estimates, then
   the hitting term (the structure of §5, with a boundary layer in place of eq. 26);
4. the prediction error ε of the filtered identifier, from the filter states of the previous
   samples (no acceleration is measured: 1/(τp + 1) applied to q̈ is (q̇ − q̇_f)/τ);
5. the composite laws by forward Euler, each step projected (θ onto its box, each M_l onto
   its Frobenius ball of radius 1 − δ);
6. the filters advanced with this sample's ξ_f, G₀, ξ_G and u (they describe what acts on
   the plant over [t_k, t_k+1)), and ∫e.

The laws and their Lyapunov argument are in :mod:`afsmc.learning_afsmc`.
:func:`learning_estimates` is the estimate probe (:data:`afsmc.estimates.PROBE_SIGNATURE`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from afsmc.controller import STATUS_OK, STATUS_SINGULAR_GAIN
from afsmc.learning_layout import ANCHOR_ORIGIN as _ORIGIN
from afsmc.learning_layout import LEARNING_LAYOUT as _L
from afsmc.linalg2 import inverse_2x2, matmul_2x2, matvec_2x2
from afsmc.lowlevel import borrowed, stack_buffer
from afsmc.partition_basis import basis_prefix, partition_basis
from afsmc.plant_models import drift_and_gain_scalar_of
from afsmc.sliding import saturation, surface

__all__ = ["MAX_STACK_RULES", "learning_estimates", "learning_kernel"]

_ALPHA1, _ALPHA2, _K, _PHI = (_L.offset(f) for f in ("alpha1", "alpha2", "K", "boundary"))
_GAMMA, _BETA, _KAPPA, _TAU = (_L.offset(f) for f in ("gamma", "beta", "composite", "tau"))
_MTHETA, _RADIUS, _PLANT, _MODEL, _ANCHOR = (
    _L.offset(f) for f in ("theta_bound", "gain_radius", "plant", "nominal_model", "anchor")
)
_NF, _NG, _FB, _GB = (_L.offset(f) for f in ("f_rules", "g_rules", "f_basis", "g_basis"))

MAX_STACK_RULES = 4096
"""Bases of f̂ and of M up to this many rules each keep ξ on the stack; larger ones allocate."""
_MU = 256  # memberships: 4 inputs × 64 sets
_STACK = 3 * MAX_STACK_RULES + _MU


@numba.njit(cache=True, inline="always")
def _clip(v: float, bound: float) -> float:
    v = v if v > -bound else -bound
    return v if v < bound else bound


@numba.njit(cache=True, inline="always")
def _model(
    x: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    xi_f: np.ndarray,
    xi_g: np.ndarray,
    mu: np.ndarray,
    prefix: np.ndarray,
    composite: bool,
) -> tuple[float, float, float, float, float, float, float, float, float, float, tuple]:
    """ξ_f, ξ_G into the buffers; returns (f̂1, f̂2, M11, M12, M21, M22, G₀11, G₀12, G₀21,
    G₀22) and, with ``composite``, (θ_1ᵀξ̄_f, θ_2ᵀξ̄_f, ‖ξ̄_f‖²) of step 4 (else zeros).

    ξ_f is formed from its prefix products front to back (:func:`afsmc.partition_basis.
    basis_prefix`: ξ_f,l = prefix_i · μ̄_last,j, the values :func:`partition_basis` writes from
    the back, which no compiler can run ahead of its own stores). The three sums of step 4
    read only the state z, so they run in the loop that sums f̂ (five independent chains of
    additions instead of two, then three), each in its own order, as before.
    """
    n_f, n_g = int(p[_NF]), int(p[_NG])
    size, last, n_last = basis_prefix(x, p, int(p[_FB]), prefix, mu)
    f0 = f1 = 0.0
    pf0 = pf1 = nxi = 0.0
    th, xb = 2, 2 + 2 * n_f + 4 * n_g + 4
    l = 0
    for i in range(size):  # ξ_f,l = prefix_i · μ̄_last,j, l = i n_last + j
        base = prefix[i]
        for j in range(n_last):
            xi_f[l + j] = base * mu[last + j]
        l += n_last
    partition_basis(x, p, int(p[_GB]), xi_g, mu)  # reuses mu: after ξ_f is formed
    if composite:
        for l in range(n_f):
            a = xi_f[l]
            f0 += z[2 + l] * a
            f1 += z[2 + n_f + l] * a
            b = z[xb + l]
            pf0 += z[th + l] * b
            pf1 += z[th + n_f + l] * b
            nxi += b * b
    else:
        for l in range(n_f):
            a = xi_f[l]
            f0 += z[2 + l] * a
            f1 += z[2 + n_f + l] * a
    m00 = m01 = m10 = m11 = 0.0
    at = 2 + 2 * n_f
    for l in range(n_g):
        a = xi_g[l]
        m00 += z[at + l] * a
        m01 += z[at + n_g + l] * a
        m10 += z[at + 2 * n_g + l] * a
        m11 += z[at + 3 * n_g + l] * a
    q1, q2 = (0.0, 0.0) if p[_ANCHOR] == _ORIGIN else (x[0], x[1])
    _, _, g00, g01, g10, g11 = drift_and_gain_scalar_of(
        int(p[_MODEL]), q1, q2, 0.0, 0.0, p[_PLANT : _PLANT + 4]
    )
    return f0, f1, m00, m01, m10, m11, g00, g01, g10, g11, (pf0, pf1, nxi)


@numba.njit(cache=True, inline="always")
def _buffers(
    p: np.ndarray, scratch: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """ξ_f, ξ_G, the memberships and ξ_f's prefix products (:func:`_model`) in ``scratch``."""
    n_f, n_g = int(p[_NF]), int(p[_NG])
    if n_f > MAX_STACK_RULES or n_g > MAX_STACK_RULES:
        scratch = np.empty(2 * n_f + n_g + _MU)
    g_at, mu_at, prefix_at = n_f, n_f + n_g, n_f + n_g + _MU
    return (
        scratch[:g_at],
        scratch[g_at:mu_at],
        scratch[mu_at:prefix_at],
        scratch[prefix_at : prefix_at + n_f],
    )


@numba.njit(cache=True)
def learning_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """One sample of ``afsmc-cl`` (module docstring); the kernel contract of
    :mod:`afsmc.controller`. diag = (s1, s2, ‖θ‖, ‖M‖) after the update (θ(0) = 0, M(0) = 0).
    """
    x, r, z, p, u, diag = (
        borrowed(x),
        borrowed(r),
        borrowed(z),
        borrowed(p),
        borrowed(u),
        borrowed(diag),
    )
    xi_f, xi_g, mu, prefix = _buffers(p, stack_buffer(_STACK))
    n_f, n_g = int(p[_NF]), int(p[_NG])

    # 1. errors (eq. 2), surface (eq. 5), its rate's feedback ρ (eq. 6)
    e0, e1 = r[0] - x[0], r[1] - x[1]
    s0, rho0 = surface(e0, r[2] - x[2], z[0], p[_ALPHA1], p[_ALPHA2])
    s1, rho1 = surface(e1, r[3] - x[3], z[1], p[_ALPHA1 + 1], p[_ALPHA2 + 1])
    diag[0] = s0
    diag[1] = s1

    # 2. the estimates: f̂ = θᵀξ_f, Ĝ = G₀ (I + M) (and step 4's sums over the rules)
    gamma0, gamma1, beta, kappa = p[_GAMMA], p[_GAMMA + 1], p[_BETA], p[_KAPPA]
    adapting = not (gamma0 == 0.0 and gamma1 == 0.0 and beta == 0.0)
    f0, f1, m00, m01, m10, m11, g00, g01, g10, g11, sums = _model(
        x, z, p, xi_f, xi_g, mu, prefix, adapting and kappa > 0.0
    )
    h00, h01, h10, h11 = matmul_2x2(g00, g01, g10, g11, 1.0 + m00, m01, m10, 1.0 + m11)
    i00, i01, i10, i11, det = inverse_2x2(h00, h01, h10, h11)
    if not abs(det) > 1e-12:
        u[0] = 0.0
        u[1] = 0.0
        return STATUS_SINGULAR_GAIN

    # 3. equivalent control from the estimates, plus the hitting term
    ueq0, ueq1 = matvec_2x2(i00, i01, i10, i11, r[4] - f0 + rho0, r[5] - f1 + rho1)
    v0 = p[_K] * saturation(s0, p[_PHI])
    v1 = p[_K + 1] * saturation(s1, p[_PHI + 1])
    uh0, uh1 = matvec_2x2(i00, i01, i10, i11, v0, v1)
    u0, u1 = ueq0 + uh0, ueq1 + uh1
    u[0] = u0
    u[1] = u1
    z[0] = z[0] + dt * e0
    z[1] = z[1] + dt * e1

    if not adapting:
        diag[2] = 0.0
        diag[3] = 0.0
        return STATUS_OK
    th, ga = 2, 2 + 2 * n_f
    yf = ga + 4 * n_g
    wb, xb, ph = yf + 2, yf + 4, yf + 4 + n_f
    tau = p[_TAU]

    # 4. prediction error of the filtered identifier, normalised by the regressor's size
    c0 = c1 = 0.0
    if kappa > 0.0:
        pf0, pf1, nxi = sums  # θ_iᵀξ̄_f and ‖ξ̄_f‖², summed with f̂ (:func:`_model`)
        pm0 = pm1 = nphi0 = nphi1 = 0.0
        for l in range(n_g):
            for kj in range(4):
                m = z[ga + kj * n_g + l]
                a0 = z[ph + kj * n_g + l]
                a1 = z[ph + (4 + kj) * n_g + l]
                pm0 += m * a0
                pm1 += m * a1
                nphi0 += a0 * a0
                nphi1 += a1 * a1
        eps0 = (x[2] - z[yf]) / tau - (pf0 + z[wb] + pm0)
        eps1 = (x[3] - z[yf + 1]) / tau - (pf1 + z[wb + 1] + pm1)
        c0 = kappa * eps0 / (1.0 + kappa * dt * (gamma0 * nxi + beta * nphi0))
        c1 = kappa * eps1 / (1.0 + kappa * dt * (gamma1 * nxi + beta * nphi1))

    # 5. the composite laws, projected
    bound, radius = p[_MTHETA], p[_RADIUS]
    filtered = kappa > 0.0
    # forward Euler of 1/(τp + 1); τ ≤ Ts passes the signal through
    a_f = min(dt / tau, 1.0) if filtered else 0.0
    # Three passes where there was one, each with the same operations: the updates of θ and
    # of ξ̄_f vectorise (an unsigned index spares numba's negative-index select, which keeps
    # LLVM from vectorising), and ‖θ‖², a sequential sum that cannot, runs on its own in
    # the same order (l = 0, 1, …) instead of holding the updates to its pace.
    theta0, theta1, xbar = z[th : th + n_f], z[th + n_f : th + 2 * n_f], z[xb : xb + n_f]
    step0, step1 = dt * gamma0, dt * gamma1  # (dt γ_i)(…), as dt * gamma0 * (…) evaluates
    for i in range(n_f):
        rule = numba.uint64(i)
        a, b = xi_f[rule], xbar[rule]
        theta0[rule] = _clip(theta0[rule] + step0 * (c0 * b - s0 * a), bound)
        theta1[rule] = _clip(theta1[rule] + step1 * (c1 * b - s1 * a), bound)
    if filtered:  # step 6's filter of ξ_f, once ξ̄_f is read (nothing else reads it)
        for i in range(n_f):
            rule = numba.uint64(i)
            xbar[rule] += a_f * (xi_f[rule] - xbar[rule])
    norm_theta = 0.0
    for i in range(n_f):
        rule = numba.uint64(i)
        t0, t1 = theta0[rule], theta1[rule]
        norm_theta += t0 * t0 + t1 * t1
    gs0 = g00 * s0 + g10 * s1  # (G₀ᵀ s)_k
    gs1 = g01 * s0 + g11 * s1
    norm_gain = 0.0
    for l in range(n_g):
        a = xi_g[l]
        n2 = 0.0
        for kj in range(4):
            gk = gs0 if kj < 2 else gs1
            uj = u0 if kj % 2 == 0 else u1
            step = c0 * z[ph + kj * n_g + l] + c1 * z[ph + (4 + kj) * n_g + l] - a * gk * uj
            v = z[ga + kj * n_g + l] + dt * beta * step
            z[ga + kj * n_g + l] = v
            n2 += v * v
        if n2 > radius * radius:  # the Frobenius ball of radius 1 − δ
            scale = radius / math.sqrt(n2)
            for kj in range(4):
                z[ga + kj * n_g + l] *= scale
            n2 = radius * radius
        norm_gain += n2
    diag[2] = math.sqrt(norm_theta)
    diag[3] = math.sqrt(norm_gain)

    # 6. the identifier's filters, with what acts on the plant over [t_k, t_k+1)
    #    (ξ̄_f's, in step 5's loop)
    if filtered:
        a = a_f
        z[yf] += a * (x[2] - z[yf])
        z[yf + 1] += a * (x[3] - z[yf + 1])
        w0, w1 = matvec_2x2(g00, g01, g10, g11, u0, u1)
        z[wb] += a * (w0 - z[wb])
        z[wb + 1] += a * (w1 - z[wb + 1])
        for l in range(n_g):
            b = xi_g[l]
            for kj in range(4):
                k, j = kj // 2, kj % 2
                uj = u0 if j == 0 else u1
                g0k = g00 if k == 0 else g01  # G₀_{1k}
                g1k = g10 if k == 0 else g11  # G₀_{2k}
                z[ph + kj * n_g + l] += a * (g0k * b * uj - z[ph + kj * n_g + l])
                z[ph + (4 + kj) * n_g + l] += a * (g1k * b * uj - z[ph + (4 + kj) * n_g + l])
    return STATUS_OK


@numba.njit(cache=True)
def learning_estimates(
    x: np.ndarray, r: np.ndarray, z: np.ndarray, p: np.ndarray, out: np.ndarray
) -> int:
    """The estimate probe of ``afsmc-cl`` (:data:`afsmc.estimates.PROBE_SIGNATURE`).

    Writes (f̂1, f̂2, Ĝ11, Ĝ12, Ĝ21, Ĝ22, u_eq,1, u_eq,2, ‖ξ_f‖², ‖ξ_G‖²) at x with the state z,
    as the kernel's next call would compute them (u_eq = Ĝ⁻¹ (ÿ_d − f̂ + ρ)); returns
    :data:`~afsmc.controller.STATUS_SINGULAR_GAIN` (and NaN for u_eq) where Ĝ is singular.
    """
    xi_f, xi_g, mu, prefix = _buffers(p, stack_buffer(_STACK))
    f0, f1, m00, m01, m10, m11, g00, g01, g10, g11, _ = _model(
        x, z, p, xi_f, xi_g, mu, prefix, False
    )
    h00, h01, h10, h11 = matmul_2x2(g00, g01, g10, g11, 1.0 + m00, m01, m10, 1.0 + m11)
    out[0], out[1], out[2], out[3], out[4], out[5] = f0, f1, h00, h01, h10, h11
    nf = ng = 0.0
    for l in range(int(p[_NF])):
        nf += xi_f[l] * xi_f[l]
    for l in range(int(p[_NG])):
        ng += xi_g[l] * xi_g[l]
    out[8], out[9] = nf, ng
    i00, i01, i10, i11, det = inverse_2x2(h00, h01, h10, h11)
    if not abs(det) > 1e-12:
        out[6] = out[7] = math.nan
        return STATUS_SINGULAR_GAIN
    _, rho0 = surface(r[0] - x[0], r[2] - x[2], z[0], p[_ALPHA1], p[_ALPHA2])
    _, rho1 = surface(r[1] - x[1], r[3] - x[3], z[1], p[_ALPHA1 + 1], p[_ALPHA2 + 1])
    out[6], out[7] = matvec_2x2(i00, i01, i10, i11, r[4] - f0 + rho0, r[5] - f1 + rho1)
    return STATUS_OK
