"""Model-based sliding mode control: the paper's eq. 15 with its sign slip fixed
(docs/model/controller.md).

With the nominal model's f and G (paper eq. 1) and s = ė + α1 e [+ α2 ∫e] (eq. 5),

    u = G⁻¹ (ÿ_d − f + ρ + K sw(s)),   ρ = α1 ė [+ α2 e]                       (eq. 15)

gives ṡ = ÿ_d − f − G u + ρ = −K sw(s) on the exact plant (eq. 6). The paper prints
"− K sgn(s)" in eq. 15, a slip (it would push s away from zero). ``sw`` is sgn (eq. 11) for
the registered ``"smc"`` and the saturation sat(s/φ) for ``"smc-boundary"``.

The controller knows only its *nominal* plant: f and G are evaluated with the nominal
parameters packed into p, so under a mass mismatch it uses the wrong model, as it should.
The nominal model is the paper's by default; ``nominal_model = "rigid"`` gives it the rigid
rod's f and G (:mod:`afsmc.rigid_plant`). Every term is computed by :mod:`afsmc.sliding` and
:func:`afsmc.plant_models.drift_and_gain_scalar_of` (the kernel works in scalars and
allocates nothing).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from afsmc.controller import STATUS_OK, STATUS_SINGULAR_GAIN
from afsmc.information import ControllerInformation
from afsmc.layout import ParameterLayout
from afsmc.linalg2 import inverse_2x2, matvec_2x2
from afsmc.model_based import ModelBasedController, ModelRule
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.plant_models import drift_and_gain_scalar_of
from afsmc.registry import split_overrides
from afsmc.sliding import saturation, surface
from afsmc.validation import checked_array, checked_bool

__all__ = ["BOUNDARY_LAYER", "MODELS", "ModelSlidingMode", "SMCParameters", "smc_kernel"]

MODELS = ModelRule("smc")
"""The models the SMC accepts: any built-in compiled one (its f and G are inlined in the kernel)."""

BOUNDARY_LAYER = 0.05
"""Boundary-layer width φ of ``"smc-boundary"``, in units of s (rad/s).

Inside |s| < φ the switching becomes linear, ṡ = −(K/φ) s: a time constant φ/K = 50 ms at
K = 1, fifty samples at Ts = 1 ms, so the sampled loop stays smooth, and a steady tracking
error of order φ/α1 = 2.5e-2 rad at worst (far less when the model is exact, since then
nothing drives s away from zero). The same width as the AFSMC's default blend width φ.
"""

LAYOUT = ParameterLayout(
    "smc",
    [("alpha1", 2), ("alpha2", 2), ("K", 2), ("boundary", 2), ("plant", 4), ("nominal_model", 1)],
)
"""The packed p: α1, α2 (0 without the integral surface), K, boundary φ, the nominal plant
(m0, m1, l, g) and its model's :class:`~afsmc.plant_models.PlantModel` code."""
_ALPHA1, _ALPHA2, _K, _PHI, _PLANT, _MODEL = (
    LAYOUT.offset(f) for f in ("alpha1", "alpha2", "K", "boundary", "plant", "nominal_model")
)
_SIZE = LAYOUT.size


@dataclass(frozen=True)
class SMCParameters:
    """Design values of the model-based SMC; scalars are broadcast to both outputs.

    Parameters
    ----------
    alpha1 : (2,)
        Surface slope α_i1 of eq. 5 (paper: 2).
    alpha2 : (2,)
        Integral coefficient α_i2 (paper: 1); used only when ``integral_surface`` is true.
    integral_surface : bool
        False (default): s = ė + α1 e (eq. 5 for r_i = 2). True: s = ė + α1 e + α2 ∫e.
    K : (2,)
        Switching gain K_i (paper: 1), ≥ 0. On the exact model ṡ_i = −K_i sw(s_i).
    boundary : (2,)
        Boundary-layer width φ_i ≥ 0; 0 (default) is the sign function of eq. 11.
    nominal_model : {"paper", "rigid", "arm"}
        Which built-in plant model's f and G the controller uses (default the paper's); it
        serves the plants of that model's family.
    """

    alpha1: tuple[float, float] = (2.0, 2.0)
    alpha2: tuple[float, float] = (1.0, 1.0)
    integral_surface: bool = False
    K: tuple[float, float] = (1.0, 1.0)
    boundary: tuple[float, float] = (0.0, 0.0)
    nominal_model: str = "paper"

    def __post_init__(self) -> None:
        rules = {
            "alpha1": (0.0, True),
            "alpha2": (0.0, False),
            "K": (0.0, False),
            "boundary": (0.0, False),
        }
        for name, (minimum, strict) in rules.items():
            array = checked_array("smc", name, getattr(self, name), (2,), minimum, strict)
            object.__setattr__(self, name, (float(array[0]), float(array[1])))
        checked_bool("smc", "integral_surface", self.integral_surface)
        MODELS.plant(self.nominal_model)


