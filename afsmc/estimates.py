"""Estimate probes: what a learning controller believes f and G are, read from its state.

A controller that learns a model (the paper's AFSMC, ``afsmc-cl``) may offer a *probe*: a
compiled function of :data:`PROBE_SIGNATURE`,

    probe(x, r, z, p, out) -> status

that writes, at measured state x, reference r and controller state z (before the kernel's
call at that sample),

=====  ==============================================================================
out    meaning
=====  ==============================================================================
0:2    f̂(x), the estimate of the drift f of paper eq. 1
2:6    Ĝ(x) row by row, the estimate of the input gain G
6:8    u_eq, the part of u that comes from the learned model (the equivalent control)
8:10   ‖ξ‖² of the basis of f̂ and of the basis of Ĝ at x
=====  ==============================================================================

The controller names it as its :attr:`~afsmc.controller.Controller.estimates` attribute; the
study's learning metrics (:mod:`study.sim.learning_metrics`) replay a run through the kernel and
read the probe at every sample. A probe only reads: it never changes z.
:func:`afsmc_estimates` is the paper AFSMC's.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import types

from afsmc.adaptive_kernel import (
    _ALPHA1,
    _ALPHA2,
    _ETA,
    _K,
    _NSETS,
    _STACK,
    N_INPUTS,
    basis_and_estimates,
)
from afsmc.controller import STATUS_OK, STATUS_SINGULAR_GAIN
from afsmc.linalg2 import inverse_2x2, matvec_2x2
from afsmc.lowlevel import stack_buffer
from afsmc.sliding import sign, surface

__all__ = ["N_ESTIMATES", "PROBE_SIGNATURE", "afsmc_estimates"]

N_ESTIMATES = 10
"""Length of a probe's ``out``."""

_vec = types.float64[::1]
PROBE_SIGNATURE = types.int64(_vec, _vec, _vec, _vec, _vec)
"""numba signature of a probe: (x, r, z, p, out) -> status."""


@numba.njit(cache=True)
def afsmc_estimates(
    x: np.ndarray, r: np.ndarray, z: np.ndarray, p: np.ndarray, out: np.ndarray
) -> int:
    """The paper AFSMC's probe: f̂ = θᵀξ (eq. 22), Ĝ = [w_ijᵀξ] (eq. 23), and
    û_eq = Ĝ⁻¹ (ÿ_d − f̂ + ρ + K η sgn s) (§5), the part of u its hitting term does not add.
    """
    n_sets = int(p[_NSETS])
    n = n_sets**N_INPUTS
    scratch = stack_buffer(_STACK)
    if scratch.shape[0] < n + N_INPUTS * n_sets + 2 * n_sets * n_sets:
        scratch = np.empty(n + N_INPUTS * n_sets + 2 * n_sets * n_sets)
    xi = scratch[:n]
    mu = scratch[n:]
    f0, f1, g00, g01, g10, g11 = basis_and_estimates(x, p, z, xi, mu)
    out[0], out[1], out[2], out[3], out[4], out[5] = f0, f1, g00, g01, g10, g11
    norm = 0.0
    for l in range(n):
        norm += xi[l] * xi[l]
    out[8] = norm
    out[9] = norm
    i00, i01, i10, i11, det = inverse_2x2(g00, g01, g10, g11)
    if not abs(det) > 1e-12:
        out[6] = out[7] = np.nan
        return STATUS_SINGULAR_GAIN
    s0, rho0 = surface(r[0] - x[0], r[2] - x[2], z[0], p[_ALPHA1], p[_ALPHA2])
    s1, rho1 = surface(r[1] - x[1], r[3] - x[3], z[1], p[_ALPHA1 + 1], p[_ALPHA2 + 1])
    q0 = r[4] - f0 + rho0 + p[_K] * p[_ETA] * sign(s0)
    q1 = r[5] - f1 + rho1 + p[_K + 1] * p[_ETA + 1] * sign(s1)
    out[6], out[7] = matvec_2x2(i00, i01, i10, i11, q0, q1)
    return STATUS_OK
