"""The paper's decoupling network (eqs. 12–14), kept to show it equals the direct form.

Eq. 9 applies a decentralised law u⁰ = D̂⁻¹ v with D̂ = diag(g_ii); eq. 12 corrects it,
u = (I + M) u⁰, with M = −(I + Ĉ⁻¹ D̂)⁻¹ (eq. 13) and Ĉ the off-diagonal part of G (eq. 14).
Since I − (I + Ĉ⁻¹D̂)⁻¹ = (I + Ĉ⁻¹D̂)⁻¹ Ĉ⁻¹D̂, (I + M) D̂⁻¹ = (Ĉ + D̂)⁻¹ = G⁻¹: eq. 15.

Ĉ is singular wherever G is diagonal (at q = 0 for the pendulum), so the controllers use the
direct form G⁻¹ v (:func:`afsmc.sliding.sliding_law`); this module exists for the identity test.
"""

from __future__ import annotations

import numpy as np

__all__ = ["decoupled_control", "decoupling_matrix"]


def decoupling_matrix(G: np.ndarray) -> np.ndarray:
    """M = −(I + Ĉ⁻¹ D̂)⁻¹ of eq. 13 for the gain matrix G (requires Ĉ invertible).

    Parameters
    ----------
    G : array_like, shape (m, m)
        The gain matrix; its diagonal is D̂ (eq. 9) and its off-diagonal part Ĉ (eq. 14).

    Returns
    -------
    ndarray, shape (m, m)
        The decoupling matrix M of eq. 13.

    Raises
    ------
    numpy.linalg.LinAlgError
        If Ĉ, the off-diagonal part of G (eq. 14), is singular.
    """
    G = np.asarray(G, dtype=np.float64)
    D = np.diag(np.diag(G))
    C = G - D
    m = G.shape[0]
    return -np.linalg.inv(np.eye(m) + np.linalg.solve(C, D))


def decoupled_control(G: np.ndarray, v: np.ndarray) -> np.ndarray:
    """u = (I + M) u⁰ with u⁰ = D̂⁻¹ v (eqs. 9, 12–14).

    Parameters
    ----------
    G : array_like, shape (m, m)
        The gain matrix; its off-diagonal part Ĉ must be invertible (:func:`decoupling_matrix`).
    v : array_like, shape (m,)
        The virtual control of the decentralised law (eq. 9).

    Returns
    -------
    ndarray, shape (m,)
        The control u, equal to G⁻¹ v (eq. 15).
    """
    G = np.asarray(G, dtype=np.float64)
    u0 = np.asarray(v, dtype=np.float64) / np.diag(G)
    return u0 + decoupling_matrix(G) @ u0
