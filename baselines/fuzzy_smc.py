"""Non-adaptive fuzzy SMC: the AFSMC with f̂ and Ĝ fitted offline to the nominal model, frozen.

The rule base, blend and hitting control are the AFSMC's (paper eqs. 19, 22–23, 26, 31–33);
only the consequents differ. Instead of adapting θ and w online (eqs. 24–25), they are fitted
once by ridge-regularised least squares (:func:`afsmc.fuzzy.fit_least_squares`) to the nominal
model's f and G (eq. 1) on random states of the operating region |q_i| ≤ 0.6 rad,
|q̇_i| ≤ 1 rad/s drawn from a fixed seed, and the AFSMC is run with ``adaptation_scale = 0``.

The fit is :func:`afsmc.nominal_fit.fit_nominal_model` (shared with the AFSMC's
``initial_model = "nominal"``; that module says why it is badly conditioned, why its
consequents lie far outside the AFSMC's projection bounds |θ| ≤ 16, |w| ≤ 1.9, and why it runs
on one BLAS thread). Clipping them to the paper's bounds would wreck the fit, so this baseline
raises ``theta_bound`` and ``w_bound`` to the fitted maxima (rounded up,
:func:`afsmc.nominal_fit.bound_above`); with adaptation off the bounds do nothing else.

``nominal_model`` (an :class:`~afsmc.adaptive.AFSMCParameters` field, default ``"paper"``: all of
the above) may name a plant of another family (``"arm"``). Then the rule base is
:func:`afsmc.nominal_fit.plant_grid` (5 sets per input, centres spanning that plant's declared
ranges, σ = 0.6 × spacing), the fit is :func:`afsmc.nominal_fit.fit_plant_model` (the plant's
own f and G on states drawn from those ranges), and the bounds of eq. 26 left at their
defaults are the plant's (:func:`afsmc.starting_point.plant_design_bounds`).
"""

from __future__ import annotations

from dataclasses import asdict, replace
from typing import Any

import numpy as np

from afsmc.adaptive import (
    AdaptiveFuzzySlidingMode,
    AFSMCParameters,
    afsmc_kernel,
    with_plant_bounds,
)
from afsmc.adaptive_layout import AFSMC_LAYOUT
from afsmc.fuzzy import PAPER_GRID
from afsmc.information import ControllerInformation
from afsmc.model_based import ModelBasedController, ModelRule
from afsmc.nominal_fit import (
    DEFAULT_RIDGE,
    FIT_REGION,
    FIT_SEED,
    FuzzyModelFit,
    bound_above,
    fit_nominal_model,
    fit_plant_model,
    model_targets,
    plant_grid,
    sample_region,
)
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.registry import split_overrides
from afsmc.validation import ParameterError, checked_number

__all__ = [
    "DEFAULT_RIDGE",
    "FIT_REGION",
    "FIT_SEED",
    "MODELS",
    "FuzzyModelFit",
    "FuzzySlidingMode",
    "fit_nominal_model",
    "model_targets",
    "sample_region",
]

_NOT_APPLICABLE = ("adaptation_scale", "beta", "gamma")
_FIXED_START = ("initial_gain", "initial_model")
"""AFSMC fields that choose the start of the estimates: fsmc's start is the fit, always."""

MODELS = ModelRule("fsmc", design=True, typed={"pendulum": PendulumParameters})
"""The models of ``fsmc``: the AFSMC's (:data:`afsmc.adaptive.MODELS`), the paper's fitted from
:class:`~afsmc.plant.PendulumParameters`."""


