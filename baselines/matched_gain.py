"""Matched-bound model-based SMC: eq. 15 with a switching gain from the AFSMC's own bounds.

The paper's model-based SMC (eq. 15, :mod:`baselines.model_smc`) runs with K = 1, while the
AFSMC's hitting term (eq. 26) is at least |f_i|max = 16. This module derives the switching
gain K that makes eq. 15 robust to the *same* uncertainty the AFSMC is designed for, and
registers ``"smc-matched"`` (sign switching) and ``"smc-matched-boundary"`` (a boundary layer
wide enough for the sampled loop, see below). The controller itself is :class:`ModelSlidingMode`.

Derivation
----------
Plant (eq. 1): q̈ = f + G u + H⁻¹ d; the controller knows only the nominal f̂, Ĝ. With
s = ė + α1 e (eq. 5) and ρ = α1 ė, ṡ = ÿ_d + ρ − f − G u − H⁻¹ d (eq. 6). Eq. 15 on the
nominal model, u = Ĝ⁻¹ (a + K sgn s) with a = ÿ_d + ρ − f̂, gives, with M = G Ĝ⁻¹,

    ṡ = Δ − M K sgn s,   Δ = (I − M) a − (f − f̂) − H⁻¹ d.

For output i (j the other one),

    s_i ṡ_i ≤ |s_i| ( |Δ_i| + |M_ij| K − M_ii K ),

so the sliding condition s_i ṡ_i ≤ −η |s_i| holds whenever K (M_ii − |M_ij|) ≥ |Δ_i| + η.
The bounds used, all over the operating box |q_i| ≤ q_max, |q̇_i| ≤ q̇_max:

* |f_i|, |f̂_i| ≤ |f_i|max (the AFSMC's 16), hence |f_i − f̂_i| ≤ 2 |f_i|max;
* |a_j| ≤ A = |ÿ_d|max + α1 (|ẏ_d|max + q̇_max) + |f_j|max;
* |H⁻¹ d|_i ≤ d_max,i (the disturbance bound of the scenario family, a parameter);
* **assumption (diagonal dominance of M = G Ĝ⁻¹)**: M_ii − |M_ij| ≥ δ > 0 and
  |1 − M_ii| + |M_ij| ≤ β. The element bound |g_ij| ≤ |g_ij|max = 1.9 alone cannot give the
  sign of M_ii (it allows G = −Ĝ), so δ and β are measured over the family by
  :func:`measure_family` (states on a grid of the box, pendulum masses m1 × 0.5 … 2) with a
  5 % margin, and the family is checked to respect |g_ij| ≤ |g_ij|max and |f_i| ≤ |f_i|max.

Then |Δ_i| ≤ β A + 2 |f_i|max + d_max,i and

    K_i = (β A + 2 |f_i|max + d_max,i + η) / δ                                        (*)

makes s_i ṡ_i ≤ −η |s_i| everywhere in the box, for every plant of the family, so s reaches
zero within |s_i(0)| / η. The gain is a constant (like the AFSMC's |f|max), conservative by
construction: it covers the worst f, f̂ and disturbance at once. With a boundary layer the
condition holds outside |s_i| < φ only. ``tests/test_matched_smc.py`` checks (*) by sampling.

The default d_max is the largest |H⁻¹ d| of the default study's disturbances (their largest
amplitude is the 2 N·m impulse; the noise enters as 4 × its rms, 0.2) over the box and the
mass range: Σ_j |(H⁻¹)_ij| · 2 N·m. It dominates K.

Boundary layer. Inside |s_i| < φ the sampled loop is s⁺ ≈ (1 − Ts M_ii K / φ) s, stable only
for Ts M_ii K / φ < 2. With K ≈ 106 the width φ = 0.05 of ``"smc-boundary"`` gives a loop gain
of 2.6 at Ts = 1 ms: the layer itself chatters (measured: TV(u) ≈ 6.5e6 N on the nominal run,
as much as sign switching). ``"smc-matched-boundary"`` therefore takes
φ = max(0.05, Ts_design (1 + β) K / 0.5) with Ts_design = 1 ms, a worst loop gain of 0.5
(1 at Ts = 2 ms); ``boundary`` can still be overridden.

With the default bounds: δ = 0.731, β = 0.242 (5 % margins on grid values 0.770 and 0.230),
A = 18.9, d_max = 39.6 rad/s², η = 1, so K = (0.242 · 18.9 + 32 + 39.6 + 1) / 0.731 ≈ 106 and
the matched layer is φ ≈ 0.26. The family itself has max |f_i| = 11.2 ≤ 16 and
max |g_ij| = 1.50 ≤ 1.9.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from afsmc.model_based import checked_nominal_type
from afsmc.plant import NOMINAL, PendulumParameters, drift_and_gain, mass_matrix
from afsmc.registry import split_overrides
from afsmc.validation import checked_array
from baselines.model_smc import BOUNDARY_LAYER, ModelSlidingMode, SMCParameters

__all__ = [
    "DEFAULT_DISTURBANCE",
    "INFORMATION",
    "MASS_RANGE",
    "FamilyBounds",
    "MatchedGain",
    "UncertaintyBounds",
    "derive_matched_gain",
    "disturbance_bound",
    "measure_family",
]

DEFAULT_DISTURBANCE = 2.0
"""Largest torque amplitude of the default study's disturbances, N·m (the 50 ms impulse)."""

