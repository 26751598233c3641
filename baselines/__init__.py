"""Baseline controllers: model-based SMC, LQR, non-adaptive fuzzy SMC.

Importing this package registers ``"smc"``, ``"smc-boundary"``, ``"smc-matched"``,
``"smc-matched-boundary"``, ``"sta-smc"``, ``"lqr"`` and ``"fsmc"`` with
:func:`afsmc.controller.register_controller`.
"""

import afsmc._numba_cache  # noqa: F401  (first: sets numba's cache folder)
from baselines.fuzzy_smc import FuzzyModelFit, FuzzySlidingMode, fit_nominal_model
from baselines.lqr import LinearQuadraticRegulator, LQRParameters, linearise
from baselines.matched_gain import MatchedGain, UncertaintyBounds, derive_matched_gain
from baselines.model_smc import BOUNDARY_LAYER, ModelSlidingMode, SMCParameters
from baselines.super_twisting import STAParameters, SuperTwisting

__all__ = [
    "BOUNDARY_LAYER",
    "FuzzyModelFit",
    "FuzzySlidingMode",
    "LQRParameters",
    "LinearQuadraticRegulator",
    "MatchedGain",
    "ModelSlidingMode",
    "SMCParameters",
    "STAParameters",
    "SuperTwisting",
    "UncertaintyBounds",
    "derive_matched_gain",
    "fit_nominal_model",
    "linearise",
]
