"""Super-twisting (second-order) sliding mode control on the nominal model, ``"sta-smc"``.

Same surface as eq. 5, s = ė + α1 e, and the equivalent-control form of eq. 15 on the nominal
f̂, Ĝ, with the discontinuous K sgn s replaced by the super-twisting algorithm (STA):

    u = Ĝ⁻¹ (ÿ_d − f̂ + ρ + v),   v_i = k1 |s_i|^½ sgn s_i + ν_i,   ν̇_i = k2 sgn s_i,

so v is continuous and only its derivative switches. On the plant, ṡ = δ − M v with
M = G Ĝ⁻¹ and the lumped perturbation δ = (I − M)(ÿ_d + ρ − f̂) − (f − f̂) − H⁻¹ d; with
w = −ν + δ (M = I) this is the STA ṡ = −k1 |s|^½ sgn s + w, ẇ = −k2 sgn s + δ̇.

Sufficient condition (Levant 1993). A. Levant (Levantovsky), "Sliding order and sliding
accuracy in sliding mode control", Int. J. Control 58(6):1247–1263, 1993: for s̈ = φ + γ u̇
with |φ| ≤ Φ and 0 < Γm ≤ γ ≤ ΓM, the super-twisting u = −λ |s|^½ sgn s + u1, u̇1 = −W sgn s
converges to s = ṡ = 0 in finite time if

    W > Φ / Γm,   λ² ≥ 4 Φ ΓM (W + Φ) / (Γm² (Γm W − Φ)).

With Γm = ΓM = 1 it is the form A. Levant, "Robust exact differentiation via sliding mode
technique", Automatica 34(3):379–384, 1998 states for his differentiator (α > C,
λ² ≥ 4C (α + C)/(α − C), C the Lipschitz constant of the derivative to be estimated), which
is the same system with σ = x − f. Here λ = k1, W = k2, Φ = L, γ = M_ii. (The inequality is
quoted as these papers are usually cited; the original texts were not at hand to check the
equation numbers. :func:`levant_condition` implements it, and the tests check that it
reduces to the 1998 form and that a scalar STA with gains just inside it converges under the
worst perturbation while gains with k2 < L do not.)

How L is obtained (:func:`perturbation_rate_bound`): over the family (m1 × 0.5 … 2) and a
box of states, by default the design box :data:`DESIGN_BOX` (|q| ≤ 0.6, |q̇| ≤ 1 and an
assumed |q̈| ≤ 5 rad/s²),

    L = max_i |d/dt (f − f̂)_i| + max_i Σ_j |(H⁻¹)_ij| ḋ_max + max_i |d/dt(H⁻¹) d|_i,

the first and last by finite differences on a grid, with ḋ_max = 0.2 · 2π · 0.5 N·m/s and
|d| ≤ 0.2 N·m (the default study's sinusoid, its only Lipschitz non-constant disturbance).
Γm = 1 − β and ΓM = 1 + β bound M_ii over the family (:mod:`baselines.matched_gain`). The
gains are then k2 = 2 L / Γm and k1 = 1.05 times the smallest λ of the condition
(:func:`design_gains`): k1 = 26.8, k2 = 54.5 with L = 20.7, Γm = 0.758.

Lyapunov certificate (Moreno & Osorio 2012, :mod:`baselines.sta_lyapunov`). J. A. Moreno
and M. Osorio, "Strict Lyapunov functions for the super-twisting algorithm", IEEE TAC
57(4), 2012: V = ζᵀPζ, ζ = (|s|^½ sgn s, w), with V̇ ≤ −|s|^{−½} ζᵀQζ. Derived there: such a
P exists if and only if L < L*, L* = Γm k2 if Γm k1² ≥ 4 k2, else
Γm k1 (Γm k2 / 2 − Γm² k1² / 16)^½; equivalently Γm k2 > L and (Γm k1 ≥ 2 √L or
Γm k2 > Γm² k1² / 8 + 2 L² / (Γm² k1²)). Levant's condition implies it. For the bundled
gains L* = 41.3 (Levant's condition accepts L < 21.5).

Over which box the conditions hold (measured; the report's super-twisting blocks,
:mod:`reports.sections.super_twisting`, recompute it). The closed loop leaves the design box: on the
default study's sta-smc runs the whole run visits |q| ≤ 0.6, |q̇| ≤ 1.68, |q̈| ≤ 45.1 rad/s²
(the transient from q(0) = (0.6, −0.6); from the paper's (0.2, 0.2): 0.32, 0.85, 28), the
tail t ≥ 10 s |q| ≤ 0.315, |q̇| ≤ 0.315, |q̈| ≤ 0.69. L over those boxes (rounded up) is 51.8
(whole run), 22.0 (from (0.2, 0.2)) and 12.1 (tail). So with the bundled gains both
conditions hold on the design box, from the paper's start and in the tail, and **both fail
over the whole-run box** (51.8 > 41.3 > 21.5): nothing certifies the transients from the
larger initial angles; that they converge is measured, not proven. The certificate in the
tail holds only as long as the loop stays in the tail box, which is observed, not shown.
``gains="moreno-osorio"`` (:func:`moreno_osorio_gains`: L* = 2 L over :data:`MO_BOX`, the
measured whole-run box rounded up; k1 = 28.5, k2 = 154) is certified over the box its own
closed loop visits (rounded up |q̇| ≤ 1.8, |q̈| ≤ 47: L = 56.2 < L* = 117), not by Levant's
condition there; it is an option, the default stays "levant" (stored results keep their
gains). Measured on the sample-period sweep of the report: it lowers TV(u) by 37 % on the
nominal plant and doubles the nominal tail RMS (2.5e-5 against 1.3e-5 rad at 1 ms), while
on m1 × 0.5 and × 2 its tail RMS is 2.6 and 7 times lower.

On the arm (``nominal_model = "arm"``). The kernel is :func:`sta_arm_kernel`, the same
sample with the arm's compiled f, G (:func:`afsmc.plant_models.drift_and_gain_scalar_of` with
the ARM code, a compile-time constant, so :func:`sta_kernel` and its packed p are unchanged),
and the gains come from the same rules with L, Γm, ΓM of the arm
(:mod:`baselines.sta_plant`: the mismatch of f under the payload me × 0.5 … 2, the same
disturbance bounds, over the arm's declared ranges and 1.2 × its reference's peak q̈). One
step differs: the symmetric bound Γm = 1 − β, ΓM = 1 + β is vacuous there (β = 1.21: at
me × 0.5 the arm's M = H⁻¹(me) H(nominal) has M_ii far above 1), so Γm and ΓM are the
one-sided bounds 0.95 min (M_ii − |M_ij|) and 1.05 max (M_ii + |M_ij|) (0.31 and 2.26).
Measured: L = 2.4e3 (its f-mismatch term 2.41e3: f is quadratic in q̇, over |q̇2| ≤ 6 and
|q̈2| ≤ 37), so the Levant rule gives k1 = 1.36e3, k2 = 1.56e4. With k1 Ts ≈ 1.4 the sampled
k1 |s|^½ term alone sets a period-2 cycle of |s| ≈ 0.45 and |u| ≈ 7e3 N·m: the rule is
followed, not tuned, and the tail error it leaves on the arm (≈ 1e-2 rad) is that cycle's bias.

What the conditions do not cover. (1) The STA needs a Lipschitz perturbation: a step or an
impulse of d makes δ̇ unbounded (a Dirac), so s is knocked off the surface and the algorithm
re-converges in finite time afterwards from the new (s, w) — no guarantee holds across the
jump, and a jump larger than the STA can absorb within the pendulum's margin loses it. In the
default study it re-converges after the 0.2 N·m step and the 2 N·m, 50 ms impulse in all 25
scenarios of each (median tail RMS 2.5e-5 and 3.5e-5 rad), but nothing in the conditions
promised that. The band-limited noise is also outside L (its derivative, ~7 N·m/s at 4σ,
would need L ≈ 140). (2) The cross-coupling M_ij v_j (j ≠ i) under a mass mismatch, and the
variation of M_ii along the trajectory (a constant M_ii scales the gains, covered through
Γm; a varying one adds Ṁ_ii ν to ẇ), are not part of the scalar theorems. (3) Discretisation
(Levant 1993): explicit Euler at Ts does not reach s = 0. Measured on the nominal plant, s
changes sign at every sample in the tail — a period-2 cycle of amplitude about 2.7 k2 Ts²
(1.5e-4 at Ts = 1 ms), fourfold smaller when Ts halves. The k1 |s|^½ sgn s term flips with
it, by ±k1 (2.7 k2)^½ Ts, about 12 times the k2 Ts by which ν moves per sample, so it
dominates TV(u). Its amplitude scales with Ts and the number of flips with 1/Ts: TV(u) over
the run (1.8e4 N on the nominal plant) and the RMS of du/dt (460 N/s) do not change with Ts
(within 1–4 % over Ts = 0.25–2 ms), while the amplitude of the period-2 oscillation of u
(0.23 N at 1 ms) and the RMS of u above 25 Hz go as Ts, and the tail RMS of e as Ts²
(1.3e-5 rad at 1 ms, 7.7e-7 at 0.25 ms). The control is continuous in the limit, and in
sampled data its chattering is small in amplitude, not in total variation.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from afsmc.controller import STATUS_OK, STATUS_SINGULAR_GAIN
from afsmc.information import ControllerInformation
from afsmc.layout import ParameterLayout
from afsmc.linalg2 import inverse_2x2
from afsmc.model_based import ModelBasedController, ModelRule
from afsmc.plant import NOMINAL, PendulumParameters, drift_and_gain, mass_matrix
from afsmc.plant_models import ARM, PAPER, drift_and_gain_scalar_of
from afsmc.registry import split_overrides
from afsmc.validation import checked_array, checked_number
from baselines.matched_gain import MASS_RANGE, measure_family
from baselines.sta_plant import plant_perturbation

__all__ = [
    "DESIGN_BOX",
    "GAIN_RULES",
    "MODELS",
    "MO_BOX",
    "MO_MARGIN",
    "STAParameters",
    "SuperTwisting",
    "design_gains",
    "levant_condition",
    "levant_rate_limit",
    "moreno_osorio_gains",
    "perturbation_rate_bound",
    "plant_gains",
    "sta_arm_kernel",
    "sta_kernel",
]

DESIGN_BOX = (0.6, 1.0, 5.0)
"""(|q|, |q̇|, |q̈|) bounds the Levant gains are designed over, rad, rad/s, rad/s²."""

GAIN_RULES = ("levant", "moreno-osorio")
"""The gain rules of :class:`STAParameters` (``gains``); "levant" is the default."""

MO_BOX = (0.6, 1.8, 50.0)
"""(|q|, |q̇|, |q̈|) bounds of the ``"moreno-osorio"`` rule, rad, rad/s, rad/s²: the box the
default study's sta-smc closed loop visits, rounded up (measured: 0.6, 1.68, 45.1 with the
Levant gains, 0.6, 1.73, 47.3 with these; ``tests/test_super_twisting.py`` re-measures it)."""

MO_MARGIN = 2.0
"""L* / L of the ``"moreno-osorio"`` rule, the same factor as k2 = 2 L / Γm of Levant's."""