MASS_RANGE = (0.5, 2.0)
"""Pendulum-mass factors m1 / m1,nominal spanned by the scenario family."""

_MARGIN = 0.05

INFORMATION = ("family", "afsmc")
"""What a matched gain may use (:class:`UncertaintyBounds`, ``information``)."""

LAYER_TS = 1e-3
"""Design sample period of the matched boundary layer, s."""
LAYER_LOOP_GAIN = 0.5
"""Worst discrete loop gain Ts (1 + β) K / φ inside the matched boundary layer at LAYER_TS."""


@dataclass(frozen=True)
class UncertaintyBounds:
    """The bounds the gain is derived from (defaults: the AFSMC's and the default study's).

    Parameters
    ----------
    f_max : float
        |f_i|max, the AFSMC's drift bound (paper §6: 16).
    g_max : float
        |g_ij|max, the AFSMC's gain bound (paper §6: 1.9); checked against the family.
    d_torque : float
        Largest torque disturbance per axis, N·m; None-free: d_max = Σ_j |H⁻¹_ij| d_torque.
    eta : float
        Reaching rate η of the sliding condition, rad/s² (> 0).
    alpha1 : float
        Surface slope α1 of eq. 5 (paper: 2).
    q_max, qdot_max : float
        Operating box |q_i| ≤ q_max rad, |q̇_i| ≤ qdot_max rad/s.
    yd_dot_max, yd_ddot_max : float
        Reference bounds |ẏ_d,i|, |ÿ_d,i| (the paper's reference: π/10 for both).
    information : {"family", "afsmc"}
        What the gain may use. "family" (default): δ and β measured over the true plant family
        and the disturbance bound ``d_torque``, as in (*). "afsmc": only what the AFSMC's
        hitting term (eq. 26) uses, its |f|max and |g|max and the reference: no disturbance
        bound (``d_torque`` must be 0) and M = G Ĝ⁻¹ taken as I (δ = 1, β = 0), which is
        the assumption the paper's proof makes; then K = 2 |f|max + η.
    """

    f_max: float = 16.0
    g_max: float = 1.9
    d_torque: float = DEFAULT_DISTURBANCE
    eta: float = 1.0
    alpha1: float = 2.0
    q_max: float = 0.6
    qdot_max: float = 1.0
    yd_dot_max: float = math.pi / 10
    yd_ddot_max: float = math.pi / 10
    information: str = "family"

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            if name == "information":
                continue
            strict = name in ("eta", "alpha1", "q_max", "qdot_max", "f_max", "g_max")
            checked_array("smc-matched", name, getattr(self, name), (), 0.0, strict)
        if self.information not in INFORMATION:
            raise ValueError(
                f"smc-matched.information: got {self.information!r}, expected one of "
                f"{', '.join(map(repr, INFORMATION))}"
            )
        if self.information == "afsmc" and self.d_torque != 0:
            raise ValueError(
                f"smc-matched.d_torque: got {self.d_torque!r} with information = 'afsmc', "
                "expected 0 (the AFSMC's hitting term has no disturbance bound)"
            )


@dataclass(frozen=True)
class FamilyBounds:
    """What :func:`measure_family` found for M = G Ĝ⁻¹, f, G and H⁻¹ over the family.

    Attributes
    ----------
    delta : float
        δ = min_i (M_ii − |M_ij|), with the 5 % margin (made smaller).
    beta : float
        β = max_i (|1 − M_ii| + |M_ij|), with the 5 % margin (made larger).
    hinv_row : float
        max_i Σ_j |(H⁻¹)_ij|, the largest row sum of the inverse mass matrix, with the 5 %
        margin (made larger).
    f_abs : float
        max |f_i|, the largest drift of the family, rad/s² (no margin).
    g_abs : float
        max |g_ij|, the largest element of the family's input gain G (no margin).
    """

    delta: float
    beta: float
    hinv_row: float
    f_abs: float
    g_abs: float


