"""The adaptive fuzzy sliding mode controller (AFSMC) of Lin & Chen, §§3–5.

One sample of the controller, with x the measured state and r = (y_d, ẏ_d, ÿ_d):

1. e = y_d − y, ė = ẏ_d − ẏ (eq. 2); s = ė + α1 e [+ α2 ∫e] (eq. 5); ρ = α1 ė [+ α2 e].
2. ξ(x) (eq. 19); f̂_i = θ_iᵀ ξ (eq. 22), ĝ_ij = w_ijᵀ ξ (eq. 23).
3. û_eq = Ĝ⁻¹ (ÿ_d − f̂ + ρ + K η_Δ sgn s) (§5, sign slip fixed: docs/model/controller.md).
4. u_h from eq. 26, û_h = Ĝ⁻¹ u_h; blend (eqs. 31–33) u_i = û_eq,i + μ_NZ(s_i) û_h,i.
5. Adaptive laws (eqs. 24–25), integrated by forward Euler over the sample:
   θ_i ← θ_i − Ts γ_i s_i ξ,   w_ij ← w_ij − Ts β_ij s_i ξ û_eq,j.

Two safeguards the paper names but does not enforce:

* **Projection onto Ω** (eqs. 20–21): every consequent is clipped to |θ_il| ≤ M_θ and
  |w_ijl| ≤ M_w. Clipping is the Euclidean projection onto that box, a convex set that holds
  θ*, so it never increases the parameter part of V (eq. 27); and since ξ is a partition of
  unity, |f̂_i| ≤ M_θ and |ĝ_ij| ≤ M_w everywhere.
* **Ĝ guard**: an update of w is rejected (w kept) when it would bring |det Ĝ(x)| below
  ``det_min``, so Ĝ stays invertible along the trajectory. If Ĝ is singular anyway the kernel
  reports :data:`~afsmc.controller.STATUS_SINGULAR_GAIN` and the simulator ends the run.

Where θ and w start (θ(0) = 0 and w(0) ≡ G_nominal(0) by default; the nominal G at the
measured x(0), or the nominal fit of f and G, on request) is :mod:`afsmc.starting_point`.

The compiled sample is :func:`afsmc.adaptive_kernel.afsmc_kernel` (allocation-free, one pass
over the rules for the estimates and one for the updates; that module states its fixed
summation order and how far it is from the straightforward one).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from afsmc.adaptive_kernel import N_INPUTS as _N_IN
from afsmc.adaptive_kernel import afsmc_kernel
from afsmc.adaptive_layout import AFSMC_LAYOUT, ROWS_CONSTANT, ROWS_MEASURED, ROWS_PACKED
from afsmc.estimates import afsmc_estimates
from afsmc.fuzzy import PAPER_GRID, GaussianGrid
from afsmc.information import ControllerInformation
from afsmc.model_based import ModelBasedController, ModelRule
from afsmc.nominal_fit import plant_grid
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.registry import split_overrides
from afsmc.sliding import Blend
from afsmc.starting_point import (
    StartingPoint,
    check_start_choice,
    measured_gain_rows,
    plant_design_bounds,
    starting_point,
)
from afsmc.validation import checked_array, checked_bool, checked_number

__all__ = [
    "MODELS",
    "AFSMCParameters",
    "AdaptiveFuzzySlidingMode",
    "afsmc_kernel",
    "with_plant_bounds",
]

MODELS = ModelRule("AFSMC", design=True)
"""The models of the AFSMC: the paper's pendulum (its design bounds and grid are the paper's)
or a registered plant of another family (its grid and bounds from the plant's declaration)."""


@dataclass(frozen=True)
class AFSMCParameters:
    """Every design value of the AFSMC, defaults from the paper's §6 unless stated.

    Scalars given for a per-output (2,) or per-entry (2, 2) parameter are broadcast.

    Parameters
    ----------
    alpha1 : (2,)
        Surface slope α_i1 (paper: 2).
    alpha2 : (2,)
        Integral coefficient α_i2 (paper: 1); used only when ``integral_surface`` is true.
    integral_surface : bool
        False (default): s = ė + α1 e, eq. 5 as printed for r_i = 2. True: s = ė + α1 e + α2 ∫e,
        whose error polynomial on s = 0 is eq. 3's h(p) = p² + α1 p + α2.
    K : (2,)
        Switching gain K_i (paper: 1).
    eta : (2,)
        η_Δi scaling K sgn s inside û_eq (paper: 0.02).
    f_max : (2,)
        |f_i|max in the hitting control, eq. 26 (paper: 16).
    g_max : (2, 2)
        |g_ij|max in eq. 26 (paper: 1.9).
    gamma : (2,)
        Adaptation gain γ_i of eq. 24 (paper: 0.1).
    beta : (2, 2)
        Adaptation gain β_ij of eq. 25 (paper: 0.01).
    adaptation_scale : float
        Multiplies every γ and β; 0 switches adaptation off (the study's ablation). Not in the
        paper; default 1.
    blend_width : float
        Width φ of μ_ZO(s) = exp(−(s/φ)²) (eqs. 31–33). Not given by the paper; default 0.05.
    blend : {"input", "surface"}
        "input" (default, eqs. 31–33 as printed): u_i = û_eq,i + μ_NZ(s_i) û_h,i.
        "surface": u = û_eq + Ĝ⁻¹ (μ_NZ(s) ⊙ u_h).
    hitting : bool
        Include the hitting control (default True); False leaves û_eq alone (for analysis).
    theta_bound, w_bound : float
        Radii M_θ, M_w of the constraint sets Ω (∞-norm, see the module docstring). The paper
        leaves them to the designer; defaults equal its own |f|max = 16 and |g|max = 1.9.
    det_min : float
        The Ĝ guard's floor on |det Ĝ(x)|; default 0.1 (the nominal |det G(0)| is 16/9).
    initial_gain : {"origin", "measured"}
        Where Ĝ starts (:mod:`afsmc.starting_point`). "origin" (default): w_ij(0) ≡
        g_ij(nominal, x = 0). "measured": w_ij(0) ≡ g_ij(nominal, x(0)) at the first measured
        state, so Ĝ(x) = G(q(0)) at t = 0. Not in the paper.
    initial_model : {"zero", "nominal"}
        "zero" (default): θ(0) = 0, w(0) by ``initial_gain``. "nominal": θ(0), w(0) fitted to
        the nominal f(x) and G(x) (the fuzzy SMC's fit), adaptation still on; default bounds
        are raised to the fit's maxima. Not with ``initial_gain = "measured"``.
    nominal_model : str
        The registered plant whose model the estimates start from (default ``"paper"``, the
        paper's pendulum: everything above). A plant of another family (``"arm"``): the fuzzy
        systems' inputs and ranges are that plant's (:func:`afsmc.nominal_fit.plant_grid`),
        its G starts w (and its own fit with ``initial_model = "nominal"``), and ``f_max``,
        ``g_max``, ``theta_bound`` and ``w_bound`` left at their defaults become the plant's
        design bounds (:func:`afsmc.starting_point.plant_design_bounds`). The laws are the
        paper's either way.
    """

    alpha1: tuple[float, float] = (2.0, 2.0)
    alpha2: tuple[float, float] = (1.0, 1.0)
    integral_surface: bool = False
    K: tuple[float, float] = (1.0, 1.0)
    eta: tuple[float, float] = (0.02, 0.02)
    f_max: tuple[float, float] = (16.0, 16.0)
    g_max: tuple[tuple[float, float], tuple[float, float]] = ((1.9, 1.9), (1.9, 1.9))
    gamma: tuple[float, float] = (0.1, 0.1)
    beta: tuple[tuple[float, float], tuple[float, float]] = ((0.01, 0.01), (0.01, 0.01))
    adaptation_scale: float = 1.0
    blend_width: float = 0.05
    blend: str = "input"
    hitting: bool = True
    theta_bound: float = 16.0
    w_bound: float = 1.9
    det_min: float = 0.1
    initial_gain: str = "origin"
    initial_model: str = "zero"
    nominal_model: str = "paper"

    def __post_init__(self) -> None:
        pairs = {
            "alpha1": (0.0, True),
            "alpha2": (0.0, False),
            "K": (0.0, False),
            "eta": (0.0, False),
            "f_max": (0.0, False),
            "gamma": (0.0, False),
        }
        for name, (minimum, strict) in pairs.items():
            array = checked_array("AFSMC", name, getattr(self, name), (2,), minimum, strict)
            object.__setattr__(self, name, (float(array[0]), float(array[1])))
        for name in ("g_max", "beta"):
            array = checked_array("AFSMC", name, getattr(self, name), (2, 2), 0.0)
            object.__setattr__(self, name, tuple(tuple(float(v) for v in row) for row in array))
        for name in ("adaptation_scale", "blend_width", "det_min"):
            object.__setattr__(self, name, checked_number("AFSMC", name, getattr(self, name)))
        for name in ("theta_bound", "w_bound"):
            value = checked_number("AFSMC", name, getattr(self, name), strict=True)
            object.__setattr__(self, name, value)
        if self.blend not in ("input", "surface"):
            raise ValueError(f"AFSMC.blend: got {self.blend!r}, expected 'input' or 'surface'")
        for name in ("integral_surface", "hitting"):
            checked_bool("AFSMC", name, getattr(self, name))
        check_start_choice("AFSMC", self.initial_gain, self.initial_model)
        MODELS.plant(self.nominal_model)


class AdaptiveFuzzySlidingMode(ModelBasedController):
    """Lin & Chen's AFSMC (paper §§3–5) with the paper's slips fixed (docs/model/deviations.md).

    Parameters
    ----------
    params : AFSMCParameters
        Design values (paper §6 by default).
    grid : GaussianGrid, optional
        Fuzzy sets; default the paper's §6 grid (625 rules), or on a ``nominal_model`` of
        another family the grid spanning that plant's ranges (:func:`afsmc.nominal_fit.plant_grid`).
    nominal : PendulumParameters or object with ``as_array()``
        Nominal plant, used only for the initial estimates (:mod:`afsmc.starting_point`);
        default the nominal parameters of ``params.nominal_model``.
    theta0 : ndarray, shape (2, n_rules), optional
        Initial f̂ consequents; default by ``params.initial_model`` (θ(0) = 0: the paper gives
        none). Only with ``initial_model = "zero"``.
    w0 : ndarray, shape (2, 2, n_rules), optional
        Initial Ĝ consequents; default by ``params.initial_gain`` and ``initial_model``
        (w_ij ≡ g_ij(nominal, x = 0), a known control direction). Only with
        ``initial_gain = "origin"`` and ``initial_model = "zero"``.
    name : str
        Registry name carried into results.

    Raises
    ------
    ValueError
        If ``theta0`` or ``w0`` is given with a choice of initial estimates that sets it, has
        the wrong shape or lies outside its projection bound; or if ``theta0`` has a row of
        several values with ``initial_gain = "measured"``.
    """

    reusable = True
    derived_parameters = ("grid", "initial_fit")

    model_rule = MODELS
    describes_model = "unless-paper"
    kernel = staticmethod(afsmc_kernel)
    estimates = staticmethod(afsmc_estimates)
    layout = AFSMC_LAYOUT

    def __init__(
        self,
        params: AFSMCParameters | None = None,
        grid: GaussianGrid | None = None,
        nominal: PendulumParameters = NOMINAL,
        theta0: np.ndarray | None = None,
        w0: np.ndarray | None = None,
        name: str = "afsmc",
    ) -> None:
        self.params = params if params is not None else AFSMCParameters()
        super().__init__(self.params.nominal_model, nominal, name)
        defaults = AFSMCParameters()
        self._default_bounds = (defaults.theta_bound, defaults.w_bound)
        if self.plant_family == "pendulum":  # the paper's path, unchanged
            self.grid = PAPER_GRID if grid is None else grid
        else:
            self.grid = plant_grid(self.nominal_model) if grid is None else grid
            self.params, self._default_bounds = with_plant_bounds(self.params, self.nominal_model)
        grid = self.grid
        n = grid.n_rules
        start = self._start(theta0, w0)
        self._start_point = start
        if (start.theta_bound, start.w_bound) != (self.params.theta_bound, self.params.w_bound):
            self.params = replace(self.params, theta_bound=start.theta_bound, w_bound=start.w_bound)
        theta0 = start.theta0 if theta0 is None else theta0
        w0 = start.w0 if w0 is None else w0
        theta0 = np.asarray(theta0, dtype=np.float64)
        w0 = np.asarray(w0, dtype=np.float64)
        if theta0.shape != (2, n):
            raise ValueError(f"AFSMC.theta0: got shape {theta0.shape}, expected (2, {n})")
        if w0.shape != (2, 2, n):
            raise ValueError(f"AFSMC.w0: got shape {w0.shape}, expected (2, 2, {n})")
        for label, value, bound in (
            ("theta0", theta0, self.params.theta_bound),
            ("w0", w0, self.params.w_bound),
        ):
            worst = float(np.max(np.abs(value))) if value.size else 0.0
            if not np.isfinite(worst) or worst > bound:
                raise ValueError(
                    f"AFSMC.{label}: largest |entry| is {worst:.4g}, expected ≤ the constraint "
                    f"bound {bound:.4g} (raise {'theta_bound' if label == 'theta0' else 'w_bound'})"
                )
        self._theta0 = theta0.copy()
        self._w0 = w0.copy()
        if start.measured_gain and not _constant_rows(self._theta0)["initial_rows_constant"]:
            raise ValueError(
                "AFSMC.theta0: a row holds several values, expected each row one value with "
                "initial_gain = 'measured' (the drift norms read θ0 as six constants)"
            )
        self._packed = self._pack()

    def _start(self, theta0: np.ndarray | None, w0: np.ndarray | None) -> StartingPoint:
        """The starting point of :mod:`afsmc.starting_point`, refusing arrays it would set."""
        q = self.params
        given = [label for label, v in (("theta0", theta0), ("w0", w0)) if v is not None]
        sets = {"theta0": q.initial_model != "zero"}
        sets["w0"] = sets["theta0"] or q.initial_gain != "origin"
        for label in given:
            if sets[label]:
                raise ValueError(
                    f"AFSMC.{label}: given with initial_gain = {q.initial_gain!r}, "
                    f"initial_model = {q.initial_model!r}, expected no {label} (that choice "
                    "sets it) or the defaults 'origin', 'zero'"
                )
        return starting_point(
            q.initial_gain,
            q.initial_model,
            self.grid,
            self.nominal,
            (q.theta_bound, q.w_bound),
            self._default_bounds,
            model=q.nominal_model,
        )

    def _pack(self) -> np.ndarray:
        q = self.params
        scale = q.adaptation_scale
        if self.grid.n_inputs != _N_IN:
            raise ValueError(f"AFSMC.grid.n_inputs: got {self.grid.n_inputs}, expected {_N_IN}")
        header = AFSMC_LAYOUT.pack(
            {
                "alpha1": q.alpha1,
                "alpha2": q.alpha2 if q.integral_surface else (0.0, 0.0),
                "K": q.K,
                "eta": q.eta,
                "f_max": q.f_max,
                "g_max": q.g_max,
                "gamma": np.multiply(q.gamma, scale),
                "beta": np.ravel(q.beta) * scale,
                "blend_width": q.blend_width,
                "theta_bound": q.theta_bound,
                "w_bound": q.w_bound,
                "det_min": q.det_min,
                "hitting": 1.0 if q.hitting else 0.0,
                "blend": int(Blend[q.blend.upper()]),
                "n_sets": self.grid.n_sets,
                **self._initial_rows(),
            }
        )
        return np.concatenate(
            [
                header,
                self.grid.centre_array.ravel(),
                self.grid.width_array.ravel(),
                self._theta0.ravel(),
                self._w0.ravel(),
            ]
        )

    def _initial_rows(self) -> dict[str, Any]:
        """The header's ``initial_rows_constant`` and ``initial_row_values`` fields."""
        if self._start_point.measured_gain:  # θ0's rows here, w0's in each run's z
            values = np.concatenate([self._theta0[:, 0], np.zeros(4)])
            return {"initial_rows_constant": ROWS_MEASURED, "initial_row_values": values}
        return _constant_rows(np.concatenate([self._theta0, self._w0.reshape(4, -1)]))

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        """z(0) = (∫e = 0, θ(0), w(0)) for a run from ``x0``; with ``initial_gain =
        "measured"`` w(0)'s rows are G_nominal(x0) and their four values follow w.

        Parameters
        ----------
        x0 : ndarray, shape (4,) or (8,)
            The plant's initial state, the controller's first measurement.

        Returns
        -------
        ndarray
            A new array (2 + 6 N values, 4 more with ``initial_gain = "measured"``).
        """
        head, theta = np.zeros(2), self._theta0.ravel()
        if not self._start_point.measured_gain:
            return np.concatenate([head, theta, self._w0.ravel()])
        rows = measured_gain_rows(x0, self.nominal, self.params.w_bound, self.params.nominal_model)
        return np.concatenate([head, theta, np.repeat(rows, self.grid.n_rules), rows])

    def split_state(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (∫e, θ of shape (2, N), w of shape (2, 2, N)) views of a state vector."""
        n = self.grid.n_rules
        return z[:2], z[2 : 2 + 2 * n].reshape(2, n), z[2 + 2 * n : 2 + 6 * n].reshape(2, 2, n)

    def information(self) -> ControllerInformation:
        q = self.params
        laws = ("learned online (eq. 24)", "learned online (eq. 25)")
        if not q.adaptation_scale:
            laws = ("frozen", "frozen")
        if q.initial_model == "nominal":
            drift = f"f̂ from the nominal f(x), fitted offline, then {laws[0]}"
            gain = f"Ĝ from the nominal G(x), fitted offline, then {laws[1]}"
        else:
            zero = not np.any(self._theta0)
            drift = f"f̂ = θᵀξ from θ(0) = {'0' if zero else 'given values'}, {laws[0]}"
            start = (
                "the nominal G(q(0)) at the measured start"
                if q.initial_gain == "measured"
                else "the nominal G(0)"
            )
            gain = f"Ĝ = wᵀξ from {start}, constant over x, then {laws[1]}"
        return _afsmc_information(q, drift, gain)

    def described_parameters(self) -> dict[str, Any]:
        info = asdict(self.params)
        del info["nominal_model"]  # the base's, last (the dataclass's last field)
        return info

    def describe(self) -> dict[str, Any]:
        info = super().describe()
        info["grid"] = self.grid.describe()
        fit = self._start_point.fit
        if fit is not None:
            info["initial_fit"] = {"ridge": fit.ridge, "holdout_rms": fit.summary()}
        return info


def with_plant_bounds(
    params: AFSMCParameters, model: str
) -> tuple[AFSMCParameters, tuple[float, float]]:
    """``params`` with the design bounds left at their defaults replaced by plant ``model``'s
    (:func:`afsmc.starting_point.plant_design_bounds`), and the defaults of the projection
    bounds on that plant (θ: the larger |f_i|max, w: the largest |g_ij|max), which the
    nominal fit may raise.

    Parameters
    ----------
    params : AFSMCParameters
        The parameters given; a field differing from the :class:`AFSMCParameters` default is
        kept as is.
    model : str
        The registered plant whose design bounds replace the defaults.

    Returns
    -------
    params : AFSMCParameters
        ``params`` with ``f_max``, ``g_max``, ``theta_bound`` and ``w_bound`` replaced where
        they held their defaults.
    default_bounds : (float, float)
        The plant's default projection bounds (θ bound, w bound), whether or not they
        replaced those of ``params``.
    """
    defaults = AFSMCParameters()
    f_max, g_max = plant_design_bounds(model)
    theta_default, w_default = max(f_max), float(np.max(g_max))
    changes: dict[str, Any] = {}
    if params.f_max == defaults.f_max:
        changes["f_max"] = f_max
    if params.g_max == defaults.g_max:
        changes["g_max"] = tuple(tuple(float(v) for v in row) for row in g_max)
    if params.theta_bound == defaults.theta_bound:
        changes["theta_bound"] = theta_default
    if params.w_bound == defaults.w_bound:
        changes["w_bound"] = w_default
    return replace(params, **changes), (theta_default, w_default)


def _afsmc_information(params: AFSMCParameters, drift: str, gain: str) -> ControllerInformation:
    """What the AFSMC is given: its initial estimates and the bounds of eq. 26, nothing more."""
    return ControllerInformation(
        drift=drift,
        gain=gain,
        bounds=(
            f"its design bounds |f|max = {params.f_max[0]:g}, |g|max = {params.g_max[0][0]:g} "
            "(eq. 26)"
            if params.hitting
            else "none (no hitting term)"
        ),
        disturbance="none",
        reference="y_d, ẏ_d, ÿ_d",
    )


def _constant_rows(rows: np.ndarray) -> dict[str, Any]:
    """The header fields saying whether every row of (θ0; w0) holds one value, and which.

    A row is constant when all its entries have the same bits as its first (so −0.0 beside
    0.0 is not), since the kernel then subtracts that float in place of each entry.
    """
    bits = rows.view(np.uint64)
    constant = rows.shape[1] > 0 and bool(np.all(bits == bits[:, :1]))
    return {
        "initial_rows_constant": ROWS_CONSTANT if constant else ROWS_PACKED,
        "initial_row_values": rows[:, 0] if constant else np.zeros(rows.shape[0]),
    }


def make_afsmc(**overrides: Any) -> AdaptiveFuzzySlidingMode:
    """Registry factory: AFSMC with :class:`AFSMCParameters` fields overridden by name.

    ``membership_width`` (not a field: it belongs to the fuzzy grid) sets the width σ of
    every Gaussian fuzzy set (paper §6: 1).
    """
    width = overrides.pop("membership_width", None)
    fields = AFSMCParameters.__dataclass_fields__
    nominal, name, params = split_overrides("afsmc", overrides, fields)
    parameters = AFSMCParameters(**params)
    grid = None
    if width is not None:
        if parameters.nominal_model != "paper":
            raise ValueError(
                f"afsmc.membership_width: got {width!r} with nominal_model = "
                f"{parameters.nominal_model!r}, expected none (it sets the paper grid's width)"
            )
        grid = GaussianGrid(PAPER_GRID.centres, float(width))
    return AdaptiveFuzzySlidingMode(parameters, grid=grid, nominal=nominal, name=name)
