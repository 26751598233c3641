"""Baseline controllers: model-based SMC, LQR, non-adaptive fuzzy SMC.

Their factories are registered as ``"smc"``, ``"smc-boundary"``, ``"smc-matched"``,
``"smc-matched-boundary"``, ``"sta-smc"``, ``"lqr"``, ``"lqr-carriage"`` and ``"fsmc"`` through
the entry-point group ``afsmc_study.controllers`` (see :mod:`afsmc.registry`).
"""

import afsmc._numba_cache  # noqa: F401  (first: sets numba's cache folder)
from baselines.fuzzy_smc import FuzzyModelFit, FuzzySlidingMode, fit_nominal_model
from baselines.lqr import LinearQuadraticRegulator, LQRParameters, linearise
from baselines.lqr_carriage import CarriageLQR, CarriageLQRParameters
from baselines.matched_gain import MatchedGain, UncertaintyBounds, derive_matched_gain
from baselines.model_smc import BOUNDARY_LAYER, ModelSlidingMode, SMCParameters
from baselines.super_twisting import STAParameters, SuperTwisting

__all__ = [
    "BOUNDARY_LAYER",
    "CarriageLQR",
    "CarriageLQRParameters",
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