@dataclass(frozen=True)
class MatchedGain:
    """The derived gain (*) and its terms (see the module docstring).

    Attributes
    ----------
    K : float
        The switching gain (*), K = (β A + 2 |f|max + d_max + η) / δ, rad/s².
    A : float
        The bound on |a_j|, A = |ÿ_d|max + α1 (|ẏ_d|max + q̇_max) + |f|max, rad/s².
    d_max : float
        The bound on |H⁻¹ d|_i over the family (:func:`disturbance_bound`), rad/s².
    family : FamilyBounds
        What the gain was derived from over the family; with ``information = "afsmc"`` its δ
        and β are replaced by 1 and 0 (M = G Ĝ⁻¹ taken as I).
    bounds : UncertaintyBounds
        The bounds the gain was derived from.
    """

    K: float
    A: float
    d_max: float
    family: FamilyBounds
    bounds: UncertaintyBounds

    def layer_loop_gain(self, Ts: float = 1e-3, boundary: float = BOUNDARY_LAYER) -> float:
        """Worst discrete loop gain Ts · max M_ii · K / φ inside the boundary layer (< 2 stable)."""
        return Ts * (1.0 + self.family.beta) * self.K / boundary

    def boundary(self) -> float:
        """Layer width φ = max(0.05, LAYER_TS (1 + β) K / LAYER_LOOP_GAIN) (module docstring)."""
        return max(BOUNDARY_LAYER, LAYER_TS * (1.0 + self.family.beta) * self.K / LAYER_LOOP_GAIN)


@functools.lru_cache(maxsize=8)
def measure_family(
    q_max: float = 0.6,
    qdot_max: float = 1.0,
    mass_range: tuple[float, float] = MASS_RANGE,
    points: int = 9,
) -> FamilyBounds:
    """Measure δ, β, |H⁻¹| row sums, |f| and |g| over the scenario family on a grid.

    Parameters
    ----------
    q_max, qdot_max : float
        Operating box.
    mass_range : (float, float)
        Pendulum-mass factors (m1) of the family.
    points : int
        Grid points per angle (velocities use −q̇_max, 0, q̇_max; masses 7 points).

    Returns
    -------
    FamilyBounds
        With the 5 % margin applied to δ (smaller) and β, the |H⁻¹| row sum (larger).
    """
    angles = np.linspace(-q_max, q_max, points)
    rates = np.linspace(-qdot_max, qdot_max, 3)
    masses = np.linspace(mass_range[0], mass_range[1], 7)
    nominal = NOMINAL.as_array()
    delta, beta, hinv, f_abs, g_abs = math.inf, 0.0, 0.0, 0.0, 0.0
    for m1 in masses:
        plant = NOMINAL.scaled(m1=float(m1)).as_array()
        for q1, q2 in itertools.product(angles, angles):
            # G, Ĝ and H depend on q only; f on q̇ too (checked at q̇ = 0 and the vertices)
            x = np.array([q1, q2, 0.0, 0.0])
            _, G = drift_and_gain(x, plant)
            _, G_hat = drift_and_gain(x, nominal)
            M = G @ np.linalg.inv(G_hat)
            off = np.abs(M[[0, 1], [1, 0]])
            delta = min(delta, float(np.min(np.diag(M) - off)))
            beta = max(beta, float(np.max(np.abs(1.0 - np.diag(M)) + off)))
            H_inv = np.linalg.inv(mass_matrix(x[:2], plant))
            hinv = max(hinv, float(np.max(np.abs(H_inv).sum(axis=1))))
            g_abs = max(g_abs, float(np.max(np.abs(G))))
            for w1, w2 in itertools.product(rates, rates):
                f, _ = drift_and_gain(np.array([q1, q2, w1, w2]), plant)
                f_abs = max(f_abs, float(np.max(np.abs(f))))
    return FamilyBounds(
        delta=delta * (1 - _MARGIN),
        beta=beta * (1 + _MARGIN),
        hinv_row=hinv * (1 + _MARGIN),
        f_abs=f_abs,
        g_abs=g_abs,
    )


def disturbance_bound(d_torque: float, family: FamilyBounds) -> float:
    """d_max = max_i Σ_j |(H⁻¹)_ij| · d_torque, the bound on |H⁻¹ d|_i over the family.

    Parameters
    ----------
    d_torque : float
        Largest torque disturbance per axis, N·m.
    family : FamilyBounds
        The family's bounds; its ``hinv_row`` (max_i Σ_j |(H⁻¹)_ij|) is used.

    Returns
    -------
    float
        The bound d_max, rad/s².
    """
    return family.hinv_row * d_torque


