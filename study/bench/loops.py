"""The compiled loop ``afsmc-study bench`` measures the engine against.

:func:`plain_afsmc` is the obvious hand-written program: the paper's AFSMC (same maths and
  design values as the registered ``afsmc``: 625 rules, ξ by the product factorisation,
  û_eq, hitting control, blend, adaptive laws with projection) in one numba function with the
  plant's RK4 step and a zero-order hold. No controller interface, no Ĝ guard, no drift
  diagnostics, no disturbance, noise or failure checks: a floor, not a competitor.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from afsmc.adaptive_kernel import HEADER, N_INPUTS
from afsmc.fuzzy import memberships
from afsmc.plant import acceleration_scalar
from afsmc.signals.reference import evaluate_reference

__all__ = ["plain_afsmc"]


@numba.njit(cache=True)
def _accelerations(
    x0: float, x1: float, x2: float, x3: float, u0: float, u1: float, plant: np.ndarray
) -> tuple[float, float, float, float]:
    a, b = acceleration_scalar(x0, x1, x2, x3, u0, u1, 0.0, 0.0, plant)
    return x2, x3, a, b


@numba.njit(cache=True)
def plain_afsmc(
    p: np.ndarray, plant: np.ndarray, x0: np.ndarray, ref_p: np.ndarray, Ts: float, n_steps: int
) -> tuple[np.ndarray, np.ndarray]:
    """Run the AFSMC with packed parameters ``p`` (its own layout) as one plain loop.

    Returns the states (n_steps + 1, 4) and inputs (n_steps + 1, 2).
    """
    n_sets = int(p[26])
    n = n_sets**N_INPUTS
    init_at = HEADER + 2 * N_INPUTS * n_sets
    theta = p[init_at : init_at + 2 * n].copy()
    w = p[init_at + 2 * n : init_at + 6 * n].copy()
    X = np.empty((n_steps + 1, 4))
    U = np.empty((n_steps + 1, 2))
    mu = np.empty(N_INPUTS * n_sets)
    xi = np.empty(n)
    r = np.empty(6)
    x = x0.copy()
    for k in range(n_steps + 1):
        t = k * Ts
        for i in range(4):
            X[k, i] = x[i]
        evaluate_reference(t, ref_p, r)
        e0, e1 = r[0] - x[0], r[1] - x[1]
        s0, s1 = r[2] - x[2] + p[0] * e0, r[3] - x[3] + p[1] * e1
        rho0, rho1 = p[0] * (r[2] - x[2]), p[1] * (r[3] - x[3])
        tot0 = memberships(x[0], p, HEADER, p, HEADER + 4 * n_sets, n_sets, mu, 0)
        tot1 = memberships(x[1], p, HEADER + n_sets, p, HEADER + 5 * n_sets, n_sets, mu, n_sets)
        tot2 = memberships(
            x[2], p, HEADER + 2 * n_sets, p, HEADER + 6 * n_sets, n_sets, mu, 2 * n_sets
        )
        tot3 = memberships(
            x[3], p, HEADER + 3 * n_sets, p, HEADER + 7 * n_sets, n_sets, mu, 3 * n_sets
        )
        f0 = f1 = g00 = g01 = g10 = g11 = 0.0
        l = 0
        for a in range(n_sets):
            va = mu[a] / tot0
            for b in range(n_sets):
                vb = va * mu[n_sets + b] / tot1
                for c in range(n_sets):
                    vc = vb * mu[2 * n_sets + c] / tot2
                    for d in range(n_sets):
                        v = vc * mu[3 * n_sets + d] / tot3
                        xi[l] = v
                        f0 += theta[l] * v
                        f1 += theta[n + l] * v
                        g00 += w[l] * v
                        g01 += w[n + l] * v
                        g10 += w[2 * n + l] * v
                        g11 += w[3 * n + l] * v
                        l += 1
        det = g00 * g11 - g01 * g10
        i00, i01, i10, i11 = g11 / det, -g01 / det, -g10 / det, g00 / det
        q0 = r[4] - f0 + rho0 + p[4] * p[6] * np.sign(s0)
        q1 = r[5] - f1 + rho1 + p[5] * p[7] * np.sign(s1)
        ueq0, ueq1 = i00 * q0 + i01 * q1, i10 * q0 + i11 * q1
        h0 = np.sign(s0) * (p[8] + abs(r[4]) + abs(rho0) + p[10] * abs(ueq0) + p[11] * abs(ueq1))
        h1 = np.sign(s1) * (p[9] + abs(r[5]) + abs(rho1) + p[12] * abs(ueq0) + p[13] * abs(ueq1))
        m0 = 1.0 - math.exp(-((s0 / p[20]) ** 2))
        m1 = 1.0 - math.exp(-((s1 / p[20]) ** 2))
        u0 = ueq0 + m0 * (i00 * h0 + i01 * h1)
        u1 = ueq1 + m1 * (i10 * h0 + i11 * h1)
        U[k, 0], U[k, 1] = u0, u1
        # adaptive laws (eqs. 24–25), forward Euler, projection onto the boxes
        st0, st1 = -Ts * p[14] * s0, -Ts * p[15] * s1
        sw00, sw01 = -Ts * p[16] * s0 * ueq0, -Ts * p[17] * s0 * ueq1
        sw10, sw11 = -Ts * p[18] * s1 * ueq0, -Ts * p[19] * s1 * ueq1
        bt, bw = p[21], p[22]
        for l in range(n):
            v = xi[l]
            theta[l] = min(bt, max(-bt, theta[l] + st0 * v))
            theta[n + l] = min(bt, max(-bt, theta[n + l] + st1 * v))
            w[l] = min(bw, max(-bw, w[l] + sw00 * v))
            w[n + l] = min(bw, max(-bw, w[n + l] + sw01 * v))
            w[2 * n + l] = min(bw, max(-bw, w[2 * n + l] + sw10 * v))
            w[3 * n + l] = min(bw, max(-bw, w[3 * n + l] + sw11 * v))
        if k == n_steps:
            break
        # RK4 of the true plant over one sample, u held
        h = Ts
        a0, a1, a2, a3 = _accelerations(x[0], x[1], x[2], x[3], u0, u1, plant)
        b0, b1, b2, b3 = _accelerations(
            x[0] + 0.5 * h * a0,
            x[1] + 0.5 * h * a1,
            x[2] + 0.5 * h * a2,
            x[3] + 0.5 * h * a3,
            u0,
            u1,
            plant,
        )
        c0, c1, c2, c3 = _accelerations(
            x[0] + 0.5 * h * b0,
            x[1] + 0.5 * h * b1,
            x[2] + 0.5 * h * b2,
            x[3] + 0.5 * h * b3,
            u0,
            u1,
            plant,
        )
        d0, d1, d2, d3 = _accelerations(
            x[0] + h * c0, x[1] + h * c1, x[2] + h * c2, x[3] + h * c3, u0, u1, plant
        )
        x[0] += h / 6.0 * (a0 + 2.0 * b0 + 2.0 * c0 + d0)
        x[1] += h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
        x[2] += h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
        x[3] += h / 6.0 * (a3 + 2.0 * b3 + 2.0 * c3 + d3)
    return X, U