LAYOUT = ParameterLayout("sta-smc", [("alpha1", 2), ("k1", 2), ("k2", 2), ("plant", 4)])
"""The packed p: α1, k1, k2 and the nominal plant (m0, m1, l, g)."""
_ALPHA1, _K1, _K2, _PLANT = (LAYOUT.offset(f) for f in ("alpha1", "k1", "k2", "plant"))
_SIZE = LAYOUT.size

MODELS = ModelRule("sta-smc", design=True, compiled=True, typed={"pendulum": PendulumParameters})
"""The models of ``sta-smc``: the paper's pendulum (its gains are designed on it, with
:class:`~afsmc.plant.PendulumParameters`) or a compiled model of another family."""


def levant_condition(
    k1: float, k2: float, L: float, gamma_min: float = 1.0, gamma_max: float = 1.0
) -> bool:
    """Levant's (1993) sufficient condition for the STA (module docstring).

    Parameters
    ----------
    k1 : float
        STA gain of the |s|^½ sgn s term (λ of the condition).
    k2 : float
        STA gain of the integrated sgn s term (W of the condition).
    L : float
        Bound on the perturbation rate |δ̇_i| (Φ of the condition), rad/s³.
    gamma_min : float, optional
        Lower bound Γm of the control coefficient (default 1).
    gamma_max : float, optional
        Upper bound ΓM of the control coefficient (default 1).

    Returns
    -------
    bool
        k2 > L / Γm and k1² ≥ 4 L ΓM (k2 + L) / (Γm² (Γm k2 − L)).
    """
    if not k2 * gamma_min > L:
        return False
    return k1 * k1 >= 4 * L * gamma_max * (k2 + L) / (gamma_min**2 * (gamma_min * k2 - L))


