"""A learning adaptive fuzzy SMC (``afsmc-cl``): Lin & Chen's structure, designed to learn.

The paper's AFSMC (:mod:`afsmc.adaptive`) learns nothing on its own case: Gaussian sets of
σ = 1 on centres 0.2 apart make every one of its 625 rules weigh about 1/625, so θᵀξ is
close to the mean of θ everywhere and each weight moves at 1/625 of the intended rate. This
controller keeps the paper's structure — the surface of eq. 5, an equivalent control from the
fuzzy estimates f̂ and Ĝ, a hitting term, adaptive laws with projection — and makes the
changes the adaptive-control literature makes:

**Basis** (:mod:`afsmc.partition_basis`). Normalised Gaussian sets (a partition of unity) on
the range the states visit, neighbours crossing near 0.5 (σ = 0.42 × spacing), and only on
the inputs each function depends on: f̂ on (q1, q2, q̇1, q̇2), the gain correction on the
angles alone (G of the pendulum depends on q only).

**Anchored gain.** Ĝ(x) = G₀(q) (I + M(q)) with G₀ the nominal model's gain and
M(q) = Σ_l ξ_G,l(q) M_l learned: ΔĜ = Ĝ − G₀ = G₀ M, so G₀⁻¹ΔĜ = M. Each M_l is kept in the
Frobenius ball ‖M_l‖_F ≤ 1 − δ. Since ξ_G ≥ 0 and Σ_l ξ_G,l = 1,
‖G₀⁻¹ΔĜ(x)‖₂ = ‖Σ_l ξ_G,l M_l‖₂ ≤ max_l ‖M_l‖_F ≤ 1 − δ for every x, so I + M has singular
values ≥ δ and Ĝ is invertible wherever G₀ is: the guard of the paper's AFSMC never has to
act, and the boundary λ_min(sym(G Ĝ⁻¹)) > 0 becomes a design constraint on δ and the
mismatch (G₀⁻¹G − I must lie in the ball). The set is a product of balls, convex, so its
projection keeps the Lyapunov argument below. ``anchor = "origin"`` anchors at the constant
G₀(0) instead (the paper's w(0) ≡ G(0)), for the ablation.

**Composite adaptation** (Slotine & Li, *Applied Nonlinear Control*, 1991, §8.8; Pan, Sun &
Yu, composite adaptive fuzzy control and composite learning, e.g. IEEE TFS 2016–2018). No
acceleration is measured; filtering the plant equation q̈ = f + G u + d with 1/(τp + 1)
gives, with W_f = 1/(τp + 1) W,

    (q̇ − q̇_f)/τ = (f + G₀u + G₀ M* u)_f + d_f,

so the prediction error of the current estimates is

    ε_i = (q̇_i − q̇_f,i)/τ − θ_iᵀ ξ̄_f − (G₀u)_f,i − Σ_{k,j,l} M_kj,l φ_{i,k,j,l},
    ξ̄_f = (ξ_f)_f,   φ_{i,k,j,l} = (G₀,ik ξ_G,l u_j)_f,

which is −(θ̃_iᵀ ξ̄_f + Σ M̃ φ_i) up to the filtered approximation error and disturbance.

**The laws** (eqs. 24–25 in their composite form), with e = y_d − y (eq. 2),
s = ė + α1 e [+ α2 ∫e] (eq. 5), ρ = α1 ė [+ α2 e]:

    u = Ĝ⁻¹ (ÿ_d − f̂ + ρ) + Ĝ⁻¹ K sat(s/φ)
    θ̇_i = Γ_i (−s_i ξ_f + c_i ξ̄_f),                 Γ_i = γ_i / ν_f
    Ṁ_kj,l = B (−ξ_G,l (G₀ᵀ s)_k u_j + Σ_i c_i φ_{i,k,j,l}),   B = β / ν_G
    c_i = κ ε_i / (1 + κ Ts (Γ_i ‖ξ̄_f‖² + B ‖φ_i‖²))

each integrated by forward Euler and projected (θ onto |θ_il| ≤ M_θ, each M_l onto its
ball). ν_f and ν_G are the mean ‖ξ‖² of each basis over its range (constants fixed at
construction), so γ and β are the rates at which f̂ and ΔĜ themselves move, whatever the
number of rules; c_i is the normalised prediction error (normalised gradient), whose discrete
step can never overshoot the error it corrects.

**Lyapunov argument.** With θ̃ = θ − θ*, M̃ = M − M* (θ*, M* the best approximations on the
range, ε_a the remaining approximation error and d the disturbance),
ṡ = ÿ_d + ρ − f − G u − d = θ̃ᵀξ_f + G₀ M̃ u − K sat(s/φ) − ε_a − d, and

    V = ½ Σ_i s_i² + ½ Σ_i θ̃_iᵀθ̃_i / Γ_i + ½ ‖M̃‖² / B

gives V̇ = −Σ_i s_i (K_i sat(s_i/φ_i) + ε_a,i + d_i) − Σ_i κ (θ̃_iᵀξ̄_f + M̃·φ_i)² / m_i²
(+ the filtered approximation error), since the tracking parts of the laws cancel
sᵀ(θ̃ᵀξ_f + G₀M̃u) exactly. Outside the boundary layer, with K_i ≥ |ε_a,i + d_i|, V̇ ≤ 0;
the projections onto convex sets holding θ*, M* never increase V. So s reaches the layer,
the estimates stay bounded (by the projection), and where the trajectory excites the
filtered regressors the prediction term drives θ̃ᵀξ̄_f and M̃·φ to zero: the estimates then
converge to f and G along the trajectory, which is what the learning metrics measure
(:mod:`study.sim.learning_metrics`).

The compiled sample is :func:`afsmc.learning_kernel.learning_kernel`; the study's
``learning`` config switches each element off in turn (``basis = "paper"``,
``anchor = "origin"``, ``composite = 0``, ``adaptation_scale = 0``).
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from afsmc.information import ControllerInformation
from afsmc.learning_kernel import learning_estimates, learning_kernel
from afsmc.learning_layout import (
    ANCHOR_ORIGIN,
    ANCHOR_STATE,
    LEARNING_LAYOUT,
    state_offsets,
    state_size,
)
from afsmc.model_based import REFERENCE_READ, ModelBasedController, ModelRule
from afsmc.partition_basis import PartitionBasis, uniform_basis
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.registry import split_overrides
from afsmc.validation import checked_array, checked_bool, checked_number

__all__ = ["MODELS", "LearningAFSMC", "LearningParameters", "make_afsmc_cl", "paper_basis"]

MODELS = ModelRule("afsmc-cl")
"""The models of ``afsmc-cl``: any built-in compiled one (the kernel inlines its anchor G₀)."""

_BASES = ("partition", "paper")
_ANCHORS = {"state": ANCHOR_STATE, "origin": ANCHOR_ORIGIN}


@dataclass(frozen=True)
class LearningParameters:
    """Design values of ``afsmc-cl`` (:mod:`afsmc.learning_afsmc`); scalars are broadcast.

    The defaults of γ, β, κ and the gain basis were chosen on training conditions that no
    study reports (``examples/afsmc_cl_design.py``: a multisine of other phases, m1 × 1.5,
    q(0) = (−0.1, 0.15)), never on the learning studies' own runs.

    Parameters
    ----------
    alpha1, alpha2 : (2,)
        Surface slope α_i1 and integral coefficient α_i2 (eq. 5; as the paper: 2, 1).
    integral_surface : bool
        Add α2 ∫e to s (default False, as the paper's AFSMC).
    K : (2,)
        Hitting gain K_i, rad/s² (default 10): bounds the approximation error and the
        disturbance that the hitting term covers.
    boundary : (2,)
        Boundary layer φ_i of sat(s_i/φ_i), rad/s (default 0.05, the AFSMC's blend width).
    gamma : (2,)
        Rate γ_i of f̂_i's tracking law, 1/s (default 25): the law moves θ by Γ = γ/ν_f.
    beta : float
        Rate β of the gain correction's laws (default 0.03), B = β/ν_G.
    composite : float
        Weight κ of the prediction-error term, 1/s (default 1; 0 switches it off).
    tau : float
        Time constant τ of the identifier's filter 1/(τp + 1), s (default 0.02, > Ts).
    theta_bound : float
        Projection bound M_θ on every |θ_il|, rad/s² (default 40).
    delta : float
        Margin δ in (0, 1): every ‖M_l‖_F ≤ 1 − δ, so ‖G₀⁻¹ΔĜ‖ ≤ 1 − δ (default 0.1).
    anchor : {"state", "origin"}
        Ĝ = G₀(q)(I + M) (default) or G₀(0)(I + M).
    basis : {"partition", "paper"}
        The normalised, per-function basis (default) or the paper's grid (5 sets of σ = 1 on
        −0.4 … 0.4, on all four inputs, for f̂ and for M).
    angle_range, rate_range : float
        The sets of the partition basis cover |q_i| ≤ angle_range (rad, default 0.6) and
        |q̇_i| ≤ rate_range (rad/s, default 2).
    angle_sets, rate_sets : int
        Sets per angle (default 7) and per rate (default 3) of f̂'s partition basis, which
        has angle_sets² × rate_sets² rules.
    gain_sets : int
        Sets per angle of the gain correction's basis (default 2: M has 4 rules).
    adaptation_scale : float
        Multiplies γ and β; 0 freezes θ = 0 and M = 0 (f̂ = 0, Ĝ = G₀).
    nominal_model : {"paper", "rigid", "arm"}
        The model of G₀. On a plant of another family than the pendulum, the partition basis
        covers the ranges that plant declares (:attr:`afsmc.plants.contract.Plant.fuzzy_ranges`)
        instead of ±angle_range, ±rate_range.
    """

    alpha1: tuple[float, float] = (2.0, 2.0)
    alpha2: tuple[float, float] = (1.0, 1.0)
    integral_surface: bool = False
    K: tuple[float, float] = (10.0, 10.0)
    boundary: tuple[float, float] = (0.05, 0.05)
    gamma: tuple[float, float] = (25.0, 25.0)
    beta: float = 0.03
    composite: float = 1.0
    tau: float = 0.02
    theta_bound: float = 40.0
    delta: float = 0.1
    anchor: str = "state"
    basis: str = "partition"
    angle_range: float = 0.6
    rate_range: float = 2.0
    angle_sets: int = 7
    rate_sets: int = 3
    gain_sets: int = 2
    adaptation_scale: float = 1.0
    nominal_model: str = "paper"

    def __post_init__(self) -> None:
        owner = "afsmc-cl"
        pairs = {"alpha1": (0.0, True), "alpha2": (0.0, False), "K": (0.0, False)}
        pairs |= {"boundary": (0.0, False), "gamma": (0.0, False)}
        for name, (minimum, strict) in pairs.items():
            array = checked_array(owner, name, getattr(self, name), (2,), minimum, strict)
            object.__setattr__(self, name, (float(array[0]), float(array[1])))
        for name in ("beta", "composite", "adaptation_scale"):
            object.__setattr__(self, name, checked_number(owner, name, getattr(self, name)))
        for name in ("tau", "theta_bound", "angle_range", "rate_range"):
            value = checked_number(owner, name, getattr(self, name), strict=True)
            object.__setattr__(self, name, value)
        delta = checked_number(owner, "delta", self.delta, strict=True)
        if not delta < 1.0:
            raise ValueError(f"{owner}.delta: got {self.delta!r}, expected a number in (0, 1)")
        object.__setattr__(self, "delta", delta)
        for name in ("angle_sets", "rate_sets", "gain_sets"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 16:
                raise ValueError(f"{owner}.{name}: got {value!r}, expected an int in [1, 16]")
        if self.anchor not in _ANCHORS:
            raise ValueError(f"{owner}.anchor: got {self.anchor!r}, expected 'state' or 'origin'")
        if self.basis not in _BASES:
            raise ValueError(f"{owner}.basis: got {self.basis!r}, expected 'partition' or 'paper'")
        checked_bool(owner, "integral_surface", self.integral_surface)
        MODELS.plant(self.nominal_model)


def paper_basis() -> PartitionBasis:
    """The paper's §6 grid as a :class:`PartitionBasis`: 5 sets of σ = 1 on −0.4 … 0.4, 4 inputs.

    Returns
    -------
    PartitionBasis
        The basis on (q1, q2, q̇1, q̇2), centres −0.4, −0.2, 0, 0.2, 0.4 on each (625 rules).
    """
    centres = (-0.4, -0.2, 0.0, 0.2, 0.4)
    return PartitionBasis((0, 1, 2, 3), (centres,) * 4, ((1.0,) * 5,) * 4)


def _mean_norm2(basis: PartitionBasis, ranges: list[tuple[float, float]]) -> float:
    """Mean ‖ξ‖² over a 5-point-per-input grid of the ranges (a constant of the design)."""
    axes = [np.linspace(low, high, 5) for low, high in ranges]
    x = np.zeros((5 ** len(axes), 4))
    for row, point in zip(x, itertools.product(*axes), strict=True):
        row[list(basis.inputs)] = point
    xi = basis.basis(x)
    return float(np.mean(np.sum(xi**2, axis=1)))


class LearningAFSMC(ModelBasedController):
    """The learning AFSMC ``afsmc-cl`` (module docstring: its laws and Lyapunov argument).

    Parameters
    ----------
    params : LearningParameters, optional
        Design values.
    nominal : PendulumParameters
        The nominal plant of the anchor G₀.
    name : str
        Registry name carried into results.
    """

    reusable = True
    derived_parameters = ("mean_xi_norm2", "rules")

    model_rule = MODELS
    kernel = staticmethod(learning_kernel)
    estimates = staticmethod(learning_estimates)
    layout = LEARNING_LAYOUT

    def __init__(
        self,
        params: LearningParameters | None = None,
        nominal: PendulumParameters = NOMINAL,
        name: str = "afsmc-cl",
    ) -> None:
        self.params = q = params if params is not None else LearningParameters()
        super().__init__(q.nominal_model, nominal, name)
        if q.basis == "paper":
            self.f_basis = self.g_basis = paper_basis()
            f_ranges = g_ranges = [(-0.4, 0.4)] * 4
        else:
            a, v = q.angle_range, q.rate_range
            f_ranges = [(-a, a), (-a, a), (-v, v), (-v, v)]
            if self.plant_family != "pendulum":  # the ranges the plant declares its motion covers
                f_ranges = [(float(lo), float(hi)) for lo, hi in self.model.fuzzy_ranges]
            g_ranges = f_ranges[:2]
            counts = (q.angle_sets, q.angle_sets, q.rate_sets, q.rate_sets)
            self.f_basis = uniform_basis((0, 1, 2, 3), f_ranges, counts)
            self.g_basis = uniform_basis((0, 1), g_ranges, (q.gain_sets, q.gain_sets))
        self.f_norm = _mean_norm2(self.f_basis, f_ranges)
        self.g_norm = _mean_norm2(self.g_basis, g_ranges)
        self._packed = self._pack()

    def _pack(self) -> np.ndarray:
        q = self.params
        f_packed, g_packed = self.f_basis.pack(), self.g_basis.pack()
        header = LEARNING_LAYOUT.size
        values = {
            "alpha1": q.alpha1,
            "alpha2": q.alpha2 if q.integral_surface else (0.0, 0.0),
            "K": q.K,
            "boundary": q.boundary,
            "gamma": np.multiply(q.gamma, q.adaptation_scale / self.f_norm),
            "beta": q.beta * q.adaptation_scale / self.g_norm,
            "composite": q.composite,
            "tau": q.tau,
            "theta_bound": q.theta_bound,
            "gain_radius": 1.0 - q.delta,
            "plant": self.nominal_packed(),
            "nominal_model": self.nominal_code(),
            "anchor": _ANCHORS[q.anchor],
            "f_rules": self.f_basis.n_rules,
            "g_rules": self.g_basis.n_rules,
            "f_basis": header,
            "g_basis": header + f_packed.size,
        }
        return np.concatenate([LEARNING_LAYOUT.pack(values), f_packed, g_packed])

    @property
    def n_rules(self) -> tuple[int, int]:
        """Rules of the basis of f̂ and of the gain correction M."""
        return self.f_basis.n_rules, self.g_basis.n_rules

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        """z(0): ∫e = 0, θ = 0, M = 0 (f̂ = 0, Ĝ = G₀), the filters at rest with q̇_f = q̇(0).

        Parameters
        ----------
        x0 : ndarray, shape (4,) or (8,)
            The plant's initial state.

        Returns
        -------
        ndarray
            A new array of 6 + 3 N_f + 12 N_G values (:mod:`afsmc.learning_layout`).
        """
        n_f, n_g = self.n_rules
        z = np.zeros(state_size(n_f, n_g))
        at = state_offsets(n_f, n_g)["rate_filter"]
        z[at : at + 2] = np.asarray(x0, dtype=np.float64)[2:4]
        return z

    def split_state(self, z: np.ndarray) -> dict[str, np.ndarray]:
        """Views of z's blocks by name (θ as (2, N_f), M as (2, 2, N_G))."""
        n_f, n_g = self.n_rules
        at = state_offsets(n_f, n_g)
        return {
            "integral": z[0:2],
            "theta": z[at["theta"] : at["gain"]].reshape(2, n_f),
            "gain": z[at["gain"] : at["rate_filter"]].reshape(2, 2, n_g),
        }

    def information(self) -> ControllerInformation:
        q = self.params
        frozen = not q.adaptation_scale
        anchor = "G₀(q), the nominal model's" if q.anchor == "state" else "G₀(0), constant"
        return ControllerInformation(
            drift="f̂ = θᵀξ from θ(0) = 0, "
            + ("frozen" if frozen else "learned online (composite law)"),
            gain=f"Ĝ = {anchor} gain × (I + M), M "
            + ("frozen at 0" if frozen else f"learned online within ‖M‖ ≤ {1 - q.delta:g}"),
            bounds=f"its hitting gain K = {q.K[0]:g} rad/s²",
            disturbance="none",
            reference=REFERENCE_READ,
        )

    def described_parameters(self) -> dict[str, Any]:
        info = asdict(self.params)
        del info["nominal_model"]  # the base's, last (the dataclass's last field)
        return info

    def describe(self) -> dict[str, Any]:
        info = super().describe()
        info["rules"] = {"f": self.f_basis.n_rules, "gain": self.g_basis.n_rules}
        info["mean_xi_norm2"] = {"f": self.f_norm, "gain": self.g_norm}
        return info


def make_afsmc_cl(**overrides: Any) -> LearningAFSMC:
    """Registry factory ``afsmc-cl``: :class:`LearningParameters` overridden by name, plus
    ``nominal`` and ``name``.

    Parameters
    ----------
    **overrides
        :class:`LearningParameters` fields by name; ``nominal`` (default the pendulum's
        :data:`afsmc.plant.NOMINAL`) and ``name`` (default ``"afsmc-cl"``) go to the
        controller (:func:`afsmc.registry.split_overrides`).

    Returns
    -------
    LearningAFSMC
        The controller built from those parameters.

    Raises
    ------
    TypeError
        On an override that is no field of :class:`LearningParameters` (nor ``nominal``,
        ``name``).
    """
    nominal, name, params = split_overrides(
        "afsmc-cl", overrides, LearningParameters.__dataclass_fields__
    )
    return LearningAFSMC(LearningParameters(**params), nominal, name)
