"""Non-adaptive fuzzy SMC: the AFSMC with f̂ and Ĝ fitted offline to the nominal model, frozen.

The rule base, blend and hitting control are the AFSMC's (paper eqs. 19, 22–23, 26, 31–33);
only the consequents differ. Instead of adapting θ and w online (eqs. 24–25), they are fitted
once by ridge-regularised least squares (:func:`afsmc.fuzzy.fit_least_squares`) to the nominal
model's f and G (eq. 1) on random states of the operating region |q_i| ≤ 0.6 rad,
|q̇_i| ≤ 1 rad/s drawn from a fixed seed, and the AFSMC is run with ``adaptation_scale = 0``.

The paper's Gaussians (σ = 1, centres within ±0.4) are nearly flat over the region, so the
normal equations are badly conditioned (cond(ΞᵀΞ) ≈ 3e19 on 4,000 samples) and an accurate
fit needs consequents far outside the AFSMC's projection bounds (|θ| ≤ 16, |w| ≤ 1.9): with the
default ridge λ = 1e-8, max |θ| ≈ 5,100 and max |w| ≈ 185 (λ = 1e-6: 590 and 45, for a 3.5×
larger held-out error of f̂ and a 3× larger tail tracking error in the paper's case). Because
ξ is a partition of unity, f̂ and Ĝ are still convex combinations of the consequents and stay
bounded. Clipping to the paper's bounds would wreck the fit: even λ = 0.1 leaves max |θ| ≈ 37
while the held-out RMS error of f̂ has grown to 4 rad/s² (f's standard deviation is 6.4). So
this baseline raises ``theta_bound`` and ``w_bound`` to the fitted maxima (rounded up); with
adaptation off the bounds do nothing else.

The fit is badly conditioned, so its last digits depend on how BLAS splits the sums of ΞᵀΞ:
OpenBLAS with 2 threads and with 1 (as under Dask's nanny) gave fsmc rows differing by 1e-11
to 3e-9 relative. It therefore runs with BLAS and LAPACK limited to one thread
(:func:`threadpoolctl.threadpool_limits`), the same on every backend, and is cached per process.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from afsmc.adaptive import AdaptiveFuzzySlidingMode, AFSMCParameters, afsmc_kernel
from afsmc.adaptive_layout import AFSMC_LAYOUT
from afsmc.controller import Controller
from afsmc.fuzzy import PAPER_GRID, GaussianGrid, fit_least_squares
from afsmc.information import ControllerInformation
from afsmc.plant import NOMINAL, PendulumParameters, drift_and_gain
from afsmc.registry import split_overrides
from afsmc.validation import checked_number

__all__ = [
    "DEFAULT_RIDGE",
    "FIT_REGION",
    "FIT_SEED",
    "FuzzyModelFit",
    "FuzzySlidingMode",
    "fit_nominal_model",
    "model_targets",
    "sample_region",
]

FIT_REGION = (0.6, 1.0)
"""Half-widths of the operating region: |q_i| ≤ 0.6 rad, |q̇_i| ≤ 1 rad/s."""
FIT_SEED = 20240501
"""Seed of the fit and held-out samples (a fixed seed: every process fits the same model)."""
DEFAULT_RIDGE = 1e-8
"""Ridge λ: held-out RMS error 0.089 rad/s² for f̂ (1.4 % of f's standard deviation) and 0.011
for each ĝ_ij; smaller λ gains little (0.054 at 1e-10) for twice the consequents' size."""
TARGETS = ("f1", "f2", "g11", "g12", "g21", "g22")
_NOT_APPLICABLE = ("adaptation_scale", "beta", "gamma")


def sample_region(n: int, rng: np.random.Generator) -> np.ndarray:
    """Draw ``n`` states uniformly from the operating region :data:`FIT_REGION`, shape (n, 4)."""
    q_max, qd_max = FIT_REGION
    X = np.empty((n, 4))
    X[:, 0:2] = rng.uniform(-q_max, q_max, (n, 2))
    X[:, 2:4] = rng.uniform(-qd_max, qd_max, (n, 2))
    return X


def model_targets(X: np.ndarray, nominal: PendulumParameters = NOMINAL) -> np.ndarray:
    """The model's (f1, f2, g11, g12, g21, g22) (paper eq. 1) at each row of X, shape (n, 6)."""
    p = nominal.as_array()
    Y = np.empty((X.shape[0], 6))
    for i, x in enumerate(X):
        f, G = drift_and_gain(np.ascontiguousarray(x), p)
        Y[i, 0:2] = f
        Y[i, 2:6] = G.ravel()
    return Y


@dataclass(frozen=True)
class FuzzyModelFit:
    """Consequents fitted to the nominal model, with their training and held-out errors.

    Attributes
    ----------
    theta : ndarray, shape (2, n_rules)
        f̂ consequents (eq. 22).
    w : ndarray, shape (2, 2, n_rules)
        Ĝ consequents (eq. 23).
    ridge : float
        The ridge λ used.
    train_rms, holdout_rms, holdout_max : ndarray, shape (6,)
        RMS and max |error| of (f̂1, f̂2, ĝ11, ĝ12, ĝ21, ĝ22) on the fit and held-out samples.
    holdout_scale : ndarray, shape (6,)
        Standard deviation of each target on the held-out samples (to read the RMS against).
    """

    theta: np.ndarray
    w: np.ndarray
    ridge: float
    train_rms: np.ndarray
    holdout_rms: np.ndarray
    holdout_max: np.ndarray
    holdout_scale: np.ndarray

    def summary(self) -> dict[str, float]:
        """Held-out RMS errors by target name, e.g. ``{"f1": 0.31, ..., "g22": 0.012}``."""
        return {name: float(v) for name, v in zip(TARGETS, self.holdout_rms, strict=True)}


@functools.lru_cache(maxsize=8)
def fit_nominal_model(
    nominal: PendulumParameters = NOMINAL,
    grid: GaussianGrid = PAPER_GRID,
    ridge: float = DEFAULT_RIDGE,
    n_fit: int = 4000,
    n_holdout: int = 1000,
    seed: int = FIT_SEED,
) -> FuzzyModelFit:
    """Fit θ and w to the nominal f and G by ridge least squares; cached per argument set.

    Parameters
    ----------
    nominal : PendulumParameters
        The model whose f and G are fitted.
    grid : GaussianGrid
        The rule base (the AFSMC's, paper §6).
    ridge : float
        Tikhonov λ > 0 of :func:`afsmc.fuzzy.fit_least_squares`.
    n_fit, n_holdout : int
        Numbers of fit and held-out states drawn from :data:`FIT_REGION`.
    seed : int
        Seed of both samples.

    Returns
    -------
    FuzzyModelFit
        Read-only arrays (the object is shared by every caller), bit-identical whatever the
        number of BLAS threads (the fit runs on one).
    """
    with threadpool_limits(limits=1):
        return _fit(nominal, grid, ridge, n_fit, n_holdout, seed)


def _fit(
    nominal: PendulumParameters,
    grid: GaussianGrid,
    ridge: float,
    n_fit: int,
    n_holdout: int,
    seed: int,
) -> FuzzyModelFit:
    rng = np.random.Generator(np.random.PCG64(seed))
    X, X_out = sample_region(n_fit, rng), sample_region(n_holdout, rng)
    Y, Y_out = model_targets(X, nominal), model_targets(X_out, nominal)
    coefficients = fit_least_squares(grid, X, Y, ridge=ridge)  # (n_rules, 6)
    train = grid.basis(X) @ coefficients - Y
    held = grid.basis(X_out) @ coefficients - Y_out
    arrays = {
        "theta": np.ascontiguousarray(coefficients[:, 0:2].T),
        "w": np.ascontiguousarray(coefficients[:, 2:6].T.reshape(2, 2, -1)),
        "train_rms": np.sqrt(np.mean(train**2, axis=0)),
        "holdout_rms": np.sqrt(np.mean(held**2, axis=0)),
        "holdout_max": np.abs(held).max(axis=0),
        "holdout_scale": Y_out.std(axis=0),
    }
    for array in arrays.values():
        array.flags.writeable = False
    return FuzzyModelFit(ridge=ridge, **arrays)


class FuzzySlidingMode(Controller):
    """Fuzzy SMC with frozen, offline-fitted f̂ and Ĝ: an AFSMC with adaptation off, composed.

    Parameters
    ----------
    params : AFSMCParameters, optional
        Surface, switching, hitting and blend values (the AFSMC's defaults); adaptation gains
        are ignored (``adaptation_scale`` is forced to 0). If the bounds are the AFSMC's
        defaults they are raised to the fitted maxima (module docstring).
    nominal : PendulumParameters
        Model that is fitted.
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

    kernel = staticmethod(afsmc_kernel)  # the AFSMC's own, with frozen consequents
    layout = AFSMC_LAYOUT

    def __init__(
        self,
        params: AFSMCParameters | None = None,
        nominal: PendulumParameters = NOMINAL,
        ridge: float = DEFAULT_RIDGE,
        name: str = "fsmc",
    ) -> None:
        if not isinstance(nominal, PendulumParameters):
            raise TypeError(f"fsmc.nominal: got {nominal!r}, expected PendulumParameters")
        ridge = checked_number("fsmc", "ridge", ridge, 0.0, strict=True)
        params = params if params is not None else AFSMCParameters()
        self.fit = fit_nominal_model(nominal, PAPER_GRID, ridge)
        defaults = AFSMCParameters()
        theta_bound, w_bound = params.theta_bound, params.w_bound
        if theta_bound == defaults.theta_bound:
            theta_bound = max(theta_bound, _round_up(self.fit.theta))
        if w_bound == defaults.w_bound:
            w_bound = max(w_bound, _round_up(self.fit.w))
        self.params = replace(
            params, adaptation_scale=0.0, theta_bound=theta_bound, w_bound=w_bound
        )
        self.ridge = ridge
        self.name = name
        self.afsmc = AdaptiveFuzzySlidingMode(
            self.params, PAPER_GRID, nominal, theta0=self.fit.theta, w0=self.fit.w, name=name
        )

    def parameters(self) -> np.ndarray:
        return self.afsmc.parameters()

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return self.afsmc.initial_state(x0)

    def information(self) -> ControllerInformation:
        return ControllerInformation(
            drift="f(x): the nominal model's, fitted offline by the fuzzy system, frozen",
            gain="G(x): the nominal model's, fitted offline by the fuzzy system, frozen",
            bounds=(
                f"the AFSMC's design bounds |f|max = {self.params.f_max[0]:g}, "
                f"|g|max = {self.params.g_max[0][0]:g} (eq. 26)"
            ),
            disturbance="none",
            reference="y_d, ẏ_d, ÿ_d",
        )

    def describe(self) -> dict[str, Any]:
        info = {k: v for k, v in asdict(self.params).items() if k not in _NOT_APPLICABLE}
        holdout = self.fit.summary()
        return {"name": self.name, **info, "ridge": self.ridge, "fit_holdout_rms": holdout}


def _round_up(values: np.ndarray) -> float:
    """max |values| rounded up to two significant digits (a bound that clips nothing)."""
    top = float(np.abs(values).max())
    scale = 10.0 ** (math.floor(math.log10(top)) - 1) if top > 0 else 1.0
    return math.ceil(top / scale) * scale


def make_fsmc(**overrides: Any) -> FuzzySlidingMode:
    """Registry factory: :class:`AFSMCParameters` fields (not the adaptation gains) and
    ``ridge`` overridden by name, plus ``nominal`` and ``name``."""
    refused = sorted(set(overrides) & set(_NOT_APPLICABLE))
    if refused:
        raise TypeError(f"fsmc: parameter(s) {', '.join(refused)} do not apply (it does not adapt)")
    known = {"ridge", *AFSMCParameters.__dataclass_fields__} - set(_NOT_APPLICABLE)
    nominal, name, params_given = split_overrides("fsmc", overrides, known)
    ridge = params_given.pop("ridge", DEFAULT_RIDGE)
    try:
        params = AFSMCParameters(**params_given)
    except (TypeError, ValueError) as exc:  # same fields as the AFSMC: say whose they are
        raise type(exc)(f"fsmc: {exc}") from exc
    return FuzzySlidingMode(params, nominal=nominal, ridge=ridge, name=name)
