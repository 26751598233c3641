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

How L is obtained (:func:`perturbation_rate_bound`): over the family (|q| ≤ 0.6, |q̇| ≤ 1,
m1 × 0.5 … 2) and an assumed |q̈| ≤ 5 rad/s² (the closed loop in the operating box),

    L = max_i |d/dt (f − f̂)_i| + max_i Σ_j |(H⁻¹)_ij| ḋ_max + max_i |d/dt(H⁻¹) d|_i,

the first and last by finite differences on a grid, with ḋ_max = 0.2 · 2π · 0.5 N·m/s and
|d| ≤ 0.2 N·m (the default study's sinusoid, its only Lipschitz non-constant disturbance).
Γm = 1 − β and ΓM = 1 + β bound M_ii over the family (:mod:`baselines.matched_gain`). The
gains are then k2 = 2 L / Γm and k1 = 1.05 times the smallest λ of the condition.

What the condition does not cover. (1) The STA needs a Lipschitz perturbation: a step or an
impulse of d makes δ̇ unbounded (a Dirac), so s is knocked off the surface and the algorithm
re-converges in finite time afterwards from the new (s, w) — no guarantee holds across the
jump, and a jump larger than the STA can absorb within the pendulum's margin loses it. In the
default study it re-converges after the 0.2 N·m step and the 2 N·m, 50 ms impulse in all 25
scenarios of each (median tail RMS 2.5e-5 and 3.5e-5 rad), but nothing in the condition
promised that. The
band-limited noise is also outside L (its derivative, ~7 N·m/s at 4σ, would need L ≈ 140).
(2) The cross-coupling M_ij v_j (j ≠ i) under a mass mismatch is not part of the scalar
theorem; it is small (|M_ij| ≤ β) but uncovered. (3) Discretisation: explicit Euler at Ts
keeps s in a band of order Ts² k2 and ṡ of order Ts k2 rather than at zero (Levant 1993);
measured on the nominal plant, the band is about 3 k2 Ts² (1.8e-4 at Ts = 1 ms) and shrinks
fourfold when Ts halves. The continuous v still moves by about k2 Ts per sample, so TV(u) is
of order 1e4 N in the default study: smooth in amplitude, not in total variation.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from afsmc.controller import STATUS_OK, STATUS_SINGULAR_GAIN, Controller
from afsmc.information import ControllerInformation
from afsmc.layout import ParameterLayout
from afsmc.linalg2 import inverse_2x2
from afsmc.plant import NOMINAL, PendulumParameters, drift_and_gain, mass_matrix
from afsmc.plant_models import PAPER, drift_and_gain_scalar_of
from afsmc.registry import split_overrides
from afsmc.validation import checked_array, checked_number
from baselines.matched_gain import MASS_RANGE, measure_family

__all__ = [
    "STAParameters",
    "SuperTwisting",
    "design_gains",
    "levant_condition",
    "perturbation_rate_bound",
    "sta_kernel",
]

LAYOUT = ParameterLayout("sta-smc", [("alpha1", 2), ("k1", 2), ("k2", 2), ("plant", 4)])
"""The packed p: α1, k1, k2 and the nominal plant (m0, m1, l, g)."""
_ALPHA1, _K1, _K2, _PLANT = (LAYOUT.offset(f) for f in ("alpha1", "k1", "k2", "plant"))
_SIZE = LAYOUT.size


def levant_condition(
    k1: float, k2: float, L: float, gamma_min: float = 1.0, gamma_max: float = 1.0
) -> bool:
    """Levant's (1993) sufficient condition for the STA (module docstring).

    Returns
    -------
    bool
        k2 > L / Γm and k1² ≥ 4 L ΓM (k2 + L) / (Γm² (Γm k2 − L)).
    """
    if not k2 * gamma_min > L:
        return False
    return k1 * k1 >= 4 * L * gamma_max * (k2 + L) / (gamma_min**2 * (gamma_min * k2 - L))


@functools.lru_cache(maxsize=4)
def perturbation_rate_bound(
    qddot_max: float = 5.0, d_rate: float = 0.2 * math.pi, d_smooth: float = 0.2, points: int = 7
) -> float:
    """L, the bound on |δ̇_i| over the scenario family (module docstring).

    Parameters
    ----------
    qddot_max : float
        Assumed bound on |q̈_i| in the operating box, rad/s².
    d_rate, d_smooth : float
        Bounds on |ḋ_i| (N·m/s) and |d_i| (N·m) of the Lipschitz disturbances.
    points : int
        Grid points per angle.

    Returns
    -------
    float
        L, with the 5 % margin of :func:`~baselines.matched_gain.measure_family` on |H⁻¹|.
    """
    angles = np.linspace(-0.6, 0.6, points)
    rates = np.linspace(-1.0, 1.0, 3)
    x_rate = np.array([1.0, 1.0, qddot_max, qddot_max])
    nominal = NOMINAL.as_array()
    h = 1e-6
    worst_f, worst_h = 0.0, 0.0
    for m1 in np.linspace(MASS_RANGE[0], MASS_RANGE[1], 7):
        plant = NOMINAL.scaled(m1=float(m1)).as_array()

        def mismatch(x: np.ndarray, plant: np.ndarray = plant) -> np.ndarray:
            return drift_and_gain(x, plant)[0] - drift_and_gain(x, nominal)[0]

        def torque(x: np.ndarray, plant: np.ndarray = plant) -> np.ndarray:
            return np.linalg.solve(mass_matrix(x[:2], plant), np.full(2, d_smooth))

        for point in itertools.product(angles, angles, rates, rates):
            x = np.array(point)
            steps = np.eye(4) * h
            J_f = np.array([(mismatch(x + e) - mismatch(x - e)) / (2 * h) for e in steps]).T
            J_h = np.array([(torque(x + e) - torque(x - e)) / (2 * h) for e in steps[:2]]).T
            worst_f = max(worst_f, float(np.max(np.abs(J_f) @ x_rate)))
            worst_h = max(worst_h, float(np.max(np.abs(J_h) @ x_rate[:2])))
    return worst_f + measure_family().hinv_row * d_rate + worst_h


def design_gains(L: float, gamma_min: float = 1.0, gamma_max: float = 1.0) -> tuple[float, float]:
    """Gains (k1, k2) = (1.05 λ_min, 2 L / Γm) that satisfy :func:`levant_condition`."""
    k2 = 2.0 * L / gamma_min
    k1 = 1.05 * math.sqrt(4 * L * gamma_max * (k2 + L) / (gamma_min**2 * (gamma_min * k2 - L)))
    return k1, k2


@functools.lru_cache(maxsize=1)
def _default_gains() -> tuple[float, float]:
    beta = measure_family().beta
    return design_gains(perturbation_rate_bound(), 1.0 - beta, 1.0 + beta)


@dataclass(frozen=True)
class STAParameters:
    """Design values of ``"sta-smc"``; scalars are broadcast to both outputs.

    Parameters
    ----------
    alpha1 : (2,)
        Surface slope α1 of eq. 5 (paper: 2).
    k1, k2 : (2,)
        STA gains (> 0); None: :func:`design_gains` with the family's L, Γm, ΓM.
    gain_scale : float
        Multiplies both gains k1 and k2, given or designed, where the controller packs them
        (> 0; default 1; :attr:`gains` are the gains applied). The robustness–effort frontier
        (``study/configs/frontier.toml``) sweeps it.
    """

    alpha1: tuple[float, float] = (2.0, 2.0)
    k1: tuple[float, float] | None = None
    k2: tuple[float, float] | None = None
    gain_scale: float = 1.0

    def __post_init__(self) -> None:
        scale = checked_number("sta-smc", "gain_scale", self.gain_scale, strict=True)
        object.__setattr__(self, "gain_scale", scale)
        k1, k2 = _default_gains() if self.k1 is None or self.k2 is None else (0.0, 0.0)
        defaults = {
            "alpha1": self.alpha1,
            "k1": self.k1 if self.k1 is not None else k1,
            "k2": self.k2 if self.k2 is not None else k2,
        }
        for name, value in defaults.items():
            array = checked_array("sta-smc", name, value, (2,), 0.0, True)
            object.__setattr__(self, name, (float(array[0]), float(array[1])))

    @property
    def gains(self) -> tuple[tuple[float, float], tuple[float, float]]:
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
    f0, f1, g00, g01, g10, g11 = drift_and_gain_scalar_of(PAPER, x[0], x[1], x[2], x[3], p[_PLANT:])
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


class SuperTwisting(Controller):
    """Super-twisting SMC on a nominal plant model (module docstring).

    Parameters
    ----------
    params : STAParameters, optional
        Design values (default: α1 = 2, gains from :func:`design_gains`).
    nominal : PendulumParameters
        The model the controller believes in.
    name : str
        Registry name carried into results.
    designed : bool
        Whether k1, k2 came from :func:`design_gains` (True) or were given, for
        :meth:`information`.
    """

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
        if not isinstance(nominal, PendulumParameters):
            raise TypeError(f"sta-smc.nominal: got {nominal!r}, expected PendulumParameters")
        self.params = params if params is not None else STAParameters()
        self.nominal = nominal
        self.name = name
        self._designed = designed
        self._packed = LAYOUT.pack(
            {
                "alpha1": self.params.alpha1,
                "k1": self.params.gains[0],
                "k2": self.params.gains[1],
                "plant": nominal.as_array(),
            }
        )

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(2)

    def information(self) -> ControllerInformation:
        designed = self._designed
        return ControllerInformation(
            drift="f(x): the nominal model's, state dependent",
            gain="G(x): the nominal model's, state dependent",
            bounds=(
                "L, the rate of the perturbation, and β measured over the true plant family "
                "in a design box (Levant's condition)"
                if designed
                else "none: k1, k2 are given design values"
            ),
            disturbance=(
                "the rate and size of the study's sinusoid (0.2 N·m at 0.5 Hz) inside L"
                if designed
                else "none"
            ),
            reference="y_d, ẏ_d, ÿ_d",
        )

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "alpha1": self.params.alpha1,
            "k1": self.params.gains[0],
            "k2": self.params.gains[1],
            **({"gain_scale": self.params.gain_scale} if self.params.gain_scale != 1.0 else {}),
        }


def make_sta_smc(**overrides: Any) -> SuperTwisting:
    """Registry factory ``"sta-smc"``: :class:`STAParameters` fields, ``nominal`` and ``name``."""
    nominal, label, params = split_overrides(
        "sta-smc", overrides, STAParameters.__dataclass_fields__
    )
    designed = "k1" not in params and "k2" not in params
    return SuperTwisting(STAParameters(**params), nominal, label, designed=designed)
