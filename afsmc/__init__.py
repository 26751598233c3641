"""Lin & Chen's adaptive fuzzy sliding mode controller on the 2-D inverted pendulum.

Plant model (:mod:`afsmc.plant`), fuzzy basis (:mod:`afsmc.fuzzy`), sliding surface and
sliding-mode terms (:mod:`afsmc.sliding`), the controller interface and registry
(:mod:`afsmc.controller`) and the AFSMC itself (:mod:`afsmc.adaptive`).
"""

import afsmc._numba_cache  # noqa: F401  (first: sets numba's cache folder)
from afsmc.adaptive import AdaptiveFuzzySlidingMode, AFSMCParameters, afsmc_kernel
from afsmc.controller import (
    Controller,
    ControllerStep,
    available_controllers,
    make_controller,
    register_controller,
)
from afsmc.fuzzy import PAPER_GRID, GaussianGrid, fit_least_squares, fuzzy_basis
from afsmc.plant import NOMINAL, PendulumParameters

__all__ = [
    "NOMINAL",
    "PAPER_GRID",
    "AFSMCParameters",
    "AdaptiveFuzzySlidingMode",
    "Controller",
    "ControllerStep",
    "GaussianGrid",
    "PendulumParameters",
    "afsmc_kernel",
    "available_controllers",
    "fit_least_squares",
    "fuzzy_basis",
    "make_controller",
    "register_controller",
]
