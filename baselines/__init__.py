"""Baseline controllers: model-based SMC, LQR, non-adaptive fuzzy SMC.

Their factories are registered as ``"smc"``, ``"smc-boundary"``, ``"lqr"``, ``"lqr-carriage"``
and ``"fsmc"`` through the entry-point group ``afsmc_study.controllers`` (see
:mod:`afsmc.registry`).
"""

import afsmc._numba_cache  # noqa: F401  (first: sets numba's cache folder)
from baselines.fuzzy_smc import FuzzyModelFit, FuzzySlidingMode, fit_nominal_model
from baselines.lqr import LinearQuadraticRegulator, LQRParameters, linearise
from baselines.lqr_carriage import CarriageLQR, CarriageLQRParameters
from baselines.model_smc import BOUNDARY_LAYER, ModelSlidingMode, SMCParameters

__all__ = [
    "BOUNDARY_LAYER",
    "CarriageLQR",
    "CarriageLQRParameters",
    "FuzzyModelFit",
    "FuzzySlidingMode",
    "LQRParameters",
    "LinearQuadraticRegulator",
    "ModelSlidingMode",
    "SMCParameters",
    "fit_nominal_model",
    "linearise",
]