@numba.njit(cache=True)
def smc_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """One sample of eq. 15 (module docstring); the kernel contract of :mod:`afsmc.controller`.

    State z = ∫e (2,), advanced by forward Euler; p = (α1, α2, K, φ, nominal m0, m1, l, g,
    model code).
    diag = (s1, s2, 0, 0): no adaptation.
    """
    e0, e1 = r[0] - x[0], r[1] - x[1]
    s0, rho0 = surface(e0, r[2] - x[2], z[0], p[_ALPHA1], p[_ALPHA2])
    s1, rho1 = surface(e1, r[3] - x[3], z[1], p[_ALPHA1 + 1], p[_ALPHA2 + 1])
    f0, f1, g00, g01, g10, g11 = drift_and_gain_scalar_of(
        int(p[_MODEL]), x[0], x[1], x[2], x[3], p[_PLANT : _PLANT + 4]
    )
    i00, i01, i10, i11, det = inverse_2x2(g00, g01, g10, g11)
    diag[0] = s0
    diag[1] = s1
    diag[2] = 0.0
    diag[3] = 0.0
    if not abs(det) > 1e-12:
        u[0] = 0.0
        u[1] = 0.0
        return STATUS_SINGULAR_GAIN
    v0 = p[_K] * saturation(s0, p[_PHI])
    v1 = p[_K + 1] * saturation(s1, p[_PHI + 1])
    u[0], u[1] = matvec_2x2(i00, i01, i10, i11, r[4] - f0 + rho0 + v0, r[5] - f1 + rho1 + v1)
    z[0] = z[0] + dt * e0
    z[1] = z[1] + dt * e1
    return STATUS_OK


class ModelSlidingMode(ModelBasedController):
    """Model-based SMC (paper eq. 15, sign fixed) on a nominal plant model.

    Parameters
    ----------
    params : SMCParameters, optional
        Design values (default: α1 = 2, K = 1, sign switching, like the paper).
    nominal : PendulumParameters or ArmParameters
        The model's parameters the controller believes in (default: the nominal ones of its
        ``nominal_model``).
    name : str
        Registry name carried into results.
    bounds, disturbance : str
        Where K comes from and what it knows of the disturbance, for :meth:`information`
        (default: K is a given design value, no disturbance bound; the matched-gain factories
        of :mod:`baselines.matched_gain` say what their K is derived from).
    """

    reusable = True

    model_rule = MODELS
    kernel = staticmethod(smc_kernel)
    layout = LAYOUT

    def __init__(
        self,
        params: SMCParameters | None = None,
        nominal: PendulumParameters = NOMINAL,
        name: str = "smc",
        *,
        bounds: str = "none: K is a given design value",
        disturbance: str = "none",
    ) -> None:
        self.params = params if params is not None else SMCParameters()
        super().__init__(self.params.nominal_model, nominal, name)
        self._bounds = bounds
        self._disturbance = disturbance
        q = self.params
        self._packed = LAYOUT.pack(
            {
                "alpha1": q.alpha1,
                "alpha2": q.alpha2 if q.integral_surface else (0.0, 0.0),
                "K": q.K,
                "boundary": q.boundary,
                "plant": self.nominal_packed(),
                "nominal_model": self.nominal_code(),
            }
        )

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(2)

    def information(self) -> ControllerInformation:
        return self.model_information(self._bounds, self._disturbance)

    def described_parameters(self) -> dict[str, Any]:
        return {
            "alpha1": self.params.alpha1,
            "alpha2": self.params.alpha2,
            "integral_surface": self.params.integral_surface,
            "K": self.params.K,
            "boundary": self.params.boundary,
        }


def _factory(name: str, defaults: dict[str, Any]) -> Any:
    def make(**overrides: Any) -> ModelSlidingMode:
        fields = SMCParameters.__dataclass_fields__
        nominal, label, params = split_overrides(name, overrides, fields)
        return ModelSlidingMode(SMCParameters(**{**defaults, **params}), nominal, label)

    make.__name__ = f"make_{name.replace('-', '_')}"
    make.__doc__ = (
        f"Registry factory {name!r}: :class:`SMCParameters` fields overridden by name "
        f"(defaults {defaults or 'as the paper'}), plus ``nominal`` and ``name``."
    )
    return make


make_smc = _factory("smc", {})
make_smc_boundary = _factory("smc-boundary", {"boundary": (BOUNDARY_LAYER, BOUNDARY_LAYER)})
