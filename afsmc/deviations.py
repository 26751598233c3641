"""Every place where this implementation departs from the paper as printed, and why.

The report renders this table; each entry names the test that proves or pins it.
"""

from __future__ import annotations

__all__ = ["DEVIATIONS"]

DEVIATIONS: list[dict[str, str]] = [
    {
        "item": "C(q, q̇) (§6)",
        "paper": "C1, C2 as printed (OCR-garbled: unbalanced brackets, repeated terms)",
        "here": "C derived from the Lagrangian (docs/model/plant.md)",
        "reason": "the printed terms are not recoverable; a symbolic derivation inside "
        "tests/test_plant.py equals the code to 1e-12, and energy is conserved to 1e-10",
    },
    {
        "item": "N(q) (§6)",
        "paper": "+ m1 l² / (m0 + m1) [[c1c2, −s1s2], [−s1s2, c1c2]]",
        "here": "− m1 l / (m0 + m1) [[c1c2, −s1s2], [−s1s2, c1c2]]",
        "reason": "force to torque needs one l (the paper's own |g|max = 1.9 fits l, not l²); "
        "the sign follows u_i > 0 pushing the carriage along +X/+Y (test_plant.py)",
    },
    {
        "item": "Sign of K sgn(s) in eqs. 9 and 15",
        "paper": "u = G⁻¹(ρ − f + ÿ_d − K sgn s)",
        "here": "u = G⁻¹(ÿ_d − f + ρ + K sgn s)",
        "reason": "with e = y_d − y, ṡ = ÿ_d − f − G u + ρ; only the + sign gives the "
        "paper's own claim ṡ = −K sgn s (test_sliding.py)",
    },
    {
        "item": "ŵ update of eq. 25",
        "paper": "ẇ_ij = −s_i β_ij ξ û_fj",
        "here": "ẇ_ij = −s_i β_ij ξ û_eq,j",
        "reason": "û_fj is undefined; the proof of Theorem 1 needs û_eq,j (test_afsmc.py: V of "
        "eq. 27 falls at −Σ K η |s|)",
    },
    {
        "item": "Constraint sets Ω (eqs. 20–21)",
        "paper": "named, never enforced by eqs. 24–25",
        "here": "projection: each consequent clipped to |θ| ≤ M_θ = 16, |w| ≤ M_w = 1.9",
        "reason": "keeps f̂, ĝ bounded by the paper's own |f|max, |g|max; clipping is the "
        "Euclidean projection onto a convex set holding θ*, so V (eq. 27) does not grow",
    },
    {
        "item": "Ĝ invertibility",
        "paper": "not addressed",
        "here": "an update of w that would bring |det Ĝ(x)| below 0.1 is refused",
        "reason": "û_eq = Ĝ⁻¹(…) needs it; the prototype diverged with Ĝ drifting singular",
    },
    {
        "item": "Initial estimates",
        "paper": "not given",
        "here": "θ(0) = 0, w_ij(0) ≡ g_ij(nominal, x = 0) (= −4/3 on the diagonal); options "
        "initial_gain = 'measured' (w_ij(0) ≡ g_ij(nominal, x(0))) and initial_model = "
        "'nominal' (θ(0), w(0) fitted to the nominal f, G)",
        "reason": "a known control direction, as usual in adaptive control; the options give "
        "the AFSMC the information a model-based rival has, to measure what it is worth",
    },
    {
        "item": "ZO/NZ memberships (eqs. 31–33)",
        "paper": "no shape, no width",
        "here": "μ_ZO = exp(−(s/φ)²), μ_NZ = 1 − μ_ZO, φ = 0.05 (a parameter)",
        "reason": "the paper requires only μ_ZO + μ_NZ = 1",
    },
    {
        "item": "Sliding surface (eq. 5) and α_i2",
        "paper": "α_i1 = 2, α_i2 = 1, but eq. 5 with r_i = 2 has no place for α_i2",
        "here": "default s = ė + 2e; option s = ė + 2e + ∫e (error polynomial (p + 1)² of eq. 3)",
        "reason": "both readings are supported; the default is eq. 5 as printed",
    },
    {
        "item": "Decoupling network (eqs. 12–14)",
        "paper": "u = (I + M) u⁰, M = −(I + Ĉ⁻¹D̂)⁻¹",
        "here": "the equal direct form u = Ĝ⁻¹(…) (eq. 15)",
        "reason": "Ĉ is singular at q = 0 where G is diagonal; the identity is tested where Ĉ is "
        "invertible (test_sliding.py)",
    },
    {
        "item": "Reference q_d2 (§6)",
        "paper": "(π/15) cos t + (π/30) cos t",
        "here": "kept as printed, i.e. (π/10) cos t",
        "reason": "the printed sum is probably a slip, but it is what the paper says",
    },
    {
        "item": "Time discretisation",
        "paper": "continuous time",
        "here": "controller sampled at Ts = 1 ms with zero-order hold, adaptive laws by forward "
        "Euler, plant by RK4",
        "reason": "a digital controller; halving Ts changes the tail RMS by < 5 % "
        "(test_simulator.py)",
    },
]
