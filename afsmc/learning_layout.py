"""The declared layouts of the learning AFSMC (``afsmc-cl``): its parameters and its state.

``p`` is the header below, then the basis of f̂ and the basis of ΔĜ, each packed as
:meth:`afsmc.partition_basis.PartitionBasis.pack` (their offsets are header fields).

The state z, with N_f rules for f̂ and N_G for the gain correction M:

=============  ==========  ==========================================================
offset         length      content
=============  ==========  ==========================================================
0              2           ∫e
2              2 N_f       θ_1, θ_2 (f̂_i = θ_iᵀ ξ_f)
2 + 2 N_f      4 N_G       M_11, M_12, M_21, M_22 by rule (M(q) = Σ_l ξ_G,l M_l)
A              2           ẏ_f: the filtered rates, 1/(τp + 1) ẏ
A + 2          2           the filtered (G₀ u)
A + 4          N_f         ξ̄_f, the filtered basis of f̂
A + 4 + N_f    8 N_G       φ_{i,k,j,l}, the filtered G₀_ik ξ_G,l u_j, index ((2i + k)2 + j)N_G + l
=============  ==========  ==========================================================

with A = 2 + 2 N_f + 4 N_G (:func:`state_offsets`).
"""

from __future__ import annotations

from afsmc.layout import ParameterLayout

__all__ = ["ANCHOR_ORIGIN", "ANCHOR_STATE", "LEARNING_LAYOUT", "state_offsets", "state_size"]

ANCHOR_STATE = 0.0
"""``anchor`` code: Ĝ(x) = G₀(q)(I + M(q)), G₀ the nominal model's gain at the measured q."""
ANCHOR_ORIGIN = 1.0
"""Code: Ĝ(x) = G₀(0)(I + M(q)), the nominal gain at the origin (the paper's w(0) ≡ G(0))."""

LEARNING_LAYOUT = ParameterLayout(
    "afsmc-cl",
    [
        ("alpha1", 2),  # surface slope α_i1 (eq. 5)
        ("alpha2", 2),  # integral coefficient α_i2, 0 without the integral surface
        ("K", 2),  # hitting gain K_i
        ("boundary", 2),  # boundary layer φ_i of sat(s_i/φ_i)
        ("gamma", 2),  # γ_i / ν_f: the law of θ_i
        ("beta", 1),  # β / ν_G: the law of M
        ("composite", 1),  # κ, the weight of the prediction-error term (0: off)
        ("tau", 1),  # τ of the identifier's filter 1/(τp + 1), s
        ("theta_bound", 1),  # M_θ, |θ_il| ≤ M_θ
        ("gain_radius", 1),  # 1 − δ, ‖M_l‖_F ≤ 1 − δ
        ("plant", 4),  # the nominal (m0, m1, l, g)
        ("nominal_model", 1),  # its afsmc.plant_models.PlantModel code
        ("anchor", 1),  # ANCHOR_STATE or ANCHOR_ORIGIN
        ("f_rules", 1),  # N_f
        ("g_rules", 1),  # N_G
        ("f_basis", 1),  # offset of the packed basis of f̂ in p
        ("g_basis", 1),  # offset of the packed basis of M
    ],
)
"""The header of ``afsmc-cl``'s ``p`` (25 values); the two packed bases follow it."""


def state_offsets(n_f: int, n_g: int) -> dict[str, int]:
    """Offsets of the blocks of the state z (module docstring) for N_f, N_G rules.

    Parameters
    ----------
    n_f : int
        N_f, the number of rules of f̂.
    n_g : int
        N_G, the number of rules of the gain correction M.

    Returns
    -------
    dict of str to int
        The offset in z of each block: ``"integral"`` (∫e), ``"theta"`` (θ_1, θ_2),
        ``"gain"`` (M by rule), ``"rate_filter"`` (ẏ_f, at A), ``"input_filter"`` (the filtered
        G₀ u), ``"basis_filter"`` (ξ̄_f) and ``"gain_regressor"`` (φ).
    """
    anchor = 2 + 2 * n_f + 4 * n_g
    return {
        "integral": 0,
        "theta": 2,
        "gain": 2 + 2 * n_f,
        "rate_filter": anchor,
        "input_filter": anchor + 2,
        "basis_filter": anchor + 4,
        "gain_regressor": anchor + 4 + n_f,
    }


def state_size(n_f: int, n_g: int) -> int:
    """Length of z: 6 + 3 N_f + 12 N_G.

    Parameters
    ----------
    n_f : int
        N_f, the number of rules of f̂.
    n_g : int
        N_G, the number of rules of the gain correction M.

    Returns
    -------
    int
        The length of the state z.
    """
    return 6 + 3 * n_f + 12 * n_g