class FuzzySlidingMode(ModelBasedController):
    """Fuzzy SMC with frozen, offline-fitted f̂ and Ĝ: an AFSMC with adaptation off, composed.

    Parameters
    ----------
    params : AFSMCParameters, optional
        Surface, switching, hitting and blend values (the AFSMC's defaults); adaptation gains
        are ignored (``adaptation_scale`` is forced to 0). If the bounds are the AFSMC's
        defaults they are raised to the fitted maxima (module docstring).
    nominal : PendulumParameters or object with ``as_array()``
        Model that is fitted (default: the nominal parameters of ``params.nominal_model``).
    ridge : float
        Ridge λ of the fit (default :data:`DEFAULT_RIDGE`).
    name : str
        Registry name carried into results.

    Attributes
    ----------
    fit : FuzzyModelFit
        The fitted consequents and their errors.
    afsmc : AdaptiveFuzzySlidingMode
        The composed controller whose kernel, parameters and state this one uses.
    """

    reusable = True
    derived_parameters = ("fit_holdout_rms", "grid")

    model_rule = MODELS
    describes_model = "unless-paper"
    kernel = staticmethod(afsmc_kernel)  # the AFSMC's own, with frozen consequents
    layout = AFSMC_LAYOUT

    def __init__(
        self,
        params: AFSMCParameters | None = None,
        nominal: PendulumParameters = NOMINAL,
        ridge: float = DEFAULT_RIDGE,
        name: str = "fsmc",
    ) -> None:
        params = params if params is not None else AFSMCParameters()
        super().__init__(params.nominal_model, nominal, name)
        nominal = self.nominal
        ridge = checked_number("fsmc", "ridge", ridge, 0.0, strict=True)
        defaults = AFSMCParameters()
        for field in _FIXED_START:
            if getattr(params, field) != getattr(defaults, field):
                raise ValueError(
                    f"fsmc.{field}: got {getattr(params, field)!r}, expected "
                    f"{getattr(defaults, field)!r} (fsmc's consequents start, and stay, at the fit)"
                )
        if self.plant_family == "pendulum":  # the paper's path, unchanged
            grid = PAPER_GRID
            self.fit = fit_nominal_model(nominal, grid, ridge)
        else:
            grid = plant_grid(self.nominal_model)
            packed = tuple(float(v) for v in self.nominal_packed())
            self.fit = fit_plant_model(self.nominal_model, packed, grid, ridge)
            params, bound_defaults = with_plant_bounds(params, self.nominal_model)
            defaults = replace(defaults, theta_bound=bound_defaults[0], w_bound=bound_defaults[1])
        theta_bound, w_bound = params.theta_bound, params.w_bound
        if theta_bound == defaults.theta_bound:
            theta_bound = max(theta_bound, bound_above(self.fit.theta))
        if w_bound == defaults.w_bound:
            w_bound = max(w_bound, bound_above(self.fit.w))
        self.params = replace(
            params, adaptation_scale=0.0, theta_bound=theta_bound, w_bound=w_bound
        )
        self.ridge = ridge
        self.afsmc = AdaptiveFuzzySlidingMode(
            self.params, grid, nominal, theta0=self.fit.theta, w0=self.fit.w, name=name
        )

    def parameters(self) -> np.ndarray:
        return self.afsmc.parameters()

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return self.afsmc.initial_state(x0)

    def information(self) -> ControllerInformation:
        bounds = (
            f"the AFSMC's design bounds |f|max = {self.params.f_max[0]:g}, "
            f"|g|max = {self.params.g_max[0][0]:g} (eq. 26)"
        )
        return self.model_information(
            bounds, how="fitted offline by the fuzzy system, frozen", named=False
        )

    def described_parameters(self) -> dict[str, Any]:
        skip = (*_NOT_APPLICABLE, *_FIXED_START, "nominal_model")  # the model: the base's
        return {k: v for k, v in asdict(self.params).items() if k not in skip}

    def describe(self) -> dict[str, Any]:
        info = super().describe()
        if self.nominal_model != "paper":
            info["grid"] = self.afsmc.grid.describe()
        return {**info, "ridge": self.ridge, "fit_holdout_rms": self.fit.summary()}


def make_fsmc(**overrides: Any) -> FuzzySlidingMode:
    """Registry factory: :class:`AFSMCParameters` fields (not the adaptation gains nor the
    choice of initial estimates) and ``ridge`` overridden by name, plus ``nominal`` and
    ``name``."""
    refused = sorted(set(overrides) & set(_NOT_APPLICABLE))
    if refused:
        raise TypeError(f"fsmc: parameter(s) {', '.join(refused)} do not apply (it does not adapt)")
    fixed = sorted(set(overrides) & set(_FIXED_START))
    if fixed:
        raise TypeError(
            f"fsmc: parameter(s) {', '.join(fixed)} do not apply (its consequents are the "
            "nominal fit)"
        )
    known = {"ridge", *AFSMCParameters.__dataclass_fields__} - {*_NOT_APPLICABLE, *_FIXED_START}
    nominal, name, params_given = split_overrides("fsmc", overrides, known)
    ridge = params_given.pop("ridge", DEFAULT_RIDGE)
    try:
        params = AFSMCParameters(**params_given)
    except ParameterError as exc:  # same fields as the AFSMC: say whose they are
        raise type(exc)("fsmc", exc.field, exc.value, exc.expected) from exc
    except (TypeError, ValueError) as exc:
        raise type(exc)(f"fsmc: {exc}") from exc
    return FuzzySlidingMode(params, nominal=nominal, ridge=ridge, name=name)