def _check_levant_inputs(
    owner: str, positive: dict[str, float], gamma_min: float, gamma_max: float
) -> None:
    """Each of ``positive`` and Γm a finite number > 0, ΓM a finite number ≥ Γm; else a
    ``ValueError`` naming ``<owner>.<argument>``, the value and what was expected."""
    for name, value in (*positive.items(), ("gamma_min", gamma_min)):
        if isinstance(value, bool) or not (math.isfinite(value) and value > 0):
            raise ValueError(f"{owner}.{name}: got {value!r}, expected a finite number > 0")
    if isinstance(gamma_max, bool) or not (math.isfinite(gamma_max) and gamma_max >= gamma_min):
        raise ValueError(
            f"{owner}.gamma_max: got {gamma_max!r}, expected a finite number ≥ gamma_min "
            f"= {gamma_min!r}"
        )


def levant_rate_limit(
    k1: float, k2: float, gamma_min: float = 1.0, gamma_max: float = 1.0
) -> float:
    """The largest L for which (k1, k2) satisfy :func:`levant_condition`.

    The condition k1² Γm² (Γm k2 − L) ≥ 4 L ΓM (k2 + L) is a quadratic in L,
    4 ΓM L² + (4 ΓM k2 + k1² Γm²) L − k1² Γm³ k2 ≤ 0; its positive root (below Γm k2, so
    k2 Γm > L holds too) is the limit.

    Parameters
    ----------
    k1, k2 : float
        STA gains (> 0).
    gamma_min, gamma_max : float
        Bounds Γm ≤ γ ≤ ΓM of the control coefficient (0 < Γm ≤ ΓM).

    Returns
    -------
    float
        The limit L_max: the condition holds for L < L_max (and at it, to rounding).

    Raises
    ------
    ValueError
        If a gain or bound is not a finite positive number, or Γm > ΓM.
    """
    _check_levant_inputs("levant_rate_limit", {"k1": k1, "k2": k2}, gamma_min, gamma_max)
    a = 4 * gamma_max
    b = 4 * gamma_max * k2 + k1 * k1 * gamma_min**2
    c = k1 * k1 * gamma_min**3 * k2
    return 2 * c / (b + math.sqrt(b * b + 4 * a * c))  # the positive root, without cancellation


