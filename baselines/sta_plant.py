"""The super-twisting SMC's gains on a plant of another family than the pendulum (the arm).

:mod:`baselines.super_twisting` derives its gains from L, a bound on the rate of the lumped
perturbation δ = (I − M)(ÿ_d + ρ − f̂) − (f − f̂) − H⁻¹ d over the pendulum's scenario family,
and from Γm = 1 − β, ΓM = 1 + β, the bounds of M_ii = (G Ĝ⁻¹)_ii. Nothing in that derivation
is the pendulum's except the model, the box and the family it is evaluated over; this module
evaluates the same three terms of L

    L = max_i |d/dt (f − f̂)_i| + max_i Σ_j |(H⁻¹)_ij| ḋ_max + max_i |d/dt (H⁻¹ d)_i|

on a plant declared by :mod:`afsmc.plants.contract`, with

* the model: the plant's own f, G (:attr:`~afsmc.plants.contract.Plant.drift_and_gain`) and
  H⁻¹ d, read exactly from its compiled derivative (q̈ is affine in d: the difference of ẋ at
  d and at d = 0, u = 0);
* the family: the plant's first mismatch parameter (the arm's payload ``me``) × 0.5 … 2
  (:data:`afsmc.starting_point.FAMILY_RANGE`, the pendulum's m1 range), f̂ the nominal's;
* the box: the plant's declared ranges of q and q̇
  (:attr:`~afsmc.plants.contract.Plant.fuzzy_ranges`; 7 points per angle, each rate at its
  two ends and 0) and |q̈_i| ≤ 1.2 A_i ω_i², its default reference's peak acceleration plus
  20 % (the pendulum's design box assumes |q̈| ≤ 5 in the same role);
* the disturbance: the pendulum version's, |d_i| ≤ 0.2 N·m and |ḋ_i| ≤ 0.2 π N·m/s (the
  default study's 0.2 N·m, 0.5 Hz sinusoid);
* the 5 % margins of :func:`baselines.matched_gain.measure_family` on β and on |H⁻¹|.

Then the gain rules are the pendulum's: ``"levant"`` (:func:`~baselines.super_twisting.design_gains`
with L, Γm, ΓM) and ``"moreno-osorio"`` (:func:`~baselines.super_twisting.moreno_osorio_gains`,
L* = 2 L, over the same box: no closed-loop box of the arm has been measured, unlike the
pendulum's :data:`~baselines.super_twisting.MO_BOX`). Both certify the STA only while the loop
stays in the box and for M near diagonal (the caveats of :mod:`baselines.super_twisting`).
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np

from afsmc.plants.registry import get_plant
from afsmc.starting_point import FAMILY_RANGE

__all__ = [
    "D_RATE",
    "D_SMOOTH",
    "PlantPerturbation",
    "plant_perturbation",
]

D_RATE = 0.2 * math.pi
"""|ḋ_i| bound of the Lipschitz disturbance, N·m/s (the pendulum version's)."""
D_SMOOTH = 0.2
"""|d_i| bound of the Lipschitz disturbance, N·m (the pendulum version's)."""
_MARGIN = 0.05
_QDDOT_MARGIN = 1.2


@dataclass(frozen=True)
class PlantPerturbation:
    """What the STA's gain rules need of a plant (module docstring).

    Attributes
    ----------
    L : float
        Bound on |δ̇_i| over the box and the family.
    beta : float
        Bound on |1 − M_ii| + |M_ij| (with the 5 % margin), the pendulum version's measure;
        reported only: on the arm it exceeds 1 (module docstring).
    gamma_min : float
        Γm = 0.95 min (M_ii − |M_ij|), the lower bound of the control coefficient the gain
        rules use.
    gamma_max : float
        ΓM = 1.05 max (M_ii + |M_ij|), the upper bound of the control coefficient the gain
        rules use.
    box : tuple of (float, float)
        The (low, high) of q1, q2, q̇1, q̇2 and the (−, +) bound of q̈1, q̈2 used.
    terms : (float, float, float)
        L's three terms: the rate of the mismatch of f, the disturbance's rate through H⁻¹,
        the rate of H⁻¹ d.
    """

    L: float
    beta: float
    gamma_min: float
    gamma_max: float
    box: tuple[tuple[float, float], ...]
    terms: tuple[float, float, float]


def _hinv_d(plant_name: str, x: np.ndarray, d: np.ndarray, p: np.ndarray) -> np.ndarray:
    """H⁻¹ d at x: the change of q̈ that d makes at u = 0 (exact: q̈ is affine in d)."""
    plant = get_plant(plant_name)
    n = plant.n_states
    state = np.zeros(n)
    state[:4] = x[:4]
    u = np.zeros(2)
    with_d, without = np.zeros(n), np.zeros(n)
    plant.derivative(state, u, np.ascontiguousarray(d, dtype=np.float64), p, with_d)
    plant.derivative(state, u, np.zeros(2), p, without)
    return np.asarray(with_d[2:4] - without[2:4])


@functools.lru_cache(maxsize=4)
def plant_perturbation(model: str, points: int = 7) -> PlantPerturbation:
    """L and β of the STA's gain rules on plant ``model`` (module docstring).

    Parameters
    ----------
    model : str
        A registered plant of another family than the pendulum.
    points : int
        Grid points per angle (rates: their two ends and 0; the family: 7 factors).

    Returns
    -------
    PlantPerturbation

    Raises
    ------
    ValueError
        If Γm = 0.95 · min (M_ii − |M_ij|) over the family and the box is not > 0 (the
        smallest M_ii − |M_ij| is ≤ 0, M = G Ĝ⁻¹): the control coefficient's lower bound is
        not positive, so no gain rule of the STA applies.
    """
    plant = get_plant(model)
    ranges = plant.fuzzy_ranges
    reference = plant.reference
    qddot = tuple(
        _QDDOT_MARGIN * abs(a) * w * w
        for a, w in zip(reference["amplitude"], reference["omega"], strict=True)
    )
    qdot = tuple(max(abs(lo), abs(hi)) for lo, hi in ranges[2:4])
    x_rate = np.array([qdot[0], qdot[1], qddot[0], qddot[1]])
    angles = [np.linspace(lo, hi, points) for lo, hi in ranges[:2]]
    rates = [np.array([lo, 0.0, hi]) for lo, hi in ranges[2:4]]
    nominal = plant.packed()
    key = plant.mismatch[0]
    h = 1e-6
    steps = np.eye(4) * h
    d = np.full(2, D_SMOOTH)
    worst_f = worst_h = hinv = beta = high = 0.0
    low = math.inf
    for factor in np.linspace(FAMILY_RANGE[0], FAMILY_RANGE[1], 7):
        p = plant.packed({key: float(factor)})

        def mismatch(x: np.ndarray, p: np.ndarray = p) -> np.ndarray:
            f = plant.drift_and_gain(np.ascontiguousarray(x), p)[0]
            return np.asarray(f) - np.asarray(
                plant.drift_and_gain(np.ascontiguousarray(x), nominal)[0]
            )

        for angle in itertools.product(*angles):
            q = np.array([angle[0], angle[1], 0.0, 0.0])
            _, G = plant.drift_and_gain(q, p)
            _, G_hat = plant.drift_and_gain(q, nominal)
            M = np.asarray(G) @ np.linalg.inv(np.asarray(G_hat))
            off = np.abs(M[[0, 1], [1, 0]])
            beta = max(beta, float(np.max(np.abs(1.0 - np.diag(M)) + off)))
            low = min(low, float(np.min(np.diag(M) - off)))
            high = max(high, float(np.max(np.diag(M) + off)))
            H_inv = np.column_stack([_hinv_d(model, q, e, p) for e in np.eye(2)])
            hinv = max(hinv, float(np.max(np.abs(H_inv).sum(axis=1))))
            J_h = np.array(
                [
                    (_hinv_d(model, q + e, d, p) - _hinv_d(model, q - e, d, p)) / (2 * h)
                    for e in steps[:2]
                ]
            ).T
            worst_h = max(worst_h, float(np.max(np.abs(J_h) @ x_rate[:2])))
            for rate in itertools.product(*rates):
                x = np.array([angle[0], angle[1], rate[0], rate[1]])
                J_f = np.array([(mismatch(x + e) - mismatch(x - e)) / (2 * h) for e in steps]).T
                worst_f = max(worst_f, float(np.max(np.abs(J_f) @ x_rate)))
    beta *= 1 + _MARGIN
    low *= 1 - _MARGIN
    high *= 1 + _MARGIN
    if not low > 0.0:
        raise ValueError(
            f"sta-smc on plant {model!r}: min (M_ii − |M_ij|) = {low:.3g} ≤ 0 over {key} × "
            f"{FAMILY_RANGE[0]:g} … {FAMILY_RANGE[1]:g}, expected > 0 (no gain rule applies)"
        )
    terms = (worst_f, hinv * (1 + _MARGIN) * D_RATE, worst_h)
    box = (*ranges, (-qddot[0], qddot[0]), (-qddot[1], qddot[1]))
    return PlantPerturbation(
        L=float(sum(terms)),
        beta=beta,
        gamma_min=low,
        gamma_max=high,
        box=tuple(box),
        terms=terms,
    )