def derive_matched_gain(bounds: UncertaintyBounds | None = None) -> MatchedGain:
    """The constant switching gain (*) of the module docstring.

    Parameters
    ----------
    bounds : UncertaintyBounds, optional
        Default: the AFSMC's |f|max = 16, |g|max = 1.9 and the default study's 2 N·m.

    Returns
    -------
    MatchedGain

    Raises
    ------
    ValueError
        If the family breaks the diagonal-dominance assumption (δ ≤ 0) or the AFSMC's own
        bounds |f_i| ≤ |f_i|max, |g_ij| ≤ |g_ij|max (then no gain follows from them).
    """
    b = bounds if bounds is not None else UncertaintyBounds()
    family = measure_family(b.q_max, b.qdot_max)
    if b.information == "afsmc":  # M = I assumed, as the AFSMC's proof does; nothing measured
        family = dataclasses.replace(family, delta=1.0, beta=0.0)
    if not family.delta > 0:
        raise ValueError(
            f"smc-matched: M = G Ĝ⁻¹ is not diagonally dominant over the family "
            f"(δ = {family.delta:.3g}); expected δ > 0"
        )
    if family.f_abs > b.f_max or family.g_abs > b.g_max:
        raise ValueError(
            f"smc-matched: the family has |f| ≤ {family.f_abs:.3g}, |g| ≤ "
            f"{family.g_abs:.3g}; expected within f_max = {b.f_max:g}, "
            f"g_max = {b.g_max:g}"
        )
    A = b.yd_ddot_max + b.alpha1 * (b.yd_dot_max + b.qdot_max) + b.f_max
    d_max = disturbance_bound(b.d_torque, family)
    K = (family.beta * A + 2.0 * b.f_max + d_max + b.eta) / family.delta
    return MatchedGain(K=K, A=A, d_max=d_max, family=family, bounds=b)


_BOUND_FIELDS = ("f_max", "d_torque", "eta", "information")


def _factory(name: str, layer: bool) -> Any:
    def make(**overrides: Any) -> ModelSlidingMode:
        fields = (*SMCParameters.__dataclass_fields__, *_BOUND_FIELDS)
        nominal, label, params = split_overrides(name, overrides, fields)
        checked_nominal_type(name, nominal, PendulumParameters)  # bounds of the pendulum family
        bound_args = {key: params.pop(key) for key in _BOUND_FIELDS if key in params}
        if bound_args.get("information") == "afsmc":
            bound_args.setdefault("d_torque", 0.0)
        alpha1 = params.get("alpha1", 2.0)
        alpha = float(np.max(checked_array(name, "alpha1", alpha1, (2,), 0.0, True)))
        gain = derive_matched_gain(UncertaintyBounds(alpha1=alpha, **bound_args))
        given = "K" in params
        params.setdefault("K", gain.K)
        params.setdefault("boundary", gain.boundary() if layer else 0.0)
        b = gain.bounds
        if given:
            bounds, disturbance = "none: K is a given design value", "none"
        elif b.information == "afsmc":
            bounds = f"the AFSMC's design bound |f|max = {b.f_max:g}; G Ĝ⁻¹ = I assumed"
            disturbance = "none"
        else:
            bounds = (
                f"|f|max = {b.f_max:g} (design value); δ = {gain.family.delta:.3g}, "
                f"β = {gain.family.beta:.3g} measured over the true plant family"
            )
            disturbance = (
                f"|H⁻¹ d| ≤ {gain.d_max:.3g} from {b.d_torque:g} N·m, the study's largest "
                "torque, over the family"
            )
        return ModelSlidingMode(
            SMCParameters(**params), nominal, label, bounds=bounds, disturbance=disturbance
        )

    make.__name__ = f"make_{name.replace('-', '_')}"
    make.__doc__ = (
        f"Registry factory {name!r}: eq. 15 with K from :func:`derive_matched_gain` (unless K "
        f"is given), {'the matched boundary layer' if layer else 'sign switching'}; "
        f":class:`SMCParameters` fields and the bound fields "
        f"{', '.join(_BOUND_FIELDS)} of :class:`UncertaintyBounds` overridden by name."
    )
    return make


make_smc_matched = _factory("smc-matched", False)
make_smc_matched_boundary = _factory("smc-matched-boundary", True)