@functools.lru_cache(maxsize=8)
def perturbation_rate_bound(
    qddot_max: float = DESIGN_BOX[2],
    d_rate: float = 0.2 * math.pi,
    d_smooth: float = 0.2,
    points: int = 7,
    q_max: float = DESIGN_BOX[0],
    qdot_max: float = DESIGN_BOX[1],
) -> float:
    """L, the bound on |δ̇_i| over the scenario family and a box (module docstring).

    Parameters
    ----------
    qddot_max : float
        Assumed bound on |q̈_i| in the box, rad/s² (> 0).
    d_rate, d_smooth : float
        Bounds on |ḋ_i| (N·m/s) and |d_i| (N·m) of the Lipschitz disturbances.
    points : int
        Grid points per angle.
    q_max, qdot_max : float
        The box |q_i| ≤ q_max rad, |q̇_i| ≤ qdot_max rad/s (> 0; default: the design box).

    Returns
    -------
    float
        L, with the 5 % margin of :func:`~baselines.matched_gain.measure_family` on |H⁻¹|.

    Raises
    ------
    ValueError
        If a bound of the box is not a finite number > 0.
    """
    for name, value in (("qddot_max", qddot_max), ("q_max", q_max), ("qdot_max", qdot_max)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(
                f"perturbation_rate_bound.{name}: got {value!r}, expected a finite number > 0"
            )
    angles = np.linspace(-q_max, q_max, points)
    rates = np.linspace(-qdot_max, qdot_max, 3)
    x_rate = np.array([qdot_max, qdot_max, qddot_max, qddot_max])
    nominal = NOMINAL.as_array()
    h = 1e-6
    worst_f, worst_h = 0.0, 0.0
    for m1 in np.linspace(MASS_RANGE[0], MASS_RANGE[1], 7):
        plant = NOMINAL.scaled(m1=float(m1)).as_array()

        def mismatch(x: np.ndarray, plant: np.ndarray = plant) -> np.ndarray:
            return drift_and_gain(x, plant)[0] - drift_and_gain(x, nominal)[0]

        def torque(x: np.ndarray, plant: np.ndarray = plant) -> np.ndarray:
            return np.linalg.solve(mass_matrix(x[:2], plant), np.full(2, d_smooth))

        steps = np.eye(4) * h
        for angle in itertools.product(angles, angles):
            # H⁻¹(q) d depends on q only: its Jacobian once per angle pair
            q = np.array(angle)
            J_h = np.array([(torque(q + e) - torque(q - e)) / (2 * h) for e in steps[:2, :2]]).T
            worst_h = max(worst_h, float(np.max(np.abs(J_h) @ x_rate[:2])))
            for rate in itertools.product(rates, rates):
                x = np.array(angle + rate)
                J_f = np.array([(mismatch(x + e) - mismatch(x - e)) / (2 * h) for e in steps]).T
                worst_f = max(worst_f, float(np.max(np.abs(J_f) @ x_rate)))
    return worst_f + measure_family(q_max, qdot_max).hinv_row * d_rate + worst_h


def design_gains(L: float, gamma_min: float = 1.0, gamma_max: float = 1.0) -> tuple[float, float]:
    """Gains (k1, k2) = (1.05 λ_min, 2 L / Γm) that satisfy :func:`levant_condition`.

    Parameters
    ----------
    L : float
        Perturbation-rate bound, rad/s³ (finite, > 0).
    gamma_min : float, optional
        Lower bound Γm of the control coefficient (finite, > 0; default 1).
    gamma_max : float, optional
        Upper bound ΓM of the control coefficient (finite, ≥ Γm; default 1).

    Returns
    -------
    k1 : float
        1.05 times the smallest λ of Levant's condition at k2.
    k2 : float
        2 L / Γm.

    Raises
    ------
    ValueError
        If an argument is out of range, naming it (``design_gains.L: got 0, expected a finite
        number > 0``).
    """
    _check_levant_inputs("design_gains", {"L": L}, gamma_min, gamma_max)
    k2 = 2.0 * L / gamma_min
    k1 = 1.05 * math.sqrt(4 * L * gamma_max * (k2 + L) / (gamma_min**2 * (gamma_min * k2 - L)))
    return k1, k2


def moreno_osorio_gains(
    L: float, gamma_min: float = 1.0, margin: float = MO_MARGIN
) -> tuple[float, float]:
    """Gains (k1, k2) whose Moreno–Osorio limit L* (:mod:`baselines.sta_lyapunov`) is margin · L.

    k2 = margin L / Γm and k1 = 2 (k2 / Γm)^½, the corner (Γm k1)² = 4 Γm k2 of (MO-5),
    where L* = Γm k2: the smallest k1 at which k2 alone sets L*.

    Parameters
    ----------
    L : float
        Perturbation-rate bound (> 0).
    gamma_min : float
        Lower bound Γm of the control coefficient (> 0).
    margin : float
        L* / L (> 1).

    Returns
    -------
    (float, float)

    Raises
    ------
    ValueError
        If an argument is out of range.
    """
    for name, value, low in (("L", L, 0.0), ("gamma_min", gamma_min, 0.0), ("margin", margin, 1.0)):
        if not (math.isfinite(value) and value > low):
            raise ValueError(
                f"moreno_osorio_gains.{name}: got {value!r}, expected a finite number > {low:g}"
            )
    k2 = margin * L / gamma_min
    return 2.0 * math.sqrt(k2 / gamma_min), k2


@functools.lru_cache(maxsize=2)
def _default_gains(rule: str = "levant") -> tuple[float, float]:
    if rule == "moreno-osorio":
        q_max, qdot_max, qddot_max = MO_BOX
        family = measure_family(q_max, qdot_max)
        L = perturbation_rate_bound(qddot_max, q_max=q_max, qdot_max=qdot_max)
        return moreno_osorio_gains(L, 1.0 - family.beta)
    beta = measure_family().beta
    return design_gains(perturbation_rate_bound(), 1.0 - beta, 1.0 + beta)


@functools.lru_cache(maxsize=4)
def plant_gains(model: str, rule: str = "levant") -> tuple[float, float]:
    """The gains of ``rule`` on plant ``model`` of another family (:mod:`baselines.sta_plant`).

    Parameters
    ----------
    model : str
        A registered plant of another family than the pendulum (``"arm"``).
    rule : {"levant", "moreno-osorio"}
        :func:`design_gains` with L, Γm, ΓM, or :func:`moreno_osorio_gains` with L, Γm.

    Returns
    -------
    (float, float)
        (k1, k2).
    """
    bound = plant_perturbation(model)
    if rule == "moreno-osorio":
        return moreno_osorio_gains(bound.L, bound.gamma_min)
    return design_gains(bound.L, bound.gamma_min, bound.gamma_max)


@dataclass(frozen=True)
class STAParameters:
    """Design values of ``"sta-smc"``; scalars are broadcast to both outputs.

    Parameters
    ----------
    alpha1 : (2,)
        Surface slope α1 of eq. 5 (paper: 2).
    k1, k2 : (2,)
        STA gains (> 0); None: the rule ``gains`` gives them.
    gains : {"levant", "moreno-osorio"}
        Rule for the gains not given: "levant" (default), :func:`design_gains` with L, Γm, ΓM
        on the design box; "moreno-osorio", :func:`moreno_osorio_gains` with L and Γm on the
        box :data:`MO_BOX` the closed loop visits (module docstring).
    gain_scale : float
        Multiplies both gains k1 and k2, given or from the rule, where the controller packs
        them (> 0; default 1; :attr:`applied_gains` are the gains applied). The
        robustness–effort frontier (``study/configs/frontier.toml``) sweeps it.
    nominal_model : str
        The nominal model of f̂, Ĝ (default ``"paper"``: everything above). ``"arm"``: the
        arm's compiled model, and the rule's gains from the arm's L, Γm, ΓM
        (:func:`baselines.sta_plant.plant_perturbation`).
    """

    alpha1: tuple[float, float] = (2.0, 2.0)
    k1: tuple[float, float] | None = None
    k2: tuple[float, float] | None = None
    gains: str = "levant"
    gain_scale: float = 1.0
    nominal_model: str = "paper"

    def __post_init__(self) -> None:
        if self.gains not in GAIN_RULES:
            raise ValueError(
                f"sta-smc.gains: got {self.gains!r}, expected one of {', '.join(GAIN_RULES)}"
            )
        scale = checked_number("sta-smc", "gain_scale", self.gain_scale, strict=True)
        object.__setattr__(self, "gain_scale", scale)
        MODELS.plant(self.nominal_model)
        missing = self.k1 is None or self.k2 is None
        k1, k2 = (0.0, 0.0)
        if missing and self.nominal_model == "paper":
            k1, k2 = _default_gains(self.gains)
        elif missing:
            k1, k2 = plant_gains(self.nominal_model, self.gains)
        defaults = {
            "alpha1": self.alpha1,
            "k1": self.k1 if self.k1 is not None else k1,
            "k2": self.k2 if self.k2 is not None else k2,
        }
        for name, value in defaults.items():
            array = checked_array("sta-smc", name, value, (2,), 0.0, True)
            object.__setattr__(self, name, (float(array[0]), float(array[1])))

    @property
    def applied_gains(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The applied (k1, k2): the given or designed gains times :attr:`gain_scale`."""
        k1, k2, scale = self.k1, self.k2, self.gain_scale
        assert k1 is not None  # set by __post_init__
        assert k2 is not None
        return (scale * k1[0], scale * k1[1]), (scale * k2[0], scale * k2[1])


@numba.njit(cache=True, inline="always")
def _channel(
    i: int,
    f: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    diag: np.ndarray,
) -> float:
    """Output i's STA term b_i = ÿ_d,i − f_i + α1 ė_i + v_i; advances ν_i; diag[i] = s_i."""
    e = r[i] - x[i]
    edot = r[2 + i] - x[2 + i]
    s = edot + p[_ALPHA1 + i] * e
    sign = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
    v = p[_K1 + i] * math.sqrt(abs(s)) * sign + z[i]
    z[i] += dt * p[_K2 + i] * sign
    diag[i] = s
    return r[4 + i] - f + p[_ALPHA1 + i] * edot + v


@numba.njit(cache=True, inline="always")
def _sample(
    kind: int,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """One STA sample on the nominal model of code ``kind`` (a compile-time constant)."""
    f0, f1, g00, g01, g10, g11 = drift_and_gain_scalar_of(kind, x[0], x[1], x[2], x[3], p[_PLANT:])
    i00, i01, i10, i11, det = inverse_2x2(g00, g01, g10, g11)
    if not abs(det) > 1e-12:
        u[0] = u[1] = 0.0
        for i in range(4):
            diag[i] = 0.0
        return STATUS_SINGULAR_GAIN
    b0 = _channel(0, f0, dt, x, r, z, p, diag)
    b1 = _channel(1, f1, dt, x, r, z, p, diag)
    u[0] = i00 * b0 + i01 * b1
    u[1] = i10 * b0 + i11 * b1
    diag[2] = 0.0
    diag[3] = 0.0
    return STATUS_OK


@numba.njit(cache=True)
def sta_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """One sample of the STA law (module docstring); ν = z advanced by explicit Euler at dt.

    p = (α1, k1, k2, nominal m0, m1, l, g); diag = (s1, s2, 0, 0). In scalars: nothing is
    allocated per sample.
    """
    return _sample(PAPER, dt, x, r, z, p, u, diag)


@numba.njit(cache=True)
def sta_arm_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """:func:`sta_kernel` on the arm's nominal model: p = (α1, k1, k2, nominal a1 … a4)."""
    return _sample(ARM, dt, x, r, z, p, u, diag)


_KERNELS = {PAPER: sta_kernel, ARM: sta_arm_kernel}
"""The compiled sample of each nominal model (the model code is a constant in each)."""


class SuperTwisting(ModelBasedController):
    """Super-twisting SMC on a nominal plant model (module docstring).

    Parameters
    ----------
    params : STAParameters, optional
        Design values (default: α1 = 2, gains from :func:`design_gains`).
    nominal : PendulumParameters or object with ``as_array()``
        The model the controller believes in (default: the nominal parameters of
        ``params.nominal_model``).
    name : str
        Registry name carried into results.
    designed : bool
        Whether k1, k2 came from :func:`design_gains` (True) or were given, for
        :meth:`information`.
    """

    reusable = True

    model_rule = MODELS
    describes_model = "unless-paper"
    kernel = staticmethod(sta_kernel)
    layout = LAYOUT

    def __init__(
        self,
        params: STAParameters | None = None,
        nominal: PendulumParameters = NOMINAL,
        name: str = "sta-smc",
        *,
        designed: bool = True,
    ) -> None:
        self.params = params if params is not None else STAParameters()
        super().__init__(self.params.nominal_model, nominal, name)
        if self.plant_family != "pendulum":  # the paper's kernel otherwise
            code = self.model.model_code
            assert code is not None  # MODELS: a compiled model
            self.kernel = _KERNELS[int(code)]
        self._designed = designed
        self._packed = LAYOUT.pack(
            {
                "alpha1": self.params.alpha1,
                "k1": self.params.applied_gains[0],
                "k2": self.params.applied_gains[1],
                "plant": self.nominal_packed(),
            }
        )

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(2)

    def information(self) -> ControllerInformation:
        if not self._designed:
            bounds, disturbance = "none: k1, k2 are given design values", "none"
        elif self.nominal_model != "paper":
            bounds = (
                "L and Γm, ΓM measured over the plant's payload family and declared ranges "
                "(baselines.sta_plant)"
            )
            disturbance = "a 0.2 N·m, 0.5 Hz sinusoid's rate and size inside L"
        else:
            box = (
                "in a design box (Levant's condition)"
                if self.params.gains == "levant"
                else "over the box its closed loop visits (Moreno–Osorio certificate)"
            )
            bounds = (
                f"L, the rate of the perturbation, and β measured over the true plant family {box}"
            )
            disturbance = "the rate and size of the study's sinusoid (0.2 N·m at 0.5 Hz) inside L"
        # the paper's pendulum is "the nominal model", unnamed, as before the model choice
        return self.model_information(bounds, disturbance, named=self.nominal_model != "paper")

    def described_parameters(self) -> dict[str, Any]:
        return {
            "alpha1": self.params.alpha1,
            "k1": self.params.applied_gains[0],
            "k2": self.params.applied_gains[1],
            **({"gains": self.params.gains} if self.params.gains != "levant" else {}),
            **({"gain_scale": self.params.gain_scale} if self.params.gain_scale != 1.0 else {}),
        }


def make_sta_smc(**overrides: Any) -> SuperTwisting:
    """Registry factory ``"sta-smc"``: :class:`STAParameters` fields, ``nominal`` and ``name``."""
    nominal, label, params = split_overrides(
        "sta-smc", overrides, STAParameters.__dataclass_fields__
    )
    designed = "k1" not in params and "k2" not in params
    return SuperTwisting(STAParameters(**params), nominal, label, designed=designed)
